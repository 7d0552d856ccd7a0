//! The readers and the conventions on real data: every H36M file loads, forward kinematics
//! puts limbs where they belong, and the CMU BVH loads with its joints and frames.

use joint_limits::glam::Vec3;
use joint_limits::motion_files;
use joint_limits::{Format, Frame, Motion, MotionReader, Skeleton};
use joint_limits_tests::shared_data;
use std::time::Instant;

#[test]
fn all_h36m_files_load() {
    let Some(dir) = shared_data("h36m") else { return };
    let files = motion_files(&dir).unwrap().files;
    assert_eq!(files.len(), 134, "the shared Human3.6M set has 134 files");
    let start = Instant::now();
    let (mut frames, mut bytes) = (0usize, 0u64);
    for f in &files {
        bytes += std::fs::metadata(f).unwrap().len();
        let mut r = MotionReader::open(f, None).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(r.skeleton().len(), 32);
        assert_eq!(r.frame_rate(), 50.0);
        let mut frame = Frame::default();
        while r.next_frame(&mut frame).unwrap_or_else(|e| panic!("{e}")) {
            frames += 1;
        }
    }
    eprintln!(
        "read {} files, {frames} frames, {:.1} MB gzip in {:.2} s",
        files.len(),
        bytes as f64 / 1e6,
        start.elapsed().as_secs_f64()
    );
    assert_eq!(frames, 312_069, "the shared Human3.6M set has 312,069 frames");
}

/// Each shared format is detected as itself and says so: provenance names the data set by it.
#[test]
fn every_shared_format_reads_as_its_format() {
    let Some(dir) = shared_data("") else { return };
    for (file, format) in [
        ("h36m/S1/walking_1.txt.gz", Format::H36mExpmap),
        ("cmu/expmap/train/walking/walking_1.txt.gz", Format::CmuExpmap),
        ("cmu/bvh/131_01.bvh", Format::Bvh),
        ("cmu/asf_amc/charleston1.amc", Format::AsfAmc),
    ] {
        let r = MotionReader::open(&dir.join(file), None).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(r.format(), format, "{file}");
        let forced = MotionReader::open(&dir.join(file), Some(format)).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(forced.format(), format, "{file}, its format given");
    }
}

#[test]
fn forward_kinematics_of_a_walking_frame() {
    let Some(dir) = shared_data("h36m") else { return };
    let m = Motion::read(&dir.join("S1/walking_1.txt.gz"), None).unwrap();
    let s = &m.skeleton;
    let idx = |n: &str| s.index_of(n).unwrap();
    for frame in [0, m.frames.len() / 2, m.frames.len() - 1] {
        let p = s.forward_kinematics(Vec3::ZERO, &m.frames[frame].rotations);
        let hips = p[idx("Hips")];
        assert!(p[idx("Head")].y > hips.y + 300.0, "head above hips");
        for foot in ["RightFoot", "LeftFoot", "RightToeBase", "LeftToeBase"] {
            assert!(p[idx(foot)].y < hips.y - 500.0, "{foot} below hips");
        }
        // The right hand lies on the same side of the body as RightUpLeg: this holds with
        // exp(−r), the convention of the exp-map reader, not with exp(r).
        let right = (p[idx("RightUpLeg")] - hips).normalize();
        assert!((p[idx("RightHand")] - hips).dot(right) > 0.0, "frame {frame}: right hand on the right");
        assert!((p[idx("LeftHand")] - hips).dot(right) < 0.0, "frame {frame}: left hand on the left");
        for (j, joint) in s.joints().iter().enumerate().skip(1) {
            let len = (p[j] - p[joint.parent.unwrap()]).length();
            assert!((len - joint.offset.length()).abs() < 1e-2 * joint.offset.length().max(1.0), "{}", joint.name);
        }
    }
}

#[test]
fn exp_of_r_would_put_the_right_hand_on_the_left() {
    // The same convention check the other way: inverting every local rotation (exp(r)
    // instead of exp(−r)) moves the right hand to the left side in a walking frame.
    let Some(dir) = shared_data("h36m") else { return };
    let m = Motion::read(&dir.join("S1/walking_1.txt.gz"), None).unwrap();
    let s = &m.skeleton;
    let idx = |n: &str| s.index_of(n).unwrap();
    let flipped: Vec<_> = m.frames[0].rotations.iter().map(|q| q.inverse()).collect();
    let p = s.forward_kinematics(Vec3::ZERO, &flipped);
    let right = (p[idx("RightUpLeg")] - p[0]).normalize();
    assert!((p[idx("RightHand")] - p[0]).dot(right) < 0.0);
}

#[test]
fn cmu_bvh_loads() {
    let Some(dir) = shared_data("cmu/bvh") else { return };
    let m = Motion::read(&dir.join("131_01.bvh"), None).unwrap();
    assert_eq!(m.skeleton.len(), 31);
    assert_eq!(m.frames.len(), 994);
    assert!((m.frame_rate - 120.0).abs() < 0.01);
    assert_eq!(m.skeleton.joints()[0].name, "Hips");
    let p = m.skeleton.forward_kinematics(m.frames[0].root_position, &m.frames[0].rotations);
    let s = &m.skeleton;
    assert!(p[s.index_of("Head").unwrap()].y > p[0].y, "head above hips, y up");
    assert!(p[s.index_of("LeftToe").unwrap()].y < p[0].y);
    // Forcing a wrong format is a clear error, not a panic.
    let e = Motion::read(&dir.join("131_01.bvh"), Some(Format::H36mExpmap)).unwrap_err();
    assert!(e.to_string().contains("131_01.bvh:1:"), "{e}");
}

#[test]
fn cmu_expmap_detected_by_column_count() {
    let Some(dir) = shared_data("cmu/expmap/test/walking") else { return };
    let files = motion_files(&dir).unwrap().files;
    assert!(!files.is_empty());
    let m = Motion::read(&files[0], None).unwrap();
    assert_eq!(m.skeleton, Skeleton::cmu_expmap());
    assert!(!m.frames.is_empty());
}
