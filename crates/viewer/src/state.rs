//! The viewer's application state and its transitions, apart from any drawing: the limits in
//! use, the pose, the selected joint, the judge, playback, random poses and the errors to show.
//!
//! Every operation that can fail (a missing folder, a malformed file) records a message in
//! [`AppState::errors`] and leaves the rest of the state usable; nothing here panics on input.

use crate::camera::OrbitCamera;
use crate::judge::{Binding, JointState, Judge, Verdict};
use crate::playback::{FrameVerdicts, Playback};
use glam::{Quat, Vec3};
use joint_limits::limit_set::{LimitSet, limit_folders};
use joint_limits::sampling::{Rng, near_boundary, uniform_so3};
use joint_limits::{Composition, JointModel, Motion, Skeleton, SwingTwist};
use std::path::{Path, PathBuf};

/// The folder of the shipped Human3.6M limits: `assets/h36m/` of the workspace this binary
/// was built from.
#[must_use]
pub fn shipped_limits_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/h36m")
}

/// The method folders the viewer prefers, best first: the paper's, then `robust` (limits that
/// accept more of unseen people's frames but miss their volume target; see the README), both
/// selectable in the window.
pub const PREFERRED_MODES: [&str; 2] = ["paper", "robust"];

/// The default limits folder under `root`: the first of [`PREFERRED_MODES`] holding model
/// files, else the first folder holding any.
#[must_use]
pub fn default_limits_dir(root: &Path) -> Option<PathBuf> {
    let folders = limit_folders(root);
    PREFERRED_MODES
        .iter()
        .find_map(|m| folders.iter().find(|f| f.file_name().is_some_and(|n| n == *m)).cloned())
        .or_else(|| folders.first().cloned())
}

/// A joint's most frequent rotation in the data its limits were learned from: the centre of
/// the look-up map's densest swing bin, with the middle of that bin's twist interval. Valid by
/// Eq. (6) by construction; identity for an empty map.
#[must_use]
pub fn typical_rotation(model: &JointModel) -> Quat {
    let map = &model.map;
    let grid = map.grid();
    let Some(b) = map.raw_bins().iter().max_by_key(|b| b.count) else { return Quat::IDENTITY };
    let (c1, c2) = grid.corner_deg(b.index % grid.bins, b.index / grid.bins);
    let [lo, hi] = map.bin_bounds(b.index as usize);
    let half = 0.5 * grid.bin_deg;
    SwingTwist::new((c1 + half).to_radians(), (c2 + half).to_radians(), 0.5 * (lo + hi))
        .to_quat_in_frame(model.frame, model.composition)
}

/// How random poses are drawn (paper Fig. 8).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Sampler {
    /// Near the boundary of each joint's look-up map (about half valid): the informative case.
    #[default]
    NearLimit,
    /// Uniform on SO(3): mostly invalid, as real joints reach a small part of all rotations.
    UniformSo3,
}

impl Sampler {
    /// The label in the UI.
    #[must_use]
    pub fn label(self) -> &'static str {
        match self {
            Self::NearLimit => "near the limits",
            Self::UniformSo3 => "uniform on SO(3)",
        }
    }
}

/// What the viewer is asked to show at start.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StartOptions {
    /// A limits folder; `None` for the default under [`shipped_limits_root`].
    pub limits: Option<PathBuf>,
    /// A motion to open.
    pub motion: Option<PathBuf>,
    /// The frame of the motion to show (0-based).
    pub frame: Option<usize>,
    /// The judge.
    pub judge: Judge,
    /// The joint to select, by name.
    pub select: Option<String>,
    /// Joint rotations to set, by name, as `[s1, s2, tau]` in degrees in the joint frame.
    pub poses: Vec<(String, [f32; 3])>,
    /// Where to look for limit folders; `None` for [`shipped_limits_root`].
    pub assets_root: Option<PathBuf>,
}

/// The whole state of the viewer.
pub struct AppState {
    /// Where limit folders are looked for (`assets/h36m/`).
    pub assets_root: PathBuf,
    /// Limit folders to choose from.
    pub folders: Vec<PathBuf>,
    /// The limits in use.
    pub limits: Option<LimitSet>,
    /// Bumped whenever the limits or the skeleton change (caches key on it).
    pub generation: u64,
    /// The skeleton shown: Human3.6M, or the loaded motion's.
    pub skeleton: Skeleton,
    /// The limits bound to the skeleton.
    pub binding: Binding,
    /// Local column-vector rotation of every joint.
    pub locals: Vec<Quat>,
    /// Root position of the pose (its horizontal part is not drawn: the figure stays centred).
    pub root_position: Vec3,
    /// Slider values `[s1, s2, tau]`, degrees, per joint (meaningful for limited joints).
    pub sliders: Vec<[f32; 3]>,
    /// The selected joint (a skeleton index).
    pub selected: Option<usize>,
    /// Who judges.
    pub judge: Judge,
    /// The motion being played.
    pub playback: Option<Playback>,
    /// The motion path typed in the UI.
    pub motion_path: String,
    /// Errors to show until dismissed.
    pub errors: Vec<String>,
    /// The camera of the figure.
    pub camera: OrbitCamera,
    /// How random poses are drawn.
    pub sampler: Sampler,
    /// What the last random pose found.
    pub random_summary: Option<String>,
    random_draws: u64,
}

impl AppState {
    /// The state for `options`; failures are recorded in [`Self::errors`].
    #[must_use]
    pub fn new(options: &StartOptions) -> Self {
        let assets_root = options.assets_root.clone().unwrap_or_else(shipped_limits_root);
        let skeleton = Skeleton::h36m();
        let n = skeleton.len();
        let mut state = Self {
            folders: Vec::new(),
            limits: None,
            generation: 0,
            binding: Binding::new(&skeleton, None),
            camera: OrbitCamera::framing(&skeleton),
            skeleton,
            locals: vec![Quat::IDENTITY; n],
            root_position: Vec3::ZERO,
            sliders: vec![[0.0; 3]; n],
            selected: None,
            judge: options.judge,
            playback: None,
            motion_path: String::new(),
            errors: Vec::new(),
            sampler: Sampler::default(),
            random_summary: None,
            random_draws: 0,
            assets_root,
        };
        state.rescan_folders();
        match options.limits.clone().or_else(|| default_limits_dir(&state.assets_root)) {
            Some(dir) => state.load_limits(&dir),
            None => state.errors.push(format!(
                "No limits found under {root}: expected folders such as paper/ or robust/ with one .jlim file per joint. \
                 Build them with `cargo run --release -p train -- maps --data ../shared/data/h36m --out {root}/paper`, \
                 or start the viewer with --limits DIR.",
                root = state.assets_root.display()
            )),
        }
        state.reset_pose();
        if let Some(path) = &options.motion {
            state.motion_path = path.display().to_string();
            state.open_motion(path);
        }
        if let Some(f) = options.frame {
            match state.playback.as_ref().map(Playback::len) {
                Some(n) if f < n => state.seek(f),
                Some(n) => state.errors.push(format!("--frame {f}: the motion has {n} frames (0 to {})", n - 1)),
                None => state.errors.push(format!("--frame {f}: no motion is open")),
            }
        }
        state.selected = state.binding.joints.first().copied();
        if let Some(name) = &options.select {
            match state.skeleton.index_of(name) {
                Some(j) => state.selected = Some(j),
                None => state.errors.push(format!("--select: no joint '{name}' in the skeleton")),
            }
        }
        for (name, deg) in &options.poses {
            match state.skeleton.index_of(name) {
                Some(j) if state.binding.joints.contains(&j) => state.set_slider(j, *deg),
                _ => state.errors.push(format!("--pose: '{name}' is not a limited joint of the skeleton")),
            }
        }
        state
    }

    /// Looks again for limit folders under [`Self::assets_root`] (plus the one in use).
    pub fn rescan_folders(&mut self) {
        self.folders = limit_folders(&self.assets_root);
        if let Some(dir) = self.limits.as_ref().map(LimitSet::dir)
            && !self.folders.iter().any(|f| f == dir)
        {
            self.folders.push(dir.to_owned());
        }
    }

    /// Loads the limits of `dir`; on failure, records the error and judges nothing.
    pub fn load_limits(&mut self, dir: &Path) {
        match LimitSet::load(dir) {
            Ok(set) => self.limits = Some(set),
            Err(e) => {
                self.errors.push(format!("Cannot load limits: {e}"));
                self.limits = None;
            }
        }
        self.rescan_folders();
        self.rebind();
    }

    /// The folder of the limits in use.
    #[must_use]
    pub fn limits_dir(&self) -> Option<&Path> {
        self.limits.as_ref().map(LimitSet::dir)
    }

    /// Binds the limits to the skeleton again and re-judges the motion.
    fn rebind(&mut self) {
        self.binding = Binding::new(&self.skeleton, self.limits.as_ref());
        if let Some(p) = &mut self.playback {
            p.verdicts = FrameVerdicts::compute(&p.motion, &self.binding, self.limits.as_ref());
        }
        self.generation += 1;
        self.sync_sliders();
    }

    /// Whether any model in use has a discriminator.
    #[must_use]
    pub fn has_discriminators(&self) -> bool {
        self.limits.as_ref().is_some_and(|s| s.models().iter().any(|m| m.discriminator.is_some()))
    }

    /// Sets joint `j`'s rotation from slider values `[s1, s2, tau]` in degrees (joint frame,
    /// the model's composition).
    pub fn set_slider(&mut self, j: usize, deg: [f32; 3]) {
        let (frame, comp) = self.binding.slider_frame(self.limits.as_ref(), &self.skeleton, j);
        self.sliders[j] = deg;
        self.locals[j] = SwingTwist::from_degrees(deg[0], deg[1], deg[2]).to_quat_in_frame(frame, comp);
    }

    /// Sets joint `j`'s local rotation and its sliders to match.
    pub fn set_local(&mut self, j: usize, q: Quat) {
        self.locals[j] = q;
        self.sync_slider(j);
    }

    fn sync_slider(&mut self, j: usize) {
        let (frame, comp) = self.binding.slider_frame(self.limits.as_ref(), &self.skeleton, j);
        self.sliders[j] =
            SwingTwist::from_quat_in_frame(self.locals[j], frame, comp).map_or([0.0; 3], SwingTwist::to_degrees);
    }

    fn sync_sliders(&mut self) {
        for k in 0..self.binding.joints.len() {
            self.sync_slider(self.binding.joints[k]);
        }
    }

    /// The rotation joint `j` returns to on reset: the current frame's during playback, else
    /// its [`typical_rotation`] (identity without a model).
    #[must_use]
    pub fn home_rotation(&self, j: usize) -> Quat {
        match &self.playback {
            Some(p) => p.motion.frames[p.frame].rotations[j],
            None => self.binding.model(self.limits.as_ref(), j).map_or(Quat::IDENTITY, typical_rotation),
        }
    }

    /// Puts joint `j` back to its [`Self::home_rotation`].
    pub fn reset_joint(&mut self, j: usize) {
        self.set_local(j, self.home_rotation(j));
    }

    /// Puts every joint back to its [`Self::home_rotation`]: a natural standing pose from the
    /// limits, or the current frame during playback.
    pub fn reset_pose(&mut self) {
        if self.playback.is_some() {
            self.show_frame();
        } else {
            for j in 0..self.locals.len() {
                self.locals[j] = self.home_rotation(j);
            }
            self.root_position = Vec3::ZERO;
            self.sync_sliders();
        }
        self.random_summary = None;
    }

    /// Both judges' answers for every joint of the pose (`None` where unjudged).
    #[must_use]
    pub fn verdicts(&self) -> Vec<Option<Verdict>> {
        self.binding.judge_pose(self.limits.as_ref(), &self.locals)
    }

    /// The colour class of joint `j` under the current judge.
    #[must_use]
    pub fn joint_state(&self, j: usize) -> JointState {
        self.binding
            .model(self.limits.as_ref(), j)
            .and_then(|m| Verdict::of(m, self.locals[j]))
            .map_or(JointState::Unjudged, |v| v.state(self.judge))
    }

    /// Draws a random rotation for joint `only`, or for every limited joint, with
    /// [`Self::sampler`]; a deterministic sequence (draw `k` uses seed `k`).
    pub fn randomize(&mut self, only: Option<usize>) {
        if let Some(p) = &mut self.playback {
            p.playing = false;
        }
        self.random_draws += 1;
        let seed = self.random_draws;
        let mut rng = Rng::new(seed);
        let joints: Vec<usize> = only.map_or_else(|| self.binding.joints.clone(), |j| vec![j]);
        for &j in &joints {
            let model = self.binding.model(self.limits.as_ref(), j);
            let q = match (self.sampler, model) {
                (Sampler::NearLimit, Some(m)) => {
                    near_boundary(&m.map, &mut rng).map(|st| st.to_quat_in_frame(m.frame, m.composition))
                }
                _ => None,
            }
            // SO(3)-uniform rotations are uniform in any frame, so no frame change is needed.
            .unwrap_or_else(|| uniform_so3(&mut rng).to_quat(Composition::Intrinsic));
            self.set_local(j, q);
        }
        let flagged: Vec<&str> = joints
            .iter()
            .filter(|&&j| matches!(self.joint_state(j), JointState::Invalid | JointState::Disagree))
            .map(|&j| self.skeleton.joints()[j].name.as_str())
            .collect();
        let judged = joints.iter().filter(|&&j| self.joint_state(j) != JointState::Unjudged).count();
        self.random_summary = Some(format!(
            "Draw {seed} ({}): {} of {judged} judged joints flagged{}{}",
            self.sampler.label(),
            flagged.len(),
            if flagged.is_empty() { "" } else { ": " },
            flagged.join(", ")
        ));
    }

    /// Opens a mocap file (Human3.6M exp map, CMU exp map or BVH) for playback; on failure,
    /// records the error and keeps what was shown.
    pub fn open_motion(&mut self, path: &Path) {
        let motion = match Motion::read(path, None) {
            Ok(m) if m.frames.is_empty() => {
                self.errors.push(format!("{}: the file holds no frames; expected at least one", path.display()));
                return;
            }
            Ok(m) => m,
            Err(e) => {
                self.errors.push(format!("Cannot open motion: {e}"));
                return;
            }
        };
        let joints = motion.skeleton.len();
        if let Some(f) = motion.frames.iter().position(|f| f.rotations.len() != joints) {
            self.errors.push(format!(
                "{}: frame {f} has {} rotations for a skeleton of {joints} joints",
                path.display(),
                motion.frames[f].rotations.len()
            ));
            return;
        }
        let same_skeleton = motion.skeleton == self.skeleton;
        self.skeleton = motion.skeleton.clone();
        let n = self.skeleton.len();
        self.locals = vec![Quat::IDENTITY; n];
        self.sliders = vec![[0.0; 3]; n];
        self.binding = Binding::new(&self.skeleton, self.limits.as_ref());
        let verdicts = FrameVerdicts::compute(&motion, &self.binding, self.limits.as_ref());
        self.playback = Some(Playback::new(path.to_owned(), motion, verdicts));
        if !same_skeleton {
            self.camera = self.home_camera();
            self.selected = self.binding.joints.first().copied();
        }
        self.generation += 1;
        self.show_frame();
    }

    /// Closes the motion and returns to the Human3.6M rest pose.
    pub fn close_motion(&mut self) {
        self.playback = None;
        let skeleton = Skeleton::h36m();
        if skeleton != self.skeleton {
            self.skeleton = skeleton;
            self.camera = self.home_camera();
            self.selected = None;
        }
        let n = self.skeleton.len();
        self.locals = vec![Quat::IDENTITY; n];
        self.sliders = vec![[0.0; 3]; n];
        self.rebind();
        self.reset_pose();
        self.selected = self.selected.or_else(|| self.binding.joints.first().copied());
    }

    /// The default view of the figure: [`OrbitCamera::framing`] of the skeleton, raised to the
    /// root's height in the motion's first frame (the figure is drawn over its root).
    #[must_use]
    pub fn home_camera(&self) -> OrbitCamera {
        let mut camera = OrbitCamera::framing(&self.skeleton);
        camera.target.y += self.playback.as_ref().map_or(0.0, |p| p.motion.frames[0].root_position.y);
        camera
    }

    /// Poses the figure as the playback's current frame.
    pub fn show_frame(&mut self) {
        let Some(p) = &self.playback else { return };
        let frame = &p.motion.frames[p.frame];
        self.root_position = frame.root_position;
        self.locals.copy_from_slice(&frame.rotations);
        self.sync_sliders();
    }

    /// Advances playback by `dt` seconds; returns whether the frame changed.
    pub fn advance(&mut self, dt: f32) -> bool {
        let changed = self.playback.as_mut().is_some_and(|p| p.advance(dt));
        if changed {
            self.show_frame();
        }
        changed
    }

    /// Shows frame `f` of the motion.
    pub fn seek(&mut self, f: usize) {
        if let Some(p) = &mut self.playback {
            p.seek(f);
            self.show_frame();
        }
    }

    /// Steps the motion `by` frames.
    pub fn step(&mut self, by: isize) {
        if let Some(p) = &mut self.playback {
            p.step(by);
            self.show_frame();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn missing_limits_are_an_error_not_a_crash() {
        let dir = tempfile::tempdir().unwrap();
        let s = AppState::new(&StartOptions { assets_root: Some(dir.path().to_owned()), ..StartOptions::default() });
        assert!(s.limits.is_none());
        assert!(s.errors[0].contains("No limits found"), "{:?}", s.errors);
        assert_eq!(s.binding.missing.len(), 14);
        let s = AppState::new(&StartOptions { limits: Some(dir.path().join("nope")), ..StartOptions::default() });
        assert!(s.errors[0].contains("nope"), "{:?}", s.errors);
        assert!(s.joint_state(s.selected.unwrap()) == JointState::Unjudged);
    }

    #[test]
    fn default_folder_prefers_paper() {
        let root = tempfile::tempdir().unwrap();
        for m in ["paper", "robust", "other"] {
            std::fs::create_dir(root.path().join(m)).unwrap();
            std::fs::write(root.path().join(m).join("x.jlim"), b"").unwrap();
        }
        assert_eq!(default_limits_dir(root.path()).unwrap(), root.path().join("paper"));
        std::fs::remove_dir_all(root.path().join("paper")).unwrap();
        assert_eq!(default_limits_dir(root.path()).unwrap(), root.path().join("robust"));
        std::fs::remove_dir_all(root.path().join("robust")).unwrap();
        assert_eq!(default_limits_dir(root.path()).unwrap(), root.path().join("other"));
    }

    #[test]
    fn sliders_set_the_local_rotation_in_the_joint_frame() {
        let dir = tempfile::tempdir().unwrap();
        let mut s =
            AppState::new(&StartOptions { assets_root: Some(dir.path().to_owned()), ..StartOptions::default() });
        let leg = s.skeleton.index_of("RightUpLeg").unwrap();
        // The leg's twist axis is −y: a pure twist of 30° in the joint frame is −30° about +y.
        s.set_slider(leg, [0.0, 0.0, 30.0]);
        let expected = Quat::from_rotation_y(-30f32.to_radians());
        assert!(s.locals[leg].dot(expected).abs() > 1.0 - 1e-6, "{:?}", s.locals[leg]);
        s.set_local(leg, Quat::from_rotation_y(-10f32.to_radians()));
        assert!((s.sliders[leg][2] - 10.0).abs() < 1e-3, "{:?}", s.sliders[leg]);
        s.reset_pose();
        assert_eq!(s.sliders[leg], [0.0; 3]);
    }
}
