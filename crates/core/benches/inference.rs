//! Discriminator inference speed: batched queries per second and single-query latency.
//!
//! `cargo bench -p joint-limits --bench inference`. Targets (issue 4): ≥ 200 M queries/s per
//! core batched at 8 hidden units; ≤ 50 ns for one query from a quaternion.

use criterion::{BenchmarkId, Criterion, Throughput, black_box, criterion_group, criterion_main};
use glam::{Quat, Vec3};
use joint_limits::sampling::{Rng, uniform_cube};
use joint_limits::{
    Activation, Composition, Discriminator, DiscriminatorWeights, Grid, JointFrame, JointModel, LimitsMode,
    LookupMapBuilder, Provenance, SwingTwist,
};

/// A discriminator with random weights of a trained network's scale.
fn discriminator(hidden: usize, activation: Activation) -> Discriminator {
    let mut rng = Rng::new(hidden as u64);
    let mut w = |n: usize, s: f32| (0..n).map(|_| rng.range(-s, s)).collect::<Vec<f32>>();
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
    let mut rng = Rng::new(1);
    (0..n).map(|_| uniform_cube(&mut rng)).collect()
}

fn batch(c: &mut Criterion) {
    const N: usize = 4096;
    let st = samples(N);
    let mut out = vec![0.0f32; N];
    let mut valid = vec![false; N];
    let mut g = c.benchmark_group("batch");
    g.throughput(Throughput::Elements(N as u64));
    for activation in Activation::ALL {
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
    let mut map = LookupMapBuilder::new(Grid::default());
    st.iter().for_each(|&s| map.add(s));
    let model = JointModel {
        joint: "RightUpLeg".into(),
        frame: JointFrame::from_twist_axis(-Vec3::Y),
        composition: Composition::Intrinsic,
        mode: LimitsMode::Paper,
        map: map.build(),
        discriminator: Some(d.clone()),
        metrics: None,
        provenance: Provenance::default(),
    };
    let quats: Vec<Quat> = st.iter().map(|s| s.to_quat_in_frame(model.frame, model.composition)).collect();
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

criterion_group!(benches, batch, single);
criterion_main!(benches);
