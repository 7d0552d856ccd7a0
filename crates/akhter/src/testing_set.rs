//! Reader of the release's `testingSet`: 1000 poses to check an implementation against.

use crate::array::read_array;
use crate::error::AkhterError;
use crate::json::JsonReader;
use crate::model::open_json;
use joint_limits::glam::DVec3;
use std::io::Read;
use std::path::Path;

/// File name of the testing set in the release.
pub const TESTING_SET_FILE: &str = "testingSet.json.gz";

/// The release's testing poses (`S`: 3 rows — x, y, z — per pose, 18 columns of points, of
/// which points 1–8 and 10–18 form the 17-point skeleton; point 9 lies between the thorax and
/// the head and is dropped). Coordinates as the static pose: y up, the subject facing −x.
#[derive(Clone, Debug, PartialEq)]
pub struct TestingSet {
    poses: Vec<[DVec3; 17]>,
}

impl TestingSet {
    /// Reads `testingSet.json.gz` (or an uncompressed `.json`).
    ///
    /// # Errors
    /// [`AkhterError`] naming the file and the field: unreadable or truncated input, bad JSON,
    /// a missing `S`, a shape other than `[3n, 18]`, a non-finite coordinate.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, AkhterError> {
        Self::read(&mut open_json(path.as_ref())?)
    }

    /// Reads the testing set from JSON text; `file` names the input in errors.
    ///
    /// # Errors
    /// As [`Self::load`].
    pub fn from_json(input: impl Read, file: &str) -> Result<Self, AkhterError> {
        Self::read(&mut JsonReader::new(input, file))
    }

    fn read<R: Read>(r: &mut JsonReader<R>) -> Result<Self, AkhterError> {
        let mut s = None;
        r.object(|r, key| {
            if key != "S" {
                return r.skip_value();
            }
            if s.is_some() {
                return Err(AkhterError::DuplicateField { file: r.file().to_owned(), field: key });
            }
            s = Some(read_array(r, "S", true)?);
            Ok(())
        })?;
        r.finish()?;
        let file = r.file();
        let s = s.ok_or_else(|| AkhterError::MissingField { file: file.to_owned(), field: "S".into() })?;
        let rows = match s.shape[..] {
            [rows, 18] if rows > 0 && rows % 3 == 0 => rows,
            _ => return Err(s.shape_error(file, "[3n, 18] with n ≥ 1".into())),
        };
        s.expect_finite(file)?;
        let point = |k: usize, j: usize| DVec3::from_array(std::array::from_fn(|c| s.data[3 * k + c + rows * j]));
        let poses = (0..rows / 3).map(|k| std::array::from_fn(|p| point(k, if p < 8 { p } else { p + 1 }))).collect();
        Ok(Self { poses })
    }

    /// The poses: 17 points each, in the release's order ([`crate::Point`]).
    #[must_use]
    pub fn poses(&self) -> &[[DVec3; 17]] {
        &self.poses
    }
}
