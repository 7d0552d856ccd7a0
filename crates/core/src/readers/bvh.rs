//! Biovision hierarchy (BVH): `HIERARCHY` with `ROOT`/`JOINT`/`End Site`, `OFFSET` then
//! `CHANNELS` in each joint, then `MOTION`, `Frames:`, `Frame Time:` and one frame a line.
//!
//! Rotation channels are degrees, each at most 57296° (1000 rad, [`MAX_ROTATION_RAD`]) in
//! magnitude, and compose in the order listed: `Zrotation Yrotation Xrotation` means
//! `R = Rz·Ry·Rx`. Position channels of the root give the root position; those of other joints
//! are read and ignored. An `End Site` is not a joint: its offset is kept on its joint
//! ([`Joint::end_site`]) and gives that joint's twist axis.
//!
//! Counts are whole numbers, parsed as integers. The per-file caps of [`super::input`] hold:
//! at most [`MAX_JOINTS`] joints, [`MAX_CHANNELS_PER_JOINT`] channels a joint (each axis of
//! position and of rotation at most once), [`MAX_CHANNELS`] in all, [`MAX_FRAMES`] declared
//! frames and lines of [`MAX_LINE_BYTES`](super::input::MAX_LINE_BYTES). `Frames:` is checked
//! against the data both ways: fewer frame lines is a truncated file, and a frame line after
//! the announced count is an error naming that line. `Frames: 0` reads no frame. `Frame Time:`
//! is from [`MIN_FRAME_TIME`] to [`MAX_FRAME_TIME`] seconds.

use super::input::{self, MAX_CHANNELS, MAX_CHANNELS_PER_JOINT, MAX_FRAMES, MAX_JOINTS, MAX_ROTATION_RAD, echo};
use super::number::parse_f32;
use super::{Frame, ReadError};
use crate::skeleton::{Joint, Skeleton};
use glam::{Quat, Vec3};
use std::collections::HashMap;
use std::io::BufRead;
use std::path::{Path, PathBuf};

/// The shortest `Frame Time:` read, seconds: a million frames a second, so that the frame rate
/// `1 / Frame Time` is finite.
const MIN_FRAME_TIME: f32 = 1e-6;

/// The longest `Frame Time:` read, seconds: a frame an hour, so that a motion played back
/// moves within the hour (no capture is sampled more slowly).
const MAX_FRAME_TIME: f32 = 3600.0;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Channel {
    Position(usize),
    Rotation(usize),
}

impl Channel {
    fn parse(name: &[u8]) -> Option<Self> {
        let (first, rest) = name.split_first()?;
        let axis = match first.to_ascii_lowercase() {
            b'x' => 0,
            b'y' => 1,
            b'z' => 2,
            _ => return None,
        };
        if rest.eq_ignore_ascii_case(b"position") {
            Some(Self::Position(axis))
        } else if rest.eq_ignore_ascii_case(b"rotation") {
            Some(Self::Rotation(axis))
        } else {
            None
        }
    }

    fn name(self) -> String {
        let (axis, what) = match self {
            Self::Position(a) => (a, "position"),
            Self::Rotation(a) => (a, "rotation"),
        };
        format!("{}{what}", ["X", "Y", "Z"][axis])
    }
}

/// Streaming reader of BVH: the hierarchy is parsed by [`BvhReader::new`], frames on demand.
pub struct BvhReader<R> {
    path: PathBuf,
    input: R,
    skeleton: Skeleton,
    channels: Vec<Vec<Channel>>,
    frames: u64,
    frame_time: f32,
    read: u64,
    /// Whether the input after the last announced frame has been checked to be blank.
    ended: bool,
    line: Vec<u8>,
    values: Vec<f32>,
    line_no: usize,
    /// The largest magnitude of a rotation value read, as written (degrees).
    widest: f32,
}

/// Tokens of the hierarchy (bytes between ASCII blanks), with their line numbers.
struct Tokens<'a, R> {
    path: &'a Path,
    input: &'a mut R,
    line: Vec<u8>,
    pos: usize,
    line_no: usize,
}

impl<R: BufRead> Tokens<'_, R> {
    fn next(&mut self) -> Result<Option<Vec<u8>>, ReadError> {
        loop {
            let rest = &self.line[self.pos..];
            if let Some(start) = rest.iter().position(|b| !b.is_ascii_whitespace()) {
                let rest = &rest[start..];
                let len = rest.iter().position(u8::is_ascii_whitespace).unwrap_or(rest.len());
                let tok = rest[..len].to_vec();
                self.pos += start + len;
                return Ok(Some(tok));
            }
            self.pos = 0;
            self.line_no += 1;
            let n = input::read_line(self.input, &mut self.line)
                .map_err(|e| ReadError::line(self.path, self.line_no, e))?;
            if n == 0 {
                self.line_no -= 1;
                return Ok(None);
            }
        }
    }

    fn expect_any(&mut self, what: &str) -> Result<Vec<u8>, ReadError> {
        self.next()?.ok_or_else(|| ReadError::truncated(self.path, self.line_no, format!("expected {what}")))
    }

    fn expect(&mut self, word: &str) -> Result<(), ReadError> {
        let t = self.expect_any(&format!("'{word}'"))?;
        if t == word.as_bytes() { Ok(()) } else { Err(self.error(format!("found {}; expected '{word}'", echo(&t)))) }
    }

    fn number(&mut self, what: &str) -> Result<f32, ReadError> {
        let t = self.expect_any(what)?;
        parse_f32(&t).ok_or_else(|| self.error(format!("{} is not a number; expected {what}", echo(&t))))
    }

    /// A count: decimal digits only (no sign, point or exponent), at most `max`.
    fn count(&mut self, what: &str, max: u64) -> Result<u64, ReadError> {
        let t = self.expect_any(what)?;
        if !t.iter().all(u8::is_ascii_digit) {
            return Err(self.error(format!("{} is not a whole number; expected {what} (0 to {max})", echo(&t))));
        }
        // Digits only: the value exceeds u64 only where it exceeds every cap too.
        let n = t.iter().try_fold(0u64, |n, &d| n.checked_mul(10)?.checked_add(u64::from(d - b'0')));
        match n {
            Some(n) if n <= max => Ok(n),
            _ => Err(ReadError::too_large(
                self.path,
                self.line_no,
                format!("{what} {}; expected at most {max}", echo(&t)),
            )),
        }
    }

    /// A joint's name: the token as text (bytes that are not UTF-8 replaced), which must be
    /// able to name its limits' file and be apart from the brace that follows it.
    fn name(&mut self, what: &str) -> Result<String, ReadError> {
        let name = String::from_utf8_lossy(&self.expect_any(what)?).into_owned();
        if name.contains(['{', '}']) {
            return Err(
                self.error(format!("found {}; expected {what}, then '{{' apart from it", echo(name.as_bytes())))
            );
        }
        match input::joint_name_problem(&name) {
            Some(why) => Err(self.error(why)),
            None => Ok(name),
        }
    }

    /// A word of the motion header (`Frames:`, `Frame`, `Time:`), in any case; a colon may
    /// stand apart (`Frames :`) or touch the value (`Frames:200`), as exporters write it.
    fn label(&mut self, label: &str) -> Result<(), ReadError> {
        let word = label.trim_end_matches(':').as_bytes();
        let t = self.expect_any(&format!("'{label}'"))?;
        let line = self.line_no;
        let named = t.len() >= word.len() && t[..word.len()].eq_ignore_ascii_case(word);
        if named && word.len() == label.len() {
            if t.len() == word.len() {
                return Ok(());
            }
        } else if named && t.len() == word.len() {
            // The colon stands apart, alone or against the value.
            let colon = self.expect_any(&format!("'{label}'"))?;
            if colon.first() == Some(&b':') {
                self.pos -= colon.len() - 1;
                return Ok(());
            }
        } else if named && t[word.len()] == b':' {
            self.pos -= t.len() - word.len() - 1;
            return Ok(());
        }
        Err(ReadError::syntax(self.path, line, format!("found {}; expected '{label}'", echo(&t))))
    }

    fn offset(&mut self) -> Result<Vec3, ReadError> {
        self.expect("OFFSET")?;
        Ok(Vec3::new(self.number("the OFFSET's x")?, self.number("the OFFSET's y")?, self.number("the OFFSET's z")?))
    }

    fn error(&self, msg: String) -> ReadError {
        ReadError::syntax(self.path, self.line_no, msg)
    }
}

/// Limits are kept by joint name, so a joint they may be learned for (one that rotates about a
/// bone: rotation channels, and a child or an end site) needs a name of its own. End points
/// may share one, as Human3.6M's `Site`s do, with channels or without.
fn unique_names(path: &Path, joints: &[Joint], lines: &[usize]) -> Result<(), ReadError> {
    let mut has_child = vec![false; joints.len()];
    for p in joints.iter().filter_map(|j| j.parent) {
        has_child[p] = true;
    }
    let limitable = |j: usize| joints[j].dof > 0 && (has_child[j] || joints[j].end_site.is_some());
    let mut first: HashMap<&str, usize> = HashMap::new();
    for (j, joint) in joints.iter().enumerate() {
        match first.get(joint.name.as_str()) {
            Some(&k) if limitable(j) || limitable(k) => {
                return Err(ReadError::syntax(
                    path,
                    lines[j],
                    format!(
                        "joint name {} is taken by the joint on line {}; expected a name of its own for each joint that rotates about a bone, since limits are kept by name",
                        echo(joint.name.as_bytes()),
                        lines[k]
                    ),
                ));
            }
            Some(_) => {}
            None => {
                first.insert(&joint.name, j);
            }
        }
    }
    Ok(())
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
        let mut t = Tokens { path, input: &mut input, line: Vec::new(), pos: 0, line_no: 0 };
        let mut total_channels = 0;
        t.expect("HIERARCHY")?;
        t.expect("ROOT")?;
        // Stack of open blocks: Some(joint) for a joint, None for an End Site.
        let mut stack: Vec<Option<usize>> = Vec::new();
        let mut pending: Option<(String, Option<usize>)> = Some((t.name("the root's name")?, None));
        // The line of each joint's name.
        let mut name_lines: Vec<usize> = Vec::new();
        loop {
            if let Some((name, parent)) = pending.take() {
                let name_line = t.line_no;
                if joints.len() == MAX_JOINTS {
                    return Err(ReadError::too_large(
                        path,
                        t.line_no,
                        format!("more than {MAX_JOINTS} joints; expected at most {MAX_JOINTS} (ROOT and JOINT blocks)"),
                    ));
                }
                let brace = t.expect_any("'{'")?;
                if brace != b"{" {
                    // A second word on the name's line is the rest of a name with a blank.
                    return Err(t.error(if t.line_no == name_line {
                        format!(
                            "found {} after the joint name {}; expected '{{' (a joint name holds no blanks)",
                            echo(&brace),
                            echo(name.as_bytes())
                        )
                    } else {
                        format!("found {}; expected '{{'", echo(&brace))
                    }));
                }
                let offset = t.offset()?;
                t.expect("CHANNELS")?;
                // The count bounds the loop; the list grows only with names actually read.
                let n = t.count("the channel count", MAX_CHANNELS_PER_JOINT as u64)?;
                let mut list = Vec::new();
                for k in 0..n {
                    let c = t.expect_any("a channel name")?;
                    let channel = Channel::parse(&c).ok_or_else(|| {
                        // The hierarchy's next word: the count is larger than the list.
                        let keyword = [&b"JOINT"[..], b"End", b"OFFSET", b"CHANNELS", b"}", b"MOTION"].contains(&&c[..]);
                        t.error(if keyword {
                            format!("CHANNELS {n} lists {k} names before {}; expected {n} channel names", echo(&c))
                        } else {
                            format!(
                                "unknown channel {}; expected Xposition, Yposition, Zposition, Xrotation, Yrotation or Zrotation",
                                echo(&c)
                            )
                        })
                    })?;
                    if list.contains(&channel) {
                        return Err(t.error(format!(
                            "channel {} listed twice for joint {}; expected each axis at most once",
                            channel.name(),
                            echo(name.as_bytes())
                        )));
                    }
                    list.push(channel);
                }
                total_channels += list.len();
                if total_channels > MAX_CHANNELS {
                    return Err(ReadError::too_large(
                        path,
                        t.line_no,
                        format!("more than {MAX_CHANNELS} channels in the hierarchy; expected at most {MAX_CHANNELS}"),
                    ));
                }
                let dof = list.iter().filter(|c| matches!(c, Channel::Rotation(_))).count() as u8;
                name_lines.push(name_line);
                joints.push(Joint { name, parent, offset, dof, end_site: None });
                channels.push(list);
                stack.push(Some(joints.len() - 1));
                continue;
            }
            let Some(tok) = t.next()? else {
                return Err(ReadError::truncated(path, t.line_no, "the hierarchy ends before 'MOTION'"));
            };
            let parent = stack.last().copied().flatten();
            match tok.as_slice() {
                b"JOINT" => {
                    if stack.last().is_some_and(Option::is_none) || stack.is_empty() {
                        return Err(t.error("'JOINT' outside a joint's braces".into()));
                    }
                    pending = Some((t.name("a joint name")?, parent));
                }
                b"End" => {
                    t.expect("Site")?;
                    t.expect("{")?;
                    let offset = t.offset()?;
                    let Some(p) = parent else {
                        return Err(t.error("'End Site' outside a joint's braces".into()));
                    };
                    joints[p].end_site = Some(offset);
                    stack.push(None);
                }
                b"}" => {
                    if stack.pop().is_none() {
                        return Err(t.error("'}' closes nothing".into()));
                    }
                }
                b"MOTION" => {
                    if !stack.is_empty() {
                        return Err(
                            t.error(format!("'MOTION' with {} unclosed brace(s) in the hierarchy", stack.len()))
                        );
                    }
                    break;
                }
                b"ROOT" => return Err(t.error("a second 'ROOT'; expected one skeleton".into())),
                other => {
                    return Err(
                        t.error(format!("found {}; expected 'JOINT', 'End Site', '}}' or 'MOTION'", echo(other)))
                    );
                }
            }
        }
        t.label("Frames:")?;
        let frames = t.count("the frame count", MAX_FRAMES)?;
        let frames_line = t.line_no;
        t.label("Frame")?;
        t.label("Time:")?;
        let frame_time = t.number("the frame time in seconds")?;
        if !(MIN_FRAME_TIME..=MAX_FRAME_TIME).contains(&frame_time) {
            return Err(t.error(format!(
                "frame time {frame_time:?}; expected a positive number of seconds, from {MIN_FRAME_TIME} (a million frames a second) to {MAX_FRAME_TIME} (a frame an hour)"
            )));
        }
        // The rest of the "Frame Time:" line must be empty: frames start on the next line.
        let line_no = t.line_no;
        let rest = &t.line[t.pos..];
        if input::has_lone_cr(rest) {
            return Err(t.error(
                "the lines end in a lone carriage return (classic Mac OS); expected \\n or \\r\\n line ends".into(),
            ));
        }
        if !rest.trim_ascii().is_empty() {
            return Err(t.error("unexpected text after the frame time".into()));
        }
        // Frame lines of no values are blank, and blank lines are skipped: no frame could be read.
        if frames > 0 && channels.iter().all(Vec::is_empty) {
            return Err(ReadError::syntax(
                path,
                frames_line,
                format!(
                    "'Frames: {frames}' announced, but the hierarchy declares no channels, so a frame holds no value; expected a joint with CHANNELS of at least one"
                ),
            ));
        }
        unique_names(path, &joints, &name_lines)?;
        let skeleton = Skeleton::new(joints).map_err(|e| ReadError::syntax(path, line_no, e.to_string()))?;
        Ok(Self {
            path: path.to_owned(),
            input,
            skeleton,
            channels,
            frames,
            frame_time,
            read: 0,
            ended: false,
            line: Vec::new(),
            values: Vec::new(),
            line_no,
            widest: 0.0,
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

    /// The frame count announced by `Frames:` (at most [`MAX_FRAMES`]); may be 0.
    #[must_use]
    pub fn frame_count(&self) -> u64 {
        self.frames
    }

    /// The largest magnitude of a rotation channel's value in the frames read so far, as
    /// written: degrees, if the file keeps to the format (0 before the first frame).
    #[must_use]
    pub fn widest_rotation(&self) -> f32 {
        self.widest
    }

    /// Reads the next frame line; `Ok(false)` after the announced number of frames, once the
    /// rest of the input has been checked to be blank.
    ///
    /// # Errors
    /// [`ReadError`] for a wrong value count, a non-number, a rotation over
    /// [`MAX_ROTATION_RAD`], fewer frames than announced, a frame line after them, or a line
    /// longer than the cap.
    pub fn next_frame(&mut self, frame: &mut Frame) -> Result<bool, ReadError> {
        if self.read == self.frames {
            self.check_end()?;
            return Ok(false);
        }
        let expected: usize = self.channels.iter().map(Vec::len).sum();
        loop {
            self.line_no += 1;
            let n = input::read_line(&mut self.input, &mut self.line)
                .map_err(|e| ReadError::line(&self.path, self.line_no, e))?;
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
                        "value {}: {} is not a number; expected a finite decimal number",
                        self.values.len() + 1,
                        echo(field)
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
        // Checked before the frame is touched, as the other errors are.
        let too_large =
            |(c, v): (&Channel, &f32)| matches!(c, Channel::Rotation(_)) && v.to_radians().abs() > MAX_ROTATION_RAD;
        if let Some(k) = self.channels.iter().flatten().zip(&self.values).position(too_large) {
            return Err(ReadError::syntax(
                &self.path,
                self.line_no,
                format!(
                    "value {}: a rotation of {:.3e}°; expected at most {:.0}° ({MAX_ROTATION_RAD} rad) in magnitude",
                    k + 1,
                    self.values[k],
                    MAX_ROTATION_RAD.to_degrees()
                ),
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
                    Channel::Rotation(axis) => {
                        self.widest = self.widest.max(v.abs());
                        r *= Quat::from_axis_angle(Vec3::AXES[axis], v.to_radians());
                    }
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

    /// After the announced frames, the input may hold only blank lines.
    fn check_end(&mut self) -> Result<(), ReadError> {
        while !self.ended {
            self.line_no += 1;
            let n = input::read_line(&mut self.input, &mut self.line)
                .map_err(|e| ReadError::line(&self.path, self.line_no, e))?;
            if n == 0 {
                self.ended = true;
            } else if !self.line.trim_ascii().is_empty() {
                return Err(ReadError::syntax(
                    &self.path,
                    self.line_no,
                    format!(
                        "a frame line after the {} frame(s) that 'Frames:' announces; expected 'Frames:' to count every frame line",
                        self.frames
                    ),
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::readers::{Format, Motion, MotionReader, ReadErrorKind, UnitsDoubt};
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
        Ok(Motion { skeleton: r.skeleton().clone(), frame_rate: r.frame_rate(), frames, units_doubt: r.units_doubt() })
    }

    #[test]
    fn rotations_that_look_like_radians_raise_a_doubt_and_are_read_as_degrees() {
        assert_eq!(open(SMALL).unwrap().units_doubt, None, "90°: degrees");
        let frames = |rows: &str| SMALL.replace("1 2 3 90 0 0 10 20 30\n0 0 0 0 0 0 0 0 0\n", rows);
        // The first frame's rotations in radians (1.25 is 71.6°), the root's position untouched.
        let radians = open(&frames("1 2 3 1.25 0 0 0.1745 0.3491 0.5236\n0 0 0 0 0 0 0 0 0\n")).unwrap();
        assert_eq!(radians.units_doubt, Some(UnitsDoubt::Radians { widest: 1.25 }));
        let expected = Quat::from_rotation_z(1.25f32.to_radians());
        assert!(radians.frames[0].rotations[0].dot(expected) > 1.0 - 1e-6, "still read as degrees");
        let text = radians.units_doubt.unwrap().to_string();
        assert!(
            text.starts_with(
                "every rotation in it lies within ±1.25 (read as degrees: 1.25°), as if written in radians"
            ),
            "{text}"
        );
        // A still pose, or one that barely moves in radians (below 0.5), raises none; nor a
        // motion past 2π.
        for (row, doubt) in
            [("0 0 0 0 0 0 0.2 0.4 0", false), ("0 0 0 0 0 0 -6.2 0 0", true), ("0 0 0 6.3 0 0 0 0 0", false)]
        {
            let m = open(&frames(&format!("{row}\n0 0 0 0 0 0 0 0 0\n"))).unwrap();
            assert_eq!(m.units_doubt.is_some(), doubt, "{row}");
        }
        // Position values do not count.
        assert_eq!(open(&frames("100 200 300 0 0 0 0 0 0\n0 0 0 0 0 0 0 0 0\n")).unwrap().units_doubt, None);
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
            // A count larger than its list meets the next keyword of the hierarchy.
            (
                SMALL.replace("CHANNELS 3", "CHANNELS 4"),
                10,
                "CHANNELS 4 lists 3 names before 'End'; expected 4 channel names",
            ),
            // An angle no capture makes (and f32's trigonometry would not honour) is refused.
            (
                SMALL.replace("10 20 30", "10 6e4 30"),
                19,
                "value 8: a rotation of 6.000e4°; expected at most 57296° (1000 rad)",
            ),
        ];
        for (text, line, msg) in cases {
            let e = open(&text).unwrap_err();
            assert_eq!(e.line, line, "{e}");
            assert!(e.to_string().contains(msg), "{e} should contain {msg}");
        }
        // A position as large is a position; an angle just inside the cap is read.
        assert!(open(&SMALL.replace("1 2 3 90", "1e30 2 3 -5e4")).is_ok());
        assert!(matches!(open("").unwrap_err().kind, ReadErrorKind::Truncated(_)));
    }

    #[test]
    fn a_joint_name_names_a_file_and_a_rotating_joint_has_its_own() {
        for (name, line) in [("Armature/Leg", 6), ("..", 6), (".Leg", 6), ("a\\b", 6), ("Hips/x", 2)] {
            let text = if line == 2 {
                SMALL.replace("ROOT Hips", &format!("ROOT {name}"))
            } else {
                SMALL.replace("JOINT Leg", &format!("JOINT {name}"))
            };
            let e = open(&text).unwrap_err();
            assert_eq!(e.line, line, "{e}");
            assert!(e.to_string().contains("expected a name that can name its limits' file"), "{e}");
        }
        let long = "L".repeat(input::MAX_JOINT_NAME_BYTES);
        assert!(open(&SMALL.replace("JOINT Leg", &format!("JOINT {long}"))).is_ok());
        assert!(
            open(&SMALL.replace("JOINT Leg", &format!("JOINT {long}L")))
                .unwrap_err()
                .to_string()
                .contains("at most 200 bytes")
        );
        // A brace against a name, or missing after it.
        for (from, to, line, msg) in [
            ("JOINT Leg\n  {", "JOINT Leg{\n", 6, "found 'Leg{'; expected a joint name, then '{' apart from it"),
            ("ROOT Hips\n{", "ROOT Hips\n", 4, "found 'OFFSET'; expected '{'"),
        ] {
            let e = open(&SMALL.replace(from, to)).unwrap_err();
            assert_eq!(e.line, line, "{e}");
            assert!(e.to_string().ends_with(msg), "{e}");
        }
        // A blank inside a name splits it.
        let e = open(&SMALL.replace("JOINT Leg", "JOINT Left Leg")).unwrap_err();
        assert_eq!(e.line, 6, "{e}");
        assert!(
            e.to_string()
                .ends_with("found 'Leg' after the joint name 'Left'; expected '{' (a joint name holds no blanks)"),
            "{e}"
        );

        // Two joints named Leg: refused at the second when either rotates.
        let twice = |first: &str, second: &str| {
            let leg = |channels: &str| format!("JOINT Leg\n{{\nOFFSET 0 -1 0\nCHANNELS {channels}\n");
            let values = 6 + [first, second].iter().map(|c| usize::from(*c != "0")).sum::<usize>();
            format!(
                "HIERARCHY\nROOT Hips\n{{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n{}{}End Site\n{{\nOFFSET 0 -1 0\n}}\n}}\n}}\n}}\nMOTION\nFrames: 1\nFrame Time: 0.02\n{}\n",
                leg(first),
                leg(second),
                vec!["0"; values].join(" ")
            )
        };
        for (first, second) in [("0", "1 Xrotation"), ("1 Xrotation", "0"), ("1 Xrotation", "1 Xrotation")] {
            let e = open(&twice(first, second)).unwrap_err();
            assert_eq!(e.line, 10, "{e}");
            assert!(
                e.to_string().ends_with(
                    "joint name 'Leg' is taken by the joint on line 6; expected a name of its own for each joint \
                     that rotates about a bone, since limits are kept by name"
                ),
                "{e}"
            );
        }
        // End points may share a name, as Human3.6M's `Site`s do, with channels or without.
        let m = open(&twice("0", "0")).unwrap();
        assert_eq!(m.skeleton.joints().iter().filter(|j| j.name == "Leg").count(), 2);
        let sites = SMALL.replace(
            "    End Site\n    {\n      OFFSET 0 -3 0\n    }\n",
            "    JOINT Site\n    {\n      OFFSET 0 -3 0\n      CHANNELS 1 Xrotation\n    }\n    JOINT Site\n    {\n      OFFSET 0 -3 0\n      CHANNELS 0\n    }\n",
        );
        let m =
            open(&sites.replace("10 20 30", "10 20 30 7").replace("0 0 0 0 0 0 0 0 0", "0 0 0 0 0 0 0 0 0 0")).unwrap();
        assert_eq!(m.skeleton.joints().iter().filter(|j| j.name == "Site").count(), 2);
    }

    #[test]
    fn the_motion_header_is_read_as_exporters_write_it() {
        let header = |from: &str, to: &str| {
            BvhReader::new(Path::new("t.bvh"), Cursor::new(SMALL.replace(from, to).into_bytes()))
                .map(|r| (r.frame_count(), r.frame_rate()))
        };
        for (frames, time) in [
            ("Frames:2", "Frame Time:0.02"),
            ("FRAMES: 2", "frame time: 0.02"),
            ("Frames : 2", "Frame Time :0.02"),
            ("Frames :2", "Frame  Time:  0.02"),
        ] {
            assert_eq!(
                header("Frames: 2\nFrame Time: 0.02", &format!("{frames}\n{time}")).unwrap(),
                (2, 50.0),
                "{frames} {time}"
            );
        }
        // A label is named at its own line, though its colon was looked for on the next.
        let e = header("Frames: 2", "Frames\n2").unwrap_err();
        assert_eq!(e.line, 17, "{e}");
        assert!(e.to_string().ends_with("found 'Frames'; expected 'Frames:'"), "{e}");
        for (from, to, msg) in [
            ("Frames: 2", "Frames; 2", "found 'Frames;'; expected 'Frames:'"),
            ("Frames: 2", "Framesx: 2", "found 'Framesx:'; expected 'Frames:'"),
            ("Frames: 2", "Frames 2", "found 'Frames'; expected 'Frames:'"),
            ("Frame Time: 0.02", "FrameTime: 0.02", "found 'FrameTime:'; expected 'Frame'"),
            ("Frame Time: 0.02", "Frame Time:: 0.02", "':' is not a number; expected the frame time in seconds"),
        ] {
            let e = header(from, to).unwrap_err();
            assert!(e.to_string().ends_with(msg), "{to}: {e}");
        }
        // Lines that end in a lone carriage return are one line to a reader of \n.
        let e = BvhReader::new(Path::new("t.bvh"), Cursor::new(SMALL.replace('\n', "\r").into_bytes())).err().unwrap();
        assert!(
            e.to_string().ends_with(
                "the lines end in a lone carriage return (classic Mac OS); expected \\n or \\r\\n line ends"
            ),
            "{e}"
        );
        for ends in ["\r\n", "\r\r\n"] {
            let read = BvhReader::new(Path::new("t.bvh"), Cursor::new(SMALL.replace('\n', ends).into_bytes()));
            assert_eq!(read.unwrap().frame_count(), 2, "{ends:?}");
        }
        // A file of lone carriage returns longer than a line may be is told so too.
        let long = SMALL.replace("Frames: 2", "Frames: 100000") + &"0 0 0 0 0 0 0 0 0\n".repeat(99_998);
        let e = BvhReader::new(Path::new("t.bvh"), Cursor::new(long.replace('\n', "\r").into_bytes())).err().unwrap();
        assert!(
            e.to_string().contains("its lines end in a lone carriage return (classic Mac OS), so they read as one"),
            "{e}"
        );
    }

    /// A hierarchy of `n` joints, nested (`J1` inside `J0` …) or siblings under the root: a
    /// root of six channels, `channels` rotation channels (`Z`, `Y`, `X`, then positions) on
    /// every other joint, and `frames` rows of zeros.
    fn hierarchy(n: usize, nested: bool, channels: usize, frames: usize) -> String {
        let names = ["Zrotation", "Yrotation", "Xrotation", "Xposition", "Yposition", "Zposition"];
        let list = format!("CHANNELS {channels} {}\n", names[..channels].join(" "));
        let mut s = format!("HIERARCHY\nROOT J0\n{{\nOFFSET 0 0 0\nCHANNELS 6 {}\n", names.join(" "));
        for i in 1..n {
            s += &format!("JOINT J{i}\n{{\nOFFSET 0 1 0\n{list}");
            if !nested {
                s += "End Site\n{\nOFFSET 0 1 0\n}\n}\n";
            }
        }
        s += "End Site\n{\nOFFSET 0 1 0\n}\n";
        s += &"}\n".repeat(if nested { n } else { 1 });
        s += &format!("MOTION\nFrames: {frames}\nFrame Time: 0.01\n");
        s += &(vec!["0"; 6 + (n - 1) * channels].join(" ") + "\n").repeat(frames);
        s
    }

    #[test]
    fn joints_past_the_cap_are_refused() {
        for nested in [true, false] {
            let m = open(&hierarchy(MAX_JOINTS, nested, 3, 2)).unwrap();
            assert_eq!((m.skeleton.len(), m.frames.len()), (MAX_JOINTS, 2));
            // 1,000 nested joints (the 81 KB file that cost 1 GB downstream) and 3,000 siblings.
            for n in [MAX_JOINTS + 1, if nested { 1000 } else { 3000 }] {
                let e = open(&hierarchy(n, nested, 3, 2)).unwrap_err();
                assert!(matches!(e.kind, ReadErrorKind::TooLarge(_)), "{e}");
                // The first joint past the cap starts on its JOINT line.
                assert_eq!(e.line, 6 + 4 * MAX_JOINTS - 4 + if nested { 0 } else { 5 * (MAX_JOINTS - 1) }, "{e}");
                assert!(e.to_string().contains(&format!("more than {MAX_JOINTS} joints")), "{e}");
            }
        }
    }

    #[test]
    fn channels_past_the_caps_are_refused() {
        let e = open(&hierarchy(MAX_CHANNELS / 6 + 1, false, 6, 1)).unwrap_err();
        assert!(matches!(e.kind, ReadErrorKind::TooLarge(_)) && e.to_string().contains("channels"), "{e}");
        assert!(open(&hierarchy(MAX_CHANNELS / 6, false, 6, 1)).is_ok());
        let e = open(&SMALL.replace("CHANNELS 3", "CHANNELS 7")).unwrap_err();
        assert_eq!(e.line, 9);
        assert!(e.to_string().contains("the channel count '7'; expected at most 6"), "{e}");
        // A second CHANNELS line in a joint adds nothing: it is refused where it stands.
        let twice = SMALL.replace(
            "Yrotation\n    End",
            "Yrotation\n    CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n    End",
        );
        let e = open(&twice).unwrap_err();
        assert_eq!(e.line, 10);
        assert!(e.to_string().ends_with("found 'CHANNELS'; expected 'JOINT', 'End Site', '}' or 'MOTION'"), "{e}");
    }

    #[test]
    fn a_duplicated_axis_is_refused() {
        let e = open(&SMALL.replace("Xrotation Zrotation Yrotation", "Zrotation Zrotation Xrotation")).unwrap_err();
        assert_eq!(e.line, 9);
        assert!(
            e.to_string().ends_with("channel Zrotation listed twice for joint 'Leg'; expected each axis at most once"),
            "{e}"
        );
        let e = open(&SMALL.replace("Xposition Yposition", "Xposition xPOSITION")).unwrap_err();
        assert!(e.to_string().contains("channel Xposition listed twice for joint 'Hips'"), "{e}");
    }

    #[test]
    fn counts_are_whole_numbers_read_exactly() {
        let header = |frames: &str| {
            BvhReader::new(Path::new("t.bvh"), Cursor::new(SMALL.replace("Frames: 2", frames).into_bytes()))
        };
        // Through f32, 16777217 was 16777216.
        assert_eq!(header("Frames: 16777217").unwrap().frame_count(), 16_777_217);
        assert_eq!(header(&format!("Frames: {MAX_FRAMES}")).unwrap().frame_count(), MAX_FRAMES);
        for (frames, msg) in [
            ("Frames: 1e9", "'1e9' is not a whole number; expected the frame count"),
            ("Frames: 2.0", "'2.0' is not a whole number"),
            ("Frames: -1", "'-1' is not a whole number"),
            ("Frames: 100000001", "the frame count '100000001'; expected at most 100000000"),
            ("Frames: 99999999999999999999999", "expected at most 100000000"),
        ] {
            let Err(e) = header(frames) else { panic!("{frames} accepted") };
            assert_eq!(e.line, 17, "{e}");
            assert!(e.to_string().contains(msg), "{frames}: {e}");
        }
        let e = open(&SMALL.replace("CHANNELS 3", "CHANNELS 3.0")).unwrap_err();
        assert!(e.to_string().contains("'3.0' is not a whole number; expected the channel count (0 to 6)"), "{e}");
    }

    #[test]
    fn the_frame_time_gives_a_finite_frame_rate() {
        let header = |time: &str| {
            BvhReader::new(Path::new("t.bvh"), Cursor::new(SMALL.replace("Frame Time: 0.02", time).into_bytes()))
        };
        assert_eq!(header("Frame Time: 0.000001").unwrap().frame_rate(), 1e6);
        assert_eq!(header("Frame Time: 3600").unwrap().frame_rate(), 1.0 / 3600.0);
        // 1e-45 s is positive, but its frame rate is infinite; a frame in 1e30 s never comes.
        for time in
            ["Frame Time: 1e-45", "Frame Time: 0", "Frame Time: -0.02", "Frame Time: 3600.5", "Frame Time: 1e30"]
        {
            let Err(e) = header(time) else { panic!("{time} accepted") };
            assert_eq!(e.line, 18, "{e}");
            assert!(
                e.to_string().contains("expected a positive number of seconds, from 0.000001 (a million frames a second) to 3600 (a frame an hour)"),
                "{time}: {e}"
            );
            // The time is shown as short as it was written.
            let written = time.trim_start_matches("Frame Time: ");
            assert!(e.to_string().contains(&format!("frame time {written};")) || written == "0", "{e}");
        }
    }

    #[test]
    fn a_hierarchy_without_channels_reads_no_frames_and_announces_none() {
        let still =
            "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 0\n End Site\n {\n  OFFSET 0 1 0\n }\n}\nMOTION\n";
        let e = open(&format!("{still}Frames: 2\nFrame Time: 0.02\n\n\n")).unwrap_err();
        assert_eq!(e.line, 12, "{e}");
        assert!(e.to_string().ends_with("'Frames: 2' announced, but the hierarchy declares no channels, so a frame holds no value; expected a joint with CHANNELS of at least one"), "{e}");
        assert!(open(&format!("{still}Frames: 0\nFrame Time: 0.02\n")).is_ok());
    }

    #[test]
    fn frame_lines_must_match_the_announced_count() {
        // More rows than announced: an error at the first extra row, not rows dropped.
        let e = open(&SMALL.replace("Frames: 2", "Frames: 1")).unwrap_err();
        assert_eq!(e.line, 20);
        assert!(e.to_string().contains("a frame line after the 1 frame(s) that 'Frames:' announces"), "{e}");
        // Frames: 0 with no row reads as zero frames (the caller sees an empty motion).
        let none = SMALL.split("0.02\n").next().unwrap().replace("Frames: 2", "Frames: 0") + "0.02\n";
        let m = open(&none).unwrap();
        assert_eq!((m.frames.len(), m.skeleton.len()), (0, 2));
        let e = open(&SMALL.replace("Frames: 2", "Frames: 0")).unwrap_err();
        assert_eq!(e.line, 19);
        // Blank lines after the frames are fine.
        assert_eq!(open(&format!("{SMALL}\n  \n\r\n")).unwrap().frames.len(), 2);
    }

    #[test]
    fn long_lines_are_refused_before_they_are_read_whole() {
        let huge = format!("HIERARCHY\nROOT {}", "J".repeat(2 << 20));
        let e = open(&huge).unwrap_err();
        assert!(matches!(e.kind, ReadErrorKind::TooLarge(_)), "{e}");
        assert_eq!(e.line, 2);
        let mut frames = SMALL.to_owned();
        frames.push_str(&"0 ".repeat(1 << 20));
        let e = open(&frames.replace("Frames: 2", "Frames: 3")).unwrap_err();
        assert!(matches!(e.kind, ReadErrorKind::TooLarge(_)), "{e}");
        assert_eq!(e.line, 21);
    }
}
