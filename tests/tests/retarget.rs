//! The retargeting between the Human3.6M and CMU exp-map skeletons on real data: the hinge axes
//! and the mean clavicles it is built on are the data's, and the CMU limits accept Human3.6M
//! poses once they are retargeted.

use joint_limits::glam::{Quat, Vec4};
use joint_limits::{Frame, H36M_MEAN_CLAVICLES, KnownSkeleton, MotionReader, motion_files};
use joint_limits_tests::shared_data;
use std::path::Path;

/// Every `step`-th frame's local rotations of `joints`, over the mocap files under `dir`.
fn rotations(dir: &Path, joints: &[&str], step: usize) -> Vec<Vec<Quat>> {
    let mut out = vec![Vec::new(); joints.len()];
    let mut frame = Frame::default();
    for path in motion_files(dir).unwrap().files {
        let mut r = MotionReader::open(&path, None).unwrap();
        let index: Vec<usize> = joints.iter().map(|n| r.skeleton().index_of(n).unwrap()).collect();
        let mut k = 0;
        while r.next_frame(&mut frame).unwrap() {
            if k % step == 0 {
                for (o, &j) in out.iter_mut().zip(&index) {
                    o.push(frame.rotations[j]);
                }
            }
            k += 1;
        }
    }
    out
}

#[test]
fn knees_and_elbows_turn_about_the_hinge_axes_flexing_positive() {
    let hinges = ["LeftLeg", "RightLeg", "LeftForeArm", "RightForeArm"];
    for (skeleton, sub) in [(KnownSkeleton::H36m, "h36m/S1"), (KnownSkeleton::CmuExpmap, "cmu/expmap/train")] {
        let Some(dir) = shared_data(sub) else { return };
        for (name, qs) in hinges.iter().zip(rotations(&dir, &hinges, 3)) {
            let axis = skeleton.hinge_axis(name).unwrap();
            let (mut off_axis, mut signed) = (0f32, Vec::new());
            for q in qs {
                let q = if q.w < 0.0 { -q } else { q };
                // The rotation's part about any axis but the hinge.
                off_axis = off_axis.max(q.xyz().cross(axis).length());
                signed.push(2.0 * q.xyz().dot(axis).atan2(q.w));
            }
            signed.sort_by(f32::total_cmp);
            let median = signed[signed.len() / 2].to_degrees();
            eprintln!("{skeleton} {name}: off the hinge ≤ {off_axis:.1e}, median flexion {median:.1}°");
            assert!(off_axis < 1e-4, "{skeleton} {name} turns about its hinge only");
            assert!(median > 10.0, "{skeleton} {name}: flexion is positive about the hinge axis");
        }
    }
}

#[test]
fn h36m_mean_clavicles_are_the_data_s() {
    let Some(dir) = shared_data("h36m") else { return };
    let qs = rotations(&dir, &["LeftShoulder", "RightShoulder"], 1);
    for (side, (qs, expected)) in qs.iter().zip(H36M_MEAN_CLAVICLES).enumerate() {
        // The documented estimate: from w ≥ 0, each frame in the previous estimate's hemisphere.
        let mut mean = Quat::IDENTITY;
        for _ in 0..4 {
            let sum: Vec4 = qs.iter().map(|&q| Vec4::from(if q.dot(mean) < 0.0 { -q } else { q })).sum();
            mean = Quat::from_vec4(sum).normalize();
        }
        let d = mean.inverse() * Quat::from_array(expected);
        let degrees = (2.0 * d.xyz().length().atan2(d.w.abs())).to_degrees();
        eprintln!("clavicle {side}: {:?}, {degrees:.4}° from the constant, {} frames", mean.to_array(), qs.len());
        assert!(degrees < 0.01, "clavicle {side}: {degrees}°");
    }
}
