//! Biovision hierarchy (BVH): `HIERARCHY` with `ROOT`/`JOINT`/`End Site`, `OFFSET` and
//! `CHANNELS` in any order, then `MOTION`, `Frames:`, `Frame Time:` and one frame a line.
//!
//! Rotation channels are degrees and compose in the order listed: `Zrotation Yrotation
//! Xrotation` means `R = Rz·Ry·Rx`. Position channels of the root give the root
//! position; those of other joints are read and ignored. An `End Site` is not a joint: its
//! offset is kept on its joint ([`Joint::end_site`]) and gives that joint's twist axis.

use super::number::parse_f32;
use super::{Frame, ReadError};
use crate::skeleton::{Joint, Skeleton};
use glam::{Quat, Vec3};
use std::io::BufRead;
use std::path::{Path, PathBuf};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Channel {
    Position(usize),
    Rotation(usize),
}

impl Channel {
    fn parse(name: &str) -> Option<Self> {
        let axis = match name.as_bytes().first()?.to_ascii_lowercase() {
            b'x' => 0,
            b'y' => 1,
            b'z' => 2,
            _ => return None,
        };
        match name[1..].to_ascii_lowercase().as_str() {
            "position" => Some(Self::Position(axis)),
            "rotation" => Some(Self::Rotation(axis)),
            _ => None,
        }
    }
}

/// Streaming reader of BVH: the hierarchy is parsed by [`BvhReader::new`], frames on demand.
pub struct BvhReader<R> {
    path: PathBuf,
    input: R,
    skeleton: Skeleton,
    channels: Vec<Vec<Channel>>,
    frames: usize,
    frame_time: f32,
    read: usize,
    line: Vec<u8>,
    values: Vec<f32>,
    line_no: usize,
}

/// Whitespace tokens of the hierarchy, with their line numbers.
struct Tokens<'a, R> {
    path: &'a Path,
    input: &'a mut R,
    line: String,
    pos: usize,
    line_no: usize,
}

impl<R: BufRead> Tokens<'_, R> {
    fn next(&mut self) -> Result<Option<String>, ReadError> {
        loop {
            let rest = &self.line[self.pos..];
            let start = rest.len() - rest.trim_start().len();
            let rest = &rest[start..];
            if !rest.is_empty() {
                let len = rest.find(char::is_whitespace).unwrap_or(rest.len());
                let tok = rest[..len].to_owned();
                self.pos += start + len;
                return Ok(Some(tok));
            }
            self.line.clear();
            self.pos = 0;
            self.line_no += 1;
            let mut bytes = Vec::new();
            let n = self.input.read_until(b'\n', &mut bytes).map_err(|e| ReadError::io(self.path, self.line_no, e))?;
            if n == 0 {
                self.line_no -= 1;
                return Ok(None);
            }
            self.line = String::from_utf8_lossy(&bytes).into_owned();
        }
    }

    fn expect_any(&mut self, what: &str) -> Result<String, ReadError> {
        self.next()?.ok_or_else(|| ReadError::truncated(self.path, self.line_no, format!("expected {what}")))
    }

    fn expect(&mut self, word: &str) -> Result<(), ReadError> {
        let t = self.expect_any(&format!("'{word}'"))?;
        if t == word { Ok(()) } else { Err(self.error(format!("found '{t}'; expected '{word}'"))) }
    }

    fn number(&mut self, what: &str) -> Result<f32, ReadError> {
        let t = self.expect_any(what)?;
        parse_f32(t.as_bytes()).ok_or_else(|| self.error(format!("'{t}' is not a number; expected {what}")))
    }

    fn offset(&mut self) -> Result<Vec3, ReadError> {
        self.expect("OFFSET")?;
        Ok(Vec3::new(self.number("the OFFSET's x")?, self.number("the OFFSET's y")?, self.number("the OFFSET's z")?))
    }

    fn error(&self, msg: String) -> ReadError {
        ReadError::syntax(self.path, self.line_no, msg)
    }
}

impl<R: BufRead> BvhReader<R> {
    /// Parses the hierarchy and the motion header of `input` (named `path` in errors).
    ///
    /// # Errors
    /// [`ReadError`] naming the line for a bad hierarchy, an unknown channel, a missing
    /// `MOTION`/`Frames:`/`Frame Time:` or a file that ends early.
    pub fn new(path: &Path, mut input: R) -> Result<Self, ReadError> {
        let mut joints: Vec<Joint> = Vec::new();
        let mut channels: Vec<Vec<Channel>> = Vec::new();
        let mut t = Tokens { path, input: &mut input, line: String::new(), pos: 0, line_no: 0 };
        t.expect("HIERARCHY")?;
        t.expect("ROOT")?;
        // Stack of open blocks: Some(joint) for a joint, None for an End Site.
        let mut stack: Vec<Option<usize>> = Vec::new();
        let mut pending: Option<(String, Option<usize>)> = Some((t.expect_any("the root's name")?, None));
        loop {
            if let Some((name, parent)) = pending.take() {
                t.expect("{")?;
                let offset = t.offset()?;
                t.expect("CHANNELS")?;
                let n = t.number("the channel count")?;
                if !((0.0..=6.0).contains(&n) && n.fract() == 0.0) {
                    return Err(t.error(format!("channel count {n}; expected a whole number from 0 to 6")));
                }
                let mut list = Vec::with_capacity(n as usize);
                for _ in 0..n as usize {
                    let c = t.expect_any("a channel name")?;
                    list.push(Channel::parse(&c).ok_or_else(|| {
                        t.error(format!(
                            "unknown channel '{c}'; expected Xposition, Yposition, Zposition, Xrotation, Yrotation or Zrotation"
                        ))
                    })?);
                }
                let dof = list.iter().filter(|c| matches!(c, Channel::Rotation(_))).count() as u8;
                joints.push(Joint { name, parent, offset, dof, end_site: None });
                channels.push(list);
                stack.push(Some(joints.len() - 1));
                continue;
            }
            let Some(tok) = t.next()? else {
                return Err(ReadError::truncated(path, t.line_no, "the hierarchy ends before 'MOTION'"));
            };
            let parent = stack.last().copied().flatten();
            match tok.as_str() {
                "JOINT" => {
                    if stack.last().is_some_and(Option::is_none) || stack.is_empty() {
                        return Err(t.error("'JOINT' outside a joint's braces".into()));
                    }
                    pending = Some((t.expect_any("a joint name")?, parent));
                }
                "End" => {
                    t.expect("Site")?;
                    t.expect("{")?;
                    let offset = t.offset()?;
                    let Some(p) = parent else {
                        return Err(t.error("'End Site' outside a joint's braces".into()));
                    };
                    joints[p].end_site = Some(offset);
                    stack.push(None);
                }
                "}" => {
                    if stack.pop().is_none() {
                        return Err(t.error("'}' closes nothing".into()));
                    }
                }
                "MOTION" => {
                    if !stack.is_empty() {
                        return Err(
                            t.error(format!("'MOTION' with {} unclosed brace(s) in the hierarchy", stack.len()))
                        );
                    }
                    break;
                }
                "ROOT" => return Err(t.error("a second 'ROOT'; expected one skeleton".into())),
                other => {
                    return Err(t.error(format!("found '{other}'; expected 'JOINT', 'End Site', '}}' or 'MOTION'")));
                }
            }
        }
        t.expect("Frames:")?;
        let frames = t.number("the frame count")?;
        if !(frames >= 0.0 && frames.fract() == 0.0) {
            return Err(t.error(format!("frame count {frames}; expected a whole number")));
        }
        t.expect("Frame")?;
        t.expect("Time:")?;
        let frame_time = t.number("the frame time in seconds")?;
        if frame_time <= 0.0 {
            return Err(t.error(format!("frame time {frame_time}; expected a positive number of seconds")));
        }
        // The rest of the "Frame Time:" line must be empty: frames start on the next line.
        let line_no = t.line_no;
        if !t.line[t.pos..].trim().is_empty() {
            return Err(t.error("unexpected text after the frame time".into()));
        }
        let skeleton = Skeleton::new(joints).map_err(|e| ReadError::syntax(path, line_no, e.to_string()))?;
        Ok(Self {
            path: path.to_owned(),
            input,
            skeleton,
            channels,
            frames: frames as usize,
            frame_time,
            read: 0,
            line: Vec::new(),
            values: Vec::new(),
            line_no,
        })
    }

    /// The skeleton of the hierarchy (End Sites are not joints).
    #[must_use]
    pub fn skeleton(&self) -> &Skeleton {
        &self.skeleton
    }

    /// Frames per second (`1 / Frame Time`).
    #[must_use]
    pub fn frame_rate(&self) -> f32 {
        1.0 / self.frame_time
    }

    /// The frame count announced by `Frames:`.
    #[must_use]
    pub fn frame_count(&self) -> usize {
        self.frames
    }

    /// Reads the next frame line; `Ok(false)` after the announced number of frames.
    ///
    /// # Errors
    /// [`ReadError`] for a wrong value count, a non-number, or fewer frames than announced.
    pub fn next_frame(&mut self, frame: &mut Frame) -> Result<bool, ReadError> {
        if self.read == self.frames {
            return Ok(false);
        }
        let expected: usize = self.channels.iter().map(Vec::len).sum();
        loop {
            self.line.clear();
            self.line_no += 1;
            let n =
                self.input.read_until(b'\n', &mut self.line).map_err(|e| ReadError::io(&self.path, self.line_no, e))?;
            if n == 0 {
                return Err(ReadError::truncated(
                    &self.path,
                    self.line_no,
                    format!("'Frames: {}' announced, but the data ends after {} frames", self.frames, self.read),
                ));
            }
            if !self.line.trim_ascii().is_empty() {
                break;
            }
        }
        self.values.clear();
        for field in self.line.split(|b| b.is_ascii_whitespace()).filter(|f| !f.is_empty()) {
            let Some(v) = parse_f32(field) else {
                return Err(ReadError::syntax(
                    &self.path,
                    self.line_no,
                    format!(
                        "value {}: '{}' is not a number; expected a finite decimal number",
                        self.values.len() + 1,
                        String::from_utf8_lossy(field)
                    ),
                ));
            };
            self.values.push(v);
        }
        if self.values.len() != expected {
            return Err(ReadError::syntax(
                &self.path,
                self.line_no,
                format!("found {} values; expected {expected}, one per channel of the hierarchy", self.values.len()),
            ));
        }
        frame.rotations.clear();
        frame.root_position = Vec3::ZERO;
        let mut values = self.values.iter();
        for (j, list) in self.channels.iter().enumerate() {
            let mut r = Quat::IDENTITY;
            let mut p = Vec3::ZERO;
            for (c, &v) in list.iter().zip(values.by_ref()) {
                match *c {
                    Channel::Rotation(axis) => r *= Quat::from_axis_angle(Vec3::AXES[axis], v.to_radians()),
                    Channel::Position(axis) => p[axis] = v,
                }
            }
            if j == 0 {
                frame.root_position = p;
            }
            frame.rotations.push(r);
        }
        self.read += 1;
        Ok(true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::readers::{Format, Motion, MotionReader, ReadErrorKind};
    use std::io::Cursor;

    const SMALL: &str = "HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
  JOINT Leg
  {
    OFFSET 1 -2 0
    CHANNELS 3 Xrotation Zrotation Yrotation
    End Site
    {
      OFFSET 0 -3 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.02
1 2 3 90 0 0 10 20 30
0 0 0 0 0 0 0 0 0
";

    fn open(text: &str) -> Result<Motion, ReadError> {
        let mut r = MotionReader::from_reader(
            Path::new("t.bvh"),
            Box::new(Cursor::new(text.as_bytes().to_vec())),
            Format::Bvh,
        )?;
        let mut frames = Vec::new();
        let mut f = Frame::default();
        while r.next_frame(&mut f)? {
            frames.push(f.clone());
        }
        Ok(Motion { skeleton: r.skeleton().clone(), frame_rate: r.frame_rate(), frames })
    }

    #[test]
    fn channel_order_and_end_site() {
        let m = open(SMALL).unwrap();
        assert_eq!(m.skeleton.len(), 2);
        assert!((m.frame_rate - 50.0).abs() < 1e-3);
        assert_eq!(m.frames.len(), 2);
        let f = &m.frames[0];
        assert_eq!(f.root_position, Vec3::new(1.0, 2.0, 3.0));
        assert!(f.rotations[0].abs_diff_eq(Quat::from_rotation_z(90f32.to_radians()), 1e-6));
        let want = Quat::from_rotation_x(10f32.to_radians())
            * Quat::from_rotation_z(20f32.to_radians())
            * Quat::from_rotation_y(30f32.to_radians());
        assert!(f.rotations[1].abs_diff_eq(want, 1e-6));
        assert_eq!(m.skeleton.twist_axis(1), Some(-Vec3::Y));
        assert_eq!(m.skeleton.joints()[1].dof, 3);
    }

    #[test]
    fn malformed_bvh_names_line() {
        let cases = [
            (SMALL.replace("Yrotation\n    End", "Wrotation\n    End"), 9, "unknown channel 'Wrotation'"),
            (SMALL.replace("Frames: 2", "Frames: 3"), 21, "data ends after 2 frames"),
            (SMALL.replace("10 20 30", "10 20"), 19, "found 8 values; expected 9"),
            (SMALL.replace("10 20 30", "10 x 30"), 19, "'x' is not a number"),
            (SMALL.replace("  }\n}\nMOTION", "  }\nMOTION"), 15, "unclosed brace"),
            (SMALL.replace("OFFSET 1 -2 0", "OFFSET 1 -2"), 9, "'CHANNELS' is not a number"),
            (SMALL[..60].to_owned(), 5, "truncated"),
        ];
        for (text, line, msg) in cases {
            let e = open(&text).unwrap_err();
            assert_eq!(e.line, line, "{e}");
            assert!(e.to_string().contains(msg), "{e} should contain {msg}");
        }
        assert!(matches!(open("").unwrap_err().kind, ReadErrorKind::Truncated(_)));
    }
}
