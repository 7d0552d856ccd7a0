//! The limits shipped with the repository (`assets/<dataset>/<method>/`), embedded in the
//! binary, so that a program finds them wherever it is installed.
//!
//! Each set carries the terms of the data it was learned from: sets of the `h36m` dataset come
//! from Human3.6M (research, non-commercial); sets of the `cmu` dataset from the CMU Graphics
//! Lab Motion Capture Database (free to use, also inside products; not to be resold; credit
//! mocap.cs.cmu.edu). See each model's [`Provenance`](crate::Provenance).
//!
//! ```
//! use joint_limits::{shipped, Skeleton};
//!
//! // Each set fits the skeleton of its data: the CMU sets the CMU exp-map skeleton.
//! let cmu = shipped::get("cmu/calibrated").unwrap().load().unwrap();
//! assert!(cmu.bind(&Skeleton::cmu_expmap()).is_ok() && cmu.bind(&Skeleton::h36m()).is_err());
//! let (arg, _, _) = shipped::default_for(&Skeleton::cmu_expmap()).unwrap();
//! assert_eq!(arg.label(), "shipped cmu/paper");
//! // A method named alone is Human3.6M's.
//! assert_eq!(shipped::get("calibrated").unwrap().name(), "h36m/calibrated");
//! assert!(shipped::get("cmu/paper").unwrap().terms().contains("mocap.cs.cmu.edu"));
//! ```

use crate::binding::{BindError, BoundLimits};
use crate::echo::shown_path;
use crate::limit_set::{LimitSet, LimitSetError};
use crate::skeleton::Skeleton;
use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;

/// One shipped set of limits.
#[derive(Debug)]
pub struct ShippedLimits {
    name: &'static str,
    dataset: &'static str,
    files: &'static [(&'static str, &'static [u8])],
    manifest: Option<&'static [u8]>,
}

include!(concat!(env!("OUT_DIR"), "/shipped_sets.rs"));

impl ShippedLimits {
    /// The set's name, `<dataset>/<method>`, e.g. `h36m/paper`.
    #[must_use]
    pub fn name(&self) -> &'static str {
        self.name
    }

    /// The method part of the name, e.g. `paper`.
    #[must_use]
    pub fn method(&self) -> &'static str {
        self.name.rsplit('/').next().unwrap_or(self.name)
    }

    /// The data set the limits were learned from, e.g. `h36m`.
    #[must_use]
    pub fn dataset(&self) -> &'static str {
        self.dataset
    }

    /// The terms the limits carry, from the data they were learned from.
    #[must_use]
    pub fn terms(&self) -> &'static str {
        match self.dataset {
            "h36m" => "learned from Human3.6M: research, non-commercial use only",
            "cmu" => {
                "learned from the CMU Graphics Lab Motion Capture Database: free to use, also inside products; not to be resold; credit mocap.cs.cmu.edu"
            }
            _ => "see the models' provenance",
        }
    }

    /// The embedded model files, `(file name, bytes)`.
    #[must_use]
    pub fn files(&self) -> &'static [(&'static str, &'static [u8])] {
        self.files
    }

    /// The embedded manifest of the set (`manifest.jlset`), if its folder had one.
    #[must_use]
    pub fn manifest(&self) -> Option<&'static [u8]> {
        self.manifest
    }

    /// Decodes the set, checked against its manifest if it has one.
    ///
    /// # Errors
    /// [`LimitSetError`] if an embedded file does not decode or the files do not match the
    /// manifest (a build from damaged or mixed assets).
    pub fn load(&self) -> Result<LimitSet, LimitSetError> {
        let name = format!("shipped {}", self.name);
        match self.manifest {
            Some(manifest) => LimitSet::from_bytes_checked(&name, self.files.iter().copied(), manifest),
            None => LimitSet::from_bytes(&name, self.files.iter().copied()),
        }
    }
}

/// Every shipped set, sorted by name.
#[must_use]
pub fn all() -> &'static [ShippedLimits] {
    SETS
}

/// The data sets of the shipped limits, in the order a method named alone picks from.
/// Human3.6M's come first: the bare names (`paper`, `calibrated`) meant them before the CMU
/// sets shipped. A command that knows its skeleton takes the set that fits it ([`default_for`]).
pub const DATASETS: [&str; 2] = ["h36m", "cmu"];

/// The shipped set called `name` (`h36m/paper`, `cmu/calibrated`), or for a method alone
/// (`paper`) the set of that method of the first data set in [`DATASETS`] that ships it.
#[must_use]
pub fn get(name: &str) -> Option<&'static ShippedLimits> {
    SETS.iter()
        .find(|s| s.name == name)
        .or_else(|| DATASETS.iter().find_map(|&d| SETS.iter().find(|s| s.dataset == d && s.method() == name)))
        .or_else(|| SETS.iter().find(|s| s.method() == name))
}

/// The methods preferred among the shipped sets, best first: a command without `--limits`
/// takes the first set of these methods that fits its skeleton.
pub const PREFERRED: [&str; 2] = ["paper", "calibrated"];

/// Limits named on a command line: a folder of model files, or a set shipped in the binary.
#[derive(Clone, Debug, PartialEq)]
pub enum LimitsArg {
    /// A folder of `.jlim` files, as `train maps` and `train table` write them.
    Folder(PathBuf),
    /// A set embedded in the binary.
    Shipped(&'static ShippedLimits),
}

impl PartialEq for ShippedLimits {
    fn eq(&self, other: &Self) -> bool {
        self.name == other.name
    }
}

/// A `--limits` value that names neither a folder nor a shipped set.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UnknownLimits {
    /// The value given.
    pub given: String,
    /// Whether a file (not a folder) of that name exists.
    pub is_file: bool,
}

impl fmt::Display for UnknownLimits {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let names: Vec<&str> = SETS.iter().map(ShippedLimits::name).collect();
        let what = if self.is_file { "is a file, not a folder" } else { "is no such folder" };
        write!(
            f,
            "'{}' {what}, nor a shipped set; pass a folder of .jlim files written by `train maps` or `train table`, or a shipped set: {}",
            self.given,
            names.join(", ")
        )
    }
}

impl std::error::Error for UnknownLimits {}

impl FromStr for LimitsArg {
    type Err = UnknownLimits;

    /// An existing folder wins; else a shipped set of that name ([`get`]).
    fn from_str(s: &str) -> Result<Self, UnknownLimits> {
        let path = Path::new(s);
        if path.is_dir() {
            return Ok(Self::Folder(path.to_owned()));
        }
        get(s).map(Self::Shipped).ok_or_else(|| UnknownLimits { given: s.to_owned(), is_file: path.exists() })
    }
}

impl LimitsArg {
    /// Loads the set.
    ///
    /// # Errors
    /// [`LimitSetError`] if the folder or a model file cannot be read; it names them.
    pub fn load(&self) -> Result<LimitSet, LimitSetError> {
        match self {
            Self::Folder(dir) => LimitSet::load(dir),
            Self::Shipped(set) => set.load(),
        }
    }

    /// The name to show: the folder, or `shipped h36m/paper`.
    #[must_use]
    pub fn label(&self) -> String {
        match self {
            Self::Folder(dir) => shown_path(dir).to_string(),
            Self::Shipped(set) => format!("shipped {}", set.name),
        }
    }
}

/// No shipped set fits a skeleton: why each of the [`PREFERRED`] sets does not.
#[derive(Debug)]
pub struct NoShippedFit {
    /// One entry per set tried.
    pub failures: Vec<ShippedFailure>,
}

/// Why one shipped set was not taken.
#[derive(Debug)]
pub enum ShippedFailure {
    /// It does not fit the skeleton.
    Bind(BindError),
    /// It does not decode (a binary built from damaged assets).
    Decode(LimitSetError),
}

impl fmt::Display for NoShippedFit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("no shipped limits fit this skeleton; pass limits learned on it (`train maps`)")?;
        for e in &self.failures {
            match e {
                ShippedFailure::Bind(e) => write!(f, "\n{e}")?,
                ShippedFailure::Decode(e) => write!(f, "\n{e}")?,
            }
        }
        Ok(())
    }
}

impl std::error::Error for NoShippedFit {}

/// The first shipped set of a [`PREFERRED`] method that fits `skeleton`, loaded and bound.
///
/// # Errors
/// [`NoShippedFit`] saying why each set was not taken.
pub fn default_for(skeleton: &Skeleton) -> Result<(LimitsArg, LimitSet, BoundLimits), NoShippedFit> {
    let mut failures = Vec::new();
    for method in PREFERRED {
        for set in SETS.iter().filter(|s| s.method() == method) {
            match set.load() {
                Ok(limits) => match limits.bind(skeleton) {
                    Ok(bound) => return Ok((LimitsArg::Shipped(set), limits, bound)),
                    Err(e) => failures.push(ShippedFailure::Bind(e)),
                },
                Err(e) => failures.push(ShippedFailure::Decode(e)),
            }
        }
    }
    Err(NoShippedFit { failures })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The embedded sets are the folders of `assets/`, checked against their manifests where
    /// they have one.
    #[test]
    fn every_shipped_set_loads_as_its_folder_does() {
        let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets");
        assert!(all().iter().any(|s| s.name() == "h36m/paper"));
        for set in all() {
            let dir = assets.join(set.name());
            let embedded = set.load().unwrap_or_else(|e| panic!("{e}"));
            let folder = LimitSet::load(&dir).unwrap_or_else(|e| panic!("{e}"));
            assert!(embedded.models().eq(folder.models()), "{}", set.name());
            assert_eq!(set.manifest().is_some(), dir.join(crate::MANIFEST_FILE).is_file(), "{}", set.name());
        }
    }
}
