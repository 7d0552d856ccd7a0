//! The limits shipped with the repository (`assets/<dataset>/<method>/`), embedded in the
//! binary, so that a program finds them wherever it is installed.
//!
//! Each set carries the terms of the data it was learned from: sets of the `h36m` dataset come
//! from Human3.6M (research, non-commercial); sets of the `cmu` dataset from the CMU Graphics
//! Lab Motion Capture Database (free to use, also inside products; not to be resold; credit
//! mocap.cs.cmu.edu). See each model's [`Provenance`](crate::Provenance).
//!
//! ```
//! use joint_limits::shipped::{self, LimitsArg};
//! use joint_limits::Skeleton;
//!
//! // Each set fits the skeleton of its data: the CMU sets the CMU exp-map skeleton.
//! let cmu = shipped::get("cmu/calibrated").unwrap().load().unwrap();
//! assert!(cmu.bind(&Skeleton::cmu_expmap()).is_ok() && cmu.bind(&Skeleton::h36m()).is_err());
//! let (arg, _, _) = shipped::default_for(&Skeleton::cmu_expmap()).unwrap();
//! assert_eq!(arg.label(), "shipped cmu/paper");
//! // A method named alone takes its set that fits the skeleton judged, Human3.6M's if none is.
//! let calibrated: LimitsArg = "calibrated".parse().unwrap();
//! let (cmu, _) = calibrated.load_for(&Skeleton::cmu_expmap()).unwrap();
//! assert_eq!(cmu.label(), "shipped cmu/calibrated");
//! assert_eq!(calibrated.load_for(&Skeleton::h36m()).unwrap().0.label(), "shipped h36m/calibrated");
//! assert_eq!((calibrated.label(), calibrated.to_string()), ("shipped h36m/calibrated".into(), "calibrated".into()));
//! assert!(shipped::get("cmu/paper").unwrap().terms().contains("mocap.cs.cmu.edu"));
//! ```

use crate::binding::{BindError, BoundLimits};
use crate::echo::shown_path;
use crate::engine::{EngineBindError, EngineBinding};
use crate::limit_set::{LimitSet, LimitSetError};
use crate::retarget::KnownSkeleton;
use crate::skeleton::Skeleton;
use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;

/// One shipped set of limits.
pub struct ShippedLimits {
    name: &'static str,
    dataset: &'static str,
    files: &'static [(&'static str, &'static [u8])],
    manifest: Option<&'static [u8]>,
}

include!(concat!(env!("OUT_DIR"), "/shipped_sets.rs"));

/// Its name only: the embedded files are megabytes.
impl fmt::Debug for ShippedLimits {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("ShippedLimits").field("name", &self.name).finish_non_exhaustive()
    }
}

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

/// The data sets of the shipped limits, in the order a method named alone picks from
/// ([`LimitsArg::load_for`]). Human3.6M's come first: a bare name (`paper`, `calibrated`)
/// with no skeleton to fit means Human3.6M's set, as it did before the CMU sets shipped.
pub const DATASETS: [&str; 2] = ["h36m", "cmu"];

/// The shipped sets of `method`: those of [`DATASETS`] in its order, then any other.
pub fn of_method(method: &str) -> impl Iterator<Item = &'static ShippedLimits> {
    let rank = |s: &&ShippedLimits| DATASETS.iter().position(|&d| d == s.dataset).unwrap_or(DATASETS.len());
    let mut sets: Vec<&'static ShippedLimits> = SETS.iter().filter(|s| s.method() == method).collect();
    sets.sort_by_key(rank);
    sets.into_iter()
}

/// The first shipped set of `method` ([`of_method`]'s order) that fits `skeleton`, decoded and
/// bound; why each set before it was not taken is pushed to `failures`.
fn fitting(
    method: &str,
    skeleton: &Skeleton,
    failures: &mut Vec<ShippedFailure>,
) -> Option<(&'static ShippedLimits, LimitSet, BoundLimits)> {
    for set in of_method(method) {
        match set.load() {
            Ok(limits) => match limits.bind(skeleton) {
                Ok(bound) => return Some((set, limits, bound)),
                Err(e) => failures.push(ShippedFailure::Bind(e)),
            },
            Err(e) => failures.push(ShippedFailure::Decode(e)),
        }
    }
    None
}

/// The shipped set called `name` (`h36m/paper`, `cmu/calibrated`), or for a method alone
/// (`paper`) the set of that method of the first data set in [`DATASETS`] that ships it.
#[must_use]
pub fn get(name: &str) -> Option<&'static ShippedLimits> {
    SETS.iter().find(|s| s.name == name).or_else(|| of_method(name).next())
}

/// The methods preferred among the shipped sets, best first: a command without `--limits`
/// takes the first set of these methods that fits its skeleton.
pub const PREFERRED: [&str; 2] = ["paper", "calibrated"];

/// Limits named on a command line: a folder of model files, a set shipped in the binary, or a
/// shipped method named alone.
#[derive(Clone, Debug, PartialEq)]
pub enum LimitsArg {
    /// A folder of `.jlim` files, as `train maps` and `train table` write them.
    Folder(PathBuf),
    /// A set embedded in the binary, named in full (`cmu/calibrated`).
    Shipped(&'static ShippedLimits),
    /// A method named alone (`calibrated`): the shipped set of that method that fits the
    /// skeleton judged ([`LimitsArg::load_for`]). It holds the set it means where no
    /// skeleton is known: that method's set of the first data set in [`DATASETS`].
    Method(&'static ShippedLimits),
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

impl UnknownLimits {
    /// The shipped name, a set's or a method's, that a typing slip may have meant
    /// ([`crate::nearest`]).
    #[must_use]
    pub fn suggestion(&self) -> Option<&'static str> {
        crate::nearest(&self.given, SETS.iter().map(ShippedLimits::name).chain(methods()))
    }
}

/// The methods of the shipped sets, each once, in the sets' (name) order.
fn methods() -> Vec<&'static str> {
    let mut methods: Vec<&'static str> = Vec::new();
    for set in SETS {
        if !methods.contains(&set.method()) {
            methods.push(set.method());
        }
    }
    methods
}

impl fmt::Display for UnknownLimits {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let names: Vec<&str> = SETS.iter().map(ShippedLimits::name).collect();
        let what = if self.is_file { "is a file, not a folder" } else { "is no such folder" };
        let hint = self.suggestion().map_or_else(String::new, |s| format!("did you mean {s}? "));
        write!(
            f,
            "'{}' {what}, nor a shipped set; {hint}pass a folder of .jlim files written by `train maps` or `train table`, a shipped set ({}) or a method alone ({}: that method's set of the skeleton judged)",
            self.given,
            names.join(", "),
            methods().join(", ")
        )
    }
}

impl std::error::Error for UnknownLimits {}

impl FromStr for LimitsArg {
    type Err = UnknownLimits;

    /// An existing folder wins; else a shipped set of that full name, else a shipped method.
    fn from_str(s: &str) -> Result<Self, UnknownLimits> {
        let path = Path::new(s);
        if path.is_dir() {
            return Ok(Self::Folder(path.to_owned()));
        }
        match get(s) {
            Some(set) if set.name == s => Ok(Self::Shipped(set)),
            Some(set) => Ok(Self::Method(set)),
            None => Err(UnknownLimits { given: s.to_owned(), is_file: path.exists() }),
        }
    }
}

impl LimitsArg {
    /// The shipped set of full name `name` (`h36m/paper`), whatever folders exist: a command's
    /// default, which must not change with the folder it runs in (parsing `h36m/paper` takes a
    /// folder of that name first). `None` for any other name.
    #[must_use]
    pub fn shipped(name: &str) -> Option<Self> {
        SETS.iter().find(|s| s.name == name).map(Self::Shipped)
    }

    /// Loads the set; for a [`Self::Method`], the set it holds, whatever the skeleton: a caller
    /// that knows the skeleton it judges calls [`Self::load_for`].
    ///
    /// # Errors
    /// [`LimitSetError`] if the folder or a model file cannot be read; it names them.
    pub fn load(&self) -> Result<LimitSet, LimitSetError> {
        match self {
            Self::Folder(dir) => LimitSet::load(dir),
            Self::Shipped(set) | Self::Method(set) => set.load(),
        }
    }

    /// The name of the set to show: the folder, or `shipped h36m/paper` (for a [`Self::Method`],
    /// the set it holds). Its [`Display`](fmt::Display) is the argument as given.
    #[must_use]
    pub fn label(&self) -> String {
        match self {
            Self::Folder(dir) => shown_path(dir).to_string(),
            Self::Shipped(set) | Self::Method(set) => format!("shipped {}", set.name),
        }
    }

    /// The limits this names for data in `skeleton`, loaded, with the argument that names them
    /// in full: a [`Self::Method`] takes its method's shipped set that fits `skeleton` (the
    /// first in [`DATASETS`] order), or the set it holds if none fits (whose binding then says
    /// why); a folder or a set named in full is loaded as it is.
    ///
    /// # Errors
    /// As [`Self::load`].
    pub fn load_for(&self, skeleton: &Skeleton) -> Result<(Self, LimitSet), LimitSetError> {
        match self {
            Self::Method(own) => match fitting(own.method(), skeleton, &mut Vec::new()) {
                Some((set, limits, _)) => Ok((Self::Shipped(set), limits)),
                None => Ok((Self::Shipped(own), own.load()?)),
            },
            _ => Ok((self.clone(), self.load()?)),
        }
    }
}

/// The argument as given: the folder (escaped), the set's full name, or the method alone.
impl fmt::Display for LimitsArg {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Folder(dir) => write!(f, "{}", shown_path(dir)),
            Self::Shipped(set) => f.write_str(set.name),
            Self::Method(set) => f.write_str(set.method()),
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
        if let Some((set, limits, bound)) = fitting(method, skeleton, &mut failures) {
            return Ok((LimitsArg::Shipped(set), limits, bound));
        }
    }
    Err(NoShippedFit { failures })
}

/// A shipped set that judges a motion's skeleton through its rest pose ([`through_rest_pose`]).
#[derive(Clone, Debug)]
pub struct RestPoseFit {
    /// The set.
    pub set: &'static ShippedLimits,
    /// Its limits, loaded.
    pub limits: LimitSet,
    /// The built-in skeleton they were learned on, whose rest pose each frame is converted to.
    pub to: KnownSkeleton,
    /// The limits bound to the motion's skeleton through that rest pose.
    pub binding: EngineBinding,
}

/// The first shipped set of `methods` (in that order, each method's sets in [`DATASETS`]
/// order) that judges motions in `skeleton` through its rest pose
/// ([`EngineBinding::from_motion_skeleton`]): data holding a built-in skeleton's joints that
/// rest otherwise (another person's bones, a T-pose for an A-pose). A set that fits
/// `skeleton` as it is ([`default_for`], [`LimitsArg::load_for`]) needs no conversion, and is
/// to be preferred.
///
/// # Errors
/// Why each set of `methods` cannot convert `skeleton`, in the order tried.
pub fn through_rest_pose(
    methods: &[&str],
    skeleton: &Skeleton,
) -> Result<RestPoseFit, Vec<(&'static ShippedLimits, EngineBindError)>> {
    let mut failures = Vec::new();
    // The embedded sets decode (a test checks every one): a set that did not could not judge.
    for (set, limits) in methods.iter().flat_map(|m| of_method(m)).filter_map(|s| Some((s, s.load().ok()?))) {
        match EngineBinding::from_motion_skeleton(&limits, skeleton) {
            Ok((to, binding)) => return Ok(RestPoseFit { set, limits, to, binding }),
            Err(e) => failures.push((set, e)),
        }
    }
    Err(failures)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_unknown_name_is_told_the_shipped_names_and_the_nearest() {
        let unknown = |s: &str| s.parse::<LimitsArg>().unwrap_err();
        for (given, meant) in
            [("calibratd", "calibrated"), ("Paper", "paper"), ("h36m/papr", "h36m/paper"), ("cmu/calib", "")]
        {
            let e = unknown(given);
            assert_eq!(e.suggestion().unwrap_or(""), meant, "{given}");
            let text = e.to_string();
            assert!(text.starts_with(&format!("'{given}' is no such folder, nor a shipped set; ")), "{text}");
            assert_eq!(text.contains(&format!("did you mean {meant}? ")), !meant.is_empty(), "{text}");
            assert!(text.ends_with("a shipped set (cmu/calibrated, cmu/paper, h36m/calibrated, h36m/paper) or a method alone (calibrated, paper: that method's set of the skeleton judged)"), "{text}");
        }
    }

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

    /// A set named in full is taken as named, whatever the data; a method alone follows the
    /// skeleton.
    #[test]
    fn a_method_alone_follows_the_skeleton_and_a_full_name_does_not() {
        let (h36m, cmu) = (Skeleton::h36m(), Skeleton::cmu_expmap());
        let full: LimitsArg = "h36m/paper".parse().unwrap();
        assert_eq!(full, LimitsArg::Shipped(get("h36m/paper").unwrap()));
        // A default by name is the shipped set only: not a method, not a folder.
        assert_eq!(LimitsArg::shipped("h36m/paper"), Some(full.clone()));
        assert_eq!((LimitsArg::shipped("paper"), LimitsArg::shipped(".")), (None, None));
        assert_eq!(full.load_for(&cmu).unwrap().0, full);
        for method in PREFERRED {
            let alone: LimitsArg = method.parse().unwrap();
            assert_eq!(alone, LimitsArg::Method(get(&format!("h36m/{method}")).unwrap()));
            for (skeleton, dataset) in [(&h36m, "h36m"), (&cmu, "cmu")] {
                let (LimitsArg::Shipped(set), limits) = alone.load_for(skeleton).unwrap() else { panic!("{method}") };
                assert_eq!(set.name(), format!("{dataset}/{method}"));
                assert!(limits.bind(skeleton).is_ok(), "{}", set.name());
            }
        }
        // No set fits a skeleton of one joint: the method's own set, whose binding says why.
        let hips = crate::skeleton::Joint {
            name: "Hips".into(),
            parent: None,
            offset: glam::Vec3::ZERO,
            dof: 3,
            end_site: None,
        };
        let lone = Skeleton::new(vec![hips]).unwrap();
        let alone: LimitsArg = "paper".parse().unwrap();
        assert_eq!(alone.load_for(&lone).unwrap().0, LimitsArg::Shipped(get("h36m/paper").unwrap()));
        assert_eq!(format!("{:?}", get("h36m/paper").unwrap()), r#"ShippedLimits { name: "h36m/paper", .. }"#);
    }
}
