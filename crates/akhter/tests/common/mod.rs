//! Shared helpers of this crate's integration tests: the shared data directory, a model loaded
//! once per test binary, and small synthetic release files.

#![allow(dead_code, reason = "each test binary uses its own subset of the helpers")]

use joint_limits_akhter::{AkhterModel, TestingSet};
use std::path::PathBuf;
use std::sync::OnceLock;

/// The shared data directory: `JOINT_LIMITS_DATA`, else `../shared/data` beside the repository.
pub fn data_root() -> PathBuf {
    std::env::var_os("JOINT_LIMITS_DATA")
        .map_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data"), PathBuf::from)
}

/// `sub` under the shared data directory, or `None` when it is missing outside CI.
///
/// # Panics
/// When the data is missing and `CI=true`: real-data tests must not skip in CI.
pub fn shared_data(sub: &str) -> Option<PathBuf> {
    let path = data_root().join(sub);
    if path.exists() {
        return Some(path);
    }
    assert!(
        std::env::var("CI").as_deref() != Ok("true"),
        "shared data {} is missing; set JOINT_LIMITS_DATA to the data directory",
        path.display()
    );
    eprintln!("skipping: shared data {} not found (set JOINT_LIMITS_DATA)", path.display());
    None
}

/// The release's model, read once per test binary (it is 170 MB of JSON).
pub fn model() -> Option<&'static AkhterModel> {
    static MODEL: OnceLock<AkhterModel> = OnceLock::new();
    let dir = shared_data("akhter")?;
    Some(MODEL.get_or_init(|| AkhterModel::load(&dir).expect("the release's model loads")))
}

/// The release's testing set.
pub fn testing_set() -> Option<TestingSet> {
    let path = shared_data("akhter")?.join(joint_limits_akhter::TESTING_SET_FILE);
    Some(TestingSet::load(&path).expect("the release's testing set loads"))
}

/// A MATLAB array as the release's JSON writes it.
pub fn array(shape: &[usize], data: &[f64]) -> String {
    let values: Vec<String> =
        data.iter().map(|x| if x.is_nan() { "NaN".to_owned() } else { format!("{x:?}") }).collect();
    let shape: Vec<String> = shape.iter().map(ToString::to_string).collect();
    format!(r#"{{"shape": [{}], "order": "column-major (MATLAB)", "data": [{}]}}"#, shape.join(", "), values.join(", "))
}

/// The release's `edges` as a 16×2 column-major array.
pub fn edges() -> String {
    let first = [1, 2, 3, 4, 2, 6, 7, 2, 1, 10, 11, 12, 1, 14, 15, 16];
    let data: Vec<f64> = first.iter().chain(&(2..=17).collect::<Vec<_>>()).map(|&x| f64::from(x)).collect();
    array(&[16, 2], &data)
}

/// A static pose in the release's convention (y up, facing −x, left along +z): an upright
/// subject with arms and legs hanging straight down, feet pointing forward.
pub fn static_points() -> [[f64; 3]; 17] {
    [
        [0.0, 0.0, 0.0],
        [0.0, 4.0, 0.0],
        [0.0, 4.5, 3.5],
        [0.0, 0.0, 3.5],
        [-1.0, -3.0, 3.5],
        [0.0, 4.5, -3.5],
        [0.0, 0.0, -3.5],
        [-1.0, -3.0, -3.5],
        [0.0, 7.5, 0.0],
        [0.0, -1.5, 1.4],
        [-0.5, -8.5, 1.4],
        [0.5, -15.0, 1.4],
        [-1.5, -15.5, 1.4],
        [0.0, -1.5, -1.4],
        [-0.5, -8.5, -1.4],
        [0.5, -15.0, -1.4],
        [-1.5, -15.5, -1.4],
    ]
}

/// A static-pose file for [`static_points`], with the release's `a`.
pub fn static_pose_json() -> String {
    let p = static_points();
    let si: Vec<f64> = p.iter().flatten().copied().collect();
    let first = [1, 2, 3, 4, 2, 6, 7, 2, 1, 10, 11, 12, 1, 14, 15, 16];
    let di: Vec<f64> = (0..16).flat_map(|k| (0..3).map(move |c| p[first[k] - 1][c] - p[k + 1][c])).collect();
    format!(
        r#"{{"Si": {}, "edges": {}, "a": {}, "di": {}, "H": {}}}"#,
        array(&[3, 17], &si),
        edges(),
        array(&[3, 1], &[0.997478132770155, 0.0023234903366547, 0.0709364225065005]),
        array(&[3, 16], &di),
        array(&[1, 2], &[1.0, 2.0]),
    )
}

/// Grid of the synthetic model: `jmp` = 90° gives 5 azimuth × 3 elevation bins.
pub const AZ: usize = 5;
/// Elevation bins of the synthetic model.
pub const EL: usize = 3;

/// A synthetic model with 90° bins. Every occupancy map is set except the bin
/// `(azimuth 0, elevation 0)` (azimuth -180°..-90°, elevation below 0°). Every rule accepts the
/// whole sphere (plane `z <= 2`, a box of ±2 on the axes x and y) except in the parent bin
/// `(azimuth 1, elevation 0)`, whose plane is NaN (never seen), the parent bin
/// `(azimuth 2, elevation 1)`, whose plane keeps only `z <= 0`, and the parent bin
/// `(azimuth 0, elevation 0)`, whose box keeps only `x >= 0`.
pub fn synthetic_model_json() -> String {
    let judged_kinds = ["occ", "rule", "occ", "rule", "occ", "occ", "rule", "rule", "occ", "rule", "rule"];
    let n = AZ * EL;
    let occupancy: Vec<f64> = (0..n).map(|i| if i == 0 { 0.0 } else { 1.0 }).collect();
    let mut plane = Vec::new();
    for k in 0..4 {
        for i in 0..n {
            plane.push(match (i, k) {
                (1, _) => f64::NAN,
                (i, 2) if i == 2 + AZ => 1.0,
                (i, 3) if i == 2 + AZ => 0.0,
                (_, 2) => 1.0,
                (_, 3) => -2.0,
                _ => 0.0,
            });
        }
    }
    let e2: Vec<f64> = (0..3).flat_map(|k| (0..n).map(move |_| if k == 0 { 1.0 } else { 0.0 })).collect();
    let bounds: Vec<f64> = (0..4)
        .flat_map(|k| {
            (0..n).map(move |i| {
                if k == 0 && i == 0 {
                    0.0
                } else if k % 2 == 0 {
                    -2.0
                } else {
                    2.0
                }
            })
        })
        .collect();
    let empty = array(&[1, 0], &[]);
    let cells = |occ: &str, rule: &str| {
        let v: Vec<&str> = judged_kinds.iter().map(|&k| if k == "occ" { occ } else { rule }).collect();
        format!("[{}]", v.join(", "))
    };
    let occ = array(&[AZ, EL], &occupancy);
    let unused_map = array(&[0, 0], &[]);
    format!(
        r#"{{"angleSprd": {}, "chlds": {}, "edges": {}, "jmp": {}, "prnts": {}, "sepPlane": {}, "E2": {}, "bounds": {}, "boundries": [{}]}}"#,
        cells(&occ, &unused_map),
        array(&[1, 11], &[3.0, 4.0, 6.0, 7.0, 8.0, 10.0, 11.0, 12.0, 14.0, 15.0, 16.0]),
        edges(),
        array(&[1, 1], &[90.0]),
        array(&[1, 11], &[2.0, 3.0, 5.0, 6.0, 2.0, 9.0, 10.0, 11.0, 13.0, 14.0, 15.0]),
        cells(&empty, &array(&[AZ, EL, 4], &plane)),
        cells(&empty, &array(&[AZ, EL, 3], &e2)),
        cells(&empty, &array(&[AZ, EL, 4], &bounds)),
        array(&[2, 2], &[1.0, 2.0, 3.0, 4.0]),
    )
}
