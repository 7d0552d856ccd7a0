//! The logit with its gradient with respect to the network's input, for projection and for
//! use as a smooth prior.

use super::{Activation, Discriminator, GROUP, Units, relu};
use crate::fast_math::{madd, tanh_with};
use crate::swing_twist::SwingTwist;
use std::f32::consts::FRAC_1_PI;

impl Discriminator {
    /// The logit `z` and its gradient `∂z/∂(s1, s2, τ)`, per radian.
    ///
    /// With inputs `x = (s1, s2, τ)/π`, hidden pre-activations `a_k = b1_k + Σ_i W1_ki·x_i` and
    /// `z = b2 + Σ_k w2_k·act(a_k)`: `∂z/∂s_i = (1/π)·Σ_k w2_k·act'(a_k)·W1_ki`, with
    /// `tanh' = 1 − tanh²` and `relu'(a) = [a > 0]` (0 at the kink). The logit is the one
    /// [`Self::logit`] gives to within the last bits (the same `tanh` approximation; sums in
    /// another order).
    #[must_use]
    #[inline]
    pub fn logit_and_gradient(&self, st: SwingTwist) -> (f32, [f32; 3]) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
            // SAFETY: the CPU has been checked to support AVX2 and FMA.
            return unsafe { avx2(self, st) };
        }
        dispatch::<{ cfg!(target_arch = "aarch64") }>(self, st)
    }
}

/// [`run`] written with intrinsics, the 8 units of a group in one register (from the portable
/// loop, LLVM's SLP vectoriser made narrower pieces), and unrolled for networks of up to four
/// groups (32 units). As a loop, a score took 94–95 or 111–114 ns on one machine depending
/// only on where the linker placed this function; unrolled, 97–99 ns in three placements.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn avx2(d: &Discriminator, st: SwingTwist) -> (f32, [f32; 3]) {
    use std::arch::x86_64::*;
    let [x0, x1, x2] = Discriminator::input(st);
    let x = [_mm256_set1_ps(x0), _mm256_set1_ps(x1), _mm256_set1_ps(x2)];
    let relu = d.activation == Activation::Relu;
    let groups = &*d.groups;
    let [z, g0, g1, g2] = if let Ok(g) = <&[Units; 1]>::try_from(groups) {
        avx2_sums(g, x, relu)
    } else if let Ok(g) = <&[Units; 2]>::try_from(groups) {
        avx2_sums(g, x, relu)
    } else if let Ok(g) = <&[Units; 3]>::try_from(groups) {
        avx2_sums(g, x, relu)
    } else if let Ok(g) = <&[Units; 4]>::try_from(groups) {
        avx2_sums(g, x, relu)
    } else {
        avx2_sums(groups, x, relu)
    };
    let sum = |v: __m256| {
        let half = _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps::<1>(v));
        let quarter = _mm_add_ps(half, _mm_movehl_ps(half, half));
        _mm_cvtss_f32(_mm_add_ss(quarter, _mm_movehdup_ps(quarter)))
    };
    finish(d, sum(z), [sum(g0), sum(g1), sum(g2)])
}

/// The sums over `groups` of `w2/2·act(a)` and of `w2/2·act'(a)·W1_i`, lane by lane.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
fn avx2_sums<'a>(
    groups: impl IntoIterator<Item = &'a Units>,
    [x0, x1, x2]: [std::arch::x86_64::__m256; 3],
    relu: bool,
) -> [std::arch::x86_64::__m256; 4] {
    use crate::fast_math::tanh_avx2;
    use std::arch::x86_64::*;
    // SAFETY: `Units` is `repr(C, align(32))` and its fields are `[f32; 8]`: every field is
    // 32 bytes, 32-byte aligned.
    let load = |f: &[f32; GROUP]| unsafe { _mm256_load_ps(f.as_ptr()) };
    let (one, zero) = (_mm256_set1_ps(1.0), _mm256_setzero_ps());
    let (mut z, mut g0, mut g1, mut g2) = (zero, zero, zero, zero);
    for g in groups {
        let (w0, w1, w2) = (load(&g.s1), load(&g.s2), load(&g.tau));
        let a = _mm256_fmadd_ps(w2, x2, _mm256_fmadd_ps(w1, x1, _mm256_fmadd_ps(w0, x0, load(&g.bias))));
        let (h, dh) = if relu {
            // relu'(a) = [a > 0], 0 at the kink, as `run`.
            (_mm256_max_ps(a, zero), _mm256_and_ps(_mm256_cmp_ps::<_CMP_GT_OQ>(a, zero), one))
        } else {
            let t = tanh_avx2(a);
            (t, _mm256_fnmadd_ps(t, t, one))
        };
        // Padding units have zero output weights: they add nothing.
        let v = load(&g.half_out);
        z = _mm256_fmadd_ps(v, h, z);
        let vd = _mm256_mul_ps(v, dh);
        g0 = _mm256_fmadd_ps(vd, w0, g0);
        g1 = _mm256_fmadd_ps(vd, w1, g1);
        g2 = _mm256_fmadd_ps(vd, w2, g2);
    }
    [z, g0, g1, g2]
}

#[inline(always)]
fn dispatch<const FMA: bool>(d: &Discriminator, st: SwingTwist) -> (f32, [f32; 3]) {
    match d.activation {
        Activation::Tanh => run::<FMA, false>(d, st),
        Activation::Relu => run::<FMA, true>(d, st),
    }
}

#[inline(always)]
fn run<const FMA: bool, const RELU: bool>(d: &Discriminator, st: SwingTwist) -> (f32, [f32; 3]) {
    let [x0, x1, x2] = Discriminator::input(st);
    let (mut z, mut g0, mut g1, mut g2) = ([0f32; GROUP], [0f32; GROUP], [0f32; GROUP], [0f32; GROUP]);
    for g in &d.groups {
        for l in 0..GROUP {
            let a = madd::<FMA>(g.tau[l], x2, madd::<FMA>(g.s2[l], x1, madd::<FMA>(g.s1[l], x0, g.bias[l])));
            let (h, dh) = if RELU {
                (relu(a), if a > 0.0 { 1.0 } else { 0.0 })
            } else {
                let t = tanh_with::<FMA>(a);
                (t, madd::<FMA>(-t, t, 1.0))
            };
            // Padding units have zero output weights: they add nothing.
            let v = g.half_out[l];
            z[l] = madd::<FMA>(v, h, z[l]);
            let vd = v * dh;
            g0[l] = madd::<FMA>(vd, g.s1[l], g0[l]);
            g1[l] = madd::<FMA>(vd, g.s2[l], g1[l]);
            g2[l] = madd::<FMA>(vd, g.tau[l], g2[l]);
        }
    }
    let sum = |v: [f32; GROUP]| v.iter().sum::<f32>();
    finish(d, sum(z), [sum(g0), sum(g1), sum(g2)])
}

/// The logit and its gradient from the sums over the hidden units of `w2_k/2·act(a_k)` and
/// of `w2_k/2·act'(a_k)·W1_ki`.
#[inline(always)]
fn finish(d: &Discriminator, half_z: f32, [g0, g1, g2]: [f32; 3]) -> (f32, [f32; 3]) {
    // The groups hold half the output weights: double, and divide by π for the input scaling.
    let k = 2.0 * FRAC_1_PI;
    (2.0 * (d.half_b2 + half_z), [k * g0, k * g1, k * g2])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::discriminator::DiscriminatorWeights;
    use rand::{RngExt, SeedableRng};
    use std::f32::consts::PI;

    #[test]
    fn the_gradient_matches_central_differences_of_the_f64_network() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(8);
        for activation in [Activation::Tanh, Activation::Relu] {
            // 1 to 5 groups of 8 units: each unrolled kernel and the loop.
            for hidden in [1, 4, 8, 13, 20, 32, 40] {
                let mut w = |n: usize, s: f32| (0..n).map(|_| rng.random_range(-s..s)).collect::<Vec<f32>>();
                let weights = DiscriminatorWeights {
                    activation,
                    w1: w(3 * hidden, 4.0),
                    b1: w(hidden, 2.0),
                    w2: w(hidden, 3.0),
                    b2: 0.2,
                };
                let d = Discriminator::new(weights.clone()).unwrap();
                let exact = |x: [f64; 3]| {
                    let mut z = f64::from(weights.b2);
                    for k in 0..hidden {
                        let a = f64::from(weights.b1[k])
                            + (0..3)
                                .map(|i| f64::from(weights.w1[3 * k + i]) * x[i] / std::f64::consts::PI)
                                .sum::<f64>();
                        z += f64::from(weights.w2[k])
                            * if activation == Activation::Tanh { a.tanh() } else { a.max(0.0) };
                    }
                    z
                };
                for _ in 0..300 {
                    let st = SwingTwist::new(
                        rng.random_range(-PI..PI),
                        rng.random_range(-PI..PI),
                        rng.random_range(-PI..PI),
                    );
                    let (z, g) = d.logit_and_gradient(st);
                    // The portable kernel, which CPUs without AVX2 and FMA run, agrees.
                    let (zp, gp) = dispatch::<false>(&d, st);
                    assert!((z - zp).abs() < 1e-5 * (1.0 + z.abs()), "{activation:?} h={hidden}: {z} vs {zp}");
                    for i in 0..3 {
                        assert!((g[i] - gp[i]).abs() < 1e-5 * (1.0 + g[i].abs()), "∂{i}: {} vs {}", g[i], gp[i]);
                    }
                    let x = st.to_array().map(f64::from);
                    assert!((f64::from(z) - exact(x)).abs() < 1e-4 * (1.0 + exact(x).abs()), "{z} vs {}", exact(x));
                    assert!((z - d.logit(st)).abs() < 1e-4 * (1.0 + z.abs()));
                    let h = 1e-6;
                    for i in 0..3 {
                        let (mut up, mut down) = (x, x);
                        up[i] += h;
                        down[i] -= h;
                        let fd = (exact(up) - exact(down)) / (2.0 * h);
                        // ReLU's kink: a unit switching inside the difference breaks it; rare.
                        let kink =
                            activation == Activation::Relu && (exact(up) - 2.0 * exact(x) + exact(down)).abs() > 1e-9;
                        if !kink {
                            assert!(
                                (f64::from(g[i]) - fd).abs() < 2e-4 * (1.0 + fd.abs()),
                                "{activation:?} h={hidden} ∂{i}: {} vs {fd}",
                                g[i]
                            );
                        }
                    }
                }
            }
        }
    }
}
