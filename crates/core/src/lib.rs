//! # joint-limits
//!
//! Learned 3D human joint limits after Murthy, Butt et al., "Learning 3D joint constraints
//! from vision-based motion capture datasets" (IPSJ TCVA 11:5, 2019).
//!
//! Data flows one way: [`readers`] → local rotations → [`swing_twist`] maps `(s1, s2, tau)`
//! → [`lookup_map`] (Eqs. 3–6) → [`sampling`] of labelled data (§4.1–4.2) →
//! [`discriminator`]s. Angles are radians inside the library; quaternions are Hamilton, as in
//! glam (`q1 * q2` applies `q2` first).
//!
//! ```
//! use joint_limits::{Composition, Grid, LookupMapBuilder, Skeleton, SwingTwist};
//! use glam::Quat;
//!
//! // Per joint: decompose each frame's local rotation in the joint's frame (twist about the
//! // child bone) and bin it (Eqs. 1–5); here a few made-up frames of RightUpLeg.
//! let skeleton = Skeleton::h36m();
//! let hip = skeleton.index_of("RightUpLeg").unwrap();
//! let frame = skeleton.joint_frame(hip);
//! let mut builder = LookupMapBuilder::new(Grid::default());
//! for i in 0..100 {
//!     let q = Quat::from_rotation_x(-0.01 * i as f32) * Quat::from_rotation_y(0.005 * i as f32);
//!     builder.add(SwingTwist::from_quat_in_frame(q, frame, Composition::Intrinsic).unwrap());
//! }
//! let map = builder.build();
//! // Eq. (6): a rotation seen in the data is valid; a leg swung 150° forward is not.
//! let seen = SwingTwist::from_quat_in_frame(Quat::from_rotation_x(-0.5), frame, Composition::Intrinsic).unwrap();
//! let wild = SwingTwist::from_quat_in_frame(Quat::from_rotation_x(-2.6), frame, Composition::Intrinsic).unwrap();
//! assert!(map.is_occupied(seen.s1, seen.s2));
//! assert!(!map.is_valid(wild));
//! ```
//!
//! Shipped limits load with [`limit_set::LimitSet::load`] (a folder of `.jlim` files, one
//! [`JointModel`] per joint) and answer [`JointModel::is_valid`] for a local rotation.

pub mod discriminator;
pub mod fast_math;
pub mod limit_set;
pub mod limits;
pub mod lookup_map;
pub mod model_file;
pub mod readers;
pub mod robust;
pub mod sampling;
pub mod skeleton;
pub mod swing_twist;

pub use discriminator::{Activation, Discriminator, DiscriminatorError, DiscriminatorWeights};
pub use limits::{JointModel, LimitsMode, Metrics, Provenance};
pub use lookup_map::{Grid, LookupMap, LookupMapBuilder, Smoothing};
pub use robust::RobustParams;
pub use readers::{Format, Frame, Motion, MotionReader, ReadError};
pub use skeleton::{H36M_LIMITED_JOINTS, Joint, Skeleton};
pub use swing_twist::{Composition, DecomposeError, JointFrame, SwingTwist};
