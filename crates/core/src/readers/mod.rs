//! Mocap readers: Human3.6M / CMU exp-map text (plain or gzip), BVH and ASF/AMC, into one
//! [`Motion`].
//!
//! Readers stream: [`MotionReader::next_frame`] parses one frame at a time into a reused
//! [`Frame`], so memory does not grow with the length of a file. [`Motion::read`] collects a
//! whole file. Every error names the file, the line (1-based) and what was expected.

mod asf;
mod bvh;
mod expmap;
mod files;
mod input;
mod number;

#[cfg(test)]
mod bad_input_tests;

pub use asf::{
    AMC_FRAME_RATE, AmcReader, AngleUnit, AsfChannel, AsfJoint, AsfLimit, AsfLimitViolation, AsfSkeleton, AsfUnits,
    MAX_ASF_BYTES, find_asf,
};
pub use bvh::BvhReader;
pub use expmap::ExpmapReader;
pub use files::{FileKind, MotionFiles, SkipReason, Skipped, motion_files};
pub use input::{
    MAX_CHANNELS, MAX_CHANNELS_PER_JOINT, MAX_FRAMES, MAX_JOINT_NAME_BYTES, MAX_JOINTS, MAX_LINE_BYTES,
    MAX_ROTATION_RAD,
};

use crate::echo::shown_path;
use crate::skeleton::Skeleton;
use glam::{Quat, Vec3};
use std::fmt;
use std::fs::File;
use std::io::{self, BufRead, BufReader, Read};
use std::path::{Path, PathBuf};

/// A mocap file format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Format {
    /// Human3.6M exp-map text: 99 comma-separated floats a line, 50 Hz, 32 joints.
    H36mExpmap,
    /// CMU exp-map text (`data/cmu/expmap`): 117 floats a line, 38 joints.
    CmuExpmap,
    /// Biovision hierarchy: `HIERARCHY` then `MOTION`.
    Bvh,
    /// Acclaim AMC motion with its ASF skeleton ([`AsfSkeleton`]; the `.asf` is found beside the
    /// `.amc` by [`find_asf`]).
    AsfAmc,
}

crate::named::named!(Format, "format" {
    H36mExpmap => "h36m",
    CmuExpmap => "cmu-expmap",
    Bvh => "bvh",
    AsfAmc => "asf-amc",
});

impl Format {
    /// The exp-map format whose lines hold `columns` values, if any.
    #[must_use]
    pub fn from_expmap_columns(columns: usize) -> Option<Self> {
        match columns {
            99 => Some(Self::H36mExpmap),
            117 => Some(Self::CmuExpmap),
            _ => None,
        }
    }
}

/// What went wrong while reading a mocap file.
///
/// Every message quotes input through [`echo`](crate::echo): at most [`ECHO_CHARS`](crate::ECHO_CHARS) characters,
/// control characters and bytes that are not UTF-8 escaped.
#[derive(Debug)]
pub enum ReadErrorKind {
    /// The operating system or the decompressor failed (a truncated `.gz` shows here). Its
    /// text is part of the [`ReadError`]'s message, so it is not repeated as the error's
    /// [`source`](std::error::Error::source).
    Io(io::Error),
    /// The input does not match the format; the text says what was expected.
    Syntax(String),
    /// The file ended before the data it announced.
    Truncated(String),
    /// Neither the name nor the content tells the format. The text says what was found and
    /// what was expected, and names no way out: a caller that takes the format from its user
    /// says how to force it ([`ReadError::format_hint`]; the readers take it as `format`).
    UnknownFormat(String),
    /// The file holds no data: zero bytes, or only blank space and `#` comment lines (when
    /// the format is detected; past [`MAX_LINE_BYTES`] of them detection stops with
    /// [`Self::UnknownFormat`]).
    Empty,
    /// A named pipe, socket or device where a mocap file or a folder was expected: reading
    /// it could block forever, so it is not opened.
    NotRegular(FileKind),
    /// A folder where a mocap file was expected ([`motion_files`] lists a folder's files).
    Folder,
    /// The input passes a per-file cap ([`MAX_LINE_BYTES`], [`MAX_JOINTS`], [`MAX_CHANNELS`],
    /// [`MAX_FRAMES`]); the text names the cap. (A rotation past [`MAX_ROTATION_RAD`] is a
    /// bad value, [`Self::Syntax`].)
    TooLarge(String),
}

/// A reading error with the file and the line (1-based; 0 when no line applies).
#[derive(Debug)]
pub struct ReadError {
    /// The file being read.
    pub path: PathBuf,
    /// The 1-based line, or 0.
    pub line: usize,
    /// What went wrong.
    pub kind: ReadErrorKind,
}

impl ReadError {
    pub(crate) fn syntax(path: &Path, line: usize, msg: impl Into<String>) -> Self {
        Self { path: path.to_owned(), line, kind: ReadErrorKind::Syntax(msg.into()) }
    }

    pub(crate) fn truncated(path: &Path, line: usize, msg: impl Into<String>) -> Self {
        Self { path: path.to_owned(), line, kind: ReadErrorKind::Truncated(msg.into()) }
    }

    pub(crate) fn io(path: &Path, line: usize, e: io::Error) -> Self {
        Self { path: path.to_owned(), line, kind: ReadErrorKind::Io(e) }
    }

    pub(crate) fn too_large(path: &Path, line: usize, msg: impl Into<String>) -> Self {
        Self { path: path.to_owned(), line, kind: ReadErrorKind::TooLarge(msg.into()) }
    }

    /// For a file whose format cannot be told ([`ReadErrorKind::UnknownFormat`]), the way out
    /// a caller that takes the format from its user offers: `way` (such as "pass --format")
    /// followed by every format's name; `None` for any other error.
    #[must_use]
    pub fn format_hint(&self, way: &str) -> Option<String> {
        matches!(self.kind, ReadErrorKind::UnknownFormat(_))
            .then(|| format!("{way} ({}) to read it as one of these", Format::NAMES.join(", ")))
    }

    /// The error of [`input::read_line`] at `line`.
    pub(crate) fn line(path: &Path, line: usize, e: input::LineError) -> Self {
        match e {
            input::LineError::Io(e) => Self::io(path, line, e),
            input::LineError::TooLong { lone_cr: false } => Self::too_large(
                path,
                line,
                format!(
                    "the line is longer than {MAX_LINE_BYTES} bytes; expected mocap text, whose lines are a few kilobytes"
                ),
            ),
            input::LineError::TooLong { lone_cr: true } => Self::too_large(
                path,
                line,
                format!(
                    "the line is longer than {MAX_LINE_BYTES} bytes: its lines end in a lone carriage return (classic Mac OS), so they read as one; expected \\n or \\r\\n line ends"
                ),
            ),
        }
    }
}

impl fmt::Display for ReadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", shown_path(&self.path))?;
        if self.line > 0 {
            write!(f, ":{}", self.line)?;
        }
        match &self.kind {
            ReadErrorKind::Io(e) => write!(f, ": {e}"),
            ReadErrorKind::Syntax(m) => write!(f, ": {m}"),
            ReadErrorKind::Truncated(m) => write!(f, ": truncated file: {m}"),
            ReadErrorKind::UnknownFormat(m) => write!(f, ": {m}"),
            ReadErrorKind::Empty => write!(
                f,
                ": the file is empty (no data: blank space or comments only); expected a BVH hierarchy, an AMC motion or exp-map text with 99 or 117 columns a line"
            ),
            ReadErrorKind::NotRegular(kind) => {
                write!(f, ": {kind}, not a regular file; expected a mocap file (BVH, AMC or exp-map text)")
            }
            ReadErrorKind::Folder => {
                write!(f, ": a folder, not a file; expected a mocap file (BVH, AMC or exp-map text)")
            }
            ReadErrorKind::TooLarge(m) => write!(f, ": {m}"),
        }
    }
}

/// The message already holds the text of an I/O error, so no error is given as the source:
/// a caller printing the chain (`{:#}` in `anyhow`) shows each cause once.
impl std::error::Error for ReadError {}

/// One frame of motion: the root position and each joint's local rotation.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Frame {
    /// Root position in the data's units. Zero for exp-map text, whose first columns hold
    /// per-frame *changes* of root position and orientation, not a pose.
    pub root_position: Vec3,
    /// Local column-vector rotation of each joint relative to its parent.
    pub rotations: Vec<Quat>,
}

/// A whole motion in memory: skeleton, frame rate, frames and any doubt about its units.
#[derive(Clone, Debug, PartialEq)]
pub struct Motion {
    /// The skeleton the frames animate.
    pub skeleton: Skeleton,
    /// Frames per second.
    pub frame_rate: f32,
    /// The frames, in time order.
    pub frames: Vec<Frame>,
    /// A sign, read in the file, that its rotations are not in the unit its format states
    /// ([`MotionReader::units_doubt`]).
    pub units_doubt: Option<UnitsDoubt>,
}

/// A sign that a file's rotations are not in the unit its format states, which the values
/// alone cannot prove: the file is read as the format says, and a caller may warn.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum UnitsDoubt {
    /// BVH rotations are degrees, yet every one lies within ±2π (6.28), as radians do, and
    /// some reach at least [`UnitsDoubt::RADIANS_FLOOR`], as a moving joint's do in radians:
    /// a motion in degrees stays within 6.28° only if it barely moves.
    Radians {
        /// The largest magnitude of a rotation value in the file, as written.
        widest: f32,
    },
}

impl UnitsDoubt {
    /// The widest rotation value (as written) below which a file in radians would hardly
    /// move (0.5 rad, 29°), so no doubt is raised.
    pub const RADIANS_FLOOR: f32 = 0.5;

    /// The doubt a BVH file raises whose rotation values reach at most `widest` in magnitude
    /// ([`BvhReader::widest_rotation`]), if any.
    #[must_use]
    pub fn of_bvh(widest: f32) -> Option<Self> {
        (Self::RADIANS_FLOOR..=std::f32::consts::TAU).contains(&widest).then_some(Self::Radians { widest })
    }
}

impl fmt::Display for UnitsDoubt {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Radians { widest } => write!(
                f,
                "every rotation in it lies within ±{widest:.2} (read as degrees: {widest:.2}°), as if written in radians (BVH rotations are degrees, and a motion in degrees stays so close to its rest pose only if it barely moves); if they are radians, multiply them by 180/π"
            ),
        }
    }
}

impl Motion {
    /// Reads a whole file; the format is detected unless `format` is given.
    ///
    /// # Errors
    /// [`ReadError`] naming the file, the line and what was expected.
    pub fn read(path: &Path, format: Option<Format>) -> Result<Self, ReadError> {
        let mut reader = MotionReader::open(path, format)?;
        let mut frames = Vec::new();
        let mut frame = Frame::default();
        while reader.next_frame(&mut frame)? {
            frames.push(frame.clone());
        }
        Ok(Self {
            skeleton: reader.skeleton().clone(),
            frame_rate: reader.frame_rate(),
            frames,
            units_doubt: reader.units_doubt(),
        })
    }
}

/// A streaming reader of any supported format.
pub enum MotionReader {
    /// Exp-map text.
    Expmap(ExpmapReader<Box<dyn BufRead + Send>>),
    /// BVH.
    Bvh(BvhReader<Box<dyn BufRead + Send>>),
    /// AMC with its ASF (build one with [`AmcReader::new`] to name the ASF yourself).
    Amc(AmcReader<Box<dyn BufRead + Send>>),
}

/// Read buffer size: large enough that system calls and gzip blocks are not the bottleneck.
const BUFFER: usize = 1 << 18;

impl MotionReader {
    /// Opens `path` (`.gz` is decompressed on the fly) and detects its format from the name and
    /// content, unless `format` is given.
    ///
    /// # Errors
    /// [`ReadError`] if the file cannot be opened, the format cannot be told (an exp-map
    /// file's first data line, whose columns are counted, not read), or its header (the BVH
    /// hierarchy, the AMC's ASF) is malformed; exp-map values are read, and refused, frame by
    /// frame ([`Self::next_frame`]). [`ReadErrorKind::Empty`] for
    /// an empty file when the format is detected; [`ReadErrorKind::NotRegular`] for a named
    /// pipe, socket or device, which is not opened; [`ReadErrorKind::Folder`] for a folder.
    pub fn open(path: &Path, format: Option<Format>) -> Result<Self, ReadError> {
        // Opening a named pipe blocks until a writer comes: tell the kind of file first.
        let meta = std::fs::metadata(path).map_err(|e| ReadError::io(path, 0, e))?;
        if let Some(kind) = FileKind::of_special(&meta.file_type()) {
            return Err(ReadError { path: path.to_owned(), line: 0, kind: ReadErrorKind::NotRegular(kind) });
        }
        // A folder opens, and its first read fails with the system's "Is a directory".
        if meta.is_dir() {
            return Err(ReadError { path: path.to_owned(), line: 0, kind: ReadErrorKind::Folder });
        }
        // Zero bytes is no data whatever the name (an empty `.gz` is not even a gzip stream).
        if meta.len() == 0 && format.is_none() {
            return Err(ReadError { path: path.to_owned(), line: 0, kind: ReadErrorKind::Empty });
        }
        let file = File::open(path).map_err(|e| ReadError::io(path, 0, e))?;
        let raw: Box<dyn Read + Send> = if is_gzip(path) {
            Box::new(flate2::read::MultiGzDecoder::new(BufReader::with_capacity(BUFFER, file)))
        } else {
            Box::new(file)
        };
        let mut input: Box<dyn BufRead + Send> = Box::new(BufReader::with_capacity(BUFFER, raw));
        skip_bom(path, &mut input)?;
        let (format, input) = match format {
            Some(f) => (f, input),
            None => detect(path, input)?,
        };
        Self::from_reader(path, input, format)
    }

    /// A reader over already-open input; `path` names it in errors.
    ///
    /// # Errors
    /// As [`Self::open`].
    pub fn from_reader(path: &Path, input: Box<dyn BufRead + Send>, format: Format) -> Result<Self, ReadError> {
        Ok(match format {
            Format::H36mExpmap => Self::Expmap(ExpmapReader::new(path, input, Skeleton::h36m())),
            Format::CmuExpmap => Self::Expmap(ExpmapReader::new(path, input, Skeleton::cmu_expmap())),
            Format::Bvh => Self::Bvh(BvhReader::new(path, input)?),
            Format::AsfAmc => Self::Amc(asf::open_amc(path, input)?),
        })
    }

    /// The format being read (the one detected, or the one given to [`Self::open`]).
    #[must_use]
    pub fn format(&self) -> Format {
        match self {
            Self::Expmap(r) if *r.skeleton() == Skeleton::h36m() => Format::H36mExpmap,
            Self::Expmap(_) => Format::CmuExpmap,
            Self::Bvh(_) => Format::Bvh,
            Self::Amc(_) => Format::AsfAmc,
        }
    }

    /// The skeleton the frames animate.
    #[must_use]
    pub fn skeleton(&self) -> &Skeleton {
        match self {
            Self::Expmap(r) => r.skeleton(),
            Self::Bvh(r) => r.skeleton(),
            Self::Amc(r) => r.skeleton(),
        }
    }

    /// Frames per second.
    #[must_use]
    pub fn frame_rate(&self) -> f32 {
        match self {
            Self::Expmap(r) => r.frame_rate(),
            Self::Bvh(r) => r.frame_rate(),
            Self::Amc(r) => r.frame_rate(),
        }
    }

    /// A sign, in the frames read so far, that the file's rotations are not in its format's
    /// unit ([`UnitsDoubt`]): BVH rotations that look like radians. Ask after the last frame.
    #[must_use]
    pub fn units_doubt(&self) -> Option<UnitsDoubt> {
        match self {
            Self::Bvh(r) => UnitsDoubt::of_bvh(r.widest_rotation()),
            Self::Expmap(_) | Self::Amc(_) => None,
        }
    }

    /// Reads the next frame into `frame`; `Ok(false)` at the end of the data.
    ///
    /// # Errors
    /// [`ReadError`] naming the file, the line and what was expected.
    pub fn next_frame(&mut self, frame: &mut Frame) -> Result<bool, ReadError> {
        match self {
            Self::Expmap(r) => r.next_frame(frame),
            Self::Bvh(r) => r.next_frame(frame),
            Self::Amc(r) => r.next_frame(frame),
        }
    }
}

fn is_gzip(path: &Path) -> bool {
    path.extension().is_some_and(|e| e.eq_ignore_ascii_case("gz"))
}

/// The name of `path` without a trailing `.gz`, lower-cased.
fn inner_name(path: &Path) -> String {
    let name = path.file_name().map(|n| n.to_string_lossy().to_lowercase()).unwrap_or_default();
    strip_gz(&name).to_owned()
}

/// `name` without a `.gz` ending, in any case: the name of the file inside.
pub(crate) fn strip_gz(name: &str) -> &str {
    let gz = name.len().checked_sub(3).filter(|&i| name.get(i..).is_some_and(|e| e.eq_ignore_ascii_case(".gz")));
    gz.map_or(name, |i| &name[..i])
}

/// Skips a UTF-8 byte-order mark at the start of `input`, as Windows editors write one.
pub(crate) fn skip_bom<R: BufRead + ?Sized>(path: &Path, input: &mut R) -> Result<(), ReadError> {
    const BOM: &[u8] = b"\xEF\xBB\xBF";
    if input.fill_buf().map_err(|e| ReadError::io(path, 1, e))?.starts_with(BOM) {
        input.consume(BOM.len());
    }
    Ok(())
}

/// Blank and `#` comment bytes read at most before the first line that tells the format.
const MAX_DETECT_BYTES: usize = MAX_LINE_BYTES;

/// Tells the format from the name (`.bvh`; `.amc` or `.asf`; `.txt`/`.csv`) and the content (`HIERARCHY`;
/// an AMC header; the column count of the first exp-map line). It reads through the first
/// line that is neither blank nor a `#` comment and gives the input back whole, those lines
/// first, so the reader numbers lines from the start.
fn detect(path: &Path, mut input: Box<dyn BufRead + Send>) -> Result<(Format, Box<dyn BufRead + Send>), ReadError> {
    let name = inner_name(path);
    let (mut head, mut line, mut n) = (Vec::new(), Vec::new(), 0);
    loop {
        n += 1;
        let len = input::read_line(&mut input, &mut line).map_err(|e| ReadError::line(path, n, e))?;
        head.extend_from_slice(&line);
        if len == 0 {
            // Only blank space and comments: no data.
            return Err(ReadError { path: path.to_owned(), line: 0, kind: ReadErrorKind::Empty });
        }
        let content = line.trim_ascii();
        if !content.is_empty() && !content.starts_with(b"#") {
            break;
        }
        if head.len() > MAX_DETECT_BYTES {
            return Err(ReadError {
                path: path.to_owned(),
                line: n,
                kind: ReadErrorKind::UnknownFormat(format!(
                    "the first {n} lines ({} bytes) are blank or comments; expected mocap data",
                    head.len()
                )),
            });
        }
    }
    let format = detect_from(path, &name, &head, n)?;
    Ok((format, Box::new(io::Cursor::new(head).chain(input))))
}

/// [`detect`]'s decision from the lines read, `head`, the last of them line `n`.
fn detect_from(path: &Path, name: &str, head: &[u8], n: usize) -> Result<Format, ReadError> {
    let text = String::from_utf8_lossy(head);
    let trimmed = text.trim_start();
    if name.ends_with(".bvh") || trimmed.starts_with("HIERARCHY") {
        return Ok(Format::Bvh);
    }
    // An `.asf` is the skeleton of AMC motions: the AMC reader says to open a motion instead.
    if name.ends_with(".amc") || name.ends_with(".asf") || asf::looks_like_amc(trimmed) {
        return Ok(Format::AsfAmc);
    }
    // The line that stopped the reading: the first that is neither blank nor a comment.
    let first = trimmed.lines().rev().find(|l| !l.trim().is_empty()).unwrap_or("");
    let columns = first.split(',').count();
    if let Some(f) = Format::from_expmap_columns(columns) {
        return Ok(f);
    }
    let what = if name.ends_with(".txt") || name.ends_with(".csv") {
        format!("exp-map text with {columns} columns on its first data line; expected 99 (Human3.6M) or 117 (CMU)")
    } else {
        "cannot tell the format: expected a .bvh file, an .amc file or exp-map text (.txt, .txt.gz) with 99 or 117 columns".to_owned()
    };
    Err(ReadError { path: path.to_owned(), line: n, kind: ReadErrorKind::UnknownFormat(what) })
}

/// Whether `path` is named like a mocap file this crate reads (an `.amc` motion counts, its
/// `.asf` skeleton does not).
#[must_use]
pub fn is_motion_file(path: &Path) -> bool {
    let name = inner_name(path);
    [".bvh", ".amc", ".txt", ".csv"].iter().any(|e| name.ends_with(e))
}
