//! The viewer's application state and its transitions, apart from any drawing: the limits in
//! use, the pose, the selected joint, the judge, playback, random poses and the errors to show.
//!
//! Every operation that can fail (a missing folder, a malformed file) records a message in
//! [`AppState::errors`] and leaves the rest of the state usable; nothing here panics on input.

use crate::camera::OrbitCamera;
use crate::judge::{Binding, JointState};
use crate::playback::{FrameVerdicts, Playback};
use joint_limits::glam::{Quat, Vec3};
use joint_limits::sampling::{near_boundary, rng, uniform_so3};
use joint_limits::shipped::{self, LimitsArg};
use joint_limits::{
    Composition, JointVerdict, Judge, KnownSkeleton, LimitSet, Motion, Outcome, Skeleton, SwingTwist, shown_path,
};
use std::path::Path;

/// Said when the discriminator accepted no rotation near the map's answer.
fn map_only_note() -> &'static str {
    " (the discriminator accepts no rotation near the look-up map's answer: the map's is shown)"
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

/// The sliders' range, degrees either side of 0. It holds every rotation: each component of a
/// rotation's swing-twist exponential maps lies within ±π.
pub const MAX_SLIDER_DEG: f32 = 180.0;

/// What the viewer is asked to show at start.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StartOptions {
    /// The limits; `None` for the shipped set that fits the skeleton shown.
    pub limits: Option<LimitsArg>,
    /// A motion to open.
    pub motion: Option<std::path::PathBuf>,
    /// The format of every motion opened; `None` to detect it.
    pub format: Option<joint_limits::Format>,
    /// The frame of the motion to show (0-based).
    pub frame: Option<usize>,
    /// The judge.
    pub judge: Judge,
    /// Whether joints where the map and the discriminator disagree are shown amber.
    pub disagreement: bool,
    /// The joint to select, by name.
    pub select: Option<String>,
    /// Joint rotations to set, by name, as `[s1, s2, tau]` in degrees in the joint frame.
    pub poses: Vec<(String, [f32; 3])>,
}

/// Who chose the limits in use, and so what becomes of them when a motion of another skeleton
/// opens.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LimitsChoice {
    /// The viewer: the shipped set that fits the skeleton shown, paper first.
    Viewer,
    /// The user named a shipped method alone (`calibrated`): its set that fits the skeleton
    /// shown ([`LimitsArg::load_for`]).
    Method(&'static shipped::ShippedLimits),
    /// The user chose these limits: they stay, whether they fit the skeleton or not.
    User,
}

/// The whole state of the viewer.
pub struct AppState {
    /// Limit sets to choose from: the shipped ones, and a folder given by the user.
    pub choices: Vec<LimitsArg>,
    /// The limits in use and where they came from.
    pub limits: Option<(LimitsArg, LimitSet)>,
    /// Who chose the limits, and so whether they follow a change of skeleton.
    pub limits_choice: LimitsChoice,
    /// Bumped whenever the limits or the skeleton change (caches key on it).
    pub generation: u64,
    /// The skeleton shown: the loaded motion's; without a motion, the built-in skeleton the
    /// chosen limits fit (CMU's for the CMU sets), else Human3.6M's.
    pub skeleton: Skeleton,
    /// The limits bound to the skeleton.
    pub binding: Binding,
    /// Local column-vector rotation of every joint.
    pub locals: Vec<Quat>,
    /// Root position of the pose (its horizontal part is not drawn: the figure stays centred).
    pub root_position: Vec3,
    /// Slider values `[s1, s2, tau]`, degrees, per joint (meaningful for limited joints), each
    /// within ±[`MAX_SLIDER_DEG`].
    pub sliders: Vec<[f32; 3]>,
    /// The selected joint (a skeleton index).
    pub selected: Option<usize>,
    /// Who judges.
    pub judge: Judge,
    /// Whether joints where the map and the discriminator disagree are shown amber.
    pub disagreement: bool,
    /// The motion being played.
    pub playback: Option<Playback>,
    /// The motion path typed in the UI.
    pub motion_path: String,
    /// The format of every motion opened (`--format`); `None` to detect it.
    pub format: Option<joint_limits::Format>,
    /// Errors to show until dismissed.
    pub errors: Vec<String>,
    /// Notes to show until dismissed: what the viewer noticed in input it could read (a BVH
    /// that looks written in radians), which may be right as it is.
    pub notes: Vec<String>,
    /// The camera of the figure.
    pub camera: OrbitCamera,
    /// How random poses are drawn.
    pub sampler: Sampler,
    /// What the last random pose found.
    pub random_summary: Option<String>,
    /// What the last "Project to valid" did: the joints it moved and by how much.
    pub projection: Option<ProjectionSummary>,
    random_draws: u64,
}

/// What a "Project to valid" did.
#[derive(Clone, Debug, PartialEq)]
pub struct ProjectionSummary {
    /// Whether the whole pose was projected (else one joint).
    pub pose: bool,
    /// The joints moved (skeleton indices) and their corrections, degrees.
    pub moved: Vec<(usize, f32)>,
    /// The line shown in the UI.
    pub text: String,
}

impl AppState {
    /// The state for `options`; failures are recorded in [`Self::errors`].
    #[must_use]
    pub fn new(options: &StartOptions) -> Self {
        let skeleton = Skeleton::h36m();
        let n = skeleton.len();
        let mut state = Self {
            choices: shipped::all().iter().map(LimitsArg::Shipped).collect(),
            limits: None,
            limits_choice: LimitsChoice::Viewer,
            generation: 0,
            binding: Binding::new(&skeleton, None),
            camera: OrbitCamera::framing(&skeleton),
            skeleton,
            locals: vec![Quat::IDENTITY; n],
            root_position: Vec3::ZERO,
            sliders: vec![[0.0; 3]; n],
            selected: None,
            judge: options.judge,
            disagreement: options.disagreement,
            playback: None,
            motion_path: String::new(),
            format: options.format,
            errors: Vec::new(),
            notes: Vec::new(),
            sampler: Sampler::default(),
            random_summary: None,
            projection: None,
            random_draws: 0,
        };
        match &options.limits {
            Some(arg) => state.load_limits(arg.clone()),
            None => state.pick_shipped_limits(),
        }
        state.reset_pose();
        if let Some(path) = &options.motion {
            state.motion_path = path.display().to_string();
            state.open_motion(path);
        }
        if options.disagreement && !state.disagreement {
            let why = if state.limits.is_none() {
                "no limits are loaded, so there is nothing to compare".to_owned()
            } else if !state.binding.is_bound() {
                format!(
                    "the limits {} judge none of this skeleton's joints, so there is nothing to compare",
                    state.limits_label()
                )
            } else {
                format!(
                    "the limits {} have no discriminators, so map and network cannot disagree; showing the frames the maps flag",
                    state.limits_label()
                )
            };
            state.report(format!("--disagreement: {why}"));
        }
        if let Some(f) = options.frame {
            match state.playback.as_ref().map(Playback::len) {
                Some(n) if f < n => state.go_to_flagged(f),
                Some(n) => state.report(format!(
                    "--frame {f}: the motion has {} (0 to {})",
                    joint_limits::counted(n, "frame"),
                    n - 1
                )),
                None => state.report(format!("--frame {f}: ignored, as no motion is open")),
            }
        }
        state.selected = state.selected.or_else(|| state.binding.joints.first().copied());
        if let Some(name) = &options.select {
            // Only a limited joint has sliders to show: another would leave the panel empty.
            match state.limited_joint(name) {
                Some(j) => state.selected = Some(j),
                None => state.report(format!("--select: {}", state.not_limited(name))),
            }
        }
        for (name, deg) in &options.poses {
            match state.limited_joint(name) {
                Some(j) => state.set_slider(j, *deg),
                None => state.report(format!("--pose: {}", state.not_limited(name))),
            }
        }
        state
    }

    /// Shows `message` until dismissed, unless it is shown already: a repeated failure (Open
    /// clicked again on the same path) would stack identical banners.
    pub fn report(&mut self, message: String) {
        if !self.errors.contains(&message) {
            self.errors.push(message);
        }
    }

    /// Shows the note `message` until dismissed, unless it is shown already.
    pub fn notice(&mut self, message: String) {
        if !self.notes.contains(&message) {
            self.notes.push(message);
        }
    }

    /// The limited joint named `name` (a skeleton index), if any.
    fn limited_joint(&self, name: &str) -> Option<usize> {
        self.skeleton.index_of(name).filter(|j| self.binding.joints.contains(j))
    }

    /// Says that `name` is not a limited joint, and which are.
    fn not_limited(&self, name: &str) -> String {
        let names: Vec<&str> = self.binding.joints.iter().map(|&j| self.skeleton.joints()[j].name.as_str()).collect();
        if names.is_empty() {
            format!("'{name}': the skeleton has no limited joint")
        } else {
            format!("'{name}' is not a limited joint of the skeleton; expected one of: {}", names.join(", "))
        }
    }

    /// Loads the limits `arg` as the user's choice (a method alone: its set that fits the
    /// skeleton shown, and later the motion's, [`LimitsChoice::Method`]); on failure, records
    /// the error and judges nothing. Without a motion open, limits that fit another built-in
    /// skeleton than the one shown bring that skeleton up, in its most frequent pose.
    pub fn load_limits(&mut self, arg: LimitsArg) {
        self.limits_choice = match arg {
            LimitsArg::Method(set) => LimitsChoice::Method(set),
            _ => LimitsChoice::User,
        };
        let (arg, loaded) = match arg.load_for(&self.skeleton) {
            Ok((named, set)) => (named, Ok(set)),
            Err(e) => (arg, Err(e)),
        };
        if !self.choices.contains(&arg) {
            self.choices.push(arg.clone());
        }
        match loaded {
            Ok(set) => self.limits = Some((arg, set)),
            Err(e) => {
                self.report(format!("Cannot load limits: {e}"));
                self.limits = None;
            }
        }
        let other = self.playback.is_none().then(|| self.builtin_skeleton_of_limits()).flatten();
        match other {
            Some(skeleton) if skeleton != self.skeleton => {
                self.show_skeleton(skeleton);
                self.rebind();
                self.reset_pose();
                self.selected = self.binding.joints.first().copied();
            }
            _ => self.rebind(),
        }
    }

    /// The built-in skeleton the limits in use fit: the one shown if they fit it, else the
    /// first of [`KnownSkeleton::ALL`] that they fit.
    fn builtin_skeleton_of_limits(&self) -> Option<Skeleton> {
        let set = self.limit_set()?;
        if set.bind(&self.skeleton).is_ok() {
            return Some(self.skeleton.clone());
        }
        KnownSkeleton::ALL.iter().map(|k| k.skeleton()).find(|s| set.bind(s).is_ok())
    }

    /// Shows `skeleton` at rest, framed, nothing selected (bind and pose it next).
    fn show_skeleton(&mut self, skeleton: Skeleton) {
        let n = skeleton.len();
        self.skeleton = skeleton;
        self.locals = vec![Quat::IDENTITY; n];
        self.sliders = vec![[0.0; 3]; n];
        self.camera = self.home_camera();
        self.selected = None;
    }

    /// The limits the viewer's pick or the user's method takes for the skeleton shown, if a
    /// shipped set fits it: as it is, else, with `convert`, through its rest pose
    /// ([`shipped::through_rest_pose`]); `None` for the user's own limits, which stay.
    fn following(&self, convert: bool) -> Option<(LimitsArg, LimitSet)> {
        let methods: &[&str] = match self.limits_choice {
            LimitsChoice::Viewer => match shipped::default_for(&self.skeleton) {
                Ok((arg, set, _)) => return Some((arg, set)),
                Err(_) => &shipped::PREFERRED,
            },
            LimitsChoice::Method(set) => match LimitsArg::Method(set).load_for(&self.skeleton) {
                Ok((arg, limits)) if limits.bind(&self.skeleton).is_ok() => return Some((arg, limits)),
                _ => &[set.method()],
            },
            LimitsChoice::User => return None,
        };
        if !convert {
            return None;
        }
        let fit = shipped::through_rest_pose(methods, &self.skeleton).ok()?;
        Some((LimitsArg::Shipped(fit.set), fit.limits))
    }

    /// Takes the shipped set that fits the skeleton shown (the paper's limits for Human3.6M);
    /// with none, judges nothing and says why.
    fn pick_shipped_limits(&mut self) {
        match shipped::default_for(&self.skeleton) {
            Ok((arg, set, _)) => self.limits = Some((arg, set)),
            Err(e) => {
                self.report(e.to_string());
                self.limits = None;
            }
        }
        self.rebind();
    }

    /// The limits in use.
    #[must_use]
    pub fn limit_set(&self) -> Option<&LimitSet> {
        self.limits.as_ref().map(|(_, s)| s)
    }

    /// The label of the limits in use.
    #[must_use]
    pub fn limits_label(&self) -> String {
        self.limits.as_ref().map_or_else(|| "none".to_owned(), |(a, _)| a.label())
    }

    /// Binds the limits in use to the skeleton shown. Limits without a discriminator turn the
    /// disagreement switch off: it is disabled for them, so it could not be turned off.
    fn bind(&mut self) {
        self.set_binding(Binding::new(&self.skeleton, self.limit_set()));
    }

    /// Takes `binding` for the limits in use, the disagreement switch off if it has no
    /// discriminator.
    fn set_binding(&mut self, binding: Binding) {
        self.binding = binding;
        self.disagreement &= self.binding.has_discriminators();
    }

    /// Binds the limits to the skeleton again and re-judges the motion.
    fn rebind(&mut self) {
        self.bind();
        if let Some(p) = &mut self.playback {
            p.set_verdicts(FrameVerdicts::compute(&p.motion, &self.binding));
        }
        self.generation += 1;
        self.sync_sliders();
    }

    /// Whether any model in use has a discriminator.
    #[must_use]
    pub fn has_discriminators(&self) -> bool {
        self.binding.has_discriminators()
    }

    /// Sets joint `j`'s rotation from slider values `[s1, s2, tau]` in degrees (joint frame,
    /// the model's composition).
    pub fn set_slider(&mut self, j: usize, deg: [f32; 3]) {
        self.sliders[j] = deg;
        self.locals[j] = self.binding.local_of(&self.skeleton, j, SwingTwist::from_degrees(deg[0], deg[1], deg[2]));
    }

    /// Sets joint `j`'s local rotation and its sliders to match.
    pub fn set_local(&mut self, j: usize, q: Quat) {
        self.locals[j] = q;
        self.sync_slider(j);
    }

    fn sync_slider(&mut self, j: usize) {
        self.sliders[j] =
            self.binding.swing_twist_of(&self.skeleton, j, self.locals[j]).map_or([0.0; 3], SwingTwist::to_degrees);
    }

    fn sync_sliders(&mut self) {
        for k in 0..self.binding.joints.len() {
            self.sync_slider(self.binding.joints[k]);
        }
    }

    /// The rotation joint `j` returns to on reset: the current frame's during playback, else
    /// its most frequent rotation in the data its limits were learned from
    /// ([`joint_limits::LookupMap::typical`]; the identity without a model).
    #[must_use]
    pub fn home_rotation(&self, j: usize) -> Quat {
        match &self.playback {
            Some(p) => p.motion.frames[p.frame].rotations[j],
            None => self
                .binding
                .model(j)
                .map_or(Quat::IDENTITY, |m| self.binding.local_of(&self.skeleton, j, m.map().typical())),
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
        self.projection = None;
    }

    /// Both judges' answers for every joint of the pose (`None` where unjudged).
    #[must_use]
    pub fn verdicts(&self) -> Vec<Option<JointVerdict>> {
        self.binding.judge_pose(&self.locals)
    }

    /// The colour class of a verdict under the current judge.
    #[must_use]
    pub fn state_of(&self, v: Option<&JointVerdict>) -> JointState {
        v.map_or(JointState::Unjudged, |v| JointState::of(v, self.judge, self.disagreement))
    }

    /// The colour class of joint `j` under the current judge.
    #[must_use]
    pub fn joint_state(&self, j: usize) -> JointState {
        self.state_of(self.verdicts()[j].as_ref())
    }

    /// Draws a random rotation for joint `only`, or for every limited joint, with
    /// [`Self::sampler`]; a deterministic sequence (draw `k` uses seed `k`).
    pub fn randomize(&mut self, only: Option<usize>) {
        self.pause();
        self.random_draws += 1;
        let seed = self.random_draws;
        let mut rng = rng(seed);
        let joints: Vec<usize> = only.map_or_else(|| self.binding.joints.clone(), |j| vec![j]);
        for &j in &joints {
            let model = self.binding.model(j);
            let q = match (self.sampler, model) {
                (Sampler::NearLimit, Some(m)) => {
                    near_boundary(m.map(), &mut rng).map(|st| self.binding.local_of(&self.skeleton, j, st))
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

    /// Moves joint `j` to the nearest rotation its limits accept under the current judge
    /// ([`Binding::project_joint`]) and records the correction in [`Self::projection`]; a valid
    /// joint is left as it is.
    pub fn project_joint(&mut self, j: usize) {
        let name = self.skeleton.joints()[j].name.clone();
        let Some(projection) = self.binding.project_joint(j, self.locals[j], self.judge) else {
            self.projection = Some(ProjectionSummary {
                pose: false,
                moved: Vec::new(),
                text: format!("{name} has no limits to project onto"),
            });
            return;
        };
        let text = match projection {
            Ok(p) if !p.moved() => {
                self.projection = Some(ProjectionSummary {
                    pose: false,
                    moved: Vec::new(),
                    text: format!("{name} is valid: not moved"),
                });
                return;
            }
            Ok(p) => {
                self.pause();
                let degrees = p.angle.to_degrees();
                self.set_local(j, p.rotation);
                let note = if p.outcome == Outcome::MapOnly { map_only_note() } else { "" };
                self.projection = Some(ProjectionSummary {
                    pose: false,
                    moved: vec![(j, degrees)],
                    text: format!("Projected {name} to valid: moved {degrees:.1}°{note}"),
                });
                return;
            }
            Err(e) => format!("{name}: {e}"),
        };
        self.projection = Some(ProjectionSummary { pose: false, moved: Vec::new(), text });
    }

    /// Moves every limited joint to the nearest rotation its limits accept under the current
    /// judge ([`Binding::project_pose`]) and records the corrections in [`Self::projection`].
    pub fn project_pose(&mut self) {
        let Some((rotations, joints)) = self.binding.project_pose(&self.locals, self.judge) else {
            self.projection = Some(ProjectionSummary {
                pose: true,
                moved: Vec::new(),
                text: "No limits fit this skeleton: nothing to project onto".to_owned(),
            });
            return;
        };
        let moved: Vec<(usize, f32)> =
            joints.iter().filter(|j| j.moved()).map(|j| (j.joint, j.angle().to_degrees())).collect();
        let map_only = joints.iter().any(|j| j.result.is_ok_and(|p| p.outcome == Outcome::MapOnly));
        // Joints that could not be projected keep their rotation: say so, not that they are valid.
        let failed: Vec<String> = joints
            .iter()
            .filter_map(|j| j.result.err().map(|e| format!("{} ({e})", self.skeleton.joints()[j.joint].name)))
            .collect();
        let failed = if failed.is_empty() { String::new() } else { format!("; not projected: {}", failed.join(", ")) };
        if moved.is_empty() {
            let text = if failed.is_empty() {
                "The pose is valid: no joint moved".to_owned()
            } else {
                format!("No joint moved{failed}")
            };
            self.projection = Some(ProjectionSummary { pose: true, moved, text });
            return;
        }
        self.pause();
        self.locals.copy_from_slice(&rotations);
        self.sync_sliders();
        let (j, largest) = moved.iter().copied().fold((0, f32::NEG_INFINITY), |a, b| if b.1 > a.1 { b } else { a });
        let text = format!(
            "Projected the pose to valid: {} moved, largest {largest:.1}° ({}){}{failed}",
            joint_limits::counted(moved.len(), "joint"),
            self.skeleton.joints()[j].name,
            if map_only { map_only_note() } else { "" }
        );
        self.projection = Some(ProjectionSummary { pose: true, moved, text });
    }

    /// Stops playback: a pose the user set (by a slider, the occupancy map, a projection or a
    /// random draw) is the user's, not the motion's, and the next frame would overwrite it.
    pub fn pause(&mut self) {
        if let Some(p) = &mut self.playback {
            p.playing = false;
        }
    }

    /// Opens a mocap file (Human3.6M or CMU exp map, BVH, or AMC with its ASF beside it; of
    /// [`Self::format`] if set) for playback; on failure, records the error and keeps what was
    /// shown.
    pub fn open_motion(&mut self, path: &Path) {
        if path.as_os_str().is_empty() {
            self.report("No motion path: type the path of a motion file in the Motion field, then Open".to_owned());
            return;
        }
        let motion = match self.read_motion(path) {
            Ok(m) => m,
            Err(why) => {
                self.report(format!("Cannot open motion: {why}"));
                return;
            }
        };
        let same_skeleton = motion.skeleton == self.skeleton;
        self.skeleton = motion.skeleton.clone();
        let n = self.skeleton.len();
        self.locals = vec![Quat::IDENTITY; n];
        self.sliders = vec![[0.0; 3]; n];
        let disagreement = self.disagreement;
        self.bind();
        if !self.binding.fits_as_is()
            && let Some(limits) = self.following(!self.binding.is_bound())
        {
            // The viewer's pick, or the user's method, follows the motion's skeleton: to a set
            // learned on it as it is, or one that converts it where the set in use judges
            // nothing. The switch is for these limits to keep, not for those that judged nothing.
            let binding = Binding::new(&self.skeleton, Some(&limits.1));
            self.limits = Some(limits);
            self.disagreement = disagreement;
            self.set_binding(binding);
        }
        if let Some(doubt) = motion.units_doubt {
            self.notice(format!("{}: {doubt}", shown_path(path)));
        }
        let verdicts = FrameVerdicts::compute(&motion, &self.binding);
        self.playback = Some(Playback::new(path.to_owned(), motion, verdicts));
        if !same_skeleton {
            self.camera = self.home_camera();
            self.selected = self.binding.joints.first().copied();
        }
        self.generation += 1;
        self.show_frame();
    }

    /// The motion at `path` if the viewer can show it, else why not: the reader's error, or the
    /// file and what in it cannot be shown.
    fn read_motion(&self, path: &Path) -> Result<Motion, String> {
        let motion = Motion::read(path, self.format).map_err(|e| {
            // The format is forced only on the command line, for every motion opened.
            let hint = e.format_hint("start the viewer with --format").map_or_else(String::new, |h| format!("; {h}"));
            format!("{e}{hint}")
        })?;
        let file = shown_path(path);
        if motion.frames.is_empty() {
            return Err(format!("{file}: the file holds no frames; expected at least one"));
        }
        let joints = motion.skeleton.len();
        if let Some(f) = motion.frames.iter().position(|f| f.rotations.len() != joints) {
            let found = motion.frames[f].rotations.len();
            return Err(format!("{file}: frame {f} has {found} rotations for a skeleton of {joints} joints"));
        }
        drawable(&motion).map_err(|why| format!("{file}: {why}"))?;
        Ok(motion)
    }

    /// Closes the motion and returns to a built-in skeleton: the one the user's own limits fit,
    /// else Human3.6M's, with the viewer's pick or the user's method taking its set for it.
    pub fn close_motion(&mut self) {
        self.playback = None;
        let own = self.limits_choice == LimitsChoice::User;
        let fitting = if own { self.builtin_skeleton_of_limits() } else { None };
        let skeleton = fitting.filter(|s| KnownSkeleton::of(s).is_some()).unwrap_or_else(Skeleton::h36m);
        if skeleton == self.skeleton {
            let n = self.skeleton.len();
            self.locals = vec![Quat::IDENTITY; n];
            self.sliders = vec![[0.0; 3]; n];
        } else {
            self.show_skeleton(skeleton);
        }
        match self.limits_choice {
            LimitsChoice::Viewer => self.pick_shipped_limits(),
            LimitsChoice::Method(_) => {
                if let Some(limits) = self.following(true) {
                    self.limits = Some(limits);
                }
            }
            LimitsChoice::User => {}
        }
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

    /// Shows frame `f` of the motion, as [`Self::seek`], and selects the first joint flagged
    /// in it (if any), so that a frame `train audit` reports opens on what is wrong.
    pub fn go_to_flagged(&mut self, f: usize) {
        self.seek(f);
        let Some(p) = &self.playback else { return };
        if let Some(&j) = p.verdicts().flagged(p.frame, self.judge, self.disagreement).first() {
            self.selected = Some(j);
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

/// The farthest a motion's figure may reach from the origin, in its length unit: the camera
/// squares distances of a few times it, which stay finite in `f32` below this (a figure in
/// millimetres reaches about 10³).
const MAX_EXTENT: f32 = 1e15;

/// Whether the viewer can draw every frame of `motion`: its skeleton's reach and each root
/// (its position plus the root's offset) within [`MAX_EXTENT`], else what is too far.
fn drawable(motion: &Motion) -> Result<(), String> {
    let reach = OrbitCamera::framing(&motion.skeleton).size;
    if reach > MAX_EXTENT {
        let reach = if reach.is_finite() { format!("{reach:e} units") } else { "past f32's range".to_owned() };
        return Err(format!(
            "its bones reach {reach} from the root; expected at most {MAX_EXTENT:e} units to draw them"
        ));
    }
    let offset = motion.skeleton.joints().first().map_or(Vec3::ZERO, |j| j.offset);
    let root = |f: &joint_limits::Frame| (f.root_position + offset).abs().max_element();
    match motion.frames.iter().position(|f| root(f) + reach > MAX_EXTENT) {
        Some(f) => Err(format!(
            "the root of frame {f} lies {:?} units from the origin along an axis, which with the bones' reach of {reach:?} is past {MAX_EXTENT:e}; expected positions the viewer can draw",
            root(&motion.frames[f])
        )),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn missing_limits_are_an_error_not_a_crash() {
        let dir = tempfile::tempdir().unwrap();
        let missing = LimitsArg::Folder(dir.path().join("nope"));
        let s = AppState::new(&StartOptions { limits: Some(missing), ..StartOptions::default() });
        assert!(s.limits.is_none());
        assert!(s.errors[0].contains("nope") && s.errors[0].contains("no such folder"), "{:?}", s.errors);
        assert_eq!(s.joint_state(s.selected.unwrap()), JointState::Unjudged);
        assert_eq!(s.binding.joints.len(), 14);
    }

    #[test]
    fn disagreement_and_frame_without_limits_or_motion_say_why_they_are_ignored() {
        let dir = tempfile::tempdir().unwrap();
        let missing = LimitsArg::Folder(dir.path().join("nope"));
        let s = AppState::new(&StartOptions {
            limits: Some(missing),
            disagreement: true,
            frame: Some(3),
            ..StartOptions::default()
        });
        assert_eq!(
            s.errors[1..],
            [
                "--disagreement: no limits are loaded, so there is nothing to compare",
                "--frame 3: ignored, as no motion is open"
            ]
        );
    }

    #[test]
    fn a_pose_projection_names_the_joints_it_could_not_project() {
        let mut s = AppState::new(&StartOptions::default());
        let arm = s.skeleton.index_of("LeftArm").unwrap();
        s.locals[arm] = Quat::from_xyzw(f32::NAN, 0.0, 0.0, 1.0);
        s.project_pose();
        let text = &s.projection.as_ref().unwrap().text;
        assert!(text.starts_with("No joint moved; not projected: LeftArm (") && text.ends_with(')'), "{text}");
        // With a joint out of its limits as well, the one moved and the one not are both said.
        let leg = s.skeleton.index_of("RightUpLeg").unwrap();
        s.locals[leg] = Quat::from_rotation_z(3.0);
        s.project_pose();
        let text = &s.projection.as_ref().unwrap().text;
        assert!(
            text.starts_with("Projected the pose to valid: 1 joint moved, largest ")
                && text.contains("; not projected: LeftArm ("),
            "{text}"
        );
    }

    #[test]
    fn the_default_limits_are_the_shipped_paper_set() {
        let s = AppState::new(&StartOptions::default());
        assert!(s.errors.is_empty(), "{:?}", s.errors);
        assert_eq!(s.limits_label(), "shipped h36m/paper");
        assert!(s.binding.fits_as_is() && s.binding.judged().len() == 14);
        assert!(s.choices.len() >= 2);
    }

    #[test]
    fn select_and_pose_take_limited_joints_and_list_them_otherwise() {
        let s = AppState::new(&StartOptions { select: Some("Head".into()), ..StartOptions::default() });
        assert_eq!(s.selected, s.skeleton.index_of("Head"));
        for name in ["Hips", "leftarm", "Nope"] {
            let s = AppState::new(&StartOptions {
                select: Some(name.into()),
                poses: vec![(name.into(), [0.0; 3])],
                ..StartOptions::default()
            });
            assert_eq!(s.selected, s.binding.joints.first().copied(), "{name}: the first limited joint");
            let listed = format!("'{name}' is not a limited joint of the skeleton; expected one of: RightUpLeg, ");
            assert_eq!(s.errors.len(), 2, "{:?}", s.errors);
            assert!(s.errors[0].starts_with(&format!("--select: {listed}")), "{}", s.errors[0]);
            assert!(s.errors[1].starts_with(&format!("--pose: {listed}")), "{}", s.errors[1]);
            assert!(s.errors[0].contains(", LeftArm, ") && s.errors[0].ends_with(", RightHand"), "{}", s.errors[0]);
        }
    }

    #[test]
    fn sliders_set_the_local_rotation_in_the_joint_frame() {
        let dir = tempfile::tempdir().unwrap();
        let mut s = AppState::new(&StartOptions {
            limits: Some(LimitsArg::Folder(dir.path().join("none"))),
            ..StartOptions::default()
        });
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
