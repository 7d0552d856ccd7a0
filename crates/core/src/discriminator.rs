//! MLP discriminators `3 → h → 1` (paper §4.2): the probability that a rotation is valid.
//!
//! Inputs are `(s1, s2, tau) / π`, i.e. scaled from `[−π, π]` to `[−1, 1]`; one hidden layer
//! with a [`Activation`]; a sigmoid output. Weights are trained by the `train` crate.

use crate::swing_twist::SwingTwist;
use std::f32::consts::FRAC_1_PI;

/// The hidden layer's activation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Activation {
    /// `tanh(x)`, the default.
    #[default]
    Tanh,
    /// `max(x, 0)`.
    Relu,
}

impl Activation {
    /// Applies the activation.
    #[must_use]
    #[inline]
    pub fn apply(self, x: f32) -> f32 {
        match self {
            Self::Tanh => x.tanh(),
            Self::Relu => x.max(0.0),
        }
    }
}

/// Weights of a `3 → hidden → 1` MLP.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Discriminator {
    /// Hidden activation.
    pub activation: Activation,
    /// Hidden weights, `hidden × 3`, row-major (`w1[3 * k + i]` from input `i` to unit `k`).
    pub w1: Vec<f32>,
    /// Hidden biases, `hidden`.
    pub b1: Vec<f32>,
    /// Output weights, `hidden`.
    pub w2: Vec<f32>,
    /// Output bias.
    pub b2: f32,
}

impl Discriminator {
    /// Number of hidden units.
    #[must_use]
    pub fn hidden(&self) -> usize {
        self.b1.len()
    }

    /// The network's input for a rotation: `(s1, s2, tau) / π`.
    #[must_use]
    #[inline]
    pub fn input(st: SwingTwist) -> [f32; 3] {
        [st.s1 * FRAC_1_PI, st.s2 * FRAC_1_PI, st.tau * FRAC_1_PI]
    }

    /// The output logit for a rotation.
    #[must_use]
    pub fn logit(&self, st: SwingTwist) -> f32 {
        let x = Self::input(st);
        let mut z = self.b2;
        for k in 0..self.hidden() {
            let a = self.b1[k] + self.w1[3 * k] * x[0] + self.w1[3 * k + 1] * x[1] + self.w1[3 * k + 2] * x[2];
            z += self.w2[k] * self.activation.apply(a);
        }
        z
    }

    /// The probability that the rotation is valid, in `[0, 1]`.
    #[must_use]
    pub fn probability(&self, st: SwingTwist) -> f32 {
        1.0 / (1.0 + (-self.logit(st)).exp())
    }

    /// Whether the rotation is valid (probability ≥ 0.5).
    #[must_use]
    pub fn is_valid(&self, st: SwingTwist) -> bool {
        self.logit(st) >= 0.0
    }
}
