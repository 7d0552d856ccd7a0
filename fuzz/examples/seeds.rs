//! Writes the seed corpus of every target: small valid (and a few typically broken) files
//! made by this program, never copied data.
//!
//! `cargo run --release --example seeds [-- FOLDER]` writes `FOLDER/corpus/<target>/seed-*` (default: this crate's folder);
//! the same files every run.

use joint_limits::{
    Activation, CalibrationOptions, Discriminator, DiscriminatorWeights, Grid, JointModel, JointSpec, LookupMap,
    LookupMapBuilder, Metrics, Provenance, Skeleton, SubjectCounts, SwingTwist, VoxelCounts, calibrate,
};
use joint_limits::{Format, Frame, MotionReader};
use joint_limits_fuzz::{TARGETS, file_of_payload};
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
    let broken = ["short", "huge", "extra", "twice"].iter().any(|w| name.contains(w));
    match read(bytes, format) {
        Ok(n) => assert!(!broken, "{format} seed {name} reads ({n} frames) but should fail"),
        Err(e) => assert!(broken, "{format} seed {name}: {e}"),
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
        let dir = root.join("corpus").join(target.name);
        std::fs::create_dir_all(&dir)?;
        for (name, bytes) in &seeds {
            std::fs::write(dir.join(format!("seed-{name}")), bytes)?;
        }
        println!("{}: {} seeds in {}", target.name, seeds.len(), dir.display());
    }
    Ok(())
}
