//! Training speed: one network of `train bench`'s configuration (h=8, tanh, BCE, Adam 1e-2,
//! 70 000 samples, 20 epochs, batch 256, one thread) and the same with ReLU, and one epoch
//! at each hidden size.
//!
//! `cargo bench -p train --bench train`. Target: ≤ 0.1 s per network. Samples come
//! from the shipped RightUpLeg map.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use joint_limits::Activation;
use joint_limits::sampling::{SyntheticDataset, rng};
use train::mlp::{self, TrainConfig, TrainingSet};

fn training(c: &mut Criterion) {
    let model = train::pipeline::source_models(None, None, None, Some("RightUpLeg"))
        .expect("the shipped RightUpLeg map (assets/h36m/paper)")
        .remove(0);
    let ds = SyntheticDataset::generate(model.map(), 200_000, 1);
    let set = TrainingSet::new(&ds.train);
    let mut g = c.benchmark_group("train");
    g.sample_size(10);
    for &activation in Activation::ALL {
        let cfg = TrainConfig { activation, ..train::bench::config() };
        g.bench_function(BenchmarkId::new("network_h8_20_epochs", activation.name()), |b| {
            b.iter(|| mlp::train(&cfg, &set, &ds.validation, &mut rng(1)));
        });
    }
    for hidden in [4, 8, 16, 32] {
        let cfg = TrainConfig { hidden, max_epochs: 1, ..train::bench::config() };
        g.bench_function(BenchmarkId::new("epoch", format!("h{hidden}")), |b| {
            b.iter(|| mlp::train(&cfg, &set, &ds.validation, &mut rng(1)));
        });
    }
    g.finish();
}

criterion_group!(benches, training);
criterion_main!(benches);
