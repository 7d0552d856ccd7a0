//! Hostile data folders and files: what a caller gets for each (the rows of
//! `docs/bad-input.md` name these tests).

use super::*;
use std::error::Error;
use std::io::Cursor;
use std::time::Duration;

/// Runs `f` on a thread and fails the test if it has not returned within `secs` seconds
/// (a hang would otherwise stop the whole test run).
fn within<T: Send + 'static>(secs: u64, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    rx.recv_timeout(Duration::from_secs(secs)).unwrap_or_else(|_| panic!("no answer within {secs} s"))
}

/// The message and its source chain, as `anyhow` prints it with `{:#}`.
fn chain(e: &(dyn Error + 'static)) -> String {
    let mut text = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        text += ": ";
        text += &c.to_string();
        cause = c.source();
    }
    text
}

fn h36m_text(frames: usize) -> String {
    (0..frames).map(|_| vec!["0.1000000"; 99].join(",") + "\n").collect()
}

fn read_text(text: &[u8], format: Format) -> Result<Vec<Frame>, ReadError> {
    let mut r = MotionReader::from_reader(Path::new("mem.txt"), Box::new(Cursor::new(text.to_vec())), format)?;
    let mut frames = Vec::new();
    let mut f = Frame::default();
    while r.next_frame(&mut f)? {
        frames.push(f.clone());
    }
    Ok(frames)
}

#[cfg(unix)]
fn mkfifo(path: &Path) {
    let status = std::process::Command::new("mkfifo").arg(path).status().expect("mkfifo runs");
    assert!(status.success(), "mkfifo {}", path.display());
}

#[cfg(unix)]
#[test]
fn symlink_loop_ends_and_is_reported() {
    use std::os::unix::fs::symlink;
    let root = tempfile::tempdir().unwrap();
    let data = root.path().join("L");
    std::fs::create_dir_all(data.join("S1")).unwrap();
    std::fs::write(data.join("S1/walking.txt"), h36m_text(3)).unwrap();
    symlink("..", data.join("S1/up")).unwrap();
    symlink(&data, data.join("S1/abs")).unwrap();
    let found = {
        let data = data.clone();
        within(20, move || motion_files(&data)).unwrap()
    };
    assert_eq!(found.files, [data.join("S1/walking.txt")]);
    assert_eq!(
        found.skipped,
        [
            Skipped { path: data.join("S1/abs"), reason: SkipReason::Duplicate(data.clone()) },
            Skipped { path: data.join("S1/up"), reason: SkipReason::Duplicate(data.clone()) },
        ]
    );
    let shown = found.skipped[1].to_string();
    assert!(shown.ends_with(&format!("S1/up: skipped: the same file or folder as {}", data.display())), "{shown}");
}

#[cfg(unix)]
#[test]
fn linked_file_and_folder_are_read_once() {
    use std::os::unix::fs::symlink;
    let root = tempfile::tempdir().unwrap();
    let data = root.path();
    std::fs::create_dir(data.join("S1")).unwrap();
    std::fs::write(data.join("S1/a.txt"), h36m_text(2)).unwrap();
    std::fs::write(data.join("S1/c.txt"), h36m_text(2)).unwrap();
    symlink("a.txt", data.join("S1/b.txt")).unwrap();
    symlink("S1", data.join("S2")).unwrap();
    // A link that reaches a file not yet met is taken, once, under its own name.
    std::fs::create_dir(data.join("T")).unwrap();
    std::fs::write(data.join("T/z.txt"), h36m_text(2)).unwrap();
    symlink("T/z.txt", data.join("A.txt")).unwrap();
    let found = motion_files(data).unwrap();
    assert_eq!(found.files, [data.join("A.txt"), data.join("S1/a.txt"), data.join("S1/c.txt")]);
    assert_eq!(
        found.skipped,
        [
            Skipped { path: data.join("S1/b.txt"), reason: SkipReason::Duplicate(data.join("S1/a.txt")) },
            Skipped { path: data.join("S2"), reason: SkipReason::Duplicate(data.join("S1")) },
            Skipped { path: data.join("T/z.txt"), reason: SkipReason::Duplicate(data.join("A.txt")) },
        ]
    );
}

#[cfg(unix)]
#[test]
fn fifo_in_the_data_folder_is_skipped_and_never_opened() {
    let root = tempfile::tempdir().unwrap();
    std::fs::write(root.path().join("a.txt"), h36m_text(2)).unwrap();
    let pipe = root.path().join("pipe.txt");
    mkfifo(&pipe);
    // A FIFO not named like mocap is none of the data's business.
    mkfifo(&root.path().join("notes"));
    let found = {
        let dir = root.path().to_owned();
        within(20, move || motion_files(&dir)).unwrap()
    };
    assert_eq!(found.files, [root.path().join("a.txt")]);
    assert_eq!(found.skipped, [Skipped { path: pipe.clone(), reason: SkipReason::NotRegular(FileKind::Fifo) }]);
    // Opened directly, it is refused before `open` could block waiting for a writer.
    let e = within(20, move || MotionReader::open(&pipe, None).err()).expect("an error");
    assert!(matches!(e.kind, ReadErrorKind::NotRegular(FileKind::Fifo)), "{e}");
}

#[cfg(unix)]
#[test]
fn fifo_as_the_data_path_is_a_clear_error() {
    let root = tempfile::tempdir().unwrap();
    let pipe = root.path().join("pipe");
    mkfifo(&pipe);
    let e = within(20, move || motion_files(&pipe).err()).expect("an error");
    assert!(matches!(e.kind, ReadErrorKind::NotRegular(FileKind::Fifo)), "{e}");
    assert_eq!(
        chain(&e),
        format!(
            "{}: a named pipe (FIFO), not a regular file; expected a mocap file (BVH, AMC or exp-map text)",
            root.path().join("pipe").display()
        )
    );
}

#[test]
fn a_folder_opened_as_a_mocap_file_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let folder = dir.path().join("S1.bvh");
    std::fs::create_dir(&folder).unwrap();
    for format in [None, Some(Format::Bvh)] {
        let e = Motion::read(&folder, format).unwrap_err();
        assert!(matches!(e.kind, ReadErrorKind::Folder), "{e}");
        assert_eq!(
            chain(&e),
            format!("{}: a folder, not a file; expected a mocap file (BVH, AMC or exp-map text)", folder.display())
        );
    }
}

#[test]
fn a_file_name_s_control_characters_are_escaped_in_messages() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("evil\x1b[2J\nS9.bvh");
    std::fs::write(&path, b"HIERARCHY\nROOT\n").unwrap();
    let e = Motion::read(&path, None).unwrap_err().to_string();
    let shown = format!("{}", dir.path().join("evil\\u{1b}[2J\\nS9.bvh").display());
    assert!(e.starts_with(&format!("{shown}:2: truncated file")), "{e}");
    assert!(!e.chars().any(char::is_control), "{e:?}");
}

#[test]
fn io_error_text_appears_once_in_the_chain() {
    use std::io::Write;
    let dir = tempfile::tempdir().unwrap();
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    gz.write_all(h36m_text(300).as_bytes()).unwrap();
    let bytes = gz.finish().unwrap();
    let path = dir.path().join("cut.txt.gz");
    std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
    let e = Motion::read(&path, None).unwrap_err();
    let ReadErrorKind::Io(io) = &e.kind else { panic!("{e}") };
    let cause = io.to_string();
    assert_eq!(chain(&e).matches(&cause).count(), 1, "{}", chain(&e));
    assert!(chain(&e).starts_with(&format!("{}:", path.display())), "{e}");
    // A missing file: the operating system's text once, after the path.
    let missing = dir.path().join("missing.txt");
    let e = MotionReader::open(&missing, None).err().unwrap();
    let os = std::fs::File::open(&missing).unwrap_err();
    assert_eq!(chain(&e), format!("{}: {os}", missing.display()));
}

#[test]
fn empty_file_is_reported_as_empty() {
    let dir = tempfile::tempdir().unwrap();
    for (name, text) in [("walking.txt", ""), ("blank.txt", "\n \r\n\t\n"), ("a.bvh", ""), ("b.txt.gz", "")] {
        let path = dir.path().join(name);
        std::fs::write(&path, text).unwrap();
        let e = Motion::read(&path, None).unwrap_err();
        assert!(matches!(e.kind, ReadErrorKind::Empty), "{e}");
        if !name.ends_with(".gz") {
            assert_eq!(
                e.to_string(),
                format!(
                    "{}: the file is empty (no data: blank space or comments only); expected a BVH hierarchy, an AMC motion or exp-map text with 99 or 117 columns a line",
                    path.display()
                )
            );
        }
    }
    // With the format given, an empty exp-map file reads as zero frames, for the caller to
    // refuse as it sees fit; BVH needs its hierarchy.
    let path = dir.path().join("walking.txt");
    assert_eq!(Motion::read(&path, Some(Format::H36mExpmap)).unwrap().frames.len(), 0);
    assert!(matches!(Motion::read(&path, Some(Format::Bvh)).unwrap_err().kind, ReadErrorKind::Truncated(_)));
}

#[test]
fn a_long_line_is_refused_with_a_short_message() {
    // Ten megabytes of digits: the line cap stops the reader, and the message stays short.
    let digits = vec![b'1'; 10 << 20];
    for format in [Format::H36mExpmap, Format::CmuExpmap, Format::Bvh] {
        let e = read_text(&digits, format).unwrap_err();
        assert!(e.to_string().len() < 200, "{format}: {} bytes: {e}", e.to_string().len());
        if format != Format::Bvh {
            assert!(matches!(e.kind, ReadErrorKind::TooLarge(_)), "{e}");
            assert_eq!(e.line, 1);
        }
    }
    // Under the cap, a long field is quoted in part, with its length.
    let mut line = vec![b'9'; 500_000];
    line.extend_from_slice(format!(",{}\n", vec!["0"; 98].join(",")).as_bytes());
    let e = read_text(&line, Format::H36mExpmap).unwrap_err();
    assert_eq!(
        e.to_string(),
        format!(
            "mem.txt:1: column 1: '{}…' (500000 bytes) is not a number; expected a finite decimal number",
            "9".repeat(crate::ECHO_CHARS)
        )
    );
    let e = "x".repeat(100_000).parse::<Format>().unwrap_err();
    assert!(e.to_string().len() < 200, "{e}");
}

#[test]
fn binary_input_is_escaped_in_messages() {
    let mut line = h36m_text(1).into_bytes();
    line[..3].copy_from_slice(b"\x1b\xff\x00");
    let e = read_text(&line, Format::H36mExpmap).unwrap_err().to_string();
    assert_eq!(e, "mem.txt:1: column 1: '\\u{1b}\\xff\\u{0}000000' is not a number; expected a finite decimal number");
    let e = read_text(b"\x00\x01\x02\xff\xfe HIERARCHY", Format::Bvh).unwrap_err().to_string();
    assert_eq!(e, "mem.txt:1: found '\\u{0}\\u{1}\\u{2}\\xff\\xfe'; expected 'HIERARCHY'");
    let random: Vec<u8> = (0..4096u32).map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8).collect();
    for &format in Format::ALL {
        let e = read_text(&random, format).unwrap_err().to_string();
        assert!(!e.chars().any(char::is_control), "{format}: {e:?}");
        assert!(e.len() < 300, "{format}: {e}");
    }
}

#[test]
fn undetectable_files_say_what_was_expected() {
    let dir = tempfile::tempdir().unwrap();
    let text = dir.path().join("walking.txt");
    std::fs::write(&text, vec!["0.1"; 98].join(",") + "\n").unwrap();
    assert_eq!(
        Motion::read(&text, None).unwrap_err().to_string(),
        format!(
            "{}:1: exp-map text with 98 columns on its first data line; expected 99 (Human3.6M) or 117 (CMU)",
            text.display()
        )
    );
    let other = dir.path().join("notes.dat");
    std::fs::write(&other, "hello\n").unwrap();
    let e = Motion::read(&other, None).unwrap_err();
    assert!(matches!(e.kind, ReadErrorKind::UnknownFormat(_)), "{e}");
    assert!(e.to_string().ends_with("cannot tell the format: expected a .bvh file, an .amc file or exp-map text (.txt, .txt.gz) with 99 or 117 columns"), "{e}");
    // The way out is the caller's to name, with every format's name; other errors have none.
    assert_eq!(
        e.format_hint("pass --format").as_deref(),
        Some("pass --format (h36m, cmu-expmap, bvh, asf-amc) to read it as one of these")
    );
    let missing = Motion::read(&dir.path().join("missing.txt"), None).unwrap_err();
    assert_eq!(missing.format_hint("pass --format"), None, "{missing}");
}

#[test]
fn detection_reads_past_blank_lines_a_bom_and_a_long_first_line() {
    let dir = tempfile::tempdir().unwrap();
    let row = |digits: usize| vec![format!("0.{}", "1".repeat(digits)); 99].join(",") + "\n";
    let frames = |name: &str, bytes: Vec<u8>| {
        let path = dir.path().join(name);
        std::fs::write(&path, bytes).unwrap();
        Motion::read(&path, None).map(|m| m.frames.len())
    };
    // A byte-order mark, as Windows editors write, is skipped.
    assert_eq!(frames("bom.txt", [b"\xEF\xBB\xBF".as_slice(), row(3).as_bytes()].concat()).unwrap(), 1);
    // Blank lines before the data, more than one buffer of them; later lines keep their numbers.
    assert_eq!(frames("blank.txt", ["\n".repeat(300_000), row(3), row(3)].concat().into_bytes()).unwrap(), 2);
    let e =
        frames("blank_bad.txt", ["\n".repeat(300_000), row(3), row(3).replacen("0.111", "x", 1)].concat().into_bytes())
            .unwrap_err();
    assert_eq!(e.line, 300_002, "{e}");
    // A first line longer than the reader's buffer (under the line cap) is seen whole.
    assert_eq!(frames("long.txt", row(4000).into_bytes()).unwrap(), 1);
    // A line over the cap is refused as too long, not miscounted.
    let e = frames("huge.txt", row(12_000).into_bytes()).unwrap_err();
    assert!(matches!(e.kind, ReadErrorKind::TooLarge(_)) && e.line == 1, "{e}");
    // Blank space past the cap: no format to tell, said with the lines read.
    let e = frames("blanks.txt", "\n".repeat(MAX_LINE_BYTES + 10).into_bytes()).unwrap_err();
    assert!(matches!(e.kind, ReadErrorKind::UnknownFormat(_)) && e.to_string().contains("blank"), "{e}");
    // Only blank space and comments, within the cap: empty.
    assert!(matches!(frames("space.txt", b"\n \n".to_vec()).unwrap_err().kind, ReadErrorKind::Empty));
    assert!(matches!(frames("notes.txt", b"# x\n\n".to_vec()).unwrap_err().kind, ReadErrorKind::Empty));
}

/// Every test that `docs/bad-input.md` names exists in this crate or in the sources or tests
/// of `train`, `joint-limits-akhter`, the C ABI, the viewer or the end-to-end tests, as its
/// rows say, so the table cannot point at a test that was renamed or removed.
#[test]
fn the_bad_input_table_names_tests_that_exist() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let table = std::fs::read_to_string(root.join("../../docs/bad-input.md")).unwrap();
    let mut sources = String::new();
    let mut dirs = vec![
        root.join("src"),
        root.join("../train/src"),
        root.join("../train/tests"),
        root.join("../akhter/src"),
        root.join("../akhter/tests"),
        root.join("../ffi/tests"),
        root.join("../viewer/src"),
        root.join("../viewer/tests"),
        root.join("../../tests/tests"),
    ];
    while let Some(dir) = dirs.pop() {
        for entry in std::fs::read_dir(dir).unwrap() {
            let p = entry.unwrap().path();
            if p.is_dir() {
                dirs.push(p);
            } else if p.extension().is_some_and(|e| e == "rs") {
                sources += &std::fs::read_to_string(p).unwrap();
            }
        }
    }
    let mut named = 0;
    for row in table.lines().filter(|l| l.starts_with("| ") && !l.starts_with("| Input") && !l.starts_with("| Cap")) {
        let Some(tests) = row.trim_end_matches('|').rsplit('|').next() else { continue };
        for name in tests.split('`').skip(1).step_by(2) {
            if name.chars().all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_') && name.contains('_') {
                assert!(sources.contains(&format!("fn {name}(")), "docs/bad-input.md names a missing test {name}");
                named += 1;
            }
        }
    }
    assert!(named >= 40, "only {named} tests named: is the table's layout still | input | answer | test |?");
}
