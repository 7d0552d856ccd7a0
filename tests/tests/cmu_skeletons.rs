//! The three CMU skeletons in the shared data, side by side: the exp-map skeleton (38 joints,
//! no names), the ASF (root and 30 bones) and the BVH of subject 131 (31 joints). The table
//! below proposes names for the exp-map joints; the tests hold the evidence: the same tree
//! once end sites count as joints, the same rest directions as the ASF except where the
//! exp-map skeleton has zero-length segments, and which joints move in the exp-map data.

use joint_limits::AsfChannel;
use joint_limits::AsfSkeleton;
use joint_limits::glam::{EulerRot, Vec3};
use joint_limits::motion_files;
use joint_limits::{Frame, Motion, MotionReader, Skeleton};
use joint_limits_tests::shared_data;

/// Proposed names of the CMU exp-map joints `joint00` … `joint37` (cgspeed BVH names; end
/// sites named after their joint), with the ASF bone and the BVH-131 joint each stands for.
/// An exp-map joint sits at the start of its ASF bone; `-` marks an end site (a bone's tip).
const CMU_EXPMAP_NAMES: [(&str, &str, &str); 38] = [
    ("Hips", "root", "Hips"),
    ("LHipJoint", "lhipjoint", "LHipJoint"),
    ("LeftUpLeg", "lfemur", "LeftHip"),
    ("LeftLeg", "ltibia", "LeftKnee"),
    ("LeftFoot", "lfoot", "LeftAnkle"),
    ("LeftToeBase", "ltoes", "LeftToe"),
    ("LeftToeBase_End", "-", "-"),
    ("RHipJoint", "rhipjoint", "RHipJoint"),
    ("RightUpLeg", "rfemur", "RightHip"),
    ("RightLeg", "rtibia", "RightKnee"),
    ("RightFoot", "rfoot", "RightAnkle"),
    ("RightToeBase", "rtoes", "RightToe"),
    ("RightToeBase_End", "-", "-"),
    ("LowerBack", "lowerback", "lowerback"),
    ("Spine", "upperback", "Chest"),
    ("Spine1", "thorax", "Chest2"),
    ("Neck", "lowerneck", "lowerneck"),
    ("Neck1", "upperneck", "Neck"),
    ("Head", "head", "Head"),
    ("Head_End", "-", "-"),
    ("LeftShoulder", "lclavicle", "LeftCollar"),
    ("LeftArm", "lhumerus", "LeftShoulder"),
    ("LeftForeArm", "lradius", "LeftElbow"),
    ("LeftHand", "lwrist", "LeftWrist"),
    ("LeftFingerBase", "lhand", "lhand"),
    ("LeftHandIndex1", "lfingers", "LFingers"),
    ("LeftHandIndex1_End", "-", "-"),
    ("LThumb", "lthumb", "LThumb"),
    ("LThumb_End", "-", "-"),
    ("RightShoulder", "rclavicle", "RightCollar"),
    ("RightArm", "rhumerus", "RightShoulder"),
    ("RightForeArm", "rradius", "RightElbow"),
    ("RightHand", "rwrist", "RightWrist"),
    ("RightFingerBase", "rhand", "rhand"),
    ("RightHandIndex1", "rfingers", "RFingers"),
    ("RightHandIndex1_End", "-", "-"),
    ("RThumb", "rthumb", "RThumb"),
    ("RThumb_End", "-", "-"),
];

/// A skeleton with each end site appended as a joint right after its joint (where the
/// exp-map skeleton has them): `(name, parent, offset)`; end sites are called `-`.
fn with_end_sites(s: &Skeleton) -> Vec<(String, Option<usize>, Vec3)> {
    let mut out = Vec::new();
    let mut index = vec![0; s.len()];
    for (j, joint) in s.joints().iter().enumerate() {
        index[j] = out.len();
        out.push((joint.name.clone(), joint.parent.map(|p| index[p]), joint.offset));
        if let Some(e) = joint.end_site {
            out.push(("-".to_owned(), Some(index[j]), e));
        }
    }
    out
}

fn angle_deg(a: Vec3, b: Vec3) -> f32 {
    a.normalize().dot(b.normalize()).clamp(-1.0, 1.0).acos().to_degrees()
}

#[test]
fn the_three_cmu_skeletons_share_one_tree() {
    let (Some(asf_dir), Some(bvh_dir)) = (shared_data("cmu/asf_amc"), shared_data("cmu/bvh")) else { return };
    let expmap = Skeleton::cmu_expmap();
    let asf = with_end_sites(AsfSkeleton::from_file(&asf_dir.join("zombie.asf")).unwrap().skeleton());
    let bvh = with_end_sites(&Motion::read(&bvh_dir.join("131_01.bvh"), None).unwrap().skeleton);
    assert_eq!((expmap.len(), asf.len(), bvh.len()), (38, 38, 38));
    for (i, (&(_, asf_name, bvh_name), e)) in CMU_EXPMAP_NAMES.iter().zip(expmap.joints()).enumerate() {
        assert_eq!(asf[i].0, asf_name, "joint{i:02}");
        assert_eq!(bvh[i].0, bvh_name, "joint{i:02}");
        assert_eq!((asf[i].1, bvh[i].1), (e.parent, e.parent), "joint{i:02}: one parent in all three");
    }
}

#[test]
fn exp_map_rest_directions_are_the_asf_ones() {
    let (Some(asf_dir), Some(bvh_dir)) = (shared_data("cmu/asf_amc"), shared_data("cmu/bvh")) else { return };
    let expmap = Skeleton::cmu_expmap();
    let bvh = with_end_sites(&Motion::read(&bvh_dir.join("131_01.bvh"), None).unwrap().skeleton);
    let asfs: Vec<_> = ["backflip", "charleston", "lambada", "pirouette", "zombie"]
        .map(|n| with_end_sites(AsfSkeleton::from_file(&asf_dir.join(format!("{n}.asf"))).unwrap().skeleton()))
        .into();
    let mut zero_in_expmap = Vec::new();
    for (i, e) in expmap.joints().iter().enumerate().skip(1) {
        let name = CMU_EXPMAP_NAMES[i].0;
        if e.offset == Vec3::ZERO {
            // Zero here; in the ASF zero too (the root's children) or the thorax's or the
            // wrist's segment, which the exp-map skeleton (like the BVH) shrinks to nothing.
            let asf_zero = asfs.iter().all(|a| a[i].2 == Vec3::ZERO);
            assert_eq!(asf_zero, ["LHipJoint", "RHipJoint", "LowerBack"].contains(&name), "{name}");
            zero_in_expmap.push(name);
            continue;
        }
        let to_asf = asfs.iter().map(|a| angle_deg(e.offset, a[i].2)).fold(0.0, f32::max);
        let to_bvh = angle_deg(e.offset, bvh[i].2);
        let ratio = e.offset.length() / asfs[4][i].2.length();
        eprintln!(
            "joint{i:02} {name:20} offset {:>24} to ASF ≤ {to_asf:6.2}°, to BVH {to_bvh:6.2}°, length / zombie ASF {ratio:.3}",
            format!("{:.3}", e.offset)
        );
        // The ASF subjects differ in hip, toe, spine, neck and shoulder directions by up to
        // 20°; the fixed directions (shins, feet, arms, hands) agree exactly.
        assert!(to_asf < 20.0, "{name}: {to_asf}°");
        let arm = (21..29).contains(&i) || (30..38).contains(&i);
        if arm && !["LeftArm", "RightArm"].contains(&name) {
            assert!(to_asf < 0.1, "{name}: along the ASF's T-pose arm");
            assert!(to_bvh > 45.0, "{name}: the BVH's arms hang down instead");
        } else {
            assert!(to_bvh < 15.0, "{name}: {to_bvh}°");
        }
    }
    eprintln!("zero offsets in the exp-map skeleton: {zero_in_expmap:?}");
}

/// Exp-map joints that never move in the data: the hip joints and clavicles (the CMU AMC
/// files hold them at 0, up to 2.4e-13°) and the end sites.
const STILL: [usize; 11] = [1, 6, 7, 12, 19, 20, 26, 28, 29, 35, 37];

#[test]
fn exp_map_joints_move_with_the_asf_dof() {
    let (Some(asf_dir), Some(train)) = (shared_data("cmu/asf_amc"), shared_data("cmu/expmap/train")) else { return };
    let asf = AsfSkeleton::from_file(&asf_dir.join("zombie.asf")).unwrap();
    let n = CMU_EXPMAP_NAMES.len();
    // Per joint, in the ASF bone's axes (M = C⁻¹·q·C): the largest rotation angle, the largest
    // fixed-axis Euler angle about x, y and z, and for one-channel bones the largest rotation
    // off the channel's axis (|vector part × axis|).
    let mut max_angle = vec![0f32; n];
    // The first non-zero angle of each joint, and how many frames hold another non-zero one.
    let mut first = vec![0f32; n];
    let mut varies = vec![0usize; n];
    let mut max_euler = vec![[0f32; 3]; n];
    let mut off_axis = vec![0f32; n];
    let (mut frames, mut files) = (0usize, 0usize);
    let mut f = Frame::default();
    for path in motion_files(&train).unwrap().files {
        files += 1;
        let mut r = MotionReader::open(&path, None).unwrap();
        while r.next_frame(&mut f).unwrap() {
            frames += 1;
            for (i, q) in f.rotations.iter().enumerate().skip(1) {
                let q = if q.w < 0.0 { -*q } else { *q };
                max_angle[i] = max_angle[i].max(q.to_axis_angle().1);
                let angle = q.to_axis_angle().1;
                if first[i] == 0.0 {
                    first[i] = angle;
                } else if angle > 1e-6 && (angle - first[i]).abs() > 1e-4 {
                    varies[i] += 1;
                }
                let Some(j) = asf.skeleton().index_of(CMU_EXPMAP_NAMES[i].1) else { continue };
                let a = &asf.joints()[j];
                let m = a.axis.inverse() * q * a.axis;
                let (x, y, z) = m.to_euler(EulerRot::XYZEx);
                for (e, v) in max_euler[i].iter_mut().zip([x, y, z]) {
                    *e = e.max(v.abs());
                }
                if let [c] = a.channels.as_slice() {
                    off_axis[i] = off_axis[i].max(m.xyz().cross(c.rotation_axis().unwrap()).length());
                }
            }
        }
    }
    eprintln!("{files} files, {frames} frames of cmu/expmap/train");
    let mut three = Vec::new();
    for i in 1..n {
        let (name, bone, _) = CMU_EXPMAP_NAMES[i];
        let channels: Vec<AsfChannel> =
            asf.skeleton().index_of(bone).map(|j| asf.joints()[j].channels.clone()).unwrap_or_default();
        let e = max_euler[i].map(f32::to_degrees);
        eprintln!(
            "joint{i:02} {name:20} {bone:10} dof {:9} max {:7.2}°, {:5} frames ≠ the first, about x y z ≤ {:7.3} {:7.3} {:7.3}°, off axis {:.1e}",
            channels.iter().map(|c| c.name()).collect::<Vec<_>>().join(" "),
            max_angle[i].to_degrees(),
            varies[i],
            e[0],
            e[1],
            e[2],
            off_axis[i]
        );
        if STILL.contains(&i) {
            assert!(max_angle[i] < 1e-4, "{name} never moves");
            continue;
        }
        match channels.as_slice() {
            [_] => {
                assert!(off_axis[i] < 1e-4, "{name} turns about its one ASF axis only");
                // The fingers hold one angle whenever they are not at rest (the CMU AMC files
                // write 7.12502°): they do not move.
                assert_eq!(varies[i] == 0, name.ends_with("HandIndex1"), "{name}");
            }
            [a, b] => {
                let missing =
                    [AsfChannel::Rx, AsfChannel::Ry, AsfChannel::Rz].iter().position(|c| c != a && c != b).unwrap();
                assert!(e[missing] < 0.01, "{name}: no turn about the axis its ASF bone lacks");
                assert!(e.iter().enumerate().all(|(k, &v)| k == missing || v > 5.0), "{name} uses both dof");
            }
            [_, _, _] => {
                assert!(e.iter().all(|&v| v > 5.0), "{name} turns about all three axes");
                three.push(name);
            }
            _ => panic!("{name}: every moving joint is a bone with dof"),
        }
    }
    assert_eq!(
        three,
        ["LeftUpLeg", "RightUpLeg", "LowerBack", "Spine", "Spine1", "Neck", "Neck1", "Head", "LeftArm", "RightArm"]
    );
}

#[test]
fn bvh_legs_and_spine_move_in_the_asf_axes_and_its_arms_do_not() {
    let (Some(asf_dir), Some(bvh_dir)) = (shared_data("cmu/asf_amc"), shared_data("cmu/bvh")) else { return };
    let asf = AsfSkeleton::from_file(&asf_dir.join("zombie.asf")).unwrap();
    let mut r = MotionReader::open(&bvh_dir.join("131_01.bvh"), None).unwrap();
    let s = r.skeleton().clone();
    // Per BVH joint (same index as the ASF joint), in the ASF bone's axes: the largest Euler
    // angle about x, y, z and, for one-channel ASF bones, the largest turn off the channel's axis.
    let mut max_euler = vec![[0f32; 3]; s.len()];
    let mut off_axis = vec![0f32; s.len()];
    let mut f = Frame::default();
    while r.next_frame(&mut f).unwrap() {
        for j in 1..s.len() {
            let a = &asf.joints()[j];
            let m = a.axis.inverse() * f.rotations[j] * a.axis;
            let (x, y, z) = m.to_euler(EulerRot::XYZEx);
            for (e, v) in max_euler[j].iter_mut().zip([x, y, z]) {
                *e = e.max(v.abs().to_degrees());
            }
            if let [c] = a.channels.as_slice() {
                off_axis[j] = off_axis[j].max(m.xyz().cross(c.rotation_axis().unwrap()).length());
            }
        }
    }
    let j = |n: &str| s.index_of(n).unwrap();
    for n in ["LeftKnee", "RightKnee", "LeftToe", "RightToe"] {
        assert!(off_axis[j(n)] < 1e-4, "{n} turns about the ASF's knee or toe axis only");
    }
    for n in ["LeftAnkle", "RightAnkle"] {
        assert!(max_euler[j(n)][1] < 0.01, "{n}: no turn about the ASF foot's y");
    }
    for n in ["LeftElbow", "RightElbow"] {
        assert!(off_axis[j(n)] > 0.5, "{n}: the BVH's arms hang down, so its arm rotations are in other axes");
    }
    eprintln!(
        "BVH 131_01 off the ASF's one axis: knees {:.1e}, {:.1e}; elbows {:.2}, {:.2}",
        off_axis[j("LeftKnee")],
        off_axis[j("RightKnee")],
        off_axis[j("LeftElbow")],
        off_axis[j("RightElbow")]
    );
}
