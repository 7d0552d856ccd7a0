//! The manifest of a set folder: which files one run wrote, with their sizes and checksums.
//!
//! A set ([`SetWriter`](crate::SetWriter)) is written whole: every file into a fresh folder,
//! then [`MANIFEST_FILE`] last, then the folder swapped in for the previous set. The manifest
//! lets a reader tell the set apart from a folder whose files come from different runs or were
//! changed afterwards ([`LimitSet::load`](crate::LimitSet::load) refuses such a folder, naming
//! the files).
//!
//! Layout: UTF-8 text, one record a line, fields separated by one space:
//!
//! ```text
//! joint-limits set
//! version 1
//! run 1765806360-123456789-4242-0
//! file 186868 1a2b3c4d Head.jlim
//! file 75808 0badf00d plots/Head_swing.png
//! end 2
//! ```
//!
//! `run` names the run that wrote the set; each `file` line gives the file's length in bytes, its CRC-32 (IEEE, as
//! eight hexadecimal digits) and its path inside the folder (`/`-separated, the rest of the
//! line); `end` gives the number of `file` lines, so a cut manifest is told from a whole one.

use crate::echo::{echo, shown, shown_path};
use std::fmt;
use std::path::{Component, Path, PathBuf};

/// The name of the manifest inside a set folder.
pub const MANIFEST_FILE: &str = "manifest.jlset";

/// The version of the manifest layout this crate writes and reads.
pub const MANIFEST_VERSION: u32 = 1;

/// The largest manifest read: 1 MiB, about 20,000 files.
pub const MAX_MANIFEST_BYTES: u64 = 1 << 20;

const HEADER: &str = "joint-limits set";

/// One file of a set as its manifest records it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ManifestEntry {
    /// Its path inside the set folder, `/`-separated (`Head.jlim`, `plots/Head_swing.png`).
    pub name: String,
    /// Its length, bytes.
    pub len: u64,
    /// The CRC-32 (IEEE) of its bytes.
    pub crc32: u32,
}

impl ManifestEntry {
    /// The entry of a file called `name` holding `bytes`.
    #[must_use]
    pub fn of(name: &str, bytes: &[u8]) -> Self {
        Self { name: name.to_owned(), len: bytes.len() as u64, crc32: crc32fast::hash(bytes) }
    }

    /// Whether it is a model file at the top of the folder, the files a [`crate::LimitSet`]
    /// loads.
    #[must_use]
    pub fn is_model(&self) -> bool {
        is_model_name(&self.name)
    }
}

/// Whether `name` (a path inside a set folder, `/`-separated) is a model file at its top:
/// `<Joint>.jlim`, not in a subfolder.
#[must_use]
pub fn is_model_name(name: &str) -> bool {
    !name.contains('/') && Path::new(name).extension().is_some_and(|e| e == crate::MODEL_EXTENSION)
}

/// The manifest of a set: the run that wrote it and its files, sorted by name.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SetManifest {
    run: String,
    entries: Vec<ManifestEntry>,
}

/// Why a manifest could not be read.
#[derive(Debug)]
pub struct ManifestError {
    /// The manifest file (or the name it was given, for bytes not read from a file).
    pub path: PathBuf,
    /// The line, 1-based; 0 for the file as a whole.
    pub line: usize,
    /// What went wrong.
    pub kind: ManifestErrorKind,
}

/// What went wrong with a manifest.
#[derive(Debug)]
pub enum ManifestErrorKind {
    /// The operating system failed to read it.
    Io(std::io::Error),
    /// Not a regular file, so not read.
    NotRegular,
    /// Larger than [`MAX_MANIFEST_BYTES`]: not read.
    TooLarge {
        /// Its length, bytes.
        len: u64,
    },
    /// It was written by another version of the layout.
    Version {
        /// The version in the file.
        found: u32,
    },
    /// A line is not what the layout expects there.
    Syntax(String),
}

impl fmt::Display for ManifestError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", shown_path(&self.path))?;
        if self.line > 0 {
            write!(f, ":{}", self.line)?;
        }
        f.write_str(": ")?;
        let expected = "expected a set manifest written by `train`";
        match &self.kind {
            ManifestErrorKind::Io(e) => write!(f, "{e}"),
            ManifestErrorKind::NotRegular => write!(f, "not a regular file; {expected}"),
            ManifestErrorKind::TooLarge { len } => {
                write!(f, "{len} bytes, more than the {MAX_MANIFEST_BYTES} a manifest may hold; {expected}")
            }
            ManifestErrorKind::Version { found } => write!(
                f,
                "set manifest version {found}; this build reads version {MANIFEST_VERSION}: rebuild the set with this version of `train`"
            ),
            ManifestErrorKind::Syntax(what) => write!(f, "{what}; {expected}"),
        }
    }
}

/// The message holds the text of an I/O error, so none is given as the source.
impl std::error::Error for ManifestError {}

impl SetManifest {
    /// The manifest of a set written by run `run`, of `entries` (sorted here).
    ///
    /// # Panics
    /// If `run` is empty or holds white space, an entry's name is not a plain relative path,
    /// or two entries share a name ([`Self::from_bytes`] would refuse the text).
    #[must_use]
    pub fn new(run: &str, mut entries: Vec<ManifestEntry>) -> Self {
        assert!(!run.is_empty() && !run.contains(char::is_whitespace), "run id {run:?}");
        for e in &entries {
            assert!(check_name(&e.name).is_ok(), "file name {:?}", e.name);
        }
        entries.sort_by(|a, b| a.name.cmp(&b.name));
        if let Some(w) = entries.windows(2).find(|w| w[0].name == w[1].name) {
            panic!("file name {:?} listed twice", w[0].name);
        }
        Self { run: run.to_owned(), entries }
    }

    /// The run that wrote the set.
    #[must_use]
    pub fn run(&self) -> &str {
        &self.run
    }

    /// Its files, sorted by name.
    #[must_use]
    pub fn entries(&self) -> &[ManifestEntry] {
        &self.entries
    }

    /// The entry of the file `name`, if the set has one.
    #[must_use]
    pub fn get(&self, name: &str) -> Option<&ManifestEntry> {
        self.entries.binary_search_by(|e| e.name.as_str().cmp(name)).ok().map(|i| &self.entries[i])
    }

    /// The manifest's text.
    #[must_use]
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut s = format!("{HEADER}\nversion {MANIFEST_VERSION}\nrun {}\n", self.run);
        for e in &self.entries {
            s.push_str(&format!("file {} {:08x} {}\n", e.len, e.crc32, e.name));
        }
        s.push_str(&format!("end {}\n", self.entries.len()));
        s.into_bytes()
    }

    /// Reads the manifest at `path`.
    ///
    /// # Errors
    /// [`ManifestError`] if it cannot be read, is not a regular file, is larger than
    /// [`MAX_MANIFEST_BYTES`] or does not parse ([`Self::from_bytes`]).
    pub fn load(path: &Path) -> Result<Self, ManifestError> {
        let fail = |kind| ManifestError { path: path.to_owned(), line: 0, kind };
        let meta = std::fs::metadata(path).map_err(|e| fail(ManifestErrorKind::Io(e)))?;
        if !meta.is_file() {
            return Err(fail(ManifestErrorKind::NotRegular));
        }
        if meta.len() > MAX_MANIFEST_BYTES {
            return Err(fail(ManifestErrorKind::TooLarge { len: meta.len() }));
        }
        let bytes = std::fs::read(path).map_err(|e| fail(ManifestErrorKind::Io(e)))?;
        Self::from_bytes(path, &bytes)
    }

    /// Parses a manifest's text; `path` names it in errors.
    ///
    /// # Errors
    /// [`ManifestError`] naming the line: a missing or unknown header line, another version, a
    /// field that is not a number, a file name that is not a plain relative path or that
    /// appears twice, a count at `end` that is not the number of files, or text after it.
    pub fn from_bytes(path: &Path, bytes: &[u8]) -> Result<Self, ManifestError> {
        let err = |line: usize, kind| ManifestError { path: path.to_owned(), line, kind };
        let syntax = |line: usize, what: String| err(line, ManifestErrorKind::Syntax(what));
        if bytes.len() as u64 > MAX_MANIFEST_BYTES {
            return Err(err(0, ManifestErrorKind::TooLarge { len: bytes.len() as u64 }));
        }
        // The last line's newline ends it; it does not begin an empty line.
        let body = bytes.strip_suffix(b"\n").unwrap_or(bytes);
        let last = body.split(|&b| b == b'\n').count();
        let mut lines = body.split(|&b| b == b'\n').enumerate().map(|(i, l)| (i + 1, l));
        let mut next = |what: &str| -> Result<(usize, &str), ManifestError> {
            match lines.next() {
                Some((no, l)) => std::str::from_utf8(l)
                    .map(|t| (no, t))
                    .map_err(|_| syntax(no, format!("{} is not UTF-8 text; expected {what}", echo(l)))),
                None => Err(syntax(last, format!("the manifest ends after this line; expected {what}"))),
            }
        };
        let (no, first) = next(&format!("'{HEADER}'"))?;
        if first != HEADER {
            return Err(syntax(no, format!("found {}; expected '{HEADER}'", echo(first.as_bytes()))));
        }
        let field = |no: usize, line: &str, key: &str| -> Result<String, ManifestError> {
            match line.strip_prefix(key).and_then(|r| r.strip_prefix(' ')) {
                Some(v) if !v.is_empty() && !v.contains(char::is_whitespace) => Ok(v.to_owned()),
                _ => Err(syntax(no, format!("found {}; expected '{key} <value>'", echo(line.as_bytes())))),
            }
        };
        let (no, line) = next("'version <number>'")?;
        let version = field(no, line, "version")?;
        match version.parse::<u32>() {
            Ok(MANIFEST_VERSION) => {}
            Ok(found) => return Err(err(no, ManifestErrorKind::Version { found })),
            Err(_) => return Err(syntax(no, format!("version {}; expected a whole number", echo(version.as_bytes())))),
        }
        let (no, line) = next("'run <id>'")?;
        let run = field(no, line, "run")?;
        let mut entries: Vec<ManifestEntry> = Vec::new();
        let mut names = std::collections::HashSet::new();
        loop {
            let (no, line) = next("'file <bytes> <crc32> <name>' or 'end <count>'")?;
            if let Some(rest) = line.strip_prefix("file ") {
                let mut parts = rest.splitn(3, ' ');
                let (len, crc, name) = (parts.next(), parts.next(), parts.next());
                let bad = || {
                    syntax(
                        no,
                        format!(
                            "found {}; expected 'file <bytes> <crc32: 8 hex digits> <name>'",
                            echo(line.as_bytes())
                        ),
                    )
                };
                let len = len.and_then(|l| l.parse::<u64>().ok()).ok_or_else(bad)?;
                let crc32 =
                    crc.filter(|c| c.len() == 8).and_then(|c| u32::from_str_radix(c, 16).ok()).ok_or_else(bad)?;
                let name = name.ok_or_else(bad)?;
                check_name(name).map_err(|why| syntax(no, format!("file name {}: {why}", echo(name.as_bytes()))))?;
                if !names.insert(name) {
                    return Err(syntax(no, format!("file {} is listed twice", echo(name.as_bytes()))));
                }
                entries.push(ManifestEntry { name: name.to_owned(), len, crc32 });
            } else {
                let count = field(no, line, "end").map_err(|_| {
                    syntax(
                        no,
                        format!(
                            "found {}; expected 'file <bytes> <crc32> <name>' or 'end <count>'",
                            echo(line.as_bytes())
                        ),
                    )
                })?;
                if count.parse::<usize>().ok() != Some(entries.len()) {
                    return Err(syntax(
                        no,
                        format!(
                            "found {} after {n} file lines; expected 'end {n}'",
                            echo(line.as_bytes()),
                            n = entries.len()
                        ),
                    ));
                }
                break;
            }
        }
        if let Some((no, line)) = lines.next() {
            return Err(syntax(no, format!("found {} after 'end'; expected nothing", echo(line))));
        }
        entries.sort_by(|a, b| a.name.cmp(&b.name));
        Ok(Self { run, entries })
    }

    /// Compares the model files present at the top of a set folder (their entries, as
    /// [`ManifestEntry::of`] makes them) with the models this manifest lists: every entry of
    /// `present` must be listed, with its length and CRC-32, and every model listed must be
    /// present; files the manifest lists that are not models need not be. The caller passes
    /// only the model files (a folder's `.jlim` files).
    #[must_use]
    pub fn check_models(&self, present: &[ManifestEntry]) -> Vec<SetProblem> {
        let mut problems = Vec::new();
        for found in present {
            match self.get(&found.name) {
                None => problems.push(SetProblem::Unlisted { name: found.name.clone() }),
                Some(listed) if (listed.len, listed.crc32) != (found.len, found.crc32) => {
                    problems.push(SetProblem::Changed { listed: listed.clone(), found: found.clone() });
                }
                Some(_) => {}
            }
        }
        for e in self.entries.iter().filter(|e| e.is_model()) {
            if !present.iter().any(|p| p.name == e.name) {
                problems.push(SetProblem::Missing { name: e.name.clone() });
            }
        }
        problems.sort_by(|a, b| a.name().cmp(b.name()));
        problems
    }
}

/// A plain relative path of normal components, `/`-separated, without white space at its
/// ends, control characters or names starting with `.` (kept for temporary files).
pub(crate) fn check_name(name: &str) -> Result<(), &'static str> {
    if name.is_empty() || name.contains(char::is_control) || name.contains('\\') {
        return Err("expected a relative path without control characters or backslashes");
    }
    for part in name.split('/') {
        if part.is_empty() || part.starts_with('.') || part.trim() != part {
            return Err("expected a relative path whose parts are names, none starting with '.'");
        }
        if part.len() > 255 {
            return Err("expected names of at most 255 bytes, as file systems allow");
        }
    }
    if Path::new(name).components().any(|c| !matches!(c, Component::Normal(_))) {
        return Err("expected a relative path of plain names");
    }
    Ok(())
}

/// How a set folder's model files differ from its manifest.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SetProblem {
    /// A model file the manifest lists is not in the folder.
    Missing {
        /// The file.
        name: String,
    },
    /// A model file in the folder that the manifest does not list: from another run, or
    /// added by hand.
    Unlisted {
        /// The file.
        name: String,
    },
    /// A model file whose bytes are not those the manifest records: written by another run,
    /// or changed since.
    Changed {
        /// What the manifest records.
        listed: ManifestEntry,
        /// What the folder holds.
        found: ManifestEntry,
    },
}

impl SetProblem {
    /// The file concerned.
    #[must_use]
    pub fn name(&self) -> &str {
        match self {
            Self::Missing { name } | Self::Unlisted { name } => name,
            Self::Changed { listed, .. } => &listed.name,
        }
    }
}

impl fmt::Display for SetProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Missing { name } => write!(f, "{} is missing", shown(name)),
            Self::Unlisted { name } => write!(f, "{} is not part of the set", shown(name)),
            Self::Changed { listed, found } => write!(
                f,
                "{} is not the file the set was written with ({} bytes, CRC-32 {:08x}; the manifest lists {} bytes, CRC-32 {:08x})",
                shown(&listed.name),
                found.len,
                found.crc32,
                listed.len,
                listed.crc32
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn manifest() -> SetManifest {
        SetManifest::new(
            "17.5-42",
            vec![
                ManifestEntry::of("Neck.jlim", b"neck"),
                ManifestEntry::of("plots/Neck_swing.png", b"png"),
                ManifestEntry::of("Head.jlim", b"head"),
            ],
        )
    }

    #[test]
    #[should_panic(expected = "file name \"Head.jlim\" listed twice")]
    fn a_manifest_lists_each_file_once() {
        let _ =
            SetManifest::new("1-2", vec![ManifestEntry::of("Head.jlim", b"a"), ManifestEntry::of("Head.jlim", b"b")]);
    }

    #[test]
    fn text_round_trips_and_lists_files_sorted() {
        let m = manifest();
        let text = String::from_utf8(m.to_bytes()).unwrap();
        assert_eq!(
            text,
            format!(
                "joint-limits set\nversion 1\nrun 17.5-42\nfile 4 {:08x} Head.jlim\nfile 4 {:08x} Neck.jlim\nfile 3 {:08x} plots/Neck_swing.png\nend 3\n",
                crc32fast::hash(b"head"),
                crc32fast::hash(b"neck"),
                crc32fast::hash(b"png")
            )
        );
        let back = SetManifest::from_bytes(Path::new("m"), text.as_bytes()).unwrap();
        assert_eq!(back, m);
        assert_eq!(back.run(), "17.5-42");
        assert_eq!(back.get("Neck.jlim").unwrap().len, 4);
        assert!(back.get("Spine.jlim").is_none());
        let models: Vec<bool> = back.entries().iter().map(ManifestEntry::is_model).collect();
        assert_eq!(models, [true, true, false]);
    }

    #[test]
    fn damaged_manifests_are_refused_naming_the_line() {
        let good = String::from_utf8(manifest().to_bytes()).unwrap();
        let err = |text: &str| SetManifest::from_bytes(Path::new("set/manifest.jlset"), text.as_bytes()).unwrap_err();
        let cases: [(String, &str); 9] = [
            (good.replace("version 1\n", ""), "set/manifest.jlset:2: found 'run 17.5-42'; expected 'version <value>'"),
            (String::new(), "set/manifest.jlset:1: found ''; expected 'joint-limits set'"),
            (
                good.replace("version 1", "version 7"),
                "set/manifest.jlset:2: set manifest version 7; this build reads version 1",
            ),
            (good.replace("run 17.5-42", "run"), "set/manifest.jlset:3: found 'run'; expected 'run <value>'"),
            (good.replace("file 4 ", "file x "), "set/manifest.jlset:4: found 'file x "),
            (good.replace("Head.jlim", "../Head.jlim"), "set/manifest.jlset:4: file name '../Head.jlim': expected"),
            (
                good.replace("end 3", "end 2"),
                "set/manifest.jlset:7: found 'end 2' after 3 file lines; expected 'end 3'",
            ),
            (good.replace("end 3\n", ""), "set/manifest.jlset:6: the manifest ends after this line; expected 'file"),
            (
                good.clone() + "file 1 00000000 x.jlim\n",
                "set/manifest.jlset:8: found 'file 1 00000000 x.jlim' after 'end'",
            ),
        ];
        for (text, want) in &cases {
            let e = err(text).to_string();
            assert!(e.starts_with(want), "{e}\nwanted: {want}");
            assert!(e.contains("expected") || e.contains("rebuild"), "{e}");
        }
        let twice = good.replace("Neck.jlim", "Head.jlim");
        assert!(
            err(&twice).to_string().starts_with("set/manifest.jlset:5: file 'Head.jlim' is listed twice"),
            "{}",
            err(&twice)
        );
        let e = err(&good.replace("Head.jlim", &format!("{}.jlim", "H".repeat(900_000)))).to_string();
        assert!(e.len() < 300 && e.contains("at most 255 bytes"), "{e}");
        let long = good.replace("run 17.5-42", &format!("run {}", "x".repeat(10_000)));
        assert!(SetManifest::from_bytes(Path::new("m"), long.as_bytes()).is_ok(), "a long run id is no error");
        let long = good.replace("version 1", &format!("version {}", "x".repeat(10_000)));
        assert!(err(&long).to_string().len() < 300, "input is quoted with a bound");
    }

    #[test]
    fn models_are_checked_by_name_size_and_checksum() {
        let m = manifest();
        let of = ManifestEntry::of;
        assert!(m.check_models(&[of("Head.jlim", b"head"), of("Neck.jlim", b"neck")]).is_empty());
        let problems = m.check_models(&[of("Head.jlim", b"HEAD"), of("Spine.jlim", b"x")]);
        let text: Vec<String> = problems.iter().map(ToString::to_string).collect();
        assert_eq!(problems.iter().map(SetProblem::name).collect::<Vec<_>>(), ["Head.jlim", "Neck.jlim", "Spine.jlim"]);
        assert!(
            text[0].starts_with("Head.jlim is not the file the set was written with (4 bytes, CRC-32"),
            "{}",
            text[0]
        );
        assert_eq!(text[1], "Neck.jlim is missing");
        assert_eq!(text[2], "Spine.jlim is not part of the set");
    }
}
