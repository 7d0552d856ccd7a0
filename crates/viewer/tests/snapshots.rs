//! Image snapshots of the viewer, rendered by kittest with wgpu on a software adapter
//! (lavapipe, Debian `mesa-vulkan-drivers`). Behind the `snapshots` feature:
//! `cargo test -p viewer --features snapshots`; `UPDATE_SNAPSHOTS=1` rewrites the images in
//! `tests/snapshots/` after a deliberate change of the look.
#![cfg(feature = "snapshots")]

mod common;

use common::{Fixture, disc};
use egui::accesskit::Role;
use egui_kittest::kittest::Queryable;
use viewer::judge::{INVALID, VALID};

/// The rendered colour at `pos` of an RGBA image `width` pixels wide (the harness renders at
/// 1 pixel per point).
fn pixel(rgba: &[u8], width: u32, pos: egui::Pos2) -> egui::Color32 {
    let i = 4 * (pos.y.round() as usize * width as usize + pos.x.round() as usize);
    egui::Color32::from_rgba_unmultiplied(rgba[i], rgba[i + 1], rgba[i + 2], rgba[i + 3])
}

fn close(a: egui::Color32, b: egui::Color32) -> bool {
    a.to_array().iter().zip(b.to_array()).all(|(x, y)| x.abs_diff(y) <= 3)
}

#[test]
fn left_arm_turns_red_in_the_rendered_image() {
    let fx = Fixture::new(true);
    let mut h = common::harness(&fx.options());
    h.get_by_label("LeftArm").click();
    h.run();
    let (pos, color) = disc(&h, "LeftArm");
    assert_eq!(color, VALID);
    let image = h.render().expect("render with wgpu");
    let seen = pixel(image.as_raw(), image.width(), pos);
    assert!(close(seen, VALID), "rendered {seen:?} at {pos:?}");
    h.snapshot("viewer_valid");

    h.get_by_role_and_label(Role::Slider, "s1").set_value_accesskit(120.0);
    h.run();
    let (pos, color) = disc(&h, "LeftArm");
    assert_eq!(color, INVALID);
    let image = h.render().expect("render with wgpu");
    let seen = pixel(image.as_raw(), image.width(), pos);
    assert!(close(seen, INVALID), "rendered {seen:?} at {pos:?}");
    h.snapshot("viewer_left_arm_invalid");
}

#[test]
fn playback_with_its_anomaly_list() {
    let fx = Fixture::new(false);
    let motion = fx.path("take.txt");
    common::write_expmap(&motion, 8, &[(3, "RightArm", [-2.1, 0.0, 0.0]), (5, "Head", [0.0, -1.2, 0.0])]);
    let mut h = common::harness(&viewer::StartOptions { motion: Some(motion), ..fx.options() });
    h.get_by_label("frame 3: RightArm").click();
    h.run();
    assert_eq!(disc(&h, "RightArm").1, INVALID);
    // The run's flagged joint is selected, so its sliders show the invalid rotation.
    h.get_by_label("Selected: RightArm");
    // The path field shows a temporary folder, different every run.
    let field = h.get_by_label("Motion:").rect();
    h.mask(field);
    h.snapshot("viewer_playback");
}
