//! The viewer driven headless through egui_kittest: sliders turn joints red and back, the
//! judges and random poses, playback, and bad input shown in the window.

mod common;

use common::{Fixture, circle_fills_at, disc, harness, write_expmap};
use egui::accesskit::Role;
use egui_kittest::kittest::{NodeT, Queryable};
use joint_limits::shipped::LimitsArg;
use viewer::judge::{DISAGREE, INVALID, JointState, VALID};

/// Slider values are read from the state; the accessibility value is the formatted number.
fn slider_s1(h: &egui_kittest::Harness<'_, viewer::ViewerApp>, joint: usize) -> f32 {
    h.state().state.sliders[joint][0]
}

/// The slider labelled `label` (its text label is a node of its own).
fn slider<'h>(h: &'h egui_kittest::Harness<'_, viewer::ViewerApp>, label: &'h str) -> egui_kittest::Node<'h> {
    h.get_by_role_and_label(Role::Slider, label)
}

/// Opens the motion at `path` as a user does: its path in the Motion field, then Open.
fn open_path(h: &mut egui_kittest::Harness<'_, viewer::ViewerApp>, path: &std::path::Path) {
    h.state_mut().state.motion_path = path.display().to_string();
    h.get_by_label("Open").click();
    h.run();
}

/// Types into the motion path field.
fn type_path(h: &mut egui_kittest::Harness<'_, viewer::ViewerApp>, text: &str) {
    h.get_by_label("Motion:").focus();
    h.run();
    h.get_by_label("Motion:").type_text(text);
    h.run();
}

#[test]
fn dragging_a_slider_past_the_limit_turns_the_joint_red_and_back() {
    let fx = Fixture::new(false);
    let mut h = harness(&fx.options());
    let arm = h.state().state.skeleton.index_of("LeftArm").unwrap();
    h.get_by_label("LeftArm").click();
    h.run();
    assert_eq!(h.state().state.selected, Some(arm));
    assert!(h.query_by_label("Selected: LeftArm").is_some());

    // Reset puts the joint at the densest bin of its map: valid, painted green.
    let (pos, color) = disc(&h, "LeftArm");
    assert_eq!(color, VALID);
    assert!(circle_fills_at(&h, pos).contains(&VALID), "green disc painted at {pos:?}");
    let start = slider_s1(&h, arm);

    // 120° of swing is far outside the fixture's 40° disc of occupied swings.
    slider(&h, "s1").set_value_accesskit(120.0);
    h.run();
    assert_eq!(slider_s1(&h, arm), 120.0);
    assert_eq!(h.state().state.joint_state(arm), JointState::Invalid);
    let (pos, color) = disc(&h, "LeftArm");
    assert_eq!(color, INVALID);
    let fills = circle_fills_at(&h, pos);
    assert!(fills.contains(&INVALID) && !fills.contains(&VALID), "red disc painted at {pos:?}: {fills:?}");
    assert!(h.query_by_label("LeftArm: invalid").is_some(), "the panel says invalid");
    // Only that joint turned red.
    let red = h.state().painted.iter().filter(|d| d.color == INVALID).count();
    assert_eq!(red, 1);

    // Back to where it was: green again.
    slider(&h, "s1").set_value_accesskit(f64::from(start));
    h.run();
    assert_eq!(disc(&h, "LeftArm").1, VALID);
    assert!(circle_fills_at(&h, disc(&h, "LeftArm").0).contains(&VALID));

    // Twist alone past its interval [−30°, 30°] is invalid too; "Reset joint" restores it.
    slider(&h, "τ").set_value_accesskit(90.0);
    h.run();
    assert_eq!(disc(&h, "LeftArm").1, INVALID);
    assert!(h.query_by_label("Unoccupied swing: no twist is allowed here").is_none());
    h.get_by_label("Reset joint").click();
    h.run();
    assert_eq!(disc(&h, "LeftArm").1, VALID);
}

#[test]
fn the_map_and_the_network_can_disagree() {
    let fx = Fixture::new(true);
    let mut h = harness(&fx.options());
    let arm = h.state().state.skeleton.index_of("LeftArm").unwrap();
    h.get_by_label("LeftArm").click();
    h.run();
    // s1 = −100°: outside the map's disc, but the network only rejects s1 ≥ 54°.
    slider(&h, "s1").set_value_accesskit(-100.0);
    h.run();
    assert_eq!(disc(&h, "LeftArm").1, VALID, "the discriminator judges by default");
    h.get_by_label("Look-up map (Eq. 6)").click();
    h.run();
    assert_eq!(disc(&h, "LeftArm").1, INVALID);
    h.get_by_label("Where they disagree").click();
    h.run();
    assert_eq!(h.state().state.joint_state(arm), JointState::Disagree);
    assert_eq!(disc(&h, "LeftArm").1, DISAGREE);
    assert!(circle_fills_at(&h, disc(&h, "LeftArm").0).contains(&DISAGREE));
    // s1 = 120°: both reject it; agreeing joints keep their colour.
    slider(&h, "s1").set_value_accesskit(120.0);
    h.run();
    assert_eq!(disc(&h, "LeftArm").1, INVALID);
}

#[test]
fn random_poses_report_the_invalid_joints() {
    let fx = Fixture::new(false);
    let mut h = harness(&fx.options());
    h.get_by_label("Random pose").click();
    h.run();
    let state = &h.state().state;
    let red: Vec<&str> = h
        .state()
        .painted
        .iter()
        .filter(|d| d.color == INVALID)
        .map(|d| state.skeleton.joints()[d.joint].name.as_str())
        .collect();
    // Near-limit samples straddle the boundary: some joints are red, some green.
    assert!(!red.is_empty() && red.len() < 14, "{red:?}");
    let summary = state.random_summary.clone().unwrap();
    assert!(summary.contains(&format!("{} of 14 judged joints flagged", red.len())), "{summary}");
    for name in &red {
        assert!(summary.contains(name), "{summary} lacks {name}");
    }
    assert!(h.query_by_label(&summary).is_some(), "the summary is shown");
    // The same draw number gives the same pose.
    let again = {
        let mut h2 = harness(&fx.options());
        h2.get_by_label("Random pose").click();
        h2.run();
        h2.state().state.locals.clone()
    };
    assert_eq!(again, h.state().state.locals);
}

#[test]
fn playback_steps_frames_and_lists_the_anomalies() {
    let fx = Fixture::new(false);
    let motion = fx.path("take.txt");
    // exp(−r) is the local rotation: r = (−2.1, 0, 0) swings LeftArm 120° about x, frames 2–3.
    write_expmap(&motion, 6, &[(2, "LeftArm", [-2.1, 0.0, 0.0]), (3, "LeftArm", [-2.1, 0.0, 0.0])]);
    let mut h = harness(&viewer::StartOptions { motion: Some(motion.clone()), ..fx.options() });
    assert!(h.state().state.errors.is_empty(), "{:?}", h.state().state.errors);
    assert_eq!(h.state().state.playback.as_ref().unwrap().len(), 6);
    assert!(h.query_by_label("1 of 6 frames flagged").is_none());
    assert!(h.query_by_label("2 of 6 frames flagged").is_some());
    assert_eq!(disc(&h, "LeftArm").1, VALID, "frame 0");
    for expected in [VALID, INVALID, INVALID, VALID] {
        h.get_by_label("Next").click();
        h.run();
        assert_eq!(disc(&h, "LeftArm").1, expected, "frame {}", h.state().state.playback.as_ref().unwrap().frame);
    }
    assert_eq!(h.state().state.playback.as_ref().unwrap().frame, 4);
    assert_eq!(disc(&h, "LeftArm").1, VALID);
    // The list holds one run; clicking it jumps to its first frame, where LeftArm is red.
    h.get_by_label("frames 2–3: LeftArm").click();
    h.run();
    assert_eq!(h.state().state.playback.as_ref().unwrap().frame, 2);
    assert_eq!(disc(&h, "LeftArm").1, INVALID);
    assert_eq!(h.state().state.selected, h.state().state.skeleton.index_of("LeftArm"));
    assert!(circle_fills_at(&h, disc(&h, "LeftArm").0).contains(&INVALID));
    h.get_by_label("Next").click();
    h.run();
    assert_eq!(disc(&h, "LeftArm").1, INVALID, "frame 3");
    h.get_by_label("Next").click();
    h.run();
    assert_eq!(disc(&h, "LeftArm").1, VALID, "frame 4");
    // Playing advances at the file's 50 fps: 30 steps of 1/60 s are 25 frames (26 if the
    // step of the click counts), from frame 4 to (4 + 25) mod 6 = 5 or 0.
    h.get_by_label("Play").click();
    h.run_steps(30);
    let p = h.state().state.playback.as_ref().unwrap();
    assert!(p.playing && [5, 0].contains(&p.frame), "frame {}", p.frame);
}

#[test]
fn a_motion_can_open_at_a_frame() {
    let fx = Fixture::new(false);
    let motion = fx.path("take.txt");
    write_expmap(&motion, 4, &[(3, "RightHand", [0.0, 0.0, 1.5])]);
    let h = harness(&viewer::StartOptions { motion: Some(motion.clone()), frame: Some(3), ..fx.options() });
    assert_eq!(h.state().state.playback.as_ref().unwrap().frame, 3);
    assert_eq!(disc(&h, "RightHand").1, INVALID);
    // It opens on what is wrong: the flagged joint is selected, and drawn over every other
    // disc so that the body cannot hide it.
    let right_hand = h.state().state.skeleton.index_of("RightHand");
    assert_eq!(h.state().state.selected, right_hand);
    assert_eq!(h.state().painted.last().map(|d| d.joint), right_hand);
    let h = harness(&viewer::StartOptions { motion: Some(motion), frame: Some(4), ..fx.options() });
    assert!(h.query_by_label_contains("--frame 4: the motion has 4 frames (0 to 3)").is_some());
}

#[test]
fn opening_a_file_from_the_path_field() {
    let fx = Fixture::new(false);
    let motion = fx.path("typed.txt");
    write_expmap(&motion, 3, &[(1, "Head", [0.0, -1.2, 0.0])]);
    let mut h = harness(&fx.options());
    type_path(&mut h, &motion.display().to_string());
    h.get_by_label("Open").click();
    h.run();
    let p = h.state().state.playback.as_ref().expect("opened");
    assert_eq!(p.len(), 3);
    // 1.2 rad of twist about the head's bone is outside [−30°, 30°].
    assert!(h.query_by_label("frame 1: Head").is_some());
    h.get_by_label("Close").click();
    h.run();
    assert!(h.state().state.playback.is_none());
}

#[test]
fn bad_input_shows_an_error_in_the_window_and_the_viewer_keeps_running() {
    let fx = Fixture::new(false);
    let bad = fx.path("bad.txt");
    let mut good_line = vec!["0"; 99].join(",");
    good_line.push('\n');
    std::fs::write(&bad, format!("{good_line}0,1,oops\n")).unwrap();
    let mut h = harness(&fx.options());
    type_path(&mut h, &bad.display().to_string());
    h.get_by_label("Open").click();
    h.run();
    assert!(h.query_by_label_contains("bad.txt:2: column 3: 'oops' is not a number").is_some());
    assert!(h.state().state.playback.is_none());
    // A missing file names itself too; dismissing clears the banner.
    type_path(&mut h, "2");
    h.get_by_label("Open").click();
    h.run();
    assert_eq!(h.state().state.errors.len(), 2);
    assert!(h.query_by_label_contains("bad.txt2").is_some());
    for _ in 0..2 {
        h.get_all_by_label("Dismiss").next().unwrap().click();
        h.run();
    }
    assert!(h.state().state.errors.is_empty());
    // A BVH of no frames is refused as a motion that cannot be opened.
    let empty = fx.path("empty.bvh");
    std::fs::write(&empty, "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 3 Zrotation Xrotation Yrotation\n End Site\n {\n  OFFSET 0 10 0\n }\n}\nMOTION\nFrames: 0\nFrame Time: 0.02\n").unwrap();
    open_path(&mut h, &empty);
    let said = format!("Cannot open motion: {}: the file holds no frames; expected at least one", empty.display());
    assert_eq!(h.state().state.errors, [said]);
    h.get_by_label("Dismiss").click();
    h.run();
    // Bones or root positions of finite numbers too large to draw are refused, not drawn at
    // infinity (the camera squares distances).
    let far = |at: &str| {
        format!(
            "the root of frame 1 lies {at} units from the origin along an axis, which with the bones' reach of 10.0 is past 1e15; expected positions the viewer can draw"
        )
    };
    let bvh = |hips: &str, offset: &str, root: &str| {
        format!(
            "HIERARCHY\nROOT Hips\n{{\n OFFSET {hips}\n CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n JOINT Chest\n {{\n  OFFSET {offset}\n  CHANNELS 3 Zrotation Xrotation Yrotation\n  End Site\n  {{\n   OFFSET 0 1 0\n  }}\n }}\n}}\nMOTION\nFrames: 2\nFrame Time: 0.02\n0 0 0 0 0 0 0 0 0\n{root} 0 0 0 0 0 0\n"
        )
    };
    for (name, text, said) in [
        (
            "long.bvh",
            bvh("0 0 0", "3e38 3e38 0", "0 0 0"),
            "its bones reach past f32's range from the root; expected at most 1e15 units to draw them".to_owned(),
        ),
        (
            "longer.bvh",
            bvh("0 0 0", "0 2e15 0", "0 0 0"),
            "its bones reach 2e15 units from the root; expected at most 1e15 units to draw them".to_owned(),
        ),
        ("far.bvh", bvh("0 0 0", "0 10 0", "0 3e38 0"), far("3e38")),
        ("offset.bvh", bvh("1e20 0 0", "0 10 0", "0 0 0"), far("1e20").replace("frame 1", "frame 0")),
    ] {
        let path = fx.path(name);
        std::fs::write(&path, text).unwrap();
        open_path(&mut h, &path);
        assert_eq!(h.state().state.errors, [format!("Cannot open motion: {}: {said}", path.display())]);
        h.get_by_label("Dismiss").click();
        h.run();
    }
    // The figure still works.
    h.get_by_label("LeftArm").click();
    h.run();
    slider(&h, "s1").set_value_accesskit(120.0);
    h.run();
    assert_eq!(disc(&h, "LeftArm").1, INVALID);
}

#[test]
fn missing_limits_are_reported_and_joints_are_grey() {
    let dir = tempfile::tempdir().unwrap();
    let absent = LimitsArg::Folder(dir.path().join("absent"));
    let mut h = harness(&viewer::StartOptions { limits: Some(absent), ..Default::default() });
    assert!(h.query_by_label_contains("absent: no such folder of limits").is_some(), "the error names the folder");
    assert!(h.state().painted.iter().all(|d| d.color == viewer::judge::UNJUDGED));
    assert_eq!(h.state().painted.len(), 14);
    // Sliders still move the figure.
    slider(&h, "s1").set_value_accesskit(45.0);
    h.run();
    assert_eq!(h.state().state.sliders[h.state().state.selected.unwrap()][0], 45.0);
    // A malformed model file is reported with its name.
    std::fs::create_dir(dir.path().join("broken")).unwrap();
    std::fs::write(dir.path().join("broken").join("Head.jlim"), b"not a model").unwrap();
    let broken = LimitsArg::Folder(dir.path().join("broken"));
    let h = harness(&viewer::StartOptions { limits: Some(broken), ..Default::default() });
    assert!(h.query_by_label_contains("Head.jlim").is_some());
}

#[test]
fn the_discriminator_slice_is_rebuilt_only_when_the_twist_changes() {
    let fx = Fixture::new(true);
    let mut h = harness(&fx.options());
    let built = h.state().textures.slice_builds;
    assert!(built >= 1);
    h.run_steps(5);
    slider(&h, "s1").set_value_accesskit(10.0);
    h.run();
    assert_eq!(h.state().textures.slice_builds, built, "a swing change keeps the slice");
    slider(&h, "τ").set_value_accesskit(12.0);
    h.run();
    assert_eq!(h.state().textures.slice_builds, built + 1);
    assert!(h.query_by_label_contains("Discriminator p(valid) at τ = 12.0°").is_some());
}

#[test]
fn orbit_and_zoom_move_the_camera_and_reset_view_restores_it() {
    let fx = Fixture::new(false);
    let mut h = harness(&fx.options());
    let home = h.state().state.camera;
    let centre = egui::pos2(640.0, 400.0);
    h.drag_at(centre);
    h.step();
    h.hover_at(centre + egui::vec2(80.0, 30.0));
    h.step();
    h.drop_at(centre + egui::vec2(80.0, 30.0));
    h.run();
    let cam = h.state().state.camera;
    assert!(cam.yaw != home.yaw && cam.pitch > home.pitch, "{cam:?}");
    h.hover_at(centre);
    h.event(egui::Event::MouseWheel {
        unit: egui::MouseWheelUnit::Point,
        delta: egui::vec2(0.0, 200.0),
        phase: egui::TouchPhase::Move,
        modifiers: egui::Modifiers::NONE,
        source: egui::MouseWheelSource::Wheel,
    });
    h.run();
    assert!(h.state().state.camera.distance < home.distance);
    h.get_by_label("Reset view").click();
    h.run();
    assert_eq!(h.state().state.camera, home);
}

#[test]
fn clicking_and_hovering_joints_on_the_figure() {
    let fx = Fixture::new(true);
    let mut h = harness(&fx.options());
    let head = h.state().state.skeleton.index_of("Head").unwrap();
    assert_ne!(h.state().state.selected, Some(head));
    let (pos, _) = disc(&h, "Head");
    let verdict = "map: valid · network: p = 1.000";
    assert_eq!(h.query_all_by_label(verdict).count(), 1, "the selected joint's panel");
    assert!(h.query_by_label_contains("(s1, s2, τ) = (").is_none());
    h.hover_at(pos);
    h.run();
    assert_eq!(h.query_all_by_label(verdict).count(), 2, "and the tooltip gives the probability");
    assert!(h.query_by_label_contains("(s1, s2, τ) = (").is_some());
    h.drag_at(pos);
    h.step();
    h.drop_at(pos);
    h.run();
    assert_eq!(h.state().state.selected, Some(head));
    assert!(h.query_by_label("Selected: Head").is_some());
}

#[test]
fn the_limits_can_be_switched_between_a_folder_and_the_shipped_sets() {
    let fx = Fixture::new(false);
    let mut h = harness(&fx.options());
    assert_eq!(h.state().state.limits_label(), fx.path("paper").display().to_string());
    assert!(!h.state().state.has_discriminators());
    assert!(h.query_by_label_contains("no discriminator yet").is_some());
    h.get_by_label("limits").click();
    h.run();
    h.get_by_label("h36m/calibrated").click();
    h.run();
    assert_eq!(h.state().state.limits_label(), "shipped h36m/calibrated");
    assert!(h.state().state.has_discriminators());
    h.get_by_label("limits").click();
    h.run();
    h.get_by_label("paper").click();
    h.run();
    assert_eq!(h.state().state.limits_label(), fx.path("paper").display().to_string(), "the folder stays a choice");
}

#[test]
fn project_to_valid_moves_the_joint_and_the_pose_onto_the_limits() {
    let fx = Fixture::new(false);
    let mut h = harness(&fx.options());
    let arm = h.state().state.skeleton.index_of("LeftArm").unwrap();
    h.get_by_label("LeftArm").click();
    h.run();
    // 70° of swing: 30° outside the fixture's 40° disc.
    slider(&h, "s1").set_value_accesskit(70.0);
    h.run();
    assert_eq!(disc(&h, "LeftArm").1, INVALID);
    let before = h.state().state.locals[arm];
    h.get_by_label("Project to valid").click();
    h.run();
    let state = &h.state().state;
    assert_eq!(state.joint_state(arm), JointState::Valid);
    assert_eq!(disc(&h, "LeftArm").1, VALID);
    let moved = joint_limits::angle_between_rotations(before.normalize(), state.locals[arm]).to_degrees();
    // The nearest valid swing is the disc's edge: about 30° away.
    assert!((moved - 30.0).abs() < 1.5, "moved {moved}°");
    let summary = state.projection.clone().unwrap();
    assert_eq!(summary.moved.len(), 1);
    assert!((summary.moved[0].1 - moved).abs() < 1e-3);
    let text = format!("Projected LeftArm to valid: moved {moved:.1}°");
    assert_eq!(summary.text, text);
    assert!(h.query_by_label(&text).is_some(), "the correction is shown in degrees");
    assert!((state.sliders[arm][0] - 40.0).abs() < 1.5, "the sliders follow: {:?}", state.sliders[arm]);
    // Again: already valid, nothing moves.
    h.get_by_label("Project to valid").click();
    h.run();
    assert!(h.query_by_label("LeftArm is valid: not moved").is_some());

    // A random pose near the limits, then the whole pose projected: every joint green.
    h.get_by_label("Random pose").click();
    h.run();
    let red = h.state().painted.iter().filter(|d| d.color == INVALID).count();
    assert!(red > 0);
    h.get_by_label("Project pose to valid").click();
    h.run();
    assert!(h.state().painted.iter().all(|d| d.color == VALID), "every joint valid after the projection");
    let summary = h.state().state.projection.clone().unwrap();
    assert_eq!(summary.moved.len(), red, "the joints that were red moved");
    let largest = summary.moved.iter().map(|m| m.1).fold(0.0f32, f32::max);
    assert!(summary.text.starts_with(&format!("Projected the pose to valid: {red} joint")), "{}", summary.text);
    assert!(summary.text.contains(&format!("largest {largest:.1}°")), "{}", summary.text);
    assert!(h.query_by_label(&summary.text).is_some());
}

/// A 6-frame motion whose LeftArm is swung 120° (outside the fixture's 40°) in frames 2–3.
fn two_bad_frames(fx: &Fixture) -> std::path::PathBuf {
    let m = fx.path("take.txt");
    write_expmap(&m, 6, &[(2, "LeftArm", [-2.1, 0.0, 0.0]), (3, "LeftArm", [-2.1, 0.0, 0.0])]);
    m
}

#[test]
fn disagreement_asked_for_limits_without_discriminators_is_off_and_invalid_frames_are_listed() {
    let fx = Fixture::new(false);
    let motion = two_bad_frames(&fx);
    let h = harness(&viewer::StartOptions { motion: Some(motion), disagreement: true, ..fx.options() });
    assert!(!h.state().state.disagreement, "the switch is disabled for these limits, so it is off");
    let said = &h.state().state.errors;
    assert!(
        said.len() == 1 && said[0].starts_with("--disagreement: the limits ") && said[0].contains("no discriminators"),
        "{said:?}"
    );
    assert!(h.query_by_label("2 of 6 frames flagged").is_some());
    assert!(h.query_by_label("frames 2–3: LeftArm").is_some());
}

#[test]
fn switching_to_limits_without_discriminators_turns_disagreement_off() {
    let fx = Fixture::new(false);
    let mut h = harness(&viewer::StartOptions { motion: Some(two_bad_frames(&fx)), ..fx.options() });
    h.get_by_label("limits").click();
    h.run();
    h.get_by_label("h36m/calibrated").click();
    h.run();
    h.get_by_label("Where they disagree").click();
    h.run();
    assert!(h.state().state.disagreement);
    h.get_by_label("limits").click();
    h.run();
    h.get_by_label("paper").click();
    h.run();
    assert!(!h.state().state.has_discriminators());
    assert!(!h.state().state.disagreement, "a disabled switch does not stay on");
    assert!(h.query_by_label("frames 2–3: LeftArm").is_some(), "invalid frames are listed again");
}

#[test]
fn moving_a_slider_or_clicking_the_occupancy_map_during_playback_pauses_it() {
    let fx = Fixture::new(false);
    let motion = fx.path("still.txt");
    write_expmap(&motion, 50, &[]);
    let mut h = harness(&viewer::StartOptions { motion: Some(motion), ..fx.options() });
    let arm = h.state().state.skeleton.index_of("LeftArm").unwrap();
    h.get_by_label("LeftArm").click();
    h.run();
    h.get_by_label("Play").click();
    h.run_steps(2);
    slider(&h, "s1").set_value_accesskit(120.0);
    h.run_steps(5);
    let p = h.state().state.playback.as_ref().unwrap();
    assert!(!p.playing, "the slider paused playback");
    assert_eq!(slider_s1(&h, arm), 120.0, "the next frames did not overwrite the slider");
    assert_eq!(disc(&h, "LeftArm").1, INVALID);

    // The occupancy map: play again, click right of its centre (positive s1, within 40°).
    h.get_by_label("Play").click();
    h.run_steps(2);
    assert!(h.state().state.playback.as_ref().unwrap().playing);
    let label = h.get_by_label_contains("Swing occupancy").rect();
    let centre = egui::pos2(label.left() + 110.0, label.bottom() + 4.0 + 110.0);
    let at = centre + egui::vec2(20.0, 0.0);
    h.drag_at(at);
    h.step();
    h.drop_at(at);
    h.run_steps(5);
    let s = &h.state().state;
    assert!(!s.playback.as_ref().unwrap().playing, "the click paused playback");
    assert!(s.sliders[arm][0] > 1.0 && s.sliders[arm][0] < 40.0, "{:?}", s.sliders[arm]);
    assert_eq!(disc(&h, "LeftArm").1, VALID);
}

#[test]
fn the_figure_is_drawn_large_at_the_smallest_window() {
    let fx = Fixture::new(false);
    let motion = fx.path("still.txt");
    write_expmap(&motion, 5, &[]);
    let options = viewer::StartOptions { motion: Some(motion), ..fx.options() };
    let app = viewer::ViewerApp::new(viewer::AppState::new(&options));
    let mut h = egui_kittest::Harness::builder()
        .with_size(viewer::cli::MIN_SIZE)
        .build_ui_state(|ui, app: &mut viewer::ViewerApp| app.ui(ui), app);
    h.run();
    let ys = h.state().painted.iter().map(|d| d.pos.y);
    let (top, bottom) = ys.fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), y| (a.min(y), b.max(y)));
    // 435 points at the default 1280×800; 55 at 600×400, which the command line took before.
    assert!(bottom - top > 200.0, "the discs span {} points", bottom - top);
}

#[test]
fn play_is_disabled_for_a_motion_of_one_frame() {
    let fx = Fixture::new(false);
    let motion = fx.path("one.txt");
    write_expmap(&motion, 1, &[]);
    let mut h = harness(&viewer::StartOptions { motion: Some(motion), ..fx.options() });
    assert!(h.get_by_label("Play").accesskit_node().is_disabled());
    h.get_by_label("Play").click();
    // Playing would request a repaint every frame: try_run would give up on a busy loop.
    assert!(h.try_run().is_ok());
    assert!(!h.state().state.playback.as_ref().unwrap().playing);
    h.get_by_label("Play").hover();
    h.run();
    assert!(h.query_by_label("A motion of one frame does not play").is_some(), "the reason is given on hover");
}

#[test]
fn a_twist_of_180_degrees_is_not_reported_as_a_swing_past_180() {
    let fx = Fixture::new(false);
    let mut h = harness(&fx.options());
    h.get_by_label("LeftArm").click();
    h.run();
    let set = |h: &mut egui_kittest::Harness<'_, viewer::ViewerApp>, values: [f64; 3]| {
        for (label, value) in ["s1", "s2", "τ"].into_iter().zip(values) {
            slider(h, label).set_value_accesskit(value);
            h.run();
        }
    };
    for tau in [180.0, -180.0] {
        set(&mut h, [0.0, 0.0, tau]);
        assert!(h.query_by_label_contains("swing passes 180°").is_none(), "τ = {tau}°: the swing is 0°");
    }
    // A swing of 255° is one of 105° the other way: that is reported.
    set(&mut h, [180.0, 180.0, 0.0]);
    assert!(h.query_by_label_contains("The sliders' swing passes 180°").is_some());
}

#[test]
fn an_amc_without_its_asf_a_folder_and_an_unknown_format_are_explained_in_terms_a_user_can_act_on() {
    let fx = Fixture::new(false);
    let amc = fx.path("lonely.amc");
    std::fs::write(&amc, ":FULLY-SPECIFIED\n:DEGREES\n1\nroot 0 0 0 0 0 0\n").unwrap();
    let mut h = harness(&viewer::StartOptions { motion: Some(amc.clone()), ..fx.options() });
    let shown = format!(
        "Cannot open motion: {}: cannot find the ASF skeleton of this AMC: no lonely.asf in {}, and the folder holds 0 .asf files, not one; put the AMC's .asf beside it, named lonely.asf",
        amc.display(),
        fx.dir.path().display()
    );
    assert_eq!(h.state().state.errors.join("\n"), shown);
    assert!(h.query_by_label(&shown).is_some());
    let folder = fx.path("paper");
    open_path(&mut h, &folder);
    let shown = format!(
        "Cannot open motion: {}: a folder, not a file; expected a mocap file (BVH, AMC or exp-map text)",
        folder.display()
    );
    assert!(h.query_by_label(&shown).is_some(), "{:?}", h.state().state.errors);
    // A file whose format cannot be told: the way out is the command line's --format.
    let odd = fx.path("notes.dat");
    std::fs::write(&odd, "hello\n").unwrap();
    open_path(&mut h, &odd);
    let shown = format!(
        "Cannot open motion: {}:1: cannot tell the format: expected a .bvh file, an .amc file or exp-map text (.txt, .txt.gz) with 99 or 117 columns; start the viewer with --format (h36m, cmu-expmap, bvh, asf-amc) to read it as one of these",
        odd.display()
    );
    assert!(h.query_by_label(&shown).is_some(), "{:?}", h.state().state.errors);
}

#[test]
fn open_without_a_path_asks_for_one_and_a_repeated_error_is_shown_once() {
    let fx = Fixture::new(false);
    let mut h = harness(&fx.options());
    h.get_by_label("Open").click();
    h.run();
    let asked = "No motion path: type the path of a motion file in the Motion field, then Open";
    assert_eq!(h.state().state.errors, [asked]);
    assert!(h.query_by_label(asked).is_some());
    h.get_by_label("Dismiss").click();
    h.run();
    type_path(&mut h, "/no/such/take.bvh");
    for _ in 0..5 {
        h.get_by_label("Open").click();
        h.run();
    }
    assert_eq!(h.get_all_by_label("Dismiss").count(), 1, "{:?}", h.state().state.errors);
    assert!(h.query_by_label_contains("/no/such/take.bvh: No such file or directory").is_some());
    // Once dismissed, the same failure is shown again.
    h.get_by_label("Dismiss").click();
    h.run();
    h.get_by_label("Open").click();
    h.run();
    assert_eq!(h.state().state.errors.len(), 1);
}

#[test]
fn the_anomaly_list_is_kept_while_playing_and_found_again_when_the_judge_or_limits_change() {
    type H = egui_kittest::Harness<'static, viewer::ViewerApp>;
    let fx = Fixture::new(true);
    let mut h = harness(&viewer::StartOptions { motion: Some(two_bad_frames(&fx)), ..fx.options() });
    let builds = |h: &H| h.state().state.playback.as_ref().unwrap().anomaly_builds();
    let flagged = |h: &H| (0..=6).find(|k| h.query_by_label(&format!("{k} of 6 frames flagged")).is_some());
    let first = builds(&h);
    h.get_by_label("Next").click();
    h.run();
    h.get_by_label("Play").click();
    h.run_steps(10);
    h.get_by_label("Pause").click();
    h.run();
    assert_eq!(builds(&h), first, "stepping and playing keep the list");
    assert_eq!(flagged(&h), Some(2));
    // Map and network both reject the 120° swing: no disagreement.
    h.get_by_label("Where they disagree").click();
    h.run();
    assert_eq!((flagged(&h), builds(&h)), (Some(0), first + 1));
    assert!(h.query_by_label("frames 2–3: LeftArm").is_none());
    h.get_by_label("Where they disagree").click();
    h.run();
    assert_eq!((flagged(&h), builds(&h)), (Some(2), first + 2));
    assert!(h.query_by_label("frames 2–3: LeftArm").is_some());
    // Other limits judge the motion again: the count shown is theirs.
    h.get_by_label("limits").click();
    h.run();
    h.get_by_label("h36m/calibrated").click();
    h.run();
    let s = &h.state().state;
    let runs = s.playback.as_ref().unwrap().verdicts().runs(s.judge, false);
    let fresh: usize = runs.iter().map(|r| r.end - r.start + 1).sum();
    assert_ne!(fresh, 2, "a count that the cached list could not show");
    assert_eq!((flagged(&h), builds(&h)), (Some(fresh), first + 3));
}

#[test]
fn one_frame_and_one_run_are_counted_in_the_singular() {
    let fx = Fixture::new(false);
    let h = harness(&viewer::StartOptions { motion: Some(two_bad_frames(&fx)), ..fx.options() });
    assert!(h.query_by_label("Frames with invalid joints: 1 run").is_some());
    let one = fx.path("one.txt");
    write_expmap(&one, 1, &[]);
    let h = harness(&viewer::StartOptions { motion: Some(one), frame: Some(1), ..fx.options() });
    assert!(h.query_by_label("0 of 1 frame flagged").is_some());
    assert!(h.query_by_label("Frames with invalid joints: 0 runs").is_some());
    assert_eq!(h.state().state.errors, ["--frame 1: the motion has 1 frame (0 to 0)"]);
}

#[test]
fn a_skeleton_without_limited_joints_says_there_is_none_to_select() {
    let fx = Fixture::new(false);
    let bvh = fx.path("root.bvh");
    std::fs::write(
        &bvh,
        "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n End Site\n {\n  OFFSET 0 10 0\n }\n}\nMOTION\nFrames: 2\nFrame Time: 0.02\n0 0 0 0 0 0\n0 0 0 0 0 0\n",
    )
    .unwrap();
    let h = harness(&viewer::StartOptions { motion: Some(bvh), disagreement: true, ..fx.options() });
    assert!(h.state().state.binding.joints.is_empty(), "{:?}", h.state().state.errors);
    assert!(h.query_by_label_contains("No joint to judge: this skeleton has no three-axis joint").is_some());
    assert!(h.query_by_label_contains("Select a joint").is_none());
    // Limits that judge nothing here have nothing to compare, whatever they hold.
    let said = &h.state().state.errors;
    assert!(
        said.iter().any(|e| e.starts_with("--disagreement: the limits ")
            && e.ends_with("judge none of this skeleton's joints, so there is nothing to compare")),
        "{said:?}"
    );
}

#[test]
fn format_forces_how_every_motion_is_read() {
    let fx = Fixture::new(false);
    // Exp-map text under a BVH's name: read as a BVH it fails; with --format h36m it opens, and
    // so does one opened later in the viewer.
    let (first, second) = (fx.path("take.bvh"), fx.path("other.bvh"));
    write_expmap(&first, 6, &[]);
    write_expmap(&second, 4, &[]);
    let detected = harness(&viewer::StartOptions { motion: Some(first.clone()), ..fx.options() });
    assert!(
        detected.state().state.playback.is_none()
            && detected.state().state.errors[0].starts_with("Cannot open motion: ")
    );
    let format = Some(joint_limits::Format::H36mExpmap);
    let mut h = harness(&viewer::StartOptions { motion: Some(first), format, ..fx.options() });
    assert_eq!(h.state().state.playback.as_ref().map(viewer::playback::Playback::len), Some(6));
    h.state_mut().state.open_motion(&second);
    h.run();
    assert_eq!(h.state().state.playback.as_ref().map(viewer::playback::Playback::len), Some(4));
    assert!(h.state().state.errors.is_empty(), "{:?}", h.state().state.errors);
}

#[test]
fn space_plays_and_pauses_and_the_arrows_step_while_no_widget_has_the_keyboard() {
    let fx = Fixture::new(false);
    let motion = fx.path("take.txt");
    write_expmap(&motion, 10, &[]);
    let mut h = harness(&viewer::StartOptions { motion: Some(motion), ..fx.options() });
    type H = egui_kittest::Harness<'static, viewer::ViewerApp>;
    let frame = |h: &H| h.state().state.playback.as_ref().unwrap().frame;
    let playing = |h: &H| h.state().state.playback.as_ref().unwrap().playing;
    h.key_press(egui::Key::ArrowRight);
    h.run();
    h.key_press(egui::Key::ArrowRight);
    h.run();
    h.key_press(egui::Key::ArrowLeft);
    h.run();
    assert_eq!(frame(&h), 1);
    h.key_press(egui::Key::Space);
    h.step(); // playing repaints every frame: it would not settle
    assert!(playing(&h));
    h.key_press(egui::Key::Space);
    h.run();
    assert!(!playing(&h));
    h.state_mut().state.seek(1);
    h.run();
    // Typing a path takes every key: a space in it neither plays nor steps.
    h.get_by_label("Motion:").click();
    h.run();
    h.key_press(egui::Key::Space);
    h.key_press(egui::Key::ArrowRight);
    h.run();
    assert_eq!((frame(&h), playing(&h)), (1, false));
}
