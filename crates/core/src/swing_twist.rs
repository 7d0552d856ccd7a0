//! Swing-twist exponential maps `(s1, s2, tau)` (paper §3.1, Eqs. 1–2).
//!
//! Conventions:
//! - Quaternions are Hamilton, as in glam: `q1 * q2` applies `q2` first; vectors are columns.
//! - The twist axis is local **+y**; the swing axis lies in the local x–z plane. A joint whose
//!   child limb points elsewhere is decomposed in its [`JointFrame`].
//! - All angles are in **radians**. `tau ∈ [−π, π]` is the twist angle about y;
//!   `(s1, 0, s2)` is the swing's exponential map (rotation vector) with `|(s1, s2)| ∈ [0, π]`.
//! - Two compositions are provided (see [`Composition`]); the default is
//!   [`Composition::Intrinsic`], `q = q_swing * q_twist`.

use crate::fast_math;
use glam::{Quat, Vec3};
use std::fmt;

/// How a rotation is split into swing and twist.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Composition {
    /// `q = q_swing * q_twist`: the twist is applied first, about the bone in its own frame, so
    /// the swing alone decides where the bone (+y) points. The paper's text; the default.
    #[default]
    Intrinsic,
    /// `q = q_twist * q_swing`: Eq. (1) read literally in glam's Hamilton convention.
    PaperLiteral,
}

crate::named::named!(Composition, "composition" {
    Intrinsic => "intrinsic",
    PaperLiteral => "paper-literal",
});

impl Composition {
    /// The sign of the cross terms of Eq. (1) in glam's convention: `+1` for the intrinsic
    /// composition, `−1` for the literal one.
    #[inline]
    pub(crate) fn sign(self) -> f32 {
        match self {
            Self::Intrinsic => 1.0,
            Self::PaperLiteral => -1.0,
        }
    }
}

/// Why a quaternion could not be decomposed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DecomposeError {
    /// A component is NaN or infinite.
    NotFinite(Quat),
    /// The quaternion is shorter than 10⁻¹⁰ (squared length below 10⁻²⁰) and names no
    /// rotation.
    ZeroLength(Quat),
}

impl fmt::Display for DecomposeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NotFinite(q) => write!(f, "quaternion {q} has a NaN or infinite component"),
            Self::ZeroLength(q) => write!(f, "quaternion {q} is shorter than 1e-10 and names no rotation"),
        }
    }
}

impl std::error::Error for DecomposeError {}

/// A joint rotation as swing-twist exponential maps (paper Eq. 2), in radians.
///
/// `s1` and `s2` are the x and z components of the swing's rotation vector `(s1, 0, s2)`;
/// `tau` is the twist angle about +y.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SwingTwist {
    /// Swing rotation-vector component along x, radians.
    pub s1: f32,
    /// Swing rotation-vector component along z, radians.
    pub s2: f32,
    /// Twist angle about y, radians, in `[−π, π]`.
    pub tau: f32,
}

/// Below this norm of the swing's vector part the swing is taken as zero (`s1 = s2 = 0`).
const ZERO_SWING: f32 = 1e-7;
/// Below this `c = sqrt(qs² + qy²)` the swing is π and the twist undefined (`tau = 0`).
const SWING_PI: f32 = 1e-7;

/// `x² + y² + z² + w²`, in the order every decomposition sums it.
#[inline(always)]
pub(crate) fn length_squared(x: f32, y: f32, z: f32, w: f32) -> f32 {
    x * x + y * y + z * z + w * w
}

/// `q` with its squared length, checked: finite, not (near) zero, and scaled by 2⁻⁶⁶ (exact, the
/// same rotation) if its squared length overflows `f32` (a finite quaternion longer than about
/// 1.8·10¹⁹), so that every product of its components is finite.
///
/// # Errors
/// [`DecomposeError`] for a NaN or infinite component, or a squared length below 10⁻²⁰.
pub(crate) fn measured(q: Quat) -> Result<(Quat, f32), DecomposeError> {
    if !q.is_finite() {
        return Err(DecomposeError::NotFinite(q));
    }
    let len2 = length_squared(q.x, q.y, q.z, q.w);
    if len2 < 1e-20 {
        return Err(DecomposeError::ZeroLength(q));
    }
    if len2 <= f32::MAX {
        return Ok((q, len2));
    }
    let s = q * 2f32.powi(-66);
    Ok((s, length_squared(s.x, s.y, s.z, s.w)))
}

/// `q` normalised through [`measured`], so that no finite length overflows.
///
/// # Errors
/// As [`measured`].
pub(crate) fn normalized(q: Quat) -> Result<Quat, DecomposeError> {
    let (q, len2) = measured(q)?;
    Ok(q * len2.sqrt().recip())
}

/// `q` scaled by a power of two to a squared length in `[1, 4)` through [`measured`]: no
/// rounding (but for components so much smaller than the length that they turn subnormal),
/// and, unlike [`normalized`], no square root or division. For computations that do not
/// depend on the length but must stay within `f32`'s range (the score's Jacobian).
///
/// # Errors
/// As [`measured`].
#[inline(always)]
pub(crate) fn near_unit(q: Quat) -> Result<Quat, DecomposeError> {
    let (q, len2) = measured(q)?;
    // len2 is a normal f32 in [1e-20, f32::MAX]: halve its binary exponent and negate it.
    let exponent = ((len2.to_bits() >> 23) as i32 - 127) >> 1;
    Ok(q * f32::from_bits(((127 - exponent) as u32) << 23))
}

/// Eqs. (1)–(2) of the quaternion `(x, y, z, w)` of length `len`, `[s1, s2, tau]`; `sign` is
/// [`Composition::sign`].
///
/// Every result is a ratio of terms of equal degree in `q`, so `q` need not be normalised:
/// only the singular-case thresholds scale with `len`. Written for the inference hot path:
/// branch-free (both sides of each case are computed and one is selected), so that a single
/// query does not wait on a misprediction and a loop over many rotations vectorises, with
/// the same bits either way; one division besides those of `fast_math::atan2` (within
/// 3·10⁻⁷ rad of libm's, 2–3× faster); square roots instead of `hypot` (a unit-scale `q`
/// cannot overflow).
#[inline(always)]
pub(crate) fn decompose(x: f32, y: f32, z: f32, w: f32, len: f32, sign: f32) -> [f32; 3] {
    // q and −q are one rotation: canonicalise to qs ≥ 0 by the sign *bit* of qs, which −q
    // always flips, so that the two agree even at qs = ±0 (a twist of π: ±π; a swing of π:
    // opposite swings), and it costs no compare. Products of two components are unchanged by
    // the flip, so only the twist's atan2 and the swing-π case need it.
    let flip = w.is_sign_negative();
    let c = (w * w + y * y).sqrt();
    // |(sx, sz)| = c·|(qx, qz)|: the twist rotation preserves length, so take n from q.
    let n = (x * x + z * z).sqrt();
    // Swing of π (c ≈ 0): the twist is undefined; the rotation is all swing (0, x, 0, z).
    let singular = c < SWING_PI * len;
    let pi_over_n = if flip { -std::f32::consts::PI } else { std::f32::consts::PI } / n;
    // Eq. (1) times c: the swing's vector part is (qx, qz) rotated by the twist; the sign of
    // the cross term is what tells the two compositions apart.
    let (sx, sz) = (w * x + sign * (y * z), w * z - sign * (y * x));
    // Eq. (2): s = 2·atan2(n, c)·(sx, sz)/(n·c), with its limit 2/c² as n → 0. The division
    // runs beside atan2 rather than after it.
    let k = if n < ZERO_SWING * len { 2.0 / (c * c) } else { fast_math::atan2(n, c) * (2.0 / (n * c)) };
    let tau = 2.0 * fast_math::atan2(if flip { -y } else { y }, w.abs());
    if singular { [pi_over_n * x, pi_over_n * z, 0.0] } else { [k * sx, k * sz, tau] }
}

/// `v` rotated by the unit quaternion `r = (x, y, z, w)`: `v + w·t + r⃗ × t` with
/// `t = 2 r⃗ × v`, one formula for single queries and for the whole-pose kernel.
#[inline(always)]
pub(crate) fn rotate(r: [f32; 4], v: [f32; 3]) -> [f32; 3] {
    let [rx, ry, rz, rw] = r;
    let t = [2.0 * (ry * v[2] - rz * v[1]), 2.0 * (rz * v[0] - rx * v[2]), 2.0 * (rx * v[1] - ry * v[0])];
    [
        v[0] + rw * t[0] + (ry * t[2] - rz * t[1]),
        v[1] + rw * t[1] + (rz * t[0] - rx * t[2]),
        v[2] + rw * t[2] + (rx * t[1] - ry * t[0]),
    ]
}

impl SwingTwist {
    /// The identity rotation.
    pub const IDENTITY: Self = Self { s1: 0.0, s2: 0.0, tau: 0.0 };

    /// Creates `(s1, s2, tau)` from radians.
    #[must_use]
    pub const fn new(s1: f32, s2: f32, tau: f32) -> Self {
        Self { s1, s2, tau }
    }

    /// Creates `(s1, s2, tau)` from degrees.
    #[must_use]
    pub fn from_degrees(s1: f32, s2: f32, tau: f32) -> Self {
        Self::new(s1.to_radians(), s2.to_radians(), tau.to_radians())
    }

    /// `[s1, s2, tau]` in degrees.
    #[must_use]
    pub fn to_degrees(self) -> [f32; 3] {
        [self.s1.to_degrees(), self.s2.to_degrees(), self.tau.to_degrees()]
    }

    /// `[s1, s2, tau]` in radians.
    #[must_use]
    pub const fn to_array(self) -> [f32; 3] {
        [self.s1, self.s2, self.tau]
    }

    /// The swing angle `θ = |(s1, s2)|`, radians in `[0, π]` (up to one rounding: a swing of π
    /// may give `π` plus one `f32` step).
    #[must_use]
    pub fn swing_angle(self) -> f32 {
        self.s1.hypot(self.s2)
    }

    /// Decomposes `q` (twist about local +y) with the given composition (Eqs. 1–2).
    ///
    /// `q` may have any length from 10⁻¹⁰ up (the maps do not depend on it) and is canonicalised to
    /// `qs ≥ 0` by the sign bit of `qs` (`q` and `−q` are one rotation and give the same maps,
    /// bit for bit, also at `qs = ±0`: those of the one whose `qs` is `+0`).
    /// Singular cases: zero swing gives `s1 = s2 = 0`; a swing of π (`qs² + qy² ≈ 0`) leaves the
    /// twist undefined and gives `tau = 0`, with the whole rotation in the swing.
    ///
    /// # Errors
    /// [`DecomposeError`] if `q` has a NaN or infinite component or is shorter than 10⁻¹⁰.
    #[inline]
    pub fn from_quat(q: Quat, composition: Composition) -> Result<Self, DecomposeError> {
        let (q, len2) = measured(q)?;
        let [s1, s2, tau] = decompose(q.x, q.y, q.z, q.w, len2.sqrt(), composition.sign());
        Ok(Self::new(s1, s2, tau))
    }

    /// [`Self::from_quat`] for a quaternion already known to be finite and of unit length;
    /// the hot path of inference (no checks).
    #[must_use]
    #[inline]
    pub fn from_unit_quat(q: Quat, composition: Composition) -> Self {
        let [s1, s2, tau] = decompose(q.x, q.y, q.z, q.w, 1.0, composition.sign());
        Self::new(s1, s2, tau)
    }

    /// Decomposes `q` in a joint's frame (twist about the joint's own bone axis).
    ///
    /// # Errors
    /// As [`Self::from_quat`].
    #[inline]
    pub fn from_quat_in_frame(q: Quat, frame: JointFrame, composition: Composition) -> Result<Self, DecomposeError> {
        match Self::from_quat(frame.to_joint(q), composition) {
            // The change of frame overflowed (components past about 1.7·10³⁸): the same
            // rotation scaled down, off the hot path.
            Err(DecomposeError::NotFinite(_)) if q.is_finite() => {
                Self::from_quat(frame.to_joint(measured(q)?.0), composition)
            }
            decomposed => decomposed,
        }
    }

    /// The unit quaternion (canonical, `qs ≥ 0` for swing < π and `|tau| < π`) of these maps.
    #[must_use]
    pub fn to_quat(self, composition: Composition) -> Quat {
        let swing = Quat::from_scaled_axis(Vec3::new(self.s1, 0.0, self.s2));
        let twist = Quat::from_rotation_y(self.tau);
        match composition {
            Composition::Intrinsic => swing * twist,
            Composition::PaperLiteral => twist * swing,
        }
    }

    /// The rotation in the parent's frame of these maps given in a joint's frame.
    #[must_use]
    pub fn to_quat_in_frame(self, frame: JointFrame, composition: Composition) -> Quat {
        frame.from_joint(self.to_quat(composition))
    }

    /// All three parameters negated.
    #[must_use]
    pub fn negated(self) -> Self {
        Self::new(-self.s1, -self.s2, -self.tau)
    }
}

/// The density of SO(3)'s Haar measure over swing exp-maps, relative to area in the `(s1, s2)`
/// plane: `sin θ / θ` at swing angle `θ = |(s1, s2)|` radians (1 at 0), and 0 from `θ = π` on,
/// where no new swing lies. The twist is uniform and independent of the swing, in both
/// [`Composition`]s, so the swing disk holds `4π` of it, all of SO(3) `4π · 2π`, and a region
/// `R` of `(s1, s2, tau)` has the share `∫_R density / 8π²`.
#[must_use]
pub fn swing_haar_density(theta: f64) -> f64 {
    if theta < 1e-12 {
        1.0
    } else if theta < std::f64::consts::PI {
        theta.sin() / theta
    } else {
        0.0
    }
}

/// [`swing_haar_density`] integrated over the swing rectangle `[s1, s1 + w1] × [s2, s2 + w2]`
/// (radians) by the midpoint rule at `n × n` points.
///
/// # Panics
/// If `n` is 0.
#[must_use]
pub fn swing_haar_area(s1: f64, s2: f64, w1: f64, w2: f64, n: usize) -> f64 {
    assert!(n > 0, "swing_haar_area: no points");
    let mut sum = 0.0;
    for a in 0..n {
        for b in 0..n {
            let x = s1 + (a as f64 + 0.5) * w1 / n as f64;
            let y = s2 + (b as f64 + 0.5) * w2 / n as f64;
            sum += swing_haar_density(x.hypot(y));
        }
    }
    sum / (n * n) as f64 * w1 * w2
}

/// The frame in which a joint is decomposed: its local +y is the joint's twist axis `d`
/// (the direction of the child's rest offset).
///
/// With `a` the shortest-arc rotation from +y to `d` (within 0.08° of −y, `d·ŷ < −1 + 10⁻⁶`:
/// π about z, then the shortest arc from −y to `d`), a joint-local
/// rotation `q` reads `q' = a⁻¹ * q * a` in the joint frame. A frame is made only from its
/// twist axis ([`JointFrame::from_twist_axis`]) and stored as that axis, so `a` is always the
/// same unit quaternion for the same axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointFrame {
    /// The twist axis `d`, unit length, in the joint's local frame.
    axis: Vec3,
    /// Rotation from the twist frame (y = bone) to the joint's local frame.
    align: Quat,
}

impl serde::Serialize for JointFrame {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.twist_axis().to_array().serialize(s)
    }
}

impl<'de> serde::Deserialize<'de> for JointFrame {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let axis = Vec3::from_array(<[f32; 3]>::deserialize(d)?);
        // As unit as `f32` normalises (within a few 10⁻⁷): the frame's rotation is made for a unit
        // axis, and one 10⁻⁴ short of −y would turn +y the other way.
        if !axis.is_finite() || (axis.length() - 1.0).abs() > 1e-6 {
            return Err(crate::model_file::invalid(format!(
                "twist axis {axis} is not a finite unit vector (length within 1e-6 of 1)"
            )));
        }
        Ok(Self::from_unit_axis(axis))
    }
}

impl Default for JointFrame {
    fn default() -> Self {
        Self::IDENTITY
    }
}

/// The direction of `v` as a unit vector, for any finite non-zero `v`: scaled by its largest
/// component first, so that its squared length neither overflows (components past about
/// 10¹⁹) nor underflows (below about 10⁻¹⁹). `None` for a zero or non-finite `v`.
#[must_use]
pub(crate) fn unit_direction(v: Vec3) -> Option<Vec3> {
    (v / v.abs().max_element()).try_normalize()
}

/// The shortest-arc rotation from the unit `from` to the unit `to`, not antiparallel: glam's
/// `Quat::from_rotation_arc` without its shortcut to the identity for directions within about
/// 7·10⁻⁴ rad, which would leave such a frame's +y off its axis; the same bits elsewhere.
fn shortest_arc(from: Vec3, to: Vec3) -> Quat {
    let c = from.cross(to);
    Quat::from_xyzw(c.x, c.y, c.z, 1.0 + from.dot(to)).normalize()
}

impl JointFrame {
    /// The frame whose twist axis is local +y.
    pub const IDENTITY: Self = Self { axis: Vec3::Y, align: Quat::IDENTITY };

    /// The frame whose +y is the direction `d` (any finite, non-zero length).
    ///
    /// A zero or non-finite `d` gives [`Self::IDENTITY`].
    #[must_use]
    pub fn from_twist_axis(d: Vec3) -> Self {
        // Normalised directly where its squared length is a normal `f32` (a subnormal one
        // normalises to a vector that is not unit), so that a skeleton's frames keep their bits.
        d.try_normalize()
            .filter(|_| d.length_squared() >= f32::MIN_POSITIVE)
            .or_else(|| unit_direction(d))
            .map_or(Self::IDENTITY, Self::from_unit_axis)
    }

    /// [`Self::from_twist_axis`] of a unit `d`, kept bit for bit (so a frame read back from a
    /// model file equals the one written).
    fn from_unit_axis(d: Vec3) -> Self {
        // Near −y the arc from +y is ill-conditioned and its roll jumps with the side d leans
        // to: π about z, then the short arc from −y to d.
        let align = if d.dot(Vec3::Y) < -1.0 + 1e-6 {
            shortest_arc(Vec3::NEG_Y, d) * Quat::from_rotation_z(std::f32::consts::PI)
        } else {
            shortest_arc(Vec3::Y, d)
        };
        Self { axis: d, align }
    }

    /// The rotation `a` from the twist frame (+y along the bone) to the joint's local frame.
    #[must_use]
    pub fn align(self) -> Quat {
        self.align
    }

    /// The twist axis `d` in the joint's local frame (unit length).
    #[must_use]
    pub fn twist_axis(self) -> Vec3 {
        self.axis
    }

    /// A joint-local rotation expressed in this frame: `a⁻¹ * q * a`.
    #[must_use]
    #[inline]
    pub fn to_joint(self, q: Quat) -> Quat {
        // Conjugating by the unit `a` keeps qs and rotates (qx, qy, qz) by a⁻¹: one vector
        // rotation is half the dependent work of two quaternion products (inference hot path).
        let a = self.align;
        let [x, y, z] = rotate([-a.x, -a.y, -a.z, a.w], [q.x, q.y, q.z]);
        Quat::from_xyzw(x, y, z, q.w)
    }

    /// The inverse of [`Self::to_joint`]: `a * q' * a⁻¹`.
    #[must_use]
    #[inline]
    pub fn from_joint(self, q: Quat) -> Quat {
        self.align * q * self.align.conjugate()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::f32::consts::{FRAC_PI_2, PI};

    const EPS: f32 = 1e-5;

    #[test]
    fn swing_haar_area_of_the_disk_is_four_pi() {
        use std::f64::consts::PI as PI64;
        // ∫ sin θ / θ over the disk θ < π is 2π ∫ sin θ dθ = 4π; the rim's cells are cut.
        let disk = swing_haar_area(-PI64, -PI64, 2.0 * PI64, 2.0 * PI64, 600);
        assert!((disk / (4.0 * PI64) - 1.0).abs() < 1e-4, "{disk}");
        // Near the centre the density is 1: a small cell's measure is its area.
        let small = swing_haar_area(-1e-4, -1e-4, 2e-4, 2e-4, 2);
        assert!((small / 4e-8 - 1.0).abs() < 1e-8, "{small}");
        assert_eq!((swing_haar_density(0.0), swing_haar_density(PI64), swing_haar_density(4.0)), (1.0, 0.0, 0.0));
    }

    fn assert_close(a: SwingTwist, b: SwingTwist, eps: f32) {
        let d = (a.s1 - b.s1).abs().max((a.s2 - b.s2).abs()).max((a.tau - b.tau).abs());
        assert!(d <= eps, "{a:?} != {b:?} (max diff {d})");
    }

    /// Eq. (1)–(2) exactly as printed, for the paper-literal composition.
    fn paper_formula(q: Quat) -> [f32; 3] {
        let q = if q.w < 0.0 { -q } else { q };
        let (qs, qx, qy, qz) = (q.w as f64, q.x as f64, q.y as f64, q.z as f64);
        let c = (qs * qs + qy * qy).sqrt();
        let (cy, sy) = (qs / c, qy / c);
        let czx = (qs * qs + qy * qy) / c;
        let sx = (qs * qx - qy * qz) / c;
        let sz = (qs * qz + qx * qy) / c;
        let n = (sx * sx + sz * sz).sqrt();
        let theta = 2.0 * (n / czx).atan();
        [(theta * sx / n) as f32, (theta * sz / n) as f32, (2.0 * (sy / cy).atan()) as f32]
    }

    #[test]
    fn hand_computed_cases() {
        // 90° about x: all swing, no twist.
        let q = Quat::from_rotation_x(FRAC_PI_2);
        for c in [Composition::Intrinsic, Composition::PaperLiteral] {
            assert_close(SwingTwist::from_quat(q, c).unwrap(), SwingTwist::new(FRAC_PI_2, 0.0, 0.0), EPS);
        }
        // 60° about y: all twist.
        let q = Quat::from_rotation_y(PI / 3.0);
        assert_close(
            SwingTwist::from_quat(q, Composition::Intrinsic).unwrap(),
            SwingTwist::new(0.0, 0.0, PI / 3.0),
            EPS,
        );
        // q = (qs, qx, qy, qz) = (0.5, 0.5, 0.5, 0.5), 120° about (1,1,1)/√3. By hand:
        // c = √0.5, cy = sy = √0.5; paper-literal sx = (0.25 − 0.25)/c = 0, sz = 0.5/c = √0.5;
        // tau = 2·atan(1) = π/2; θ = 2·atan(√0.5/√0.5) = π/2 about +z.
        let q = Quat::from_xyzw(0.5, 0.5, 0.5, 0.5);
        let st = SwingTwist::from_quat(q, Composition::PaperLiteral).unwrap();
        assert_close(st, SwingTwist::new(0.0, FRAC_PI_2, FRAC_PI_2), EPS);
        // Intrinsic: sx = (0.25 + 0.25)/c = √0.5, sz = 0: θ = π/2 about +x.
        let st = SwingTwist::from_quat(q, Composition::Intrinsic).unwrap();
        assert_close(st, SwingTwist::new(FRAC_PI_2, 0.0, FRAC_PI_2), EPS);
        assert_eq!(paper_formula(q), [0.0, FRAC_PI_2, FRAC_PI_2]);
    }

    #[test]
    fn paper_formula_matches_literally_on_grid() {
        for i in 0..2000 {
            let t = i as f32 * 0.618;
            let axis = Vec3::new(t.sin(), (1.7 * t).cos(), (0.3 * t).sin() + 0.2).normalize();
            let q = Quat::from_axis_angle(axis, (i as f32 * 0.37) % 3.1);
            let [s1, s2, tau] = paper_formula(q);
            let st = SwingTwist::from_quat(q, Composition::PaperLiteral).unwrap();
            assert_close(st, SwingTwist::new(s1, s2, tau), 2e-5);
        }
    }

    #[test]
    fn singular_cases() {
        let st = SwingTwist::from_quat(Quat::IDENTITY, Composition::Intrinsic).unwrap();
        assert_eq!(st, SwingTwist::IDENTITY);
        // Swing of exactly π about z: twist undefined, taken as 0.
        let q = Quat::from_xyzw(0.0, 0.0, 1.0, 0.0);
        let st = SwingTwist::from_quat(q, Composition::Intrinsic).unwrap();
        assert_close(st, SwingTwist::new(0.0, PI, 0.0), EPS);
        // Any q with qs = qy = 0 is a swing of π about (qx, 0, qz).
        let st = SwingTwist::from_quat(Quat::from_xyzw(0.6, 0.0, 0.8, 0.0), Composition::Intrinsic).unwrap();
        assert_close(st, SwingTwist::new(0.6 * PI, 0.8 * PI, 0.0), EPS);
        // Non-unit input is normalised; −q is the same rotation.
        let q = Quat::from_rotation_x(0.4) * Quat::from_rotation_y(0.3);
        let a = SwingTwist::from_quat(q, Composition::Intrinsic).unwrap();
        let b = SwingTwist::from_quat(-q * 3.0, Composition::Intrinsic).unwrap();
        assert_close(a, b, EPS);
        assert_close(a, SwingTwist::new(0.4, 0.0, 0.3), EPS);
    }

    #[test]
    fn q_and_minus_q_give_the_same_maps_at_a_twist_or_swing_of_pi() {
        // qs = 0 (a twist of π, or a swing of π when qy = 0 too): −q flips the sign bit of a zero
        // qs too, and that bit decides.
        let twist_pi = Quat::from_xyzw(0.0, 1.0, 0.0, 0.0);
        let tilted = Quat::from_xyzw(0.3, -0.8, 0.2, 0.0).normalize();
        let swing_pi = Quat::from_xyzw(-0.6, 0.0, 0.8, 0.0);
        let about_z = Quat::from_xyzw(0.0, 0.0, -1.0, 0.0);
        for q in [twist_pi, tilted, swing_pi, about_z] {
            for c in [Composition::Intrinsic, Composition::PaperLiteral] {
                let [a, b] = [q, -q].map(|q| SwingTwist::from_quat(q, c).unwrap().to_array().map(f32::to_bits));
                assert_eq!(a, b, "{q} ({c:?})");
            }
        }
        let st = SwingTwist::from_quat(-twist_pi, Composition::Intrinsic).unwrap();
        assert_close(st, SwingTwist::new(0.0, 0.0, PI), EPS);
        assert!(st.tau > 0.0, "{st:?}");
        let st = SwingTwist::from_quat(swing_pi, Composition::Intrinsic).unwrap();
        assert_close(st, SwingTwist::new(-0.6 * PI, 0.8 * PI, 0.0), EPS);
    }

    #[test]
    fn rejects_nan_inf_and_zero() {
        let c = Composition::Intrinsic;
        assert!(matches!(
            SwingTwist::from_quat(Quat::from_xyzw(f32::NAN, 0.0, 0.0, 1.0), c),
            Err(DecomposeError::NotFinite(_))
        ));
        assert!(matches!(
            SwingTwist::from_quat(Quat::from_xyzw(0.0, f32::INFINITY, 0.0, 1.0), c),
            Err(DecomposeError::NotFinite(_))
        ));
        assert!(matches!(
            SwingTwist::from_quat(Quat::from_xyzw(0.0, 0.0, 0.0, 0.0), c),
            Err(DecomposeError::ZeroLength(_))
        ));
        // Not zero, but too short to name a rotation: the message says which.
        let short = SwingTwist::from_quat(Quat::from_xyzw(0.0, 0.0, 0.0, 3e-11), c).unwrap_err();
        assert!(matches!(short, DecomposeError::ZeroLength(_)));
        assert!(short.to_string().ends_with(" is shorter than 1e-10 and names no rotation"), "{short}");
    }

    #[test]
    fn pure_twist_and_pure_swing_recovered_exactly() {
        for i in -179..=179 {
            let a = (i as f32).to_radians();
            for c in [Composition::Intrinsic, Composition::PaperLiteral] {
                let st = SwingTwist::from_quat(Quat::from_rotation_y(a), c).unwrap();
                assert_eq!((st.s1, st.s2), (0.0, 0.0));
                assert!((st.tau - a).abs() <= 1e-6, "twist {a}: {st:?}");
                let dir = Vec3::new(a.cos(), 0.0, a.sin());
                let swing = Quat::from_axis_angle(dir, 1.2);
                let st = SwingTwist::from_quat(swing, c).unwrap();
                assert_eq!(st.tau, 0.0);
                assert!((st.s1 - 1.2 * dir.x).abs() <= 1e-6 && (st.s2 - 1.2 * dir.z).abs() <= 1e-6);
            }
        }
    }

    #[test]
    fn joint_frame_axes() {
        let down = JointFrame::from_twist_axis(Vec3::new(0.0, -442.9, 0.0));
        assert_eq!(down.align, Quat::from_rotation_z(PI));
        assert!(down.twist_axis().abs_diff_eq(-Vec3::Y, 1e-6));
        assert_eq!(JointFrame::from_twist_axis(Vec3::new(0.0, 7.5, 0.0)).align, Quat::IDENTITY);
        // Near ±y too, the frame's +y is the axis, and a twist about it stays a twist. Past the
        // band about −y, `1 + d·ŷ` cancels: 1.4·10⁻⁴ rad at its edge, as glam's arc gives.
        let near = [1e-6f32, 1e-5, 1e-4, 1e-3, 2e-3].map(|t| (1.0, t, 2e-7));
        let below =
            [(1e-6f32, 2e-7), (1e-5, 2e-7), (1e-4, 2e-7), (1e-3, 2e-7), (2e-3, 1.5e-4)].map(|(t, e)| (-1.0, t, e));
        for (y, tilt, tolerance) in near.into_iter().chain(below) {
            for k in 0..8 {
                let phi = k as f32 * PI / 4.0;
                let d = Vec3::new(tilt.sin() * phi.cos(), y * tilt.cos(), tilt.sin() * phi.sin());
                let f = JointFrame::from_twist_axis(d);
                let off = (f.align * Vec3::Y).cross(f.twist_axis()).length();
                assert!(off < tolerance, "{y} {tilt} {phi}: {off} {f:?}");
                let st = SwingTwist::from_quat_in_frame(Quat::from_axis_angle(d, 0.7), f, Composition::Intrinsic);
                assert_close(st.unwrap(), SwingTwist::new(0.0, 0.0, 0.7), tolerance.max(EPS));
            }
        }
        let fwd = JointFrame::from_twist_axis(Vec3::new(0.0, 0.0, 162.8));
        assert!(fwd.twist_axis().abs_diff_eq(Vec3::Z, 1e-6));
        // A twist about the bone in the joint frame is a rotation about d in the parent frame.
        let q = SwingTwist::new(0.0, 0.0, 0.7).to_quat_in_frame(fwd, Composition::Intrinsic);
        assert!(q.abs_diff_eq(Quat::from_rotation_z(0.7), 1e-6));
        let back = SwingTwist::from_quat_in_frame(q, fwd, Composition::Intrinsic).unwrap();
        assert_close(back, SwingTwist::new(0.0, 0.0, 0.7), EPS);
        assert_eq!(JointFrame::from_twist_axis(Vec3::ZERO), JointFrame::IDENTITY);
        // Any finite length names its direction, short or long past the squared length's range.
        let d = Vec3::new(0.3, -0.5, 0.8);
        let unit = JointFrame::from_twist_axis(d);
        for scale in [1e-30, 1e-22, 1e20, 1e38] {
            let f = JointFrame::from_twist_axis(d * scale);
            assert!(f.twist_axis().abs_diff_eq(unit.twist_axis(), 1e-6), "×{scale}: {f:?}");
        }
    }

    /// A rotation uniform on SO(3) from three uniforms (Shoemake).
    fn shoemake(u1: f32, u2: f32, u3: f32) -> Quat {
        let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
        let (t2, t3) = (std::f32::consts::TAU * u2, std::f32::consts::TAU * u3);
        Quat::from_xyzw(a * t2.sin(), a * t2.cos(), b * t3.sin(), b * t3.cos())
    }

    /// The angle of the rotation `a⁻¹ b`, accurate near zero (no `acos`).
    fn quat_angle_between(a: Quat, b: Quat) -> f32 {
        let d = a.conjugate() * b;
        2.0 * d.xyz().length().atan2(d.w.abs())
    }

    /// The largest round-trip error over 100,000 SO(3)-uniform rotations, both compositions,
    /// printed for the record (`cargo test -p joint-limits round_trip_max_error -- --nocapture`).
    #[test]
    fn round_trip_max_error() {
        let mut rng = <rand_pcg::Pcg64Mcg as rand::SeedableRng>::seed_from_u64(2019);
        for c in [Composition::Intrinsic, Composition::PaperLiteral] {
            let (mut worst_q, mut worst_p, mut n) = (0.0f32, 0.0f32, 0);
            while n < 100_000 {
                let q = shoemake(
                    rand::RngExt::random(&mut rng),
                    rand::RngExt::random(&mut rng),
                    rand::RngExt::random(&mut rng),
                );
                let st = SwingTwist::from_quat(q, c).unwrap();
                if st.swing_angle() >= PI - 1e-2 {
                    continue;
                }
                n += 1;
                let back = st.to_quat(c);
                worst_q = worst_q.max(quat_angle_between(q, back));
                let again = SwingTwist::from_quat(back, c).unwrap();
                worst_p =
                    worst_p.max((again.s1 - st.s1).abs().max((again.s2 - st.s2).abs()).max((again.tau - st.tau).abs()));
            }
            eprintln!(
                "{}: max round-trip error {worst_q:.2e} rad (rotation), {worst_p:.2e} rad (parameters)",
                c.name()
            );
            assert!(worst_q <= 1e-5 && worst_p <= 1e-5);
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 100_000, failure_persistence: None, ..ProptestConfig::default() })]

        #[test]
        fn round_trip_quat(u1 in 0.0f32..1.0, u2 in 0.0f32..1.0, u3 in 0.0f32..1.0, literal: bool) {
            let c = if literal { Composition::PaperLiteral } else { Composition::Intrinsic };
            let q = shoemake(u1, u2, u3);
            let st = SwingTwist::from_quat(q, c).unwrap();
            prop_assume!(st.swing_angle() < PI - 1e-2);
            let back = st.to_quat(c);
            prop_assert!(quat_angle_between(q, back) <= 1e-5, "{q} -> {st:?} -> {back}");
            let again = SwingTwist::from_quat(back, c).unwrap();
            let d = (again.s1 - st.s1).abs().max((again.s2 - st.s2).abs()).max((again.tau - st.tau).abs());
            prop_assert!(d <= 1e-5, "{st:?} -> {again:?}");
        }

        #[test]
        fn round_trip_params(theta in 0.0f32..PI - 1e-2, phi in -PI..PI, tau in -(PI - 2e-3)..(PI - 2e-3), literal: bool) {
            let (s1, s2) = (theta * phi.cos(), theta * phi.sin());
            let c = if literal { Composition::PaperLiteral } else { Composition::Intrinsic };
            let st = SwingTwist::new(s1, s2, tau);
            let back = SwingTwist::from_quat(st.to_quat(c), c).unwrap();
            let d = (back.s1 - s1).abs().max((back.s2 - s2).abs()).max((back.tau - tau).abs());
            prop_assert!(d <= 1e-5, "{st:?} -> {back:?} ({d})");
        }

        #[test]
        fn literal_of_inverse_is_negated_intrinsic(u1 in 0.0f32..1.0, u2 in 0.0f32..1.0, u3 in 0.0f32..1.0) {
            let q = shoemake(u1, u2, u3);
            let lit = SwingTwist::from_quat(q.inverse(), Composition::PaperLiteral).unwrap();
            let intr = SwingTwist::from_quat(q, Composition::Intrinsic).unwrap().negated();
            prop_assume!(intr.swing_angle() < PI - 1e-3);
            let d = (lit.s1 - intr.s1).abs().max((lit.s2 - intr.s2).abs()).max((lit.tau - intr.tau).abs());
            prop_assert!(d <= 1e-5, "{lit:?} vs {intr:?}");
        }

        #[test]
        fn swing_alone_places_the_bone(u1 in 0.0f32..1.0, u2 in 0.0f32..1.0, u3 in 0.0f32..1.0) {
            // Intrinsic: the bone direction q·y depends on the swing only.
            let q = shoemake(u1, u2, u3);
            let st = SwingTwist::from_quat(q, Composition::Intrinsic).unwrap();
            let swing_only = SwingTwist::new(st.s1, st.s2, 0.0).to_quat(Composition::Intrinsic);
            prop_assert!((q * Vec3::Y).abs_diff_eq(swing_only * Vec3::Y, 1e-4));
        }
    }
}
