//! The robust limits mode: twist bounds that generalise to people the map has not seen.
//!
//! The paper's map (§4.1) takes each 1° swing bin's twist interval from the few samples that
//! fall in it, so on an unseen subject its narrow intervals and voids reject many ordinary
//! frames (the paper notes the voids and sparse data, §5). The robust mode pools the twist
//! *moments* of neighbouring bins with a Gaussian of `sigma_bins` bins:
//!
//! - pooled count `W = G * n`, mean `μ = G * Στ / W`, spread `σ_τ = sqrt(G * Στ² / W − μ²)`;
//! - a bin (occupied or a void near occupied ones) gets the interval `μ ± k·σ_τ`, clamped to
//!   `[−π, π]`, where the pooled count `W ≥ min_density` samples;
//! - every occupied bin also keeps its own observed `[inf τ, sup τ]`, so every frame the map
//!   was built from stays valid (the paper's smoothing does not guarantee that).
//!
//! The moments are sums, so a robust map is as mergeable as the paper's; the bounds are
//! recomputed from the stored bins when a model file is loaded.

use crate::bins::{Grid, RawBin};

/// Parameters of the robust mode's pooling.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RobustParams {
    /// Standard deviation of the pooling Gaussian, in bins (truncated at 3σ).
    pub sigma_bins: f32,
    /// Pooled sample count a bin needs to get the pooled interval.
    pub min_density: f32,
    /// Half-width of the pooled interval in pooled standard deviations.
    pub k: f32,
}

impl RobustParams {
    /// Whether the parameters can be used: all finite, `sigma_bins` in `(0, 60]`, the others
    /// non-negative.
    #[must_use]
    pub fn is_usable(self) -> bool {
        self.sigma_bins > 0.0
            && self.sigma_bins <= 60.0
            && self.min_density >= 0.0
            && self.k >= 0.0
            && self.k.is_finite()
            && self.min_density.is_finite()
    }
}

/// Twist moments of a map's bins pooled with a Gaussian over neighbouring bins: the part of
/// the robust mode that depends on `sigma_bins` only, so that many `(min_density, k)` can be
/// tried on one pooling.
#[derive(Clone, Debug, PartialEq)]
pub struct PooledMoments {
    grid: Grid,
    sigma_bins: f32,
    /// The box of bins `[x0, x0 + w) × [y0, y0 + h)` that the pooling reaches.
    x0: usize,
    y0: usize,
    w: usize,
    /// Pooled count, mean and standard deviation per bin of the box.
    count: Vec<f64>,
    mean: Vec<f64>,
    sd: Vec<f64>,
}

impl PooledMoments {
    /// Pools the moments of `raw` (a map's occupied bins) with a Gaussian of `sigma_bins` bins
    /// truncated at 3σ.
    #[must_use]
    pub fn new(grid: Grid, raw: &[RawBin], sigma_bins: f32) -> Self {
        let n = grid.bins() as usize;
        let r = (3.0 * f64::from(sigma_bins)).ceil() as usize;
        // Work in the bounding box of the occupied bins grown by the kernel's reach.
        let (mut a1, mut b1, mut a2, mut b2) = (n, 0, n, 0);
        for b in raw {
            let (i1, i2) = (b.index as usize % n, b.index as usize / n);
            (a1, b1, a2, b2) = (a1.min(i1), b1.max(i1), a2.min(i2), b2.max(i2));
        }
        if raw.is_empty() {
            return Self { grid, sigma_bins, x0: 0, y0: 0, w: 0, count: Vec::new(), mean: Vec::new(), sd: Vec::new() };
        }
        let (x0, x1) = (a1.saturating_sub(r), (b1 + r).min(n - 1));
        let (y0, y1) = (a2.saturating_sub(r), (b2 + r).min(n - 1));
        let (w, h) = (x1 - x0 + 1, y1 - y0 + 1);
        let mut c = vec![0f64; w * h];
        let mut s1 = vec![0f64; w * h];
        let mut s2 = vec![0f64; w * h];
        for b in raw {
            let k = (b.index as usize / n - y0) * w + (b.index as usize % n - x0);
            let (cnt, m, sd) = (f64::from(b.count), f64::from(b.tau_mean), f64::from(b.tau_sd));
            c[k] = cnt;
            s1[k] = cnt * m;
            s2[k] = cnt * (sd * sd + m * m);
        }
        let kernel: Vec<f64> = (0..=2 * r)
            .map(|i| {
                let d = i as f64 - r as f64;
                (-d * d / (2.0 * f64::from(sigma_bins).powi(2))).exp()
            })
            .collect();
        let (count, s1, s2) = (blur(&c, w, h, &kernel), blur(&s1, w, h, &kernel), blur(&s2, w, h, &kernel));
        let mean: Vec<f64> = count.iter().zip(&s1).map(|(&c, &s)| if c > 0.0 { s / c } else { 0.0 }).collect();
        let sd = count
            .iter()
            .zip(&s2)
            .zip(&mean)
            .map(|((&c, &s), &m)| if c > 0.0 { (s / c - m * m).max(0.0).sqrt() } else { 0.0 })
            .collect();
        Self { grid, sigma_bins, x0, y0, w, count, mean, sd }
    }

    /// The grid the pooling was made on.
    #[must_use]
    pub fn grid(&self) -> Grid {
        self.grid
    }

    /// The pooling width, in bins.
    #[must_use]
    pub fn sigma_bins(&self) -> f32 {
        self.sigma_bins
    }

    /// Dense `[lo, hi]` bounds per bin of the grid (`lo > hi` where a bin has none): `μ ± k·σ`
    /// where the pooled count is at least `min_density` (and positive), widened to each
    /// occupied bin's observed interval.
    #[must_use]
    pub fn bounds(&self, raw: &[RawBin], min_density: f32, k: f32) -> Vec<[f32; 2]> {
        let n = self.grid.bins() as usize;
        let mut bounds = vec![[f32::INFINITY, f32::NEG_INFINITY]; self.grid.len()];
        for (i, &c) in self.count.iter().enumerate() {
            if c >= f64::from(min_density) && c > 0.0 {
                let half = f64::from(k) * self.sd[i];
                let (x, y) = (i % self.w, i / self.w);
                // A twist lies in [−π, π]: wider intervals (wrapped twists give large spreads)
                // are clamped to it.
                let pi = std::f64::consts::PI;
                bounds[(self.y0 + y) * n + self.x0 + x] =
                    [(self.mean[i] - half).max(-pi) as f32, (self.mean[i] + half).min(pi) as f32];
            }
        }
        for b in raw {
            let e = &mut bounds[b.index as usize];
            *e = [e[0].min(b.tau_min), e[1].max(b.tau_max)];
        }
        bounds
    }
}

/// Dense `[lo, hi]` bounds per bin of `grid` (`lo > hi` where a bin has none).
pub(crate) fn pooled_bounds(grid: Grid, raw: &[RawBin], p: RobustParams) -> Vec<[f32; 2]> {
    PooledMoments::new(grid, raw, p.sigma_bins).bounds(raw, p.min_density, p.k)
}

/// Separable convolution of a `w × h` grid with `kernel` (odd length), zero outside.
fn blur(v: &[f64], w: usize, h: usize, kernel: &[f64]) -> Vec<f64> {
    let r = kernel.len() / 2;
    let mut tmp = vec![0f64; v.len()];
    for y in 0..h {
        let row = &v[y * w..(y + 1) * w];
        for x in 0..w {
            let lo = x.saturating_sub(r);
            let hi = (x + r).min(w - 1);
            tmp[y * w + x] = (lo..=hi).map(|j| kernel[j + r - x] * row[j]).sum();
        }
    }
    let mut out = vec![0f64; v.len()];
    for y in 0..h {
        let lo = y.saturating_sub(r);
        let hi = (y + r).min(h - 1);
        for j in lo..=hi {
            let k = kernel[j + r - y];
            for x in 0..w {
                out[y * w + x] += k * tmp[j * w + x];
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lookup_map::LookupMapBuilder;
    use crate::swing_twist::SwingTwist;

    const P: RobustParams = RobustParams { sigma_bins: 2.0, min_density: 1.0, k: 2.0 };

    #[test]
    fn keeps_every_sample_and_fills_voids() {
        let mut b = LookupMapBuilder::new(Grid::default());
        // A ring of bins with a void at (0°, 0°); twist uniform in [−20°, 20°].
        for i in 0..4000 {
            let t = i as f32 * 0.01;
            let r = if i % 2 == 0 { 2.5f32 } else { 3.5 };
            b.add(SwingTwist::from_degrees(
                r * t.cos(),
                r * t.sin(),
                40.0 * ((i * 7919) % 1000) as f32 / 1000.0 - 20.0,
            ));
        }
        let paper = b.build();
        let robust = b.build_robust(P);
        assert!(!paper.is_occupied(0.0, 0.0));
        assert!(robust.is_occupied(0.0, 0.0), "the void inside the ring is filled");
        assert!(robust.occupied_bins() > paper.occupied_bins());
        for raw in paper.source().raw_bins() {
            let [lo, hi] = robust.bin_intervals(raw.index as usize)[0];
            assert!(lo <= raw.tau_min && hi >= raw.tau_max, "own interval kept");
        }
        // Pooling once and choosing the rest later gives the same map.
        let pooled = PooledMoments::new(Grid::default(), &b.raw_bins(), P.sigma_bins);
        assert_eq!(b.build_robust_pooled(&pooled, P.min_density, P.k), robust);
        // Far from the data nothing is valid.
        assert!(!robust.is_occupied(0.5, 0.5));
        assert!(robust.so3_volume() > paper.so3_volume());
    }

    #[test]
    fn so3_volume_matches_uniform_sampling() {
        use crate::sampling::{rng, uniform_so3};
        use rand::RngExt;
        let mut rng = rng(11);
        let mut b = LookupMapBuilder::new(Grid::new(2.0).unwrap());
        for _ in 0..400_000 {
            b.add(SwingTwist::new(
                rng.random_range(-1.5..2.0),
                rng.random_range(-0.5..2.5),
                rng.random_range(-2.0..1.0),
            ));
        }
        for map in [b.build(), b.build_robust(P)] {
            let n = 400_000;
            let hits = (0..n).filter(|_| map.is_valid(uniform_so3(&mut rng))).count();
            let sampled = hits as f64 / f64::from(n);
            assert!((map.so3_volume() - sampled).abs() < 0.003, "{} vs {sampled}", map.so3_volume());
            assert!(sampled > 0.05);
        }
    }

    #[test]
    fn pooled_interval_is_mean_plus_minus_k_sd() {
        let mut b = LookupMapBuilder::new(Grid::default());
        // One bin holding twists −10° and +10°: mean 0, sd 10°.
        b.add(SwingTwist::from_degrees(0.5, 0.5, -10.0));
        b.add(SwingTwist::from_degrees(0.5, 0.5, 10.0));
        let m = b.build_robust(RobustParams { sigma_bins: 1.0, min_density: 0.1, k: 3.0 });
        let [lo, hi] = m.twist_intervals(0.5f32.to_radians(), 0.5f32.to_radians())[0];
        assert!((lo.to_degrees() + 30.0).abs() < 1e-3 && (hi.to_degrees() - 30.0).abs() < 1e-3, "{lo} {hi}");
        // A neighbour one bin away has weight e^{−1/2}·2 = 1.21 ≥ 0.1 samples: same interval.
        let [lo, _] = m.twist_intervals(1.5f32.to_radians(), 0.5f32.to_radians())[0];
        assert!((lo.to_degrees() + 30.0).abs() < 1e-3);
        // Four bins away the pooled count 2·e^{−8} is below 0.1: no interval.
        assert!(!m.is_occupied(4.5f32.to_radians(), 0.5f32.to_radians()));
    }
}
