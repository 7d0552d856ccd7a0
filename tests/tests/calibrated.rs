//! The shipped calibrated limits: rebuilt from the shared Human3.6M data, bit for bit, with
//! the promises of their calibration.

use joint_limits::{JointModel, LimitsMode};
use joint_limits_tests::shared_data;
use std::path::Path;
use train::maps::{MapsArgs, build};

/// `train maps --data $JOINT_LIMITS_DATA/h36m --limits calibrated` rebuilds the shipped
/// calibrated limits exactly: the same calibration (every fold's figures, every level) and the
/// same region.
#[test]
fn shipped_calibrated_limits_are_reproduced_from_the_shared_data() {
    let Some(data) = shared_data("h36m") else { return };
    let dir = tempfile::tempdir().unwrap();
    let mut args = MapsArgs::new(&data, dir.path());
    args.limits = LimitsMode::Calibrated;
    let built = build(&args).unwrap();
    assert_eq!((built.files, built.frames, built.models.len()), (134, 312_069, 14));
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/h36m/calibrated");
    for m in &built.models {
        let asset = JointModel::load(shipped.join(format!("{}.jlim", m.joint()))).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!((asset.spec(), asset.mode()), (m.spec(), LimitsMode::Calibrated));
        let (a, b) = (asset.map().source().calibration().unwrap(), m.map().source().calibration().unwrap());
        assert_eq!(a, b, "{}: the calibration differs", m.joint());
        assert!(asset.map() == m.map(), "{}: the region differs", m.joint());
        // What the calibration promises: the mean held-out acceptance reaches the coverage, over
        // the five subjects, at the level in use.
        let folds: Vec<&str> = b.folds.iter().map(|f| f.held_out.as_str()).collect();
        assert_eq!(folds, ["S1", "S5", "S6", "S7", "S8"], "{}", m.joint());
        let mean = b.folds.iter().map(|f| f.acceptance).sum::<f64>() / b.folds.len() as f64;
        assert!(b.coverage_reached && mean >= 0.99 - 1e-9, "{}: {mean}", m.joint());
        assert_eq!(b.levels[b.chosen].coverage, 0.99);
        assert_eq!(
            asset.provenance().map_command,
            "train maps --data ../shared/data/h36m --limits calibrated --coverage 0.99 --folds subjects"
        );
        // A model file of at most 1 MB per joint.
        assert!(std::fs::metadata(shipped.join(format!("{}.jlim", m.joint()))).unwrap().len() <= 1 << 20);
    }
}
