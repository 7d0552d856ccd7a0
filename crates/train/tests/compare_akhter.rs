//! `train compare-akhter` on generated data: a small Akhter & Black release (90° bins) and
//! generated Human3.6M exp-map text for a training and a held-out subject. No shared data.

use joint_limits::glam::{Quat, Vec3};
use joint_limits_akhter::{Bone, BoneVerdict, NotJudgedReason};
use std::fmt::Write as _;
use std::path::Path;
use std::process::Command;
use train::compare::{CompareArgs, PAPER_TABLE_2, Poser, TABLE2_JOINT, Table2Samples, compare};

/// A MATLAB array as the release's JSON writes it.
fn array(shape: &[usize], data: &[f64]) -> String {
    let values: Vec<String> =
        data.iter().map(|x| if x.is_nan() { "NaN".to_owned() } else { format!("{x:?}") }).collect();
    let shape: Vec<String> = shape.iter().map(ToString::to_string).collect();
    format!(r#"{{"shape": [{}], "order": "column-major (MATLAB)", "data": [{}]}}"#, shape.join(", "), values.join(", "))
}

const FIRST: [usize; 16] = [1, 2, 3, 4, 2, 6, 7, 2, 1, 10, 11, 12, 1, 14, 15, 16];

fn edges() -> String {
    let data: Vec<f64> = FIRST.iter().copied().chain(2..=17).map(|x| x as f64).collect();
    array(&[16, 2], &data)
}

/// An upright subject in the release's axes (y up, facing −x, its left along +z).
const STATIC: [[f64; 3]; 17] = [
    [0.0, 0.0, 0.0],
    [0.0, 4.0, 0.0],
    [0.0, 4.5, 3.5],
    [0.0, 0.0, 3.5],
    [-1.0, -3.0, 3.5],
    [0.0, 4.5, -3.5],
    [0.0, 0.0, -3.5],
    [-1.0, -3.0, -3.5],
    [0.0, 7.5, 0.0],
    [0.0, -1.5, 1.4],
    [-0.5, -8.5, 1.4],
    [0.5, -15.0, 1.4],
    [-1.5, -15.5, 1.4],
    [0.0, -1.5, -1.4],
    [-0.5, -8.5, -1.4],
    [0.5, -15.0, -1.4],
    [-1.5, -15.5, -1.4],
];

fn static_pose_json() -> String {
    let si: Vec<f64> = STATIC.iter().flatten().copied().collect();
    let di: Vec<f64> = (0..16).flat_map(|k| (0..3).map(move |c| STATIC[FIRST[k] - 1][c] - STATIC[k + 1][c])).collect();
    format!(
        r#"{{"Si": {}, "edges": {}, "a": {}, "di": {}}}"#,
        array(&[3, 17], &si),
        edges(),
        array(&[3, 1], &[0.997478132770155, 0.0023234903366547, 0.0709364225065005]),
        array(&[3, 16], &di),
    )
}

/// A model of 90° bins (5 azimuth × 3 elevation): every occupancy map set except the bin
/// of azimuth −180°..−90° and negative elevation; every rule accepts the whole sphere.
fn model_json() -> String {
    const AZ: usize = 5;
    const EL: usize = 3;
    let kinds = ["occ", "rule", "occ", "rule", "occ", "occ", "rule", "rule", "occ", "rule", "rule"];
    let n = AZ * EL;
    let occupancy: Vec<f64> = (0..n).map(|i| if i == 0 { 0.0 } else { 1.0 }).collect();
    let plane: Vec<f64> = (0..4).flat_map(|k| (0..n).map(move |_| [0.0, 0.0, 1.0, -2.0][k])).collect();
    let e2: Vec<f64> = (0..3).flat_map(|k| (0..n).map(move |_| if k == 0 { 1.0 } else { 0.0 })).collect();
    let bounds: Vec<f64> = (0..4).flat_map(|k| (0..n).map(move |_| if k % 2 == 0 { -2.0 } else { 2.0 })).collect();
    let cells = |occ: &str, rule: &str| {
        let v: Vec<&str> = kinds.iter().map(|&k| if k == "occ" { occ } else { rule }).collect();
        format!("[{}]", v.join(", "))
    };
    let empty = array(&[1, 0], &[]);
    format!(
        r#"{{"angleSprd": {}, "chlds": {}, "edges": {}, "jmp": {}, "prnts": {}, "sepPlane": {}, "E2": {}, "bounds": {}}}"#,
        cells(&array(&[AZ, EL], &occupancy), &array(&[0, 0], &[])),
        array(&[1, 11], &[3.0, 4.0, 6.0, 7.0, 8.0, 10.0, 11.0, 12.0, 14.0, 15.0, 16.0]),
        edges(),
        array(&[1, 1], &[90.0]),
        array(&[1, 11], &[2.0, 3.0, 5.0, 6.0, 2.0, 9.0, 10.0, 11.0, 13.0, 14.0, 15.0]),
        cells(&empty, &array(&[AZ, EL, 4], &plane)),
        cells(&empty, &array(&[AZ, EL, 3], &e2)),
        cells(&empty, &array(&[AZ, EL, 4], &bounds)),
    )
}

/// A testing set of `poses` (17 points each): `S` is 3 rows per pose and 18 columns, point 9
/// (between the thorax and the head) inserted and dropped again by the reader.
fn testing_set_json(poses: &[[[f64; 3]; 17]]) -> String {
    let rows = 3 * poses.len();
    let mut data = vec![0.0; rows * 18];
    for (k, p) in poses.iter().enumerate() {
        for col in 0..18 {
            let point = match col {
                0..8 => p[col],
                8 => [0.0, 6.0, 0.0],
                _ => p[col - 1],
            };
            for c in 0..3 {
                data[3 * k + c + rows * col] = point[c];
            }
        }
    }
    format!(r#"{{"S": {}}}"#, array(&[rows, 18], &data))
}

/// The release files in `dir`: two upright poses and one whose left upper arm points into the
/// model's empty bin (elbow behind, below and out to the left of the shoulder), so 32 or 31 of
/// the 33 judged bones are valid (the forearm follows the elbow).
fn write_release(dir: &Path) {
    std::fs::create_dir_all(dir).unwrap();
    let mut bent = STATIC;
    bent[3] = [2.0, 0.5, 7.5];
    bent[4] = [1.0, -2.5, 7.5];
    // Named as the release names them; the reader detects gzip by content, not by name.
    std::fs::write(dir.join("jointAngleModel_v2.json.gz"), model_json()).unwrap();
    std::fs::write(dir.join("staticPose.json.gz"), static_pose_json()).unwrap();
    std::fs::write(dir.join("testingSet.json.gz"), testing_set_json(&[STATIC, STATIC, bent])).unwrap();
}

/// Exp-map text whose joints sway by `amplitude` radians.
fn h36m_text(frames: usize, phase: f32, amplitude: f32) -> String {
    let mut s = String::new();
    for f in 0..frames {
        let t = f as f32 * 0.03 + phase;
        let values: Vec<String> = (0..99)
            .map(|c| {
                let v = if c < 6 { 0.0 } else { amplitude * (t * (1.0 + c as f32 * 0.017)).sin() };
                format!("{v:.7}")
            })
            .collect();
        writeln!(s, "{}", values.join(",")).unwrap();
    }
    s
}

fn write_h36m(root: &Path) {
    for (subject, frames, phase, amplitude) in [("S1", 6000, 0.0, 0.8), ("S8", 800, 0.7, 1.2)] {
        let dir = root.join(subject);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("walking_1.txt"), h36m_text(frames, phase, amplitude)).unwrap();
    }
}

fn small_args(release: &Path, data: &Path) -> CompareArgs {
    let mut a = CompareArgs::new();
    a.model = Some(release.to_owned());
    a.data = Some(data.to_owned());
    a.subjects = vec!["S1".into()];
    a.hidden = vec![4];
    a.ensemble = 1;
    a.epochs = 3;
    a.samples = 4000;
    a
}

fn assert_rows_sum_to_100(m: &serde_json::Value, what: &str) {
    let rows = m.as_array().unwrap_or_else(|| panic!("{what}: {m}"));
    assert_eq!(rows.len(), 2, "{what}: {m}");
    for row in rows {
        let v: Vec<f64> = row.as_array().unwrap().iter().map(|x| x.as_f64().expect("a number")).collect();
        assert_eq!(v.len(), 2, "{what}: {m}");
        assert!(v.iter().all(|x| (0.0..=100.0).contains(x)), "{what}: {m}");
        assert!((v[0] + v[1] - 100.0).abs() < 1e-9, "{what}: {m}");
    }
}

#[test]
fn compare_on_generated_data() {
    let dir = tempfile::tempdir().unwrap();
    let (release, data, plots, saved) =
        (dir.path().join("akhter"), dir.path().join("h36m"), dir.path().join("plots"), dir.path().join("limits"));
    write_release(&release);
    write_h36m(&data);
    let mut args = small_args(&release, &data);
    args.plot = Some(plots.clone());
    args.out = Some(saved.clone());
    let c = compare(&args).unwrap();
    let json = serde_json::to_value(&c).unwrap();
    for key in ["testing_set_valid_fraction", "table2", "paper_table2", "heldout_table"] {
        assert!(json.get(key).is_some(), "no {key} in {json}");
    }
    assert_rows_sum_to_100(&json["table2"], "table2");
    assert_rows_sum_to_100(&json["heldout_table"], "heldout_table");
    assert_eq!(json["paper_table2"], serde_json::json!(PAPER_TABLE_2));
    assert_eq!(c.joint, TABLE2_JOINT);
    // The testing set: 3 poses, 33 judged bones, the bent arm's upper arm invalid.
    let ts = c.testing_set;
    assert_eq!((ts.poses, ts.judged_bones), (3, 33));
    assert!(ts.valid_bones == 31 || ts.valid_bones == 32, "{ts:?}");
    assert!((c.testing_set_valid_fraction - ts.valid_bones as f64 / 33.0).abs() < 1e-12);
    // Every compared joint: both matrices' rows sum to 100, counts add up.
    assert_eq!(c.joints.len(), 3);
    for j in &c.joints {
        assert_rows_sum_to_100(&serde_json::to_value(j.table2.percent()).unwrap(), &j.joint);
        assert_eq!(j.table2.judged() + j.table2.not_judged, 300, "{}: the 15 % test split of 2000", j.joint);
        assert_eq!(j.heldout.judged() + j.heldout.not_judged, 800, "{}", j.joint);
        let w = j.table2_disagreement;
        assert_eq!(w.samples, j.table2.counts[1][0], "{}", j.joint);
        assert!(w.beyond_pi + w.twist_only <= w.samples, "{}: {w:?}", j.joint);
        let s = j.swing.some_twist;
        assert!(s.map_disk <= s.net_disk + 0.5 && s.theirs_disk > 0.0 && s.theirs_disk <= 1.0, "{}: {s:?}", j.joint);
        let png = plots.join(format!("{}_swing_regions.png", j.joint));
        assert!(std::fs::metadata(&png).unwrap().len() > 10_000, "{}", png.display());
    }
    // The limits were built from S1 alone, and say so.
    assert_eq!(c.limits.subjects, ["S1"]);
    assert_eq!((c.heldout_subject.as_str(), c.heldout_frames, c.base_frames), ("S8", 800, 6000));

    // The saved limits judge S8 the same when passed back, Table 2 on as many samples drawn
    // independently of their training; limits that saw S8 are refused.
    let mut again = small_args(&release, &data);
    again.limits = Some(saved.to_str().unwrap().parse().unwrap());
    let d = compare(&again).unwrap();
    assert_eq!((c.table2_samples, d.table2_samples), (Table2Samples::OwnTestSplit, Table2Samples::Independent));
    assert_eq!(serde_json::to_value(&d).unwrap()["table2_samples"], "independent");
    assert_eq!(json["table2_samples"], "own_test_split");
    for (a, b) in d.joints.iter().zip(&c.joints) {
        assert_eq!(a.heldout, b.heldout, "{}", a.joint);
        assert_eq!(a.table2.judged() + a.table2.not_judged, 300, "{}", a.joint);
    }
    assert_eq!(d.heldout_table.map(|r| r.map(f64::to_bits)), c.heldout_table.map(|r| r.map(f64::to_bits)));
    let mut seen = again.clone();
    seen.heldout = "S1".into();
    seen.subjects = vec!["S8".into()];
    let e = format!("{:#}", compare(&seen).unwrap_err());
    assert!(e.contains("including the held-out subject S1"), "{e}");
    let mut overlap = small_args(&release, &data);
    overlap.subjects = vec!["S1".into(), "S8".into()];
    let e = format!("{:#}", compare(&overlap).unwrap_err());
    assert!(e.contains("includes the held-out subject S8"), "{e}");
    // A missing release says what to pass.
    let e = format!("{:#}", compare(&small_args(&dir.path().join("none"), &data)).unwrap_err());
    assert!(e.contains("pass --model DIR"), "{e}");
}

#[test]
fn the_h36m_rest_pose_is_degenerate_for_their_shoulder_frame() {
    // At rest both collar bones and arms of the H36M skeleton point straight up from the
    // neck: both shoulder points coincide, so their shoulder frame (and every upper-body
    // verdict) is undefined there; hence a mean pose, not the rest pose, as the base.
    let dir = tempfile::tempdir().unwrap();
    write_release(dir.path());
    let model = joint_limits_akhter::AkhterModel::load(dir.path()).unwrap();
    let skeleton = joint_limits::Skeleton::h36m();
    let poser = Poser::new(&skeleton, &model).unwrap();
    let n = skeleton.len();
    let (mut p, mut g) = (vec![Vec3::ZERO; n], vec![Quat::IDENTITY; n]);
    let rest = vec![Quat::IDENTITY; n];
    let v = poser.verdict(&rest, Bone::LeftUpperArm, &mut p, &mut g).unwrap();
    assert_eq!(v, BoneVerdict::NotJudged(NotJudgedReason::Degenerate));
    // The collars turned out to the sides (as in real frames): judged, and the thigh is judged at rest.
    let mut apart = rest.clone();
    apart[skeleton.index_of("LeftShoulder").unwrap()] = Quat::from_rotation_z(-1.4);
    apart[skeleton.index_of("RightShoulder").unwrap()] = Quat::from_rotation_z(1.4);
    assert!(!matches!(poser.verdict(&apart, Bone::LeftUpperArm, &mut p, &mut g).unwrap(), BoneVerdict::NotJudged(_)));
    assert!(!matches!(poser.verdict(&rest, Bone::RightThigh, &mut p, &mut g).unwrap(), BoneVerdict::NotJudged(_)));
    assert!(poser.verdict(&rest[1..], Bone::RightThigh, &mut p, &mut g).is_err());
}

#[test]
fn the_command_prints_the_json_contract_and_explains_its_figures() {
    let dir = tempfile::tempdir().unwrap();
    let (release, data) = (dir.path().join("akhter"), dir.path().join("h36m"));
    write_release(&release);
    write_h36m(&data);
    let out = Command::new(env!("CARGO_BIN_EXE_train"))
        .args(["compare-akhter", "--json", "--subjects", "S1", "--hidden", "4", "--ensemble", "1", "--epochs", "2"])
        .args(["--samples", "4000", "--threads", "1", "--model"])
        .arg(&release)
        .arg("--data")
        .arg(&data)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let keys: Vec<&str> = json.as_object().unwrap().keys().map(String::as_str).collect();
    for key in ["testing_set_valid_fraction", "table2", "paper_table2", "heldout_table"] {
        assert!(keys.contains(&key), "{keys:?}");
    }
    assert_rows_sum_to_100(&json["table2"], "table2");
    assert!(json["testing_set_valid_fraction"].as_f64().unwrap() > 0.9);
    let help = Command::new(env!("CARGO_BIN_EXE_train")).args(["compare-akhter", "--help"]).output().unwrap();
    let help = String::from_utf8_lossy(&help.stdout);
    for figure in ["testing set", "Table 2", "held out", "swing regions", "LeftArm", "LeftShoulder"] {
        assert!(help.contains(figure), "--help does not explain {figure}:\n{help}");
    }
    let missing = Command::new(env!("CARGO_BIN_EXE_train"))
        .args(["compare-akhter", "--model"])
        .arg(dir.path().join("none"))
        .arg("--data")
        .arg(&data)
        .output()
        .unwrap();
    assert!(!missing.status.success());
    assert!(String::from_utf8_lossy(&missing.stderr).contains("pass --model DIR"));
}

/// Arguments checked before the work, and outputs written only when everything succeeded.
#[test]
fn bad_subjects_and_output_folders_are_refused_before_the_work_and_the_set_is_written_last() {
    let dir = tempfile::tempdir().unwrap();
    let (release, data) = (dir.path().join("akhter"), dir.path().join("h36m"));
    write_release(&release);
    write_h36m(&data);
    let error = |args: &CompareArgs| format!("{:#}", compare(args).unwrap_err());
    let mut unknown = small_args(&release, &data);
    unknown.subjects = vec!["S1".into(), "S99".into()];
    assert!(
        error(&unknown).ends_with("no files of the subject(s) S99; its subjects are S1, S8"),
        "{}",
        error(&unknown)
    );
    unknown.subjects = vec!["S1".into(), "S1".into()];
    assert_eq!(error(&unknown), "the subject S1 is named twice; name each once");

    // A set saved earlier, then runs that must leave it as it was.
    let saved = dir.path().join("limits");
    let mut first = small_args(&release, &data);
    first.out = Some(saved.clone());
    compare(&first).unwrap();
    let before: Vec<Vec<u8>> = ["LeftArm.jlim", "LeftShoulder.jlim", "RightUpLeg.jlim"]
        .map(|f| std::fs::read(saved.join(f)).unwrap())
        .to_vec();
    let mut again = small_args(&release, &data);
    again.out = Some(saved.clone());
    again.seed = 7;
    // Pictures into a set, the one to write or another, and a picture's name taken by a
    // folder: refused at once.
    again.plot = Some(saved.join("plots"));
    assert!(error(&again).contains("limits is a set of limits (it holds manifest.jlset)"), "{}", error(&again));
    let mut fresh = again.clone();
    fresh.out = Some(dir.path().join("new"));
    fresh.plot = Some(dir.path().join("new/plots"));
    assert!(error(&fresh).contains("lies in the --out set, which holds only limits"), "{}", error(&fresh));
    assert!(!dir.path().join("new").exists());
    let plots = dir.path().join("plots");
    std::fs::create_dir_all(plots.join("LeftArm_swing_regions.png")).unwrap();
    again.plot = Some(plots.clone());
    assert!(error(&again).contains("LeftArm_swing_regions.png is a folder"), "{}", error(&again));
    // A held-out subject whose data cannot be read fails after the training: the set stays.
    std::fs::write(data.join("S8").join("walking_2.txt"), "1 2 3\n").unwrap();
    again.plot = None;
    assert!(error(&again).contains("walking_2.txt"), "{}", error(&again));
    let after: Vec<Vec<u8>> = ["LeftArm.jlim", "LeftShoulder.jlim", "RightUpLeg.jlim"]
        .map(|f| std::fs::read(saved.join(f)).unwrap())
        .to_vec();
    assert!(before == after, "the saved set was replaced by a run that failed");
}

/// A pose whose bones have no length cannot be judged, so its bones are not counted as judged.
#[test]
fn bones_the_method_cannot_judge_are_not_counted_as_judged() {
    let dir = tempfile::tempdir().unwrap();
    let release = dir.path().join("akhter");
    write_release(&release);
    std::fs::write(release.join("testingSet.json.gz"), testing_set_json(&[STATIC, [[1.0, 2.0, 3.0]; 17]])).unwrap();
    let model = joint_limits_akhter::AkhterModel::load(&release).unwrap();
    let ts = train::compare::testing_set_figure(&model, &release).unwrap();
    assert_eq!((ts.poses, ts.judged_bones, ts.valid_bones), (2, 11, 11), "{ts:?}");
}
