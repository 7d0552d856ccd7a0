//! Which joints of a pose are valid, and how the viewer colours the answer.
//!
//! The limits are bound to the skeleton shown as `train eval` binds them: by the core crate's
//! [`LimitSet::bind`] if they were learned on it as it is, else through its rest pose
//! ([`EngineBinding::from_motion_skeleton`]: another person's BVH of a built-in skeleton's
//! joints, whose bones rest a few degrees otherwise). Through the rest pose each local rotation
//! is converted into the built-in skeleton's joint frames before it is judged, and the sliders,
//! the joint-space pictures and the projections work in those frames, so that a slider means
//! what it means on the skeleton the limits were learned on. A skeleton the limits fit neither
//! way is not judged, and the viewer says why. A pose is judged by
//! [`BoundLimits::judge_into`], so the judge sees each joint's rotation itself, not the slider
//! values that made it (sliders may name a swing beyond 180°, which is the same rotation as a
//! shorter swing the other way).

use joint_limits::glam::Quat;
use joint_limits::{
    BindError, BoundLimits, Composition, EngineBindError, EngineBinding, EngineProjection, H36M_LIMITED_JOINTS,
    JointModel, JointProjection, JointVerdict, Judge, KnownSkeleton, LimitSet, PoseProjection, PoseVerdict,
    ProjectError, Projection, Skeleton, SwingTwist,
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

/// How the limits judge the skeleton shown.
#[derive(Clone, Debug, PartialEq)]
enum Fit {
    /// Bound to the skeleton as it is.
    AsIs(BoundLimits),
    /// Through its rest pose: the limits bound to the built-in skeleton `to`, each local
    /// rotation converted into its joint frames first.
    RestPose {
        to: KnownSkeleton,
        engine: EngineBinding,
        /// How the skeleton differs from `to`'s as the limits see it.
        apart: BindError,
    },
}

/// A limit set bound to the skeleton shown: which joints are judged, by which model, and why
/// the others are not.
#[derive(Clone, Debug, PartialEq)]
pub struct Binding {
    /// The joints shown with a disc and sliders: the skeleton's limited joints (three-DoF with
    /// a twist axis) and the bound ones, the paper's Table 1 order for Human3.6M names first,
    /// then skeleton order.
    pub joints: Vec<usize>,
    fit: Option<Fit>,
    /// The skeleton joints judged, in the limits' order (that of a [`PoseVerdict`]).
    judged: Vec<usize>,
    /// Why the limits do not fit the skeleton (one line per joint), if they fit it neither as
    /// it is nor through its rest pose.
    pub unbound: Vec<String>,
    /// Why the limits cannot judge the skeleton through its rest pose either, if they fit a
    /// built-in skeleton and not this one.
    pub unconverted: Option<EngineBindError>,
    /// Limited joints of the skeleton the (fitting) limits hold no model of.
    pub missing: Vec<String>,
}

impl Binding {
    /// Binds `set` (or no limits) to `skeleton`: as it is, else through its rest pose.
    #[must_use]
    pub fn new(skeleton: &Skeleton, set: Option<&LimitSet>) -> Self {
        let (fit, unbound, unconverted) = match set.map(|s| (s, s.bind(skeleton))) {
            Some((_, Ok(b))) => (Some(Fit::AsIs(b)), Vec::new(), None),
            Some((set, Err(apart))) => match EngineBinding::from_motion_skeleton(set, skeleton) {
                Ok((to, engine)) => (Some(Fit::RestPose { to, engine, apart }), Vec::new(), None),
                Err(e) => {
                    let unconverted = (e != EngineBindError::NoReference).then_some(e);
                    (None, apart.mismatches.iter().map(ToString::to_string).collect(), unconverted)
                }
            },
            None => (None, Vec::new(), None),
        };
        let judged: Vec<usize> = match &fit {
            Some(Fit::AsIs(b)) => b.joints().iter().map(|j| j.index()).collect(),
            Some(Fit::RestPose { engine, .. }) => {
                engine.limits().joints().iter().filter_map(|j| engine.engine_index(j.index())).collect()
            }
            None => Vec::new(),
        };
        let mut joints = skeleton.limited_joints();
        joints.extend(judged.iter().filter(|j| !joints.contains(j)).collect::<Vec<_>>());
        let table_1 = |j: &usize| {
            let name = skeleton.joints()[*j].name.as_str();
            H36M_LIMITED_JOINTS.iter().position(|n| *n == name).unwrap_or(usize::MAX)
        };
        joints.sort_by_key(|j| (table_1(j), *j));
        let mut binding = Self { joints, fit, judged, unbound, unconverted, missing: Vec::new() };
        if binding.is_bound() {
            binding.missing = binding
                .joints
                .iter()
                .filter(|&&j| binding.model(j).is_none())
                .map(|&j| skeleton.joints()[j].name.clone())
                .collect();
        }
        binding
    }

    /// Whether the limits judge the skeleton, as it is or through its rest pose.
    #[must_use]
    pub fn is_bound(&self) -> bool {
        self.fit.is_some()
    }

    /// Whether the limits were learned on the skeleton as it is.
    #[must_use]
    pub fn fits_as_is(&self) -> bool {
        matches!(self.fit, Some(Fit::AsIs(_)))
    }

    /// The built-in skeleton whose rest pose each pose is converted to, and how the skeleton
    /// shown differs from it, if the limits judge it through its rest pose.
    #[must_use]
    pub fn rest_pose(&self) -> Option<(KnownSkeleton, &BindError)> {
        match &self.fit {
            Some(Fit::RestPose { to, apart, .. }) => Some((*to, apart)),
            _ => None,
        }
    }

    /// The limits bound: to the skeleton shown, or to the built-in one of [`Self::rest_pose`].
    fn limits(&self) -> Option<&BoundLimits> {
        match &self.fit {
            Some(Fit::AsIs(b)) => Some(b),
            Some(Fit::RestPose { engine, .. }) => Some(engine.limits()),
            None => None,
        }
    }

    /// The model of skeleton joint `j`, if the limits fit and hold one.
    #[must_use]
    pub fn model(&self, j: usize) -> Option<&JointModel> {
        // The judged joints are in the bound limits' order, as they were or converted.
        let k = self.judged.iter().position(|&judged| judged == j)?;
        Some(self.limits()?.joints()[k].model())
    }

    /// Whether any joint has a discriminator.
    #[must_use]
    pub fn has_discriminators(&self) -> bool {
        self.limits().is_some_and(|b| b.joints().iter().any(|j| j.model().discriminator().is_some()))
    }

    /// Joint `j`'s local rotation `q` as its model sees it: converted into the built-in
    /// skeleton's joint frames through the rest pose, else as it is.
    fn to_model(&self, j: usize, q: Quat) -> Quat {
        match &self.fit {
            Some(Fit::RestPose { engine, .. }) => engine.to_limits(j, q).unwrap_or(q),
            _ => q,
        }
    }

    /// The inverse of [`Self::to_model`], in the hemisphere of `near`.
    fn to_local(&self, j: usize, q: Quat, near: Quat) -> Quat {
        let e = match &self.fit {
            Some(Fit::RestPose { engine, .. }) => engine.to_engine(j, q).unwrap_or(q),
            _ => q,
        };
        if e.dot(near) < 0.0 { -e } else { e }
    }

    /// Joint `j`'s local rotation for the swing-twist `st` of its sliders: in its model's frame
    /// and composition (through the rest pose, the built-in skeleton's joint frame), else in
    /// the skeleton's joint frame with the intrinsic composition.
    #[must_use]
    pub fn local_of(&self, skeleton: &Skeleton, j: usize, st: SwingTwist) -> Quat {
        match self.model(j) {
            Some(m) => self.to_local(j, st.to_quat_in_frame(m.frame(), m.composition()), Quat::IDENTITY),
            None => st.to_quat_in_frame(skeleton.joint_frame(j), Composition::Intrinsic),
        }
    }

    /// The swing-twist of joint `j`'s local rotation `q` its sliders show: the inverse of
    /// [`Self::local_of`]; `None` where it does not decompose.
    #[must_use]
    pub fn swing_twist_of(&self, skeleton: &Skeleton, j: usize, q: Quat) -> Option<SwingTwist> {
        match self.model(j) {
            Some(m) => SwingTwist::from_quat_in_frame(self.to_model(j, q), m.frame(), m.composition()),
            None => SwingTwist::from_quat_in_frame(q, skeleton.joint_frame(j), Composition::Intrinsic),
        }
        .ok()
    }

    /// The skeleton joints judged, in the limits' order: that of their verdicts.
    #[must_use]
    pub fn judged(&self) -> &[usize] {
        &self.judged
    }

    /// Judges the pose `locals` into `out`, `scratch` holding a converted pose: no allocation
    /// once both have held one. Nothing is judged without limits that fit. The verdicts are in
    /// [`Self::judged`] order, but each [`JointVerdict::joint`] is its index in the skeleton
    /// the limits are bound to, which through the rest pose is not the one shown: read them
    /// by position ([`Self::judge_pose`] names the joints shown).
    ///
    /// # Panics
    /// If `locals` does not have one rotation per skeleton joint.
    pub(crate) fn judge_into(&self, locals: &[Quat], scratch: &mut Vec<Quat>, out: &mut PoseVerdict) {
        match &self.fit {
            Some(Fit::AsIs(b)) => b.judge_into(locals, Judge::Discriminator, out),
            Some(Fit::RestPose { engine, .. }) => engine.judge_into(locals, Judge::Discriminator, scratch, out),
            None => *out = PoseVerdict::default(),
        }
    }

    /// The verdict on every skeleton joint of a pose (`None` where not judged), each naming
    /// its skeleton joint.
    ///
    /// # Panics
    /// If `locals` does not have one rotation per skeleton joint.
    #[must_use]
    pub fn judge_pose(&self, locals: &[Quat]) -> Vec<Option<JointVerdict>> {
        let mut out = vec![None; locals.len()];
        let mut v = PoseVerdict::default();
        self.judge_into(locals, &mut Vec::new(), &mut v);
        for (&j, verdict) in self.judged.iter().zip(v.joints()) {
            out[j] = Some(JointVerdict { joint: j, ..*verdict });
        }
        out
    }

    /// Joint `j`'s local rotation `q` projected onto its limits by `judge`
    /// ([`JointModel::project`]), the projected rotation a local rotation of the skeleton
    /// shown; `None` if the joint has no model.
    #[must_use]
    pub fn project_joint(&self, j: usize, q: Quat, judge: Judge) -> Option<Result<Projection, ProjectError>> {
        let model = self.model(j)?;
        Some(model.project(self.to_model(j, q), judge).map(|p| {
            if p.moved() {
                Projection { rotation: self.to_local(j, p.rotation, q), ..p }
            } else {
                Projection { rotation: q, ..p }
            }
        }))
    }

    /// The pose `locals` projected onto the limits by `judge`: every joint's local rotation
    /// (moved where the limits moved it), and per judged joint what the projection did, by
    /// skeleton index (their rotations in the model's terms). `None` without limits that fit.
    ///
    /// # Panics
    /// If `locals` does not have one rotation per skeleton joint.
    #[must_use]
    pub fn project_pose(&self, locals: &[Quat], judge: Judge) -> Option<(Vec<Quat>, Vec<JointProjection>)> {
        match self.fit.as_ref()? {
            Fit::AsIs(b) => {
                let mut out = PoseProjection::default();
                b.project_into(locals, judge, &mut out);
                Some((out.rotations().to_vec(), out.joints().to_vec()))
            }
            Fit::RestPose { engine, .. } => {
                let mut out = EngineProjection::default();
                engine.project_into(locals, judge, &mut out);
                let joints = self
                    .judged
                    .iter()
                    .zip(out.limits().joints())
                    .map(|(&j, p)| JointProjection { joint: j, ..*p })
                    .collect();
                Some((out.rotations().to_vec(), joints))
            }
        }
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
        // 5° of swing about the joint frame's x with 10° twist: inside the map.
        locals[arm] = b.local_of(&skeleton, arm, SwingTwist::from_degrees(5.0, 0.0, 10.0));
        let (frame, comp) = (b.model(arm).unwrap().frame(), b.model(arm).unwrap().composition());
        assert!(
            locals[arm].dot(SwingTwist::from_degrees(5.0, 0.0, 10.0).to_quat_in_frame(frame, comp)).abs() > 1.0 - 1e-6
        );
        // 40° of twist: outside [−20°, 20°].
        locals[head] = b.local_of(&skeleton, head, SwingTwist::from_degrees(0.0, 0.0, 40.0));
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
        assert!(!b.is_bound() && b.missing.is_empty());
        assert_eq!(b.unbound.len(), 1);
        assert!(b.unbound[0].starts_with("LeftArm: its bone points along"), "{:?}", b.unbound);
        // Nor can its rest pose be converted: the arm hangs from the hips, not the spine.
        let unconverted = b.unconverted.as_ref().map(ToString::to_string).unwrap_or_default();
        assert!(unconverted.contains("'Spine'"), "{unconverted}");
        assert!(b.judge_pose(&[Quat::IDENTITY; 4]).iter().all(Option::is_none));
    }

    #[test]
    fn another_rest_pose_is_judged_and_posed_in_the_limits_joint_frames() {
        use joint_limits::sampling::{rng, uniform_so3};
        let set = set(&["LeftArm", "Head"]);
        let reference = Skeleton::h36m();
        let arm = reference.index_of("LeftArm").unwrap();
        let head = reference.index_of("Head").unwrap();
        // The left arm raised 50° and the head tilted 8° at rest, every bone below moved with
        // them: rest globals `g`, child offsets `g_parent·offset`.
        let mut g = vec![Quat::IDENTITY; reference.len()];
        for (k, joint) in reference.joints().iter().enumerate() {
            let rest = match k {
                k if k == arm => SwingTwist::from_degrees(0.0, 50.0, 0.0),
                k if k == head => SwingTwist::from_degrees(8.0, 0.0, 0.0),
                _ => SwingTwist::IDENTITY,
            };
            g[k] = joint.parent.map_or(Quat::IDENTITY, |p| g[p])
                * rest.to_quat_in_frame(reference.joint_frame(k), Composition::Intrinsic);
        }
        let joints = reference
            .joints()
            .iter()
            .map(|j| joint_limits::Joint { offset: j.parent.map_or(j.offset, |p| g[p] * j.offset), ..j.clone() })
            .collect();
        let person = Skeleton::new(joints).unwrap();
        let b = Binding::new(&person, Some(&set));
        let (to, apart) = b.rest_pose().expect("judged through its rest pose");
        assert_eq!((to, apart.mismatches.len()), (KnownSkeleton::H36m, 2));
        assert!(b.unbound.is_empty() && b.unconverted.is_none() && b.model(arm).is_some());
        assert_eq!(b.judged(), [head, arm], "in the skeleton's order");
        let direct = Binding::new(&reference, Some(&set));
        // The same physical pose, e_j = g_parent·q_j·g_j⁻¹, gets the same verdicts.
        let of_person = |q: &[Quat]| -> Vec<Quat> {
            (0..q.len())
                .map(|k| reference.joints()[k].parent.map_or(q[k], |p| g[p] * q[k] * g[k].conjugate()))
                .collect()
        };
        let mut r = rng(3);
        for _ in 0..500 {
            let mut q = vec![Quat::IDENTITY; reference.len()];
            // Near the map (±10° of swing, ±20° of twist) or anywhere.
            let near = |r: &mut _| {
                let u = uniform_so3(r).to_degrees();
                SwingTwist::from_degrees(u[0] / 12.0, u[1] / 12.0, u[2] / 6.0)
            };
            q[arm] = direct.local_of(&reference, arm, near(&mut r));
            q[head] = uniform_so3(&mut r).to_quat(Composition::Intrinsic);
            let (want, got) = (direct.judge_pose(&q), b.judge_pose(&of_person(&q)));
            for k in [arm, head] {
                let (w, g) = (want[k].unwrap(), got[k].unwrap());
                assert_eq!((g.joint, g.map_valid), (k, w.map_valid), "{k}");
                let (ws, gs) = (w.st.unwrap().to_array(), g.st.unwrap().to_array());
                assert!(ws.iter().zip(gs).all(|(a, b)| (a - b).abs() < 1e-4), "{ws:?} vs {gs:?}");
            }
        }
        // A slider's swing-twist means what it means on the reference: its local rotation is the
        // reference's converted, and reads back as itself.
        let st = SwingTwist::from_degrees(6.0, -4.0, 15.0);
        let e = b.local_of(&person, arm, st);
        let expected = of_person(&{
            let mut q = vec![Quat::IDENTITY; reference.len()];
            q[arm] = direct.local_of(&reference, arm, st);
            q
        })[arm];
        assert!(e.dot(expected).abs() > 1.0 - 1e-6, "{e} vs {expected}");
        let back = b.swing_twist_of(&person, arm, e).unwrap().to_degrees();
        assert!(back.iter().zip([6.0, -4.0, 15.0]).all(|(a, b)| (a - b).abs() < 1e-3), "{back:?}");
        // A projection lands inside, in the person's terms, and the pose's projection agrees.
        let mut locals = vec![Quat::IDENTITY; person.len()];
        locals[arm] = b.local_of(&person, arm, SwingTwist::from_degrees(40.0, 0.0, 60.0));
        assert!(!b.judge_pose(&locals)[arm].unwrap().map_valid);
        let p = b.project_joint(arm, locals[arm], Judge::Map).unwrap().unwrap();
        assert!(p.moved() && p.rotation.dot(locals[arm]) >= 0.0);
        let mut moved = locals.clone();
        moved[arm] = p.rotation;
        assert!(b.judge_pose(&moved)[arm].unwrap().map_valid);
        let (rotations, joints) = b.project_pose(&locals, Judge::Map).unwrap();
        assert_eq!(joints.iter().map(|j| j.joint).collect::<Vec<_>>(), [head, arm]);
        assert!((joints[1].angle() - p.angle).abs() < 1e-5 && rotations[arm].dot(p.rotation).abs() > 1.0 - 1e-6);
    }
}
