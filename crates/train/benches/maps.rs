//! Throughput of the map build: exp-map text → frames → swing-twist → per-joint builders,
//! and the load time of a model file.
//!
//! `cargo bench -p train --bench maps`. Input: S1/walking_1 of the shared Human3.6M data
//! (`JOINT_LIMITS_DATA`, default `../shared/data` beside the repository), decompressed into
//! memory; without the data, generated text of the same layout. Throughput is in bytes of
//! uncompressed text, on one core.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use indicatif::ProgressBar;
use joint_limits::{Format, Frame, Grid, JointModel, LookupMapBuilder, MotionReader, Skeleton};
use std::io::{Cursor, Read};
use std::path::{Path, PathBuf};
use train::data::{add_frames, limited_joints};

fn data_root() -> PathBuf {
    std::env::var_os("JOINT_LIMITS_DATA")
        .map_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data"), PathBuf::from)
}

/// Uncompressed H36M exp-map text: a real file if the data is there, else 3,000 generated
/// frames with the real files' 7-decimal layout.
fn text() -> (String, Vec<u8>) {
    let path = data_root().join("h36m/S1/walking_1.txt.gz");
    if let Ok(f) = std::fs::File::open(&path) {
        let mut out = Vec::new();
        flate2::read::MultiGzDecoder::new(f).read_to_end(&mut out).expect("readable gzip");
        return (path.display().to_string(), out);
    }
    let mut out = String::new();
    for f in 0..3000 {
        let line: Vec<String> =
            (0..99).map(|c| format!("{:.7}", 0.8 * ((f * 7 + c * 13) as f32 * 0.01).sin())).collect();
        out.push_str(&line.join(","));
        out.push('\n');
    }
    ("generated".into(), out.into_bytes())
}

/// A reader straight over `bytes` (no copy, as a file's read buffer).
fn reader(bytes: &'static [u8]) -> MotionReader {
    MotionReader::from_reader(Path::new("bench.txt"), Box::new(Cursor::new(bytes)), Format::H36mExpmap)
        .expect("exp-map text")
}

fn throughput(c: &mut Criterion) {
    let (source, bytes) = text();
    let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
    eprintln!("input: {source}, {:.2} MB uncompressed", bytes.len() as f64 / 1e6);
    let joints = limited_joints(&Skeleton::h36m());
    let mut g = c.benchmark_group("h36m_text");
    g.throughput(Throughput::Bytes(bytes.len() as u64));
    g.sample_size(20);
    g.bench_function("read", |b| {
        b.iter(|| {
            let mut r = reader(bytes);
            let mut frame = Frame::default();
            let mut n = 0;
            while r.next_frame(&mut frame).unwrap() {
                n += 1;
            }
            n
        });
    });
    let mut builders = vec![LookupMapBuilder::new(Grid::default()); joints.len()];
    g.bench_function("read_decompose_bin", |b| {
        b.iter(|| add_frames(&mut reader(bytes), &joints, &mut builders).unwrap());
    });
    g.finish();

    // The whole path from a .gz file on disk, on one core.
    let path = data_root().join("h36m/S1/walking_1.txt.gz");
    if path.exists() {
        let mut g = c.benchmark_group("h36m_gzip_file");
        g.throughput(Throughput::Bytes(bytes.len() as u64));
        g.sample_size(10);
        let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        let files = vec![path];
        g.bench_function("build_maps_1_thread", |b| {
            b.iter(|| {
                pool.install(|| train::data::build_maps(&files, None, Grid::default(), &ProgressBar::hidden())).unwrap()
            });
        });
        g.finish();
    }
}

fn model_load(c: &mut Criterion) {
    // A shipped map if present (the largest is about as big as they get), else a generated one.
    let shipped = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets/h36m/paper/RightArm.jlim");
    let bytes = std::fs::read(&shipped).unwrap_or_else(|_| {
        let text: &'static [u8] = Box::leak(text().1.into_boxed_slice());
        let skeleton = Skeleton::h36m();
        let joints = limited_joints(&skeleton);
        let mut builders = vec![LookupMapBuilder::new(Grid::default()); joints.len()];
        add_frames(&mut reader(text), &joints, &mut builders).unwrap();
        let model = JointModel {
            joint: joints[9].name.clone(),
            frame: joints[9].frame,
            composition: train::data::COMPOSITION,
            mode: joint_limits::LimitsMode::Paper,
            map: builders[9].build(),
            discriminator: None,
            metrics: None,
            provenance: joint_limits::Provenance::default(),
        };
        joint_limits::model_file::to_bytes(&model).unwrap()
    });
    let mut g = c.benchmark_group("model_file");
    g.throughput(Throughput::Bytes(bytes.len() as u64));
    g.bench_function("decode_joint_model", |b| {
        b.iter(|| joint_limits::model_file::from_bytes::<JointModel>(Path::new("bench.jlim"), &bytes).unwrap());
    });
    g.finish();
}

criterion_group!(benches, throughput, model_load);
criterion_main!(benches);
