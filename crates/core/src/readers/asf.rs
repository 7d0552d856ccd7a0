//! Acclaim skeleton (ASF) and motion (AMC) files, as in the CMU Graphics Lab database.
//!
//! An ASF describes bones: each has a `direction` (unit vector, world axes at rest) and a
//! `length`, an `axis` (Euler angles and their order: the rotation `C` from the world axes to
//! the bone's own axes), the `dof` channels an AMC file gives values for (`rx ry rz`, maybe
//! `tx ty tz` and `l`, in value order) and hand-made `limits` per channel. `:root` gives the
//! root's channel `order`, its pre-set `position` and `orientation` (Euler angles in the
//! `axis` order). An AMC file gives, per frame, a frame number line and one line per bone:
//! its name and one value per channel. Frame numbers count up by one from the first.
//!
//! **Bones to joints.** An ASF bone is the segment from its joint to its tip, and its AMC
//! rotation turns that segment about the joint. Each bone therefore becomes one [`Joint`] at the
//! bone's *start* (the parent bone's tip); joint 0 is `root`. A joint's offset is its parent
//! bone's `direction · length` (zero for the children of the root, which start at the root);
//! a leaf bone keeps its own segment as [`Joint::end_site`], so every bone with a length has a
//! twist axis along itself. [`Joint::dof`] counts the bone's rotational channels (CMU: 3 for the
//! hips, spine, neck, head and shoulders; 2 for ankles, clavicles, hands and thumbs; 1 for
//! knees, toes, elbows, wrists and fingers; 0 for the hip joints). Joints are ordered depth
//! first in `:hierarchy` order, parents before children.
//!
//! **Rotations.** The rest pose has every bone along its `direction`, so rest frames are world
//! aligned and a local rotation is expressed in world axes. Euler angles, both in `axis` and in
//! `dof`/`order`, turn about fixed axes in the order listed: `rx ry rz` means `Rz·Ry·Rx` (x
//! first; the CMU database's reading of `order` and the CMU ASF/AMC viewer's). A bone's AMC
//! values give `M` about the bone's axes, and its local rotation is `C · M · C⁻¹`
//! (the Acclaim `L = C⁻¹·M·C` in row vectors). The root's rotation is `O · M`, with `O` the
//! pre-set orientation, and its position is the pre-set position plus the AMC translation.
//!
//! **Units.** The `:units` multipliers relate file numbers to local units as the specification's
//! example has it (`length 2.54`: data in cm, local units inches), so lengths and translations
//! are divided by `length` (CMU's `length 0.45` gives inches: its documented conversion to
//! metres is `(1/0.45) · 2.54/100`) and body masses by `mass`. ASF angles (`axis`,
//! `orientation`, `limits`) are in the `angle` unit (degrees unless `angle rad`); AMC values are
//! degrees or radians as its `:DEGREES`/`:RADIANS` line says, else the ASF's unit. Inside the
//! library angles are radians.
//!
//! **Which ASF.** An AMC does not name its skeleton: [`find_asf`] looks for the same stem
//! (`walk.amc` → `walk.asf`), then the stem without trailing digits and `_`/`-`
//! (`131_01.amc` → `131.asf`, `charleston2.amc` → `charleston.asf`), then the only `.asf` in
//! the folder. [`AmcReader::new`] takes a skeleton explicitly.
//!
//! Non-root translation channels (`tx ty tz`, `l`) are read into [`AmcReader::channel_values`]
//! but do not move the skeleton, whose offsets are fixed (as BVH position channels of non-root
//! joints). AMC files give no frame rate: CMU captured at 120 Hz, which [`AmcReader::frame_rate`]
//! reports.

use super::input::{self, MAX_JOINTS, MAX_ROTATION_RAD, echo};
use super::number::parse_f32;
use super::{Frame, ReadError};
use crate::echo::{shown, shown_path};
use crate::skeleton::{Joint, Skeleton};
use crate::swing_twist::unit_direction;
use glam::{EulerRot, Quat, Vec3};
use std::cell::Cell;
use std::collections::HashMap;
use std::io::BufRead;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// Frames per second of CMU's ASF/AMC captures; AMC files do not store a rate.
pub const AMC_FRAME_RATE: f32 = 120.0;

/// The largest ASF file read: 4 MiB. A CMU skeleton is about 10 KB, and a skeleton at the
/// joint cap ([`MAX_JOINTS`]) with every field and limit under 300 KB; the file is read whole,
/// so the cap bounds what it holds.
pub const MAX_ASF_BYTES: usize = 4 << 20;

/// One channel (degree of freedom) of an ASF bone or of the root.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum AsfChannel {
    /// Rotation about the bone's x axis.
    Rx,
    /// Rotation about the bone's y axis.
    Ry,
    /// Rotation about the bone's z axis.
    Rz,
    /// Translation along x.
    Tx,
    /// Translation along y.
    Ty,
    /// Translation along z.
    Tz,
    /// Translation along the bone (`l`).
    L,
}

impl AsfChannel {
    /// The channel named `token` (`rx`, `TX`, `l`, …; any case).
    #[must_use]
    pub fn from_name(token: &str) -> Option<Self> {
        Some(match token.to_ascii_lowercase().as_str() {
            "rx" => Self::Rx,
            "ry" => Self::Ry,
            "rz" => Self::Rz,
            "tx" => Self::Tx,
            "ty" => Self::Ty,
            "tz" => Self::Tz,
            "l" => Self::L,
            _ => return None,
        })
    }

    /// The ASF name, lower case.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Rx => "rx",
            Self::Ry => "ry",
            Self::Rz => "rz",
            Self::Tx => "tx",
            Self::Ty => "ty",
            Self::Tz => "tz",
            Self::L => "l",
        }
    }

    /// The axis a rotation channel turns about (`None` for translations).
    #[must_use]
    pub fn rotation_axis(self) -> Option<Vec3> {
        match self {
            Self::Rx => Some(Vec3::X),
            Self::Ry => Some(Vec3::Y),
            Self::Rz => Some(Vec3::Z),
            _ => None,
        }
    }
}

/// The angle unit of ASF or AMC numbers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AngleUnit {
    /// Degrees (`angle deg`, `:DEGREES`).
    Degrees,
    /// Radians (`angle rad`, `:RADIANS`).
    Radians,
}

impl AngleUnit {
    fn to_radians(self, v: f32) -> f32 {
        match self {
            Self::Degrees => v.to_radians(),
            Self::Radians => v,
        }
    }
}

/// The ASF `:units` block.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AsfUnits {
    /// File masses per local mass unit: `bodymass` is divided by it.
    pub mass: f32,
    /// File lengths per local length unit: lengths and translations are divided by it (CMU: 0.45,
    /// so local units are inches).
    pub length: f32,
    /// The unit of the ASF's angles, and of AMC values without `:DEGREES`/`:RADIANS`.
    pub angle: AngleUnit,
}

impl Default for AsfUnits {
    fn default() -> Self {
        Self { mass: 1.0, length: 1.0, angle: AngleUnit::Degrees }
    }
}

/// The ASF's hand-made range for one channel of one joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AsfLimit {
    /// The channel limited.
    pub channel: AsfChannel,
    /// Smallest allowed value: radians for rotations, local length units for translations;
    /// `-inf` for an open end.
    pub min: f32,
    /// Largest allowed value, in the unit of `min`; `inf` for an open end.
    pub max: f32,
}

impl AsfLimit {
    /// Whether `value` (in the unit of the limits) lies in `[min, max]`.
    #[must_use]
    pub fn contains(&self, value: f32) -> bool {
        self.min <= value && value <= self.max
    }
}

/// A channel value of a frame outside its ASF limit (see [`AsfSkeleton::limit_violations`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AsfLimitViolation {
    /// The joint (index into the skeleton).
    pub joint: usize,
    /// The limit broken (its channel says which value).
    pub limit: AsfLimit,
    /// The value, in the limit's unit.
    pub value: f32,
}

/// What the ASF says about one joint beyond its [`Joint`].
#[derive(Clone, Debug, PartialEq)]
pub struct AsfJoint {
    /// Channels in AMC value order (the root's from `order`).
    pub channels: Vec<AsfChannel>,
    /// One limit per channel, in the same order; empty when the ASF gives none.
    pub limits: Vec<AsfLimit>,
    /// `C`: the column-vector rotation from world axes to the bone's axes (`axis`; for the root,
    /// `orientation`).
    pub axis: Quat,
    /// `bodymass` in local mass units, if given.
    pub body_mass: Option<f32>,
    /// `cofmass` (centre of mass along the bone) in local length units, if given.
    pub centre_of_mass: Option<f32>,
}

impl AsfJoint {
    /// The order of the joint's rotation channels as glam's extrinsic Euler order (the AMC
    /// applies them in channel order about fixed axes: `Rx Ry Rz` is `XYZEx`), `None` unless
    /// it has exactly three, each about a different axis.
    #[must_use]
    pub fn euler_order(&self) -> Option<EulerRot> {
        let mut axes = self.channels.iter().filter(|c| c.rotation_axis().is_some());
        let order = match [axes.next(), axes.next(), axes.next(), axes.next()] {
            [Some(a), Some(b), Some(c), None] => [*a, *b, *c],
            _ => return None,
        };
        Some(match order {
            [AsfChannel::Rx, AsfChannel::Ry, AsfChannel::Rz] => EulerRot::XYZEx,
            [AsfChannel::Rx, AsfChannel::Rz, AsfChannel::Ry] => EulerRot::XZYEx,
            [AsfChannel::Ry, AsfChannel::Rx, AsfChannel::Rz] => EulerRot::YXZEx,
            [AsfChannel::Ry, AsfChannel::Rz, AsfChannel::Rx] => EulerRot::YZXEx,
            [AsfChannel::Rz, AsfChannel::Rx, AsfChannel::Ry] => EulerRot::ZXYEx,
            [AsfChannel::Rz, AsfChannel::Ry, AsfChannel::Rx] => EulerRot::ZYXEx,
            _ => return None,
        })
    }
}

/// A parsed ASF: the [`Skeleton`] in the project's conventions plus the ASF's channels, axes
/// and limits per joint (see the module documentation for the mapping).
#[derive(Clone, Debug, PartialEq)]
pub struct AsfSkeleton {
    path: PathBuf,
    name: String,
    units: AsfUnits,
    skeleton: Skeleton,
    joints: Vec<AsfJoint>,
    channel_start: Vec<usize>,
    root_position: Vec3,
}

impl AsfSkeleton {
    /// Reads the ASF file at `path`: a regular file of at most [`MAX_ASF_BYTES`], lines of at
    /// most [`MAX_LINE_BYTES`](super::MAX_LINE_BYTES).
    ///
    /// # Errors
    /// [`ReadError`] with the I/O error, [`ReadErrorKind::NotRegular`](super::ReadErrorKind::NotRegular)
    /// for a named pipe or a device, [`ReadErrorKind::TooLarge`](super::ReadErrorKind::TooLarge)
    /// past a cap, or naming the line and what was expected.
    pub fn from_file(path: &Path) -> Result<Self, ReadError> {
        let meta = std::fs::metadata(path).map_err(|e| ReadError::io(path, 0, e))?;
        if let Some(kind) = super::FileKind::of_special(&meta.file_type()) {
            return Err(ReadError { path: path.to_owned(), line: 0, kind: super::ReadErrorKind::NotRegular(kind) });
        }
        let file = std::fs::File::open(path).map_err(|e| ReadError::io(path, 0, e))?;
        let mut input = std::io::BufReader::new(file);
        super::skip_bom(path, &mut input)?;
        let (mut text, mut line, mut no) = (Vec::new(), Vec::new(), 0);
        loop {
            match input::read_line(&mut input, &mut line) {
                Ok(0) => break,
                Ok(n) => {
                    no += 1;
                    if text.len() + n > MAX_ASF_BYTES {
                        return Err(ReadError::too_large(
                            path,
                            no,
                            format!(
                                "more than {MAX_ASF_BYTES} bytes; expected an ASF skeleton, a few tens of kilobytes"
                            ),
                        ));
                    }
                    text.extend_from_slice(&line);
                }
                Err(e) => return Err(ReadError::line(path, no + 1, e)),
            }
        }
        Self::from_text(path, &String::from_utf8_lossy(&text))
    }

    /// Parses ASF `text`; `path` names it in errors.
    ///
    /// # Errors
    /// [`ReadError`] naming the line and what was expected: an unknown keyword or bone field, a
    /// missing `:root` or `:hierarchy`, a bone of unknown name in `:hierarchy`, a bone outside
    /// it, a limit count other than two per channel, a number that is not one.
    pub fn from_text(path: &Path, text: &str) -> Result<Self, ReadError> {
        AsfParser::new(path, text).parse()
    }

    /// The file the skeleton came from.
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The skeleton's `:name`.
    #[must_use]
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The `:units` block (defaults when absent).
    #[must_use]
    pub fn units(&self) -> AsfUnits {
        self.units
    }

    /// The skeleton: joint 0 is `root`, then one joint per bone (module documentation).
    #[must_use]
    pub fn skeleton(&self) -> &Skeleton {
        &self.skeleton
    }

    /// Channels, axes and limits of each joint, indexed like [`Self::skeleton`].
    #[must_use]
    pub fn joints(&self) -> &[AsfJoint] {
        &self.joints
    }

    /// The root's pre-set `position`, in local length units.
    #[must_use]
    pub fn root_position(&self) -> Vec3 {
        self.root_position
    }

    /// Where joint `j`'s values lie in a frame's [`AmcReader::channel_values`].
    ///
    /// # Panics
    /// If `j` is not a joint index.
    #[must_use]
    pub fn channel_range(&self, j: usize) -> Range<usize> {
        self.channel_start[j]..self.channel_start[j + 1]
    }

    /// The ASF limit of `channel` of the joint called `joint`, if the ASF gives one.
    #[must_use]
    pub fn limit(&self, joint: &str, channel: AsfChannel) -> Option<AsfLimit> {
        let j = self.skeleton.index_of(joint)?;
        self.joints[j].limits.iter().find(|l| l.channel == channel).copied()
    }

    /// Every ASF limit, with its joint's name, in joint then channel order.
    pub fn limits(&self) -> impl Iterator<Item = (&str, AsfLimit)> + '_ {
        self.skeleton
            .joints()
            .iter()
            .zip(&self.joints)
            .flat_map(|(j, a)| a.limits.iter().map(move |l| (j.name.as_str(), *l)))
    }

    /// The values of a frame (laid out as [`AmcReader::channel_values`]) outside their ASF
    /// limits. Values are compared as stored: radians and local length units.
    #[must_use]
    pub fn limit_violations(&self, values: &[f32]) -> Vec<AsfLimitViolation> {
        let mut out = Vec::new();
        for (j, a) in self.joints.iter().enumerate() {
            let Some(v) = values.get(self.channel_range(j)) else { continue };
            for (limit, &value) in a.limits.iter().zip(v) {
                if !limit.contains(value) {
                    out.push(AsfLimitViolation { joint: j, limit: *limit, value });
                }
            }
        }
        out
    }

    /// Joint `j`'s local rotation (column vector, relative to its parent, world-aligned rest
    /// frames) from its channel `values` (radians for rotations; one per channel, in order):
    /// `C · M · C⁻¹` for a bone, `O · M` for the root, `M` composed about fixed axes in channel
    /// order.
    ///
    /// # Panics
    /// If `j` is not a joint index.
    #[must_use]
    pub fn local_rotation(&self, j: usize, values: &[f32]) -> Quat {
        let a = &self.joints[j];
        let m = fixed_axes(a.channels.iter().zip(values).filter_map(|(c, &v)| Some((c.rotation_axis()?, v))));
        if j == 0 { a.axis * m } else { a.axis * m * a.axis.inverse() }
    }

    /// The inverse of [`Self::local_rotation`] for a joint with three rotation channels: the
    /// angles (radians, in channel order) whose rotation is `local`, with the middle angle in
    /// `[-π/2, π/2]`. `None` for a joint with fewer or more rotation channels.
    ///
    /// # Panics
    /// If `j` is not a joint index.
    #[must_use]
    pub fn rotation_to_angles(&self, j: usize, local: Quat) -> Option<[f32; 3]> {
        let a = &self.joints[j];
        let order = a.euler_order()?;
        let m = if j == 0 { a.axis.inverse() * local } else { a.axis.inverse() * local * a.axis };
        let (x, y, z) = m.to_euler(order);
        Some([x, y, z])
    }
}

/// Rotations about fixed axes applied in the order given: `[(x, a), (z, b)]` is `Rz(b)·Rx(a)`.
fn fixed_axes(rotations: impl Iterator<Item = (Vec3, f32)>) -> Quat {
    rotations.fold(Quat::IDENTITY, |m, (axis, angle)| Quat::from_axis_angle(axis, angle) * m)
}

/// `text` quoted for an error message, as every reader quotes input ([`echo`]).
fn quote(text: &str) -> String {
    echo(text.as_bytes())
}

/// The ASF for the AMC at `amc` (or `amc.gz`): the same stem; else the stem without trailing
/// digits and a `_` or `-` before them; else the only `.asf` in the folder.
///
/// # Errors
/// [`ReadError`] naming the AMC and the names tried when none is found (or the folder holds
/// several `.asf` files and neither name matches). Its message says what the user of a tool
/// can do (put the ASF beside the AMC under one of those names); a program that knows the
/// skeleton can pass it instead, with [`AmcReader::new`] and [`AsfSkeleton::from_file`].
pub fn find_asf(amc: &Path) -> Result<PathBuf, ReadError> {
    let dir = amc.parent().map_or_else(|| PathBuf::from("."), Path::to_owned);
    let dir = if dir.as_os_str().is_empty() { PathBuf::from(".") } else { dir };
    // A gzipped motion, `walk_1.amc.gz`, has the skeleton of `walk_1.amc`.
    let name = amc.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let stem =
        Path::new(super::strip_gz(&name)).file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let base = stem.trim_end_matches(|c: char| c.is_ascii_digit()).trim_end_matches(['_', '-']);
    let mut tried = vec![format!("{stem}.asf")];
    if !base.is_empty() && base != stem {
        tried.push(format!("{base}.asf"));
    }
    let entries = std::fs::read_dir(&dir).map_err(|e| ReadError::io(&dir, 0, e))?;
    let mut asfs = Vec::new();
    for entry in entries {
        let p = entry.map_err(|e| ReadError::io(&dir, 0, e))?.path();
        if p.is_file() && p.extension().is_some_and(|e| e.eq_ignore_ascii_case("asf")) {
            asfs.push(p);
        }
    }
    asfs.sort();
    for name in &tried {
        if let Some(p) =
            asfs.iter().find(|p| p.file_name().is_some_and(|n| n.to_string_lossy().eq_ignore_ascii_case(name)))
        {
            return Ok(p.clone());
        }
    }
    if let [only] = asfs.as_slice() {
        return Ok(only.clone());
    }
    Err(ReadError::syntax(
        amc,
        0,
        format!(
            "cannot find the ASF skeleton of this AMC: no {names} in {}, and the folder holds {} .asf files, not one; put the AMC's .asf beside it, named {names}",
            shown_path(&dir),
            asfs.len(),
            names = shown(&tried.join(" or ")),
        ),
    ))
}

/// One ASF line split into tokens (`#` starts a comment; commas and parentheses are blanks).
struct Line<'a> {
    no: usize,
    tokens: Vec<&'a str>,
}

/// The `:root` section as written.
struct RawRoot {
    channels: Vec<AsfChannel>,
    axis: [Vec3; 3],
    position: [f32; 3],
    /// The line of `position` (the section's header line without one).
    position_line: usize,
    orientation: [f32; 3],
}

/// One `:hierarchy` line: its number, the parent and the children.
type HierarchyLine<'a> = (usize, &'a str, Vec<&'a str>);

/// A bone as written, before units and the hierarchy are applied.
struct RawBone<'a> {
    name: &'a str,
    line: usize,
    direction: Vec3,
    length: f32,
    axis: Option<([f32; 3], [Vec3; 3])>,
    channels: Vec<AsfChannel>,
    limits: Vec<(f32, f32)>,
    body_mass: Option<f32>,
    centre_of_mass: Option<f32>,
}

struct AsfParser<'a> {
    path: &'a Path,
    lines: Vec<Line<'a>>,
    /// The next line to read.
    i: Cell<usize>,
}

/// The keywords of an ASF, for the unknown-keyword error.
const ASF_KEYWORDS: &str = ":version, :name, :units, :documentation, :root, :bonedata, :hierarchy";

impl<'a> AsfParser<'a> {
    fn new(path: &'a Path, text: &'a str) -> Self {
        let lines = text
            .lines()
            .enumerate()
            .filter_map(|(i, l)| {
                let l = l.split('#').next().unwrap_or("");
                let tokens: Vec<&str> = l
                    .split(|c: char| c.is_whitespace() || matches!(c, ',' | '(' | ')'))
                    .filter(|t| !t.is_empty())
                    .collect();
                (!tokens.is_empty()).then_some(Line { no: i + 1, tokens })
            })
            .collect();
        Self { path, lines, i: Cell::new(0) }
    }

    fn err(&self, line: usize, msg: impl Into<String>) -> ReadError {
        ReadError::syntax(self.path, line, msg)
    }

    /// The line number of the last line, for errors at the end of the file.
    fn last_line(&self) -> usize {
        self.lines.last().map_or(0, |l| l.no)
    }

    fn number(&self, line: usize, token: &str, what: &str) -> Result<f32, ReadError> {
        parse_f32(token.as_bytes())
            .ok_or_else(|| self.err(line, format!("{} is not a number; expected {what}", quote(token))))
    }

    /// A limit end: a number, `inf` or `-inf`.
    fn limit_number(token: &str) -> Option<f32> {
        match token.to_ascii_lowercase().as_str() {
            "inf" | "+inf" => Some(f32::INFINITY),
            "-inf" => Some(f32::NEG_INFINITY),
            _ => parse_f32(token.as_bytes()),
        }
    }

    /// Appends the limit values of `tokens` (on `line`) to `values`, with their line.
    fn limit_values(&self, line: &Line<'_>, tokens: &[&str], values: &mut Vec<(f32, usize)>) -> Result<(), ReadError> {
        for t in tokens {
            let v = Self::limit_number(t).ok_or_else(|| {
                self.err(line.no, format!("{} is not a number; expected a limit (a number, inf or -inf)", quote(t)))
            })?;
            values.push((v, line.no));
        }
        Ok(())
    }

    /// Exactly `N` numbers after the field name on line `l`.
    fn numbers<const N: usize>(&self, l: &Line<'_>, what: &str) -> Result<[f32; N], ReadError> {
        let args = &l.tokens[1..];
        if args.len() < N {
            return Err(
                self.err(l.no, format!("{} has {} values; expected {N} ({what})", quote(l.tokens[0]), args.len()))
            );
        }
        if args.len() > N {
            return Err(self.err(l.no, format!("unexpected {} after {what}", quote(args[N]))));
        }
        let mut out = [0.0; N];
        for (o, t) in out.iter_mut().zip(args) {
            *o = self.number(l.no, t, what)?;
        }
        Ok(out)
    }

    /// An Euler order token (`XYZ`, `zyx`, …) as the three axes in application order.
    fn order(&self, line: usize, token: &str) -> Result<[Vec3; 3], ReadError> {
        let axes: Vec<Vec3> = token
            .chars()
            .filter_map(|c| match c.to_ascii_lowercase() {
                'x' => Some(Vec3::X),
                'y' => Some(Vec3::Y),
                'z' => Some(Vec3::Z),
                _ => None,
            })
            .collect();
        match axes.as_slice() {
            &[a, b, c] if token.len() == 3 && a != b && b != c && a != c => Ok([a, b, c]),
            _ => Err(self.err(line, format!("axis order {}; expected a permutation of XYZ", quote(token)))),
        }
    }

    fn current(&self) -> Option<&Line<'a>> {
        self.lines.get(self.i.get())
    }

    /// The current line unless it starts a section (or the file has ended).
    fn field_line(&self) -> Option<&Line<'a>> {
        self.current().filter(|l| !l.tokens[0].starts_with(':'))
    }

    fn step(&self) {
        self.i.set(self.i.get() + 1);
    }

    fn parse(self) -> Result<AsfSkeleton, ReadError> {
        let mut name = String::new();
        let mut units: Option<AsfUnits> = None;
        let mut root: Option<RawRoot> = None;
        let mut bones: Option<Vec<RawBone<'a>>> = None;
        let mut hierarchy: Option<Vec<HierarchyLine<'a>>> = None;
        while let Some(l) = self.current() {
            let (no, keyword) = (l.no, l.tokens[0]);
            if !keyword.starts_with(':') {
                return Err(self.err(no, format!("found {}; expected a keyword ({ASF_KEYWORDS})", quote(keyword))));
            }
            let lower = keyword.to_ascii_lowercase();
            let seen = match lower.as_str() {
                ":units" => units.is_some(),
                ":root" => root.is_some(),
                ":bonedata" => bones.is_some(),
                ":hierarchy" => hierarchy.is_some(),
                _ => false,
            };
            if seen {
                return Err(self.err(no, format!("a second '{keyword}' section")));
            }
            let rest = l.tokens[1..].join(" ");
            let known = matches!(lower.as_str(), ":units" | ":root" | ":bonedata" | ":hierarchy");
            if known && !rest.is_empty() {
                return Err(self.err(no, format!("unexpected {} after '{keyword}'", quote(&rest))));
            }
            self.step();
            match lower.as_str() {
                ":version" => {}
                ":name" => name = rest,
                ":documentation" => {
                    while self.field_line().is_some() {
                        self.step();
                    }
                }
                ":units" => units = Some(self.units()?),
                ":root" => root = Some(self.root(no)?),
                ":bonedata" => bones = Some(self.bonedata()?),
                ":hierarchy" => hierarchy = Some(self.hierarchy(no)?),
                _ => {
                    return Err(
                        self.err(no, format!("unknown keyword {}; expected one of {ASF_KEYWORDS}", quote(keyword)))
                    );
                }
            }
        }
        let end = self.last_line();
        let Some(root) = root else {
            return Err(ReadError::truncated(
                self.path,
                end,
                "no ':root' section; expected one before the end of the file",
            ));
        };
        let Some(hierarchy) = hierarchy else {
            return Err(ReadError::truncated(
                self.path,
                end,
                "no ':hierarchy' section; expected one before the end of the file",
            ));
        };
        self.build(name, units.unwrap_or_default(), root, bones.unwrap_or_default(), &hierarchy)
    }

    fn units(&self) -> Result<AsfUnits, ReadError> {
        let mut units = AsfUnits::default();
        while let Some(l) = self.field_line() {
            match l.tokens[0].to_ascii_lowercase().as_str() {
                "mass" => units.mass = self.numbers::<1>(l, "the mass multiplier")?[0],
                "length" => units.length = self.numbers::<1>(l, "the length multiplier")?[0],
                "angle" => {
                    units.angle = match (l.tokens.get(1).map(|t| t.to_ascii_lowercase()).as_deref(), l.tokens.len()) {
                        (Some("deg" | "degree" | "degrees"), 2) => AngleUnit::Degrees,
                        (Some("rad" | "radian" | "radians"), 2) => AngleUnit::Radians,
                        _ => return Err(self.err(l.no, "expected 'angle deg' or 'angle rad'")),
                    }
                }
                other => {
                    return Err(
                        self.err(l.no, format!("unknown unit {}; expected mass, length or angle", quote(other)))
                    );
                }
            }
            if !(units.mass > 0.0 && units.length > 0.0) {
                return Err(self.err(l.no, "a unit multiplier must be positive"));
            }
            // Lengths are divided by the multiplier: its reciprocal must be a number.
            if !(1.0 / units.length).is_finite() {
                return Err(self.err(
                    l.no,
                    format!(
                        "the length multiplier {:e} is too small to divide by; expected more than {:e}",
                        units.length,
                        1.0 / f32::MAX
                    ),
                ));
            }
            self.step();
        }
        Ok(units)
    }

    fn root(&self, header: usize) -> Result<RawRoot, ReadError> {
        let (mut order, mut axis, mut position, mut orientation) = (None, None, None, None);
        let mut position_line = header;
        while let Some(l) = self.field_line() {
            match l.tokens[0].to_ascii_lowercase().as_str() {
                "order" => {
                    let mut channels = Vec::new();
                    for t in &l.tokens[1..] {
                        let c = AsfChannel::from_name(t).filter(|c| *c != AsfChannel::L).ok_or_else(|| {
                            self.err(l.no, format!("root channel {}; expected TX, TY, TZ, RX, RY or RZ", quote(t)))
                        })?;
                        if channels.contains(&c) {
                            return Err(self.err(l.no, format!("root channel {} listed twice", quote(t))));
                        }
                        channels.push(c);
                    }
                    order = Some(channels);
                }
                "axis" => match l.tokens.as_slice() {
                    [_, t] => axis = Some(self.order(l.no, t)?),
                    _ => return Err(self.err(l.no, "expected 'axis' and one order token such as XYZ")),
                },
                "position" => {
                    position = Some(self.numbers::<3>(l, "the root position x y z")?);
                    position_line = l.no;
                }
                "orientation" => orientation = Some(self.numbers::<3>(l, "the root orientation x y z")?),
                other => {
                    return Err(self.err(
                        l.no,
                        format!("unknown root field {}; expected order, axis, position or orientation", quote(other)),
                    ));
                }
            }
            self.step();
        }
        let order = order
            .ok_or_else(|| self.err(header, "':root' has no 'order' line; expected e.g. 'order TX TY TZ RX RY RZ'"))?;
        Ok(RawRoot {
            channels: order,
            axis: axis.unwrap_or([Vec3::X, Vec3::Y, Vec3::Z]),
            position: position.unwrap_or_default(),
            position_line,
            orientation: orientation.unwrap_or_default(),
        })
    }

    fn bonedata(&self) -> Result<Vec<RawBone<'a>>, ReadError> {
        let mut bones: Vec<RawBone<'a>> = Vec::new();
        while let Some(l) = self.field_line() {
            if !(l.tokens[0].eq_ignore_ascii_case("begin") && l.tokens.len() == 1) {
                return Err(self.err(l.no, format!("found {}; expected 'begin' of a bone", quote(l.tokens[0]))));
            }
            let begin = l.no;
            // The root is a joint too.
            if bones.len() + 1 == MAX_JOINTS {
                return Err(ReadError::too_large(
                    self.path,
                    begin,
                    format!(
                        "more than {MAX_JOINTS} joints; expected at most {} bones besides the root",
                        MAX_JOINTS - 1
                    ),
                ));
            }
            self.step();
            let bone = self.bone(begin)?;
            if bone.name.eq_ignore_ascii_case("root") || bones.iter().any(|b| b.name == bone.name) {
                return Err(self.err(bone.line, format!("bone name {} is already taken", quote(bone.name))));
            }
            if let Some(why) = super::input::joint_name_problem(bone.name) {
                return Err(self.err(bone.line, why));
            }
            bones.push(bone);
        }
        Ok(bones)
    }

    fn bone(&self, begin: usize) -> Result<RawBone<'a>, ReadError> {
        let (mut name, mut direction, mut length) = (None, None, None);
        let mut bone = RawBone {
            name: "",
            line: begin,
            direction: Vec3::ZERO,
            length: 0.0,
            axis: None,
            channels: Vec::new(),
            limits: Vec::new(),
            body_mass: None,
            centre_of_mass: None,
        };
        let mut dof_seen = false;
        loop {
            let Some(l) = self.current() else {
                return Err(ReadError::truncated(
                    self.path,
                    self.last_line(),
                    format!("the bone begun on line {begin} has no 'end'"),
                ));
            };
            self.step();
            match l.tokens[0].to_ascii_lowercase().as_str() {
                "end" if l.tokens.len() == 1 => break,
                "id" => {
                    self.numbers::<1>(l, "the bone id")?;
                }
                "name" => match l.tokens.as_slice() {
                    [_, n] => (name, bone.line) = (Some(*n), l.no),
                    _ => return Err(self.err(l.no, "expected 'name' and one bone name")),
                },
                "direction" => direction = Some(Vec3::from_array(self.numbers::<3>(l, "the direction x y z")?)),
                "length" => length = Some(self.numbers::<1>(l, "the bone length")?[0]),
                "axis" => {
                    let (angles, order) = match l.tokens.as_slice() {
                        [_, a, b, c] => ([*a, *b, *c], "XYZ"),
                        [_, a, b, c, o] => ([*a, *b, *c], *o),
                        _ => return Err(self.err(l.no, "expected 'axis', three angles and an order such as XYZ")),
                    };
                    let mut v = [0.0; 3];
                    for (o, t) in v.iter_mut().zip(angles) {
                        *o = self.number(l.no, t, "an axis angle")?;
                    }
                    bone.axis = Some((v, self.order(l.no, order)?));
                }
                "dof" => {
                    for t in &l.tokens[1..] {
                        let c = AsfChannel::from_name(t).ok_or_else(|| {
                            self.err(l.no, format!("unknown dof {}; expected rx, ry, rz, tx, ty, tz or l", quote(t)))
                        })?;
                        if bone.channels.contains(&c) {
                            return Err(self.err(l.no, format!("dof {} listed twice", quote(t))));
                        }
                        bone.channels.push(c);
                    }
                    dof_seen = true;
                }
                "limits" => {
                    if !dof_seen {
                        return Err(self.err(l.no, "'limits' before 'dof'; expected the dof line first"));
                    }
                    let want = 2 * bone.channels.len();
                    let mut values: Vec<(f32, usize)> = Vec::new();
                    self.limit_values(l, &l.tokens[1..], &mut values)?;
                    // Further pairs follow on lines of their own.
                    while values.len() < want {
                        match self.current() {
                            Some(next) if Self::limit_number(next.tokens[0]).is_some() => {
                                self.limit_values(next, &next.tokens, &mut values)?;
                                self.step();
                            }
                            _ => break,
                        }
                    }
                    if values.len() != want {
                        let at = values.last().map_or(l.no, |v| v.1);
                        return Err(self.err(
                            at,
                            format!(
                                "found {} limit values; expected {want}, a (min max) pair for each of the {} dof",
                                values.len(),
                                bone.channels.len()
                            ),
                        ));
                    }
                    for pair in values.chunks_exact(2) {
                        if pair[0].0 > pair[1].0 {
                            return Err(self.err(
                                pair[1].1,
                                format!("limits ({} {}): the minimum exceeds the maximum", pair[0].0, pair[1].0),
                            ));
                        }
                        bone.limits.push((pair[0].0, pair[1].0));
                    }
                }
                "bodymass" => bone.body_mass = Some(self.numbers::<1>(l, "the body mass")?[0]),
                "cofmass" => bone.centre_of_mass = Some(self.numbers::<1>(l, "the centre of mass")?[0]),
                other => {
                    return Err(self.err(
                        l.no,
                        format!(
                            "unknown bone field {}; expected id, name, direction, length, axis, dof, limits, bodymass, cofmass or end",
                            quote(other)
                        ),
                    ));
                }
            }
        }
        let missing = |what: &str| self.err(begin, format!("the bone begun here has no '{what}'"));
        bone.name = name.ok_or_else(|| missing("name"))?;
        let direction = direction.ok_or_else(|| missing("direction"))?;
        bone.length = length.ok_or_else(|| missing("length"))?;
        if bone.axis.is_none() {
            return Err(missing("axis"));
        }
        if !(bone.length >= 0.0 && bone.length.is_finite()) {
            return Err(self.err(
                bone.line,
                format!("bone {} has length {}; expected a length ≥ 0", quote(bone.name), bone.length),
            ));
        }
        bone.direction = match unit_direction(direction) {
            Some(d) => d,
            None if bone.length == 0.0 => Vec3::ZERO,
            None => return Err(self.err(bone.line, format!("bone {} has a zero direction", quote(bone.name)))),
        };
        Ok(bone)
    }

    fn hierarchy(&self, header: usize) -> Result<Vec<HierarchyLine<'a>>, ReadError> {
        match self.current() {
            Some(l) if l.tokens.len() == 1 && l.tokens[0].eq_ignore_ascii_case("begin") => self.step(),
            Some(l) => {
                return Err(self.err(l.no, format!("found {}; expected 'begin' of ':hierarchy'", quote(l.tokens[0]))));
            }
            None => return Err(ReadError::truncated(self.path, header, "':hierarchy' has no 'begin'")),
        }
        let mut out = Vec::new();
        loop {
            let Some(l) = self.current() else {
                return Err(ReadError::truncated(self.path, self.last_line(), "':hierarchy' has no 'end'"));
            };
            self.step();
            if l.tokens.len() == 1 && l.tokens[0].eq_ignore_ascii_case("end") {
                return Ok(out);
            }
            if l.tokens[0].starts_with(':') {
                return Err(self.err(l.no, format!("found {}; expected 'end' of ':hierarchy'", quote(l.tokens[0]))));
            }
            out.push((l.no, l.tokens[0], l.tokens[1..].to_vec()));
        }
    }

    fn build(
        &self,
        name: String,
        units: AsfUnits,
        RawRoot { channels: root_channels, axis: root_axis, position, position_line, orientation }: RawRoot,
        bones: Vec<RawBone<'a>>,
        hierarchy: &[HierarchyLine<'a>],
    ) -> Result<AsfSkeleton, ReadError> {
        let index: HashMap<&str, usize> = bones.iter().enumerate().map(|(i, b)| (b.name, i + 1)).collect();
        // Node 0 is the root, node i ≥ 1 is bones[i - 1].
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); bones.len() + 1];
        let mut parent: Vec<Option<usize>> = vec![None; bones.len() + 1];
        let node = |n: &str, line: usize, role: &str| -> Result<usize, ReadError> {
            if n.eq_ignore_ascii_case("root") {
                return Ok(0);
            }
            index.get(n).copied().ok_or_else(|| {
                self.err(
                    line,
                    format!("unknown {role} {} in ':hierarchy'; expected 'root' or a bone of ':bonedata'", quote(n)),
                )
            })
        };
        for (line, p, cs) in hierarchy {
            let p = node(p, *line, "parent")?;
            for c in cs {
                let c_node = node(c, *line, "child")?;
                if c_node == 0 || parent[c_node].is_some() {
                    return Err(self.err(*line, format!("{} already has a parent (or is the root)", quote(c))));
                }
                parent[c_node] = Some(p);
                children[p].push(c_node);
            }
        }
        // Depth first from the root, children in the order listed.
        let mut order = Vec::with_capacity(bones.len() + 1);
        let mut stack = vec![0];
        while let Some(n) = stack.pop() {
            order.push(n);
            stack.extend(children[n].iter().rev().copied());
        }
        if order.len() != bones.len() + 1 {
            let lost = (1..=bones.len()).find(|n| !order.contains(n)).unwrap_or(1);
            let b = &bones[lost - 1];
            return Err(self.err(
                b.line,
                format!(
                    "bone {} is not connected to the root in ':hierarchy'; expected every bone below 'root'",
                    quote(b.name)
                ),
            ));
        }
        let mut joint_of = vec![0; bones.len() + 1];
        for (j, &n) in order.iter().enumerate() {
            joint_of[n] = j;
        }
        let to_local = 1.0 / units.length;
        // A small length multiplier scales finite numbers past f32: refuse rather than place the
        // skeleton at infinity.
        let root_position = Vec3::from_array(position) * to_local;
        if !root_position.is_finite() {
            return Err(self.err(
                position_line,
                format!(
                    "the root position {position:?} divided by the length multiplier {} is {root_position} in local units; expected a position within ±{:e}",
                    units.length,
                    f32::MAX
                ),
            ));
        }
        let angle = |v: [f32; 3]| v.map(|a| units.angle.to_radians(a));
        let euler = |v: [f32; 3], axes: [Vec3; 3]| fixed_axes(axes.into_iter().zip(angle(v)));
        let segment =
            |n: usize| if n == 0 { Vec3::ZERO } else { bones[n - 1].direction * bones[n - 1].length * to_local };
        // A finite direction and length can still overflow once multiplied and scaled.
        if let Some(b) = bones.iter().find(|b| !(b.direction * b.length * to_local).is_finite()) {
            return Err(self.err(
                b.line,
                format!(
                    "bone '{}': length {} along {} divided by the length multiplier {} overflows; expected a bone \
                     within ±{:e}",
                    b.name,
                    b.length,
                    b.direction,
                    units.length,
                    f32::MAX
                ),
            ));
        }
        let convert = |channels: &[AsfChannel], raw: &[(f32, f32)]| -> Vec<AsfLimit> {
            channels
                .iter()
                .zip(raw)
                .map(|(&channel, &(min, max))| {
                    let f = |v: f32| {
                        if channel.rotation_axis().is_some() { units.angle.to_radians(v) } else { v * to_local }
                    };
                    AsfLimit { channel, min: f(min), max: f(max) }
                })
                .collect()
        };
        let mut joints = Vec::with_capacity(order.len());
        let mut asf_joints = Vec::with_capacity(order.len());
        for &n in &order {
            let rotations = |c: &[AsfChannel]| c.iter().filter(|c| c.rotation_axis().is_some()).count() as u8;
            if n == 0 {
                joints.push(Joint {
                    name: "root".into(),
                    parent: None,
                    offset: Vec3::ZERO,
                    dof: rotations(&root_channels),
                    end_site: None,
                });
                asf_joints.push(AsfJoint {
                    channels: root_channels.clone(),
                    limits: Vec::new(),
                    axis: euler(orientation, root_axis),
                    body_mass: None,
                    centre_of_mass: None,
                });
                continue;
            }
            let b = &bones[n - 1];
            let p = parent[n].unwrap_or(0);
            let own = segment(n);
            joints.push(Joint {
                name: b.name.to_owned(),
                parent: Some(joint_of[p]),
                offset: segment(p),
                dof: rotations(&b.channels),
                end_site: (children[n].is_empty() && own != Vec3::ZERO).then_some(own),
            });
            let (axis_angles, axis_order) = b.axis.unwrap_or(([0.0; 3], [Vec3::X, Vec3::Y, Vec3::Z]));
            asf_joints.push(AsfJoint {
                channels: b.channels.clone(),
                limits: convert(&b.channels, &b.limits),
                axis: euler(axis_angles, axis_order),
                body_mass: b.body_mass.map(|m| m / units.mass),
                centre_of_mass: b.centre_of_mass.map(|c| c * to_local),
            });
        }
        let skeleton = Skeleton::new(joints).map_err(|e| self.err(0, e.to_string()))?;
        let mut channel_start = vec![0];
        for a in &asf_joints {
            channel_start.push(channel_start.last().copied().unwrap_or(0) + a.channels.len());
        }
        Ok(AsfSkeleton {
            path: self.path.to_owned(),
            name,
            units,
            skeleton,
            joints: asf_joints,
            channel_start,
            root_position,
        })
    }
}

/// Streaming reader of an AMC file for an [`AsfSkeleton`]: the header is read by
/// [`AmcReader::new`], frames on demand.
pub struct AmcReader<R> {
    path: PathBuf,
    input: R,
    asf: AsfSkeleton,
    by_name: HashMap<String, usize>,
    angle: AngleUnit,
    line: Vec<u8>,
    line_no: usize,
    /// The number of the next frame, whose header line has been read (`None` at the end).
    pending: Option<(u64, usize)>,
    frame_number: Option<u64>,
    values: Vec<f32>,
    seen: Vec<bool>,
}

impl<R: BufRead> AmcReader<R> {
    /// A reader of AMC `input` (named `path` in errors) for `asf`; reads the header up to the
    /// first frame number.
    ///
    /// # Errors
    /// [`ReadError`] for an unknown `:keyword` or bone data before the first frame number.
    pub fn new(path: &Path, input: R, asf: AsfSkeleton) -> Result<Self, ReadError> {
        let by_name = asf.skeleton.joints().iter().enumerate().map(|(j, joint)| (joint.name.clone(), j)).collect();
        let channels = asf.channel_start.last().copied().unwrap_or(0);
        let joints = asf.skeleton.len();
        let angle = asf.units.angle;
        let mut r = Self {
            path: path.to_owned(),
            input,
            asf,
            by_name,
            angle,
            line: Vec::new(),
            line_no: 0,
            pending: None,
            frame_number: None,
            values: vec![0.0; channels],
            seen: vec![false; joints],
        };
        while r.read_line()? {
            let text = String::from_utf8_lossy(r.line.trim_ascii());
            if text.is_empty() || text.starts_with('#') {
                continue;
            }
            if let Some(n) = frame_number(&text, &r.path, r.line_no)? {
                r.pending = Some((n, r.line_no));
                break;
            }
            match text.to_ascii_uppercase().as_str() {
                ":FULLY-SPECIFIED" => {}
                ":DEGREES" => r.angle = AngleUnit::Degrees,
                ":RADIANS" => r.angle = AngleUnit::Radians,
                _ if text.starts_with(':') => {
                    return Err(ReadError::syntax(
                        &r.path,
                        r.line_no,
                        format!(
                            "unknown AMC keyword {}; expected :FULLY-SPECIFIED, :DEGREES or :RADIANS",
                            quote(&text)
                        ),
                    ));
                }
                _ => {
                    return Err(ReadError::syntax(
                        &r.path,
                        r.line_no,
                        format!("found {}; expected a frame number before the bone lines", quote(&text)),
                    ));
                }
            }
        }
        Ok(r)
    }

    /// Reads one line of at most [`MAX_LINE_BYTES`](super::MAX_LINE_BYTES) into `self.line`;
    /// `false` at the end of the input.
    fn read_line(&mut self) -> Result<bool, ReadError> {
        let n = input::read_line(&mut self.input, &mut self.line)
            .map_err(|e| ReadError::line(&self.path, self.line_no + 1, e))?;
        if n > 0 {
            self.line_no += 1;
        }
        Ok(n > 0)
    }

    /// The skeleton the frames animate.
    #[must_use]
    pub fn skeleton(&self) -> &Skeleton {
        &self.asf.skeleton
    }

    /// The ASF the frames are read with.
    #[must_use]
    pub fn asf(&self) -> &AsfSkeleton {
        &self.asf
    }

    /// Frames per second: [`AMC_FRAME_RATE`] (AMC files do not store one).
    #[must_use]
    pub fn frame_rate(&self) -> f32 {
        AMC_FRAME_RATE
    }

    /// The number written before the last frame read, if any.
    #[must_use]
    pub fn frame_number(&self) -> Option<u64> {
        self.frame_number
    }

    /// The last frame's values, joint after joint ([`AsfSkeleton::channel_range`]) in channel
    /// order: radians for rotations, local length units for translations.
    #[must_use]
    pub fn channel_values(&self) -> &[f32] {
        &self.values
    }

    /// Reads the next frame into `frame`; `Ok(false)` at the end of the data.
    ///
    /// # Errors
    /// [`ReadError`] naming the line for an unknown or repeated bone, a wrong value count, a
    /// value that is not a number, an angle over [`MAX_ROTATION_RAD`], a bone missing from a
    /// frame, a frame number that is not the previous one plus one, or a file that ends inside
    /// a frame.
    pub fn next_frame(&mut self, frame: &mut Frame) -> Result<bool, ReadError> {
        let Some((number, header)) = self.pending.take() else { return Ok(false) };
        self.seen.fill(false);
        self.values.fill(0.0);
        let mut lines = 0usize;
        let mut root_line = header;
        while self.read_line()? {
            let trimmed = self.line.trim_ascii();
            if trimmed.is_empty() || trimmed.starts_with(b"#") {
                continue;
            }
            let mut fields = trimmed.split(|b| b.is_ascii_whitespace()).filter(|f| !f.is_empty());
            let name = fields.next().unwrap_or_default();
            let name = String::from_utf8_lossy(name);
            let alone = fields.clone().next().is_none();
            if alone && let Some(n) = frame_number(&name, &self.path, self.line_no)? {
                // A number out of sequence is a lost or repeated frame, not a pose.
                let next = number.checked_add(1);
                if next != Some(n) {
                    let expected =
                        next.map_or_else(|| "no frame after it".to_owned(), |next| format!("expected {next}"));
                    return Err(ReadError::syntax(
                        &self.path,
                        self.line_no,
                        format!(
                            "frame number {n} after frame {number} (line {header}); {expected}: AMC frames are numbered one after another"
                        ),
                    ));
                }
                self.pending = Some((n, self.line_no));
                break;
            }
            lines += 1;
            let Some(&j) = self.by_name.get(name.as_ref()) else {
                return Err(ReadError::syntax(
                    &self.path,
                    self.line_no,
                    format!(
                        "unknown bone {} in frame {number}; expected a bone of {}",
                        quote(&name),
                        shown_path(&self.asf.path)
                    ),
                ));
            };
            if std::mem::replace(&mut self.seen[j], true) {
                return Err(ReadError::syntax(
                    &self.path,
                    self.line_no,
                    format!("bone {} appears twice in frame {number}", quote(&name)),
                ));
            }
            if j == 0 {
                root_line = self.line_no;
            }
            let range = self.asf.channel_range(j);
            let want = range.len();
            let mut count = 0;
            for field in fields {
                let Some(v) = parse_f32(field) else {
                    return Err(ReadError::syntax(
                        &self.path,
                        self.line_no,
                        format!(
                            "value {} of {}: {} is not a number; expected a finite decimal number",
                            count + 1,
                            quote(&name),
                            echo(field)
                        ),
                    ));
                };
                if count < want {
                    let c = self.asf.joints[j].channels[count];
                    let rotation = c.rotation_axis().is_some();
                    let local = if rotation { self.angle.to_radians(v) } else { v / self.asf.units.length };
                    if rotation && local.abs() > MAX_ROTATION_RAD {
                        return Err(ReadError::syntax(
                            &self.path,
                            self.line_no,
                            format!(
                                "value {} of {}: {} is an angle of {local:.3e} rad; expected at most {MAX_ROTATION_RAD} rad ({:.0}°) in magnitude",
                                count + 1,
                                quote(&name),
                                echo(field),
                                MAX_ROTATION_RAD.to_degrees()
                            ),
                        ));
                    }
                    // A translation divided by a small length multiplier can pass f32's range.
                    if !local.is_finite() {
                        return Err(ReadError::syntax(
                            &self.path,
                            self.line_no,
                            format!(
                                "value {} of {}: {} divided by the length multiplier {} is {local} in local units; expected a translation within ±{:e}",
                                count + 1,
                                quote(&name),
                                echo(field),
                                self.asf.units.length,
                                f32::MAX
                            ),
                        ));
                    }
                    self.values[range.start + count] = local;
                }
                count += 1;
            }
            if count != want {
                let names: Vec<&str> = self.asf.joints[j].channels.iter().map(|c| c.name()).collect();
                return Err(ReadError::syntax(
                    &self.path,
                    self.line_no,
                    format!(
                        "bone {} has {count} values; expected {want} ({})",
                        quote(&name),
                        if names.is_empty() { "it has no dof".to_owned() } else { names.join(" ") }
                    ),
                ));
            }
        }
        let missing = (0..self.seen.len()).find(|&j| !self.seen[j] && !self.asf.channel_range(j).is_empty());
        if let Some(j) = missing {
            let bone = &self.asf.skeleton.joints()[j].name;
            return Err(match self.pending {
                None => ReadError::truncated(
                    &self.path,
                    self.line_no,
                    format!("the file ends in frame {number} (line {header}) before bone {}", quote(bone)),
                ),
                Some((_, next)) => ReadError::syntax(
                    &self.path,
                    next,
                    format!(
                        "frame {number} (line {header}) has {lines} bone lines but none for {}; expected one line per bone with dof",
                        quote(bone)
                    ),
                ),
            });
        }
        frame.rotations.clear();
        frame
            .rotations
            .extend((0..self.seen.len()).map(|j| self.asf.local_rotation(j, &self.values[self.asf.channel_range(j)])));
        let root = &self.asf.joints[0];
        let mut t = Vec3::ZERO;
        for (c, &v) in root.channels.iter().zip(&self.values[self.asf.channel_range(0)]) {
            match c {
                AsfChannel::Tx => t.x = v,
                AsfChannel::Ty => t.y = v,
                AsfChannel::Tz => t.z = v,
                _ => {}
            }
        }
        let position = self.asf.root_position + t;
        if !position.is_finite() {
            return Err(ReadError::syntax(
                &self.path,
                root_line,
                format!(
                    "the root translation {t} plus the ASF's root position {} is {position} in local units; expected a position within ±{:e}",
                    self.asf.root_position,
                    f32::MAX
                ),
            ));
        }
        frame.root_position = position;
        self.frame_number = Some(number);
        Ok(true)
    }
}

/// The frame number a line of `path` holds alone, if it is one (digits only).
///
/// # Errors
/// A number past `u64`, naming the line.
fn frame_number(text: &str, path: &Path, line: usize) -> Result<Option<u64>, ReadError> {
    let t = text.trim();
    if t.is_empty() || !t.bytes().all(|b| b.is_ascii_digit()) {
        return Ok(None);
    }
    let too_large = || format!("frame number {}; expected at most {}", echo(t.as_bytes()), u64::MAX);
    t.parse().map(Some).map_err(|_| ReadError::syntax(path, line, too_large()))
}

/// Whether the start of a file reads as AMC: after `#` comments, `:FULLY-SPECIFIED`,
/// `:DEGREES` or `:RADIANS`.
#[must_use]
pub(crate) fn looks_like_amc(head: &str) -> bool {
    head.lines().map(str::trim).find(|l| !l.is_empty() && !l.starts_with('#')).is_some_and(|l| {
        let l = l.to_ascii_uppercase();
        l.starts_with(":FULLY-SPECIFIED") || l.starts_with(":DEGREES") || l.starts_with(":RADIANS")
    })
}

/// An AMC reader over `input` for the motion at `path`, with the skeleton [`find_asf`] finds.
///
/// # Errors
/// [`ReadError`] if `path` names an ASF (a skeleton, not a motion), no ASF is found, or the ASF
/// or the AMC header is malformed.
pub(crate) fn open_amc<R: BufRead>(path: &Path, input: R) -> Result<AmcReader<R>, ReadError> {
    if super::inner_name(path).ends_with(".asf") {
        return Err(ReadError::syntax(
            path,
            0,
            "this is an ASF skeleton, not a motion; open an AMC motion (.amc) instead, and its .asf is found beside it",
        ));
    }
    let asf = AsfSkeleton::from_file(&find_asf(path)?)?;
    AmcReader::new(path, input, asf)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::readers::{Format, Motion, MotionReader, ReadErrorKind, is_motion_file};
    use std::f32::consts::FRAC_PI_2;
    use std::io::Cursor;

    /// Root, bone `a` along +x with its axes turned 90° about z and one dof, `b` below `a`
    /// along +y with two dof, `c` below the root along −y without dof. Lengths are halved
    /// (`length 0.5` multiplies the local unit).
    const ASF: &str = "# test skeleton
:version 1.10
:name test
:units
  mass 2.0
  length 0.5
  angle deg
:documentation
  free text (with parentheses), even : colons inside
:root
   order TX TY TZ RX RY RZ
   axis XYZ
   position 0 0 0
   orientation 0 0 0
:bonedata
  begin
     id 1
     name a
     direction 1 0 0
     length 2
     axis 0 0 90 XYZ
     dof rx
     limits (-45.0 90.0)
     bodymass 4
  end
  begin
     id 2
     name b
     direction 0 2 0
     length 1
     axis 0 0 0 XYZ
     dof rx rz
     limits (-inf inf)
            (0 10)
  end
  begin
     id 3
     name c
     direction 0 -1 0
     length 3
     axis 0 0 0 XYZ
  end
:hierarchy
  begin
    root a c
    a b
  end
";

    const AMC: &str = "#!OML:ASF test.asf
:FULLY-SPECIFIED
:DEGREES
1
root 1 2 3 0 0 0
a 90
b 90 90
2
root 0 0 0 0 0 0
b 0 0
a 0
";

    fn asf(text: &str) -> Result<AsfSkeleton, ReadError> {
        AsfSkeleton::from_text(Path::new("t.asf"), text)
    }

    fn reader(asf_text: &str, amc: &str) -> Result<AmcReader<Cursor<Vec<u8>>>, ReadError> {
        AmcReader::new(Path::new("t.amc"), Cursor::new(amc.as_bytes().to_vec()), asf(asf_text)?)
    }

    fn frames(asf_text: &str, amc: &str) -> Result<Vec<Frame>, ReadError> {
        let mut r = reader(asf_text, amc)?;
        let mut out = Vec::new();
        let mut f = Frame::default();
        while r.next_frame(&mut f)? {
            out.push(f.clone());
        }
        Ok(out)
    }

    fn deg(v: f32) -> f32 {
        v.to_radians()
    }

    /// Global positions and rotations of `frame`.
    fn pose(s: &Skeleton, frame: &Frame) -> (Vec<Vec3>, Vec<Quat>) {
        let mut p = vec![Vec3::ZERO; s.len()];
        let mut g = vec![Quat::IDENTITY; s.len()];
        s.forward_kinematics_into(frame.root_position, &frame.rotations, &mut p, &mut g);
        (p, g)
    }

    #[test]
    fn bones_become_joints_at_their_start() {
        let a = asf(ASF).unwrap();
        let s = a.skeleton();
        let names: Vec<&str> = s.joints().iter().map(|j| j.name.as_str()).collect();
        assert_eq!(names, ["root", "a", "b", "c"]);
        let j = s.joints();
        assert_eq!(j.iter().map(|j| j.parent).collect::<Vec<_>>(), [None, Some(0), Some(1), Some(0)]);
        // Offsets are the parent bone's direction · length / 0.5; leaves keep their own segment.
        assert_eq!(j[1].offset, Vec3::ZERO);
        assert!(j[2].offset.abs_diff_eq(Vec3::new(4.0, 0.0, 0.0), 1e-6));
        assert_eq!(j[3].offset, Vec3::ZERO);
        assert_eq!(j[1].end_site, None);
        assert!(j[2].end_site.unwrap().abs_diff_eq(Vec3::new(0.0, 2.0, 0.0), 1e-6), "direction normalised");
        assert!(j[3].end_site.unwrap().abs_diff_eq(Vec3::new(0.0, -6.0, 0.0), 1e-6));
        assert_eq!(j.iter().map(|j| j.dof).collect::<Vec<_>>(), [3, 1, 2, 0]);
        assert_eq!(s.twist_axis(1), Some(Vec3::X));
        assert_eq!(s.twist_axis(2), Some(Vec3::Y));
        assert_eq!(a.name(), "test");
        assert_eq!(a.units(), AsfUnits { mass: 2.0, length: 0.5, angle: AngleUnit::Degrees });
        assert_eq!(a.joints()[1].body_mass, Some(2.0));
        assert_eq!(a.channel_range(0), 0..6);
        assert_eq!(a.channel_range(2), 7..9);
        assert_eq!(a.channel_range(3), 9..9);
    }

    #[test]
    fn axis_and_dof_order_put_bones_where_computed_by_hand() {
        let f = frames(ASF, AMC).unwrap();
        assert_eq!(f.len(), 2);
        let s = asf(ASF).unwrap().skeleton().clone();
        let (p, g) = pose(&s, &f[0]);
        // Root translation (1, 2, 3) in file units is (2, 4, 6) local.
        assert!(f[0].root_position.abs_diff_eq(Vec3::new(2.0, 4.0, 6.0), 1e-6));
        // a: rx 90° about its own x axis, which C (90° about z) turns to world +y: a turns 90°
        // about +y, so its segment (4, 0, 0) points to −z and b starts at (2, 4, 6 − 4).
        assert!(f[0].rotations[1].abs_diff_eq(Quat::from_rotation_y(FRAC_PI_2), 1e-6));
        assert!(p[2].abs_diff_eq(Vec3::new(2.0, 4.0, 2.0), 1e-5), "{}", p[2]);
        // b: rx 90° then rz 90° (fixed axes, x first) turns (0, 2, 0) to (0, 0, 2); a's turn
        // about y takes that to (2, 0, 0). The other order would give (−2, 0, 0) before a.
        let tip = p[2] + g[2] * s.joints()[2].end_site.unwrap();
        assert!(tip.abs_diff_eq(Vec3::new(4.0, 4.0, 2.0), 1e-5), "{tip}");
        // Frame 2 lists the bones in another order and is the rest pose.
        assert!(f[1].rotations.iter().all(|q| q.abs_diff_eq(Quat::IDENTITY, 1e-6)));
        let (p, _) = pose(&s, &f[1]);
        assert!(p[2].abs_diff_eq(Vec3::new(4.0, 0.0, 0.0), 1e-6));
    }

    #[test]
    fn root_order_position_and_orientation() {
        let text = ASF
            .replace("order TX TY TZ RX RY RZ", "order RZ TX RY TY RX TZ")
            .replace("position 0 0 0", "position 2 0 0")
            .replace("orientation 0 0 0", "orientation 0 90 0");
        let amc = "1\nroot 30 1 40 2 50 3\na 0\nb 0 0\n";
        let f = frames(&text, amc).unwrap();
        // Values in the order's order; rotations about fixed axes z, then y, then x.
        let m = Quat::from_rotation_x(deg(50.0)) * Quat::from_rotation_y(deg(40.0)) * Quat::from_rotation_z(deg(30.0));
        assert!(f[0].rotations[0].abs_diff_eq(Quat::from_rotation_y(FRAC_PI_2) * m, 1e-6));
        // Pre-set position (2, 0, 0) plus the translation (1, 2, 3), both divided by the length multiplier 0.5.
        assert!(f[0].root_position.abs_diff_eq(Vec3::new(6.0, 4.0, 6.0), 1e-5), "{}", f[0].root_position);
        assert_eq!(asf(&text).unwrap().root_position(), Vec3::new(4.0, 0.0, 0.0));
    }

    #[test]
    fn radians_and_degrees() {
        let rad = AMC
            .replace(":DEGREES", ":RADIANS")
            .replace("a 90", "a 1.5707964")
            .replace("b 90 90", "b 1.5707964 1.5707964");
        let (d, r) = (frames(ASF, AMC).unwrap(), frames(ASF, &rad).unwrap());
        for (a, b) in d[0].rotations.iter().zip(&r[0].rotations) {
            assert!(a.abs_diff_eq(*b, 1e-6));
        }
        // Without a header line the ASF's unit applies: `angle rad` makes 90 a wild angle and
        // reads the axis and the limits in radians too.
        let asf_rad = ASF.replace("angle deg", "angle rad").replace("axis 0 0 90 XYZ", "axis 0 0 1.5707964 XYZ");
        let f = frames(&asf_rad, &rad.replace(":RADIANS\n", "")).unwrap();
        assert!(f[0].rotations[1].abs_diff_eq(d[0].rotations[1], 1e-6));
        let l = asf(&asf_rad).unwrap().limit("a", AsfChannel::Rx).unwrap();
        assert_eq!((l.min, l.max), (-45.0, 90.0));
    }

    #[test]
    fn limits_are_typed_by_joint_and_channel() {
        let a = asf(ASF).unwrap();
        let l = a.limit("a", AsfChannel::Rx).unwrap();
        assert!((l.min - deg(-45.0)).abs() < 1e-6 && (l.max - deg(90.0)).abs() < 1e-6);
        let open = a.limit("b", AsfChannel::Rx).unwrap();
        assert_eq!((open.min, open.max), (f32::NEG_INFINITY, f32::INFINITY));
        assert!((a.limit("b", AsfChannel::Rz).unwrap().max - deg(10.0)).abs() < 1e-6);
        assert_eq!(a.limit("a", AsfChannel::Ry), None);
        assert_eq!(a.limit("c", AsfChannel::Rx), None);
        assert_eq!(a.limits().count(), 3);
        // Frame 1: a = 90° is inside [−45°, 90°] (within rounding), b's rz = 90° is outside [0°, 10°].
        let mut r = reader(ASF, &AMC.replace("a 90", "a 89.99")).unwrap();
        let mut f = Frame::default();
        assert!(r.next_frame(&mut f).unwrap());
        let v = a.limit_violations(r.channel_values());
        assert_eq!(v.len(), 1, "{v:?}");
        assert_eq!((v[0].joint, v[0].limit.channel), (2, AsfChannel::Rz));
        assert!((v[0].value - FRAC_PI_2).abs() < 1e-6);
        assert_eq!(r.frame_number(), Some(1));
        let mut r = reader(ASF, &AMC.replace("a 90", "a 91")).unwrap();
        r.next_frame(&mut f).unwrap();
        assert_eq!(a.limit_violations(r.channel_values()).len(), 2);
    }

    #[test]
    fn angles_back_from_a_rotation() {
        let text = ASF
            .replace("dof rx\n     limits (-45.0 90.0)", "dof rz rx ry")
            .replace("axis 0 0 90 XYZ", "axis 10 -20 30 XYZ");
        let a = asf(&text).unwrap();
        let values = [0.3, -0.7, 1.1];
        let q = a.local_rotation(1, &values);
        let back = a.rotation_to_angles(1, q).unwrap();
        for (x, y) in back.iter().zip(values) {
            assert!((x - y).abs() < 1e-5, "{back:?}");
        }
        assert_eq!(a.rotation_to_angles(2, Quat::IDENTITY), None, "b has two rotation channels");
        let root = [0.0, 0.0, 0.0, 0.2, 0.4, -0.6];
        let back = a.rotation_to_angles(0, a.local_rotation(0, &root)).unwrap();
        assert!(back.iter().zip(&root[3..]).all(|(x, y)| (x - y).abs() < 1e-5), "{back:?}");
    }

    #[test]
    fn malformed_asf_names_line_and_expectation() {
        let cases = [
            (ASF.replace(":documentation", ":bogus"), 8, "unknown keyword ':bogus'"),
            (ASF.replace("    root a c\n", "    root a c\n    x b\n"), 46, "unknown parent 'x'"),
            (ASF.replace("    a b\n", "    a b z\n"), 46, "unknown child 'z'"),
            (ASF.replace("    a b\n", "    a b\n    c a\n"), 47, "'a' already has a parent"),
            (ASF.replace("    a b\n", ""), 28, "bone 'b' is not connected to the root"),
            (ASF.replace("(0 10)", "(0)"), 34, "found 3 limit values; expected 4"),
            (ASF.replace("(0 10)", "(10 0)"), 34, "the minimum exceeds the maximum"),
            (ASF.replace("bodymass 4", "colour red"), 24, "unknown bone field 'colour'"),
            (
                ASF.replace("dof rx\n     limits (-45.0 90.0)", "limits (-45.0 90.0)\n     dof rx"),
                22,
                "'limits' before 'dof'",
            ),
            (ASF.replace("dof rx rz", "dof rx rw"), 32, "unknown dof 'rw'"),
            (ASF.replace("axis 0 0 90 XYZ", "axis 0 0 90 XYX"), 21, "axis order 'XYX'"),
            (ASF.replace("length 2\n", "length two\n"), 20, "'two' is not a number; expected the bone length"),
            (ASF.replace("     name c\n", "     name a\n"), 38, "bone name 'a' is already taken"),
            (
                ASF.replace("     name c\n", "     name l/c\n"),
                38,
                "joint name 'l/c'; expected a name that can name its limits' file",
            ),
            (
                ASF.replace("     name c\n", "     name ..\n"),
                38,
                "joint name '..'; expected a name that can name its limits' file",
            ),
            (ASF.replace("     direction 1 0 0\n", ""), 16, "has no 'direction'"),
        ];
        for (text, line, msg) in cases {
            let e = asf(&text).unwrap_err();
            assert!(e.to_string().contains(msg), "{e} should contain {msg}");
            assert_eq!(e.line, line, "{e}");
        }
        let root = ASF.find(":root").unwrap();
        let bonedata = ASF.find(":bonedata").unwrap();
        let no_root = format!("{}{}", &ASF[..root], &ASF[bonedata..]);
        let e = asf(&no_root).unwrap_err();
        assert!(e.to_string().contains("no ':root' section"), "{e}");
        let e = asf(&ASF[..ASF.find(":hierarchy").unwrap()]).unwrap_err();
        assert!(e.to_string().contains("no ':hierarchy' section"), "{e}");
        // Cut inside a bone: a truncated file, not a panic.
        let e = asf(&ASF[..ASF.find("axis 0 0 0 XYZ").unwrap()]).unwrap_err();
        assert!(matches!(e.kind, ReadErrorKind::Truncated(_)), "{e}");
        assert!(e.to_string().contains("has no 'end'"), "{e}");
        for cut in (0..ASF.len()).step_by(7) {
            let _ = asf(&ASF[..cut]);
        }
    }

    #[test]
    fn malformed_amc_names_line_and_expectation() {
        let cases = [
            (AMC.replace("b 90 90\n2\n", "2\n"), 7, "frame 1 (line 4) has 2 bone lines but none for 'b'"),
            (AMC.replace("b 90 90", "b 90"), 7, "bone 'b' has 1 values; expected 2 (rx rz)"),
            (AMC.replace("b 90 90", "b 90 90 90"), 7, "bone 'b' has 3 values; expected 2"),
            (AMC.replace("b 90 90", "b 90 ninety"), 7, "value 2 of 'b': 'ninety' is not a number"),
            (AMC.replace("b 90 90", "bb 90 90"), 7, "unknown bone 'bb' in frame 1"),
            (AMC.replace("b 90 90", "a 90"), 7, "bone 'a' appears twice in frame 1"),
            (AMC.replace("b 90 90", "b 90 90\nc 5"), 8, "bone 'c' has 1 values; expected 0 (it has no dof)"),
            (AMC.replace(":DEGREES", ":GRADIANS"), 3, "unknown AMC keyword ':GRADIANS'"),
            (AMC.replace("1\nroot", "root"), 4, "expected a frame number before the bone lines"),
            (AMC.replace("b 90 90\n2\n", "b 90 90\n3\n"), 8, "frame number 3 after frame 1 (line 4); expected 2"),
            (AMC.replace("b 90 90\n2\n", "b 90 90\n1\n"), 8, "frame number 1 after frame 1 (line 4); expected 2"),
            (
                AMC.replace("b 90 90", "b 90 6e4"),
                7,
                "value 2 of 'b': '6e4' is an angle of 1.047e3 rad; expected at most 1000 rad (57296°) in magnitude",
            ),
            (AMC.replace(":DEGREES", ":RADIANS").replace("a 90", "a -1001"), 6, "'-1001' is an angle of -1.001e3 rad"),
            (
                AMC.replace("1\nroot 1", "18446744073709551615\nroot 1").replace("b 90 90\n2\n", "b 90 90\n0\n"),
                8,
                "frame number 0 after frame 18446744073709551615 (line 4); no frame after it",
            ),
            // Digits past u64: a frame number too large, first or later, not a bone or a stray line.
            (
                AMC.replace("1\nroot 1", "99999999999999999999\nroot 1"),
                4,
                "frame number '99999999999999999999'; expected at most 18446744073709551615",
            ),
            (
                AMC.replace("b 90 90\n2\n", "b 90 90\n99999999999999999999\n"),
                8,
                "frame number '99999999999999999999'; expected at most",
            ),
        ];
        for (text, line, msg) in cases {
            let e = frames(ASF, &text).unwrap_err();
            assert!(e.to_string().contains(msg), "{e} should contain {msg}");
            assert_eq!(e.line, line, "{e}");
        }
        // A file cut inside the second frame.
        let e = frames(ASF, &AMC[..AMC.len() - 4]).unwrap_err();
        assert!(matches!(e.kind, ReadErrorKind::Truncated(_)), "{e}");
        assert!(e.to_string().contains("ends in frame 2 (line 8) before bone 'a'"), "{e}");
        let e = frames(ASF, &format!("{AMC}3\n")).unwrap_err();
        assert!(matches!(e.kind, ReadErrorKind::Truncated(_)), "{e}");
        // A 10 MB token is not echoed whole.
        let long = "x".repeat(10_000_000);
        for text in [AMC.replace("b 90 90", &format!("b 90 {long}")), AMC.replace("b 90 90", &long)] {
            let e = frames(ASF, &text).unwrap_err().to_string();
            assert!(e.len() < 300, "{} characters", e.len());
        }
        let e = asf(&ASF.replace("colour", &long).replace("bodymass 4", &long)).unwrap_err().to_string();
        assert!(e.len() < 300, "{} characters", e.len());
        // Every cut of a good file reads or fails cleanly; frames stream into one Frame.
        for cut in 0..AMC.len() {
            let _ = frames(ASF, &AMC[..cut]);
        }
    }

    #[test]
    fn asf_and_amc_have_the_caps_of_every_reader() {
        let dir = tempfile::tempdir().unwrap();
        // An AMC line past the line cap is refused before it is read whole.
        let long = "9".repeat(crate::MAX_LINE_BYTES + 1);
        let e = frames(ASF, &AMC.replace("b 90 90", &format!("b 90 {long}"))).unwrap_err();
        assert!(matches!(e.kind, ReadErrorKind::TooLarge(_)), "{e}");
        assert_eq!(e.line, 7, "{e}");
        assert!(e.to_string().contains("the line is longer than 1048576 bytes"), "{e}");
        // So is an ASF line, and an ASF larger than its cap.
        let path = dir.path().join("long.asf");
        std::fs::write(&path, format!("{ASF}# {long}\n")).unwrap();
        let e = AsfSkeleton::from_file(&path).unwrap_err();
        assert!(matches!(e.kind, ReadErrorKind::TooLarge(_)) && e.line == ASF.lines().count() + 1, "{e}");
        let comment = format!("# {}\n", "c".repeat(1000));
        std::fs::write(&path, comment.repeat(MAX_ASF_BYTES / comment.len() + 1) + ASF).unwrap();
        let e = AsfSkeleton::from_file(&path).unwrap_err();
        assert!(matches!(e.kind, ReadErrorKind::TooLarge(_)), "{e}");
        assert!(e.to_string().contains("more than 4194304 bytes; expected an ASF skeleton"), "{e}");
        std::fs::write(&path, ASF).unwrap();
        assert_eq!(AsfSkeleton::from_file(&path).unwrap().skeleton(), asf(ASF).unwrap().skeleton());
        // A byte-order mark is skipped.
        std::fs::write(&path, format!("\u{feff}{ASF}")).unwrap();
        assert_eq!(AsfSkeleton::from_file(&path).unwrap().skeleton(), asf(ASF).unwrap().skeleton());
        // Bones past the joint cap.
        let bone = |k: usize| {
            format!("  begin\n     name x{k}\n     direction 1 0 0\n     length 1\n     axis 0 0 0 XYZ\n  end\n")
        };
        let many: String = (0..crate::MAX_JOINTS).map(bone).collect();
        let text = ASF.replace(":bonedata\n", &format!(":bonedata\n{many}"));
        let e = asf(&text).unwrap_err();
        assert!(matches!(e.kind, ReadErrorKind::TooLarge(_)), "{e}");
        let bonedata = ASF.lines().position(|l| l == ":bonedata").unwrap() + 1;
        assert_eq!(e.line, bonedata + 1 + 6 * (crate::MAX_JOINTS - 1), "the line of the 512th bone's begin: {e}");
        assert!(e.to_string().contains("more than 512 joints; expected at most 511 bones besides the root"), "{e}");
        // Binary input is escaped, as every reader quotes input.
        let e = asf(&ASF.replace(":name test", ":\u{1b}name\u{0}")).unwrap_err().to_string();
        assert!(e.contains("unknown keyword ':\\u{1b}name\\u{0}'; expected one of"), "{e}");
        let e = frames(ASF, &AMC.replace("a 90", "a \u{7}9")).unwrap_err().to_string();
        assert!(e.contains("'\\u{7}9' is not a number"), "{e}");
    }

    #[cfg(unix)]
    #[test]
    fn a_named_pipe_as_the_asf_is_not_opened() {
        let dir = tempfile::tempdir().unwrap();
        let pipe = dir.path().join("walk.asf");
        assert!(std::process::Command::new("mkfifo").arg(&pipe).status().unwrap().success());
        let e = AsfSkeleton::from_file(&pipe).unwrap_err();
        assert!(matches!(e.kind, ReadErrorKind::NotRegular(crate::FileKind::Fifo)), "{e}");
    }

    #[test]
    fn finds_the_asf_by_stem_base_or_being_the_only_one() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let touch = |n: &str| std::fs::write(d.join(n), ASF).unwrap();
        touch("131.asf");
        assert_eq!(find_asf(&d.join("131_01.amc")).unwrap(), d.join("131.asf"));
        assert_eq!(find_asf(&d.join("anything.amc")).unwrap(), d.join("131.asf"), "the only .asf");
        touch("charleston.asf");
        touch("walk.asf");
        touch("walk2.asf");
        assert_eq!(find_asf(&d.join("charleston2.amc")).unwrap(), d.join("charleston.asf"));
        assert_eq!(find_asf(&d.join("walk2.amc")).unwrap(), d.join("walk2.asf"), "same stem first");
        assert_eq!(find_asf(&d.join("walk-3.amc")).unwrap(), d.join("walk.asf"));
        // A gzipped motion is named for the AMC inside it (it had looked for walk2.amc.asf).
        assert_eq!(find_asf(&d.join("walk2.amc.gz")).unwrap(), d.join("walk2.asf"));
        assert_eq!(find_asf(&d.join("walk-3.AMC.GZ")).unwrap(), d.join("walk.asf"));
        let e = find_asf(&d.join("jump_1.amc")).unwrap_err().to_string();
        assert_eq!(
            e,
            format!(
                "{}: cannot find the ASF skeleton of this AMC: no jump_1.asf or jump.asf in {}, and the folder holds 4 .asf files, not one; put the AMC's .asf beside it, named jump_1.asf or jump.asf",
                d.join("jump_1.amc").display(),
                d.display()
            )
        );
    }

    #[test]
    fn motion_reader_detects_and_streams_amc() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("t.asf"), ASF).unwrap();
        let amc = dir.path().join("t_02.amc");
        std::fs::write(&amc, AMC).unwrap();
        let m = Motion::read(&amc, None).unwrap();
        assert_eq!(m.frames, frames(ASF, AMC).unwrap());
        assert_eq!(m.frame_rate, AMC_FRAME_RATE);
        assert_eq!(m.skeleton.len(), 4);
        // Detected by content too, whatever the name.
        let other = dir.path().join("t.data");
        std::fs::write(&other, AMC).unwrap();
        assert!(matches!(MotionReader::open(&other, None), Ok(MotionReader::Amc(_))));
        assert!(is_motion_file(&amc) && !is_motion_file(&dir.path().join("t.asf")));
        assert_eq!("asf-amc".parse::<Format>(), Ok(Format::AsfAmc));
        // An ASF, forced or detected by its name, is refused as a skeleton with what to open,
        // and no format would read it.
        let gz = dir.path().join("t.asf.gz");
        let mut z = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
        std::io::Write::write_all(&mut z, ASF.as_bytes()).unwrap();
        std::fs::write(&gz, z.finish().unwrap()).unwrap();
        let e = Motion::read(&gz, None).unwrap_err();
        assert!(e.to_string().contains("t.asf.gz: this is an ASF skeleton, not a motion"), "{e}");
        for format in [Some(Format::AsfAmc), None] {
            let e = Motion::read(&dir.path().join("t.asf"), format).unwrap_err();
            assert!(e.to_string().ends_with("t.asf: this is an ASF skeleton, not a motion; open an AMC motion (.amc) instead, and its .asf is found beside it"), "{e}");
            assert_eq!(e.format_hint("pass --format"), None);
        }
        // An explicit skeleton through the generic reader.
        let explicit = AmcReader::new(
            &amc,
            Box::new(Cursor::new(AMC.as_bytes().to_vec())) as Box<dyn BufRead + Send>,
            asf(ASF).unwrap(),
        );
        let mut r = MotionReader::Amc(explicit.unwrap());
        let mut f = Frame::default();
        assert!(r.next_frame(&mut f).unwrap() && r.next_frame(&mut f).unwrap() && !r.next_frame(&mut f).unwrap());
        assert_eq!(f, m.frames[1]);
    }

    #[test]
    fn euler_orders_follow_the_rotation_channels() {
        use AsfChannel::{L, Rx, Ry, Rz, Tx};
        let joint = |channels: Vec<AsfChannel>| AsfJoint {
            channels,
            limits: Vec::new(),
            axis: Quat::IDENTITY,
            body_mass: None,
            centre_of_mass: None,
        };
        assert_eq!(joint(vec![Rz, Rx, Ry]).euler_order(), Some(EulerRot::ZXYEx));
        assert_eq!(joint(vec![Tx, Ry, L, Rz, Rx]).euler_order(), Some(EulerRot::YZXEx));
        assert_eq!(joint(vec![Rx, Ry]).euler_order(), None);
        assert_eq!(joint(vec![Rx, Rx, Rz]).euler_order(), None);
        assert_eq!(joint(vec![Rx, Ry, Rz, Rx]).euler_order(), None);
    }

    /// Found by hand beside the `asf_amc` fuzz target: a small length multiplier scaled finite
    /// positions past f32, giving a skeleton or frames at infinity.
    #[test]
    fn a_direction_of_any_finite_size_is_normalised() {
        let unit = asf(ASF).unwrap();
        for d in ["1e30 0 0", "3e38 0 0", "1e-30 0 0", "1e-44 0 0"] {
            let scaled = asf(&ASF.replace("direction 1 0 0", &format!("direction {d}"))).unwrap();
            assert_eq!(scaled.skeleton(), unit.skeleton(), "direction {d}");
        }
        let zero = ASF.replace("direction 1 0 0", "direction 0 0 0");
        let e = asf(&zero).unwrap_err();
        assert!(e.to_string().ends_with("bone 'a' has a zero direction"), "{e}");
    }

    #[test]
    fn a_length_multiplier_too_small_to_divide_by_is_refused() {
        let text = ASF.replace("length 0.5", "length 1e-40");
        let e = asf(&text).unwrap_err();
        assert_eq!(e.line, 6, "{e}");
        assert!(
            e.to_string()
                .ends_with("the length multiplier 1e-40 is too small to divide by; expected more than 2.938736e-39"),
            "{e}"
        );
    }

    #[test]
    fn positions_past_f32_in_local_units_are_refused() {
        let line_of =
            |text: &str, start: &str| text.lines().position(|l| l.trim_start().starts_with(start)).unwrap() + 1;
        let tiny_unit = ASF.replace("length 0.5", "length 1e-30");
        let far = tiny_unit.replace("position 0 0 0", "position 0 1e10 0");
        let e = asf(&far).unwrap_err();
        assert_eq!(e.line, line_of(&far, "position"), "{e}");
        assert!(e.to_string().contains("divided by the length multiplier 0.000000000000000000000000000001"), "{e}");
        assert!(e.to_string().ends_with("expected a position within ±3.4028235e38"), "{e}");

        // The skeleton is fine; a root translation of 1e10 is not.
        assert_eq!(frames(&tiny_unit, AMC).unwrap().len(), 2);
        let amc = AMC.replace("root 1 2 3", "root 1 1e10 3");
        let e = frames(&tiny_unit, &amc).unwrap_err();
        assert_eq!(e.line, line_of(&amc, "root"), "{e}");
        assert!(e.to_string().contains("value 2 of 'root': '1e10' divided by the length multiplier"), "{e}");

        // A bone's length: its error names the bone, not line 0.
        let long = tiny_unit.replace("length 2", "length 1e10");
        let e = asf(&long).unwrap_err();
        assert_eq!(e.line, line_of(&long, "name a"), "{e}");
        assert!(e.to_string().contains("bone 'a': length 10000000000 along"), "{e}");
        assert!(e.to_string().ends_with("expected a bone within ±3.4028235e38"), "{e}");

        // Each finite, their sum not.
        let edge = ASF.replace("length 0.5", "length 1").replace("position 0 0 0", "position 3e38 0 0");
        let amc = AMC.replace("root 1 2 3", "root 3e38 2 3");
        let e = frames(&edge, &amc).unwrap_err();
        assert_eq!(e.line, line_of(&amc, "root"), "{e}");
        assert!(e.to_string().contains("plus the ASF's root position"), "{e}");
        assert!(frames(&edge, AMC).unwrap().iter().all(|f| f.root_position.is_finite()));
    }
}
