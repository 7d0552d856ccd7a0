//! # joint-limits
//!
//! Learned 3D human joint limits after Murthy, Butt et al., "Learning 3D joint constraints
//! from vision-based motion capture datasets" (IPSJ TCVA 11:5, 2019).
//!
//! Data flows one way: [`readers`] → local rotations → [`swing_twist`] maps `(s1, s2, tau)`
//! → look-up maps → synthetic samples → discriminators. Angles are radians inside the library;
//! quaternions are Hamilton, as in glam (`q1 * q2` applies `q2` first).

pub mod readers;
pub mod skeleton;
pub mod swing_twist;

pub use readers::{Format, Frame, Motion, MotionReader, ReadError};
pub use skeleton::{Joint, Skeleton, H36M_LIMITED_JOINTS};
pub use swing_twist::{Composition, DecomposeError, JointFrame, SwingTwist};
