//! Limits bound to an engine's own skeleton: a re-axed copy of the Human3.6M skeleton (Z-up,
//! every bone frame turned at random, arms down in an A-pose at rest) with the motion's local
//! rotations re-expressed in its terms gets the verdicts of the original on real frames.

use joint_limits::glam::{Quat, Vec3};
use joint_limits::sampling::{rng, uniform_so3};
use joint_limits::{
    Composition, EngineBinding, EngineJoint, EngineSkeleton, Judge, LimitSet, Motion, PoseVerdict, Skeleton, SwingTwist,
};
use joint_limits_tests::shared_data;
use std::f32::consts::{FRAC_PI_2, PI};

/// The re-axed skeleton and each joint's frame turn `X_j`.
fn re_axed(world: Quat, seed: u64) -> (EngineSkeleton, Vec<Quat>) {
    let s = Skeleton::h36m();
    let mut rng = rng(seed);
    let x: Vec<Quat> = (0..s.len()).map(|_| uniform_so3(&mut rng).to_quat(Composition::Intrinsic)).collect();
    // The A-pose in the reference's terms: swings only, in each joint's frame.
    let swing = |name: &str| match name {
        "LeftShoulder" => (0.0, 100.0),
        "RightShoulder" => (0.0, -100.0),
        "LeftArm" => (15.0, 50.0),
        "RightArm" => (15.0, -50.0),
        _ => (0.0, 0.0),
    };
    let mut g = vec![Quat::IDENTITY; s.len()];
    for (k, joint) in s.joints().iter().enumerate() {
        let (a, b) = swing(&joint.name);
        let rest = SwingTwist::from_degrees(a, b, 0.0).to_quat_in_frame(s.joint_frame(k), Composition::Intrinsic);
        g[k] = joint.parent.map_or(Quat::IDENTITY, |p| g[p]) * rest;
    }
    let b: Vec<Quat> = (0..s.len()).map(|k| (world * g[k] * x[k]).normalize()).collect();
    let joints = s
        .joints()
        .iter()
        .enumerate()
        .map(|(k, joint)| EngineJoint {
            name: joint.name.clone(),
            parent: joint.parent,
            offset: joint.parent.map_or(Vec3::ZERO, |p| x[p].conjugate() * joint.offset),
            rest: joint.parent.map_or(b[k], |p| b[p].conjugate() * b[k]),
            end: None,
        })
        .collect();
    (EngineSkeleton::new(joints).unwrap(), x)
}

#[test]
fn a_re_axed_a_pose_z_up_skeleton_judges_real_frames_as_the_original() {
    let Some(dir) = shared_data("h36m/S8") else { return };
    let set = LimitSet::from_bytes(
        "shipped h36m/paper",
        joint_limits::shipped::get("h36m/paper").unwrap().files().iter().copied(),
    )
    .unwrap();
    let s = Skeleton::h36m();
    let world = Quat::from_rotation_x(FRAC_PI_2);
    let (engine, x) = re_axed(world, 11);
    let binding = EngineBinding::new(&set, &s, &engine, world).unwrap();
    let bound = set.bind(&s).unwrap();
    let (mut scratch, mut a, mut b) = (Vec::new(), PoseVerdict::default(), PoseVerdict::default());
    let (mut judged, mut skipped, mut invalid) = (0u64, 0u64, 0u64);
    for file in ["walking_1.txt.gz", "sittingdown_1.txt.gz", "phoning_1.txt.gz"] {
        let motion = Motion::read(&dir.join(file), None).unwrap();
        for frame in &motion.frames {
            let q = &frame.rotations;
            // The frame as the engine holds it: e_j = X_p⁻¹·q_j·X_j.
            let e: Vec<Quat> = s
                .joints()
                .iter()
                .enumerate()
                .map(|(k, j)| j.parent.map_or(world * q[k] * x[k], |p| x[p].conjugate() * q[k] * x[k]))
                .collect();
            binding.judge_into(&e, Judge::Discriminator, &mut scratch, &mut a);
            bound.judge_into(q, Judge::Discriminator, &mut b);
            for (va, vb) in a.joints().iter().zip(b.joints()) {
                let st = vb.st.unwrap();
                // One rotation, two parameter values: a swing of π (twist undefined) and a twist
                // of ±π; rounding picks the side.
                if st.swing_angle() > PI - 0.02 || st.tau.abs() > PI - 1e-3 {
                    skipped += 1;
                    continue;
                }
                judged += 1;
                invalid += u64::from(!vb.is_valid());
                let (pa, pb) = (va.probability.unwrap(), vb.probability.unwrap());
                assert!((pa - pb).abs() < 1e-3, "{file}: joint {}: {pa} vs {pb}", va.joint);
                if (pb - 0.5).abs() > 1e-3 {
                    assert_eq!(va.is_valid(), vb.is_valid());
                }
                assert_eq!(va.map_valid, vb.map_valid, "{file}: joint {} {st:?}", va.joint);
            }
        }
    }
    eprintln!("{judged} joint verdicts agree ({invalid} invalid); {skipped} at a swing of π or a twist of ±π skipped");
    assert!(judged > 100_000 && skipped * 100 < judged, "{judged} judged, {skipped} skipped");
}
