//! # joint-limits
//!
//! Learned 3D human joint limits after Murthy, Butt et al., "Learning 3D joint constraints
//! from vision-based motion capture datasets" (IPSJ TCVA 11:5, 2019).
//!
//! Data flows one way: [`readers`] → local rotations → [`swing_twist`] maps `(s1, s2, tau)`
//! → [`lookup_map`] (Eqs. 3–6) → [`sampling`] of labelled data (§4.1–4.2) →
//! [`discriminator`]s. Angles are radians inside the library; quaternions are Hamilton, as in
//! glam (`q1 * q2` applies `q2` first).

pub mod discriminator;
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
