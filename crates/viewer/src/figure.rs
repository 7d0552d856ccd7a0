//! The 3D stick figure: forward kinematics of the pose, bones as lines, limited joints as discs
//! coloured by the judge; drag to orbit, scroll to zoom, click a disc to select its joint,
//! hover for its verdict.
//!
//! A limited joint's disc sits a little way along the bone it turns, so joints that share a
//! point (Human3.6M's neck and both shoulders start at the top of Spine1) stay apart.

use crate::camera::{OrbitCamera, Projector};
use crate::judge::JointState;
use crate::state::AppState;
use egui::{Color32, Pos2, Sense, Stroke, Ui};
use joint_limits::JointVerdict;
use joint_limits::Skeleton;
use joint_limits::glam::{Quat, Vec3};

/// Radius of a limited joint's disc, points.
pub const DISC_RADIUS: f32 = 7.0;
/// How far along its bone a limited joint's disc sits (fraction of the bone).
const DISC_ALONG_BONE: f32 = 0.18;
/// Bones of joints without a verdict.
const BONE: Color32 = Color32::from_gray(190);
const GROUND: Color32 = Color32::from_gray(70);

/// World positions of everything drawn for a pose.
#[derive(Clone, Debug, PartialEq)]
pub struct FigureGeometry {
    /// Joint positions (the root's horizontal position removed: the figure stays centred).
    pub joints: Vec<Vec3>,
    /// Where each joint's disc is drawn.
    pub discs: Vec<Vec3>,
    /// Height of the ground grid: the rest pose's lowest point.
    pub ground: f32,
}

/// Forward kinematics of `locals` on `skeleton`, with the disc positions.
#[must_use]
pub fn geometry(skeleton: &Skeleton, locals: &[Quat], root: Vec3) -> FigureGeometry {
    let n = skeleton.len();
    let (mut joints, mut globals) = (vec![Vec3::ZERO; n], vec![Quat::IDENTITY; n]);
    skeleton.forward_kinematics_into(Vec3::new(0.0, root.y, 0.0), locals, &mut joints, &mut globals);
    let discs = (0..n)
        .map(|j| {
            let child = skeleton.children(j).find(|&c| skeleton.joints()[c].offset.length_squared() > 0.0);
            child.map_or(joints[j], |c| joints[j].lerp(joints[c], DISC_ALONG_BONE))
        })
        .collect();
    let rest = skeleton.forward_kinematics(Vec3::ZERO, &vec![Quat::IDENTITY; n]);
    let ground = rest.iter().map(|p| p.y).fold(f32::INFINITY, f32::min) + root.y;
    FigureGeometry { joints, discs, ground }
}

/// The joint whose disc is nearest to `pointer` within `radius` points, if any.
#[must_use]
pub fn pick(discs: &[(usize, Pos2)], pointer: Pos2, radius: f32) -> Option<usize> {
    discs
        .iter()
        .map(|&(j, p)| (j, p.distance(pointer)))
        .filter(|&(_, d)| d <= radius)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(j, _)| j)
}

/// A painted limited-joint disc, as the figure reports it (for tests and tooltips).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PaintedDisc {
    /// The skeleton joint.
    pub joint: usize,
    /// Where it was painted, points.
    pub pos: Pos2,
    /// Its fill.
    pub color: Color32,
}

/// Draws the figure filling the available space and handles its input; returns the discs
/// painted, far to near.
pub fn figure_ui(ui: &mut Ui, state: &mut AppState) -> Vec<PaintedDisc> {
    let (response, painter) = ui.allocate_painter(ui.available_size(), Sense::click_and_drag());
    let rect = response.rect;
    if response.dragged() {
        state.camera.orbit(response.drag_delta());
    }
    if response.hovered() {
        let scroll = ui.input(|i| i.smooth_scroll_delta.y);
        if scroll != 0.0 {
            state.camera.zoom(scroll);
        }
    }
    let g = geometry(&state.skeleton, &state.locals, state.root_position);
    let proj = Projector::new(&state.camera, rect);
    ground_grid(&painter, &proj, &state.camera, g.ground);

    let verdicts = state.verdicts();
    let color_of = |j: usize| -> Option<Color32> {
        state.binding.joints.contains(&j).then(|| state.state_of(verdicts[j].as_ref()).color())
    };
    let skeleton = &state.skeleton;
    for (j, joint) in skeleton.joints().iter().enumerate() {
        let Some(p) = joint.parent else { continue };
        if joint.offset.length_squared() == 0.0 {
            continue;
        }
        if let (Some(a), Some(b)) = (proj.project(g.joints[p]), proj.project(g.joints[j])) {
            // A bone takes the colour of the joint that turns it (Fig. 8's red limbs).
            let color = color_of(p).map_or(BONE, |c| c.gamma_multiply(0.8));
            painter.line_segment([a.pos, b.pos], Stroke::new(3.0, color));
        }
    }
    for (j, joint) in skeleton.joints().iter().enumerate() {
        if !state.binding.joints.contains(&j)
            && let Some(p) = proj.project(g.joints[j])
            && (joint.parent.is_none() || joint.offset.length_squared() > 0.0)
        {
            painter.circle_filled(p.pos, 2.5, BONE);
        }
    }
    let mut discs: Vec<(f32, PaintedDisc)> = state
        .binding
        .joints
        .iter()
        .filter_map(|&j| {
            let p = proj.project(g.discs[j])?;
            Some((p.depth, PaintedDisc { joint: j, pos: p.pos, color: color_of(j)? }))
        })
        .collect();
    discs.sort_by(|a, b| b.0.total_cmp(&a.0));
    for (_, d) in &discs {
        let selected = state.selected == Some(d.joint);
        let ring = if selected { Stroke::new(2.5, Color32::WHITE) } else { Stroke::new(1.0, Color32::BLACK) };
        painter.circle(d.pos, DISC_RADIUS, d.color, ring);
        if selected {
            let name = &skeleton.joints()[d.joint].name;
            painter.text(
                d.pos + egui::vec2(DISC_RADIUS + 4.0, -DISC_RADIUS - 4.0),
                egui::Align2::LEFT_BOTTOM,
                name,
                egui::FontId::proportional(13.0),
                Color32::WHITE,
            );
        }
    }
    axes_gizmo(&painter, &state.camera, rect);

    let targets: Vec<(usize, Pos2)> = discs.iter().map(|(_, d)| (d.joint, d.pos)).collect();
    let hovered = response.hover_pos().and_then(|p| pick(&targets, p, DISC_RADIUS + 3.0));
    if response.clicked()
        && let Some(j) = response.interact_pointer_pos().and_then(|p| pick(&targets, p, DISC_RADIUS + 3.0))
    {
        state.selected = Some(j);
    }
    if let Some(j) = hovered {
        let name = skeleton.joints()[j].name.clone();
        let v = verdicts[j];
        let js = state.state_of(v.as_ref());
        response.on_hover_ui_at_pointer(|ui| verdict_tooltip(ui, &name, v, js));
    }
    discs.into_iter().map(|(_, d)| d).collect()
}

/// The tooltip of a hovered joint: its state, both judges and its swing-twist maps.
fn verdict_tooltip(ui: &mut Ui, name: &str, v: Option<JointVerdict>, state: JointState) {
    ui.strong(name);
    let Some(v) = v else {
        ui.label("Not judged: no model for this joint in the limits in use, or limits of another skeleton.");
        return;
    };
    ui.colored_label(state.color(), state.word());
    ui.label(verdict_line(&v));
    if let Some(st) = v.st {
        let [s1, s2, tau] = st.to_degrees();
        ui.label(format!("(s1, s2, τ) = ({s1:.1}°, {s2:.1}°, {tau:.1}°)"));
    }
}

/// "map: valid · network: p = 0.93" for a verdict.
#[must_use]
pub fn verdict_line(v: &JointVerdict) -> String {
    let map = if v.map_valid { "valid" } else { "invalid" };
    match v.probability {
        Some(p) => format!("map: {map} · network: p = {p:.3}"),
        None => format!("map: {map} · no discriminator"),
    }
}

/// A square grid on the ground plane, under the figure.
fn ground_grid(painter: &egui::Painter, proj: &Projector, camera: &OrbitCamera, y: f32) {
    let half = camera.size;
    let step = camera.size / 4.0;
    let (cx, cz) = (camera.target.x, camera.target.z);
    for k in -4..=4 {
        let t = k as f32 * step;
        for (a, b) in [
            (Vec3::new(cx + t, y, cz - half), Vec3::new(cx + t, y, cz + half)),
            (Vec3::new(cx - half, y, cz + t), Vec3::new(cx + half, y, cz + t)),
        ] {
            if let (Some(a), Some(b)) = (proj.project(a), proj.project(b)) {
                painter.line_segment([a.pos, b.pos], Stroke::new(1.0, GROUND));
            }
        }
    }
}

/// World axes in the lower-left corner (x red, y green, z blue).
fn axes_gizmo(painter: &egui::Painter, camera: &OrbitCamera, rect: egui::Rect) {
    let origin = rect.left_bottom() + egui::vec2(36.0, -36.0);
    let view = joint_limits::glam::camera::rh::view::look_at_mat4(camera.eye(), camera.target, Vec3::Y);
    for (axis, color, label) in [
        (Vec3::X, Color32::from_rgb(220, 80, 80), "x"),
        (Vec3::Y, Color32::from_rgb(80, 200, 80), "y"),
        (Vec3::Z, Color32::from_rgb(90, 140, 240), "z"),
    ] {
        let d = view.transform_vector3(axis);
        let tip = origin + egui::vec2(d.x, -d.y) * 24.0;
        painter.line_segment([origin, tip], Stroke::new(2.0, color));
        painter.text(tip, egui::Align2::CENTER_CENTER, label, egui::FontId::monospace(11.0), color);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn discs_sit_along_the_bone_and_stay_apart() {
        let s = Skeleton::h36m();
        let idx = |n: &str| s.index_of(n).unwrap();
        // The data turns the shoulder bones sideways (the rest pose has every bone along ±y).
        let mut locals = vec![Quat::IDENTITY; s.len()];
        locals[idx("LeftShoulder")] = Quat::from_rotation_z(-1.5);
        locals[idx("RightShoulder")] = Quat::from_rotation_z(1.5);
        let g = geometry(&s, &locals, Vec3::new(500.0, 0.0, -300.0));
        // Neck and both shoulders start at one point; their discs do not coincide.
        let (neck, ls, rs) = (idx("Neck"), idx("LeftShoulder"), idx("RightShoulder"));
        assert_eq!(g.joints[neck], g.joints[ls]);
        assert!(g.discs[neck].distance(g.discs[ls]) > 20.0 && g.discs[ls].distance(g.discs[rs]) > 20.0);
        // The disc of the left upper arm lies along the arm, which points +x after the turn.
        let arm = idx("LeftArm");
        let d = g.discs[arm] - g.joints[arm];
        assert!((d.length() - 0.18 * 278.88).abs() < 0.1 && d.x > 40.0, "{d:?}");
        // The root's horizontal position is removed; the feet are on the ground.
        assert_eq!(g.joints[0], Vec3::ZERO);
        let foot = g.joints[idx("LeftFoot")];
        assert!(foot.y - g.ground < 1.0, "{foot:?} {}", g.ground);
    }

    #[test]
    fn pick_takes_the_nearest_disc_within_the_radius() {
        let discs = [(1, Pos2::new(0.0, 0.0)), (2, Pos2::new(10.0, 0.0))];
        assert_eq!(pick(&discs, Pos2::new(6.0, 0.0), 8.0), Some(2));
        assert_eq!(pick(&discs, Pos2::new(3.0, 1.0), 8.0), Some(1));
        assert_eq!(pick(&discs, Pos2::new(30.0, 0.0), 8.0), None);
    }
}
