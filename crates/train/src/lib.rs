//! The `train` library: everything the `train` binary does, callable from tests.
//!
//! Modules compose the core crate's one-way data flow (readers → swing-twist → look-up map →
//! samples → discriminator); this crate adds the CPU trainer and the command-line jobs.

pub mod asf_baseline;
pub mod audit;
pub mod bench;
pub mod calibrate;
pub mod cli;
pub mod compare;
pub mod data;
pub mod eval;
pub mod export;
pub mod maps;
pub mod mlp;
pub mod pipeline;
pub mod plot;
pub mod progress;
pub mod scan;
pub mod shared;

/// The folder a command writes to without `--out`: `joint-limits/<name>` in the current
/// folder.
#[must_use]
pub fn default_out(name: &str) -> std::path::PathBuf {
    std::path::Path::new("joint-limits").join(name)
}

/// The parser of a count option bounded to `range`, so that no flag allocates past its upper
/// end. Its error names the range, for a negative or fractional value too (where Rust's
/// integer parse would say only "invalid digit found in string").
pub fn count_in(
    range: std::ops::RangeInclusive<usize>,
) -> impl Fn(&str) -> Result<usize, String> + Clone + Send + Sync {
    move |s| match s.parse::<usize>() {
        Ok(n) if range.contains(&n) => Ok(n),
        _ => Err(format!("'{s}' is not a whole number from {} to {}", range.start(), range.end())),
    }
}

/// Parses a `--seed`: any whole number from 0 to 2⁶⁴ − 1.
///
/// # Errors
/// A message naming the range, for a negative or fractional value too.
pub fn seed(s: &str) -> Result<u64, String> {
    s.parse().map_err(|_| format!("'{s}' is not a whole number from 0 to {}", u64::MAX))
}

/// Serialises one of the core crate's named enums by its name (`"paper"`, `"map"`, …).
///
/// # Errors
/// The serializer's.
pub fn serialize_name<T: std::fmt::Display, S: serde::Serializer>(value: &T, s: S) -> Result<S::Ok, S::Error> {
    s.collect_str(value)
}

/// Writes `text` to stdout and flushes it: a write that fails (a full disk) is an error the
/// command returns, where `print!` would panic, and a closed pipe (`train audit | head -3`) is
/// [`StdoutClosed`].
///
/// # Errors
/// [`StdoutClosed`] if the reader of stdout has gone, else the write's error.
pub fn print(text: impl std::fmt::Display) -> anyhow::Result<()> {
    use std::io::Write as _;
    let mut out = std::io::stdout().lock();
    match write!(out, "{text}").and_then(|()| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(StdoutClosed.into()),
        Err(e) => Err(anyhow::Error::new(e).context("cannot write to stdout")),
    }
}

/// Writes a line to stderr as `eprintln!` does, but a failed write (a full disk, a closed pipe)
/// is ignored where `eprintln!` would panic: progress and log lines are not the command's
/// result, so losing them is no reason to stop it.
#[macro_export]
macro_rules! note {
    ($($arg:tt)*) => {
        $crate::write_note(format_args!($($arg)*))
    };
}

/// The function behind [`note!`].
pub fn write_note(line: std::fmt::Arguments<'_>) {
    use std::io::Write as _;
    let _ = writeln!(std::io::stderr().lock(), "{line}");
}

/// The text `train` prints for a command's error: the contexts and their causes, each line's
/// control characters escaped (paths in them are the user's). When a mocap file's format
/// cannot be told and the command has an option that forces it, `format_option`
/// (`--format`; export's `--data-format`), the text ends by naming that option and its values,
/// or leaving the file out of `--data`.
#[must_use]
pub fn error_text(e: &anyhow::Error, format_option: Option<&str>) -> String {
    let mut text = format!("{e:#}");
    let hint = format_option.and_then(|option| {
        e.chain().find_map(|c| c.downcast_ref::<joint_limits::ReadError>()?.format_hint(&format!("pass {option}")))
    });
    if let Some(hint) = hint {
        // Found in a folder, the file may be notes beside the captures, which no format reads.
        text.push_str(&format!("; {hint}, or leave it out of --data if it holds no motion capture"));
    }
    let lines: Vec<String> = text.split('\n').map(|l| joint_limits::shown(l).to_string()).collect();
    lines.join("\n")
}

/// Takes `--out`'s folder for a new set ([`joint_limits::SetWriter::create`]), its errors
/// labelled with the option.
///
/// # Errors
/// As [`joint_limits::SetWriter::create`].
pub fn out_set(dir: impl AsRef<std::path::Path>) -> anyhow::Result<joint_limits::SetWriter> {
    use anyhow::Context as _;
    joint_limits::SetWriter::create(dir).context("--out")
}

/// Commits `set` ([`joint_limits::SetWriter::commit`]), and warns on stderr when the previous
/// set could not be removed, naming where it was left.
///
/// # Errors
/// As [`joint_limits::SetWriter::commit`].
pub fn commit_set(set: joint_limits::SetWriter) -> anyhow::Result<joint_limits::WrittenSet> {
    let written = set.commit()?;
    if let Some(old) = &written.leftover {
        note!(
            "warning: {} holds the new set, but its previous set could not be removed: it is left at {}; remove it by hand",
            joint_limits::shown_path(&written.dir),
            joint_limits::shown_path(old)
        );
    }
    Ok(written)
}

/// `path` made absolute and resolved as far as it exists ([`plot::resolved`]: links and `..`
/// of the part that exists, so that a printed path or command is short and names the linked
/// file itself); or as given if that fails (an empty path).
#[must_use]
pub fn absolute(path: &std::path::Path) -> std::path::PathBuf {
    plot::resolved(path).unwrap_or_else(|_| path.to_owned())
}

/// `s` as one word of a POSIX shell command: as it is if it holds only characters no shell
/// (zsh included) reads specially, else in single quotes; a relative path starting with `-`
/// gets `./` first, so that it is not read as an option.
#[must_use]
pub fn shell_word(s: &str) -> String {
    let s = if s.starts_with('-') { format!("./{s}") } else { s.to_owned() };
    let plain = !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || "_-./+,:@%".contains(c));
    if plain { s } else { format!("'{}'", s.replace('\'', "'\\''")) }
}

/// The most worker threads `--threads` takes: more than any machine this runs on has cores,
/// and few enough that a typing slip cannot exhaust the system's threads.
pub const MAX_THREADS: usize = 256;

/// The reader of stdout has gone (`| head` has read its lines): the command stops, and the
/// binary exits with success and no message, as Unix tools do.
#[derive(Debug)]
pub struct StdoutClosed;

impl std::fmt::Display for StdoutClosed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("stdout was closed")
    }
}

impl std::error::Error for StdoutClosed {}

#[cfg(test)]
mod tests {
    #[test]
    fn a_shown_path_is_absolute_and_resolved_as_far_as_it_exists() {
        let dir = tempfile::tempdir().unwrap();
        let real = std::fs::canonicalize(dir.path()).unwrap();
        std::fs::create_dir(real.join("a")).unwrap();
        assert_eq!(super::absolute(&real.join("a/../a/./")), real.join("a"));
        assert_eq!(super::absolute(&real.join("a/../b/c")), real.join("b/c"), "a path not made yet");
        // Past the part that exists nothing is resolved: `missing/..` may not be the folder.
        assert_eq!(super::absolute(&real.join("missing/../b")), real.join("missing/../b"));
        assert_eq!(super::absolute(std::path::Path::new("")), std::path::PathBuf::new());
    }

    #[test]
    fn an_unknown_format_is_followed_by_the_option_that_forces_one() {
        let dir = tempfile::tempdir().unwrap();
        let odd = dir.path().join("odd\x1b.dat");
        std::fs::write(&odd, "hello\n").unwrap();
        let read = |p: &std::path::Path| anyhow::Error::from(joint_limits::Motion::read(p, None).unwrap_err());
        let e = read(&odd).context("--data");
        let reader = format!(
            "--data: {}:1: cannot tell the format: expected a .bvh file, an .amc file or exp-map text (.txt, .txt.gz) with 99 or 117 columns",
            dir.path().join("odd\\u{1b}.dat").display()
        );
        assert_eq!(super::error_text(&e, None), reader);
        assert_eq!(
            super::error_text(&e, Some("--data-format")),
            format!(
                "{reader}; pass --data-format (h36m, cmu-expmap, bvh, asf-amc) to read it as one of these, or leave it out of --data if it holds no motion capture"
            )
        );
        // Any other error is printed as it is.
        let missing = read(&dir.path().join("missing.txt"));
        assert_eq!(super::error_text(&missing, Some("--format")), format!("{missing:#}"));
    }
}
