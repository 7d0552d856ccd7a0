//! Human3.6M poses judged by Akhter & Black's method: the 32-joint skeleton's positions mapped
//! to the release's 17 points, and which of the release's bones each H36M joint moves.
//!
//! # Points
//!
//! Positions come from [`joint_limits::Skeleton::forward_kinematics`] on
//! [`joint_limits::Skeleton::h36m`] (y up, right-handed, millimetres). No axis change is
//! needed: the method is invariant to rotation, translation and scale, and both data sets are
//! right-handed with y up (H36M subjects face +z at rest, their left along +x; the release's
//! face −x, their left along +z). The one conversion is the choice of points:
//!
//! | point | H36M joint | why |
//! |---|---|---|
//! | 1 pelvis | `Spine1` | the release's root sits on the lower back, 29 % of the way from the hip joints to the thorax; `Spine1` is at 48 % and `Hips` (level with the hip joints) at 0 %, so `Spine1` is the nearer in proportion (`Hips` is the nearer in millimetres, the release's torso being shorter); only the spine direction (point 2 → point 1) depends on it |
//! | 2 thorax | `Neck` | base of the neck, where both H36M collar bones (`LeftShoulder`, `RightShoulder`) start, as the release's collar bones start at point 2 |
//! | 3, 4, 5 left shoulder, elbow, wrist | `LeftArm`, `LeftForeArm`, `LeftHand` | the joints at the far end of each H36M bone: `LeftArm` is the glenohumeral joint at the end of the collar bone |
//! | 6, 7, 8 right shoulder, elbow, wrist | `RightArm`, `RightForeArm`, `RightHand` | as the left |
//! | 9 head | the end site below `Head` (head top) | the release's head point is 3.4 units (about 220 mm) above the thorax; the head top is 236 mm above `Neck`, `Head` 121 mm |
//! | 10, 11, 12, 13 left hip, knee, ankle, toes | `LeftUpLeg`, `LeftLeg`, `LeftFoot`, `LeftToeBase` | hip joint, knee, ankle, ball of the foot (the release's ankle-to-toes bone is about 140 mm; ankle to `LeftToeBase` is 163 mm, to the toe tip 238 mm) |
//! | 14, 15, 16, 17 right hip, knee, ankle, toes | `RightUpLeg`, `RightLeg`, `RightFoot`, `RightToeBase` | as the left |
//!
//! # Bones and our limited joints
//!
//! A joint's local rotation swings the bone from the joint to its child. [`akhter_bone`] gives
//! the release's bone for each H36M joint:
//!
//! | H36M joint | the release's bone | how it is judged |
//! |---|---|---|
//! | `RightUpLeg` (right hip) | 14 right thigh (readme: "L-Uleg") | occupancy map in the hip frame |
//! | `RightLeg` (right knee) | 15 right shin | conditioned on the thigh |
//! | `RightFoot` (right ankle) | 16 right foot | conditioned on the shin |
//! | `LeftUpLeg`, `LeftLeg`, `LeftFoot` | 10, 11, 12 (readme: "R-…") | as the right |
//! | `Spine1` | 1 spine | torso: not judged |
//! | `Neck`, `Head` | 8 head (thorax → head top) | occupancy map in the shoulder frame; one bone for both joints |
//! | `LeftShoulder` (left collar bone) | 2 left collar bone | torso: not judged, but it moves point 3 and so the shoulder frame of every upper-body bone |
//! | `LeftArm` (left shoulder joint) | 3 left upper arm (readme: "R-Uarm") | occupancy map in the shoulder frame |
//! | `LeftForeArm` (left elbow) | 4 left forearm | conditioned on the upper arm |
//! | `RightShoulder`, `RightArm`, `RightForeArm` | 5, 6, 7 | as the left |
//! | `Hips`, `Spine`, `LeftHand`, `RightHand`, toes | none | `Spine` swings the segment below point 1 (it tilts the spine against the hips, so it changes the hip frame); the hands and toes lie beyond the release's points |
//!
//! Murthy et al.'s Fig. 2 "right hip (right up leg)" is `RightUpLeg`, bone 14. Their Table 1
//! names joints after H36M, listing "Left shoulder" and "Left arm" apart, so their Table 2
//! "left shoulder" is, in their naming, the H36M `LeftShoulder` joint. The release judges no
//! bone of that joint (the collar bones are part of its rigid torso); the bone a shoulder
//! swing moves and the release judges is bone 3, the left upper arm, whose own H36M joint is
//! `LeftArm`. A comparison on the left shoulder therefore judges bone 3.
//!
//! # A swing of our joint as the release's bone direction
//!
//! Our swing `(s1, 0, s2)` is a rotation vector in the joint frame whose +y is the bone (the
//! child's rest offset). With `F` the joint frame ([`joint_limits::JointFrame`]), `G` the
//! parent's global rotation and `θ = |(s1, s2)|`, the bone's world direction (from the joint
//! to its child) is `d = G · F · (−s2 sinθ/θ, cos θ, s1 sinθ/θ)`. The release's bone vector
//! points the other way, `−d`, and a torso-attached bone reads it in its torso frame
//! `(u, v, w)` = (towards the subject's left, down the spine, backwards): local
//! `x = (−d·u, −d·v, −d·w)`, azimuth `atan2(x.y, x.x)`, elevation `asin(x.z)`.
//!
//! - Right hip (`RightUpLeg`, bone 14): `F` turns +y to the rest offset −y (a half turn about
//!   z), so in the pelvis frame `d = (s2 sinθ/θ, −cos θ, s1 sinθ/θ)`: `s1 > 0` swings the
//!   thigh forward (+z), `s2 > 0` towards the subject's left (+x). With the pelvis and spine
//!   at rest (`u = +x`, `v = −y`, `w = −z`), `x = (−s2 sinθ/θ, −cos θ, s1 sinθ/θ)`: standing
//!   is azimuth −90°, elevation 0; a thigh raised forward to horizontal is elevation +90°; a
//!   thigh swung out to the right is azimuth 0°.
//! - Left shoulder (`LeftArm`, bone 3): `F` is the identity (the rest offset is +y) and `G` is
//!   the global rotation of `LeftShoulder`, which in H36M data carries the arm from its
//!   upward rest offset to the side, so `d = G · (−s2 sinθ/θ, cos θ, s1 sinθ/θ)` has no closed
//!   form in the torso frame without `G`. An arm hanging down is azimuth −90°, elevation 0;
//!   raised forward to horizontal, elevation +90°; raised sideways to horizontal, azimuth
//!   ±180° (the seam of the map: the left side's abduction region straddles it, the right
//!   side's lies around 0°).
//!
//! To sweep a swing exactly, set the joint's local rotation to
//! `SwingTwist::new(s1, s2, 0.0).to_quat_in_frame(frame, Composition::Intrinsic)` in a
//! frame of real data, run forward kinematics, map with [`H36mMapping::pose`] and judge with
//! [`crate::AkhterModel::is_valid_f64`]; or compute `x` as above and call
//! [`crate::AkhterModel::direction_verdict`].

use crate::skeleton::{Bone, Point};
use joint_limits::Skeleton;
use joint_limits::glam::{DVec3, Vec3};
use std::fmt;

/// Where a point's position comes from in the H36M skeleton.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum H36mSource {
    /// The position of the joint of this name.
    Joint(&'static str),
    /// The position of the first child (an end site) of the joint of this name.
    EndSiteOf(&'static str),
}

/// The H36M source of each of the 17 points, in the release's order.
pub const H36M_POINTS: [(Point, H36mSource); 17] = [
    (Point::Pelvis, H36mSource::Joint("Spine1")),
    (Point::Thorax, H36mSource::Joint("Neck")),
    (Point::LeftShoulder, H36mSource::Joint("LeftArm")),
    (Point::LeftElbow, H36mSource::Joint("LeftForeArm")),
    (Point::LeftWrist, H36mSource::Joint("LeftHand")),
    (Point::RightShoulder, H36mSource::Joint("RightArm")),
    (Point::RightElbow, H36mSource::Joint("RightForeArm")),
    (Point::RightWrist, H36mSource::Joint("RightHand")),
    (Point::Head, H36mSource::EndSiteOf("Head")),
    (Point::LeftHip, H36mSource::Joint("LeftUpLeg")),
    (Point::LeftKnee, H36mSource::Joint("LeftLeg")),
    (Point::LeftAnkle, H36mSource::Joint("LeftFoot")),
    (Point::LeftToes, H36mSource::Joint("LeftToeBase")),
    (Point::RightHip, H36mSource::Joint("RightUpLeg")),
    (Point::RightKnee, H36mSource::Joint("RightLeg")),
    (Point::RightAnkle, H36mSource::Joint("RightFoot")),
    (Point::RightToes, H36mSource::Joint("RightToeBase")),
];

/// The release's bone swung by an H36M joint's local rotation (see the module table), or
/// `None` for a joint without one.
#[must_use]
pub fn akhter_bone(h36m_joint: &str) -> Option<Bone> {
    Some(match h36m_joint {
        "RightUpLeg" => Bone::RightThigh,
        "RightLeg" => Bone::RightShin,
        "RightFoot" => Bone::RightFoot,
        "LeftUpLeg" => Bone::LeftThigh,
        "LeftLeg" => Bone::LeftShin,
        "LeftFoot" => Bone::LeftFoot,
        "Spine1" => Bone::Spine,
        "Neck" | "Head" => Bone::Head,
        "LeftShoulder" => Bone::LeftCollarBone,
        "LeftArm" => Bone::LeftUpperArm,
        "LeftForeArm" => Bone::LeftForearm,
        "RightShoulder" => Bone::RightCollarBone,
        "RightArm" => Bone::RightUpperArm,
        "RightForeArm" => Bone::RightForearm,
        _ => return None,
    })
}

/// Why an H36M skeleton or pose cannot be mapped.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum MappingError {
    /// The skeleton has no joint of this name.
    MissingJoint(&'static str),
    /// The joint of this name has no child to take the end position from.
    NoEndSite(&'static str),
    /// The positions do not have one entry per joint of the skeleton.
    PositionCount {
        /// Joints in the skeleton.
        expected: usize,
        /// Positions given.
        found: usize,
    },
}

impl fmt::Display for MappingError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::MissingJoint(name) => write!(f, "the skeleton has no joint named {name}"),
            Self::NoEndSite(name) => write!(f, "joint {name} has no child for its end position"),
            Self::PositionCount { expected, found } => {
                write!(f, "{found} positions given, the skeleton has {expected} joints")
            }
        }
    }
}

impl std::error::Error for MappingError {}

/// The indices of the H36M joints that give the 17 points.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct H36mMapping {
    joints: [usize; 17],
    joint_count: usize,
}

impl H36mMapping {
    /// Resolves [`H36M_POINTS`] in `skeleton` (normally [`Skeleton::h36m`]).
    ///
    /// # Errors
    /// [`MappingError`] when a joint of the table is missing or has no end site.
    pub fn new(skeleton: &Skeleton) -> Result<Self, MappingError> {
        let mut joints = [0; 17];
        for (slot, &(_, source)) in joints.iter_mut().zip(H36M_POINTS.iter()) {
            *slot = match source {
                H36mSource::Joint(name) => skeleton.index_of(name).ok_or(MappingError::MissingJoint(name))?,
                H36mSource::EndSiteOf(name) => {
                    let j = skeleton.index_of(name).ok_or(MappingError::MissingJoint(name))?;
                    skeleton.children(j).next().ok_or(MappingError::NoEndSite(name))?
                }
            };
        }
        Ok(Self { joints, joint_count: skeleton.len() })
    }

    /// The skeleton joint giving `point`.
    #[must_use]
    pub fn joint(&self, point: Point) -> usize {
        self.joints[point as usize]
    }

    /// The 17 points of a pose from the skeleton's global joint positions (one per joint, as
    /// [`Skeleton::forward_kinematics`] returns them), in double precision.
    ///
    /// # Errors
    /// [`MappingError::PositionCount`] when `positions` does not have one entry per joint.
    pub fn pose(&self, positions: &[Vec3]) -> Result<[DVec3; 17], MappingError> {
        if positions.len() != self.joint_count {
            return Err(MappingError::PositionCount { expected: self.joint_count, found: positions.len() });
        }
        Ok(self.joints.map(|j| positions[j].as_dvec3()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resolves_every_point_in_the_h36m_skeleton() {
        let s = Skeleton::h36m();
        let m = H36mMapping::new(&s).unwrap();
        let name = |p| s.joints()[m.joint(p)].name.as_str();
        assert_eq!(name(Point::Pelvis), "Spine1");
        assert_eq!(name(Point::LeftShoulder), "LeftArm");
        assert_eq!(name(Point::RightToes), "RightToeBase");
        assert_eq!(s.joints()[m.joint(Point::Head)].parent, s.index_of("Head"));
        let mut seen: Vec<usize> = Point::ALL.iter().map(|&p| m.joint(p)).collect();
        seen.sort_unstable();
        seen.dedup();
        assert_eq!(seen.len(), 17, "17 distinct joints");
        assert_eq!(m.pose(&[Vec3::ZERO; 3]), Err(MappingError::PositionCount { expected: 32, found: 3 }));
    }

    #[test]
    fn left_joints_map_to_left_points() {
        // In the H36M rest offsets the subject's left is +x; each left point must come from a
        // joint whose name says left, and each bone's ends from the joint and its child.
        let s = Skeleton::h36m();
        let m = H36mMapping::new(&s).unwrap();
        for &(point, _) in &H36M_POINTS {
            let joint = &s.joints()[m.joint(point)].name;
            if point.name().starts_with("left") {
                assert!(joint.starts_with("Left"), "{} from {joint}", point.name());
            }
            if point.name().starts_with("right") {
                assert!(joint.starts_with("Right"), "{} from {joint}", point.name());
            }
        }
        for joint in ["LeftArm", "LeftForeArm", "RightUpLeg", "RightLeg", "RightFoot", "LeftUpLeg"] {
            let bone = akhter_bone(joint).unwrap();
            let (a, b) = bone.points();
            let j = s.index_of(joint).unwrap();
            assert_eq!(m.joint(a), j, "{joint} is the first point of {}", bone.name());
            assert_eq!(s.joints()[m.joint(b)].parent, Some(j), "{}'s second point is {joint}'s child", bone.name());
        }
        assert_eq!(akhter_bone("LeftHand"), None);
        assert_eq!(akhter_bone("Hips"), None);
    }
}
