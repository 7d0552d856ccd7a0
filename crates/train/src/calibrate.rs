//! `train maps --limits calibrated`: calibrated limits of every limited joint of a data set.
//!
//! The files are grouped into folds — by subject (the folder holding each file) or by take
//! (each file; five folds, files dealt round-robin in path order) — and each fold's frames
//! enter, per joint, only as voxel counts ([`VoxelCounts`]), read in parallel and merged
//! exactly, so memory does not grow with the frames. Each joint is then calibrated by
//! leave-one-fold-out cross-validation ([`joint_limits::calibrate`]): the blur and the level
//! that accept the coverage asked of an unseen fold at the smallest volume. Only the data read
//! takes part, so a subject kept out of `--subjects` stays unseen.

use crate::data::{UnitsDoubts, first_file, open_matching};
use anyhow::{Context, Result, bail};
use indicatif::ProgressBar;
use joint_limits::{
    Calibration, CalibrationOptions, CandidateFigures, Format, JointModel, JointSpec, MotionSamples, SubjectCounts,
    VoxelCounts, calibrate, shown,
};
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// What a fold of the cross-validation holds out.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Folds {
    /// One subject: the folder that holds the files (`S1`, `S5`, … for Human3.6M).
    #[default]
    Subjects,
    /// Takes (files), dealt into [`TAKE_FOLDS`] folds: for data sets not filed by subject.
    Takes,
}

impl std::fmt::Display for Folds {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Subjects => "subjects",
            Self::Takes => "takes",
        })
    }
}

impl std::str::FromStr for Folds {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "subjects" => Ok(Self::Subjects),
            "takes" => Ok(Self::Takes),
            _ => Err(format!("'{s}': expected subjects or takes")),
        }
    }
}

/// Folds of takes: files are dealt into this many, round-robin in path order.
pub const TAKE_FOLDS: usize = 5;

/// The folds of `files`: `(name, files)` in name order.
#[must_use]
pub fn folds(files: &[PathBuf], by: Folds) -> Vec<(String, Vec<PathBuf>)> {
    match by {
        Folds::Subjects => {
            let of: Vec<Option<String>> = files.iter().map(|f| crate::data::subject_of(f)).collect();
            crate::data::subjects(files)
                .into_iter()
                .map(|s| {
                    let group =
                        files.iter().zip(&of).filter(|(_, o)| o.as_ref() == Some(&s)).map(|(f, _)| f.clone()).collect();
                    (s, group)
                })
                .collect()
        }
        Folds::Takes => (0..TAKE_FOLDS.min(files.len()))
            .map(|k| (format!("takes{}", k + 1), files.iter().skip(k).step_by(TAKE_FOLDS).cloned().collect()))
            .collect(),
    }
}

/// Calibrated limits of a data set: per joint the calibration, with what was read.
pub struct CalibratedBuild {
    /// The format of the first file.
    pub format: Format,
    /// The limited joints, one per calibration.
    pub specs: Vec<JointSpec>,
    /// One calibration per joint of [`Self::specs`].
    pub calibrations: Vec<Calibration>,
    /// Frames read.
    pub frames: u64,
    /// Per joint of [`Self::specs`], the frames whose rotation decomposes (all of them for
    /// finite data): the samples its calibration counted.
    pub samples: Vec<u64>,
    /// The files whose rotations look as if written in another unit
    /// ([`UnitsDoubts::note`]), for the command to say.
    pub units_note: Option<String>,
}

/// A warning for the folds of `fold_frames` with fewer frames than `1 / (1 − coverage)`: their
/// held-out acceptance moves in steps too coarse to tell `coverage` from 1, yet the mean over
/// folds counts each as much as any other. `None` when every fold is large enough.
#[must_use]
pub fn thin_folds(fold_frames: &[(String, u64)], coverage: f64) -> Option<String> {
    // A fold of n frames can accept (n − 1)/n of them, the largest share short of all.
    let enough = |n: u64| n > 0 && (n - 1) as f64 / n as f64 >= coverage;
    let thin: Vec<&(String, u64)> = fold_frames.iter().filter(|(_, n)| !enough(*n)).collect();
    if thin.is_empty() {
        return None;
    }
    // The fewest frames that suffice, by bisection: `enough` only turns true as n grows, and
    // 2⁵³ frames suffice for any coverage below 1 ((2⁵³ − 1)/2⁵³ is the largest f64 below 1).
    let (mut lo, mut needed) = (0u64, 1u64 << 53);
    while needed - lo > 1 {
        let mid = lo + (needed - lo) / 2;
        if enough(mid) { needed = mid } else { lo = mid }
    }
    let named: Vec<String> =
        thin.iter().map(|(name, n)| format!("{} ({n} frame{})", shown(name), if *n == 1 { "" } else { "s" })).collect();
    let mut warning = format!(
        "warning: fold(s) {} hold fewer than the {needed} frames a held-out share of {coverage:?} needs",
        named.join(", ")
    );
    if let Some((largest, most)) = fold_frames.iter().filter(|(_, n)| enough(*n)).max_by_key(|(_, n)| *n) {
        write!(warning, ", yet the mean over folds counts each as much as {} ({most} frames)", shown(largest))
            .expect("writing to a String");
    }
    warning.push_str("; give them more frames, or leave them out of the data");
    Some(warning)
}

/// The frames read from `files` (one fold) and, per joint of `specs`, their voxel counts, read
/// in parallel; each file's doubt about its rotation unit goes to `doubts`.
fn fold_counts(
    files: &[PathBuf],
    format: Option<Format>,
    first: &Path,
    specs: &[JointSpec],
    doubts: &UnitsDoubts,
    progress: &ProgressBar,
) -> Result<(u64, Vec<VoxelCounts>)> {
    let empty = || (0, vec![VoxelCounts::new(); specs.len()]);
    files
        .par_iter()
        .map(|path| -> Result<(u64, Vec<VoxelCounts>)> {
            let (reader, decomposition) = open_matching(path, format, first, specs)?;
            let mut samples = MotionSamples::new(reader, &decomposition);
            let (mut frames, mut counts) = empty();
            while let Some(frame) = samples.next_frame()? {
                frames += 1;
                for (st, c) in frame.iter().zip(counts.iter_mut()) {
                    if let Some(st) = st {
                        c.add(*st);
                    }
                }
            }
            doubts.add(path, samples.units_doubt());
            progress.inc(std::fs::metadata(path).map_or(0, |m| m.len()));
            Ok((frames, counts))
        })
        .try_reduce(empty, |(n, mut a), (m, b)| {
            a.iter_mut().zip(&b).for_each(|(x, y)| x.merge(y));
            Ok((n + m, a))
        })
}

/// Reads `files`, groups them into folds `by`, and calibrates every limited joint for
/// `options` by leave-one-fold-out, joints in parallel on the current pool. The result does
/// not depend on the thread count. `progress` counts the bytes read and is cleared once they
/// are; a bar of joints follows it, and a warning on stderr names folds too small for the
/// coverage ([`thin_folds`]).
///
/// # Errors
/// If a file cannot be read (naming the file and the line), the skeletons differ, there are
/// fewer than two folds, or a fold holds no frame.
pub fn build_calibrated(
    files: &[PathBuf],
    format: Option<Format>,
    by: Folds,
    options: &CalibrationOptions,
    progress: &ProgressBar,
) -> Result<CalibratedBuild> {
    let (first, first_format, specs) = first_file(files, format)?;
    let groups = folds(files, by);
    if groups.len() < 2 {
        let instead = match by {
            Folds::Subjects => "pass more subjects, or --folds takes to hold out takes instead",
            Folds::Takes => "pass more takes",
        };
        bail!(
            "calibrated limits are cross-validated over folds of {by}, and the data holds {} ({}); {instead}",
            groups.len(),
            groups.iter().map(|g| shown(&g.0).to_string()).collect::<Vec<_>>().join(", ")
        );
    }
    let (mut frames, mut per_fold, mut fold_frames) = (0, Vec::with_capacity(groups.len()), Vec::new());
    let doubts = UnitsDoubts::default();
    for (name, group) in &groups {
        let (read, counts) = fold_counts(group, format, first, &specs, &doubts, progress)?;
        if read == 0 {
            bail!("fold {name}: no frames in its {} file(s); every fold needs frames to be held out", group.len());
        }
        frames += read;
        per_fold.push(counts);
        fold_frames.push((name.clone(), read));
    }
    let samples = (0..specs.len()).map(|j| per_fold.iter().map(|c| c[j].samples()).sum()).collect();
    // The reading is done: the cross-validation, a few seconds a joint with long blur lists,
    // gets a bar of its own (hidden if the caller's is).
    progress.finish_and_clear();
    if let Some(warning) = thin_folds(&fold_frames, options.coverage) {
        crate::note!("{warning}");
    }
    let bar = if progress.is_hidden() {
        ProgressBar::hidden()
    } else {
        crate::progress::bar(specs.len() as u64, "joints", "calibrating")
    };
    let calibrations = (0..specs.len())
        .into_par_iter()
        .map(|j| {
            let subjects: Vec<SubjectCounts> = groups
                .iter()
                .zip(&per_fold)
                .map(|((name, _), c)| SubjectCounts { name: name.clone(), counts: c[j].clone() })
                .collect();
            let c = calibrate(&subjects, options).with_context(|| format!("{}: calibration", specs[j].name()));
            bar.inc(1);
            c
        })
        .collect::<Result<Vec<_>>>()?;
    bar.finish_and_clear();
    Ok(CalibratedBuild { format: first_format, specs, calibrations, frames, samples, units_note: doubts.note(files) })
}

/// The calibration of each calibrated model, one line each: the chosen blur and level, the
/// cross-validated acceptance and volume, the final volume; empty if no model is calibrated.
#[must_use]
pub fn table(models: &[JointModel]) -> String {
    let calibrated: Vec<(&JointModel, &Calibration)> =
        models.iter().filter_map(|m| Some((m, m.map().source().calibration()?))).collect();
    let Some((_, first)) = calibrated.first() else { return String::new() };
    let folds: Vec<&str> = first.folds.iter().map(|f| f.held_out.as_str()).collect();
    let w = crate::maps::joint_column(models);
    let mut t = format!(
        "calibrated limits (leave one of {} out: {}):\n{:<w$} {:>8} {:>8} {:>9} {:>10} {:>10} {:>9} {:>9}\n",
        folds.len(),
        folds.join(", "),
        "joint",
        "swing σ°",
        "twist σ°",
        "mass p",
        "CV accept",
        "CV min",
        "CV vol %",
        "volume %"
    );
    for (m, c) in calibrated {
        let (mean, min, vol) = c
            .chosen_candidate()
            .map_or((f64::NAN, f64::NAN, f64::NAN), |k| (k.mean_acceptance, k.min_acceptance, k.mean_so3_volume));
        writeln!(
            t,
            "{:<w$} {:>8} {:>8} {:>9.6} {:>9}% {:>9}% {:>9.2} {:>9.2}{}",
            m.joint(),
            c.params.swing_sigma_deg,
            c.params.twist_sigma_deg,
            c.params.mass_fraction,
            crate::eval::accepted_percent(mean),
            crate::eval::accepted_percent(min),
            100.0 * vol,
            100.0 * c.region.so3_volume(c.chosen),
            if c.coverage_reached { "" } else { "  (coverage not reached)" }
        )
        .expect("writing to a String");
    }
    t.push_str(
        "CV accept / CV min: mean and lowest share of a held-out fold's frames its fold's limits accept;\n\
         CV vol: those limits' share of SO(3); volume: the final limits' (from every fold)\n",
    );
    for (m, c) in models.iter().filter_map(|m| Some((m, m.map().source().calibration()?))) {
        for edge in blur_edges(c) {
            writeln!(t, "{}: {edge}", m.joint()).expect("writing to a String");
        }
    }
    t
}

/// Where a chosen blur is the smallest or largest of its list (of several): the best may lie
/// beyond it, so the list wants extending that way. One sentence per such blur. None where the
/// chosen blur does not beat the next one inwards (the other axis's blur the same,
/// [`CandidateFigures::beats`]): the choice is then the first of a tie (a joint that never
/// moves ties every blur), not a trend.
#[must_use]
pub fn blur_edges(c: &Calibration) -> Vec<String> {
    let (s, t) = (c.params.swing_sigma_deg, c.params.twist_sigma_deg);
    let Some(chosen) = c.candidates.iter().find(|k| (k.swing_sigma_deg, k.twist_sigma_deg) == (s, t)) else {
        return Vec::new();
    };
    // (axis, option, chosen blur, the blur along the axis, the blur across it)
    type Blur = fn(&CandidateFigures) -> f32;
    let axes: [(&str, &str, f32, Blur, Blur); 2] = [
        ("swing", "--swing-sigmas", s, |k| k.swing_sigma_deg, |k| k.twist_sigma_deg),
        ("twist", "--twist-sigmas", t, |k| k.twist_sigma_deg, |k| k.swing_sigma_deg),
    ];
    axes.into_iter()
        .filter_map(|(axis, option, value, along, across)| {
            let line: Vec<&CandidateFigures> = c.candidates.iter().filter(|k| across(k) == across(chosen)).collect();
            let (low, high) =
                line.iter().fold((f32::INFINITY, f32::NEG_INFINITY), |(l, h), k| (l.min(along(k)), h.max(along(k))));
            // A blur of 0 (none) cannot be extended downwards.
            let (way, beyond, inward) = if low == high {
                return None;
            } else if value == low && value > 0.0 {
                let next = line.iter().filter(|k| along(k) > value).min_by(|a, b| along(a).total_cmp(&along(b)));
                ("smallest", "smaller", next)
            } else if value == high {
                let next = line.iter().filter(|k| along(k) < value).max_by(|a, b| along(a).total_cmp(&along(b)));
                ("largest", "larger", next)
            } else {
                return None;
            };
            if inward.is_some_and(|k| !chosen.beats(k, c.params.coverage)) {
                return None;
            }
            Some(format!("the chosen {axis} blur, {value}°, is the {way} tried; add {beyond} ones to {option}"))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A shipped calibration with its candidates' blurs set to `swing` × `twist` and the chosen
    /// blurs to `chosen`.
    fn calibration(swing: &[f32], twist: &[f32], chosen: [f32; 2]) -> Calibration {
        let set = "h36m/calibrated".parse::<joint_limits::shipped::LimitsArg>().unwrap().load().unwrap();
        let mut c = set.get("Neck").unwrap().map().source().calibration().unwrap().clone();
        let template = c.candidates[0];
        // Volumes that differ from blur to blur, as on a joint that moves: smallest for the
        // smallest swing blur and the largest twist blur.
        c.candidates = swing
            .iter()
            .flat_map(|&s| twist.iter().map(move |&t| (s, t)))
            .map(|(s, t)| CandidateFigures {
                swing_sigma_deg: s,
                twist_sigma_deg: t,
                mean_so3_volume: 0.01 * f64::from(s) - 0.001 * f64::from(t),
                mean_acceptance: 1.0,
                ..template
            })
            .collect();
        [c.params.swing_sigma_deg, c.params.twist_sigma_deg] = chosen;
        c
    }

    #[test]
    fn folds_too_small_for_the_coverage_are_named() {
        let folds = |n: &[u64]| n.iter().enumerate().map(|(k, &n)| (format!("S{k}"), n)).collect::<Vec<_>>();
        assert_eq!(thin_folds(&folds(&[100, 3969, 100]), 0.99), None);
        assert_eq!(
            thin_folds(&folds(&[1, 3969, 99]), 0.99).unwrap(),
            "warning: fold(s) S0 (1 frame), S2 (99 frames) hold fewer than the 100 frames a held-out share of 0.99 needs, yet the mean over folds counts each as much as S1 (3969 frames); give them more frames, or leave them out of the data"
        );
        assert!(thin_folds(&folds(&[999, 5000]), 0.999).unwrap().contains("S0 (999 frames)"));
        // Coverages whose 1/(1 − coverage) rounds above the whole number it stands for.
        for (coverage, needed) in [(0.8, 5), (0.9, 10), (0.95, 20), (0.9995, 2000)] {
            assert_eq!(thin_folds(&folds(&[needed, 50_000]), coverage), None, "{coverage}");
            let w = thin_folds(&folds(&[needed - 1, 50_000]), coverage).unwrap();
            assert!(w.contains(&format!("fewer than the {needed} frames a held-out share of {coverage}")), "{w}");
        }
        // Coverages next to 1, where (n − 1)/n rounds alike for long runs of n: no stepping
        // through them.
        for coverage in [0.999_999_999_999_99, 1.0 - f64::EPSILON / 2.0] {
            let w = thin_folds(&folds(&[3969, 5000]), coverage).unwrap();
            let needed: u64 = w.split("fewer than the ").nth(1).unwrap().split(' ').next().unwrap().parse().unwrap();
            assert!((needed - 2) as f64 / ((needed - 1) as f64) < coverage, "{w}");
            assert!((needed - 1) as f64 / needed as f64 >= coverage, "{w}");
        }
        // Every fold too small: no comparison with one of them.
        assert_eq!(
            thin_folds(&folds(&[7, 3]), 0.99).unwrap(),
            "warning: fold(s) S0 (7 frames), S1 (3 frames) hold fewer than the 100 frames a held-out share of 0.99 needs; give them more frames, or leave them out of the data"
        );
    }

    #[test]
    fn a_blur_at_the_end_of_its_list_says_which_way_to_extend_it() {
        assert!(blur_edges(&calibration(&[2.0, 4.0, 6.0], &[4.0, 8.0, 12.0], [4.0, 8.0])).is_empty());
        assert_eq!(
            blur_edges(&calibration(&[2.0, 4.0, 6.0], &[4.0, 8.0, 12.0], [2.0, 12.0])),
            [
                "the chosen swing blur, 2°, is the smallest tried; add smaller ones to --swing-sigmas",
                "the chosen twist blur, 12°, is the largest tried; add larger ones to --twist-sigmas"
            ]
        );
        // A list of one is the user's choice, and no blur is below 0.
        assert!(blur_edges(&calibration(&[4.0], &[0.0, 4.0], [4.0, 0.0])).is_empty());
        // A tie with the next blur inwards (a joint that never moves) is no trend.
        let mut c = calibration(&[2.0, 4.0, 6.0], &[4.0, 8.0, 12.0], [2.0, 12.0]);
        for k in &mut c.candidates {
            k.mean_so3_volume = 0.0;
        }
        assert!(blur_edges(&c).is_empty());
        for k in c.candidates.iter_mut().filter(|k| k.twist_sigma_deg == 8.0) {
            k.mean_so3_volume = 0.5;
        }
        assert_eq!(
            blur_edges(&c),
            ["the chosen twist blur, 12°, is the largest tried; add larger ones to --twist-sigmas"]
        );
        // Where no blur reaches the coverage, equal acceptances tie whatever the volumes.
        let mut c = calibration(&[2.0, 4.0, 6.0], &[4.0, 8.0, 12.0], [2.0, 12.0]);
        for k in &mut c.candidates {
            k.mean_acceptance = 0.5;
        }
        assert!(blur_edges(&c).is_empty());
    }
}
