//! Calibrated limits: per joint, the smallest region of rotation space expected to accept a
//! chosen coverage of an *unseen* person's frames, every choice made by leave-one-subject-out
//! (LOSO) cross-validation.
//!
//! # Method
//! - **Voxels.** `(s1, s2, tau)` (intrinsic swing-twist maps in the joint's frame, radians) is
//!   cut into [`BIN_DEG`]° cubes: `s1` and `s2` over `[−π, π)` (values outside are clamped to
//!   the edge bins), `tau` over `[−π, π)`, periodic. Voxel `(i1, i2, it)` has index
//!   `(i2 · 180 + i1) · 180 + it`. The bins are the look-up map's, in `f32` as it computes
//!   them, so that the region and its map judge every rotation alike (but a twist exactly on
//!   the upper end of a run, which the map's closed interval holds): `i1` and `i2` are
//!   [`Grid::CALIBRATED`]'s swing bins, `it = ⌊(tau + π) · 180 / 2π⌋` in `f32`, and the map's
//!   twist intervals end on the `f32` edges of those bins. The size is fixed: at the blurs the
//!   calibration tries (σ of 2° and more) 1.5°, 3° and 4° voxels give cross-validated volumes
//!   within a few per cent of 2°'s, and none of the four sizes is the smallest on most joints.
//! - **Data.** Each subject enters only as its [`VoxelCounts`] (frames per voxel). Counts are
//!   sums, so they merge exactly ([`VoxelCounts::merge`]) and nothing else about the frames is
//!   kept.
//! - **Density.** The pooled counts of the training subjects are blurred with a Gaussian of
//!   `swing_sigma_deg` along `s1` and `s2` and `twist_sigma_deg` along `tau` (periodic),
//!   truncated at 3σ and normalised, then divided by each voxel's Haar measure: the density per
//!   unit of SO(3) volume. In intrinsic swing-twist coordinates the Haar measure is
//!   `sin θ / θ · ds1 ds2 · dτ / 2π` over `4π` with `θ = |(s1, s2)| < π` (zero beyond).
//! - **Region.** For a mass fraction `p`, the region is the set of voxels of highest density
//!   holding a fraction `p` of the blurred mass: for a given mass, the smallest-volume set.
//!   Densities are ranked in classes of relative width 2⁻¹⁰ (about 0.1 %) and the voxels of
//!   one class enter together: the ranking is deterministic, whatever the order of summation,
//!   and the set is the smallest to within that class width.
//! - **Calibration.** For each candidate `(swing σ, twist σ)` and each fold (one subject held
//!   out, the others pooled), the held-out subject's acceptance and the region's volume are
//!   known as functions of `p`. `p` is the smallest value at which the *mean* held-out
//!   acceptance over the folds reaches the coverage (the expected acceptance of an unseen
//!   person). The candidate of smallest mean fold volume at its `p` wins; if no candidate
//!   reaches the coverage even at `p = 1`, the one of highest mean acceptance. The region is
//!   then built from all subjects with the chosen `(σ, p)`.
//!
//! # Representation
//! A [`CalibratedRegion`] keeps, per 2° swing bin of its bounding box, a short sorted list of
//! twist intervals (runs of accepted voxels along `tau`, split at ±π), found through a dense
//! per-bin offset table: a query is two index computations and a scan of a few intervals.

use crate::bins::Grid;
use crate::swing_twist::{SwingTwist, swing_haar_area};
use std::f64::consts::PI;
use std::fmt;

/// Edge of a voxel along each of `s1`, `s2` and `tau`, degrees: [`Grid::CALIBRATED`]'s bins.
pub const BIN_DEG: f32 = Grid::CALIBRATED.bin_deg();
/// Voxels along each axis (360° / [`BIN_DEG`]).
pub const BINS: usize = Grid::CALIBRATED.bins() as usize;
// Twist runs are stored as bytes, their ends in `[0, BINS]`.
const _: () = assert!(BINS <= u8::MAX as usize);
/// Levels a [`CalibratedRegion`] holds at most (its level tags are bytes).
pub const MAX_LEVELS: usize = u8::MAX as usize;

/// Default swing blurs tried by [`calibrate`], degrees.
pub const DEFAULT_SWING_SIGMAS_DEG: [f32; 4] = [2.0, 4.0, 6.0, 8.0];
/// Default twist blurs tried by [`calibrate`], degrees.
pub const DEFAULT_TWIST_SIGMAS_DEG: [f32; 4] = [4.0, 6.0, 8.0, 12.0];
/// Coverages whose regions [`calibrate`] keeps besides the one aimed for, by default.
pub const DEFAULT_LEVELS: [f64; 7] = [0.9, 0.95, 0.97, 0.98, 0.995, 0.998, 0.999];

/// Pending voxel indices a [`VoxelCounts`] buffers before folding them into its sorted cells.
const PENDING: usize = 1 << 16;
/// Density classes per binade of the density (relative class width 2⁻¹⁰).
const CLASS_SHIFT: u32 = 13;

/// Bins per radian.
const PER_RADIAN: f32 = BINS as f32 / std::f32::consts::TAU;

/// The voxel bin of one swing coordinate, [`Grid::CALIBRATED`]'s: clamped to `[0, BINS)`.
#[inline]
fn swing_bin(s: f32) -> usize {
    Grid::CALIBRATED.axis_bin(s) as usize
}

/// Where `tau` lies along the twist bins: bin `⌊x⌋` for `x` in `[0, BINS)`.
#[inline]
fn twist_position(tau: f32) -> f32 {
    (tau + std::f32::consts::PI) * PER_RADIAN
}

/// Twist bin `t`'s lower edge, for `t` in `[0, BINS]`: the least `f32` at or above `−π` whose
/// [`twist_position`] reaches `t`, `−π + t · 2°` to within 2 ulps of `π` (for `t = BINS`, `π`
/// itself, which [`twist_bin`] wraps to bin 0). They are the ends of the look-up map's twist
/// intervals ([`CalibratedRegion::intervals`]), so that the map's comparisons and the region's
/// bins place every twist alike.
fn twist_edge(t: usize) -> f32 {
    static EDGES: std::sync::OnceLock<Vec<f32>> = std::sync::OnceLock::new();
    let edges = EDGES.get_or_init(|| {
        (0..=BINS)
            .map(|t| {
                let reaches = |x: f32| twist_position(x) >= t as f32;
                // Bisection from 10⁻⁵ either side of the edge, far beyond the product's rounding.
                let e = (-PI + t as f64 * f64::from(BIN_DEG).to_radians()) as f32;
                let (mut lo, mut hi) = (e - 1e-5, e + 1e-5);
                loop {
                    let mid = lo + (hi - lo) / 2.0;
                    if mid == lo || mid == hi {
                        break hi;
                    }
                    if reaches(mid) { hi = mid } else { lo = mid }
                }
            })
            .collect()
    });
    edges[t]
}

/// The twist bin of `tau`, periodic: `tau` and `tau ± 2π` share a bin.
#[inline]
fn twist_bin(tau: f32) -> usize {
    let x = twist_position(tau);
    if (0.0..BINS as f32).contains(&x) {
        x as usize
    } else {
        // Outside [−π, π) (or NaN, which goes to bin 0): wrap.
        (x.floor() as i64).rem_euclid(BINS as i64) as usize
    }
}

/// The voxel index of a rotation (see the module documentation).
#[must_use]
#[inline]
pub fn voxel_index(st: SwingTwist) -> u32 {
    ((swing_bin(st.s2) * BINS + swing_bin(st.s1)) * BINS + twist_bin(st.tau)) as u32
}

/// The Haar measure of swing cell `(i1, i2)` of the calibrated limits' 2° voxel grid (`s1` bin `i1`,
/// `s2` bin `i2`, each over `[−π, π)`) as a fraction of the whole swing disk (`4π`):
/// `sin θ / θ` integrated at 8×8 midpoints, zero where `θ ≥ π`. A voxel of the cell holds
/// 1/180 of it: the twist is uniform.
#[must_use]
pub fn swing_cell_measure(i1: usize, i2: usize) -> f64 {
    let bin = f64::from(BIN_DEG).to_radians();
    let (c1, c2) = (-PI + i1 as f64 * bin, -PI + i2 as f64 * bin);
    swing_haar_area(c1, c2, bin, bin, 8) / (4.0 * PI)
}

/// [`swing_cell_measure`] of every swing cell, index `i2 · 180 + i1`, computed once.
fn cell_measures() -> &'static [f64] {
    static TABLE: std::sync::OnceLock<Vec<f64>> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| (0..BINS * BINS).map(|c| swing_cell_measure(c % BINS, c / BINS)).collect())
}

/// Frames per voxel of one subject (or of several, merged): the only form in which data
/// enter the calibration.
///
/// Cells are kept sorted by voxel index, with new samples buffered and folded in batches, so
/// memory is bounded by the distinct voxels visited, not by the frames added.
#[derive(Clone, Debug, Default)]
pub struct VoxelCounts {
    /// `(voxel index, frames)`, sorted by index, no zero counts.
    cells: Vec<(u32, u32)>,
    /// Voxel indices added but not yet folded into `cells`.
    pending: Vec<u32>,
    samples: u64,
}

impl PartialEq for VoxelCounts {
    fn eq(&self, other: &Self) -> bool {
        self.samples == other.samples && self.cells() == other.cells()
    }
}

impl VoxelCounts {
    /// No frames.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Counts of `samples`.
    #[must_use]
    pub fn from_samples(samples: impl IntoIterator<Item = SwingTwist>) -> Self {
        let mut c = Self::new();
        for st in samples {
            c.add(st);
        }
        c.flush();
        c.pending = Vec::new();
        c
    }

    /// Adds one frame's rotation (intrinsic swing-twist maps in the joint's frame, radians).
    pub fn add(&mut self, st: SwingTwist) {
        self.pending.push(voxel_index(st));
        self.samples += 1;
        if self.pending.len() >= PENDING {
            self.flush();
        }
    }

    /// Adds the counts of `other`: the result is the counts of both sets of frames, whatever
    /// the order of adding and merging.
    pub fn merge(&mut self, other: &Self) {
        let mut theirs = other.clone();
        theirs.flush();
        self.flush();
        self.cells = merge_cells(&self.cells, &theirs.cells);
        self.samples += other.samples;
        // A merged total is rarely added to again: give back the batch buffer.
        self.pending = Vec::new();
    }

    /// Frames added.
    #[must_use]
    pub fn samples(&self) -> u64 {
        self.samples
    }

    /// `(voxel index, frames)` of every visited voxel, sorted by index.
    #[must_use]
    pub fn cells(&self) -> Vec<(u32, u32)> {
        let mut c = self.clone();
        c.flush();
        c.cells
    }

    fn flush(&mut self) {
        if self.pending.is_empty() {
            return;
        }
        self.pending.sort_unstable();
        let mut batch: Vec<(u32, u32)> = Vec::new();
        for &i in &self.pending {
            match batch.last_mut() {
                Some((j, n)) if *j == i => *n += 1,
                _ => batch.push((i, 1)),
            }
        }
        self.pending.clear();
        self.cells = merge_cells(&self.cells, &batch);
    }
}

/// Sum of two sorted cell lists.
fn merge_cells(a: &[(u32, u32)], b: &[(u32, u32)]) -> Vec<(u32, u32)> {
    let mut out = Vec::with_capacity(a.len() + b.len());
    let (mut i, mut j) = (0, 0);
    while i < a.len() && j < b.len() {
        match a[i].0.cmp(&b[j].0) {
            std::cmp::Ordering::Less => {
                out.push(a[i]);
                i += 1;
            }
            std::cmp::Ordering::Greater => {
                out.push(b[j]);
                j += 1;
            }
            std::cmp::Ordering::Equal => {
                out.push((a[i].0, a[i].1 + b[j].1));
                i += 1;
                j += 1;
            }
        }
    }
    out.extend_from_slice(&a[i..]);
    out.extend_from_slice(&b[j..]);
    out
}

/// One subject's counts, named for the per-fold figures.
#[derive(Clone, Debug, PartialEq)]
pub struct SubjectCounts {
    /// The subject's name (e.g. its folder, `S1`).
    pub name: String,
    /// Its frames per voxel.
    pub counts: VoxelCounts,
}

/// What the calibration tries and aims for.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CalibrationOptions {
    /// Expected fraction of an unseen person's frames to accept, in `(0, 1)`.
    pub coverage: f64,
    /// Further coverages whose regions are kept too, with the blur chosen for `coverage`
    /// (nested level sets of one density: the acceptance–volume trade-off), each in `(0, 1)`.
    pub levels: Vec<f64>,
    /// Swing blurs tried (σ along `s1` and `s2`), degrees, each in `[0, 30]`.
    pub swing_sigmas_deg: Vec<f32>,
    /// Twist blurs tried (σ along `tau`), degrees, each in `[0, 30]`.
    pub twist_sigmas_deg: Vec<f32>,
}

impl Default for CalibrationOptions {
    fn default() -> Self {
        Self {
            coverage: 0.99,
            levels: DEFAULT_LEVELS.to_vec(),
            swing_sigmas_deg: DEFAULT_SWING_SIGMAS_DEG.to_vec(),
            twist_sigmas_deg: DEFAULT_TWIST_SIGMAS_DEG.to_vec(),
        }
    }
}

/// Why a calibration could not run.
#[derive(Clone, Debug, PartialEq)]
pub enum CalibrationError {
    /// Fewer than two subjects: nothing to hold out.
    TooFewSubjects(usize),
    /// The named subject has no frames.
    EmptySubject(String),
    /// The coverage is not in `(0, 1)`.
    Coverage(f64),
    /// A further level's coverage is not in `(0, 1)`.
    Level(f64),
    /// More than [`MAX_LEVELS`] distinct coverages (the aimed one and the further levels).
    TooManyLevels(usize),
    /// No swing or no twist blur to try.
    NoSigmas,
    /// A blur outside `[0, 30]` degrees (the value given).
    Sigma(f32),
}

impl fmt::Display for CalibrationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::TooFewSubjects(n) => {
                write!(f, "{n} subject(s): leave-one-subject-out calibration needs at least 2")
            }
            Self::EmptySubject(s) => write!(f, "subject {s} has no frames"),
            Self::Coverage(c) => write!(f, "coverage {c} is not in (0, 1): a fraction, such as 0.99 for 99 %"),
            Self::Level(c) => write!(f, "level coverage {c} is not in (0, 1)"),
            Self::TooManyLevels(n) => write!(f, "{n} coverages to keep; a region holds at most {MAX_LEVELS}"),
            Self::NoSigmas => write!(f, "no swing or no twist blur to try: give at least one of each"),
            Self::Sigma(s) => write!(f, "blur {s}° is not in [0, 30] degrees"),
        }
    }
}

impl std::error::Error for CalibrationError {}

/// The parameters a region was built with.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CalibratedParams {
    /// The coverage aimed for, `(0, 1)`.
    pub coverage: f64,
    /// Blur along `s1` and `s2`, degrees.
    pub swing_sigma_deg: f32,
    /// Blur along `tau`, degrees.
    pub twist_sigma_deg: f32,
    /// The level, `(0, 1]`: the region is the densest voxels, in whole classes of densities
    /// within about 0.1 % of each other, until they hold at least this fraction of the blurred
    /// mass.
    pub mass_fraction: f64,
}

/// One fold's figures at the chosen parameters.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FoldFigures {
    /// The subject held out.
    pub held_out: String,
    /// Fraction of the held-out subject's frames the fold's region accepts, `[0, 1]`.
    pub acceptance: f64,
    /// The fold's region's fraction of SO(3), `[0, 1]`.
    pub so3_volume: f64,
    /// The smallest mass fraction at which this fold alone reaches the coverage (1 if none).
    pub mass_fraction_for_coverage: f64,
}

/// One candidate's LOSO figures at its calibrated mass fraction.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CandidateFigures {
    /// Blur along `s1` and `s2`, degrees.
    pub swing_sigma_deg: f32,
    /// Blur along `tau`, degrees.
    pub twist_sigma_deg: f32,
    /// Its calibrated mass fraction.
    pub mass_fraction: f64,
    /// Mean held-out acceptance over the folds, `[0, 1]`.
    pub mean_acceptance: f64,
    /// Lowest held-out acceptance over the folds, `[0, 1]`.
    pub min_acceptance: f64,
    /// Mean fold region volume, fraction of SO(3).
    pub mean_so3_volume: f64,
}

impl CandidateFigures {
    /// Whether these figures beat `other`'s for `coverage`, as the calibration chooses its blur:
    /// reaching the coverage first, then the smaller mean volume; among candidates that do not
    /// reach it, the higher mean acceptance. A tie beats nothing (the earlier candidate stays).
    #[must_use]
    pub fn beats(&self, other: &Self, coverage: f64) -> bool {
        match (self.mean_acceptance >= coverage, other.mean_acceptance >= coverage) {
            (true, false) => true,
            (false, true) => false,
            (true, true) => self.mean_so3_volume < other.mean_so3_volume,
            (false, false) => self.mean_acceptance > other.mean_acceptance,
        }
    }
}

/// The leave-one-subject-out figures of one kept level (coverage) at the chosen blur.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LevelFigures {
    /// The coverage aimed for at this level.
    pub coverage: f64,
    /// The mass fraction calibrated for it.
    pub mass_fraction: f64,
    /// Mean held-out acceptance over the folds, `[0, 1]`.
    pub mean_acceptance: f64,
    /// Mean fold region volume, fraction of SO(3).
    pub mean_so3_volume: f64,
}

/// The result of [`calibrate`]: the region and how it was chosen.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Calibration {
    /// The region built from all subjects with [`Self::params`], with every kept level:
    /// level `k` is the region of `levels[k].coverage`.
    pub region: CalibratedRegion,
    /// The kept levels, by increasing coverage; one of them is [`Self::params`]' coverage.
    pub levels: Vec<LevelFigures>,
    /// The index in [`Self::levels`] of the coverage aimed for.
    pub chosen: usize,
    /// The centre of a voxel of highest density of the final density (the first, in voxel
    /// index order, of its densest 2⁻¹⁰ class): the data's most typical rotation.
    pub mode: SwingTwist,
    /// The chosen parameters.
    pub params: CalibratedParams,
    /// Per fold, at the chosen parameters; at most [`MAX_LIST_ENTRIES`](crate::MAX_LIST_ENTRIES)
    /// are saved.
    #[serde(with = "crate::model_file::bounded_list")]
    pub folds: Vec<FoldFigures>,
    /// Every candidate tried, in the order tried (swing σ slowest).
    pub candidates: Vec<CandidateFigures>,
    /// Whether the chosen candidate's mean held-out acceptance reaches the coverage.
    pub coverage_reached: bool,
}

/// `Err(why(x))` for the first `x` of `items` that is not `ok`.
fn first_refused<T>(items: &[T], ok: impl Fn(&T) -> bool, why: impl Fn(&T) -> String) -> Result<(), String> {
    items.iter().find(|x| !ok(x)).map_or(Ok(()), |x| Err(why(x)))
}

impl Calibration {
    /// Whether the stored figures are ones [`calibrate`] could have made: the mode a rotation
    /// of the voxel grid, parameters as [`calibrate`] takes them (the chosen level's coverage),
    /// and every fraction a number in `[0, 1]` (volumes within 10⁻⁶ of it); the text of the
    /// first that is not.
    pub(crate) fn check_figures(&self) -> Result<(), String> {
        let fraction = |x: f64| (0.0..=1.0).contains(&x);
        // Volumes are sums of per-cell quadratures, which add up to 1 only within 10⁻⁸.
        let volume = |x: f64| (0.0..=1.0 + 1e-6).contains(&x);
        let mass = |x: f64| x > 0.0 && x <= 1.0;
        let blurs = |swing: f32, twist: f32| check_sigma(swing).is_ok() && check_sigma(twist).is_ok();
        let m = self.mode;
        if ![m.s1, m.s2, m.tau].iter().all(|&v| (-PI..=PI).contains(&f64::from(v))) {
            return Err(format!("calibrated mode {m:?} is not a rotation of the voxel grid (each value in [-π, π])"));
        }
        let p = &self.params;
        let chosen = self.levels.get(self.chosen).map(|l| l.coverage);
        if check_coverage(p.coverage).is_err()
            || chosen != Some(p.coverage)
            || !blurs(p.swing_sigma_deg, p.twist_sigma_deg)
            || !mass(p.mass_fraction)
        {
            return Err(format!(
                "calibrated parameters {p:?}: expected a coverage in (0, 1), the chosen level's, blurs in [0, 30]° and a mass fraction in (0, 1]"
            ));
        }
        let level = |l: &LevelFigures| {
            check_coverage(l.coverage).is_ok()
                && mass(l.mass_fraction)
                && fraction(l.mean_acceptance)
                && volume(l.mean_so3_volume)
        };
        first_refused(&self.levels, level, |l| {
            format!(
                "calibrated level {l:?}: expected a coverage in (0, 1), a mass fraction in (0, 1] and fractions in [0, 1]"
            )
        })?;
        let fold =
            |f: &FoldFigures| fraction(f.acceptance) && volume(f.so3_volume) && mass(f.mass_fraction_for_coverage);
        first_refused(&self.folds, fold, |f| {
            format!(
                "calibration fold {}: acceptance {}, volume {}, mass fraction {}; expected fractions in [0, 1] and a mass fraction in (0, 1]",
                crate::echo::echo(f.held_out.as_bytes()),
                f.acceptance,
                f.so3_volume,
                f.mass_fraction_for_coverage
            )
        })?;
        let candidate = |k: &CandidateFigures| {
            blurs(k.swing_sigma_deg, k.twist_sigma_deg)
                && mass(k.mass_fraction)
                && fraction(k.mean_acceptance)
                && fraction(k.min_acceptance)
                && volume(k.mean_so3_volume)
        };
        first_refused(&self.candidates, candidate, |k| {
            format!(
                "calibration candidate {k:?}: expected blurs in [0, 30]°, a mass fraction in (0, 1] and fractions in [0, 1]"
            )
        })
    }

    /// The figures of the candidate [`Self::params`] were chosen from (their blurs are copied
    /// from it, so they compare equal); `None` only for a calibration assembled by hand.
    #[must_use]
    pub fn chosen_candidate(&self) -> Option<&CandidateFigures> {
        let p = &self.params;
        self.candidates
            .iter()
            .find(|k| k.swing_sigma_deg == p.swing_sigma_deg && k.twist_sigma_deg == p.twist_sigma_deg)
    }
}

/// Blurred, Haar-normalised density of some counts over the bounding box of their swing bins
/// grown by the blur's reach.
struct Density {
    /// Swing box `[x0, x0 + w) × [y0, y0 + h)` in swing bins.
    x0: usize,
    y0: usize,
    w: usize,
    h: usize,
    /// Blurred frames per voxel, layout `[y][x][t]`.
    mass: Vec<f32>,
    /// Haar measure of each swing cell of the box, fraction of SO(3) per voxel
    /// (the swing cell's measure / [`BINS`]).
    voxel_volume: Vec<f64>,
    /// `1 / voxel_volume`, 0 where the volume is 0.
    inverse_volume: Vec<f64>,
}

/// Normalised Gaussian of `sigma_bins`, truncated at 3σ (`[1]` for no blur).
fn kernel(sigma_bins: f64) -> Vec<f32> {
    if sigma_bins <= 0.0 {
        return vec![1.0];
    }
    let r = (3.0 * sigma_bins).ceil() as usize;
    let k: Vec<f64> = (0..=2 * r)
        .map(|i| {
            let d = i as f64 - r as f64;
            (-d * d / (2.0 * sigma_bins * sigma_bins)).exp()
        })
        .collect();
    let s: f64 = k.iter().sum();
    k.iter().map(|v| (v / s) as f32).collect()
}

/// Counts placed in a dense swing box and blurred along `tau`: the part of a [`Density`]
/// shared by every swing blur.
struct TwistBlurred {
    x0: usize,
    y0: usize,
    w: usize,
    h: usize,
    /// Layout `[y][x][t]`.
    mass: Vec<f32>,
}

impl TwistBlurred {
    /// `cells` in their swing bounding box grown by `reach` bins, blurred along `tau`, in
    /// `buffer` (reused: repeated large allocations fragment the heap of a long calibration).
    fn new(cells: &[(u32, u32)], twist_sigma_deg: f32, reach: usize, mut buffer: Vec<f32>) -> Self {
        let (mut a1, mut b1, mut a2, mut b2) = (BINS, 0, BINS, 0);
        for &(i, _) in cells {
            let sw = i as usize / BINS;
            let (x, y) = (sw % BINS, sw / BINS);
            (a1, b1, a2, b2) = (a1.min(x), b1.max(x), a2.min(y), b2.max(y));
        }
        buffer.clear();
        if cells.is_empty() {
            return Self { x0: 0, y0: 0, w: 0, h: 0, mass: buffer };
        }
        let (x0, y0) = (a1.saturating_sub(reach), a2.saturating_sub(reach));
        let (w, h) = ((b1 + reach).min(BINS - 1) - x0 + 1, (b2 + reach).min(BINS - 1) - y0 + 1);
        let mut mass = buffer;
        mass.resize(w * h * BINS, 0.0);
        for &(i, n) in cells {
            let (t, sw) = (i as usize % BINS, i as usize / BINS);
            let (x, y) = (sw % BINS - x0, sw / BINS - y0);
            mass[(y * w + x) * BINS + t] += n as f32;
        }
        blur_twist(&mut mass, &kernel(f64::from(twist_sigma_deg / BIN_DEG)));
        Self { x0, y0, w, h, mass }
    }
}

/// The reach in bins of a swing blur of `sigma_deg` degrees.
fn reach(sigma_deg: f32) -> usize {
    kernel(f64::from(sigma_deg / BIN_DEG)).len() / 2
}

impl Density {
    /// The density of `cells`, in `scratch`'s buffers.
    fn new(cells: &[(u32, u32)], swing_sigma_deg: f32, twist_sigma_deg: f32, scratch: &mut Scratch) -> Self {
        let buffer = std::mem::take(&mut scratch.twist);
        let t = TwistBlurred::new(cells, twist_sigma_deg, reach(swing_sigma_deg), buffer);
        let density = Self::from_twist_blurred(&t, swing_sigma_deg, scratch);
        scratch.twist = t.mass;
        density
    }

    /// Blurs `t` along `s1` and `s2`, in `scratch`'s buffers; `t`'s box must reach at least as
    /// far as the blur. Give the density back with [`Scratch::recycle`].
    fn from_twist_blurred(t: &TwistBlurred, swing_sigma_deg: f32, scratch: &mut Scratch) -> Self {
        let (x0, y0, w, h) = (t.x0, t.y0, t.w, t.h);
        let kernel = kernel(f64::from(swing_sigma_deg / BIN_DEG));
        let mass = blur_swing(&t.mass, w, h, &kernel, std::mem::take(&mut scratch.out), &mut scratch.column);
        let table = cell_measures();
        let voxel_volume: Vec<f64> =
            (0..w * h).map(|b| table[(y0 + b / w) * BINS + x0 + b % w] / BINS as f64).collect();
        let inverse_volume = voxel_volume.iter().map(|&v| if v > 0.0 { 1.0 / v } else { 0.0 }).collect();
        Self { x0, y0, w, h, mass, voxel_volume, inverse_volume }
    }

    /// The density class of box voxel `k`: larger for a higher density per unit volume; 0 for
    /// none (no mass, or a cell outside the swing disk).
    #[inline]
    fn class(&self, k: usize) -> u32 {
        let (m, inv) = (self.mass[k], self.inverse_volume[k / BINS]);
        if m <= 0.0 || inv <= 0.0 {
            return 0;
        }
        // Positive floats order as their bits; dropping low mantissa bits groups densities
        // into classes of relative width 2⁻¹⁰. +1 keeps class 0 for "none".
        ((f64::from(m) * inv) as f32).to_bits().saturating_add(1 << CLASS_SHIFT) >> CLASS_SHIFT
    }

    /// The box voxel of a full voxel index, if inside the box.
    #[inline]
    fn box_index(&self, voxel: u32) -> Option<usize> {
        let (t, sw) = (voxel as usize % BINS, voxel as usize / BINS);
        let (x, y) = ((sw % BINS).wrapping_sub(self.x0), (sw / BINS).wrapping_sub(self.y0));
        (x < self.w && y < self.h).then(|| (y * self.w + x) * BINS + t)
    }

    /// Mass, volume and (optionally) held-out frames per density class, highest class first,
    /// cumulated.
    fn level_curve(&self, held_out: Option<&[(u32, u32)]>) -> LevelCurve {
        // Classes are recomputed rather than stored: a dense array of them would be as large as
        // the density itself.
        let (mut top, mut bottom) = (0, u32::MAX);
        for k in 0..self.mass.len() {
            let c = self.class(k);
            if c > 0 {
                (top, bottom) = (top.max(c), bottom.min(c));
            }
        }
        let len = if top == 0 { 0 } else { (top - bottom + 1) as usize };
        let mut mass = vec![0f64; len];
        let mut volume = vec![0f64; len];
        let mut held = vec![0u64; len];
        for k in 0..self.mass.len() {
            let c = self.class(k);
            if c > 0 {
                let slot = (top - c) as usize;
                mass[slot] += f64::from(self.mass[k]);
                volume[slot] += self.voxel_volume[k / BINS];
            }
        }
        let mut held_total = 0u64;
        if let Some(cells) = held_out {
            for &(i, n) in cells {
                held_total += u64::from(n);
                if let Some(k) = self.box_index(i) {
                    let c = self.class(k);
                    if c > 0 {
                        held[(top - c) as usize] += u64::from(n);
                    }
                }
            }
        }
        let total: f64 = mass.iter().sum();
        // Keep only the classes that hold voxels: the curve is flat across the others.
        let mut curve =
            LevelCurve { classes: Vec::new(), mass: Vec::new(), volume: Vec::new(), acceptance: Vec::new() };
        let (mut m, mut v, mut h) = (0.0, 0.0, 0u64);
        for slot in 0..len {
            if volume[slot] <= 0.0 {
                continue;
            }
            m += mass[slot];
            v += volume[slot];
            h += held[slot];
            curve.classes.push(top - slot as u32);
            curve.mass.push(m / total);
            curve.volume.push(v);
            curve.acceptance.push(if held_total > 0 { h as f64 / held_total as f64 } else { 0.0 });
        }
        curve
    }
}

/// Buffers reused across the densities of one calibration.
#[derive(Default)]
struct Scratch {
    twist: Vec<f32>,
    out: Vec<f32>,
    column: Vec<f32>,
}

impl Scratch {
    /// Takes back a density's buffer for the next one.
    fn recycle(&mut self, density: Density) {
        self.out = density.mass;
    }
}

/// Cumulative figures per density class, highest class first.
struct LevelCurve {
    /// The density classes that hold voxels, highest first.
    classes: Vec<u32>,
    /// Fraction of the blurred mass in this class and above.
    mass: Vec<f64>,
    /// SO(3) volume of this class and above.
    volume: Vec<f64>,
    /// Fraction of the held-out frames in this class and above.
    acceptance: Vec<f64>,
}

impl LevelCurve {
    /// The slot of the lowest class kept for mass fraction `p`: the first at which the
    /// cumulated mass reaches `p`.
    fn slot(&self, p: f64) -> usize {
        self.mass.partition_point(|&m| m < p).min(self.mass.len().saturating_sub(1))
    }

    /// `(acceptance, volume)` of the region at mass fraction `p`.
    fn at(&self, p: f64) -> (f64, f64) {
        if self.mass.is_empty() {
            return (0.0, 0.0);
        }
        let s = self.slot(p);
        (self.acceptance[s], self.volume[s])
    }

    /// The smallest mass fraction whose region accepts `coverage` of the held-out frames
    /// (1 if none does).
    fn mass_for(&self, coverage: f64) -> f64 {
        let s = self.acceptance.partition_point(|&a| a < coverage);
        if s < self.mass.len() { self.mass[s] } else { 1.0 }
    }
}

/// Blurs each `[t]` column periodically with `k`.
fn blur_twist(mass: &mut [f32], k: &[f32]) {
    if k.len() == 1 {
        return;
    }
    let r = k.len() / 2;
    // The column with `r` wrapped values on each side, so the convolution needs no modulo.
    let mut col = vec![0f32; BINS + 2 * r];
    for cell in mass.chunks_exact_mut(BINS) {
        if cell.iter().all(|&v| v == 0.0) {
            continue;
        }
        for (i, c) in col.iter_mut().enumerate() {
            *c = cell[(i + BINS * (r / BINS + 1) - r) % BINS];
        }
        for (t, out) in cell.iter_mut().enumerate() {
            *out = col[t..t + k.len()].iter().zip(k).map(|(&v, &kv)| v * kv).sum();
        }
    }
}

/// Blurs along x then y with `k`; the box is grown by the kernel's reach, so nothing is lost
/// at its edges except beyond the grid. The y pass runs in place, column by column, so the
/// peak memory is the input and one output.
fn blur_swing(mass: &[f32], w: usize, h: usize, k: &[f32], mut out: Vec<f32>, column: &mut Vec<f32>) -> Vec<f32> {
    out.clear();
    if k.len() == 1 {
        out.extend_from_slice(mass);
        return out;
    }
    let r = k.len() as isize / 2;
    out.resize(mass.len(), 0.0);
    for y in 0..h {
        for x in 0..w {
            let from = &mass[(y * w + x) * BINS..(y * w + x + 1) * BINS];
            if from.iter().all(|&v| v == 0.0) {
                continue;
            }
            for (j, &kv) in k.iter().enumerate() {
                let tx = x as isize + j as isize - r;
                if tx < 0 || tx >= w as isize {
                    continue;
                }
                let to = (y * w + tx as usize) * BINS;
                for (o, &v) in out[to..to + BINS].iter_mut().zip(from) {
                    *o += kv * v;
                }
            }
        }
    }
    column.clear();
    column.resize(h * BINS, 0.0);
    for x in 0..w {
        for y in 0..h {
            column[y * BINS..(y + 1) * BINS].copy_from_slice(&out[(y * w + x) * BINS..(y * w + x + 1) * BINS]);
        }
        if column.iter().all(|&v| v == 0.0) {
            continue;
        }
        for y in 0..h {
            let to = &mut out[(y * w + x) * BINS..(y * w + x + 1) * BINS];
            to.fill(0.0);
            for (j, &kv) in k.iter().enumerate() {
                let sy = y as isize + j as isize - r;
                if sy < 0 || sy >= h as isize {
                    continue;
                }
                let from = &column[sy as usize * BINS..(sy as usize + 1) * BINS];
                for (o, &v) in to.iter_mut().zip(from) {
                    *o += kv * v;
                }
            }
        }
    }
    out
}

/// The smallest mass fraction at which the mean acceptance over `curves` reaches `coverage`
/// (1 if it never does): bisection, the mean acceptance being non-decreasing in `p`.
fn mean_calibrated(curves: &[LevelCurve], coverage: f64) -> f64 {
    let mean = |p: f64| curves.iter().map(|c| c.at(p).0).sum::<f64>() / curves.len() as f64;
    if mean(1.0) < coverage {
        return 1.0;
    }
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..50 {
        let mid = 0.5 * (lo + hi);
        if mean(mid) >= coverage {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    hi
}

/// Checks a coverage for [`calibrate`]: a fraction in `(0, 1)`.
///
/// # Errors
/// [`CalibrationError::Coverage`] otherwise (NaN included).
pub fn check_coverage(c: f64) -> Result<(), CalibrationError> {
    if c > 0.0 && c < 1.0 { Ok(()) } else { Err(CalibrationError::Coverage(c)) }
}

/// Checks a blur for [`calibrate`]: `[0, 30]` degrees.
///
/// # Errors
/// [`CalibrationError::Sigma`] otherwise (NaN included).
pub fn check_sigma(s: f32) -> Result<(), CalibrationError> {
    if (0.0..=30.0).contains(&s) { Ok(()) } else { Err(CalibrationError::Sigma(s)) }
}

/// Chooses the blur and level by LOSO over `subjects` and builds the region from all of them
/// (see the module documentation). Deterministic: the result depends only on the subjects'
/// counts, their order and `options`.
///
/// # Errors
/// [`CalibrationError`] for fewer than two subjects, an empty subject, a coverage or a further
/// level outside `(0, 1)`, a missing or out-of-range blur, or more than [`MAX_LEVELS`]
/// distinct coverages.
pub fn calibrate(subjects: &[SubjectCounts], options: &CalibrationOptions) -> Result<Calibration, CalibrationError> {
    if subjects.len() < 2 {
        return Err(CalibrationError::TooFewSubjects(subjects.len()));
    }
    if let Some(s) = subjects.iter().find(|s| s.counts.samples() == 0) {
        return Err(CalibrationError::EmptySubject(s.name.clone()));
    }
    check_coverage(options.coverage)?;
    if options.swing_sigmas_deg.is_empty() || options.twist_sigmas_deg.is_empty() {
        return Err(CalibrationError::NoSigmas);
    }
    for &s in options.swing_sigmas_deg.iter().chain(&options.twist_sigmas_deg) {
        check_sigma(s)?;
    }
    if let Some(&c) = options.levels.iter().find(|&&c| check_coverage(c).is_err()) {
        return Err(CalibrationError::Level(c));
    }
    let mut coverages: Vec<f64> = options.levels.iter().copied().chain([options.coverage]).collect();
    coverages.sort_by(f64::total_cmp);
    coverages.dedup();
    if coverages.len() > MAX_LEVELS {
        return Err(CalibrationError::TooManyLevels(coverages.len()));
    }
    let cells: Vec<Vec<(u32, u32)>> = subjects.iter().map(|s| s.counts.cells()).collect();
    // The training counts of each fold: all subjects but one, summed.
    let training: Vec<Vec<(u32, u32)>> = (0..cells.len())
        .map(|h| cells.iter().enumerate().filter(|(i, _)| *i != h).fold(Vec::new(), |acc, (_, c)| merge_cells(&acc, c)))
        .collect();
    let widest = options.swing_sigmas_deg.iter().map(|&s| reach(s)).max().unwrap_or(0);
    // Per twist blur and fold, then per swing blur: the twist pass is shared, only one
    // fold's dense arrays are alive at a time, and one twist blur's curves
    // (`curves[iss][fold]`). `grid[iss][ist]` holds each candidate's figures.
    let (nss, nst) = (options.swing_sigmas_deg.len(), options.twist_sigmas_deg.len());
    let (mut twist_buffer, mut scratch) = (Vec::new(), Scratch::default());
    let mut grid: Vec<Vec<Option<Evaluated>>> = vec![vec![None; nst]; nss];
    for (ist, &st) in options.twist_sigmas_deg.iter().enumerate() {
        let mut curves: Vec<Vec<LevelCurve>> = (0..nss).map(|_| Vec::with_capacity(cells.len())).collect();
        for (train, held) in training.iter().zip(&cells) {
            let twisted = TwistBlurred::new(train, st, widest, std::mem::take(&mut twist_buffer));
            for (iss, &ss) in options.swing_sigmas_deg.iter().enumerate() {
                let density = Density::from_twist_blurred(&twisted, ss, &mut scratch);
                curves[iss].push(density.level_curve(Some(held)));
                scratch.recycle(density);
            }
            twist_buffer = twisted.mass;
        }
        for (iss, &ss) in options.swing_sigmas_deg.iter().enumerate() {
            grid[iss][ist] = Some(candidate(ss, st, &curves[iss], subjects, options.coverage));
        }
    }
    let mut best: Option<(usize, Vec<FoldFigures>)> = None;
    let mut candidates = Vec::with_capacity(nss * nst);
    for row in grid {
        for cell in row {
            let (figures, folds) = cell.expect("every candidate was evaluated");
            if best.as_ref().is_none_or(|(b, _)| figures.beats(&candidates[*b], options.coverage)) {
                best = Some((candidates.len(), folds));
            }
            candidates.push(figures);
        }
    }
    // The final region reuses the buffers: fresh large allocations after freeing these would
    // fragment the heap and raise the peak memory.
    scratch.twist = twist_buffer;
    let (b, folds) = best.expect("at least one candidate");
    let chosen = candidates[b];
    let (ss, st) = (chosen.swing_sigma_deg, chosen.twist_sigma_deg);
    // The chosen blur's fold curves again (only the figures were kept), for the other levels.
    let curves: Vec<LevelCurve> = training
        .iter()
        .zip(&cells)
        .map(|(train, held)| {
            let density = Density::new(train, ss, st, &mut scratch);
            let curve = density.level_curve(Some(held));
            scratch.recycle(density);
            curve
        })
        .collect();
    let levels: Vec<LevelFigures> = coverages
        .iter()
        .map(|&c| {
            let p = if c == options.coverage { chosen.mass_fraction } else { mean_calibrated(&curves, c) };
            let at: Vec<(f64, f64)> = curves.iter().map(|k| k.at(p)).collect();
            let n = at.len() as f64;
            LevelFigures {
                coverage: c,
                mass_fraction: p,
                mean_acceptance: at.iter().map(|a| a.0).sum::<f64>() / n,
                mean_so3_volume: at.iter().map(|a| a.1).sum::<f64>() / n,
            }
        })
        .collect();
    let level = coverages.iter().position(|&c| c == options.coverage).expect("the coverage is a level");
    let all = merge_cells(&training[0], &cells[0]);
    let params = CalibratedParams {
        coverage: options.coverage,
        swing_sigma_deg: ss,
        twist_sigma_deg: st,
        mass_fraction: chosen.mass_fraction,
    };
    let fractions: Vec<f64> = levels.iter().map(|l| l.mass_fraction).collect();
    let (region, mode) = CalibratedRegion::from_cells(&all, ss, st, &fractions, &mut scratch);
    Ok(Calibration {
        region,
        levels,
        chosen: level,
        mode,
        params,
        folds,
        candidates,
        coverage_reached: chosen.mean_acceptance >= options.coverage,
    })
}

/// A candidate's figures and its per-fold figures.
type Evaluated = (CandidateFigures, Vec<FoldFigures>);

/// One candidate's figures and per-fold figures at its calibrated mass fraction.
fn candidate(ss: f32, st: f32, curves: &[LevelCurve], subjects: &[SubjectCounts], coverage: f64) -> Evaluated {
    let p = mean_calibrated(curves, coverage);
    let at: Vec<(f64, f64)> = curves.iter().map(|c| c.at(p)).collect();
    let n = at.len() as f64;
    let figures = CandidateFigures {
        swing_sigma_deg: ss,
        twist_sigma_deg: st,
        mass_fraction: p,
        mean_acceptance: at.iter().map(|a| a.0).sum::<f64>() / n,
        min_acceptance: at.iter().map(|a| a.0).fold(1.0, f64::min),
        mean_so3_volume: at.iter().map(|a| a.1).sum::<f64>() / n,
    };
    let folds = subjects
        .iter()
        .zip(curves)
        .zip(&at)
        .map(|((s, c), &(acceptance, so3_volume))| FoldFigures {
            held_out: s.name.clone(),
            acceptance,
            so3_volume,
            mass_fraction_for_coverage: c.mass_for(coverage),
        })
        .collect();
    (figures, folds)
}

/// A calibrated region with its nested levels: per swing bin, sorted half-open runs `[lo, hi)`
/// of twist bins (see the module documentation for the voxel grid), each run tagged with the
/// lowest level it belongs to. Level `k`'s region is the runs tagged `k` or lower, so a level's
/// region holds every lower level's.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
#[serde(into = "RegionData")]
pub struct CalibratedRegion {
    /// Number of levels.
    levels: u8,
    /// Swing box `[x0, x0 + w) × [y0, y0 + h)` in swing bins.
    x0: u16,
    y0: u16,
    w: u16,
    h: u16,
    /// `offsets[b]..offsets[b + 1]` are the runs of box bin `b = y · w + x`.
    offsets: Vec<u32>,
    /// Runs `[lo, hi)` of twist bins, `0 ≤ lo < hi ≤ 180`, sorted and disjoint per bin.
    runs: Vec<[u8; 2]>,
    /// The lowest level of each run.
    run_levels: Vec<u8>,
}

/// The stored form of a [`CalibratedRegion`]: runs per box bin instead of offsets.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(rename = "CalibratedRegion")]
struct RegionData {
    levels: u8,
    x0: u16,
    y0: u16,
    w: u16,
    h: u16,
    /// Runs per box bin.
    runs_per_bin: Vec<u8>,
    /// `lo, hi, level` of every run, bin after bin.
    runs: Vec<u8>,
}

/// Why stored region data is not a region.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum RegionDataError {
    /// The swing box leaves the 180×180 grid.
    Box {
        /// First column.
        x0: u16,
        /// First row.
        y0: u16,
        /// Columns.
        w: u16,
        /// Rows.
        h: u16,
    },
    /// `runs_per_bin` has this many entries, not the box's `w · h`.
    BinCount(usize),
    /// The run list's length does not match the counts (number of values found, expected).
    RunCount(usize, usize),
    /// Box bin `bin`'s runs are not sorted, disjoint, non-empty runs within `[0, 180]` of a
    /// level below the region's number of levels.
    Run {
        /// The box bin, `y · w + x`.
        bin: usize,
    },
}

impl fmt::Display for RegionDataError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Box { x0, y0, w, h } => {
                write!(f, "swing box {w}×{h} at ({x0}, {y0}) leaves the {BINS}×{BINS} grid")
            }
            Self::BinCount(n) => write!(f, "{n} run counts, expected one per bin of the swing box"),
            Self::RunCount(n, e) => write!(f, "{n} run values, expected {e} (three per run)"),
            Self::Run { bin } => write!(
                f,
                "swing bin {bin} of the box: runs must be sorted, disjoint, non-empty, within [0, {BINS}], of a stored level"
            ),
        }
    }
}

impl std::error::Error for RegionDataError {}

impl<'de> serde::Deserialize<'de> for CalibratedRegion {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Self::try_from(RegionData::deserialize(d)?).map_err(crate::model_file::invalid)
    }
}

impl TryFrom<RegionData> for CalibratedRegion {
    type Error = RegionDataError;

    fn try_from(d: RegionData) -> Result<Self, Self::Error> {
        let (x0, y0, w, h) = (d.x0, d.y0, d.w, d.h);
        if usize::from(x0) + usize::from(w) > BINS || usize::from(y0) + usize::from(h) > BINS {
            return Err(RegionDataError::Box { x0, y0, w, h });
        }
        let bins = usize::from(w) * usize::from(h);
        if d.runs_per_bin.len() != bins {
            return Err(RegionDataError::BinCount(d.runs_per_bin.len()));
        }
        let expected: usize = d.runs_per_bin.iter().map(|&n| 3 * usize::from(n)).sum();
        if d.runs.len() != expected {
            return Err(RegionDataError::RunCount(d.runs.len(), expected));
        }
        let mut offsets = Vec::with_capacity(bins + 1);
        let mut runs = Vec::with_capacity(expected / 3);
        let mut run_levels = Vec::with_capacity(expected / 3);
        offsets.push(0);
        let mut values = d.runs.chunks_exact(3);
        for (bin, &n) in d.runs_per_bin.iter().enumerate() {
            let mut end = 0u8;
            for _ in 0..n {
                let r = values.next().expect("counted above");
                if r[0] < end || r[0] >= r[1] || usize::from(r[1]) > BINS || r[2] >= d.levels {
                    return Err(RegionDataError::Run { bin });
                }
                end = r[1];
                runs.push([r[0], r[1]]);
                run_levels.push(r[2]);
            }
            offsets.push(runs.len() as u32);
        }
        Ok(Self { levels: d.levels, x0, y0, w, h, offsets, runs, run_levels })
    }
}

impl From<CalibratedRegion> for RegionData {
    fn from(r: CalibratedRegion) -> Self {
        Self {
            levels: r.levels,
            x0: r.x0,
            y0: r.y0,
            w: r.w,
            h: r.h,
            runs_per_bin: r.offsets.windows(2).map(|o| (o[1] - o[0]) as u8).collect(),
            runs: r.runs.iter().zip(&r.run_levels).flat_map(|(run, &l)| [run[0], run[1], l]).collect(),
        }
    }
}

impl CalibratedRegion {
    /// The region of `counts` for given blurs (degrees) and mass fractions `p ∈ (0, 1]` of its
    /// levels (non-decreasing): per level, the voxels of highest density per unit Haar measure
    /// holding a fraction `p` of the blurred mass. Empty counts give the empty region.
    ///
    /// # Errors
    /// [`CalibrationError::TooManyLevels`] for more than [`MAX_LEVELS`] fractions.
    pub fn from_counts(
        counts: &VoxelCounts,
        swing_sigma_deg: f32,
        twist_sigma_deg: f32,
        fractions: &[f64],
    ) -> Result<Self, CalibrationError> {
        if fractions.len() > MAX_LEVELS {
            return Err(CalibrationError::TooManyLevels(fractions.len()));
        }
        Ok(Self::from_cells(&counts.cells(), swing_sigma_deg, twist_sigma_deg, fractions, &mut Scratch::default()).0)
    }

    /// The region and the centre of its densest voxel.
    fn from_cells(
        cells: &[(u32, u32)],
        swing_sigma_deg: f32,
        twist_sigma_deg: f32,
        fractions: &[f64],
        scratch: &mut Scratch,
    ) -> (Self, SwingTwist) {
        debug_assert!(fractions.len() <= MAX_LEVELS, "{} levels; a region holds at most {MAX_LEVELS}", fractions.len());
        let levels = fractions.len() as u8;
        let empty =
            Self { levels, x0: 0, y0: 0, w: 0, h: 0, offsets: vec![0], runs: Vec::new(), run_levels: Vec::new() };
        let density = Density::new(cells, swing_sigma_deg, twist_sigma_deg, scratch);
        let curve = density.level_curve(None);
        if curve.mass.is_empty() || fractions.is_empty() {
            scratch.recycle(density);
            return (empty, SwingTwist::IDENTITY);
        }
        // The lowest class of each level, non-increasing with the level.
        let lowest: Vec<u32> = fractions.iter().map(|&p| curve.classes[curve.slot(p)]).collect();
        let level_of = |c: u32| if c == 0 { None } else { lowest.iter().position(|&l| c >= l).map(|k| k as u8) };
        let (w, h) = (density.w, density.h);
        let mut offsets = Vec::with_capacity(w * h + 1);
        let mut runs: Vec<[u8; 2]> = Vec::new();
        let mut run_levels: Vec<u8> = Vec::new();
        let (mut top, mut densest) = (0u32, 0usize);
        offsets.push(0);
        for b in 0..w * h {
            let mut t = 0;
            while t < BINS {
                let c = density.class(b * BINS + t);
                if c > top {
                    (top, densest) = (c, b * BINS + t);
                }
                let Some(level) = level_of(c) else {
                    t += 1;
                    continue;
                };
                let lo = t;
                t += 1;
                while t < BINS {
                    let c = density.class(b * BINS + t);
                    if c > top {
                        (top, densest) = (c, b * BINS + t);
                    }
                    if level_of(c) != Some(level) {
                        break;
                    }
                    t += 1;
                }
                runs.push([lo as u8, t as u8]);
                run_levels.push(level);
            }
            offsets.push(runs.len() as u32);
        }
        let half = 0.5 * f64::from(BIN_DEG).to_radians();
        let cell = densest / BINS;
        let centre = |i: usize| (-PI + i as f64 * 2.0 * half + half) as f32;
        let mode =
            SwingTwist::new(centre(density.x0 + cell % w), centre(density.y0 + cell / w), centre(densest % BINS));
        let (x0, y0) = (density.x0 as u16, density.y0 as u16);
        scratch.recycle(density);
        let mut region = Self { levels, x0, y0, w: w as u16, h: h as u16, offsets, runs, run_levels };
        region.trim();
        (region, mode)
    }

    /// Shrinks the swing box to the bins that have runs.
    fn trim(&mut self) {
        let (w, h) = (usize::from(self.w), usize::from(self.h));
        let has = |x: usize, y: usize| self.offsets[y * w + x + 1] > self.offsets[y * w + x];
        let xs: Vec<usize> = (0..w).filter(|&x| (0..h).any(|y| has(x, y))).collect();
        let ys: Vec<usize> = (0..h).filter(|&y| (0..w).any(|x| has(x, y))).collect();
        let (Some(&xa), Some(&xb), Some(&ya), Some(&yb)) = (xs.first(), xs.last(), ys.first(), ys.last()) else {
            *self = Self {
                levels: self.levels,
                x0: 0,
                y0: 0,
                w: 0,
                h: 0,
                offsets: vec![0],
                runs: Vec::new(),
                run_levels: Vec::new(),
            };
            return;
        };
        let mut offsets = vec![0];
        let (mut runs, mut run_levels) = (Vec::new(), Vec::new());
        for y in ya..=yb {
            for x in xa..=xb {
                let b = y * w + x;
                let range = self.offsets[b] as usize..self.offsets[b + 1] as usize;
                runs.extend_from_slice(&self.runs[range.clone()]);
                run_levels.extend_from_slice(&self.run_levels[range]);
                offsets.push(runs.len() as u32);
            }
        }
        *self = Self {
            levels: self.levels,
            x0: self.x0 + xa as u16,
            y0: self.y0 + ya as u16,
            w: (xb - xa + 1) as u16,
            h: (yb - ya + 1) as u16,
            offsets,
            runs,
            run_levels,
        };
    }

    /// Number of levels.
    #[must_use]
    pub fn levels(&self) -> usize {
        usize::from(self.levels)
    }

    /// The runs of box bin `b` at `level`, adjacent runs merged, as twist bins `[lo, hi)`.
    fn runs_at(&self, b: usize, level: usize) -> impl Iterator<Item = [u8; 2]> + '_ {
        let range = self.offsets[b] as usize..self.offsets[b + 1] as usize;
        let mut kept = self.runs[range.clone()]
            .iter()
            .zip(&self.run_levels[range])
            .filter(move |(_, l)| usize::from(**l) <= level);
        let mut pending: Option<[u8; 2]> = None;
        std::iter::from_fn(move || {
            loop {
                match kept.next() {
                    Some((r, _)) => match pending {
                        Some(p) if p[1] == r[0] => pending = Some([p[0], r[1]]),
                        Some(p) => {
                            pending = Some(*r);
                            return Some(p);
                        }
                        None => pending = Some(*r),
                    },
                    None => return pending.take(),
                }
            }
        })
    }

    /// Whether the rotation `st` (intrinsic swing-twist maps in the joint's frame, radians)
    /// lies in the region of `level`. Swing coordinates outside `[−π, π)` count as the edge
    /// bins'; `tau` is periodic.
    #[must_use]
    pub fn is_valid(&self, st: SwingTwist, level: usize) -> bool {
        let x = swing_bin(st.s1).wrapping_sub(usize::from(self.x0));
        let y = swing_bin(st.s2).wrapping_sub(usize::from(self.y0));
        if x >= usize::from(self.w) || y >= usize::from(self.h) {
            return false;
        }
        let t = twist_bin(st.tau) as u8;
        self.runs_at(y * usize::from(self.w) + x, level).any(|r| r[0] <= t && t < r[1])
    }

    /// The lowest level whose region holds `st` (the levels are nested, so every higher one
    /// holds it too), or `None` outside the widest level. Coordinates as [`Self::is_valid`].
    #[must_use]
    pub fn level_of(&self, st: SwingTwist) -> Option<usize> {
        let x = swing_bin(st.s1).wrapping_sub(usize::from(self.x0));
        let y = swing_bin(st.s2).wrapping_sub(usize::from(self.y0));
        if x >= usize::from(self.w) || y >= usize::from(self.h) {
            return None;
        }
        let b = y * usize::from(self.w) + x;
        let t = twist_bin(st.tau) as u8;
        let range = self.offsets[b] as usize..self.offsets[b + 1] as usize;
        self.runs[range.clone()]
            .iter()
            .zip(&self.run_levels[range])
            .find(|(r, _)| r[0] <= t && t < r[1])
            .map(|(_, &l)| usize::from(l))
    }

    /// The fraction of SO(3) (Haar measure) the region of `level` holds, integrated per voxel.
    #[must_use]
    pub fn so3_volume(&self, level: usize) -> f64 {
        let w = usize::from(self.w);
        let mut total = 0.0;
        for b in 0..self.offsets.len() - 1 {
            let bins: usize = self.runs_at(b, level).map(|r| usize::from(r[1] - r[0])).sum();
            if bins > 0 {
                let (x, y) = (usize::from(self.x0) + b % w, usize::from(self.y0) + b / w);
                total += cell_measures()[y * BINS + x] * bins as f64 / BINS as f64;
            }
        }
        total
    }

    /// Per swing bin of the region of `level` (a flat index of the 2° grid,
    /// `i2 · 180 + i1`), its twist intervals in radians, from the lower edge of twist bin `lo`
    /// to that of bin `hi` (`−π + lo·2°` and `−π + hi·2°`, each the least `f32` the twist
    /// binning puts in its bin): the intervals of a [`LookupMap`](crate::LookupMap) over
    /// [`Grid::CALIBRATED`].
    #[must_use]
    pub fn intervals(&self, level: usize) -> Vec<(u32, Vec<[f32; 2]>)> {
        let w = usize::from(self.w);
        (0..self.offsets.len() - 1)
            .filter_map(|b| {
                let iv: Vec<[f32; 2]> = self
                    .runs_at(b, level)
                    .map(|r| [twist_edge(usize::from(r[0])), twist_edge(usize::from(r[1]))])
                    .collect();
                let (x, y) = (usize::from(self.x0) + b % w, usize::from(self.y0) + b / w);
                (!iv.is_empty()).then(|| ((y * BINS + x) as u32, iv))
            })
            .collect()
    }

    /// Accepted voxels at `level`.
    #[must_use]
    pub fn voxels(&self, level: usize) -> usize {
        (0..self.offsets.len() - 1)
            .map(|b| self.runs_at(b, level).map(|r| usize::from(r[1] - r[0])).sum::<usize>())
            .sum()
    }

    /// Twist runs stored (all levels).
    #[must_use]
    pub fn runs(&self) -> usize {
        self.runs.len()
    }

    /// Whether the region accepts nothing at any level.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.runs.is_empty()
    }
}

#[cfg(all(test, feature = "sampling"))]
mod tests {
    use super::*;
    use crate::sampling::{SampleRng as Rng, normal, rng, uniform_so3};
    use rand::RngExt;

    /// `n` frames of a Gaussian blob around `centre` (degrees) with spread `sd` (degrees).
    fn blob(rng: &mut Rng, n: usize, centre: [f32; 3], sd: [f32; 3]) -> Vec<SwingTwist> {
        (0..n)
            .map(|_| {
                SwingTwist::from_degrees(
                    centre[0] + sd[0] * normal(rng),
                    centre[1] + sd[1] * normal(rng),
                    centre[2] + sd[2] * normal(rng),
                )
            })
            .collect()
    }

    fn subjects(seed: u64, n: usize, count: usize) -> Vec<SubjectCounts> {
        let mut rng = rng(seed);
        (0..n)
            .map(|s| SubjectCounts {
                name: format!("S{s}"),
                counts: VoxelCounts::from_samples(blob(&mut rng, count, [10.0, -20.0, 5.0], [8.0, 5.0, 12.0])),
            })
            .collect()
    }

    #[test]
    fn counts_merge_is_the_union_whatever_the_order() {
        let mut rng = rng(3);
        let a = blob(&mut rng, 70_000, [0.0, 0.0, 170.0], [10.0, 10.0, 20.0]);
        let b = blob(&mut rng, 30_000, [40.0, 0.0, -30.0], [5.0, 5.0, 5.0]);
        let all = VoxelCounts::from_samples(a.iter().chain(&b).copied());
        let mut ab = VoxelCounts::from_samples(a.iter().copied());
        ab.merge(&VoxelCounts::from_samples(b.iter().copied()));
        let mut ba = VoxelCounts::from_samples(b.iter().rev().copied());
        ba.merge(&VoxelCounts::from_samples(a.iter().rev().copied()));
        assert_eq!(all, ab);
        assert_eq!(all, ba);
        assert_eq!(all.samples(), 100_000);
        let cells = all.cells();
        assert_eq!(cells.iter().map(|c| u64::from(c.1)).sum::<u64>(), 100_000);
        assert!(cells.windows(2).all(|w| w[0].0 < w[1].0));
        // Twists near ±π wrap into the same bins: 180° and −180° share bin 0.
        assert_eq!(
            voxel_index(SwingTwist::from_degrees(0.0, 0.0, 180.0)),
            voxel_index(SwingTwist::from_degrees(0.0, 0.0, -180.0))
        );
    }

    #[test]
    fn region_holds_the_mass_fraction_and_its_volume_matches_sampling() {
        let mut rng = rng(5);
        // A wide blob, its twist straddling ±π, so the runs split there.
        let counts = VoxelCounts::from_samples(blob(&mut rng, 200_000, [30.0, 20.0, 175.0], [25.0, 15.0, 30.0]));
        // Two levels: 95 % and 99.9 % of the mass.
        let region = CalibratedRegion::from_counts(&counts, 4.0, 6.0, &[0.95, 0.999]).unwrap();
        // The smallest region holding 95 % of a Gaussian's mass holds about 95 % of its frames.
        let fresh = blob(&mut rng, 100_000, [30.0, 20.0, 175.0], [25.0, 15.0, 30.0]);
        let accepted = fresh.iter().filter(|&&st| region.is_valid(st, 0)).count() as f64 / fresh.len() as f64;
        assert!((accepted - 0.95).abs() < 0.02, "{accepted}");
        let n = 1_000_000;
        let hits = (0..n).filter(|_| region.is_valid(uniform_so3(&mut rng), 0)).count() as f64 / f64::from(n);
        let v = region.so3_volume(0);
        assert!(v > 0.01, "{v}");
        assert!((v - hits).abs() < 0.002 + 0.02 * v, "analytic {v} vs sampled {hits}");
        // The higher level is a superset, the same as a region built for it alone.
        assert!(region.so3_volume(1) > v);
        assert!(fresh.iter().all(|&st| !region.is_valid(st, 0) || region.is_valid(st, 1)));
        // The lowest level that holds a rotation says which levels hold it.
        for &st in fresh.iter().take(20_000) {
            let lowest = region.level_of(st);
            assert_eq!(lowest.is_some_and(|l| l == 0), region.is_valid(st, 0), "{st:?}");
            assert_eq!(lowest.is_some(), region.is_valid(st, 1), "{st:?}");
        }
        let alone = CalibratedRegion::from_counts(&counts, 4.0, 6.0, &[0.999]).unwrap();
        assert_eq!(alone.so3_volume(0), region.so3_volume(1));
        assert!(fresh.iter().all(|&st| alone.is_valid(st, 0) == region.is_valid(st, 1)));
        // The runs split at ±π: intervals on both ends of the twist range.
        let bin = (105 * BINS + 105) as u32;
        let iv = region.intervals(0).into_iter().find(|(b, _)| *b == bin).unwrap().1;
        assert!(iv.len() >= 2 && iv[0][0] == -std::f32::consts::PI, "{iv:?}");
    }

    #[test]
    fn density_is_per_unit_haar_measure() {
        // Uniform on SO(3): the density per unit Haar measure is flat, so a region holding half
        // the mass holds about half the volume. Ranking by counts per voxel instead would favour
        // the swing centre, where voxels are largest, and hold less than half the volume.
        let mut rng = rng(9);
        let counts = VoxelCounts::from_samples((0..2_000_000).map(|_| uniform_so3(&mut rng)));
        let region = CalibratedRegion::from_counts(&counts, 6.0, 6.0, &[0.5]).unwrap();
        assert!((region.so3_volume(0) - 0.5).abs() < 0.03, "{}", region.so3_volume(0));
    }

    #[test]
    fn calibration_reaches_the_coverage_and_is_deterministic() {
        let subs = subjects(21, 4, 20_000);
        let options = CalibrationOptions {
            coverage: 0.95,
            levels: vec![0.9, 0.99],
            swing_sigmas_deg: vec![2.0, 4.0],
            twist_sigmas_deg: vec![4.0, 8.0],
        };
        let c = calibrate(&subs, &options).unwrap();
        assert!(c.coverage_reached);
        assert_eq!(c.candidates.len(), 4);
        assert_eq!(c.folds.len(), 4);
        let mean = c.folds.iter().map(|f| f.acceptance).sum::<f64>() / 4.0;
        assert!((0.95..0.97).contains(&mean), "{mean}");
        let best = c.candidates.iter().map(|k| k.mean_so3_volume).fold(f64::INFINITY, f64::min);
        assert_eq!(best, c.chosen_candidate().unwrap().mean_so3_volume);
        // The same subjects drawn from the same law: an unseen one is accepted at about the
        // coverage (more, as the final region is built from one subject more than the folds).
        let fresh = blob(&mut rng(99), 50_000, [10.0, -20.0, 5.0], [8.0, 5.0, 12.0]);
        let accepted = fresh.iter().filter(|&&st| c.region.is_valid(st, c.chosen)).count() as f64 / fresh.len() as f64;
        assert!((0.94..0.99).contains(&accepted), "{accepted}");
        // The kept levels, nested, their cross-validated acceptance rising with the coverage.
        let coverages: Vec<f64> = c.levels.iter().map(|l| l.coverage).collect();
        assert_eq!((coverages, c.chosen), (vec![0.9, 0.95, 0.99], 1));
        assert!(c.levels.windows(2).all(|w| w[0].mass_fraction <= w[1].mass_fraction));
        assert!(c.levels.windows(2).all(|w| w[0].mean_acceptance <= w[1].mean_acceptance));
        assert!((0..2).all(|k| c.region.so3_volume(k) <= c.region.so3_volume(k + 1)));
        assert!(c.region.is_valid(c.mode, 0), "the mode is in the smallest region");
        assert_eq!(calibrate(&subs, &options).unwrap(), c);
        // Serialised and back, the region answers the same.
        let bytes = postcard::to_stdvec(&c.region).unwrap();
        let back: CalibratedRegion = postcard::from_bytes(&bytes).unwrap();
        assert_eq!(back, c.region);
        assert!(bytes.len() < 5 * c.region.runs() + 2 * usize::from(c.region.w) * usize::from(c.region.h) + 64);
    }

    #[test]
    fn the_region_and_its_look_up_map_judge_rotations_on_bin_edges_alike() {
        assert_eq!(Grid::new(BIN_DEG), Ok(Grid::CALIBRATED));
        let options = CalibrationOptions {
            coverage: 0.95,
            levels: vec![],
            swing_sigmas_deg: vec![2.0],
            twist_sigmas_deg: vec![4.0],
        };
        let c = calibrate(&subjects(21, 4, 20_000), &options).unwrap();
        let map = crate::LookupMap::from_calibration(c.clone(), 80_000);
        // `v` moved by `k` steps of one `f32` ulp.
        let nudge = |v: f32, k: i32| (0..k.abs()).fold(v, |v, _| if k > 0 { v.next_up() } else { v.next_down() });
        let mut r = rng(17);
        let (mut judged, mut accepted) = (0, 0);
        for st in blob(&mut r, 200_000, [10.0, -20.0, 5.0], [8.0, 5.0, 12.0]) {
            // Each coordinate on or a few ulps beside its nearest bin edge: swing edges as the
            // grid's degrees, twist edges as the intervals' ends.
            let swing_edge = |s: f32| ((s.to_degrees() / BIN_DEG).round() * BIN_DEG).to_radians();
            let t = twist_position(st.tau).round() as usize;
            let k: [i32; 3] = std::array::from_fn(|_| r.random_range(-4..=4));
            let tau = nudge(twist_edge(t.min(BINS)), k[2]);
            let on_edge = SwingTwist::new(nudge(swing_edge(st.s1), k[0]), nudge(swing_edge(st.s2), k[1]), tau);
            if !(-std::f32::consts::PI..std::f32::consts::PI).contains(&tau) {
                continue;
            }
            let region = c.region.is_valid(on_edge, c.chosen);
            let below = c.region.is_valid(SwingTwist { tau: tau.next_down(), ..on_edge }, c.chosen);
            // The one difference: the map's closed intervals also hold a twist exactly on the
            // upper end of a run, which the region puts in the next bin.
            let run_end = k[2] == 0 && below && !region;
            assert_eq!(region || run_end, map.is_valid(on_edge), "{on_edge:?}");
            judged += 1;
            accepted += usize::from(region);
        }
        assert!(judged > 150_000 && accepted > judged / 4, "{judged} judged, {accepted} accepted");
    }

    #[test]
    fn twist_edges_are_where_the_twist_bins_begin() {
        assert_eq!(twist_edge(0), -std::f32::consts::PI);
        assert_eq!(twist_edge(BINS), std::f32::consts::PI);
        for t in 0..BINS {
            let e = twist_edge(t);
            assert_eq!(twist_bin(e), t, "bin {t}");
            assert_eq!(twist_bin(e.next_down()), (t + BINS - 1) % BINS, "below bin {t}");
            let nominal = (-PI + t as f64 * f64::from(BIN_DEG).to_radians()) as f32;
            assert!((e - nominal).abs() <= 2.0 * (std::f32::consts::PI.next_up() - std::f32::consts::PI), "bin {t}");
        }
        // The largest twist below π is in the last bin, so the map's last interval ends at π.
        assert_eq!(twist_bin(std::f32::consts::PI.next_down()), BINS - 1);
    }

    #[test]
    fn stored_figures_out_of_range_are_refused_on_load() {
        let options = CalibrationOptions {
            coverage: 0.95,
            levels: vec![0.9],
            swing_sigmas_deg: vec![4.0],
            twist_sigmas_deg: vec![8.0],
        };
        let c = calibrate(&subjects(5, 3, 5_000), &options).unwrap();
        assert_eq!(c.check_figures(), Ok(()));
        // A region of every voxel: its cells' quadratures add up to 1 within 10⁻⁸.
        let mut whole = c.clone();
        whole.folds[0].so3_volume = 1.000_000_006;
        assert_eq!(whole.check_figures(), Ok(()));
        let load = |c: &Calibration| {
            let bytes = postcard::to_stdvec(&crate::LookupMap::from_calibration(c.clone(), 15_000)).unwrap();
            postcard::from_bytes::<crate::LookupMap>(&bytes).map(|_| ())
        };
        assert!(load(&c).is_ok());
        type Tamper = fn(&mut Calibration);
        let tampered: [(Tamper, &str); 6] = [
            (|c| c.mode = SwingTwist::new(f32::NAN, f32::INFINITY, 1e30), "calibrated mode"),
            (|c| c.params.swing_sigma_deg = -1.0, "calibrated parameters"),
            (|c| c.params.coverage = 0.9, "calibrated parameters"),
            (|c| c.levels[0].mean_acceptance = f64::NAN, "calibrated level"),
            (|c| c.folds[1].so3_volume = 2.0, "calibration fold"),
            (|c| c.candidates[0].mass_fraction = 0.0, "calibration candidate"),
        ];
        for (tamper, why) in tampered {
            let mut bad = c.clone();
            tamper(&mut bad);
            assert!(bad.check_figures().is_err_and(|e| e.starts_with(why)), "{why}: {:?}", bad.check_figures());
            assert!(load(&bad).is_err(), "{why}");
        }
    }

    #[test]
    fn a_shifted_subject_needs_more_blur_or_volume() {
        // Three subjects share a blob; a fourth is offset by 12° of twist. Held out, it is
        // accepted only if the region reaches it, which costs volume: calibrating to a high
        // coverage gives a larger region than for subjects that agree.
        let mut rng = rng(4);
        let mut subs = subjects(31, 3, 20_000);
        subs.push(SubjectCounts {
            name: "shifted".into(),
            counts: VoxelCounts::from_samples(blob(&mut rng, 20_000, [10.0, -20.0, 17.0], [8.0, 5.0, 12.0])),
        });
        let options = CalibrationOptions { coverage: 0.97, ..CalibrationOptions::default() };
        let shifted = calibrate(&subs, &options).unwrap();
        let agreeing = calibrate(&subjects(31, 4, 20_000), &options).unwrap();
        assert!(shifted.region.so3_volume(shifted.chosen) > agreeing.region.so3_volume(agreeing.chosen));
        let f = shifted.folds.iter().find(|f| f.held_out == "shifted").unwrap();
        let others = shifted.folds.iter().filter(|f| f.held_out != "shifted");
        assert!(others.clone().all(|o| o.acceptance > f.acceptance), "{:?}", shifted.folds);
    }

    #[test]
    fn bad_inputs_are_refused() {
        let subs = subjects(1, 2, 100);
        assert_eq!(calibrate(&subs[..1], &CalibrationOptions::default()), Err(CalibrationError::TooFewSubjects(1)));
        let bad = CalibrationOptions { coverage: 1.0, ..CalibrationOptions::default() };
        assert_eq!(calibrate(&subs, &bad), Err(CalibrationError::Coverage(1.0)));
        let bad = CalibrationOptions { swing_sigmas_deg: vec![40.0], ..CalibrationOptions::default() };
        assert_eq!(calibrate(&subs, &bad), Err(CalibrationError::Sigma(40.0)));
        let bad = CalibrationOptions { twist_sigmas_deg: vec![], ..CalibrationOptions::default() };
        assert_eq!(calibrate(&subs, &bad), Err(CalibrationError::NoSigmas));
        let bad = CalibrationOptions { levels: vec![0.5, 1.5], ..CalibrationOptions::default() };
        assert_eq!(calibrate(&subs, &bad), Err(CalibrationError::Level(1.5)));
        // Level tags are bytes: 255 coverages fit, 256 do not (the aimed one counts, repeats not).
        let many = |n: usize| (1..=n).map(|k| k as f64 / 1000.0).collect::<Vec<_>>();
        let bad = CalibrationOptions { levels: many(MAX_LEVELS), ..CalibrationOptions::default() };
        assert_eq!(calibrate(&subs, &bad), Err(CalibrationError::TooManyLevels(MAX_LEVELS + 1)));
        let mut levels = many(MAX_LEVELS - 1);
        levels.push(0.001);
        let fits = CalibrationOptions { levels, ..CalibrationOptions::default() };
        assert_eq!(calibrate(&subs, &fits).map(|c| c.levels.len()), Ok(MAX_LEVELS));
        let mut empty = subs.clone();
        empty[1].counts = VoxelCounts::new();
        assert_eq!(calibrate(&empty, &CalibrationOptions::default()), Err(CalibrationError::EmptySubject("S1".into())));
        // Stored data that is not a region is refused with what is wrong.
        let data = |runs_per_bin: Vec<u8>, runs: Vec<u8>| RegionData {
            levels: 2,
            x0: 0,
            y0: 0,
            w: 1,
            h: 1,
            runs_per_bin,
            runs,
        };
        let outside = RegionData { x0: 170, w: 20, runs_per_bin: vec![0; 20], ..data(vec![], vec![]) };
        assert!(matches!(CalibratedRegion::try_from(outside), Err(RegionDataError::Box { .. })));
        assert_eq!(
            CalibratedRegion::try_from(data(vec![2], vec![5, 9, 0, 8, 12, 0])),
            Err(RegionDataError::Run { bin: 0 })
        );
        assert_eq!(
            CalibratedRegion::try_from(data(vec![1], vec![5, 9, 2])),
            Err(RegionDataError::Run { bin: 0 }),
            "level 2 of 2"
        );
        assert_eq!(CalibratedRegion::try_from(data(vec![1], vec![5])), Err(RegionDataError::RunCount(1, 3)));
        assert!(CalibratedRegion::try_from(data(vec![2], vec![5, 9, 1, 9, 12, 0])).is_ok());
        let empty = CalibratedRegion::from_counts(&VoxelCounts::new(), 2.0, 2.0, &[0.9]).unwrap();
        assert_eq!(
            CalibratedRegion::from_counts(&VoxelCounts::new(), 2.0, 2.0, &[0.5; MAX_LEVELS + 1]),
            Err(CalibrationError::TooManyLevels(MAX_LEVELS + 1))
        );
        assert!(empty.is_empty() && !empty.is_valid(SwingTwist::IDENTITY, 0) && empty.so3_volume(0) == 0.0);
    }
}
