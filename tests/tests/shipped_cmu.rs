//! The shipped CMU limits (`assets/cmu/`): rebuilt from the shared CMU exp-map training takes,
//! bit for bit, without the `test` takes, labelled with the CMU terms, embedded and bound to the
//! CMU skeleton.

use joint_limits::{LimitSet, LimitsMode, Skeleton, shipped};
use joint_limits_tests::shared_data;
use std::path::Path;
use train::calibrate::Folds;
use train::maps::{MapsArgs, build};

fn assets(method: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/cmu").join(method)
}

/// `train maps --data $JOINT_LIMITS_DATA/cmu/expmap/train [--limits calibrated …]` rebuilds the
/// shipped maps exactly, from the seven training activities' 32 takes and none of the test takes.
#[test]
fn shipped_cmu_limits_are_reproduced_from_the_training_takes() {
    let Some(data) = shared_data("cmu/expmap/train") else { return };
    for (method, mode) in [("paper", LimitsMode::Paper), ("calibrated", LimitsMode::Calibrated)] {
        let dir = tempfile::tempdir().unwrap();
        let mut args = MapsArgs::new(&data, dir.path());
        args.limits = mode;
        args.folds = (mode == LimitsMode::Calibrated).then_some(Folds::Subjects);
        let built = build(&args).unwrap();
        assert_eq!((built.files, built.frames, built.models.len()), (32, 33_794, 10), "{method}");
        let shipped = LimitSet::load(assets(method)).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(shipped.len(), built.models.len());
        for m in &built.models {
            let asset = shipped.get(m.joint()).unwrap();
            assert_eq!((asset.spec(), asset.mode()), (m.spec(), mode), "{method} {}", m.joint());
            assert!(asset.map() == m.map(), "{method} {}: the map differs", m.joint());
            let p = asset.provenance();
            let expected = match mode {
                LimitsMode::Paper => "train maps --data ../shared/data/cmu/expmap/train".to_owned(),
                LimitsMode::Calibrated => {
                    "train maps --data ../shared/data/cmu/expmap/train --limits calibrated --coverage 0.99 --folds subjects"
                        .to_owned()
                }
            };
            assert_eq!(p.map_command, expected, "{method} {}", m.joint());
            assert!(asset.discriminator().is_some(), "{method} {}: shipped with its discriminator", m.joint());
            if mode == LimitsMode::Calibrated {
                let (a, b) = (asset.map().source().calibration().unwrap(), m.map().source().calibration().unwrap());
                assert_eq!(a, b, "{}: the calibration differs", m.joint());
                // Folds are the training activities; the test takes' one new activity is absent.
                let folds: Vec<&str> = b.folds.iter().map(|f| f.held_out.as_str()).collect();
                assert_eq!(
                    folds,
                    ["basketball", "basketball_signal", "directing_traffic", "jumping", "running", "soccer", "walking"]
                );
            }
        }
    }
}

#[test]
fn shipped_cmu_sets_carry_the_cmu_terms_and_fit_the_cmu_skeleton() {
    for name in ["cmu/paper", "cmu/calibrated"] {
        let s = shipped::get(name).unwrap();
        assert_eq!(s.dataset(), "cmu");
        assert!(s.terms().contains("inside products") && s.terms().contains("mocap.cs.cmu.edu"), "{name}");
        let set = s.load().unwrap();
        let bound = set.bind(&Skeleton::cmu_expmap()).unwrap();
        assert_eq!(bound.len(), 10, "{name}: every three-DoF joint of the CMU exp-map skeleton");
        assert!(set.bind(&Skeleton::h36m()).is_err(), "{name}");
        // Each embedded file is the asset's, byte for byte (a stale build would differ).
        for (file, bytes) in s.files() {
            assert_eq!(std::fs::read(assets(s.method()).join(file)).unwrap(), *bytes, "{name} {file}");
        }
        for m in set.models() {
            let p = m.provenance();
            assert!(p.dataset.contains("CMU") && !p.subjects.is_empty(), "{name} {}: {:?}", m.joint(), p.dataset);
            assert!(p.subjects.iter().all(|s| s != "washwindow"), "{name} {}: a test-only activity", m.joint());
            let size = std::fs::metadata(assets(s.method()).join(format!("{}.jlim", m.joint()))).unwrap().len();
            assert!(size <= 1 << 20, "{name} {}: {size} bytes", m.joint());
        }
    }
}
