//! Throughput of the map build: exp-map text → frames → swing-twist → per-joint builders,
//! and the load time of a model file.
//!
//! `cargo bench -p train --bench maps`. Input: S1/walking_1 of the shared Human3.6M data
//! (`JOINT_LIMITS_DATA`, default `../shared/data` beside the repository), decompressed into
//! memory; without the data, generated text of the same layout. Throughput is in bytes of
//! uncompressed text, on one core; `h36m_text_cpu_time` times the same work in the thread's
//! CPU time, the per-core figure on a machine shared with other jobs.

use criterion::measurement::{Measurement, ValueFormatter, WallTime};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use indicatif::ProgressBar;
use joint_limits::{
    Decomposition, Format, Frame, Grid, JointModel, LookupMapBuilder, MotionReader, MotionSamples, Skeleton,
};
use std::io::{Cursor, Read};
use std::path::{Path, PathBuf};
use std::time::Duration;
use train::data::{add_frames, limited_specs};

fn data_root() -> PathBuf {
    std::env::var_os("JOINT_LIMITS_DATA")
        .map_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data"), PathBuf::from)
}

/// The decomposition of the Human3.6M limited joints.
fn decomposition() -> Decomposition {
    let skeleton = Skeleton::h36m();
    Decomposition::of_specs(&skeleton, &limited_specs(&skeleton)).expect("the skeleton's own joints")
}

/// Reads every frame of `bytes` into `builders`.
fn build(bytes: &'static [u8], d: &Decomposition, builders: &mut [LookupMapBuilder]) -> u64 {
    add_frames(&mut MotionSamples::new(reader(bytes), d), builders).unwrap()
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

/// The calling thread's CPU time: what a core spends, whatever else the machine runs (on a
/// shared machine wall time also counts the time the thread waits for a core).
struct ThreadCpuTime;

fn thread_cpu_time() -> Duration {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `ts` is a valid timespec for clock_gettime to write.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_THREAD_CPUTIME_ID)");
    Duration::new(ts.tv_sec as u64, ts.tv_nsec as u32)
}

impl Measurement for ThreadCpuTime {
    type Intermediate = Duration;
    type Value = Duration;
    fn start(&self) -> Duration {
        thread_cpu_time()
    }
    fn end(&self, start: Duration) -> Duration {
        thread_cpu_time() - start
    }
    fn add(&self, a: &Duration, b: &Duration) -> Duration {
        *a + *b
    }
    fn zero(&self) -> Duration {
        Duration::ZERO
    }
    fn to_f64(&self, v: &Duration) -> f64 {
        v.as_nanos() as f64
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        static WALL: WallTime = WallTime;
        WALL.formatter()
    }
}

/// The text → builders path again, timed in thread CPU time: MB/s per core.
fn throughput_cpu(c: &mut Criterion<ThreadCpuTime>) {
    let (_, bytes) = text();
    let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
    let d = decomposition();
    let mut builders = vec![LookupMapBuilder::new(Grid::PAPER); d.len()];
    let mut g = c.benchmark_group("h36m_text_cpu_time");
    g.throughput(Throughput::Bytes(bytes.len() as u64));
    g.sample_size(20);
    g.bench_function("read_decompose_bin", |b| {
        b.iter(|| build(bytes, &d, &mut builders));
    });
    g.finish();
}

fn throughput(c: &mut Criterion) {
    let (source, bytes) = text();
    let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
    eprintln!("input: {source}, {:.2} MB uncompressed", bytes.len() as f64 / 1e6);
    let d = decomposition();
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
    let mut builders = vec![LookupMapBuilder::new(Grid::PAPER); d.len()];
    g.bench_function("read_decompose_bin", |b| {
        b.iter(|| build(bytes, &d, &mut builders));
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
                pool.install(|| train::data::build_maps(&files, None, Grid::PAPER, &ProgressBar::hidden())).unwrap()
            });
        });
        g.finish();
    }
}

fn model_load(c: &mut Criterion) {
    // The largest shipped model file.
    let set = joint_limits::shipped::get("h36m/paper").expect("the shipped paper limits");
    let (name, bytes) = set.files().iter().max_by_key(|(_, b)| b.len()).expect("a model file");
    eprintln!("model file: {name}, {} bytes", bytes.len());
    let mut g = c.benchmark_group("model_file");
    g.throughput(Throughput::Bytes(bytes.len() as u64));
    g.bench_function("decode_joint_model", |b| {
        b.iter(|| JointModel::from_bytes("bench.jlim", bytes).unwrap());
    });
    g.finish();
}

criterion_group!(benches, throughput, model_load);
criterion_group! {
    name = cpu_time;
    config = Criterion::default().with_measurement(ThreadCpuTime);
    targets = throughput_cpu
}
criterion_main!(benches, cpu_time);
