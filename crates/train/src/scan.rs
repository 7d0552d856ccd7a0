//! Judging every frame of a data set against a set of learned limits, for `train eval` and
//! `train audit`: the limits are bound to the data's skeleton by the core crate's
//! [`joint_limits::LimitSet::bind`], every frame is judged by [`BoundLimits::judge_into`] and
//! tallied per file as it is judged ([`Tally`]): memory does not grow with the number of
//! frames or files beyond a few numbers per file and joint, and the worst frames asked for.
//!
//! With `--retarget SKELETON`, limits learned on the other built-in skeleton judge the data too:
//! a set that does not fit the data's skeleton is bound to SKELETON, and every frame is first
//! expressed in SKELETON's joint frames ([`Retarget`]); only the joints the two skeletons share
//! are judged, for every set, so that all tables cover the same joints.
//!
//! Limits learned on a built-in skeleton judge data of that skeleton's joints whose bones
//! point other ways at rest (another person's BVH, a T-pose rig for an A-pose one): every frame
//! is first converted to the built-in skeleton's rest pose ([`EngineBinding`]), and a note says
//! so. Each file of a folder is judged as it is where the limits fit it, else converted from its
//! own rest pose, so that a folder may hold several people.
//!
//! A note on stderr names the files whose rotations look written in another unit than their
//! format's ([`joint_limits::UnitsDoubt`]: BVH rotations in radians).

use crate::asf_baseline::AsfBaseline;
use crate::data::UnitsDoubts;
use anyhow::{Context, Result, bail};
use indicatif::ProgressBar;
use joint_limits::glam::Quat;
pub use joint_limits::shipped::LimitsArg;
use joint_limits::{
    BoundLimits, Calibration, Decomposition, EngineBindError, EngineBinding, Format, Frame, Judge, KnownSkeleton,
    LimitSet, MotionReader, PoseVerdict, Retarget, Skeleton, SwingTwist, shown_path,
};
use rayon::prelude::*;
use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::path::{Path, PathBuf};

/// The data and the limits that `train eval` and `train audit` judge it against.
#[derive(clap::Args, Debug, Clone)]
pub struct JudgedData {
    /// Mocap data: a file, or a directory read recursively.
    #[arg(long, value_name = "PATH")]
    pub data: PathBuf,
    /// The limits: a folder of .jlim files, or a set shipped in this binary (`h36m/paper`,
    /// `cmu/calibrated`, …; a method alone, `paper` or `calibrated`, takes that method's set
    /// learned on the data's skeleton, or with --retarget on SKELETON) [default: the shipped set
    /// that fits the data's skeleton, paper first]. Limits learned on a built-in skeleton also
    /// judge data of its joints held otherwise (another person's bones, an End Site for a
    /// joint), each frame converted to their rest pose first (the file taken to be y up; in a
    /// folder, file by file); a note says so, as it does of BVH rotations that look written
    /// in radians.
    #[arg(long, value_name = "DIR|NAME")]
    pub limits: Option<LimitsArg>,
    /// Force the format of every file of --data (h36m, cmu-expmap, bvh, asf-amc) instead of
    /// detecting it from its name and first line.
    #[arg(long)]
    pub format: Option<Format>,
    /// Judge the joints the data's skeleton shares with SKELETON (h36m, cmu-expmap: the hips
    /// and shoulders, LeftUpLeg, RightUpLeg, LeftArm and RightArm; not the clavicles,
    /// LeftShoulder and RightShoulder), and let limits learned on SKELETON judge them: those
    /// limits see every frame retargeted into SKELETON's joint frames (rest poses aligned by
    /// bone and knee or elbow hinge; the crate's `Retarget` documents the assumptions). The
    /// data must be in the other built-in skeleton.
    #[arg(long, value_name = "SKELETON")]
    pub retarget: Option<KnownSkeleton>,
}

impl JudgedData {
    /// `data` judged against `limits` (the default for `None`), formats detected.
    #[must_use]
    pub fn new(data: &Path, limits: Option<LimitsArg>) -> Self {
        Self { data: data.to_owned(), limits, format: None, retarget: None }
    }

    /// Reads the data's files, binds the limits to their skeleton (or, with
    /// [`Self::retarget`], to the other skeleton) and judges every frame, with a progress bar
    /// of `message`; keeps no worst frames.
    ///
    /// # Errors
    /// If the data or the limits cannot be read, or the limits do not fit the data.
    pub fn scan(&self, message: &str) -> Result<Scan> {
        self.scan_keeping(message, 0)
    }

    /// As [`Self::scan`], keeping per file and judge the `worst` worst frames
    /// ([`Tally::worst`]).
    ///
    /// # Errors
    /// As [`Self::scan`].
    pub fn scan_keeping(&self, message: &str, worst: usize) -> Result<Scan> {
        self.scan_with(message, worst, None)
    }

    /// As [`Self::scan_keeping`]; with `asf`, also counts per bound joint the frames within the
    /// ASF's hand-made limits of its bone ([`FileScan::asf_inside`]).
    ///
    /// # Errors
    /// As [`Self::scan`].
    pub fn scan_with(&self, message: &str, worst: usize, asf: Option<&AsfBaseline>) -> Result<Scan> {
        let files = crate::data::find_files(&self.data)?;
        let first = MotionReader::open(&files[0], self.format)?;
        let skeleton = first.skeleton().clone();
        let (limits, set, bound, conversion) = match self.retarget {
            None => self.bind(&files[0], &skeleton)?,
            Some(to) => {
                let (arg, set, bound, retarget) = self.bind_retargeted(&files[0], &skeleton, to)?;
                (arg, set, bound, retarget.map(Conversion::Retarget))
            }
        };
        let judged = match &conversion {
            Some(Conversion::Retarget(r)) => r.to().skeleton(),
            Some(Conversion::RestPose { to }) => to.skeleton(),
            None => skeleton.clone(),
        };
        let asf_joints: Option<Vec<Option<usize>>> =
            asf.map(|a| bound.joints().iter().map(|j| a.joint_for(&judged, j.name())).collect());
        let asf_joints = asf_joints.unwrap_or_default();
        let asf = asf.map(|a| (a, asf_joints.as_slice()));
        let bytes = files.iter().map(|f| std::fs::metadata(f).map_or(0, |m| m.len())).sum();
        let bar = crate::progress::bar(bytes, "bytes", message);
        let retarget = match &conversion {
            Some(Conversion::Retarget(r)) => Some(r),
            _ => None,
        };
        // With --retarget, the data must be in a built-in skeleton exactly, file by file.
        let rest_pose = self.retarget.is_none().then_some(&set);
        let result = scan(&files, self.format, &bound, retarget, rest_pose, asf, worst, &bar);
        bar.finish_and_clear();
        let files = result?;
        if files.iter().all(|f| f.frames == 0) {
            bail!("{}: no frames to judge in {} file(s)", shown_path(&self.data), files.len());
        }
        // The first file's conversion has its note; later files that needed one where it did not:
        let later: Vec<(&Path, KnownSkeleton)> =
            files.iter().filter_map(|f| Some((f.path.as_path(), f.converted_to?))).collect();
        if let (None, Some(&(path, to))) = (files[0].converted_to, later.first()) {
            crate::note!(
                "note: {} of {} files hold the {to} skeleton's joints otherwise than {} (the first: {}): each of their frames is converted to the {to} rest pose first",
                later.len(),
                files.len(),
                shown_path(&files[0].path),
                shown_path(path)
            );
        }
        Ok(Scan { limits, set, bound, conversion, asf_joints, files })
    }

    /// The limits (`--limits`, or the default) bound to the data's `skeleton`; if they do not
    /// fit it as it is, through its rest pose ([`EngineBinding::from_motion_skeleton`]), with a
    /// note on stderr. Without `--limits`, or with a method alone, the shipped sets (of that
    /// method) are tried for the conversion in their order.
    fn bind(
        &self,
        first: &Path,
        skeleton: &Skeleton,
    ) -> Result<(LimitsArg, LimitSet, BoundLimits, Option<Conversion>)> {
        let loaded = self.load_limits(self.limits.as_ref(), skeleton, first);
        let direct = match &loaded {
            Ok((arg, set)) => match set.bind(skeleton) {
                Ok(bound) => return Ok((arg.clone(), set.clone(), bound, None)),
                Err(e) => Some(e),
            },
            Err(_) => None,
        };
        let shipped = |methods: &[&str]| {
            joint_limits::shipped::through_rest_pose(methods, skeleton)
                .map(|fit| (LimitsArg::Shipped(fit.set), fit.limits, fit.to, fit.binding))
        };
        // Through the rest pose: the limits loaded, or without --limits, or with a method alone,
        // the first shipped set (of that method) that converts it; else why the limits loaded
        // do not, for the error.
        let converted = match (&loaded, &self.limits) {
            (Err(_), None) => shipped(&joint_limits::shipped::PREFERRED).map_err(|_| None),
            (Ok((arg, _)), Some(LimitsArg::Method(own))) => shipped(&[own.method()])
                .map_err(|failures| failures.into_iter().find(|(s, _)| LimitsArg::Shipped(s) == *arg).map(|f| f.1)),
            (Ok((arg, set)), _) => EngineBinding::from_motion_skeleton(set, skeleton)
                .map(|(to, binding)| (arg.clone(), set.clone(), to, binding))
                .map_err(Some),
            (Err(_), Some(_)) => Err(None),
        };
        let unconverted = match converted {
            Ok((arg, set, to, binding)) => {
                let apart = set.bind(skeleton).err().map_or_else(String::new, |e| format!(": {}", e.summary()));
                crate::note!(
                    "note: {}: --limits {} were learned on the {to} skeleton, whose joints this skeleton holds otherwise (bones taken from other children or end sites, or pointing other ways at rest){apart}; each frame is converted to the {to} rest pose first (bone by bone, by the shortest arc, y up, as an engine binding does)",
                    shown_path(first),
                    arg.label()
                );
                let bound = binding.limits().clone();
                return Ok((arg, set, bound, Some(Conversion::RestPose { to })));
            }
            Err(e) => e,
        };
        let ((arg, set), e) = (loaded?, direct.expect("the limits loaded did not bind, or were returned above"));
        let rest = match unconverted {
            None | Some(EngineBindError::NoReference) => String::new(),
            Some(e) => format!("; nor through its rest pose: {e}"),
        };
        Err(anyhow::Error::new(e).context(format!(
            "--limits {} cannot judge {}{rest}{}",
            arg.label(),
            shown_path(first),
            hint(&set, skeleton)
        )))
    }

    /// `arg` loaded, or without one the shipped set that fits the data's `skeleton`: a method
    /// alone takes its set learned on the skeleton judged, `--retarget`'s if given, else the
    /// data's. `data_file` (the data's first file, whose skeleton it is) is named when no
    /// shipped set fits.
    ///
    /// # Errors
    /// If the limits cannot be read, or no shipped set fits.
    pub(crate) fn load_limits(
        &self,
        arg: Option<&LimitsArg>,
        skeleton: &joint_limits::Skeleton,
        data_file: &Path,
    ) -> Result<(LimitsArg, LimitSet)> {
        let Some(arg) = arg else {
            let (arg, set, _) = joint_limits::shipped::default_for(skeleton)
                .with_context(|| format!("{}: --limits not given", shown_path(data_file)))?;
            return Ok((arg, set));
        };
        let target = self.retarget.map(KnownSkeleton::skeleton);
        Ok(arg.load_for(target.as_ref().unwrap_or(skeleton))?)
    }

    /// The limits for `--retarget to`, restricted to the shared joints: bound to the data's
    /// skeleton if they fit it, else to `to`'s with the retargeting from the data's skeleton.
    fn bind_retargeted(
        &self,
        first: &Path,
        skeleton: &joint_limits::Skeleton,
        to: KnownSkeleton,
    ) -> Result<(LimitsArg, LimitSet, BoundLimits, Option<Retarget>)> {
        let from = KnownSkeleton::of(skeleton).with_context(|| {
            let differences: Vec<String> = KnownSkeleton::ALL
                .iter()
                .map(|k| format!("{k}: {}", k.difference(skeleton).unwrap_or_default()))
                .collect();
            format!(
                "{}: --retarget needs data in a built-in skeleton exactly ({}), and this file's skeleton is neither ({}); judge it without --retarget, with limits of its own joints",
                shown_path(first),
                KnownSkeleton::NAMES.join(", "),
                differences.join("; ")
            )
        })?;
        let retarget =
            Retarget::between(from, to).with_context(|| format!("--retarget {to} on {}", shown_path(first)))?;
        let (arg, full) = self.load_limits(self.limits.as_ref(), skeleton, first)?;
        let set = full.filtered(|m| retarget.is_shared(m.joint())).with_context(|| {
            format!("--limits {}: no model of the joints {from} and {to} share ({})", arg.label(), shared_names())
        })?;
        match set.bind(skeleton) {
            Ok(bound) => Ok((arg, set, bound, None)),
            Err(native) => {
                let bound = set.bind(&to.skeleton()).map_err(|e| {
                    anyhow::anyhow!(
                        "--limits {} fit neither the data's {from} skeleton ({native}) nor the {to} skeleton ({e})",
                        arg.label()
                    )
                })?;
                Ok((arg, set, bound, Some(retarget)))
            }
        }
    }
}

/// What to pass instead when `set` does not fit `skeleton`: the shipped sets that fit it, as it
/// is or through its rest pose (or, when none does, how to learn limits on it), and
/// `--retarget` if `set` was learned on the other built-in skeleton.
fn hint(set: &LimitSet, skeleton: &joint_limits::Skeleton) -> String {
    let fitting: Vec<String> = joint_limits::shipped::all()
        .iter()
        .filter_map(|s| {
            let limits = s.load().ok()?;
            if limits.bind(skeleton).is_ok() {
                Some(s.name().to_owned())
            } else {
                EngineBinding::from_motion_skeleton(&limits, skeleton)
                    .ok()
                    .map(|_| format!("{} (through its rest pose)", s.name()))
            }
        })
        .collect();
    let mut out = if fitting.is_empty() {
        "; no shipped set fits it: learn limits on this data (`train maps --data DATA [--limits calibrated] --out DIR`) and pass --limits DIR".to_owned()
    } else {
        format!("; shipped sets that fit it: {}", fitting.join(", "))
    };
    let other =
        KnownSkeleton::of(skeleton).and_then(|_| KnownSkeleton::ALL.iter().find(|k| set.bind(&k.skeleton()).is_ok()));
    if let Some(k) = other {
        out.push_str(&format!("; these limits fit the {k} skeleton: --retarget {k} judges the joints both share"));
    }
    out
}

/// What each frame goes through before the limits judge it, when they were not learned on the
/// data's skeleton as it is.
pub enum Conversion {
    /// `--retarget`: into the other built-in skeleton's joint frames.
    Retarget(Retarget),
    /// Into the rest pose of the built-in skeleton `to`, whose joints the data's skeleton holds
    /// otherwise ([`EngineBinding::from_motion_skeleton`], file by file).
    RestPose {
        /// The skeleton the limits were learned on.
        to: KnownSkeleton,
    },
}

/// The shared joints' names, comma-separated.
pub(crate) fn shared_names() -> String {
    joint_limits::SHARED_JOINTS.iter().map(|j| j.0).collect::<Vec<_>>().join(", ")
}

/// A frame with joints outside the limits, as [`Tally::worst`] keeps it.
#[derive(Clone, Debug, PartialEq)]
pub struct WorstFrame {
    /// The 0-based frame index in its file.
    pub frame: usize,
    /// The bound joints (positions in [`BoundLimits::joints`]) outside.
    pub invalid: Vec<usize>,
    /// The smallest discriminator probability of the joints outside (1 where none has a
    /// network).
    pub min_probability: f32,
}

impl WorstFrame {
    /// The order of [`Tally::worst`]: most joints outside first, then the least probable,
    /// then the earliest.
    #[must_use]
    pub fn worse_first(&self, other: &Self) -> Ordering {
        other
            .invalid
            .len()
            .cmp(&self.invalid.len())
            .then(self.min_probability.total_cmp(&other.min_probability))
            .then(self.frame.cmp(&other.frame))
    }
}

/// Kept in a max-heap whose top is the least bad frame kept, so that a worse one replaces it.
struct Ranked(WorstFrame);

impl PartialEq for Ranked {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}

impl Eq for Ranked {}

impl PartialOrd for Ranked {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Ranked {
    fn cmp(&self, other: &Self) -> Ordering {
        self.0.worse_first(&other.0)
    }
}

/// One judge's verdicts on the frames of one file.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tally {
    /// Per bound joint, the frames in which it is outside.
    pub outside: Vec<u64>,
    /// Frames with at least one joint outside.
    pub outside_frames: u64,
    /// The worst frames with a joint outside, worst first ([`WorstFrame::worse_first`]), as
    /// many as asked for.
    pub worst: Vec<WorstFrame>,
}

/// The verdicts on the frames of one file, tallied per judge.
#[derive(Clone, Debug)]
pub struct FileScan {
    /// The file.
    pub path: PathBuf,
    /// Its frames per second.
    pub frame_rate: f32,
    /// Frames judged.
    pub frames: u64,
    /// By the look-up maps.
    pub map: Tally,
    /// By the discriminators (the map where a joint has no network).
    pub discriminator: Tally,
    /// Per bound joint with calibrated limits, the frames by the lowest level of the
    /// calibration that accepts them (the last entry: none); empty for the paper's maps.
    /// Frames where the joint is not judged count as accepted at the lowest level.
    pub levels: Vec<Vec<u64>>,
    /// Per bound joint, the frames within the ASF's hand-made limits of its bone (`None`: the
    /// bone has no three-channel limits); empty without an ASF.
    pub asf_inside: Vec<Option<u64>>,
    /// The built-in skeleton whose rest pose each frame was converted to, if the limits did
    /// not fit the file as it is ([`Conversion::RestPose`]).
    pub converted_to: Option<KnownSkeleton>,
}

impl FileScan {
    /// The tally of `judge`.
    #[must_use]
    pub fn tally(&self, judge: Judge) -> &Tally {
        match judge {
            Judge::Map => &self.map,
            Judge::Discriminator => &self.discriminator,
        }
    }
}

/// A [`Tally`] being counted, its worst frames in a bounded heap.
struct Counting {
    outside: Vec<u64>,
    outside_frames: u64,
    keep: usize,
    heap: BinaryHeap<Ranked>,
    invalid: Vec<usize>,
}

impl Counting {
    fn new(joints: usize, keep: usize) -> Self {
        Self { outside: vec![0; joints], outside_frames: 0, keep, heap: BinaryHeap::new(), invalid: Vec::new() }
    }

    /// Counts one frame whose joint `k` is outside where `outside(k)`.
    fn add(&mut self, frame: usize, verdict: &PoseVerdict, outside: impl Fn(usize) -> bool) {
        self.invalid.clear();
        for k in 0..verdict.joints().len() {
            if outside(k) {
                self.outside[k] += 1;
                self.invalid.push(k);
            }
        }
        if self.invalid.is_empty() {
            return;
        }
        self.outside_frames += 1;
        if self.keep == 0 {
            return;
        }
        // Over the joints outside only: judged by the maps, a joint the map accepts says
        // nothing of how bad the frame is, however its network scores it.
        let joints = verdict.joints();
        let min_probability = self.invalid.iter().filter_map(|&k| joints[k].probability).fold(1.0, f32::min);
        let candidate = WorstFrame { frame, invalid: self.invalid.clone(), min_probability };
        if self.heap.len() < self.keep {
            self.heap.push(Ranked(candidate));
        } else if self.heap.peek().is_some_and(|least| candidate.worse_first(&least.0) == Ordering::Less) {
            self.heap.pop();
            self.heap.push(Ranked(candidate));
        }
    }

    fn finish(self) -> Tally {
        let worst = self.heap.into_sorted_vec().into_iter().map(|r| r.0).collect();
        Tally { outside: self.outside, outside_frames: self.outside_frames, worst }
    }
}

/// The verdicts on every frame of a data set.
pub struct Scan {
    /// The limits judged against.
    pub limits: LimitsArg,
    /// The limits.
    pub set: LimitSet,
    /// The limits bound to the data's skeleton, or to the skeleton the conversion goes to.
    pub bound: BoundLimits,
    /// What each frame goes through first, if the limits were not learned on the data's
    /// skeleton as it is.
    pub conversion: Option<Conversion>,
    /// Per bound joint, the ASF joint whose hand-made limits judged it (`None`: none did);
    /// empty without an ASF.
    pub asf_joints: Vec<Option<usize>>,
    /// One scan per file, in file order.
    pub files: Vec<FileScan>,
}

impl Scan {
    /// The limits' label, with the skeleton the data were converted into, if any: all of them,
    /// or some of the files.
    #[must_use]
    pub fn label(&self) -> String {
        if let Some(Conversion::Retarget(r)) = &self.conversion {
            return format!("{} (data retargeted from {} to {})", self.limits.label(), r.from(), r.to());
        }
        let converted: Vec<KnownSkeleton> = self.files.iter().filter_map(|f| f.converted_to).collect();
        match converted.first() {
            None => self.limits.label(),
            Some(to) if converted.len() == self.files.len() => {
                format!("{} (data converted to the {to} rest pose)", self.limits.label())
            }
            Some(to) => format!(
                "{} ({} of {} files converted to the {to} rest pose)",
                self.limits.label(),
                converted.len(),
                self.files.len()
            ),
        }
    }

    /// Frames judged.
    #[must_use]
    pub fn frames(&self) -> u64 {
        self.files.iter().map(|f| f.frames).sum()
    }
}

/// Where a joint's rotation counts among calibrated limits' per-level tallies: the lowest
/// level whose region holds it, or `c.levels.len()` (no level) outside every level or for a
/// rotation that does not decompose, which the map rejects too.
#[must_use]
pub fn level_slot(c: &Calibration, st: Option<SwingTwist>) -> usize {
    st.and_then(|st| c.region.level_of(st)).unwrap_or(c.levels.len())
}

/// Judges every frame of `files` with `bound`, files in parallel, results (and the first error)
/// in file order, keeping per file and judge the `worst` worst frames: each frame through
/// `retarget` if given; else as read where the limits fit the file's skeleton as `bound` does,
/// or, with `rest_pose`, first through the file's own rest pose (that set bound to it by
/// [`EngineBinding::from_motion_skeleton`], onto the skeleton `bound` is bound to). With `asf`,
/// each bound joint's local rotation is also checked against the ASF's limits of the ASF joint
/// given for it (none: not checked). The files whose rotations look as if written in another
/// unit are named on stderr ([`crate::data::UnitsDoubts`]).
///
/// # Errors
/// If a file cannot be read (naming the file and the line) or its skeleton is neither the one
/// the limits are bound to nor one they convert onto it (retargeting: not its source).
#[allow(clippy::too_many_arguments)]
pub fn scan(
    files: &[PathBuf],
    format: Option<Format>,
    bound: &BoundLimits,
    retarget: Option<&Retarget>,
    rest_pose: Option<&LimitSet>,
    asf: Option<(&AsfBaseline, &[Option<usize>])>,
    worst: usize,
    progress: &ProgressBar,
) -> Result<Vec<FileScan>> {
    let specs: Vec<_> = bound.joints().iter().map(|j| j.model().spec().clone()).collect();
    let calibrations: Vec<_> = bound.joints().iter().map(|j| j.model().map().source().calibration()).collect();
    let asf_joints: &[Option<usize>] = asf.map_or(&[], |a| a.1);
    let is_bound = |indices: &mut dyn Iterator<Item = usize>| indices.eq(bound.joints().iter().map(|j| j.index()));
    // A file the limits do not fit as it is, bound through its rest pose onto the skeleton the
    // limits are bound to; `why` it does not fit, for the error.
    let convert = |path: &Path, skeleton: &Skeleton, why: &str| -> Result<(KnownSkeleton, EngineBinding)> {
        let differs =
            format!("{}: its skeleton differs from that of {} ({why})", shown_path(path), shown_path(&files[0]));
        let Some(set) = rest_pose else { bail!("{differs}; scan one data set at a time") };
        match EngineBinding::from_motion_skeleton(set, skeleton) {
            Ok((to, binding))
                if binding.limits().skeleton_len() == bound.skeleton_len()
                    && is_bound(&mut binding.limits().joints().iter().map(|j| j.index())) =>
            {
                Ok((to, binding))
            }
            Ok((to, _)) => {
                bail!("{differs}, and its {to} rest pose is not the skeleton judged; scan one data set at a time")
            }
            Err(EngineBindError::NoReference) => bail!("{differs}; scan one data set at a time"),
            Err(e) => {
                bail!("{differs}, nor can it be converted through its rest pose ({e}); scan one data set at a time")
            }
        }
    };
    let doubts = UnitsDoubts::default();
    let scans: Vec<Result<FileScan>> = files
        .par_iter()
        .map(|path| {
            let mut rest_pose = None;
            let mut reader = match retarget {
                None => {
                    // Each file as it is where the limits fit it, else through its own rest pose:
                    // a folder may hold several people, and captures of the reference itself.
                    let reader = MotionReader::open(path, format)?;
                    let why: Option<String> = match Decomposition::of_specs(reader.skeleton(), &specs) {
                        Ok(d)
                            if reader.skeleton().len() == bound.skeleton_len()
                                && is_bound(&mut d.joints().iter().map(|j| j.0)) =>
                        {
                            None
                        }
                        Ok(_) => Some("its joints are others in number or order".to_owned()),
                        Err(m) => Some(m.to_string()),
                    };
                    if let Some(why) = why {
                        rest_pose = Some(convert(path, reader.skeleton(), &why)?);
                    }
                    reader
                }
                Some(r) => {
                    let reader = MotionReader::open(path, format)?;
                    if KnownSkeleton::of(reader.skeleton()) != Some(r.from()) {
                        bail!(
                            "{}: its skeleton is not the {} skeleton of {}; scan one data set at a time",
                            shown_path(path),
                            r.from(),
                            shown_path(&files[0])
                        );
                    }
                    reader
                }
            };
            let (mut frame, mut verdict) = (Frame::default(), PoseVerdict::default());
            let mut converted: Vec<Quat> = Vec::new();
            let (mut map, mut net) = (Counting::new(bound.len(), worst), Counting::new(bound.len(), worst));
            let mut frames = 0;
            let mut levels: Vec<Vec<u64>> =
                calibrations.iter().map(|c| c.map_or(Vec::new(), |c| vec![0; c.levels.len() + 1])).collect();
            let mut asf_inside: Vec<Option<u64>> = asf_joints.iter().map(|j| j.map(|_| 0)).collect();
            while reader.next_frame(&mut frame)? {
                let locals = match (retarget, &rest_pose) {
                    (Some(r), _) => {
                        r.retarget_into(&frame.rotations, &mut converted);
                        &converted
                    }
                    (_, Some((_, binding))) => {
                        binding.to_limits_into(&frame.rotations, &mut converted);
                        &converted
                    }
                    _ => &frame.rotations,
                };
                bound.judge_into(locals, Judge::Discriminator, &mut verdict);
                let joints = verdict.joints();
                map.add(frames, &verdict, |k| !joints[k].map_valid);
                net.add(frames, &verdict, |k| !joints[k].is_valid());
                frames += 1;
                for ((c, counts), v) in calibrations.iter().zip(&mut levels).zip(verdict.joints()) {
                    if let Some(c) = c {
                        counts[level_slot(c, v.st)] += 1;
                    }
                }
                if let Some((a, _)) = asf {
                    for ((inside, j), b) in asf_inside.iter_mut().zip(asf_joints).zip(bound.joints()) {
                        if let (Some(n), Some(j)) = (inside, j) {
                            *n += u64::from(a.contains(*j, locals[b.index()]));
                        }
                    }
                }
            }
            doubts.add(path, reader.units_doubt());
            progress.inc(std::fs::metadata(path).map_or(0, |m| m.len()));
            Ok(FileScan {
                path: path.clone(),
                frame_rate: reader.frame_rate(),
                frames: frames as u64,
                map: map.finish(),
                discriminator: net.finish(),
                levels,
                asf_inside,
                converted_to: rest_pose.map(|(to, _)| to),
            })
        })
        .collect();
    // The first error in file order, whatever the thread count.
    let scans = scans.into_iter().collect::<Result<Vec<_>>>()?;
    doubts.say(files, progress);
    Ok(scans)
}

#[cfg(test)]
mod tests {
    use super::*;
    use joint_limits::sampling::{normal, rng};
    use joint_limits::{CalibrationOptions, SubjectCounts, VoxelCounts, calibrate};

    #[test]
    fn the_error_named_is_the_first_file_s_whatever_the_thread_count() {
        let dir = tempfile::tempdir().unwrap();
        let line = vec!["0"; 99].join(",");
        std::fs::write(dir.path().join("a.txt"), format!("{line}\n{line}\n")).unwrap();
        // b fails on its last line, c on its first: c's error comes first in time.
        std::fs::write(dir.path().join("b.txt"), format!("{}{line},x\n", format!("{line}\n").repeat(20_000))).unwrap();
        std::fs::write(dir.path().join("c.txt"), format!("{line},x\n")).unwrap();
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let data = JudgedData::new(dir.path(), Some("h36m/paper".parse().unwrap()));
            let e = pool.install(|| data.scan("")).err().unwrap();
            let e = format!("{e:#}");
            assert!(e.starts_with(&dir.path().join("b.txt").display().to_string()), "{threads} threads: {e}");
        }
    }

    #[test]
    fn an_undecomposable_rotation_is_in_no_level() {
        let mut r = rng(5);
        let subject = |name: &str, r: &mut _| SubjectCounts {
            name: name.to_owned(),
            counts: VoxelCounts::from_samples(
                (0..5000).map(|_| SwingTwist::new(0.3 * normal(r), 0.2 * normal(r), 0.4 * normal(r))),
            ),
        };
        let subjects = [subject("A", &mut r), subject("B", &mut r), subject("C", &mut r)];
        let c = calibrate(&subjects, &CalibrationOptions::default()).unwrap();
        assert_eq!(level_slot(&c, Some(c.mode)), 0, "the mode is in the smallest level");
        assert_eq!(level_slot(&c, Some(SwingTwist::new(3.0, 0.0, 0.0))), c.levels.len());
        assert_eq!(level_slot(&c, None), c.levels.len());
    }
}
