//! The release's model on the release's testing set, on hand-made poses and on Human3.6M
//! frames through the point mapping. Needs the shared data (`JOINT_LIMITS_DATA`).

mod common;

use joint_limits::glam::{DQuat, DVec3, Vec3};
use joint_limits::{Motion, Skeleton};
use joint_limits_akhter::{
    AkhterModel, Bone, BoneVerdict, H36mMapping, InvalidReason, Point, PoseVerdict, TorsoFrame, torso_frame,
};

/// Valid judged bones per bone (release order) over `poses`, and the number of poses.
fn valid_per_bone(model: &AkhterModel, poses: &[[DVec3; 17]]) -> [usize; 16] {
    let mut valid = [0; 16];
    for p in poses {
        let v = model.is_valid_f64(p);
        for bone in Bone::JUDGED {
            valid[bone as usize] += usize::from(v.verdict(bone).is_valid());
        }
    }
    valid
}

fn fraction(valid: &[usize; 16], poses: usize) -> f64 {
    valid.iter().sum::<usize>() as f64 / (poses * Bone::JUDGED.len()) as f64
}

fn mirrored(p: &[DVec3; 17]) -> [DVec3; 17] {
    p.map(|x| DVec3::new(x.x, x.y, -x.z))
}

#[test]
fn testing_set_is_about_98_percent_valid() {
    let (Some(model), Some(ts)) = (common::model(), common::testing_set()) else { return };
    let poses = ts.poses();
    assert_eq!(poses.len(), 1000);
    let valid = valid_per_bone(model, poses);
    let f = fraction(&valid, poses.len());
    let mut flags = 0;
    for p in poses {
        let v = model.is_valid_f64(p);
        let release = v.release_flags().expect("every testing pose is judged");
        flags += release.iter().filter(|&&x| x).count();
    }
    let flags_fraction = flags as f64 / (16 * poses.len()) as f64;
    println!(
        "testing set: {:.2} % of the 11 judged bones valid ({} of {}); release flags (16 a pose, torso true): {:.2} %",
        100.0 * f,
        valid.iter().sum::<usize>(),
        11 * poses.len(),
        100.0 * flags_fraction
    );
    for bone in Bone::JUDGED {
        println!(
            "  {:>2} {:<16} {:>7} {:5.1} %",
            bone.number(),
            bone.name(),
            bone.release_label(),
            100.0 * valid[bone as usize] as f64 / poses.len() as f64
        );
        assert!(valid[bone as usize] * 5 >= poses.len() * 4, "{} below 80 %", bone.name());
    }
    assert!((0.97..=0.99).contains(&f), "the release reports about 98 %, measured {f}");
}

#[test]
fn mirrored_testing_set_is_mostly_invalid() {
    // The method is not mirror-symmetric: a mirror image swaps front and back in every frame.
    // This pins the chirality (points 3–5 and 10–13 are the subject's left).
    let (Some(model), Some(ts)) = (common::model(), common::testing_set()) else { return };
    let poses: Vec<_> = ts.poses().iter().map(mirrored).collect();
    let f = fraction(&valid_per_bone(model, &poses), poses.len());
    println!("mirrored testing set: {:.2} % valid", 100.0 * f);
    assert!(f < 0.7, "{f}");
}

#[test]
fn verdicts_ignore_rotation_translation_and_scale() {
    let (Some(model), Some(ts)) = (common::model(), common::testing_set()) else { return };
    let q = DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), 1.1);
    // Moved, and scaled to sizes whose squared lengths underflow or overflow f64.
    let moves: [(&str, &dyn Fn(DVec3) -> DVec3); 3] = [
        ("rotated, scaled, shifted", &|x| q * x * 37.5 + DVec3::new(1e3, -2e2, 5.0)),
        ("scaled by 1e-170", &|x| x * 1e-170),
        ("scaled by 1e170", &|x| x * 1e170),
    ];
    for (what, moved) in moves {
        let (mut same, mut total) = (0, 0);
        for p in ts.poses() {
            let (a, b) = (model.is_valid_f64(p), model.is_valid_f64(&p.map(moved)));
            for bone in Bone::JUDGED {
                same += usize::from(a.verdict(bone) == b.verdict(bone));
                total += 1;
            }
        }
        println!("{what} testing set: {same} of {total} verdicts unchanged");
        // Only a direction within rounding of a bin edge may change bin.
        assert!(total - same <= total / 1000, "{what}: {} verdicts changed", total - same);
    }
}

#[test]
fn direction_queries_agree_with_is_valid() {
    let (Some(model), Some(ts)) = (common::model(), common::testing_set()) else { return };
    let (mut agree, mut total) = (0, 0);
    for p in ts.poses() {
        let v = model.is_valid_f64(p);
        for bone in Bone::JUDGED {
            let parent = bone.parent().and_then(|b| v.direction(b));
            let d = v.direction(bone).expect("judged");
            agree += usize::from(model.direction_verdict(bone, parent, d) == v.verdict(bone));
            total += 1;
            // The bone's frame seen from its parent's frame is the one the pose used.
            if let (Some(parent_bone), Some(pd)) = (bone.parent(), parent)
                && let Some(c) = model.child_frame_in_parent(bone, pd)
            {
                let global = joint_limits_akhter::bone_vectors(p)[bone as usize];
                let in_parent = v.frame(parent_bone).unwrap().transpose() * global;
                let local = (c.transpose() * in_parent).normalize();
                assert!((local - d).length() < 1e-9, "{}: {local} vs {d}", bone.name());
            }
        }
    }
    // Unit-length inputs can fall on the other side of a bin edge than the raw vectors by
    // rounding only.
    assert!(total - agree <= total / 1000, "{} of {total} differ", total - agree);
}

#[test]
fn occupied_fraction_matches_a_sweep_of_directions() {
    let Some(model) = common::model() else { return };
    // A Fibonacci sphere: near-uniform directions, deterministic.
    let n = 20_000;
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    for bone in [Bone::LeftUpperArm, Bone::RightUpperArm, Bone::Head, Bone::LeftThigh, Bone::RightThigh] {
        let hits = (0..n)
            .filter(|&i| {
                let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
                let r = (1.0 - z * z).sqrt();
                let d = DVec3::new(r * (golden * i as f64).cos(), r * (golden * i as f64).sin(), z);
                model.direction_verdict(bone, None, d).is_valid()
            })
            .count();
        let swept = hits as f64 / n as f64;
        let area = model.occupied_sphere_fraction(bone).unwrap();
        println!(
            "{}: occupancy covers {:.1} % of the sphere (sweep {:.1} %)",
            bone.name(),
            100.0 * area,
            100.0 * swept
        );
        assert!((swept - area).abs() < 0.01, "{}: {swept} vs {area}", bone.name());
        assert!(area > 0.05 && area < 0.95);
    }
}

/// Rotates the points `chain` of `pose` about `pivot` by `deg` degrees about `axis`.
fn rotate(pose: &mut [DVec3; 17], pivot: Point, chain: &[Point], axis: DVec3, deg: f64) {
    let q = DQuat::from_axis_angle(axis.normalize(), deg.to_radians());
    let j = pose[pivot as usize];
    for &p in chain {
        pose[p as usize] = j + q * (pose[p as usize] - j);
    }
}

// The release's frame: y up, the subject facing −x, its left along +z. A rotation about +z
// by a positive angle turns a downward limb backwards (+x).
const LATERAL: DVec3 = DVec3::Z;

#[test]
fn static_pose_is_valid() {
    let Some(model) = common::model() else { return };
    let v = model.is_valid_f64(model.static_pose().points());
    assert_eq!(v.overall(), PoseVerdict::Valid);
    assert_eq!(v.valid_count(), 11);
    // The release's axes: the shoulder frame's u is the subject's left (+z), w backwards (+x).
    let f = torso_frame(model.static_pose().points(), TorsoFrame::Shoulders).unwrap();
    assert!(f.x_axis.z > 0.95 && f.y_axis.y < -0.95 && f.z_axis.x > 0.95, "{f}");
}

#[test]
fn knees_and_elbows_bent_backwards_are_invalid() {
    let Some(model) = common::model() else { return };
    let s = *model.static_pose().points();
    // Knees: the shin swung 75° forward of its rest direction, bending the knee the wrong way.
    for (knee, below, shin) in [
        (Point::LeftKnee, [Point::LeftAnkle, Point::LeftToes], Bone::LeftShin),
        (Point::RightKnee, [Point::RightAnkle, Point::RightToes], Bone::RightShin),
    ] {
        let mut p = s;
        rotate(&mut p, knee, &below, LATERAL, -75.0);
        let v = model.is_valid_f64(&p);
        assert!(v.verdict(shin).is_invalid(), "{}: {:?}", shin.name(), v.verdict(shin));
        assert_eq!(v.overall(), PoseVerdict::Invalid);
        // The same knee bent the right way (the shin swung backwards) is valid.
        let mut p = s;
        rotate(&mut p, knee, &below, LATERAL, 60.0);
        assert_eq!(model.is_valid_f64(&p).verdict(shin), BoneVerdict::Valid, "{} flexed", shin.name());
    }
    // Elbows, with the upper arm abducted 20° (the release's data hold few left arms bent at
    // the elbow while hanging against the body: there even a 40° flexion leaves the box).
    for (shoulder, elbow, wrist, forearm, out) in [
        (Point::LeftShoulder, Point::LeftElbow, Point::LeftWrist, Bone::LeftForearm, -20.0),
        (Point::RightShoulder, Point::RightElbow, Point::RightWrist, Bone::RightForearm, 20.0),
    ] {
        let mut abducted = s;
        rotate(&mut abducted, shoulder, &[elbow, wrist], DVec3::X, out);
        assert_eq!(model.is_valid_f64(&abducted).overall(), PoseVerdict::Valid);
        // The forearm swung 80° backwards, bending the elbow the wrong way.
        let mut p = abducted;
        rotate(&mut p, elbow, &[wrist], LATERAL, 80.0);
        let v = model.is_valid_f64(&p);
        assert!(v.verdict(forearm).is_invalid(), "{}: {:?}", forearm.name(), v.verdict(forearm));
        // Flexed 60° forward: valid.
        let mut p = abducted;
        rotate(&mut p, elbow, &[wrist], LATERAL, -60.0);
        assert_eq!(model.is_valid_f64(&p).verdict(forearm), BoneVerdict::Valid, "{} flexed", forearm.name());
    }
}

#[test]
fn a_leg_raised_past_the_head_is_invalid() {
    let Some(model) = common::model() else { return };
    let s = *model.static_pose().points();
    for (hip, below, thigh) in [
        (Point::LeftHip, [Point::LeftKnee, Point::LeftAnkle, Point::LeftToes], Bone::LeftThigh),
        (Point::RightHip, [Point::RightKnee, Point::RightAnkle, Point::RightToes], Bone::RightThigh),
    ] {
        // Raised forward to horizontal: valid (sitting, kicking).
        let mut p = s;
        rotate(&mut p, hip, &below, LATERAL, -90.0);
        assert_eq!(model.is_valid_f64(&p).verdict(thigh), BoneVerdict::Valid, "{} forward", thigh.name());
        // Raised forward over the top, 30° past the vertical behind the head.
        let mut p = s;
        rotate(&mut p, hip, &below, LATERAL, -210.0);
        let v = model.is_valid_f64(&p);
        assert_eq!(v.verdict(thigh), BoneVerdict::Invalid(InvalidReason::OutsideOccupancy), "{}", thigh.name());
        assert_eq!(v.overall(), PoseVerdict::Invalid);
    }
}

/// Global joint positions of every `step`-th frame of an H36M file.
fn h36m_frames(path: &std::path::Path, step: usize) -> Vec<Vec<Vec3>> {
    let motion = Motion::read(path, None).expect("H36M file reads");
    motion.frames.iter().step_by(step).map(|f| motion.skeleton.forward_kinematics(Vec3::ZERO, &f.rotations)).collect()
}

#[test]
fn h36m_frames_through_the_mapping_are_mostly_valid() {
    let (Some(model), Some(dir)) = (common::model(), common::shared_data("h36m/S8")) else { return };
    let mapping = H36mMapping::new(&Skeleton::h36m()).unwrap();
    let mut poses = Vec::new();
    for take in ["walking_1", "sitting_1", "directions_1", "eating_1"] {
        for positions in h36m_frames(&dir.join(format!("{take}.txt.gz")), 20) {
            poses.push(mapping.pose(&positions).unwrap());
        }
    }
    let valid = valid_per_bone(model, &poses);
    let f = fraction(&valid, poses.len());
    let m = fraction(&valid_per_bone(model, &poses.iter().map(mirrored).collect::<Vec<_>>()), poses.len());
    println!(
        "H36M S8 (walking, sitting, directions, eating; every 20th frame, {} poses): {:.2} % valid, mirrored {:.2} %",
        poses.len(),
        100.0 * f,
        100.0 * m
    );
    for bone in Bone::JUDGED {
        println!("  {:<16} {:5.1} %", bone.name(), 100.0 * valid[bone as usize] as f64 / poses.len() as f64);
    }
    assert!(f > 0.9, "{f}");
    assert!(m < 0.7, "{m}");
    // Single and double precision agree on these poses.
    let single = poses[0].map(|x| x.as_vec3());
    assert_eq!(model.is_valid(&single).overall(), model.is_valid_f64(&poses[0]).overall());
}
