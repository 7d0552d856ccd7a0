//! Versioned, checksummed, atomically written model files.
//!
//! Layout (little-endian): the 8-byte magic `b"JLIMITS\0"`, the format version (`u32`), the
//! payload length (`u64`), the payload's CRC-32 (`u32`), then the payload: the value encoded
//! with postcard (compact varint serde). A truncated or corrupted file fails the length or the
//! checksum; a file of another version is refused with both versions named.
//!
//! Writes go to a temporary file beside the target, are synced, then renamed over it, so an
//! interrupted run never leaves a half-written file.

use crate::echo::shown_path;
use serde::{Serialize, de::DeserializeOwned};
use std::fmt;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The first bytes of every model file.
pub const MAGIC: [u8; 8] = *b"JLIMITS\0";
/// The version of the layout and payload this crate writes and reads.
pub const FORMAT_VERSION: u32 = 2;
const HEADER: usize = 8 + 4 + 8 + 4;
/// The largest model file [`JointModel::load`](crate::JointModel::load) reads: 64 MiB. A map at the finest grid `train` builds
/// (0.5°, every bin occupied) with a discriminator is about 10 MB.
pub const MAX_MODEL_BYTES: u64 = 64 << 20;

/// Why a model file could not be read or written.
#[derive(Debug)]
pub struct ModelFileError {
    /// The file (or the name it was given, for bytes not read from a file).
    pub path: PathBuf,
    /// What went wrong.
    pub kind: ModelFileErrorKind,
}

/// What went wrong with a model file.
#[derive(Debug)]
pub enum ModelFileErrorKind {
    /// The operating system failed to read or write it. Its text is part of the message, so
    /// it is not repeated as the error's `source()`.
    Io(std::io::Error),
    /// Not a regular file (a folder, a named pipe, a device): not read, since reading a named
    /// pipe can block forever.
    NotRegular,
    /// Larger than [`MAX_MODEL_BYTES`]: not read.
    TooLarge {
        /// Its length, bytes.
        len: u64,
    },
    /// The file is empty.
    Empty,
    /// It does not start with the model-file magic: not a file written by `train`.
    NotAModelFile,
    /// It starts like a model file but ends inside the 24-byte header.
    Truncated {
        /// Its length, bytes.
        len: usize,
    },
    /// It was written by another version of the format.
    Version {
        /// The version in the file.
        found: u32,
    },
    /// The payload is shorter or longer than the header announces.
    LengthMismatch {
        /// Payload bytes announced by the header.
        announced: u64,
        /// Payload bytes present.
        found: u64,
    },
    /// The payload's checksum does not match: the file was damaged.
    Checksum,
    /// The payload passes the checksum but does not decode as what was asked for.
    Payload(String),
    /// The value cannot be encoded.
    Encode(String),
}

impl fmt::Display for ModelFileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: ", shown_path(&self.path))?;
        let expected = "expected a joint-limits model file (.jlim) written by `train`";
        match &self.kind {
            ModelFileErrorKind::Io(e) => write!(f, "{e}"),
            ModelFileErrorKind::NotRegular => write!(f, "not a regular file; {expected}"),
            ModelFileErrorKind::TooLarge { len } => {
                write!(f, "{len} bytes, more than the {MAX_MODEL_BYTES} a model file may hold; {expected}")
            }
            ModelFileErrorKind::Empty => write!(f, "empty file (0 bytes); {expected}"),
            ModelFileErrorKind::NotAModelFile => {
                write!(f, "not a model file (it does not start with JLIMITS); {expected}")
            }
            ModelFileErrorKind::Truncated { len } => {
                write!(f, "truncated model file: {len} bytes, shorter than the {HEADER}-byte header; {expected}")
            }
            ModelFileErrorKind::Version { found } => write!(
                f,
                "model file format version {found}; this build reads version {FORMAT_VERSION}: rebuild the file with this version of `train`"
            ),
            ModelFileErrorKind::LengthMismatch { announced, found } => write!(
                f,
                "truncated or padded model file: the header announces {announced} payload bytes, the file holds {found}"
            ),
            ModelFileErrorKind::Checksum => f.write_str("damaged model file: the payload checksum does not match"),
            ModelFileErrorKind::Payload(e) => write!(f, "damaged model file: the payload does not decode ({e})"),
            ModelFileErrorKind::Encode(e) => write!(f, "cannot encode the model: {e}"),
        }
    }
}

/// The message already holds the text of an I/O error, so no error is given as the source:
/// a caller printing the chain (`{:#}` in `anyhow`) shows each cause once.
impl std::error::Error for ModelFileError {}

impl ModelFileError {
    fn new(path: &Path, kind: ModelFileErrorKind) -> Self {
        Self { path: path.to_owned(), kind }
    }

    pub(crate) fn encode(name: impl AsRef<Path>, e: &postcard::Error) -> Self {
        let why = REJECTED.with(|r| r.borrow_mut().take());
        Self::new(name.as_ref(), ModelFileErrorKind::Encode(why.unwrap_or_else(|| e.to_string())))
    }
}

/// Encodes `value` into the model-file layout.
///
/// # Errors
/// If serialisation fails.
pub fn to_bytes<T: Serialize>(value: &T) -> Result<Vec<u8>, postcard::Error> {
    // No text of an earlier value may stand for this one's failure.
    REJECTED.with(|r| r.borrow_mut().take());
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
    use ModelFileErrorKind as K;
    let fail = |kind| Err(ModelFileError::new(path, kind));
    if bytes.is_empty() {
        return fail(K::Empty);
    }
    let magic = &bytes[..bytes.len().min(MAGIC.len())];
    if magic != &MAGIC[..magic.len()] {
        return fail(K::NotAModelFile);
    }
    if bytes.len() < HEADER {
        return fail(K::Truncated { len: bytes.len() });
    }
    let word = |at: usize| u32::from_le_bytes([bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]]);
    let version = word(8);
    if version != FORMAT_VERSION {
        return fail(K::Version { found: version });
    }
    let len = u64::from(word(12)) | (u64::from(word(16)) << 32);
    let payload = &bytes[HEADER..];
    if payload.len() as u64 != len {
        return fail(K::LengthMismatch { announced: len, found: payload.len() as u64 });
    }
    if crc32fast::hash(payload) != word(20) {
        return fail(K::Checksum);
    }
    REJECTED.with(|r| r.borrow_mut().take());
    postcard::from_bytes(payload).or_else(|e| {
        let why = REJECTED.with(|r| r.borrow_mut().take());
        fail(K::Payload(why.unwrap_or_else(|| e.to_string())))
    })
}

std::thread_local! {
    /// The text of the last value a `Deserialize` refused through [`invalid`] on this thread,
    /// or a `Serialize` through [`unwritable`].
    static REJECTED: std::cell::RefCell<Option<String>> = const { std::cell::RefCell::new(None) };
}

/// The error of a stored value that decodes but is not valid (a grid, a frame, a region…),
/// for the `Deserialize` impls of model-file types. postcard reports every custom error as
/// "Serde Deserialization Error", dropping its text, so the text is also kept for
/// [`from_bytes`] to report.
pub(crate) fn invalid<E: serde::de::Error>(why: impl fmt::Display) -> E {
    E::custom(remember(why))
}

/// Keeps `why`'s text for [`from_bytes`] or [`ModelFileError::encode`] to report, and returns it.
fn remember(why: impl fmt::Display) -> String {
    let text = why.to_string();
    REJECTED.with(|r| *r.borrow_mut() = Some(text.clone()));
    text
}

/// The most entries a model file's lists of subjects hold (the provenance's subjects, a
/// calibration's folds, one per subject): an empty name is one byte of the file but a `String`
/// (24 bytes) in memory, so this cap, not the file's size, bounds the memory such a list takes.
pub const MAX_LIST_ENTRIES: usize = 65_536;

/// A list of at most [`MAX_LIST_ENTRIES`] entries, for `#[serde(with = "bounded_list")]`: longer
/// lists are refused both ways, so that what is written can be read back.
pub(crate) mod bounded_list {
    use super::{MAX_LIST_ENTRIES, invalid, unwritable};
    use serde::de::{Deserialize, Deserializer, SeqAccess, Visitor};
    use serde::ser::{Serialize, Serializer};
    use std::{fmt, marker::PhantomData};

    fn too_many(n: usize) -> String {
        format!("a list of {n} entries; a model file's lists hold at most {MAX_LIST_ENTRIES}")
    }

    pub(crate) fn serialize<S: Serializer, T: Serialize>(list: &[T], s: S) -> Result<S::Ok, S::Error> {
        if list.len() > MAX_LIST_ENTRIES {
            return Err(unwritable(too_many(list.len())));
        }
        list.serialize(s)
    }

    pub(crate) fn deserialize<'de, D: Deserializer<'de>, T: Deserialize<'de>>(d: D) -> Result<Vec<T>, D::Error> {
        struct Bounded<T>(PhantomData<T>);
        impl<'de, T: Deserialize<'de>> Visitor<'de> for Bounded<T> {
            type Value = Vec<T>;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                write!(f, "a list of at most {MAX_LIST_ENTRIES} entries")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<T>, A::Error> {
                if let Some(n) = seq.size_hint().filter(|&n| n > MAX_LIST_ENTRIES) {
                    return Err(invalid(too_many(n)));
                }
                let mut list = Vec::new();
                while let Some(x) = seq.next_element()? {
                    if list.len() == MAX_LIST_ENTRIES {
                        return Err(invalid(too_many(MAX_LIST_ENTRIES + 1)));
                    }
                    list.push(x);
                }
                Ok(list)
            }
        }
        d.deserialize_seq(Bounded(PhantomData))
    }
}

/// The error of a value that cannot be stored, for the `Serialize` impls of model-file types;
/// its text is kept as [`invalid`] keeps a refused value's.
pub(crate) fn unwritable<E: serde::ser::Error>(why: impl fmt::Display) -> E {
    E::custom(remember(why))
}

/// Reads a model file.
///
/// # Errors
/// [`ModelFileError`] if the file cannot be read or decoded, is not a regular file, or is
/// larger than [`MAX_MODEL_BYTES`].
pub fn load<T: DeserializeOwned>(path: &Path) -> Result<T, ModelFileError> {
    from_bytes(path, &read(path)?)
}

/// The bytes of a model file, read only if it is a regular file of at most
/// [`MAX_MODEL_BYTES`].
///
/// # Errors
/// [`ModelFileError`] if it cannot be read, is not a regular file or is too large.
pub(crate) fn read(path: &Path) -> Result<Vec<u8>, ModelFileError> {
    let meta = std::fs::metadata(path).map_err(|e| ModelFileError::new(path, ModelFileErrorKind::Io(e)))?;
    if !meta.is_file() {
        return Err(ModelFileError::new(path, ModelFileErrorKind::NotRegular));
    }
    if meta.len() > MAX_MODEL_BYTES {
        return Err(ModelFileError::new(path, ModelFileErrorKind::TooLarge { len: meta.len() }));
    }
    std::fs::read(path).map_err(|e| ModelFileError::new(path, ModelFileErrorKind::Io(e)))
}

/// Writes a model file atomically (temporary file, sync, rename).
///
/// # Errors
/// [`ModelFileError`] if encoding or any file operation fails; the target is then untouched.
pub fn save<T: Serialize>(path: &Path, value: &T) -> Result<(), ModelFileError> {
    let bytes = to_bytes(value).map_err(|e| ModelFileError::encode(path, &e))?;
    write_atomic(path, &bytes)
}

/// Writes `bytes` to `path` atomically: a temporary file in the same directory, synced, then
/// renamed over `path`. Creates missing parent directories. One file alone: a folder of files
/// that belong together (a set of limits) is written whole by [`SetWriter`](crate::SetWriter).
///
/// # Errors
/// [`ModelFileError`] if a file operation fails; `path` is then untouched.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), ModelFileError> {
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let io = |p: &Path, e| ModelFileError::new(p, ModelFileErrorKind::Io(e));
    std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
    let name = path.file_name().ok_or_else(|| io(path, std::io::Error::other("not a file name")))?;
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
        // The temporary file is ours alone; if removing it fails too, the write error is the
        // one to report.
        let _ = std::fs::remove_file(&tmp);
        io(path, e)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stored_value_that_is_not_valid_says_why() {
        // postcard alone would say only "Serde Deserialization Error".
        let e = from_bytes::<crate::Grid>(Path::new("g.jlim"), &to_bytes(&-1.0f32).unwrap()).unwrap_err();
        let why = crate::Grid::new(-1.0).unwrap_err().to_string();
        assert!(matches!(&e.kind, ModelFileErrorKind::Payload(w) if *w == why), "{e}");
        // A payload that does not decode at all keeps postcard's own text.
        let e = from_bytes::<crate::Grid>(Path::new("g.jlim"), &to_bytes(&1u8).unwrap()).unwrap_err();
        assert!(matches!(&e.kind, ModelFileErrorKind::Payload(w) if !w.is_empty() && *w != why), "{e}");
    }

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
        use ModelFileErrorKind as K;
        let kind = |b: &[u8]| from_bytes::<Thing>(&path, b).unwrap_err().kind;
        assert!(matches!(kind(&bytes[..bytes.len() - 1]), K::LengthMismatch { .. }));
        let mut bad = bytes.clone();
        *bad.last_mut().unwrap() ^= 0x40;
        assert!(matches!(kind(&bad), K::Checksum));
        let mut v9 = bytes.clone();
        v9[8] = 9;
        assert!(matches!(kind(&v9), K::Version { found: 9 }));
        assert!(matches!(kind(b"hello"), K::NotAModelFile));
        assert!(matches!(kind(b""), K::Empty));
        for cut in [1, 4, 8, 12, 23] {
            assert!(matches!(kind(&bytes[..cut]), K::Truncated { len } if len == cut), "{cut}");
        }
        let e = from_bytes::<Thing>(&path, &bytes[..4]).unwrap_err().to_string();
        assert!(e.contains("truncated model file: 4 bytes") && e.contains("expected a joint-limits model file"), "{e}");
        let e = from_bytes::<Thing>(&path, b"").unwrap_err().to_string();
        assert!(e.contains("empty file (0 bytes)") && e.contains("expected a joint-limits model file"), "{e}");
        // A payload that passes the checksum but is not the type asked for.
        let other = to_bytes(&(1u8, 2u8)).unwrap();
        assert!(matches!(kind(&other), K::Payload(_)));
        assert!(matches!(load::<Thing>(&dir.path().join("missing")).unwrap_err().kind, K::Io(_)));
    }

    #[cfg(unix)]
    #[test]
    fn a_named_pipe_or_an_oversized_file_is_not_read() {
        let dir = tempfile::tempdir().unwrap();
        let pipe = dir.path().join("pipe.jlim");
        assert!(std::process::Command::new("mkfifo").arg(&pipe).status().unwrap().success());
        let e = load::<Thing>(&pipe).unwrap_err();
        assert!(matches!(e.kind, ModelFileErrorKind::NotRegular), "{e}");
        assert!(
            e.to_string().ends_with(
                "pipe.jlim: not a regular file; expected a joint-limits model file (.jlim) written by `train`"
            ),
            "{e}"
        );
        let big = dir.path().join("big.jlim");
        std::fs::File::create(&big).unwrap().set_len(MAX_MODEL_BYTES + 1).unwrap();
        let e = load::<Thing>(&big).unwrap_err();
        assert!(matches!(e.kind, ModelFileErrorKind::TooLarge { len } if len == MAX_MODEL_BYTES + 1), "{e}");
    }

    #[test]
    fn a_list_of_names_is_bounded_both_ways() {
        use crate::Provenance;
        let many = vec![String::new(); MAX_LIST_ENTRIES + 1];
        let p = Provenance { subjects: many.clone(), ..Provenance::default() };
        let e = save(&tempfile::tempdir().unwrap().path().join("p.jlim"), &p).unwrap_err();
        assert!(
            e.to_string()
                .ends_with("cannot encode the model: a list of 65537 entries; a model file's lists hold at most 65536"),
            "{e}"
        );
        // The same fields, written without the bound: refused before the names are read.
        let unbounded = (String::new(), many, String::new(), None::<String>, String::new(), None::<u64>);
        let bytes = to_bytes(&unbounded).unwrap();
        let e = from_bytes::<Provenance>(Path::new("p.jlim"), &bytes).unwrap_err();
        assert!(
            matches!(&e.kind, ModelFileErrorKind::Payload(w) if w == "a list of 65537 entries; a model file's lists hold at most 65536"),
            "{e}"
        );
        let p = Provenance { subjects: vec!["S1".into(); MAX_LIST_ENTRIES], ..Provenance::default() };
        assert_eq!(from_bytes::<Provenance>(Path::new("p.jlim"), &to_bytes(&p).unwrap()).unwrap(), p);
    }

    #[test]
    fn an_io_error_appears_once_in_the_chain() {
        let dir = tempfile::tempdir().unwrap();
        let e = load::<Thing>(&dir.path().join("missing.jlim")).unwrap_err();
        assert!(std::error::Error::source(&e).is_none());
        assert_eq!(e.to_string().matches("(os error 2)").count(), 1, "{e}");
    }

    /// Found by fuzzing (target `model`): a frame of length 3.6e16 loaded, then decomposed
    /// rotations into NaN swing angles, on which the single and batched discriminator kernels
    /// disagreed. Frames are stored as their twist axis, which must be a finite unit vector.
    #[test]
    fn a_joint_frame_that_is_not_unit_is_refused() {
        use crate::{Grid, JointModel, JointSpec, LookupMapBuilder, Provenance, Skeleton};
        let map = LookupMapBuilder::new(Grid::new(45.0).unwrap()).build();
        let skeleton = Skeleton::h36m();
        let j = skeleton.index_of("LeftArm").unwrap();
        let spec = JointSpec::from_skeleton(&skeleton, j).unwrap();
        let model = JointModel::from_map(spec, map, Provenance::default());
        let payload = postcard::to_stdvec(&model).unwrap();
        let axis: Vec<u8> =
            skeleton.joint_frame(j).twist_axis().to_array().iter().flat_map(|v| v.to_le_bytes()).collect();
        let at = payload.windows(12).position(|w| w == axis).expect("the axis in the payload");
        let path = Path::new("m.jlim");
        // 10⁻⁴ short of −y was once taken, and gave the frame of +y.
        for bad in [[0.0, 0.0, -3.6e16], [0.0, 0.5, 0.0], [f32::NAN, 1.0, 0.0], [0.0, -0.9999, 0.0]] {
            let mut p = payload.clone();
            let bytes: Vec<u8> = bad.iter().flat_map(|v: &f32| v.to_le_bytes()).collect();
            p[at..at + 12].copy_from_slice(&bytes);
            let mut file = to_bytes(&()).unwrap()[..HEADER].to_vec();
            file[12..20].copy_from_slice(&(p.len() as u64).to_le_bytes());
            file[20..24].copy_from_slice(&crc32fast::hash(&p).to_le_bytes());
            file.extend_from_slice(&p);
            let Err(e) = from_bytes::<JointModel>(path, &file) else { panic!("{bad:?} accepted") };
            assert!(matches!(e.kind, ModelFileErrorKind::Payload(_)), "{e}");
        }
    }
}
