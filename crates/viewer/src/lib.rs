//! # viewer
//!
//! The interactive validator of the paper (§4.2, §5, Fig. 8): a Human3.6M stick figure whose
//! limited joints turn green (valid) or red (invalid) as their swing-twist sliders move, judged
//! by the learned discriminators or the look-up maps (Eq. 6); pictures of a joint's rotation
//! space; random poses; and a mocap player that lists the frames with invalid joints.
//!
//! State ([`state`]) is kept apart from drawing ([`ui`], [`figure`]); the camera
//! ([`camera`]), the judging ([`judge`]), playback ([`playback`]) and the joint-space images
//! ([`joint_space`]) are pure and unit-tested; [`app::ViewerApp`] composes them.

pub mod app;
pub mod camera;
pub mod cli;
pub mod figure;
pub mod joint_space;
pub mod judge;
pub mod playback;
pub mod state;
pub mod ui;

pub use app::ViewerApp;
pub use state::{AppState, StartOptions};

/// `n` and `noun`, plural unless `n` is 1: "1 run", "2 runs".
#[must_use]
pub fn counted(n: usize, noun: &str) -> String {
    if n == 1 { format!("1 {noun}") } else { format!("{n} {noun}s") }
}
