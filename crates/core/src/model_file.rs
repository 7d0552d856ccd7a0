//! Versioned, checksummed, atomically written model files.
//!
//! Layout (little-endian): the 8-byte magic `b"JLIMITS\0"`, the format version (`u32`), the
//! payload length (`u64`), the payload's CRC-32 (`u32`), then the payload: the value encoded
//! with postcard (compact varint serde). A truncated or corrupted file fails the length or the
//! checksum; a file of another version is refused with both versions named. Every refusal
//! says what the file is and what was expected; a file is at most [`MAX_MODEL_BYTES`] and must
//! be a regular file (a named pipe is never opened).
//!
//! Writes go to a temporary file beside the target, are synced, then renamed over it, so an
//! interrupted run never leaves a half-written file.

use serde::{Serialize, de::DeserializeOwned};
use std::fmt;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The first bytes of every model file.
pub const MAGIC: [u8; 8] = *b"JLIMITS\0";
/// The version of the layout and payload this crate writes and reads.
pub const FORMAT_VERSION: u32 = 1;
const HEADER: usize = 8 + 4 + 8 + 4;
/// The largest model file [`load`] reads: 64 MiB. A map at the finest grid `train` builds
/// (0.5°, every bin occupied) with a discriminator is about 10 MB.
pub const MAX_MODEL_BYTES: u64 = 64 << 20;
/// What every model file is, for the end of error messages.
const EXPECTED: &str = "expected a joint-limits model file written by `train` (a 24-byte header starting with \"JLIMITS\\0\", then the payload)";

/// Why a model file could not be read or written.
#[derive(Debug)]
pub struct ModelFileError {
    /// The file.
    pub path: PathBuf,
    /// What went wrong and what to do.
    pub message: String,
}

impl fmt::Display for ModelFileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.path.display(), self.message)
    }
}

impl std::error::Error for ModelFileError {}

fn err(path: &Path, message: impl Into<String>) -> ModelFileError {
    ModelFileError { path: path.to_owned(), message: message.into() }
}

/// Encodes `value` into the model-file layout.
///
/// # Errors
/// If serialisation fails.
pub fn to_bytes<T: Serialize>(value: &T) -> Result<Vec<u8>, postcard::Error> {
    let payload = postcard::to_stdvec(value)?;
    let mut out = Vec::with_capacity(HEADER + payload.len());
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&crc32fast::hash(&payload).to_le_bytes());
    out.extend_from_slice(&payload);
    Ok(out)
}

/// Decodes a value from the model-file layout; `path` names the source in errors.
///
/// # Errors
/// [`ModelFileError`] for a wrong magic, another version, a truncated or corrupted payload.
pub fn from_bytes<T: DeserializeOwned>(path: &Path, bytes: &[u8]) -> Result<T, ModelFileError> {
    if bytes.is_empty() {
        return Err(err(path, format!("empty file (0 bytes); {EXPECTED}")));
    }
    let magic = &bytes[..bytes.len().min(MAGIC.len())];
    if magic != &MAGIC[..magic.len()] {
        return Err(err(
            path,
            format!(
                "not a joint-limits model file (bad magic: it starts with {}); {EXPECTED}",
                crate::readers::echo(magic)
            ),
        ));
    }
    if bytes.len() < HEADER {
        return Err(err(
            path,
            format!(
                "truncated joint-limits model file: {} bytes, shorter than its {HEADER}-byte header; {EXPECTED}",
                bytes.len()
            ),
        ));
    }
    let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
    if version != FORMAT_VERSION {
        return Err(err(
            path,
            format!(
                "model file format version {version}; this build reads version {FORMAT_VERSION}: rebuild the file with this version of `train`"
            ),
        ));
    }
    let len = u64::from_le_bytes(bytes[12..20].try_into().expect("8 bytes"));
    let crc = u32::from_le_bytes(bytes[20..24].try_into().expect("4 bytes"));
    let payload = &bytes[HEADER..];
    if payload.len() as u64 != len {
        return Err(err(
            path,
            format!(
                "truncated or padded joint-limits model file: the header announces {len} payload bytes, the file holds {}; {EXPECTED}",
                payload.len()
            ),
        ));
    }
    if crc32fast::hash(payload) != crc {
        return Err(err(
            path,
            format!("corrupted joint-limits model file: the payload checksum does not match; {EXPECTED}"),
        ));
    }
    postcard::from_bytes(payload).map_err(|e| {
        err(
            path,
            format!("corrupted payload of a joint-limits model file: {e}; {EXPECTED}, holding the model asked for"),
        )
    })
}

/// Reads a model file.
///
/// # Errors
/// [`ModelFileError`] if the file cannot be read or decoded, is not a regular file, or is
/// larger than [`MAX_MODEL_BYTES`].
pub fn load<T: DeserializeOwned>(path: &Path) -> Result<T, ModelFileError> {
    let meta = std::fs::metadata(path).map_err(|e| err(path, format!("cannot read: {e}")))?;
    if let Some(kind) = crate::readers::FileKind::of_special(&meta.file_type()) {
        return Err(err(path, format!("{kind}, not a regular file; {EXPECTED}")));
    }
    if meta.len() > MAX_MODEL_BYTES {
        return Err(err(
            path,
            format!("{} bytes, more than the {MAX_MODEL_BYTES} a model file may hold; {EXPECTED}", meta.len()),
        ));
    }
    let bytes = std::fs::read(path).map_err(|e| err(path, format!("cannot read: {e}")))?;
    from_bytes(path, &bytes)
}

/// Writes a model file atomically (temporary file, sync, rename).
///
/// # Errors
/// [`ModelFileError`] if encoding or any file operation fails; the target is then untouched.
pub fn save<T: Serialize>(path: &Path, value: &T) -> Result<(), ModelFileError> {
    let bytes = to_bytes(value).map_err(|e| err(path, format!("cannot encode: {e}")))?;
    write_atomic(path, &bytes)
}

/// Writes `bytes` to `path` atomically: a temporary file in the same directory, synced, then
/// renamed over `path`. Creates missing parent directories.
///
/// # Errors
/// [`ModelFileError`] if a file operation fails; `path` is then untouched.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), ModelFileError> {
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| err(dir, format!("cannot create directory: {e}")))?;
    let name = path.file_name().ok_or_else(|| err(path, "not a file name"))?;
    // Unique per process and call, so concurrent writers never share a temporary file.
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp = dir.join(format!(".{}.{}.{n}.tmp", name.to_string_lossy(), std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        err(path, format!("cannot write: {e}"))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, PartialEq, serde::Serialize, serde::Deserialize)]
    struct Thing {
        name: String,
        values: Vec<f32>,
    }

    #[test]
    fn round_trip_and_damage_detection() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sub/thing.jlim");
        let t = Thing { name: "x".into(), values: vec![1.0, 2.5, -3.0] };
        save(&path, &t).unwrap();
        assert_eq!(load::<Thing>(&path).unwrap(), t);
        assert_eq!(std::fs::read_dir(path.parent().unwrap()).unwrap().count(), 1, "no temp file left");

        let bytes = std::fs::read(&path).unwrap();
        let e = from_bytes::<Thing>(&path, &bytes[..bytes.len() - 1]).unwrap_err();
        assert!(e.message.contains("truncated"), "{e}");
        let mut bad = bytes.clone();
        *bad.last_mut().unwrap() ^= 0x40;
        assert!(from_bytes::<Thing>(&path, &bad).unwrap_err().message.contains("checksum"));
        let mut v2 = bytes.clone();
        v2[8] = 2;
        assert!(from_bytes::<Thing>(&path, &v2).unwrap_err().message.contains("version 2"));
        assert!(from_bytes::<Thing>(&path, b"hello").unwrap_err().message.contains("bad magic"));
        assert!(from_bytes::<Thing>(&path, b"").unwrap_err().message.contains("empty file"));
        for cut in [3, 8, 12, 23] {
            let e = from_bytes::<Thing>(&path, &bytes[..cut]).unwrap_err();
            assert!(e.message.contains("truncated"), "{cut}: {e}");
        }
        // A payload that passes the checksum but is not the type asked for.
        let other = to_bytes(&(1u8, 2u8)).unwrap();
        assert!(from_bytes::<Thing>(&path, &other).unwrap_err().message.contains("corrupted payload"));
        assert!(load::<Thing>(&dir.path().join("missing")).is_err());
    }

    #[test]
    fn short_and_foreign_files_say_what_they_are_and_what_was_expected() {
        let path = Path::new("m.jlim");
        let full = to_bytes(&Thing { name: "x".into(), values: vec![1.0] }).unwrap();
        let message = |bytes: &[u8]| from_bytes::<Thing>(path, bytes).unwrap_err().to_string();
        let tail = "; expected a joint-limits model file written by `train` (a 24-byte header starting with \"JLIMITS\\0\", then the payload)";
        assert_eq!(message(b""), format!("m.jlim: empty file (0 bytes){tail}"));
        assert_eq!(
            message(&full[..4]),
            format!("m.jlim: truncated joint-limits model file: 4 bytes, shorter than its 24-byte header{tail}")
        );
        assert_eq!(
            message(&full[..23]),
            format!("m.jlim: truncated joint-limits model file: 23 bytes, shorter than its 24-byte header{tail}")
        );
        assert_eq!(
            message(b"\x7fELF\x02\x01\x01\x00rest"),
            format!(
                "m.jlim: not a joint-limits model file (bad magic: it starts with '\\u{{7f}}ELF\\u{{2}}\\u{{1}}\\u{{1}}\\u{{0}}'){tail}"
            )
        );
        for cut in [0, 1, 4, 8, 12, 20, 23, full.len() - 1] {
            assert!(message(&full[..cut]).ends_with(tail), "{cut}: {}", message(&full[..cut]));
        }
    }

    #[cfg(unix)]
    #[test]
    fn a_named_pipe_or_an_oversized_file_is_not_read() {
        let dir = tempfile::tempdir().unwrap();
        let pipe = dir.path().join("pipe.jlim");
        assert!(std::process::Command::new("mkfifo").arg(&pipe).status().unwrap().success());
        let e = load::<Thing>(&pipe).unwrap_err();
        assert!(
            e.message.starts_with("a named pipe (FIFO), not a regular file; expected a joint-limits model file"),
            "{e}"
        );
        let big = dir.path().join("big.jlim");
        std::fs::File::create(&big).unwrap().set_len(MAX_MODEL_BYTES + 1).unwrap();
        let e = load::<Thing>(&big).unwrap_err();
        assert!(
            e.message.starts_with(&format!("{} bytes, more than the {MAX_MODEL_BYTES}", MAX_MODEL_BYTES + 1)),
            "{e}"
        );
    }

    /// The model-file layout around `payload`, whatever it holds.
    fn wrap(payload: &[u8]) -> Vec<u8> {
        let mut out = MAGIC.to_vec();
        out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        out.extend_from_slice(&crc32fast::hash(payload).to_le_bytes());
        out.extend_from_slice(payload);
        out
    }

    /// Found by fuzzing (target `model`): a frame quaternion of length 3.6e16 loaded, then
    /// decomposed rotations into NaN swing angles, on which the single and batched
    /// discriminator kernels disagreed.
    #[test]
    fn a_joint_frame_that_is_not_a_unit_quaternion_is_refused() {
        use crate::lookup_map::{Grid, LookupMapBuilder};
        use crate::{JointFrame, JointModel, LimitsMode, Provenance};
        use glam::Quat;
        let map = LookupMapBuilder::new(Grid::new(45.0)).build();
        let mut model = JointModel::from_map("Neck", JointFrame::IDENTITY, LimitsMode::Paper, map, Provenance::default());
        let path = Path::new("m.jlim");
        for align in [Quat::from_xyzw(0.0, 0.0, -3.6e16, 1.0), Quat::from_xyzw(0.0, 0.0, 0.0, 0.5), Quat::NAN] {
            model.frame = JointFrame { align };
            let Err(e) = from_bytes::<JointModel>(path, &to_bytes(&model).unwrap()) else { panic!("{align} accepted") };
            assert!(e.message.starts_with("corrupted payload"), "{e}");
        }
        model.frame = JointFrame::from_twist_axis(glam::Vec3::new(0.3, -1.0, 0.2));
        assert_eq!(from_bytes::<JointModel>(path, &to_bytes(&model).unwrap()).unwrap(), model);
    }

    #[test]
    fn a_grid_finer_than_the_cap_is_refused_before_it_is_allocated() {
        use crate::lookup_map::{Grid, LookupMapBuilder};
        use crate::{JointFrame, JointModel, LimitsMode, Provenance, SwingTwist};
        let mut b = LookupMapBuilder::new(Grid::new(1.0));
        b.add(SwingTwist::from_degrees(5.0, 5.0, 0.0));
        let model =
            JointModel::from_map("Neck", JointFrame::IDENTITY, LimitsMode::Paper, b.build(), Provenance::default());
        let payload = postcard::to_stdvec(&model).unwrap();
        assert_eq!(from_bytes::<JointModel>(Path::new("m.jlim"), &wrap(&payload)).unwrap(), model);
        // The grid is the bin size (f32) then the bins per axis (varint): 1°, 360 bins.
        let grid = [0x00, 0x00, 0x80, 0x3f, 0xe8, 0x02];
        let at = payload.windows(6).position(|w| w == grid).expect("the grid in the payload");
        for (bin_deg, bins) in [(0.05f32, 7200u16), (0.25, 1440)] {
            let mut fine = payload.clone();
            fine[at..at + 4].copy_from_slice(&bin_deg.to_le_bytes());
            fine[at + 4..at + 6].copy_from_slice(&[(bins & 0x7f) as u8 | 0x80, (bins >> 7) as u8]);
            // 0.05° would be a dense table of 7200² bins (415 MB) for a file of a few bytes.
            let Err(e) = from_bytes::<JointModel>(Path::new("m.jlim"), &wrap(&fine)) else {
                panic!("{bin_deg}° accepted")
            };
            // postcard keeps no text of a custom decoding error: the message says where it failed.
            assert!(e.message.starts_with("corrupted payload of a joint-limits model file"), "{bins}: {e}");
        }
    }
}
