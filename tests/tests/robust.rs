//! `train maps --limits robust`: the shipped robust maps are reproduced from the shared data,
//! and on generated data the robust mode keeps every frame it was built from.

use joint_limits::{JointModel, LimitsMode, MapSource};
use joint_limits_tests::shared_data;
use std::fmt::Write as _;
use std::path::Path;
use train::maps::{MapsArgs, build};

#[test]
fn robust_maps_on_generated_subjects() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    // Three subjects whose joints sway about different offsets, as people differ.
    for s in 0..3 {
        let mut text = String::new();
        for f in 0..1500 {
            let t = f as f32 * 0.02;
            let row: Vec<String> = (0..99)
                .map(|c| {
                    format!(
                        "{:.7}",
                        if c < 6 { 0.0 } else { 0.1 * s as f32 + 0.5 * (t * (1.0 + c as f32 * 0.01)).sin() }
                    )
                })
                .collect();
            writeln!(text, "{}", row.join(",")).unwrap();
        }
        let path = data.join(format!("S{s}/walk.txt"));
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, text).unwrap();
    }
    let out = dir.path().join("robust");
    let args = MapsArgs { limits: LimitsMode::Robust, ..MapsArgs::new(&data, &out) };
    let built = build(&args).unwrap();
    assert_eq!(built.models.len(), 14);
    let paper = build(&MapsArgs::new(&data, &dir.path().join("paper"))).unwrap();
    for (r, p) in built.models.iter().zip(&paper.models) {
        assert_eq!(r.mode(), LimitsMode::Robust);
        assert!(matches!(r.map().source(), MapSource::Robust { .. }));
        assert_eq!(r.map().source().raw_bins(), p.map().source().raw_bins(), "same observations");
        assert!(r.map().so3_volume() >= p.map().so3_volume(), "{}", r.joint());
        assert_eq!(&JointModel::load(out.join(format!("{}.jlim", r.joint()))).unwrap(), r);
    }
    // Only some subjects: S2 stays out of the maps.
    let two =
        build(&MapsArgs { subjects: vec!["S0".into(), "S1".into()], ..MapsArgs::new(&data, &dir.path().join("two")) })
            .unwrap();
    assert_eq!((two.files, two.frames), (2, 3000));
    assert_eq!(two.models[0].provenance().subjects, ["S0", "S1"]);
}

/// `train maps --data $JOINT_LIMITS_DATA/h36m --limits robust` rebuilds the shipped robust maps.
#[test]
fn shipped_robust_maps_are_reproduced_from_the_shared_data() {
    let Some(data) = shared_data("h36m") else { return };
    let dir = tempfile::tempdir().unwrap();
    let built = build(&MapsArgs { limits: LimitsMode::Robust, ..MapsArgs::new(&data, dir.path()) }).unwrap();
    assert_eq!(built.frames, 312_069);
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/h36m/robust");
    for m in &built.models {
        let asset = JointModel::load(shipped.join(format!("{}.jlim", m.joint()))).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!((asset.mode(), asset.spec(), asset.composition()), (LimitsMode::Robust, m.spec(), m.composition()));
        assert!(asset.map() == m.map(), "{}: the robust map differs from the shipped one", m.joint());
        assert_eq!(asset.provenance().subjects, ["S1", "S5", "S6", "S7", "S8"]);
    }
}
