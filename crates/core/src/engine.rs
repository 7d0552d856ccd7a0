//! Limits bound to a skeleton as an engine holds it: bones along any axes, Y- or Z-up, a T-pose
//! or an A-pose at rest.
//!
//! # What "local" means
//! An engine joint's *local rotation* `e_j` is, as everywhere in this crate, the column-vector
//! rotation of the joint's frame relative to its parent's: the joint's global orientation is
//! `G_j = G_parent · e_j`, and a child's offset is in its parent's frame. The engine's *rest
//! pose* gives each joint a rest local rotation `r_j` (not necessarily the identity) and offset;
//! its rest globals are `B_j = B_parent · r_j`. Left-handed engines (Unity, Unreal) must mirror
//! their data into a right-handed frame first: negating one axis, z say, turns positions
//! `(x, y, z)` into `(x, y, −z)` and quaternions `(x, y, z, w)` into `(−x, −y, z, w)`.
//!
//! # The conversion
//! Limits are learned on a reference skeleton (Human3.6M's: y up, facing +z, the character's
//! left along +x, every rest rotation the identity). Let `W` be the rotation taking the
//! reference's world axes to the engine's (the identity for a y-up engine facing +z; a quarter
//! turn about x, `y → z`, for z-up), and let each body carry a fixed rotation `X_j` from the
//! reference's frame of joint `j` to the engine's: `G^E_j = W·G^L_j·X_j` for the same physical
//! pose. Then
//!
//! `e_j = (G^E_p)⁻¹·G^E_j = X_p⁻¹·(G^L_p)⁻¹·W⁻¹·W·G^L_j·X_j = X_p⁻¹·q_j·X_j`, so
//! `q_j = X_p·e_j·X_j⁻¹`:
//!
//! the parent's frame difference on the left, the joint's own on the right.
//!
//! `X_j` comes from the rest poses. The engine's rest pose is taken to be the reference's
//! rest pose moved by swings only (a T-pose and an A-pose differ so): in the reference's
//! terms each joint's rest local rotation is the shortest arc from its reference bone direction
//! (the twist axis) to where the engine's bone points at rest, expressed in the parent's
//! reference frame (to rounding at every angle: a bone a hair off the reference's is not
//! taken for it; for one exactly opposite, a half turn about an axis across the bone); the
//! root is posed as the reference's (upright, facing the way `W` maps +z to). Forward
//! kinematics of these gives the reference's rest globals `G^L_j` of the engine's rest pose,
//! and `X_j = (W·G^L_j)⁻¹·B_j`. A rest pose that twists a bone relative to
//! the reference's would read as that twist added to every frame.
//!
//! # Which way the swing axes point
//! The limits decompose `q_j` in their joint frame: `s1` swings about its x axis, `s2` about its
//! z axis, `τ` twists about its y axis (the bone). [`EngineBinding::joint_axes`] gives those
//! three axes in the engine parent's frame, where `e_j` acts: the y axis is where the bone
//! points when the limits see no rotation (`e_j = X_p⁻¹·X_j`).

use crate::binding::{BindError, BoundLimits, Judge, PoseVerdict};
use crate::limit_set::LimitSet;
use crate::projection::PoseProjection;
use crate::retarget::KnownSkeleton;
use crate::skeleton::Skeleton;
use crate::swing_twist::{measured, normalized, unit_direction};
use glam::{Quat, Vec3};
use std::fmt;

/// One joint of an engine's skeleton as the engine holds it.
#[derive(Clone, Debug, PartialEq)]
pub struct EngineJoint {
    /// The joint's name: the reference skeleton's name for the joints the limits need.
    pub name: String,
    /// Index of the parent joint; `None` for the root.
    pub parent: Option<usize>,
    /// Rest offset from the parent, in the parent's local frame (any unit).
    pub offset: Vec3,
    /// Rest local rotation relative to the parent (column vectors; any length).
    pub rest: Quat,
    /// Where the bone ends for a joint without a child that gives it (a head, a hand), in the
    /// joint's own frame: needed where the reference takes the bone from an end site.
    pub end: Option<Vec3>,
}

/// An engine's skeleton: joints with rest local rotations, parents before children.
#[derive(Clone, Debug, PartialEq)]
pub struct EngineSkeleton {
    joints: Vec<EngineJoint>,
    /// Unit rest local rotations.
    rest: Vec<Quat>,
}

/// Why an engine skeleton cannot be bound to limits.
#[derive(Clone, Debug, PartialEq)]
pub enum EngineBindError {
    /// No joint at all.
    Empty,
    /// Joint `index` names a parent that does not precede it, or is a second root (`parent:
    /// None` after the first joint), or the first joint has a parent.
    Hierarchy {
        /// The joint's index.
        index: usize,
        /// Its name.
        joint: String,
    },
    /// A joint's offset, end or rest rotation is NaN, infinite or (for the rotation) zero.
    NotFinite {
        /// The joint's name.
        joint: String,
    },
    /// The engine has no joint of this name under the joint matched to its reference parent.
    MissingJoint {
        /// The reference joint's name.
        joint: String,
        /// Its parent's name.
        parent: String,
        /// The engine joint matched to that parent (the engine's first joint for the root).
        under: String,
    },
    /// The world rotation is NaN, infinite or zero.
    World(Quat),
    /// Nothing gives this joint's bone direction: no child of the reference's twist child's
    /// name with a non-zero offset, and no end.
    MissingBone {
        /// The joint's name.
        joint: String,
    },
    /// The limits do not fit the reference skeleton.
    Limits(BindError),
    /// The limits fit no built-in skeleton, so there is no rest pose to convert a motion's
    /// skeleton to ([`EngineBinding::from_motion_skeleton`]).
    NoReference,
}

impl fmt::Display for EngineBindError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Empty => f.write_str("the engine skeleton has no joint"),
            Self::Hierarchy { index, joint } => write!(
                f,
                "engine joint {index} '{joint}': the first joint must be the only root and every parent must precede its child"
            ),
            Self::NotFinite { joint } => {
                write!(f, "engine joint '{joint}': its offset, end or rest rotation is NaN, infinite or zero")
            }
            Self::MissingJoint { joint, parent, under } => write!(
                f,
                "the engine skeleton has no joint '{joint}' as a child of its joint '{under}' (matched to the reference's '{parent}'), which the limits need; joints the engine has between them, or above its first joint, are not skipped"
            ),
            Self::World(q) => write!(f, "the world rotation {q} is NaN, infinite or zero"),
            Self::MissingBone { joint } => write!(
                f,
                "engine joint '{joint}': no child or end gives its bone direction (the limits twist about it)"
            ),
            Self::Limits(e) => write!(f, "{e}"),
            Self::NoReference => {
                f.write_str("the limits fit no built-in skeleton (h36m, cmu-expmap), so no rest pose to convert to")
            }
        }
    }
}

/// Every message already holds the text of the error it wraps, so none is given as the
/// source: a caller printing the chain (`{:#}` in `anyhow`) shows each cause once.
impl std::error::Error for EngineBindError {}

impl EngineSkeleton {
    /// A skeleton of `joints`: the first the only root, parents before children, finite
    /// offsets, ends and non-zero rest rotations.
    ///
    /// # Errors
    /// [`EngineBindError::Empty`], [`EngineBindError::Hierarchy`] or
    /// [`EngineBindError::NotFinite`] naming the first joint at fault.
    pub fn new(joints: Vec<EngineJoint>) -> Result<Self, EngineBindError> {
        if joints.is_empty() {
            return Err(EngineBindError::Empty);
        }
        let mut rest = Vec::with_capacity(joints.len());
        for (index, j) in joints.iter().enumerate() {
            let ok = match j.parent {
                None => index == 0,
                Some(p) => index > 0 && p < index,
            };
            if !ok {
                return Err(EngineBindError::Hierarchy { index, joint: j.name.clone() });
            }
            let finite = j.offset.is_finite() && j.end.is_none_or(Vec3::is_finite);
            let Some(unit_rest) = normalized(j.rest).ok().filter(|_| finite) else {
                return Err(EngineBindError::NotFinite { joint: j.name.clone() });
            };
            rest.push(unit_rest);
        }
        Ok(Self { joints, rest })
    }

    /// The skeleton of joints given by their rest *global* orientations and positions in the
    /// engine's world: `names[j]`, `parents[j]`, `positions[j]`, `orientations[j]` (a joint's
    /// local rest rotation is `B_parent⁻¹·B_j`, its offset `B_parent⁻¹·(P_j − P_parent)`).
    ///
    /// # Errors
    /// As [`Self::new`]; the slices must have one entry per name.
    ///
    /// # Panics
    /// If the slices differ in length.
    pub fn from_globals(
        names: &[&str],
        parents: &[Option<usize>],
        positions: &[Vec3],
        orientations: &[Quat],
    ) -> Result<Self, EngineBindError> {
        assert!(
            parents.len() == names.len() && positions.len() == names.len() && orientations.len() == names.len(),
            "one parent, position and orientation per joint"
        );
        let joints = (0..names.len())
            .map(|j| {
                let (offset, rest) = match parents[j].filter(|&p| p < j) {
                    Some(p) => {
                        // A NaN or zero parent is refused by `new`, at the parent.
                        let inv = normalized(orientations[p]).unwrap_or(Quat::NAN).conjugate();
                        (inv * (positions[j] - positions[p]), inv * orientations[j])
                    }
                    None => (positions[j], orientations[j]),
                };
                EngineJoint { name: names[j].to_owned(), parent: parents[j], offset, rest, end: None }
            })
            .collect();
        Self::new(joints)
    }

    /// The skeleton of a motion file (a BVH hierarchy, an ASF), as an engine skeleton: every
    /// rest rotation the identity, the offsets as read, each end site as its joint's end.
    ///
    /// # Errors
    /// As [`Self::new`]: a skeleton read from a file always converts; one built by hand with a
    /// NaN offset does not.
    pub fn from_skeleton(skeleton: &Skeleton) -> Result<Self, EngineBindError> {
        let joints = skeleton
            .joints()
            .iter()
            .map(|j| EngineJoint {
                name: j.name.clone(),
                parent: j.parent,
                offset: j.offset,
                rest: Quat::IDENTITY,
                end: j.end_site,
            })
            .collect();
        Self::new(joints)
    }

    /// The joints.
    #[must_use]
    pub fn joints(&self) -> &[EngineJoint] {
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

    /// The rest global orientations `B_j = B_parent·r_j`.
    #[must_use]
    pub fn rest_globals(&self) -> Vec<Quat> {
        let mut out: Vec<Quat> = Vec::with_capacity(self.len());
        for (j, joint) in self.joints.iter().enumerate() {
            let g = joint.parent.map_or(self.rest[j], |p| out[p] * self.rest[j]);
            out.push(g.normalize());
        }
        out
    }
}

/// One bound joint of an [`EngineBinding`]: its indices and frame differences.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Converted {
    /// The joint's index in the reference skeleton and in the engine's.
    reference: usize,
    engine: usize,
    /// `X_parent` and `X_j⁻¹`: `q = left·e·right`.
    left: Quat,
    right: Quat,
    /// The limits' joint frame alignment `a` of the joint (its +y is the bone).
    align: Quat,
}

impl Converted {
    /// `left·e·right`; an `e` so long that the product overflows (components past about
    /// 10³⁸) is scaled down first, as the limits' own judges do.
    #[inline]
    fn to_limits(self, e: Quat) -> Quat {
        let q = self.left * e * self.right;
        if q.is_finite() {
            return q;
        }
        measured(e).map_or(q, |(scaled, _)| self.left * scaled * self.right)
    }
}

/// Limits bound to an engine's skeleton through the reference skeleton they were learned on:
/// converts the engine's local rotations into the limits' (see the module docs) and judges and
/// projects poses given in the engine's terms.
#[derive(Clone, Debug, PartialEq)]
pub struct EngineBinding {
    bound: BoundLimits,
    joints: Vec<Converted>,
    engine_len: usize,
}

/// An engine pose projected onto the limits ([`EngineBinding::project_into`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EngineProjection {
    reference: Vec<Quat>,
    projection: PoseProjection,
    rotations: Vec<Quat>,
}

impl EngineProjection {
    /// The projected pose: one engine local rotation per engine joint (joints without limits,
    /// and joints that could not be projected, as given).
    #[must_use]
    pub fn rotations(&self) -> &[Quat] {
        &self.rotations
    }

    /// The projection in the limits' terms: joints by their reference-skeleton index.
    #[must_use]
    pub fn limits(&self) -> &PoseProjection {
        &self.projection
    }
}

impl EngineBinding {
    /// Binds `set` (learned on `reference`) to the engine skeleton `engine`, whose world axes
    /// are the reference's turned by `world` (see the module docs).
    ///
    /// Engine joints are matched to the reference's from the root down: the engine child of a
    /// matched joint that has a reference child's name. Every ancestor of a limited joint must
    /// be there, with its bone (the reference twist child's namesake, or its `end`); other
    /// engine joints are ignored.
    ///
    /// # Errors
    /// [`EngineBindError`] if the limits do not fit `reference`, or the engine lacks a joint
    /// or a bone the conversion needs.
    pub fn new(
        set: &LimitSet,
        reference: &Skeleton,
        engine: &EngineSkeleton,
        world: Quat,
    ) -> Result<Self, EngineBindError> {
        let bound = set.bind(reference).map_err(EngineBindError::Limits)?;
        let world = normalized(world).map_err(|_| EngineBindError::World(world))?;
        let refs = reference.joints();
        // Which reference joints the conversion needs: every bound joint and its ancestors.
        let mut needed = vec![false; refs.len()];
        for j in bound.joints() {
            let mut k = Some(j.index());
            while let Some(i) = k.filter(|&i| !needed[i]) {
                needed[i] = true;
                k = refs[i].parent;
            }
        }
        // Match reference joints to engine joints from the root down.
        let mut engine_of = vec![None; refs.len()];
        engine_of[0] = Some(0);
        for (k, joint) in refs.iter().enumerate().skip(1) {
            let Some(p) = joint.parent.and_then(|p| engine_of[p]) else { continue };
            engine_of[k] = engine
                .joints
                .iter()
                .enumerate()
                .find(|(_, e)| e.parent == Some(p) && e.name == joint.name)
                .map(|(i, _)| i);
            if engine_of[k].is_none() && needed[k] {
                let parent = joint.parent.unwrap_or(0);
                return Err(EngineBindError::MissingJoint {
                    joint: joint.name.clone(),
                    parent: refs[parent].name.clone(),
                    under: engine_of[parent].map_or_else(String::new, |e| engine.joints[e].name.clone()),
                });
            }
        }
        let rest_globals = engine.rest_globals();
        // The reference's rest globals of the engine's rest pose, joint by joint.
        let mut g_ref = vec![Quat::IDENTITY; refs.len()];
        for k in 0..refs.len() {
            if !needed[k] {
                continue;
            }
            let parent = refs[k].parent.map_or(Quat::IDENTITY, |p| g_ref[p]);
            let rest = match (reference.twist_axis(k), refs[k].parent) {
                (Some(d_ref), Some(_)) => {
                    let e = engine_of[k].expect("needed joints are matched");
                    let bone = engine_bone(reference, engine, &engine_of, k, e)?;
                    // Where the engine's bone points at rest, in the reference parent's frame.
                    let target = parent.conjugate() * (world.conjugate() * (rest_globals[e] * bone));
                    shortest_arc(d_ref, target.normalize())
                }
                // The root as the reference's; a joint without a bone adds no swing.
                _ => Quat::IDENTITY,
            };
            g_ref[k] = (parent * rest).normalize();
        }
        let x =
            |k: usize| (world * g_ref[k]).conjugate() * rest_globals[engine_of[k].expect("needed joints are matched")];
        let joints = bound
            .joints()
            .iter()
            .map(|j| {
                let k = j.index();
                let p = refs[k].parent.expect("a bound joint has a parent");
                Converted {
                    reference: k,
                    engine: engine_of[k].expect("needed joints are matched"),
                    left: x(p).normalize(),
                    right: x(k).normalize().conjugate(),
                    align: j.model().frame().align(),
                }
            })
            .collect();
        Ok(Self { bound, joints, engine_len: engine.len() })
    }

    /// Binds `set`, learned on a built-in skeleton, to a motion file's `skeleton` whose joints
    /// have the built-in one's names but whose bones point other ways at rest (another
    /// person's proportions, a T-pose for an A-pose): the motion's skeleton as an engine's
    /// ([`EngineSkeleton::from_skeleton`]), y up and facing +z as the built-in ones are. Each
    /// frame's local rotations are then converted as [`Self::to_limits_into`] does, and judged
    /// on the built-in skeleton. A skeleton the limits fit as it is ([`LimitSet::bind`]) needs
    /// no conversion. The motion must be y up like the built-in skeletons: a bone's roll is
    /// taken from the shortest arc to it, which for a z-up file would turn the bones about
    /// themselves.
    ///
    /// # Errors
    /// [`EngineBindError::NoReference`] if `set` fits no built-in skeleton; as [`Self::new`] if
    /// `skeleton` lacks a joint or bone the conversion needs.
    pub fn from_motion_skeleton(set: &LimitSet, skeleton: &Skeleton) -> Result<(KnownSkeleton, Self), EngineBindError> {
        let engine = EngineSkeleton::from_skeleton(skeleton)?;
        for &k in KnownSkeleton::ALL {
            match Self::new(set, &k.skeleton(), &engine, Quat::IDENTITY) {
                // Limits of another built-in skeleton: try the next.
                Err(EngineBindError::Limits(_)) => {}
                binding => return binding.map(|b| (k, b)),
            }
        }
        Err(EngineBindError::NoReference)
    }

    /// The limits, bound to the reference skeleton.
    #[must_use]
    pub fn limits(&self) -> &BoundLimits {
        &self.bound
    }

    /// Number of joints of the engine skeleton: the length of an engine pose.
    #[must_use]
    pub fn engine_len(&self) -> usize {
        self.engine_len
    }

    /// The engine index of reference joint `reference`, if it is bound.
    #[must_use]
    pub fn engine_index(&self, reference: usize) -> Option<usize> {
        self.joints.iter().find(|c| c.reference == reference).map(|c| c.engine)
    }

    /// Engine joint `engine`'s local rotation `e` in the limits' terms: `X_p·e·X_j⁻¹` (scaled by
    /// 2⁻⁶⁶ for an `e` so long that the product would overflow: the same rotation); `None` if
    /// the joint has no limits.
    #[must_use]
    pub fn to_limits(&self, engine: usize, e: Quat) -> Option<Quat> {
        self.joints.iter().find(|c| c.engine == engine).map(|c| c.to_limits(e))
    }

    /// The inverse of [`Self::to_limits`]: `X_p⁻¹·q·X_j`.
    #[must_use]
    pub fn to_engine(&self, engine: usize, q: Quat) -> Option<Quat> {
        self.joints.iter().find(|c| c.engine == engine).map(|c| c.left.conjugate() * q * c.right.conjugate())
    }

    /// The limits' joint-frame axes `[x, y, z]` of engine joint `engine`, in the engine
    /// parent's frame: `s1` swings about `x`, `s2` about `z`, `τ` twists about `y`, which is where
    /// the bone points when the limits see no rotation. `None` if the joint has no limits.
    #[must_use]
    pub fn joint_axes(&self, engine: usize) -> Option<[Vec3; 3]> {
        let c = self.joints.iter().find(|c| c.engine == engine)?;
        let to_parent = c.left.conjugate() * c.align;
        Some([Vec3::X, Vec3::Y, Vec3::Z].map(|v| to_parent * v))
    }

    /// The engine pose `engine_locals` (one local rotation per engine joint) in the limits'
    /// terms, into `out` (one rotation per reference joint; the identity where no limits are).
    ///
    /// # Panics
    /// If `engine_locals` does not hold one rotation per engine joint.
    pub fn to_limits_into(&self, engine_locals: &[Quat], out: &mut Vec<Quat>) {
        assert_eq!(
            engine_locals.len(),
            self.engine_len,
            "an engine pose of {} rotations for {} joints",
            engine_locals.len(),
            self.engine_len
        );
        out.clear();
        out.resize(self.bound.skeleton_len(), Quat::IDENTITY);
        for c in &self.joints {
            out[c.reference] = c.to_limits(engine_locals[c.engine]);
        }
    }

    /// Judges an engine pose by `judge` into `out` (joints by reference index), `scratch`
    /// holding the pose in the limits' terms: no allocation once both have held one pose.
    ///
    /// # Panics
    /// As [`Self::to_limits_into`].
    pub fn judge_into(&self, engine_locals: &[Quat], judge: Judge, scratch: &mut Vec<Quat>, out: &mut PoseVerdict) {
        self.to_limits_into(engine_locals, scratch);
        self.bound.judge_into(scratch, judge, out);
    }

    /// Projects an engine pose onto the limits by `judge` into `out`: its rotations are the
    /// engine's local rotations, projected where the limits moved them. No allocation once `out`
    /// has held a projection of this skeleton.
    ///
    /// # Panics
    /// As [`Self::to_limits_into`].
    pub fn project_into(&self, engine_locals: &[Quat], judge: Judge, out: &mut EngineProjection) {
        self.to_limits_into(engine_locals, &mut out.reference);
        self.bound.project_into(&out.reference, judge, &mut out.projection);
        out.rotations.clear();
        out.rotations.extend_from_slice(engine_locals);
        for (c, jp) in self.joints.iter().zip(out.projection.joints()) {
            if jp.moved() {
                let q = out.projection.rotations()[c.reference];
                let e = c.left.conjugate() * q * c.right.conjugate();
                // The engine's input hemisphere.
                out.rotations[c.engine] = if e.dot(engine_locals[c.engine]) < 0.0 { -e } else { e };
            }
        }
    }
}

/// The shortest-arc rotation taking the unit `from` to the unit `to`, to rounding at every
/// angle: its axis is `from × to` made square to `from`, its angle `atan2(|from × to|, from·to)`.
/// glam's `Quat::from_rotation_arc` takes directions within about 7·10⁻⁴ rad of `from` for
/// `from` itself, and gives the identity for about 1 % of exactly opposite pairs (those whose
/// dot rounds to just above −1) and some nearly opposite ones. Exactly opposite directions,
/// which have no one shortest arc, get a half turn about `from.any_orthonormal_vector()`.
fn shortest_arc(from: Vec3, to: Vec3) -> Quat {
    let c = from.cross(to);
    let axis = (c - from * from.dot(c)).try_normalize().unwrap_or_else(|| from.any_orthonormal_vector());
    Quat::from_axis_angle(axis, c.length().atan2(from.dot(to)))
}

/// The direction of reference joint `k`'s bone in engine joint `e`'s frame: the offset of the
/// engine child named as the reference's twist child, else (no such child, or one of zero
/// length) the engine joint's end.
fn engine_bone(
    reference: &Skeleton,
    engine: &EngineSkeleton,
    engine_of: &[Option<usize>],
    k: usize,
    e: usize,
) -> Result<Vec3, EngineBindError> {
    let missing = || EngineBindError::MissingBone { joint: engine.joints[e].name.clone() };
    let from_child = reference.twist_child(k).and_then(|c| {
        engine_of[c].or_else(|| {
            let name = &reference.joints()[c].name;
            engine.joints.iter().position(|j| j.parent == Some(e) && &j.name == name)
        })
    });
    // A child of zero length gives no direction: the end is taken then too.
    from_child
        .and_then(|c| unit_direction(engine.joints[c].offset))
        .or_else(|| engine.joints[e].end.and_then(unit_direction))
        .ok_or_else(missing)
}

#[cfg(test)]
mod tests;
