//! The `train` binary as an installed copy runs it: copied out of the build tree and run from an
//! unrelated folder, it finds its shipped limits inside itself (even beside a folder of the
//! same name), writes its default outputs under the folder it runs in, and names a missing
//! limits folder as such.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Exp-map text of `frames` frames: every joint swaying a little about its rest pose.
fn h36m_text(frames: usize) -> String {
    (0..frames)
        .map(|f| {
            let row: Vec<String> =
                (0..99)
                    .map(|c| {
                        if c < 6 { "0".into() } else { format!("{:.7}", 0.05 * ((f * 31 + c * 7) as f32 * 0.01).sin()) }
                    })
                    .collect();
            row.join(",") + "\n"
        })
        .collect()
}

/// A copy of the `train` binary in its own folder, as `cargo install` leaves one.
fn installed(root: &Path) -> PathBuf {
    let bin = root.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    let copy = bin.join("train");
    std::fs::copy(env!("CARGO_BIN_EXE_train"), &copy).unwrap();
    copy
}

fn run(train: &Path, cwd: &Path, args: &[&str]) -> Output {
    Command::new(train)
        .args(args)
        .current_dir(cwd)
        .env_remove("JOINT_LIMITS_DATA")
        .env("CI", "true")
        .output()
        .expect("the copied binary runs")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

#[test]
fn a_copied_binary_runs_from_another_folder_on_its_embedded_limits() {
    let root = tempfile::tempdir().unwrap();
    let train = installed(root.path());
    let elsewhere = root.path().join("elsewhere");
    std::fs::create_dir_all(&elsewhere).unwrap();
    let data = root.path().join("take.txt");
    std::fs::write(&data, h36m_text(200)).unwrap();
    // A folder named as the default shipped set, with nothing in it: a default is the shipped
    // set whatever the folder holds (`--limits h36m/paper` would name this folder).
    std::fs::create_dir_all(elsewhere.join("h36m/paper")).unwrap();

    let out = run(&train, &elsewhere, &["eval", "--data", data.to_str().unwrap(), "--samples", "2000"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let stdout = text(&out.stdout);
    assert!(stdout.contains("Limits `shipped h36m/paper`") && stdout.contains("| RightUpLeg |"), "{stdout}");

    // The default output folder is joint-limits/ under the folder it runs in, and is printed.
    let out = run(
        &train,
        &elsewhere,
        &["--joint", "RightUpLeg", "--hidden", "4", "--ensemble", "1", "--epochs", "1", "--samples", "4000"],
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    let written = elsewhere.join("joint-limits/discriminators/RightUpLeg.jlim");
    assert!(written.is_file(), "{}", text(&out.stderr));
    assert!(text(&out.stderr).contains(&written.display().to_string()), "{}", text(&out.stderr));
    assert!(!elsewhere.join("target").exists(), "nothing under ./target");
    let small = ["--region-samples", "1000", "--fit-samples", "1000", "--volume-samples", "1000"];
    let out = run(&train, &elsewhere, &[&["export", "--format", "constraints", "--json"][..], &small].concat());
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(text(&out.stdout).starts_with(r#"{"limits":"shipped h36m/paper""#), "{}", text(&out.stdout));

    // A missing limits folder is reported as a missing folder, with what to pass instead.
    let out = run(&train, &elsewhere, &["eval", "--data", data.to_str().unwrap(), "--limits", "/no/such/limits"]);
    assert!(!out.status.success());
    let stderr = text(&out.stderr);
    assert!(stderr.contains("'/no/such/limits' is no such folder, nor a shipped set"), "{stderr}");
    assert!(stderr.contains("h36m/paper"), "the shipped sets are listed: {stderr}");
    // And so for the maps a joint is learned from.
    let out = run(&train, &elsewhere, &["--joint", "RightUpLeg", "--maps", "/no/such/maps"]);
    assert!(!out.status.success() && text(&out.stderr).contains("is no such folder"), "{}", text(&out.stderr));
}
