//! Kinematic skeletons: joints with names, parents and rest offsets; forward kinematics.
//!
//! Conventions: y is up; a joint's rest offset is its position relative to its parent, in the
//! parent's local frame and the data's length unit (millimetres for Human3.6M). Local rotations
//! are column-vector rotations (DESIGN.md §3): a joint's global rotation is
//! `R_global = R_global(parent) * R_local`, and its position is
//! `p = p(parent) + R_global(parent) * offset`.

use crate::swing_twist::JointFrame;
use glam::{Quat, Vec3};

/// One joint of a [`Skeleton`].
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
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

/// A tree of joints, parents before children.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Skeleton {
    joints: Vec<Joint>,
}

/// Why joints cannot form a skeleton.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SkeletonError(pub String);

impl std::fmt::Display for SkeletonError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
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

/// Human3.6M names, parents and rest offsets (mm), from `data/h36m/skeleton.json`.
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
const H36M_ONE_DOF: [&str; 6] =
    ["RightLeg", "RightToeBase", "LeftLeg", "LeftToeBase", "LeftForeArm", "RightForeArm"];

/// CMU exp-map (38 joints) parents and rest offsets, from `data/cmu/expmap/skeleton.json`.
/// The source gives no names; joints are called `joint00` … `joint37`.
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
    /// Builds a skeleton, checking that every parent precedes its child.
    ///
    /// # Errors
    /// [`SkeletonError`] if there is no joint, the first joint has a parent, or a parent index
    /// does not precede its child.
    pub fn new(joints: Vec<Joint>) -> Result<Self, SkeletonError> {
        if joints.is_empty() {
            return Err(SkeletonError("a skeleton needs at least one joint".into()));
        }
        for (i, j) in joints.iter().enumerate() {
            match j.parent {
                None if i != 0 => {
                    return Err(SkeletonError(format!("joint {i} '{}' has no parent but is not the root", j.name)));
                }
                Some(_) if i == 0 => {
                    return Err(SkeletonError(format!("root joint '{}' has a parent", j.name)));
                }
                Some(p) if p >= i => {
                    return Err(SkeletonError(format!(
                        "joint {i} '{}' has parent {p}, which does not precede it",
                        j.name
                    )));
                }
                _ => {}
            }
            if !j.offset.is_finite() {
                return Err(SkeletonError(format!("joint {i} '{}' has a non-finite offset", j.name)));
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

    /// The CMU 38-joint skeleton of the exp-map files in `data/cmu/expmap` (all joints 3-DoF).
    #[must_use]
    pub fn cmu_expmap() -> Self {
        let joints = CMU_EXPMAP
            .iter()
            .enumerate()
            .map(|(i, &(parent, o))| Joint {
                name: format!("joint{i:02}"),
                parent: usize::try_from(parent).ok(),
                offset: Vec3::from_array(o),
                dof: 3,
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

    /// Joint `j`'s twist axis: the direction of its first child's non-zero rest offset (else
    /// of its end site), in `j`'s local frame (DESIGN.md §3). `None` for a joint with neither.
    #[must_use]
    pub fn twist_axis(&self, j: usize) -> Option<Vec3> {
        self.children(j)
            .find_map(|c| self.joints[c].offset.try_normalize())
            .or_else(|| self.joints[j].end_site.and_then(Vec3::try_normalize))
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
        (1..self.len())
            .filter(|&j| self.joints[j].dof == 3 && self.twist_axis(j).is_some())
            .collect()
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
        assert!(Skeleton::new(vec![]).is_err());
        assert!(Skeleton::new(vec![j(Some(0))]).is_err());
        assert!(Skeleton::new(vec![j(None), j(Some(1))]).is_err());
        assert!(Skeleton::new(vec![j(None), j(None)]).is_err());
        assert!(Skeleton::new(vec![j(None), j(Some(0))]).is_ok());
    }
}
