//! Small files in the JSON layout of Akhter & Black's release (`staticPose`,
//! `jointAngleModel_v2`, `testingSet`), made by code: the `akhter` target's built-in static
//! pose and model, and its seeds.
//!
//! Arrays are MATLAB arrays as the release stores them: `{"shape": [..], "order":
//! "column-major (MATLAB)", "data": [..]}`, the first index fastest; NaN is written `NaN`.

use joint_limits_akhter::{Bone, BoneKind};

/// A MATLAB array of `shape` holding `data` (column-major).
#[must_use]
pub fn array(shape: &[usize], data: &[f64]) -> String {
    let values: Vec<String> =
        data.iter().map(|x| if x.is_nan() { "NaN".to_owned() } else { format!("{x:?}") }).collect();
    let shape: Vec<String> = shape.iter().map(ToString::to_string).collect();
    format!(r#"{{"shape": [{}], "order": "column-major (MATLAB)", "data": [{}]}}"#, shape.join(", "), values.join(", "))
}

/// The release's `edges` (16 × 2, 1-based point numbers), from [`Bone::points`].
#[must_use]
pub fn edges() -> String {
    let first = Bone::ALL.map(|b| b.points().0.number() as f64);
    let second = Bone::ALL.map(|b| b.points().1.number() as f64);
    array(&[16, 2], &[first, second].concat())
}

/// The release's `chlds` and `prnts` (1-based bone numbers). `prnts` pairs the head with the
/// left collar bone, as the release does (the method never reads that entry).
const CHILDREN: [f64; 11] = [3.0, 4.0, 6.0, 7.0, 8.0, 10.0, 11.0, 12.0, 14.0, 15.0, 16.0];
const PARENTS: [f64; 11] = [2.0, 3.0, 5.0, 6.0, 2.0, 9.0, 10.0, 11.0, 13.0, 14.0, 15.0];

/// A standing pose in the release's coordinates (y up, facing −x, the subject's left along
/// +z, about 6 cm a unit): arms and legs hanging, feet forward; points in [`Point`] order.
///
/// [`Point`]: joint_limits_akhter::Point
pub const STANDING: [[f64; 3]; 17] = [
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
];

/// A `staticPose` file of `points` with the fixed vector `a`; `di` are the points' bone vectors.
#[must_use]
pub fn static_pose_json(points: &[[f64; 3]; 17], a: [f64; 3]) -> String {
    let si: Vec<f64> = points.iter().flatten().copied().collect();
    let di: Vec<f64> = Bone::ALL
        .iter()
        .flat_map(|b| {
            let (p, q) = b.points();
            (0..3).map(move |c| points[p.number() - 1][c] - points[q.number() - 1][c])
        })
        .collect();
    format!(
        r#"{{"Si": {}, "edges": {}, "a": {}, "di": {}}}"#,
        array(&[3, 17], &si),
        edges(),
        array(&[3, 1], &a),
        array(&[3, 16], &di)
    )
}

/// The release's `a` (close to +x).
pub const RELEASE_A: [f64; 3] = [0.997_478_132_770_155, 0.002_323_490_336_654_7, 0.070_936_422_506_500_5];

/// A deterministic value in [-1, 1] for index `i` of stream `s`, to three decimals (so that
/// the files stay small).
fn wave(s: usize, i: usize) -> f64 {
    (((i * 37 + s * 101) as f64 * 0.61).sin() * 1000.0).round() / 1000.0
}

/// A `jointAngleModel_v2` file with `jmp_deg` bins (it must divide 180): occupancy maps with
/// about two thirds of the bins set, and per parent bin a plane and a box that keep part of
/// the sphere, a NaN plane (a bin never seen) every seventh bin. Cells of the judged bones the
/// method does not read are empty arrays, as in the release.
#[must_use]
pub fn model_json(jmp_deg: f64) -> String {
    let az = (360.0 / jmp_deg) as usize + 1;
    let el = (az - 1) / 2 + 1;
    let n = az * el;
    let occupancy: Vec<f64> = (0..n).map(|i| f64::from(u8::from(wave(0, i) > -0.4))).collect();
    let mut plane = Vec::with_capacity(4 * n);
    for k in 0..4 {
        plane.extend((0..n).map(|i| {
            if i % 7 == 3 {
                f64::NAN
            } else if k == 3 {
                -0.5
            } else {
                wave(k + 1, i)
            }
        }));
    }
    let e2: Vec<f64> = (0..3).flat_map(|k| (0..n).map(move |i| wave(k + 5, i))).collect();
    let bounds: Vec<f64> =
        (0..4).flat_map(|k| (0..n).map(move |i| if k % 2 == 0 { -0.9 + 0.3 * wave(9, i) } else { 0.9 })).collect();
    let empty = array(&[1, 0], &[]);
    let cells = |occupied: &str, rule: &str| {
        let v: Vec<&str> = Bone::JUDGED
            .iter()
            .map(|b| if matches!(b.kind(), BoneKind::TorsoAttached(_)) { occupied } else { rule })
            .collect();
        format!("[{}]", v.join(", "))
    };
    format!(
        r#"{{"angleSprd": {}, "chlds": {}, "edges": {}, "jmp": {}, "prnts": {}, "sepPlane": {}, "E2": {}, "bounds": {}}}"#,
        cells(&array(&[az, el], &occupancy), &array(&[0, 0], &[])),
        array(&[1, 11], &CHILDREN),
        edges(),
        array(&[1, 1], &[jmp_deg]),
        array(&[1, 11], &PARENTS),
        cells(&empty, &array(&[az, el, 4], &plane)),
        cells(&empty, &array(&[az, el, 3], &e2)),
        cells(&empty, &array(&[az, el, 4], &bounds)),
    )
}

/// A `testingSet` file of `poses`: `S` is `[3n, 18]`, pose `k`'s coordinate `c` on row
/// `3k + c`, one column per point with the release's unused ninth column (zero) between
/// points 8 and 9.
#[must_use]
pub fn testing_set_json(poses: &[[[f64; 3]; 17]]) -> String {
    let rows = 3 * poses.len();
    let mut data = vec![0.0; rows * 18];
    for (k, pose) in poses.iter().enumerate() {
        for (p, point) in pose.iter().enumerate() {
            let column = if p < 8 { p } else { p + 1 };
            for (c, &x) in point.iter().enumerate() {
                data[3 * k + c + rows * column] = x;
            }
        }
    }
    format!(r#"{{"S": {}}}"#, array(&[rows, 18], &data))
}
