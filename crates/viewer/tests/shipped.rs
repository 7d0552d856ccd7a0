//! The viewer as a newcomer starts it: on the limits shipped inside the binary, with no
//! option.

mod common;

use common::{disc, harness};
use egui::accesskit::Role;
use egui_kittest::kittest::Queryable;
use joint_limits::{Judge, KnownSkeleton};
use viewer::StartOptions;
use viewer::judge::{INVALID, JointState, VALID};

#[test]
fn shipped_limits_load_and_an_arm_through_the_body_turns_red() {
    let mut h = harness(&StartOptions { judge: Judge::Map, ..StartOptions::default() });
    let state = &h.state().state;
    assert!(state.errors.is_empty(), "{:?}", state.errors);
    assert_eq!(state.limits_label(), "shipped h36m/paper");
    assert!(state.binding.missing.is_empty() && state.binding.unbound.is_empty(), "all 14 joints judged");
    // The start pose is each joint's most frequent rotation: valid by Eq. (6) by construction.
    assert_eq!(h.state().painted.len(), 14);
    assert!(h.state().painted.iter().all(|d| d.color == VALID), "{:?}", h.state().painted);

    h.get_by_label("LeftArm").click();
    h.run();
    // 120° of swing about the joint frame's z takes the upper arm through the chest.
    for (label, value) in [("s1", 0.0), ("s2", -120.0), ("τ", 0.0)] {
        h.get_by_role_and_label(Role::Slider, label).set_value_accesskit(value);
        h.run();
    }
    let arm = h.state().state.skeleton.index_of("LeftArm").unwrap();
    assert_eq!(h.state().state.joint_state(arm), JointState::Invalid);
    assert_eq!(disc(&h, "LeftArm").1, INVALID);
    h.get_by_label("Reset joint").click();
    h.run();
    assert_eq!(disc(&h, "LeftArm").1, VALID);
}

/// A BVH of CMU's naming: joints called Neck, Head and LeftShoulder as in Human3.6M, but hung
/// from other parents (lowerneck, LeftCollar) and ending in other children.
const CMU_LIKE_BVH: &str = "HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
  JOINT LowerBack
  {
    OFFSET 0 2 0
    CHANNELS 3 Zrotation Yrotation Xrotation
    JOINT lowerneck
    {
      OFFSET 0 2 0
      CHANNELS 3 Zrotation Yrotation Xrotation
      JOINT Neck
      {
        OFFSET 0 1.6 0.1
        CHANNELS 3 Zrotation Yrotation Xrotation
        JOINT Head
        {
          OFFSET 0 1.6 0
          CHANNELS 3 Zrotation Yrotation Xrotation
          End Site
          {
            OFFSET 0 1 0
          }
        }
      }
    }
    JOINT LeftCollar
    {
      OFFSET 0 2 0
      CHANNELS 3 Zrotation Yrotation Xrotation
      JOINT LeftShoulder
      {
        OFFSET 3 0 0
        CHANNELS 3 Zrotation Yrotation Xrotation
        End Site
        {
          OFFSET 2 0 0
        }
      }
    }
  }
}
MOTION
Frames: 3
Frame Time: 0.0083333
0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0
0 0 0 0 0 0 0 0 0 0 0 0 0 0 60 0 0 0 0 0 0 0 0 0
0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 90 0 0 0 0 0 0 0 0
";

#[test]
fn a_bvh_whose_rotations_look_like_radians_opens_with_a_note_that_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("radians.bvh");
    // The same frames, their rotations written in radians (60° as 1.0472, 90° as 1.5708).
    std::fs::write(&path, CMU_LIKE_BVH.replace(" 60 ", " 1.0472 ").replace(" 90 ", " 1.5708 ")).unwrap();
    let mut h = harness(&StartOptions { motion: Some(path.clone()), ..StartOptions::default() });
    let state = &h.state().state;
    assert!(state.playback.as_ref().is_some_and(|p| p.len() == 3), "{:?}", state.errors);
    assert!(state.errors.is_empty(), "a note, not an error: {:?}", state.errors);
    assert_eq!(state.notes.len(), 1, "{:?}", state.notes);
    let note = format!(
        "{}: every rotation in it lies within ±1.57 (read as degrees: 1.57°), as if written in radians",
        path.display()
    );
    assert!(state.notes[0].starts_with(&note), "{}", state.notes[0]);
    // The window shows it until dismissed.
    assert!(h.query_by_label_contains("as if written in radians").is_some());
    h.get_by_label("Dismiss").click();
    h.run();
    assert!(h.state().state.notes.is_empty() && h.query_by_label_contains("as if written in radians").is_none());
    // In degrees, no note.
    std::fs::write(&path, CMU_LIKE_BVH).unwrap();
    let state = viewer::AppState::new(&StartOptions { motion: Some(path), ..StartOptions::default() });
    assert!(state.errors.is_empty() && state.notes.is_empty(), "{:?} {:?}", state.errors, state.notes);
}

#[test]
fn a_motion_of_another_skeleton_is_not_judged_by_limits_of_shared_names() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cmu_like.bvh");
    std::fs::write(&path, CMU_LIKE_BVH).unwrap();
    let h = harness(&StartOptions { motion: Some(path), ..StartOptions::default() });
    let state = &h.state().state;
    assert!(state.playback.as_ref().is_some_and(|p| p.len() == 3), "{:?}", state.errors);
    // The shipped limits name Neck, Head and LeftShoulder, but their joints differ here.
    assert!(!state.binding.is_bound());
    let reasons = state.binding.unbound.join("\n");
    for why in [
        "Neck: its parent is lowerneck",
        "Head: its bone runs to an end site",
        "LeftShoulder: its parent is LeftCollar",
    ] {
        assert!(reasons.contains(why), "{reasons}");
    }
    assert!(h.state().painted.iter().all(|d| d.color == viewer::judge::UNJUDGED), "every joint grey");
    assert!(h.query_by_label_contains("were learned on another skeleton").is_some(), "the window says why");
    assert!(h.query_by_label("0 of 3 frames flagged").is_some(), "no frame is flagged by foreign limits");
}

#[test]
fn the_limits_picker_switches_to_the_cmu_set_and_shows_the_cmu_skeleton() {
    let mut h = harness(&StartOptions { judge: Judge::Map, ..StartOptions::default() });
    assert_eq!(KnownSkeleton::of(&h.state().state.skeleton), Some(KnownSkeleton::H36m));
    for (name, skeleton, joints) in
        [("cmu/calibrated", KnownSkeleton::CmuExpmap, 10), ("h36m/paper", KnownSkeleton::H36m, 14)]
    {
        h.get_by_label("limits").click();
        h.run();
        h.get_by_label(name).click();
        h.run();
        let state = &h.state().state;
        assert!(state.errors.is_empty(), "{name}: {:?}", state.errors);
        assert_eq!(state.limits_label(), format!("shipped {name}"));
        assert_eq!(KnownSkeleton::of(&state.skeleton), Some(skeleton), "{name}");
        assert!(state.binding.missing.is_empty() && state.binding.unbound.is_empty(), "{name}");
        // Each joint in its most frequent rotation of the set's data: valid by construction.
        assert_eq!(h.state().painted.len(), joints, "{name}");
        assert!(h.state().painted.iter().all(|d| d.color == VALID), "{name}: {:?}", h.state().painted);
    }
    // The CMU figure's joints are named from its skeleton in the joint list.
    h.get_by_label("limits").click();
    h.run();
    h.get_by_label("cmu/paper").click();
    h.run();
    assert!(h.query_by_label("LowerBack").is_some() && h.query_by_label("Neck1").is_some());
}

#[test]
fn a_method_named_alone_follows_the_motion_s_skeleton_and_a_full_name_stays() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cmu_rest.txt");
    let line = vec!["0"; 117].join(",");
    std::fs::write(&path, format!("{line}\n{line}\n")).unwrap();
    let start = |limits: &str| StartOptions {
        limits: Some(limits.parse().unwrap()),
        motion: Some(path.clone()),
        judge: Judge::Map,
        ..StartOptions::default()
    };
    let h = harness(&start("calibrated"));
    let state = &h.state().state;
    assert!(state.errors.is_empty(), "{:?}", state.errors);
    assert_eq!(KnownSkeleton::of(&state.skeleton), Some(KnownSkeleton::CmuExpmap));
    assert_eq!(state.limits_label(), "shipped cmu/calibrated");
    assert!(state.binding.missing.is_empty() && state.binding.unbound.is_empty());
    assert_eq!(h.state().painted.len(), 10, "CMU's ten limited joints judged");
    // Named in full, Human3.6M's set stays, and judges nothing of this skeleton.
    let h = harness(&start("h36m/calibrated"));
    let state = &h.state().state;
    assert_eq!(state.limits_label(), "shipped h36m/calibrated");
    assert!(!state.binding.is_bound());
    assert!(h.state().painted.iter().all(|d| d.color == viewer::judge::UNJUDGED), "every joint grey");
}

#[test]
fn a_method_keeps_following_through_motions_and_back_to_the_figure_without_one() {
    let dir = tempfile::tempdir().unwrap();
    let cmu = dir.path().join("cmu_rest.txt");
    std::fs::write(&cmu, format!("{}\n", vec!["0"; 117].join(","))).unwrap();
    let odd = dir.path().join("cmu_like.bvh");
    std::fs::write(&odd, CMU_LIKE_BVH).unwrap();
    let limits = Some("paper".parse().unwrap());
    let mut state = viewer::AppState::new(&StartOptions { limits, ..StartOptions::default() });
    let shown = |s: &viewer::AppState| (KnownSkeleton::of(&s.skeleton), s.limits_label());
    assert_eq!(shown(&state), (Some(KnownSkeleton::H36m), "shipped h36m/paper".to_owned()));
    state.open_motion(&cmu);
    assert_eq!(shown(&state), (Some(KnownSkeleton::CmuExpmap), "shipped cmu/paper".to_owned()));
    // A skeleton no set fits keeps the set in use, judging nothing.
    state.open_motion(&odd);
    assert_eq!(shown(&state), (None, "shipped cmu/paper".to_owned()));
    assert!(!state.binding.is_bound());
    // Without a motion, the method's Human3.6M set on the Human3.6M figure, as at start.
    state.close_motion();
    assert_eq!(shown(&state), (Some(KnownSkeleton::H36m), "shipped h36m/paper".to_owned()));
    assert!(state.binding.is_bound());
    state.open_motion(&cmu);
    state.close_motion();
    assert_eq!(shown(&state), (Some(KnownSkeleton::H36m), "shipped h36m/paper".to_owned()));
    assert!(state.errors.is_empty(), "{:?}", state.errors);
}
