//! Judging every frame of a data set against a set of learned limits, for `train eval` and
//! `train audit`: the limits are bound to the data's skeleton by the core crate's
//! [`joint_limits::LimitSet::bind`] and every frame is judged by
//! [`BoundLimits::judge_into`] into a [`VerdictLog`].

use anyhow::{Context, Result, bail};
use indicatif::ProgressBar;
pub use joint_limits::shipped::LimitsArg;
use joint_limits::{BoundLimits, Format, Frame, Judge, LimitSet, MotionReader, PoseVerdict, VerdictLog};
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// The data and the limits that `train eval` and `train audit` judge it against.
#[derive(clap::Args, Debug, Clone)]
pub struct JudgedData {
    /// Mocap data: a file, or a directory read recursively.
    #[arg(long, value_name = "PATH")]
    pub data: PathBuf,
    /// The limits: a folder of .jlim files, or a set shipped in this binary (`paper`,
    /// `robust`, or `h36m/paper`, …) [default: the shipped set that fits the data's skeleton,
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
    /// with a progress bar of `message`.
    ///
    /// # Errors
    /// If the data or the limits cannot be read, or the limits do not fit the data.
    pub fn scan(&self, message: &str) -> Result<Scan> {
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
        let result = scan(&files, self.format, &bound, &bar);
        bar.finish_and_clear();
        let files = result?;
        if files.iter().all(|f| f.verdicts.is_empty()) {
            bail!("{}: no frames to judge in {} file(s)", self.data.display(), files.len());
        }
        Ok(Scan { limits, set, bound, frame_rate: first.frame_rate(), files })
    }
}

/// The verdicts on every frame of one file, per bound joint.
#[derive(Clone, Debug)]
pub struct FileScan {
    /// The file.
    pub path: PathBuf,
    /// One entry per frame.
    pub verdicts: VerdictLog,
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
        self.files.iter().map(|f| f.verdicts.len() as u64).sum()
    }
}

/// Judges every frame of `files` with `bound`, files in parallel, results in file order.
///
/// # Errors
/// If a file cannot be read (naming the file and the line) or its skeleton is not the one
/// the limits are bound to.
pub fn scan(
    files: &[PathBuf],
    format: Option<Format>,
    bound: &BoundLimits,
    progress: &ProgressBar,
) -> Result<Vec<FileScan>> {
    let specs: Vec<_> = bound.joints().iter().map(|j| j.model().spec().clone()).collect();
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
            let mut verdicts = VerdictLog::new(bound.len());
            while reader.next_frame(&mut frame)? {
                bound.judge_into(&frame.rotations, Judge::Discriminator, &mut verdict);
                verdicts.push(&verdict);
            }
            progress.inc(std::fs::metadata(path).map_or(0, |m| m.len()));
            Ok(FileScan { path: path.clone(), verdicts })
        })
        .collect()
}
