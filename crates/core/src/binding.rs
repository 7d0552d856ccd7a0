//! Limits bound to a skeleton, and verdicts on whole poses.
//!
//! [`LimitSet::bind`] pairs every model of a set with the joint of a [`Skeleton`] it was
//! learned on ([`JointSpec::find`]: the same name, parent, twist child and twist axis), or
//! says, joint by joint, why it cannot ([`BindError`]). The [`BoundLimits`] it returns judge a
//! pose from its local rotations ([`BoundLimits::judge`]) into a [`PoseVerdict`]: per joint the
//! swing-twist maps, the look-up map's answer (Eq. 6) and the discriminator's probability.
//! [`Decomposition`] is the same decomposition for joints without limits yet (the joints a map
//! is learned for), and `MotionSamples` (with the `readers` feature) streams it over a motion.

use crate::limit_set::LimitSet;
use crate::limits::JointModel;
use crate::pose::PoseKernel;
use crate::skeleton::{JointSpec, Mismatch, Skeleton};
use crate::swing_twist::{Composition, JointFrame, SwingTwist};
use glam::Quat;
use std::fmt;
use std::sync::Arc;

/// Who decides whether a joint rotation is valid.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Judge {
    /// The trained discriminator (probability ≥ 0.5, §4.2); the look-up map for a joint
    /// without one.
    #[default]
    Discriminator,
    /// The look-up map alone (Eq. 6).
    Map,
}

crate::named::named!(Judge, "judge" {
    Discriminator => "discriminator",
    Map => "map",
});

/// Why a limit set does not fit a skeleton: every model that does not, and why.
#[derive(Clone, Debug, PartialEq)]
pub struct BindError {
    /// Where the limits came from.
    pub limits: String,
    /// One entry per model that does not fit, in the set's order.
    pub mismatches: Vec<Mismatch>,
    /// Models in the set.
    pub models: usize,
}

impl fmt::Display for BindError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}: the limits do not fit this skeleton ({} of {} joints differ from the skeleton they were learned on)",
            self.limits,
            self.mismatches.len(),
            self.models
        )?;
        for m in &self.mismatches {
            write!(f, "\n  {m}")?;
        }
        Ok(())
    }
}

impl std::error::Error for BindError {}

impl BindError {
    /// The joint whose bone points farthest from the one the limits were learned with, and by
    /// how many degrees ([`Mismatch::TwistAxis`]); the first of equals, in the set's order.
    /// `None` if no bone differs in direction.
    #[must_use]
    pub fn widest_bone(&self) -> Option<(&str, f32)> {
        self.mismatches
            .iter()
            .filter_map(|m| match m {
                Mismatch::TwistAxis { joint, expected, found: Some(found) } => {
                    Some((joint.as_str(), found.angle_between(*expected).to_degrees()))
                }
                _ => None,
            })
            .fold(
                None,
                |widest: Option<(&str, f32)>, m| if widest.is_none_or(|w| m.1 > w.1) { Some(m) } else { widest },
            )
    }

    /// How many joints differ, and the widest bone: `"6 of 10 joints; bones up to 4.5° apart,
    /// at Neck1"` (the name escaped, as [`shown`](crate::shown) does).
    #[must_use]
    pub fn summary(&self) -> String {
        let widest = self.widest_bone().map_or_else(String::new, |(joint, deg)| {
            format!("; bones up to {deg:.1}° apart, at {}", crate::shown(joint))
        });
        format!("{} of {} joints{widest}", self.mismatches.len(), self.models)
    }
}

/// One joint of a [`BoundLimits`]: its index in the skeleton and its model.
#[derive(Clone, Debug, PartialEq)]
pub struct BoundJoint {
    index: usize,
    model: Arc<JointModel>,
}

impl BoundJoint {
    /// The joint's index in the skeleton the limits are bound to.
    #[must_use]
    pub fn index(&self) -> usize {
        self.index
    }

    /// The joint's model.
    #[must_use]
    pub fn model(&self) -> &JointModel {
        &self.model
    }

    /// The joint's name.
    #[must_use]
    pub fn name(&self) -> &str {
        self.model.joint()
    }
}

/// A limit set bound to a skeleton: which joint each model judges (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct BoundLimits {
    /// In skeleton order.
    joints: Vec<BoundJoint>,
    decomposition: Decomposition,
    kernel: PoseKernel,
    skeleton_len: usize,
}

impl LimitSet {
    /// Binds every model of this set to the joint of `skeleton` it was learned on.
    ///
    /// # Errors
    /// [`BindError`] listing every model whose joint is missing, hangs from another parent,
    /// twists about another child or points another way at rest ([`JointSpec::find`]).
    pub fn bind(&self, skeleton: &Skeleton) -> Result<BoundLimits, BindError> {
        let mut joints = Vec::with_capacity(self.len());
        let mut mismatches = Vec::new();
        for model in self.shared() {
            match model.spec().find(skeleton) {
                Ok(index) => joints.push(BoundJoint { index, model: Arc::clone(model) }),
                Err(m) => mismatches.push(m),
            }
        }
        if !mismatches.is_empty() {
            return Err(BindError { limits: self.source().to_string(), mismatches, models: self.len() });
        }
        joints.sort_by_key(|j| j.index);
        let decomposition =
            Decomposition::new(joints.iter().map(|j| (j.index, j.model.frame(), j.model.composition())));
        let kernel = PoseKernel::new(&joints);
        Ok(BoundLimits { joints, decomposition, kernel, skeleton_len: skeleton.len() })
    }
}

impl BoundLimits {
    /// The bound joints, in skeleton order.
    #[must_use]
    pub fn joints(&self) -> &[BoundJoint] {
        &self.joints
    }

    /// Number of bound joints.
    #[must_use]
    pub fn len(&self) -> usize {
        self.joints.len()
    }

    /// Whether no joint is bound (never, for a bound set).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.joints.is_empty()
    }

    /// Number of joints of the skeleton the limits are bound to: the length of a pose.
    #[must_use]
    pub fn skeleton_len(&self) -> usize {
        self.skeleton_len
    }

    /// The position among [`Self::joints`] of skeleton joint `index`, if it is bound.
    #[must_use]
    pub fn position(&self, index: usize) -> Option<usize> {
        self.joints.binary_search_by_key(&index, |j| j.index).ok()
    }

    /// The model judging skeleton joint `index`, if it is bound.
    #[must_use]
    pub fn model_of(&self, index: usize) -> Option<&JointModel> {
        self.position(index).map(|k| self.joints[k].model())
    }

    /// The decomposition of the bound joints' rotations, each in its model's frame and
    /// composition.
    #[must_use]
    pub fn decomposition(&self) -> &Decomposition {
        &self.decomposition
    }

    /// Judges a pose by the discriminators (the maps where a joint has none).
    ///
    /// `locals[j]` is skeleton joint `j`'s column-vector rotation relative to its parent (any
    /// length, `q` and `−q` alike).
    ///
    /// # Panics
    /// If `locals` does not hold one rotation per skeleton joint ([`Self::skeleton_len`]).
    #[must_use]
    pub fn judge(&self, locals: &[Quat]) -> PoseVerdict {
        let mut out = PoseVerdict::default();
        self.judge_into(locals, Judge::Discriminator, &mut out);
        out
    }

    /// Judges a pose by `judge` into `out`, reusing its storage: no allocation once `out` has
    /// held a verdict of this many joints. With [`Judge::Map`] no network runs and every
    /// probability is `None`.
    ///
    /// # Panics
    /// As [`Self::judge`].
    pub fn judge_into(&self, locals: &[Quat], judge: Judge, out: &mut PoseVerdict) {
        assert_eq!(
            locals.len(),
            self.skeleton_len,
            "a pose of {} rotations for a skeleton of {} joints",
            locals.len(),
            self.skeleton_len
        );
        self.kernel.judge(&self.joints, locals, judge, &mut out.joints);
    }
}

/// The verdict on one joint of a pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointVerdict {
    /// The joint's index in the skeleton.
    pub joint: usize,
    /// Its rotation as swing-twist maps in its model's frame and composition, radians;
    /// `None` for a NaN, infinite or zero quaternion.
    pub st: Option<SwingTwist>,
    /// Whether the look-up map accepts it (Eq. 6); false without `st`.
    pub map_valid: bool,
    /// The discriminator's probability that it is valid (0 without `st`); `None` when the
    /// model has no discriminator or the pose was judged by the map alone.
    pub probability: Option<f32>,
}

impl JointVerdict {
    /// The verdict: the discriminator's (probability ≥ 0.5) where it ran, else the map's. (For
    /// logits from about −2⁻²⁴ up to 0, whose probability rounds to 0.5, this accepts what
    /// [`Discriminator::is_valid`](crate::Discriminator::is_valid) rejects.)
    #[must_use]
    pub fn is_valid(&self) -> bool {
        self.probability.map_or(self.map_valid, |p| p >= 0.5)
    }

    /// Whether map and discriminator disagree (never when the discriminator did not run).
    #[must_use]
    pub fn disagrees(&self) -> bool {
        self.probability.is_some_and(|p| (p >= 0.5) != self.map_valid)
    }
}

/// The verdicts on every bound joint of a pose, in skeleton order; any number of joints.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PoseVerdict {
    joints: Vec<JointVerdict>,
}

impl PoseVerdict {
    /// A verdict of these joints' verdicts, sorted here by skeleton index (e.g. a caller's
    /// own judging, to log it in a [`VerdictLog`]).
    #[must_use]
    pub fn from_joints(mut joints: Vec<JointVerdict>) -> Self {
        joints.sort_by_key(|j| j.joint);
        Self { joints }
    }

    /// Every bound joint's verdict, in skeleton order.
    #[must_use]
    pub fn joints(&self) -> &[JointVerdict] {
        &self.joints
    }

    /// The verdict on skeleton joint `index`, if it is bound.
    #[must_use]
    pub fn of(&self, index: usize) -> Option<&JointVerdict> {
        self.joints.binary_search_by_key(&index, |v| v.joint).ok().map(|k| &self.joints[k])
    }

    /// The joints judged invalid.
    pub fn invalid(&self) -> impl Iterator<Item = &JointVerdict> + '_ {
        self.joints.iter().filter(|v| !v.is_valid())
    }

    /// Whether every bound joint is valid.
    #[must_use]
    pub fn is_valid(&self) -> bool {
        self.joints.iter().all(JointVerdict::is_valid)
    }
}

/// The verdicts on a sequence of poses (the frames of a motion), compact: per pose one bit
/// per bound joint for each judge, and the smallest discriminator probability.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct VerdictLog {
    words: usize,
    poses: usize,
    map_invalid: Vec<u64>,
    net_invalid: Vec<u64>,
    min_probability: Vec<f32>,
}

impl VerdictLog {
    /// An empty log of poses of `joints` bound joints.
    #[must_use]
    pub fn new(joints: usize) -> Self {
        Self { words: joints.div_ceil(64).max(1), ..Self::default() }
    }

    /// Appends the verdict on one pose (of the number of joints the log was made for).
    pub fn push(&mut self, v: &PoseVerdict) {
        let start = self.map_invalid.len();
        self.map_invalid.resize(start + self.words, 0);
        self.net_invalid.resize(start + self.words, 0);
        for (k, j) in v.joints.iter().enumerate().take(self.words * 64) {
            let (w, bit) = (start + k / 64, 1u64 << (k % 64));
            if !j.map_valid {
                self.map_invalid[w] |= bit;
            }
            if !j.is_valid() {
                self.net_invalid[w] |= bit;
            }
        }
        self.min_probability.push(v.joints.iter().filter_map(|j| j.probability).fold(1.0, f32::min));
        self.poses += 1;
    }

    /// Poses logged.
    #[must_use]
    pub fn len(&self) -> usize {
        self.poses
    }

    /// Whether no pose is logged.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.poses == 0
    }

    fn words(&self, pose: usize, judge: Judge) -> &[u64] {
        let bits = match judge {
            Judge::Discriminator => &self.net_invalid,
            Judge::Map => &self.map_invalid,
        };
        &bits[pose * self.words..(pose + 1) * self.words]
    }

    /// Whether `judge` called bound joint `k` (a position in [`BoundLimits::joints`]) of
    /// pose `pose` invalid ([`Judge::Discriminator`]: the map where a joint has no network).
    ///
    /// # Panics
    /// If `pose` is not logged.
    #[must_use]
    pub fn is_invalid(&self, pose: usize, k: usize, judge: Judge) -> bool {
        self.words(pose, judge).get(k / 64).is_some_and(|w| w >> (k % 64) & 1 == 1)
    }

    /// The bound joints (positions in [`BoundLimits::joints`]) `judge` called invalid in `pose`.
    ///
    /// # Panics
    /// If `pose` is not logged.
    pub fn invalid(&self, pose: usize, judge: Judge) -> impl Iterator<Item = usize> + '_ {
        let words = self.words(pose, judge);
        words
            .iter()
            .enumerate()
            .flat_map(|(w, &bits)| (0..64).filter(move |b| bits >> b & 1 == 1).map(move |b| w * 64 + b))
    }

    /// The bound joints where the map and the discriminator disagree in `pose`.
    ///
    /// # Panics
    /// If `pose` is not logged.
    pub fn disagreements(&self, pose: usize) -> impl Iterator<Item = usize> + '_ {
        let (m, n) = (self.words(pose, Judge::Map), self.words(pose, Judge::Discriminator));
        m.iter().zip(n).enumerate().flat_map(|(w, (&a, &b))| {
            let bits = a ^ b;
            (0..64).filter(move |i| bits >> i & 1 == 1).map(move |i| w * 64 + i)
        })
    }

    /// How many bound joints `judge` called invalid in `pose`.
    ///
    /// # Panics
    /// If `pose` is not logged.
    #[must_use]
    pub fn count(&self, pose: usize, judge: Judge) -> u32 {
        self.words(pose, judge).iter().map(|w| w.count_ones()).sum()
    }

    /// The smallest discriminator probability over the joints of `pose` (1 where no network
    /// ran).
    ///
    /// # Panics
    /// If `pose` is not logged.
    #[must_use]
    pub fn min_probability(&self, pose: usize) -> f32 {
        self.min_probability[pose]
    }
}

/// Joints of a skeleton whose rotations are decomposed into swing-twist maps, each in its own
/// frame and composition: the joints a [`BoundLimits`] judges, or the limited joints of a
/// skeleton whose maps are being learned ([`Decomposition::of_specs`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Decomposition {
    joints: Vec<(usize, JointFrame, Composition)>,
}

impl Decomposition {
    /// The decomposition of joints `(skeleton index, frame, composition)`, in the order given.
    #[must_use]
    pub fn new(joints: impl IntoIterator<Item = (usize, JointFrame, Composition)>) -> Self {
        Self { joints: joints.into_iter().collect() }
    }

    /// The decomposition of the joints of `specs` in `skeleton` (each in its spec's frame,
    /// intrinsic composition), in the order of `specs`.
    ///
    /// # Errors
    /// The first spec that does not fit `skeleton` ([`JointSpec::find`]).
    pub fn of_specs(skeleton: &Skeleton, specs: &[JointSpec]) -> Result<Self, Mismatch> {
        let joints = specs
            .iter()
            .map(|s| s.find(skeleton).map(|j| (j, s.frame(), Composition::Intrinsic)))
            .collect::<Result<_, _>>()?;
        Ok(Self { joints })
    }

    /// The joints `(skeleton index, frame, composition)`, in order.
    #[must_use]
    pub fn joints(&self) -> &[(usize, JointFrame, Composition)] {
        &self.joints
    }

    /// Number of joints decomposed.
    #[must_use]
    pub fn len(&self) -> usize {
        self.joints.len()
    }

    /// Whether no joint is decomposed.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.joints.is_empty()
    }

    /// Each joint's swing-twist maps of the pose `locals` into `out` (cleared first; `None`
    /// for a NaN, infinite or zero quaternion).
    ///
    /// # Panics
    /// If a joint's index is outside `locals`.
    pub fn decompose_into(&self, locals: &[Quat], out: &mut Vec<Option<SwingTwist>>) {
        out.clear();
        out.extend(self.joints.iter().map(|&(j, frame, c)| SwingTwist::from_quat_in_frame(locals[j], frame, c).ok()));
    }
}

#[cfg(feature = "readers")]
pub use motion::MotionSamples;

#[cfg(feature = "readers")]
mod motion {
    use super::Decomposition;
    use crate::readers::{Frame, MotionReader, ReadError};
    use crate::swing_twist::SwingTwist;

    /// The swing-twist maps of a [`Decomposition`]'s joints in every frame of a motion,
    /// streamed: one frame in memory at a time.
    pub struct MotionSamples<'a> {
        reader: MotionReader,
        decomposition: &'a Decomposition,
        frame: Frame,
        samples: Vec<Option<SwingTwist>>,
        frames: u64,
    }

    impl<'a> MotionSamples<'a> {
        /// The samples of `reader`'s frames. The decomposition must have been made for the
        /// reader's skeleton (e.g. [`Decomposition::of_specs`] with `reader.skeleton()`).
        #[must_use]
        pub fn new(reader: MotionReader, decomposition: &'a Decomposition) -> Self {
            Self { reader, decomposition, frame: Frame::default(), samples: Vec::new(), frames: 0 }
        }

        /// The reader.
        #[must_use]
        pub fn reader(&self) -> &MotionReader {
            &self.reader
        }

        /// Reads the next frame; its samples, one per joint of the decomposition, in order;
        /// `Ok(None)` at the end of the motion.
        ///
        /// # Errors
        /// The reader's error, naming the file and the line.
        pub fn next_frame(&mut self) -> Result<Option<&[Option<SwingTwist>]>, ReadError> {
            if !self.reader.next_frame(&mut self.frame)? {
                return Ok(None);
            }
            self.frames += 1;
            self.decomposition.decompose_into(&self.frame.rotations, &mut self.samples);
            Ok(Some(&self.samples))
        }

        /// The frame last read.
        #[must_use]
        pub fn frame(&self) -> &Frame {
            &self.frame
        }

        /// Frames read so far.
        #[must_use]
        pub fn frames_read(&self) -> u64 {
            self.frames
        }

        /// The reader's doubt about the file's rotation unit ([`MotionReader::units_doubt`]).
        #[must_use]
        pub fn units_doubt(&self) -> Option<crate::UnitsDoubt> {
            self.reader.units_doubt()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bins::Grid;
    use crate::discriminator::{Activation, Discriminator, DiscriminatorWeights};
    use crate::limits::{Metrics, Provenance};
    use crate::lookup_map::LookupMapBuilder;
    use crate::skeleton::{H36M_LIMITED_JOINTS, Joint};
    use glam::Vec3;

    #[test]
    fn a_bind_error_names_its_widest_bone_the_first_of_equals() {
        use glam::Vec3;
        let tilted = |joint: &str, deg: f32| Mismatch::TwistAxis {
            joint: joint.into(),
            expected: Vec3::Y,
            found: Some(Vec3::new(deg.to_radians().sin(), deg.to_radians().cos(), 0.0)),
        };
        let mismatches = vec![
            tilted("Spine", 2.0),
            tilted("LeftArm", 40.0),
            Mismatch::Child { joint: "Head".into(), expected: Some("Site".into()), found: None },
            tilted("LeftHand", 40.0),
        ];
        let e = BindError { limits: "shipped h36m/paper".into(), mismatches, models: 14 };
        assert!(e.widest_bone().is_some_and(|(joint, deg)| joint == "LeftArm" && (deg - 40.0).abs() < 1e-3));
        assert_eq!(e.summary(), "4 of 14 joints; bones up to 40.0° apart, at LeftArm");
        let e = BindError { mismatches: vec![Mismatch::MissingJoint { joint: "Head".into() }], ..e };
        assert_eq!((e.widest_bone(), e.summary().as_str()), (None, "1 of 14 joints"));
    }

    /// A model of H36M joint `name` whose map holds swings within 20° of zero with twists in
    /// [−30°, 30°]; with `net`, a discriminator of "twist below 10°".
    fn model(skeleton: &Skeleton, name: &str, net: bool) -> JointModel {
        let mut b = LookupMapBuilder::new(Grid::PAPER);
        for i in -20..20 {
            for k in -20..20 {
                for t in [-30.0, 30.0] {
                    b.add(SwingTwist::from_degrees(i as f32 + 0.5, k as f32 + 0.5, t));
                }
            }
        }
        let spec = JointSpec::from_skeleton(skeleton, skeleton.index_of(name).unwrap()).unwrap();
        let m = JointModel::from_map(spec, b.build(), Provenance::default());
        if !net {
            return m;
        }
        let w = DiscriminatorWeights {
            activation: Activation::Tanh,
            w1: vec![0.0, 0.0, -30.0],
            b1: vec![30.0 * 10.0 / 180.0],
            w2: vec![4.0],
            b2: 0.0,
        };
        m.with_discriminator(Discriminator::new(w).unwrap(), Metrics::default(), Provenance::default())
    }

    fn set(models: &[JointModel]) -> LimitSet {
        let bytes: Vec<(String, Vec<u8>)> =
            models.iter().map(|m| (format!("{}.jlim", m.joint()), m.to_bytes().unwrap())).collect();
        LimitSet::from_bytes("test", bytes.iter().map(|(n, b)| (n.as_str(), b.as_slice()))).unwrap()
    }

    fn joint(name: &str, parent: Option<usize>, offset: [f32; 3]) -> Joint {
        Joint { name: name.into(), parent, offset: Vec3::from_array(offset), dof: 3, end_site: None }
    }

    #[test]
    fn h36m_limits_bind_to_h36m_in_skeleton_order_and_judge_each_joint() {
        let s = Skeleton::h36m();
        let models: Vec<JointModel> = H36M_LIMITED_JOINTS.iter().map(|n| model(&s, n, n.starts_with("Left"))).collect();
        let bound = set(&models).bind(&s).unwrap();
        assert_eq!(bound.len(), 14);
        let indices: Vec<usize> = bound.joints().iter().map(BoundJoint::index).collect();
        assert!(indices.windows(2).all(|w| w[0] < w[1]), "skeleton order: {indices:?}");
        assert_eq!(bound.skeleton_len(), 32);
        let arm = s.index_of("LeftArm").unwrap();
        let hip = s.index_of("RightUpLeg").unwrap();
        assert_eq!(bound.model_of(arm).unwrap().joint(), "LeftArm");
        assert!(bound.model_of(0).is_none());

        let mut pose = vec![Quat::IDENTITY; 32];
        let frame = |j: usize| bound.model_of(j).unwrap().frame();
        // LeftArm twisted 20°: inside the map's [−30°, 30°], outside the network's 10°.
        pose[arm] = SwingTwist::from_degrees(5.0, 5.0, 20.0).to_quat_in_frame(frame(arm), Composition::Intrinsic);
        // RightUpLeg swung 40°: outside the map (no network).
        pose[hip] = SwingTwist::from_degrees(40.0, 0.0, 0.0).to_quat_in_frame(frame(hip), Composition::Intrinsic);
        let v = bound.judge(&pose);
        assert_eq!(v.joints().len(), 14);
        let a = v.of(arm).unwrap();
        assert!(a.map_valid && !a.is_valid() && a.disagrees() && a.probability.unwrap() < 0.5, "{a:?}");
        let h = v.of(hip).unwrap();
        assert!(!h.map_valid && !h.is_valid() && h.probability.is_none(), "{h:?}");
        let invalid: Vec<usize> = v.invalid().map(|j| j.joint).collect();
        assert_eq!(invalid, [hip, arm]);
        assert!(!v.is_valid());
        // Every joint's verdict is its model's own answer.
        for j in v.joints() {
            let m = bound.model_of(j.joint).unwrap();
            assert_eq!(j.is_valid(), m.is_valid(pose[j.joint]), "{}", m.joint());
        }
        // The whole-pose kernel decomposes as single queries do, bit for bit, on any rotation.
        let mut rng = <rand_pcg::Pcg64Mcg as rand::SeedableRng>::seed_from_u64(3);
        for _ in 0..2000 {
            let mut random = pose.clone();
            for q in &mut random {
                let c: [f32; 4] = std::array::from_fn(|_| rand::RngExt::random_range(&mut rng, -1.0..1.0));
                *q = Quat::from_array(c) * rand::RngExt::random_range(&mut rng, 0.1..3.0);
            }
            let v = bound.judge(&random);
            for j in v.joints() {
                let m = bound.model_of(j.joint).unwrap();
                let single = m.swing_twist(random[j.joint]);
                assert_eq!(j.st.map(SwingTwist::to_array), single.map(SwingTwist::to_array), "{}", m.joint());
                assert_eq!(j.map_valid, single.is_some_and(|s| m.map().is_valid(s)));
                let p = m.discriminator().map(|_| m.probability(random[j.joint]));
                assert_eq!(j.probability, p, "{}", m.joint());
            }
        }
        // By the maps alone the arm is valid; the buffer is reused.
        let mut out = PoseVerdict::default();
        bound.judge_into(&pose, Judge::Map, &mut out);
        let capacity = out.joints.capacity();
        bound.judge_into(&pose, Judge::Map, &mut out);
        assert_eq!(out.joints.capacity(), capacity);
        assert!(out.of(arm).unwrap().is_valid() && out.joints().iter().all(|j| j.probability.is_none()));
        // A NaN rotation is invalid for both judges.
        pose[arm] = Quat::from_xyzw(f32::NAN, 0.0, 0.0, 1.0);
        let a = *bound.judge(&pose).of(arm).unwrap();
        assert_eq!((a.st, a.map_valid, a.probability, a.is_valid()), (None, false, Some(0.0), false));
    }

    #[test]
    fn a_skeleton_of_other_parents_children_or_axes_does_not_bind() {
        let h36m = Skeleton::h36m();
        let names = ["Neck", "Head", "LeftShoulder", "LeftArm"];
        let limits = set(&names.map(|n| model(&h36m, n, false)));
        // CMU's BVH names: Neck hangs from lowerneck, Head ends in an end site, LeftShoulder
        // hangs from LeftCollar, and the arm's bone points sideways.
        let mut j = vec![
            joint("Hips", None, [0.0; 3]),
            joint("Spine1", Some(0), [0.0, 10.0, 0.0]),
            joint("lowerneck", Some(1), [0.0, 10.0, 0.0]),
            joint("Neck", Some(2), [0.0, 2.0, 0.0]),
            joint("Head", Some(3), [0.0, 1.6, 0.0]),
            joint("LeftCollar", Some(1), [0.0, 1.0, 0.0]),
            joint("LeftShoulder", Some(5), [1.0, 0.0, 0.0]),
            joint("LeftArm", Some(6), [1.0, 0.0, 0.0]),
            joint("LeftForeArm", Some(7), [3.0, 0.0, 0.0]),
        ];
        j[4].end_site = Some(Vec3::new(0.0, 1.0, 0.0));
        let e = limits.bind(&Skeleton::new(j).unwrap()).unwrap_err();
        assert_eq!(e.models, 4);
        let kinds: Vec<&str> = e
            .mismatches
            .iter()
            .map(|m| match m {
                Mismatch::MissingJoint { .. } => "missing",
                Mismatch::Parent { .. } => "parent",
                Mismatch::Child { .. } => "child",
                Mismatch::TwistAxis { .. } => "axis",
            })
            .collect();
        // Sorted by joint name: Head, LeftArm, LeftShoulder, Neck.
        assert_eq!(kinds, ["child", "axis", "parent", "parent"], "{e}");
        let text = e.to_string();
        assert!(text.contains("4 of 4 joints differ") && text.contains("Neck: its parent is lowerneck"), "{text}");
        assert!(text.contains("LeftArm: its bone points along [1.000, 0.000, 0.000]"), "{text}");
        // A missing joint is named as such.
        let e = limits.bind(&Skeleton::new(vec![joint("Hips", None, [0.0; 3])]).unwrap()).unwrap_err();
        assert!(e.mismatches.iter().all(|m| matches!(m, Mismatch::MissingJoint { .. })));
    }

    #[test]
    fn the_twist_axis_binds_within_its_tolerance() {
        let h36m = Skeleton::h36m();
        let limits = set(&[model(&h36m, "LeftArm", false)]);
        let tilted = |deg: f32| {
            let mut joints = h36m.joints().to_vec();
            let fore = h36m.index_of("LeftForeArm").unwrap();
            joints[fore].offset = Quat::from_rotation_z(deg.to_radians()) * joints[fore].offset;
            Skeleton::new(joints).unwrap()
        };
        assert!(limits.bind(&tilted(0.9)).is_ok());
        let e = limits.bind(&tilted(1.5)).unwrap_err();
        assert!(matches!(e.mismatches[0], Mismatch::TwistAxis { .. }), "{e}");
        assert!(e.to_string().contains("1.5° apart, at most 1°"), "{e}");
    }

    #[test]
    fn any_number_of_joints_is_judged() {
        // A chain of 100 three-DoF joints, each with limits.
        let mut joints = vec![joint("root", None, [0.0; 3])];
        joints.extend((1..=101).map(|i| joint(&format!("j{i}"), Some(i - 1), [0.0, 1.0, 0.0])));
        let s = Skeleton::new(joints).unwrap();
        let models: Vec<JointModel> = (1..=100).map(|i| model(&s, &format!("j{i}"), i % 2 == 0)).collect();
        let bound = set(&models).bind(&s).unwrap();
        let mut pose = vec![Quat::IDENTITY; s.len()];
        pose[78] = Quat::from_rotation_y(1.0);
        let v = bound.judge(&pose);
        assert_eq!(v.joints().len(), 100);
        assert_eq!(v.invalid().map(|j| j.joint).collect::<Vec<_>>(), [78]);
        // The log keeps one bit per joint and pose beyond 64 joints.
        let mut log = VerdictLog::new(bound.len());
        log.push(&v);
        log.push(&bound.judge(&vec![Quat::IDENTITY; s.len()]));
        let k = bound.position(78).unwrap();
        assert_eq!((log.len(), k), (2, 77));
        for judge in [Judge::Discriminator, Judge::Map] {
            assert_eq!(log.invalid(0, judge).collect::<Vec<_>>(), [k]);
            assert!(log.is_invalid(0, k, judge) && !log.is_invalid(0, k + 1, judge) && !log.is_invalid(1, k, judge));
            assert_eq!((log.count(0, judge), log.count(1, judge)), (1, 0));
        }
        assert_eq!(log.disagreements(0).count(), 0);
        assert!(log.min_probability(0) < 0.5 && log.min_probability(1) > 0.5);
    }

    #[test]
    fn decomposition_of_specs_follows_the_skeleton() {
        let s = Skeleton::h36m();
        let specs: Vec<JointSpec> =
            s.limited_joints().iter().map(|&j| JointSpec::from_skeleton(&s, j).unwrap()).collect();
        let d = Decomposition::of_specs(&s, &specs).unwrap();
        assert_eq!(d.len(), 14);
        let leg = s.index_of("RightUpLeg").unwrap();
        let mut pose = vec![Quat::IDENTITY; 32];
        // The leg's twist axis is −y: 30° about +y is a twist of −30° in its frame.
        pose[leg] = Quat::from_rotation_y(30f32.to_radians());
        let mut out = Vec::new();
        d.decompose_into(&pose, &mut out);
        let k = d.joints().iter().position(|j| j.0 == leg).unwrap();
        assert!((out[k].unwrap().tau.to_degrees() + 30.0).abs() < 1e-4, "{:?}", out[k]);
        let other = Skeleton::new(vec![joint("Hips", None, [0.0; 3])]).unwrap();
        assert!(matches!(Decomposition::of_specs(&other, &specs), Err(Mismatch::MissingJoint { .. })));
    }
}
