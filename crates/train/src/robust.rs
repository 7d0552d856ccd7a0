//! Choosing the robust mode's parameters by leave-one-subject-out (LOSO) cross-validation.
//!
//! For each limited joint and each candidate [`RobustParams`] of [`candidates`], maps are built
//! from all subjects but one and scored on the frames of the one left out: the fraction of its
//! frames accepted, and the map's SO(3) volume relative to the paper's map of the same
//! subjects. The chosen parameters are the candidate of smallest mean volume ratio whose mean
//! acceptance reaches the target; where none does, the candidate of highest mean acceptance.
//! Only the data the maps are built from takes part, so a subject held out for evaluation
//! (S8 in the README's protocol) stays unseen.

use crate::data::open_matching;
use anyhow::{Result, bail};
use indicatif::ProgressBar;
use joint_limits::{
    Format, Grid, JointSpec, LookupMap, LookupMapBuilder, MotionReader, MotionSamples, PooledMoments, RobustParams,
    SwingTwist,
};
use rayon::prelude::*;
use std::path::PathBuf;

/// Pooling widths tried, in bins.
pub const SIGMAS: [f32; 4] = [2.0, 3.0, 4.0, 6.0];
/// Pooled-count thresholds tried, in samples.
pub const DENSITIES: [f32; 4] = [1.0, 4.0, 16.0, 64.0];
/// Interval half-widths tried, in pooled standard deviations.
pub const KS: [f32; 6] = [2.0, 2.5, 3.0, 3.5, 4.0, 5.0];

/// Every candidate, pooling width slowest.
#[must_use]
pub fn candidates() -> Vec<RobustParams> {
    SIGMAS
        .iter()
        .flat_map(|&sigma_bins| {
            DENSITIES
                .iter()
                .flat_map(move |&min_density| KS.iter().map(move |&k| RobustParams { sigma_bins, min_density, k }))
        })
        .collect()
}

/// Parameters used when there are too few subjects to cross-validate: the choice most joints
/// made in the README's H36M measurement.
pub const DEFAULT_PARAMS: RobustParams = RobustParams { sigma_bins: 6.0, min_density: 1.0, k: 4.0 };

/// The rotations of one subject's frames, per limited joint.
#[derive(Clone, Debug)]
pub struct SubjectSamples {
    /// The subject (folder name).
    pub name: String,
    /// One list of samples per limited joint.
    pub joints: Vec<Vec<SwingTwist>>,
}

/// Reads the frames of `files` (one subject) into per-joint samples, files in parallel and
/// concatenated in file order; every file must hold the limited joints `specs` of `first`.
///
/// # Errors
/// The first failing file's error, naming the file and the line.
pub fn read_samples(
    name: &str,
    files: &[PathBuf],
    format: Option<Format>,
    first: &std::path::Path,
    specs: &[JointSpec],
    progress: &ProgressBar,
) -> Result<SubjectSamples> {
    let per_file: Vec<Result<Vec<Vec<SwingTwist>>>> = files
        .par_iter()
        .map(|path| {
            let (reader, decomposition) = open_matching(path, format, first, specs)?;
            let mut samples = MotionSamples::new(reader, &decomposition);
            let mut out = vec![Vec::new(); specs.len()];
            while let Some(frame) = samples.next_frame()? {
                for (st, joint) in frame.iter().zip(out.iter_mut()) {
                    joint.extend(*st);
                }
            }
            progress.inc(std::fs::metadata(path).map_or(0, |m| m.len()));
            Ok(out)
        })
        .collect();
    let mut all = vec![Vec::new(); specs.len()];
    for file in per_file {
        for (a, b) in all.iter_mut().zip(file?) {
            a.extend(b);
        }
    }
    Ok(SubjectSamples { name: name.to_owned(), joints: all })
}

/// The chosen parameters of one joint and their cross-validated figures.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Choice {
    /// The joint.
    pub joint: String,
    /// The parameters chosen.
    pub params: RobustParams,
    /// Mean fraction of the held-out subject's frames accepted.
    pub loso_accept: f64,
    /// Mean SO(3) volume relative to the paper's map of the same subjects.
    pub loso_volume_ratio: f64,
    /// Whether the mean acceptance reached the target.
    pub met_target: bool,
}

/// The fraction of `samples` a map accepts.
fn accepted(map: &LookupMap, samples: &[SwingTwist]) -> f64 {
    if samples.is_empty() {
        return 1.0;
    }
    samples.iter().filter(|&&st| map.is_valid(st)).count() as f64 / samples.len() as f64
}

/// Chooses each joint's parameters by LOSO over `subjects` (at least two), aiming at a mean
/// acceptance of `target` (0–1). Joints in parallel; the result does not depend on the thread
/// count.
///
/// # Errors
/// If fewer than two subjects are given.
pub fn choose(subjects: &[SubjectSamples], joints: &[JointSpec], grid: Grid, target: f64) -> Result<Vec<Choice>> {
    if subjects.len() < 2 {
        bail!("choosing robust parameters needs at least two subjects to leave one out; found {}", subjects.len());
    }
    let cands = candidates();
    Ok(joints
        .par_iter()
        .enumerate()
        .map(|(j, joint)| {
            // (accept, volume ratio) summed over folds, per candidate.
            let mut sums = vec![(0.0f64, 0.0f64); cands.len()];
            for held in 0..subjects.len() {
                let mut builder = LookupMapBuilder::new(grid);
                for (s, subject) in subjects.iter().enumerate() {
                    if s != held {
                        subject.joints[j].iter().for_each(|&st| builder.add(st));
                    }
                }
                let paper_volume = builder.build().so3_volume().max(1e-12);
                let raw = builder.raw_bins();
                let test = &subjects[held].joints[j];
                for (c, chunk) in cands.chunks(DENSITIES.len() * KS.len()).enumerate() {
                    let pooled = PooledMoments::new(grid, &raw, SIGMAS[c]);
                    for (i, p) in chunk.iter().enumerate() {
                        let map = builder.build_robust_pooled(&pooled, p.min_density, p.k);
                        let e = &mut sums[c * chunk.len() + i];
                        e.0 += accepted(&map, test);
                        e.1 += map.so3_volume() / paper_volume;
                    }
                }
            }
            let folds = subjects.len() as f64;
            let mean: Vec<(f64, f64)> = sums.iter().map(|&(a, v)| (a / folds, v / folds)).collect();
            let met =
                (0..cands.len()).filter(|&i| mean[i].0 >= target).min_by(|&a, &b| mean[a].1.total_cmp(&mean[b].1));
            let best = met.unwrap_or_else(|| {
                (0..cands.len())
                    .max_by(|&a, &b| mean[a].0.total_cmp(&mean[b].0).then(mean[b].1.total_cmp(&mean[a].1)))
                    .expect("candidates")
            });
            Choice {
                joint: joint.name().to_owned(),
                params: cands[best],
                loso_accept: mean[best].0,
                loso_volume_ratio: mean[best].1,
                met_target: met.is_some(),
            }
        })
        .collect())
}

/// The chosen parameters and their cross-validated figures, one line per joint.
#[must_use]
pub fn choices_table(choices: &[Choice]) -> String {
    let mut t = String::from("robust parameters (leave-one-subject-out over the subjects read):\n");
    t += &format!(
        "{:<14} {:>7} {:>8} {:>5} {:>12} {:>13}\n",
        "joint", "sigma", "density", "k", "held-out %", "volume ratio"
    );
    for c in choices {
        t += &format!(
            "{:<14} {:>7} {:>8} {:>5} {:>12.2} {:>13.2}{}\n",
            c.joint,
            c.params.sigma_bins,
            c.params.min_density,
            c.params.k,
            100.0 * c.loso_accept,
            c.loso_volume_ratio,
            if c.met_target { "" } else { "  (target not reached)" }
        );
    }
    t
}

/// Robust maps of a data set: the chosen parameters per joint and the maps built with them.
pub struct RobustBuild {
    /// The skeleton of the data.
    pub skeleton: joint_limits::Skeleton,
    /// The limited joints, one per map.
    pub specs: Vec<JointSpec>,
    /// One builder per joint, over every frame of every subject.
    pub builders: Vec<LookupMapBuilder>,
    /// The parameters and cross-validated figures per joint.
    pub choices: Vec<Choice>,
    /// The subjects, in the order read.
    pub subjects: Vec<String>,
    /// Frames read.
    pub frames: u64,
}

impl RobustBuild {
    /// The robust map of joint `j`.
    #[must_use]
    pub fn map(&self, j: usize) -> LookupMap {
        self.builders[j].build_robust(self.choices[j].params)
    }
}

/// Reads `files`, groups them by subject (the folder holding each file), chooses each
/// joint's parameters by LOSO over the subjects aiming at `target` acceptance, and returns
/// the builders over all subjects with the choices. With a single subject the
/// [`DEFAULT_PARAMS`] are used and no cross-validation is done.
///
/// Holds every frame's rotations of the limited joints in memory (12 bytes per joint and
/// frame: about 52 MB for the whole shared H36M set), since LOSO scores individual frames.
///
/// # Errors
/// If a file cannot be read (naming the file and the line) or the files' skeletons differ.
pub fn build_robust(
    files: &[PathBuf],
    format: Option<Format>,
    grid: Grid,
    target: f64,
    progress: &ProgressBar,
) -> Result<RobustBuild> {
    let Some(first) = files.first() else { bail!("no mocap files to read") };
    let skeleton = MotionReader::open(first, format)?.skeleton().clone();
    let specs = crate::data::limited_specs(&skeleton);
    let names = crate::data::subjects(files);
    let mut subjects = Vec::with_capacity(names.len());
    for name in &names {
        let group: Vec<PathBuf> = files
            .iter()
            .filter(|f| f.parent().and_then(|p| p.file_name()).is_some_and(|n| n.to_string_lossy() == *name))
            .cloned()
            .collect();
        subjects.push(read_samples(name, &group, format, first, &specs, progress)?);
    }
    let choices = if subjects.len() >= 2 {
        choose(&subjects, &specs, grid, target)?
    } else {
        specs
            .iter()
            .map(|j| Choice {
                joint: j.name().to_owned(),
                params: DEFAULT_PARAMS,
                loso_accept: f64::NAN,
                loso_volume_ratio: f64::NAN,
                met_target: false,
            })
            .collect()
    };
    let builders = (0..specs.len())
        .map(|j| {
            let mut b = LookupMapBuilder::new(grid);
            subjects.iter().flat_map(|s| &s.joints[j]).for_each(|&st| b.add(st));
            b
        })
        .collect();
    let frames = subjects.iter().map(|s| s.joints.first().map_or(0, Vec::len) as u64).sum();
    if frames == 0 {
        bail!("{}: no frames in {} file(s); limits need at least one frame of motion", first.display(), files.len());
    }
    Ok(RobustBuild { skeleton, specs, builders, choices, subjects: names, frames })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::limited_specs;
    use joint_limits::Skeleton;
    use joint_limits::sampling::rng;
    use rand::RngExt;

    /// Subjects whose twist ranges are offset from one another, as real people's are.
    fn subjects() -> Vec<SubjectSamples> {
        (0..3)
            .map(|s| {
                let mut rng = rng(s);
                let offset = 0.15 * s as f32;
                let samples = (0..20_000)
                    .map(|_| {
                        SwingTwist::new(
                            rng.random_range(-0.5..0.5) + offset,
                            rng.random_range(-0.4..0.4),
                            rng.random_range(-0.3..0.3) - offset,
                        )
                    })
                    .collect();
                SubjectSamples { name: format!("S{s}"), joints: vec![samples] }
            })
            .collect()
    }

    #[test]
    fn choice_generalises_better_than_the_paper_map() {
        let subjects = subjects();
        let joints = limited_specs(&Skeleton::h36m())[..1].to_vec();
        let choice = &choose(&subjects, &joints, Grid::PAPER, 0.99).unwrap()[0];
        // Paper map of S0 and S1 on S2, against the chosen robust map.
        let mut b = LookupMapBuilder::new(Grid::PAPER);
        subjects[..2].iter().flat_map(|s| &s.joints[0]).for_each(|&st| b.add(st));
        let paper = accepted(&b.build(), &subjects[2].joints[0]);
        let robust = accepted(&b.build_robust(choice.params), &subjects[2].joints[0]);
        assert!(robust > paper + 0.1, "robust {robust} vs paper {paper}");
        assert!(choice.loso_volume_ratio > 1.0);
        assert_eq!(choose(&subjects, &joints, Grid::PAPER, 0.99).unwrap()[0], *choice, "deterministic");
        assert!(choose(&subjects[..1], &joints, Grid::PAPER, 0.99).is_err());
    }
}
