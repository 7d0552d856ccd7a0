//! Branch-free `f32` approximations for the inference hot path, each with its measured error.
//!
//! libm's `atan2f` and `tanhf` cost 10–20 ns a call and do not vectorise; a joint query needs
//! two `atan2` (Eq. 2) and one `tanh` per hidden unit. These are a few multiply-adds and one
//! division each, as accurate as the rest of the `f32` pipeline, and loops over them vectorise.

use std::f32::consts::{FRAC_PI_2, FRAC_PI_4, PI};

/// `a·b + c`, fused when the caller is compiled for a CPU with FMA.
#[inline(always)]
pub(crate) fn madd<const FMA: bool>(a: f32, b: f32, c: f32) -> f32 {
    if FMA { a.mul_add(b, c) } else { a * b + c }
}

/// The four-quadrant arctangent of `y / x`, radians in `[−π, π]`, with libm's conventions for
/// signed zeros (`atan2(±0, −1) = ±π`, `atan2(0, 0) = 0`).
///
/// Octant reduction to `|t| ≤ tan(π/8)` (one division) and Cephes' degree-9 odd polynomial:
/// absolute error below 3·10⁻⁷ rad, about one `f32` ulp of π (measured against f64 `atan2` on
/// a 4000 × 4000 grid of `[−1, 1]²` and 10⁷ points of the unit circle: 2.7·10⁻⁷).
/// Infinite arguments are not supported (the hot path only sees unit quaternions).
#[must_use]
#[inline]
pub fn atan2(y: f32, x: f32) -> f32 {
    // Branch-free (selects and arithmetic only): random inputs must not cost mispredictions.
    let (ax, ay) = (x.abs(), y.abs());
    let swap = ay > ax;
    let (lo, hi) = (if swap { ax } else { ay }, if swap { ay } else { ax });
    // atan(lo/hi) ∈ [0, π/4]; above tan(π/8) use atan(t) = π/4 + atan((t − 1)/(t + 1)).
    let far = f32::from(u8::from(lo > 0.414_213_57 * hi));
    let (num, den) = (lo - far * hi, hi + far * lo);
    // den = 0 only for x = y = 0, where num = 0 too and the answer is 0 (or π, below).
    let t = num / den.max(f32::MIN_POSITIVE);
    // Cephes' atanf polynomial t + t·z·(d + c·z + b·z² + a·z³), z = t², by Estrin's scheme.
    let z = t * t;
    let (z2, tz) = (z * z, t * z);
    let poly = (-3.333_295e-1 + 1.997_771_1e-1 * z) + z2 * (-1.387_768_6e-1 + 8.053_744_5e-2 * z);
    let p = t + tz * poly;
    let r = far * FRAC_PI_4 + p;
    let r = if swap { FRAC_PI_2 - r } else { r };
    // A negative x (also −0, which only matters for y = 0: elsewhere r = π/2 there) mirrors.
    let r = if x.is_sign_negative() { PI - r } else { r };
    r.copysign(y)
}

/// `tanh(x)` by a (13, 6) rational approximation on `[−7.905, 7.905]`, clamped outside:
/// absolute error below 5·10⁻⁷ (measured against f64 `tanh` over 2·10⁷ points of `[−12, 12]`:
/// 4.7·10⁻⁷), about 14 multiply-adds and one division. NaN in gives NaN out.
#[must_use]
#[inline(always)]
pub fn tanh(x: f32) -> f32 {
    tanh_with::<false>(x)
}

/// The logistic sigmoid `1 / (1 + e⁻ᶻ) = ½ + ½·tanh(z/2)`, by [`tanh`]: absolute error below
/// 3·10⁻⁷.
#[must_use]
#[inline(always)]
pub fn sigmoid(z: f32) -> f32 {
    sigmoid_with::<false>(z)
}

/// Eigen's `ptanh_float`: `tanh(x) ≈ x·P(x²)/Q(x²)` on `|x| ≤ TANH_CLAMP`, beyond which tanh
/// rounds to ±1. `P` has degree 6 (coefficients from the highest), `Q` degree 3.
const TANH_CLAMP: f32 = 7.905_311;
const TANH_P: [f32; 7] =
    [-2.760_768_5e-16, 2.000_188e-13, -8.604_672e-11, 5.122_297e-8, 1.485_722_4e-5, 6.372_619_3e-4, 4.893_524_6e-3];
const TANH_Q: [f32; 4] = [1.198_258_4e-6, 1.185_347_1e-4, 2.268_434_6e-3, 4.893_525e-3];

/// [`tanh`], with fused multiply-adds if `FMA`.
///
/// The polynomials are evaluated by Estrin's scheme (powers u², u⁴ of u = x²) rather than
/// Horner's: three dependent multiply-adds instead of six, for single queries that wait on
/// the result.
#[inline(always)]
pub(crate) fn tanh_with<const FMA: bool>(x: f32) -> f32 {
    let [p0, p1, p2, p3, p4, p5, p6] = TANH_P;
    let [q0, q1, q2, q3] = TANH_Q;
    let x = x.clamp(-TANH_CLAMP, TANH_CLAMP);
    let u = x * x;
    let u2 = u * u;
    let u4 = u2 * u2;
    let low = madd::<FMA>(madd::<FMA>(p3, u, p4), u2, madd::<FMA>(p5, u, p6));
    let high = madd::<FMA>(p0, u2, madd::<FMA>(p1, u, p2));
    let p = madd::<FMA>(high, u4, low);
    let q = madd::<FMA>(madd::<FMA>(q0, u, q1), u2, madd::<FMA>(q2, u, q3));
    p * x / q
}

/// [`tanh`] of 8 lanes with AVX2 + FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
pub(crate) fn tanh_avx2(x: std::arch::x86_64::__m256) -> std::arch::x86_64::__m256 {
    use std::arch::x86_64::{
        _mm256_div_ps, _mm256_fmadd_ps, _mm256_max_ps, _mm256_min_ps, _mm256_mul_ps, _mm256_set1_ps,
    };
    let [p0, p1, p2, p3, p4, p5, p6] = TANH_P.map(|c| _mm256_set1_ps(c));
    let [q0, q1, q2, q3] = TANH_Q.map(|c| _mm256_set1_ps(c));
    let x = _mm256_min_ps(_mm256_max_ps(x, _mm256_set1_ps(-TANH_CLAMP)), _mm256_set1_ps(TANH_CLAMP));
    let u = _mm256_mul_ps(x, x);
    let u2 = _mm256_mul_ps(u, u);
    let u4 = _mm256_mul_ps(u2, u2);
    let low = _mm256_fmadd_ps(_mm256_fmadd_ps(p3, u, p4), u2, _mm256_fmadd_ps(p5, u, p6));
    let high = _mm256_fmadd_ps(p0, u2, _mm256_fmadd_ps(p1, u, p2));
    let p = _mm256_fmadd_ps(high, u4, low);
    let q = _mm256_fmadd_ps(_mm256_fmadd_ps(q0, u, q1), u2, _mm256_fmadd_ps(q2, u, q3));
    _mm256_div_ps(_mm256_mul_ps(p, x), q)
}

/// [`sigmoid`], with fused multiply-adds if `FMA`.
#[inline(always)]
pub(crate) fn sigmoid_with<const FMA: bool>(z: f32) -> f32 {
    sigmoid_of_half_with::<FMA>(0.5 * z)
}

/// `sigmoid(2h)`, for callers that have the half logit `h` (one multiply shorter).
#[inline(always)]
pub(crate) fn sigmoid_of_half_with<const FMA: bool>(h: f32) -> f32 {
    madd::<FMA>(0.5, tanh_with::<FMA>(h), 0.5)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atan2_is_accurate_and_keeps_libm_conventions() {
        let mut worst = 0.0f64;
        let n = 1500;
        for i in 0..n {
            for j in 0..n {
                let y = (-1.0 + 2.0 * f64::from(i) / f64::from(n - 1)) as f32;
                let x = (-1.0 + 2.0 * f64::from(j) / f64::from(n - 1)) as f32;
                worst = worst.max((f64::from(atan2(y, x)) - f64::from(y).atan2(f64::from(x))).abs());
            }
        }
        for i in 0..1_000_000 {
            let a = -std::f64::consts::PI + 2.0 * std::f64::consts::PI * f64::from(i) / 1e6;
            let (y, x) = (a.sin() as f32, a.cos() as f32);
            worst = worst.max((f64::from(atan2(y, x)) - f64::from(y).atan2(f64::from(x))).abs());
        }
        assert!(worst < 3e-7, "atan2 error {worst}");
        for (y, x) in [
            (0.0, 0.0),
            (0.0, -1.0),
            (-0.0, -1.0),
            (-0.0, 1.0),
            (1.0, 0.0),
            (-1.0, 0.0),
            (0.0, -0.0),
            (-0.0, -0.0),
            (1e-30, 1e-30),
        ] {
            assert_eq!(atan2(y, x), y.atan2(x), "atan2({y}, {x})");
        }
        assert!(atan2(f32::NAN, 1.0).is_nan());
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn avx2_tanh_is_accurate() {
        if !(std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")) {
            return;
        }
        for i in 0..100_000 {
            let x: [f32; 8] = std::array::from_fn(|l| -10.0 + 20.0 * (i * 8 + l) as f32 / 8e5);
            // SAFETY: AVX2 and FMA are present (checked above); [f32; 8] and __m256 have one layout.
            let y: [f32; 8] = unsafe {
                std::mem::transmute(tanh_avx2(std::mem::transmute::<[f32; 8], std::arch::x86_64::__m256>(x)))
            };
            for l in 0..8 {
                let exact = f64::from(x[l]).tanh();
                assert!((f64::from(y[l]) - exact).abs() < 5e-7, "{}: {} vs {exact}", x[l], y[l]);
            }
        }
    }

    #[test]
    fn tanh_and_sigmoid_are_accurate() {
        let (mut worst_t, mut worst_s) = (0.0f64, 0.0f64);
        for i in 0..=2_000_000 {
            let x = (-20.0 + 40.0 * f64::from(i) / 2e6) as f32;
            worst_t = worst_t.max((f64::from(tanh(x)) - f64::from(x).tanh()).abs());
            worst_s = worst_s.max((f64::from(sigmoid(x)) - 1.0 / (1.0 + (-f64::from(x)).exp())).abs());
        }
        assert!(worst_t < 5e-7, "tanh error {worst_t}");
        assert!(worst_s < 3e-7, "sigmoid error {worst_s}");
        assert_eq!(tanh(0.0), 0.0);
        assert_eq!(tanh(1e30), tanh(8.0));
        assert!(tanh(-3.0) < -0.99 && tanh(f32::NAN).is_nan());
        assert_eq!(sigmoid(0.0), 0.5);
    }

    /// The band the discriminator's docs state: the logits below 0 with probability 0.5 are
    /// those from −2⁻²⁴ (to 10⁻⁶ of it) up.
    #[test]
    fn the_sigmoid_is_one_half_just_below_zero_only() {
        for fma in [false, true] {
            let s = |z: f32| if fma { sigmoid_with::<true>(z) } else { sigmoid_with::<false>(z) };
            // The lowest such logit, by bisection on the bits of negative f32s (which order
            // them by magnitude); the scans below check that the band has no other edge.
            let (mut inside, mut outside) = ((-1e-30f32).to_bits(), (-1.0f32).to_bits());
            while outside - inside > 1 {
                let mid = inside + (outside - inside) / 2;
                if s(f32::from_bits(mid)) == 0.5 { inside = mid } else { outside = mid }
            }
            let edge = f32::from_bits(inside);
            assert!((f64::from(edge) / -(2f64.powi(-24)) - 1.0).abs() < 1e-6, "{fma} {edge:e}");
            // Every one of the million f32s on each side of the edge, then steps of 0.01 % on
            // to −10⁻³⁰ above it and to −1 below it.
            let mut z = edge;
            for _ in 0..1_000_000 {
                assert_eq!(s(z), 0.5, "{fma} {z:e}");
                z = z.next_up();
            }
            while z < -1e-30 {
                assert_eq!(s(z), 0.5, "{fma} {z:e}");
                z *= 0.9999;
            }
            let mut z = edge.next_down();
            for _ in 0..1_000_000 {
                assert!(s(z) < 0.5, "{fma} {z:e}");
                z = z.next_down();
            }
            while z > -1.0 {
                assert!(s(z) < 0.5, "{fma} {z:e}");
                z *= 1.0001;
            }
        }
    }
}
