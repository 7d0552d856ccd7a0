//! Look-up maps over swing space (paper §4.1, Eqs. 3–6; DESIGN.md §4).
//!
//! A square grid over `s1, s2 ∈ [−180°, 180°]` (1° bins by default, Eq. 3) records which swing
//! bins real data occupies (Eq. 4) and the twist interval `[inf τ, sup τ]` of each occupied bin
//! (Eq. 5). The interval surfaces are smoothed by a 3×3 Gaussian masked to occupied bins, and
//! [`LookupMap::is_valid`] is Eq. (6).
//!
//! Building streams: a [`LookupMapBuilder`] keeps per-bin counts and bounds (constant memory in
//! the number of frames), and two builders [`merge`](LookupMapBuilder::merge) into the builder
//! of the union of their samples, so files can be read in parallel.

use crate::swing_twist::SwingTwist;
use std::f32::consts::PI;

/// The binning of swing space: `bins × bins` square bins of `bin_deg` degrees over
/// `[−180°, 180°]²`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Grid {
    /// Bin edge length in degrees.
    pub bin_deg: f32,
    /// Bins along each axis (`ceil(360 / bin_deg)`).
    pub bins: u32,
}

impl Grid {
    /// The grid with bins of `bin_deg` degrees (the last bin of an axis may be narrower when
    /// `bin_deg` does not divide 360).
    ///
    /// # Panics
    /// If `bin_deg` is not in `(0, 360]`.
    #[must_use]
    pub fn new(bin_deg: f32) -> Self {
        assert!(bin_deg > 0.0 && bin_deg <= 360.0, "bin size {bin_deg}° must be in (0, 360]");
        Self { bin_deg, bins: (360.0 / bin_deg).ceil() as u32 }
    }

    /// Number of bins in the grid.
    #[must_use]
    pub fn len(self) -> usize {
        (self.bins * self.bins) as usize
    }

    /// Always false.
    #[must_use]
    pub fn is_empty(self) -> bool {
        self.bins == 0
    }

    /// The bin index along one axis of an angle in radians (Eq. 3), clamped to the grid.
    #[must_use]
    #[inline]
    pub fn axis_bin(self, s: f32) -> u32 {
        // The saturating cast floors non-negative values and sends negatives and NaN to 0
        // (no libm call, as `floor` would be on baseline x86-64); the clamp keeps s = +180°
        // in the last bin.
        (((s.to_degrees() + 180.0) / self.bin_deg) as u32).min(self.bins - 1)
    }

    /// The flat index (`i2 · bins + i1`) of the bin of a swing `(s1, s2)` in radians.
    #[must_use]
    #[inline]
    pub fn bin(self, s1: f32, s2: f32) -> usize {
        (self.axis_bin(s2) * self.bins + self.axis_bin(s1)) as usize
    }

    /// The lower-left corner `(s1, s2)` in degrees of bin `(i1, i2)`.
    #[must_use]
    pub fn corner_deg(self, i1: u32, i2: u32) -> (f32, f32) {
        (-180.0 + i1 as f32 * self.bin_deg, -180.0 + i2 as f32 * self.bin_deg)
    }
}

impl Default for Grid {
    fn default() -> Self {
        Self::new(1.0)
    }
}

/// The resolution of the twist moments a builder sums: 2⁻¹⁶ rad. Squares of twists up to π
/// in this unit fit 4·10⁸ samples a bin in a `u64`.
pub const MOMENT_UNIT: f32 = 1.0 / 65536.0;

/// `x.round() as i64` (halves away from zero, saturating) without the libm call that
/// `round` is on baseline x86-64: the truncation's remainder `x − trunc(x)` is exact.
#[inline]
fn round_to_i64(x: f32) -> i64 {
    let t = x as i64;
    let rest = x - t as f32;
    if rest >= 0.5 {
        t.saturating_add(1)
    } else if rest <= -0.5 {
        t.saturating_sub(1)
    } else {
        t
    }
}

/// Bins per side of a builder's storage tile: 16° tiles at the default 1° bins.
const TILE: u32 = 16;

/// What a builder keeps per bin.
#[derive(Clone, Copy, Debug, PartialEq)]
struct BinAcc {
    count: u32,
    tau_min: f32,
    tau_max: f32,
    /// Σ tau and Σ tau² in units of [`MOMENT_UNIT`] rad, for the robust mode's pooled twist
    /// moments. Integers, so that merging in any order gives the same bits.
    tau_sum: i64,
    tau_sumsq: u64,
}

impl BinAcc {
    const EMPTY: Self = Self { count: 0, tau_min: f32::INFINITY, tau_max: f32::NEG_INFINITY, tau_sum: 0, tau_sumsq: 0 };

    #[inline]
    fn add(&mut self, tau: f32) {
        self.count = self.count.saturating_add(1);
        self.tau_min = self.tau_min.min(tau);
        self.tau_max = self.tau_max.max(tau);
        let t = round_to_i64(tau / MOMENT_UNIT);
        self.tau_sum += t;
        self.tau_sumsq = self.tau_sumsq.saturating_add(t.unsigned_abs() * t.unsigned_abs());
    }

    fn merge(&mut self, other: &Self) {
        self.count = self.count.saturating_add(other.count);
        self.tau_min = self.tau_min.min(other.tau_min);
        self.tau_max = self.tau_max.max(other.tau_max);
        self.tau_sum += other.tau_sum;
        self.tau_sumsq = self.tau_sumsq.saturating_add(other.tau_sumsq);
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
        let tiles_per_side = grid.bins.div_ceil(TILE);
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

    /// Adds one sample (Eqs. 4–5). Non-finite samples are ignored.
    #[inline]
    pub fn add(&mut self, st: SwingTwist) {
        if !(st.s1.is_finite() && st.s2.is_finite() && st.tau.is_finite()) {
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

    /// The look-up map of the samples added, with the paper's masked 3×3 Gaussian smoothing.
    #[must_use]
    pub fn build(&self) -> LookupMap {
        self.build_with(Smoothing::Gaussian3x3)
    }

    /// The look-up map of the samples added, with the given smoothing.
    #[must_use]
    pub fn build_with(&self, smoothing: Smoothing) -> LookupMap {
        LookupMap::from_raw(self.grid, self.raw_bins(), self.samples, smoothing)
    }

    /// The occupied bins as observed, sorted by index.
    #[must_use]
    pub fn raw_bins(&self) -> Vec<RawBin> {
        let unit = f64::from(MOMENT_UNIT);
        let mut bins = Vec::new();
        for (t, tile) in self.tiles.iter().enumerate() {
            let Some(tile) = tile else { continue };
            let (t1, t2) = (t as u32 % self.tiles_per_side, t as u32 / self.tiles_per_side);
            for (k, acc) in tile.iter().enumerate().filter(|(_, a)| a.count > 0) {
                let (i1, i2) = (t1 * TILE + k as u32 % TILE, t2 * TILE + k as u32 / TILE);
                let n = f64::from(acc.count);
                let mean = acc.tau_sum as f64 * unit / n;
                let var = (acc.tau_sumsq as f64 * unit * unit / n - mean * mean).max(0.0);
                bins.push(RawBin {
                    index: i2 * self.grid.bins + i1,
                    count: acc.count,
                    tau_min: acc.tau_min,
                    tau_max: acc.tau_max,
                    tau_mean: mean as f32,
                    tau_sd: var.sqrt() as f32,
                });
            }
        }
        bins.sort_unstable_by_key(|b| b.index);
        bins
    }
}

/// One occupied bin as observed, before smoothing.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RawBin {
    /// Flat bin index (`i2 · bins + i1`).
    pub index: u32,
    /// Samples in the bin.
    pub count: u32,
    /// Smallest twist seen, radians (Eq. 5's inf).
    pub tau_min: f32,
    /// Largest twist seen, radians (Eq. 5's sup).
    pub tau_max: f32,
    /// Mean twist, radians.
    pub tau_mean: f32,
    /// Standard deviation of the twist, radians.
    pub tau_sd: f32,
}

/// How a map turns observed twist intervals into the bounds [`LookupMap::is_valid`] uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Smoothing {
    /// The paper's method (§4.1): a 3×3 Gaussian over the `tau_min` and `tau_max` surfaces,
    /// masked to occupied bins.
    #[default]
    Gaussian3x3,
    /// The robust mode: twist moments pooled over neighbouring bins ([`crate::robust`]).
    Pooled(crate::robust::RobustParams),
}

/// A look-up map: occupancy and smoothed twist bounds per swing bin (Eqs. 3–6).
///
/// Stored sparsely (occupied bins and the smoothing) in model files, the bounds derived again on
/// load; queried through a dense table.
#[derive(Clone, Debug, PartialEq)]
pub struct LookupMap {
    grid: Grid,
    raw: Vec<RawBin>,
    samples: u64,
    smoothing: Smoothing,
    /// Dense `[lo, hi]` per bin; `lo > hi` for a bin without a twist interval.
    bounds: Vec<[f32; 2]>,
}

/// The 3×3 Gaussian kernel (σ ≈ 0.85 bins): centre 4, edges 2, corners 1 (sum 16).
const KERNEL: [[f32; 3]; 3] = [[1.0, 2.0, 1.0], [2.0, 4.0, 2.0], [1.0, 2.0, 1.0]];

impl LookupMap {
    /// The map of raw occupied bins (sorted by index and deduplicated here) with the twist
    /// bounds that `smoothing` derives from them.
    ///
    /// # Panics
    /// If a bin index is outside the grid.
    #[must_use]
    pub fn from_raw(grid: Grid, mut raw: Vec<RawBin>, samples: u64, smoothing: Smoothing) -> Self {
        raw.sort_by_key(|b| b.index);
        raw.dedup_by_key(|b| b.index);
        let bounds = match smoothing {
            Smoothing::Gaussian3x3 => gaussian_3x3(grid, &raw),
            Smoothing::Pooled(params) => crate::robust::pooled_bounds(grid, &raw, params),
        };
        Self { grid, raw, samples, smoothing, bounds }
    }

    /// A map whose bounds were derived elsewhere from `raw` (sorted, unique) with `smoothing`.
    pub(crate) fn from_parts(
        grid: Grid,
        raw: Vec<RawBin>,
        samples: u64,
        smoothing: Smoothing,
        bounds: Vec<[f32; 2]>,
    ) -> Self {
        Self { grid, raw, samples, smoothing, bounds }
    }

    /// How the bounds were derived from the raw bins.
    #[must_use]
    pub fn smoothing(&self) -> Smoothing {
        self.smoothing
    }

    /// Number of bins with a twist interval: the occupied bins for the paper's smoothing, more
    /// for the robust mode, which also fills voids.
    #[must_use]
    pub fn valid_bins(&self) -> usize {
        self.bounds.iter().filter(|[lo, hi]| lo <= hi).count()
    }

    /// The fraction of SO(3) (Haar measure) this map accepts, computed from the bounds.
    ///
    /// In intrinsic swing-twist coordinates the Haar measure factorises into the swing
    /// direction's area on the sphere, `sin θ / θ · ds1 ds2` with `θ = |(s1, s2)|` (zero beyond
    /// `θ = π`, where no rotation lies), times `dτ / 2π`; the total is `4π`. Each bin's swing
    /// measure is integrated at 4×4 points.
    #[must_use]
    pub fn so3_volume(&self) -> f64 {
        let bin = f64::from(self.grid.bin_deg).to_radians();
        let n = self.grid.bins;
        let mut total = 0.0;
        for (b, &[lo, hi]) in self.bounds.iter().enumerate() {
            if lo > hi {
                continue;
            }
            let (i1, i2) = (b as u32 % n, b as u32 / n);
            let (c1, c2) = self.grid.corner_deg(i1, i2);
            let (c1, c2) = (f64::from(c1).to_radians(), f64::from(c2).to_radians());
            let w1 = (std::f64::consts::PI - c1).min(bin);
            let w2 = (std::f64::consts::PI - c2).min(bin);
            let mut area = 0.0;
            for a in 0..4 {
                for c in 0..4 {
                    let s1 = c1 + (f64::from(a) + 0.5) * w1 / 4.0;
                    let s2 = c2 + (f64::from(c) + 0.5) * w2 / 4.0;
                    let theta = s1.hypot(s2);
                    area += if theta < 1e-12 {
                        1.0
                    } else if theta < std::f64::consts::PI {
                        theta.sin() / theta
                    } else {
                        0.0
                    };
                }
            }
            let twist = (f64::from(hi.min(PI)) - f64::from(lo.max(-PI))).max(0.0);
            total += area / 16.0 * w1 * w2 * twist;
        }
        total / (4.0 * std::f64::consts::PI * 2.0 * std::f64::consts::PI)
    }

    /// The grid.
    #[must_use]
    pub fn grid(&self) -> Grid {
        self.grid
    }

    /// The occupied bins as observed (sorted by index).
    #[must_use]
    pub fn raw_bins(&self) -> &[RawBin] {
        &self.raw
    }

    /// Samples the map was built from.
    #[must_use]
    pub fn samples(&self) -> u64 {
        self.samples
    }

    /// Number of occupied bins.
    #[must_use]
    pub fn occupied_bins(&self) -> usize {
        self.raw.len()
    }

    /// The fraction of the grid's bins that are occupied.
    #[must_use]
    pub fn occupied_fraction(&self) -> f64 {
        self.raw.len() as f64 / self.grid.len() as f64
    }

    /// The fraction of the swing disk `|(s1, s2)| ≤ π`, where every swing lies, that the
    /// occupied bins cover (by area; bins straddling the rim count whole).
    #[must_use]
    pub fn swing_disk_fraction(&self) -> f64 {
        let bin = f64::from(self.grid.bin_deg);
        let area: f64 = self
            .raw
            .iter()
            .map(|b| {
                let (c1, c2) = self.grid.corner_deg(b.index % self.grid.bins, b.index / self.grid.bins);
                (180.0 - f64::from(c1)).min(bin) * (180.0 - f64::from(c2)).min(bin)
            })
            .sum();
        area / (std::f64::consts::PI * 180.0 * 180.0)
    }

    /// Whether the swing bin of `(s1, s2)` (radians) is occupied (Eq. 4).
    #[must_use]
    #[inline]
    pub fn is_occupied(&self, s1: f32, s2: f32) -> bool {
        let [lo, hi] = self.bounds[self.grid.bin(s1, s2)];
        lo <= hi
    }

    /// The smoothed twist interval `[tau_min, tau_max]` (radians) at swing `(s1, s2)`, or `None`
    /// for an unoccupied bin (Eq. 5 after smoothing).
    #[must_use]
    #[inline]
    pub fn twist_bounds(&self, s1: f32, s2: f32) -> Option<(f32, f32)> {
        let [lo, hi] = self.bounds[self.grid.bin(s1, s2)];
        (lo <= hi).then_some((lo, hi))
    }

    /// The smoothed bounds of bin `index`, `lo > hi` if unoccupied.
    #[must_use]
    pub fn bin_bounds(&self, index: usize) -> [f32; 2] {
        self.bounds[index]
    }

    /// Eq. (6): the swing bin is occupied and `tau` lies in its smoothed twist interval.
    #[must_use]
    #[inline]
    pub fn is_valid(&self, st: SwingTwist) -> bool {
        let [lo, hi] = self.bounds[self.grid.bin(st.s1, st.s2)];
        st.tau >= lo && st.tau <= hi
    }

    /// The smallest and largest smoothed twist over all occupied bins, radians.
    #[must_use]
    pub fn twist_range(&self) -> Option<(f32, f32)> {
        self.raw
            .iter()
            .map(|b| self.bounds[b.index as usize])
            .fold(None, |acc, [lo, hi]| Some(acc.map_or((lo, hi), |(a, b): (f32, f32)| (a.min(lo), b.max(hi)))))
    }

    /// The twist-range volume of the map as a fraction of the `[−π, π]³` cube: the chance
    /// that a cube-uniform sample is valid.
    #[must_use]
    pub fn cube_fraction(&self) -> f64 {
        let bin = f64::from(self.grid.bin_deg).to_radians();
        let total: f64 = self
            .raw
            .iter()
            .map(|b| {
                let [lo, hi] = self.bounds[b.index as usize];
                let (i1, i2) = (b.index % self.grid.bins, b.index / self.grid.bins);
                let w1 = (f64::from(PI) - (-f64::from(PI) + f64::from(i1) * bin)).min(bin);
                let w2 = (f64::from(PI) - (-f64::from(PI) + f64::from(i2) * bin)).min(bin);
                w1 * w2 * f64::from(hi - lo).max(0.0)
            })
            .sum();
        total / (2.0 * f64::from(PI)).powi(3)
    }
}

/// The paper's smoothing (§4.1): each occupied bin's `tau_min` and `tau_max` become the
/// 3×3-Gaussian-weighted means over the occupied bins around it; unoccupied bins neither
/// contribute nor receive.
fn gaussian_3x3(grid: Grid, raw: &[RawBin]) -> Vec<[f32; 2]> {
    let n = grid.bins as i64;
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
        let mut st = s.serialize_struct("LookupMap", 4)?;
        st.serialize_field("grid", &self.grid)?;
        st.serialize_field("samples", &self.samples)?;
        st.serialize_field("smoothing", &self.smoothing)?;
        st.serialize_field("bins", &self.raw)?;
        st.end()
    }
}

/// The most bins per axis a map read from a model file may have: 720 (0.5° bins, the finest
/// `train maps` builds). The file stores occupied bins only, but loading builds a dense table
/// of `bins²` twist bounds, so a grid read from a file is a size cap, not an allocation: 0.05°
/// would ask for 415 MB from a file of a few bytes.
pub const MAX_LOADED_BINS: u32 = 720;

impl<'de> serde::Deserialize<'de> for LookupMap {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(serde::Deserialize)]
        #[serde(rename = "LookupMap")]
        struct Sparse {
            grid: Grid,
            samples: u64,
            smoothing: Smoothing,
            bins: Vec<RawBin>,
        }
        let m = Sparse::deserialize(d)?;
        if !(m.grid.bin_deg > 0.0 && m.grid.bin_deg <= 360.0) || m.grid.bins != Grid::new(m.grid.bin_deg).bins {
            return Err(serde::de::Error::custom(format!("invalid grid {:?}", m.grid)));
        }
        if m.grid.bins > MAX_LOADED_BINS {
            return Err(serde::de::Error::custom(format!(
                "a grid of {0} × {0} bins ({1}°); expected at most {MAX_LOADED_BINS} × {MAX_LOADED_BINS} (bins of 0.5° or more)",
                m.grid.bins, m.grid.bin_deg
            )));
        }
        if let Smoothing::Pooled(p) = m.smoothing
            && !p.is_usable()
        {
            return Err(serde::de::Error::custom(format!("invalid robust parameters {p:?}")));
        }
        let bad_bin = |b: &RawBin| {
            b.index as usize >= m.grid.len()
                || b.count == 0
                || !(b.tau_min.is_finite() && b.tau_max.is_finite() && b.tau_min <= b.tau_max)
        };
        if let Some(b) = m.bins.iter().find(|b| bad_bin(b)) {
            return Err(serde::de::Error::custom(format!("invalid bin {b:?}")));
        }
        // Written sorted and unique: anything else is not a file this crate wrote.
        if let Some(w) = m.bins.windows(2).find(|w| w[0].index >= w[1].index) {
            return Err(serde::de::Error::custom(format!("bins out of order: {} then {}", w[0].index, w[1].index)));
        }
        let counted: u64 = m.bins.iter().map(|b| u64::from(b.count)).sum();
        if counted > m.samples {
            return Err(serde::de::Error::custom(format!("bins count {counted} samples, the map says {}", m.samples)));
        }
        Ok(Self::from_raw(m.grid, m.bins, m.samples, m.smoothing))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn deg(s1: f32, s2: f32, tau: f32) -> SwingTwist {
        SwingTwist::from_degrees(s1, s2, tau)
    }

    #[test]
    fn binning_follows_eq_3() {
        let g = Grid::new(1.0);
        assert_eq!(g.bins, 360);
        assert_eq!(g.axis_bin((-180f32).to_radians()), 0);
        assert_eq!(g.axis_bin((-179.5f32).to_radians()), 0);
        assert_eq!(g.axis_bin(0.0), 180);
        assert_eq!(g.axis_bin(0.5f32.to_radians()), 180);
        assert_eq!(g.axis_bin((-0.5f32).to_radians()), 179);
        assert_eq!(g.axis_bin(PI), 359);
        assert_eq!(g.axis_bin(f32::NAN), 0);
        assert_eq!(Grid::new(7.0).bins, 52);
    }

    #[test]
    fn single_bin_interval_and_validity() {
        let mut b = LookupMapBuilder::new(Grid::default());
        b.add(deg(10.2, 20.7, -30.0));
        b.add(deg(10.9, 20.1, 40.0));
        b.add(deg(10.5, 20.5, 5.0));
        let m = b.build();
        assert_eq!(m.occupied_bins(), 1);
        let (lo, hi) = m.twist_bounds(10.5f32.to_radians(), 20.5f32.to_radians()).unwrap();
        assert!((lo.to_degrees() + 30.0).abs() < 1e-4 && (hi.to_degrees() - 40.0).abs() < 1e-4);
        assert!(m.is_valid(deg(10.1, 20.9, 39.0)));
        assert!(!m.is_valid(deg(10.1, 20.9, 41.0)));
        assert!(!m.is_valid(deg(11.1, 20.9, 0.0)));
        assert_eq!(m.raw_bins()[0].count, 3);
    }

    #[test]
    fn smoothing_is_masked_gaussian() {
        let mut b = LookupMapBuilder::new(Grid::default());
        // Two horizontally adjacent bins: tau_max 10° and 40°, both tau_min 0°.
        b.add(deg(0.5, 0.5, 0.0));
        b.add(deg(0.5, 0.5, 10.0));
        b.add(deg(1.5, 0.5, 0.0));
        b.add(deg(1.5, 0.5, 40.0));
        let m = b.build();
        // Left bin: (4·10 + 2·40) / 6 = 20°; right bin: (4·40 + 2·10) / 6 = 30°.
        let (_, hi) = m.twist_bounds(0.5f32.to_radians(), 0.5f32.to_radians()).unwrap();
        assert!((hi.to_degrees() - 20.0).abs() < 1e-3, "{}", hi.to_degrees());
        let (_, hi) = m.twist_bounds(1.5f32.to_radians(), 0.5f32.to_radians()).unwrap();
        assert!((hi.to_degrees() - 30.0).abs() < 1e-3);
        // Unoccupied neighbours receive nothing.
        assert!(m.twist_bounds(2.5f32.to_radians(), 0.5f32.to_radians()).is_none());
    }

    #[test]
    fn fast_binning_and_rounding_match_floor_and_round() {
        let g = Grid::new(1.0);
        let g7 = Grid::new(7.0);
        let mut x = 0x1234_5678u32;
        for i in 0..200_000u32 {
            // Every kind of f32: a scan of bit patterns and of the swing range.
            x = x.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            for v in [f32::from_bits(x), (i as f32 / 200_000.0 - 0.5) * 7.0, (i as f32 - 100_000.0) * 0.5] {
                assert_eq!(round_to_i64(v), v.round() as i64, "{v:e}");
                for grid in [g, g7] {
                    let k = ((v.to_degrees() + 180.0) / grid.bin_deg).floor();
                    assert_eq!(grid.axis_bin(v), (k.max(0.0) as u32).min(grid.bins - 1), "{v:e}");
                }
            }
        }
    }

    #[test]
    fn swing_disk_fraction_is_the_occupied_area() {
        let mut b = LookupMapBuilder::new(Grid::new(2.0));
        // A 10 × 10-bin square of 2° bins: 400 deg² of the disk's π · 180² deg².
        for i in 0..10 {
            for j in 0..10 {
                b.add(deg(2.0 * i as f32 + 1.0, 2.0 * j as f32 + 1.0, 0.0));
            }
        }
        let want = 400.0 / (std::f64::consts::PI * 180.0 * 180.0);
        assert!((b.build().swing_disk_fraction() - want).abs() < 1e-12);
        // The last bin of 7° bins is narrower (360 = 51 · 7 + 3).
        let mut b = LookupMapBuilder::new(Grid::new(7.0));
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
        let mut all = LookupMapBuilder::new(Grid::new(2.0));
        let mut a = LookupMapBuilder::new(Grid::new(2.0));
        let mut b = LookupMapBuilder::new(Grid::new(2.0));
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
        let mut b = LookupMapBuilder::new(Grid::new(3.0));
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
        let with_bins = |bins: Vec<RawBin>| {
            let m = LookupMap { raw: bins, ..map.clone() };
            crate::model_file::from_bytes::<LookupMap>(path, &crate::model_file::to_bytes(&m).unwrap())
        };
        let mut swapped = map.raw_bins().to_vec();
        swapped.swap(0, 1);
        // postcard drops custom messages: the file is reported as corrupted.
        assert!(with_bins(swapped).unwrap_err().message.contains("corrupted payload"));
        let mut empty = map.raw_bins().to_vec();
        empty[3].count = 0;
        assert!(with_bins(empty).is_err());
        let mut nan = map.raw_bins().to_vec();
        nan[4].tau_max = f32::NAN;
        assert!(with_bins(nan).is_err());
        assert!(with_bins(map.raw_bins().to_vec()).is_ok());
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig { cases: 64, failure_persistence: None, ..Default::default() })]

        /// Builders of any partition of the samples merge, in any order, into the builder of
        /// all of them (the streaming, parallel build relies on it).
        #[test]
        fn merges_of_any_partition_are_the_whole(
            samples in proptest::collection::vec((-3.2f32..3.2, -3.2f32..3.2, -3.2f32..3.2, 0usize..4), 1..400),
            bin in proptest::sample::select(vec![1.0f32, 2.5, 7.0, 45.0]),
        ) {
            let grid = Grid::new(bin);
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
            proptest::prop_assert_eq!(map.raw_bins().iter().map(|b| u64::from(b.count)).sum::<u64>(), samples.len() as u64);
            // Every sample's bin is occupied, and its raw interval holds the sample.
            for &(s1, s2, tau, _) in &samples {
                proptest::prop_assert!(map.is_occupied(s1, s2));
                let raw = map.raw_bins().iter().find(|b| b.index as usize == grid.bin(s1, s2)).unwrap();
                proptest::prop_assert!(raw.tau_min <= tau && tau <= raw.tau_max);
            }
        }
    }

    #[test]
    fn every_sample_of_an_unsmoothed_bin_is_valid() {
        // A lone bin is smoothed only with itself: its own samples stay valid.
        let mut b = LookupMapBuilder::new(Grid::default());
        for t in [-50.0, 10.0, 80.0] {
            b.add(deg(-100.5, 45.5, t));
        }
        let m = b.build();
        for t in [-50.0, 10.0, 80.0] {
            assert!(m.is_valid(deg(-100.5, 45.5, t)));
        }
        assert!((m.cube_fraction() - (1.0 / 360.0f64).powi(2) * 130.0 / 360.0).abs() < 1e-9);
    }
}
