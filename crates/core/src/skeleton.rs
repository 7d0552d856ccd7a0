//! Kinematic skeletons: joints with names, parents and rest offsets; forward kinematics; and
//! [`JointSpec`], what a learned limit records of the joint it was learned on.
//!
//! Conventions: y is up; a joint's rest offset is its position relative to its parent, in the
//! parent's local frame and the data's length unit (millimetres for Human3.6M); every joint's
//! rest rotation is the identity, so rest frames are aligned with the skeleton's axes. Local
//! rotations are column-vector rotations: a joint's global rotation is
//! `R_global = R_global(parent) * R_local`, and its position is
//! `p = p(parent) + R_global(parent) * offset`.

use crate::echo::shown;
use crate::swing_twist::JointFrame;
use glam::{Quat, Vec3};
use std::fmt;

/// One joint of a [`Skeleton`].
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    /// The joint's name (H36M metadata names for the built-in skeleton).
    pub name: String,
    /// Index of the parent joint; `None` for the root.
    pub parent: Option<usize>,
    /// Rest offset from the parent, in the parent's local frame.
    pub offset: Vec3,
    /// Rotational degrees of freedom the data uses for this joint (0 to 3).
    pub dof: u8,
    /// Offset of an end point that is not a joint of its own (a BVH `End Site`).
    pub end_site: Option<Vec3>,
}

/// A tree of joints, parents before children (checked by [`Skeleton::new`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Skeleton {
    joints: Vec<Joint>,
}

/// Why joints cannot form a skeleton.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SkeletonError {
    /// No joint at all.
    Empty,
    /// The first joint, the root, names a parent.
    RootHasParent {
        /// The root's name.
        joint: String,
    },
    /// A joint other than the first has no parent.
    SecondRoot {
        /// Its index.
        index: usize,
        /// Its name.
        joint: String,
    },
    /// A joint's parent does not precede it.
    ParentAfterChild {
        /// Its index.
        index: usize,
        /// Its name.
        joint: String,
        /// The parent index it names.
        parent: usize,
    },
    /// A joint's offset or end site is NaN or infinite.
    NonFiniteOffset {
        /// Its index.
        index: usize,
        /// Its name.
        joint: String,
    },
}

impl fmt::Display for SkeletonError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Empty => f.write_str("a skeleton needs at least one joint"),
            Self::RootHasParent { joint } => write!(f, "the root joint '{}' has a parent", shown(joint)),
            Self::SecondRoot { index, joint } => {
                write!(f, "joint {index} '{}' has no parent but is not the first joint (the root)", shown(joint))
            }
            Self::ParentAfterChild { index, joint, parent } => {
                write!(f, "joint {index} '{}' has parent {parent}, which does not precede it", shown(joint))
            }
            Self::NonFiniteOffset { index, joint } => {
                write!(f, "joint {index} '{}' has a NaN or infinite offset", shown(joint))
            }
        }
    }
}

impl std::error::Error for SkeletonError {}

/// The 14 three-DoF joints of Human3.6M, in the order of the paper's Table 1.
pub const H36M_LIMITED_JOINTS: [&str; 14] = [
    "RightUpLeg",
    "RightFoot",
    "LeftUpLeg",
    "LeftFoot",
    "Spine",
    "Spine1",
    "Neck",
    "Head",
    "LeftShoulder",
    "LeftArm",
    "LeftHand",
    "RightShoulder",
    "RightArm",
    "RightHand",
];

/// Human3.6M names, parents and rest offsets (mm), digit for digit as the data set's
/// `skeleton.json` gives them.
#[allow(clippy::excessive_precision)]
const H36M: [(&str, i8, [f32; 3]); 32] = [
    ("Hips", -1, [0.0, 0.0, 0.0]),
    ("RightUpLeg", 0, [-132.948591, 0.0, 0.0]),
    ("RightLeg", 1, [0.0, -442.894612, 0.0]),
    ("RightFoot", 2, [0.0, -454.206447, 0.0]),
    ("RightToeBase", 3, [0.0, 0.0, 162.767078]),
    ("Site", 4, [0.0, 0.0, 74.999437]),
    ("LeftUpLeg", 0, [132.948826, 0.0, 0.0]),
    ("LeftLeg", 6, [0.0, -442.894413, 0.0]),
    ("LeftFoot", 7, [0.0, -454.20659, 0.0]),
    ("LeftToeBase", 8, [0.0, 0.0, 162.767426]),
    ("Site", 9, [0.0, 0.0, 74.999948]),
    ("Spine", 0, [0.0, 0.1, 0.0]),
    ("Spine1", 11, [0.0, 233.383263, 0.0]),
    ("Neck", 12, [0.0, 257.077681, 0.0]),
    ("Head", 13, [0.0, 121.134938, 0.0]),
    ("Site", 14, [0.0, 115.002227, 0.0]),
    ("LeftShoulder", 12, [0.0, 257.077681, 0.0]),
    ("LeftArm", 16, [0.0, 151.034226, 0.0]),
    ("LeftForeArm", 17, [0.0, 278.882773, 0.0]),
    ("LeftHand", 18, [0.0, 251.733451, 0.0]),
    ("LeftHandThumb", 19, [0.0, 0.0, 0.0]),
    ("Site", 20, [0.0, 0.0, 99.999627]),
    ("L_Wrist_End", 19, [0.0, 100.000188, 0.0]),
    ("Site", 22, [0.0, 0.0, 0.0]),
    ("RightShoulder", 12, [0.0, 257.077681, 0.0]),
    ("RightArm", 24, [0.0, 151.031437, 0.0]),
    ("RightForeArm", 25, [0.0, 278.892924, 0.0]),
    ("RightHand", 26, [0.0, 251.72868, 0.0]),
    ("RightHandThumb", 27, [0.0, 0.0, 0.0]),
    ("Site", 28, [0.0, 0.0, 99.999888]),
    ("R_Wrist_End", 27, [0.0, 137.499922, 0.0]),
    ("Site", 30, [0.0, 0.0, 0.0]),
];

/// Human3.6M joints that move about one axis only (knees, elbows, toes).
const H36M_ONE_DOF: [&str; 6] = ["RightLeg", "RightToeBase", "LeftLeg", "LeftToeBase", "LeftForeArm", "RightForeArm"];

/// The CMU exp-map joints' names and rotational degrees of freedom. The names are those of
/// the CMU motion-capture BVH conversions (cgspeed), matched to the CMU ASF skeleton's bones by
/// parent and rest direction; the degrees of freedom are the axes each joint turns about in the
/// data (the knees, elbows, toes and wrists one; the ankles, hands and thumbs two; the hip
/// joints, clavicles, fingers and end points none).
const CMU_EXPMAP_JOINTS: [(&str, u8); 38] = [
    ("Hips", 3),
    ("LHipJoint", 0),
    ("LeftUpLeg", 3),
    ("LeftLeg", 1),
    ("LeftFoot", 2),
    ("LeftToeBase", 1),
    ("LeftToeBase_End", 0),
    ("RHipJoint", 0),
    ("RightUpLeg", 3),
    ("RightLeg", 1),
    ("RightFoot", 2),
    ("RightToeBase", 1),
    ("RightToeBase_End", 0),
    ("LowerBack", 3),
    ("Spine", 3),
    ("Spine1", 3),
    ("Neck", 3),
    ("Neck1", 3),
    ("Head", 3),
    ("Head_End", 0),
    ("LeftShoulder", 0),
    ("LeftArm", 3),
    ("LeftForeArm", 1),
    ("LeftHand", 1),
    ("LeftFingerBase", 2),
    ("LeftHandIndex1", 0),
    ("LeftHandIndex1_End", 0),
    ("LThumb", 2),
    ("LThumb_End", 0),
    ("RightShoulder", 0),
    ("RightArm", 3),
    ("RightForeArm", 1),
    ("RightHand", 1),
    ("RightFingerBase", 2),
    ("RightHandIndex1", 0),
    ("RightHandIndex1_End", 0),
    ("RThumb", 2),
    ("RThumb_End", 0),
];

/// CMU exp-map (38 joints) parents and rest offsets, as the data set's `skeleton.json` gives them
/// (it gives no names: see [`CMU_EXPMAP_JOINTS`]).
#[allow(clippy::excessive_precision)]
const CMU_EXPMAP: [(i8, [f32; 3]); 38] = [
    (-1, [0.0, 0.0, 0.0]),
    (0, [0.0, 0.0, 0.0]),
    (1, [1.65674, -1.80282, 0.62477]),
    (2, [2.5972, -7.13576, 0.0]),
    (3, [2.49236, -6.8477, 0.0]),
    (4, [0.19704, -0.54136, 2.14581]),
    (5, [0.0, 0.0, 1.11249]),
    (0, [0.0, 0.0, 0.0]),
    (7, [-1.6107, -1.80282, 0.62476]),
    (8, [-2.59502, -7.12977, 0.0]),
    (9, [-2.4678, -6.78024, 0.0]),
    (10, [-0.23024, -0.63258, 2.13368]),
    (11, [0.0, 0.0, 1.11569]),
    (0, [0.0, 0.0, 0.0]),
    (13, [0.01961, 2.0545, -0.14112]),
    (14, [0.01021, 2.06436, -0.05921]),
    (15, [0.0, 0.0, 0.0]),
    (16, [0.00713, 1.56711, 0.14968]),
    (17, [0.03429, 1.56041, -0.10006]),
    (18, [0.01305, 1.6256, -0.05265]),
    (15, [0.0, 0.0, 0.0]),
    (20, [3.54205, 0.90436, -0.17364]),
    (21, [4.86513, 0.0, 0.0]),
    (22, [3.35554, 0.0, 0.0]),
    (23, [0.0, 0.0, 0.0]),
    (24, [0.66117, 0.0, 0.0]),
    (25, [0.53306, 0.0, 0.0]),
    (23, [0.0, 0.0, 0.0]),
    (27, [0.5412, 0.0, 0.5412]),
    (15, [0.0, 0.0, 0.0]),
    (29, [-3.49802, 0.75994, -0.32616]),
    (30, [-5.02649, 0.0, 0.0]),
    (31, [-3.36431, 0.0, 0.0]),
    (32, [0.0, 0.0, 0.0]),
    (33, [-0.73041, 0.0, 0.0]),
    (34, [-0.58887, 0.0, 0.0]),
    (32, [0.0, 0.0, 0.0]),
    (36, [-0.59786, 0.0, 0.59786]),
];

impl Skeleton {
    /// Builds a skeleton, checking that the first joint is the only root, that every parent
    /// precedes its child and that offsets are finite.
    ///
    /// # Errors
    /// [`SkeletonError`] naming the first joint that breaks a rule.
    pub fn new(joints: Vec<Joint>) -> Result<Self, SkeletonError> {
        if joints.is_empty() {
            return Err(SkeletonError::Empty);
        }
        for (index, j) in joints.iter().enumerate() {
            let joint = || j.name.clone();
            match j.parent {
                None if index != 0 => return Err(SkeletonError::SecondRoot { index, joint: joint() }),
                Some(_) if index == 0 => return Err(SkeletonError::RootHasParent { joint: joint() }),
                Some(parent) if parent >= index => {
                    return Err(SkeletonError::ParentAfterChild { index, joint: joint(), parent });
                }
                _ => {}
            }
            if !j.offset.is_finite() || j.end_site.is_some_and(|e| !e.is_finite()) {
                return Err(SkeletonError::NonFiniteOffset { index, joint: joint() });
            }
        }
        Ok(Self { joints })
    }

    /// The Human3.6M 32-joint skeleton of the exp-map files (mm, y up), with the 14 joints of
    /// Table 1 marked three-DoF.
    #[must_use]
    pub fn h36m() -> Self {
        let joints = H36M
            .iter()
            .map(|&(name, parent, o)| Joint {
                name: name.to_owned(),
                parent: usize::try_from(parent).ok(),
                offset: Vec3::from_array(o),
                dof: if H36M_LIMITED_JOINTS.contains(&name) || parent < 0 {
                    3
                } else if H36M_ONE_DOF.contains(&name) {
                    1
                } else {
                    0
                },
                end_site: None,
            })
            .collect();
        Self { joints }
    }

    /// The CMU 38-joint skeleton of the CMU exp-map files, with CMU's joint names; besides the
    /// root, ten joints move with three degrees of freedom (the hips, the spine and neck, the
    /// head, the upper arms).
    #[must_use]
    pub fn cmu_expmap() -> Self {
        let joints = CMU_EXPMAP
            .iter()
            .zip(CMU_EXPMAP_JOINTS)
            .map(|(&(parent, o), (name, dof))| Joint {
                name: name.to_owned(),
                parent: usize::try_from(parent).ok(),
                offset: Vec3::from_array(o),
                dof,
                end_site: None,
            })
            .collect();
        Self { joints }
    }

    /// The joints, parents before children.
    #[must_use]
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// Number of joints.
    #[must_use]
    pub fn len(&self) -> usize {
        self.joints.len()
    }

    /// Always false: a skeleton has a root.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.joints.is_empty()
    }

    /// Index of the first joint called `name`.
    #[must_use]
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// Indices of the children of joint `j`.
    pub fn children(&self, j: usize) -> impl Iterator<Item = usize> + '_ {
        self.joints.iter().enumerate().filter(move |(_, c)| c.parent == Some(j)).map(|(i, _)| i)
    }

    /// The joint whose rest offset gives joint `j`'s twist axis: its first child with a
    /// non-zero offset, else the first such joint below a child of zero length (a skeleton may
    /// put several joints at one point, as CMU's thorax, neck and clavicles are). `None` when
    /// there is none (the twist axis then comes from the joint's end site, if any).
    #[must_use]
    pub fn twist_child(&self, j: usize) -> Option<usize> {
        let moves = |c: usize| self.joints[c].offset.try_normalize().is_some();
        self.children(j).find(|&c| moves(c)).or_else(|| {
            // Depth first through zero-length children, in skeleton order.
            let mut stack: Vec<usize> = self.children(j).collect();
            stack.reverse();
            while let Some(c) = stack.pop() {
                if moves(c) {
                    return Some(c);
                }
                let mut next: Vec<usize> = self.children(c).collect();
                next.reverse();
                stack.extend(next);
            }
            None
        })
    }

    /// Joint `j`'s twist axis: the direction of its [`Self::twist_child`]'s rest offset (from
    /// `j`, as the joints between are of zero length), else of its end site, in `j`'s local
    /// frame (unit length). `None` for a joint with neither.
    #[must_use]
    pub fn twist_axis(&self, j: usize) -> Option<Vec3> {
        match self.twist_child(j) {
            Some(c) => self.joints[c].offset.try_normalize(),
            None => self.joints[j].end_site.and_then(Vec3::try_normalize),
        }
    }

    /// The frame in which joint `j` is decomposed into swing and twist (identity without a
    /// twist axis).
    #[must_use]
    pub fn joint_frame(&self, j: usize) -> JointFrame {
        self.twist_axis(j).map_or(JointFrame::IDENTITY, JointFrame::from_twist_axis)
    }

    /// The joints whose limits are learned: non-root, three-DoF, with a twist axis. For
    /// Human3.6M these are the 14 of Table 1 (in skeleton order).
    #[must_use]
    pub fn limited_joints(&self) -> Vec<usize> {
        (1..self.len()).filter(|&j| self.joints[j].dof == 3 && self.twist_axis(j).is_some()).collect()
    }

    /// Forward kinematics: global joint positions from the root position and local rotations.
    ///
    /// `local[j]` is joint `j`'s column-vector rotation relative to its parent (`local[0]` is
    /// the root's orientation). Writes global positions into `positions` and global rotations
    /// into `globals`; all three slices have one entry per joint.
    ///
    /// # Panics
    /// If a slice's length differs from the number of joints.
    pub fn forward_kinematics_into(
        &self,
        root_position: Vec3,
        local: &[Quat],
        positions: &mut [Vec3],
        globals: &mut [Quat],
    ) {
        let n = self.len();
        assert!(local.len() == n && positions.len() == n && globals.len() == n, "one entry per joint");
        for (j, joint) in self.joints.iter().enumerate() {
            match joint.parent {
                None => {
                    globals[j] = local[j];
                    positions[j] = root_position + joint.offset;
                }
                Some(p) => {
                    globals[j] = globals[p] * local[j];
                    positions[j] = positions[p] + globals[p] * joint.offset;
                }
            }
        }
    }

    /// Forward kinematics returning the global positions (see [`Self::forward_kinematics_into`]).
    ///
    /// # Panics
    /// If `local.len()` differs from the number of joints.
    #[must_use]
    pub fn forward_kinematics(&self, root_position: Vec3, local: &[Quat]) -> Vec<Vec3> {
        let mut positions = vec![Vec3::ZERO; self.len()];
        let mut globals = vec![Quat::IDENTITY; self.len()];
        self.forward_kinematics_into(root_position, local, &mut positions, &mut globals);
        positions
    }
}

/// Largest angle, in degrees, between the twist axis a limit was learned with and the twist
/// axis of the joint it is bound to. A rotation of the twist axis by α turns every rotation
/// the limits judge by up to α, so this matches the paper's swing grid (1°; `train` builds grids
/// down to 0.5°).
pub const TWIST_AXIS_TOLERANCE_DEG: f32 = 1.0;

/// What learned limits record of the joint they were learned on, so that they are applied
/// only to a joint whose rotations mean the same: its name, its parent's name, the child that
/// gives its twist axis, and the [`JointFrame`] its rotations are decomposed in.
///
/// [`JointSpec::find`] is the one rule for pairing limits with a skeleton.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct JointSpec {
    name: String,
    parent: String,
    child: Option<String>,
    frame: JointFrame,
}

/// Why a [`JointSpec`] does not fit a joint of a skeleton.
#[derive(Clone, Debug, PartialEq)]
pub enum Mismatch {
    /// The skeleton has no joint of that name.
    MissingJoint {
        /// The joint the limits are for.
        joint: String,
    },
    /// The joint exists but hangs from another parent (or is the root).
    Parent {
        /// The joint.
        joint: String,
        /// The parent in the skeleton the limits were learned on.
        expected: String,
        /// The parent here (`None`: the joint is the root).
        found: Option<String>,
    },
    /// The joint's twist axis comes from another child (`None`: from an end site).
    Child {
        /// The joint.
        joint: String,
        /// The child in the skeleton the limits were learned on.
        expected: Option<String>,
        /// The child here.
        found: Option<String>,
    },
    /// The joint's bone points another way at rest, so its rotations mean something else.
    TwistAxis {
        /// The joint.
        joint: String,
        /// The twist axis the limits were learned with, in the joint's local frame.
        expected: Vec3,
        /// The twist axis here (`None`: the joint has none).
        found: Option<Vec3>,
    },
}

impl fmt::Display for Mismatch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // Names come from the data and from model files: shown with their control characters
        // escaped.
        let or_none =
            |n: &Option<String>, none: &str| n.as_deref().map_or_else(|| none.to_owned(), |n| shown(n).to_string());
        match self {
            Self::MissingJoint { joint } => write!(f, "{}: no joint of that name", shown(joint)),
            Self::Parent { joint, expected, found } => {
                write!(
                    f,
                    "{}: its parent is {}, the limits were learned with {}",
                    shown(joint),
                    or_none(found, "none"),
                    shown(expected)
                )
            }
            Self::Child { joint, expected, found } => write!(
                f,
                "{}: its bone runs to {}, the limits were learned with {}",
                shown(joint),
                or_none(found, "an end site"),
                or_none(expected, "an end site")
            ),
            Self::TwistAxis { joint, expected, found: Some(found) } => write!(
                f,
                "{}: its bone points along {:.3?}, the limits were learned along {:.3?} ({:.1}° apart, at most {TWIST_AXIS_TOLERANCE_DEG}°)",
                shown(joint),
                found.to_array(),
                expected.to_array(),
                found.angle_between(*expected).to_degrees()
            ),
            Self::TwistAxis { joint, expected, found: None } => write!(
                f,
                "{}: it has no bone (no child or end site) to twist about; the limits were learned along {:.3?}",
                shown(joint),
                expected.to_array()
            ),
        }
    }
}

impl JointSpec {
    /// The spec of joint `j` of `skeleton`: `None` for the root and for a joint without a
    /// twist axis, which no limit can be learned for.
    #[must_use]
    pub fn from_skeleton(skeleton: &Skeleton, j: usize) -> Option<Self> {
        let joint = skeleton.joints.get(j)?;
        let parent = skeleton.joints[joint.parent?].name.clone();
        let axis = skeleton.twist_axis(j)?;
        let child = skeleton.twist_child(j).map(|c| skeleton.joints[c].name.clone());
        Some(Self { name: joint.name.clone(), parent, child, frame: JointFrame::from_twist_axis(axis) })
    }

    /// The joint's name.
    #[must_use]
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The name of the joint's parent.
    #[must_use]
    pub fn parent(&self) -> &str {
        &self.parent
    }

    /// The name of the child whose rest offset gives the twist axis (`None`: an end site).
    #[must_use]
    pub fn child(&self) -> Option<&str> {
        self.child.as_deref()
    }

    /// The frame the joint's rotations are decomposed in (its +y is the twist axis).
    #[must_use]
    pub fn frame(&self) -> JointFrame {
        self.frame
    }

    /// The index of the joint of `skeleton` these limits apply to: the joint of the same name,
    /// with a parent and a twist child of the same names, whose twist axis is within
    /// [`TWIST_AXIS_TOLERANCE_DEG`] of the one the limits were learned with.
    ///
    /// # Errors
    /// The first [`Mismatch`] found, in the order of the rules above.
    pub fn find(&self, skeleton: &Skeleton) -> Result<usize, Mismatch> {
        let joint = || self.name.clone();
        let j = skeleton.index_of(&self.name).ok_or_else(|| Mismatch::MissingJoint { joint: joint() })?;
        let parent = skeleton.joints[j].parent.map(|p| skeleton.joints[p].name.clone());
        if parent.as_deref() != Some(self.parent.as_str()) {
            return Err(Mismatch::Parent { joint: joint(), expected: self.parent.clone(), found: parent });
        }
        let child = skeleton.twist_child(j).map(|c| skeleton.joints[c].name.clone());
        if child != self.child {
            return Err(Mismatch::Child { joint: joint(), expected: self.child.clone(), found: child });
        }
        let expected = self.frame.twist_axis();
        let found = skeleton.twist_axis(j);
        match found {
            Some(axis) if axis.angle_between(expected).to_degrees() <= TWIST_AXIS_TOLERANCE_DEG => Ok(j),
            _ => Err(Mismatch::TwistAxis { joint: joint(), expected, found }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn h36m_limited_joints_are_table_1() {
        let s = Skeleton::h36m();
        assert_eq!(s.len(), 32);
        let names: Vec<&str> = s.limited_joints().iter().map(|&j| s.joints()[j].name.as_str()).collect();
        let mut expected = H36M_LIMITED_JOINTS.to_vec();
        expected.sort_by_key(|n| s.index_of(n));
        assert_eq!(names, expected);
    }

    #[test]
    fn twist_axes_follow_the_limbs() {
        let s = Skeleton::h36m();
        let axis = |n: &str| s.twist_axis(s.index_of(n).unwrap()).unwrap();
        assert_eq!(axis("RightUpLeg"), -Vec3::Y);
        assert_eq!(axis("LeftUpLeg"), -Vec3::Y);
        assert_eq!(axis("RightFoot"), Vec3::Z);
        for n in ["Spine", "Spine1", "Neck", "Head", "LeftShoulder", "LeftArm", "LeftHand", "RightArm", "RightHand"] {
            assert_eq!(axis(n), Vec3::Y, "{n}");
        }
        assert_eq!(s.twist_axis(5), None);
    }

    #[test]
    fn cmu_expmap_joints_have_names_and_their_degrees_of_freedom() {
        let s = Skeleton::cmu_expmap();
        let names: Vec<&str> = s.limited_joints().iter().map(|&j| s.joints()[j].name.as_str()).collect();
        assert_eq!(
            names,
            ["LeftUpLeg", "RightUpLeg", "LowerBack", "Spine", "Spine1", "Neck", "Neck1", "Head", "LeftArm", "RightArm"]
        );
        // The thorax's children (neck and clavicles) are of zero length: its twist axis runs to
        // the upper neck, past the lower neck at the same point.
        let spine1 = s.index_of("Spine1").unwrap();
        assert_eq!(s.twist_child(spine1), s.index_of("Neck1"));
        assert!(s.twist_axis(spine1).unwrap().y > 0.99);
    }

    #[test]
    fn rest_pose_bone_lengths_equal_offsets() {
        let s = Skeleton::h36m();
        let p = s.forward_kinematics(Vec3::ZERO, &vec![Quat::from_rotation_x(0.3); s.len()]);
        for (j, joint) in s.joints().iter().enumerate().skip(1) {
            let len = (p[j] - p[joint.parent.unwrap()]).length();
            assert!((len - joint.offset.length()).abs() < 1e-2, "{}", joint.name);
        }
    }

    #[test]
    fn rejects_bad_hierarchies() {
        let j = |parent| Joint { name: "a".into(), parent, offset: Vec3::ZERO, dof: 3, end_site: None };
        assert_eq!(Skeleton::new(vec![]), Err(SkeletonError::Empty));
        assert_eq!(Skeleton::new(vec![j(Some(0))]), Err(SkeletonError::RootHasParent { joint: "a".into() }));
        assert_eq!(
            Skeleton::new(vec![j(None), j(Some(1))]),
            Err(SkeletonError::ParentAfterChild { index: 1, joint: "a".into(), parent: 1 })
        );
        assert_eq!(
            Skeleton::new(vec![j(None), j(None)]),
            Err(SkeletonError::SecondRoot { index: 1, joint: "a".into() })
        );
        let mut nan = j(Some(0));
        nan.end_site = Some(Vec3::NAN);
        assert_eq!(
            Skeleton::new(vec![j(None), nan]),
            Err(SkeletonError::NonFiniteOffset { index: 1, joint: "a".into() })
        );
        assert!(Skeleton::new(vec![j(None), j(Some(0))]).is_ok());
    }

    #[test]
    fn joint_specs_name_parent_and_twist_child() {
        let s = Skeleton::h36m();
        let spec = |n: &str| JointSpec::from_skeleton(&s, s.index_of(n).unwrap()).unwrap();
        let head = spec("Head");
        assert_eq!((head.name(), head.parent(), head.child()), ("Head", "Neck", Some("Site")));
        assert_eq!(spec("RightUpLeg").frame().twist_axis(), -Vec3::Y);
        assert_eq!(spec("Spine1").child(), Some("Neck"), "the first child with a non-zero offset");
        assert!(JointSpec::from_skeleton(&s, 0).is_none(), "the root has no parent");
        assert!(JointSpec::from_skeleton(&s, 5).is_none(), "a Site has no twist axis");
        for &j in &s.limited_joints() {
            assert_eq!(JointSpec::from_skeleton(&s, j).unwrap().find(&s), Ok(j));
        }
    }
}
