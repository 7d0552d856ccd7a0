//! The logit with its gradient with respect to the network's input, for projection and for
//! use as a smooth prior.

use super::{Activation, Discriminator, GROUP, relu};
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

/// [`dispatch`] compiled for AVX2 + FMA: the 8 units of a group become one register.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn avx2(d: &Discriminator, st: SwingTwist) -> (f32, [f32; 3]) {
    dispatch::<true>(d, st)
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
    // The groups hold half the output weights: double, and divide by π for the input scaling.
    let k = 2.0 * FRAC_1_PI;
    (2.0 * (d.half_b2 + sum(z)), [k * sum(g0), k * sum(g1), k * sum(g2)])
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
            for hidden in [1, 4, 8, 13, 32] {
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
