//! `train eval` and `train audit` on generated data, and on the shared H36M data in CI.

use indicatif::ProgressBar;
use joint_limits::shipped::LimitsArg;
use joint_limits::{Grid, JointModel, Judge, Provenance, RobustParams};
use joint_limits_tests::shared_data;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use train::audit::{AuditArgs, audit};
use train::data::build_maps;
use train::eval::{EvalArgs, evaluate};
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

/// Builds limits from `files` into `out` as `train maps` does: the paper's, or the robust
/// mode's with `robust`.
fn build_limits(files: &[PathBuf], out: &Path, robust: Option<RobustParams>) {
    let build = build_maps(files, None, Grid::PAPER, &ProgressBar::hidden()).unwrap();
    for (spec, builder) in build.specs.iter().zip(&build.builders) {
        let map = robust.map_or_else(|| builder.build(), |p| builder.build_robust(p));
        let model = JointModel::from_map(spec.clone(), map, Provenance::default());
        model.save(out.join(format!("{}.jlim", spec.name()))).unwrap();
    }
}

fn folder(dir: &Path) -> Option<LimitsArg> {
    Some(LimitsArg::Folder(dir.to_owned()))
}

#[test]
fn eval_and_audit_on_generated_data() {
    let dir = tempfile::tempdir().unwrap();
    let train_file = dir.path().join("S1/walk.txt");
    let test_file = dir.path().join("S2/walk.txt");
    for (p, text) in [(&train_file, h36m_text(3000, 0.0, None)), (&test_file, h36m_text(500, 0.7, Some(123)))] {
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, text).unwrap();
    }
    let robust = dir.path().join("robust");
    build_limits(
        std::slice::from_ref(&train_file),
        &robust,
        Some(RobustParams { sigma_bins: 3.0, min_density: 1.0, k: 3.0 }),
    );
    let paper = dir.path().join("paper");
    build_limits(std::slice::from_ref(&train_file), &paper, None);

    let eval = |data: &Path, limits: &Path| {
        evaluate(&EvalArgs { input: JudgedData::new(data, folder(limits)), samples: 20_000, seed: 3, json: false })
            .unwrap()
            .0
    };
    // The robust mode keeps every frame it was built from.
    let own = eval(&train_file, &robust);
    assert_eq!(own.len(), 14);
    assert!(own.iter().all(|j| j.frames == 3000 && j.map_accept == 1.0), "{own:?}");
    // On other frames the robust map accepts at least as much as the paper's, and is looser.
    let (r, p) = (eval(&test_file, &robust), eval(&test_file, &paper));
    for (r, p) in r.iter().zip(&p) {
        assert!(r.map_accept >= p.map_accept, "{}: {} < {}", r.joint, r.map_accept, p.map_accept);
        assert!(r.map_volume >= p.map_volume && r.map_volume < 0.5, "{}", r.joint);
        assert!(r.net_accept.is_none());
    }

    let a = audit(&AuditArgs { input: JudgedData::new(&test_file, folder(&robust)), judge: None, top: 5, json: false })
        .unwrap();
    assert_eq!(a.judge, Judge::Map, "no discriminators: judged by the maps");
    assert_eq!(a.frames, 500);
    assert_eq!(a.worst[0].frame, 123, "{:?}", a.worst);
    assert!(a.worst[0].invalid.contains(&"LeftArm".to_owned()));
    assert!((a.worst[0].time_s - 123.0 / 50.0).abs() < 1e-9);
    let left_arm = a.joints.iter().find(|j| j.joint == "LeftArm").unwrap();
    assert!(left_arm.outside >= 1);
    assert_eq!(a.files[0].frames, 500);
    // Asking for discriminators that are not there is an error that says what to do.
    let e = audit(&AuditArgs {
        input: JudgedData::new(&test_file, folder(&robust)),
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
    let limits = Some("h36m/robust".parse::<LimitsArg>().unwrap());
    let (eval, label) =
        evaluate(&EvalArgs { input: JudgedData::new(&s8, limits.clone()), samples: 20_000, seed: 1, json: false })
            .unwrap();
    assert_eq!(label, "shipped h36m/robust");
    assert_eq!(eval.len(), 14);
    // S8 is among the subjects the shipped limits were built from: the robust mode keeps
    // every one of its frames.
    for j in &eval {
        assert_eq!(j.map_accept, 1.0, "{}", j.joint);
        assert!(j.net_accept.unwrap() > 0.9, "{}: {:?}", j.joint, j.net_accept);
    }
    let a = audit(&AuditArgs { input: JudgedData::new(&s8, limits), judge: None, top: 10, json: false }).unwrap();
    assert_eq!(a.judge, Judge::Discriminator);
    assert_eq!(a.worst.len().min(10), a.worst.len());
    assert_eq!(a.frames, eval[0].frames);
}
