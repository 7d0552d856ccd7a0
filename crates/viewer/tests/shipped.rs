//! The viewer as a newcomer starts it: on the limits shipped in `assets/h36m/` (committed, so
//! present on a fresh clone), with no option.

mod common;

use common::{disc, harness};
use egui::accesskit::Role;
use egui_kittest::kittest::Queryable;
use viewer::StartOptions;
use viewer::judge::{INVALID, JointState, Judge, VALID};

#[test]
fn shipped_limits_load_and_an_arm_through_the_body_turns_red() {
    let mut h = harness(&StartOptions { judge: Judge::LookupMap, ..StartOptions::default() });
    let state = &h.state().state;
    assert!(state.errors.is_empty(), "{:?}", state.errors);
    let dir = state.limits_dir().expect("shipped limits loaded").to_owned();
    assert!(dir.starts_with(viewer::state::shipped_limits_root()), "{}", dir.display());
    assert!(state.binding.missing.is_empty() && state.binding.mismatched.is_empty(), "all 14 joints judged");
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
