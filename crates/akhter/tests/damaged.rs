//! Damaged copies of the release's files (written to a temporary folder) give typed errors
//! naming the file and the field, never panics. Needs the shared data (`JOINT_LIMITS_DATA`).

mod common;

use flate2::Compression;
use flate2::read::MultiGzDecoder;
use flate2::write::GzEncoder;
use joint_limits_akhter::{
    AkhterError, AkhterModel, MODEL_FILE, STATIC_POSE_FILE, StaticPose, TESTING_SET_FILE, TestingSet,
};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

fn gunzip(path: &Path) -> String {
    let mut text = String::new();
    MultiGzDecoder::new(std::fs::File::open(path).unwrap()).read_to_string(&mut text).unwrap();
    text
}

/// Writes `text` gzipped without compression: quick for the 170 MB model, and still a gzip
/// stream with its checksum.
fn gzip(path: &Path, text: &str) {
    let mut e = GzEncoder::new(std::fs::File::create(path).unwrap(), Compression::none());
    e.write_all(text.as_bytes()).unwrap();
    e.finish().unwrap();
}

/// A folder holding copies of the release's model and static pose.
fn copies(dir: &Path, release: &Path) -> (PathBuf, PathBuf) {
    let (model, sp) = (dir.join(MODEL_FILE), dir.join(STATIC_POSE_FILE));
    std::fs::copy(release.join(MODEL_FILE), &model).unwrap();
    std::fs::copy(release.join(STATIC_POSE_FILE), &sp).unwrap();
    (model, sp)
}

/// Replaces the first `from` after `anchor` in `text`.
fn replace_after(text: &str, anchor: &str, from: &str, to: &str) -> String {
    let start = text.find(anchor).expect("anchor in the release's file");
    let at = start + text[start..].find(from).expect("text after the anchor");
    format!("{}{to}{}", &text[..at], &text[at + from.len()..])
}

#[test]
fn truncated_and_corrupted_gzip_streams_are_io_errors() {
    let Some(release) = common::shared_data("akhter") else { return };
    let tmp = tempfile::tempdir().unwrap();
    let (model, sp) = copies(tmp.path(), &release);
    let bytes = std::fs::read(&model).unwrap();
    // Cut in the middle of the compressed stream.
    std::fs::write(&model, &bytes[..bytes.len() / 2]).unwrap();
    let err = AkhterModel::load(tmp.path()).expect_err("a truncated model");
    assert!(matches!(err, AkhterError::Io { .. }), "{err}");
    assert_eq!(err.file(), model.display().to_string());
    // Its trailer (CRC and length) damaged: the text is intact, the checksum is not.
    let mut flipped = bytes.clone();
    let n = flipped.len();
    flipped[n - 6] ^= 0xff;
    std::fs::write(&model, &flipped).unwrap();
    let err = AkhterModel::load(&model).expect_err("a bad checksum");
    assert!(matches!(err, AkhterError::Io { .. }), "{err}");
    // The static pose and the testing set, truncated.
    let sp_bytes = std::fs::read(&sp).unwrap();
    std::fs::write(&sp, &sp_bytes[..sp_bytes.len() - 9]).unwrap();
    let err = StaticPose::load(&sp).expect_err("a truncated static pose");
    assert!(matches!(err, AkhterError::Io { .. }), "{err}");
    let ts = tmp.path().join(TESTING_SET_FILE);
    let ts_bytes = std::fs::read(release.join(TESTING_SET_FILE)).unwrap();
    std::fs::write(&ts, &ts_bytes[..ts_bytes.len() / 3]).unwrap();
    assert!(matches!(TestingSet::load(&ts), Err(AkhterError::Io { .. })));
    // A missing static pose beside the model is named.
    std::fs::remove_file(&sp).unwrap();
    std::fs::write(&model, &bytes).unwrap();
    let err = AkhterModel::load(&model).expect_err("no static pose");
    assert_eq!(err.file(), sp.display().to_string());
}

#[test]
fn damaged_model_fields_name_the_field() {
    let Some(release) = common::shared_data("akhter") else { return };
    let tmp = tempfile::tempdir().unwrap();
    let (model, _) = copies(tmp.path(), &release);
    let text = gunzip(&model);
    let cases = [
        (replace_after(&text, "\"jmp\"", "\"data\": [3]", "\"data\": [NaN]"), "jmp.data[0]"),
        (replace_after(&text, "\"sepPlane\"", "\"sepPlane\"", "\"sepPlanes\""), "sepPlane"),
    ];
    for (damaged, field) in cases {
        gzip(&model, &damaged);
        let err = AkhterModel::load(tmp.path()).expect_err(field);
        assert_eq!(err.file(), model.display().to_string());
        match err {
            AkhterError::Value { field: f, .. } | AkhterError::MissingField { field: f, .. } => assert_eq!(f, field),
            other => panic!("{field}: unexpected {other}"),
        }
    }
}

#[test]
fn damaged_static_pose_fields_name_the_field() {
    let Some(release) = common::shared_data("akhter") else { return };
    let tmp = tempfile::tempdir().unwrap();
    let sp = tmp.path().join(STATIC_POSE_FILE);
    let text = gunzip(&release.join(STATIC_POSE_FILE));
    let cases = [
        (replace_after(&text, "\"a\":", "\"data\": [", "\"data\": [NaN, "), "DataLength a"),
        (replace_after(&text, "\"a\":", "[0.997478132770155,", "[NaN,"), "Value a.data[0]"),
        (replace_after(&text, "\"Si\":", "[3, 17]", "[17, 3]"), "Shape Si"),
        (replace_after(&text, "\"edges\":", "\"data\": [1", "\"data\": [2"), "Topology edges"),
        (replace_after(&text, "\"di\":", "\"di\":", "\"dI\":"), "MissingField di"),
        (replace_after(&text, "\"di\":", "\"shape\": [3, 16]", "\"shape\": [3, 16"), "Syntax"),
    ];
    for (damaged, want) in cases {
        gzip(&sp, &damaged);
        let err = StaticPose::load(&sp).expect_err(want);
        assert_eq!(err.file(), sp.display().to_string());
        let got = match &err {
            AkhterError::DataLength { field, .. } => format!("DataLength {field}"),
            AkhterError::Value { field, .. } => format!("Value {field}"),
            AkhterError::Shape { field, .. } => format!("Shape {field}"),
            AkhterError::Topology { field, .. } => format!("Topology {field}"),
            AkhterError::MissingField { field, .. } => format!("MissingField {field}"),
            AkhterError::Syntax { line: 1, .. } => "Syntax".to_owned(),
            other => format!("{other:?}"),
        };
        assert_eq!(got, want, "{err}");
    }
}
