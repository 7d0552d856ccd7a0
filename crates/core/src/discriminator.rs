//! MLP discriminators `3 → h → 1` (paper §4.2): the probability that a rotation is valid.

use crate::fast_math::tanh;
use crate::swing_twist::SwingTwist;
use std::f32::consts::FRAC_1_PI;
use std::fmt;

mod gradient;

/// Hidden units are stored in groups of this many; padding units have all-zero weights.
const GROUP: usize = 8;

/// The hidden layer's activation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Activation {
    /// `tanh(x)` (computed by [`fast_math::tanh`](crate::fast_math::tanh)), the default.
    #[default]
    Tanh,
    /// `max(x, 0)`.
    Relu,
}

crate::named::named!(Activation, "activation" {
    Tanh => "tanh",
    Relu => "relu",
});

impl Activation {
    /// Applies the activation.
    #[must_use]
    #[inline]
    pub fn apply(self, x: f32) -> f32 {
        match self {
            Self::Tanh => tanh(x),
            Self::Relu => relu(x),
        }
    }
}

/// `max(x, 0)`, written so that it compiles to one SIMD max.
#[must_use]
#[inline(always)]
pub fn relu(x: f32) -> f32 {
    if x > 0.0 { x } else { 0.0 }
}

/// A discriminator as trained and stored: plain row-major weights of a `3 → h → 1` MLP.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename = "Discriminator")]
pub struct DiscriminatorWeights {
    /// Hidden activation.
    pub activation: Activation,
    /// Hidden weights, `hidden × 3`, row-major (`w1[3 * k + i]` from input `i` to unit `k`;
    /// inputs `(s1, s2, tau) / π`).
    pub w1: Vec<f32>,
    /// Hidden biases, `hidden`.
    pub b1: Vec<f32>,
    /// Output weights, `hidden`.
    pub w2: Vec<f32>,
    /// Output bias.
    pub b2: f32,
}

/// Why weights do not make a discriminator.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum DiscriminatorError {
    /// There is no hidden unit.
    NoHiddenUnit,
    /// The weight arrays do not fit one number of hidden units.
    LengthMismatch {
        /// Hidden units, from the number of hidden biases.
        hidden: usize,
        /// Hidden weights found (`3 · hidden` expected).
        w1: usize,
        /// Output weights found (`hidden` expected).
        w2: usize,
    },
    /// A weight is NaN or infinite.
    NotFinite,
    /// The weights are so large that a hidden unit's input, the logit or its gradient could
    /// pass [`MAX_DISCRIMINATOR_MAGNITUDE`] on the inputs' range `[−1, 1]³`, near where `f32` overflows.
    TooLarge,
}

/// The largest magnitude a discriminator's hidden inputs, logit and gradient may reach on the
/// inputs' range `[−1, 1]³`; far below `f32::MAX`, so that no partial sum of a query overflows
/// (an overflow would make ∞ − ∞, a NaN probability).
pub const MAX_DISCRIMINATOR_MAGNITUDE: f64 = 1e30;

impl fmt::Display for DiscriminatorError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NoHiddenUnit => f.write_str("a discriminator needs at least one hidden unit"),
            Self::LengthMismatch { hidden, w1, w2 } => write!(
                f,
                "weight lengths disagree: {hidden} hidden biases need {} hidden weights and {hidden} output weights, found {w1} and {w2}",
                3 * hidden
            ),
            Self::NotFinite => f.write_str("a weight is NaN or infinite"),
            Self::TooLarge => write!(
                f,
                "the weights are too large: a logit or its gradient could pass {MAX_DISCRIMINATOR_MAGNITUDE:e} on the inputs' range [-1, 1]³"
            ),
        }
    }
}

impl std::error::Error for DiscriminatorError {}

/// A `3 → hidden → 1` MLP ready for fast inference (paper §4.2).
///
/// Inputs are `(s1, s2, tau) / π`, i.e. scaled from `[−π, π]` to `[−1, 1]`; one hidden layer
/// with an [`Activation`]; a sigmoid output. Built from [`DiscriminatorWeights`] (as trained by
/// the `train` crate, row-major) with [`Discriminator::new`]; serialises as them.
///
/// # Speed
/// A loaded [`Discriminator`] keeps its hidden units in groups of 8 as a structure of arrays
/// (per group: 8 weights from each input, 8 biases, 8 output weights; the last group padded
/// with inert all-zero units), so that
/// - a single query ([`Discriminator::probability`], [`logit`](Discriminator::logit))
///   evaluates 8 hidden units per SIMD step;
/// - a batch ([`Discriminator::probabilities`], [`logits`](Discriminator::logits),
///   [`classify`](Discriminator::classify)) evaluates 8 or 16 *samples* per SIMD step.
///
/// On x86-64 the widest of AVX-512, AVX2 + FMA and SSE2 is picked at run time (NEON on
/// aarch64). Nothing allocates. `tanh` is the rational approximation
/// [`fast_math::tanh`](crate::fast_math::tanh) (absolute error below 5·10⁻⁷), shared with the
/// trainer, so the figures measured in training are those of this code; the sigmoid is
/// `½ + ½·tanh(z/2)`. Results may differ between CPUs, and between single and batched
/// queries, in the last bits, where multiply-adds are fused.
///
/// Queries take finite maps, as [`SwingTwist::from_quat`] gives them: a NaN or infinite
/// component gives a verdict that means nothing (and may differ between single and batched
/// queries), never a panic.
#[derive(Clone, Debug, PartialEq)]
pub struct Discriminator {
    activation: Activation,
    hidden: usize,
    /// The hidden units, [`GROUP`] at a time; the last group is padded with all-zero units.
    groups: Box<[Units]>,
    /// Half the output bias: the kernels compute the half logit `z/2`, the argument of the
    /// sigmoid's tanh (halving and doubling are exact).
    half_b2: f32,
}

/// [`GROUP`] hidden units as a structure of arrays: one SIMD register per field.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(32))]
struct Units {
    /// Weights from `s1 / π`, `s2 / π`, `tau / π`.
    s1: [f32; GROUP],
    s2: [f32; GROUP],
    tau: [f32; GROUP],
    /// Hidden biases.
    bias: [f32; GROUP],
    /// Half the output weights.
    half_out: [f32; GROUP],
}

impl Discriminator {
    /// A discriminator with these weights.
    ///
    /// # Errors
    /// [`DiscriminatorError`] if there is no hidden unit, the lengths disagree
    /// (`w1` must hold `3 · hidden` values, `b1` and `w2` `hidden`), a weight is not finite or
    /// the weights are too large for `f32` queries ([`MAX_DISCRIMINATOR_MAGNITUDE`]).
    pub fn new(weights: DiscriminatorWeights) -> Result<Self, DiscriminatorError> {
        let DiscriminatorWeights { activation, w1, b1, w2, b2 } = weights;
        let hidden = b1.len();
        if hidden == 0 {
            return Err(DiscriminatorError::NoHiddenUnit);
        }
        if w1.len() != 3 * hidden || w2.len() != hidden {
            return Err(DiscriminatorError::LengthMismatch { hidden, w1: w1.len(), w2: w2.len() });
        }
        if !w1.iter().chain(&b1).chain(&w2).chain([&b2]).all(|w| w.is_finite()) {
            return Err(DiscriminatorError::NotFinite);
        }
        if magnitude_bound(activation, &w1, &b1, &w2, b2) > MAX_DISCRIMINATOR_MAGNITUDE {
            return Err(DiscriminatorError::TooLarge);
        }
        let mut groups = vec![Units::default(); hidden.div_ceil(GROUP)].into_boxed_slice();
        for k in 0..hidden {
            let (g, l) = (&mut groups[k / GROUP], k % GROUP);
            (g.s1[l], g.s2[l], g.tau[l], g.bias[l], g.half_out[l]) =
                (w1[3 * k], w1[3 * k + 1], w1[3 * k + 2], b1[k], 0.5 * w2[k]);
        }
        Ok(Self { activation, hidden, groups, half_b2: 0.5 * b2 })
    }

    /// The weights, row-major as trained and stored.
    #[must_use]
    pub fn weights(&self) -> DiscriminatorWeights {
        let unit = |k: usize| (&self.groups[k / GROUP], k % GROUP);
        let h = 0..self.hidden;
        DiscriminatorWeights {
            activation: self.activation,
            w1: h.clone().map(unit).flat_map(|(g, l)| [g.s1[l], g.s2[l], g.tau[l]]).collect(),
            b1: h.clone().map(unit).map(|(g, l)| g.bias[l]).collect(),
            w2: h.map(unit).map(|(g, l)| 2.0 * g.half_out[l]).collect(),
            b2: 2.0 * self.half_b2,
        }
    }

    /// Number of hidden units.
    #[must_use]
    pub fn hidden(&self) -> usize {
        self.hidden
    }

    /// The hidden activation.
    #[must_use]
    pub fn activation(&self) -> Activation {
        self.activation
    }

    /// The network's input for a rotation: `(s1, s2, tau) / π`.
    #[must_use]
    #[inline]
    pub fn input(st: SwingTwist) -> [f32; 3] {
        [st.s1 * FRAC_1_PI, st.s2 * FRAC_1_PI, st.tau * FRAC_1_PI]
    }

    /// The output logit for a rotation (positive: valid).
    #[must_use]
    #[inline]
    pub fn logit(&self, st: SwingTwist) -> f32 {
        single::run(self, st, false)
    }

    /// The probability that the rotation is valid, in `[0, 1]`.
    #[must_use]
    #[inline]
    pub fn probability(&self, st: SwingTwist) -> f32 {
        single::run(self, st, true)
    }

    /// [`Self::probability`] inlined into its caller: for the whole-pose kernel, whose joints'
    /// networks then overlap.
    #[must_use]
    #[inline(always)]
    pub(crate) fn probability_inline(&self, st: SwingTwist) -> f32 {
        single::run(self, st, true)
    }

    /// Whether the rotation is valid: logit ≥ 0. That is probability ≥ 0.5 but for the logits
    /// from about −2⁻²⁴ (−5.96·10⁻⁸, to 10⁻⁶ of it) up to 0, whose `f32` probability rounds to
    /// 0.5: a verdict from [`Self::probability`] ≥ 0.5, as
    /// [`JointVerdict::is_valid`](crate::JointVerdict::is_valid) takes it, accepts them.
    #[must_use]
    #[inline]
    pub fn is_valid(&self, st: SwingTwist) -> bool {
        self.logit(st) >= 0.0
    }

    /// The logits of a batch, into `out`.
    ///
    /// # Panics
    /// If `out.len() != st.len()`.
    pub fn logits(&self, st: &[SwingTwist], out: &mut [f32]) {
        assert_eq!(st.len(), out.len(), "logits: {} rotations but {} outputs", st.len(), out.len());
        batch::run(self, st, Out::Logits(out));
    }

    /// The probabilities of a batch, into `out`.
    ///
    /// # Panics
    /// If `out.len() != st.len()`.
    pub fn probabilities(&self, st: &[SwingTwist], out: &mut [f32]) {
        assert_eq!(st.len(), out.len(), "probabilities: {} rotations but {} outputs", st.len(), out.len());
        batch::run(self, st, Out::Probabilities(out));
    }

    /// Whether each rotation of a batch is valid, into `out`.
    ///
    /// # Panics
    /// If `out.len() != st.len()`.
    pub fn classify(&self, st: &[SwingTwist], out: &mut [bool]) {
        assert_eq!(st.len(), out.len(), "classify: {} rotations but {} outputs", st.len(), out.len());
        batch::run(self, st, Out::Valid(out));
    }
}

/// Single queries: [`GROUP`] hidden units per SIMD step.
mod single {
    use super::{Activation, Discriminator, GROUP, Units, relu};
    use crate::fast_math::{madd, sigmoid_of_half_with, tanh_with};
    use crate::swing_twist::SwingTwist;

    /// The logit, or the probability if `prob`, with AVX2 + FMA where the CPU has them.
    #[inline(always)]
    pub(super) fn run(d: &Discriminator, st: SwingTwist, prob: bool) -> f32 {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
            // SAFETY: the CPU has been checked to support AVX2 and FMA.
            return unsafe { avx2(d, st, prob) };
        }
        query::<{ cfg!(target_arch = "aarch64") }>(d, st, prob)
    }

    /// [`query`] written with intrinsics: LLVM's SLP vectoriser splits the portable loop into
    /// 2-lane pieces.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    fn avx2(d: &Discriminator, st: SwingTwist, prob: bool) -> f32 {
        use crate::fast_math::tanh_avx2;
        use std::arch::x86_64::*;
        let [x0, x1, x2] = Discriminator::input(st);
        let (x0, x1, x2) = (_mm256_set1_ps(x0), _mm256_set1_ps(x1), _mm256_set1_ps(x2));
        // SAFETY: `Units` is `repr(C, align(32))` and its fields are `[f32; 8]`: every field is
        // 32 bytes, 32-byte aligned.
        let load = |f: &[f32; GROUP]| unsafe { _mm256_load_ps(f.as_ptr()) };
        let mut acc = _mm256_setzero_ps();
        for g in &d.groups {
            let a = _mm256_fmadd_ps(
                load(&g.tau),
                x2,
                _mm256_fmadd_ps(load(&g.s2), x1, _mm256_fmadd_ps(load(&g.s1), x0, load(&g.bias))),
            );
            let h = match d.activation {
                Activation::Tanh => tanh_avx2(a),
                Activation::Relu => _mm256_max_ps(a, _mm256_setzero_ps()),
            };
            acc = _mm256_fmadd_ps(load(&g.half_out), h, acc);
        }
        let half = _mm_add_ps(_mm256_castps256_ps128(acc), _mm256_extractf128_ps::<1>(acc));
        let quarter = _mm_add_ps(half, _mm_movehl_ps(half, half));
        let half = d.half_b2 + _mm_cvtss_f32(_mm_add_ss(quarter, _mm_movehdup_ps(quarter)));
        if prob { sigmoid_of_half_with::<true>(half) } else { 2.0 * half }
    }

    #[inline(always)]
    fn query<const FMA: bool>(d: &Discriminator, st: SwingTwist, prob: bool) -> f32 {
        let half = match d.activation {
            Activation::Tanh => half_logit::<FMA, false>(d, st),
            Activation::Relu => half_logit::<FMA, true>(d, st),
        };
        if prob { sigmoid_of_half_with::<FMA>(half) } else { 2.0 * half }
    }

    /// Half the logit.
    #[inline(always)]
    fn half_logit<const FMA: bool, const RELU: bool>(d: &Discriminator, st: SwingTwist) -> f32 {
        let x = Discriminator::input(st);
        // The first group straight-line (all of a network of up to 8 units): a loop over groups
        // would be vectorised across groups instead of across the units of a group.
        let mut acc = group::<FMA, RELU>(&d.groups[0], x);
        for g in &d.groups[1..] {
            let more = group::<FMA, RELU>(g, x);
            for l in 0..GROUP {
                acc[l] += more[l];
            }
        }
        // A pairwise sum by halves: three dependent adds instead of eight.
        let half: [f32; 4] = std::array::from_fn(|l| acc[l] + acc[l + 4]);
        d.half_b2 + ((half[0] + half[2]) + (half[1] + half[3]))
    }

    /// The output contributions of one group's units.
    #[inline(always)]
    fn group<const FMA: bool, const RELU: bool>(g: &Units, [x0, x1, x2]: [f32; 3]) -> [f32; GROUP] {
        std::array::from_fn(|l| {
            let a = madd::<FMA>(g.tau[l], x2, madd::<FMA>(g.s2[l], x1, madd::<FMA>(g.s1[l], x0, g.bias[l])));
            let h = if RELU { relu(a) } else { tanh_with::<FMA>(a) };
            g.half_out[l] * h
        })
    }
}

impl serde::Serialize for Discriminator {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.weights().serialize(s)
    }
}

impl<'de> serde::Deserialize<'de> for Discriminator {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Self::new(DiscriminatorWeights::deserialize(d)?).map_err(crate::model_file::invalid)
    }
}

/// The largest of a network's hidden inputs `|b1 + w1·x|`, logit and gradient 1-norm over
/// `x ∈ [−1, 1]³`, bounded above (in `f64`, which cannot overflow on finite `f32` weights):
/// `|tanh|` and the activations' slopes are at most 1, a ReLU unit at most its input.
fn magnitude_bound(activation: Activation, w1: &[f32], b1: &[f32], w2: &[f32], b2: f32) -> f64 {
    let (mut largest, mut logit, mut gradient) = (0f64, f64::from(b2.abs()), 0f64);
    for ((w_in, &b), &w_out) in w1.chunks_exact(3).zip(b1).zip(w2) {
        let spread: f64 = w_in.iter().map(|w| f64::from(w.abs())).sum();
        let input = f64::from(b.abs()) + spread;
        let out = f64::from(w_out.abs());
        largest = largest.max(input);
        logit += out * if activation == Activation::Relu { input } else { 1.0 };
        gradient += out * spread;
    }
    largest.max(logit).max(gradient)
}

/// Where a batch's results go.
enum Out<'a> {
    Logits(&'a mut [f32]),
    Probabilities(&'a mut [f32]),
    Valid(&'a mut [bool]),
}

/// Batched inference: `L` samples per step, one SIMD lane each.
mod batch {
    use super::{Activation, Discriminator, GROUP, Out, relu};
    use crate::fast_math::{madd, sigmoid_of_half_with, tanh_with};
    use crate::swing_twist::SwingTwist;
    use std::f32::consts::FRAC_1_PI;

    /// Picks the widest kernel the CPU runs.
    pub(super) fn run(d: &Discriminator, st: &[SwingTwist], out: Out) {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                // SAFETY: the CPU has been checked to support AVX-512F (which implies AVX2, FMA).
                return unsafe { x86::avx512(d, st, out) };
            }
            if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
                // SAFETY: the CPU has been checked to support AVX2 and FMA.
                return unsafe { x86::avx2(d, st, out) };
            }
        }
        // aarch64 always has fused multiply-add (NEON); elsewhere stay unfused.
        drive::<8, { cfg!(target_arch = "aarch64") }>(d, st, out);
    }

    #[cfg(target_arch = "x86_64")]
    mod x86 {
        use super::{Discriminator, Out, SwingTwist, drive};

        #[target_feature(enable = "avx512f,avx2,fma")]
        pub(super) fn avx512(d: &Discriminator, st: &[SwingTwist], out: Out) {
            drive::<16, true>(d, st, out);
        }

        #[target_feature(enable = "avx2,fma")]
        pub(super) fn avx2(d: &Discriminator, st: &[SwingTwist], out: Out) {
            drive::<8, true>(d, st, out);
        }
    }

    #[inline(always)]
    fn drive<const L: usize, const FMA: bool>(d: &Discriminator, st: &[SwingTwist], out: Out) {
        match d.activation {
            Activation::Tanh => drive_with::<L, FMA, false>(d, st, out),
            Activation::Relu => drive_with::<L, FMA, true>(d, st, out),
        }
    }

    #[inline(always)]
    fn drive_with<const L: usize, const FMA: bool, const RELU: bool>(
        d: &Discriminator,
        st: &[SwingTwist],
        mut out: Out,
    ) {
        let mut chunks = st.chunks_exact(L);
        let mut start = 0;
        for c in &mut chunks {
            let z = chunk::<L, FMA, RELU>(d, c);
            emit::<L, FMA>(&mut out, start, &z, L);
            start += L;
        }
        let rest = chunks.remainder();
        if !rest.is_empty() {
            let mut padded = [SwingTwist::IDENTITY; L];
            padded[..rest.len()].copy_from_slice(rest);
            let z = chunk::<L, FMA, RELU>(d, &padded);
            emit::<L, FMA>(&mut out, start, &z, rest.len());
        }
    }

    /// The half logits `z/2` of `L` samples (`st.len() == L`).
    #[inline(always)]
    fn chunk<const L: usize, const FMA: bool, const RELU: bool>(d: &Discriminator, st: &[SwingTwist]) -> [f32; L] {
        let (mut x0, mut x1, mut x2) = ([0.0f32; L], [0.0f32; L], [0.0f32; L]);
        for (l, s) in st[..L].iter().enumerate() {
            x0[l] = s.s1 * FRAC_1_PI;
            x1[l] = s.s2 * FRAC_1_PI;
            x2[l] = s.tau * FRAC_1_PI;
        }
        let mut z = [d.half_b2; L];
        for (gi, g) in d.groups.iter().enumerate() {
            for u in 0..GROUP.min(d.hidden - gi * GROUP) {
                let (a0, a1, a2, b, v) = (g.s1[u], g.s2[u], g.tau[u], g.bias[u], g.half_out[u]);
                for l in 0..L {
                    let a = madd::<FMA>(a2, x2[l], madd::<FMA>(a1, x1[l], madd::<FMA>(a0, x0[l], b)));
                    let act = if RELU { relu(a) } else { tanh_with::<FMA>(a) };
                    z[l] = madd::<FMA>(v, act, z[l]);
                }
            }
        }
        z
    }

    /// Writes the first `n` of the half logits `z` to `out` from `start`.
    #[inline(always)]
    fn emit<const L: usize, const FMA: bool>(out: &mut Out, start: usize, z: &[f32; L], n: usize) {
        match out {
            Out::Logits(o) => {
                for (o, &z) in o[start..start + n].iter_mut().zip(z) {
                    *o = 2.0 * z;
                }
            }
            Out::Probabilities(o) => {
                let mut p = [0.0f32; L];
                for l in 0..L {
                    p[l] = sigmoid_of_half_with::<FMA>(z[l]);
                }
                o[start..start + n].copy_from_slice(&p[..n]);
            }
            Out::Valid(o) => {
                for (o, &z) in o[start..start + n].iter_mut().zip(z) {
                    *o = z >= 0.0;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use std::f32::consts::PI;

    fn rng(seed: u64) -> rand_pcg::Pcg64Mcg {
        rand_pcg::Pcg64Mcg::seed_from_u64(seed)
    }

    fn uniform_cube(rng: &mut rand_pcg::Pcg64Mcg) -> SwingTwist {
        SwingTwist::new(rng.random_range(-PI..PI), rng.random_range(-PI..PI), rng.random_range(-PI..PI))
    }

    fn random(hidden: usize, activation: Activation, seed: u64) -> Discriminator {
        let mut rng = rng(seed);
        let mut w = |n: usize, s: f32| (0..n).map(|_| rng.random_range(-s..s)).collect::<Vec<f32>>();
        let weights = DiscriminatorWeights {
            activation,
            w1: w(3 * hidden, 4.0),
            b1: w(hidden, 2.0),
            w2: w(hidden, 3.0),
            b2: 0.3,
        };
        Discriminator::new(weights).unwrap()
    }

    /// The network evaluated in f64 with the exact tanh and sigmoid.
    fn reference(d: &Discriminator, st: SwingTwist) -> (f64, f64) {
        let w = d.weights();
        let x = Discriminator::input(st).map(f64::from);
        let mut z = f64::from(w.b2);
        for k in 0..d.hidden() {
            let a = f64::from(w.b1[k]) + (0..3).map(|i| f64::from(w.w1[3 * k + i]) * x[i]).sum::<f64>();
            let h = match w.activation {
                Activation::Tanh => a.tanh(),
                Activation::Relu => a.max(0.0),
            };
            z += f64::from(w.w2[k]) * h;
        }
        (z, 1.0 / (1.0 + (-z).exp()))
    }

    #[test]
    fn single_and_batch_match_the_f64_reference() {
        let mut rng = rng(11);
        let st: Vec<SwingTwist> = (0..1003).map(|_| uniform_cube(&mut rng)).collect();
        for &act in Activation::ALL {
            for hidden in [1, 4, 8, 13, 32] {
                let d = random(hidden, act, hidden as u64);
                let (mut logits, mut probs, mut valid) =
                    (vec![0.0; st.len()], vec![0.0; st.len()], vec![false; st.len()]);
                d.logits(&st, &mut logits);
                d.probabilities(&st, &mut probs);
                d.classify(&st, &mut valid);
                for (i, &s) in st.iter().enumerate() {
                    let (z, p) = reference(&d, s);
                    let tol = 1e-5 * (1.0 + z.abs());
                    assert!((f64::from(d.logit(s)) - z).abs() < tol, "{act:?} h={hidden}: {} vs {z}", d.logit(s));
                    assert!((f64::from(logits[i]) - z).abs() < tol, "{act:?} h={hidden}: batch {} vs {z}", logits[i]);
                    assert!((f64::from(d.probability(s)) - p).abs() < 2e-6);
                    assert!((f64::from(probs[i]) - p).abs() < 2e-6);
                    if z.abs() > 1e-4 {
                        assert_eq!(valid[i], z > 0.0);
                        assert_eq!(d.is_valid(s), z > 0.0);
                    }
                }
            }
        }
    }

    #[test]
    fn weights_round_trip_and_validation() {
        let d = random(13, Activation::Relu, 3);
        assert_eq!(d.hidden(), 13);
        assert_eq!(Discriminator::new(d.weights()).unwrap(), d);
        let bytes = postcard::to_stdvec(&d).unwrap();
        assert_eq!(bytes, postcard::to_stdvec(&d.weights()).unwrap(), "stored as plain weights");
        assert_eq!(postcard::from_bytes::<Discriminator>(&bytes).unwrap(), d);

        let mut w = d.weights();
        w.w1.pop();
        assert_eq!(
            Discriminator::new(w).unwrap_err(),
            DiscriminatorError::LengthMismatch { hidden: 13, w1: 38, w2: 13 }
        );
        let mut w = d.weights();
        w.w2[2] = f32::NAN;
        assert!(Discriminator::new(w.clone()).is_err());
        assert!(postcard::from_bytes::<Discriminator>(&postcard::to_stdvec(&w).unwrap()).is_err());
        let empty = DiscriminatorWeights { activation: Activation::Tanh, w1: vec![], b1: vec![], w2: vec![], b2: 0.0 };
        assert!(Discriminator::new(empty).is_err());
    }

    #[test]
    fn weights_whose_sums_overflow_are_refused() {
        // Finite output weights of ±3.4·10³⁸ whose sum overflows to ∞ − ∞: a NaN probability.
        let hidden = 24;
        let w2: Vec<f32> = (0..hidden).map(|k| if k % 8 < 4 { 3.4e38 } else { -3.4e38 }).collect();
        for activation in [Activation::Tanh, Activation::Relu] {
            let w = DiscriminatorWeights {
                activation,
                w1: vec![0.0; 3 * hidden],
                b1: vec![10.0; hidden],
                w2: w2.clone(),
                b2: 0.0,
            };
            assert_eq!(Discriminator::new(w).unwrap_err(), DiscriminatorError::TooLarge);
        }
        // A ReLU unit's input grows with its weights: large inputs times modest outputs too.
        let relu = |w_in: f32, w_out: f32| DiscriminatorWeights {
            activation: Activation::Relu,
            w1: vec![w_in; 3],
            b1: vec![0.0],
            w2: vec![w_out],
            b2: 0.0,
        };
        assert_eq!(Discriminator::new(relu(1e20, 1e11)).unwrap_err(), DiscriminatorError::TooLarge);
        // The same input is fine under tanh (its output is at most 1), and large but safe
        // weights load and give probabilities.
        let d = Discriminator::new(DiscriminatorWeights { activation: Activation::Tanh, ..relu(1e20, 1e9) }).unwrap();
        assert!((0.0..=1.0).contains(&d.probability(SwingTwist::new(0.3, -0.2, 1.0))));
        let d = Discriminator::new(relu(1e14, 1e14)).unwrap();
        assert!(d.probability(SwingTwist::new(0.3, 0.2, 1.0)) > 0.999);
    }
    #[test]
    #[should_panic(expected = "3 rotations but 2 outputs")]
    fn batch_length_mismatch_panics() {
        random(4, Activation::Tanh, 1).probabilities(&[SwingTwist::IDENTITY; 3], &mut [0.0; 2]);
    }

    #[test]
    fn activation_names() {
        for &a in Activation::ALL {
            assert_eq!(a.name().parse::<Activation>(), Ok(a));
        }
        let e = "sigmoid".parse::<Activation>().unwrap_err();
        assert_eq!(e.to_string(), "unknown activation 'sigmoid'; expected one of: tanh, relu");
        assert_eq!(Activation::Relu.apply(-2.0), 0.0);
        assert_eq!(Activation::Relu.apply(2.0), 2.0);
    }
}
