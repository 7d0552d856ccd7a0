//! Look-up maps over swing space (paper §4.1, Eqs. 3–6).
//!
//! A [`Grid`] over `s1, s2 ∈ [−180°, 180°]` (1° bins by default, Eq. 3) records which swing
//! bins real data occupies (Eq. 4) and, per bin, the twists it allows. The paper's map allows
//! one interval per occupied bin, `[inf τ, sup τ]` (Eq. 5), smoothed by a 3×3 Gaussian masked
//! to occupied bins; [`LookupMap::is_valid`] is Eq. (6). A map holds, per swing bin, a sorted
//! list of disjoint twist intervals, so other ways of deriving them ([`MapSource`]) are
//! judged, sampled, drawn and measured by the same code.
//!
//! Building streams: a [`LookupMapBuilder`] keeps per-bin counts and bounds (constant memory in
//! the number of frames), and two builders [`merge`](LookupMapBuilder::merge) into the builder
//! of the union of their samples, so files can be read in parallel.

use crate::bins::{Grid, RawBin};
use crate::calibrated::{self, Calibration};
use crate::swing_twist::{SwingTwist, swing_haar_area};
use std::f32::consts::PI;

/// Bins per side of a builder's storage tile: 16° tiles at the default 1° bins.
const TILE: u32 = 16;

/// What a builder keeps per bin.
#[derive(Clone, Copy, Debug, PartialEq)]
struct BinAcc {
    count: u32,
    tau_min: f32,
    tau_max: f32,
}

impl BinAcc {
    const EMPTY: Self = Self { count: 0, tau_min: f32::INFINITY, tau_max: f32::NEG_INFINITY };

    #[inline]
    fn add(&mut self, tau: f32) {
        self.count = self.count.saturating_add(1);
        self.tau_min = self.tau_min.min(tau);
        self.tau_max = self.tau_max.max(tau);
    }

    fn merge(&mut self, other: &Self) {
        self.count = self.count.saturating_add(other.count);
        self.tau_min = self.tau_min.min(other.tau_min);
        self.tau_max = self.tau_max.max(other.tau_max);
    }
}

/// A `TILE × TILE` block of bins, row-major.
type Tile = [BinAcc; (TILE * TILE) as usize];

/// Accumulates samples into per-bin counts and twist bounds; mergeable.
///
/// Bins are stored in 16 × 16 tiles allocated on first use: a joint's data covers a small
/// part of swing space, so memory stays small and neighbouring swings share cache lines.
#[derive(Clone, Debug, PartialEq)]
pub struct LookupMapBuilder {
    grid: Grid,
    /// Tiles per grid side.
    tiles_per_side: u32,
    /// Row-major tiles; `None` until a sample falls in one.
    tiles: Vec<Option<Box<Tile>>>,
    samples: u64,
}

impl LookupMapBuilder {
    /// An empty builder over `grid`.
    #[must_use]
    pub fn new(grid: Grid) -> Self {
        let tiles_per_side = grid.bins().div_ceil(TILE);
        Self { grid, tiles_per_side, tiles: vec![None; (tiles_per_side * tiles_per_side) as usize], samples: 0 }
    }

    /// The grid.
    #[must_use]
    pub fn grid(&self) -> Grid {
        self.grid
    }

    /// Samples added so far.
    #[must_use]
    pub fn samples(&self) -> u64 {
        self.samples
    }

    /// Adds one sample (Eqs. 4–5). Samples that are not finite, or whose twist lies outside
    /// `[−π, π]` (no decomposition gives one), are ignored, so that every map built can be
    /// stored and loaded.
    #[inline]
    pub fn add(&mut self, st: SwingTwist) {
        if !(st.s1.is_finite() && st.s2.is_finite() && (-PI..=PI).contains(&st.tau)) {
            return;
        }
        let (i1, i2) = (self.grid.axis_bin(st.s1), self.grid.axis_bin(st.s2));
        let tile = ((i2 / TILE) * self.tiles_per_side + i1 / TILE) as usize;
        let tile = self.tiles[tile].get_or_insert_with(|| Box::new([BinAcc::EMPTY; (TILE * TILE) as usize]));
        tile[((i2 % TILE) * TILE + i1 % TILE) as usize].add(st.tau);
        self.samples += 1;
    }

    /// Adds every sample of `other`: the result is the builder of the union.
    ///
    /// # Panics
    /// If the grids differ.
    pub fn merge(&mut self, other: &Self) {
        assert_eq!(self.grid, other.grid, "cannot merge maps over different grids");
        for (mine, theirs) in self.tiles.iter_mut().zip(&other.tiles) {
            let Some(theirs) = theirs else { continue };
            match mine {
                Some(mine) => mine.iter_mut().zip(theirs.iter()).for_each(|(a, b)| a.merge(b)),
                None => *mine = Some(theirs.clone()),
            }
        }
        self.samples += other.samples;
    }

    /// The paper's look-up map of the samples added: masked 3×3 Gaussian smoothing (§4.1).
    #[must_use]
    pub fn build(&self) -> LookupMap {
        LookupMap::from_source(self.grid, MapSource::Paper { samples: self.samples, raw: self.raw_bins() })
    }

    /// The occupied bins as observed, sorted by index.
    #[must_use]
    pub fn raw_bins(&self) -> Vec<RawBin> {
        let mut bins = Vec::new();
        for (t, tile) in self.tiles.iter().enumerate() {
            let Some(tile) = tile else { continue };
            let (t1, t2) = (t as u32 % self.tiles_per_side, t as u32 / self.tiles_per_side);
            for (k, acc) in tile.iter().enumerate().filter(|(_, a)| a.count > 0) {
                let (i1, i2) = (t1 * TILE + k as u32 % TILE, t2 * TILE + k as u32 / TILE);
                bins.push(RawBin {
                    index: i2 * self.grid.bins() + i1,
                    count: acc.count,
                    tau_min: acc.tau_min,
                    tau_max: acc.tau_max,
                });
            }
        }
        bins.sort_unstable_by_key(|b| b.index);
        bins
    }
}

/// Which method built a set of limits.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum LimitsMode {
    /// The paper's exact method: 1° bins, inf/sup twist, masked 3×3 smoothing (§4.1).
    #[default]
    Paper,
    /// The smallest region expected to accept a chosen coverage of an unseen person's frames,
    /// calibrated by leave-one-subject-out cross-validation ([`calibrate`](crate::calibrate)).
    Calibrated,
}

crate::named::named!(LimitsMode, "limits mode" {
    Paper => "paper",
    Calibrated => "calibrated",
});

/// What a [`LookupMap`]'s twist intervals are derived from, and how. This is what a model file
/// stores; the intervals are derived again on load.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum MapSource {
    /// The paper's method (§4.1): one interval per occupied bin, the 3×3 Gaussian of the
    /// `tau_min` and `tau_max` surfaces masked to occupied bins.
    Paper {
        /// Samples the map was built from.
        samples: u64,
        /// The occupied bins, sorted by index.
        raw: Vec<RawBin>,
    },
    /// Calibrated limits ([`crate::calibrate`]): the region of the chosen coverage, from a
    /// calibration that keeps its nested levels and how it was chosen.
    Calibrated {
        /// Samples the counts were made of.
        samples: u64,
        /// The calibration: region, levels, parameters, per-fold figures.
        calibration: Box<Calibration>,
    },
}

impl MapSource {
    /// The method of this source.
    #[must_use]
    pub fn mode(&self) -> LimitsMode {
        match self {
            Self::Paper { .. } => LimitsMode::Paper,
            Self::Calibrated { .. } => LimitsMode::Calibrated,
        }
    }

    /// Samples the map was built from.
    #[must_use]
    pub fn samples(&self) -> u64 {
        match self {
            Self::Paper { samples, .. } | Self::Calibrated { samples, .. } => *samples,
        }
    }

    /// The occupied bins as observed (the paper's map); empty for calibrated limits, which
    /// keep voxel densities instead.
    #[must_use]
    pub fn raw_bins(&self) -> &[RawBin] {
        match self {
            Self::Paper { raw, .. } => raw,
            Self::Calibrated { .. } => &[],
        }
    }

    /// The calibration, for calibrated limits.
    #[must_use]
    pub fn calibration(&self) -> Option<&Calibration> {
        match self {
            Self::Calibrated { calibration, .. } => Some(calibration),
            Self::Paper { .. } => None,
        }
    }

    /// Whether the source is one this crate could have written: bins inside the grid, sorted
    /// and unique, with ordered twist bounds in `[−π, π]` and counts that add up; usable
    /// parameters and figures.
    fn check(&self, grid: Grid) -> Result<(), String> {
        if let Self::Calibrated { calibration: c, .. } = self {
            if grid.bin_deg() != calibrated::BIN_DEG {
                return Err(format!(
                    "calibrated limits on {}° bins; they are made on {}°",
                    grid.bin_deg(),
                    calibrated::BIN_DEG
                ));
            }
            let sorted =
                c.levels.windows(2).all(|w| w[0].coverage < w[1].coverage && w[0].mass_fraction <= w[1].mass_fraction);
            if c.region.levels() != c.levels.len() || c.chosen >= c.levels.len() || !sorted {
                return Err(format!(
                    "calibrated levels do not fit the region: {} levels, chosen {}",
                    c.levels.len(),
                    c.chosen
                ));
            }
            return c.check_figures();
        }
        let raw = self.raw_bins();
        let bad = |b: &RawBin| {
            b.index as usize >= grid.len()
                || b.count == 0
                || !(-PI <= b.tau_min && b.tau_min <= b.tau_max && b.tau_max <= PI)
        };
        if let Some(b) = raw.iter().find(|b| bad(b)) {
            return Err(format!("invalid bin {b:?}"));
        }
        if let Some(w) = raw.windows(2).find(|w| w[0].index >= w[1].index) {
            return Err(format!("bins out of order: {} then {}", w[0].index, w[1].index));
        }
        let counted: u64 = raw.iter().map(|b| u64::from(b.count)).sum();
        if counted > self.samples() {
            return Err(format!("bins count {counted} samples, the map says {}", self.samples()));
        }
        Ok(())
    }
}

/// A look-up map: per swing bin, the twist intervals allowed there (Eqs. 3–6).
///
/// Stored sparsely (its [`MapSource`]) in model files. In memory, the bins of the bounding box
/// of those that allow a twist are held densely: each bin's first interval and the offsets of
/// its list of intervals. Real joints use a small part of swing space, so the table stays
/// small enough for the caches of a whole skeleton's maps. A swing outside the box reads one
/// more cell, which allows nothing. The query reads the cell's first interval and its two
/// offsets, and branches only where the cell holds more than one interval and the first does
/// not hold the twist: on rotations near a joint's region, that branch is far more
/// predictable than the verdict.
#[derive(Clone, Debug, PartialEq)]
pub struct LookupMap {
    grid: Grid,
    source: MapSource,
    /// The box of bins `[x0, x0 + w) × [y0, y0 + h)` holding every bin with an interval.
    x0: u32,
    y0: u32,
    w: u32,
    h: u32,
    /// `w · h + 1` first intervals, the last for every swing outside the box; `[∞, −∞]` for a
    /// cell without one.
    first: Vec<[f32; 2]>,
    /// `w · h + 2` offsets: cell `k`'s intervals are `intervals[offsets[k]..offsets[k + 1]]`.
    offsets: Vec<u32>,
    /// Twist intervals `[lo, hi]`, radians, sorted and disjoint within a bin.
    intervals: Vec<[f32; 2]>,
    /// The bins that allow a twist (flat grid indices), in index order.
    valid: Vec<u32>,
    /// The search tables of [`Self::project`], built on first use.
    projection: crate::projection::ProjectionCache,
}

/// The interval of a bin without any.
const EMPTY: [f32; 2] = [f32::INFINITY, f32::NEG_INFINITY];

/// The 3×3 Gaussian kernel (σ ≈ 0.85 bins): centre 4, edges 2, corners 1 (sum 16).
const KERNEL: [[f32; 3]; 3] = [[1.0, 2.0, 1.0], [2.0, 4.0, 2.0], [1.0, 2.0, 1.0]];

impl LookupMap {
    /// The map of `source` over `grid`: its twist intervals derived as the source's method
    /// says.
    fn from_source(grid: Grid, source: MapSource) -> Self {
        match &source {
            MapSource::Paper { raw, .. } => {
                let dense = gaussian_3x3(grid, raw);
                Self::from_dense(grid, source, dense)
            }
            MapSource::Calibrated { calibration, .. } => {
                let lists = calibration.region.intervals(calibration.chosen);
                Self::from_lists(grid, source, &lists)
            }
        }
    }

    /// The calibrated limits of `calibration` (made of `samples` frames), at its chosen level.
    #[must_use]
    pub fn from_calibration(calibration: Calibration, samples: u64) -> Self {
        Self::from_source(Grid::CALIBRATED, MapSource::Calibrated { samples, calibration: Box::new(calibration) })
    }

    /// These calibrated limits at level `k` of their calibration (a coverage it kept), or
    /// `None` for the paper's map or a level it does not have.
    #[must_use]
    pub fn at_level(&self, k: usize) -> Option<Self> {
        let c = self.source.calibration()?;
        (k < c.levels.len()).then(|| {
            let calibration = Calibration { chosen: k, ..c.clone() };
            Self::from_calibration(calibration, self.samples())
        })
    }

    /// The map of `source` whose dense `[lo, hi]` per bin (`lo > hi`: none) were derived.
    fn from_dense(grid: Grid, source: MapSource, dense: Vec<[f32; 2]>) -> Self {
        let lists: Vec<(u32, Vec<[f32; 2]>)> = dense
            .into_iter()
            .enumerate()
            .filter(|(_, [lo, hi])| lo <= hi)
            .map(|(b, iv)| (b as u32, vec![iv]))
            .collect();
        Self::from_lists(grid, source, &lists)
    }

    /// The map of `source` whose bins `(flat index, sorted disjoint intervals)` were derived,
    /// in index order.
    fn from_lists(grid: Grid, source: MapSource, lists: &[(u32, Vec<[f32; 2]>)]) -> Self {
        let n = grid.bins();
        let (mut a1, mut b1, mut a2, mut b2) = (n, 0, n, 0);
        for &(b, _) in lists {
            let (i1, i2) = (b % n, b / n);
            (a1, b1, a2, b2) = (a1.min(i1), b1.max(i1), a2.min(i2), b2.max(i2));
        }
        let (x0, y0, w, h) = if lists.is_empty() { (0, 0, 0, 0) } else { (a1, a2, b1 - a1 + 1, b2 - a2 + 1) };
        let cells = (w * h) as usize;
        let mut first = vec![EMPTY; cells + 1];
        let mut offsets = Vec::with_capacity(cells + 2);
        let mut intervals = Vec::new();
        let mut next = lists.iter().peekable();
        offsets.push(0);
        for k in 0..cells as u32 {
            let flat = (y0 + k / w.max(1)) * n + x0 + k % w.max(1);
            if let Some((_, iv)) = next.next_if(|(b, _)| *b == flat) {
                first[k as usize] = iv[0];
                intervals.extend_from_slice(iv);
            }
            offsets.push(intervals.len() as u32);
        }
        offsets.push(intervals.len() as u32);
        let valid = lists.iter().map(|(b, _)| *b).collect();
        Self { grid, source, x0, y0, w, h, first, offsets, intervals, valid, projection: Default::default() }
    }

    /// The search tables of [`Self::project`].
    pub(crate) fn projection_cache(&self) -> &crate::projection::ProjectionCache {
        &self.projection
    }

    /// The cell of flat bin `(i1, i2)`: its position in the box, or `w · h` outside it.
    #[inline(always)]
    fn cell(&self, i1: u32, i2: u32) -> usize {
        let (x, y) = (i1.wrapping_sub(self.x0), i2.wrapping_sub(self.y0));
        // `&`, not `&&`, and a select: no branch on where the swing lies.
        if (x < self.w) & (y < self.h) { (y * self.w + x) as usize } else { (self.w * self.h) as usize }
    }

    /// The box `(x0, y0, w, h)` of the bins with intervals, for the whole-pose kernel: a bin
    /// outside it has cell `w · h`.
    pub(crate) fn bounds_box(&self) -> (u32, u32, u32, u32) {
        (self.x0, self.y0, self.w, self.h)
    }

    /// The twist intervals of cell `k`.
    #[inline(always)]
    fn cell_intervals(&self, k: usize) -> &[[f32; 2]] {
        &self.intervals[self.offsets[k] as usize..self.offsets[k + 1] as usize]
    }

    /// Eq. (6) for cell `k` (a position given by [`Self::cell`]).
    #[inline(always)]
    pub(crate) fn is_valid_in_cell(&self, k: usize, tau: f32) -> bool {
        let [lo, hi] = self.first[k];
        // `&` and `|`, not `&&` and `||`: the only branch is taken in a cell of several
        // intervals whose first misses.
        let hit = (tau >= lo) & (tau <= hi);
        let (a, b) = (self.offsets[k] as usize, self.offsets[k + 1] as usize);
        if hit | (b - a <= 1) {
            return hit;
        }
        self.intervals[a + 1..b].iter().any(|&[lo, hi]| tau >= lo && tau <= hi)
    }

    /// The grid.
    #[must_use]
    pub fn grid(&self) -> Grid {
        self.grid
    }

    /// What the intervals were derived from, and how.
    #[must_use]
    pub fn source(&self) -> &MapSource {
        &self.source
    }

    /// The method that built the map.
    #[must_use]
    pub fn mode(&self) -> LimitsMode {
        self.source.mode()
    }

    /// Samples the map was built from.
    #[must_use]
    pub fn samples(&self) -> u64 {
        self.source.samples()
    }

    /// The twist intervals of flat bin `index`, radians (empty where no twist is allowed).
    ///
    /// # Panics
    /// If `index` is outside the grid.
    #[must_use]
    #[inline]
    pub fn bin_intervals(&self, index: usize) -> &[[f32; 2]] {
        assert!(index < self.grid.len(), "bin {index} is outside the grid of {} bins", self.grid.len());
        let (i1, i2) = self.grid.axes_of(index);
        self.cell_intervals(self.cell(i1, i2))
    }

    /// The twist intervals allowed at swing `(s1, s2)`, radians (Eq. 5 after smoothing for the
    /// paper's map); empty for a swing outside the limits.
    #[must_use]
    #[inline]
    pub fn twist_intervals(&self, s1: f32, s2: f32) -> &[[f32; 2]] {
        self.bin_intervals(self.grid.bin(s1, s2))
    }

    /// Whether the swing bin of `(s1, s2)` (radians) allows any twist (Eq. 4 for the paper's
    /// map).
    #[must_use]
    #[inline]
    pub fn is_occupied(&self, s1: f32, s2: f32) -> bool {
        !self.twist_intervals(s1, s2).is_empty()
    }

    /// Eq. (6): the swing bin allows a twist interval that holds `tau`.
    ///
    /// `st` is finite, as [`SwingTwist::from_quat`] gives it. A swing outside `[−π, π]` is
    /// judged in the nearest edge bin, and a NaN one in the grid's first bin along that axis
    /// (see [`Grid::axis_bin`]); a NaN twist is invalid.
    #[must_use]
    #[inline]
    pub fn is_valid(&self, st: SwingTwist) -> bool {
        self.is_valid_in_cell(self.cell(self.grid.axis_bin(st.s1), self.grid.axis_bin(st.s2)), st.tau)
    }

    /// The bins that allow a twist, with their intervals, in index order.
    pub fn valid_bins(&self) -> impl ExactSizeIterator<Item = (usize, &[[f32; 2]])> + '_ {
        self.valid.iter().map(|&b| (b as usize, self.bin_intervals(b as usize)))
    }

    /// The bytes the map's tables take in memory (its source not counted).
    #[must_use]
    pub fn table_bytes(&self) -> usize {
        self.first.len() * 8 + self.offsets.len() * 4 + self.intervals.len() * 8 + self.valid.len() * 4
    }

    /// The flat index of the `k`-th bin (in index order) that allows a twist.
    #[must_use]
    pub fn valid_bin(&self, k: usize) -> Option<usize> {
        self.valid.get(k).map(|&b| b as usize)
    }

    /// Number of bins that allow a twist (the occupied bins, for the paper's map).
    #[must_use]
    pub fn occupied_bins(&self) -> usize {
        self.valid.len()
    }

    /// A representative rotation of the data: for the paper's map, the centre of the densest
    /// observed bin with the middle of its first twist interval; for calibrated limits, the
    /// centre of the densest voxel (identity for an empty map).
    #[must_use]
    pub fn typical(&self) -> SwingTwist {
        if let Some(c) = self.source.calibration() {
            return c.mode;
        }
        let raw = self.source.raw_bins();
        let Some(b) = raw.iter().filter(|b| !self.bin_intervals(b.index as usize).is_empty()).max_by_key(|b| b.count)
        else {
            return SwingTwist::IDENTITY;
        };
        let (s1, s2) = self.grid.centre(b.index as usize);
        let [lo, hi] = self.bin_intervals(b.index as usize)[0];
        SwingTwist::new(s1, s2, 0.5 * (lo + hi))
    }

    /// The fraction of SO(3) (Haar measure) this map accepts, computed from the intervals.
    ///
    /// In intrinsic swing-twist coordinates the Haar measure factorises into the swing
    /// direction's area on the sphere, `sin θ / θ · ds1 ds2` with `θ = |(s1, s2)|` (zero beyond
    /// `θ = π`, where no rotation lies), times `dτ / 2π`; the total is `4π`. Each bin's swing
    /// measure is integrated at 4×4 points.
    #[must_use]
    pub fn so3_volume(&self) -> f64 {
        let total: f64 = self
            .valid_bins()
            .map(|(b, iv)| {
                let twist: f64 =
                    iv.iter().map(|&[lo, hi]| (f64::from(hi.min(PI)) - f64::from(lo.max(-PI))).max(0.0)).sum();
                swing_area(self.grid, b) * twist
            })
            .sum();
        total / (4.0 * std::f64::consts::PI * 2.0 * std::f64::consts::PI)
    }

    /// The fraction of the swing disk `|(s1, s2)| ≤ π`, where every swing lies, that the bins
    /// allowing a twist cover (by area in `(s1, s2)`; bins straddling the rim count whole).
    #[must_use]
    pub fn swing_disk_fraction(&self) -> f64 {
        let area: f64 = self
            .valid_bins()
            .map(|(b, _)| {
                let (i1, i2) = self.grid.axes_of(b);
                let (w1, w2) = self.grid.size_deg(i1, i2);
                f64::from(w1) * f64::from(w2)
            })
            .sum();
        area / (std::f64::consts::PI * 180.0 * 180.0)
    }

    /// The smallest and largest allowed twist over all bins, radians.
    #[must_use]
    pub fn twist_range(&self) -> Option<(f32, f32)> {
        let lo = self.intervals.iter().map(|i| i[0]).reduce(f32::min)?;
        let hi = self.intervals.iter().map(|i| i[1]).reduce(f32::max)?;
        Some((lo, hi))
    }

    /// The valid volume of the map as a fraction of the `[−π, π]³` cube: the chance that one of
    /// the paper's cube-uniform synthetic samples is valid.
    #[must_use]
    pub fn cube_fraction(&self) -> f64 {
        let total: f64 = self
            .valid_bins()
            .map(|(b, iv)| {
                let (i1, i2) = self.grid.axes_of(b);
                let (w1, w2) = self.grid.size_deg(i1, i2);
                let twist: f64 = iv.iter().map(|&[lo, hi]| f64::from(hi - lo).max(0.0)).sum();
                f64::from(w1).to_radians() * f64::from(w2).to_radians() * twist
            })
            .sum();
        total / (2.0 * std::f64::consts::PI).powi(3)
    }
}

/// The swing-direction area (steradians) of flat bin `b`: [`swing_haar_area`] at 4×4 points.
fn swing_area(grid: Grid, b: usize) -> f64 {
    let (i1, i2) = grid.axes_of(b);
    let (c1, c2) = grid.corner_deg(i1, i2);
    let (w1, w2) = grid.size_deg(i1, i2);
    let rad = |d: f32| f64::from(d).to_radians();
    swing_haar_area(rad(c1), rad(c2), rad(w1), rad(w2), 4)
}

/// The paper's smoothing (§4.1): each occupied bin's `tau_min` and `tau_max` become the
/// 3×3-Gaussian-weighted means over the occupied bins around it; unoccupied bins neither
/// contribute nor receive. Dense `[lo, hi]` per bin, `lo > hi` where a bin has none.
fn gaussian_3x3(grid: Grid, raw: &[RawBin]) -> Vec<[f32; 2]> {
    let n = i64::from(grid.bins());
    let mut lo = vec![f32::NAN; grid.len()];
    let mut hi = vec![f32::NAN; grid.len()];
    for b in raw {
        lo[b.index as usize] = b.tau_min;
        hi[b.index as usize] = b.tau_max;
    }
    let mut bounds = vec![[f32::INFINITY, f32::NEG_INFINITY]; grid.len()];
    for b in raw {
        let (i1, i2) = (i64::from(b.index) % n, i64::from(b.index) / n);
        let (mut wl, mut sl, mut sh) = (0.0f32, 0.0f32, 0.0f32);
        for (d2, row) in KERNEL.iter().enumerate() {
            for (d1, &w) in row.iter().enumerate() {
                let (j1, j2) = (i1 + d1 as i64 - 1, i2 + d2 as i64 - 1);
                if j1 < 0 || j2 < 0 || j1 >= n || j2 >= n {
                    continue;
                }
                let k = (j2 * n + j1) as usize;
                if lo[k].is_nan() {
                    continue;
                }
                wl += w;
                sl += w * lo[k];
                sh += w * hi[k];
            }
        }
        bounds[b.index as usize] = [sl / wl, sh / wl];
    }
    bounds
}

impl serde::Serialize for LookupMap {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let mut st = s.serialize_struct("LookupMap", 2)?;
        st.serialize_field("grid", &self.grid)?;
        st.serialize_field("source", &self.source)?;
        st.end()
    }
}

impl<'de> serde::Deserialize<'de> for LookupMap {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(serde::Deserialize)]
        #[serde(rename = "LookupMap")]
        struct Stored {
            grid: Grid,
            source: MapSource,
        }
        let m = Stored::deserialize(d)?;
        m.source.check(m.grid).map_err(crate::model_file::invalid)?;
        Ok(Self::from_source(m.grid, m.source))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn deg(s1: f32, s2: f32, tau: f32) -> SwingTwist {
        SwingTwist::from_degrees(s1, s2, tau)
    }

    fn grid(bin_deg: f32) -> Grid {
        Grid::new(bin_deg).unwrap()
    }

    #[test]
    fn single_bin_interval_and_validity() {
        let mut b = LookupMapBuilder::new(Grid::PAPER);
        b.add(deg(10.2, 20.7, -30.0));
        b.add(deg(10.9, 20.1, 40.0));
        b.add(deg(10.5, 20.5, 5.0));
        let m = b.build();
        assert_eq!((m.occupied_bins(), m.mode(), m.samples()), (1, LimitsMode::Paper, 3));
        let [lo, hi] = m.twist_intervals(10.5f32.to_radians(), 20.5f32.to_radians())[0];
        assert!((lo.to_degrees() + 30.0).abs() < 1e-4 && (hi.to_degrees() - 40.0).abs() < 1e-4);
        assert!(m.is_valid(deg(10.1, 20.9, 39.0)));
        assert!(!m.is_valid(deg(10.1, 20.9, 41.0)));
        assert!(!m.is_valid(deg(11.1, 20.9, 0.0)));
        assert_eq!(m.source().raw_bins()[0].count, 3);
        let t = m.typical().to_degrees();
        assert!((t[0] - 10.5).abs() < 1e-4 && (t[1] - 20.5).abs() < 1e-4 && (t[2] - 5.0).abs() < 1e-3, "{t:?}");
    }

    #[test]
    fn smoothing_is_masked_gaussian() {
        let mut b = LookupMapBuilder::new(Grid::PAPER);
        // Two horizontally adjacent bins: tau_max 10° and 40°, both tau_min 0°.
        b.add(deg(0.5, 0.5, 0.0));
        b.add(deg(0.5, 0.5, 10.0));
        b.add(deg(1.5, 0.5, 0.0));
        b.add(deg(1.5, 0.5, 40.0));
        let m = b.build();
        // Left bin: (4·10 + 2·40) / 6 = 20°; right bin: (4·40 + 2·10) / 6 = 30°.
        let [_, hi] = m.twist_intervals(0.5f32.to_radians(), 0.5f32.to_radians())[0];
        assert!((hi.to_degrees() - 20.0).abs() < 1e-3, "{}", hi.to_degrees());
        let [_, hi] = m.twist_intervals(1.5f32.to_radians(), 0.5f32.to_radians())[0];
        assert!((hi.to_degrees() - 30.0).abs() < 1e-3);
        // Unoccupied neighbours receive nothing.
        assert!(m.twist_intervals(2.5f32.to_radians(), 0.5f32.to_radians()).is_empty());
    }

    #[test]
    fn swing_disk_fraction_is_the_occupied_area() {
        let mut b = LookupMapBuilder::new(grid(2.0));
        // A 10 × 10-bin square of 2° bins: 400 deg² of the disk's π · 180² deg².
        for i in 0..10 {
            for j in 0..10 {
                b.add(deg(2.0 * i as f32 + 1.0, 2.0 * j as f32 + 1.0, 0.0));
            }
        }
        let want = 400.0 / (std::f64::consts::PI * 180.0 * 180.0);
        assert!((b.build().swing_disk_fraction() - want).abs() < 1e-12);
        // The last bin of 7° bins is narrower (360 = 51 · 7 + 3).
        let mut b = LookupMapBuilder::new(grid(7.0));
        b.add(deg(179.0, 179.0, 0.0));
        assert!((b.build().swing_disk_fraction() - 9.0 / (std::f64::consts::PI * 180.0 * 180.0)).abs() < 1e-12);
    }

    #[test]
    fn merge_is_the_map_of_the_union() {
        let samples: Vec<SwingTwist> = (0..5000)
            .map(|i| {
                let t = i as f32;
                deg((t * 0.37).sin() * 60.0, (t * 0.11).cos() * 40.0, (t * 0.07).sin() * 90.0)
            })
            .collect();
        let mut all = LookupMapBuilder::new(grid(2.0));
        let mut a = LookupMapBuilder::new(grid(2.0));
        let mut b = LookupMapBuilder::new(grid(2.0));
        for (i, &s) in samples.iter().enumerate() {
            all.add(s);
            if i % 3 == 0 { a.add(s) } else { b.add(s) }
        }
        a.merge(&b);
        assert_eq!(a, all);
        assert_eq!(a.build(), all.build());
        assert!(all.build().occupied_bins() > 100);
    }

    #[test]
    fn model_file_round_trip_and_invalid_bins() {
        let mut b = LookupMapBuilder::new(grid(3.0));
        for i in 0..3000 {
            let t = i as f32;
            b.add(deg((t * 0.31).sin() * 70.0, (t * 0.17).cos() * 50.0, (t * 0.05).sin() * 120.0));
        }
        let map = b.build();
        let path = std::path::Path::new("map.jlim");
        let bytes = crate::model_file::to_bytes(&map).unwrap();
        assert_eq!(crate::model_file::from_bytes::<LookupMap>(path, &bytes).unwrap(), map);
        // Sparse: a few bytes per occupied bin, not per grid bin.
        assert!(bytes.len() < 32 * map.occupied_bins() + 64, "{} bytes", bytes.len());
        let with_bins = |raw: Vec<RawBin>| {
            let m = LookupMap { source: MapSource::Paper { samples: map.samples(), raw }, ..map.clone() };
            crate::model_file::from_bytes::<LookupMap>(path, &crate::model_file::to_bytes(&m).unwrap())
        };
        let raw = map.source().raw_bins().to_vec();
        let mut swapped = raw.clone();
        swapped.swap(0, 1);
        assert!(with_bins(swapped).is_err());
        let mut empty = raw.clone();
        empty[3].count = 0;
        assert!(with_bins(empty).is_err());
        let mut nan = raw.clone();
        nan[4].tau_max = f32::NAN;
        assert!(with_bins(nan).is_err());
        // Finite but past ±π: a twist range no rotation has, and volumes past 1.
        let mut wide = raw.clone();
        (wide[5].tau_min, wide[5].tau_max) = (-3e38, 3e38);
        assert!(with_bins(wide).is_err_and(|e| e.to_string().contains("invalid bin")));
        // So the builder never makes such a bin: a twist past ±π is not a sample.
        let mut b = LookupMapBuilder::new(grid(2.0));
        b.add(SwingTwist::new(0.1, 0.1, 3e38));
        b.add(SwingTwist::new(0.1, 0.1, -3.2));
        assert_eq!((b.samples(), b.build().occupied_bins()), (0, 0));
        let mut outside = raw.clone();
        outside.last_mut().unwrap().index = 120 * 120;
        assert!(with_bins(outside).is_err());
        assert!(with_bins(raw).is_ok());
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig { cases: 64, failure_persistence: None, ..Default::default() })]

        /// Builders of any partition of the samples merge, in any order, into the builder of
        /// all of them (the streaming, parallel build relies on it).
        #[test]
        fn merges_of_any_partition_are_the_whole(
            samples in proptest::collection::vec((-3.2f32..3.2, -3.2f32..3.2, -PI..PI, 0usize..4), 1..400),
            bin in proptest::sample::select(vec![1.0f32, 2.5, 7.0, 45.0]),
        ) {
            let grid = grid(bin);
            let mut whole = LookupMapBuilder::new(grid);
            let mut parts = vec![LookupMapBuilder::new(grid); 4];
            for &(s1, s2, tau, part) in &samples {
                let st = SwingTwist::new(s1, s2, tau);
                whole.add(st);
                parts[part].add(st);
            }
            let mut forward = LookupMapBuilder::new(grid);
            parts.iter().for_each(|p| forward.merge(p));
            let mut backward = LookupMapBuilder::new(grid);
            parts.iter().rev().for_each(|p| backward.merge(p));
            proptest::prop_assert_eq!(&forward, &whole);
            proptest::prop_assert_eq!(&backward, &whole);
            let map = whole.build();
            proptest::prop_assert_eq!(map.samples(), samples.len() as u64);
            let raw = map.source().raw_bins();
            proptest::prop_assert_eq!(raw.iter().map(|b| u64::from(b.count)).sum::<u64>(), samples.len() as u64);
            // Every sample's bin is occupied, and its raw interval holds the sample.
            for &(s1, s2, tau, _) in &samples {
                proptest::prop_assert!(map.is_occupied(s1, s2));
                let b = raw.iter().find(|b| b.index as usize == grid.bin(s1, s2)).unwrap();
                proptest::prop_assert!(b.tau_min <= tau && tau <= b.tau_max);
            }
        }
    }

    /// The query is Eq. (6) over each bin's whole list of intervals (the calibrated region's
    /// own, not the map's table), inside the box of bins and out, in bins of one interval and
    /// of several.
    #[cfg(feature = "sampling")]
    #[test]
    fn query_is_membership_in_the_bins_intervals() {
        let mut rng = crate::sampling::rng(8);
        let normal = crate::sampling::normal;
        // Twists about 0 and about π (split at ±π): up to three intervals a bin.
        let subject = |name: &str, rng: &mut crate::sampling::SampleRng| crate::SubjectCounts {
            name: name.to_owned(),
            counts: crate::VoxelCounts::from_samples((0..20_000).map(|i| {
                let tau = if i % 2 == 0 { 0.3 * normal(rng) } else { PI + 0.3 * normal(rng) };
                SwingTwist::new(0.2 * normal(rng), 0.2 * normal(rng), (tau + PI).rem_euclid(std::f32::consts::TAU) - PI)
            })),
        };
        let subjects = [subject("A", &mut rng), subject("B", &mut rng)];
        let calibration = crate::calibrate(&subjects, &Default::default()).unwrap();
        // The region's own lists, by flat bin: not through the map's table.
        let lists: std::collections::HashMap<usize, Vec<[f32; 2]>> =
            calibration.region.intervals(calibration.chosen).into_iter().map(|(b, iv)| (b as usize, iv)).collect();
        assert!(lists.values().any(|iv| iv.len() >= 3), "some bin has three intervals");
        let map = LookupMap::from_calibration(calibration, 40_000);
        let list = |st: SwingTwist| lists.get(&map.grid().bin(st.s1, st.s2)).map_or(&[][..], Vec::as_slice);
        let by_list = |st: SwingTwist| list(st).iter().any(|&[lo, hi]| lo <= st.tau && st.tau <= hi);
        let (mut later, mut outside) = (0, 0);
        for _ in 0..200_000 {
            let u = |rng: &mut crate::sampling::SampleRng| rand::RngExt::random_range(rng, -1.0f32..1.0);
            let st = SwingTwist::new(0.9 * u(&mut rng), 0.9 * u(&mut rng), PI * u(&mut rng));
            assert_eq!(map.is_valid(st), by_list(st), "{st:?}");
            later += usize::from(list(st).iter().skip(1).any(|&[lo, hi]| lo <= st.tau && st.tau <= hi));
            let k = map.cell(map.grid().axis_bin(st.s1), map.grid().axis_bin(st.s2));
            outside += usize::from(k == (map.w * map.h) as usize);
        }
        assert!(later > 1_000 && outside > 1_000, "{later} in a later interval, {outside} outside");
        // A NaN swing falls in the grid's first bin and a far one in its corner, both outside
        // the box; a NaN twist lies in no interval.
        for st in
            [SwingTwist::new(f32::NAN, 0.0, 0.0), SwingTwist::new(0.0, 0.0, f32::NAN), SwingTwist::new(9.0, -9.0, 0.0)]
        {
            assert!(!map.is_valid(st), "{st:?}");
        }
        assert!(map.is_valid(SwingTwist::new(0.0, 0.0, 0.0)) && map.is_valid(SwingTwist::new(0.0, 0.0, 3.1)));
        let empty = LookupMapBuilder::new(Grid::PAPER).build();
        assert!(!empty.is_valid(SwingTwist::IDENTITY) && empty.twist_intervals(0.0, 0.0).is_empty());
    }

    #[test]
    fn every_sample_of_an_unsmoothed_bin_is_valid() {
        // A lone bin is smoothed only with itself: its own samples stay valid.
        let mut b = LookupMapBuilder::new(Grid::PAPER);
        for t in [-50.0, 10.0, 80.0] {
            b.add(deg(-100.5, 45.5, t));
        }
        let m = b.build();
        for t in [-50.0, 10.0, 80.0] {
            assert!(m.is_valid(deg(-100.5, 45.5, t)));
        }
        assert!((m.cube_fraction() - (1.0 / 360.0f64).powi(2) * 130.0 / 360.0).abs() < 1e-9);
        assert_eq!(m.twist_range().map(|(a, b)| (a.to_degrees().round(), b.to_degrees().round())), Some((-50.0, 80.0)));
    }
}
