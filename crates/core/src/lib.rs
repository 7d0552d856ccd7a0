//! # joint-limits
//!
//! Learned 3D human joint limits after Murthy, Butt et al., "Learning 3D joint constraints
//! from vision-based motion capture datasets" (IPSJ TCVA 11:5, 2019): every joint rotation
//! becomes swing-twist exponential maps `(s1, s2, τ)` (§3.1, Eqs. 1–2); a per-joint look-up
//! map records the swings and twists real people make (§4.1, Eqs. 3–6); small MLP
//! discriminators learn the valid region from labelled samples (§4.2).
//!
//! ## Data flow
//! One way, and the modules follow it: readers ([`MotionReader`]) → local rotations
//! ([`Frame`]) → swing-twist maps ([`SwingTwist`], in each joint's [`JointFrame`]) → look-up
//! maps ([`LookupMapBuilder`], [`LookupMap`]; or calibrated limits, [`calibrate`], which
//! accept a chosen share of an unseen person's frames) → labelled samples ([`sampling`]) →
//! [`Discriminator`]s → a [`JointModel`] per joint, a [`LimitSet`] per skeleton and method →
//! [`BoundLimits`] (a set bound to a [`Skeleton`]) that judge whole poses ([`PoseVerdict`]).
//! A set's folder is written whole ([`SetWriter`]: every file, then a [`SetManifest`], then
//! one swap for the previous set), and [`LimitSet::load`] refuses a folder that does not match
//! its manifest.
//!
//! ## Conventions
//! The tests of each module prove the convention it states.
//! - Quaternions are Hamilton, as in glam: `q1 * q2` applies `q2` first; vectors are
//!   columns; y is up.
//! - A joint's *local* rotation is its column-vector rotation relative to its parent; a
//!   joint's global rotation is `R_parent * R_local`; at rest every local rotation is the
//!   identity and offsets are in the parent's frame ([`Skeleton`]).
//! - Angles are radians inside the library; degrees appear only in names that say so
//!   ([`SwingTwist::from_degrees`], [`Grid::bin_deg`]).
//! - A joint's rotation is decomposed in its [`JointFrame`], whose +y is the joint's twist
//!   axis: the direction of its child's rest offset. With `a` the shortest-arc rotation from +y
//!   to that axis (π about z for −y), `q' = a⁻¹ * q * a`.
//! - The decomposition is [`Composition::Intrinsic`], `q' = q_swing * q_twist`: the twist
//!   about the bone in its own frame, so the swing alone places the bone, as the paper's text
//!   says. Eq. (1) read literally in glam's convention is [`Composition::PaperLiteral`],
//!   `q' = q_twist * q_swing`; the two are linked by `literal(Q⁻¹) = −intrinsic(Q)`.
//! - Exponential maps (Eq. 2): `τ ∈ [−π, π]` about +y; `(s1, 0, s2)` is the swing's rotation
//!   vector, `|(s1, s2)| ∈ [0, π]`. `q` and `−q` are one rotation. Zero swing gives
//!   `s1 = s2 = 0`; a swing of π leaves the twist undefined and gives `τ = 0`.
//! - A quaternion given to the library may have any finite length from 10⁻¹⁰ up: it names
//!   the rotation of its unit quaternion. A shorter one names none
//!   ([`DecomposeError::ZeroLength`]), as a NaN or infinite one does.
//! - Human3.6M exp-map files hold row-vector rotations: the local rotation of a column `r` is
//!   `exp(−r)` (the right hand then lies on RightUpLeg's side). BVH `Zrotation Yrotation
//!   Xrotation` means `R = Rz·Ry·Rx`, in degrees.
//!
//! ## Features
//! - `readers` (default): the mocap readers ([`MotionReader`]: Human3.6M and CMU exp-map
//!   text, plain or gzip, BVH, and CMU ASF/AMC) and [`MotionSamples`].
//! - `sampling` (default): the synthetic labelled samples of §4.1–4.2 ([`sampling`]), seeded
//!   with `rand_pcg`.
//! - `shipped` (off): the limits shipped with the repository, embedded in the binary
//!   (the `joint_limits::shipped` module). Each set carries the terms of its data: the `h36m` sets Human3.6M's
//!   (research, non-commercial), the `cmu` sets the CMU Graphics Lab Motion Capture Database's
//!   (free to use, also inside products; not to be resold; credit mocap.cs.cmu.edu).
//!
//! With `default-features = false` the crate is inference alone: load a [`LimitSet`], bind
//! it, judge poses. It depends on glam, re-exported as [`glam`] (version 0.34), so that
//! quaternions from a caller's own glam of that version are this crate's.
//!
//! ```
//! use joint_limits::glam::Quat;
//! use joint_limits::{Composition, Grid, JointSpec, LookupMapBuilder, Skeleton, SwingTwist};
//!
//! // Per joint: decompose each frame's local rotation in the joint's frame (twist about the
//! // child bone) and bin it (Eqs. 1–5); here a few made-up frames of RightUpLeg.
//! let skeleton = Skeleton::h36m();
//! let hip = skeleton.index_of("RightUpLeg").unwrap();
//! let frame = JointSpec::from_skeleton(&skeleton, hip).unwrap().frame();
//! let mut builder = LookupMapBuilder::new(Grid::PAPER);
//! for i in 0..100 {
//!     let q = Quat::from_rotation_x(-0.01 * i as f32) * Quat::from_rotation_y(0.005 * i as f32);
//!     builder.add(SwingTwist::from_quat_in_frame(q, frame, Composition::Intrinsic).unwrap());
//! }
//! let map = builder.build();
//! // Eq. (6): a rotation seen in the data is valid; a leg swung 150° forward is not.
//! let q = Quat::from_rotation_x(-0.5) * Quat::from_rotation_y(0.25);
//! let seen = SwingTwist::from_quat_in_frame(q, frame, Composition::Intrinsic).unwrap();
//! let wild = SwingTwist::from_quat_in_frame(Quat::from_rotation_x(-2.6), frame, Composition::Intrinsic).unwrap();
//! assert!(map.is_valid(seen));
//! assert!(!map.is_valid(wild));
//! ```

#![warn(missing_docs)]

pub use glam;

mod binding;
mod bins;
mod calibrated;
mod discriminator;
mod echo;
mod engine;
pub mod fast_math;
mod limit_set;
mod limits;
mod lookup_map;
mod manifest;
mod model_file;
mod named;
mod pose;
mod projection;
#[cfg(feature = "readers")]
mod readers;
mod retarget;
#[cfg(feature = "sampling")]
pub mod sampling;
mod set_writer;
#[cfg(feature = "shipped")]
pub mod shipped;
mod skeleton;
mod swing_twist;

#[cfg(feature = "readers")]
pub use binding::MotionSamples;
pub use binding::{BindError, BoundJoint, BoundLimits, Decomposition, JointVerdict, Judge, PoseVerdict, VerdictLog};
pub use bins::{Grid, GridError, RawBin};
/// The edge of a calibrated region's voxels along `s1`, `s2` and `tau`, degrees.
pub use calibrated::BIN_DEG as CALIBRATED_BIN_DEG;
pub use calibrated::{
    CalibratedParams, CalibratedRegion, Calibration, CalibrationError, CalibrationOptions, CandidateFigures,
    FoldFigures, LevelFigures, MAX_LEVELS, RegionDataError, SubjectCounts, VoxelCounts, calibrate, check_coverage,
    check_sigma, swing_cell_measure,
};
pub use discriminator::{
    Activation, Discriminator, DiscriminatorError, DiscriminatorWeights, MAX_DISCRIMINATOR_MAGNITUDE,
};
pub use echo::{ECHO_CHARS, Shown, counted, echo, nearest, shown, shown_path};
pub use engine::{EngineBindError, EngineBinding, EngineJoint, EngineProjection, EngineSkeleton};
pub use limit_set::{LimitSet, LimitSetError, LimitSource, MODEL_EXTENSION};
pub use limits::{JointModel, Metrics, Provenance};
pub use lookup_map::{LimitsMode, LookupMap, LookupMapBuilder, MapSource};
pub use manifest::{
    MANIFEST_FILE, MANIFEST_VERSION, MAX_MANIFEST_BYTES, ManifestEntry, ManifestError, ManifestErrorKind, SetManifest,
    SetProblem, is_model_name,
};
pub use model_file::{
    FORMAT_VERSION, MAX_LIST_ENTRIES, MAX_MODEL_BYTES, ModelFileError, ModelFileErrorKind, write_atomic,
};
pub use named::UnknownName;
pub use projection::{
    JointProjection, Outcome, PROJECTION_EDGE, PROJECTION_MIN_WIDTH, PROJECTION_RIM, PoseProjection, ProjectError,
    Projection, Score, angle_between_rotations,
};
#[cfg(feature = "readers")]
pub use readers::{
    AMC_FRAME_RATE, AmcReader, AngleUnit, AsfChannel, AsfJoint, AsfLimit, AsfLimitViolation, AsfSkeleton, AsfUnits,
    BvhReader, ExpmapReader, FileKind, Format, Frame, MAX_ASF_BYTES, MAX_CHANNELS, MAX_CHANNELS_PER_JOINT, MAX_FRAMES,
    MAX_JOINT_NAME_BYTES, MAX_JOINTS, MAX_LINE_BYTES, MAX_ROTATION_RAD, Motion, MotionFiles, MotionReader, ReadError,
    ReadErrorKind, SkipReason, Skipped, UnitsDoubt, find_asf, is_motion_file, motion_files,
};
pub use retarget::{H36M_MEAN_CLAVICLES, KnownSkeleton, Retarget, RetargetError, RetargetJoint, SHARED_JOINTS};
pub use set_writer::{AbandonedSets, SetWriteError, SetWriter, WrittenSet, abandon_pending_sets, write_set};
pub use skeleton::{
    H36M_LIMITED_JOINTS, Joint, JointSpec, Mismatch, Skeleton, SkeletonError, TWIST_AXIS_TOLERANCE_DEG,
};
pub use swing_twist::{Composition, DecomposeError, JointFrame, SwingTwist, swing_haar_area, swing_haar_density};
