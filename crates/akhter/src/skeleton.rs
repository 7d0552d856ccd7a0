//! The release's 17-point, 16-bone skeleton.
//!
//! Points and bones are numbered as in the release (from 1). Sides are the subject's own, in
//! right-handed coordinates: points 3–5 and 10–13 are the subject's left. The release's readme
//! and the ports built on it label them "R-…" (the side as a viewer facing the subject sees
//! it); the testing set settles it: in the release's static pose and testing poses the toes
//! point along −x with y up, which puts points 3 and 10 on the subject's left (+z), and
//! mirroring the testing set drops the fraction of valid bones from about 98 % to about 40 %.

/// One of the 17 points of a pose, in the release's order (`Point::Pelvis as usize` is the
/// 0-based column of the point in a 3×17 pose).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum Point {
    /// 1: the root, on the lower back about a quarter of the way from the hips to the thorax.
    Pelvis,
    /// 2: the base of the neck (thorax), where both collar bones start.
    Thorax,
    /// 3: the left shoulder (glenohumeral) joint.
    LeftShoulder,
    /// 4: the left elbow.
    LeftElbow,
    /// 5: the left wrist.
    LeftWrist,
    /// 6: the right shoulder joint.
    RightShoulder,
    /// 7: the right elbow.
    RightElbow,
    /// 8: the right wrist.
    RightWrist,
    /// 9: the head (top).
    Head,
    /// 10: the left hip joint.
    LeftHip,
    /// 11: the left knee.
    LeftKnee,
    /// 12: the left ankle.
    LeftAnkle,
    /// 13: the left toes (ball of the foot).
    LeftToes,
    /// 14: the right hip joint.
    RightHip,
    /// 15: the right knee.
    RightKnee,
    /// 16: the right ankle.
    RightAnkle,
    /// 17: the right toes.
    RightToes,
}

impl Point {
    /// All points in the release's order.
    pub const ALL: [Self; 17] = [
        Self::Pelvis,
        Self::Thorax,
        Self::LeftShoulder,
        Self::LeftElbow,
        Self::LeftWrist,
        Self::RightShoulder,
        Self::RightElbow,
        Self::RightWrist,
        Self::Head,
        Self::LeftHip,
        Self::LeftKnee,
        Self::LeftAnkle,
        Self::LeftToes,
        Self::RightHip,
        Self::RightKnee,
        Self::RightAnkle,
        Self::RightToes,
    ];

    /// The point's number in the release (1–17).
    #[must_use]
    pub const fn number(self) -> usize {
        self as usize + 1
    }

    /// The point's name, e.g. "left elbow".
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Pelvis => "pelvis",
            Self::Thorax => "thorax",
            Self::LeftShoulder => "left shoulder",
            Self::LeftElbow => "left elbow",
            Self::LeftWrist => "left wrist",
            Self::RightShoulder => "right shoulder",
            Self::RightElbow => "right elbow",
            Self::RightWrist => "right wrist",
            Self::Head => "head",
            Self::LeftHip => "left hip",
            Self::LeftKnee => "left knee",
            Self::LeftAnkle => "left ankle",
            Self::LeftToes => "left toes",
            Self::RightHip => "right hip",
            Self::RightKnee => "right knee",
            Self::RightAnkle => "right ankle",
            Self::RightToes => "right toes",
        }
    }
}

/// How the method treats a bone.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BoneKind {
    /// Part of the rigid torso (spine, collar bones, pelvis halves): never judged.
    Torso,
    /// Attached to the torso: valid where its occupancy map is set, in the torso frame named.
    TorsoAttached(TorsoFrame),
    /// Conditioned on its parent bone's direction bin (separating plane and box).
    Conditioned(Bone),
}

/// The two frames the torso defines for the bones attached to it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TorsoFrame {
    /// Axes: `u` from the right to the left shoulder (point 6 to 3), `v` the spine downwards
    /// (thorax to pelvis, made orthogonal to `u`), `w = u × v` (backwards). For the upper
    /// arms and the head.
    Shoulders,
    /// As [`Self::Shoulders`] with `u` from the right to the left hip (point 14 to 10). For
    /// the thighs.
    Hips,
}

/// One of the 16 bones, in the release's order (`edges`).
///
/// The method's *bone vector* points from a bone's second point to its first (from the
/// child joint towards the parent joint: the release computes `S(:, edges(:,1)) −
/// S(:, edges(:,2))`), so an upper arm hanging down has a bone vector pointing up.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum Bone {
    /// 1: pelvis → thorax (torso).
    Spine,
    /// 2: thorax → left shoulder (torso).
    LeftCollarBone,
    /// 3: left shoulder → left elbow.
    LeftUpperArm,
    /// 4: left elbow → left wrist.
    LeftForearm,
    /// 5: thorax → right shoulder (torso).
    RightCollarBone,
    /// 6: right shoulder → right elbow.
    RightUpperArm,
    /// 7: right elbow → right wrist.
    RightForearm,
    /// 8: thorax → head.
    Head,
    /// 9: pelvis → left hip (torso).
    LeftPelvis,
    /// 10: left hip → left knee.
    LeftThigh,
    /// 11: left knee → left ankle.
    LeftShin,
    /// 12: left ankle → left toes.
    LeftFoot,
    /// 13: pelvis → right hip (torso).
    RightPelvis,
    /// 14: right hip → right knee.
    RightThigh,
    /// 15: right knee → right ankle.
    RightShin,
    /// 16: right ankle → right toes.
    RightFoot,
}

/// The release's `edges`: each bone's first and second point (1-based).
pub(crate) const EDGES: [[usize; 2]; 16] = [
    [1, 2],
    [2, 3],
    [3, 4],
    [4, 5],
    [2, 6],
    [6, 7],
    [7, 8],
    [2, 9],
    [1, 10],
    [10, 11],
    [11, 12],
    [12, 13],
    [1, 14],
    [14, 15],
    [15, 16],
    [16, 17],
];
/// The release's `chlds`: the 11 judged bones (1-based), in the order the method visits them.
pub(crate) const CHILDREN: [usize; 11] = [3, 4, 6, 7, 8, 10, 11, 12, 14, 15, 16];
/// The release's `prnts`: the parent bone of each judged bone.
pub(crate) const PARENTS: [usize; 11] = [2, 3, 5, 6, 2, 9, 10, 11, 13, 14, 15];

impl Bone {
    /// All bones in the release's order.
    pub const ALL: [Self; 16] = [
        Self::Spine,
        Self::LeftCollarBone,
        Self::LeftUpperArm,
        Self::LeftForearm,
        Self::RightCollarBone,
        Self::RightUpperArm,
        Self::RightForearm,
        Self::Head,
        Self::LeftPelvis,
        Self::LeftThigh,
        Self::LeftShin,
        Self::LeftFoot,
        Self::RightPelvis,
        Self::RightThigh,
        Self::RightShin,
        Self::RightFoot,
    ];

    /// The 11 bones the method judges, in the order it visits them (`chlds`).
    pub const JUDGED: [Self; 11] = [
        Self::LeftUpperArm,
        Self::LeftForearm,
        Self::RightUpperArm,
        Self::RightForearm,
        Self::Head,
        Self::LeftThigh,
        Self::LeftShin,
        Self::LeftFoot,
        Self::RightThigh,
        Self::RightShin,
        Self::RightFoot,
    ];

    /// The bone's number in the release (1–16).
    #[must_use]
    pub const fn number(self) -> usize {
        self as usize + 1
    }

    /// The bone with release number `n` (1–16).
    #[must_use]
    pub const fn from_number(n: usize) -> Option<Self> {
        if n >= 1 && n <= 16 { Some(Self::ALL[n - 1]) } else { None }
    }

    /// The bone's name, e.g. "left upper arm" (the subject's side).
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Spine => "spine",
            Self::LeftCollarBone => "left collar bone",
            Self::LeftUpperArm => "left upper arm",
            Self::LeftForearm => "left forearm",
            Self::RightCollarBone => "right collar bone",
            Self::RightUpperArm => "right upper arm",
            Self::RightForearm => "right forearm",
            Self::Head => "head",
            Self::LeftPelvis => "left pelvis",
            Self::LeftThigh => "left thigh",
            Self::LeftShin => "left shin",
            Self::LeftFoot => "left foot",
            Self::RightPelvis => "right pelvis",
            Self::RightThigh => "right thigh",
            Self::RightShin => "right shin",
            Self::RightFoot => "right foot",
        }
    }

    /// The label the release's readme and ports give the bone ("R-Uarm" for the subject's
    /// left upper arm: their sides are the viewer's).
    #[must_use]
    pub const fn release_label(self) -> &'static str {
        match self {
            Self::Spine => "back-bone",
            Self::LeftCollarBone => "R-shldr",
            Self::LeftUpperArm => "R-Uarm",
            Self::LeftForearm => "R-Larm",
            Self::RightCollarBone => "L-shldr",
            Self::RightUpperArm => "L-Uarm",
            Self::RightForearm => "L-Larm",
            Self::Head => "head",
            Self::LeftPelvis => "R-hip",
            Self::LeftThigh => "R-Uleg",
            Self::LeftShin => "R-Lleg",
            Self::LeftFoot => "R-feet",
            Self::RightPelvis => "L-hip",
            Self::RightThigh => "L-Uleg",
            Self::RightShin => "L-Lleg",
            Self::RightFoot => "L-feet",
        }
    }

    /// The bone's first and second point (its parent-side and child-side joint).
    #[must_use]
    pub const fn points(self) -> (Point, Point) {
        let [a, b] = EDGES[self as usize];
        (Point::ALL[a - 1], Point::ALL[b - 1])
    }

    /// The bone ending where this one starts (`None` for the three bones leaving the pelvis).
    /// For the judged bones this is the release's `prnts`, except for the head, which `prnts`
    /// pairs with the left collar bone; the method never reads that entry, the head being
    /// attached to the torso.
    #[must_use]
    pub const fn parent(self) -> Option<Self> {
        let start = EDGES[self as usize][0];
        let mut k = 0;
        while k < 16 {
            if EDGES[k][1] == start {
                return Some(Self::ALL[k]);
            }
            k += 1;
        }
        None
    }

    /// How the method treats the bone.
    #[must_use]
    pub const fn kind(self) -> BoneKind {
        match self {
            Self::Spine | Self::LeftCollarBone | Self::RightCollarBone | Self::LeftPelvis | Self::RightPelvis => {
                BoneKind::Torso
            }
            Self::LeftUpperArm | Self::RightUpperArm | Self::Head => BoneKind::TorsoAttached(TorsoFrame::Shoulders),
            Self::LeftThigh | Self::RightThigh => BoneKind::TorsoAttached(TorsoFrame::Hips),
            Self::LeftForearm => BoneKind::Conditioned(Self::LeftUpperArm),
            Self::RightForearm => BoneKind::Conditioned(Self::RightUpperArm),
            Self::LeftShin => BoneKind::Conditioned(Self::LeftThigh),
            Self::LeftFoot => BoneKind::Conditioned(Self::LeftShin),
            Self::RightShin => BoneKind::Conditioned(Self::RightThigh),
            Self::RightFoot => BoneKind::Conditioned(Self::RightShin),
        }
    }

    /// The bone's 0-based position in [`Self::JUDGED`] (the release's cell index minus one),
    /// `None` for a torso bone.
    #[must_use]
    pub const fn judged_index(self) -> Option<usize> {
        let mut i = 0;
        while i < 11 {
            if CHILDREN[i] == self.number() {
                return Some(i);
            }
            i += 1;
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parents_match_the_release_prnts() {
        for (i, bone) in Bone::JUDGED.iter().enumerate() {
            assert_eq!(bone.number(), CHILDREN[i]);
            let release = if *bone == Bone::Head { Bone::LeftCollarBone } else { bone.parent().unwrap() };
            assert_eq!(release.number(), PARENTS[i], "{}", bone.name());
            assert_eq!(bone.judged_index(), Some(i));
            if let BoneKind::Conditioned(p) = bone.kind() {
                assert_eq!(Some(p), bone.parent());
            }
        }
        assert_eq!(Bone::Spine.parent(), None);
        assert_eq!(Bone::RightPelvis.parent(), None);
        assert_eq!(Bone::Head.parent(), Some(Bone::Spine));
    }

    #[test]
    fn numbers_round_trip_and_points_follow_edges() {
        for (k, bone) in Bone::ALL.iter().enumerate() {
            assert_eq!(Bone::from_number(k + 1), Some(*bone));
            let (a, b) = bone.points();
            assert_eq!([a.number(), b.number()], EDGES[k]);
        }
        assert_eq!(Bone::from_number(0), None);
        assert_eq!(Bone::from_number(17), None);
        assert_eq!(Bone::LeftUpperArm.points(), (Point::LeftShoulder, Point::LeftElbow));
        assert_eq!(Bone::RightFoot.points(), (Point::RightAnkle, Point::RightToes));
    }
}
