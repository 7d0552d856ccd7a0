//! Judging every frame of a data set against a set of learned limits, for `train eval` and
//! `train audit`.

use crate::data::{COMPOSITION, limited_joints};
use anyhow::{Context, Result, bail};
use indicatif::ProgressBar;
use joint_limits::limit_set::LimitSet;
use joint_limits::{Format, Frame, JointModel, MotionReader, Skeleton, SwingTwist};
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// The data and the limits that `train eval` and `train audit` judge it against.
#[derive(clap::Args, Debug, Clone)]
pub struct JudgedData {
    /// Mocap data: a file, or a directory read recursively.
    #[arg(long)]
    pub data: PathBuf,
    /// The limits: a folder of .jlim files, or `paper` / `robust` for the shipped H36M limits
    /// (`paper` by default: the robust mode misses its volume target, see the README).
    #[arg(long, default_value = "paper")]
    pub limits: String,
    /// Force the format of every file (h36m, cmu-expmap, bvh, asf-amc) instead of detecting it.
    #[arg(long)]
    pub format: Option<Format>,
}

impl JudgedData {
    /// `data` and `limits` as given, detecting formats.
    #[must_use]
    pub fn new(data: &Path, limits: &Path) -> Self {
        Self { data: data.to_owned(), limits: limits.to_string_lossy().into_owned(), format: None }
    }

    /// Loads the limits.
    ///
    /// # Errors
    /// As [`load_limits`].
    pub fn load_limits(&self) -> Result<LimitSet> {
        load_limits(&self.limits)
    }

    /// Judges every frame of the data with `set`, with a progress bar of `message`.
    ///
    /// # Errors
    /// As [`scan`], and if the data cannot be found.
    pub fn scan(&self, set: &LimitSet, message: &str) -> Result<Scan> {
        let files = crate::data::find_files(&self.data)?;
        let bytes = files.iter().map(|f| std::fs::metadata(f).map_or(0, |m| m.len())).sum();
        let bar = crate::progress::bar(bytes, "bytes", message);
        let result = scan(&files, self.format, set, &bar);
        bar.finish_and_clear();
        result
    }
}

/// The folder of the shipped limits of a mode (`paper`, `robust`) for Human3.6M.
#[must_use]
pub fn shipped_limits(mode: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/h36m").join(mode)
}

/// Loads `--limits`: a folder of `.jlim` files, or the name of a shipped mode.
///
/// # Errors
/// If the folder cannot be loaded; the message names it and what to do.
pub fn load_limits(limits: &str) -> Result<LimitSet> {
    let dir = if Path::new(limits).is_dir() { PathBuf::from(limits) } else { shipped_limits(limits) };
    if !dir.is_dir() {
        bail!("--limits {limits}: neither a folder of .jlim files nor a shipped mode (paper, robust) under {}", shipped_limits("").display());
    }
    LimitSet::load(&dir).map_err(anyhow::Error::msg)
}

/// A limited joint of the data paired with its learned model.
pub struct Judged<'a> {
    /// Index in the data's skeleton.
    pub index: usize,
    /// The model learned for it.
    pub model: &'a JointModel,
}

/// Pairs the data skeleton's limited joints with the models of `set`, by name, checking that
/// each model was learned in the same joint frame.
///
/// # Errors
/// If a limited joint has no model or its model's frame differs from the data's.
pub fn pair<'a>(skeleton: &Skeleton, set: &'a LimitSet) -> Result<Vec<Judged<'a>>> {
    let joints = limited_joints(skeleton);
    joints
        .iter()
        .map(|j| {
            let model = set.get(&j.name).with_context(|| {
                format!("{}: no model of joint '{}' in this limits folder; the data and the limits come from different skeletons", set.dir().display(), j.name)
            })?;
            if !model.frame.align.abs_diff_eq(j.frame.align, 1e-3) || model.composition != COMPOSITION {
                bail!("{}: the model of '{}' was learned in another joint frame than this data's skeleton uses", set.dir().display(), j.name);
            }
            Ok(Judged { index: j.index, model })
        })
        .collect()
}

/// The verdicts on one frame: bit `k` set where joint `k` of the pairing is outside.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FrameVerdict {
    /// Joints outside the look-up map (Eq. 6).
    pub map_invalid: u64,
    /// Joints the discriminator judges invalid (0 without discriminators).
    pub net_invalid: u64,
    /// The smallest discriminator probability over the joints (1 without discriminators).
    pub min_probability: f32,
}

/// The verdicts on every frame of one file.
#[derive(Clone, Debug)]
pub struct FileScan {
    /// The file.
    pub path: PathBuf,
    /// One verdict per frame, in order.
    pub frames: Vec<FrameVerdict>,
}

/// The verdicts on every frame of a data set.
#[derive(Clone, Debug)]
pub struct Scan {
    /// The data's skeleton.
    pub skeleton: Skeleton,
    /// Frames per second of the first file.
    pub frame_rate: f32,
    /// One scan per file, in file order.
    pub files: Vec<FileScan>,
}

/// Judges every frame of `files` with `set`, files in parallel, results in file order.
///
/// # Errors
/// If a file cannot be read (naming the file and the line), its skeleton differs from the
/// first file's, or the limits do not cover its joints.
pub fn scan(files: &[PathBuf], format: Option<Format>, set: &LimitSet, progress: &ProgressBar) -> Result<Scan> {
    let Some(first) = files.first() else { bail!("no mocap files to read") };
    let reader = MotionReader::open(first, format)?;
    let (skeleton, frame_rate) = (reader.skeleton().clone(), reader.frame_rate());
    let judged = pair(&skeleton, set)?;
    if judged.len() > 64 {
        bail!("{} limited joints; at most 64 are supported", judged.len());
    }
    let scans = files
        .par_iter()
        .map(|path| {
            let mut reader = MotionReader::open(path, format)?;
            if *reader.skeleton() != skeleton {
                bail!("{}: its skeleton differs from that of {}; scan one data set at a time", path.display(), first.display());
            }
            let mut frame = Frame::default();
            let mut frames = Vec::new();
            while reader.next_frame(&mut frame)? {
                let mut v = FrameVerdict { min_probability: 1.0, ..FrameVerdict::default() };
                for (k, j) in judged.iter().enumerate() {
                    let Ok(st) = SwingTwist::from_quat_in_frame(frame.rotations[j.index], j.model.frame, j.model.composition) else {
                        v.map_invalid |= 1 << k;
                        v.net_invalid |= 1 << k;
                        v.min_probability = 0.0;
                        continue;
                    };
                    if !j.model.map.is_valid(st) {
                        v.map_invalid |= 1 << k;
                    }
                    if let Some(d) = &j.model.discriminator {
                        let p = d.probability(st);
                        if p < 0.5 {
                            v.net_invalid |= 1 << k;
                        }
                        v.min_probability = v.min_probability.min(p);
                    }
                }
                frames.push(v);
            }
            progress.inc(std::fs::metadata(path).map_or(0, |m| m.len()));
            Ok(FileScan { path: path.clone(), frames })
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(Scan { skeleton, frame_rate, files: scans })
}

/// The names of the paired joints of `skeleton` for `set`, in bit order of [`FrameVerdict`].
#[must_use]
pub fn joint_names(skeleton: &Skeleton) -> Vec<String> {
    limited_joints(skeleton).into_iter().map(|j| j.name).collect()
}
