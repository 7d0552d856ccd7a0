//! The whole-pose kernel behind [`BoundLimits::judge_into`](crate::BoundLimits::judge_into).
//!
//! A pose's joints are independent, so they are decomposed together: `L` joints per SIMD step
//! (the structure-of-arrays loops below vectorise, 16 lanes with AVX-512, 8 with AVX2 or SSE2),
//! branch-free, with the same operations in the same order as
//! [`SwingTwist::from_quat_in_frame`] so every joint's `(s1, s2, τ)` is bit for bit the one a
//! single query gives. Each joint's map is then looked up and its discriminator run, inside one
//! function compiled for the CPU's features so that the joints' work overlaps.

use crate::binding::{BoundJoint, JointVerdict, Judge};
use crate::swing_twist::{SwingTwist, decompose as decompose_parts, length_squared, rotate};
use glam::Quat;

/// The per-joint constants of a bound set, as arrays padded to a multiple of the widest lane
/// count.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct PoseKernel {
    /// `a⁻¹`, the conjugate of each joint frame's alignment, component by component.
    ax: Vec<f32>,
    ay: Vec<f32>,
    az: Vec<f32>,
    aw: Vec<f32>,
    /// `+1` for the intrinsic composition, `−1` for the paper-literal one: the sign of the
    /// cross terms of Eq. (1).
    sign: Vec<f32>,
    /// Each map's grid (`1 / bin_deg`, last bin) and box of bins with intervals
    /// ([`LookupMap::bounds_box`](crate::LookupMap)), to find each joint's cell in SIMD.
    per_deg: Vec<f32>,
    last: Vec<u32>,
    x0: Vec<u32>,
    y0: Vec<u32>,
    w: Vec<u32>,
    h: Vec<u32>,
}

/// The widest lane count used (AVX-512).
const MAX_LANES: usize = 16;

impl PoseKernel {
    pub(crate) fn new(joints: &[BoundJoint]) -> Self {
        let n = joints.len().div_ceil(MAX_LANES) * MAX_LANES;
        let mut k = Self {
            ax: vec![0.0; n],
            ay: vec![0.0; n],
            az: vec![0.0; n],
            aw: vec![1.0; n],
            sign: vec![1.0; n],
            per_deg: vec![1.0; n],
            last: vec![0; n],
            x0: vec![0; n],
            y0: vec![0; n],
            w: vec![0; n],
            h: vec![0; n],
        };
        for (i, j) in joints.iter().enumerate() {
            let a = j.model().frame().align().conjugate();
            (k.ax[i], k.ay[i], k.az[i], k.aw[i]) = (a.x, a.y, a.z, a.w);
            k.sign[i] = j.model().composition().sign();
            let map = j.model().map();
            (k.per_deg[i], k.last[i]) = (map.grid().per_deg(), map.grid().bins() - 1);
            (k.x0[i], k.y0[i], k.w[i], k.h[i]) = map.bounds_box();
        }
        k
    }

    /// Judges the pose `locals` into `out` (cleared first), one verdict per joint of `joints`.
    pub(crate) fn judge(&self, joints: &[BoundJoint], locals: &[Quat], judge: Judge, out: &mut Vec<JointVerdict>) {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                // SAFETY: the CPU has been checked to support AVX-512F (which implies AVX2, FMA).
                return unsafe { x86::avx512(self, joints, locals, judge, out) };
            }
            if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
                // SAFETY: the CPU has been checked to support AVX2 and FMA.
                return unsafe { x86::avx2(self, joints, locals, judge, out) };
            }
        }
        run::<8>(self, joints, locals, judge, out);
    }
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::{BoundJoint, JointVerdict, Judge, PoseKernel, Quat, run};

    #[target_feature(enable = "avx512f,avx2,fma")]
    pub(super) fn avx512(k: &PoseKernel, j: &[BoundJoint], q: &[Quat], judge: Judge, out: &mut Vec<JointVerdict>) {
        run::<16>(k, j, q, judge, out);
    }

    #[target_feature(enable = "avx2,fma")]
    pub(super) fn avx2(k: &PoseKernel, j: &[BoundJoint], q: &[Quat], judge: Judge, out: &mut Vec<JointVerdict>) {
        run::<8>(k, j, q, judge, out);
    }
}

#[inline(always)]
fn run<const L: usize>(
    k: &PoseKernel,
    joints: &[BoundJoint],
    locals: &[Quat],
    judge: Judge,
    out: &mut Vec<JointVerdict>,
) {
    out.clear();
    out.reserve(joints.len());
    for (c, chunk) in joints.chunks(L).enumerate() {
        let base = c * L;
        let mut q = [[0.0f32; L]; 4];
        for (l, j) in chunk.iter().enumerate() {
            let r = locals[j.index()];
            (q[0][l], q[1][l], q[2][l], q[3][l]) = (r.x, r.y, r.z, r.w);
        }
        let a = |v: &[f32]| -> [f32; L] { v[base..base + L].try_into().expect("padded to the lanes") };
        let u = |v: &[u32]| -> [u32; L] { v[base..base + L].try_into().expect("padded to the lanes") };
        let (st, ok) = decompose::<L>(q, [a(&k.ax), a(&k.ay), a(&k.az), a(&k.aw)], a(&k.sign));
        let cells = cells::<L>(&st, a(&k.per_deg), u(&k.last), [u(&k.x0), u(&k.y0), u(&k.w), u(&k.h)]);
        // A plain loop, not an iterator adapter: a closure would be compiled apart from this
        // function's CPU features.
        for (l, j) in chunk.iter().enumerate() {
            let model = j.model();
            // Lanes the batch could not decompose go through the single query (cold: NaN, zero
            // or overlong quaternions), which says `None` for the first two.
            let (st, cell) = if ok[l] {
                (Some(SwingTwist::new(st[0][l], st[1][l], st[2][l])), Some(cells[l]))
            } else {
                (model.swing_twist(locals[j.index()]), None)
            };
            let probability = match (judge, model.discriminator(), st) {
                (Judge::Discriminator, Some(d), Some(st)) => Some(d.probability_inline(st)),
                (Judge::Discriminator, Some(_), None) => Some(0.0),
                _ => None,
            };
            let map_valid = match (st, cell) {
                (Some(st), Some(cell)) => model.map().is_valid_in_cell(cell as usize, st.tau),
                (Some(st), None) => model.map().is_valid(st),
                (None, _) => false,
            };
            out.push(JointVerdict { joint: j.index(), st, map_valid, probability });
        }
    }
}

/// `L` joint-local rotations `(x, y, z, w)` expressed in their joint frames (rotated by the
/// conjugate alignments `a`) and decomposed by Eqs. (1)–(2) with the compositions of `sign`:
/// the swing-twist maps and whether each rotation could be decomposed (finite, non-zero). The
/// same functions as a single query, lane by lane.
#[inline(always)]
fn decompose<const L: usize>(q: [[f32; L]; 4], a: [[f32; L]; 4], sign: [f32; L]) -> ([[f32; L]; 3], [bool; L]) {
    let mut st = [[0.0f32; L]; 3];
    let mut ok = [false; L];
    for l in 0..L {
        let [x, y, z] = rotate([a[0][l], a[1][l], a[2][l], a[3][l]], [q[0][l], q[1][l], q[2][l]]);
        let w = q[3][l];
        let len2 = length_squared(x, y, z, w);
        // A squared length that overflows (a quaternion longer than about 1.8·10¹⁹) is left to
        // the single query, which rescales it.
        ok[l] = x.is_finite() && y.is_finite() && z.is_finite() && w.is_finite() && (1e-20..=f32::MAX).contains(&len2);
        let r = decompose_parts(x, y, z, w, len2.sqrt(), sign[l]);
        (st[0][l], st[1][l], st[2][l]) = (r[0], r[1], r[2]);
    }
    (st, ok)
}

/// Each lane's cell in its map's box of bins (`w · h` outside the box): the binning of
/// `Grid::axis_bin` and `LookupMap::cell`, lane by lane.
#[inline(always)]
fn cells<const L: usize>(st: &[[f32; L]; 3], per_deg: [f32; L], last: [u32; L], b: [[u32; L]; 4]) -> [u32; L] {
    let mut out = [0; L];
    for l in 0..L {
        let bin = |s: f32| {
            let f = ((s.to_degrees() + 180.0) * per_deg[l]).max(0.0).min(last[l] as f32);
            // SAFETY: `max` sends NaN to 0 and the clamp keeps `f` in `[0, last]`, so it is
            // finite and fits an i32 (`as` would add saturation checks that do not vectorise).
            unsafe { f.to_int_unchecked::<i32>() as u32 }
        };
        let (x, y) = (bin(st[0][l]).wrapping_sub(b[0][l]), bin(st[1][l]).wrapping_sub(b[1][l]));
        out[l] = if (x < b[2][l]) & (y < b[3][l]) { y * b[2][l] + x } else { b[2][l] * b[3][l] };
    }
    out
}
