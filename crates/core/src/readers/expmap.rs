//! Exp-map text (Human3.6M and CMU releases used by motion-prediction work).
//!
//! One frame a line, comma-separated floats. Columns 0–2 hold the change of root position and
//! 3–5 the change of root orientation since the previous frame; joint `j ≥ 1`'s exp map `r` is
//! columns `3 + 3j .. 5 + 3j`. The files come from row-vector forward kinematics, so the
//! column-vector local rotation is `exp(−r)`.
//!
//! Every rotation vector (columns 3 on) is at most [`MAX_ROTATION_RAD`] long, so each frame
//! gives finite rotations for every joint; a longer one is refused with its line and column,
//! never dropped. Lines are at most [`MAX_LINE_BYTES`](super::input::MAX_LINE_BYTES).

use super::input::{self, MAX_ROTATION_RAD, echo};
use super::number::parse_f32_prefix;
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
            values: vec![0.0; columns],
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
    /// [`ReadError`] with the line for a wrong column count, a field that is not a finite
    /// number, a rotation vector longer than [`MAX_ROTATION_RAD`], a line longer than the cap,
    /// or the I/O error of the input (a truncated `.gz`).
    pub fn next_frame(&mut self, frame: &mut Frame) -> Result<bool, ReadError> {
        let columns = 3 + 3 * self.skeleton.len();
        loop {
            self.line_no += 1;
            // Fast path: a well-formed line wholly inside the input's buffer is parsed in
            // place, without copying it.
            let buf = self.input.fill_buf().map_err(|e| ReadError::io(&self.path, self.line_no, e))?;
            if buf.is_empty() {
                return Ok(false);
            }
            if let Some(used) = parse_line_in_place(buf, &mut self.values) {
                self.input.consume(used);
                break;
            }
            // Anything else (a line across the buffer's end, blanks, a bad field) is read
            // into `line` and parsed with full error reporting.
            input::read_line(&mut self.input, &mut self.line)
                .map_err(|e| ReadError::line(&self.path, self.line_no, e))?;
            if !self.line.trim_ascii().is_empty() {
                self.parse_line_checked(columns)?;
                break;
            }
        }
        self.check_rotations()?;
        frame.root_position = Vec3::ZERO;
        frame.rotations.clear();
        frame.rotations.push(Quat::IDENTITY);
        frame
            .rotations
            .extend(self.values[6..].chunks_exact(3).map(|r| Quat::from_scaled_axis(-Vec3::new(r[0], r[1], r[2]))));
        Ok(true)
    }

    /// Parses `self.line` (not blank) into `self.values`, with an error naming the line and
    /// the column for anything malformed.
    fn parse_line_checked(&mut self, columns: usize) -> Result<(), ReadError> {
        // One pass over the line: a number, blanks, then a comma or the end.
        let line = self.line.trim_ascii();
        let mut p = 0;
        let mut col = 0;
        loop {
            p += blanks(&line[p..]);
            let Some((v, n)) = parse_f32_prefix(&line[p..]) else {
                return Err(self.field_error(p));
            };
            self.values[col] = v;
            col += 1;
            p += n;
            p += blanks(&line[p..]);
            match line.get(p) {
                None if col == columns => return Ok(()),
                Some(b',') if col < columns => p += 1,
                None | Some(b',') => return Err(self.column_count_error()),
                Some(_) => return Err(self.field_error(p)),
            }
        }
    }

    /// Refuses a rotation vector (columns 3 on) longer than [`MAX_ROTATION_RAD`].
    #[inline]
    fn check_rotations(&self) -> Result<(), ReadError> {
        const MAX_SQUARED: f32 = MAX_ROTATION_RAD * MAX_ROTATION_RAD;
        // One comparison per joint in the common case; the squares of finite fields are
        // finite or +inf, both compared correctly.
        let too_long = |r: &[f32]| r[0] * r[0] + r[1] * r[1] + r[2] * r[2] > MAX_SQUARED;
        match self.values[3..].chunks_exact(3).position(too_long) {
            None => Ok(()),
            Some(k) => {
                let length =
                    self.values[3 + 3 * k..6 + 3 * k].iter().map(|&v| f64::from(v).powi(2)).sum::<f64>().sqrt();
                Err(ReadError::syntax(
                    &self.path,
                    self.line_no,
                    format!(
                        "columns {}-{}: a rotation vector {length:.3e} rad long; expected an exp map of at most {MAX_ROTATION_RAD} rad",
                        4 + 3 * k,
                        6 + 3 * k
                    ),
                ))
            }
        }
    }

    /// The error for the field of the trimmed line that holds byte `at`.
    fn field_error(&self, at: usize) -> ReadError {
        let line = self.line.trim_ascii();
        let start = line[..at].iter().rposition(|&b| b == b',').map_or(0, |c| c + 1);
        let end = line[at..].iter().position(|&b| b == b',').map_or(line.len(), |c| at + c);
        let col = line[..start].iter().filter(|&&b| b == b',').count() + 1;
        ReadError::syntax(
            &self.path,
            self.line_no,
            format!(
                "column {col}: {} is not a number; expected a finite decimal number",
                echo(line[start..end].trim_ascii())
            ),
        )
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

/// The number of spaces and tabs at the start of `s`.
#[inline]
fn blanks(s: &[u8]) -> usize {
    s.iter().take_while(|&&b| b == b' ' || b == b'\t').count()
}

/// Parses one line of exactly `values.len()` comma-separated numbers, without blanks, at the
/// start of `text` into `values` and returns its length including the `\n` (a `\r` before
/// it is allowed). `None` unless the whole line is inside `text` and has this shape: the
/// caller then reads it again with full checks.
///
/// The next field's position depends only on the current field's length, and the separator
/// checks are branches the processor predicts, so consecutive fields parse in parallel.
#[inline]
fn parse_line_in_place(text: &[u8], values: &mut [f32]) -> Option<usize> {
    let (last, init) = values.split_last_mut()?;
    let mut p = 0;
    for slot in init {
        let (v, n) = parse_f32_prefix(text.get(p..)?)?;
        *slot = v;
        p += n;
        if *text.get(p)? != b',' {
            return None;
        }
        p += 1;
    }
    let (v, n) = parse_f32_prefix(text.get(p..)?)?;
    *last = v;
    p += n;
    match text.get(p..)? {
        [b'\n', ..] => Some(p + 1),
        [b'\r', b'\n', ..] => Some(p + 2),
        _ => None,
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
    fn lines_across_buffer_ends_blanks_and_crlf_read_alike() {
        let rows: Vec<Vec<f32>> =
            (0..40).map(|f| (0..99).map(|c| ((f * 99 + c) as f32 * 0.37).sin() * 2.5).collect()).collect();
        let mut text = String::new();
        for (i, r) in rows.iter().enumerate() {
            text += &line(r);
            text += match i % 4 {
                0 => "\n",
                1 => "\r\n",
                2 => " \t\n\n",
                _ => "\n  \n",
            };
        }
        text.pop(); // no newline after the last line
        let want = read(&text).unwrap();
        assert_eq!(want.len(), 40);
        for (f, r) in want.iter().zip(&rows) {
            let q = Quat::from_scaled_axis(-Vec3::new(r[6], r[7], r[8]));
            assert!(f.rotations[1].abs_diff_eq(q, 1e-6));
        }
        // Buffers of every small size put line ends, numbers and CRLFs across their edges.
        for capacity in [1, 2, 3, 7, 10, 64, 999, 1000, 1001] {
            let input = std::io::BufReader::with_capacity(capacity, Cursor::new(text.as_bytes().to_vec()));
            let mut r = MotionReader::from_reader(Path::new("mem.txt"), Box::new(input), Format::H36mExpmap).unwrap();
            let mut f = Frame::default();
            for w in &want {
                assert!(r.next_frame(&mut f).unwrap());
                assert_eq!(&f, w, "capacity {capacity}");
            }
            assert!(!r.next_frame(&mut f).unwrap());
        }
        // Errors still name the right line when earlier lines took the fast path.
        let bad = format!("{}\n{}\n{},x\n", line(&rows[0]), line(&rows[1]), line(&rows[2][..98]));
        let e = read(&bad).unwrap_err();
        assert_eq!(e.line, 3);
        assert!(e.to_string().contains("column 99: 'x' is not a number"), "{e}");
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
    fn rotation_vectors_past_the_cap_are_refused_not_dropped() {
        let good = [0.0f32; 99];
        let mut big = good;
        // RightUpLeg's exp map (columns 7-9): 1e20 squared overflows f32 and gave NaNs.
        big[7] = 1e20;
        let e = read(&format!("{}\n{}\n", line(&good), line(&big))).unwrap_err();
        assert_eq!(e.line, 2);
        assert!(
            e.to_string()
                .ends_with("columns 7-9: a rotation vector 1.000e20 rad long; expected an exp map of at most 1000 rad"),
            "{e}"
        );
        // The cap is on the length, not on each component.
        let mut long = good;
        long[96..99].copy_from_slice(&[600.0, 600.0, 600.0]);
        assert!(read(&line(&long)).unwrap_err().to_string().contains("columns 97-99"));
        let mut within = good;
        within[6..9].copy_from_slice(&[577.0, 577.0, 577.0]);
        within[0] = 1e30; // root translation: not a rotation, not capped
        let frames = read(&line(&within)).unwrap();
        assert!(frames[0].rotations.iter().all(|q| q.is_finite() && q.is_normalized()));
    }

    #[test]
    fn a_long_line_is_refused_at_the_cap() {
        let good = line(&[0.0; 99]);
        let text = format!("{good}\n{}", "1,".repeat(1 << 20));
        let e = read(&text).unwrap_err();
        assert_eq!(e.line, 2);
        assert!(e.to_string().contains("the line is longer than 1048576 bytes"), "{e}");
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
