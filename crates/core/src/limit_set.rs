//! A folder of per-joint model files: the limits of one skeleton learned by one method.
//!
//! `train` writes one [`JointModel`] file per limited joint, named `<Joint>.jlim`, into a folder
//! per method (`assets/h36m/paper/`, `assets/h36m/robust/`). A [`LimitSet`] is such a folder
//! loaded whole; [`limit_folders`] lists the folders found under a root such as `assets/h36m/`.

use crate::limits::JointModel;
use crate::model_file::ModelFileError;
use std::fmt;
use std::path::{Path, PathBuf};

/// The extension of model files.
pub const MODEL_EXTENSION: &str = "jlim";

/// Why a folder of model files could not be loaded.
#[derive(Debug)]
pub enum LimitSetError {
    /// The folder cannot be listed (missing, not a folder, no permission).
    Folder {
        /// The folder.
        dir: PathBuf,
        /// The operating system's error.
        error: std::io::Error,
    },
    /// The folder holds no `.jlim` file.
    Empty(PathBuf),
    /// A model file cannot be read or decoded.
    Model(ModelFileError),
    /// Two files hold models of the same joint.
    Duplicate {
        /// The joint.
        joint: String,
        /// The second file naming it.
        path: PathBuf,
    },
}

impl fmt::Display for LimitSetError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Folder { dir, error } => {
                write!(
                    f,
                    "{}: cannot open the limits folder: {error}; build it with `train maps` or pass another folder",
                    dir.display()
                )
            }
            Self::Empty(dir) => write!(
                f,
                "{}: no .{MODEL_EXTENSION} model files in this folder; expected one file per joint as written by `train maps`",
                dir.display()
            ),
            Self::Model(e) => write!(f, "{e}"),
            Self::Duplicate { joint, path } => {
                write!(f, "{}: a second model of joint '{joint}' in the same folder", path.display())
            }
        }
    }
}

impl std::error::Error for LimitSetError {}

/// The models of one folder, one per joint, sorted by joint name.
#[derive(Clone, Debug, PartialEq)]
pub struct LimitSet {
    dir: PathBuf,
    models: Vec<JointModel>,
}

impl LimitSet {
    /// Loads every `.jlim` file of `dir` (not recursive).
    ///
    /// # Errors
    /// [`LimitSetError`] if the folder cannot be listed or holds no model file, if any model file
    /// fails to load (the error names it), or if two files hold the same joint.
    pub fn load(dir: &Path) -> Result<Self, LimitSetError> {
        let folder_err = |error| LimitSetError::Folder { dir: dir.to_owned(), error };
        let mut paths = Vec::new();
        for entry in std::fs::read_dir(dir).map_err(folder_err)? {
            let path = entry.map_err(folder_err)?.path();
            if path.is_file() && path.extension().is_some_and(|e| e == MODEL_EXTENSION) {
                paths.push(path);
            }
        }
        if paths.is_empty() {
            return Err(LimitSetError::Empty(dir.to_owned()));
        }
        paths.sort();
        let mut models: Vec<JointModel> = Vec::with_capacity(paths.len());
        for path in paths {
            let model = JointModel::load(&path).map_err(LimitSetError::Model)?;
            if models.iter().any(|m| m.joint == model.joint) {
                return Err(LimitSetError::Duplicate { joint: model.joint, path });
            }
            models.push(model);
        }
        models.sort_by(|a, b| a.joint.cmp(&b.joint));
        Ok(Self { dir: dir.to_owned(), models })
    }

    /// The folder the models came from.
    #[must_use]
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The models, sorted by joint name.
    #[must_use]
    pub fn models(&self) -> &[JointModel] {
        &self.models
    }

    /// The model of the joint called `joint`.
    #[must_use]
    pub fn get(&self, joint: &str) -> Option<&JointModel> {
        self.models.binary_search_by(|m| m.joint.as_str().cmp(joint)).ok().map(|i| &self.models[i])
    }
}

/// The folders directly under `root` that hold at least one `.jlim` file, sorted by name.
/// A missing or unreadable `root` gives none.
#[must_use]
pub fn limit_folders(root: &Path) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(root) else { return Vec::new() };
    let has_model = |dir: &Path| {
        std::fs::read_dir(dir)
            .is_ok_and(|mut it| it.any(|e| e.is_ok_and(|e| e.path().extension().is_some_and(|x| x == MODEL_EXTENSION))))
    };
    let mut dirs: Vec<PathBuf> =
        entries.filter_map(Result::ok).map(|e| e.path()).filter(|p| p.is_dir() && has_model(p)).collect();
    dirs.sort();
    dirs
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::limits::{LimitsMode, Provenance};
    use crate::lookup_map::{Grid, LookupMapBuilder};
    use crate::swing_twist::{JointFrame, SwingTwist};

    fn model(joint: &str) -> JointModel {
        let mut b = LookupMapBuilder::new(Grid::new(10.0));
        b.add(SwingTwist::from_degrees(5.0, 5.0, 0.0));
        JointModel::from_map(joint, JointFrame::IDENTITY, LimitsMode::Paper, b.build(), Provenance::default())
    }

    #[test]
    fn loads_a_folder_sorted_by_joint() {
        let root = tempfile::tempdir().unwrap();
        let dir = root.path().join("paper");
        model("Neck").save(&dir.join("Neck.jlim")).unwrap();
        model("Head").save(&dir.join("Head.jlim")).unwrap();
        std::fs::write(dir.join("notes.txt"), "not a model").unwrap();
        std::fs::create_dir(root.path().join("empty")).unwrap();
        let set = LimitSet::load(&dir).unwrap();
        let names: Vec<&str> = set.models().iter().map(|m| m.joint.as_str()).collect();
        assert_eq!(names, ["Head", "Neck"]);
        assert_eq!(set.get("Neck").unwrap().joint, "Neck");
        assert!(set.get("Spine").is_none());
        assert_eq!(limit_folders(root.path()), vec![dir]);
        assert!(limit_folders(&root.path().join("missing")).is_empty());
    }

    #[test]
    fn errors_name_the_folder_or_file() {
        let root = tempfile::tempdir().unwrap();
        let missing = root.path().join("missing");
        let e = LimitSet::load(&missing).unwrap_err();
        assert!(matches!(e, LimitSetError::Folder { .. }) && e.to_string().contains("missing"), "{e}");
        assert!(matches!(LimitSet::load(root.path()).unwrap_err(), LimitSetError::Empty(_)));
        model("Head").save(&root.path().join("A.jlim")).unwrap();
        model("Head").save(&root.path().join("B.jlim")).unwrap();
        let e = LimitSet::load(root.path()).unwrap_err();
        assert!(e.to_string().contains("B.jlim") && e.to_string().contains("Head"), "{e}");
        std::fs::write(root.path().join("B.jlim"), b"garbage").unwrap();
        let e = LimitSet::load(root.path()).unwrap_err();
        assert!(e.to_string().contains("B.jlim") && e.to_string().contains("bad magic"), "{e}");
    }
}
