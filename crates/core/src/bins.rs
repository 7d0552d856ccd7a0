//! The binning of swing space (paper Eq. 3) and what a builder observes per bin.

use std::fmt;

/// The binning of swing space: `bins × bins` square bins of `bin_deg` degrees over
/// `s1, s2 ∈ [−180°, 180°]` (paper Eq. 3). The last bin of an axis is narrower when
/// `bin_deg` does not divide 360.
///
/// Bin `(i1, i2)` covers `s1 ∈ [−180° + i1·bin_deg, −180° + (i1 + 1)·bin_deg)` and likewise
/// `s2` (the index is `⌊(s° + 180°) · (1 / bin_deg)⌋` in `f32`, exact for bin sizes that are
/// powers of two such as the paper's 1°); its flat index is `i2 · bins + i1`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    bin_deg: f32,
    /// `1 / bin_deg`: binning multiplies (a division would be most of a query's latency).
    per_deg: f32,
    bins: u32,
}

/// A bin size no grid can have.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridError {
    /// The bin size asked for, degrees.
    pub bin_deg: f32,
}

impl fmt::Display for GridError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "swing bin size {}° is outside {}° to {}°", self.bin_deg, Grid::MIN_BIN_DEG, Grid::MAX_BIN_DEG)
    }
}

impl std::error::Error for GridError {}

impl Grid {
    /// The paper's grid: 1° bins, 360 × 360.
    pub const PAPER: Self = Self::of(1.0);
    /// The calibrated limits' grid: 2° bins, 180 × 180, the swing cells of their voxels
    /// (`Grid::new(2.0)`). Their voxels are counted and judged by this grid's bins, so a
    /// region and its look-up map bin every swing alike.
    pub const CALIBRATED: Self = Self::of(2.0);
    /// The finest bins allowed, degrees (a 720 × 720 grid).
    pub const MIN_BIN_DEG: f32 = 0.5;
    /// The coarsest bins allowed, degrees (a 4 × 4 grid).
    pub const MAX_BIN_DEG: f32 = 90.0;

    /// The grid with bins of `bin_deg` degrees.
    ///
    /// # Errors
    /// [`GridError`] unless `bin_deg` is in `[MIN_BIN_DEG, MAX_BIN_DEG]`.
    pub fn new(bin_deg: f32) -> Result<Self, GridError> {
        if !(Self::MIN_BIN_DEG..=Self::MAX_BIN_DEG).contains(&bin_deg) {
            return Err(GridError { bin_deg });
        }
        Ok(Self::of(bin_deg))
    }

    /// The grid with bins of `bin_deg` degrees, a size [`Self::new`] has checked.
    const fn of(bin_deg: f32) -> Self {
        Self { bin_deg, per_deg: 1.0 / bin_deg, bins: (360.0 / bin_deg).ceil() as u32 }
    }

    /// Bin edge length, degrees.
    #[must_use]
    pub const fn bin_deg(self) -> f32 {
        self.bin_deg
    }

    /// Bins along each axis (`ceil(360 / bin_deg)`).
    #[must_use]
    pub const fn bins(self) -> u32 {
        self.bins
    }

    /// Number of bins in the grid.
    #[must_use]
    pub fn len(self) -> usize {
        (self.bins * self.bins) as usize
    }

    /// Always false: a grid has at least 4 × 4 bins.
    #[must_use]
    pub fn is_empty(self) -> bool {
        self.bins == 0
    }

    /// `1 / bin_deg`.
    #[must_use]
    pub(crate) fn per_deg(self) -> f32 {
        self.per_deg
    }

    /// The bin index along one axis of an angle in radians (Eq. 3), clamped to the grid.
    #[must_use]
    #[inline]
    pub fn axis_bin(self, s: f32) -> u32 {
        // Clamped in f32 (NaN goes to 0, s = +180° to the last bin), then truncated, which
        // floors a non-negative value: no libm call (as `floor` would be on baseline x86-64),
        // and one instruction each in SIMD.
        ((s.to_degrees() + 180.0) * self.per_deg).max(0.0).min((self.bins - 1) as f32) as u32
    }

    /// The flat index (`i2 · bins + i1`) of the bin of a swing `(s1, s2)` in radians.
    #[must_use]
    #[inline]
    pub fn bin(self, s1: f32, s2: f32) -> usize {
        (self.axis_bin(s2) * self.bins + self.axis_bin(s1)) as usize
    }

    /// The axis indices `(i1, i2)` of flat bin `index`.
    #[must_use]
    pub fn axes_of(self, index: usize) -> (u32, u32) {
        (index as u32 % self.bins, index as u32 / self.bins)
    }

    /// The lower-left corner `(s1, s2)` in degrees of bin `(i1, i2)`.
    #[must_use]
    pub fn corner_deg(self, i1: u32, i2: u32) -> (f32, f32) {
        (-180.0 + i1 as f32 * self.bin_deg, -180.0 + i2 as f32 * self.bin_deg)
    }

    /// The edge lengths `(w1, w2)` in degrees of bin `(i1, i2)`: `bin_deg`, less for the last
    /// bin of an axis when `bin_deg` does not divide 360.
    #[must_use]
    pub fn size_deg(self, i1: u32, i2: u32) -> (f32, f32) {
        let (c1, c2) = self.corner_deg(i1, i2);
        ((180.0 - c1).min(self.bin_deg), (180.0 - c2).min(self.bin_deg))
    }

    /// The centre `(s1, s2)` in radians of flat bin `index`.
    #[must_use]
    pub fn centre(self, index: usize) -> (f32, f32) {
        let (i1, i2) = self.axes_of(index);
        let (c1, c2) = self.corner_deg(i1, i2);
        let (w1, w2) = self.size_deg(i1, i2);
        ((c1 + 0.5 * w1).to_radians(), (c2 + 0.5 * w2).to_radians())
    }
}

impl Default for Grid {
    fn default() -> Self {
        Self::PAPER
    }
}

impl serde::Serialize for Grid {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.bin_deg.serialize(s)
    }
}

impl<'de> serde::Deserialize<'de> for Grid {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Self::new(f32::deserialize(d)?).map_err(crate::model_file::invalid)
    }
}

/// One occupied swing bin as observed, before smoothing: what Eqs. (4)–(5) need.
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
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f32::consts::PI;

    #[test]
    fn binning_follows_eq_3() {
        let g = Grid::new(1.0).unwrap();
        assert_eq!((g, g.bins()), (Grid::PAPER, 360));
        assert_eq!(g.axis_bin((-180f32).to_radians()), 0);
        assert_eq!(g.axis_bin((-179.5f32).to_radians()), 0);
        assert_eq!(g.axis_bin(0.0), 180);
        assert_eq!(g.axis_bin(0.5f32.to_radians()), 180);
        assert_eq!(g.axis_bin((-0.5f32).to_radians()), 179);
        assert_eq!(g.axis_bin(PI), 359);
        assert_eq!(g.axis_bin(f32::NAN), 0);
        let g7 = Grid::new(7.0).unwrap();
        assert_eq!(g7.bins(), 52);
        // 360 = 51 · 7 + 3: the last bin is 3° wide.
        assert_eq!(g7.size_deg(51, 0), (3.0, 7.0));
        let (s1, s2) = g7.centre(g7.bin(PI, -PI));
        assert!((s1.to_degrees() - 178.5).abs() < 1e-4 && (s2.to_degrees() + 176.5).abs() < 1e-4);
        for bad in [0.0, 0.49, 90.5, f32::NAN, -1.0] {
            assert_eq!(Grid::new(bad).unwrap_err().bin_deg.to_bits(), bad.to_bits());
        }
    }

    #[test]
    fn binning_by_the_reciprocal_is_division_for_powers_of_two() {
        for bin in [0.5f32, 1.0, 2.0, 4.0, 8.0] {
            let g = Grid::new(bin).unwrap();
            for i in 0..100_000 {
                let deg = -180.0 + 360.0 * i as f32 / 100_000.0;
                let s = deg.to_radians();
                let by_division = (((s.to_degrees() + 180.0) / bin) as u32).min(g.bins() - 1);
                assert_eq!(g.axis_bin(s), by_division, "{bin}° bins at {deg}°");
            }
        }
    }

    #[test]
    fn fast_binning_matches_floor() {
        let grids = [Grid::PAPER, Grid::new(7.0).unwrap()];
        let mut x = 0x1234_5678u32;
        for i in 0..200_000u32 {
            // Every kind of f32: a scan of bit patterns and of the swing range.
            x = x.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            for v in [f32::from_bits(x), (i as f32 / 200_000.0 - 0.5) * 7.0, (i as f32 - 100_000.0) * 0.5] {
                for grid in grids {
                    let k = ((v.to_degrees() + 180.0) * (1.0 / grid.bin_deg())).floor();
                    assert_eq!(grid.axis_bin(v), (k.max(0.0) as u32).min(grid.bins() - 1), "{v:e}");
                }
            }
        }
    }
}
