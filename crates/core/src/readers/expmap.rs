//! Exp-map text (Human3.6M and CMU releases used by motion-prediction work).
//!
//! One frame a line, comma-separated floats. Columns 0–2 hold the change of root position and
//! 3–5 the change of root orientation since the previous frame; joint `j ≥ 1`'s exp map `r` is
//! columns `3 + 3j .. 5 + 3j`. The files come from row-vector forward kinematics, so the
//! column-vector local rotation is `exp(−r)` (DESIGN.md §3).

use super::number::parse_f32;
use super::{Frame, ReadError};
use crate::skeleton::Skeleton;
use glam::{Quat, Vec3};
use std::io::BufRead;
use std::path::{Path, PathBuf};

/// Streaming reader of exp-map text.
pub struct ExpmapReader<R> {
    path: PathBuf,
    input: R,
    skeleton: Skeleton,
    line: Vec<u8>,
    values: Vec<f32>,
    line_no: usize,
}

impl<R: BufRead> ExpmapReader<R> {
    /// A reader of `input` (named `path` in errors) for `skeleton`: lines must hold
    /// `3 + 3 · joints` values.
    #[must_use]
    pub fn new(path: &Path, input: R, skeleton: Skeleton) -> Self {
        let columns = 3 + 3 * skeleton.len();
        Self {
            path: path.to_owned(),
            input,
            skeleton,
            line: Vec::with_capacity(4096),
            values: Vec::with_capacity(columns),
            line_no: 0,
        }
    }

    /// The skeleton of the file.
    #[must_use]
    pub fn skeleton(&self) -> &Skeleton {
        &self.skeleton
    }

    /// Frames per second: 50 for Human3.6M, 120 (CMU's capture rate) otherwise.
    #[must_use]
    pub fn frame_rate(&self) -> f32 {
        if self.skeleton.len() == 32 { 50.0 } else { 120.0 }
    }

    /// Reads the next non-blank line into `frame`; `Ok(false)` at the end.
    ///
    /// # Errors
    /// [`ReadError`] with the line for a wrong column count or a field that is not a finite
    /// number, or the I/O error of the input (a truncated `.gz`).
    pub fn next_frame(&mut self, frame: &mut Frame) -> Result<bool, ReadError> {
        let columns = 3 + 3 * self.skeleton.len();
        loop {
            self.line.clear();
            self.line_no += 1;
            let n = self
                .input
                .read_until(b'\n', &mut self.line)
                .map_err(|e| ReadError::io(&self.path, self.line_no, e))?;
            if n == 0 {
                return Ok(false);
            }
            if !self.line.trim_ascii().is_empty() {
                break;
            }
        }
        self.values.clear();
        for (col, field) in self.line.trim_ascii().split(|&b| b == b',').enumerate() {
            if col >= columns {
                return Err(self.column_count_error());
            }
            let Some(v) = parse_f32(field) else {
                return Err(ReadError::syntax(
                    &self.path,
                    self.line_no,
                    format!(
                        "column {}: '{}' is not a number; expected a finite decimal number",
                        col + 1,
                        String::from_utf8_lossy(field).trim()
                    ),
                ));
            };
            self.values.push(v);
        }
        if self.values.len() != columns {
            return Err(self.column_count_error());
        }
        frame.root_position = Vec3::ZERO;
        frame.rotations.clear();
        frame.rotations.push(Quat::IDENTITY);
        frame.rotations.extend(
            self.values[6..].chunks_exact(3).map(|r| Quat::from_scaled_axis(-Vec3::new(r[0], r[1], r[2]))),
        );
        Ok(true)
    }

    fn column_count_error(&self) -> ReadError {
        let found = self.line.trim_ascii().split(|&b| b == b',').count();
        let expected = 3 + 3 * self.skeleton.len();
        ReadError::syntax(
            &self.path,
            self.line_no,
            format!(
                "found {found} comma-separated values; expected {expected} (3 root translation + 3 per joint for {} joints)",
                self.skeleton.len()
            ),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::readers::{Format, Motion, MotionReader};
    use std::io::Cursor;

    fn line(values: &[f32]) -> String {
        values.iter().map(|v| format!("{v:.7}")).collect::<Vec<_>>().join(",")
    }

    fn read(text: &str) -> Result<Vec<Frame>, ReadError> {
        let mut r = MotionReader::from_reader(
            Path::new("mem.txt"),
            Box::new(Cursor::new(text.as_bytes().to_vec())),
            Format::H36mExpmap,
        )?;
        let mut frames = Vec::new();
        let mut f = Frame::default();
        while r.next_frame(&mut f)? {
            frames.push(f.clone());
        }
        Ok(frames)
    }

    #[test]
    fn exp_of_minus_r() {
        let mut v = vec![0.0f32; 99];
        // RightUpLeg (joint 1) at columns 6..9: r = 0.5 about x.
        v[6] = 0.5;
        let frames = read(&format!("{}\n\n{}\n", line(&v), line(&v))).unwrap();
        assert_eq!(frames.len(), 2);
        assert!(frames[0].rotations[1].abs_diff_eq(Quat::from_rotation_x(-0.5), 1e-6));
        assert_eq!(frames[0].rotations.len(), 32);
        assert_eq!(frames[0].rotations[0], Quat::IDENTITY);
    }

    #[test]
    fn malformed_lines_name_line_and_expectation() {
        let good = line(&[0.0; 99]);
        let e = read(&format!("{good}\n{}\n", line(&[0.0; 98]))).unwrap_err();
        assert_eq!(e.line, 2);
        assert!(e.to_string().contains("found 98 comma-separated values; expected 99"), "{e}");
        let e = read(&format!("{good}\n{good}\n{good},1\n")).unwrap_err();
        assert_eq!(e.line, 3);
        let bad = good.replacen("0.0000000", "x1", 2);
        let e = read(&format!("{bad}\n")).unwrap_err();
        assert!(e.to_string().starts_with("mem.txt:1: column 1: 'x1' is not a number"), "{e}");
        let e = read(&format!("{}\n", good.replacen("0.0000000", "nan", 1))).unwrap_err();
        assert!(e.to_string().contains("'nan' is not a number"), "{e}");
        // A line cut short by truncation.
        let e = read(&format!("{good}\n{}", &good[..100])).unwrap_err();
        assert_eq!(e.line, 2);
    }

    #[test]
    fn truncated_gzip_is_an_error_not_a_panic() {
        use std::io::Write;
        let dir = tempfile::tempdir().unwrap();
        let text: String = (0..200).map(|_| line(&[0.1; 99]) + "\n").collect();
        let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
        gz.write_all(text.as_bytes()).unwrap();
        let bytes = gz.finish().unwrap();
        let path = dir.path().join("cut.txt.gz");
        std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
        let e = Motion::read(&path, None).unwrap_err();
        assert!(e.to_string().contains("cut.txt.gz:"), "{e}");
        let path = dir.path().join("whole.txt.gz");
        std::fs::write(&path, &bytes).unwrap();
        assert_eq!(Motion::read(&path, None).unwrap().frames.len(), 200);
    }
}
