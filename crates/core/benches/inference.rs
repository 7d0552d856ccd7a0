//! Inference speed: batched discriminator queries per second, single-query latency, and whole
//! poses judged through [`BoundLimits`].
//!
//! `cargo bench -p joint-limits --bench inference`. Targets: ≥ 200 M queries/s per core
//! batched at 8 hidden units; ≤ 50 ns for one query from a quaternion; a 14-joint Human3.6M
//! pose judged by the shipped discriminators in ≤ 400 ns, by the maps alone in ≤ 150 ns.

use criterion::{BenchmarkId, Criterion, Throughput, black_box, criterion_group, criterion_main};
use joint_limits::glam::Quat;
use joint_limits::sampling::{rng, uniform_cube};
use joint_limits::{
    Activation, Discriminator, DiscriminatorWeights, Grid, JointModel, JointSpec, Judge, LimitSet, LookupMapBuilder,
    Metrics, PoseVerdict, Provenance, Skeleton, SwingTwist,
};
use rand::RngExt;

/// A discriminator with random weights of a trained network's scale.
fn discriminator(hidden: usize, activation: Activation) -> Discriminator {
    let mut rng = rng(hidden as u64);
    let mut w = |n: usize, s: f32| (0..n).map(|_| rng.random_range(-s..s)).collect::<Vec<f32>>();
    Discriminator::new(DiscriminatorWeights {
        activation,
        w1: w(3 * hidden, 4.0),
        b1: w(hidden, 2.0),
        w2: w(hidden, 3.0),
        b2: 0.1,
    })
    .expect("valid weights")
}

fn samples(n: usize) -> Vec<SwingTwist> {
    let mut rng = rng(1);
    (0..n).map(|_| uniform_cube(&mut rng)).collect()
}

fn batch(c: &mut Criterion) {
    const N: usize = 4096;
    let st = samples(N);
    let mut out = vec![0.0f32; N];
    let mut valid = vec![false; N];
    let mut g = c.benchmark_group("batch");
    g.throughput(Throughput::Elements(N as u64));
    for &activation in Activation::ALL {
        for hidden in [4, 8, 16, 32] {
            let d = discriminator(hidden, activation);
            let id = format!("{}/h{hidden}", activation.name());
            g.bench_function(BenchmarkId::new("probabilities", &id), |b| {
                b.iter(|| d.probabilities(black_box(&st), &mut out))
            });
            g.bench_function(BenchmarkId::new("classify", &id), |b| b.iter(|| d.classify(black_box(&st), &mut valid)));
        }
    }
    g.finish();
}

fn single(c: &mut Criterion) {
    const N: usize = 1024;
    let st = samples(N);
    let d = discriminator(8, Activation::Tanh);
    let mut map = LookupMapBuilder::new(Grid::PAPER);
    st.iter().for_each(|&s| map.add(s));
    let skeleton = Skeleton::h36m();
    let spec = JointSpec::from_skeleton(&skeleton, skeleton.index_of("RightUpLeg").unwrap()).unwrap();
    let model = JointModel::from_map(spec, map.build(), Provenance::default()).with_discriminator(
        d.clone(),
        Metrics::default(),
        Provenance::default(),
    );
    let quats: Vec<Quat> = st.iter().map(|s| s.to_quat_in_frame(model.frame(), model.composition())).collect();
    let mut g = c.benchmark_group("single");
    g.throughput(Throughput::Elements(N as u64));
    g.bench_function("swing_twist/h8", |b| b.iter(|| st.iter().map(|&s| d.probability(black_box(s))).sum::<f32>()));
    g.bench_function("quaternion/h8", |b| {
        b.iter(|| quats.iter().map(|&q| model.probability(black_box(q))).sum::<f32>())
    });
    g.bench_function("quaternion/decompose_only", |b| {
        b.iter(|| quats.iter().map(|&q| model.swing_twist(black_box(q)).map_or(0.0, |s| s.tau)).sum::<f32>())
    });
    let mut out = vec![0.0f32; N];
    g.bench_function("quaternion_batch/h8", |b| b.iter(|| model.probabilities(black_box(&quats), &mut out)));
    g.finish();
}

/// Poses of real motion (S1 walking, every 10th frame) if the shared data is there, else the
/// joints' typical rotations with small offsets.
fn poses(set: &LimitSet) -> Vec<Vec<Quat>> {
    let root = std::env::var_os("JOINT_LIMITS_DATA").map_or_else(
        || std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data")),
        std::path::PathBuf::from,
    );
    let path = root.join("h36m/S1/walking_1.txt.gz");
    if let Ok(m) = joint_limits::Motion::read(&path, None) {
        eprintln!("poses: {} frames of {}", m.frames.len() / 10, path.display());
        return m.frames.iter().step_by(10).map(|f| f.rotations.clone()).collect();
    }
    eprintln!("poses: typical rotations (no shared data at {})", path.display());
    let skeleton = Skeleton::h36m();
    (0..256)
        .map(|i| {
            let mut pose = vec![Quat::IDENTITY; skeleton.len()];
            for m in set.models() {
                let j = skeleton.index_of(m.joint()).expect("an H36M joint");
                let t = m.map().typical();
                let st = SwingTwist::new(t.s1 + 0.002 * i as f32, t.s2, t.tau - 0.001 * i as f32);
                pose[j] = st.to_quat_in_frame(m.frame(), m.composition());
            }
            pose
        })
        .collect()
}

/// A whole 14-joint Human3.6M pose judged from its local rotations, by the shipped paper
/// discriminators and by the maps alone.
fn pose(c: &mut Criterion) {
    let set = LimitSet::load(concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/h36m/paper")).expect("shipped limits");
    let bound = set.bind(&Skeleton::h36m()).expect("the shipped limits fit Human3.6M");
    let poses = poses(&set);
    let mut out = PoseVerdict::default();
    let mut g = c.benchmark_group("pose");
    g.throughput(Throughput::Elements(poses.len() as u64));
    for (name, judge) in [("judge_discriminators", Judge::Discriminator), ("judge_maps", Judge::Map)] {
        g.bench_function(name, |b| {
            b.iter(|| {
                let mut invalid = 0;
                for p in &poses {
                    bound.judge_into(black_box(p), judge, &mut out);
                    invalid += out.invalid().count();
                }
                invalid
            })
        });
    }
    g.finish();
}

criterion_group!(benches, batch, single, pose);
criterion_main!(benches);
