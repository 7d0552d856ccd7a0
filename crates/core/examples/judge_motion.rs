//! Judges every frame of a motion against a set of limits, as an engine or a pose estimator
//! would per frame: load the limits, bind them to the skeleton once, judge each pose.
//!
//! ```sh
//! cargo run --release -p joint-limits --example judge_motion -- assets/h36m/paper ../shared/data/h36m/S8/walking_1.txt.gz
//! ```
//!
//! Prints, per joint, the frames judged invalid, and the first invalid frame. Exits non-zero
//! with the error (which names the file) if the limits or the motion cannot be read or do not
//! fit each other.

use joint_limits::{LimitSet, Motion, PoseVerdict};
use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [limits, motion] = args.as_slice() else {
        eprintln!("usage: judge_motion LIMITS_DIR MOTION_FILE");
        return ExitCode::FAILURE;
    };
    match run(limits, motion) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("judge_motion: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(limits: &str, motion: &str) -> Result<(), Box<dyn std::error::Error>> {
    // Once: the limits, and the skeleton they judge (here, the motion file's).
    let set = LimitSet::load(limits)?;
    let motion = Motion::read(motion.as_ref(), None)?;
    let bound = set.bind(&motion.skeleton)?;

    // Per frame: `rotations[j]` is joint j's local rotation (relative to its parent, column
    // vectors, as glam's Quat); the verdict reuses its buffer, so judging allocates nothing.
    let mut verdict = PoseVerdict::default();
    let mut invalid = vec![0usize; motion.skeleton.len()];
    let mut first = None;
    for (f, frame) in motion.frames.iter().enumerate() {
        bound.judge_into(&frame.rotations, joint_limits::Judge::Discriminator, &mut verdict);
        for j in verdict.invalid() {
            invalid[j.joint] += 1;
            first.get_or_insert((f, j.joint, j.probability));
        }
    }

    println!("{} frames judged against {} ({} joints)", motion.frames.len(), set.source(), bound.len());
    for joint in bound.joints() {
        let n = invalid[joint.index()];
        println!("{:<14} {n:>6} invalid ({:.2} %)", joint.name(), 100.0 * n as f64 / motion.frames.len().max(1) as f64);
    }
    if let Some((f, j, p)) = first {
        let p = p.map_or_else(|| "map".to_owned(), |p| format!("p = {p:.3}"));
        println!("first invalid: frame {f}, {} ({p})", motion.skeleton.joints()[j].name);
    }
    Ok(())
}
