//! The viewer binary's own command line, where no window is opened.

use std::process::Command;

fn viewer() -> Command {
    Command::new(env!("CARGO_BIN_EXE_viewer"))
}

#[test]
fn help_to_a_full_disk_is_an_error_and_a_bad_argument_exits_2() {
    let out = viewer().arg("--help").output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&out.stdout).contains("Interactive joint-limit validator"));
    let out = viewer().args(["--size", "nope"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--size"));
    let Ok(full) = std::fs::OpenOptions::new().write(true).open("/dev/full") else { return };
    for args in ["--help", "--version"] {
        let out = viewer().arg(args).stdout(full.try_clone().unwrap()).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args}: {err}");
        assert!(err.starts_with("error: cannot write to stdout: "), "{args}: {err}");
    }
}
