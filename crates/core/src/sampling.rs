//! Synthetic labelled samples (paper §4.1–4.2) and samplers for evaluation.
//!
//! The paper samples `(s1, s2, tau)` uniformly in the cube `[−180°, 180°)³` and labels each
//! sample with `isValid` (Eq. 6); it keeps 25 % valid / 75 % invalid sets, takes a balanced
//! 50/50 subset and splits it 70/15/15 into train, validation and test. The cube is not uniform
//! on SO(3) (swings beyond π alias), so [`uniform_so3`] and [`near_boundary`] serve evaluation,
//! and [`uniform_so3`] and [`near_region`] draw the training samples of calibrated limits
//! ([`Sampling::Region`]).
//!
//! Everything is seeded and deterministic: the same seed gives the same samples on every
//! machine and thread count ([`rng`], [`stream`]).

use crate::lookup_map::{LimitsMode, LookupMap};
use crate::swing_twist::{Composition, SwingTwist};
use glam::Quat;
use rand::seq::SliceRandom;
use rand::{Rng, RngExt, SeedableRng};
use std::f32::consts::{PI, TAU};

/// The generator the crate's samplers are seeded with: PCG-64 (MCG variant, `rand_pcg`),
/// small and fast, its output fixed for a seed on every platform.
pub type SampleRng = rand_pcg::Pcg64Mcg;

/// The generator of `seed`.
#[must_use]
pub fn rng(seed: u64) -> SampleRng {
    SampleRng::seed_from_u64(seed)
}

/// The generator of stream `stream` of `seed`: independent generators for parallel work,
/// so that a job's samples do not depend on which thread runs it.
#[must_use]
pub fn stream(seed: u64, stream: u64) -> SampleRng {
    // SplitMix64's finaliser of the pair: distinct pairs give unrelated seeds.
    let mut z = seed ^ stream.wrapping_mul(0x9E37_79B9_7F4A_7C15).rotate_left(29);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    SampleRng::seed_from_u64(z ^ (z >> 31))
}

/// A sample uniform in the cube `[−π, π)³` (the paper's synthetic sampling).
#[must_use]
pub fn uniform_cube<R: Rng + ?Sized>(rng: &mut R) -> SwingTwist {
    SwingTwist::new(rng.random_range(-PI..PI), rng.random_range(-PI..PI), rng.random_range(-PI..PI))
}

/// A rotation uniform on SO(3) (Shoemake's method), as swing-twist maps.
///
/// SO(3)-uniformity is invariant under the change to a joint frame, so these maps are uniform
/// for any joint.
#[must_use]
pub fn uniform_so3<R: Rng + ?Sized>(rng: &mut R) -> SwingTwist {
    let (u1, u2, u3): (f32, f32, f32) = (rng.random(), rng.random(), rng.random());
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    let q = Quat::from_xyzw(a * (TAU * u2).sin(), a * (TAU * u2).cos(), b * (TAU * u3).sin(), b * (TAU * u3).cos());
    SwingTwist::from_unit_quat(q.normalize(), Composition::Intrinsic)
}

/// A standard normal deviate (Box–Muller).
#[must_use]
pub fn normal<R: Rng + ?Sized>(rng: &mut R) -> f32 {
    let (u1, u2): (f32, f32) = (1.0 - rng.random::<f32>(), rng.random());
    (-2.0 * u1.ln()).sqrt() * (TAU * u2).cos()
}

/// A bin of `map` that allows a twist, uniform over such bins, and one of its twist
/// intervals, uniform over the bin's; `None` for an empty map.
fn random_interval<R: Rng + ?Sized>(map: &LookupMap, rng: &mut R) -> Option<(usize, [f32; 2])> {
    let b = map.valid_bin(rng.random_range(0..map.occupied_bins().max(1)))?;
    let intervals = map.bin_intervals(b);
    intervals.get(rng.random_range(0..intervals.len().max(1))).map(|&iv| (b, iv))
}

/// Spread of [`near_region`]'s samples around the region, degrees: swing, twist.
pub const NEAR_REGION_SD_DEG: [f32; 2] = [12.0, 24.0];

/// A sample in and around `map`'s valid region: a point uniform in a random bin that allows a
/// twist and one of its intervals, moved by a normal deviate of [`NEAR_REGION_SD_DEG`] (swings
/// clamped to `[−π, π]`, the twist wrapped). About half such samples are valid for a compact
/// region; they cover its surroundings at the scale of a joint's spread between people.
/// Returns `None` for an empty map.
#[must_use]
pub fn near_region<R: Rng + ?Sized>(map: &LookupMap, rng: &mut R) -> Option<SwingTwist> {
    let (b, [lo, hi]) = random_interval(map, rng)?;
    let (i1, i2) = map.grid().axes_of(b);
    let (c1, c2) = map.grid().corner_deg(i1, i2);
    let (w1, w2) = map.grid().size_deg(i1, i2);
    let [swing_sd, twist_sd] = NEAR_REGION_SD_DEG;
    let mut swing =
        |c: f32, w: f32| (c + w * rng.random::<f32>() + swing_sd * normal(rng)).clamp(-180.0, 180.0).to_radians();
    let (s1, s2) = (swing(c1, w1), swing(c2, w2));
    let tau = lo + (hi - lo) * rng.random::<f32>() + twist_sd.to_radians() * normal(rng);
    Some(SwingTwist::new(s1, s2, (tau + PI).rem_euclid(TAU) - PI))
}

/// A sample near the boundary of `map`'s valid region: a random bin that allows a twist, its
/// swing jittered by up to two bins and its twist drawn within 15° of an end of one of the
/// bin's intervals (wrapped to `[−π, π)`). An end at ±π where the bin's twist continues
/// across ±π is no boundary, so the interval's other end is taken; a bin that allows every
/// twist has none, and its twist is uniform (the swing jitter then crosses the boundary).
/// The share of valid samples depends on the map: 30–40 % for the shipped Human3.6M 1° paper
/// maps, where a jittered swing often lands in one of their one-bin voids, and 46–60 % for the
/// Human3.6M calibrated maps (`train eval --json`, `boundary_valid`). Returns `None` for an empty map.
#[must_use]
pub fn near_boundary<R: Rng + ?Sized>(map: &LookupMap, rng: &mut R) -> Option<SwingTwist> {
    let (b, [lo, hi]) = random_interval(map, rng)?;
    let grid = map.grid();
    let (i1, i2) = grid.axes_of(b);
    let (c1, c2) = grid.corner_deg(i1, i2);
    let w = grid.bin_deg();
    let s1 = (c1 + rng.random_range(-2.0 * w..3.0 * w)).clamp(-180.0, 180.0).to_radians();
    let s2 = (c2 + rng.random_range(-2.0 * w..3.0 * w)).clamp(-180.0, 180.0).to_radians();
    let margin = 15f32.to_radians();
    let intervals = map.bin_intervals(b);
    let lo_is_end = !(lo <= -PI && intervals.iter().any(|iv| iv[1] >= PI));
    let hi_is_end = !(hi >= PI && intervals.iter().any(|iv| iv[0] <= -PI));
    let first = rng.random::<bool>();
    let tau = match (lo_is_end, hi_is_end) {
        (true, true) => (if first { lo } else { hi }) + rng.random_range(-margin..margin),
        (true, false) => lo + rng.random_range(-margin..margin),
        (false, true) => hi + rng.random_range(-margin..margin),
        (false, false) => rng.random_range(-PI..PI),
    };
    Some(SwingTwist::new(s1, s2, (tau + PI).rem_euclid(TAU) - PI))
}

/// Where the synthetic samples that train a discriminator are drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Sampling {
    /// Uniform in the cube `[−π, π)³`, as the paper (§4.2): for the paper's maps.
    Cube,
    /// Half uniform on SO(3), half [`near_region`]: for calibrated limits, whose regions the
    /// cube's samples teach a discriminator too coarsely (the cube oversamples large swings
    /// and seldom lands near a small region).
    Region,
}

crate::named::named!(Sampling, "sampling" {
    Cube => "cube",
    Region => "region",
});

impl Sampling {
    /// The sampling of the training samples of limits made by `mode`.
    #[must_use]
    pub fn of(mode: LimitsMode) -> Self {
        match mode {
            LimitsMode::Paper => Self::Cube,
            LimitsMode::Calibrated => Self::Region,
        }
    }

    /// One sample for `map`.
    #[must_use]
    pub fn sample<R: Rng + ?Sized>(self, map: &LookupMap, rng: &mut R) -> SwingTwist {
        match self {
            Self::Cube => uniform_cube(rng),
            Self::Region => {
                let near = if rng.random::<bool>() { near_region(map, rng) } else { None };
                near.unwrap_or_else(|| uniform_so3(rng))
            }
        }
    }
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

/// The paper's sampled sets before balancing (§4.2): samples labelled by `isValid`, a quarter
/// valid and three quarters invalid (Fig. 4 shows such a set).
#[derive(Clone, Debug, PartialEq)]
pub struct SampledSets {
    /// Valid samples, in the order drawn.
    pub valid: Vec<Labelled>,
    /// Invalid samples, in the order drawn.
    pub invalid: Vec<Labelled>,
}

impl SampledSets {
    /// Draws samples of `sampling` labelled by `map` until it holds `⌊total/4⌋` valid and
    /// `total − ⌊total/4⌋` invalid ones. Stops after `400 · total` tries, so a map with almost
    /// no valid volume yields fewer valid samples instead of hanging.
    #[must_use]
    pub fn draw<R: Rng + ?Sized>(map: &LookupMap, total: usize, sampling: Sampling, rng: &mut R) -> Self {
        let want_valid = total / 4;
        let want_invalid = total - want_valid;
        let (mut valid, mut invalid) = (Vec::with_capacity(want_valid), Vec::with_capacity(want_invalid));
        let mut tries = 0usize;
        while (valid.len() < want_valid || invalid.len() < want_invalid) && tries < 400 * total.max(1) {
            tries += 1;
            let st = sampling.sample(map, rng);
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
    /// Draws the 25 % valid / 75 % invalid [`SampledSets`] of `total` samples of the sampling
    /// of `map`'s mode ([`Sampling::of`]), takes the
    /// balanced subset (all `total/4` valid samples and as many invalid ones drawn at random),
    /// shuffles it and splits it 70/15/15.
    ///
    /// The balanced subset has `2 · ⌊total/4⌋` samples (fewer for a map with almost no valid
    /// volume, see [`SampledSets::draw`]).
    #[must_use]
    pub fn generate(map: &LookupMap, total: usize, seed: u64) -> Self {
        let mut rng = rng(seed);
        let sampling = Sampling::of(map.mode());
        let SampledSets { valid, mut invalid } = SampledSets::draw(map, total, sampling, &mut rng);
        // Balanced subset: every valid sample and as many invalid ones chosen at random.
        invalid.shuffle(&mut rng);
        let n = valid.len().min(invalid.len());
        let mut subset: Vec<Labelled> = valid.into_iter().take(n).chain(invalid.into_iter().take(n)).collect();
        subset.shuffle(&mut rng);
        let n_train = subset.len() * 70 / 100;
        let n_val = subset.len() * 15 / 100;
        let test = subset.split_off(n_train + n_val);
        let validation = subset.split_off(n_train);
        Self { train: subset, validation, test }
    }
}

/// Labels `n` samples drawn by `sample` with `map`.
#[must_use]
pub fn labelled<R: Rng + ?Sized>(
    map: &LookupMap,
    n: usize,
    rng: &mut R,
    mut sample: impl FnMut(&mut R) -> SwingTwist,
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
    use crate::bins::Grid;
    use crate::lookup_map::LookupMapBuilder;

    fn blob_map() -> LookupMap {
        let mut b = LookupMapBuilder::new(Grid::PAPER);
        let mut rng = rng(7);
        for _ in 0..200_000 {
            let s1 = rng.random_range(-1.0..1.0);
            let s2 = rng.random_range(-0.5..0.8);
            b.add(SwingTwist::new(s1, s2, rng.random_range(-1.0..0.5 + s1)));
        }
        b.build()
    }

    #[test]
    fn generators_are_seeded_and_streams_differ() {
        let (mut a, mut b) = (rng(42), rng(42));
        let xs: Vec<f32> = (0..100_000).map(|_| a.random()).collect();
        assert!(xs.iter().all(|&x| x == b.random::<f32>()));
        let mean = xs.iter().sum::<f32>() / xs.len() as f32;
        assert!((mean - 0.5).abs() < 0.005, "{mean}");
        assert_ne!(stream(1, 0).next_u64(), stream(1, 1).next_u64());
        assert_ne!(stream(1, 0).next_u64(), stream(2, 0).next_u64());
        assert_eq!(stream(3, 9).next_u64(), stream(3, 9).next_u64());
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
        let sets = SampledSets::draw(&map, 10_001, Sampling::Cube, &mut rng(11));
        assert_eq!((sets.valid.len(), sets.invalid.len()), (2500, 7501));
        assert!(sets.valid.iter().all(|l| l.valid && map.is_valid(l.st)));
        assert!(sets.invalid.iter().all(|l| !l.valid && !map.is_valid(l.st)));
        let in_cube = |l: &&Labelled| l.st.to_array().iter().all(|v| (-PI..PI).contains(v));
        assert!(sets.valid.iter().chain(&sets.invalid).all(|l| in_cube(&l)));
        // An empty map has no valid volume: the draw stops instead of hanging.
        let empty = LookupMapBuilder::new(Grid::PAPER).build();
        let none = SampledSets::draw(&empty, 100, Sampling::Cube, &mut rng(1));
        assert_eq!((none.valid.len(), none.invalid.len()), (0, 75));
    }

    #[test]
    fn so3_sampler_is_uniform_in_angle() {
        // Uniform on SO(3): the rotation angle ω has density (1 − cos ω)/π on [0, π], so
        // P(ω < π/2) = (π/2 − 1)/π ≈ 0.1817.
        let mut rng = rng(5);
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
        let mut rng = rng(9);
        let s = labelled(&map, 20_000, &mut rng, |r| near_boundary(&map, r).unwrap());
        let frac = s.iter().filter(|l| l.valid).count() as f32 / s.len() as f32;
        assert!((0.25..0.75).contains(&frac), "{frac}");
        assert!(near_boundary(&LookupMapBuilder::new(Grid::PAPER).build(), &mut rng).is_none());
    }

    #[test]
    fn near_boundary_skips_the_seam_at_pi() {
        // Calibrated limits around tau = π: every bin's twist runs are split at ±π, which is
        // no boundary. Clamping to ±π used to pile valid samples there.
        let mut rng = rng(4);
        let subject = |name: &str, rng: &mut SampleRng| crate::SubjectCounts {
            name: name.to_owned(),
            counts: crate::VoxelCounts::from_samples((0..20_000).map(|_| {
                let tau = PI + 0.3 * normal(rng);
                SwingTwist::new(0.2 * normal(rng), 0.2 * normal(rng), (tau + PI).rem_euclid(TAU) - PI)
            })),
        };
        let subjects = [subject("A", &mut rng), subject("B", &mut rng)];
        let c = crate::calibrate(&subjects, &crate::CalibrationOptions::default()).unwrap();
        let map = LookupMap::from_calibration(c, 40_000);
        let split = map.valid_bins().filter(|(_, iv)| iv.len() >= 2 && iv[0][0] <= -PI).count();
        assert!(split > 20, "{split} bins split at ±π");
        let taus: Vec<f32> = (0..20_000).map(|_| near_boundary(&map, &mut rng).unwrap().tau).collect();
        assert!(taus.iter().all(|t| (-PI..PI).contains(t)));
        // Within 15° of a real end, which lies at least a few voxels from ±π.
        let seam = taus.iter().filter(|t| t.abs() > PI - 1f32.to_radians()).count();
        assert!(seam < taus.len() / 100, "{seam} of {} samples at the seam", taus.len());
    }

    #[test]
    fn region_sampling_is_half_so3_half_near_the_region() {
        assert_eq!(
            (Sampling::of(LimitsMode::Paper), Sampling::of(LimitsMode::Calibrated)),
            (Sampling::Cube, Sampling::Region)
        );
        let map = blob_map();
        let mut rng = rng(13);
        let s = labelled(&map, 40_000, &mut rng, |r| Sampling::Region.sample(&map, r));
        // The blob holds under 2 % of the cube: near-region samples (about half valid) give
        // nearly all the valid ones, so about a quarter of the whole.
        let frac = s.iter().filter(|l| l.valid).count() as f32 / s.len() as f32;
        assert!((0.15..0.4).contains(&frac), "{frac}");
        let cube = labelled(&map, 40_000, &mut rng, |r| Sampling::Cube.sample(&map, r));
        assert!(
            cube.iter().filter(|l| l.valid).count() * 10 < s.iter().filter(|l| l.valid).count(),
            "cube samples rarely hit the blob"
        );
        // An empty map falls back to SO(3) samples.
        let empty = LookupMapBuilder::new(Grid::PAPER).build();
        assert!(Sampling::Region.sample(&empty, &mut rng).to_array().iter().all(|v| v.abs() <= PI));
    }
}
