//! Finding the mocap files of a data folder: each file once, whatever the links, and never a
//! named pipe or a device.

use super::{ReadError, ReadErrorKind, is_motion_file};
use crate::echo::shown_path;
use std::collections::HashMap;
use std::fmt;
use std::fs::FileType;
use std::path::{Path, PathBuf};

/// A kind of file that is neither a regular file nor a folder.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FileKind {
    /// A named pipe: opening it waits for a writer, reading it for data that may never come.
    Fifo,
    /// A Unix domain socket.
    Socket,
    /// A block device.
    BlockDevice,
    /// A character device (a terminal, `/dev/zero`): possibly endless.
    CharDevice,
    /// Another kind the operating system reports.
    Other,
}

impl FileKind {
    /// The kind of `file_type`, or `None` for a regular file or a folder (symbolic links are
    /// followed by the metadata calls of this module, so never seen here).
    #[must_use]
    pub fn of_special(file_type: &FileType) -> Option<Self> {
        if file_type.is_file() || file_type.is_dir() {
            return None;
        }
        #[cfg(unix)]
        {
            use std::os::unix::fs::FileTypeExt;
            if file_type.is_fifo() {
                return Some(Self::Fifo);
            }
            if file_type.is_socket() {
                return Some(Self::Socket);
            }
            if file_type.is_block_device() {
                return Some(Self::BlockDevice);
            }
            if file_type.is_char_device() {
                return Some(Self::CharDevice);
            }
        }
        Some(Self::Other)
    }
}

impl fmt::Display for FileKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Fifo => "a named pipe (FIFO)",
            Self::Socket => "a socket",
            Self::BlockDevice => "a block device",
            Self::CharDevice => "a character device",
            Self::Other => "a special file",
        })
    }
}

/// Why a path met while listing a data folder was not taken.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SkipReason {
    /// The same file or folder as a path taken earlier (the one held here): reached again
    /// through a symbolic link, or a link loop back to a folder already listed.
    Duplicate(PathBuf),
    /// Named like a mocap file but not a regular file, so not opened.
    NotRegular(FileKind),
}

/// A path passed over by [`motion_files`], and why.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Skipped {
    /// The path as met in the listing.
    pub path: PathBuf,
    /// Why it was not taken.
    pub reason: SkipReason,
}

impl fmt::Display for Skipped {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.reason {
            SkipReason::Duplicate(first) => {
                write!(f, "{}: skipped: the same file or folder as {}", shown_path(&self.path), shown_path(first))
            }
            SkipReason::NotRegular(kind) => {
                write!(f, "{}: skipped: {kind}, not a regular file", shown_path(&self.path))
            }
        }
    }
}

/// The mocap files of a data path and the paths passed over.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct MotionFiles {
    /// The files to read, sorted, each file once.
    pub files: Vec<PathBuf>,
    /// What was passed over, in the order met; callers report it.
    pub skipped: Vec<Skipped>,
}

/// The mocap files under `path`: `path` itself if it is a regular file, else every file named
/// like mocap ([`is_motion_file`]) below it, recursively, following symbolic links.
///
/// Folders are listed in sorted order and each file or folder is taken once, at the first
/// path that reaches it (compared by canonical path: a hard link is a file of its own). A
/// path that reaches something already taken, a link loop included, and a named pipe,
/// socket or device named like mocap are passed over and listed in
/// [`MotionFiles::skipped`]. The walk ends on any tree, since no folder is listed twice.
///
/// # Errors
/// The I/O error of a path that cannot be examined or a folder that cannot be listed, with
/// its path (a broken link named like mocap among them); [`ReadErrorKind::NotRegular`] if
/// `path` itself is a named pipe, socket or device.
pub fn motion_files(path: &Path) -> Result<MotionFiles, ReadError> {
    let io_err = |p: &Path, e| ReadError::io(p, 0, e);
    let meta = std::fs::metadata(path).map_err(|e| io_err(path, e))?;
    if let Some(kind) = FileKind::of_special(&meta.file_type()) {
        return Err(ReadError { path: path.to_owned(), line: 0, kind: ReadErrorKind::NotRegular(kind) });
    }
    let mut out = MotionFiles::default();
    if meta.is_file() {
        out.files.push(path.to_owned());
        return Ok(out);
    }
    // Canonical path → the first path that reached it.
    let mut taken: HashMap<PathBuf, PathBuf> = HashMap::new();
    taken.insert(std::fs::canonicalize(path).map_err(|e| io_err(path, e))?, path.to_owned());
    // Depth-first in sorted order: a stack of each open folder's remaining entries, reversed.
    let mut stack = vec![sorted_entries(path)?];
    while let Some(entries) = stack.last_mut() {
        let Some(p) = entries.pop() else {
            stack.pop();
            continue;
        };
        let meta = match std::fs::metadata(&p) {
            Ok(m) => m,
            // A broken link that no reader would open is no concern of the data.
            Err(_) if !is_motion_file(&p) => continue,
            Err(e) => return Err(io_err(&p, e)),
        };
        if !meta.is_dir() && !is_motion_file(&p) {
            continue;
        }
        if let Some(kind) = FileKind::of_special(&meta.file_type()) {
            out.skipped.push(Skipped { path: p, reason: SkipReason::NotRegular(kind) });
            continue;
        }
        let canonical = std::fs::canonicalize(&p).map_err(|e| io_err(&p, e))?;
        if let Some(first) = taken.get(&canonical) {
            out.skipped.push(Skipped { path: p, reason: SkipReason::Duplicate(first.clone()) });
            continue;
        }
        taken.insert(canonical, p.clone());
        if meta.is_dir() {
            stack.push(sorted_entries(&p)?);
        } else {
            out.files.push(p);
        }
    }
    out.files.sort();
    Ok(out)
}

/// The entries of folder `dir`, sorted in reverse so that popping yields them in order.
fn sorted_entries(dir: &Path) -> Result<Vec<PathBuf>, ReadError> {
    let io_err = |e| ReadError::io(dir, 0, e);
    let mut entries = std::fs::read_dir(dir)
        .map_err(io_err)?
        .map(|e| e.map(|e| e.path()))
        .collect::<Result<Vec<_>, _>>()
        .map_err(io_err)?;
    entries.sort_unstable_by(|a, b| b.cmp(a));
    Ok(entries)
}
