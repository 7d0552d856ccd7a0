//! # viewer
//!
//! The interactive validator of the paper (§4.2, §5, Fig. 8): a stick figure (Human3.6M's, or
//! the skeleton of the limits or of the motion) whose limited joints turn green (valid) or red
//! (invalid) as their swing-twist sliders move, judged by the learned discriminators or the
//! look-up maps (Eq. 6); pictures of a joint's rotation space; random poses; and a mocap player
//! that lists the frames with invalid joints.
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

/// Writes a line to stderr as `eprintln!` does, ignoring a failed write (a closed or full
/// stderr) where `eprintln!` would panic: the viewer's log lines are not worth a crash.
pub fn log(line: std::fmt::Arguments<'_>) {
    use std::io::Write as _;
    let _ = writeln!(std::io::stderr().lock(), "{line}");
}
