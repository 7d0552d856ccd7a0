//! `train compare-akhter` on the shared data: Akhter & Black's release and Human3.6M, with
//! limits built from S1, S5, S6, S7 and S8 held out.

use joint_limits_tests::shared_data;
use train::compare::{CompareArgs, TABLE2_JOINT, TRAINING_SUBJECTS, compare};

#[test]
fn compare_akhter_on_the_shared_data() {
    let (Some(release), Some(h36m)) = (shared_data("akhter"), shared_data("h36m")) else { return };
    let mut args = CompareArgs::new();
    args.model = Some(release);
    args.data = Some(h36m);
    // Fewer networks than the command's default (4 sizes × 20): the figures checked here do
    // not depend on them.
    args.hidden = vec![8];
    args.ensemble = 2;
    let c = compare(&args).unwrap();
    let f = 100.0 * c.testing_set_valid_fraction;
    println!("testing set: {f:.2} % valid; Table 2 on {TABLE2_JOINT}: {:?}; held out: {:?}", c.table2, c.heldout_table);
    assert!((f - 98.0).abs() <= 0.5, "their release reports about 98 %, measured {f:.2} %");
    assert_eq!((c.testing_set.poses, c.testing_set.judged_bones), (1000, 11_000));
    // The held-out subject was never seen by the limits compared on it.
    assert!(!c.limits.subjects.iter().any(|s| s == "S8"), "{:?}", c.limits.subjects);
    assert_eq!(c.limits.subjects, TRAINING_SUBJECTS);
    assert_eq!(c.heldout_subject, "S8");
    assert!(c.heldout_frames > 0);
    for j in &c.joints {
        for (what, m) in [("table2", j.table2), ("held out", j.heldout)] {
            assert_eq!(m.judged() + m.not_judged, if what == "table2" { 15_000 } else { c.heldout_frames });
            for row in m.percent() {
                if row.iter().all(|x| x.is_finite()) {
                    assert!((row[0] + row[1] - 100.0).abs() < 1e-9, "{} {what}: {row:?}", j.joint);
                }
            }
        }
        // Our discriminator is trained on balanced samples: both rows of Table 2 are filled.
        assert!(j.table2.percent().iter().flatten().all(|x| x.is_finite()), "{}", j.joint);
    }
}
