//! Synthetic labelled samples (paper §4.1–4.2) and samplers for evaluation.
//!
//! The paper samples `(s1, s2, tau)` uniformly in the cube `[−180°, 180°]³` and labels each
//! sample with `isValid` (Eq. 6); it keeps 25 % valid / 75 % invalid sets, takes a balanced
//! 50/50 subset and splits it 70/15/15 into train, validation and test. The cube is not uniform
//! on SO(3) (swings beyond π alias), so [`uniform_so3`] and [`near_boundary`] serve evaluation.
//!
//! Everything is seeded and deterministic: the same seed gives the same samples on every
//! machine and thread count.

use crate::lookup_map::LookupMap;
use crate::swing_twist::{Composition, SwingTwist};
use glam::Quat;
use std::f32::consts::{PI, TAU};

/// A small, fast, seedable generator (xoshiro256++ seeded by SplitMix64).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Rng {
    s: [u64; 4],
}

impl Rng {
    /// A generator seeded with `seed`.
    #[must_use]
    pub fn new(seed: u64) -> Self {
        let mut x = seed;
        let mut next = || {
            x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = x;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        };
        Self { s: [next(), next(), next(), next()] }
    }

    /// A generator for stream `stream` of `seed`: independent streams for parallel work.
    #[must_use]
    pub fn stream(seed: u64, stream: u64) -> Self {
        Self::new(seed ^ stream.wrapping_mul(0xD1B5_4A32_D192_ED03).rotate_left(17))
    }

    /// The next 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[0].wrapping_add(s[3]).rotate_left(23).wrapping_add(s[0]);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// A uniform `f32` in `[0, 1)`.
    #[inline]
    pub fn f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
    }

    /// A uniform `f32` in `[lo, hi)`.
    #[inline]
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.f32()
    }

    /// A uniform index in `0..n` (`n > 0`).
    #[inline]
    pub fn below(&mut self, n: usize) -> usize {
        ((u128::from(self.next_u64()) * n as u128) >> 64) as usize
    }

    /// A standard normal sample (Box–Muller).
    pub fn normal(&mut self) -> f32 {
        let u1 = 1.0 - self.f32();
        let u2 = self.f32();
        (-2.0 * u1.ln()).sqrt() * (TAU * u2).cos()
    }

    /// Shuffles `items` in place (Fisher–Yates).
    pub fn shuffle<T>(&mut self, items: &mut [T]) {
        for i in (1..items.len()).rev() {
            items.swap(i, self.below(i + 1));
        }
    }
}

/// A sample uniform in the cube `[−π, π]³` (the paper's synthetic sampling).
#[must_use]
pub fn uniform_cube(rng: &mut Rng) -> SwingTwist {
    SwingTwist::new(rng.range(-PI, PI), rng.range(-PI, PI), rng.range(-PI, PI))
}

/// A rotation uniform on SO(3) (Shoemake's method), as swing-twist maps.
///
/// SO(3)-uniformity is invariant under the change to a joint frame, so these maps are uniform
/// for any joint.
#[must_use]
pub fn uniform_so3(rng: &mut Rng) -> SwingTwist {
    let (u1, u2, u3) = (rng.f32(), rng.f32(), rng.f32());
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    let q = Quat::from_xyzw(a * (TAU * u2).sin(), a * (TAU * u2).cos(), b * (TAU * u3).sin(), b * (TAU * u3).cos());
    SwingTwist::from_unit_quat(q.normalize(), Composition::Intrinsic)
}

/// A sample near the boundary of `map`'s valid region: a random occupied bin, its swing
/// jittered by up to two bins and its twist drawn within 15° of the bin's interval. About half
/// such samples are valid. Returns `None` for an empty map.
#[must_use]
pub fn near_boundary(map: &LookupMap, rng: &mut Rng) -> Option<SwingTwist> {
    let bins = map.raw_bins();
    if bins.is_empty() {
        return None;
    }
    let grid = map.grid();
    let b = bins[rng.below(bins.len())];
    let [lo, hi] = map.bin_bounds(b.index as usize);
    let (c1, c2) = grid.corner_deg(b.index % grid.bins, b.index / grid.bins);
    let w = grid.bin_deg;
    let s1 = (c1 + rng.range(-2.0 * w, 3.0 * w)).clamp(-180.0, 180.0).to_radians();
    let s2 = (c2 + rng.range(-2.0 * w, 3.0 * w)).clamp(-180.0, 180.0).to_radians();
    let margin = 15f32.to_radians();
    let tau = if rng.f32() < 0.5 { lo + rng.range(-margin, margin) } else { hi + rng.range(-margin, margin) };
    Some(SwingTwist::new(s1, s2, tau.clamp(-PI, PI)))
}

/// A labelled sample: the rotation and whether it is valid.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Labelled {
    /// The rotation.
    pub st: SwingTwist,
    /// Its label (`isValid`, Eq. 6).
    pub valid: bool,
}

/// The paper's synthetic dataset for one joint: balanced and split 70/15/15 (§4.2).
#[derive(Clone, Debug, PartialEq)]
pub struct SyntheticDataset {
    /// 70 % of the balanced subset.
    pub train: Vec<Labelled>,
    /// 15 %.
    pub validation: Vec<Labelled>,
    /// 15 %.
    pub test: Vec<Labelled>,
}

/// The paper's sampled sets before balancing (§4.2): cube-uniform samples labelled by
/// `isValid`, a quarter valid and three quarters invalid (Fig. 4 shows such a set).
#[derive(Clone, Debug, PartialEq)]
pub struct SampledSets {
    /// Valid samples, in the order drawn.
    pub valid: Vec<Labelled>,
    /// Invalid samples, in the order drawn.
    pub invalid: Vec<Labelled>,
}

impl SampledSets {
    /// Draws cube-uniform samples labelled by `map` until it holds `⌊total/4⌋` valid and
    /// `total − ⌊total/4⌋` invalid ones. Stops after `400 · total` tries, so a map with almost
    /// no valid volume yields fewer valid samples instead of hanging.
    #[must_use]
    pub fn draw(map: &LookupMap, total: usize, rng: &mut Rng) -> Self {
        let want_valid = total / 4;
        let want_invalid = total - want_valid;
        let (mut valid, mut invalid) = (Vec::with_capacity(want_valid), Vec::with_capacity(want_invalid));
        let mut tries = 0usize;
        while (valid.len() < want_valid || invalid.len() < want_invalid) && tries < 400 * total.max(1) {
            tries += 1;
            let st = uniform_cube(rng);
            if map.is_valid(st) {
                if valid.len() < want_valid {
                    valid.push(Labelled { st, valid: true });
                }
            } else if invalid.len() < want_invalid {
                invalid.push(Labelled { st, valid: false });
            }
        }
        Self { valid, invalid }
    }
}

impl SyntheticDataset {
    /// Draws the 25 % valid / 75 % invalid [`SampledSets`] of `total` samples, takes the
    /// balanced subset (all `total/4` valid samples and as many invalid ones drawn at random),
    /// shuffles it and splits it 70/15/15.
    ///
    /// The balanced subset has `2 · ⌊total/4⌋` samples (fewer for a map with almost no valid
    /// volume, see [`SampledSets::draw`]).
    #[must_use]
    pub fn generate(map: &LookupMap, total: usize, seed: u64) -> Self {
        let mut rng = Rng::new(seed);
        let SampledSets { valid, mut invalid } = SampledSets::draw(map, total, &mut rng);
        // Balanced subset: every valid sample and as many invalid ones chosen at random.
        rng.shuffle(&mut invalid);
        let n = valid.len().min(invalid.len());
        let mut subset: Vec<Labelled> = valid.into_iter().take(n).chain(invalid.into_iter().take(n)).collect();
        rng.shuffle(&mut subset);
        let n_train = subset.len() * 70 / 100;
        let n_val = subset.len() * 15 / 100;
        let test = subset.split_off(n_train + n_val);
        let validation = subset.split_off(n_train);
        Self { train: subset, validation, test }
    }
}

/// Labels `n` samples drawn by `sample` with `map`.
pub fn labelled(
    map: &LookupMap,
    n: usize,
    rng: &mut Rng,
    mut sample: impl FnMut(&mut Rng) -> SwingTwist,
) -> Vec<Labelled> {
    (0..n)
        .map(|_| {
            let st = sample(rng);
            Labelled { st, valid: map.is_valid(st) }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lookup_map::{Grid, LookupMapBuilder};

    fn blob_map() -> LookupMap {
        let mut b = LookupMapBuilder::new(Grid::default());
        let mut rng = Rng::new(7);
        for _ in 0..200_000 {
            let s1 = rng.range(-1.0, 1.0);
            let s2 = rng.range(-0.5, 0.8);
            b.add(SwingTwist::new(s1, s2, rng.range(-1.0, 0.5 + s1)));
        }
        b.build()
    }

    #[test]
    fn rng_is_deterministic_and_uniform() {
        let mut a = Rng::new(42);
        let mut b = Rng::new(42);
        let xs: Vec<f32> = (0..100_000).map(|_| a.f32()).collect();
        assert!(xs.iter().zip((0..).map(|_| b.f32())).all(|(x, y)| *x == y));
        let mean = xs.iter().sum::<f32>() / xs.len() as f32;
        assert!((mean - 0.5).abs() < 0.005, "{mean}");
        assert!(xs.iter().all(|&x| (0.0..1.0).contains(&x)));
        assert_ne!(Rng::stream(1, 0).next_u64(), Rng::stream(1, 1).next_u64());
    }

    #[test]
    fn dataset_is_balanced_split_and_labelled() {
        let map = blob_map();
        let d = SyntheticDataset::generate(&map, 40_000, 3);
        let all: Vec<_> = d.train.iter().chain(&d.validation).chain(&d.test).collect();
        assert_eq!(all.len(), 20_000);
        assert_eq!(all.iter().filter(|l| l.valid).count(), 10_000);
        assert_eq!((d.train.len(), d.validation.len(), d.test.len()), (14_000, 3_000, 3_000));
        assert!(all.iter().all(|l| map.is_valid(l.st) == l.valid));
        let frac = d.test.iter().filter(|l| l.valid).count() as f32 / d.test.len() as f32;
        assert!((frac - 0.5).abs() < 0.05);
        assert_eq!(d, SyntheticDataset::generate(&map, 40_000, 3));
        assert_ne!(d, SyntheticDataset::generate(&map, 40_000, 4));
    }

    #[test]
    fn sampled_sets_are_a_quarter_valid_and_labelled() {
        let map = blob_map();
        let sets = SampledSets::draw(&map, 10_001, &mut Rng::new(11));
        assert_eq!((sets.valid.len(), sets.invalid.len()), (2500, 7501));
        assert!(sets.valid.iter().all(|l| l.valid && map.is_valid(l.st)));
        assert!(sets.invalid.iter().all(|l| !l.valid && !map.is_valid(l.st)));
        let in_cube = |l: &&Labelled| l.st.to_array().iter().all(|v| (-PI..PI).contains(v));
        assert!(sets.valid.iter().chain(&sets.invalid).all(|l| in_cube(&l)));
        // An empty map has no valid volume: the draw stops instead of hanging.
        let empty = LookupMapBuilder::new(Grid::default()).build();
        let none = SampledSets::draw(&empty, 100, &mut Rng::new(1));
        assert_eq!((none.valid.len(), none.invalid.len()), (0, 75));
    }

    #[test]
    fn so3_sampler_is_uniform_in_angle() {
        // Uniform on SO(3): the rotation angle ω has density (1 − cos ω)/π on [0, π], so
        // P(ω < π/2) = (π/2 − 1)/π ≈ 0.1817.
        let mut rng = Rng::new(5);
        let n = 200_000;
        let below = (0..n)
            .filter(|_| uniform_so3(&mut rng).to_quat(Composition::Intrinsic).to_axis_angle().1 < PI / 2.0)
            .count();
        let p = below as f64 / f64::from(n);
        assert!((p - (std::f64::consts::FRAC_PI_2 - 1.0) / std::f64::consts::PI).abs() < 0.004, "{p}");
    }

    #[test]
    fn near_boundary_is_mixed() {
        let map = blob_map();
        let mut rng = Rng::new(9);
        let s = labelled(&map, 20_000, &mut rng, |r| near_boundary(&map, r).unwrap());
        let frac = s.iter().filter(|l| l.valid).count() as f32 / s.len() as f32;
        assert!((0.25..0.75).contains(&frac), "{frac}");
    }
}
