//! What the C ABI costs over the Rust call: `jl_is_valid` and `jl_probability` through a
//! function pointer (as C calls them, so nothing is inlined across the boundary) against
//! `JointModel::is_valid` and `probability` on the same rotations.
//!
//! `cargo bench -p joint-limits-ffi --bench overhead`. Target: ≤ 10 ns per call over the Rust
//! call.

use criterion::{Criterion, Throughput, black_box, criterion_group, criterion_main};
use joint_limits::LimitSet;
use joint_limits::glam::Quat;
use joint_limits_ffi::{JlLimits, jl_is_valid, jl_limits_free, jl_limits_load, jl_probability};
use std::ffi::{CString, c_float, c_int};

const DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/h36m/paper");

/// Rotations spread over SO(3) (a fixed low-discrepancy walk), 1024 of them.
fn rotations() -> Vec<Quat> {
    (0..1024)
        .map(|i| {
            let t = i as f32;
            Quat::from_xyzw((t * 0.618).sin(), (t * 0.377).cos(), (t * 0.271).sin(), 1.5 + (t * 0.133).cos())
                .normalize()
        })
        .collect()
}

fn overhead(c: &mut Criterion) {
    let set = LimitSet::load(DIR).expect("the shipped limits");
    let joint = set.models().position(|m| m.joint() == "RightUpLeg").expect("RightUpLeg");
    let model = set.models().nth(joint).expect("a model").clone();
    let dir = CString::new(DIR).expect("a path without NUL");
    // SAFETY: `dir` is a NUL-terminated string.
    let limits: *mut JlLimits = unsafe { jl_limits_load(dir.as_ptr()) };
    assert!(!limits.is_null(), "the shipped limits load through the C ABI");
    let qs = rotations();
    let arrays: Vec<[f32; 4]> = qs.iter().map(|q| q.to_array()).collect();
    let index = joint as c_int;
    type Valid = unsafe extern "C" fn(*const JlLimits, c_int, *const c_float) -> c_int;
    type Prob = unsafe extern "C" fn(*const JlLimits, c_int, *const c_float) -> c_float;
    let valid: Valid = black_box(jl_is_valid);
    let prob: Prob = black_box(jl_probability);

    let mut g = c.benchmark_group("ffi");
    g.throughput(Throughput::Elements(qs.len() as u64));
    g.bench_function("rust_is_valid", |b| b.iter(|| qs.iter().filter(|&&q| model.is_valid(black_box(q))).count()));
    g.bench_function("c_is_valid", |b| {
        b.iter(|| {
            arrays
                .iter()
                // SAFETY: `limits` is a live handle and each array holds 4 floats.
                .filter(|a| unsafe { valid(black_box(limits), index, a.as_ptr()) } == 1)
                .count()
        })
    });
    g.bench_function("rust_probability", |b| {
        b.iter(|| qs.iter().map(|&q| model.probability(black_box(q))).sum::<f32>())
    });
    g.bench_function("c_probability", |b| {
        // SAFETY: as above.
        b.iter(|| arrays.iter().map(|a| unsafe { prob(black_box(limits), index, a.as_ptr()) }).sum::<f32>())
    });
    g.finish();
    // SAFETY: `limits` came from `jl_limits_load` and is freed once, after its last use.
    unsafe { jl_limits_free(limits) };
}

criterion_group!(benches, overhead);
criterion_main!(benches);
