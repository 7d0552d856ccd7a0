//! Fuzz targets of the joint-limits readers and model-file loader, shared by the libFuzzer
//! binaries of `fuzz_targets/` (run with `cargo fuzz run <target>`) and by the `replay`
//! binary, which feeds a corpus to them on a stable toolchain without libFuzzer.
//!
//! A target takes any bytes and returns normally. It panics, which the fuzzer records as a
//! crash, when the code under test panics, breaks a promise of its documentation (frames with
//! one finite unit rotation per joint, error messages short and free of control characters,
//! model files that survive a round trip), or allocates past the caps of [`CappedAlloc`].
//!
//! Adding a target takes a function here, a row of [`TARGETS`], a three-line file in
//! `fuzz_targets/` and its `[[bin]]` in `Cargo.toml`; `seeds` then writes its seed corpus.

use joint_limits::glam::{Quat, Vec3};
use joint_limits::{FORMAT_VERSION, Format, Frame, JointModel, MAX_JOINTS, MotionReader, ReadError};
use std::alloc::{GlobalAlloc, Layout, System};
use std::io::{BufRead, Cursor};
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

/// A fuzz target: its name (the `fuzz_targets/` file and the corpus folder) and its function.
#[derive(Clone, Copy, Debug)]
pub struct Target {
    /// The name of the binary and of its corpus folder `corpus/<name>`.
    pub name: &'static str,
    /// Runs one input; panics on a defect.
    pub run: fn(&[u8]),
}

/// Every target, in the order `replay` runs them.
pub const TARGETS: &[Target] = &[
    Target { name: "h36m", run: h36m },
    Target { name: "cmu_expmap", run: cmu_expmap },
    Target { name: "bvh", run: bvh },
    Target { name: "model", run: model },
];

/// The largest single allocation a target may make: 64 MiB. The readers' largest buffers are
/// a line (at most 1 MiB) and the loader's a dense table of 720² bounds (4 MB).
pub const MAX_ALLOCATION: usize = 64 << 20;

/// The most memory a target may hold at once: 256 MiB.
pub const MAX_LIVE: usize = 256 << 20;

/// The system allocator with caps: an allocation larger than [`MAX_ALLOCATION`], or one that
/// would take the live total past [`MAX_LIVE`], fails, so the standard library aborts with
/// "memory allocation of N bytes failed" and the fuzzer keeps the input as a crash. This is
/// how "no count read from a file allocates before the data backs it" is checked.
pub struct CappedAlloc;

static LIVE: AtomicUsize = AtomicUsize::new(0);

impl CappedAlloc {
    /// Counts `size` more live bytes, or refuses them (counting nothing) past a cap.
    fn admit(size: usize) -> bool {
        if size > MAX_ALLOCATION {
            return false;
        }
        if LIVE.fetch_add(size, Ordering::Relaxed) + size > MAX_LIVE {
            LIVE.fetch_sub(size, Ordering::Relaxed);
            return false;
        }
        true
    }
}

// SAFETY: every call is forwarded to `System` with the caller's layout and pointer; the only
// addition is a counter and refusing (null, as the trait allows) some requests.
unsafe impl GlobalAlloc for CappedAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if !Self::admit(layout.size()) {
            return std::ptr::null_mut();
        }
        // SAFETY: forwarded unchanged.
        let p = unsafe { System.alloc(layout) };
        if p.is_null() {
            LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
        }
        p
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        if !Self::admit(layout.size()) {
            return std::ptr::null_mut();
        }
        // SAFETY: forwarded unchanged.
        let p = unsafe { System.alloc_zeroed(layout) };
        if p.is_null() {
            LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
        // SAFETY: `ptr` came from `System` with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let grow = new_size.saturating_sub(layout.size());
        if new_size > MAX_ALLOCATION || grow > 0 && !Self::admit(grow) {
            return std::ptr::null_mut();
        }
        // SAFETY: `ptr` came from `System` with `layout`; `new_size` is non-zero as required of
        // the caller.
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if p.is_null() {
            LIVE.fetch_sub(grow, Ordering::Relaxed);
        } else if new_size < layout.size() {
            LIVE.fetch_sub(layout.size() - new_size, Ordering::Relaxed);
        }
        p
    }
}

#[global_allocator]
static ALLOC: CappedAlloc = CappedAlloc;

/// The longest error message a reader may give: the echoed fragments are at most 40
/// characters, each at most 10 bytes escaped, and the rest is fixed text.
const MAX_MESSAGE: usize = 1024;

/// The name the inputs go by in error messages.
const PATH: &str = "fuzz-input";

/// Human3.6M exp-map text.
pub fn h36m(data: &[u8]) {
    read_motion(data, Format::H36mExpmap);
}

/// CMU exp-map text.
pub fn cmu_expmap(data: &[u8]) {
    read_motion(data, Format::CmuExpmap);
}

/// BVH.
pub fn bvh(data: &[u8]) {
    read_motion(data, Format::Bvh);
}

/// Reads every frame of `data` as `format` and checks what the reader promises.
fn read_motion(data: &[u8], format: Format) {
    let input: Box<dyn BufRead + Send> = Box::new(Cursor::new(data.to_vec()));
    let mut reader = match MotionReader::from_reader(Path::new(PATH), input, format) {
        Ok(r) => r,
        Err(e) => return check_error(&e, data),
    };
    let skeleton = reader.skeleton().clone();
    assert!((1..=MAX_JOINTS).contains(&skeleton.len()), "{} joints", skeleton.len());
    let rate = reader.frame_rate();
    assert!(rate.is_finite() && rate > 0.0, "frame rate {rate}");
    let mut frame = Frame::default();
    let mut frames = 0usize;
    loop {
        match reader.next_frame(&mut frame) {
            Ok(true) => {}
            Ok(false) => break,
            Err(e) => return check_error(&e, data),
        }
        frames += 1;
        // Every frame is a non-blank line: there cannot be more frames than bytes.
        assert!(frames <= data.len(), "{frames} frames from {} bytes", data.len());
        assert_eq!(frame.rotations.len(), skeleton.len(), "one rotation per joint");
        assert!(frame.root_position.is_finite(), "root position {}", frame.root_position);
        for (j, q) in frame.rotations.iter().enumerate() {
            assert!(q.is_finite() && (q.length() - 1.0).abs() < 1e-3, "frame {frames} joint {j}: {q}");
        }
        let positions = skeleton.forward_kinematics(frame.root_position, &frame.rotations);
        assert_eq!(positions.len(), skeleton.len());
    }
    // The end stays the end.
    assert!(matches!(reader.next_frame(&mut frame), Ok(false)), "a frame after the end");
}

/// An error names a line that exists (or the one after the last, for a truncated file) and
/// its message is short and printable.
fn check_error(e: &ReadError, data: &[u8]) {
    let lines = data.iter().filter(|&&b| b == b'\n').count() + 1;
    assert!(e.line <= lines + 1, "line {} of {lines}: {e}", e.line);
    let text = e.to_string();
    assert!(text.starts_with(PATH), "{text}");
    assert!(
        text.len() <= MAX_MESSAGE,
        "a message of {} bytes: {}",
        text.len(),
        text.chars().take(200).collect::<String>()
    );
    assert!(!text.chars().any(char::is_control), "a control character in {text:?}");
}

/// Model files: the bytes as a whole file, then as the payload of a file with a valid header
/// (so that mutations reach the decoder past the checksum). A model that loads must answer
/// queries and survive a round trip.
pub fn model(data: &[u8]) {
    let path = Path::new("fuzz.jlim");
    match JointModel::from_bytes(path, data) {
        Ok(m) => exercise(&m),
        Err(e) => {
            let text = e.to_string();
            assert!(text.len() <= MAX_MESSAGE && !text.chars().any(char::is_control), "{text:?}");
        }
    }
    match JointModel::from_bytes(path, &file_of_payload(data)) {
        Ok(m) => exercise(&m),
        Err(e) => assert!(matches!(e.kind, joint_limits::ModelFileErrorKind::Payload(_)), "{e}"),
    }
}

/// The model-file layout around `payload` (magic, version, length, CRC-32).
#[must_use]
pub fn file_of_payload(payload: &[u8]) -> Vec<u8> {
    // The layout of model files: magic, version, payload length, payload CRC-32, payload.
    let mut out = b"JLIMITS\0".to_vec();
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&crc32(payload).to_le_bytes());
    out.extend_from_slice(payload);
    out
}

/// CRC-32 (IEEE, reflected), as in model files; bitwise, since inputs are small.
fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 == 1 { (crc >> 1) ^ 0xEDB8_8320 } else { crc >> 1 };
        }
    }
    !crc
}

/// Rotations every query of a loaded model is asked about: identity, quarter and half turns,
/// and a few oblique ones.
fn probes() -> Vec<Quat> {
    let mut q = vec![Quat::IDENTITY, Quat::from_xyzw(0.0, 0.0, 0.0, -1.0)];
    for (i, axis) in [Vec3::X, Vec3::Y, Vec3::Z, Vec3::ONE.normalize()].into_iter().enumerate() {
        for angle in [0.5, std::f32::consts::FRAC_PI_2, 3.0, std::f32::consts::PI] {
            q.push(Quat::from_axis_angle(axis, angle + i as f32 * 0.1));
        }
    }
    q
}

fn exercise(m: &JointModel) {
    let probes = probes();
    let mut p = vec![0.0; probes.len()];
    let mut valid = vec![false; probes.len()];
    m.probabilities(&probes, &mut p);
    m.classify(&probes, &mut valid);
    for (i, &q) in probes.iter().enumerate() {
        assert!(!m.probability(q).is_nan(), "probability of {q}");
        assert_eq!(m.is_valid(q), valid[i], "is_valid and classify agree on {q}");
    }
    let volume = m.map().so3_volume();
    // A 4×4-point quadrature of each bin: a map of every bin comes to 1 within 1e-5.
    assert!((0.0..=1.0 + 1e-3).contains(&volume), "SO(3) volume {volume}");
    let bytes = m.to_bytes().expect("a loaded model encodes");
    let again = JointModel::from_bytes(Path::new("again.jlim"), &bytes).expect("a written model loads");
    assert_eq!(again.to_bytes().expect("encodes"), bytes, "the round trip is exact");
}
