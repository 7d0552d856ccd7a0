//! Motion playback: a loaded mocap file, the current frame and clock, and the per-frame
//! verdicts computed once on load, so the list of anomalous frames costs nothing to show.

use crate::judge::{Binding, Judge, Verdict};
use joint_limits::Motion;
use joint_limits::limit_set::LimitSet;
use std::path::PathBuf;

/// The most joints whose per-frame verdicts are kept (one bit each).
pub const MAX_JUDGED: usize = 64;

/// Per-frame verdicts of the judged joints of a motion, as bit masks.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct FrameVerdicts {
    /// Skeleton indices of the judged joints; bit `k` of a mask is `joints[k]`.
    pub joints: Vec<usize>,
    /// Per frame, the joints invalid by the look-up map.
    pub map_invalid: Vec<u64>,
    /// Per frame, the joints invalid by the discriminator (the map where a joint has none).
    pub net_invalid: Vec<u64>,
}

impl FrameVerdicts {
    /// Judges every frame of `motion` (whose skeleton `binding` was made for).
    #[must_use]
    pub fn compute(motion: &Motion, binding: &Binding, set: Option<&LimitSet>) -> Self {
        let joints: Vec<usize> =
            binding.joints.iter().copied().filter(|&j| binding.model(set, j).is_some()).take(MAX_JUDGED).collect();
        let mut map_invalid = Vec::with_capacity(motion.frames.len());
        let mut net_invalid = Vec::with_capacity(motion.frames.len());
        for frame in &motion.frames {
            let (mut map, mut net) = (0u64, 0u64);
            for (k, &j) in joints.iter().enumerate() {
                let model = binding.model(set, j).expect("judged joints have models");
                let v = frame.rotations.get(j).and_then(|&q| Verdict::of(model, q));
                // A rotation that cannot be decomposed (NaN in the file) is invalid for both.
                if !v.is_some_and(|v| v.map_valid) {
                    map |= 1 << k;
                }
                if !v.is_some_and(|v| v.is_valid(Judge::Discriminator)) {
                    net |= 1 << k;
                }
            }
            map_invalid.push(map);
            net_invalid.push(net);
        }
        Self { joints, map_invalid, net_invalid }
    }

    /// The mask of joints flagged in frame `f` under `judge` (invalid, or where the judges
    /// differ for [`Judge::Disagreement`]).
    #[must_use]
    pub fn flagged(&self, f: usize, judge: Judge) -> u64 {
        match judge {
            Judge::LookupMap => self.map_invalid[f],
            Judge::Discriminator => self.net_invalid[f],
            Judge::Disagreement => self.map_invalid[f] ^ self.net_invalid[f],
        }
    }

    /// Runs of consecutive frames with at least one flagged joint under `judge`.
    #[must_use]
    pub fn runs(&self, judge: Judge) -> Vec<Run> {
        let mut runs: Vec<Run> = Vec::new();
        for f in 0..self.map_invalid.len() {
            let mask = self.flagged(f, judge);
            if mask == 0 {
                continue;
            }
            match runs.last_mut() {
                Some(r) if r.end + 1 == f => {
                    r.end = f;
                    r.joints |= mask;
                }
                _ => runs.push(Run { start: f, end: f, joints: mask }),
            }
        }
        runs
    }

    /// Frames with at least one flagged joint under `judge`.
    #[must_use]
    pub fn flagged_frames(&self, judge: Judge) -> usize {
        (0..self.map_invalid.len()).filter(|&f| self.flagged(f, judge) != 0).count()
    }

    /// The skeleton indices of the joints of a mask.
    pub fn joints_of(&self, mask: u64) -> impl Iterator<Item = usize> + '_ {
        self.joints.iter().enumerate().filter(move |(k, _)| mask & (1 << k) != 0).map(|(_, &j)| j)
    }
}

/// Consecutive frames `start..=end` with flagged joints (the union of them in `joints`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Run {
    /// First frame (0-based).
    pub start: usize,
    /// Last frame, inclusive.
    pub end: usize,
    /// Mask over [`FrameVerdicts::joints`].
    pub joints: u64,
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

    /// Advances the clock by `dt` seconds at the file's frame rate, looping at the end;
    /// returns whether the frame changed.
    pub fn advance(&mut self, dt: f32) -> bool {
        let rate_ok = self.motion.frame_rate.is_finite() && self.motion.frame_rate > 0.0;
        if !self.playing || self.len() < 2 || !rate_ok {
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
        let frame = Frame { root_position: glam::Vec3::ZERO, rotations: vec![glam::Quat::IDENTITY; s.len()] };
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
    fn runs_merge_consecutive_flagged_frames() {
        let v = FrameVerdicts {
            joints: vec![3, 7],
            map_invalid: vec![0, 1, 1, 0, 2, 0, 0],
            net_invalid: vec![0, 1, 2, 0, 2, 0, 1],
        };
        assert_eq!(
            v.runs(Judge::LookupMap),
            [Run { start: 1, end: 2, joints: 1 }, Run { start: 4, end: 4, joints: 2 }]
        );
        assert_eq!(v.runs(Judge::Discriminator).len(), 3);
        assert_eq!(
            v.runs(Judge::Disagreement),
            [Run { start: 2, end: 2, joints: 3 }, Run { start: 6, end: 6, joints: 1 }]
        );
        assert_eq!(v.flagged_frames(Judge::Discriminator), 4);
        assert_eq!(v.joints_of(3).collect::<Vec<_>>(), [3, 7]);
    }
}
