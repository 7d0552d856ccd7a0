//! Fuzz targets of the joint-limits readers and model-file loader, shared by the libFuzzer
//! binaries of `fuzz_targets/` (run with `cargo fuzz run <target>`) and by the `replay`
//! binary, which feeds a corpus to them on a stable toolchain without libFuzzer.
//!
//! A target takes any bytes and returns normally. It panics, which the fuzzer records as a
//! crash, when the code under test panics, breaks a promise of its documentation (frames with
//! one finite unit rotation per joint, error messages short and free of control characters,
//! model files that survive a round trip), or allocates past the caps of [`CappedAlloc`].
//!
//! Two targets split or reuse their input: `asf_amc` reads the bytes before a line
//! [`ASF_AMC_SEPARATOR`] as an ASF skeleton and those after it as an AMC motion of it
//! ([`split_asf_amc`]); `akhter` reads the bytes as each of the three files of Akhter & Black's
//! release (static pose, model, testing set), with built-in partners ([`akhter_json`]) for
//! the files the one read needs.
//!
//! Adding a target takes a function here, a row of [`TARGETS`], a three-line file in
//! `fuzz_targets/` and its `[[bin]]` in `Cargo.toml`; `seeds` then writes its seed corpus.

pub mod akhter_json;

use joint_limits::glam::{DVec3, Quat, Vec3};
use joint_limits::{
    AmcReader, AsfSkeleton, FORMAT_VERSION, Format, Frame, JointModel, MAX_JOINTS, MotionReader, ReadError, Skeleton,
};
use joint_limits_akhter::{AkhterError, AkhterModel, Bone, BoneVerdicts, StaticPose, TestingSet};
use std::alloc::{GlobalAlloc, Layout, System};
use std::io::{BufRead, Cursor};
use std::path::Path;
use std::sync::OnceLock;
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
    Target { name: "asf_amc", run: asf_amc },
    Target { name: "akhter", run: akhter },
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
        check_frame(&skeleton, &frame, frames);
    }
    // The end stays the end.
    assert!(matches!(reader.next_frame(&mut frame), Ok(false)), "a frame after the end");
}

/// Frame `number` has one finite unit rotation per joint and a finite root position, and
/// poses the skeleton.
fn check_frame(skeleton: &Skeleton, frame: &Frame, number: usize) {
    assert_eq!(frame.rotations.len(), skeleton.len(), "one rotation per joint");
    assert!(frame.root_position.is_finite(), "frame {number}: root position {}", frame.root_position);
    for (j, q) in frame.rotations.iter().enumerate() {
        assert!(q.is_finite() && (q.length() - 1.0).abs() < 1e-3, "frame {number} joint {j}: {q}");
    }
    let positions = skeleton.forward_kinematics(frame.root_position, &frame.rotations);
    assert_eq!(positions.len(), skeleton.len());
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

/// The line that splits an `asf_amc` input: the bytes before it are the ASF, those after it
/// the AMC (`\r\n` line ends are allowed). Not a valid ASF line, so a real skeleton never
/// holds it.
pub const ASF_AMC_SEPARATOR: &[u8] = b"=== AMC ===";

/// `data` split at its first line [`ASF_AMC_SEPARATOR`]: the ASF (without the separator's
/// line end) and the AMC. Without a separator line all of `data` is the ASF and the AMC is empty.
#[must_use]
pub fn split_asf_amc(data: &[u8]) -> (&[u8], &[u8]) {
    let mut start = 0;
    while start <= data.len() {
        let end = data[start..].iter().position(|&b| b == b'\n').map_or(data.len(), |i| start + i);
        let line = &data[start..end];
        if line.strip_suffix(b"\r").unwrap_or(line) == ASF_AMC_SEPARATOR {
            return (&data[..start], data.get(end + 1..).unwrap_or_default());
        }
        start = end + 1;
    }
    (data, &[])
}

/// CMU ASF/AMC: the input split by [`split_asf_amc`], the ASF read with
/// [`AsfSkeleton::from_text`] (as `AsfSkeleton::from_file` reads a file: bytes that are not
/// UTF-8 replaced) and the AMC with [`AmcReader::new`]. Every frame must be as the other
/// readers' are, and its channel values must be finite, in the skeleton's layout, checkable
/// against the ASF limits and, for joints of three rotation channels, turn back into angles
/// that give the same rotation.
pub fn asf_amc(data: &[u8]) {
    let (asf_bytes, amc_bytes) = split_asf_amc(data);
    let asf = match AsfSkeleton::from_text(Path::new(PATH), &String::from_utf8_lossy(asf_bytes)) {
        Ok(a) => a,
        Err(e) => return check_error(&e, data),
    };
    let skeleton = asf.skeleton().clone();
    assert!((1..=MAX_JOINTS).contains(&skeleton.len()), "{} joints", skeleton.len());
    assert_eq!(asf.joints().len(), skeleton.len(), "one ASF joint per joint");
    let mut channels = 0;
    for j in 0..skeleton.len() {
        let range = asf.channel_range(j);
        assert_eq!(range, channels..channels + asf.joints()[j].channels.len(), "joint {j}'s channels follow");
        channels = range.end;
    }
    assert!(asf.root_position().is_finite(), "root position {}", asf.root_position());
    let input: Cursor<Vec<u8>> = Cursor::new(amc_bytes.to_vec());
    let mut reader = match AmcReader::new(Path::new(PATH), input, asf) {
        Ok(r) => r,
        Err(e) => return check_error(&e, data),
    };
    assert!(reader.frame_rate().is_finite() && reader.frame_rate() > 0.0, "frame rate {}", reader.frame_rate());
    let mut frame = Frame::default();
    let mut frames = 0usize;
    loop {
        match reader.next_frame(&mut frame) {
            Ok(true) => {}
            Ok(false) => break,
            Err(e) => return check_error(&e, data),
        }
        frames += 1;
        // Every frame is a frame-number line: there cannot be more frames than bytes.
        assert!(frames <= amc_bytes.len(), "{frames} frames from {} bytes", amc_bytes.len());
        assert!(reader.frame_number().is_some(), "a frame without its number");
        check_frame(&skeleton, &frame, frames);
        let values = reader.channel_values();
        assert_eq!(values.len(), channels, "one value per channel");
        assert!(values.iter().all(|v| v.is_finite()), "frame {frames}: values {values:?}");
        let asf = reader.asf();
        for v in asf.limit_violations(values) {
            assert!(v.joint < skeleton.len() && !v.limit.contains(v.value), "a violation inside its limit: {v:?}");
        }
        for (j, &q) in frame.rotations.iter().enumerate() {
            let Some(angles) = asf.rotation_to_angles(j, q) else { continue };
            assert!(angles.iter().all(|a| a.is_finite()), "frame {frames} joint {j}: angles {angles:?}");
            let mut again = vec![0.0; asf.channel_range(j).len()];
            let mut rotations = angles.into_iter();
            for (slot, c) in again.iter_mut().zip(&asf.joints()[j].channels) {
                if c.rotation_axis().is_some() {
                    *slot = rotations.next().unwrap_or_default();
                }
            }
            let back = asf.local_rotation(j, &again);
            assert!(back.dot(q).abs() > 1.0 - 1e-3, "frame {frames} joint {j}: {q} turns into {angles:?}, back {back}");
        }
    }
    assert!(matches!(reader.next_frame(&mut frame), Ok(false)), "a frame after the end");
}

/// The name the `akhter` inputs go by in errors.
const AKHTER_FILE: &str = "fuzz-input.json";

/// Akhter & Black's release: the bytes as a static pose ([`StaticPose::from_json`]), as a
/// model ([`AkhterModel::from_json`], with the built-in static pose) and as a testing set
/// ([`TestingSet::from_json`]). Errors must be short and printable and name a place in the
/// input; what loads must answer `isValid` on probe poses without panicking, with verdicts
/// that agree with the model's grid: a static pose with the built-in model, a model on probe
/// poses and directions, a testing set's poses with the built-in model.
pub fn akhter(data: &[u8]) {
    match StaticPose::from_json(data, AKHTER_FILE) {
        Ok(pose) => {
            let model = AkhterModel::from_json(builtin_model_json().as_bytes(), "built-in", pose.clone())
                .expect("the built-in model loads with any static pose");
            probe_akhter(&model, &[]);
        }
        Err(e) => check_akhter_error(&e, data),
    }
    match AkhterModel::from_json(data, AKHTER_FILE, builtin_static_pose().clone()) {
        Ok(model) => probe_akhter(&model, &[]),
        Err(e) => check_akhter_error(&e, data),
    }
    match TestingSet::from_json(data, AKHTER_FILE) {
        Ok(set) => {
            // Each pose takes 54 numbers, each at least one byte and a comma.
            assert!(set.poses().len() * 108 <= data.len() + 1, "{} poses from {} bytes", set.poses().len(), data.len());
            probe_akhter(builtin_model(), set.poses());
        }
        Err(e) => check_akhter_error(&e, data),
    }
}

/// The built-in static pose's JSON: [`akhter_json::STANDING`] with the release's `a`.
fn builtin_static_pose() -> &'static StaticPose {
    static POSE: OnceLock<StaticPose> = OnceLock::new();
    POSE.get_or_init(|| {
        let json = akhter_json::static_pose_json(&akhter_json::STANDING, akhter_json::RELEASE_A);
        StaticPose::from_json(json.as_bytes(), "built-in").expect("the built-in static pose loads")
    })
}

/// The built-in model's JSON: [`akhter_json::model_json`] with 45° bins.
fn builtin_model_json() -> &'static str {
    static JSON: OnceLock<String> = OnceLock::new();
    JSON.get_or_init(|| akhter_json::model_json(45.0))
}

/// The built-in model, with the built-in static pose.
fn builtin_model() -> &'static AkhterModel {
    static MODEL: OnceLock<AkhterModel> = OnceLock::new();
    MODEL.get_or_init(|| {
        AkhterModel::from_json(builtin_model_json().as_bytes(), "built-in", builtin_static_pose().clone())
            .expect("the built-in model loads")
    })
}

/// An Akhter error names the input, a line and column inside it, and is short and printable.
fn check_akhter_error(e: &AkhterError, data: &[u8]) {
    assert_eq!(e.file(), AKHTER_FILE, "{e}");
    if let AkhterError::Syntax { line, column, .. } = *e {
        let lines = data.iter().filter(|&&b| b == b'\n').count() + 1;
        assert!((1..=lines).contains(&line), "line {line} of {lines}: {e}");
        assert!((1..=data.len() + 1).contains(&column), "column {column} of {} bytes: {e}", data.len());
    }
    let text = e.to_string();
    assert!(text.starts_with(AKHTER_FILE), "{text}");
    assert!(
        text.len() <= MAX_MESSAGE,
        "a message of {} bytes: {}",
        text.len(),
        text.chars().take(200).collect::<String>()
    );
    assert!(!text.chars().any(char::is_control), "a control character in {text:?}");
}

/// Asks `model` about `poses`, the static pose, probe poses (the static pose turned, scaled,
/// with limbs moved, and degenerate ones) and probe directions, checking each answer against
/// the model's grid.
fn probe_akhter(model: &AkhterModel, poses: &[[DVec3; 17]]) {
    let (az, el) = (model.azimuth_bins(), model.elevation_bins());
    assert!(az >= 3 && el == (az - 1) / 2 + 1, "a grid of {az} × {el}");
    assert!(model.bin_deg() > 0.0 && (model.bin_deg() * (az - 1) as f64 - 360.0).abs() < 1e-6, "{}", model.bin_deg());
    let check = |v: &BoneVerdicts| {
        assert!(v.valid_count() <= Bone::JUDGED.len(), "{} valid bones", v.valid_count());
        for (bone, _) in v.iter() {
            if let Some(d) = v.direction(bone) {
                assert!((d.length() - 1.0).abs() < 1e-9, "{bone:?}: direction {d}");
            }
            if let Some(b) = v.bin(bone) {
                assert!(b.azimuth < az && b.elevation < el, "{bone:?}: bin {b:?} of {az} × {el}");
            }
        }
        let _ = (v.overall(), v.release_flags());
    };
    let rest = *model.static_pose().points();
    let mut probes: Vec<[DVec3; 17]> = poses.iter().take(64).copied().collect();
    probes.push(rest);
    for k in 0..12 {
        let t = k as f64 * 0.55;
        let turn = joint_limits::glam::DQuat::from_axis_angle(DVec3::new(t.sin(), 1.0, t.cos()).normalize(), t);
        let mut p = rest.map(|x| turn * x * (1.0 + t));
        // Swing one limb point about, so conditioned bones leave their rest bins.
        p[4 + k % 12] += DVec3::new(t.cos(), t.sin(), (2.0 * t).sin()) * 3.0;
        probes.push(p);
    }
    probes.push([DVec3::ZERO; 17]);
    let mut broken = rest;
    broken[3] = DVec3::NAN;
    broken[11] = DVec3::INFINITY;
    probes.push(broken);
    probes.push(rest.map(|x| x * 1e300));
    for pose in &probes {
        check(&model.is_valid_f64(pose));
    }
    check(&model.is_valid(&rest.map(|x| x.as_vec3())));
    let mut directions: Vec<DVec3> = (0..40)
        .map(|i| {
            let t = i as f64 * 0.37;
            DVec3::new(t.cos() * (2.0 * t).sin(), (3.0 * t).cos(), t.sin())
        })
        .collect();
    directions.extend([DVec3::X, -DVec3::X, DVec3::Y, -DVec3::Y, DVec3::Z, -DVec3::Z, DVec3::ZERO, DVec3::NAN]);
    for &d in &directions {
        if let Some(b) = model.bin(d) {
            assert!(b.azimuth < az && b.elevation < el, "direction {d}: bin {b:?} of {az} × {el}");
        }
    }
    for bone in Bone::ALL {
        for (i, &d) in directions.iter().enumerate() {
            let parent = directions[(i * 7 + 3) % directions.len()];
            let _ = model.direction_verdict(bone, Some(parent), d);
            let _ = model.child_frame_in_parent(bone, parent);
        }
        let _ = model.direction_verdict(bone, None, DVec3::Y);
        if let Some(fraction) = model.occupied_sphere_fraction(bone) {
            assert!((0.0..=1.0 + 1e-9).contains(&fraction), "{bone:?}: occupied fraction {fraction}");
        }
    }
}
