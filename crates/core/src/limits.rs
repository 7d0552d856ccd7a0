//! Per-joint learned limits as shipped in model files: a look-up map, optionally a trained
//! discriminator, the joint they were learned on, and where they came from.

use crate::discriminator::Discriminator;
use crate::lookup_map::{LimitsMode, LookupMap};
use crate::model_file::{self, ModelFileError};
use crate::skeleton::JointSpec;
use crate::swing_twist::{Composition, JointFrame, SwingTwist};
use glam::Quat;
use std::path::Path;

/// Where a model came from: enough to rebuild it.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Provenance {
    /// Data set name, e.g. "Human3.6M exp maps".
    pub dataset: String,
    /// Subjects or files the model was learned from, at most
    /// [`MAX_LIST_ENTRIES`](crate::MAX_LIST_ENTRIES) (a longer list is not saved).
    #[serde(with = "crate::model_file::bounded_list")]
    pub subjects: Vec<String>,
    /// The command that built the look-up map (without the output folder).
    pub map_command: String,
    /// The command that trained the discriminator (without the output folder), if one did.
    pub training_command: Option<String>,
    /// Version of the crate that made it.
    pub version: String,
    /// Seed of the random parts, if any.
    pub seed: Option<u64>,
}

/// Test-split figures of a trained discriminator (percentages 0–100 of the test set).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Metrics {
    /// Hidden units of the chosen network.
    pub hidden: usize,
    /// Accuracy, %.
    pub accuracy: f32,
    /// Invalid samples judged valid, % of the test set.
    pub false_positive: f32,
    /// Valid samples judged invalid, % of the test set.
    pub false_negative: f32,
}

/// Everything learned for one joint: the joint it was learned on ([`JointSpec`]), the
/// swing-twist composition its rotations were decomposed with, the look-up map (Eqs. 3–6),
/// the discriminator if one was trained (§4.2) with its test figures, and its provenance.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct JointModel {
    spec: JointSpec,
    composition: Composition,
    map: LookupMap,
    discriminator: Option<Discriminator>,
    metrics: Option<Metrics>,
    provenance: Provenance,
}

impl JointModel {
    /// A model of the joint `spec` holding only a look-up map, learned with the default
    /// (intrinsic) composition; a discriminator is added by training.
    #[must_use]
    pub fn from_map(spec: JointSpec, map: LookupMap, provenance: Provenance) -> Self {
        Self { spec, composition: Composition::Intrinsic, map, discriminator: None, metrics: None, provenance }
    }

    /// This model with the composition its map was learned in.
    #[must_use]
    pub fn with_composition(self, composition: Composition) -> Self {
        Self { composition, ..self }
    }

    /// This model with a trained discriminator, its test figures and the provenance that now
    /// includes its training.
    #[must_use]
    pub fn with_discriminator(self, discriminator: Discriminator, metrics: Metrics, provenance: Provenance) -> Self {
        Self { discriminator: Some(discriminator), metrics: Some(metrics), provenance, ..self }
    }

    /// This model with another look-up map and provenance, for the same joint (its
    /// discriminator, trained on the old map, is dropped).
    #[must_use]
    pub fn with_map(self, map: LookupMap, provenance: Provenance) -> Self {
        Self { map, provenance, discriminator: None, metrics: None, ..self }
    }

    /// The joint's name in its skeleton.
    #[must_use]
    pub fn joint(&self) -> &str {
        self.spec.name()
    }

    /// The joint the limits were learned on.
    #[must_use]
    pub fn spec(&self) -> &JointSpec {
        &self.spec
    }

    /// The frame whose +y is the joint's twist axis.
    #[must_use]
    pub fn frame(&self) -> JointFrame {
        self.spec.frame()
    }

    /// The swing-twist composition the map and network were learned in.
    #[must_use]
    pub fn composition(&self) -> Composition {
        self.composition
    }

    /// The method that built the map.
    #[must_use]
    pub fn mode(&self) -> LimitsMode {
        self.map.mode()
    }

    /// The look-up map (Eqs. 3–6).
    #[must_use]
    pub fn map(&self) -> &LookupMap {
        &self.map
    }

    /// The trained discriminator, if any.
    #[must_use]
    pub fn discriminator(&self) -> Option<&Discriminator> {
        self.discriminator.as_ref()
    }

    /// The discriminator's test figures, if it was trained.
    #[must_use]
    pub fn metrics(&self) -> Option<&Metrics> {
        self.metrics.as_ref()
    }

    /// Where the model came from.
    #[must_use]
    pub fn provenance(&self) -> &Provenance {
        &self.provenance
    }

    /// Reads a model file.
    ///
    /// # Errors
    /// [`ModelFileError`] if the file cannot be read or decoded.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, ModelFileError> {
        model_file::load(path.as_ref())
    }

    /// Decodes a model file's bytes; `name` names the source in errors.
    ///
    /// # Errors
    /// [`ModelFileError`] if the bytes are not a model file of this version.
    pub fn from_bytes(name: impl AsRef<Path>, bytes: &[u8]) -> Result<Self, ModelFileError> {
        model_file::from_bytes(name.as_ref(), bytes)
    }

    /// The bytes of this model's file.
    ///
    /// # Errors
    /// [`ModelFileError`] if the model cannot be encoded.
    pub fn to_bytes(&self) -> Result<Vec<u8>, ModelFileError> {
        model_file::to_bytes(self).map_err(|e| ModelFileError::encode(self.joint(), &e))
    }

    /// Writes a model file atomically.
    ///
    /// # Errors
    /// [`ModelFileError`] if the file cannot be written.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), ModelFileError> {
        model_file::save(path.as_ref(), self)
    }

    /// The swing-twist maps of a joint-local rotation in this joint's frame, or `None` for a
    /// non-finite or zero quaternion.
    #[must_use]
    #[inline]
    pub fn swing_twist(&self, local: Quat) -> Option<SwingTwist> {
        SwingTwist::from_quat_in_frame(local, self.spec.frame(), self.composition).ok()
    }

    /// The probability in `[0, 1]` that `local` is a valid rotation of this joint.
    ///
    /// `local` is the joint's column-vector rotation relative to its parent (as the readers
    /// give it; any length, `q` and `−q` alike). It is decomposed in the joint's frame and
    /// composition, then judged by the discriminator, or, for a model without one, by the
    /// look-up map (Eq. 6), which gives exactly 0 or 1. A non-finite or zero quaternion gives 0.
    #[must_use]
    #[inline]
    pub fn probability(&self, local: Quat) -> f32 {
        self.swing_twist(local).map_or(0.0, |st| match &self.discriminator {
            Some(d) => d.probability(st),
            None => f32::from(u8::from(self.map.is_valid(st))),
        })
    }

    /// Whether `local` is a valid rotation of this joint: [`Self::probability`] ≥ 0.5, computed
    /// without the sigmoid as the logit's sign (see [`Discriminator::is_valid`] for the
    /// band of logits, about 6·10⁻⁸ wide, where the two differ).
    #[must_use]
    #[inline]
    pub fn is_valid(&self, local: Quat) -> bool {
        self.swing_twist(local).is_some_and(|st| match &self.discriminator {
            Some(d) => d.is_valid(st),
            None => self.map.is_valid(st),
        })
    }

    /// [`Self::probability`] of each rotation of a batch, into `out`, without allocating; with
    /// a discriminator, through its batched SIMD kernels.
    ///
    /// # Panics
    /// If `out.len() != local.len()`.
    pub fn probabilities(&self, local: &[Quat], out: &mut [f32]) {
        assert_eq!(local.len(), out.len(), "probabilities: {} rotations but {} outputs", local.len(), out.len());
        self.batch(local, |d, st, out: &mut [f32]| d.probabilities(st, out), |v| f32::from(u8::from(v)), 0.0, out);
    }

    /// [`Self::is_valid`] of each rotation of a batch, into `out`, without allocating.
    ///
    /// # Panics
    /// If `out.len() != local.len()`.
    pub fn classify(&self, local: &[Quat], out: &mut [bool]) {
        assert_eq!(local.len(), out.len(), "classify: {} rotations but {} outputs", local.len(), out.len());
        self.batch(local, |d, st, out: &mut [bool]| d.classify(st, out), |v| v, false, out);
    }

    /// Decomposes `local` in stack-sized chunks and judges each chunk at once; `bad` is the
    /// answer for a rotation that cannot be decomposed.
    fn batch<T: Copy>(
        &self,
        local: &[Quat],
        judge: impl Fn(&Discriminator, &[SwingTwist], &mut [T]),
        from_map: impl Fn(bool) -> T,
        bad: T,
        out: &mut [T],
    ) {
        const CHUNK: usize = 256;
        let mut st = [SwingTwist::IDENTITY; CHUNK];
        let mut ok = [false; CHUNK];
        for (q, out) in local.chunks(CHUNK).zip(out.chunks_mut(CHUNK)) {
            let n = q.len();
            for i in 0..n {
                let s = self.swing_twist(q[i]);
                ok[i] = s.is_some();
                st[i] = s.unwrap_or(SwingTwist::IDENTITY);
            }
            match &self.discriminator {
                Some(d) => judge(d, &st[..n], out),
                None => out.iter_mut().zip(&st[..n]).for_each(|(o, &s)| *o = from_map(self.map.is_valid(s))),
            }
            out.iter_mut().zip(&ok[..n]).filter(|(_, ok)| !**ok).for_each(|(o, _)| *o = bad);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bins::Grid;
    use crate::discriminator::{Activation, DiscriminatorWeights};
    use crate::lookup_map::LookupMapBuilder;
    use crate::skeleton::Skeleton;
    use rand::{RngExt, SeedableRng};

    /// A right hip (twist axis −y) whose map holds swings around (0.3, 0.2) rad and twists in
    /// [−0.5, 0.5]; with `net`, a discriminator of "twist below 0.2 rad".
    fn model(net: bool) -> JointModel {
        let mut b = LookupMapBuilder::new(Grid::PAPER);
        for i in 0..40 {
            for j in 0..40 {
                for t in [-0.5, 0.5] {
                    b.add(SwingTwist::new(0.2 + 0.005 * i as f32, 0.1 + 0.005 * j as f32, t));
                }
            }
        }
        let d = DiscriminatorWeights {
            activation: Activation::Tanh,
            w1: vec![0.0, 0.0, -30.0],
            b1: vec![6.0 / std::f32::consts::PI],
            w2: vec![4.0],
            b2: 0.0,
        };
        let skeleton = Skeleton::h36m();
        let spec = JointSpec::from_skeleton(&skeleton, skeleton.index_of("RightUpLeg").unwrap()).unwrap();
        let m = JointModel::from_map(spec, b.build(), Provenance::default());
        if net {
            m.with_discriminator(Discriminator::new(d).unwrap(), Metrics::default(), Provenance::default())
        } else {
            m
        }
    }

    #[test]
    fn queries_decompose_in_the_joint_frame() {
        for net in [false, true] {
            let m = model(net);
            let q = |s1, s2, tau| SwingTwist::new(s1, s2, tau).to_quat_in_frame(m.frame(), m.composition());
            let inside = q(0.3, 0.2, 0.0);
            assert!(m.is_valid(inside) && m.probability(inside) > 0.9, "net {net}: {}", m.probability(inside));
            assert!(m.is_valid(-inside * 2.0), "any length and sign");
            // Twist 0.4: inside the map's interval, beyond the network's 0.2.
            let twisted = q(0.3, 0.2, 0.4);
            assert_eq!(m.is_valid(twisted), !net);
            // The same rotation read in the identity frame is a different (invalid) one.
            assert!(!m.map().is_valid(SwingTwist::from_quat(inside, Composition::Intrinsic).unwrap()));
            let outside = if net { q(0.3, 0.2, 0.5) } else { q(-1.0, 0.2, 0.0) };
            assert!(!m.is_valid(outside) && m.probability(outside) < 0.1, "net {net}");
            for bad in [Quat::from_xyzw(f32::NAN, 0.0, 0.0, 1.0), Quat::from_xyzw(0.0, 0.0, 0.0, 0.0)] {
                assert_eq!(m.probability(bad), 0.0);
                assert!(!m.is_valid(bad));
            }
        }
        let m = model(false);
        assert_eq!(m.probability(q_of(&m, 0.3, 0.2, 0.0)), 1.0, "the map answers exactly 0 or 1");
    }

    fn q_of(m: &JointModel, s1: f32, s2: f32, tau: f32) -> Quat {
        SwingTwist::new(s1, s2, tau).to_quat_in_frame(m.frame(), m.composition())
    }

    #[test]
    fn batches_equal_single_queries() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(4);
        for net in [false, true] {
            let m = model(net);
            let mut qs: Vec<Quat> = (0..700)
                .map(|_| q_of(&m, rng.random_range(0.0..0.6), rng.random_range(0.0..0.4), rng.random_range(-0.6..0.6)))
                .collect();
            qs[17] = Quat::from_xyzw(f32::NAN, 0.0, 0.0, 1.0);
            qs[300] = Quat::from_xyzw(0.0, 0.0, 0.0, 0.0);
            let (mut p, mut v) = (vec![0.5; qs.len()], vec![true; qs.len()]);
            m.probabilities(&qs, &mut p);
            m.classify(&qs, &mut v);
            for (i, &q) in qs.iter().enumerate() {
                assert!((p[i] - m.probability(q)).abs() < 1e-5, "{i}: {} vs {}", p[i], m.probability(q));
                assert_eq!(v[i], m.is_valid(q), "{i}");
            }
            assert_eq!((p[17], v[17], p[300], v[300]), (0.0, false, 0.0, false));
            let valid = v.iter().filter(|&&v| v).count();
            assert!(valid > 50 && valid < 600, "{valid}");
        }
    }
}
