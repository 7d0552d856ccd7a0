//! Writes the seed corpus of every target: small valid (and a few typically broken) files
//! made by this program, never copied data.
//!
//! `cargo run --release --example seeds [-- FOLDER]` writes `FOLDER/corpus/<target>/seed-*` (default: this crate's folder);
//! the same files every run.

use joint_limits::{
    Activation, CalibrationOptions, Discriminator, DiscriminatorWeights, Grid, JointModel, JointSpec, LookupMap,
    LookupMapBuilder, Metrics, Provenance, Skeleton, SubjectCounts, SwingTwist, VoxelCounts, calibrate,
};
use joint_limits::{AmcReader, AsfSkeleton};
use joint_limits::{Format, Frame, MotionReader};
use joint_limits_akhter::{AkhterModel, StaticPose, TestingSet};
use joint_limits_fuzz::akhter_json::{RELEASE_A, STANDING, model_json, static_pose_json, testing_set_json};
use joint_limits_fuzz::{ASF_AMC_SEPARATOR, TARGETS, file_of_payload, split_asf_amc};
use std::io::Cursor;
use std::path::{Path, PathBuf};

/// A deterministic value in about [-2.5, 2.5] for frame `f`, column `c`.
fn value(f: usize, c: usize) -> f32 {
    ((f * 131 + c) as f32 * 0.37).sin() * 2.5
}

/// Exp-map text of `frames` lines of `columns` values written as the data sets write them.
fn expmap(columns: usize, frames: usize, sep: &str, end: &str) -> String {
    let mut s = String::new();
    for f in 0..frames {
        let line: Vec<String> = (0..columns).map(|c| format!("{:.7}", value(f, c))).collect();
        s += &line.join(sep);
        s += end;
    }
    s
}

fn expmap_seeds(columns: usize) -> Vec<(&'static str, Vec<u8>)> {
    let one = expmap(columns, 1, ",", "\n");
    let mut exponents: Vec<String> = (0..columns).map(|c| format!("{:e}", value(3, c) * 1e-6)).collect();
    exponents[7] = "-0".into();
    exponents[8] = ".5".into();
    exponents[9] = "5.".into();
    exponents[10] = "+3".into();
    let short = expmap(columns - 1, 1, ",", "\n");
    let mut huge: Vec<String> = (0..columns).map(|c| format!("{:.7}", value(0, c))).collect();
    huge[7] = "1e20".into();
    let huge = huge.join(",") + "\n";
    vec![
        ("one_frame.txt", one.clone().into_bytes()),
        ("frames_crlf.txt", expmap(columns, 3, ",", "\r\n").into_bytes()),
        ("frames_blanks.txt", format!("\n{}\n \t\n{}", expmap(columns, 2, " , ", "\n"), one.trim_end()).into_bytes()),
        ("exponents.txt", (exponents.join(",") + "\n").into_bytes()),
        ("one_column_short.txt", short.into_bytes()),
        ("huge_rotation.txt", huge.into_bytes()),
    ]
}

const SMALL_BVH: &str = "HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
  JOINT Leg
  {
    OFFSET 1 -2 0
    CHANNELS 3 Xrotation Zrotation Yrotation
    End Site
    {
      OFFSET 0 -3 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.02
1 2 3 90 0 0 10 20 30
0 0 0 0 0 0 0 0 0
";

/// A root with `children` chains of two joints each, six channels on every joint.
fn bvh_tree(children: usize, frames: usize) -> String {
    let orders = ["Zrotation Xrotation Yrotation", "Yrotation Xrotation Zrotation", "Xrotation Yrotation Zrotation"];
    let mut s = String::from(
        "HIERARCHY\nROOT Root\n{\n\tOFFSET 0.0 0.0 0.0\n\tCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n",
    );
    for c in 0..children {
        let order = orders[c % orders.len()];
        s += &format!("\tJOINT A{c}\n\t{{\n\t\tOFFSET {c}.5 1.25 -0.5\n\t\tCHANNELS 3 {order}\n");
        s += &format!(
            "\t\tJOINT B{c}\n\t\t{{\n\t\t\tOFFSET 0 -2.5e1 0\n\t\t\tCHANNELS 6 Xposition Yposition Zposition {order}\n"
        );
        s += "\t\t\tEnd Site\n\t\t\t{\n\t\t\t\tOFFSET 0 -1 0\n\t\t\t}\n\t\t}\n\t}\n";
    }
    s += &format!("}}\nMOTION\nFrames: {frames}\nFrame Time: 0.0083333\n");
    let channels = 6 + children * 9;
    for f in 0..frames {
        let row: Vec<String> = (0..channels).map(|c| format!("{:.4}", value(f, c) * 40.0)).collect();
        s += &row.join(" ");
        s += "\n";
    }
    s
}

fn bvh_seeds() -> Vec<(&'static str, Vec<u8>)> {
    let header_only = SMALL_BVH.split("0.02\n").next().unwrap_or_default().replace("Frames: 2", "Frames: 0") + "0.02\n";
    vec![
        ("small.bvh", SMALL_BVH.into()),
        ("tree.bvh", bvh_tree(3, 4).into_bytes()),
        ("one_chain.bvh", bvh_tree(1, 1).into_bytes()),
        ("no_frames.bvh", header_only.into_bytes()),
        ("crlf.bvh", SMALL_BVH.replace('\n', "\r\n").into_bytes()),
        ("extra_row.bvh", SMALL_BVH.replace("Frames: 2", "Frames: 1").into_bytes()),
        (
            "twice_axis.bvh",
            SMALL_BVH.replace("Xrotation Zrotation Yrotation", "Zrotation Zrotation Xrotation").into_bytes(),
        ),
    ]
}

/// Models of each kind, small: paper (coarse grid), calibrated, with a discriminator.
fn models() -> Vec<(&'static str, JointModel)> {
    let mut builder = LookupMapBuilder::new(Grid::new(10.0).expect("a valid grid"));
    for i in 0..40 {
        let t = i as f32;
        builder.add(SwingTwist::from_degrees(30.0 * (t * 0.3).sin(), 20.0 * (t * 0.2).cos(), 15.0 * (t * 0.7).sin()));
    }
    let provenance = Provenance {
        dataset: "seed".into(),
        subjects: vec!["S1".into()],
        map_command: "seeds".into(),
        training_command: None,
        version: "0".into(),
        seed: Some(1),
    };
    let skeleton = Skeleton::h36m();
    let spec = |name: &str| {
        let j = skeleton.index_of(name).expect("an H36M joint");
        JointSpec::from_skeleton(&skeleton, j).expect("a limited joint")
    };
    let paper = JointModel::from_map(spec("Neck"), builder.build(), provenance.clone());
    let subject = |phase: f32| SubjectCounts {
        name: format!("S{phase}"),
        counts: VoxelCounts::from_samples((0..400).map(|i| {
            let t = i as f32 * 0.05 + phase;
            SwingTwist::from_degrees(30.0 * t.sin(), 20.0 * (0.7 * t).cos(), 15.0 * (1.3 * t).sin())
        })),
    };
    let options = CalibrationOptions {
        coverage: 0.9,
        levels: vec![0.8, 0.95],
        swing_sigmas_deg: vec![4.0],
        twist_sigmas_deg: vec![4.0],
    };
    let calibration = calibrate(&[subject(0.0), subject(1.0)], &options).expect("two subjects calibrate");
    let calibrated =
        JointModel::from_map(spec("LeftArm"), LookupMap::from_calibration(calibration, 800), provenance.clone());
    let weights = DiscriminatorWeights {
        activation: Activation::Tanh,
        w1: vec![1.0, -0.5, 0.25, 0.5, 2.0, -1.0],
        b1: vec![0.1, -0.2],
        w2: vec![1.5, -2.0],
        b2: 0.3,
    };
    let trained = paper.clone().with_discriminator(
        Discriminator::new(weights).expect("valid weights"),
        Metrics { hidden: 2, accuracy: 90.0, false_positive: 4.0, false_negative: 6.0 },
        Provenance { training_command: Some("seeds".into()), ..provenance },
    );
    let mut coarse = LookupMapBuilder::new(Grid::new(45.0).expect("a valid grid"));
    coarse.add(SwingTwist::IDENTITY);
    let tiny = JointModel::from_map(spec("Head"), coarse.build(), Provenance::default());
    vec![("paper", paper), ("calibrated", calibrated), ("trained", trained), ("tiny", tiny)]
}

fn model_seeds() -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    for (name, m) in models() {
        let file = m.to_bytes().expect("a model encodes");
        // The payload alone: the target also reads its input as a payload behind a valid header.
        let payload = file[24..].to_vec();
        assert_eq!(file_of_payload(&payload), file, "the fuzz crate's layout matches the loader's");
        out.push((format!("{name}.jlim"), file));
        out.push((format!("{name}.payload"), payload));
    }
    out
}

/// An ASF of a root and `chains` chains of three bones below it, each bone with its own axis
/// order and dof: three rotations on the first, two and a length channel on the second, one
/// with limits on the third; lengths in `length` units and angles in `angle`.
fn asf_tree(chains: usize, length: &str, angle: &str) -> String {
    let orders = ["XYZ", "ZYX", "YZX"];
    let dofs = ["rx ry rz", "rz rx l", "ry"];
    let mut s = format!(
        "# made by seeds.rs\n:version 1.10\n:name seed\n:units\n  mass 1.0\n  length {length}\n  angle {angle}\n:documentation\n  a seed (with parentheses): colons too\n:root\n   order TX TY TZ RX RY RZ\n   axis XYZ\n   position 0 1 0\n   orientation 0 0 5\n:bonedata\n"
    );
    let mut id = 0;
    for c in 0..chains {
        for b in 0..3 {
            id += 1;
            let (x, y) = (f32::from(u8::try_from(c).unwrap_or(0)) - 0.5, -1.0 - f32::from(b as u8));
            s += &format!(
                "  begin\n     id {id}\n     name c{c}b{b}\n     direction {x} {y} 0.25\n     length {}\n     axis 0 {} {} {}\n     dof {}\n",
                2.5 + b as f32,
                10 * b,
                -20 * c as i32,
                orders[(b + c) % 3],
                dofs[b]
            );
            s += match b {
                0 => "     limits (-90 90)\n            (-45.5 45)\n            (-inf inf)\n",
                1 => "     limits (-10 160) (-30 30) (0 10)\n",
                _ => "     limits (-170.0 0.0)\n",
            };
            s += "  end\n";
        }
    }
    s += ":hierarchy\n  begin\n    root";
    for c in 0..chains {
        s += &format!(" c{c}b0");
    }
    s += "\n";
    for c in 0..chains {
        s += &format!("    c{c}b0 c{c}b1\n    c{c}b1 c{c}b2\n");
    }
    s + "  end\n"
}

/// An AMC of `frames` frames for [`asf_tree`] of `chains` chains, angles in degrees (scaled by
/// `scale` to radians' sizes when 0.017).
fn amc_tree(chains: usize, frames: usize, unit: &str, scale: f32) -> String {
    let mut s = format!("#!OML:ASF seed.asf\n:FULLY-SPECIFIED\n{unit}\n");
    for f in 0..frames {
        s += &format!("{}\nroot {:.3} {:.3} {:.3}", f + 1, value(f, 0), value(f, 1) + 10.0, value(f, 2));
        for k in 3..6 {
            s += &format!(" {:.4}", value(f, k) * 40.0 * scale);
        }
        s += "\n";
        for c in 0..chains {
            let v = |k: usize| value(f, 10 * c + k) * 30.0 * scale;
            s += &format!("c{c}b0 {:.4} {:.4} {:.4}\n", v(1), v(2), v(3));
            s += &format!("c{c}b1 {:.4} {:.4} {:.3}\n", v(4), v(5), value(f, 6).abs());
            s += &format!("c{c}b2 {:.4}\n", -v(7).abs());
        }
    }
    s
}

/// An `asf_amc` input: the ASF, the separator line, the AMC.
fn asf_amc_input(asf: &str, amc: &str) -> Vec<u8> {
    let mut out = asf.as_bytes().to_vec();
    out.extend_from_slice(ASF_AMC_SEPARATOR);
    out.push(b'\n');
    out.extend_from_slice(amc.as_bytes());
    out
}

fn asf_amc_seeds() -> Vec<(&'static str, Vec<u8>)> {
    let asf = asf_tree(2, "1.0", "deg");
    let amc = amc_tree(2, 3, ":DEGREES", 1.0);
    let crlf = asf_amc_input(&asf, &amc).iter().fold(Vec::new(), |mut v, &b| {
        if b == b'\n' {
            v.push(b'\r');
        }
        v.push(b);
        v
    });
    let missing: String = amc.lines().filter(|l| !l.starts_with("c1b2")).map(|l| format!("{l}\n")).collect();
    vec![
        ("tree.asf_amc", asf_amc_input(&asf, &amc)),
        ("cmu_units.asf_amc", asf_amc_input(&asf_tree(3, "0.45", "deg"), &amc_tree(3, 2, ":DEGREES", 1.0))),
        ("radians.asf_amc", asf_amc_input(&asf_tree(1, "2.54", "rad"), &amc_tree(1, 2, ":RADIANS", 0.017))),
        ("crlf.asf_amc", crlf),
        ("skeleton_only.asf", asf.clone().into_bytes()),
        ("missing_bone.asf_amc", asf_amc_input(&asf, &missing)),
        ("extra_value.asf_amc", asf_amc_input(&asf, &amc.replace("c0b2 ", "c0b2 1 "))),
    ]
}

/// Frames an `asf_amc` input reads to, or its error.
fn read_asf_amc(bytes: &[u8]) -> Result<usize, String> {
    let (asf, amc) = split_asf_amc(bytes);
    let asf = AsfSkeleton::from_text(Path::new("seed"), &String::from_utf8_lossy(asf)).map_err(|e| e.to_string())?;
    let mut r = AmcReader::new(Path::new("seed"), Cursor::new(amc.to_vec()), asf).map_err(|e| e.to_string())?;
    let mut frames = 0;
    let mut f = Frame::default();
    while r.next_frame(&mut f).map_err(|e| e.to_string())? {
        frames += 1;
    }
    Ok(frames)
}

fn akhter_seeds() -> Vec<(&'static str, Vec<u8>)> {
    let mut leaning = STANDING;
    for p in &mut leaning[8..] {
        p[0] -= 0.3 * p[1];
    }
    let mut reaching = STANDING;
    reaching[3] = [-3.5, 4.5, 3.5];
    reaching[4] = [-7.0, 4.0, 3.5];
    let model = model_json(90.0);
    vec![
        ("static_pose.json", static_pose_json(&STANDING, RELEASE_A).into_bytes()),
        ("static_pose_leaning.json", static_pose_json(&leaning, [0.0, 0.0, 1.0]).into_bytes()),
        ("model_90.json", model.clone().into_bytes()),
        ("model_180.json", model_json(180.0).into_bytes()),
        ("testing_set.json", testing_set_json(&[STANDING, leaning, reaching]).into_bytes()),
        ("model_pretty.json", model.replace(", ", ",\n  ").into_bytes()),
        ("broken_jmp.json", model.replace(r#""data": [90.0]"#, r#""data": [7.0]"#).into_bytes()),
        ("broken_truncated.json", model.as_bytes()[..model.len() / 2].to_vec()),
    ]
}

/// Which of the release's three readers take `bytes`.
fn read_akhter(bytes: &[u8]) -> [bool; 3] {
    let pose = StaticPose::from_json(bytes, "seed").ok();
    let model_pose = StaticPose::from_json(static_pose_json(&STANDING, RELEASE_A).as_bytes(), "built-in")
        .expect("the built-in static pose loads");
    [
        pose.is_some(),
        AkhterModel::from_json(bytes, "seed", model_pose).is_ok(),
        TestingSet::from_json(bytes, "seed").is_ok(),
    ]
}

/// Whether `bytes` read as `format` without error, and how many frames.
fn read(bytes: &[u8], format: Format) -> Result<usize, String> {
    let mut r = MotionReader::from_reader(Path::new("seed"), Box::new(Cursor::new(bytes.to_vec())), format)
        .map_err(|e| e.to_string())?;
    let mut frames = 0;
    let mut f = Frame::default();
    while r.next_frame(&mut f).map_err(|e| e.to_string())? {
        frames += 1;
    }
    Ok(frames)
}

/// Seeds named for an error must give one; the others must read.
fn check(name: &str, bytes: &[u8], format: Format) {
    check_result(name, &format.to_string(), read(bytes, format));
}

/// A seed whose name says it is broken must give an error; the others must read.
fn check_result(name: &str, what: &str, result: Result<usize, String>) {
    let broken = ["short", "huge", "extra", "twice", "missing", "broken"].iter().any(|w| name.contains(w));
    match result {
        Ok(n) => assert!(!broken, "{what} seed {name} reads ({n} frames) but should fail"),
        Err(e) => assert!(broken, "{what} seed {name}: {e}"),
    }
}

fn main() -> std::io::Result<()> {
    let root = std::env::args().nth(1).map_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")), PathBuf::from);
    for target in TARGETS {
        let seeds: Vec<(String, Vec<u8>)> = match target.name {
            "h36m" => expmap_seeds(99).into_iter().map(|(n, b)| (n.to_owned(), b)).collect(),
            "cmu_expmap" => expmap_seeds(117).into_iter().map(|(n, b)| (n.to_owned(), b)).collect(),
            "bvh" => bvh_seeds().into_iter().map(|(n, b)| (n.to_owned(), b)).collect(),
            "model" => model_seeds(),
            "asf_amc" => asf_amc_seeds().into_iter().map(|(n, b)| (n.to_owned(), b)).collect(),
            "akhter" => akhter_seeds().into_iter().map(|(n, b)| (n.to_owned(), b)).collect(),
            other => panic!("no seeds for target {other}: add them to seeds.rs"),
        };
        let format = match target.name {
            "h36m" => Some(Format::H36mExpmap),
            "cmu_expmap" => Some(Format::CmuExpmap),
            "bvh" => Some(Format::Bvh),
            _ => None,
        };
        for (name, bytes) in seeds.iter().filter(|_| format.is_some()) {
            check(name, bytes, format.expect("filtered"));
        }
        for (name, bytes) in seeds.iter().filter(|_| target.name == "asf_amc") {
            check_result(name, "asf-amc", read_asf_amc(bytes));
        }
        for (name, bytes) in seeds.iter().filter(|_| target.name == "akhter") {
            let read = read_akhter(bytes);
            let count = read.iter().filter(|&&r| r).count();
            check_result(name, "akhter", if count == 1 { Ok(0) } else { Err(format!("read by {read:?}")) });
        }
        let dir = root.join("corpus").join(target.name);
        std::fs::create_dir_all(&dir)?;
        for (name, bytes) in &seeds {
            std::fs::write(dir.join(format!("seed-{name}")), bytes)?;
        }
        println!("{}: {} seeds in {}", target.name, seeds.len(), dir.display());
    }
    Ok(())
}
