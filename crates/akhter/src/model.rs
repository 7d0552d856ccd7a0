//! Readers of the release's `jointAngleModel_v2` and `staticPose` files.

use crate::array::{MatArray, read_array, read_cells};
use crate::error::AkhterError;
use crate::json::JsonReader;
use crate::skeleton::{Bone, BoneKind, CHILDREN, EDGES, PARENTS};
use joint_limits::glam::DVec3;
use joint_limits::{FileKind, shown_path};
use std::fs::File;
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};

/// File name of the model in the release.
pub const MODEL_FILE: &str = "jointAngleModel_v2.json.gz";
/// File name of the static pose in the release.
pub const STATIC_POSE_FILE: &str = "staticPose.json.gz";
/// Largest number of azimuth bins accepted (a bin of 0.1°); the release has 121.
const MAX_AZIMUTH_BINS: usize = 3601;
/// Longest vector of the files accepted where the method takes a length or normalises: far
/// beyond the release's (below 100), and far enough inside `f64` that the sums and products
/// the method forms of such vectors (frames, cross products) stay finite. Lengths themselves
/// are taken scaled ([`crate::valid::length`]), so a short vector is normalised whatever its
/// size, as MATLAB's `norm` does.
const MAX_LENGTH: f64 = 1e154;

/// Opens a release file for the JSON reader, decompressing it when it starts with the gzip
/// magic bytes (whatever its name). A folder, pipe or device in the file's place is refused
/// before opening, since a pipe's open or read could block forever and a device's never end.
pub(crate) fn open_json(path: &Path) -> Result<JsonReader<Box<dyn Read>>, AkhterError> {
    let file = shown_path(path).to_string();
    let io = |source| AkhterError::Io { file: file.clone(), line: 0, source };
    let meta = std::fs::metadata(path).map_err(io)?;
    if meta.is_dir() {
        return Err(AkhterError::Folder { file });
    }
    if let Some(kind) = FileKind::of_special(&meta.file_type()) {
        return Err(AkhterError::NotRegular { file, kind });
    }
    let mut input = BufReader::with_capacity(1 << 16, File::open(path).map_err(io)?);
    let gzip = input.fill_buf().map_err(io)?.starts_with(&[0x1f, 0x8b]);
    let raw: Box<dyn Read> = if gzip { Box::new(GzMembers::new(input)) } else { Box::new(input) };
    Ok(JsonReader::new(raw, &file))
}

/// The gzip members of a stream one after another, as `zcat` reads them, then optional zero
/// padding (which block-copying tools append and `zcat` ignores). Other bytes after a member
/// are an error saying so, not a second, "invalid gzip header".
struct GzMembers<R: BufRead> {
    /// The member being read; `None` once the stream ended.
    member: Option<flate2::bufread::GzDecoder<R>>,
}

impl<R: BufRead> GzMembers<R> {
    fn new(inner: R) -> Self {
        Self { member: Some(flate2::bufread::GzDecoder::new(inner)) }
    }
}

impl<R: BufRead> Read for GzMembers<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        while let Some(member) = self.member.as_mut() {
            let n = member.read(buf)?;
            if n > 0 || buf.is_empty() {
                return Ok(n);
            }
            // The member ended: another follows, or zero padding to the end, or nothing.
            let Some(member) = self.member.take() else { break };
            let mut inner = member.into_inner();
            loop {
                let rest = inner.fill_buf()?;
                match rest.first() {
                    None => return Ok(0),
                    Some(0x1f) => {
                        self.member = Some(flate2::bufread::GzDecoder::new(inner));
                        break;
                    }
                    Some(0) if rest.iter().all(|&b| b == 0) => {
                        let n = rest.len();
                        inner.consume(n);
                    }
                    Some(_) => {
                        return Err(std::io::Error::new(
                            std::io::ErrorKind::InvalidData,
                            "the bytes after the gzip stream are neither another gzip stream nor zero padding",
                        ));
                    }
                }
            }
        }
        Ok(0)
    }
}

/// The release's static pose (`staticPose`): a reference 17-point pose and the fixed vectors
/// the method builds its limb frames from.
///
/// Coordinates are the release's: y up, the subject facing −x, its left along +z, in the
/// release's length unit (about 6 cm: a thigh is about 7 units long).
#[derive(Clone, Debug, PartialEq)]
pub struct StaticPose {
    points: [DVec3; 17],
    a: DVec3,
    di: [DVec3; 16],
}

impl StaticPose {
    /// Reads `staticPose.json.gz` (or an uncompressed `.json`).
    ///
    /// # Errors
    /// [`AkhterError`] naming the file and the field: unreadable or truncated input, bad JSON,
    /// a missing field, a wrong shape, a non-finite value, a skeleton other than the release's.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, AkhterError> {
        let mut r = open_json(path.as_ref())?;
        Self::read(&mut r)
    }

    /// Reads the static pose from JSON text; `file` names the input in errors.
    ///
    /// # Errors
    /// As [`Self::load`].
    pub fn from_json(input: impl Read, file: &str) -> Result<Self, AkhterError> {
        Self::read(&mut JsonReader::new(input, file))
    }

    fn read<R: Read>(r: &mut JsonReader<R>) -> Result<Self, AkhterError> {
        let mut fields = Fields::new(&["Si", "a", "di", "edges"]);
        r.object(|r, key| fields.read(r, key))?;
        r.finish()?;
        let file = r.file().to_owned();
        let [si, a, di, edges] = fields.take(&file)?;
        check_edges(&file, &edges)?;
        si.expect_shape(&file, &[3, 17])?;
        si.expect_finite(&file)?;
        a.expect_shape(&file, &[3, 1])?;
        a.expect_finite(&file)?;
        di.expect_shape(&file, &[3, 16])?;
        di.expect_finite(&file)?;
        let a = DVec3::from_slice(&a.data);
        if !(1e-6..=MAX_LENGTH).contains(&crate::valid::length(a)) {
            return Err(AkhterError::Value {
                file,
                field: "a".into(),
                expected: "a vector 1e-6 to 1e154 long",
                found: vector(a),
            });
        }
        for k in 0..16 {
            let d = DVec3::from_slice(&di.data[3 * k..3 * k + 3]);
            check_length(&file, || format!("di(:, {})", k + 1), d, "a vector shorter than 1e154")?;
        }
        Ok(Self {
            points: std::array::from_fn(|p| DVec3::from_slice(&si.data[3 * p..3 * p + 3])),
            a,
            di: std::array::from_fn(|k| DVec3::from_slice(&di.data[3 * k..3 * k + 3])),
        })
    }

    /// The 17 points of the static pose (`Si`), in the release's coordinates.
    #[must_use]
    pub fn points(&self) -> &[DVec3; 17] {
        &self.points
    }

    /// The fixed vector `a` (close to +x) whose cross product with a parent bone gives a
    /// child frame's second axis.
    #[must_use]
    pub fn a(&self) -> DVec3 {
        self.a
    }

    /// The static pose's bone vector `di` of `bone` (first point minus second point), used
    /// instead of `a` when the parent bone is parallel to `a`.
    #[must_use]
    pub fn di(&self, bone: Bone) -> DVec3 {
        self.di[bone as usize]
    }
}

/// One bone's rule for one parent-direction bin: the separating plane (normalised as the
/// release does, dividing all four values by the length of the normal), the two axes of the
/// plane's basis, and the box on them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct BinRule {
    /// `(n, d)`: the bone direction `c` is on the valid side when `n·c + d <= 0`.
    pub(crate) plane: [f64; 4],
    /// Second and third columns of `gramschmidt([n, E2, n × E2])`.
    pub(crate) axes: [DVec3; 2],
    /// `[u1 min, u1 max, u2 min, u2 max]`.
    pub(crate) bounds: [f64; 4],
}

/// The per-bone part of the model.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Part {
    /// Torso-attached: occupancy of the bone's direction bins (azimuth fastest).
    Occupancy(Vec<bool>),
    /// Conditioned: one rule per parent-direction bin (azimuth fastest).
    Rules(Vec<BinRule>),
}

/// Akhter & Black's pose-conditioned joint-angle limits: the release's
/// `jointAngleModel_v2` with the `staticPose` vectors its `isValid` uses.
///
/// See the crate documentation for the method and its conventions.
#[derive(Clone, Debug, PartialEq)]
pub struct AkhterModel {
    pub(crate) bin_deg: f64,
    pub(crate) azimuth_bins: usize,
    pub(crate) elevation_bins: usize,
    /// One entry per judged bone, in [`Bone::JUDGED`] order.
    pub(crate) parts: Vec<Part>,
    pub(crate) static_pose: StaticPose,
}

impl AkhterModel {
    /// Loads the model from the release's folder (holding [`MODEL_FILE`] and
    /// [`STATIC_POSE_FILE`]) or from the model file itself (the static pose is then read from
    /// [`STATIC_POSE_FILE`] beside it).
    ///
    /// # Errors
    /// [`AkhterError`] naming the file and the field: a missing or unreadable file, a damaged
    /// or truncated gzip stream, bad JSON, a missing field, a wrong shape, a non-finite value
    /// where a number is needed, a skeleton other than the release's.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, AkhterError> {
        let path = path.as_ref();
        let (model, static_pose): (PathBuf, PathBuf) = if path.is_dir() {
            (path.join(MODEL_FILE), path.join(STATIC_POSE_FILE))
        } else {
            (path.to_owned(), path.with_file_name(STATIC_POSE_FILE))
        };
        let static_pose = StaticPose::load(static_pose)?;
        let mut r = open_json(&model)?;
        Self::read(&mut r, static_pose)
    }

    /// Reads the model from JSON text (`file` names it in errors), with the static pose read
    /// beforehand.
    ///
    /// # Errors
    /// As [`Self::load`].
    pub fn from_json(input: impl Read, file: &str, static_pose: StaticPose) -> Result<Self, AkhterError> {
        Self::read(&mut JsonReader::new(input, file), static_pose)
    }

    fn read<R: Read>(r: &mut JsonReader<R>, static_pose: StaticPose) -> Result<Self, AkhterError> {
        // The cells the method reads: the occupancy maps of the torso-attached bones and the
        // rules of the conditioned ones. The others (among them a 54-million-entry map of the
        // feet) are checked but not kept.
        let occupancy = |i: usize| matches!(Bone::JUDGED.get(i).map(|b| b.kind()), Some(BoneKind::TorsoAttached(_)));
        let conditioned = |i: usize| matches!(Bone::JUDGED.get(i).map(|b| b.kind()), Some(BoneKind::Conditioned(_)));
        let mut fields = Fields::new(&["jmp", "edges", "chlds", "prnts"]);
        let mut cells: [Option<Vec<MatArray>>; 4] = [None, None, None, None];
        const CELLS: [&str; 4] = ["angleSprd", "sepPlane", "E2", "bounds"];
        r.object(|r, key| {
            let Some(c) = CELLS.iter().position(|&n| n == key) else { return fields.read(r, key) };
            if cells[c].is_some() {
                return Err(AkhterError::DuplicateField { file: r.file().to_owned(), field: key });
            }
            cells[c] = Some(if c == 0 { read_cells(r, &key, occupancy)? } else { read_cells(r, &key, conditioned)? });
            Ok(())
        })?;
        r.finish()?;
        let file = r.file().to_owned();
        let [jmp, edges, chlds, prnts] = fields.take(&file)?;
        let [angle_sprd, sep_plane, e2, bounds] = cells;
        let missing = |field: &str| AkhterError::MissingField { file: file.clone(), field: field.to_owned() };
        let angle_sprd = angle_sprd.ok_or_else(|| missing("angleSprd"))?;
        let sep_plane = sep_plane.ok_or_else(|| missing("sepPlane"))?;
        let e2 = e2.ok_or_else(|| missing("E2"))?;
        let bounds = bounds.ok_or_else(|| missing("bounds"))?;

        check_edges(&file, &edges)?;
        check_list(&file, &chlds, &CHILDREN)?;
        check_list(&file, &prnts, &PARENTS)?;
        jmp.expect_shape(&file, &[1, 1])?;
        jmp.expect_finite(&file)?;
        let bin_deg = jmp.data[0];
        let per_turn = 360.0 / bin_deg;
        // The range is checked before the conversion: a tiny bin's count of bins saturates it.
        #[allow(clippy::cast_precision_loss)]
        let in_range = bin_deg > 0.0 && per_turn <= (MAX_AZIMUTH_BINS - 1) as f64;
        if !(in_range && per_turn.fract() == 0.0 && (per_turn / 2.0).fract() == 0.0) {
            return Err(AkhterError::Value {
                file,
                field: "jmp".into(),
                expected: "a bin size in degrees dividing 180, at least 0.1",
                found: format!("{bin_deg}"),
            });
        }
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let azimuth_bins = per_turn as usize + 1;
        let elevation_bins = (azimuth_bins - 1) / 2 + 1;
        let grid = [azimuth_bins, elevation_bins];
        for (name, list) in [("angleSprd", &angle_sprd), ("sepPlane", &sep_plane), ("E2", &e2), ("bounds", &bounds)] {
            if list.len() != Bone::JUDGED.len() {
                return Err(AkhterError::CellCount {
                    file,
                    field: name.into(),
                    expected: Bone::JUDGED.len(),
                    found: list.len(),
                });
            }
        }
        let mut parts = Vec::with_capacity(Bone::JUDGED.len());
        for (i, bone) in Bone::JUDGED.iter().enumerate() {
            parts.push(match bone.kind() {
                BoneKind::TorsoAttached(_) => Part::Occupancy(read_occupancy(&file, &angle_sprd[i], grid)?),
                _ => Part::Rules(read_rules(&file, [&sep_plane[i], &e2[i], &bounds[i]], grid)?),
            });
        }
        Ok(Self { bin_deg, azimuth_bins, elevation_bins, parts, static_pose })
    }

    /// The static pose whose vectors the method uses.
    #[must_use]
    pub fn static_pose(&self) -> &StaticPose {
        &self.static_pose
    }

    /// The bin size in degrees (`jmp`: 3 in the release).
    #[must_use]
    pub fn bin_deg(&self) -> f64 {
        self.bin_deg
    }

    /// Number of azimuth bins (121 in the release: −180° to 180° in 3° steps; the last bin
    /// holds azimuth 180° only).
    #[must_use]
    pub fn azimuth_bins(&self) -> usize {
        self.azimuth_bins
    }

    /// Number of elevation bins (61 in the release: −90° to 90°; the last holds 90° only).
    #[must_use]
    pub fn elevation_bins(&self) -> usize {
        self.elevation_bins
    }
}

fn read_occupancy(file: &str, a: &MatArray, grid: [usize; 2]) -> Result<Vec<bool>, AkhterError> {
    a.expect_shape(file, &grid)?;
    a.data
        .iter()
        .enumerate()
        .map(|(i, &x)| match x {
            0.0 => Ok(false),
            1.0 => Ok(true),
            _ => Err(AkhterError::Value {
                file: file.to_owned(),
                field: format!("{}.data[{i}]", a.field),
                expected: "0 or 1 (a logical map)",
                found: format!("{x}"),
            }),
        })
        .collect()
}

fn read_rules(file: &str, [plane, e2, bounds]: [&MatArray; 3], grid: [usize; 2]) -> Result<Vec<BinRule>, AkhterError> {
    let [na, ne] = grid;
    for (a, depth) in [(plane, 4), (e2, 3), (bounds, 4)] {
        a.expect_shape(file, &[na, ne, depth])?;
        a.expect_no_infinity(file)?;
    }
    let n = na * ne;
    for bin in 0..n {
        // MATLAB notation of the bin's vector: `sepPlane{2}(4, 1, 1:3)`.
        let at = |a: &MatArray, depth: &str| format!("{}({}, {}, {depth})", a.field, bin % na + 1, bin / na + 1);
        let normal = DVec3::new(plane.data[bin], plane.data[bin + n], plane.data[bin + 2 * n]);
        check_length(file, || at(plane, "1:3"), normal, "a normal shorter than 1e154, or NaN (no rule)")?;
        let basis = DVec3::new(e2.data[bin], e2.data[bin + n], e2.data[bin + 2 * n]);
        check_length(file, || at(e2, ":"), basis, "a vector shorter than 1e154, or NaN")?;
    }
    Ok((0..n)
        .map(|bin| {
            let raw = [plane.data[bin], plane.data[bin + n], plane.data[bin + 2 * n], plane.data[bin + 3 * n]];
            // As the release: v = v / norm(v(1:3)), then T = gramschmidt([v(1:3), E2, v(1:3) × E2]).
            let norm = crate::valid::length(DVec3::new(raw[0], raw[1], raw[2]));
            let v = raw.map(|x| x / norm);
            let normal = DVec3::new(v[0], v[1], v[2]);
            let basis = DVec3::new(e2.data[bin], e2.data[bin + n], e2.data[bin + 2 * n]);
            let [_, t2, t3] = crate::valid::gram_schmidt([normal, basis, normal.cross(basis)]);
            BinRule {
                plane: v,
                axes: [t2, t3],
                bounds: [bounds.data[bin], bounds.data[bin + n], bounds.data[bin + 2 * n], bounds.data[bin + 3 * n]],
            }
        })
        .collect())
}

/// Refuses `v` (the value of `field`) when it is longer than [`MAX_LENGTH`]; NaN passes.
fn check_length(
    file: &str,
    field: impl FnOnce() -> String,
    v: DVec3,
    expected: &'static str,
) -> Result<(), AkhterError> {
    if crate::valid::length(v) > MAX_LENGTH {
        return Err(AkhterError::Value { file: file.to_owned(), field: field(), expected, found: vector(v) });
    }
    Ok(())
}

/// A vector for a message, its numbers short (`1e308`, not 309 digits).
fn vector(v: DVec3) -> String {
    format!("[{:?}, {:?}, {:?}]", v.x, v.y, v.z)
}

fn check_edges(file: &str, edges: &MatArray) -> Result<(), AkhterError> {
    edges.expect_shape(file, &[16, 2])?;
    let found = edges.to_indices(file)?;
    let want: Vec<i64> =
        (0..2).flat_map(|c| EDGES.iter().map(move |e| i64::try_from(e[c]).unwrap_or(i64::MAX))).collect();
    if found == want {
        Ok(())
    } else {
        Err(AkhterError::Topology {
            file: file.to_owned(),
            field: edges.field.clone(),
            expected: format!("{want:?}"),
            found: format!("{found:?}"),
        })
    }
}

fn check_list(file: &str, a: &MatArray, want: &[usize]) -> Result<(), AkhterError> {
    a.expect_shape(file, &[1, want.len()])?;
    let found = a.to_indices(file)?;
    if found.iter().zip(want).all(|(&f, &w)| usize::try_from(f) == Ok(w)) {
        Ok(())
    } else {
        Err(AkhterError::Topology {
            file: file.to_owned(),
            field: a.field.clone(),
            expected: format!("{want:?}"),
            found: format!("{found:?}"),
        })
    }
}

/// Named top-level array fields to keep while reading an object; other keys are skipped.
struct Fields<const N: usize> {
    names: [&'static str; N],
    values: [Option<MatArray>; N],
}

impl<const N: usize> Fields<N> {
    fn new(names: &[&'static str; N]) -> Self {
        Self { names: *names, values: std::array::from_fn(|_| None) }
    }

    fn read<R: Read>(&mut self, r: &mut JsonReader<R>, key: String) -> Result<(), AkhterError> {
        let Some(i) = self.names.iter().position(|&n| n == key) else { return r.skip_value() };
        if self.values[i].is_some() {
            return Err(AkhterError::DuplicateField { file: r.file().to_owned(), field: key });
        }
        self.values[i] = Some(read_array(r, &key, true)?);
        Ok(())
    }

    fn take(self, file: &str) -> Result<[MatArray; N], AkhterError> {
        match self.values.iter().position(Option::is_none) {
            Some(i) => Err(AkhterError::MissingField { file: file.to_owned(), field: self.names[i].into() }),
            None => Ok(self.values.map(Option::unwrap_or_default)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    /// The path was printed with `display()`: an escape sequence and a newline in a folder's
    /// name reached the terminal raw and forged a line of their own.
    #[test]
    fn a_path_is_shown_escaped() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("evil\x1b[2J\nS9");
        std::fs::create_dir(&dir).unwrap();
        let e = StaticPose::load(dir.join(STATIC_POSE_FILE)).unwrap_err();
        let shown = format!("{}/evil\\u{{1b}}[2J\\nS9/{STATIC_POSE_FILE}", tmp.path().display());
        assert_eq!(e.file(), shown);
        assert!(e.to_string().starts_with(&format!("{shown}: line 0: cannot read: ")), "{e}");
        // A name given to a reader is escaped in the message too.
        let e = StaticPose::from_json(&b""[..], "a\x1bb\n").unwrap_err();
        assert_eq!(e.to_string(), "a\\u{1b}b\\n: line 1, column 1: expected '{' opening an object");
    }

    /// A folder in a file's place failed with the operating system's "Is a directory" on the
    /// first read, and a named pipe or `/dev/zero` was opened and read.
    #[test]
    fn a_folder_or_device_in_a_files_place_is_named() {
        let tmp = tempfile::tempdir().unwrap();
        let folder = tmp.path().join(STATIC_POSE_FILE);
        std::fs::create_dir(&folder).unwrap();
        let e = StaticPose::load(&folder).unwrap_err();
        assert!(matches!(e, AkhterError::Folder { .. }), "{e:?}");
        assert_eq!(
            e.to_string(),
            format!("{}: a folder, not a file; expected a file of Akhter & Black's release", folder.display())
        );
        #[cfg(unix)]
        {
            let e = crate::TestingSet::load("/dev/null").unwrap_err();
            assert!(matches!(e, AkhterError::NotRegular { kind: FileKind::CharDevice, .. }), "{e:?}");
            assert_eq!(
                e.to_string(),
                "/dev/null: a character device, not a regular file; expected a file of Akhter & Black's release"
            );
        }
    }

    /// The I/O error's text was printed twice by a caller showing the chain, once in the
    /// message and once as its source.
    #[test]
    fn an_io_error_shows_its_cause_once() {
        let tmp = tempfile::tempdir().unwrap();
        let path = tmp.path().join(STATIC_POSE_FILE);
        let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
        gz.write_all(b"{}").unwrap();
        let bytes = gz.finish().unwrap();
        std::fs::write(&path, &bytes[..bytes.len() - 12]).unwrap();
        let e = StaticPose::load(&path).unwrap_err();
        let AkhterError::Io { source, .. } = &e else { panic!("{e:?}") };
        assert_eq!(e.to_string(), format!("{}: line 1: cannot read: {source}", path.display()));
        assert!(std::error::Error::source(&e).is_none());
    }

    /// A gzip followed by zero padding was refused as an "invalid gzip header: invalid gzip
    /// header"; other bytes after it are now named as such.
    #[test]
    fn gzip_members_then_zero_padding_are_read() {
        let tmp = tempfile::tempdir().unwrap();
        let path = tmp.path().join(crate::TESTING_SET_FILE);
        let gzip = |text: &str| {
            let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
            gz.write_all(text.as_bytes()).unwrap();
            gz.finish().unwrap()
        };
        let zeros = vec!["0"; 54].join(", ");
        let text = format!(r#"{{"S": {{"shape": [3, 18], "order": "column-major (MATLAB)", "data": [{zeros}]}}}}"#);
        let (head, tail) = text.split_at(20);
        let two = [gzip(head), gzip(tail)].concat();
        for (bytes, what) in [(two.clone(), "two members"), ([&two[..], &[0; 512]].concat(), "zero padding")] {
            std::fs::write(&path, bytes).unwrap();
            assert_eq!(crate::TestingSet::load(&path).expect(what).poses().len(), 1);
        }
        std::fs::write(&path, [&two[..], &[0; 5], b"junk"].concat()).unwrap();
        assert_eq!(
            crate::TestingSet::load(&path).unwrap_err().to_string(),
            format!(
                "{}: line 1: cannot read: the bytes after the gzip stream are neither another gzip stream nor zero \
                 padding",
                path.display()
            )
        );
    }
}
