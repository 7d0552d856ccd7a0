//! CMU ASF/AMC on real data: all six motions load with their frame counts, forward kinematics
//! puts the head above the hips and the feet below, segments have the ASF's lengths, and the
//! ASF's hand-made limits are parsed for every joint with dof.

use joint_limits::glam::{Quat, Vec3};
use joint_limits::motion_files;
use joint_limits::{AmcReader, AsfChannel, AsfSkeleton, find_asf};
use joint_limits::{Frame, Motion, MotionReader};
use joint_limits_tests::shared_data;
use std::collections::HashMap;
use std::io::BufReader;
use std::path::Path;

/// Frame counts, measured with `grep -cE '^[0-9]+\s*$' *.amc` in `cmu/asf_amc`.
const MOTIONS: [(&str, usize); 6] = [
    ("backflip", 247),
    ("charleston1", 506),
    ("charleston2", 546),
    ("lambada", 2180),
    ("pirouette", 591),
    ("zombie", 1558),
];

/// `name → (direction, length)` of each bone, read from the ASF text with plain string
/// handling, independent of the reader.
fn bones_by_hand(asf: &Path) -> HashMap<String, (Vec3, f32)> {
    let text = std::fs::read_to_string(asf).unwrap();
    let mut out = HashMap::new();
    let (mut name, mut dir) = (String::new(), Vec3::ZERO);
    for line in text.lines() {
        let t: Vec<&str> = line.split_whitespace().collect();
        match t.as_slice() {
            ["name", n] => name = (*n).to_owned(),
            ["direction", x, y, z] => dir = Vec3::new(x.parse().unwrap(), y.parse().unwrap(), z.parse().unwrap()),
            ["length", l] => {
                out.insert(name.clone(), (dir, l.parse().unwrap()));
            }
            _ => {}
        }
    }
    out
}

#[test]
fn all_six_motions_load_with_their_frames() {
    let Some(dir) = shared_data("cmu/asf_amc") else { return };
    let files = motion_files(&dir).unwrap().files;
    let names: Vec<String> = files.iter().map(|f| f.file_stem().unwrap().to_string_lossy().into_owned()).collect();
    assert_eq!(names, MOTIONS.map(|m| m.0), "motion_files lists the .amc and not the .asf");
    for (name, count) in MOTIONS {
        let path = dir.join(format!("{name}.amc"));
        let asf = find_asf(&path).unwrap();
        let want = if name.starts_with("charleston") { "charleston.asf" } else { &format!("{name}.asf") };
        assert_eq!(asf.file_name().unwrap().to_string_lossy(), want);
        let mut r = MotionReader::open(&path, None).unwrap_or_else(|e| panic!("{e}"));
        assert!(matches!(r, MotionReader::Amc(_)));
        assert_eq!(r.skeleton().len(), 31, "root and 30 bones");
        let mut frame = Frame::default();
        let mut n = 0;
        while r.next_frame(&mut frame).unwrap_or_else(|e| panic!("{e}")) {
            n += 1;
        }
        eprintln!("{name}: {n} frames");
        assert_eq!(n, count, "{name}");
    }
}

#[test]
fn forward_kinematics_of_real_frames() {
    let Some(dir) = shared_data("cmu/asf_amc") else { return };
    for (name, _) in MOTIONS {
        let path = dir.join(format!("{name}.amc"));
        let asf_path = find_asf(&path).unwrap();
        let by_hand = bones_by_hand(&asf_path);
        let m = Motion::read(&path, None).unwrap();
        let s = &m.skeleton;
        let idx = |n: &str| s.index_of(n).unwrap();
        // CMU `length 0.45`: lengths are divided by 0.45.
        let scale = 1.0 / 0.45;
        let (mut upright, mut feet_down) = (0, 0);
        let mut positions = vec![Vec3::ZERO; s.len()];
        let mut globals = vec![Quat::IDENTITY; s.len()];
        let mut worst_length = 0f32;
        for (i, f) in m.frames.iter().enumerate() {
            s.forward_kinematics_into(f.root_position, &f.rotations, &mut positions, &mut globals);
            let p = &positions;
            let hips = p[0];
            upright += usize::from(p[idx("head")].y > hips.y + 10.0);
            feet_down += usize::from(["lfoot", "rfoot", "ltoes", "rtoes"].iter().all(|n| p[idx(n)].y < hips.y - 10.0));
            if i == 0 {
                assert!(p[idx("head")].y > hips.y + 10.0, "{name}: head above the hips");
                assert!(p[idx("lfoot")].y < hips.y - 10.0 && p[idx("rfoot")].y < hips.y - 10.0, "{name}: feet below");
            }
            // Every joint lies its parent bone's ASF length × scale from the parent's joint.
            for (j, joint) in s.joints().iter().enumerate().skip(1) {
                let parent = joint.parent.unwrap();
                let want = if parent == 0 { 0.0 } else { by_hand[&s.joints()[parent].name].1 * scale };
                worst_length = worst_length.max(((p[j] - p[parent]).length() - want).abs() / want.max(1.0));
            }
        }
        assert!(worst_length < 1e-4, "{name}: segment lengths off by {worst_length}");
        let n = m.frames.len();
        eprintln!("{name}: head above hips in {upright}/{n} frames, feet below in {feet_down}/{n}");
        if name == "backflip" {
            // It turns over: some frames have the head below the hips.
            assert!(upright < n && feet_down < n, "backflip is upside down at some point");
        } else {
            assert_eq!((upright, feet_down), (n, n), "{name}: head above the hips and feet below in every frame");
        }
    }
}

#[test]
fn rest_pose_follows_the_asf_directions() {
    let Some(dir) = shared_data("cmu/asf_amc") else { return };
    let asf_path = dir.join("zombie.asf");
    let asf = AsfSkeleton::from_file(&asf_path).unwrap();
    let by_hand = bones_by_hand(&asf_path);
    let s = asf.skeleton();
    let rest = s.forward_kinematics(Vec3::ZERO, &vec![Quat::IDENTITY; s.len()]);
    for (j, joint) in s.joints().iter().enumerate().skip(1) {
        let (d, l) = by_hand[&joint.name];
        // A bone's segment: to its first child's joint, or its end site.
        let tip = s.children(j).next().map_or_else(|| rest[j] + joint.end_site.unwrap(), |c| rest[c]);
        assert!((tip - rest[j]).abs_diff_eq(d * l / 0.45, 1e-3), "{}", joint.name);
        assert!(s.twist_axis(j).unwrap().abs_diff_eq(d.normalize(), 1e-5), "{}: twist along the bone", joint.name);
    }
    // Rotational dof from the ASF; the three-DoF joints are the limited ones.
    let limited: Vec<&str> = s.limited_joints().iter().map(|&j| s.joints()[j].name.as_str()).collect();
    assert_eq!(
        limited,
        [
            "lfemur",
            "rfemur",
            "lowerback",
            "upperback",
            "thorax",
            "lowerneck",
            "upperneck",
            "head",
            "lhumerus",
            "rhumerus"
        ]
    );
    let dof = |n: &str| s.joints()[s.index_of(n).unwrap()].dof;
    assert_eq!([dof("ltibia"), dof("lfoot"), dof("lclavicle"), dof("lhipjoint"), dof("lthumb")], [1, 2, 2, 0, 2]);
}

#[test]
fn asf_limits_are_parsed_and_checked_against_the_data() {
    let Some(dir) = shared_data("cmu/asf_amc") else { return };
    let asf = AsfSkeleton::from_file(&dir.join("charleston.asf")).unwrap();
    let femur = asf.limit("lfemur", AsfChannel::Rx).unwrap();
    assert!((femur.min.to_degrees() + 160.0).abs() < 1e-3 && (femur.max.to_degrees() - 20.0).abs() < 1e-3);
    assert!((asf.limit("rclavicle", AsfChannel::Rz).unwrap().min.to_degrees() + 20.0).abs() < 1e-3);
    assert_eq!(asf.limit("lhipjoint", AsfChannel::Rx), None);
    // Every channel of every bone has a limit, and the root has none.
    let channels: usize = asf.joints().iter().skip(1).map(|j| j.channels.len()).sum();
    assert_eq!(asf.limits().count(), channels);
    for (name, _) in MOTIONS {
        let path = dir.join(format!("{name}.amc"));
        let asf = AsfSkeleton::from_file(&find_asf(&path).unwrap()).unwrap();
        let input = BufReader::new(std::fs::File::open(&path).unwrap());
        let mut r = AmcReader::new(&path, input, asf).unwrap();
        let mut f = Frame::default();
        let (mut values, mut outside, mut frames_outside) = (0usize, 0usize, 0usize);
        let mut by_channel: HashMap<(String, AsfChannel), usize> = HashMap::new();
        while r.next_frame(&mut f).unwrap() {
            let v = r.asf().limit_violations(r.channel_values());
            values += r.channel_values().len() - 6;
            outside += v.len();
            frames_outside += usize::from(!v.is_empty());
            for x in v {
                *by_channel.entry((r.skeleton().joints()[x.joint].name.clone(), x.limit.channel)).or_default() += 1;
            }
        }
        let mut worst: Vec<_> = by_channel.into_iter().collect();
        worst.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.0.cmp(&b.0.0)));
        worst.truncate(4);
        eprintln!(
            "{name}: {outside} of {values} bone values outside the ASF limits, {frames_outside} frames; most: {worst:?}"
        );
        assert!(outside < values, "{name}");
    }
}

/// Maps built from AMC motions name their data set as ASF/AMC in provenance, not as BVH.
#[test]
fn maps_of_amc_motions_name_their_data_set() {
    let Some(dir) = shared_data("cmu/asf_amc") else { return };
    let files = [dir.join("charleston1.amc"), dir.join("charleston2.amc")];
    let build = train::data::build_maps(&files, None, joint_limits::Grid::PAPER, &indicatif::ProgressBar::hidden())
        .unwrap_or_else(|e| panic!("{e:#}"));
    assert_eq!((build.format, build.frames), (joint_limits::Format::AsfAmc, 506 + 546));
    assert_eq!(train::data::dataset_name(build.format), "ASF/AMC motion capture");
}
