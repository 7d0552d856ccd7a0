//! The swing regions of both methods in one joint's swing plane, as the paper's Figs. 2 and 9.
//!
//! Coordinates are our swing `(s1, s2)` of the joint in degrees (the rotation vector
//! `(s1, 0, s2)` in the joint frame whose +y is the bone), over the disk `|(s1, s2)| ≤ 180°`
//! where every swing lies, in 1° cells. Their method sees a bone direction, not a swing: each
//! cell's swing (with a twist) becomes the joint's local rotation in the base pose, and their
//! verdict on the bone is read from the pose's 17 points. Their frame for a bone attached to
//! the torso is the base pose's shoulder (or hip) frame, so the region drawn is theirs for the
//! torso and the parent joints of the base pose.
//!
//! A swing is *accepted* by a method when it accepts the swing with some twist: for our map
//! when the swing bin allows a twist interval (Eq. 4), for our discriminator when one of 72
//! twists 5° apart is valid, for theirs when one of 36 twists 10° apart gives a valid bone (a
//! single twist when the joint's twist cannot move the bone, see
//! [`super::twist_moves_bone`]). Shares are given of the disk's area in `(s1, s2)` and of the
//! sphere of bone directions (each cell weighted by `sin θ / θ`, `θ = |(s1, s2)|`: the area
//! a swing cell covers on the unit sphere).

use super::{Poser, twist_moves_bone};
use crate::plot::{FONT, draw_swing_limit, render_png, swing_chart};
use anyhow::{Context, Result};
use joint_limits::glam::{Quat, Vec3};
use joint_limits::{Discriminator, JointModel, SwingTwist};
use joint_limits_akhter::Bone;
use plotters::coord::Shift;
use plotters::prelude::*;
use rayon::prelude::*;
use std::f32::consts::PI;

/// Cells per side of the `[−180°, 180°]²` swing square (1° cells).
const SIDE: usize = 360;
/// Twists tried per swing for our discriminator.
const NET_TWISTS: usize = 72;
/// Twists tried per swing for theirs when the joint's twist moves the bone.
const THEIR_TWISTS: usize = 36;

/// Shares (0–1) of a joint's swing space each method accepts.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct SwingFractions {
    /// Theirs, of the swing disk's area in `(s1, s2)`.
    pub theirs_disk: f64,
    /// Theirs, of the sphere of bone directions.
    pub theirs_sphere: f64,
    /// Our look-up map, of the disk.
    pub map_disk: f64,
    /// Our look-up map, of the sphere.
    pub map_sphere: f64,
    /// Our discriminator, of the disk.
    pub net_disk: f64,
    /// Our discriminator, of the sphere.
    pub net_sphere: f64,
    /// The share of our map's swings (by disk area) that theirs rejects.
    pub map_outside_theirs: f64,
    /// The share of our discriminator's swings (by disk area) that theirs rejects.
    pub net_outside_theirs: f64,
}

/// The swing shares of a joint: accepted with some twist, and at the base pose's twist.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct SwingShares {
    /// A swing accepted with some twist (for our map: a bin allowing a twist, Eq. 4).
    pub some_twist: SwingFractions,
    /// A swing accepted with the base pose's twist of the joint (for our map: Eq. 6).
    pub at_base_twist: SwingFractions,
    /// The base pose's twist of the joint, degrees.
    pub base_twist_deg: f32,
}

/// Which cells one method accepts: with some twist, and at the base twist.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Region {
    /// Accepted with some twist.
    pub some_twist: Vec<bool>,
    /// Accepted at the base pose's twist.
    pub at_base_twist: Vec<bool>,
}

/// Which 1° swing cells of a joint each method accepts (row-major, `s2` rows, `s1` columns,
/// from −180°; cells whose centre lies outside the disk are accepted by none).
#[derive(Clone, Debug, PartialEq)]
pub struct SwingRegions {
    /// The joint.
    pub joint: String,
    /// The release's bone judged.
    pub bone: Bone,
    /// Whether the joint's twist moves the bone (their verdict was then swept over twists).
    pub twist_moves_bone: bool,
    /// Theirs.
    pub theirs: Region,
    /// Our look-up map.
    pub map: Region,
    /// Our discriminator (the map again for a model without one).
    pub net: Region,
    /// The base pose's own swing of the joint, degrees.
    pub base_swing: (f32, f32),
    /// The base pose's own twist of the joint, degrees.
    pub base_twist: f32,
}

/// Whether `d` accepts the swing `(s1, s2)` (radians) with one of [`NET_TWISTS`] twists.
pub(super) fn accepts_some_twist(d: &Discriminator, s1: f32, s2: f32) -> bool {
    (0..NET_TWISTS).any(|k| d.is_valid(SwingTwist::new(s1, s2, -PI + 2.0 * PI * k as f32 / NET_TWISTS as f32)))
}

/// The centre of cell `k` in degrees, and whether it lies in the swing disk.
fn cell_centre(k: usize) -> ((f32, f32), bool) {
    let (i1, i2) = (k % SIDE, k / SIDE);
    let c = |i: usize| -180.0 + 360.0 * (i as f32 + 0.5) / SIDE as f32;
    let (s1, s2) = (c(i1), c(i2));
    ((s1, s2), s1.hypot(s2) <= 180.0)
}

/// The area a cell at swing `(s1, s2)` degrees covers on the sphere of directions, relative
/// to its area in the swing plane.
fn sphere_weight((s1, s2): (f32, f32)) -> f64 {
    joint_limits::swing_haar_density(f64::from(s1.hypot(s2)).to_radians())
}

impl SwingRegions {
    /// Sweeps the swing disk of `model`'s joint: ours from the model, theirs with each swing
    /// as the joint's rotation in `base`, judged on `bone`.
    ///
    /// # Errors
    /// If the model's joint is not in the poser's skeleton.
    pub fn sweep(poser: &Poser<'_>, base: &[Quat], model: &JointModel, bone: Bone) -> Result<Self> {
        let j = poser.joint_of(model)?;
        let twist_moves_bone = twist_moves_bone(model.joint(), bone);
        let their_twists: Vec<f32> =
            (0..THEIR_TWISTS).map(|k| -PI + 2.0 * PI * k as f32 / THEIR_TWISTS as f32).collect();
        let base_st =
            SwingTwist::from_quat_in_frame(base[j], model.frame(), model.composition()).unwrap_or(SwingTwist::IDENTITY);
        let rows = (0..SIDE)
            .into_par_iter()
            .map(|row| {
                let mut locals = base.to_vec();
                let (mut positions, mut globals) = (vec![Vec3::ZERO; base.len()], vec![Quat::IDENTITY; base.len()]);
                let mut out = Vec::with_capacity(SIDE);
                for k in row * SIDE..(row + 1) * SIDE {
                    let ((s1, s2), inside) = cell_centre(k);
                    if !inside {
                        out.push([false; 6]);
                        continue;
                    }
                    let (r1, r2) = (s1.to_radians(), s2.to_radians());
                    let mut theirs = |tau: f32| -> Result<bool> {
                        locals[j] = SwingTwist::new(r1, r2, tau).to_quat_in_frame(model.frame(), model.composition());
                        Ok(poser.verdict(&locals, bone, &mut positions, &mut globals)?.is_valid())
                    };
                    let theirs_base = theirs(base_st.tau)?;
                    let mut theirs_any = theirs_base;
                    if twist_moves_bone {
                        for &tau in &their_twists {
                            if theirs_any {
                                break;
                            }
                            theirs_any = theirs(tau)?;
                        }
                    }
                    let at_base = SwingTwist::new(r1, r2, base_st.tau);
                    let (map_any, map_base) = (model.map().is_occupied(r1, r2), model.map().is_valid(at_base));
                    let (net_any, net_base) = match model.discriminator() {
                        Some(d) => (accepts_some_twist(d, r1, r2), d.is_valid(at_base)),
                        None => (map_any, map_base),
                    };
                    out.push([theirs_any, theirs_base, map_any, map_base, net_any, net_base]);
                }
                Ok(out)
            })
            .collect::<Result<Vec<_>>>()?;
        let cells: Vec<[bool; 6]> = rows.into_iter().flatten().collect();
        let region = |k: usize| Region {
            some_twist: cells.iter().map(|c| c[2 * k]).collect(),
            at_base_twist: cells.iter().map(|c| c[2 * k + 1]).collect(),
        };
        Ok(Self {
            joint: model.joint().to_owned(),
            bone,
            twist_moves_bone,
            theirs: region(0),
            map: region(1),
            net: region(2),
            base_swing: (base_st.s1.to_degrees(), base_st.s2.to_degrees()),
            base_twist: base_st.tau.to_degrees(),
        })
    }

    /// The shares each method accepts.
    #[must_use]
    pub fn fractions(&self) -> SwingShares {
        let shares = |sets: [&[bool]; 3]| {
            let (mut disk, mut sphere) = (0usize, 0.0f64);
            let mut acc = [(0usize, 0.0f64); 3];
            let mut outside = [0usize; 2];
            for k in 0..SIDE * SIDE {
                let (centre, inside) = cell_centre(k);
                if !inside {
                    continue;
                }
                let w = sphere_weight(centre);
                disk += 1;
                sphere += w;
                for (a, set) in acc.iter_mut().zip(sets) {
                    if set[k] {
                        a.0 += 1;
                        a.1 += w;
                    }
                }
                for (o, set) in outside.iter_mut().zip(&sets[1..]) {
                    *o += usize::from(set[k] && !sets[0][k]);
                }
            }
            let d = |a: (usize, f64)| a.0 as f64 / disk.max(1) as f64;
            let s = |a: (usize, f64)| a.1 / sphere.max(f64::MIN_POSITIVE);
            SwingFractions {
                theirs_disk: d(acc[0]),
                theirs_sphere: s(acc[0]),
                map_disk: d(acc[1]),
                map_sphere: s(acc[1]),
                net_disk: d(acc[2]),
                net_sphere: s(acc[2]),
                map_outside_theirs: outside[0] as f64 / acc[1].0.max(1) as f64,
                net_outside_theirs: outside[1] as f64 / acc[2].0.max(1) as f64,
            }
        };
        SwingShares {
            some_twist: shares([&self.theirs.some_twist, &self.map.some_twist, &self.net.some_twist]),
            at_base_twist: shares([&self.theirs.at_base_twist, &self.map.at_base_twist, &self.net.at_base_twist]),
            base_twist_deg: self.base_twist,
        }
    }

    /// Draws both methods' regions in the joint's swing plane: our look-up map against theirs
    /// (left) and our discriminator against theirs (right), with some twist (top) and at the
    /// base pose's twist (bottom); green where both accept, blue only theirs, orange only
    /// ours, grey neither; a cross marks the base pose's own swing. `subjects` name the base
    /// pose's frames in the caption. Returns the PNG's bytes.
    ///
    /// # Errors
    /// If drawing fails.
    pub fn picture(&self, subjects: &[String]) -> Result<Vec<u8>> {
        let f = self.fractions();
        let title = format!(
            "{}: swing (s1, s2) accepted by ours and by Akhter & Black (their bone {}, {})",
            self.joint,
            self.bone.number(),
            self.bone.name()
        );
        let twists = if self.twist_moves_bone {
            "this joint's twist turns their bone: their verdict is swept over 36 twists"
        } else {
            "their verdict does not depend on this joint's twist"
        };
        let frame = if matches!(self.bone, Bone::LeftThigh | Bone::RightThigh) { "hip" } else { "shoulder" };
        let note = format!(
            "every other joint at its mean rotation over {} (cross: that pose's own swing); their frame is that pose's {frame} frame; {twists}",
            subjects.join(", ")
        );
        let pct = |x: f64| 100.0 * x;
        let caption = |ours: &str, a: f64, b: f64, t: &SwingFractions, when: &str| {
            format!(
                "{when}: {ours} {:.1} % of the disk ({:.1} % of directions), theirs {:.1} % ({:.1} %)",
                pct(a),
                pct(b),
                pct(t.theirs_disk),
                pct(t.theirs_sphere)
            )
        };
        let (any, at) = (&f.some_twist, &f.at_base_twist);
        let when_base = format!("at τ = {:.0}°", f.base_twist_deg);
        let panels_spec = [
            (
                &self.map.some_twist,
                &self.theirs.some_twist,
                caption("map", any.map_disk, any.map_sphere, any, "some τ"),
            ),
            (
                &self.net.some_twist,
                &self.theirs.some_twist,
                caption("network", any.net_disk, any.net_sphere, any, "some τ"),
            ),
            (
                &self.map.at_base_twist,
                &self.theirs.at_base_twist,
                caption("map", at.map_disk, at.map_sphere, at, &when_base),
            ),
            (
                &self.net.at_base_twist,
                &self.theirs.at_base_twist,
                caption("network", at.net_disk, at.net_sphere, at, &when_base),
            ),
        ];
        render_png((1400, 1500), |root| {
            let (head, body) = root.split_vertically(104);
            let (line1, rest) = head.split_vertically(38);
            let (line2, line3) = rest.split_vertically(32);
            line1.titled(&title, (FONT, 23))?;
            line2.titled(&note, (FONT, 14))?;
            line3.titled(
                "green: both accept · blue: only Akhter & Black · orange: only ours · grey: neither; top: with some twist τ, bottom: at the base pose's τ",
                (FONT, 15),
            )?;
            let panels = body.split_evenly((2, 2));
            for (panel, (ours, theirs, caption)) in panels.iter().zip(&panels_spec) {
                self.draw_panel(panel, ours, theirs, caption)?;
            }
            Ok(())
        })
        .with_context(|| format!("{}: cannot draw the swing regions picture", self.joint))
    }

    fn draw_panel(
        &self,
        area: &DrawingArea<BitMapBackend<'_>, Shift>,
        ours: &[bool],
        theirs: &[bool],
        caption: &str,
    ) -> Result<()> {
        let window = (-180.0f32, 180.0f32, -180.0f32, 180.0f32);
        let mut chart = swing_chart(area, caption, (15, 12), window, false)?;
        let step = 360.0 / SIDE as f32;
        chart.draw_series((0..SIDE * SIDE).filter_map(|k| {
            let ((s1, s2), inside) = cell_centre(k);
            let colour = match (inside, ours[k], theirs[k]) {
                (false, _, _) => return None,
                (true, true, true) => BOTH,
                (true, false, true) => THEIRS,
                (true, true, false) => OURS,
                (true, false, false) => NEITHER,
            };
            let h = step / 2.0;
            Some(Rectangle::new([(s1 - h, s2 - h), (s1 + h, s2 + h)], colour.filled()))
        }))?;
        draw_swing_limit(&mut chart, window)?;
        let (b1, b2) = self.base_swing;
        chart.draw_series([
            PathElement::new(vec![(b1 - 6.0, b2), (b1 + 6.0, b2)], BLACK.stroke_width(2)),
            PathElement::new(vec![(b1, b2 - 6.0), (b1, b2 + 6.0)], BLACK.stroke_width(2)),
        ])?;
        Ok(())
    }
}

/// Both methods accept.
const BOTH: RGBColor = RGBColor(30, 160, 60);
/// Only theirs accepts.
const THEIRS: RGBColor = RGBColor(120, 170, 230);
/// Only ours accepts.
const OURS: RGBColor = RGBColor(240, 140, 30);
/// Neither accepts.
const NEITHER: RGBColor = RGBColor(228, 228, 228);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_cover_the_disk_and_weights_are_sphere_areas() {
        let inside: Vec<usize> = (0..SIDE * SIDE).filter(|&k| cell_centre(k).1).collect();
        // π · 180² cells of 1° in the disk, to within the rim.
        let disk = std::f64::consts::PI * 180.0 * 180.0;
        assert!((inside.len() as f64 - disk).abs() < 0.01 * disk, "{}", inside.len());
        // The weighted cells add up to the sphere's area in square degrees: 4π (180/π)².
        let sphere: f64 = inside.iter().map(|&k| sphere_weight(cell_centre(k).0)).sum();
        let expected = 4.0 * std::f64::consts::PI * (180.0 / std::f64::consts::PI).powi(2);
        assert!((sphere - expected).abs() < 0.01 * expected, "{sphere} vs {expected}");
        assert_eq!(cell_centre(0).0, (-179.5, -179.5));
        assert!(!cell_centre(0).1);
    }

    #[test]
    fn fractions_count_disk_and_sphere_shares() {
        let n = SIDE * SIDE;
        let all: Vec<bool> = (0..n).map(|k| cell_centre(k).1).collect();
        // Swings within 90° of rest: a quarter of the disk, half the sphere of directions.
        let near: Vec<bool> = (0..n).map(|k| cell_centre(k).0.0.hypot(cell_centre(k).0.1) <= 90.0).collect();
        let region = |v: &[bool]| Region { some_twist: v.to_vec(), at_base_twist: v.to_vec() };
        let r = SwingRegions {
            joint: "X".into(),
            bone: Bone::LeftUpperArm,
            twist_moves_bone: false,
            theirs: region(&all),
            map: Region { some_twist: near.clone(), at_base_twist: all.clone() },
            net: region(&vec![false; n]),
            base_swing: (0.0, 0.0),
            base_twist: 0.0,
        };
        let shares = r.fractions();
        let f = shares.some_twist;
        assert_eq!(shares.at_base_twist.map_disk, 1.0);
        assert_eq!((f.theirs_disk, f.net_disk, f.net_sphere), (1.0, 0.0, 0.0));
        assert_eq!((f.map_outside_theirs, f.net_outside_theirs), (0.0, 0.0));
        let mut none = r.clone();
        none.theirs = region(&vec![false; n]);
        assert_eq!(none.fractions().some_twist.map_outside_theirs, 1.0);
        assert!((f.theirs_sphere - 1.0).abs() < 1e-12);
        assert!((f.map_disk - 0.25).abs() < 0.005, "{}", f.map_disk);
        assert!((f.map_sphere - 0.5).abs() < 0.005, "{}", f.map_sphere);
    }
}
