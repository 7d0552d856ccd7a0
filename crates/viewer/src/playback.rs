//! Motion playback: a loaded mocap file, the current frame and clock, and the per-frame
//! verdicts computed once on load, so the list of anomalous frames costs nothing to show.

use crate::judge::Binding;
use joint_limits::{Judge, Motion, PoseVerdict, VerdictLog};
use std::path::PathBuf;

/// The per-frame verdicts of a motion's judged joints, computed once when it is opened.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FrameVerdicts {
    /// Skeleton indices of the judged joints; position `k` of the log is `joints[k]`.
    pub joints: Vec<usize>,
    /// One entry per frame.
    pub log: VerdictLog,
}

impl FrameVerdicts {
    /// Judges every frame of `motion` (whose skeleton `binding` was made for).
    #[must_use]
    pub fn compute(motion: &Motion, binding: &Binding) -> Self {
        let Some(bound) = &binding.bound else { return Self::default() };
        let mut log = VerdictLog::new(bound.len());
        let mut v = PoseVerdict::default();
        for frame in &motion.frames {
            bound.judge_into(&frame.rotations, Judge::Discriminator, &mut v);
            log.push(&v);
        }
        Self { joints: bound.joints().iter().map(|j| j.index()).collect(), log }
    }

    /// The skeleton joints flagged in frame `f`: those `judge` calls invalid, or, with
    /// `disagreement`, those where the map and the discriminator differ.
    #[must_use]
    pub fn flagged(&self, f: usize, judge: Judge, disagreement: bool) -> Vec<usize> {
        if self.log.is_empty() {
            return Vec::new();
        }
        let ks: Vec<usize> =
            if disagreement { self.log.disagreements(f).collect() } else { self.log.invalid(f, judge).collect() };
        ks.into_iter().map(|k| self.joints[k]).collect()
    }

    /// Runs of consecutive frames with at least one flagged joint.
    #[must_use]
    pub fn runs(&self, judge: Judge, disagreement: bool) -> Vec<Run> {
        let mut runs: Vec<Run> = Vec::new();
        for f in 0..self.log.len() {
            let flagged = self.flagged(f, judge, disagreement);
            if flagged.is_empty() {
                continue;
            }
            match runs.last_mut() {
                Some(r) if r.end + 1 == f => {
                    r.end = f;
                    for j in flagged {
                        if !r.joints.contains(&j) {
                            r.joints.push(j);
                        }
                    }
                }
                _ => runs.push(Run { start: f, end: f, joints: flagged }),
            }
        }
        runs
    }

    /// Frames with at least one flagged joint.
    #[must_use]
    pub fn flagged_frames(&self, judge: Judge, disagreement: bool) -> usize {
        (0..self.log.len()).filter(|&f| !self.flagged(f, judge, disagreement).is_empty()).count()
    }
}

/// Consecutive frames `start..=end` with flagged joints (the union of them in `joints`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Run {
    /// First frame (0-based).
    pub start: usize,
    /// Last frame, inclusive.
    pub end: usize,
    /// Skeleton indices of the joints flagged in the run, in the order first flagged.
    pub joints: Vec<usize>,
}

/// A motion being played.
#[derive(Clone, Debug, PartialEq)]
pub struct Playback {
    /// The file it came from.
    pub path: PathBuf,
    /// The motion.
    pub motion: Motion,
    /// The frame shown (0-based).
    pub frame: usize,
    /// Whether the clock runs.
    pub playing: bool,
    /// Seconds since the shown frame started.
    clock: f32,
    /// The per-frame verdicts.
    pub verdicts: FrameVerdicts,
}

impl Playback {
    /// Playback of `motion` from its first frame, paused.
    #[must_use]
    pub fn new(path: PathBuf, motion: Motion, verdicts: FrameVerdicts) -> Self {
        Self { path, motion, frame: 0, playing: false, clock: 0.0, verdicts }
    }

    /// Number of frames.
    #[must_use]
    pub fn len(&self) -> usize {
        self.motion.frames.len()
    }

    /// Whether the motion has no frame.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.motion.frames.is_empty()
    }

    /// Shows frame `f` (clamped to the motion).
    pub fn seek(&mut self, f: usize) {
        self.frame = f.min(self.len().saturating_sub(1));
        self.clock = 0.0;
    }

    /// Steps `by` frames forwards or backwards, wrapping around the ends.
    pub fn step(&mut self, by: isize) {
        let n = self.len() as isize;
        if n > 0 {
            self.seek((self.frame as isize + by).rem_euclid(n) as usize);
        }
    }

    /// Whether playing can move: the motion has two frames or more and a finite, positive
    /// frame rate.
    #[must_use]
    pub fn can_play(&self) -> bool {
        self.len() >= 2 && self.motion.frame_rate.is_finite() && self.motion.frame_rate > 0.0
    }

    /// Advances the clock by `dt` seconds at the file's frame rate, looping at the end;
    /// returns whether the frame changed.
    pub fn advance(&mut self, dt: f32) -> bool {
        if !self.playing || !self.can_play() {
            return false;
        }
        self.clock += dt.max(0.0);
        let period = 1.0 / self.motion.frame_rate;
        let frames = (self.clock / period).floor();
        if frames < 1.0 {
            return false;
        }
        self.clock -= frames * period;
        self.frame = (self.frame + frames as usize) % self.len();
        true
    }

    /// The time of the shown frame, seconds.
    #[must_use]
    pub fn time(&self) -> f32 {
        self.frame as f32 / self.motion.frame_rate
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use joint_limits::{Frame, Skeleton};

    fn motion(n: usize) -> Motion {
        let s = Skeleton::h36m();
        let frame = Frame {
            root_position: joint_limits::glam::Vec3::ZERO,
            rotations: vec![joint_limits::glam::Quat::IDENTITY; s.len()],
        };
        Motion { skeleton: s, frame_rate: 50.0, frames: vec![frame; n] }
    }

    #[test]
    fn advance_follows_the_frame_rate_and_loops() {
        let mut p = Playback::new(PathBuf::from("m.txt"), motion(10), FrameVerdicts::default());
        assert!(!p.advance(1.0), "paused");
        p.playing = true;
        assert!(!p.advance(0.015), "less than one 20 ms frame");
        assert!(p.advance(0.010));
        assert_eq!(p.frame, 1);
        assert!(p.advance(0.1));
        assert_eq!(p.frame, 6);
        assert!(p.advance(0.1));
        assert_eq!(p.frame, 1, "looped");
        p.step(-3);
        assert_eq!(p.frame, 8);
        p.seek(100);
        assert_eq!(p.frame, 9);
        assert!((p.time() - 0.18).abs() < 1e-6);
    }

    #[test]
    fn a_motion_plays_with_two_frames_or_more_at_a_positive_rate() {
        assert!(Playback::new(PathBuf::from("m.txt"), motion(2), FrameVerdicts::default()).can_play());
        let mut one = Playback::new(PathBuf::from("m.txt"), motion(1), FrameVerdicts::default());
        assert!(!one.can_play());
        one.playing = true;
        assert!(!one.advance(1.0));
        for rate in [0.0, -50.0, f32::NAN, f32::INFINITY] {
            let m = Motion { frame_rate: rate, ..motion(10) };
            assert!(!Playback::new(PathBuf::from("m.txt"), m, FrameVerdicts::default()).can_play(), "{rate}");
        }
    }

    #[test]
    fn runs_merge_consecutive_flagged_frames() {
        // Joints 3 and 7; per frame (map valid, network valid) of each.
        let frames = [
            [(true, true), (true, true)],
            [(false, false), (true, true)],
            [(false, true), (true, false)],
            [(true, true), (true, true)],
            [(true, true), (false, false)],
            [(true, true), (true, true)],
            [(true, false), (true, true)],
        ];
        let mut log = VerdictLog::new(2);
        for f in frames {
            let v = |joint: usize, (map_valid, net): (bool, bool)| joint_limits::JointVerdict {
                joint,
                st: None,
                map_valid,
                probability: Some(if net { 0.9 } else { 0.1 }),
            };
            log.push(&PoseVerdict::from_joints(vec![v(3, f[0]), v(7, f[1])]));
        }
        let v = FrameVerdicts { joints: vec![3, 7], log };
        let run = |start, end, joints: &[usize]| Run { start, end, joints: joints.to_vec() };
        assert_eq!(v.runs(Judge::Map, false), [run(1, 2, &[3]), run(4, 4, &[7])]);
        assert_eq!(v.runs(Judge::Discriminator, false).len(), 3);
        assert_eq!(v.runs(Judge::Discriminator, true), [run(2, 2, &[3, 7]), run(6, 6, &[3])]);
        assert_eq!(v.flagged_frames(Judge::Discriminator, false), 4);
        assert_eq!(v.flagged(2, Judge::Discriminator, false), [7]);
    }
}
