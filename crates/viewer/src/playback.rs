//! Motion playback: a loaded mocap file, the current frame and clock, and the per-frame
//! verdicts computed once on load; the anomalous frames found in them are kept until the
//! verdicts or the judge change, so the list costs nothing to show.

use crate::judge::Binding;
use joint_limits::{Judge, Motion, PoseVerdict, Skeleton, VerdictLog};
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
        let joints = binding.judged().to_vec();
        if joints.is_empty() {
            return Self::default();
        }
        let mut log = VerdictLog::new(joints.len());
        let (mut v, mut scratch) = (PoseVerdict::default(), Vec::new());
        for frame in &motion.frames {
            binding.judge_into(&frame.rotations, &mut scratch, &mut v);
            log.push(&v);
        }
        Self { joints, log }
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

impl Run {
    /// The run as the anomaly list shows it: `frames 2–3: LeftArm, Head`.
    #[must_use]
    pub fn label(&self, skeleton: &Skeleton) -> String {
        let joints: Vec<&str> = self.joints.iter().map(|&j| skeleton.joints()[j].name.as_str()).collect();
        let frames = if self.start == self.end {
            format!("frame {}", self.start)
        } else {
            format!("frames {}–{}", self.start, self.end)
        };
        format!("{frames}: {}", joints.join(", "))
    }
}

/// The flagged frames of a motion under one judge, as the playback bar and the anomaly list
/// show them.
#[derive(Clone, Debug, PartialEq)]
pub struct Anomalies {
    /// The judge they were found by.
    pub judge: Judge,
    /// Whether they are the disagreements of the map and the discriminator.
    pub disagreement: bool,
    /// The runs of flagged frames ([`FrameVerdicts::runs`]).
    pub runs: Vec<Run>,
    /// Each run's [`Run::label`].
    pub labels: Vec<String>,
}

impl Anomalies {
    /// The anomalies of `verdicts` under `judge`, named after `skeleton`'s joints.
    #[must_use]
    pub fn find(verdicts: &FrameVerdicts, skeleton: &Skeleton, judge: Judge, disagreement: bool) -> Self {
        let runs = verdicts.runs(judge, disagreement);
        let labels = runs.iter().map(|r| r.label(skeleton)).collect();
        Self { judge, disagreement, runs, labels }
    }

    /// How many frames the runs hold.
    #[must_use]
    pub fn flagged_frames(&self) -> usize {
        self.runs.iter().map(|r| r.end - r.start + 1).sum()
    }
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
    verdicts: FrameVerdicts,
    /// The anomalies of `verdicts` last asked for: finding them scans every frame (27–45 ms
    /// for 100,000 frames), too long to do in every UI frame.
    anomalies: Option<Anomalies>,
    /// How many times the anomalies were found ([`Self::anomaly_builds`]).
    anomaly_builds: u64,
}

impl Playback {
    /// Playback of `motion` from its first frame, paused.
    #[must_use]
    pub fn new(path: PathBuf, motion: Motion, verdicts: FrameVerdicts) -> Self {
        Self { path, motion, frame: 0, playing: false, clock: 0.0, verdicts, anomalies: None, anomaly_builds: 0 }
    }

    /// The per-frame verdicts.
    #[must_use]
    pub fn verdicts(&self) -> &FrameVerdicts {
        &self.verdicts
    }

    /// Replaces the per-frame verdicts (the limits changed), and with them the anomalies.
    pub fn set_verdicts(&mut self, verdicts: FrameVerdicts) {
        self.verdicts = verdicts;
        self.anomalies = None;
    }

    /// The anomalies under `judge` (with `disagreement`, the disagreements), found again only
    /// when the verdicts, the judge or the switch changed since the last call.
    pub fn anomalies(&mut self, judge: Judge, disagreement: bool) -> &Anomalies {
        let kept = self.anomalies.take().filter(|a| a.judge == judge && a.disagreement == disagreement);
        self.anomalies.insert(kept.unwrap_or_else(|| {
            self.anomaly_builds += 1;
            Anomalies::find(&self.verdicts, &self.motion.skeleton, judge, disagreement)
        }))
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

    /// How many times the anomaly runs were found from the verdicts: they are kept while
    /// neither the verdicts, the judge nor the disagreement switch change.
    #[must_use]
    pub fn anomaly_builds(&self) -> u64 {
        self.anomaly_builds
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
    use joint_limits::Frame;

    fn motion(n: usize) -> Motion {
        let s = Skeleton::h36m();
        let frame = Frame {
            root_position: joint_limits::glam::Vec3::ZERO,
            rotations: vec![joint_limits::glam::Quat::IDENTITY; s.len()],
        };
        Motion { skeleton: s, frame_rate: 50.0, frames: vec![frame; n], units_doubt: None }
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

    /// The verdicts of two joints over frames of (map valid, network valid) each.
    fn two_joints(joints: [usize; 2], frames: &[[(bool, bool); 2]]) -> FrameVerdicts {
        let mut log = VerdictLog::new(2);
        for f in frames {
            let v = |joint: usize, (map_valid, net): (bool, bool)| joint_limits::JointVerdict {
                joint,
                st: None,
                map_valid,
                probability: Some(if net { 0.9 } else { 0.1 }),
            };
            log.push(&PoseVerdict::from_joints(vec![v(joints[0], f[0]), v(joints[1], f[1])]));
        }
        FrameVerdicts { joints: joints.to_vec(), log }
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
        let v = two_joints([3, 7], &frames);
        let run = |start, end, joints: &[usize]| Run { start, end, joints: joints.to_vec() };
        assert_eq!(v.runs(Judge::Map, false), [run(1, 2, &[3]), run(4, 4, &[7])]);
        assert_eq!(v.runs(Judge::Discriminator, false).len(), 3);
        assert_eq!(v.runs(Judge::Discriminator, true), [run(2, 2, &[3, 7]), run(6, 6, &[3])]);
        assert_eq!(v.flagged(2, Judge::Discriminator, false), [7]);
    }

    #[test]
    fn anomalies_are_kept_until_the_verdicts_or_the_judge_change() {
        let s = Skeleton::h36m();
        let (head, hand) = (s.index_of("Head").unwrap(), s.index_of("LeftHand").unwrap());
        // Frames 1–2: Head invalid for the map only; frame 4: LeftHand invalid for both.
        let verdicts = |frames: &[[(bool, bool); 2]]| two_joints([head, hand], frames);
        let (ok, map_only, both) = ((true, true), (false, true), (false, false));
        let mut p = Playback::new(
            PathBuf::from("m.txt"),
            motion(5),
            verdicts(&[[ok, ok], [map_only, ok], [map_only, ok], [ok, ok], [ok, both]]),
        );
        let a = p.anomalies(Judge::Map, false);
        assert_eq!(a.labels, ["frames 1–2: Head", "frame 4: LeftHand"]);
        assert_eq!(a.flagged_frames(), 3);
        p.step(1);
        p.playing = true;
        p.advance(1.0);
        assert_eq!(p.anomalies(Judge::Map, false).flagged_frames(), 3);
        assert_eq!(p.anomaly_builds(), 1, "moving through the motion keeps them");
        assert_eq!(p.anomalies(Judge::Discriminator, false).labels, ["frame 4: LeftHand"]);
        assert_eq!(p.anomalies(Judge::Discriminator, true).labels, ["frames 1–2: Head"]);
        assert_eq!(p.anomaly_builds(), 3, "a change of judge or of the switch finds them again");
        p.set_verdicts(verdicts(&[[ok, ok], [ok, ok], [ok, ok], [both, ok], [ok, ok]]));
        let a = p.anomalies(Judge::Discriminator, true);
        assert!(a.runs.is_empty() && a.flagged_frames() == 0, "{a:?}");
        assert_eq!(p.anomalies(Judge::Map, false).labels, ["frame 3: Head"]);
        assert_eq!(p.anomaly_builds(), 5, "new verdicts, under the same judge too");
    }
}
