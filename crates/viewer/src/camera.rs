//! The orbit camera of the 3D figure and the projection of skeleton points to the screen.
//!
//! World space is the skeleton's: y up, millimetres. Human3.6M figures face +z (their left,
//! +x, is on the viewer's right when the camera looks from +z). The camera orbits `target` on a
//! sphere: `yaw` about world y (0 = looking from +z), `pitch` above the horizon.

use egui::{Pos2, Rect, Vec2};
use joint_limits::Skeleton;
use joint_limits::glam::{Mat4, Vec3, Vec4};

/// An orbiting perspective camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitCamera {
    /// Rotation about world +y, radians; 0 looks from +z towards −z.
    pub yaw: f32,
    /// Elevation above the horizon, radians, within ±[`Self::MAX_PITCH`].
    pub pitch: f32,
    /// Distance from the eye to `target`, mm.
    pub distance: f32,
    /// The point looked at and orbited, mm.
    pub target: Vec3,
    /// Vertical field of view, radians.
    pub fov_y: f32,
    /// Reach of the framed figure (its longest chain of bones), in its length unit: sets the
    /// zoom limits and the near plane.
    pub size: f32,
}

/// A point on the screen with its distance along the view direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Projected {
    /// Screen position, points.
    pub pos: Pos2,
    /// Distance in front of the eye, mm (larger is farther).
    pub depth: f32,
}

impl OrbitCamera {
    /// Pitch stays below the poles so the up vector is never parallel to the view.
    pub const MAX_PITCH: f32 = 1.5;
    /// Zoom limits, mm.
    /// Zoom limits, as multiples of [`Self::size`].
    pub const ZOOM_RANGE: (f32, f32) = (0.3, 12.0);
    /// Radians of orbit per point dragged.
    const ORBIT_SPEED: f32 = 0.008;
    /// Relative zoom per point scrolled.
    const ZOOM_SPEED: f32 = 0.002;

    /// The default view of `skeleton`, whatever its length unit: looking at the root from a
    /// distance that shows the whole figure in any pose (3.6 times its reach, the longest
    /// chain of bones from the root).
    #[must_use]
    pub fn framing(skeleton: &Skeleton) -> Self {
        let mut reach = vec![0.0f32; skeleton.len()];
        for (j, joint) in skeleton.joints().iter().enumerate() {
            reach[j] = joint.parent.map_or(0.0, |p| reach[p] + joint.offset.length());
        }
        let size = reach.iter().copied().fold(0.0, f32::max).max(1e-3);
        Self { yaw: 0.45, pitch: 0.12, distance: 3.6 * size, target: skeleton.joints()[0].offset, fov_y: 0.6, size }
    }

    /// The eye position, mm.
    #[must_use]
    pub fn eye(&self) -> Vec3 {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        self.target + self.distance * Vec3::new(cp * sy, sp, cp * cy)
    }

    /// World → clip transform for a viewport of `aspect` = width / height.
    #[must_use]
    pub fn view_projection(&self, aspect: f32) -> Mat4 {
        let view = joint_limits::glam::camera::rh::view::look_at_mat4(self.eye(), self.target, Vec3::Y);
        joint_limits::glam::camera::rh::proj::opengl::perspective(
            self.fov_y,
            aspect.max(1e-3),
            self.near(),
            100.0 * Self::ZOOM_RANGE.1 * self.size,
        ) * view
    }

    /// Orbits by a mouse drag of `delta` points: right drags turn the figure right (yaw
    /// decreases), down drags look from higher up.
    pub fn orbit(&mut self, delta: Vec2) {
        self.yaw -= delta.x * Self::ORBIT_SPEED;
        self.yaw = self.yaw.rem_euclid(std::f32::consts::TAU);
        self.pitch = (self.pitch + delta.y * Self::ORBIT_SPEED).clamp(-Self::MAX_PITCH, Self::MAX_PITCH);
    }

    /// Zooms by a scroll of `scroll` points (positive = wheel up = closer).
    pub fn zoom(&mut self, scroll: f32) {
        let (lo, hi) = Self::ZOOM_RANGE;
        self.distance = (self.distance * (-scroll * Self::ZOOM_SPEED).exp()).clamp(lo * self.size, hi * self.size);
    }

    /// Points nearer the eye than this are not drawn.
    #[must_use]
    pub fn near(&self) -> f32 {
        0.01 * self.size
    }

    /// Projects world point `p` into `viewport`; `None` behind the eye.
    #[must_use]
    pub fn project(&self, p: Vec3, viewport: Rect) -> Option<Projected> {
        Projector::new(self, viewport).project(p)
    }
}

/// A camera's projection into one viewport, computed once for many points.
#[derive(Clone, Copy, Debug)]
pub struct Projector {
    matrix: Mat4,
    viewport: Rect,
    near: f32,
}

impl Projector {
    /// The projection of `camera` into `viewport`.
    #[must_use]
    pub fn new(camera: &OrbitCamera, viewport: Rect) -> Self {
        Self { matrix: camera.view_projection(viewport.aspect_ratio()), viewport, near: camera.near() }
    }

    /// Projects world point `p`; `None` behind or too close to the eye.
    #[must_use]
    pub fn project(&self, p: Vec3) -> Option<Projected> {
        let clip = self.matrix * Vec4::new(p.x, p.y, p.z, 1.0);
        if clip.w <= self.near {
            return None;
        }
        let ndc = clip.truncate() / clip.w;
        let r = self.viewport;
        let pos = Pos2::new(r.center().x + 0.5 * ndc.x * r.width(), r.center().y - 0.5 * ndc.y * r.height());
        Some(Projected { pos, depth: clip.w })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn viewport() -> Rect {
        Rect::from_min_size(Pos2::new(100.0, 50.0), Vec2::new(800.0, 600.0))
    }

    fn front() -> OrbitCamera {
        OrbitCamera { yaw: 0.0, pitch: 0.0, target: Vec3::ZERO, ..OrbitCamera::framing(&Skeleton::h36m()) }
    }

    #[test]
    fn target_projects_to_the_centre_at_the_camera_distance() {
        let cam = OrbitCamera::framing(&Skeleton::h36m());
        // Human3.6M's longest chain: hips to the right wrist's end, 0.1 + 233.4 + 257.1 + 151.0 + 278.9 + 251.7 + 137.5 mm.
        assert!((cam.size - 1309.7).abs() < 0.1 && cam.target == Vec3::ZERO, "{cam:?}");
        let p = cam.project(cam.target, viewport()).unwrap();
        assert!((p.pos - viewport().center()).length() < 1e-3, "{p:?}");
        assert!((p.depth - cam.distance).abs() < 0.5, "{p:?}");
    }

    #[test]
    fn front_view_has_x_right_and_y_up() {
        let cam = front();
        assert!((cam.eye() - Vec3::new(0.0, 0.0, cam.distance)).length() < 1e-2);
        let c = viewport().center();
        let right = cam.project(Vec3::X * 100.0, viewport()).unwrap().pos;
        let up = cam.project(Vec3::Y * 100.0, viewport()).unwrap().pos;
        assert!(right.x > c.x + 1.0 && (right.y - c.y).abs() < 1e-3, "{right:?}");
        assert!(up.y < c.y - 1.0 && (up.x - c.x).abs() < 1e-3, "{up:?}");
        // Nearer points are shallower; points behind the eye are not drawn.
        assert!(cam.project(Vec3::Z * 1000.0, viewport()).unwrap().depth < cam.distance);
        assert!(cam.project(Vec3::Z * (cam.distance + 10.0), viewport()).is_none());
    }

    #[test]
    fn orbit_clamps_pitch_and_zoom_clamps_distance() {
        let mut cam = front();
        cam.orbit(Vec2::new(0.0, 10_000.0));
        assert_eq!(cam.pitch, OrbitCamera::MAX_PITCH);
        cam.orbit(Vec2::new(0.0, -20_000.0));
        assert_eq!(cam.pitch, -OrbitCamera::MAX_PITCH);
        // A quarter turn to the right moves the eye from +z to −x... as yaw decreases.
        let mut cam = front();
        cam.orbit(Vec2::new(std::f32::consts::FRAC_PI_2 / 0.008, 0.0));
        assert!((cam.eye().normalize() - Vec3::NEG_X).length() < 1e-3, "{:?}", cam.eye());
        let d = cam.distance;
        cam.zoom(100.0);
        assert!(cam.distance < d);
        cam.zoom(1e6);
        assert_eq!(cam.distance, OrbitCamera::ZOOM_RANGE.0 * cam.size);
        cam.zoom(-1e6);
        assert_eq!(cam.distance, OrbitCamera::ZOOM_RANGE.1 * cam.size);
    }
}
