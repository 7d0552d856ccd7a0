//! Enforcing limits: projection onto the shipped Human3.6M limits (map and discriminator),
//! the discriminator's score with its gradient, and a whole pose projected.
//!
//! `cargo bench -p joint-limits --bench enforce`. Targets: a map projection ≤ 1 µs per joint, a
//! discriminator projection ≤ 5 µs, a score with its gradient ≤ 100 ns. Queries are invalid
//! rotations of all 14 joints: near the boundary of each map (the samples of
//! `sampling::near_boundary` that the judge rejects), or uniform on SO(3) (far from it).

use criterion::{Criterion, Throughput, black_box, criterion_group, criterion_main};
use joint_limits::glam::Quat;
use joint_limits::sampling::{near_boundary, rng, uniform_so3};
use joint_limits::{Composition, JointModel, Judge, LimitSet, PoseProjection, Skeleton};

fn shipped() -> LimitSet {
    LimitSet::load(concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/h36m/paper")).expect("shipped limits")
}

/// `per_joint` invalid local rotations of every model, near its boundary or uniform on SO(3).
fn invalid(set: &LimitSet, per_joint: usize, near: bool, judge: Judge) -> Vec<(&JointModel, Quat)> {
    let mut rng = rng(7);
    let mut out = Vec::new();
    for m in set.models() {
        let mut n = 0;
        while n < per_joint {
            let st = if near { near_boundary(m.map(), &mut rng).expect("a map") } else { uniform_so3(&mut rng) };
            let q =
                if near { st.to_quat_in_frame(m.frame(), m.composition()) } else { st.to_quat(Composition::Intrinsic) };
            let valid = match judge {
                Judge::Map => m.swing_twist(q).is_some_and(|s| m.map().is_valid(s)),
                Judge::Discriminator => m.is_valid(q),
            };
            if !valid {
                out.push((m, q));
                n += 1;
            }
        }
    }
    out
}

fn project(c: &mut Criterion) {
    let set = shipped();
    // Build every map's search tables before timing.
    for m in set.models() {
        let _ = m.project(Quat::from_rotation_x(3.0), Judge::Map);
    }
    let mut g = c.benchmark_group("project");
    for (name, near, judge) in [
        ("map/near", true, Judge::Map),
        ("map/so3", false, Judge::Map),
        ("net/near", true, Judge::Discriminator),
        ("net/so3", false, Judge::Discriminator),
    ] {
        let queries = invalid(&set, 64, near, judge);
        g.throughput(Throughput::Elements(queries.len() as u64));
        g.bench_function(name, |b| {
            b.iter(|| {
                queries.iter().map(|(m, q)| m.project(black_box(*q), judge).map_or(0.0, |p| p.angle)).sum::<f32>()
            })
        });
    }
    let queries = invalid(&set, 64, true, Judge::Map);
    g.throughput(Throughput::Elements(queries.len() as u64));
    g.bench_function("score_grad", |b| {
        b.iter(|| queries.iter().map(|(m, q)| m.score(black_box(*q)).map_or(0.0, |s| s.logit)).sum::<f32>())
    });
    g.finish();

    // A whole pose: every joint near its boundary (about half of them invalid).
    let skeleton = Skeleton::h36m();
    let bound = set.bind(&skeleton).expect("the shipped limits fit Human3.6M");
    let mut rng = rng(9);
    let poses: Vec<Vec<Quat>> = (0..64)
        .map(|_| {
            let mut pose = vec![Quat::IDENTITY; skeleton.len()];
            for j in bound.joints() {
                let m = j.model();
                pose[j.index()] =
                    near_boundary(m.map(), &mut rng).expect("a map").to_quat_in_frame(m.frame(), m.composition());
            }
            pose
        })
        .collect();
    let mut out = PoseProjection::default();
    let mut g = c.benchmark_group("pose");
    g.throughput(Throughput::Elements(poses.len() as u64));
    for (name, judge) in [("project_maps", Judge::Map), ("project_discriminators", Judge::Discriminator)] {
        g.bench_function(name, |b| {
            b.iter(|| {
                poses
                    .iter()
                    .map(|p| {
                        bound.project_into(black_box(p), judge, &mut out);
                        out.moved().count()
                    })
                    .sum::<usize>()
            })
        });
    }
    g.finish();
}

criterion_group!(benches, project);
criterion_main!(benches);
