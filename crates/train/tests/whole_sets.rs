//! The real `train` binary writes every limits folder whole: stopped by SIGKILL or Ctrl-C, or
//! failing part-way on a full disk, it leaves the previous set byte for byte, and the next run
//! removes what a kill left; `eval` and `audit` refuse a folder whose files come from different
//! runs; the paths a data search passes over are reported.

use joint_limits::{LimitSet, MANIFEST_FILE};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// H36M exp-map text whose joints sway with the frame number (7 decimals, as the real files).
fn h36m_text(frames: usize, phase: f32) -> String {
    let mut s = String::new();
    for f in 0..frames {
        let t = f as f32 * 0.02 + phase;
        let values: Vec<String> =
            (0..99)
                .map(|c| {
                    if c < 6 {
                        "0.0000000".into()
                    } else {
                        format!("{:.7}", 0.7 * (t * (1.0 + c as f32 * 0.011)).sin())
                    }
                })
                .collect();
        writeln!(s, "{}", values.join(",")).unwrap();
    }
    s
}

/// A data folder of two subjects; `phase` makes data sets, and so their maps, differ.
fn data(root: &Path, name: &str, phase: f32) -> PathBuf {
    let dir = root.join(name);
    for (k, subject) in ["S1", "S5"].iter().enumerate() {
        let path = dir.join(subject).join(format!("take_{k}.txt"));
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, h36m_text(600 + 200 * k, phase + k as f32)).unwrap();
    }
    dir
}

fn train() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_train"));
    c.stdin(Stdio::null());
    c
}

fn run(c: &mut Command) -> Output {
    let out = c.output().unwrap();
    assert!(out.status.success(), "{:?}: {}", c, String::from_utf8_lossy(&out.stderr));
    out
}

/// Every file of a folder, `(path inside it, (size, CRC-32))`, sorted.
type Listing = Vec<(String, (u64, u32))>;

/// Every file under `dir`.
fn listing(dir: &Path) -> Listing {
    let mut out = Vec::new();
    let mut stack = vec![(dir.to_owned(), String::new())];
    while let Some((d, prefix)) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let e = e.unwrap();
            let name = format!("{prefix}{}", e.file_name().to_str().unwrap());
            if e.file_type().unwrap().is_dir() {
                stack.push((e.path(), format!("{name}/")));
            } else {
                let entry = joint_limits::ManifestEntry::of(&name, &std::fs::read(e.path()).unwrap());
                out.push((name, (entry.len, entry.crc32)));
            }
        }
    }
    out.sort();
    out
}

fn names(dir: &Path) -> Vec<String> {
    listing(dir).into_iter().map(|(n, _)| n).collect()
}

/// What lies beside the folder `target`: its lock, temporary folders.
fn beside(target: &Path) -> Vec<String> {
    let prefix = format!(".{}.", target.file_name().unwrap().to_str().unwrap());
    let mut v: Vec<String> = std::fs::read_dir(target.parent().unwrap())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.starts_with(&prefix))
        .collect();
    v.sort();
    v
}

/// Whether a picture exists anywhere under `dir` (three levels down).
fn any_picture(dir: &Path, depth: usize) -> bool {
    std::fs::read_dir(dir).into_iter().flatten().flatten().any(|e| {
        let p = e.path();
        p.extension().is_some_and(|x| x == "png") || (depth > 0 && p.is_dir() && any_picture(&p, depth - 1))
    })
}

/// Starts `train maps` of `data` into `out` with slow pictures, and waits until it is drawing
/// them: the maps are built and the first picture is written, the run not over.
fn start_drawing(data: &Path, out: &Path) -> Child {
    let mut child = train()
        .args(["maps", "--threads", "1", "--plot", "--plot-samples", "300000", "--data"])
        .arg(data)
        .arg("--out")
        .arg(out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while !any_picture(out.parent().unwrap(), 3) {
        if let Some(status) = child.try_wait().unwrap() {
            panic!("train maps ended ({status}) before it drew a picture");
        }
        assert!(start.elapsed() < Duration::from_secs(300), "no picture after 300 s");
        std::thread::sleep(Duration::from_millis(2));
    }
    assert!(child.try_wait().unwrap().is_none(), "the run is still drawing");
    child
}

/// An old set of maps in `root/maps`, and other data whose maps differ.
fn old_set(root: &Path) -> (PathBuf, PathBuf, Listing) {
    let out = root.join("maps");
    run(train().args(["maps", "--data"]).arg(data(root, "old", 0.0)).arg("--out").arg(&out));
    let before = listing(&out);
    assert_eq!(before.len(), 15, "14 maps and the manifest");
    (out, data(root, "new", 2.0), before)
}

#[test]
fn a_run_killed_part_way_leaves_the_previous_set_and_the_next_run_cleans_up() {
    let root = tempfile::tempdir().unwrap();
    let (out, new_data, before) = old_set(root.path());
    let mut child = start_drawing(&new_data, &out);
    child.kill().unwrap();
    child.wait().unwrap();
    assert_eq!(listing(&out), before, "the previous set, byte for byte, after SIGKILL");
    let left = beside(&out);
    assert_eq!(left.len(), 2, "a kill leaves the lock and the temporary folder: {left:?}");
    assert!(left[0].ends_with(".tmp") && left[1] == ".maps.lock", "{left:?}");
    assert_eq!(LimitSet::load(&out).unwrap().len(), 14, "the loader ignores the temporary folder");

    let again = run(train().args(["maps", "--data"]).arg(&new_data).arg("--out").arg(&out));
    assert!(String::from_utf8_lossy(&again.stderr).contains("wrote 14 maps"));
    assert!(beside(&out).is_empty(), "the next run removed them: {:?}", beside(&out));
    let after = listing(&out);
    assert_eq!(after.len(), 15);
    assert!(after.iter().zip(&before).all(|(a, b)| a.0 == b.0), "the same names");
    assert!(after.iter().zip(&before).filter(|(a, _)| a.0 != MANIFEST_FILE).all(|(a, b)| a.1 != b.1), "new maps");
    assert_eq!(LimitSet::load(&out).unwrap().len(), 14);
}

#[cfg(unix)]
#[test]
fn ctrl_c_part_way_leaves_the_previous_set_and_nothing_beside_it() {
    let root = tempfile::tempdir().unwrap();
    let (out, new_data, before) = old_set(root.path());
    let child = start_drawing(&new_data, &out);
    let pid = i32::try_from(child.id()).unwrap();
    // SAFETY: kill(2) on the child's pid, which has not been waited for, so is still ours.
    assert_eq!(unsafe { libc::kill(pid, libc::SIGINT) }, 0);
    let output = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(130), "{stderr}");
    let target = std::fs::canonicalize(&out).unwrap();
    assert!(
        stderr.contains(&format!(
            "interrupted: {} left as it was; nothing of this run was written to it",
            target.display()
        )),
        "{stderr}"
    );
    assert_eq!(listing(&out), before, "the previous set, byte for byte, after Ctrl-C");
    assert!(beside(&out).is_empty(), "{:?}", beside(&out));
}

/// A full disk, as a file-size limit makes it: writes past the limit fail (EFBIG), after the
/// smaller maps of the new set were written.
#[cfg(unix)]
#[test]
fn a_write_error_part_way_leaves_the_previous_set() {
    use std::os::unix::process::CommandExt;
    let root = tempfile::tempdir().unwrap();
    let (out, new_data, before) = old_set(root.path());
    let scratch = root.path().join("scratch");
    run(train().args(["maps", "--data"]).arg(&new_data).arg("--out").arg(&scratch));
    let mut sizes: Vec<u64> =
        listing(&scratch).iter().filter(|(n, _)| n.ends_with(".jlim")).map(|(_, (len, _))| *len).collect();
    sizes.sort_unstable();
    let limit = sizes[sizes.len() / 2];
    assert!(sizes[0] < limit && limit <= sizes[sizes.len() - 1], "{sizes:?}");

    let mut cmd = train();
    cmd.args(["maps", "--threads", "1", "--data"]).arg(&new_data).arg("--out").arg(&out);
    // SAFETY: between fork and exec the closure calls only signal(2) and setrlimit(2), both
    // async-signal-safe, on values it owns.
    unsafe {
        cmd.pre_exec(move || {
            libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
            let rl = libc::rlimit { rlim_cur: limit, rlim_max: limit };
            if libc::setrlimit(libc::RLIMIT_FSIZE, &rl) == 0 { Ok(()) } else { Err(std::io::Error::last_os_error()) }
        });
    }
    let output = cmd.output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!output.status.success(), "{stderr}");
    assert!(stderr.contains(".jlim: cannot write the file into the new set: File too large"), "{stderr}");
    assert_eq!(listing(&out), before, "the previous set, byte for byte, after a write error");
    assert!(beside(&out).is_empty(), "{:?}", beside(&out));
}

#[test]
fn eval_and_audit_refuse_a_folder_mixing_two_runs_naming_the_file() {
    let root = tempfile::tempdir().unwrap();
    let (out, new_data, _) = old_set(root.path());
    let other = root.path().join("other");
    run(train().args(["maps", "--data"]).arg(&new_data).arg("--out").arg(&other));
    std::fs::copy(other.join("Neck.jlim"), out.join("Neck.jlim")).unwrap();
    for command in ["eval", "audit"] {
        let output = train().args([command, "--data"]).arg(&new_data).arg("--limits").arg(&out).output().unwrap();
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(!output.status.success(), "{command}: {stderr}");
        assert!(stderr.contains("the files do not match the set's manifest"), "{command}: {stderr}");
        assert!(stderr.contains("Neck.jlim is not the file the set was written with"), "{command}: {stderr}");
        assert_eq!(stderr.matches(".jlim").count(), 1, "only the odd file is named: {stderr}");
    }
}

#[test]
fn one_joint_updates_its_file_in_the_set_and_table_replaces_the_set() {
    let root = tempfile::tempdir().unwrap();
    let out = root.path().join("discriminators");
    let quick = ["--hidden", "4", "--ensemble", "1", "--epochs", "1", "--samples", "4000", "--maps", "h36m/paper"];
    let joint = |name: &str| run(train().args(["--joint", name]).args(quick).arg("--out").arg(&out));
    joint("Head");
    let head = std::fs::read(out.join("Head.jlim")).unwrap();
    joint("Neck");
    assert_eq!(names(&out), ["Head.jlim", "Neck.jlim", MANIFEST_FILE]);
    assert_eq!(std::fs::read(out.join("Head.jlim")).unwrap(), head, "kept as it was");
    let set = LimitSet::load(&out).unwrap();
    assert!(set.models().all(|m| m.discriminator().is_some()));
    assert!(beside(&out).is_empty());
    // A joint learned from other subjects is added, and the mix is said.
    let shipped = "h36m/paper".parse::<joint_limits::shipped::LimitsArg>().unwrap().load().unwrap();
    let head = shipped.get("Head").unwrap();
    let provenance = joint_limits::Provenance { subjects: vec!["S1".into()], ..head.provenance().clone() };
    let s1 = head.clone().with_map(head.map().clone(), provenance).to_bytes().unwrap();
    let maps = root.path().join("s1");
    joint_limits::write_set(&maps, [("Head.jlim", s1.as_slice())]).unwrap();
    let learned = run(train().args(["--joint", "Head", "--maps"]).arg(&maps).args(&quick[..8]).arg("--out").arg(&out));
    let err = String::from_utf8_lossy(&learned.stderr);
    assert!(
        err.contains("note: Head was learned from S1, and 1 file of the set from other subjects (Neck.jlim): the set mixes two builds"),
        "{err}"
    );

    run(train().arg("table").args(quick).arg("--out").arg(&out));
    assert_eq!(LimitSet::load(&out).unwrap().len(), 14);
    assert_eq!(names(&out).len(), 15);
    assert!(beside(&out).is_empty());
}

#[test]
fn a_folder_holding_other_files_is_never_replaced() {
    let root = tempfile::tempdir().unwrap();
    let out = root.path().join("mine");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("thesis.tex"), "mine").unwrap();
    let output =
        train().args(["maps", "--data"]).arg(data(root.path(), "d", 0.0)).arg("--out").arg(&out).output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!output.status.success());
    assert!(stderr.contains("thesis.tex: not a model file (.jlim) nor a picture (.png)"), "{stderr}");
    assert_eq!(names(&out), ["thesis.tex"]);
    assert!(beside(&out).is_empty());
}

#[cfg(unix)]
#[test]
fn paths_passed_over_in_the_data_are_reported_once_per_kind() {
    let root = tempfile::tempdir().unwrap();
    let d = data(root.path(), "d", 0.0);
    std::os::unix::fs::symlink(d.join("S1/take_0.txt"), d.join("S1/take_0_again.txt")).unwrap();
    std::os::unix::fs::symlink(d.join("S1"), d.join("S5/s1_link")).unwrap();
    assert!(Command::new("mkfifo").arg(d.join("S5/pipe.txt")).status().unwrap().success());
    let output = run(train().args(["maps", "--data"]).arg(&d).arg("--out").arg(root.path().join("out")));
    let stderr = String::from_utf8_lossy(&output.stderr);
    let warnings: Vec<&str> = stderr.lines().filter(|l| l.starts_with("warning: ")).collect();
    assert_eq!(warnings.len(), 2, "{stderr}");
    let dup = format!(
        "warning: skipped 2 paths reaching a file or folder already read (a symbolic link or a link loop), each read once; the first: {} (the same as {})",
        d.join("S1/take_0_again.txt").display(),
        d.join("S1/take_0.txt").display()
    );
    assert!(warnings.contains(&dup.as_str()), "{stderr}");
    let fifo = format!(
        "warning: skipped 1 path named like mocap but a named pipe (FIFO), not a regular file, so not opened; the first: {}",
        d.join("S5/pipe.txt").display()
    );
    assert!(warnings.contains(&fifo.as_str()), "{stderr}");
    assert!(stderr.contains("read 2 files"), "{stderr}");
}

#[test]
fn pictures_go_into_the_set_of_maps_or_are_added_to_a_folder_of_their_own() {
    let root = tempfile::tempdir().unwrap();
    let d = data(root.path(), "d", 0.0);
    let out = root.path().join("maps");
    let maps = |plot: &Path| {
        train()
            .args(["maps", "--plot-samples", "400", "--data"])
            .arg(&d)
            .arg("--out")
            .arg(&out)
            .arg("--plot")
            .arg(plot)
            .output()
            .unwrap()
    };
    // A folder of pictures named apart may hold other files, documentation beside them: they
    // stay, and the pictures are added.
    let apart = root.path().join("docs");
    std::fs::create_dir(&apart).unwrap();
    std::fs::write(apart.join("README.md"), "# pictures").unwrap();
    std::fs::write(apart.join("screenshot.png"), b"png").unwrap();
    assert!(maps(&apart).status.success());
    assert_eq!(names(&out).len(), 15, "14 maps and the manifest, no pictures");
    let pictures = names(&apart);
    assert_eq!(pictures.len(), 30, "{pictures:?}");
    assert!(pictures.contains(&"README.md".to_owned()) && pictures.contains(&"screenshot.png".to_owned()));
    assert!(beside(&apart).is_empty());
    // Into the maps' own folder: one set of 14 maps and 28 pictures.
    assert!(maps(&out.join("pics")).status.success());
    let files = names(&out);
    assert_eq!((files.len(), files.iter().filter(|n| n.starts_with("pics/")).count()), (43, 28), "{files:?}");
    let manifest = joint_limits::SetManifest::load(&out.join(MANIFEST_FILE)).unwrap();
    assert_eq!(manifest.entries().len(), 42, "the pictures are part of the set");
    // The same folder by another path is the maps' folder: pictures beside the maps.
    assert!(maps(&apart.join("..").join("maps")).status.success());
    let files = names(&out);
    assert_eq!((files.len(), files.iter().filter(|n| n.ends_with(".png") && !n.contains('/')).count()), (43, 28));
}

#[test]
fn a_picture_folder_is_checked_before_the_work_and_its_pictures_are_replaced_all_or_none() {
    let root = tempfile::tempdir().unwrap();
    let d = data(root.path(), "d", 0.0);
    let eval = |plot: &Path| {
        train()
            .args(["eval", "--samples", "1000", "--limits", "h36m/paper", "--data"])
            .arg(&d)
            .arg("--plot")
            .arg(plot)
            .output()
            .unwrap()
    };
    // A file where the folder should be: refused before anything is read (the data named here
    // do not exist, and the error is not about them).
    let file = root.path().join("file");
    std::fs::write(&file, "x").unwrap();
    let out = train().args(["eval", "--data", "no-such-data", "--plot"]).arg(&file).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("not a folder; expected a folder to write the pictures into"),
        "{err}"
    );
    // A folder in a set of limits, whose manifest would not list the pictures: refused as early.
    let (set, _, _) = old_set(root.path());
    let shared = ["--retarget", "h36m", "--compare", "cmu/paper"];
    for (option, more) in [("--plot", &[][..]), ("--plot-shared", &shared[..])] {
        let out = train()
            .args(["eval", "--data", "no-such-data"])
            .args(more)
            .arg(option)
            .arg(set.join("plots"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && err.contains(&format!("{option} ")), "{err}");
        assert!(err.contains("is a set of limits (it holds manifest.jlset)"), "{err}");
    }
    // A second run whose one picture cannot replace its target (a folder of its name) replaces
    // none of the first run's pictures, and leaves no temporary file.
    let plots = root.path().join("plots");
    run(train()
        .args(["eval", "--samples", "1000", "--limits", "h36m/calibrated", "--data"])
        .arg(&d)
        .arg("--plot")
        .arg(&plots));
    let before = listing(&plots);
    assert_eq!(before.len(), 14, "{before:?}");
    std::fs::remove_file(plots.join("Spine_tradeoff.png")).unwrap();
    std::fs::create_dir(plots.join("Spine_tradeoff.png")).unwrap();
    let out = eval(&plots);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("Spine_tradeoff.png is a folder") && err.contains("none was replaced"),
        "{err}"
    );
    let after: Listing = listing(&plots);
    let kept: Listing = before.into_iter().filter(|(n, _)| n != "Spine_tradeoff.png").collect();
    assert_eq!(after, kept, "the calibrated run's pictures, byte for byte");
    assert!(std::fs::read_dir(&plots).unwrap().flatten().all(|e| !e.file_name().to_string_lossy().ends_with(".tmp")));
}

#[test]
fn a_closed_stdout_ends_the_command_quietly_and_a_full_one_is_an_error() {
    let root = tempfile::tempdir().unwrap();
    let maps = root.path().join("maps");
    run(train().args(["maps", "--data"]).arg(data(root.path(), "old", 0.0)).arg("--out").arg(&maps));
    let audit = || {
        let mut c = train();
        c.args(["audit", "--judge", "map", "--top", "100000", "--data"])
            .arg(data(root.path(), "new", 2.0))
            .arg("--limits")
            .arg(&maps);
        c
    };
    // `| head -1`: the reader goes after one line, well before the table's end (more than a
    // pipe's buffer of rows).
    let mut child = audit().stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    let mut first = String::new();
    std::io::BufRead::read_line(&mut std::io::BufReader::new(child.stdout.take().unwrap()), &mut first).unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(first.contains("have a joint outside the limits"), "{first}");
    assert!(out.status.success(), "{:?}: {}", out.status, String::from_utf8_lossy(&out.stderr));
    assert!(!String::from_utf8_lossy(&out.stderr).contains("panicked"));
    let whole = run(&mut audit()).stdout;
    assert!(whole.len() > 1 << 17, "{} bytes: more than a pipe holds", whole.len());
    // A full disk is an error that says so, not a panic.
    if let Ok(full) = std::fs::OpenOptions::new().write(true).open("/dev/full") {
        let out = audit().stdout(full).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(err.starts_with("error: cannot write to stdout: ") && !err.contains("panicked"), "{err}");
    }
}

#[test]
fn no_control_character_of_a_path_reaches_the_terminal() {
    let root = tempfile::tempdir().unwrap();
    let missing = root.path().join("evil\x1b[2J\nS9");
    let out = train().args(["eval", "--data"]).arg(&missing).output().unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8(out.stderr).unwrap();
    let shown = root.path().join("evil\\u{1b}[2J\\nS9");
    assert!(err.contains(&format!("error: {}: no such file or directory", shown.display())), "{err:?}");
    assert!(!err.trim_end().chars().any(char::is_control), "{err:?}");
}

#[test]
fn a_file_of_unknown_format_is_met_with_the_option_that_forces_one() {
    let root = tempfile::tempdir().unwrap();
    let odd = root.path().join("odd.dat");
    std::fs::write(&odd, "hello\n").unwrap();
    let reader = format!(
        "{}:1: cannot tell the format: expected a .bvh file, an .amc file or exp-map text (.txt, .txt.gz) with 99 or 117 columns",
        odd.display()
    );
    let values = "(h36m, cmu-expmap, bvh, asf-amc) to read it as one of these, or leave it out of --data if it holds no motion capture";
    // The commands with a format option name it; bench, whose --data is only timed, has none.
    for (command, hint) in [
        (&["maps"][..], format!("; pass --format {values}")),
        (&["eval"], format!("; pass --format {values}")),
        (&["audit"], format!("; pass --format {values}")),
        (&["export", "--format", "constraints"], format!("; pass --data-format {values}")),
        (&["table"], format!("; pass --format {values}")),
        (&["--joint", "Head"], format!("; pass --format {values}")),
        (&["bench"], String::new()),
    ] {
        let out = train().args(command).arg("--data").arg(&odd).output().unwrap();
        assert_eq!(out.status.code(), Some(1), "{command:?}");
        let err = String::from_utf8(out.stderr).unwrap();
        assert!(err.ends_with(&format!("{reader}{hint}\n")), "{command:?}: {err:?}");
    }
}

#[test]
fn a_data_folder_named_with_control_characters_is_shown_escaped_in_train_s_own_messages() {
    // The subjects check is train's own message, not the data search's: it names the folder
    // and the subject folders found in it.
    let root = tempfile::tempdir().unwrap();
    let d = data(root.path(), "evil\x1b[2J\nh36m", 0.0);
    let odd = d.join("S7\x1b[2J");
    std::fs::create_dir(&odd).unwrap();
    std::fs::copy(d.join("S1").join("take_0.txt"), odd.join("take_0.txt")).unwrap();
    let out = train().args(["maps", "--subjects", "S9", "--data"]).arg(&d).output().unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8(out.stderr).unwrap();
    let shown = root.path().join("evil\\u{1b}[2J\\nh36m");
    let expected =
        format!("{}: no files of the subject(s) S9; its subjects are S1, S5, S7\\u{{1b}}[2J", shown.display());
    assert!(err.contains(&expected), "{err:?}");
    assert!(!err.trim_end().chars().any(char::is_control), "{err:?}");
}

#[test]
fn help_to_a_full_disk_is_an_error_and_a_full_stderr_never_panics() {
    let Ok(full) = std::fs::OpenOptions::new().write(true).open("/dev/full") else { return };
    for args in [&["--help"][..], &["maps", "--help"], &["--version"]] {
        let out = train().args(args).stdout(full.try_clone().unwrap()).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.starts_with("error: cannot write to stdout: "), "{args:?}: {err}");
    }
    // The error message is lost, not the exit status: 1, not a panic's 101.
    let out = train().args(["--joint", "Nope"]).stderr(full).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
}
