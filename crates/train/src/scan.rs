//! Judging every frame of a data set against a set of learned limits, for `train eval` and
//! `train audit`: the limits are bound to the data's skeleton by the core crate's
//! [`joint_limits::LimitSet::bind`], every frame is judged by [`BoundLimits::judge_into`] and
//! tallied per file as it is judged ([`Tally`]): memory does not grow with the number of
//! frames or files beyond a few numbers per file and joint, and the worst frames asked for.

use anyhow::{Context, Result, bail};
use indicatif::ProgressBar;
pub use joint_limits::shipped::LimitsArg;
use joint_limits::{BoundLimits, Format, Frame, Judge, LimitSet, MotionReader, PoseVerdict};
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
    /// The limits: a folder of .jlim files, or a set shipped in this binary (`paper`,
    /// `calibrated`, or `h36m/paper`, …) [default: the shipped set that fits the data's skeleton,
    /// paper first].
    #[arg(long, value_name = "DIR|NAME")]
    pub limits: Option<LimitsArg>,
    /// Force the format of every file (h36m, cmu-expmap, bvh, asf-amc) instead of detecting it.
    #[arg(long)]
    pub format: Option<Format>,
}

impl JudgedData {
    /// `data` judged against `limits` (the default for `None`), formats detected.
    #[must_use]
    pub fn new(data: &Path, limits: Option<LimitsArg>) -> Self {
        Self { data: data.to_owned(), limits, format: None }
    }

    /// Reads the data's files, binds the limits to their skeleton and judges every frame,
    /// with a progress bar of `message`; keeps no worst frames.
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
        let files = crate::data::find_files(&self.data)?;
        let first = MotionReader::open(&files[0], self.format)?;
        let skeleton = first.skeleton().clone();
        let (limits, set, bound) = match &self.limits {
            Some(arg) => {
                let set = arg.load()?;
                let bound = set
                    .bind(&skeleton)
                    .with_context(|| format!("--limits {} cannot judge {}", arg.label(), files[0].display()))?;
                (arg.clone(), set, bound)
            }
            None => joint_limits::shipped::default_for(&skeleton)?,
        };
        let bytes = files.iter().map(|f| std::fs::metadata(f).map_or(0, |m| m.len())).sum();
        let bar = crate::progress::bar(bytes, "bytes", message);
        let result = scan(&files, self.format, &bound, worst, &bar);
        bar.finish_and_clear();
        let files = result?;
        if files.iter().all(|f| f.frames == 0) {
            bail!("{}: no frames to judge in {} file(s)", self.data.display(), files.len());
        }
        Ok(Scan { limits, set, bound, frame_rate: first.frame_rate(), files })
    }
}

/// A frame with joints outside the limits, as [`Tally::worst`] keeps it.
#[derive(Clone, Debug, PartialEq)]
pub struct WorstFrame {
    /// The 0-based frame index in its file.
    pub frame: usize,
    /// The bound joints (positions in [`BoundLimits::joints`]) outside.
    pub invalid: Vec<usize>,
    /// The smallest discriminator probability over the joints (1 where no network ran).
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
    fn add(&mut self, frame: usize, verdict: &PoseVerdict, min_probability: f32, outside: impl Fn(usize) -> bool) {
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
    /// The limits bound to the data's skeleton.
    pub bound: BoundLimits,
    /// Frames per second of the first file.
    pub frame_rate: f32,
    /// One scan per file, in file order.
    pub files: Vec<FileScan>,
}

impl Scan {
    /// Frames judged.
    #[must_use]
    pub fn frames(&self) -> u64 {
        self.files.iter().map(|f| f.frames).sum()
    }
}

/// Judges every frame of `files` with `bound`, files in parallel, results in file order,
/// keeping per file and judge the `worst` worst frames.
///
/// # Errors
/// If a file cannot be read (naming the file and the line) or its skeleton is not the one
/// the limits are bound to.
pub fn scan(
    files: &[PathBuf],
    format: Option<Format>,
    bound: &BoundLimits,
    worst: usize,
    progress: &ProgressBar,
) -> Result<Vec<FileScan>> {
    let specs: Vec<_> = bound.joints().iter().map(|j| j.model().spec().clone()).collect();
    let calibrations: Vec<_> = bound.joints().iter().map(|j| j.model().map().source().calibration()).collect();
    files
        .par_iter()
        .map(|path| {
            let (mut reader, decomposition) = crate::data::open_matching(path, format, &files[0], &specs)?;
            if reader.skeleton().len() != bound.skeleton_len()
                || decomposition.joints().iter().map(|j| j.0).ne(bound.joints().iter().map(|j| j.index()))
            {
                bail!(
                    "{}: its skeleton differs from that of {}; scan one data set at a time",
                    path.display(),
                    files[0].display()
                );
            }
            let (mut frame, mut verdict) = (Frame::default(), PoseVerdict::default());
            let (mut map, mut net) = (Counting::new(bound.len(), worst), Counting::new(bound.len(), worst));
            let mut frames = 0;
            let mut levels: Vec<Vec<u64>> =
                calibrations.iter().map(|c| c.map_or(Vec::new(), |c| vec![0; c.levels.len() + 1])).collect();
            while reader.next_frame(&mut frame)? {
                bound.judge_into(&frame.rotations, Judge::Discriminator, &mut verdict);
                let joints = verdict.joints();
                let min_probability = joints.iter().filter_map(|j| j.probability).fold(1.0, f32::min);
                map.add(frames, &verdict, min_probability, |k| !joints[k].map_valid);
                net.add(frames, &verdict, min_probability, |k| !joints[k].is_valid());
                frames += 1;
                for ((c, counts), v) in calibrations.iter().zip(&mut levels).zip(verdict.joints()) {
                    if let Some(c) = c {
                        let lowest = v.st.map_or(Some(0), |st| c.region.level_of(st));
                        counts[lowest.unwrap_or(c.levels.len())] += 1;
                    }
                }
            }
            progress.inc(std::fs::metadata(path).map_or(0, |m| m.len()));
            Ok(FileScan {
                path: path.clone(),
                frames: frames as u64,
                map: map.finish(),
                discriminator: net.finish(),
                levels,
            })
        })
        .collect()
}
