//! The viewer on a user's own capture: another person's BVH of Human3.6M's joints, judged
//! through its rest pose as the original take is judged as it is.

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use joint_limits::{Judge, KnownSkeleton, Motion};
use joint_limits_tests::{another_persons_bvh, shared_data};
use viewer::{AppState, StartOptions, ViewerApp};

#[test]
fn the_viewer_judges_another_persons_bvh_through_its_rest_pose_as_the_original() {
    let Some(s8) = shared_data("h36m/S8") else { return };
    let take = s8.join("walking_1.txt.gz");
    let motion = Motion::read(&take, None).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let bvh = dir.path().join("person.bvh");
    std::fs::write(&bvh, another_persons_bvh(&motion, 1.0)).unwrap();
    let open =
        |path: &std::path::Path| AppState::new(&StartOptions { motion: Some(path.into()), ..Default::default() });
    let (mut original, mut person) = (open(&take), open(&bvh));
    for s in [&original, &person] {
        assert!(s.errors.is_empty(), "{:?}", s.errors);
        assert_eq!(s.limits_label(), "shipped h36m/paper");
    }
    assert!(original.binding.fits_as_is() && original.binding.rest_pose().is_none());
    let (to, apart) = person.binding.rest_pose().expect("converted through its rest pose");
    assert_eq!(to, KnownSkeleton::H36m);
    assert!(apart.mismatches.len() >= 10, "{apart}");
    let names = |s: &AppState, joints: &[usize]| -> Vec<String> {
        joints.iter().map(|&j| s.skeleton.joints()[j].name.clone()).collect()
    };
    let (judged, person_judged) = (original.binding.judged().to_vec(), person.binding.judged().to_vec());
    assert_eq!(judged.len(), 14);
    assert_eq!(names(&original, &judged), names(&person, &person_judged));
    // The BVH's knees and elbows turn about three axes: shown with sliders, without a model.
    assert_eq!(person.binding.missing.len(), person.binding.joints.len() - 14, "{:?}", person.binding.missing);
    // Frame by frame, the same joints are flagged, but for frames the BVH's six decimals move
    // across a boundary; and the paper's map does flag frames of this unseen person.
    let frames = motion.frames.len();
    let (a, b) = (original.playback.as_ref().unwrap().verdicts(), person.playback.as_ref().unwrap().verdicts());
    for judge in Judge::ALL.iter().copied() {
        let flagged = |s: &AppState, v: &viewer::playback::FrameVerdicts, f| names(s, &v.flagged(f, judge, false));
        let differing = (0..frames).filter(|&f| flagged(&original, a, f) != flagged(&person, b, f)).count();
        let any = (0..frames).filter(|&f| !a.flagged(f, judge, false).is_empty()).count();
        assert!(differing <= 2 && any > 0, "{judge:?}: {differing} of {frames} frames differ, {any} flagged");
    }
    // Opened at a flagged frame (as `train audit`'s command does), the first joint flagged is
    // selected, as on the original.
    let f = (0..frames).find(|&f| !a.flagged(f, Judge::Discriminator, false).is_empty()).unwrap();
    let at = |path: &std::path::Path| {
        let s = AppState::new(&StartOptions { motion: Some(path.into()), frame: Some(f), ..Default::default() });
        s.selected.map(|j| s.skeleton.joints()[j].name.clone())
    };
    assert_eq!(at(&bvh), at(&take));
    assert_eq!(at(&take), Some(names(&original, &a.flagged(f, Judge::Discriminator, false))[0].clone()));
    // The window says the limits judge it through its rest pose, and paints that joint red.
    let options = StartOptions { motion: Some(bvh.clone()), frame: Some(f), ..Default::default() };
    let app = ViewerApp::new(AppState::new(&options));
    let mut h = Harness::builder().with_size([1280.0, 800.0]).build_ui_state(|ui, app: &mut ViewerApp| app.ui(ui), app);
    h.run();
    assert!(h.query_by_label_contains("is converted to the h36m rest pose before it is judged").is_some());
    let selected = h.state().state.selected.unwrap();
    let disc = h.state().painted.iter().find(|d| d.joint == selected).map(|d| d.color);
    assert_eq!(disc, Some(viewer::judge::INVALID));
    // The sliders show each joint's swing and twist in the limits' joint frames: as on the
    // original, to the BVH's rounding.
    for f in [0, frames / 3, frames - 1] {
        original.seek(f);
        person.seek(f);
        for (&j, &k) in judged.iter().zip(&person_judged) {
            let (x, y) = (original.sliders[j], person.sliders[k]);
            assert!(x.iter().zip(y).all(|(x, y)| (x - y).abs() < 0.01), "frame {f}, joint {j}: {x:?} vs {y:?}");
        }
    }
}
