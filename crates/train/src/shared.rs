//! Two sets of limits compared on the joints the built-in skeletons share (the hips and the
//! shoulders), in the joint frames of one of them: a set learned on the other skeleton judges a
//! rotation once it is retargeted ([`Retarget`]), as `train eval --retarget` judges frames.
//!
//! A rotation `q` of shared joint `J` in the viewing skeleton is the pose with every other joint
//! at rest and `J` at `q`; the sets' verdicts on it are compared per swing bin (a bin is allowed
//! by a set when some twist at its centre is) and over SO(3) (uniform rotations). Retargeting
//! preserves the Haar measure, so the volumes are each set's own.

use anyhow::{Context, Result, bail};
use joint_limits::glam::Quat;
use joint_limits::sampling::{rng, uniform_so3};
use joint_limits::{Composition, JointFrame, JointModel, KnownSkeleton, LimitSet, Retarget, SHARED_JOINTS, SwingTwist};
use plotters::prelude::*;
use rayon::prelude::*;

/// Edge of the swing bins compared, degrees.
pub const BIN_DEG: f32 = 2.0;
/// Twists tried at each swing bin's centre, evenly over `[−180°, 180°)`.
pub const TWISTS: usize = 36;

/// One set's limits of one shared joint, judging rotations of the viewing skeleton.
struct Judged<'a> {
    model: &'a JointModel,
    /// The retargeting from the viewing skeleton, when the set was learned on the other one, and
    /// the joint's index in that other skeleton.
    retarget: Option<(Retarget, usize)>,
}

impl Judged<'_> {
    /// Whether the limits accept `q`, the joint's local rotation in the viewing skeleton
    /// (`pose`: the viewing skeleton's rest pose, scratch for the retargeting).
    fn accepts(&self, q: Quat, joint: usize, pose: &mut [Quat], out: &mut Vec<Quat>) -> bool {
        let local = match &self.retarget {
            None => q,
            Some((r, target)) => {
                pose[joint] = q;
                r.retarget_into(pose, out);
                pose[joint] = Quat::IDENTITY;
                out[*target]
            }
        };
        self.model.swing_twist(local).is_some_and(|st| self.model.map().is_valid(st))
    }
}

/// The comparison of two sets on one shared joint.
#[derive(Clone, Debug, PartialEq)]
pub struct SharedJoint {
    /// The joint's name (alike in both skeletons).
    pub joint: String,
    /// Share of SO(3) the first set accepts.
    pub volume_a: f64,
    /// Share of SO(3) the second set accepts.
    pub volume_b: f64,
    /// Share of SO(3) both accept.
    pub volume_both: f64,
    /// Swing bins allowed by either set, `(s1, s2)` of the bin's lower corner in degrees in the
    /// viewing skeleton's joint frame, with which sets allow it: 1 the first, 2 the second, 3 both.
    pub bins: Vec<(f32, f32, u8)>,
}

/// Compares `a` and `b` on every shared joint both hold, in `view`'s joint frames, the volumes
/// from `samples` uniform rotations drawn from `seed`.
///
/// # Errors
/// If a set fits neither built-in skeleton, or the two share no joint.
pub fn compare(a: &LimitSet, b: &LimitSet, view: KnownSkeleton, samples: usize, seed: u64) -> Result<Vec<SharedJoint>> {
    let skeleton = view.skeleton();
    let other = *KnownSkeleton::ALL.iter().find(|&&k| k != view).context("two built-in skeletons")?;
    let out: Vec<SharedJoint> = SHARED_JOINTS
        .iter()
        .map(|&(name, _, _)| name)
        .filter(|name| a.get(name).is_some() && b.get(name).is_some())
        .map(|name| {
            let joint = skeleton.index_of(name).context("a shared joint is in both built-in skeletons")?;
            let (ja, jb) = (judged(a, name, view, other)?, judged(b, name, view, other)?);
            Ok(compare_joint(name, &ja, &jb, skeleton.joint_frame(joint), joint, skeleton.len(), samples, seed))
        })
        .collect::<Result<_>>()?;
    if out.is_empty() {
        bail!("{} and {} share none of the joints {}", a.source(), b.source(), crate::scan::shared_names());
    }
    Ok(out)
}

/// `set`'s model of shared joint `name`, judging rotations of `view` natively if the set fits
/// `view`, else retargeted into `other`.
fn judged<'s>(set: &'s LimitSet, name: &str, view: KnownSkeleton, other: KnownSkeleton) -> Result<Judged<'s>> {
    let model = set.get(name).context("a model of the joint")?;
    if set.bind(&view.skeleton()).is_ok() {
        return Ok(Judged { model, retarget: None });
    }
    if set.bind(&other.skeleton()).is_err() {
        bail!("{}: fits neither the {view} nor the {other} skeleton", set.source());
    }
    let target = other.skeleton().index_of(name).context("a shared joint is in both built-in skeletons")?;
    Ok(Judged { model, retarget: Some((Retarget::between(view, other)?, target)) })
}

#[allow(clippy::too_many_arguments)]
fn compare_joint(
    name: &str,
    a: &Judged<'_>,
    b: &Judged<'_>,
    frame: JointFrame,
    joint: usize,
    len: usize,
    samples: usize,
    seed: u64,
) -> SharedJoint {
    let n = (360.0 / BIN_DEG) as usize;
    let bins: Vec<(f32, f32, u8)> = (0..n * n)
        .into_par_iter()
        .map_init(
            || (vec![Quat::IDENTITY; len], Vec::new()),
            |(pose, out), k| {
                let (s1, s2) = (-180.0 + BIN_DEG * (k % n) as f32, -180.0 + BIN_DEG * (k / n) as f32);
                let (c1, c2) = ((s1 + BIN_DEG / 2.0).to_radians(), (s2 + BIN_DEG / 2.0).to_radians());
                if c1.hypot(c2) > std::f32::consts::PI {
                    return (s1, s2, 0);
                }
                let (mut in_a, mut in_b) = (false, false);
                for t in 0..TWISTS {
                    let tau = (-180.0 + 360.0 * t as f32 / TWISTS as f32).to_radians();
                    let q = SwingTwist::new(c1, c2, tau).to_quat_in_frame(frame, Composition::Intrinsic);
                    in_a = in_a || a.accepts(q, joint, pose, out);
                    in_b = in_b || b.accepts(q, joint, pose, out);
                    if in_a && in_b {
                        break;
                    }
                }
                (s1, s2, u8::from(in_a) | (u8::from(in_b) << 1))
            },
        )
        .filter(|b| b.2 != 0)
        .collect();
    let mut r = rng(seed);
    let rotations: Vec<Quat> =
        (0..samples).map(|_| uniform_so3(&mut r).to_quat_in_frame(frame, Composition::Intrinsic)).collect();
    let (ca, cb, both) = rotations
        .par_chunks(4096)
        .map_init(
            || (vec![Quat::IDENTITY; len], Vec::new()),
            |(pose, out), chunk| {
                chunk.iter().fold((0u64, 0u64, 0u64), |(x, y, z), &q| {
                    let (va, vb) = (a.accepts(q, joint, pose, out), b.accepts(q, joint, pose, out));
                    (x + u64::from(va), y + u64::from(vb), z + u64::from(va && vb))
                })
            },
        )
        .reduce(|| (0, 0, 0), |p, q| (p.0 + q.0, p.1 + q.1, p.2 + q.2));
    let share = |c: u64| c as f64 / samples.max(1) as f64;
    SharedJoint { joint: name.to_owned(), volume_a: share(ca), volume_b: share(cb), volume_both: share(both), bins }
}

/// Colours of the swing bins: the first set alone, the second alone, both.
const COLOURS: [RGBColor; 3] = [RGBColor(0, 114, 178), RGBColor(213, 94, 0), RGBColor(0, 158, 115)];

/// The picture of one [`SharedJoint`]: its swing bins coloured by the sets that allow them, named
/// `label_a` and `label_b`, over the window of all of them, in `view`'s joint frame.
///
/// # Errors
/// If drawing fails.
pub fn picture(s: &SharedJoint, label_a: &str, label_b: &str, view: KnownSkeleton) -> Result<Vec<u8>> {
    let (mut lo1, mut hi1, mut lo2, mut hi2) = (f32::MAX, f32::MIN, f32::MAX, f32::MIN);
    for &(s1, s2, _) in &s.bins {
        (lo1, hi1, lo2, hi2) = (lo1.min(s1), hi1.max(s1 + BIN_DEG), lo2.min(s2), hi2.max(s2 + BIN_DEG));
    }
    let window = if lo1 > hi1 {
        (-180.0, 180.0, -180.0, 180.0)
    } else {
        let half = ((hi1 - lo1).max(hi2 - lo2) / 2.0 + 10.0).min(180.0);
        let centre = |lo: f32, hi: f32| ((lo + hi) / 2.0).clamp(-180.0 + half, 180.0 - half);
        let (m1, m2) = (centre(lo1, hi1), centre(lo2, hi2));
        ((m1 - half).max(-180.0), (m1 + half).min(180.0), (m2 - half).max(-180.0), (m2 + half).min(180.0))
    };
    let pct = |v: f64| 100.0 * v;
    let title = format!(
        "{} in the {view} joint frame: {label_a} {:.2} %, {label_b} {:.2} %, both {:.2} % of SO(3)",
        s.joint,
        pct(s.volume_a),
        pct(s.volume_b),
        pct(s.volume_both)
    );
    let legend = format!(
        "swing bins allowing some twist: blue {label_a} only, orange {label_b} only, green both ({BIN_DEG}° bins)"
    );
    crate::plot::render_png((1000, 1080), |root| {
        let (head, body) = root.split_vertically(74);
        let (line1, line2) = head.split_vertically(40);
        line1.titled(&title, (crate::plot::FONT, 20))?;
        line2.titled(&legend, (crate::plot::FONT, 16))?;
        let mut chart = crate::plot::swing_chart(&body, "", (12, 16), window, true)?;
        chart.draw_series(s.bins.iter().map(|&(s1, s2, k)| {
            Rectangle::new([(s1, s2), (s1 + BIN_DEG, s2 + BIN_DEG)], COLOURS[usize::from(k) - 1].filled())
        }))?;
        crate::plot::draw_swing_limit(&mut chart, window)?;
        Ok(())
    })
    .with_context(|| format!("{}: cannot draw the shared-joint picture", s.joint))
}

#[cfg(test)]
mod tests {
    use super::*;
    use joint_limits::shipped;

    #[test]
    fn a_set_against_itself_agrees_and_retargeting_keeps_its_volume() {
        let h36m = shipped::get("h36m/paper").unwrap().load().unwrap();
        let native = compare(&h36m, &h36m, KnownSkeleton::H36m, 20_000, 3).unwrap();
        assert_eq!(native.len(), 4);
        for s in &native {
            assert_eq!((s.volume_a, s.volume_a), (s.volume_b, s.volume_both), "{}", s.joint);
            assert!(s.bins.iter().all(|b| b.2 == 3) && !s.bins.is_empty(), "{}", s.joint);
        }
        // Viewed from the CMU skeleton, the same limits judge retargeted rotations: a rotation
        // and its retargeted image are drawn alike, so the volume holds within sampling error.
        let across = compare(&h36m, &h36m, KnownSkeleton::CmuExpmap, 20_000, 3).unwrap();
        for (n, c) in native.iter().zip(&across) {
            let exact = h36m.get(&n.joint).unwrap().map().so3_volume();
            let tolerance = 4.0 * (exact * (1.0 - exact) / 20_000.0).sqrt() + 1e-3;
            assert!((c.volume_a - exact).abs() < tolerance, "{}: {} {exact}", n.joint, c.volume_a);
            assert_eq!(c.volume_a, c.volume_both);
        }
        let png = picture(&native[0], "a", "b", KnownSkeleton::H36m).unwrap();
        assert_eq!(&png[1..4], b"PNG");
    }
}
