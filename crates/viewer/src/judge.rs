//! Which joints of a pose are valid, and how the viewer colours the answer.
//!
//! The limits are bound to the skeleton shown by the core crate's [`LimitSet::bind`], the
//! same rule `train eval` applies: a skeleton the limits were not learned on is not judged,
//! and the viewer says why. A pose is judged by [`BoundLimits::judge_into`], so the judge sees
//! each joint's rotation itself, not the slider values that made it (sliders may name a swing
//! beyond 180°, which is the same rotation as a shorter swing the other way).

use joint_limits::glam::Quat;
use joint_limits::{
    BoundLimits, Composition, H36M_LIMITED_JOINTS, JointFrame, JointModel, JointVerdict, Judge, LimitSet, PoseVerdict,
    Skeleton,
};

/// The label of a judge in the UI.
#[must_use]
pub fn judge_label(judge: Judge) -> &'static str {
    match judge {
        Judge::Discriminator => "Discriminator",
        Judge::Map => "Look-up map (Eq. 6)",
    }
}

/// The colour class of a joint on the figure.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum JointState {
    /// Valid for the judge (green).
    Valid,
    /// Invalid for the judge (red).
    Invalid,
    /// Map and discriminator disagree (amber, when disagreements are shown).
    Disagree,
    /// Not judged: no model, or limits that do not fit the skeleton (grey).
    Unjudged,
}

impl JointState {
    /// The colour class of a verdict under `judge`; amber where the map and the discriminator
    /// disagree if `disagreement` is on.
    #[must_use]
    pub fn of(v: &JointVerdict, judge: Judge, disagreement: bool) -> Self {
        let valid = match judge {
            Judge::Discriminator => v.is_valid(),
            Judge::Map => v.map_valid,
        };
        if disagreement && v.disagrees() {
            Self::Disagree
        } else if valid {
            Self::Valid
        } else {
            Self::Invalid
        }
    }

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
            Self::Unjudged => "not judged",
        }
    }
}

/// Fill of a valid joint.
pub const VALID: egui::Color32 = egui::Color32::from_rgb(40, 200, 80);
/// Fill of an invalid joint.
pub const INVALID: egui::Color32 = egui::Color32::from_rgb(230, 40, 40);
/// Fill of a joint where map and discriminator disagree.
pub const DISAGREE: egui::Color32 = egui::Color32::from_rgb(255, 170, 0);
/// Fill of a joint that is not judged.
pub const UNJUDGED: egui::Color32 = egui::Color32::from_rgb(150, 150, 150);

/// A limit set bound to the skeleton shown: which joints are judged, by which model, and why
/// the others are not.
#[derive(Clone, Debug, PartialEq)]
pub struct Binding {
    /// The joints shown with a disc and sliders: the skeleton's limited joints (three-DoF with
    /// a twist axis) and the bound ones, the paper's Table 1 order for Human3.6M names first,
    /// then skeleton order.
    pub joints: Vec<usize>,
    /// The limits bound to the skeleton, if they fit it.
    pub bound: Option<BoundLimits>,
    /// Why the limits do not fit the skeleton (one line per joint), if they do not.
    pub unbound: Vec<String>,
    /// Limited joints of the skeleton the (fitting) limits hold no model of.
    pub missing: Vec<String>,
}

impl Binding {
    /// Binds `set` (or no limits) to `skeleton`.
    #[must_use]
    pub fn new(skeleton: &Skeleton, set: Option<&LimitSet>) -> Self {
        let (bound, unbound) = match set.map(|s| s.bind(skeleton)) {
            Some(Ok(b)) => (Some(b), Vec::new()),
            Some(Err(e)) => (None, e.mismatches.iter().map(ToString::to_string).collect()),
            None => (None, Vec::new()),
        };
        let mut joints = skeleton.limited_joints();
        if let Some(b) = &bound {
            joints.extend(b.joints().iter().map(|j| j.index()).filter(|j| !joints.contains(j)).collect::<Vec<_>>());
        }
        let table_1 = |j: &usize| {
            let name = skeleton.joints()[*j].name.as_str();
            H36M_LIMITED_JOINTS.iter().position(|n| *n == name).unwrap_or(usize::MAX)
        };
        joints.sort_by_key(|j| (table_1(j), *j));
        let missing = match &bound {
            Some(b) => joints
                .iter()
                .filter(|&&j| b.model_of(j).is_none())
                .map(|&j| skeleton.joints()[j].name.clone())
                .collect(),
            None => Vec::new(),
        };
        Self { joints, bound, unbound, missing }
    }

    /// The model of skeleton joint `j`, if the limits fit and hold one.
    #[must_use]
    pub fn model(&self, j: usize) -> Option<&JointModel> {
        self.bound.as_ref()?.model_of(j)
    }

    /// Whether any joint has a discriminator.
    #[must_use]
    pub fn has_discriminators(&self) -> bool {
        self.bound.as_ref().is_some_and(|b| b.joints().iter().any(|j| j.model().discriminator().is_some()))
    }

    /// The frame and composition the sliders of joint `j` use: its model's, else the
    /// skeleton's joint frame with the intrinsic composition.
    #[must_use]
    pub fn slider_frame(&self, skeleton: &Skeleton, j: usize) -> (JointFrame, Composition) {
        self.model(j).map_or((skeleton.joint_frame(j), Composition::Intrinsic), |m| (m.frame(), m.composition()))
    }

    /// The verdict on every skeleton joint of a pose (`None` where not judged).
    ///
    /// # Panics
    /// If `locals` does not have one rotation per skeleton joint.
    #[must_use]
    pub fn judge_pose(&self, locals: &[Quat]) -> Vec<Option<JointVerdict>> {
        let mut out = vec![None; locals.len()];
        if let Some(b) = &self.bound {
            let mut v = PoseVerdict::default();
            b.judge_into(locals, Judge::Discriminator, &mut v);
            for j in v.joints() {
                out[j.joint] = Some(*j);
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use joint_limits::glam::Vec3;
    use joint_limits::{Grid, JointSpec, LookupMapBuilder, Provenance, SwingTwist};

    fn model(name: &str) -> JointModel {
        let mut b = LookupMapBuilder::new(Grid::PAPER);
        for i in -10..=10 {
            for k in -10..=10 {
                b.add(SwingTwist::from_degrees(i as f32, k as f32, -20.0));
                b.add(SwingTwist::from_degrees(i as f32, k as f32, 20.0));
            }
        }
        let skeleton = Skeleton::h36m();
        let spec = JointSpec::from_skeleton(&skeleton, skeleton.index_of(name).unwrap()).unwrap();
        JointModel::from_map(spec, b.build(), Provenance::default())
    }

    fn set(names: &[&str]) -> LimitSet {
        let bytes: Vec<(String, Vec<u8>)> =
            names.iter().map(|n| (format!("{n}.jlim"), model(n).to_bytes().unwrap())).collect();
        LimitSet::from_bytes("test", bytes.iter().map(|(n, b)| (n.as_str(), b.as_slice()))).unwrap()
    }

    #[test]
    fn states_follow_the_judge_and_the_disagreement_switch() {
        let v = JointVerdict { joint: 1, st: Some(SwingTwist::IDENTITY), map_valid: true, probability: Some(0.2) };
        assert_eq!(JointState::of(&v, Judge::Map, false), JointState::Valid);
        assert_eq!(JointState::of(&v, Judge::Discriminator, false), JointState::Invalid);
        assert_eq!(JointState::of(&v, Judge::Discriminator, true), JointState::Disagree);
        let v = JointVerdict { probability: None, ..v };
        assert_eq!(JointState::of(&v, Judge::Discriminator, true), JointState::Valid, "falls back to the map");
        let v = JointVerdict { map_valid: false, probability: Some(0.1), ..v };
        assert_eq!(
            JointState::of(&v, Judge::Discriminator, true),
            JointState::Invalid,
            "agreeing joints keep their colour"
        );
    }

    #[test]
    fn binding_matches_by_name_and_judges_rotations_in_the_joint_frame() {
        let set = set(&["LeftArm", "Head"]);
        let skeleton = Skeleton::h36m();
        let b = Binding::new(&skeleton, Some(&set));
        assert_eq!(b.joints.len(), 14);
        let names: Vec<&str> = b.joints.iter().map(|&j| skeleton.joints()[j].name.as_str()).collect();
        assert_eq!(names, H36M_LIMITED_JOINTS, "Table 1 order");
        assert_eq!((b.missing.len(), b.unbound.len()), (12, 0));
        let arm = skeleton.index_of("LeftArm").unwrap();
        let head = skeleton.index_of("Head").unwrap();
        let mut locals = vec![Quat::IDENTITY; skeleton.len()];
        let (frame, comp) = b.slider_frame(&skeleton, arm);
        // 5° of swing about the joint frame's x with 10° twist: inside the map.
        locals[arm] = SwingTwist::from_degrees(5.0, 0.0, 10.0).to_quat_in_frame(frame, comp);
        // 40° of twist: outside [−20°, 20°].
        locals[head] = SwingTwist::from_degrees(0.0, 0.0, 40.0).to_quat_in_frame(frame, comp);
        let v = b.judge_pose(&locals);
        let arm_v = v[arm].unwrap();
        assert!(arm_v.map_valid && (arm_v.st.unwrap().to_degrees()[0] - 5.0).abs() < 1e-3, "{arm_v:?}");
        assert!(!v[head].unwrap().map_valid);
        assert_eq!(v.iter().filter(|v| v.is_some()).count(), 2);
        assert!(Binding::new(&skeleton, None).judge_pose(&locals).iter().all(Option::is_none));
    }

    #[test]
    fn limits_of_another_skeleton_judge_nothing_and_say_why() {
        let set = set(&["LeftArm"]);
        // A T-pose skeleton: the upper arm's child lies along +x, not +y as in Human3.6M.
        let j = |name: &str, parent: Option<usize>, offset: [f32; 3]| joint_limits::Joint {
            name: name.into(),
            parent,
            offset: Vec3::from_array(offset),
            dof: 3,
            end_site: None,
        };
        let t_pose = Skeleton::new(vec![
            j("Hips", None, [0.0; 3]),
            j("LeftShoulder", Some(0), [0.0, 50.0, 0.0]),
            j("LeftArm", Some(1), [0.0, 50.0, 0.0]),
            j("LeftForeArm", Some(2), [30.0, 0.0, 0.0]),
        ])
        .unwrap();
        let b = Binding::new(&t_pose, Some(&set));
        assert!(b.bound.is_none() && b.missing.is_empty());
        assert_eq!(b.unbound.len(), 1);
        assert!(b.unbound[0].starts_with("LeftArm: its bone points along"), "{:?}", b.unbound);
        assert!(b.judge_pose(&[Quat::IDENTITY; 4]).iter().all(Option::is_none));
    }
}
