//! The reader and `isValid` on small synthetic release files (no shared data needed): bin
//! layout, the verdict reasons, degenerate poses, and typed errors for damaged files.

mod common;

use common::{AZ, EL, array, static_points, static_pose_json, synthetic_model_json};
use joint_limits::glam::DVec3;
use joint_limits_akhter::{
    AkhterError, AkhterModel, Bin, Bone, BoneVerdict, InvalidReason, NotJudgedReason, PoseVerdict, StaticPose,
    TestingSet,
};

fn static_pose() -> StaticPose {
    StaticPose::from_json(static_pose_json().as_bytes(), "staticPose.json").unwrap()
}

fn model_from(text: &str) -> Result<AkhterModel, AkhterError> {
    AkhterModel::from_json(text.as_bytes(), "model.json", static_pose())
}

fn model() -> AkhterModel {
    model_from(&synthetic_model_json()).unwrap()
}

fn pose() -> [DVec3; 17] {
    static_points().map(DVec3::from_array)
}

#[test]
fn bins_follow_the_release_formula() {
    let m = model();
    assert_eq!((m.azimuth_bins(), m.elevation_bins(), m.bin_deg()), (AZ, EL, 90.0));
    let bin = |x: f64, y: f64, z: f64| m.bin(DVec3::new(x, y, z));
    // Azimuth 174°, elevation 5.7°: the fourth azimuth bin, the second elevation bin.
    assert_eq!(bin(-1.0, 0.1, 0.1), Some(Bin { azimuth: 3, elevation: 1 }));
    // Exactly 180° and exactly 90° fall in the last bins, which hold nothing else.
    assert_eq!(bin(-1.0, 0.0, 0.0), Some(Bin { azimuth: 4, elevation: 1 }));
    assert_eq!(bin(0.0, 0.0, 1.0).map(|b| b.elevation), Some(2));
    assert_eq!(bin(0.5, -0.5, -0.5), Some(Bin { azimuth: 1, elevation: 0 }));
    assert_eq!(bin(0.0, 0.0, 0.0), None);
    assert_eq!(bin(f64::NAN, 0.0, 1.0), None);
    // Length does not matter.
    assert_eq!(bin(-10.0, 1.0, 1.0), bin(-1.0, 0.1, 0.1));
}

#[test]
fn occupancy_maps_are_read_column_major() {
    let m = model();
    let occ = m.occupancy(Bone::LeftUpperArm).unwrap();
    for t in 0..AZ {
        for p in 0..EL {
            assert_eq!(occ(Bin { azimuth: t, elevation: p }), (t, p) != (0, 0), "bin ({t}, {p})");
        }
    }
    assert!(m.occupancy(Bone::LeftForearm).is_none());
    assert!(m.occupancy(Bone::Spine).is_none());
    // The unset bin is a quarter of the azimuth range over the lower hemisphere: 1/8 of the
    // sphere.
    let f = m.occupied_sphere_fraction(Bone::RightThigh).unwrap();
    assert!((f - 7.0 / 8.0).abs() < 1e-12, "{f}");
}

#[test]
fn verdict_reasons_follow_the_bins() {
    let m = model();
    let d = DVec3::new;
    assert_eq!(
        m.direction_verdict(Bone::LeftUpperArm, None, d(-1.0, -1.0, -0.5)),
        BoneVerdict::Invalid(InvalidReason::OutsideOccupancy)
    );
    assert_eq!(m.direction_verdict(Bone::LeftUpperArm, None, d(1.0, 1.0, 0.5)), BoneVerdict::Valid);
    assert_eq!(m.direction_verdict(Bone::Head, Some(d(9.0, 9.0, 9.0)), d(1.0, 1.0, 0.5)), BoneVerdict::Valid);
    assert_eq!(
        m.direction_verdict(Bone::Spine, None, d(1.0, 0.0, 0.0)),
        BoneVerdict::NotJudged(NotJudgedReason::Torso)
    );
    // Parent in bin (2, 1): the plane keeps z <= 0.
    let parent = Some(d(1.0, 1.0, 0.5));
    assert_eq!(m.direction_verdict(Bone::LeftForearm, parent, d(0.3, 0.3, -0.5)), BoneVerdict::Valid);
    assert_eq!(
        m.direction_verdict(Bone::LeftForearm, parent, d(0.3, 0.3, 0.5)),
        BoneVerdict::Invalid(InvalidReason::BeyondPlane)
    );
    // Parent in bin (1, 0): no rule.
    let never_seen = Some(d(1.0, -1.0, -0.5));
    assert_eq!(
        m.direction_verdict(Bone::RightFoot, never_seen, d(0.0, 1.0, 0.0)),
        BoneVerdict::Invalid(InvalidReason::EmptyParentBin)
    );
    // Parent in bin (0, 0): the box keeps x >= 0.
    let boxed = Some(d(-1.0, -0.5, -0.5));
    assert_eq!(
        m.direction_verdict(Bone::LeftShin, boxed, d(-0.5, 0.2, 0.1)),
        BoneVerdict::Invalid(InvalidReason::OutsideBox)
    );
    assert_eq!(m.direction_verdict(Bone::LeftShin, boxed, d(0.5, 0.2, 0.1)), BoneVerdict::Valid);
    // Any other parent bin accepts everything.
    assert_eq!(m.direction_verdict(Bone::LeftShin, Some(d(-1.0, 0.5, 0.5)), d(-0.5, 0.2, 0.9)), BoneVerdict::Valid);
    assert_eq!(
        m.direction_verdict(Bone::LeftShin, None, d(0.5, 0.2, 0.1)),
        BoneVerdict::NotJudged(NotJudgedReason::ParentNotJudged)
    );
    assert_eq!(
        m.direction_verdict(Bone::LeftShin, boxed, DVec3::ZERO),
        BoneVerdict::NotJudged(NotJudgedReason::Degenerate)
    );
}

#[test]
fn static_pose_is_valid_and_frames_point_left_down_back() {
    let m = model();
    let v = m.is_valid_f64(&pose());
    assert_eq!(v.overall(), PoseVerdict::Valid);
    assert_eq!(v.valid_count(), 11);
    assert_eq!(v.release_flags(), Some([true; 16]));
    for bone in [Bone::Spine, Bone::LeftCollarBone, Bone::RightPelvis] {
        assert_eq!(v.verdict(bone), BoneVerdict::NotJudged(NotJudgedReason::Torso));
        assert_eq!(v.direction(bone), None);
    }
    // The left upper arm hangs straight down: its bone vector points up, which in the
    // shoulder frame (left, down, back) is -v: azimuth -90°, elevation 0°.
    let up_arm = v.direction(Bone::LeftUpperArm).unwrap();
    assert!((up_arm - DVec3::new(0.0, -1.0, 0.0)).length() < 1e-12, "{up_arm}");
    let f = v.frame(Bone::LeftUpperArm).unwrap();
    assert!((f.x_axis - DVec3::Z).length() < 1e-12 && (f.y_axis + DVec3::Y).length() < 1e-12);
    assert!((f.z_axis - DVec3::X).length() < 1e-12, "w points backwards (+x: the subject faces -x)");
}

#[test]
fn a_pose_is_judged_by_its_parent_bins() {
    let m = model();
    // Swing the left upper arm so its bone vector lies in the shoulder frame's bin (1, 0)
    // (azimuth -90°..0°, elevation below 0°): the forearm then has no rule and is invalid.
    let mut p = pose();
    let shoulder = p[2];
    // Local (0.5, -0.5, -0.5) in the frame (u, v, w) = (+z, -y, +x): global (-0.5, 0.5, 0.5).
    let elbow = shoulder - DVec3::new(-0.5, 0.5, 0.5).normalize() * 4.5;
    p[4] += elbow - p[3];
    p[3] = elbow;
    let v = m.is_valid_f64(&p);
    assert_eq!(v.bin(Bone::LeftUpperArm), Some(Bin { azimuth: 1, elevation: 0 }));
    assert_eq!(v.verdict(Bone::LeftUpperArm), BoneVerdict::Valid);
    assert_eq!(v.verdict(Bone::LeftForearm), BoneVerdict::Invalid(InvalidReason::EmptyParentBin));
    assert_eq!(v.overall(), PoseVerdict::Invalid);
    assert_eq!(v.release_flags().map(|f| f.iter().filter(|&&x| !x).count()), Some(1));
}

#[test]
fn degenerate_poses_are_not_judged_and_do_not_panic() {
    let m = model();
    for bad in [[DVec3::ZERO; 17], [DVec3::NAN; 17], [DVec3::INFINITY; 17]] {
        let v = m.is_valid_f64(&bad);
        assert_eq!(v.overall(), PoseVerdict::Undetermined);
        assert_eq!(v.release_flags(), None);
        for bone in Bone::JUDGED {
            assert!(
                matches!(
                    v.verdict(bone),
                    BoneVerdict::NotJudged(NotJudgedReason::Degenerate | NotJudgedReason::ParentNotJudged)
                ),
                "{}",
                bone.name()
            );
        }
    }
    // A wrist on its elbow: only the forearm cannot be judged.
    let mut p = pose();
    p[4] = p[3];
    let v = m.is_valid_f64(&p);
    assert_eq!(v.verdict(Bone::LeftForearm), BoneVerdict::NotJudged(NotJudgedReason::Degenerate));
    assert_eq!(v.valid_count(), 10);
    assert_eq!(v.overall(), PoseVerdict::Undetermined);
    // A knee on its hip: the thigh is degenerate, so the shin has no parent bin and the foot
    // no frame.
    let mut p = pose();
    p[10] = p[9];
    let v = m.is_valid_f64(&p);
    assert_eq!(v.verdict(Bone::LeftThigh), BoneVerdict::NotJudged(NotJudgedReason::Degenerate));
    assert_eq!(v.verdict(Bone::LeftShin), BoneVerdict::NotJudged(NotJudgedReason::ParentNotJudged));
    assert_eq!(v.verdict(Bone::LeftFoot), BoneVerdict::NotJudged(NotJudgedReason::ParentNotJudged));
    // Single precision gives the same verdicts on an ordinary pose.
    let single = pose().map(|x| x.as_vec3());
    assert_eq!(m.is_valid(&single).overall(), PoseVerdict::Valid);
}

/// Replaces the first occurrence of `from` after `after` in the synthetic model.
fn damaged(after: &str, from: &str, to: &str) -> String {
    let text = synthetic_model_json();
    let start = text.find(after).expect("anchor present");
    let at = start + text[start..].find(from).expect("text present");
    format!("{}{to}{}", &text[..at], &text[at + from.len()..])
}

#[test]
fn damaged_models_give_typed_errors() {
    let cases: Vec<(String, &str)> = vec![
        (damaged("\"jmp\"", "[90.0]", "[NaN]"), "jmp NaN"),
        (damaged("\"jmp\"", "[90.0]", "[7.0]"), "jmp not dividing 180"),
        (damaged("\"angleSprd\"", "\"data\": [0.0", "\"data\": [2.0"), "logical map value 2"),
        (damaged("\"sepPlane\"", "\"sepPlane\"", "\"sepPlaneX\""), "sepPlane missing"),
        (damaged("\"edges\"", "[1.0, 2.0, 3.0", "[1.0, 2.0, 2.0"), "edges changed"),
        (damaged("\"chlds\"", "[3.0, 4.0", "[3.5, 4.0"), "chlds fractional"),
        (damaged("\"E2\"", "[5, 3, 3]", "[5, 3, 3, 1]"), "E2 shape"),
        (damaged("\"E2\"", "\"data\": [1.0", "\"data\": [Infinity"), "E2 infinite"),
        (damaged("\"bounds\"", "[5, 3, 4]", "[5, 3, 5]"), "bounds data length"),
        (
            damaged(
                "\"sepPlane\"",
                "[{\"shape\": [1, 0]",
                "[{\"shape\": [1, 0], \"order\": \"column-major (MATLAB)\", \"data\": []}, {\"shape\": [1, 0]",
            ),
            "12 cells",
        ),
        (
            damaged(
                "\"chlds\"",
                "\"chlds\"",
                "\"jmp\": {\"shape\": [1, 1], \"order\": \"column-major (MATLAB)\", \"data\": [90]}, \"chlds\"",
            ),
            "jmp twice",
        ),
        (damaged("\"jmp\"", "\"column-major (MATLAB)\"", "\"row-major\""), "row-major order"),
    ];
    let mut kinds = Vec::new();
    for (text, what) in &cases {
        let err = model_from(text).expect_err(what);
        assert_eq!(err.file(), "model.json", "{what}");
        assert!(!err.to_string().is_empty());
        kinds.push(match err {
            AkhterError::Value { field, .. } => format!("Value {field}"),
            AkhterError::MissingField { field, .. } => format!("MissingField {field}"),
            AkhterError::Topology { field, .. } => format!("Topology {field}"),
            AkhterError::Shape { field, .. } => format!("Shape {field}"),
            AkhterError::DataLength { field, .. } => format!("DataLength {field}"),
            AkhterError::CellCount { field, found, .. } => format!("CellCount {field} {found}"),
            AkhterError::DuplicateField { field, .. } => format!("DuplicateField {field}"),
            other => format!("{other:?}"),
        });
    }
    assert_eq!(
        kinds,
        [
            "Value jmp.data[0]",
            "Value jmp",
            "Value angleSprd{1}.data[0]",
            "MissingField sepPlane",
            "Topology edges",
            "Value chlds.data[0]",
            "Shape E2{2}",
            "Value E2{2}.data[0]",
            "DataLength bounds{2}",
            "CellCount sepPlane 12",
            "DuplicateField jmp",
            "Value jmp.order",
        ]
    );
}

#[test]
fn truncated_or_corrupted_text_never_panics() {
    let text = synthetic_model_json();
    let bytes = text.as_bytes();
    let sp = static_pose();
    // Every prefix is an error (the top-level object is not closed).
    for cut in (0..bytes.len()).step_by(7) {
        let r = AkhterModel::from_json(&bytes[..cut], "cut.json", sp.clone());
        assert!(r.is_err(), "prefix of {cut} bytes accepted");
    }
    // Overwriting bytes may or may not keep the file valid, but never panics, and every
    // error names the file.
    for at in (0..bytes.len()).step_by(3) {
        for b in [b'x', b'9', b',', b']', b'}', b'"', b'{', b'-', b'.', b'N'] {
            let mut copy = bytes.to_vec();
            copy[at] = b;
            if let Err(e) = AkhterModel::from_json(copy.as_slice(), "flip.json", sp.clone()) {
                assert_eq!(e.file(), "flip.json");
            }
        }
    }
}

#[test]
fn damaged_static_poses_and_testing_sets_give_typed_errors() {
    let good = static_pose_json();
    assert!(StaticPose::from_json(good.as_bytes(), "sp.json").is_ok());
    let a = array(&[3, 1], &[0.997478132770155, 0.0023234903366547, 0.0709364225065005]);
    let cases = [
        (good.replace(&a, &array(&[3, 1], &[0.0, 0.0, 0.0])), "a"),
        (good.replace(&a, &array(&[3, 1], &[f64::NAN, 0.0, 0.0])), "a.data[0]"),
        (good.replace(&a, &array(&[1, 3], &[1.0, 0.0, 0.0])), "a"),
        (good.replace("\"di\"", "\"dj\""), "di"),
    ];
    for (text, field) in cases {
        let err = StaticPose::from_json(text.as_bytes(), "sp.json").expect_err(field);
        let found = match &err {
            AkhterError::Value { field, .. }
            | AkhterError::Shape { field, .. }
            | AkhterError::MissingField { field, .. } => field.clone(),
            other => format!("{other:?}"),
        };
        assert_eq!(found, field);
    }
    // One testing pose: point k of the 18 at (k, 10k, 100k); point 9 is dropped.
    let s: Vec<f64> = (1..=18).flat_map(|k| [f64::from(k), f64::from(10 * k), f64::from(100 * k)]).collect();
    let text = format!(r#"{{"W": {}, "S": {}}}"#, array(&[1, 1], &[0.0]), array(&[3, 18], &s));
    let ts = TestingSet::from_json(text.as_bytes(), "ts.json").unwrap();
    assert_eq!(ts.poses().len(), 1);
    let numbers: Vec<f64> = ts.poses()[0].iter().map(|p| p.x).collect();
    let want: Vec<f64> = (1..=8).chain(10..=18).map(f64::from).collect();
    assert_eq!(numbers, want);
    assert_eq!(ts.poses()[0][8], DVec3::new(10.0, 100.0, 1000.0));
    let bad = format!(r#"{{"S": {}}}"#, array(&[2, 18], &s[..36]));
    assert!(matches!(TestingSet::from_json(bad.as_bytes(), "ts.json"), Err(AkhterError::Shape { .. })));
    assert!(matches!(TestingSet::from_json(&b"{}"[..], "ts.json"), Err(AkhterError::MissingField { .. })));
    assert!(matches!(
        TestingSet::from_json(&b"[1]"[..], "ts.json"),
        Err(AkhterError::Syntax { line: 1, column: 1, .. })
    ));
}

#[test]
fn a_right_hip_swing_reads_as_the_documented_direction() {
    use joint_limits::{Composition, Skeleton, SwingTwist};
    // The H36M rest skeleton has a degenerate shoulder line (its arms point up from one
    // point) but a sound pelvis, spine and legs: enough for the hip frame.
    let m = model();
    let skeleton = Skeleton::h36m();
    let mapping = joint_limits_akhter::H36mMapping::new(&skeleton).unwrap();
    let hip = skeleton.index_of("RightUpLeg").unwrap();
    for (s1, s2) in [(0.0f32, 0.0f32), (0.6, 0.0), (0.0, -0.8), (1.2, 0.4), (-0.3, 0.5)] {
        let mut local = vec![joint_limits::glam::Quat::IDENTITY; skeleton.len()];
        local[hip] = SwingTwist::new(s1, s2, 0.0).to_quat_in_frame(skeleton.joint_frame(hip), Composition::Intrinsic);
        let positions = skeleton.forward_kinematics(joint_limits::glam::Vec3::ZERO, &local);
        let v = m.is_valid_f64(&mapping.pose(&positions).unwrap());
        let theta = f64::from(s1).hypot(f64::from(s2));
        let sinc = if theta > 0.0 { theta.sin() / theta } else { 1.0 };
        let want = DVec3::new(-f64::from(s2) * sinc, -theta.cos(), f64::from(s1) * sinc);
        let got = v.direction(Bone::RightThigh).unwrap();
        assert!((got - want).length() < 1e-5, "swing ({s1}, {s2}): {got} vs {want}");
    }
}

/// A `jmp` below about 2e-17 made `360 / jmp` saturate the bin count: the message asked for
/// a shape of 9223372036854775808 bins (and a debug build overflowed).
#[test]
fn a_tiny_bin_size_is_refused_as_a_bin_size() {
    for (tiny, shown) in [("2e-17", "0.00000000000000002"), ("1e-300", &format!("{}", 1e-300))] {
        let err = model_from(&damaged("\"jmp\"", "[90.0]", &format!("[{tiny}]"))).expect_err(tiny);
        assert_eq!(
            err.to_string(),
            format!("model.json: jmp is {shown}, expected a bin size in degrees dividing 180, at least 0.1")
        );
    }
}

/// A vector so long that its length overflows passed as valid: `a` = [1e308, 1e308, 0] was
/// accepted and changed every verdict; a plane's normal became all zeros.
#[test]
fn vectors_whose_length_overflows_are_refused() {
    let pose = |a: &str| {
        let text = static_pose_json();
        let text = text.replacen("0.997478132770155, 0.0023234903366547, 0.0709364225065005", a, 1);
        StaticPose::from_json(text.as_bytes(), "sp.json").expect_err(a).to_string()
    };
    assert_eq!(pose("1e308, 1e308, 0"), "sp.json: a is [1e308, 1e308, 0.0], expected a vector 1e-6 to 1e154 long");
    assert_eq!(pose("2e154, 0, 0"), "sp.json: a is [2e154, 0.0, 0.0], expected a vector 1e-6 to 1e154 long");
    // The first value of di.
    let text = static_pose_json();
    let start = text.find("\"di\"").unwrap();
    let first = start + text[start..].find("\"data\": [").unwrap() + "\"data\": [".len();
    let end = first + text[first..].find(',').unwrap();
    let text = format!("{}1e200{}", &text[..first], &text[end..]);
    let err = StaticPose::from_json(text.as_bytes(), "sp.json").unwrap_err().to_string();
    assert!(err.starts_with("sp.json: di(:, 1) is [1e200, "), "{err}");
    assert!(err.ends_with("], expected a vector shorter than 1e154"), "{err}");
    let err = model_from(&damaged("\"sepPlane\"", "\"data\": [0.0", "\"data\": [1e200")).unwrap_err();
    assert_eq!(
        err.to_string(),
        "model.json: sepPlane{2}(1, 1, 1:3) is [1e200, 0.0, 1.0], expected a normal shorter than 1e154, or NaN (no rule)"
    );
    let err = model_from(&damaged("\"E2\"", "\"data\": [1.0", "\"data\": [1e200")).unwrap_err();
    assert_eq!(
        err.to_string(),
        "model.json: E2{2}(1, 1, :) is [1e200, 0.0, 0.0], expected a vector shorter than 1e154, or NaN"
    );
}

/// The sum of squares of a vector of components near 1e-170 underflows to 0: such a plane's
/// normal, box axis or pose read as NaN ("no rule", a box accepting everything, a bone not
/// judged), where the release's MATLAB `norm` normalises them. A zero vector stays NaN, as in
/// MATLAB.
#[test]
fn vectors_of_any_finite_size_are_normalised_and_zero_ones_stay_nan() {
    let d = DVec3::new;
    // The model with value `index` of `field`'s first bin rule array (the left forearm's, the
    // first bone judged by rules) set to `to`.
    let with = |field: &str, index: usize, to: &str| {
        let text = synthetic_model_json();
        let start = text.find(&format!("\"{field}\"")).unwrap();
        let start = start + text[start..].find(&format!("\"shape\": [{}, {}, ", common::AZ, common::EL)).unwrap();
        let first = start + text[start..].find("\"data\": [").unwrap() + "\"data\": [".len();
        let end = first + text[first..].find(']').unwrap();
        let mut values: Vec<&str> = text[first..end].split(", ").collect();
        values[index] = to;
        model_from(&format!("{}{}{}", &text[..first], values.join(", "), &text[end..])).unwrap()
    };
    let n = common::AZ * common::EL;
    // Bin (2, 1)'s plane is [0, 0, 1, 0], keeping z <= 0: its normal's z made 1e-170 or 0.
    let plane_z = 2 * n + 2 + common::AZ;
    let parent = Some(d(1.0, 1.0, 0.5));
    let verdicts = |m: &AkhterModel| {
        [d(0.3, 0.3, -0.5), d(0.3, 0.3, 0.5)].map(|c| m.direction_verdict(Bone::LeftForearm, parent, c))
    };
    let plane = [BoneVerdict::Valid, BoneVerdict::Invalid(InvalidReason::BeyondPlane)];
    assert_eq!(verdicts(&model()), plane);
    assert_eq!(verdicts(&with("sepPlane", plane_z, "1e-170")), plane);
    assert_eq!(verdicts(&with("sepPlane", plane_z, "0.0")), [BoneVerdict::Invalid(InvalidReason::EmptyParentBin); 2]);
    // Bin (0, 0)'s box keeps x >= 0 along E2 = [1, 0, 0]: E2 made [1e-170, 0, 0] or zero.
    let boxed = Some(d(-1.0, -0.5, -0.5));
    let verdicts = |m: &AkhterModel| {
        [d(-0.5, 0.2, 0.1), d(0.5, 0.2, 0.1)].map(|c| m.direction_verdict(Bone::LeftForearm, boxed, c))
    };
    let in_box = [BoneVerdict::Invalid(InvalidReason::OutsideBox), BoneVerdict::Valid];
    assert_eq!(verdicts(&model()), in_box);
    assert_eq!(verdicts(&with("E2", 0, "1e-170")), in_box);
    // A zero E2 gives a NaN box, whose comparisons are false: every direction passes it.
    assert_eq!(verdicts(&with("E2", 0, "0.0")), [BoneVerdict::Valid; 2]);
    // A pose of any finite scale is judged as the pose itself (powers of two keep it exact).
    let m = model();
    let judged = m.is_valid_f64(&pose());
    for scale in [2f64.powi(-560), 2f64.powi(600)] {
        let v = m.is_valid_f64(&pose().map(|p| p * scale));
        for bone in Bone::JUDGED {
            assert_eq!(v.verdict(bone), judged.verdict(bone), "{bone:?} at scale {scale:e}");
        }
    }
    // di of the static pose made tiny is read, not refused.
    let text = static_pose_json();
    let start = text.find("\"di\"").unwrap();
    let first = start + text[start..].find("\"data\": [").unwrap() + "\"data\": [".len();
    let mut values: Vec<String> = text[first..].splitn(4, ", ").map(str::to_owned).collect();
    for v in &mut values[..3] {
        *v = format!("{:e}", v.parse::<f64>().unwrap() * 1e-170);
    }
    let tiny = format!("{}{}", &text[..first], values.join(", "));
    assert!(StaticPose::from_json(tiny.as_bytes(), "sp.json").is_ok());
}
