//! Projection onto learned limits: the nearest valid rotation to an invalid one.
//!
//! # The look-up map
//! A map's valid region is a union of *cells*: a swing bin (a rectangle of `(s1, s2)`, radians)
//! times one of its twist intervals. For each cell the candidate is the query's swing clamped
//! into the bin's rectangle with the twist that is best for that swing, clamped into the
//! interval: for a fixed swing `S'` the distance to `S'·T(τ')` depends on `τ'` only through the
//! circular distance between `τ'` and `τ* = 2·atan2(p_y, p_w)`, `p = S'⁻¹·q` (`q·S'⁻¹` for the
//! paper-literal composition), so the best `τ'` in `[lo, hi]` is `τ*` if it lies inside, else
//! the endpoint circularly nearer to it (this handles the twist wrap at ±π). Candidates are
//! judged by the true geodesic angle `2·acos(|q·q'|)`, and the answer is the best candidate
//! over all cells: [`LookupMap::project`] is exact over the cells' candidates, up to the inward
//! nudges below and to `f32`: `|q·q'|` is compared in `f32`, whose steps near 1 (6·10⁻⁸) order
//! two candidates closer than about 10⁻³ rad to the query only to within about 2·10⁻⁴ rad of
//! each other (an error of 0.01° in the angle moved, never in validity).
//!
//! ## The search and its bound
//! Cells are not scanned one by one. For a region of swing with centre `c` and radius `ρ` (the
//! half-diagonal of its rectangle of `(s1, s2)`) and twist hull `[lo, hi]`, let
//! `p = S(c)⁻¹·q` (`q·S(c)⁻¹` for the literal composition). Then `|(p_w, p_y)| = cos(β/2)`, with
//! `β` the angle between the query's bone direction and the centre's; and every swing of the
//! region is a rotation within `ρ` of `S(c)` (the exponential map is 1-Lipschitz), so over the
//! region `β` shrinks by at most `ρ` (the bone chart is 1-Lipschitz too) and `p` moves by at most
//! `2·sin(ρ/4)`, which turns the best twist `2·atan2(p_y, p_w)` by at most
//! `κ = 2·asin(2·sin(ρ/4)/|(p_w, p_y)|)`. With `Δ` the circular distance from that twist to the
//! hull, no rotation of the region comes nearer than
//! `|q·r| ≤ cos(max(0, β − ρ)/2)·cos(max(0, Δ − κ)/2)`.
//!
//! A map's bins are grouped in a tree of blocks (32 × 32 bins), tiles (8 × 8) and quads
//! (4 × 2), each node bounded so over its bins. A query first evaluates its own bin's quad (or,
//! when its bin holds no cell, the quads of the cells in the nearest ring of bins around it, up
//! to two bins away), so that pruning starts from a close candidate. If that candidate is `δ`
//! away and `θ + δ < 2.5` (`θ = |(s1, s2)|`), no better cell can lie farther than
//! `δ·(θ + δ)/sin(θ + δ)` from the query's swing in the `(s1, s2)` plane: a rotation within `δ`
//! moves the bone direction by at most `δ` (for the literal composition, the direction
//! `q⁻¹·ŷ`, which depends on the swing alone), and the swing chart is the azimuthal equidistant
//! projection about `ŷ`, stretched by at most `θ/sin θ`. When the tiles that hold the bins of
//! that disk's bounding square are at most 3 × 3, only they are searched. Otherwise the search goes depth first from the top:
//! among a node's children first into the one nearest by the same score at its centre, then
//! into every other whose bound beats the best candidate found; it evaluates the candidates of
//! a quad's bins exactly, 8 at a time. The result is the brute-force answer over all cells;
//! only the work differs.
//!
//! The bound is loose by the node's radius and ignores how the twist hull is spread over the
//! node's swings; it is weakest for a query whose bone direction is near a node's centre but
//! whose twist is far from every interval (all nearby nodes pass the swing part). Near a swing
//! of π both terms weaken: `|(p_w, p_y)|` → 0 makes `κ` large (at `2·sin(ρ/4) ≥ |(p_w, p_y)|` the
//! twist part is dropped) and the chart crowds many bins near the bone direction `−ŷ`; the
//! bound stays valid there, only less selective.
//!
//! ## Nudges
//! A candidate on a bin's upper edge would bin into the next bin, and `f32` round trips move a
//! parameter by up to 10⁻⁵ rad: candidates are taken inside each rectangle and interval by
//! [`PROJECTION_EDGE`] (5·10⁻⁵ rad), and inside the swing disk by [`PROJECTION_RIM`]
//! (10⁻³ rad, where the twist is ill-conditioned); intervals and bins narrower than
//! [`PROJECTION_MIN_WIDTH`] are not targets. The answer is checked against the map before it is
//! returned; should a round trip still leave it outside, it is moved towards the middle of its
//! cell and checked again.
//!
//! # The discriminator
//! [`JointModel::project`](crate::JointModel::project) with [`Judge::Discriminator`] starts
//! from the map's answer: if the discriminator accepts it, the point nearest the query along
//! the geodesic from the query to it where the discriminator accepts is returned (found by a
//! scan of 8 steps and bisections to [`PROJECTION_EDGE`], the accepting end kept, then taken
//! [`PROJECTION_EDGE`] further along if the discriminator still accepts there, so that an `f32`
//! round trip through an engine's frames does not leave it just outside); if it does not, a few Newton
//! steps on the discriminator's logit along its gradient ([`Score`]) are tried from there. If
//! neither finds a rotation the discriminator accepts, the map's answer is returned and the
//! result says so ([`Outcome::MapOnly`]): the answer is then valid by the map, not by the
//! network.

use crate::binding::{BoundLimits, Judge};
use crate::fast_math;
use crate::limits::JointModel;
use crate::lookup_map::LookupMap;
use crate::swing_twist::{Composition, DecomposeError, SwingTwist, near_unit, normalized};
use glam::{Quat, Vec3};

use std::fmt;
use std::sync::{Arc, OnceLock};

/// How far inside a bin's rectangle and a twist interval a candidate is taken, and past the
/// discriminator's boundary along the geodesic, radians.
pub const PROJECTION_EDGE: f32 = 5e-5;
/// How far inside the swing disk `|(s1, s2)| ≤ π` a candidate is taken, radians.
pub const PROJECTION_RIM: f32 = 1e-3;
/// Twist intervals and bin sides narrower than this (4·[`PROJECTION_EDGE`], 0.011°) are not
/// projection targets: shrunk by the edge nudge on both sides, they would leave less room than a
/// safe margin over `f32` round trips.
pub const PROJECTION_MIN_WIDTH: f32 = 4.0 * PROJECTION_EDGE;

/// What a projection did.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Outcome {
    /// The rotation was valid and is returned unchanged (bit for bit).
    Unchanged,
    /// The rotation was invalid and was moved onto the limits: the result is valid by the
    /// judge asked for.
    Projected,
    /// The discriminator was asked for, but no rotation it accepts was found from the map's
    /// answer; the map's answer is returned (valid by the map, not by the network): the input
    /// normalised if the map accepts it.
    MapOnly,
}

/// The result of projecting one rotation onto a joint's limits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Projection {
    /// The projected rotation, in the frame of the input (a joint's local rotation for
    /// [`JointModel::project`], the map's joint frame for [`LookupMap::project`]): when moved,
    /// unit length and in the input's hemisphere (`q · q' ≥ 0`); when
    /// [`Outcome::Unchanged`], the input itself, at its own length.
    pub rotation: Quat,
    /// The geodesic angle between the input and [`Self::rotation`], radians in `[0, π]`.
    pub angle: f32,
    /// What the projection did.
    pub outcome: Outcome,
}

impl Projection {
    /// Whether the judge asked for did not accept the input: [`Outcome::Projected`] or
    /// [`Outcome::MapOnly`]. A `MapOnly` answer counts even where the map accepted the input and
    /// its rotation is the input normalised, at an angle of 0.
    #[must_use]
    pub fn moved(&self) -> bool {
        self.outcome != Outcome::Unchanged
    }
}

/// Why a rotation could not be projected.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ProjectError {
    /// The quaternion is NaN, infinite or shorter than 10⁻¹⁰ and names no rotation.
    NotARotation(DecomposeError),
    /// The limits accept no rotation at all (a map without a valid bin).
    EmptyLimits,
}

impl fmt::Display for ProjectError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NotARotation(e) => write!(f, "cannot project: {e}"),
            Self::EmptyLimits => {
                f.write_str("cannot project: the limits accept no rotation (the map has no valid bin)")
            }
        }
    }
}

/// Every message already holds the text of the error it wraps, so none is given as the
/// source: a caller printing the chain (`{:#}` in `anyhow`) shows each cause once.
impl std::error::Error for ProjectError {}

/// The search tables of a map, built on its first projection and shared by its clones.
#[derive(Default)]
pub(crate) struct ProjectionCache(OnceLock<Arc<search::Tables>>);

impl Clone for ProjectionCache {
    fn clone(&self) -> Self {
        let cell = OnceLock::new();
        if let Some(t) = self.0.get() {
            // A fresh cell: cannot be set already.
            let _ = cell.set(Arc::clone(t));
        }
        Self(cell)
    }
}

/// Two maps are equal by their contents; whether one has built its search tables yet does not
/// matter.
impl PartialEq for ProjectionCache {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl fmt::Debug for ProjectionCache {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(if self.0.get().is_some() { "ProjectionCache(built)" } else { "ProjectionCache(empty)" })
    }
}

/// The angle between two rotations, radians in `[0, π]`: `2·atan2(|v|, |w|)` of `a⁻¹·b`
/// (accurate near 0, unlike `2·acos(|a·b|)`, which it equals for unit quaternions).
///
/// Neither length changes the angle while `a⁻¹·b` stays a normal `f32`: for lengths whose
/// product lies between about 10⁻¹⁹ and 10¹⁹ (unit quaternions, as the projections give,
/// always).
#[must_use]
pub fn angle_between_rotations(a: Quat, b: Quat) -> f32 {
    let d = a.conjugate() * b;
    2.0 * d.xyz().length().atan2(d.w.abs())
}

/// `q` normalised, or the reason it names no rotation.
fn unit(q: Quat) -> Result<Quat, ProjectError> {
    normalized(q).map_err(ProjectError::NotARotation)
}

/// `p` flipped into the hemisphere of `q`.
fn same_hemisphere(p: Quat, q: Quat) -> Quat {
    if p.dot(q) < 0.0 { -p } else { p }
}

impl LookupMap {
    fn tables(&self) -> &search::Tables {
        self.projection_cache().0.get_or_init(|| Arc::new(search::Tables::build(self)))
    }

    /// The map's projection of `q`, a rotation in the map's joint frame decomposed with
    /// `composition` (any length, `q` and `−q` alike): `q` itself if the map accepts it (Eq. 6),
    /// else the best candidate over the map's cells (see the module docs), valid by the map.
    ///
    /// The first call builds the map's search tables (about 120 bytes per bin that allows a
    /// twist; a few milliseconds for the largest shipped map); clones share them.
    ///
    /// # Errors
    /// [`ProjectError::NotARotation`] for a NaN, infinite or zero `q`;
    /// [`ProjectError::EmptyLimits`] for a map that accepts nothing.
    pub fn project(&self, q: Quat, composition: Composition) -> Result<Projection, ProjectError> {
        let input = q;
        let q = unit(q)?;
        // Valid exactly as `is_valid(SwingTwist::from_quat(input))` says, bit for bit.
        if SwingTwist::from_quat(input, composition).is_ok_and(|st| self.is_valid(st)) {
            return Ok(Projection { rotation: input, angle: 0.0, outcome: Outcome::Unchanged });
        }
        let st = SwingTwist::from_unit_quat(q, composition);
        let accept = |r: Quat| SwingTwist::from_quat(r, composition).is_ok_and(|s| self.is_valid(s));
        let r = self.project_invalid(q, st, composition, |c| c.to_quat(composition), accept)?;
        let rotation = same_hemisphere(r, q);
        Ok(Projection { rotation, angle: angle_between_rotations(q, rotation), outcome: Outcome::Projected })
    }

    /// The map's answer for an invalid unit `q` (in the map's frame) with maps `st`: the best
    /// candidate, turned into the caller's frame by `place` and checked by `accept`; moved
    /// towards the middle of its cell until `accept` holds.
    pub(crate) fn project_invalid(
        &self,
        q: Quat,
        st: SwingTwist,
        composition: Composition,
        place: impl Fn(SwingTwist) -> Quat,
        accept: impl Fn(Quat) -> bool,
    ) -> Result<Quat, ProjectError> {
        let tables = self.tables();
        let best = tables.search(q, st.s1, st.s2, composition).ok_or(ProjectError::EmptyLimits)?;
        let mut last = Quat::IDENTITY;
        for t in [0.0, 0.02, 0.1, 0.5, 1.0] {
            last = place(tables.candidate(&best, q, st.s1, st.s2, composition, t)).normalize();
            if accept(last) {
                return Ok(last);
            }
        }
        // The middle of a cell is valid unless its interval is narrower than f32 resolves.
        Ok(last)
    }
}

/// The discriminator's logit, its gradient and what they mean for a prior.
///
/// `logit` is `z`, with `p(valid) = σ(z)` and `z ≥ 0` valid. As a prior in an optimisation
/// (inverse kinematics, pose estimation) add `λ·softplus(−z) = −λ·log σ(z)` to the cost: its
/// gradient is `−λ·(1 − σ(z))·∇z` ([`Self::log_probability_gradient`] is `(1 − σ(z))·∇z`),
/// nearly zero well inside the limits and `−λ·∇z` outside. The network is smooth (tanh) or
/// piecewise linear (ReLU: the gradient jumps where a hidden unit turns on).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Score {
    /// The logit `z`.
    pub logit: f32,
    /// `∂z/∂(s1, s2, τ)`, per radian, in the joint frame and the model's composition.
    pub d_swing_twist: [f32; 3],
    /// `∂z/∂ω` for the perturbed rotation `q·exp(ω/2)` (the quaternion of the rotation vector
    /// `ω`, applied on the right), `ω` in the joint's own local frame (the frame `q` rotates
    /// into its parent's), per radian. The same perturbation applied on the left, `exp(ω_p/2)·q`
    /// with `ω_p` in the parent's frame, has gradient `R(q)·d_rotation`.
    pub d_rotation: Vec3,
}

impl Score {
    /// `σ(z)`, the probability that the rotation is valid.
    #[must_use]
    pub fn probability(&self) -> f32 {
        fast_math::sigmoid(self.logit)
    }

    /// `log σ(z) = −softplus(−z)`, computed without overflow.
    #[must_use]
    pub fn log_probability(&self) -> f32 {
        let z = self.logit;
        z.min(0.0) - (-z.abs()).exp().ln_1p()
    }

    /// `∂ log σ(z) / ∂ω = (1 − σ(z))·∇_ω z`: the gradient of [`Self::log_probability`] with
    /// respect to the rotation, as [`Self::d_rotation`].
    #[must_use]
    pub fn log_probability_gradient(&self) -> Vec3 {
        self.d_rotation * fast_math::sigmoid(-self.logit)
    }
}

/// `(s1, s2, τ)` of the quaternion `q` (any sign) and their derivatives along the three
/// tangent directions `dq_j = ½·q·(0, e_j)` (right perturbations about the frame's axes):
/// `d[j] = ∂(s1, s2, τ)/∂ω_j`. Neither depends on `q`'s length, but far from unit length the
/// powers of `1/|(q_w, q_y)|`, up to the fifth, leave `f32`'s range (a length of 4·10¹⁸ gives
/// NaN): callers pass a squared length in `[1, 4)` ([`near_unit`]). `None` within 10⁻³ of a
/// swing of π (`|(q_w, q_y)| < 10⁻³·|q|`), where the twist is undefined and the maps jump.
///
/// Inlined into [`JointModel::score`], its one caller: left as a call (as `codegen-units`
/// partitioning may decide), it made a score a third slower.
#[inline(always)]
pub(crate) fn swing_twist_jacobian(q: Quat, sign: f32) -> Option<([f32; 3], [[f32; 3]; 3])> {
    // By the sign bit, as the decomposition canonicalises: q and −q alike at q_w = ±0 too.
    let q = if q.w.is_sign_negative() { -q } else { q };
    let (x, y, z, w) = (q.x, q.y, q.z, q.w);
    let c2 = w * w + y * y;
    let n2 = x * x + z * z;
    let c = c2.sqrt();
    if c2 < 1e-6 * (c2 + n2) {
        return None;
    }
    let n = n2.sqrt();
    // One division: every other quotient multiplies by a power of 1/c.
    let ic = 1.0 / c;
    let (ic2, r) = (ic * ic, n * ic);
    let ic3 = ic2 * ic;
    // h(r) = atan(r)/r and ψ(r) = h'(r)/r = (1/(1 + r²) − h)/r², by series for small r.
    let r2 = r * r;
    let (h, psi) = if r < 1e-2 {
        (1.0 - r2 / 3.0 + r2 * r2 / 5.0, -2.0 / 3.0 + 0.8 * r2 - r2 * r2 * 6.0 / 7.0)
    } else {
        let ir2 = c2 / n2;
        // c/n runs beside atan2 rather than after it.
        let h = fast_math::atan2(n, c) * (c / n);
        (h, (c2 / (c2 + n2) - h) * ir2)
    };
    let k = 2.0 * h * ic2;
    let sx = w * x + sign * (y * z);
    let sz = w * z - sign * (y * x);
    let st = [k * sx, k * sz, 2.0 * fast_math::atan2(y, w)];
    // Along the tangent direction ½·q·(0, e_j), components (x, y, z, w). Called directly:
    // through `array::map` the closure stayed a call per direction.
    let along = |[dx, dy, dz, dw]: [f32; 4]| {
        let [dx, dy, dz, dw] = [0.5 * dx, 0.5 * dy, 0.5 * dz, 0.5 * dw];
        let dc = (w * dw + y * dy) * ic;
        let xz = x * dx + z * dz;
        let dk = -4.0 * h * dc * ic3 + 2.0 * ic2 * (psi * xz * ic2 - psi * n2 * dc * ic3);
        let dsx = x * dw + w * dx + sign * (z * dy + y * dz);
        let dsz = z * dw + w * dz - sign * (x * dy + y * dx);
        [dk * sx + k * dsx, dk * sz + k * dsz, 2.0 * (w * dy - y * dw) * ic2]
    };
    Some((st, [along([w, z, -y, -x]), along([-z, w, x, -y]), along([y, -x, w, -z])]))
}

impl JointModel {
    /// The discriminator's score of `local` (the joint's rotation relative to its parent, any
    /// length, `q` and `−q` alike) with its gradients (see [`Score`]).
    ///
    /// `None` without a discriminator, for a NaN, infinite or zero quaternion, and within
    /// about 0.1° of a swing of π, where the swing-twist maps are discontinuous.
    #[must_use]
    pub fn score(&self, local: Quat) -> Option<Score> {
        let d = self.discriminator()?;
        let frame = self.frame();
        let joint = frame.to_joint(near_unit(local).ok()?);
        let (st, jac) = swing_twist_jacobian(joint, self.composition().sign())?;
        let (logit, g) = d.logit_and_gradient(SwingTwist::new(st[0], st[1], st[2]));
        let dot = |[a, b, c]: [f32; 3]| a * g[0] + b * g[1] + c * g[2];
        let g_joint = Vec3::new(dot(jac[0]), dot(jac[1]), dot(jac[2]));
        // q·exp(ω) in the joint's local frame is q'·exp(a⁻¹ω) in the joint frame (q' = a⁻¹qa):
        // the gradient in local axes is a·(the gradient in joint-frame axes).
        Some(Score { logit, d_swing_twist: g, d_rotation: frame.align() * g_joint })
    }

    /// The nearest valid rotation to `local` (the joint's rotation relative to its parent, any
    /// length, `q` and `−q` alike) under this joint's limits judged by `judge`, in the joint's
    /// local frame and `local`'s hemisphere (see the module docs for the method and its
    /// guarantees). A joint without a discriminator is judged by its map either way.
    ///
    /// # Errors
    /// [`ProjectError`] for a NaN, infinite or zero `local`, or a map that accepts nothing.
    pub fn project(&self, local: Quat, judge: Judge) -> Result<Projection, ProjectError> {
        let q = unit(local)?;
        let frame = self.frame();
        let comp = self.composition();
        let joint = frame.to_joint(q);
        let net = match (judge, self.discriminator()) {
            (Judge::Discriminator, Some(d)) => Some(d),
            _ => None,
        };
        let valid_by_map = |r: Quat| self.swing_twist(r).is_some_and(|s| self.map().is_valid(s));
        // Validity is judged as `is_valid(local)` judges it, bit for bit, so that a rotation
        // it accepts comes back unchanged.
        let as_given = self.swing_twist(local).ok_or(ProjectError::NotARotation(DecomposeError::NotFinite(local)))?;
        // The search takes the same maps (of `local` rather than of `joint`: equal up to
        // rounding, which its answer does not depend on beyond the stated tolerance).
        let st = as_given;
        let Some(d) = net else {
            if self.map().is_valid(as_given) {
                return Ok(Projection { rotation: local, angle: 0.0, outcome: Outcome::Unchanged });
            }
            let r = self.map().project_invalid(joint, st, comp, |c| c.to_quat_in_frame(frame, comp), valid_by_map)?;
            let rotation = same_hemisphere(r, q);
            return Ok(Projection {
                rotation,
                angle: angle_between_rotations(q, rotation),
                outcome: Outcome::Projected,
            });
        };
        let logit = |r: Quat| self.swing_twist(r).map_or(f32::NEG_INFINITY, |s| d.logit(s));
        if d.logit(as_given) >= 0.0 {
            return Ok(Projection { rotation: local, angle: 0.0, outcome: Outcome::Unchanged });
        }
        let on_map = if self.map().is_valid(as_given) {
            q
        } else {
            same_hemisphere(
                self.map().project_invalid(joint, st, comp, |c| c.to_quat_in_frame(frame, comp), valid_by_map)?,
                q,
            )
        };
        let found = if logit(on_map) >= 0.0 {
            Some(first_accepted(q, on_map, &logit))
        } else {
            self.newton_to_valid(on_map, &logit).map(|g| first_accepted(q, same_hemisphere(g, q), &logit))
        };
        let (rotation, outcome) = match found {
            Some(r) => (r, Outcome::Projected),
            None => (on_map, Outcome::MapOnly),
        };
        Ok(Projection { rotation, angle: angle_between_rotations(q, rotation), outcome })
    }

    /// Up to 12 Newton steps on the logit from `start` along its tangent gradient (each at most
    /// 0.25 rad, aiming a little inside, at `z = 0.1`): the first rotation the discriminator
    /// accepts.
    fn newton_to_valid(&self, start: Quat, logit: &impl Fn(Quat) -> f32) -> Option<Quat> {
        let mut q = start;
        for _ in 0..12 {
            let score = self.score(q)?;
            let g = score.d_rotation;
            let g2 = g.length_squared();
            // A flat (or NaN) gradient gives no direction to step in.
            if g2.is_nan() || g2 <= 1e-12 {
                return None;
            }
            let mut step = g * ((0.1 - score.logit) / g2);
            let len = step.length();
            if len > 0.25 {
                step *= 0.25 / len;
            }
            q = (q * Quat::from_scaled_axis(step)).normalize();
            if logit(q) >= 0.0 {
                return Some(q);
            }
        }
        None
    }
}

/// The point of the geodesic from `from` (rejected) to `to` (accepted) nearest `from` where
/// `logit ≥ 0`: a scan of 8 steps, then bisections (at most 16) until the bracket is shorter
/// than [`PROJECTION_EDGE`], then the bracket's accepted end taken [`PROJECTION_EDGE`] further
/// along if that is accepted too (`to` itself if that would reach it). Always an accepted
/// rotation, and within 2·[`PROJECTION_EDGE`] of the first accepted point (16 bisections
/// reach the margin on any geodesic up to π).
///
/// The step past the boundary is the margin the map's candidates get inside their cells: a
/// point on the boundary itself (`logit` about 10⁻⁶) is rejected again after an `f32` round
/// trip through another frame, as an engine's; bisecting finer than that margin would not
/// move the answer.
fn first_accepted(from: Quat, to: Quat, logit: &impl Fn(Quat) -> f32) -> Quat {
    let at = |t: f32| from.slerp(to, t).normalize();
    let edge = PROJECTION_EDGE / angle_between_rotations(from, to);
    let (mut lo, mut hi, mut hi_q) = (0.0f32, 1.0f32, to);
    for i in 1..8 {
        let t = i as f32 / 8.0;
        let r = at(t);
        if logit(r) >= 0.0 {
            (hi, hi_q) = (t, r);
            break;
        }
        lo = t;
    }
    for _ in 0..16 {
        if hi - lo <= edge {
            break;
        }
        let mid = 0.5 * (lo + hi);
        let r = at(mid);
        if logit(r) >= 0.0 {
            (hi, hi_q) = (mid, r);
        } else {
            lo = mid;
        }
    }
    if hi + edge >= 1.0 {
        return to;
    }
    let r = at(hi + edge);
    if logit(r) >= 0.0 { r } else { hi_q }
}

/// One bound joint's projection in a [`PoseProjection`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointProjection {
    /// The joint's index in the skeleton.
    pub joint: usize,
    /// The projection, or why the joint's rotation could not be projected (it is then left as
    /// it was).
    pub result: Result<Projection, ProjectError>,
}

impl JointProjection {
    /// The angle the joint moved, radians (0 where it did not, or could not be projected).
    #[must_use]
    pub fn angle(&self) -> f32 {
        self.result.map_or(0.0, |p| p.angle)
    }

    /// Whether the joint was projected and [`Projection::moved`] (a rotation the judge did not
    /// accept).
    #[must_use]
    pub fn moved(&self) -> bool {
        self.result.is_ok_and(|p| p.moved())
    }
}

/// A whole pose projected onto bound limits ([`BoundLimits::project_into`]): the projected
/// local rotations of every skeleton joint, and per bound joint what moved.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PoseProjection {
    rotations: Vec<Quat>,
    joints: Vec<JointProjection>,
}

impl PoseProjection {
    /// The projected pose: one local rotation per skeleton joint (joints without limits, and
    /// joints that could not be projected, as given).
    #[must_use]
    pub fn rotations(&self) -> &[Quat] {
        &self.rotations
    }

    /// Every bound joint's projection, in skeleton order.
    #[must_use]
    pub fn joints(&self) -> &[JointProjection] {
        &self.joints
    }

    /// The bound joints that moved ([`JointProjection::moved`]).
    pub fn moved(&self) -> impl Iterator<Item = &JointProjection> + '_ {
        self.joints.iter().filter(|j| j.moved())
    }

    /// The joint that moved most and its angle in radians, if any moved.
    #[must_use]
    pub fn largest(&self) -> Option<(usize, f32)> {
        self.moved().map(|j| (j.joint, j.angle())).fold(None, |m, (j, a)| match m {
            Some((_, b)) if b >= a => m,
            _ => Some((j, a)),
        })
    }

    /// The bound joints that could not be projected (NaN or zero rotations, empty maps).
    pub fn failed(&self) -> impl Iterator<Item = &JointProjection> + '_ {
        self.joints.iter().filter(|j| j.result.is_err())
    }
}

impl BoundLimits {
    /// Projects every bound joint of a pose onto its limits by `judge`
    /// ([`JointModel::project`]) into `out`, reusing its storage: no allocation once `out` has
    /// held a projection of this skeleton (apart from each map's search tables, built once on
    /// its first projection).
    ///
    /// `locals[j]` is skeleton joint `j`'s rotation relative to its parent (any length, `q` and
    /// `−q` alike); `out.rotations()` is the projected pose.
    ///
    /// # Panics
    /// If `locals` does not hold one rotation per skeleton joint ([`Self::skeleton_len`]).
    pub fn project_into(&self, locals: &[Quat], judge: Judge, out: &mut PoseProjection) {
        assert_eq!(
            locals.len(),
            self.skeleton_len(),
            "a pose of {} rotations for a skeleton of {} joints",
            locals.len(),
            self.skeleton_len()
        );
        out.rotations.clear();
        out.rotations.extend_from_slice(locals);
        out.joints.clear();
        for joint in self.joints() {
            let j = joint.index();
            let result = joint.model().project(locals[j], judge);
            if let Ok(p) = result {
                out.rotations[j] = p.rotation;
            }
            out.joints.push(JointProjection { joint: j, result });
        }
    }
}

mod search;
#[cfg(test)]
mod tests;
