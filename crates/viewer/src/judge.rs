//! Which joints of a pose are valid: the look-up map (Eq. 6) and the discriminator (§4.2)
//! applied to each limited joint, and how the viewer colours the answer.
//!
//! A joint's local rotation is decomposed in its model's frame and composition
//! ([`JointModel::swing_twist`]), so the judge sees the rotation itself, not the slider values
//! that made it (sliders may name a swing beyond 180°, which is the same rotation as a shorter
//! swing the other way).

use glam::Quat;
use joint_limits::limit_set::LimitSet;
use joint_limits::{Composition, JointFrame, JointModel, Skeleton, SwingTwist};

/// Who decides whether a rotation is valid.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Judge {
    /// The trained discriminator (probability ≥ 0.5); the look-up map for a joint without one.
    #[default]
    Discriminator,
    /// The look-up map, Eq. (6).
    LookupMap,
    /// Highlights the joints where map and discriminator disagree.
    Disagreement,
}

impl Judge {
    /// Every judge, in the order the UI lists them.
    pub const ALL: [Self; 3] = [Self::Discriminator, Self::LookupMap, Self::Disagreement];

    /// The name on the command line.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Discriminator => "discriminator",
            Self::LookupMap => "map",
            Self::Disagreement => "disagreement",
        }
    }

    /// The label in the UI.
    #[must_use]
    pub fn label(self) -> &'static str {
        match self {
            Self::Discriminator => "Discriminator",
            Self::LookupMap => "Look-up map (Eq. 6)",
            Self::Disagreement => "Where they disagree",
        }
    }
}

impl std::str::FromStr for Judge {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|j| j.name() == s)
            .ok_or_else(|| format!("unknown judge '{s}'; expected one of: discriminator, map, disagreement"))
    }
}

/// The colour class of a joint on the figure.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum JointState {
    /// Valid for the judge (green).
    Valid,
    /// Invalid for the judge (red).
    Invalid,
    /// Map and discriminator disagree (amber; [`Judge::Disagreement`] only).
    Disagree,
    /// No model for this joint (grey).
    Unjudged,
}

impl JointState {
    /// The fill colour of the joint's disc.
    #[must_use]
    pub fn color(self) -> egui::Color32 {
        match self {
            Self::Valid => VALID,
            Self::Invalid => INVALID,
            Self::Disagree => DISAGREE,
            Self::Unjudged => UNJUDGED,
        }
    }

    /// A word for the state.
    #[must_use]
    pub fn word(self) -> &'static str {
        match self {
            Self::Valid => "valid",
            Self::Invalid => "invalid",
            Self::Disagree => "map and network disagree",
            Self::Unjudged => "no model",
        }
    }
}

/// Fill of a valid joint.
pub const VALID: egui::Color32 = egui::Color32::from_rgb(40, 200, 80);
/// Fill of an invalid joint.
pub const INVALID: egui::Color32 = egui::Color32::from_rgb(230, 40, 40);
/// Fill of a joint where map and discriminator disagree.
pub const DISAGREE: egui::Color32 = egui::Color32::from_rgb(255, 170, 0);
/// Fill of a joint without a model.
pub const UNJUDGED: egui::Color32 = egui::Color32::from_rgb(150, 150, 150);

/// Both judges' answers for one joint rotation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Verdict {
    /// The rotation as swing-twist maps in the model's frame and composition, radians.
    pub st: SwingTwist,
    /// Eq. (6).
    pub map_valid: bool,
    /// The discriminator's probability of valid, if the model has one.
    pub probability: Option<f32>,
}

impl Verdict {
    /// Judges a joint-local rotation with `model`; `None` if it cannot be decomposed
    /// (non-finite or zero quaternion).
    #[must_use]
    pub fn of(model: &JointModel, local: Quat) -> Option<Self> {
        let st = model.swing_twist(local)?;
        Some(Self {
            st,
            map_valid: model.map.is_valid(st),
            probability: model.discriminator.as_ref().map(|d| d.probability(st)),
        })
    }

    /// The discriminator's answer, if there is one.
    #[must_use]
    pub fn net_valid(&self) -> Option<bool> {
        self.probability.map(|p| p >= 0.5)
    }

    /// Whether `judge` calls the rotation valid ([`Judge::Disagreement`] asks the discriminator).
    #[must_use]
    pub fn is_valid(&self, judge: Judge) -> bool {
        match judge {
            Judge::LookupMap => self.map_valid,
            Judge::Discriminator | Judge::Disagreement => self.net_valid().unwrap_or(self.map_valid),
        }
    }

    /// Whether map and discriminator disagree (never without a discriminator).
    #[must_use]
    pub fn disagrees(&self) -> bool {
        self.net_valid().is_some_and(|n| n != self.map_valid)
    }

    /// The colour class under `judge`.
    #[must_use]
    pub fn state(&self, judge: Judge) -> JointState {
        if judge == Judge::Disagreement && self.disagrees() {
            JointState::Disagree
        } else if self.is_valid(judge) {
            JointState::Valid
        } else {
            JointState::Invalid
        }
    }

    /// Whether the joint is flagged (red, or amber under [`Judge::Disagreement`]).
    #[must_use]
    pub fn flagged(&self, judge: Judge) -> bool {
        self.state(judge) != JointState::Valid
    }
}

/// A limit set bound to a skeleton: which joints are judged and by which model.
#[derive(Clone, Debug, PartialEq)]
pub struct Binding {
    /// The skeleton's limited joints (three-DoF with a twist axis), in display order (the
    /// paper's Table 1 order for Human3.6M names, then skeleton order).
    pub joints: Vec<usize>,
    /// For each skeleton joint, the index of its model in the set (matched by name).
    pub model_of: Vec<Option<usize>>,
    /// Limited joints of the skeleton without a model.
    pub missing: Vec<String>,
    /// Joints with a model of their name whose bone points elsewhere than in the skeleton the
    /// model was learned on: their rotations mean something else, so they are not judged.
    pub mismatched: Vec<String>,
}

/// Largest angle between a joint's bone axis and its model's twist axis for the model to apply.
pub const MAX_AXIS_MISMATCH_DEG: f32 = 15.0;

impl Binding {
    /// Binds `set` (or no limits) to `skeleton` by joint name, where the joint's bone axis
    /// agrees with its model's twist axis within [`MAX_AXIS_MISMATCH_DEG`].
    #[must_use]
    pub fn new(skeleton: &Skeleton, set: Option<&LimitSet>) -> Self {
        let mut joints = skeleton.limited_joints();
        let table_1 = |j: &usize| {
            let name = skeleton.joints()[*j].name.as_str();
            joint_limits::H36M_LIMITED_JOINTS.iter().position(|n| *n == name).unwrap_or(usize::MAX)
        };
        joints.sort_by_key(|j| (table_1(j), *j));
        let by_name: Vec<Option<usize>> = skeleton
            .joints()
            .iter()
            .map(|joint| set.and_then(|s| s.models().iter().position(|m| m.joint == joint.name)))
            .collect();
        let agrees = |j: usize, i: usize| {
            let model = set.map(|s| s.models()[i].frame.twist_axis());
            let bone = skeleton.joint_frame(j).twist_axis();
            model.is_some_and(|m| m.angle_between(bone).to_degrees() <= MAX_AXIS_MISMATCH_DEG)
        };
        let model_of: Vec<Option<usize>> =
            by_name.iter().enumerate().map(|(j, i)| i.filter(|&i| agrees(j, i))).collect();
        let name = |j: &usize| skeleton.joints()[*j].name.clone();
        let missing = joints.iter().filter(|&&j| by_name[j].is_none()).map(name).collect();
        let mismatched = joints.iter().filter(|&&j| by_name[j].is_some() && model_of[j].is_none()).map(name).collect();
        Self { joints, model_of, missing, mismatched }
    }

    /// The model of skeleton joint `j`.
    #[must_use]
    pub fn model<'a>(&self, set: Option<&'a LimitSet>, j: usize) -> Option<&'a JointModel> {
        Some(&set?.models()[(*self.model_of.get(j)?)?])
    }

    /// The frame and composition the sliders of joint `j` use: its model's, else the
    /// skeleton's joint frame with the intrinsic composition.
    #[must_use]
    pub fn slider_frame(&self, set: Option<&LimitSet>, skeleton: &Skeleton, j: usize) -> (JointFrame, Composition) {
        self.model(set, j).map_or((skeleton.joint_frame(j), Composition::Intrinsic), |m| (m.frame, m.composition))
    }

    /// The verdict for every skeleton joint of a pose (`None` where unjudged).
    ///
    /// # Panics
    /// If `locals` does not have one rotation per skeleton joint.
    #[must_use]
    pub fn judge_pose(&self, set: Option<&LimitSet>, locals: &[Quat]) -> Vec<Option<Verdict>> {
        assert_eq!(locals.len(), self.model_of.len(), "one local rotation per joint");
        (0..locals.len()).map(|j| self.model(set, j).and_then(|m| Verdict::of(m, locals[j]))).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use joint_limits::{Grid, LimitsMode, LookupMapBuilder, Provenance};

    fn model(name: &str) -> JointModel {
        let mut b = LookupMapBuilder::new(Grid::default());
        for i in -10..=10 {
            for k in -10..=10 {
                b.add(SwingTwist::from_degrees(i as f32, k as f32, -20.0));
                b.add(SwingTwist::from_degrees(i as f32, k as f32, 20.0));
            }
        }
        let skeleton = Skeleton::h36m();
        let frame = skeleton.joint_frame(skeleton.index_of(name).unwrap());
        JointModel::from_map(name, frame, LimitsMode::Paper, b.build(), Provenance::default())
    }

    #[test]
    fn verdict_states_follow_the_judge() {
        let v = Verdict { st: SwingTwist::IDENTITY, map_valid: true, probability: Some(0.2) };
        assert!(v.disagrees());
        assert_eq!(v.state(Judge::LookupMap), JointState::Valid);
        assert_eq!(v.state(Judge::Discriminator), JointState::Invalid);
        assert_eq!(v.state(Judge::Disagreement), JointState::Disagree);
        let v = Verdict { probability: None, ..v };
        assert!(!v.disagrees());
        assert_eq!(v.state(Judge::Discriminator), JointState::Valid, "falls back to the map");
        assert_eq!(v.state(Judge::Disagreement), JointState::Valid);
        let v = Verdict { map_valid: false, probability: Some(0.1), ..v };
        assert_eq!(v.state(Judge::Disagreement), JointState::Invalid, "agreeing joints keep their colour");
    }

    #[test]
    fn binding_matches_by_name_and_judges_rotations_in_the_joint_frame() {
        let dir = tempfile::tempdir().unwrap();
        for n in ["LeftArm", "Head"] {
            model(n).save(&dir.path().join(format!("{n}.jlim"))).unwrap();
        }
        let set = LimitSet::load(dir.path()).unwrap();
        let skeleton = Skeleton::h36m();
        let b = Binding::new(&skeleton, Some(&set));
        assert_eq!(b.joints.len(), 14);
        let names: Vec<&str> = b.joints.iter().map(|&j| skeleton.joints()[j].name.as_str()).collect();
        assert_eq!(names, joint_limits::H36M_LIMITED_JOINTS, "Table 1 order");
        assert_eq!(b.missing.len(), 12);
        let arm = skeleton.index_of("LeftArm").unwrap();
        let head = skeleton.index_of("Head").unwrap();
        let mut locals = vec![Quat::IDENTITY; skeleton.len()];
        // 5° of swing about the joint frame's x with 10° twist: inside the map.
        let (frame, comp) = b.slider_frame(Some(&set), &skeleton, arm);
        locals[arm] = SwingTwist::from_degrees(5.0, 0.0, 10.0).to_quat_in_frame(frame, comp);
        // 40° of twist: outside [−20°, 20°].
        locals[head] = SwingTwist::from_degrees(0.0, 0.0, 40.0).to_quat_in_frame(frame, comp);
        let v = b.judge_pose(Some(&set), &locals);
        let arm_v = v[arm].unwrap();
        assert!(arm_v.map_valid && (arm_v.st.to_degrees()[0] - 5.0).abs() < 1e-3, "{arm_v:?}");
        assert!(!v[head].unwrap().map_valid);
        assert_eq!(v.iter().filter(|v| v.is_some()).count(), 2);
        assert!(Binding::new(&skeleton, None).judge_pose(None, &locals).iter().all(Option::is_none));
    }

    #[test]
    fn a_joint_whose_bone_points_elsewhere_is_not_judged() {
        let dir = tempfile::tempdir().unwrap();
        model("LeftArm").save(&dir.path().join("LeftArm.jlim")).unwrap();
        let set = LimitSet::load(dir.path()).unwrap();
        // A T-pose skeleton: the upper arm's child lies along +x, not +y as in Human3.6M.
        let j = |name: &str, parent: Option<usize>, offset: [f32; 3]| joint_limits::Joint {
            name: name.into(),
            parent,
            offset: glam::Vec3::from_array(offset),
            dof: 3,
            end_site: None,
        };
        let t_pose = Skeleton::new(vec![
            j("Hips", None, [0.0; 3]),
            j("LeftArm", Some(0), [0.0, 50.0, 0.0]),
            j("LeftForeArm", Some(1), [30.0, 0.0, 0.0]),
        ])
        .unwrap();
        let b = Binding::new(&t_pose, Some(&set));
        assert_eq!(b.mismatched, ["LeftArm"]);
        assert!(b.model_of.iter().all(Option::is_none) && b.missing.is_empty());
    }
}
