//! Enforces a set of limits on every frame of a motion, as an engine's animation step would:
//! load the limits, bind them to the skeleton once, then per frame project every limited joint
//! onto its limits and write the corrected local rotations back.
//!
//! ```sh
//! cargo run --release -p joint-limits --example engine_step -- assets/h36m/paper ../shared/data/h36m/S8/walking_1.txt.gz
//! ```
//!
//! Prints, per joint, how many frames it moved in and its largest correction, and for the
//! whole motion the frames with a correction, the largest correction and the time per frame.
//! Exits non-zero with the error (which names the file) if the limits or the motion cannot be
//! read or do not fit each other.

use joint_limits::{Judge, LimitSet, Motion, PoseProjection};
use std::process::ExitCode;
use std::time::Instant;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (limits, motion) = match args.as_slice() {
        [motion] => ("assets/h36m/paper", motion.as_str()),
        [limits, motion] => (limits.as_str(), motion.as_str()),
        _ => {
            eprintln!("usage: engine_step [LIMITS_DIR] MOTION_FILE   (LIMITS_DIR defaults to assets/h36m/paper)");
            return ExitCode::FAILURE;
        }
    };
    match run(limits, motion) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("engine_step: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(limits: &str, motion: &str) -> Result<(), Box<dyn std::error::Error>> {
    // Once: the limits, bound to the skeleton they enforce (here, the motion file's).
    let set = LimitSet::load(limits)?;
    let motion = Motion::read(motion.as_ref(), None)?;
    let bound = set.bind(&motion.skeleton)?;

    // Per frame: project every limited joint's local rotation (the discriminator judges; the
    // map where a joint has none) and take the corrected pose. The projection reuses its
    // buffers, so a step allocates nothing.
    let mut out = PoseProjection::default();
    let mut pose = Vec::new();
    let (mut moved_frames, mut largest) = (0usize, (0.0f32, 0usize, 0usize));
    let mut per_joint = vec![(0usize, 0.0f32); motion.skeleton.len()];
    let start = Instant::now();
    for (f, frame) in motion.frames.iter().enumerate() {
        bound.project_into(&frame.rotations, Judge::Discriminator, &mut out);
        pose.clear();
        pose.extend_from_slice(out.rotations());
        let mut any = false;
        for j in out.moved() {
            any = true;
            let entry = &mut per_joint[j.joint];
            entry.0 += 1;
            entry.1 = entry.1.max(j.angle());
            if j.angle() > largest.0 {
                largest = (j.angle(), f, j.joint);
            }
        }
        moved_frames += usize::from(any);
    }
    let elapsed = start.elapsed();

    let frames = motion.frames.len().max(1);
    println!("{} frames projected onto {} ({} joints)", motion.frames.len(), set.source(), bound.len());
    for joint in bound.joints() {
        let (n, max) = per_joint[joint.index()];
        println!(
            "{:<14} moved in {n:>6} frames ({:>5.2} %), largest correction {:>6.2}°",
            joint.name(),
            100.0 * n as f64 / frames as f64,
            max.to_degrees()
        );
    }
    println!(
        "{moved_frames} of {} frames corrected; largest correction {:.2}° ({} in frame {}); {:.1} µs per frame",
        motion.frames.len(),
        largest.0.to_degrees(),
        motion.skeleton.joints()[largest.2].name,
        largest.1,
        elapsed.as_secs_f64() * 1e6 / frames as f64
    );
    Ok(())
}
