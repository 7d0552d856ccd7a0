//! `train export --format constraints`: per joint, the swing-twist primitive physics engines
//! offer (an elliptical swing cone about a twist axis and a twist range: Jolt's
//! `SwingTwistConstraint`, PhysX's `PxD6Joint`, Unity's `ConfigurableJoint`) fitted to the data
//! the learned limits accept, with its coverage and volume beside the learned limits'.
//!
//! # The primitive
//! In the joint frame of the limits (+y along the bone), a primitive is a frame
//! `C = S(c)·R_y(ψ)` (the cone axis `c = C·ŷ`, the twist axis of the parent side, and a roll ψ
//! that orients the ellipse) with half-angles `A` (swing about `C·x̂`) and `B` (about `C·ẑ`) and
//! a twist range `[t0, t1]`. A rotation `q` (in the joint frame) lies inside if
//! `C⁻¹·q = S(u)·T(τ)` (intrinsic swing-twist, twist about the bone) has
//! `(u1/A)² + (u2/B)² ≤ 1` and `τ ∈ [t0, t1]` (circularly). The ellipse is fitted in this
//! exponential-map form; Jolt bounds the swing quaternion's components, `sin(θ/2)·axis`, by
//! `sin(A/2)` and `sin(B/2)`, and PhysX the angles `4·atan(tan(θ/4)·axis)` by `A` and `B`: the
//! same half-angles make slightly different cones, whose coverage and volume are reported too.
//!
//! # The fit
//! The data are the frames of `--data` decomposed in each joint's frame, or, without it,
//! rotations sampled uniformly (Haar measure) from the learned look-up map's own region. The
//! objective: the smallest SO(3) volume whose coverage of the data is at least the learned
//! limits' (the discriminator's; the map's for a joint without one). For a cone axis, roll and
//! aspect ratio `B/A`, the twist range is tried at 8 × 8 pairs of lower and upper data
//! quantiles (0 to 5 % cut from each end) and the cone scaled to the smallest that covers the
//! required number of frames with twists in the range; the axis, roll and aspect are found by
//! Nelder-Mead from the data's mean bone direction and principal swing axes (140 steps), on a
//! subsample of `--fit-samples` rotations (every k-th). Where the fit covers less of all the
//! data than the target, the subsample's target is raised by the shortfall and the fit run
//! again (a few times at most, then on all the frames), so the coverage holds on every frame.
//! Volumes are exact integrals over the cone's boundary (`∫ (1 − cos θ(φ)) dφ` times the twist
//! range, over `8π²`); the learned map's is its analytic
//! volume, the discriminator's the fraction of `--volume-samples` SO(3)-uniform rotations it
//! accepts.

use crate::data;
use crate::progress;
use crate::scan::LimitsArg;
use anyhow::{Context, Result, bail};
use joint_limits::glam::{Quat, Vec3};
use joint_limits::sampling::{rng, stream, uniform_so3};
use joint_limits::{
    Composition, Format, Frame, JointModel, JointSpec, KnownSkeleton, LimitSet, MotionReader, Skeleton, SwingTwist,
    shown_path, swing_haar_density,
};
use rand::RngExt;
use rayon::prelude::*;
use std::f64::consts::PI;
use std::path::PathBuf;

/// What `train export` writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ExportFormat {
    /// Engine swing-twist constraints fitted to the limits.
    Constraints,
}

/// Arguments of `train export`.
#[derive(clap::Args, Debug, Clone)]
#[command(
    after_help = "Example:\n  cargo run --release -p train -- export --format constraints --data ../shared/data/h36m --json\n\n\
    Output: a markdown table, one row per joint in skeleton order (the data's skeleton's; without \
    --data, that of the built-in skeleton the limits bind to, else the order of their files): the fitted cone's twist axis (joint frame), swing \
    half-angles and twist range in degrees; then, in percent, its coverage (share of the rotations \
    inside, the frames of --data or else samples of the learned region: at least the learned \
    limits', the fit's target) and volume (share of SO(3): smaller is tighter); the same \
    half-angles as Jolt's and PhysX's cones read them, with their coverage and volume; the learned \
    discriminator's and look-up map's own coverage and volume; and the cone fitted to the map's \
    coverage instead. A cone well above the learned limits' volume at their coverage is a region \
    that is not cone-shaped.\n\n\
    --json: one object: limits, data, objective, and joints, one per joint: joint; twist_axis and \
    plane_axis (the cone's axis and the axis of the first half-angle, in the limits' joint frame, \
    +y along the bone); twist_axis_local, plane_axis_local, bone_axis_local, \
    bone_plane_axis_local (the parent and child sides' twist and plane axes in the joint's local \
    frame: what an engine takes); bone_twist_offset_deg (the child side's turn about the bone \
    that centres the twist range, within ±180); centre_local_xyzw (the local rotation at the \
    centre of the cone and twist range); swing_half_angles_deg [A, B] (about the plane axis, \
    then about the third axis); twist_min_deg, twist_max_deg; data_coverage and so3_volume \
    (fractions 0-1); target_coverage (the learned limits' coverage, which the fit must reach); \
    engines.jolt and engines.physx (data_coverage, so3_volume of the same half-angles in each \
    engine's cone); at_map_coverage (the cone fitted to the map's coverage, or null); learned \
    (map_coverage, map_so3_volume, net_coverage, net_so3_volume; null without a \
    discriminator); data_rotations and fit_rotations (the rotations measured and fitted on).\n\n\
    Time: a few minutes, most of it fitting (210 s on all of Human3.6M on 2 cores); progress \
    bars on stderr show the files read and the joints fitted."
)]
pub struct ExportArgs {
    /// What to export.
    #[arg(long, value_enum)]
    pub format: ExportFormat,
    /// The limits: a folder of .jlim files, or a set shipped in this binary (a method alone
    /// takes that method's set learned on the data's skeleton, Human3.6M's without --data)
    /// [default: the shipped set that fits the data's skeleton, paper first; h36m/paper without
    /// --data].
    #[arg(long, value_name = "DIR|NAME")]
    pub limits: Option<LimitsArg>,
    /// Mocap data (a file or a directory, read recursively) whose frames the primitives are
    /// fitted to; without it, rotations sampled uniformly from the limits' own look-up maps.
    #[arg(long, value_name = "PATH")]
    pub data: Option<PathBuf>,
    /// Force the format of every file of --data (h36m, cmu-expmap, bvh, asf-amc) instead of
    /// detecting it from its name and first line.
    #[arg(long = "data-format", value_name = "FORMAT", requires = "data")]
    pub data_format: Option<Format>,
    /// Rotations per joint the fit searches on (a subsample of the data, every k-th frame),
    /// 1000 to 1000000. A cone that covers less than its target of all the frames is refitted,
    /// at last on all of them: so a smaller subsample is not always faster (on Human3.6M's S1,
    /// 2000 sent three joints to a fit on all 62,094 frames).
    #[arg(long, default_value_t = 20_000, value_parser = crate::count_in(1000..=1_000_000), allow_negative_numbers = true)]
    pub fit_samples: usize,
    /// Rotations sampled per joint without --data, 1000 to 10000000.
    #[arg(long, default_value_t = 200_000, value_parser = crate::count_in(1000..=10_000_000), allow_negative_numbers = true)]
    pub region_samples: usize,
    /// SO(3)-uniform rotations per joint for the discriminator's volume, 1000 to 10000000.
    #[arg(long, default_value_t = 1_000_000, value_parser = crate::count_in(1000..=10_000_000), allow_negative_numbers = true)]
    pub volume_samples: usize,
    /// Seed of the samples.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true, value_parser = crate::seed)]
    pub seed: u64,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// A cone shape's coverage of the data and volume.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Measured {
    /// Fraction of the data inside.
    pub data_coverage: f64,
    /// Fraction of SO(3) (Haar measure) inside.
    pub so3_volume: f64,
}

/// The learned limits' figures on the same data.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Learned {
    /// Fraction of the data the look-up map accepts.
    pub map_coverage: f64,
    /// The map's SO(3) volume (analytic).
    pub map_so3_volume: f64,
    /// Fraction of the data the discriminator accepts (`None` without one).
    pub net_coverage: Option<f64>,
    /// Fraction of SO(3)-uniform rotations the discriminator accepts.
    pub net_so3_volume: Option<f64>,
}

/// The same half-angles read by each engine's cone.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct EngineShapes {
    /// Jolt: `(q_y/sin(A/2))² + (q_z/sin(B/2))² ≤ 1` on the swing quaternion.
    pub jolt: Measured,
    /// PhysX (and Unity, which runs on it), `PxJointLimitCone(yAngle = A, zAngle = B)` in a joint
    /// frame whose x is the twist axis and y the plane axis:
    /// `(4·atan(tan(θ/4)·a_y)/A)² + (4·atan(tan(θ/4)·a_z)/B)² ≤ 1`, `a` the swing's unit axis.
    pub physx: Measured,
}

/// One joint's fitted primitive.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct JointConstraint {
    /// The joint.
    pub joint: String,
    /// The cone (twist) axis of the parent side, in the limits' joint frame (+y is the bone at
    /// rest).
    pub twist_axis: [f32; 3],
    /// The axis the first half-angle swings about (the primitive's x), in the joint frame.
    pub plane_axis: [f32; 3],
    /// The cone axis and plane axis in the skeleton joint's local frame (the frame its offsets
    /// and local rotation are in; at rest the parent's).
    pub twist_axis_local: [f32; 3],
    /// See [`Self::twist_axis_local`].
    pub plane_axis_local: [f32; 3],
    /// The bone, and the child side's plane axis (the joint frame's x turned about the bone by
    /// [`Self::bone_twist_offset_deg`]), in the joint's local frame: the child side's twist and
    /// plane axes.
    pub bone_axis_local: [f32; 3],
    /// See [`Self::bone_axis_local`].
    pub bone_plane_axis_local: [f32; 3],
    /// How far the child side's frame is turned about the bone, degrees: the turn that centres
    /// the twist range on 0.
    pub bone_twist_offset_deg: f32,
    /// The local rotation `a·C·R_y(−δ)·a⁻¹` (x, y, z, w) at the centre of the cone and of the
    /// twist range: the pose to create a Unity joint in.
    pub centre_local_xyzw: [f32; 4],
    /// Half-angles `[A, B]`, degrees: swing about the plane axis, and about the third axis.
    pub swing_half_angles_deg: [f32; 2],
    /// Twist range, degrees (about the bone, from the child side's frame: centred on 0).
    pub twist_min_deg: f32,
    /// See [`Self::twist_min_deg`].
    pub twist_max_deg: f32,
    /// Fraction of the data inside the fitted primitive.
    pub data_coverage: f64,
    /// The primitive's fraction of SO(3).
    pub so3_volume: f64,
    /// The coverage the fit had to reach: the learned limits'.
    pub target_coverage: f64,
    /// The same half-angles in Jolt's and PhysX's cones.
    pub engines: EngineShapes,
    /// The primitive fitted to the look-up map's coverage instead, to compare with the map's
    /// volume.
    pub at_map_coverage: Option<Measured>,
    /// The learned limits on the same data.
    pub learned: Learned,
    /// Rotations the coverage was measured on.
    pub data_rotations: usize,
    /// Rotations the primitive was fitted on: a subsample of [`Self::data_rotations`], or all
    /// of them when no fit on the subsample reached the target and the fit on all of them
    /// covered more.
    pub fit_rotations: usize,
}

/// The output of `train export --format constraints`.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ConstraintsExport {
    /// The limits.
    pub limits: String,
    /// What the primitives were fitted to.
    pub data: String,
    /// The objective, in words.
    pub objective: &'static str,
    /// One entry per joint.
    pub joints: Vec<JointConstraint>,
}

const OBJECTIVE: &str = "the smallest SO(3) volume of an elliptical swing cone (exponential-map half-angles) and twist range whose coverage of the data is at least the learned limits' (the discriminator's, else the map's)";

/// A primitive: frame `C`, half-angles and twist range (radians).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Primitive {
    frame: Quat,
    a: f64,
    b: f64,
    t0: f64,
    t1: f64,
}

/// A rotation in a primitive's frame: `(u1, u2, τ)` of `C⁻¹·q`.
fn in_frame(c: Quat, q: Quat) -> [f64; 3] {
    let st = SwingTwist::from_unit_quat((c.conjugate() * q).normalize(), Composition::Intrinsic);
    [f64::from(st.s1), f64::from(st.s2), f64::from(st.tau)]
}

/// Whether `tau` lies in `[t0, t1]` taken circularly.
fn in_range(tau: f64, t0: f64, t1: f64) -> bool {
    (tau - t0).rem_euclid(2.0 * PI) <= t1 - t0
}

/// The cone shapes.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Shape {
    ExpMap,
    Jolt,
    Physx,
}

impl Shape {
    /// Whether the swing `(u1, u2)` lies inside the cone of half-angles `a` (about x) and `b`.
    fn inside(self, u1: f64, u2: f64, a: f64, b: f64) -> bool {
        let theta = u1.hypot(u2);
        if theta < 1e-12 {
            return true;
        }
        let (c, s) = (u1 / theta, u2 / theta);
        match self {
            Self::ExpMap => (u1 / a).powi(2) + (u2 / b).powi(2) <= 1.0,
            Self::Jolt => {
                let h = (0.5 * theta).sin();
                (h * c / (0.5 * a).sin()).powi(2) + (h * s / (0.5 * b).sin()).powi(2) <= 1.0
            }
            Self::Physx => {
                let t = (0.25 * theta).tan();
                (4.0 * (t * c).atan() / a).powi(2) + (4.0 * (t * s).atan() / b).powi(2) <= 1.0
            }
        }
    }

    /// The swing angle of the cone's boundary in direction `phi`, capped at π.
    fn boundary(self, phi: f64, a: f64, b: f64) -> f64 {
        let (c, s) = (phi.cos(), phi.sin());
        match self {
            Self::ExpMap => (1.0 / ((c / a).powi(2) + (s / b).powi(2)).sqrt()).min(PI),
            Self::Jolt => {
                let k = ((c / (0.5 * a).sin()).powi(2) + (s / (0.5 * b).sin()).powi(2)).sqrt();
                2.0 * (1.0 / k).min(1.0).asin()
            }
            Self::Physx => {
                // Inside shrinks as θ grows along a direction: bisect the crossing.
                let (mut lo, mut hi) = (0.0, PI);
                if self.inside(PI * c, PI * s, a, b) {
                    return PI;
                }
                for _ in 0..50 {
                    let mid = 0.5 * (lo + hi);
                    if self.inside(mid * c, mid * s, a, b) { lo = mid } else { hi = mid }
                }
                lo
            }
        }
    }

    /// The fraction of SO(3) inside the cone of half-angles `a`, `b` with a twist range of
    /// width `w`: `∫₀^{2π} (1 − cos θ(φ)) dφ · w / (8π²)` (Haar measure in swing-twist
    /// coordinates: `sin θ dθ dφ dτ` over `8π²`), by the midpoint rule on 2048 directions.
    fn volume(self, a: f64, b: f64, w: f64) -> f64 {
        const N: usize = 2048;
        let area: f64 = (0..N)
            .map(|i| {
                let phi = (i as f64 + 0.5) * 2.0 * PI / N as f64;
                1.0 - self.boundary(phi, a, b).cos()
            })
            .sum::<f64>()
            * 2.0
            * PI
            / N as f64;
        area * w.clamp(0.0, 2.0 * PI) / (8.0 * PI * PI)
    }
}

/// The fraction of `rotations` inside `p` read with `shape`.
fn coverage(p: &Primitive, shape: Shape, rotations: &[Quat]) -> f64 {
    let inside = rotations
        .par_iter()
        .filter(|&&q| {
            let [u1, u2, tau] = in_frame(p.frame, q);
            shape.inside(u1, u2, p.a, p.b) && in_range(tau, p.t0, p.t1)
        })
        .count();
    inside as f64 / rotations.len().max(1) as f64
}

/// The largest half-angle a fit may use: 175° (engines treat a cone of nearly 180° as free, and
/// warn that wide cones jitter).
const MAX_HALF_ANGLE: f64 = 175.0 * PI / 180.0;

/// The smallest-volume primitive with frame `frame` and aspect `ratio = B/A` that covers at
/// least `need` of `rotations` (the fit's inner problem; see the module docs), with its volume.
fn best_scale(frame: Quat, ratio: f64, rotations: &[Quat], need: usize) -> Option<(Primitive, f64)> {
    const CUTS: [f64; 8] = [0.0, 0.001, 0.002, 0.005, 0.01, 0.02, 0.03, 0.05];
    let n = rotations.len();
    if n == 0 || need == 0 || need > n {
        return None;
    }
    let mut pts: Vec<(f64, f64)> = rotations
        .iter()
        .map(|&q| {
            let [u1, u2, tau] = in_frame(frame, q);
            ((u1 * u1 + (u2 / ratio).powi(2)).sqrt(), tau)
        })
        .collect();
    // Unwrap the twists at their widest circular gap, so that a range never splits the data.
    pts.sort_by(|x, y| x.1.total_cmp(&y.1));
    let (mut gap, mut at) = (pts[0].1 + 2.0 * PI - pts[n - 1].1, 0);
    for i in 1..n {
        if pts[i].1 - pts[i - 1].1 > gap {
            (gap, at) = (pts[i].1 - pts[i - 1].1, i);
        }
    }
    pts.rotate_left(at);
    for p in &mut pts[n - at..] {
        p.1 += 2.0 * PI;
    }
    let mut buf = Vec::with_capacity(n);
    let mut best: Option<(Primitive, f64)> = None;
    for lo in CUTS {
        for hi in CUTS {
            let (i0, i1) = ((lo * n as f64) as usize, n - 1 - (hi * n as f64) as usize);
            if i1 < i0 || i1 - i0 + 1 < need {
                continue;
            }
            buf.clear();
            buf.extend(pts[i0..=i1].iter().map(|p| p.0));
            let (_, &mut scale, _) = buf.select_nth_unstable_by(need - 1, f64::total_cmp);
            let (a, b) = ((scale * 1.000_001).max(1e-6), (scale * ratio * 1.000_001).max(1e-6));
            if a.max(b) > MAX_HALF_ANGLE {
                continue;
            }
            let (t0, t1) = (pts[i0].1, pts[i1].1);
            let volume = Shape::ExpMap.volume(a, b, t1 - t0);
            if best.as_ref().is_none_or(|(_, v)| volume < *v) {
                best = Some((Primitive { frame, a, b, t0, t1 }, volume));
            }
        }
    }
    best
}

/// The frame `S(c)·R_y(ψ)` of parameters `[c1, c2, ψ, ln(B/A)]`, and the aspect.
fn frame_of(x: [f64; 4]) -> (Quat, f64) {
    let s = SwingTwist::new(x[0] as f32, x[1] as f32, 0.0).to_quat(Composition::Intrinsic);
    ((s * Quat::from_rotation_y(x[2] as f32)).normalize(), x[3].exp().clamp(0.05, 20.0))
}

/// Nelder-Mead on `f` from `start` with initial steps `step`, `iterations` times.
fn nelder_mead(f: impl Fn([f64; 4]) -> f64, start: [f64; 4], step: [f64; 4], iterations: usize) -> [f64; 4] {
    let mut simplex: Vec<([f64; 4], f64)> = (0..5)
        .map(|k| {
            let mut x = start;
            if k > 0 {
                x[k - 1] += step[k - 1];
            }
            (x, f(x))
        })
        .collect();
    let lerp = |a: [f64; 4], b: [f64; 4], t: f64| -> [f64; 4] { std::array::from_fn(|i| a[i] + t * (b[i] - a[i])) };
    for _ in 0..iterations {
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        let centroid: [f64; 4] = std::array::from_fn(|i| simplex[..4].iter().map(|s| s.0[i]).sum::<f64>() / 4.0);
        let worst = simplex[4];
        let reflected = lerp(centroid, worst.0, -1.0);
        let fr = f(reflected);
        if fr < simplex[0].1 {
            let expanded = lerp(centroid, worst.0, -2.0);
            let fe = f(expanded);
            simplex[4] = if fe < fr { (expanded, fe) } else { (reflected, fr) };
        } else if fr < simplex[3].1 {
            simplex[4] = (reflected, fr);
        } else {
            let contracted = lerp(centroid, worst.0, 0.5);
            let fc = f(contracted);
            if fc < worst.1 {
                simplex[4] = (contracted, fc);
            } else {
                let best = simplex[0].0;
                for s in &mut simplex[1..] {
                    s.0 = lerp(best, s.0, 0.5);
                    s.1 = f(s.0);
                }
            }
        }
    }
    simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
    simplex[0].0
}

/// Refits at most this many times when a fit on the subsample covers less of all the data than
/// the target.
const REFITS: usize = 6;

/// A primitive fitted by [`fit_covering`].
#[derive(Clone, Copy, Debug)]
struct Fit {
    primitive: Primitive,
    /// Its coverage of all the rotations.
    coverage: f64,
    /// How many rotations it was fitted on.
    fitted_on: usize,
}

impl Fit {
    /// Its coverage and its volume as the exp-map cone.
    fn measured(&self) -> Measured {
        let p = &self.primitive;
        Measured { data_coverage: self.coverage, so3_volume: Shape::ExpMap.volume(p.a, p.b, p.t1 - p.t0) }
    }
}

/// The fitted primitive for `rotations` (joint frame) that covers `target` of them: fitted on a
/// subsample, refitted with the subsample's target raised by the shortfall on all of them,
/// and, if that still falls short, fitted on all of them. A refit that finds no cone (one
/// would need half-angles past [`MAX_HALF_ANGLE`]) keeps the last cone found, whose coverage
/// the output reports.
fn fit_covering(rotations: &[Quat], target: f64, fit_samples: usize) -> Option<Fit> {
    let measured = |primitive: Primitive, fitted_on: usize| Fit {
        primitive,
        coverage: coverage(&primitive, Shape::ExpMap, rotations),
        fitted_on,
    };
    let sub = subsample_len(rotations.len(), fit_samples);
    let mut aim = target;
    let mut best = measured(fit(rotations, aim, fit_samples)?, sub);
    for _ in 0..REFITS {
        if best.coverage >= target || aim >= 1.0 {
            break;
        }
        aim = (aim + (target - best.coverage)).min(1.0);
        let Some(q) = fit(rotations, aim, fit_samples) else { break };
        best = measured(q, sub);
    }
    if best.coverage >= target {
        return Some(best);
    }
    let all = fit(rotations, target, rotations.len()).map(|q| measured(q, rotations.len()));
    Some(all.filter(|f| f.coverage > best.coverage).unwrap_or(best))
}

/// The stride [`fit`] takes through `n` rotations to keep about `fit_samples` of them.
fn subsample_stride(n: usize, fit_samples: usize) -> usize {
    n.div_ceil(fit_samples.max(1)).max(1)
}

/// How many of `n` rotations [`fit`] keeps for `fit_samples`.
fn subsample_len(n: usize, fit_samples: usize) -> usize {
    n.div_ceil(subsample_stride(n, fit_samples))
}

/// The fitted primitive for a subsample of `rotations` (joint frame) at coverage `target` of
/// the subsample.
fn fit(rotations: &[Quat], target: f64, fit_samples: usize) -> Option<Primitive> {
    let sub: Vec<Quat> = rotations.iter().step_by(subsample_stride(rotations.len(), fit_samples)).copied().collect();
    let need = ((target * sub.len() as f64).ceil() as usize).clamp(1, sub.len());
    // Start: the mean bone direction, and the principal axes of the swings about it.
    let mean = sub.iter().fold(Vec3::ZERO, |m, q| m + *q * Vec3::Y).normalize_or(Vec3::Y);
    let arc = SwingTwist::from_quat(Quat::from_rotation_arc(Vec3::Y, mean), Composition::Intrinsic).ok()?;
    let (c1, c2) = (f64::from(arc.s1), f64::from(arc.s2));
    let (frame, _) = frame_of([c1, c2, 0.0, 0.0]);
    let (mut sxx, mut szz, mut sxz) = (0.0, 0.0, 0.0);
    for &q in &sub {
        let [u1, u2, _] = in_frame(frame, q);
        (sxx, szz, sxz) = (sxx + u1 * u1, szz + u2 * u2, sxz + u1 * u2);
    }
    // R_y(ψ) turns the frame's x towards −z: the principal axis at angle φ from x (towards
    // +z) becomes the primitive's x for ψ = −φ.
    let phi = 0.5 * (2.0 * sxz).atan2(sxx - szz);
    let (l1, l2) = {
        let (m, d) = (0.5 * (sxx + szz), (0.25 * (sxx - szz).powi(2) + sxz * sxz).sqrt());
        ((m + d).max(1e-12), (m - d).max(1e-12))
    };
    let objective = |x: [f64; 4]| {
        let (frame, ratio) = frame_of(x);
        best_scale(frame, ratio, &sub, need).map_or(f64::INFINITY, |(_, v)| v)
    };
    let starts = [[c1, c2, -phi, 0.5 * (l2 / l1).ln()], [c1, c2, phi, 0.5 * (l2 / l1).ln()], [0.0, 0.0, 0.0, 0.0]];
    let best = starts
        .into_iter()
        .map(|s| nelder_mead(objective, s, [0.1, 0.1, 0.3, 0.3], 140))
        .min_by(|a, b| objective(*a).total_cmp(&objective(*b)))?;
    let (frame, ratio) = frame_of(best);
    best_scale(frame, ratio, &sub, need).map(|(p, _)| p)
}

/// `n` rotations (joint frame) uniform in Haar measure over `model`'s look-up map region.
///
/// The Haar density in the swing chart is `sin θ / θ` (`θ = |(s1, s2)|`), uniform in twist. A
/// bin is drawn in proportion to its area times its twist length times the density's largest
/// value over the bin (at its point nearest the origin), and a point uniform in the bin is kept
/// with probability density / that largest value, else everything is drawn again: exact
/// rejection sampling under a piecewise-constant envelope.
fn region_samples(model: &JointModel, n: usize, seed: u64) -> Vec<Quat> {
    let map = model.map();
    let grid = map.grid();
    let clipped = |[lo, hi]: [f32; 2]| (hi.min(std::f32::consts::PI) - lo.max(-std::f32::consts::PI)).max(0.0);
    // Per valid bin: its envelope (the density's largest value over it) and weight.
    let bins: Vec<(usize, f64, f64)> = map
        .valid_bins()
        .map(|(b, iv)| {
            let (i1, i2) = grid.axes_of(b);
            let (c1, c2) = grid.corner_deg(i1, i2);
            let (w1, w2) = grid.size_deg(i1, i2);
            let nearest = |c: f32, w: f32| f64::from(0f32.clamp(c, c + w)).to_radians();
            let envelope = swing_haar_density(nearest(c1, w1).hypot(nearest(c2, w2)));
            let twist: f64 = iv.iter().map(|&i| f64::from(clipped(i))).sum();
            (b, envelope, f64::from(w1) * f64::from(w2) * envelope * twist)
        })
        .filter(|&(_, _, w)| w > 0.0)
        .collect();
    let total: f64 = bins.iter().map(|b| b.2).sum();
    if bins.is_empty() {
        return Vec::new();
    }
    let mut acc = 0.0;
    let cumulative: Vec<f64> = bins
        .iter()
        .map(|b| {
            acc += b.2 / total;
            acc
        })
        .collect();
    let mut rng = stream(seed, 7);
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let u: f64 = rng.random();
        let (b, envelope, _) = bins[cumulative.partition_point(|&c| c < u).min(bins.len() - 1)];
        let (i1, i2) = grid.axes_of(b);
        let (c1, c2) = grid.corner_deg(i1, i2);
        let (w1, w2) = grid.size_deg(i1, i2);
        let s1 = (c1 + rng.random_range(0.0..w1)).to_radians();
        let s2 = (c2 + rng.random_range(0.0..w2)).to_radians();
        if rng.random::<f64>() * envelope > swing_haar_density(f64::from(s1).hypot(f64::from(s2))) {
            continue;
        }
        let iv = map.bin_intervals(b);
        let mut pick = rng.random_range(0.0..iv.iter().map(|&i| clipped(i)).sum::<f32>());
        let mut tau = 0.0;
        for &i in iv {
            let len = clipped(i);
            if pick <= len {
                tau = i[0].max(-std::f32::consts::PI) + pick;
                break;
            }
            pick -= len;
        }
        let st = SwingTwist::new(s1, s2, tau);
        if map.is_valid(st) {
            out.push(st.to_quat(model.composition()));
        }
    }
    out
}

/// Every frame of `files`, per bound joint of the data's skeleton: rotations in each joint's
/// frame, not normalised (unit up to the readers' rounding), files read in parallel, in file
/// order.
fn data_rotations(
    files: &[PathBuf],
    format: Option<Format>,
    skeleton: &Skeleton,
    models: &[(usize, JointModel)],
) -> Result<Vec<Vec<Quat>>> {
    let specs: Vec<JointSpec> = models.iter().map(|(_, m)| m.spec().clone()).collect();
    let skeleton_len = skeleton.len();
    let bar = progress::bar(files.len() as u64, "files", "reading mocap");
    let per_file: Vec<Vec<Vec<Quat>>> = files
        .par_iter()
        .map(|path| {
            // The joints are indexed by the first file's skeleton: a file whose limited joints
            // lie elsewhere would have its rotations read as the wrong joints.
            let (mut reader, decomposition) = data::open_matching(path, format, &files[0], &specs)?;
            if reader.skeleton().len() != skeleton_len
                || decomposition.joints().iter().map(|j| j.0).ne(models.iter().map(|(j, _)| *j))
            {
                bail!(
                    "{}: its skeleton differs from that of {}; read one data set at a time",
                    shown_path(path),
                    shown_path(&files[0])
                );
            }
            let mut frame = Frame::default();
            let mut out = vec![Vec::new(); models.len()];
            while reader.next_frame(&mut frame)? {
                for (k, (j, m)) in models.iter().enumerate() {
                    let Some(&local) = frame.rotations.get(*j) else {
                        bail!("{}: a frame without joint {}", shown_path(path), m.joint());
                    };
                    // Kept as the binding decomposes it, so that the learned limits' coverage
                    // is the one `train eval` measures; readers give finite rotations, and one
                    // that does not decompose would be skipped.
                    let q = m.frame().to_joint(local);
                    if SwingTwist::from_quat(q, m.composition()).is_ok() {
                        out[k].push(q);
                    }
                }
            }
            bar.inc(1);
            Ok(out)
        })
        .collect::<Result<_>>()?;
    bar.finish_and_clear();
    let mut all = vec![Vec::new(); models.len()];
    for file in per_file {
        for (a, f) in all.iter_mut().zip(file) {
            a.extend(f);
        }
    }
    Ok(all)
}

/// The learned limits' coverage of `rotations` (joint frame) by the map and the discriminator.
fn learned_coverage(model: &JointModel, rotations: &[Quat]) -> (f64, Option<f64>) {
    let comp = model.composition();
    let st: Vec<SwingTwist> = rotations.iter().filter_map(|&q| SwingTwist::from_quat(q, comp).ok()).collect();
    let n = rotations.len().max(1) as f64;
    let map = st.iter().filter(|&&s| model.map().is_valid(s)).count() as f64 / n;
    let net = model.discriminator().map(|d| {
        let mut valid = vec![false; st.len()];
        d.classify(&st, &mut valid);
        valid.iter().filter(|&&v| v).count() as f64 / n
    });
    (map, net)
}

/// The discriminator's fraction of `n` SO(3)-uniform rotations.
fn net_volume(model: &JointModel, n: usize, seed: u64) -> Option<f64> {
    let d = model.discriminator()?;
    let mut rng = rng(seed);
    let mut accepted = 0usize;
    let mut st = Vec::with_capacity(65_536);
    let mut valid = vec![false; 65_536];
    let mut left = n;
    while left > 0 {
        let k = left.min(65_536);
        st.clear();
        // SO(3)-uniform rotations are uniform in any frame: decompose them with the model's
        // composition directly.
        st.extend((0..k).map(|_| {
            let q = uniform_so3(&mut rng).to_quat(Composition::Intrinsic);
            SwingTwist::from_unit_quat(q, model.composition())
        }));
        d.classify(&st, &mut valid[..k]);
        accepted += valid[..k].iter().filter(|&&v| v).count();
        left -= k;
    }
    Some(accepted as f64 / n.max(1) as f64)
}

/// The turn δ of the child side's frame about the bone that centres the twist range `[t0, t1]`
/// on 0 (the twist of `C⁻¹·q·R_y(δ)` is `τ + δ`, taken circularly), so that every engine takes
/// it as `[(t0 − t1)/2, (t1 − t0)/2]`, within ±180°; δ itself within ±180°, as a whole turn more
/// is the same frame.
fn centring_turn(t0: f64, t1: f64) -> f64 {
    (-0.5 * (t0 + t1) + PI).rem_euclid(2.0 * PI) - PI
}

/// The fewest rotations a joint's cone is fitted to: below, a fit follows a handful of frames
/// (one frame gives a cone and twist range of zero size, a locked joint) and is no limit.
pub const MIN_ROTATIONS: usize = 100;

/// Fits one joint.
fn joint_constraint(model: &JointModel, rotations: &[Quat], args: &ExportArgs, seed: u64) -> Result<JointConstraint> {
    if rotations.len() < MIN_ROTATIONS {
        bail!(
            "{}: {} to fit a cone to, and a fit needs at least {MIN_ROTATIONS}; pass more data",
            model.joint(),
            joint_limits::counted(rotations.len(), "rotation")
        );
    }
    let (map_coverage, net_coverage) = learned_coverage(model, rotations);
    let target = net_coverage.unwrap_or(map_coverage);
    let fitted = fit_covering(rotations, target, args.fit_samples)
        .with_context(|| format!("{}: the fit found no primitive", model.joint()))?;
    let p = fitted.primitive;
    let measure = |shape: Shape| Measured {
        data_coverage: coverage(&p, shape, rotations),
        so3_volume: shape.volume(p.a, p.b, p.t1 - p.t0),
    };
    let exp_map = fitted.measured();
    // Without a discriminator the target was the map's coverage already: the same fit.
    let at_map = if net_coverage.is_none() {
        Some(exp_map)
    } else {
        fit_covering(rotations, map_coverage, args.fit_samples).map(|m| m.measured())
    };
    let a = model.frame().align();
    let (twist, plane) = (p.frame * Vec3::Y, p.frame * Vec3::X);
    let delta = centring_turn(p.t0, p.t1);
    let centre = (a * p.frame * Quat::from_rotation_y(-delta as f32) * a.conjugate()).normalize();
    Ok(JointConstraint {
        joint: model.joint().to_owned(),
        twist_axis: twist.to_array(),
        plane_axis: plane.to_array(),
        twist_axis_local: (a * twist).to_array(),
        plane_axis_local: (a * plane).to_array(),
        bone_axis_local: (a * Vec3::Y).to_array(),
        bone_plane_axis_local: (a * (Quat::from_rotation_y(delta as f32) * Vec3::X)).to_array(),
        bone_twist_offset_deg: delta.to_degrees() as f32,
        centre_local_xyzw: centre.to_array(),
        swing_half_angles_deg: [p.a.to_degrees() as f32, p.b.to_degrees() as f32],
        twist_min_deg: (0.5 * (p.t0 - p.t1)).to_degrees() as f32,
        twist_max_deg: (0.5 * (p.t1 - p.t0)).to_degrees() as f32,
        data_coverage: exp_map.data_coverage,
        so3_volume: exp_map.so3_volume,
        target_coverage: target,
        engines: EngineShapes { jolt: measure(Shape::Jolt), physx: measure(Shape::Physx) },
        at_map_coverage: at_map,
        learned: Learned {
            map_coverage,
            map_so3_volume: model.map().so3_volume(),
            net_coverage,
            net_so3_volume: net_volume(model, args.volume_samples, seed),
        },
        data_rotations: rotations.len(),
        fit_rotations: fitted.fitted_on,
    })
}

/// Fits every joint of the limits.
///
/// # Errors
/// If the data or the limits cannot be read, or do not fit each other.
pub fn export(args: &ExportArgs) -> Result<ConstraintsExport> {
    // `order`, the joints' order in the output: the data's skeleton's (the bound models'), or
    // without data the first built-in skeleton's that the whole set binds to (else the set's own).
    let (label, data, models, rotations, order) = match &args.data {
        Some(path) => {
            let files = data::find_files(path)?;
            let skeleton = MotionReader::open(&files[0], args.data_format)?.skeleton().clone();
            let (arg, bound) = match &args.limits {
                Some(arg) => {
                    let (arg, set) = arg.load_for(&skeleton)?;
                    let bound = set
                        .bind(&skeleton)
                        .with_context(|| format!("--limits {} cannot judge {}", arg.label(), shown_path(&files[0])))?;
                    (arg, bound)
                }
                None => {
                    let (arg, _, bound) = joint_limits::shipped::default_for(&skeleton)?;
                    (arg, bound)
                }
            };
            let models: Vec<(usize, JointModel)> =
                bound.joints().iter().map(|j| (j.index(), j.model().clone())).collect();
            let rotations = data_rotations(&files, args.data_format, &skeleton, &models)?;
            (arg.label(), format!("frames of {} ({} files)", path.display(), files.len()), models, rotations, None)
        }
        None => {
            let arg = args.limits.clone().unwrap_or_else(crate::pipeline::shipped_maps);
            let set = arg.load()?;
            let models: Vec<(usize, JointModel)> = set.models().cloned().enumerate().collect();
            let rotations = models
                .par_iter()
                .map(|(k, m)| region_samples(m, args.region_samples, args.seed.wrapping_add(*k as u64)))
                .collect();
            (
                arg.label(),
                format!(
                    "{} rotations per joint uniform (Haar measure) over each look-up map's region",
                    args.region_samples
                ),
                models,
                rotations,
                built_in_order(&set),
            )
        }
    };
    let bar = progress::bar(models.len() as u64, "joints", "fitting cones");
    let mut joints: Vec<JointConstraint> = models
        .par_iter()
        .zip(&rotations)
        .enumerate()
        .map(|(k, ((_, m), r))| {
            let fitted = joint_constraint(m, r, args, args.seed.wrapping_add(1000 + k as u64));
            bar.inc(1);
            fitted
        })
        .collect::<Result<_>>()?;
    bar.finish_and_clear();
    // Sorted after the fit, so that each joint keeps the seed of its place in the set.
    if let Some(order) = order {
        joints.sort_by_key(|j| order.iter().position(|n| *n == j.joint));
    }
    Ok(ConstraintsExport { limits: label, data, objective: OBJECTIVE, joints })
}

/// The joint names of `set` in the order of the first built-in skeleton it binds to (a set
/// binds whole or not at all), or `None` if it binds to none.
fn built_in_order(set: &LimitSet) -> Option<Vec<String>> {
    KnownSkeleton::ALL.iter().find_map(|k| {
        let bound = set.bind(&k.skeleton()).ok()?;
        Some(bound.joints().iter().map(|j| j.model().joint().to_owned()).collect())
    })
}

/// Runs `train export`: a markdown table, or JSON with `--json`, on stdout.
///
/// # Errors
/// As [`export`].
pub fn run(args: &ExportArgs) -> Result<()> {
    match args.format {
        ExportFormat::Constraints => {}
    }
    use std::fmt::Write as _;
    let e = export(args)?;
    if args.json {
        return crate::print(format_args!("{}\n", serde_json::to_string(&e)?));
    }
    let mut t = format!("Engine constraints fitted to `{}` ({}); percentages.\n\n", e.limits, e.data);
    t.push_str(
        "| joint | twist axis (joint frame) | half-angles ° | twist ° | coverage | volume | Jolt cov / vol | PhysX cov / vol | learned net cov / vol | learned map cov / vol | fit at the map's coverage: cov / vol |\n",
    );
    t.push_str("|---|---|---|---|---:|---:|---:|---:|---:|---:|---:|\n");
    // A coverage short of every rotation never reads 100.00, as in `train eval`.
    let pct = crate::eval::accepted_percent;
    let opt = |v: Option<f64>| v.map_or_else(|| "–".to_owned(), pct);
    for j in &e.joints {
        let [x, y, z] = j.twist_axis;
        writeln!(
            t,
            "| {} | ({x:.3}, {y:.3}, {z:.3}) | {:.1}, {:.1} | [{:.1}, {:.1}] | {} | {} | {} / {} | {} / {} | {} / {} | {} / {} | {} / {} |",
            j.joint,
            j.swing_half_angles_deg[0],
            j.swing_half_angles_deg[1],
            j.twist_min_deg,
            j.twist_max_deg,
            pct(j.data_coverage),
            pct(j.so3_volume),
            pct(j.engines.jolt.data_coverage),
            pct(j.engines.jolt.so3_volume),
            pct(j.engines.physx.data_coverage),
            pct(j.engines.physx.so3_volume),
            opt(j.learned.net_coverage),
            opt(j.learned.net_so3_volume),
            pct(j.learned.map_coverage),
            pct(j.learned.map_so3_volume),
            opt(j.at_map_coverage.map(|m| m.data_coverage)),
            opt(j.at_map_coverage.map(|m| m.so3_volume)),
        )
        .expect("writing to a String");
    }
    writeln!(t, "\nObjective: {}.", e.objective).expect("writing to a String");
    crate::print(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_learned_coverage_is_the_one_eval_measures() {
        // The paper map's twist bounds are extremes of these very frames: a frame on a bound
        // is accepted or not by the last bit of its decomposition, so export must decompose
        // it as the binding does.
        let s1 = data::shared_data_dir().join("h36m/S1");
        if !s1.exists() {
            assert!(std::env::var("CI").as_deref() != Ok("true"), "{} is missing: set JOINT_LIMITS_DATA", s1.display());
            eprintln!("skipping: {} not found (set JOINT_LIMITS_DATA)", s1.display());
            return;
        }
        let limits: LimitsArg = "h36m/paper".parse().unwrap();
        let eval = crate::eval::evaluate(&crate::scan::JudgedData::new(&s1, Some(limits.clone())), 1000, 1).unwrap();
        let files = data::find_files(&s1).unwrap();
        let bound = limits.load().unwrap().bind(&joint_limits::Skeleton::h36m()).unwrap();
        let models: Vec<(usize, JointModel)> = bound.joints().iter().map(|j| (j.index(), j.model().clone())).collect();
        let rotations = data_rotations(&files, None, &joint_limits::Skeleton::h36m(), &models).unwrap();
        assert_eq!(eval.joints.len(), models.len());
        for ((e, (_, m)), r) in eval.joints.iter().zip(&models).zip(&rotations) {
            let (map, net) = learned_coverage(m, r);
            assert_eq!((m.joint(), r.len() as u64), (e.joint.as_str(), e.frames));
            assert_eq!(map, e.map_accept, "{}", e.joint);
            // The discriminators run through two SIMD paths (whole poses, batches): a frame at
            // p = 0.5 to the last bit may fall apart.
            let (a, b) = (net.unwrap(), e.net_accept.unwrap());
            assert!((a - b).abs() * e.frames as f64 <= 1.0, "{}: {a} vs {b}", e.joint);
        }
    }

    #[test]
    fn region_samples_are_uniform_in_haar_measure() {
        // Against an independent estimate: SO(3)-uniform rotations that the map accepts. The
        // mean swing angle tells a Haar-weighted sample from one weighted by sin²θ/θ² (the
        // density applied twice), which leans towards small swings.
        let set = "h36m/paper".parse::<LimitsArg>().expect("a shipped set").load().expect("loads");
        let model = set.models().find(|m| m.joint() == "RightArm").expect("RightArm");
        let comp = model.composition();
        let theta = |q: &Quat| {
            let st = SwingTwist::from_unit_quat(*q, comp);
            f64::from(st.s1).hypot(f64::from(st.s2))
        };
        let mut rng = rng(4);
        let inside: Vec<f64> = (0..1_000_000)
            .map(|_| uniform_so3(&mut rng))
            .filter(|&st| model.map().is_valid(st))
            .map(|st| f64::from(st.s1).hypot(f64::from(st.s2)))
            .collect();
        let sampled: Vec<f64> = region_samples(model, 40_000, 3).iter().map(theta).collect();
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let sd = |v: &[f64]| (v.iter().map(|x| (x - mean(v)).powi(2)).sum::<f64>() / v.len() as f64).sqrt();
        let se = (sd(&inside).powi(2) / inside.len() as f64 + sd(&sampled).powi(2) / sampled.len() as f64).sqrt();
        let (a, b) = (mean(&inside), mean(&sampled));
        assert!(inside.len() > 20_000, "{} rotations inside", inside.len());
        assert!(
            (a - b).abs() < 4.0 * se,
            "mean swing {a:.4} (SO(3)-uniform, accepted) against {b:.4} (sampled), se {se:.4}"
        );
    }

    #[test]
    fn cone_volumes_are_the_integrals() {
        // A round cone of half-angle α with a full twist range: the spherical cap's share of
        // the sphere, (1 − cos α)/2.
        for alpha in [0.3f64, 1.0, 2.0] {
            for shape in [Shape::ExpMap, Shape::Jolt] {
                let v = shape.volume(alpha, alpha, 2.0 * PI);
                assert!((v - 0.5 * (1.0 - alpha.cos())).abs() < 1e-6, "{shape:?} {alpha}: {v}");
            }
        }
        // Every shape's integral against the fraction of 400,000 SO(3)-uniform rotations inside
        // (PhysX's cone of equal half-angles is not round: 4·atan(tan(θ/4)·cos φ) ≠ θ·cos φ).
        let mut rng = rng(2);
        let rotations: Vec<Quat> =
            (0..400_000).map(|_| uniform_so3(&mut rng).to_quat(Composition::Intrinsic)).collect();
        for shape in [Shape::ExpMap, Shape::Jolt, Shape::Physx] {
            let p = Primitive { frame: Quat::IDENTITY, a: 0.9, b: 1.6, t0: -1.0, t1: 0.5 };
            let (v, mc) = (shape.volume(p.a, p.b, p.t1 - p.t0), coverage(&p, shape, &rotations));
            let sd = (v * (1.0 - v) / 400_000.0).sqrt();
            assert!((v - mc).abs() < 4.0 * sd, "{shape:?}: integral {v}, sampled {mc}");
        }
        // The whole swing disk and twist range is all of SO(3).
        assert!((Shape::ExpMap.volume(PI, PI, 2.0 * PI) - 1.0).abs() < 1e-9);
        // The shapes agree on their principal axes and differ between them.
        for shape in [Shape::Jolt, Shape::Physx] {
            assert!(
                (shape.boundary(0.0, 0.5, 1.2) - 0.5).abs() < 1e-9
                    && (shape.boundary(0.5 * PI, 0.5, 1.2) - 1.2).abs() < 1e-9
            );
            assert!((shape.boundary(0.7, 0.5, 1.2) - Shape::ExpMap.boundary(0.7, 0.5, 1.2)).abs() > 1e-4);
        }
    }

    #[test]
    fn the_child_side_s_turn_is_within_half_a_turn() {
        assert!((centring_turn(-0.5, 0.3) - 0.1).abs() < 1e-12);
        // A range across ±180° (circular, t1 past π): centred by a turn within ±180°.
        let d = centring_turn(2.8, 3.6);
        assert!((d - (2.0 * PI - 3.2)).abs() < 1e-12, "{d}");
        assert!((centring_turn(-6.0, -5.0) - (5.5 - 2.0 * PI)).abs() < 1e-12);
        // The range the fit keeps past 2π: each end, turned by δ, is the centred end taken
        // circularly, which the exported range [(t0 − t1)/2, (t1 − t0)/2] is.
        let (t0, t1) = (266.19_f64.to_radians(), 346.19_f64.to_radians());
        let d = centring_turn(t0, t1);
        assert!((d.to_degrees() - 53.81).abs() < 1e-9, "{}", d.to_degrees());
        for (end, centred) in [(t0, 0.5 * (t0 - t1)), (t1, 0.5 * (t1 - t0))] {
            let turned = (end + d + PI).rem_euclid(2.0 * PI) - PI;
            assert!((turned - centred).abs() < 1e-9, "{turned} vs {centred}");
        }
    }

    #[derive(clap::Parser)]
    struct Cli {
        #[command(flatten)]
        export: ExportArgs,
    }

    fn export_args() -> ExportArgs {
        <Cli as clap::Parser>::parse_from(["x", "--format", "constraints"]).export
    }

    #[test]
    fn the_data_s_format_is_forced_only_with_data() {
        let parse =
            |args: &[&str]| <Cli as clap::Parser>::try_parse_from([&["x", "--format", "constraints"], args].concat());
        let e = parse(&["--data-format", "bvh"]).err().unwrap().to_string();
        assert!(e.contains("required arguments were not provided") && e.contains("--data <PATH>"), "{e}");
        assert_eq!(parse(&["--data", "d", "--data-format", "bvh"]).unwrap().export.data_format, Some(Format::Bvh));
    }

    #[test]
    fn too_few_rotations_or_mixed_skeletons_are_refused() {
        let set = "h36m/paper".parse::<LimitsArg>().unwrap().load().unwrap();
        let head = set.get("Head").unwrap();
        let e = joint_constraint(head, &[Quat::IDENTITY; 99], &export_args(), 1).unwrap_err().to_string();
        assert_eq!(e, "Head: 99 rotations to fit a cone to, and a fit needs at least 100; pass more data");
        // A CMU file beside a Human3.6M one: its rotations would be read as the wrong joints.
        let root = tempfile::tempdir().unwrap();
        let row = |columns: usize| vec!["0"; columns].join(",") + "\n";
        let (h36m, cmu) = (root.path().join("a.txt"), root.path().join("b.txt"));
        std::fs::write(&h36m, row(99).repeat(3)).unwrap();
        std::fs::write(&cmu, row(117).repeat(3)).unwrap();
        let bound = set.bind(&Skeleton::h36m()).unwrap();
        let models: Vec<(usize, JointModel)> = bound.joints().iter().map(|j| (j.index(), j.model().clone())).collect();
        let e = data_rotations(&[h36m.clone(), cmu.clone()], None, &Skeleton::h36m(), &models).unwrap_err().to_string();
        assert_eq!(
            e,
            format!(
                "{}: its skeleton differs from that of {} (RightUpLeg: its parent is RHipJoint, the limits were learned with Hips); read one data set at a time",
                cmu.display(),
                h36m.display()
            )
        );
    }

    #[test]
    fn without_data_the_joints_come_in_the_order_of_the_skeleton_the_limits_were_learned_on() {
        for (name, skeleton) in [("cmu/paper", Skeleton::cmu_expmap()), ("h36m/paper", Skeleton::h36m())] {
            let set = name.parse::<LimitsArg>().unwrap().load().unwrap();
            let order = built_in_order(&set).expect("a shipped set binds to its skeleton");
            let index: Vec<usize> = order.iter().map(|n| skeleton.index_of(n).expect("a joint of it")).collect();
            assert!(index.is_sorted(), "{name}: {order:?}");
            assert_eq!(order.len(), set.len(), "{name}");
            // The set's own order is its files' (by name), which is not the skeleton's.
            assert!(set.models().map(JointModel::joint).ne(order.iter().map(String::as_str)), "{name}");
        }
        let mut args = export_args();
        (args.limits, args.region_samples, args.fit_samples, args.volume_samples) =
            (Some("cmu/paper".parse().unwrap()), 1000, 1000, 1000);
        let set = args.limits.as_ref().unwrap().load().unwrap();
        let joints: Vec<String> = export(&args).unwrap().joints.into_iter().map(|j| j.joint).collect();
        assert_eq!(Some(joints), built_in_order(&set));
    }

    #[test]
    fn a_sampled_cone_is_recovered() {
        // Rotations uniform inside a known tilted primitive: the fit covers them with a
        // volume near the primitive's own.
        let truth = Primitive {
            frame: (SwingTwist::new(0.3, -0.2, 0.0).to_quat(Composition::Intrinsic) * Quat::from_rotation_y(0.4))
                .normalize(),
            a: 0.6,
            b: 0.25,
            t0: -0.5,
            t1: 0.3,
        };
        let mut rng = rng(4);
        let mut samples = Vec::new();
        while samples.len() < 20_000 {
            let q = uniform_so3(&mut rng).to_quat(Composition::Intrinsic);
            let [u1, u2, tau] = in_frame(truth.frame, q);
            if Shape::ExpMap.inside(u1, u2, truth.a, truth.b) && in_range(tau, truth.t0, truth.t1) {
                samples.push(q);
            }
        }
        let p = fit(&samples, 0.98, 20_000).unwrap();
        let cov = coverage(&p, Shape::ExpMap, &samples);
        let (v, v_true) =
            (Shape::ExpMap.volume(p.a, p.b, p.t1 - p.t0), Shape::ExpMap.volume(truth.a, truth.b, truth.t1 - truth.t0));
        assert!(cov >= 0.979, "coverage {cov}");
        assert!(v <= 1.05 * v_true, "volume {v} vs the truth's {v_true}");
        let axis = p.frame * Vec3::Y;
        assert!(axis.angle_between(truth.frame * Vec3::Y) < 0.05, "{axis}");
        // Fitted on every 10th rotation only, the coverage of all of them is short of the
        // target; the refits make it hold on all of them, at a similar volume.
        let (some, t) = (&samples[..5000], 0.93);
        let alone = coverage(&fit(some, t, 500).unwrap(), Shape::ExpMap, some);
        assert!(alone < t, "the subsample's fit covers {alone}: the refits are not exercised");
        let got = fit_covering(some, t, 500).unwrap();
        let p = got.primitive;
        let covered = coverage(&p, Shape::ExpMap, some);
        assert!(covered >= t, "{covered}");
        assert_eq!(got.coverage, covered);
        // What it reports it was fitted on is the subsample the refits use, or all of them.
        assert_eq!(subsample_len(some.len(), 500), 500);
        assert!(got.fitted_on == 500 || got.fitted_on == some.len(), "{}", got.fitted_on);
        // A target the subsample's fit already meets on every rotation: fitted on the subsample.
        let easy = fit_covering(some, 0.5, 500).unwrap();
        assert!(easy.coverage >= 0.5, "{}", easy.coverage);
        assert_eq!(easy.fitted_on, 500);
        // Asked for every rotation, a subsample cannot promise it: the last fit is on all.
        let all = fit_covering(some, 1.0, 500).unwrap();
        assert_eq!((all.fitted_on, all.coverage), (some.len(), 1.0));
        assert!(Shape::ExpMap.volume(p.a, p.b, p.t1 - p.t0) <= 1.05 * v_true);
    }
}
