//! A set of per-joint models: the limits of one skeleton learned by one method.
//!
//! `train` writes one [`JointModel`] file per limited joint, named `<Joint>.jlim`, into one
//! folder per set, written whole with a manifest ([`SetWriter`](crate::SetWriter),
//! [`MANIFEST_FILE`]). A [`LimitSet`] is such a folder loaded whole ([`LimitSet::load`]), or
//! the same files held in memory ([`LimitSet::from_bytes`], [`LimitSet::from_bytes_checked`],
//! e.g. embedded in a binary); [`LimitSet::bind`] pairs it with a skeleton.

use crate::echo::{shown, shown_path};
use crate::limits::JointModel;
use crate::manifest::{MANIFEST_FILE, ManifestError, SetManifest, SetProblem};
use crate::model_file::ModelFileError;
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The extension of model files.
pub const MODEL_EXTENSION: &str = "jlim";

/// Where a [`LimitSet`] came from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum LimitSource {
    /// A folder of `.jlim` files.
    Folder(PathBuf),
    /// Model files held in memory, under a name (e.g. the limits embedded in a binary).
    Memory(String),
}

impl fmt::Display for LimitSource {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Folder(dir) => write!(f, "{}", shown_path(dir)),
            Self::Memory(name) => f.write_str(name),
        }
    }
}

/// Why a set of model files could not be loaded.
#[derive(Debug)]
pub enum LimitSetError {
    /// The folder does not exist.
    Missing(PathBuf),
    /// The path exists but is not a folder.
    NotAFolder(PathBuf),
    /// The folder cannot be listed (no permission, an I/O error).
    Folder {
        /// The folder.
        dir: PathBuf,
        /// The operating system's error.
        error: std::io::Error,
    },
    /// The set holds no `.jlim` file.
    Empty(LimitSource),
    /// A `.jlim` entry of the folder is not a regular file: a folder, a broken link, a device.
    NotAModelFile(PathBuf),
    /// A model file cannot be read or decoded.
    Model(ModelFileError),
    /// Two files hold models of the same joint.
    Duplicate {
        /// The joint.
        joint: String,
        /// The second file naming it.
        path: PathBuf,
    },
    /// The set's manifest cannot be read.
    Manifest(ManifestError),
    /// The model files do not match the set's manifest: some come from another run, were
    /// changed, added or removed since the set was written.
    Mismatch {
        /// The set.
        source: LimitSource,
        /// The run the manifest names.
        run: String,
        /// Each file that differs, sorted by name.
        problems: Vec<SetProblem>,
    },
}

impl fmt::Display for LimitSetError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Missing(dir) => write!(f, "{}: no such folder of limits", shown_path(dir)),
            Self::NotAFolder(dir) => {
                write!(f, "{}: not a folder; expected a folder of .{MODEL_EXTENSION} files", shown_path(dir))
            }
            Self::Folder { dir, error } => write!(f, "{}: cannot list the limits folder: {error}", shown_path(dir)),
            Self::Empty(source) => write!(
                f,
                "{source}: no .{MODEL_EXTENSION} model files; expected one file per joint as written by `train maps`"
            ),
            Self::NotAModelFile(path) => write!(
                f,
                "{}: not a regular file (a folder, a broken link or a device); expected a model file as written by `train maps`, or remove it",
                shown_path(path)
            ),
            Self::Model(e) => write!(f, "{e}"),
            Self::Duplicate { joint, path } => {
                write!(f, "{}: a second model of joint '{}' in the same set", shown_path(path), shown(joint))
            }
            Self::Manifest(e) => write!(f, "{e}"),
            Self::Mismatch { source, run, problems } => write!(
                f,
                "{source}: {}; rebuild the set with `train`, or delete {MANIFEST_FILE} to load the files as they are",
                crate::set_writer::mismatch_text(run, problems)
            ),
        }
    }
}

/// Every message already holds the text of the error it wraps (match the variant to reach
/// it), so none is given as the source: a caller printing the chain (`{:#}` in `anyhow`)
/// shows each cause once.
impl std::error::Error for LimitSetError {}

/// The models of one set, one per joint, sorted by joint name.
#[derive(Clone, Debug, PartialEq)]
pub struct LimitSet {
    source: LimitSource,
    models: Vec<Arc<JointModel>>,
}

impl LimitSet {
    /// Loads every `.jlim` file of the folder `dir` (not recursive; other files are ignored).
    ///
    /// A folder with a manifest ([`MANIFEST_FILE`], as `train` writes every set) is checked
    /// against it first: every model file it lists must be there with the bytes it records,
    /// and no other model file may be, so a folder whose files come from different runs is
    /// refused, naming the files. A folder without one loads as it is: a set assembled by hand
    /// (or from another set's files, after deleting that set's manifest).
    ///
    /// # Errors
    /// [`LimitSetError`] if the folder is missing or not a folder ([`LimitSetError::NotAFolder`]),
    /// cannot be listed, holds no model file or a
    /// `.jlim` entry that is not a regular file ([`LimitSetError::NotAModelFile`]),
    /// if its manifest cannot be read ([`LimitSetError::Manifest`]) or its model files do not
    /// match it ([`LimitSetError::Mismatch`]), if a model file fails to load (the error names
    /// it), or if two files hold the same joint.
    pub fn load(dir: impl AsRef<Path>) -> Result<Self, LimitSetError> {
        let dir = dir.as_ref();
        match std::fs::metadata(dir) {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Err(LimitSetError::Missing(dir.to_owned())),
            Err(error) => return Err(LimitSetError::Folder { dir: dir.to_owned(), error }),
            Ok(m) if !m.is_dir() => return Err(LimitSetError::NotAFolder(dir.to_owned())),
            Ok(_) => {}
        }
        let folder_err = |error| LimitSetError::Folder { dir: dir.to_owned(), error };
        let mut paths = Vec::new();
        for entry in std::fs::read_dir(dir).map_err(folder_err)? {
            let entry = entry.map_err(folder_err)?;
            let path = entry.path();
            if path.extension().is_some_and(|e| e == MODEL_EXTENSION) {
                // Refused rather than skipped: a set with a joint silently missing would judge
                // fewer joints than it was written with.
                let regular = entry.file_type().is_ok_and(|t| t.is_file() || t.is_symlink() && path.is_file());
                if !regular {
                    return Err(LimitSetError::NotAModelFile(path));
                }
                paths.push(path);
            }
        }
        paths.sort();
        let source = LimitSource::Folder(dir.to_owned());
        let manifest_path = dir.join(MANIFEST_FILE);
        if std::fs::symlink_metadata(&manifest_path).is_ok() {
            let manifest = SetManifest::load(&manifest_path).map_err(LimitSetError::Manifest)?;
            // Each file read once, one at a time: its checksum for the manifest and its model,
            // kept decoded (or its error) until the manifest has been checked, whose mismatch
            // is the error to report first.
            let mut present = Vec::with_capacity(paths.len());
            let mut models = Vec::with_capacity(paths.len());
            for p in paths {
                let bytes = crate::model_file::read(&p).map_err(LimitSetError::Model)?;
                let name = p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
                present.push(crate::manifest::ManifestEntry::of(&name, &bytes));
                let model = JointModel::from_bytes(&p, &bytes).map_err(LimitSetError::Model);
                models.push(model.map(|m| (p, m)));
            }
            check(&manifest, source.clone(), present)?;
            return Self::collect(source, models.into_iter());
        }
        let models = paths.into_iter().map(|p| JointModel::load(&p).map(|m| (p, m)).map_err(LimitSetError::Model));
        Self::collect(source, models)
    }

    /// As [`Self::from_bytes`], for a set written with a manifest (the bytes of its
    /// [`MANIFEST_FILE`]): the files are checked against it first, as [`Self::load`] does.
    ///
    /// # Errors
    /// As [`Self::load`].
    pub fn from_bytes_checked<'a>(
        name: &str,
        files: impl IntoIterator<Item = (&'a str, &'a [u8])> + Clone,
        manifest: &[u8],
    ) -> Result<Self, LimitSetError> {
        let manifest =
            SetManifest::from_bytes(&Path::new(name).join(MANIFEST_FILE), manifest).map_err(LimitSetError::Manifest)?;
        let present = files.clone().into_iter().map(|(file, bytes)| crate::manifest::ManifestEntry::of(file, bytes));
        check(&manifest, LimitSource::Memory(name.to_owned()), present.collect())?;
        Self::from_bytes(name, files)
    }

    /// The set of model files held in memory as `(file name, bytes)`, e.g. embedded with
    /// `include_bytes!`; `name` names the set in errors.
    ///
    /// # Errors
    /// As [`Self::load`].
    pub fn from_bytes<'a>(
        name: &str,
        files: impl IntoIterator<Item = (&'a str, &'a [u8])>,
    ) -> Result<Self, LimitSetError> {
        let models = files.into_iter().map(|(file, bytes)| {
            let path = Path::new(name).join(file);
            JointModel::from_bytes(&path, bytes).map(|m| (path, m)).map_err(LimitSetError::Model)
        });
        Self::collect(LimitSource::Memory(name.to_owned()), models)
    }

    fn collect(
        source: LimitSource,
        models: impl Iterator<Item = Result<(PathBuf, JointModel), LimitSetError>>,
    ) -> Result<Self, LimitSetError> {
        let mut out: Vec<Arc<JointModel>> = Vec::new();
        for item in models {
            let (path, model) = item?;
            if out.iter().any(|m| m.joint() == model.joint()) {
                return Err(LimitSetError::Duplicate { joint: model.joint().to_owned(), path });
            }
            out.push(Arc::new(model));
        }
        if out.is_empty() {
            return Err(LimitSetError::Empty(source));
        }
        out.sort_by(|a, b| a.joint().cmp(b.joint()));
        Ok(Self { source, models: out })
    }

    /// Where the models came from.
    #[must_use]
    pub fn source(&self) -> &LimitSource {
        &self.source
    }

    /// The models, sorted by joint name.
    pub fn models(&self) -> impl ExactSizeIterator<Item = &JointModel> + '_ {
        self.models.iter().map(AsRef::as_ref)
    }

    /// Number of models.
    #[must_use]
    pub fn len(&self) -> usize {
        self.models.len()
    }

    /// Always false: a set holds at least one model.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.models.is_empty()
    }

    /// The model of the joint called `joint`.
    #[must_use]
    pub fn get(&self, joint: &str) -> Option<&JointModel> {
        self.models.binary_search_by(|m| m.joint().cmp(joint)).ok().map(|i| self.models[i].as_ref())
    }

    /// The set of the models `keep` accepts (same source), or `None` if it accepts none.
    #[must_use]
    pub fn filtered(&self, keep: impl Fn(&JointModel) -> bool) -> Option<Self> {
        let models: Vec<Arc<JointModel>> = self.models.iter().filter(|m| keep(m)).cloned().collect();
        (!models.is_empty()).then(|| Self { source: self.source.clone(), models })
    }

    /// The shared models, for binding.
    pub(crate) fn shared(&self) -> &[Arc<JointModel>] {
        &self.models
    }
}

/// The model files present, as manifest entries, against `manifest`.
fn check(
    manifest: &SetManifest,
    source: LimitSource,
    present: Vec<crate::manifest::ManifestEntry>,
) -> Result<(), LimitSetError> {
    let problems = manifest.check_models(&present);
    if problems.is_empty() {
        return Ok(());
    }
    Err(LimitSetError::Mismatch { source, run: manifest.run().to_owned(), problems })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bins::Grid;
    use crate::limits::Provenance;
    use crate::lookup_map::LookupMapBuilder;
    use crate::skeleton::{JointSpec, Skeleton};
    use crate::swing_twist::SwingTwist;

    pub(crate) fn model(joint: &str) -> JointModel {
        let mut b = LookupMapBuilder::new(Grid::new(10.0).unwrap());
        b.add(SwingTwist::from_degrees(5.0, 5.0, 0.0));
        let s = Skeleton::h36m();
        let spec = JointSpec::from_skeleton(&s, s.index_of(joint).unwrap()).unwrap();
        JointModel::from_map(spec, b.build(), Provenance::default())
    }

    #[test]
    fn loads_a_folder_or_bytes_sorted_by_joint() {
        let root = tempfile::tempdir().unwrap();
        let dir = root.path().join("paper");
        model("Neck").save(dir.join("Neck.jlim")).unwrap();
        model("Head").save(dir.join("Head.jlim")).unwrap();
        std::fs::write(dir.join("notes.txt"), "not a model").unwrap();
        let set = LimitSet::load(&dir).unwrap();
        let names: Vec<&str> = set.models().map(JointModel::joint).collect();
        assert_eq!(names, ["Head", "Neck"]);
        assert_eq!(set.get("Neck").unwrap().joint(), "Neck");
        assert!(set.get("Spine").is_none());
        assert_eq!(set.source(), &LimitSource::Folder(dir.clone()));
        let bytes = [model("Neck").to_bytes().unwrap(), model("Head").to_bytes().unwrap()];
        let mem =
            LimitSet::from_bytes("embedded", [("Neck.jlim", &bytes[0][..]), ("Head.jlim", &bytes[1][..])]).unwrap();
        assert!(mem.models().eq(set.models()));
        assert_eq!(mem.source().to_string(), "embedded");
        let heads = set.filtered(|m| m.joint() == "Head").unwrap();
        assert_eq!(heads.models().map(JointModel::joint).collect::<Vec<_>>(), ["Head"]);
        assert_eq!(heads.source(), set.source());
        assert!(set.filtered(|_| false).is_none(), "a set holds at least one model");
    }

    #[test]
    fn errors_name_the_folder_or_file() {
        let root = tempfile::tempdir().unwrap();
        let missing = root.path().join("missing");
        let e = LimitSet::load(&missing).unwrap_err();
        assert!(matches!(e, LimitSetError::Missing(_)), "{e}");
        assert_eq!(e.to_string(), format!("{}: no such folder of limits", missing.display()));
        std::fs::write(root.path().join("file"), "x").unwrap();
        assert!(matches!(LimitSet::load(root.path().join("file")).unwrap_err(), LimitSetError::NotAFolder(_)));
        std::fs::remove_file(root.path().join("file")).unwrap();
        assert!(matches!(LimitSet::load(root.path()).unwrap_err(), LimitSetError::Empty(_)));
        model("Head").save(root.path().join("A.jlim")).unwrap();
        model("Head").save(root.path().join("B.jlim")).unwrap();
        let e = LimitSet::load(root.path()).unwrap_err();
        assert!(e.to_string().contains("B.jlim") && e.to_string().contains("Head"), "{e}");
        std::fs::write(root.path().join("B.jlim"), b"garbage").unwrap();
        let e = LimitSet::load(root.path()).unwrap_err();
        assert!(e.to_string().contains("B.jlim") && e.to_string().contains("not a model file"), "{e}");
        // The wrapped error's text is in the message, and not repeated by a source.
        assert!(matches!(e, LimitSetError::Model(_)) && std::error::Error::source(&e).is_none());
        assert_eq!(e.to_string().matches("not a model file").count(), 1, "{e}");
        // A .jlim entry that is no regular file is refused, not skipped.
        std::fs::remove_file(root.path().join("B.jlim")).unwrap();
        assert!(LimitSet::load(root.path()).is_ok());
        std::fs::create_dir(root.path().join("C.jlim")).unwrap();
        let e = LimitSet::load(root.path()).unwrap_err();
        assert!(matches!(&e, LimitSetError::NotAModelFile(p) if p.ends_with("C.jlim")), "{e}");
        assert!(e.to_string().contains("C.jlim: not a regular file"), "{e}");
        std::fs::remove_dir(root.path().join("C.jlim")).unwrap();
        #[cfg(unix)]
        {
            std::os::unix::fs::symlink(root.path().join("gone"), root.path().join("D.jlim")).unwrap();
            assert!(matches!(LimitSet::load(root.path()).unwrap_err(), LimitSetError::NotAModelFile(_)));
        }
    }
}
