//! Pictures of one joint's rotation space, as the paper draws it: the swing occupancy map
//! (Eq. 4, Fig. 2), the twist interval at a swing (Eq. 5) and a slice of the discriminator's
//! output over swing at a fixed twist (Fig. 7).
//!
//! Pictures show a square [`SwingView`] of swing space, `s1` to the right and `s2` up (row 0
//! is the largest `s2`): all of `[−180°, 180°]²` as in the paper, or zoomed to the data.

use egui::{Color32, ColorImage, Pos2, Rect};
use joint_limits::{JointModel, LookupMap, SwingTwist};
use std::f32::consts::PI;

/// Side of the discriminator slice image, pixels: fine enough to read, cheap enough to
/// recompute while the twist slider is dragged (90² evaluations).
pub const SLICE_RESOLUTION: usize = 90;

/// The square of swing space a picture shows, `[−half, half]²` radians, centred on zero swing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SwingView {
    /// Half the side, radians, in `(0, π]`.
    pub half: f32,
}

impl SwingView {
    /// All of swing space, `[−180°, 180°]²`, as the paper's figures show it.
    pub const FULL: Self = Self { half: PI };

    /// The smallest view in steps of 30° that shows every occupied bin of `map` with a quarter
    /// to spare; [`Self::FULL`] for an empty map.
    #[must_use]
    pub fn fit(map: &LookupMap) -> Self {
        let grid = map.grid();
        let extent = map
            .valid_bins()
            .map(|(b, _)| {
                let (i1, i2) = grid.axes_of(b);
                let (c1, c2) = grid.corner_deg(i1, i2);
                let (w1, w2) = grid.size_deg(i1, i2);
                c1.abs().max(c2.abs()).max((c1 + w1).abs()).max((c2 + w2).abs())
            })
            .fold(0.0f32, f32::max);
        if map.occupied_bins() == 0 {
            return Self::FULL;
        }
        Self { half: ((1.25 * extent / 30.0).ceil() * 30.0).clamp(30.0, 180.0).to_radians() }
    }

    /// Where swing `(s1, s2)` (radians) falls in `rect`: `s1` right, `s2` up.
    #[must_use]
    pub fn to_pos(self, s1: f32, s2: f32, rect: Rect) -> Pos2 {
        let u = (s1 + self.half) / (2.0 * self.half);
        let v = (self.half - s2) / (2.0 * self.half);
        Pos2::new(rect.left() + u * rect.width(), rect.top() + v * rect.height())
    }

    /// The swing `(s1, s2)` (radians, clamped to the view) at screen point `pos` of `rect`.
    #[must_use]
    pub fn to_swing(self, pos: Pos2, rect: Rect) -> (f32, f32) {
        let u = ((pos.x - rect.left()) / rect.width()).clamp(0.0, 1.0);
        let v = ((pos.y - rect.top()) / rect.height()).clamp(0.0, 1.0);
        let side = 2.0 * self.half;
        (u * side - self.half, self.half - v * side)
    }

    /// The part of a full-range image (such as [`occupancy_image`]) this view shows, in
    /// texture coordinates.
    #[must_use]
    pub fn uv(self) -> Rect {
        let m = 0.5 * (1.0 - self.half / PI);
        Rect::from_min_max(Pos2::new(m, m), Pos2::new(1.0 - m, 1.0 - m))
    }
}

/// The occupancy map as an image, one pixel per bin: bins that allow no twist dark, the
/// others green, brighter with more samples (log scale) where the data fell, so sparse
/// borders show.
#[must_use]
pub fn occupancy_image(map: &LookupMap) -> ColorImage {
    let n = map.grid().bins() as usize;
    let mut pixels = vec![Color32::from_gray(28); n * n];
    let raw = map.source().raw_bins();
    let max = raw.iter().map(|b| b.count).max().unwrap_or(1).max(2);
    let scale = 1.0 / (max as f32).ln();
    let count = |b: usize| raw.binary_search_by_key(&(b as u32), |r| r.index).map_or(1, |k| raw[k].count);
    for (b, _) in map.valid_bins() {
        let (i1, i2) = (b % n, b / n);
        let t = ((count(b) as f32).ln() * scale).clamp(0.0, 1.0);
        let lerp = |a: f32, b: f32| (a + (b - a) * t) as u8;
        pixels[(n - 1 - i2) * n + i1] = Color32::from_rgb(lerp(30.0, 170.0), lerp(110.0, 255.0), lerp(50.0, 150.0));
    }
    ColorImage::new([n, n], pixels)
}

/// The probability of valid over the swings of `view` at twist `tau` (radians), `res × res`
/// pixels sampled at their centres: the discriminator's if the model has one, else Eq. (6)
/// (0 or 1).
#[must_use]
pub fn slice_probabilities(model: &JointModel, tau: f32, view: SwingView, res: usize) -> Vec<f32> {
    let step = 2.0 * view.half / res as f32;
    let mut out = Vec::with_capacity(res * res);
    for row in 0..res {
        let s2 = view.half - (row as f32 + 0.5) * step;
        for col in 0..res {
            let st = SwingTwist::new(-view.half + (col as f32 + 0.5) * step, s2, tau);
            out.push(match model.discriminator() {
                Some(d) => d.probability(st),
                None => f32::from(u8::from(model.map().is_valid(st))),
            });
        }
    }
    out
}

/// A probability as a colour from red (0) through dark (0.5) to green (1).
#[must_use]
pub fn probability_color(p: f32) -> Color32 {
    let p = p.clamp(0.0, 1.0);
    let (lo, mid, hi) = ([200.0, 40.0, 40.0], [35.0, 35.0, 35.0], [60.0, 210.0, 90.0]);
    let (a, b, t) = if p < 0.5 { (lo, mid, p * 2.0) } else { (mid, hi, p * 2.0 - 1.0) };
    let c = |i: usize| (a[i] + (b[i] - a[i]) * t) as u8;
    Color32::from_rgb(c(0), c(1), c(2))
}

/// The slice of [`slice_probabilities`] as an image.
#[must_use]
pub fn slice_image(model: &JointModel, tau: f32, view: SwingView) -> ColorImage {
    let p = slice_probabilities(model, tau, view, SLICE_RESOLUTION);
    ColorImage::new([SLICE_RESOLUTION, SLICE_RESOLUTION], p.into_iter().map(probability_color).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use joint_limits::{Grid, JointSpec, LookupMapBuilder, Provenance, Skeleton};

    fn model() -> JointModel {
        let mut b = LookupMapBuilder::new(Grid::new(2.0).unwrap());
        // Occupied: s1 ∈ [60°, 80°), s2 ∈ [−10°, 10°), twist ∈ [−30°, 30°].
        for i in 0..10 {
            for k in 0..10 {
                b.add(SwingTwist::from_degrees(61.0 + 2.0 * i as f32, -9.0 + 2.0 * k as f32, -30.0));
                b.add(SwingTwist::from_degrees(61.0 + 2.0 * i as f32, -9.0 + 2.0 * k as f32, 30.0));
            }
        }
        let s = Skeleton::h36m();
        let spec = JointSpec::from_skeleton(&s, s.index_of("LeftArm").unwrap()).unwrap();
        JointModel::from_map(spec, b.build(), Provenance::default())
    }

    #[test]
    fn swing_positions_round_trip_with_s2_up() {
        let r = Rect::from_min_size(Pos2::new(10.0, 20.0), egui::vec2(360.0, 360.0));
        let full = SwingView::FULL;
        assert_eq!(full.to_pos(0.0, 0.0, r), r.center());
        let p = full.to_pos(PI / 2.0, PI / 2.0, r);
        assert!((p.x - 280.0).abs() < 1e-3 && (p.y - 110.0).abs() < 1e-3, "{p:?}");
        let (s1, s2) = full.to_swing(p, r);
        assert!((s1 - PI / 2.0).abs() < 1e-5 && (s2 - PI / 2.0).abs() < 1e-5);
        assert_eq!(full.to_swing(Pos2::new(-100.0, 1000.0), r), (-PI, -PI), "clamped");
        assert_eq!(full.uv(), Rect::from_min_max(Pos2::ZERO, Pos2::new(1.0, 1.0)));
        // A 90° view: its corner is 90°, its texture window the middle half.
        let quarter = SwingView { half: PI / 2.0 };
        assert!((quarter.to_pos(PI / 2.0, PI / 2.0, r) - r.right_top()).length() < 1e-3);
        assert_eq!(quarter.uv(), Rect::from_min_max(Pos2::new(0.25, 0.25), Pos2::new(0.75, 0.75)));
    }

    #[test]
    fn fit_shows_the_occupied_bins_with_room() {
        // Occupied up to 80° in s1: 1.25 × 80° = 100°, rounded up to 120°.
        assert!((SwingView::fit(model().map()).half - 120f32.to_radians()).abs() < 1e-6);
        assert_eq!(SwingView::fit(&LookupMapBuilder::new(Grid::PAPER).build()), SwingView::FULL);
    }

    #[test]
    fn occupancy_image_marks_occupied_bins_with_s2_up() {
        let m = model();
        let img = occupancy_image(m.map());
        assert_eq!(img.size, [180, 180]);
        let dark = Color32::from_gray(28);
        let at = |s1: f32, s2: f32| {
            let (c, r) = (((s1 + 180.0) / 2.0) as usize, ((180.0 - s2) / 2.0) as usize);
            img.pixels[r * 180 + c]
        };
        assert_ne!(at(70.0, 5.0), dark);
        assert_ne!(at(70.0, -5.0), dark);
        assert_eq!(at(-70.0, 5.0), dark, "mirror in s1 is empty");
        assert_eq!(at(70.0, 40.0), dark);
        let lit = img.pixels.iter().filter(|&&p| p != dark).count();
        assert_eq!(lit, m.map().occupied_bins());
    }

    #[test]
    fn slice_follows_eq_6_without_a_discriminator() {
        let m = model();
        let res = 36; // 10° pixels: centres at −175°, −165°, … 175°.
        let p = slice_probabilities(&m, 0.0, SwingView::FULL, res);
        let at = |s1: f32, s2: f32| p[((175.0 - s2) / 10.0) as usize * res + ((s1 + 175.0) / 10.0) as usize];
        assert_eq!(at(65.0, 5.0), 1.0);
        assert_eq!(at(75.0, -5.0), 1.0);
        assert_eq!(at(-65.0, 5.0), 0.0);
        assert_eq!(p.iter().filter(|&&v| v == 1.0).count(), 4);
        assert!(
            slice_probabilities(&m, 50f32.to_radians(), SwingView::FULL, res).iter().all(|&v| v == 0.0),
            "twist out of range"
        );
        // Zoomed to [−90°, 90°]², 10° pixels are 5°: the occupied block covers 4 × 4 of them.
        let zoomed = slice_probabilities(&m, 0.0, SwingView { half: PI / 2.0 }, res);
        assert_eq!(zoomed.iter().filter(|&&v| v == 1.0).count(), 16);
        assert_eq!(probability_color(0.0), Color32::from_rgb(200, 40, 40));
        assert_eq!(probability_color(1.0), Color32::from_rgb(60, 210, 90));
    }
}
