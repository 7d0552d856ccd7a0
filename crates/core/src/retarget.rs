//! Retargeting: the rotations of one built-in skeleton expressed in the joint frames of the
//! other, for the joints both have, so that limits learned on one data set can judge the other.
//!
//! # Why limits do not carry over as they are
//! A local rotation is relative to the skeleton's rest pose, and the two rest poses differ:
//! Human3.6M's has every limb along ±y (the arms straight up), CMU's is a T-pose with the
//! thighs 20° out of vertical. The same body pose therefore has different local rotations in
//! the two skeletons, and binding refuses limits learned on the other skeleton
//! ([`crate::Mismatch::TwistAxis`]).
//!
//! # The shared joints
//! A joint is shared when it has three degrees of freedom in both skeletons and turns the same
//! body segment against the same reference segment: the hips (`LeftUpLeg`, `RightUpLeg`:
//! thigh against pelvis) and the shoulders (`LeftArm`, `RightArm`: upper arm against thorax).
//! The other joints are not shared: the spines and necks are cut into different segments
//! (Human3.6M `Spine`, `Spine1`, `Neck`; CMU `LowerBack`, `Spine`, `Spine1`, `Neck`, `Neck1`), so
//! the head's parent segment differs too; CMU's ankles and wrists have fewer degrees of freedom;
//! CMU's clavicles never move.
//!
//! # The retargeting
//! For a shared joint `J` with reference segment `P` (the pelvis `Hips`, the thorax `Spine1`,
//! named alike in both skeletons):
//! 1. `rel = q(c₁) · q(c₂) ⋯ q(J)`, the source's local rotations from below `P` down to `J`:
//!    the rotation of `J`'s segment relative to `P`'s.
//! 2. `rel' = A_P · rel · A_J⁻¹`, where `A_X` takes the source's rest axes of segment `X` to the
//!    target's: if every vector fixed in a segment has rest coordinates `v` in the source and
//!    `A_X · v` in the target, the same body pose has global rotations `G' = G · A_X⁻¹`.
//! 3. `q'(J) = (q'(c'₁) ⋯ q'(c'ₖ))⁻¹ · rel'` over the target's joints between `P` and `J`,
//!    which take assumed rotations (below).
//!
//! # Assumptions
//! - **Reference segments.** Both skeletons stand upright at rest, y up, facing +z, their left
//!   at +x: the pelvis and the thorax have the same rest axes, `A_P` is the identity.
//! - **Moving segments.** `A_J` takes the source's rest bone direction (the joint's twist axis)
//!   exactly to the target's, and the source's rest hinge axis of the next joint down (the knee,
//!   the elbow, a hinge fixed in `J`'s segment) as near as it goes to the target's (the two
//!   hinges are perpendicular to their bones in both skeletons, so exactly). The hinge fixes the
//!   twist about the bone, which the bone direction alone leaves open. Hinge axes, with the
//!   sign that makes flexion positive: Human3.6M's knees and elbows turn about +x; CMU's about
//!   the x axis of the ASF bone's `axis` (`rx`, their one degree of freedom).
//! - **Joints in between.** CMU's hip joints (`LHipJoint`, `RHipJoint`) and clavicles
//!   (`LeftShoulder`, `RightShoulder`) never move in the CMU data: they are taken at rest, so a
//!   CMU shoulder turns the upper arm against the thorax. Human3.6M's clavicles do move: into
//!   Human3.6M they are put at their mean rotation over the five subjects' frames
//!   ([`H36M_MEAN_CLAVICLES`]), out of Human3.6M their rotation is composed into the arm's.
//!   So CMU shoulder limits include what the shoulder girdle does, which Human3.6M gives to its
//!   clavicles: expect them wider than Human3.6M's, and Human3.6M's arm limits to refuse CMU
//!   poses whose girdle would have moved.
//!
//! Retargeting is a left and right multiplication by fixed rotations, so it preserves the
//! Haar measure: a set of rotations has the same share of SO(3) in either skeleton's frames,
//! and limits' volumes compare as they are.

use crate::echo::shown;
use crate::named::named;
use crate::skeleton::Skeleton;
use glam::{Mat3, Quat, Vec3};
use std::fmt;

/// A skeleton built into the crate, as [`Skeleton::h36m`] and [`Skeleton::cmu_expmap`] give it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum KnownSkeleton {
    /// Human3.6M's 32 joints ([`Skeleton::h36m`]).
    H36m,
    /// The CMU exp-map files' 38 joints ([`Skeleton::cmu_expmap`]).
    CmuExpmap,
}

named!(KnownSkeleton, "skeleton" { H36m => "h36m", CmuExpmap => "cmu-expmap" });

impl KnownSkeleton {
    /// The skeleton.
    #[must_use]
    pub fn skeleton(self) -> Skeleton {
        match self {
            Self::H36m => Skeleton::h36m(),
            Self::CmuExpmap => Skeleton::cmu_expmap(),
        }
    }

    /// Which built-in skeleton `skeleton` is, if it is one (equal joints, names, parents,
    /// offsets and degrees of freedom).
    #[must_use]
    pub fn of(skeleton: &Skeleton) -> Option<Self> {
        Self::ALL.iter().copied().find(|k| k.skeleton() == *skeleton)
    }

    /// Where `skeleton` first differs from this one, in words, for a message (`None`: it is
    /// this skeleton, as [`Self::of`] takes it): the joint count, then joint by joint the name,
    /// parent, rotation channels, offset and end site.
    #[must_use]
    pub fn difference(self, skeleton: &Skeleton) -> Option<String> {
        let own = self.skeleton();
        let (mine, theirs) = (own.joints(), skeleton.joints());
        if mine.len() != theirs.len() {
            return Some(format!("{} joints, where {self} has {}", theirs.len(), mine.len()));
        }
        let name = |j: &[crate::skeleton::Joint], p: Option<usize>| {
            p.map_or("none".to_owned(), |p| shown(&j[p].name).to_string())
        };
        mine.iter().zip(theirs).enumerate().find_map(|(k, (a, b))| {
            let joint = shown(&b.name);
            if a.name != b.name {
                Some(format!("joint {k} is '{joint}', where {self} has '{}'", shown(&a.name)))
            } else if a.parent != b.parent {
                Some(format!(
                    "'{joint}' hangs from {}, where {self}'s hangs from {}",
                    name(theirs, b.parent),
                    name(mine, a.parent)
                ))
            } else if a.dof != b.dof {
                Some(format!("'{joint}' has {} rotation channels, where {self}'s has {}", b.dof, a.dof))
            } else if a.offset != b.offset {
                Some(format!(
                    "'{joint}' rests at offset {:?}, where {self}'s rests at {:?}",
                    b.offset.to_array(),
                    a.offset.to_array()
                ))
            } else if a.end_site != b.end_site {
                Some(format!(
                    "'{joint}' has end site {:?}, where {self}'s has {:?}",
                    b.end_site.map(|v| v.to_array()),
                    a.end_site.map(|v| v.to_array())
                ))
            } else {
                None
            }
        })
    }

    /// The rest hinge axis of the knee or elbow `joint` (`LeftLeg`, `RightLeg`, `LeftForeArm`,
    /// `RightForeArm`), unit, in the joint's local frame, with the sign that makes flexion a
    /// positive rotation: +x for Human3.6M; for CMU the x axis of the ASF bone's `axis` (the
    /// thighs' and shins' `0 0 ±20`, the forearms' `180 -30 -90`). `None` for other joints.
    #[must_use]
    pub fn hinge_axis(self, joint: &str) -> Option<Vec3> {
        let (s20, c20) = 20f32.to_radians().sin_cos();
        let (s30, c30) = 30f32.to_radians().sin_cos();
        match (self, joint) {
            (Self::H36m, "LeftLeg" | "RightLeg" | "LeftForeArm" | "RightForeArm") => Some(Vec3::X),
            (Self::CmuExpmap, "LeftLeg") => Some(Vec3::new(c20, s20, 0.0)),
            (Self::CmuExpmap, "RightLeg") => Some(Vec3::new(c20, -s20, 0.0)),
            (Self::CmuExpmap, "LeftForeArm") => Some(Vec3::new(0.0, -c30, s30)),
            (Self::CmuExpmap, "RightForeArm") => Some(Vec3::new(0.0, c30, -s30)),
            _ => None,
        }
    }

    /// The rotation assumed for a joint between a shared joint and its reference segment when
    /// the data do not give it: Human3.6M's clavicles at their mean, every other joint at rest.
    fn assumed(self, joint: &str) -> Quat {
        match (self, joint) {
            (Self::H36m, "LeftShoulder") => Quat::from_array(H36M_MEAN_CLAVICLES[0]),
            (Self::H36m, "RightShoulder") => Quat::from_array(H36M_MEAN_CLAVICLES[1]),
            _ => Quat::IDENTITY,
        }
    }
}

/// The joints both built-in skeletons have, as `(joint, reference segment, hinge below)`; the
/// names are the same in both.
pub const SHARED_JOINTS: [(&str, &str, &str); 4] = [
    ("LeftUpLeg", "Hips", "LeftLeg"),
    ("RightUpLeg", "Hips", "RightLeg"),
    ("LeftArm", "Spine1", "LeftForeArm"),
    ("RightArm", "Spine1", "RightForeArm"),
];

/// The mean local rotations of Human3.6M's `LeftShoulder` and `RightShoulder` (clavicles) over
/// every frame of its five subjects (`[x, y, z, w]`): the normalised sum of the frames'
/// quaternions, each taken in the hemisphere of the previous estimate, from `w ≥ 0`. About 112°
/// about ∓z: the clavicles point out and 22° down.
pub const H36M_MEAN_CLAVICLES: [[f32; 4]; 2] =
    [[0.023_160, 0.014_790, -0.829_906, 0.557_226], [0.039_262, -0.026_827, 0.826_564, 0.560_830]];

/// Why two skeletons cannot be retargeted.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RetargetError {
    /// Source and target are the same skeleton: there is nothing to retarget.
    Same(KnownSkeleton),
}

impl fmt::Display for RetargetError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Same(k) => write!(f, "the data are already in the {k} skeleton; there is nothing to retarget"),
        }
    }
}

impl std::error::Error for RetargetError {}

/// How one shared joint carries over.
#[derive(Clone, Debug, PartialEq)]
pub struct RetargetJoint {
    name: &'static str,
    source_chain: Vec<usize>,
    target: usize,
    target_between: Vec<(usize, Quat)>,
    target_prefix_inverse: Quat,
    reference: Quat,
    segment_inverse: Quat,
}

impl RetargetJoint {
    /// The joint's name (the same in both skeletons).
    #[must_use]
    pub fn name(&self) -> &'static str {
        self.name
    }

    /// The joint's index in the target skeleton.
    #[must_use]
    pub fn target(&self) -> usize {
        self.target
    }

    /// The joint's rest alignment `A_J`: it takes the source's rest axes of the joint's segment
    /// to the target's (see the module documentation).
    #[must_use]
    pub fn segment_alignment(&self) -> Quat {
        self.segment_inverse.inverse()
    }
}

/// The shared joints' rotations of one built-in skeleton in the other's joint frames (module
/// documentation).
#[derive(Clone, Debug, PartialEq)]
pub struct Retarget {
    from: KnownSkeleton,
    to: KnownSkeleton,
    source_len: usize,
    target_len: usize,
    joints: Vec<RetargetJoint>,
}

/// The joints strictly below `reference` down to `joint`, top-down.
fn chain(skeleton: &Skeleton, reference: &str, joint: &str) -> Vec<usize> {
    let top = skeleton.index_of(reference).expect("a shared joint's reference is in both built-in skeletons");
    let mut j = skeleton.index_of(joint).expect("a shared joint is in both built-in skeletons");
    let mut out = vec![j];
    while let Some(p) = skeleton.joints()[j].parent.filter(|&p| p != top) {
        out.push(p);
        j = p;
    }
    out.reverse();
    out
}

/// The rotation that takes `bone` to `bone_to` exactly and `hinge` (made perpendicular to
/// `bone`) to the direction of `hinge_to` made perpendicular to `bone_to`.
fn alignment(bone: Vec3, hinge: Vec3, bone_to: Vec3, hinge_to: Vec3) -> Quat {
    let frame = |b: Vec3, h: Vec3| {
        let b = b.normalize();
        let h = (h - h.dot(b) * b).normalize();
        Mat3::from_cols(b, h, b.cross(h))
    };
    Quat::from_mat3(&(frame(bone_to, hinge_to) * frame(bone, hinge).transpose())).normalize()
}

impl Retarget {
    /// The retargeting from `from`'s joint frames to `to`'s.
    ///
    /// # Errors
    /// [`RetargetError::Same`] if `from` and `to` are one skeleton.
    pub fn between(from: KnownSkeleton, to: KnownSkeleton) -> Result<Self, RetargetError> {
        if from == to {
            return Err(RetargetError::Same(from));
        }
        let (source, target) = (from.skeleton(), to.skeleton());
        let joints = SHARED_JOINTS
            .iter()
            .map(|&(name, reference, hinge)| {
                let axis = |s: &Skeleton| {
                    s.twist_axis(s.index_of(name).expect("a shared joint is in both built-in skeletons"))
                        .expect("a shared joint has a bone")
                };
                let hinge_of = |k: KnownSkeleton| k.hinge_axis(hinge).expect("every shared joint has a hinge below");
                let segment = alignment(axis(&source), hinge_of(from), axis(&target), hinge_of(to));
                let target_chain = chain(&target, reference, name);
                let between: Vec<(usize, Quat)> = target_chain[..target_chain.len() - 1]
                    .iter()
                    .map(|&j| (j, to.assumed(&target.joints()[j].name)))
                    .collect();
                let prefix = between.iter().fold(Quat::IDENTITY, |acc, &(_, q)| acc * q);
                RetargetJoint {
                    name,
                    source_chain: chain(&source, reference, name),
                    target: *target_chain.last().expect("a chain ends at its joint"),
                    target_between: between,
                    target_prefix_inverse: prefix.inverse(),
                    // Pelvis and thorax share their rest axes (module documentation).
                    reference: Quat::IDENTITY,
                    segment_inverse: segment.inverse(),
                }
            })
            .collect();
        Ok(Self { from, to, source_len: source.len(), target_len: target.len(), joints })
    }

    /// The skeleton the rotations come from.
    #[must_use]
    pub fn from(&self) -> KnownSkeleton {
        self.from
    }

    /// The skeleton whose joint frames they are expressed in.
    #[must_use]
    pub fn to(&self) -> KnownSkeleton {
        self.to
    }

    /// The shared joints, in [`SHARED_JOINTS`] order.
    #[must_use]
    pub fn joints(&self) -> &[RetargetJoint] {
        &self.joints
    }

    /// Whether the target skeleton's joint `name` is one of the shared joints.
    #[must_use]
    pub fn is_shared(&self, name: &str) -> bool {
        self.joints.iter().any(|j| j.name == name)
    }

    /// Writes the target skeleton's local rotations for the source's `locals` (one per source
    /// joint) into `out` (resized to the target's joints): the shared joints retargeted, the
    /// joints between them and their reference segments at their assumed rotations, every other
    /// joint (the root too) at rest.
    ///
    /// # Panics
    /// If `locals` does not hold one rotation per joint of the source skeleton.
    pub fn retarget_into(&self, locals: &[Quat], out: &mut Vec<Quat>) {
        assert_eq!(locals.len(), self.source_len, "one rotation per joint of the {} skeleton", self.from);
        out.clear();
        out.resize(self.target_len, Quat::IDENTITY);
        for j in &self.joints {
            let rel = j.source_chain.iter().fold(Quat::IDENTITY, |acc, &c| acc * locals[c]);
            for &(k, q) in &j.target_between {
                out[k] = q;
            }
            out[j.target] = (j.target_prefix_inverse * j.reference * rel * j.segment_inverse).normalize();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_skeleton_s_first_difference_from_a_built_in_one_is_named() {
        let h36m = Skeleton::h36m();
        assert_eq!(KnownSkeleton::H36m.difference(&h36m), None);
        assert_eq!(KnownSkeleton::CmuExpmap.difference(&h36m).unwrap(), "32 joints, where cmu-expmap has 38");
        let head = h36m.joints().iter().position(|j| j.name == "Head").unwrap();
        let spine1 = h36m.joints().iter().position(|j| j.name == "Spine1").unwrap();
        let edited = |edit: &dyn Fn(&mut crate::skeleton::Joint)| {
            let mut joints = h36m.joints().to_vec();
            edit(&mut joints[head]);
            KnownSkeleton::H36m.difference(&Skeleton::new(joints).unwrap()).unwrap()
        };
        assert_eq!(edited(&|j| j.name = "Skull".into()), format!("joint {head} is 'Skull', where h36m has 'Head'"));
        assert_eq!(edited(&|j| j.parent = Some(spine1)), "'Head' hangs from Spine1, where h36m's hangs from Neck");
        assert_eq!(edited(&|j| j.dof = 1), "'Head' has 1 rotation channels, where h36m's has 3");
        assert!(edited(&|j| j.offset.x += 1e-3).starts_with("'Head' rests at offset [0.001, "), "offset");
        assert_eq!(
            edited(&|j| j.end_site = Some(Vec3::Y)),
            "'Head' has end site Some([0.0, 1.0, 0.0]), where h36m's has None"
        );
    }

    fn rotation(k: u32) -> Quat {
        let t = k as f32;
        Quat::from_euler(glam::EulerRot::ZYX, 0.7 * (1.3 * t).sin(), 0.9 * (0.7 * t).cos(), 1.1 * (0.3 * t).sin())
    }

    /// The angle between two rotations, degrees, precise near zero (unlike an arccosine).
    fn angle(a: Quat, b: Quat) -> f32 {
        let d = a.inverse() * b;
        (2.0 * d.xyz().length().atan2(d.w.abs())).to_degrees()
    }

    #[test]
    fn known_skeletons_are_named_and_recognised() {
        assert_eq!(KnownSkeleton::of(&Skeleton::h36m()), Some(KnownSkeleton::H36m));
        assert_eq!(KnownSkeleton::of(&Skeleton::cmu_expmap()), Some(KnownSkeleton::CmuExpmap));
        let mut other = Skeleton::h36m().joints().to_vec();
        other[3].offset.y += 1.0;
        assert_eq!(KnownSkeleton::of(&Skeleton::new(other).unwrap()), None);
        assert_eq!("cmu-expmap".parse::<KnownSkeleton>(), Ok(KnownSkeleton::CmuExpmap));
        let e = "bvh".parse::<KnownSkeleton>().unwrap_err().to_string();
        assert_eq!(e, "unknown skeleton 'bvh'; expected one of: h36m, cmu-expmap");
        assert_eq!(
            Retarget::between(KnownSkeleton::H36m, KnownSkeleton::H36m),
            Err(RetargetError::Same(KnownSkeleton::H36m))
        );
    }

    #[test]
    fn shared_joints_have_three_degrees_of_freedom_in_both() {
        for k in KnownSkeleton::ALL {
            let s = k.skeleton();
            let limited: Vec<&str> = s.limited_joints().iter().map(|&j| s.joints()[j].name.as_str()).collect();
            for (joint, reference, hinge) in SHARED_JOINTS {
                assert!(limited.contains(&joint), "{k} {joint}");
                let h = k.hinge_axis(hinge).unwrap();
                let bone = s.twist_axis(s.index_of(joint).unwrap()).unwrap();
                assert!(h.dot(bone).abs() < 1e-6, "{k} {hinge}: the hinge is perpendicular to the bone");
                assert!(s.index_of(reference).is_some());
            }
        }
    }

    #[test]
    fn pelvis_and_thorax_share_their_rest_axes() {
        // Left at +x, forward +z, up +y in both: the hips sit left and right along x (CMU's
        // below and in front of the root, symmetrically), the toes point +z, the spines up.
        for k in KnownSkeleton::ALL {
            let s = k.skeleton();
            let position = |n: &str| {
                let p = s.forward_kinematics(Vec3::ZERO, &vec![Quat::IDENTITY; s.len()]);
                p[s.index_of(n).unwrap()]
            };
            let across = position("LeftUpLeg") - position("RightUpLeg");
            assert!(across.normalize().dot(Vec3::X) > 0.9999, "{k}: {across}");
            for toe in ["LeftToeBase", "RightToeBase"] {
                let toe = s.twist_axis(s.index_of(toe).unwrap()).unwrap();
                assert!(toe.dot(Vec3::Z) > 0.99, "{k}: the toes point forward");
            }
            let up = position("Spine1") - position("Hips");
            assert!(up.normalize().dot(Vec3::Y) > 0.99, "{k}: the spine is upright");
        }
    }

    #[test]
    fn alignments_take_bones_and_hinges_across() {
        let r = Retarget::between(KnownSkeleton::H36m, KnownSkeleton::CmuExpmap).unwrap();
        let (h, c) = (Skeleton::h36m(), Skeleton::cmu_expmap());
        for (j, (name, _, hinge)) in r.joints().iter().zip(SHARED_JOINTS) {
            let a = j.segment_alignment();
            let bone = |s: &Skeleton| s.twist_axis(s.index_of(name).unwrap()).unwrap();
            assert!((a * bone(&h)).angle_between(bone(&c)) < 1e-5, "{name}: bone");
            let hinge_to = KnownSkeleton::CmuExpmap.hinge_axis(hinge).unwrap();
            assert!((a * KnownSkeleton::H36m.hinge_axis(hinge).unwrap()).angle_between(hinge_to) < 1e-5, "{name}");
        }
        // The CMU thighs are 20° out of Human3.6M's vertical, turned about z (the knee hinge
        // turns with them); the arms go from straight up to the T-pose.
        let right_thigh = r.joints()[1].segment_alignment();
        assert!(angle(right_thigh, Quat::from_rotation_z(-20f32.to_radians())) < 0.01);
        let left_arm = r.joints()[2].segment_alignment();
        assert!(((left_arm * Vec3::Y) - Vec3::X).length() < 1e-5);
        assert!(angle(left_arm, Quat::IDENTITY) > 90.0);
    }

    #[test]
    fn there_and_back_is_the_identity_on_the_shared_joints() {
        let to_cmu = Retarget::between(KnownSkeleton::H36m, KnownSkeleton::CmuExpmap).unwrap();
        let to_h36m = Retarget::between(KnownSkeleton::CmuExpmap, KnownSkeleton::H36m).unwrap();
        let (mut cmu, mut back) = (Vec::new(), Vec::new());
        // CMU poses (its clavicles and hip joints at rest, as in its data) into Human3.6M and back.
        let mut pose = vec![Quat::IDENTITY; 38];
        for k in 0..50u32 {
            for j in [2, 8, 21, 30, 0, 13, 15] {
                pose[j] = rotation(k * 7 + j as u32);
            }
            to_h36m.retarget_into(&pose, &mut back);
            to_cmu.retarget_into(&back, &mut cmu);
            for j in to_cmu.joints() {
                let a = angle(cmu[j.target()], pose[j.target()]);
                assert!(a < 0.01, "{}: {a}°", j.name());
            }
            // The Human3.6M clavicles are put at their mean.
            assert_eq!(back[16], Quat::from_array(H36M_MEAN_CLAVICLES[0]));
            assert_eq!(back[0], Quat::IDENTITY, "joints not shared stay at rest");
        }
    }

    #[test]
    fn the_same_body_pose_points_the_bones_the_same_way() {
        // A Human3.6M pose and its CMU retargeting place thighs and upper arms alike relative to
        // the pelvis and the thorax (whose rest axes agree): the bones point the same way, and
        // so do the hinges fixed in them.
        let h = Skeleton::h36m();
        let c = Skeleton::cmu_expmap();
        let r = Retarget::between(KnownSkeleton::H36m, KnownSkeleton::CmuExpmap).unwrap();
        let mut out = Vec::new();
        let mut pose = vec![Quat::IDENTITY; 32];
        for k in 0..50u32 {
            for (j, q) in pose.iter_mut().enumerate() {
                *q = rotation(k * 31 + j as u32);
            }
            r.retarget_into(&pose, &mut out);
            for (name, reference, hinge) in SHARED_JOINTS {
                let relative = |s: &Skeleton, locals: &[Quat]| {
                    chain(s, reference, name).iter().fold(Quat::IDENTITY, |acc, &c| acc * locals[c])
                };
                let bone = |s: &Skeleton| s.twist_axis(s.index_of(name).unwrap()).unwrap();
                let (rh, rc) = (relative(&h, &pose), relative(&c, &out));
                assert!((rh * bone(&h)).angle_between(rc * bone(&c)).to_degrees() < 0.05, "{name}");
                let (hh, hc) = (
                    KnownSkeleton::H36m.hinge_axis(hinge).unwrap(),
                    KnownSkeleton::CmuExpmap.hinge_axis(hinge).unwrap(),
                );
                assert!((rh * hh).angle_between(rc * hc).to_degrees() < 0.05, "{name}: hinge");
            }
        }
    }
}
