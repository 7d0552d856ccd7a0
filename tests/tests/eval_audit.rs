//! `train eval` and `train audit` on generated data, and on the shared H36M data in CI.

use indicatif::ProgressBar;
use joint_limits::shipped::LimitsArg;
use joint_limits::{Grid, JointModel, Judge, LimitsMode, Provenance};
use joint_limits_tests::{another_persons_bvh, shared_data};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use train::audit::{AuditArgs, audit};
use train::data::build_maps;
use train::eval::evaluate;
use train::maps::MapsArgs;
use train::scan::JudgedData;

/// H36M exp-map text whose joints sway smoothly; frame `spike` (if any) turns LeftArm
/// (joint 17, columns 54..57) by 3 rad about x.
fn h36m_text(frames: usize, phase: f32, spike: Option<usize>) -> String {
    let mut s = String::new();
    for f in 0..frames {
        let t = f as f32 * 0.03 + phase;
        let values: Vec<String> = (0..99)
            .map(|c| {
                let v = if c < 6 { 0.0 } else { 0.4 * (t * (1.0 + c as f32 * 0.017)).sin() };
                let v = if spike == Some(f) && c == 54 { 3.0 } else { v };
                format!("{v:.7}")
            })
            .collect();
        writeln!(s, "{}", values.join(",")).unwrap();
    }
    s
}

/// Builds the paper's maps of `files` into `out` as `train maps` does.
fn build_paper(files: &[PathBuf], out: &Path) {
    let build = build_maps(files, None, Grid::PAPER, &ProgressBar::hidden()).unwrap();
    for (spec, builder) in build.specs.iter().zip(&build.builders) {
        let model = JointModel::from_map(spec.clone(), builder.build(), Provenance::default());
        model.save(out.join(format!("{}.jlim", spec.name()))).unwrap();
    }
}

fn folder(dir: &Path) -> Option<LimitsArg> {
    Some(LimitsArg::Folder(dir.to_owned()))
}

#[test]
fn eval_and_audit_on_generated_data() {
    let dir = tempfile::tempdir().unwrap();
    let train = dir.path().join("train");
    let train_files = [train.join("S1/walk.txt"), train.join("S3/walk.txt")];
    let test_file = dir.path().join("test/S2/walk.txt");
    for (p, text) in [
        (&train_files[0], h36m_text(3000, 0.0, None)),
        (&train_files[1], h36m_text(3000, 0.35, None)),
        (&test_file, h36m_text(500, 0.7, Some(123))),
    ] {
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, text).unwrap();
    }
    let calibrated = dir.path().join("calibrated");
    let mut args = MapsArgs::new(&train, &calibrated);
    args.limits = LimitsMode::Calibrated;
    train::maps::build(&args).unwrap();
    let paper = dir.path().join("paper");
    build_paper(&train_files, &paper);

    let eval = |data: &Path, limits: &Path| evaluate(&JudgedData::new(data, folder(limits)), 20_000, 3).unwrap().joints;
    // Calibrated limits keep about the coverage asked of the frames they were built from.
    let own = eval(&train, &calibrated);
    assert_eq!(own.len(), 14);
    assert!(own.iter().all(|j| j.frames == 6000 && j.map_accept >= 0.98), "{own:?}");
    // On another person's frames they accept at least as much as the paper's map, and are looser.
    let (c, p) = (eval(&test_file, &calibrated), eval(&test_file, &paper));
    for (c, p) in c.iter().zip(&p) {
        assert!(c.map_accept >= p.map_accept, "{}: {} < {}", c.joint, c.map_accept, p.map_accept);
        assert!(c.map_volume >= p.map_volume && c.map_volume < 0.5, "{}", c.joint);
        assert!(c.net_accept.is_none());
        // The calibrated curve: acceptance and volume grow with the coverage, and the level in
        // use gives the map's own figures.
        assert!(p.curve.is_empty());
        assert!(c.curve.len() >= 7, "{:?}", c.curve);
        assert!(c.curve.windows(2).all(|w| w[0].coverage < w[1].coverage && w[0].accept <= w[1].accept));
        assert!(c.curve.windows(2).all(|w| w[0].volume <= w[1].volume));
        let used: Vec<_> = c.curve.iter().filter(|p| p.chosen).collect();
        assert_eq!(used.len(), 1);
        assert_eq!(
            (used[0].coverage, used[0].accept, used[0].volume),
            (0.99, c.map_accept, c.map_volume),
            "{}",
            c.joint
        );
    }

    // The trade-off pictures: one per joint, the calibrated curve with the paper's map beside it.
    let evaluations: Vec<_> = [&calibrated, &paper]
        .iter()
        .map(|l| evaluate(&JudgedData::new(&test_file, folder(l)), 20_000, 3).unwrap())
        .collect();
    let plots = dir.path().join("plots");
    train::plot::tradeoffs(&evaluations, &plots).unwrap();
    let png = std::fs::read(plots.join("LeftArm_tradeoff.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert_eq!((&png[16..20], &png[20..24]), (&1000u32.to_be_bytes()[..], &720u32.to_be_bytes()[..]));
    assert_eq!(std::fs::read_dir(&plots).unwrap().count(), 14);

    let a = audit(&AuditArgs {
        input: JudgedData::new(&test_file, folder(&calibrated)),
        judge: None,
        top: 500,
        json: false,
    })
    .unwrap();
    assert_eq!(a.judge, Judge::Map, "no discriminators: judged by the maps");
    assert_eq!(a.frames, 500);
    let spike = a.worst.iter().find(|f| f.frame == 123).expect("the spiked frame is flagged");
    assert!(spike.invalid.contains(&"LeftArm".to_owned()), "{spike:?}");
    assert!((spike.time_s - 123.0 / 50.0).abs() < 1e-9);
    let left_arm = a.joints.iter().find(|j| j.joint == "LeftArm").unwrap();
    assert!(left_arm.outside >= 1);
    assert_eq!(a.files[0].frames, 500);
    // Asking for discriminators that are not there is an error that says what to do.
    let e = audit(&AuditArgs {
        input: JudgedData::new(&test_file, folder(&calibrated)),
        judge: Some(Judge::Discriminator),
        top: 5,
        json: false,
    })
    .unwrap_err();
    assert!(format!("{e:#}").contains("--judge map"), "{e:#}");
}

#[test]
fn eval_and_audit_shipped_limits_on_s8() {
    let Some(s8) = shared_data("h36m/S8") else { return };
    let limits = Some("h36m/calibrated".parse::<LimitsArg>().unwrap());
    let e = evaluate(&JudgedData::new(&s8, limits.clone()), 20_000, 1).unwrap();
    assert_eq!(e.limits, "shipped h36m/calibrated");
    let eval = e.joints;
    assert_eq!(eval.len(), 14);
    // S8 is among the subjects the shipped limits were built from, calibrated to accept 99 %
    // of an unseen subject's frames: they keep more of its own.
    for j in &eval {
        assert!(j.map_accept >= 0.99, "{}: {}", j.joint, j.map_accept);
        // Their discriminators learned their region: within 15 % of the map's volume.
        let ratio = j.net_volume.unwrap() / j.map_volume;
        assert!((0.85..1.15).contains(&ratio), "{}: net volume {ratio} × the map's", j.joint);
        assert!(j.net_accept.unwrap() > 0.9, "{}: {:?}", j.joint, j.net_accept);
        // The help's reading of the boundary column: calibrated maps accept about half of the
        // near-boundary rotations (46-60 % at 10^6 samples).
        let valid = j.boundary_valid.unwrap();
        assert!((0.40..0.66).contains(&valid), "{}: {valid} of the near-boundary rotations valid", j.joint);
    }
    let a = audit(&AuditArgs { input: JudgedData::new(&s8, limits), judge: None, top: 10, json: false }).unwrap();
    assert_eq!(a.judge, Judge::Discriminator);
    assert_eq!(a.worst.len().min(10), a.worst.len());
    assert_eq!(a.frames, eval[0].frames);
}

/// A BVH of one three-DoF joint, `Leg`, swaying up to 20° about x, at `frame_time` seconds a
/// frame; frame `spike` (if any) bends it 150°.
fn bvh_text(frames: usize, frame_time: f32, spike: Option<usize>) -> String {
    let mut s = format!(
        "HIERARCHY\nROOT Hips\n{{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n  \
         JOINT Leg\n  {{\n    OFFSET 0 -2 0\n    CHANNELS 3 Xrotation Zrotation Yrotation\n    End Site\n    {{\n      \
         OFFSET 0 -3 0\n    }}\n  }}\n}}\nMOTION\nFrames: {frames}\nFrame Time: {frame_time}\n"
    );
    for f in 0..frames {
        let x = if spike == Some(f) { 150.0 } else { 20.0 * (f as f32 * 0.05).sin() };
        writeln!(s, "0 0 0 0 0 0 {x:.4} {:.4} 0", 5.0 * (f as f32 * 0.03).cos()).unwrap();
    }
    s
}

#[test]
fn audit_times_each_file_at_its_own_frame_rate() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    std::fs::create_dir_all(&data).unwrap();
    std::fs::write(data.join("a.bvh"), bvh_text(2400, 1.0 / 120.0, None)).unwrap();
    std::fs::write(data.join("b.bvh"), bvh_text(300, 0.01, Some(156))).unwrap();
    let maps = dir.path().join("maps");
    train::maps::build(&MapsArgs::new(&data.join("a.bvh"), &maps)).unwrap();
    let a = audit(&AuditArgs { input: JudgedData::new(&data, folder(&maps)), judge: None, top: 10_000, json: false })
        .unwrap();
    let spike = a.worst.iter().find(|w| w.file.ends_with("b.bvh") && w.frame == 156).expect("the bent frame");
    let worst = &a.worst[0];
    assert_eq!(
        a.open_worst.as_deref(),
        Some(
            format!(
                "cargo run --release -p viewer -- {} --frame {} --limits {} --judge map",
                worst.file.display(),
                worst.frame,
                maps.display()
            )
            .as_str()
        ),
        "the viewer opens the worst frame, judged by the maps as the audit was"
    );
    assert_eq!(spike.invalid, ["Leg"]);
    assert!((spike.time_s - 1.56).abs() < 1e-4, "{} s: b.bvh plays at 100 Hz", spike.time_s);
    for w in a.worst.iter().filter(|w| w.file.ends_with("a.bvh")) {
        assert!((w.time_s - w.frame as f64 / 120.0).abs() < 1e-4, "{w:?}");
    }
    // Without --limits, no shipped set fits this skeleton: the error names the file it read.
    let e = evaluate(&JudgedData::new(&data, None), 1000, 1).err().unwrap();
    assert!(
        format!("{e:#}")
            .starts_with(&format!("{}: --limits not given: no shipped limits fit", data.join("a.bvh").display())),
        "{e:#}"
    );
}

#[test]
fn another_persons_bvh_is_judged_by_the_shipped_limits_through_its_rest_pose() {
    let Some(s8) = shared_data("h36m/S8") else { return };
    let take = s8.join("walking_1.txt.gz");
    let motion = joint_limits::Motion::read(&take, None).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let (one, two) = (dir.path().join("people/a.bvh"), dir.path().join("people/b.bvh"));
    std::fs::create_dir(dir.path().join("people")).unwrap();
    std::fs::write(&one, another_persons_bvh(&motion, 1.0)).unwrap();
    std::fs::write(&two, another_persons_bvh(&motion, -0.6)).unwrap();
    let read = joint_limits::Motion::read(&one, None).unwrap();
    let paper = "h36m/paper".parse::<LimitsArg>().unwrap();
    // As it is, the person's skeleton does not fit the limits: its bones point other ways.
    assert!(paper.load().unwrap().bind(&read.skeleton).is_err());
    let original = evaluate(&JudgedData::new(&take, Some(paper.clone())), 20_000, 1).unwrap();
    assert_eq!(original.joints.len(), 14);
    // Named in full, by its method, or by default, the shipped paper set judges it.
    for limits in [Some(paper.clone()), Some("paper".parse().unwrap()), None] {
        let converted = evaluate(&JudgedData::new(&one, limits.clone()), 20_000, 1).unwrap();
        assert_eq!(converted.limits, "shipped h36m/paper (data converted to the h36m rest pose)", "{limits:?}");
        // The same physical motion, so the same verdicts, but for frames a rounding of the
        // BVH's six decimals moves across a boundary.
        for (a, b) in original.joints.iter().zip(&converted.joints) {
            assert_eq!((&a.joint, a.frames), (&b.joint, b.frames));
            let frames = a.frames as f64;
            for (x, y) in [(a.map_accept, b.map_accept), (a.net_accept.unwrap(), b.net_accept.unwrap())] {
                assert!(((x - y) * frames).abs() <= 2.0, "{}: {x} vs {y}", a.joint);
            }
        }
    }
    // Limits of another skeleton say why they cannot convert it, and which can.
    let e = evaluate(&JudgedData::new(&one, Some("cmu/paper".parse().unwrap())), 1_000, 1).err().unwrap();
    let e = format!("{e:#}");
    assert!(e.contains("nor through its rest pose: the engine skeleton has no joint 'LHipJoint'"), "{e}");
    assert!(
        e.contains(
            "shipped sets that fit it: h36m/calibrated (through its rest pose), h36m/paper (through its rest pose)"
        ),
        "{e}"
    );
    // A folder of two people, each file converted from its own rest pose.
    let both = evaluate(&JudgedData::new(&dir.path().join("people"), None), 20_000, 1).unwrap();
    for (a, b) in original.joints.iter().zip(&both.joints) {
        assert_eq!(b.frames, 2 * a.frames);
        assert!(((a.map_accept - b.map_accept) * b.frames as f64).abs() <= 4.0, "{}", a.joint);
    }
    // A folder of the original take and the person, in either order: each file as it is where
    // the limits fit it, else through its own rest pose.
    for (take_name, person_name) in [("a.txt.gz", "b.bvh"), ("b.txt.gz", "a.bvh")] {
        let mixed = dir.path().join(format!("mixed-{person_name}"));
        std::fs::create_dir(&mixed).unwrap();
        std::fs::copy(&take, mixed.join(take_name)).unwrap();
        std::fs::copy(&one, mixed.join(person_name)).unwrap();
        let both = evaluate(&JudgedData::new(&mixed, None), 20_000, 1).unwrap();
        assert_eq!(both.limits, "shipped h36m/paper (1 of 2 files converted to the h36m rest pose)");
        for (a, b) in original.joints.iter().zip(&both.joints) {
            assert_eq!(b.frames, 2 * a.frames);
            assert!(((a.map_accept - b.map_accept) * b.frames as f64).abs() <= 4.0, "{}", a.joint);
        }
    }
    // With --retarget, every file must be in a built-in skeleton exactly: the person's is not
    // converted, as it would not be alone.
    let mixed = dir.path().join("mixed-b.bvh");
    let retargeted = JudgedData {
        retarget: Some(joint_limits::KnownSkeleton::CmuExpmap),
        ..JudgedData::new(&mixed, Some(paper.clone()))
    };
    let e = format!("{:#}", evaluate(&retargeted, 1_000, 1).err().unwrap());
    assert!(e.starts_with(&format!("{}: its skeleton differs from that of ", mixed.join("b.bvh").display())), "{e}");
    assert!(e.ends_with("; scan one data set at a time"), "{e}");
    // A file of another skeleton in the folder is named, with why it cannot be converted.
    let other = dir.path().join("mixed-b.bvh");
    std::fs::write(other.join("c.txt"), format!("{}\n", vec!["0"; 117].join(","))).unwrap();
    let e = format!("{:#}", evaluate(&JudgedData::new(&other, None), 1_000, 1).err().unwrap());
    let c = other.join("c.txt");
    assert!(
        e.starts_with(&format!(
            "{}: its skeleton differs from that of {} (",
            c.display(),
            other.join("a.txt.gz").display()
        )),
        "{e}"
    );
    assert!(e.contains("), nor can it be converted through its rest pose (the engine skeleton has no joint "), "{e}");
    // The audit judges it too, and names the viewer command that opens its worst frame, which
    // the viewer converts as the audit did.
    let a = audit(&AuditArgs { input: JudgedData::new(&one, Some(paper)), judge: None, top: 5, json: false }).unwrap();
    assert_eq!(a.frames as u64, original.joints[0].frames);
    let command = a.open_worst.unwrap();
    let frame = a.worst[0].frame;
    assert!(command.ends_with(&format!("a.bvh --frame {frame} --limits h36m/paper")), "{command}");
}
