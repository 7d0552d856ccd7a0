//! `train maps` end to end: on generated data (always), and on the shared Human3.6M data,
//! where it must reproduce the maps shipped in `assets/h36m/paper` bin for bin.

use joint_limits::{Format, JointModel, LimitsMode, Skeleton};
use joint_limits_tests::shared_data;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use train::maps::{MapsArgs, build};

/// H36M exp-map text whose joints sway with the frame number (7 decimals, as the real files).
fn h36m_text(frames: usize, phase: f32) -> String {
    let mut s = String::new();
    for f in 0..frames {
        let t = f as f32 * 0.02 + phase;
        let values: Vec<String> =
            (0..99)
                .map(|c| {
                    if c < 6 {
                        "0.0000000".into()
                    } else {
                        format!("{:.7}", 0.7 * (t * (1.0 + c as f32 * 0.011)).sin())
                    }
                })
                .collect();
        writeln!(s, "{}", values.join(",")).unwrap();
    }
    s
}

fn args(data: &Path, out: &Path) -> MapsArgs {
    MapsArgs { plot_samples: 400, ..MapsArgs::new(data, out) }
}

fn shipped() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/h36m/paper")
}

fn joint_of(m: &JointModel) -> &str {
    m.joint()
}

#[test]
fn maps_on_generated_data() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    for (k, subject) in ["S1", "S2", "S2"].iter().enumerate() {
        let path = data.join(subject).join(format!("take_{k}.txt"));
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, h36m_text(700 + 150 * k, k as f32 * 0.9)).unwrap();
    }
    let out = dir.path().join("maps");
    let a = MapsArgs { plot: Some(None), threads: Some(2), ..args(&data, &out) };
    let built = build(&a).unwrap();
    assert_eq!((built.files, built.frames, built.replaced_discriminators), (3, 700 + 850 + 1000, 0));
    let names: Vec<&str> = built.models.iter().map(joint_of).collect();
    let mut want = joint_limits::H36M_LIMITED_JOINTS.to_vec();
    let skeleton = Skeleton::h36m();
    want.sort_by_key(|n| skeleton.index_of(n));
    assert_eq!(names, want, "the 14 joints of Table 1, in skeleton order");
    for m in &built.models {
        let path = out.join(format!("{}.jlim", m.joint()));
        let loaded = JointModel::load(&path).unwrap();
        assert_eq!(&loaded, m);
        assert_eq!((loaded.mode(), loaded.discriminator().is_none()), (LimitsMode::Paper, true));
        assert_eq!(loaded.map().samples(), 2550);
        assert!(loaded.map().occupied_bins() > 20, "{}: {}", m.joint(), loaded.map().occupied_bins());
        let p = loaded.provenance();
        assert_eq!(
            (p.dataset.as_str(), p.subjects.clone()),
            ("Human3.6M exp maps", vec!["S1".to_owned(), "S2".to_owned()])
        );
        assert_eq!(p.map_command, format!("train maps --data {}", data.display()), "no output folder");
        assert_eq!(p.version, env!("CARGO_PKG_VERSION"));
        for kind in ["swing", "samples"] {
            let png = out.join("plots").join(format!("{}_{kind}.png", m.joint()));
            assert!(std::fs::read(&png).unwrap().starts_with(b"\x89PNG"), "{}", png.display());
        }
    }
    // Same data, one thread, one forced format: the same files, byte for byte.
    let before: Vec<Vec<u8>> = built.written.iter().map(|p| std::fs::read(p).unwrap()).collect();
    let again = build(&MapsArgs { threads: Some(1), ..args(&data, &out) }).unwrap();
    let after: Vec<Vec<u8>> = again.written.iter().map(|p| std::fs::read(p).unwrap()).collect();
    assert!(before == after, "the maps depend on the thread count");
    let forced = build(&MapsArgs {
        format: Some(Format::H36mExpmap),
        out: Some(dir.path().join("forced")),
        ..args(&data, &out)
    })
    .unwrap();
    assert!(forced.models.iter().zip(&built.models).all(|(a, b)| a.map() == b.map()));
    // The same maps written to another folder are the same bytes: provenance says how to
    // rebuild a file, not where it was written.
    let elsewhere = build(&args(&data, &dir.path().join("elsewhere"))).unwrap();
    let moved: Vec<Vec<u8>> = elsewhere.written.iter().map(|p| std::fs::read(p).unwrap()).collect();
    assert!(moved == after, "the output folder changed the model files");
    // Maps written over a set with discriminators say how many they replaced.
    let trained = dir.path().join("trained");
    std::fs::create_dir(&trained).unwrap();
    for entry in std::fs::read_dir(shipped()).unwrap() {
        let path = entry.unwrap().path();
        std::fs::copy(&path, trained.join(path.file_name().unwrap())).unwrap();
    }
    assert_eq!(build(&args(&data, &trained)).unwrap().replaced_discriminators, 14);
    let again = build(&args(&data, &trained)).unwrap();
    assert_eq!((again.replaced_discriminators, again.replaced_unreadable.len()), (0, 0), "maps over maps");
    // A set with one model file cut short: the others' networks are still counted.
    for entry in std::fs::read_dir(shipped()).unwrap() {
        let path = entry.unwrap().path();
        std::fs::copy(&path, trained.join(path.file_name().unwrap())).unwrap();
    }
    let head = trained.join("Head.jlim");
    let bytes = std::fs::read(&head).unwrap();
    std::fs::write(&head, &bytes[..bytes.len() / 2]).unwrap();
    let edited = build(&args(&data, &trained)).unwrap();
    assert_eq!((edited.replaced_discriminators, edited.replaced_unreadable), (13, vec!["Head.jlim".to_owned()]));
    // A subject asked for that the data does not hold is an error naming it, not dropped.
    let subjects = |s: &[&str]| MapsArgs {
        subjects: s.iter().map(|&s| s.to_owned()).collect(),
        out: Some(dir.path().join("some")),
        ..args(&data, &out)
    };
    assert_eq!(build(&subjects(&["S2"])).unwrap().files, 2);
    let e = format!("{:#}", build(&subjects(&["S2", "S9"])).unwrap_err());
    assert!(e.contains("no files of the subject(s) S9; its subjects are S1, S2"), "{e}");
}

#[test]
fn bad_data_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let e = build(&args(&dir.path().join("missing"), dir.path())).unwrap_err();
    assert!(format!("{e:#}").contains("no such file or directory"), "{e:#}");
    let bad = dir.path().join("bad.txt");
    std::fs::write(&bad, h36m_text(3, 0.0) + "1,2,3\n").unwrap();
    let e = build(&args(&bad, &dir.path().join("out"))).unwrap_err();
    assert!(format!("{e:#}").contains("bad.txt:4: found 3 comma-separated values; expected 99"), "{e:#}");
    assert!(!dir.path().join("out").exists(), "nothing written on failure");
}

/// `train maps --data $JOINT_LIMITS_DATA/h36m` rebuilds the shipped maps exactly.
#[test]
fn shipped_maps_are_reproduced_from_the_shared_data() {
    let Some(data) = shared_data("h36m") else { return };
    let dir = tempfile::tempdir().unwrap();
    let built = build(&args(&data, dir.path())).unwrap();
    assert_eq!((built.files, built.frames), (134, 312_069), "the shared Human3.6M set");
    assert_eq!(built.models.len(), 14);
    for m in &built.models {
        let path = shipped().join(format!("{}.jlim", m.joint()));
        let asset = JointModel::load(&path).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!((asset.spec(), asset.composition(), asset.mode()), (m.spec(), m.composition(), m.mode()));
        assert_eq!(asset.map().grid(), m.map().grid(), "{}", m.joint());
        assert_eq!(asset.map().samples(), m.map().samples(), "{}", m.joint());
        assert_eq!(asset.map().source(), m.map().source(), "{}: occupied bins or twist bounds differ", m.joint());
        assert!(asset.map() == m.map(), "{}: smoothed bounds differ", m.joint());
        let p = asset.provenance();
        assert_eq!(p.dataset, "Human3.6M exp maps");
        assert_eq!(p.subjects, ["S1", "S5", "S6", "S7", "S8"]);
        // `train table` may have added discriminators to these files since; the map is ours.
        assert_eq!(p.map_command, "train maps --data ../shared/data/h36m", "{}", m.joint());
        assert!(!p.version.is_empty());
    }
}
