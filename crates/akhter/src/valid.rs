//! The release's `isValid`: local bone frames (`global2local`), spherical bins, and the
//! occupancy and separating-plane tests.

use crate::model::{AkhterModel, BinRule, Part};
use crate::skeleton::{Bone, BoneKind, EDGES, TorsoFrame};
use joint_limits::glam::{DMat3, DVec3, Vec3};

/// Threshold of the release's `getNormal`: a parent bone closer than this to `±a` (both unit)
/// takes its child frame's second axis from `di` instead of `a`.
const PARALLEL: f64 = 1e-4;

/// A direction bin: 0-based indices into the model's grids (the release's `t_j - 1`,
/// `p_j - 1`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Bin {
    /// Azimuth bin: azimuth in `[-180° + k·bin, -180° + (k+1)·bin)`.
    pub azimuth: usize,
    /// Elevation bin: elevation in `[-90° + k·bin, -90° + (k+1)·bin)`.
    pub elevation: usize,
}

/// Why a judged bone is invalid.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum InvalidReason {
    /// A torso-attached bone whose direction bin is not set in its occupancy map.
    OutsideOccupancy,
    /// A conditioned bone whose parent's direction bin has no rule (the release's NaN plane:
    /// the parent was never seen pointing there).
    EmptyParentBin,
    /// A conditioned bone on the wrong side of its parent bin's separating plane.
    BeyondPlane,
    /// A conditioned bone whose projection on the plane's basis leaves the bin's box.
    OutsideBox,
}

/// Why a bone has no verdict.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum NotJudgedReason {
    /// A torso bone: the method never judges it (the release leaves its flag true).
    Torso,
    /// The bone or a frame it needs cannot be computed: coincident points, a torso with
    /// parallel spine and shoulder (or hip) lines, or non-finite coordinates. The release
    /// would fail with an indexing error here.
    Degenerate,
    /// The parent bone's direction could not be computed, so its bin is unknown.
    ParentNotJudged,
}

/// The verdict on one bone.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BoneVerdict {
    /// Within the limits.
    Valid,
    /// Outside the limits, and why.
    Invalid(InvalidReason),
    /// Not judged, and why.
    NotJudged(NotJudgedReason),
}

impl BoneVerdict {
    /// True for [`Self::Valid`].
    #[must_use]
    pub fn is_valid(self) -> bool {
        self == Self::Valid
    }

    /// True for [`Self::Invalid`].
    #[must_use]
    pub fn is_invalid(self) -> bool {
        matches!(self, Self::Invalid(_))
    }
}

/// The verdict on a whole pose.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PoseVerdict {
    /// All 11 judged bones are valid.
    Valid,
    /// At least one bone is invalid.
    Invalid,
    /// No bone is invalid but at least one judged bone could not be judged.
    Undetermined,
}

/// Per-bone verdicts on a pose, with each judged bone's direction and bin in its local frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoneVerdicts {
    verdicts: [BoneVerdict; 16],
    directions: [Option<DVec3>; 16],
    bins: [Option<Bin>; 16],
    frames: [Option<DMat3>; 16],
}

impl BoneVerdicts {
    /// The verdict on `bone`.
    #[must_use]
    pub fn verdict(&self, bone: Bone) -> BoneVerdict {
        self.verdicts[bone as usize]
    }

    /// `bone`'s unit bone vector (towards its parent joint) in its local frame, for a judged
    /// bone whose frame could be computed.
    #[must_use]
    pub fn direction(&self, bone: Bone) -> Option<DVec3> {
        self.directions[bone as usize]
    }

    /// The local frame `bone` was judged in, as a rotation whose columns are its axes in the
    /// pose's coordinates (local = `frameᵀ · global`): a torso frame for a torso-attached
    /// bone, the frame built from the parent bone otherwise.
    #[must_use]
    pub fn frame(&self, bone: Bone) -> Option<DMat3> {
        self.frames[bone as usize]
    }

    /// The bin of [`Self::direction`].
    #[must_use]
    pub fn bin(&self, bone: Bone) -> Option<Bin> {
        self.bins[bone as usize]
    }

    /// Every bone with its verdict, in the release's order.
    pub fn iter(&self) -> impl Iterator<Item = (Bone, BoneVerdict)> + '_ {
        Bone::ALL.iter().map(|&b| (b, self.verdicts[b as usize]))
    }

    /// Number of valid bones (at most 11: torso bones are not counted).
    #[must_use]
    pub fn valid_count(&self) -> usize {
        self.verdicts.iter().filter(|v| v.is_valid()).count()
    }

    /// The verdict on the pose.
    #[must_use]
    pub fn overall(&self) -> PoseVerdict {
        if self.verdicts.iter().any(|v| v.is_invalid()) {
            PoseVerdict::Invalid
        } else if Bone::JUDGED.iter().all(|&b| self.verdict(b).is_valid()) {
            PoseVerdict::Valid
        } else {
            PoseVerdict::Undetermined
        }
    }

    /// The release's `flags`: one per bone, false for an invalid bone and true otherwise
    /// (torso bones included). `None` when a judged bone could not be judged, where the
    /// release would have failed.
    #[must_use]
    pub fn release_flags(&self) -> Option<[bool; 16]> {
        let undetermined = Bone::JUDGED.iter().any(|&b| matches!(self.verdict(b), BoneVerdict::NotJudged(_)));
        (!undetermined).then(|| self.verdicts.map(|v| !v.is_invalid()))
    }
}

/// `x / |x|` as the release computes it (division, so a zero vector gives NaN), with the
/// length of [`length`].
fn unit(x: DVec3) -> DVec3 {
    x / length(x)
}

/// `|x|` as MATLAB's `norm` gives it for any finite size: `sqrt(x² + y² + z²)`, bit for bit,
/// where that sum neither underflows nor overflows, and otherwise the largest component times
/// the length of `x` divided by it (so `1e-160·x` is `1e-160·|x|`, not 0). Zero for a zero
/// vector, NaN for one holding NaN.
pub(crate) fn length(x: DVec3) -> f64 {
    let l = x.length();
    // sqrt(f64::MIN_POSITIVE) ≈ 1.49e-154: from there on the sum of squares is a normal number.
    if (1.5e-154..=1e154).contains(&l) {
        return l;
    }
    let m = x.abs().max_element();
    if m > 0.0 && m.is_finite() { m * (x / m).length() } else { l }
}

/// Classical Gram–Schmidt on three columns, as the release's `gramschmidt`: the first column
/// normalised, each next one with its projections on the previous ones removed, normalised.
/// Degenerate input gives non-finite columns, as in MATLAB.
pub(crate) fn gram_schmidt([c1, c2, c3]: [DVec3; 3]) -> [DVec3; 3] {
    let e1 = unit(c1);
    let e2 = unit(c2 - e1 * e1.dot(c2));
    let e3 = unit(c3 - e1 * e1.dot(c3) - e2 * e2.dot(c3));
    [e1, e2, e3]
}

fn frame_from(u: DVec3, v: DVec3) -> Option<DMat3> {
    let w = unit(u.cross(v));
    let [e1, e2, e3] = gram_schmidt([u, v, w]);
    let m = DMat3::from_cols(e1, e2, e3);
    m.is_finite().then_some(m)
}

/// The bone vectors of a pose, the release's `dS = S(:, edges(:,1)) - S(:, edges(:,2))`:
/// each bone's first point minus its second (pointing towards the parent joint).
#[must_use]
pub fn bone_vectors(pose: &[DVec3; 17]) -> [DVec3; 16] {
    std::array::from_fn(|k| pose[EDGES[k][0] - 1] - pose[EDGES[k][1] - 1])
}

/// A torso frame of a pose, as a rotation whose columns are the frame's axes in the pose's
/// coordinates (local = `frameᵀ · global`). `None` when the torso is degenerate.
///
/// Axes (see [`TorsoFrame`]): `u` from the right to the left shoulder (or hip), `v` along the
/// spine from the thorax to the pelvis made orthogonal to `u`, `w = u × v`, which points
/// backwards for an upright subject.
#[must_use]
pub fn torso_frame(pose: &[DVec3; 17], frame: TorsoFrame) -> Option<DMat3> {
    let ds = bone_vectors(pose);
    torso_frame_of(&ds, frame)
}

fn torso_frame_of(ds: &[DVec3; 16], frame: TorsoFrame) -> Option<DMat3> {
    // The release's `shldr = dS(:,5) - dS(:,2)` and `hip = dS(:,13) - dS(:,9)`.
    let across = match frame {
        TorsoFrame::Shoulders => ds[Bone::RightCollarBone as usize] - ds[Bone::LeftCollarBone as usize],
        TorsoFrame::Hips => ds[Bone::RightPelvis as usize] - ds[Bone::LeftPelvis as usize],
    };
    frame_from(unit(across), unit(ds[Bone::Spine as usize]))
}

/// The frame of a conditioned bone from its parent's bone vector `u` (any length) and the
/// frame `parent_frame` the parent bone was expressed in: the release's
/// `[u, getNormal(R·di, R·a, u), u × v]` through Gram–Schmidt.
fn child_frame(parent_frame: DMat3, u: DVec3, a: DVec3, di: DVec3) -> Option<DMat3> {
    let u = unit(u);
    let ra = parent_frame * a;
    let v = if (u - ra).length() < PARALLEL || (u + ra).length() < PARALLEL {
        unit(u.cross(parent_frame * di))
    } else {
        unit(ra.cross(u))
    };
    frame_from(u, v)
}

/// Azimuth and elevation of a vector in degrees, as MATLAB's `cart2sph` then `rad2deg`:
/// azimuth `atan2(y, x)` in `[-180, 180]`, elevation `atan2(z, hypot(x, y))` in `[-90, 90]`.
/// `None` for a zero or non-finite vector.
#[must_use]
pub fn spherical_deg(x: DVec3) -> Option<(f64, f64)> {
    let r = x.x.hypot(x.y).hypot(x.z);
    if !(r.is_finite() && r > 0.0) {
        return None;
    }
    let to_deg = 180.0 / std::f64::consts::PI;
    Some((to_deg * x.y.atan2(x.x), to_deg * x.z.atan2(x.x.hypot(x.y))))
}

impl AkhterModel {
    /// The bin of a direction (any length), as the release's
    /// `floor((θ + 180)/jmp + 1)`, `floor((φ + 90)/jmp + 1)`. `None` for a zero or
    /// non-finite vector.
    #[must_use]
    pub fn bin(&self, direction: DVec3) -> Option<Bin> {
        let (az, el) = spherical_deg(direction)?;
        let t = ((az + 180.0) / self.bin_deg + 1.0).floor();
        let p = ((el + 90.0) / self.bin_deg + 1.0).floor();
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let (t, p) = (t as usize, p as usize);
        (t >= 1 && t <= self.azimuth_bins && p >= 1 && p <= self.elevation_bins)
            .then(|| Bin { azimuth: t - 1, elevation: p - 1 })
    }

    /// The occupancy map of a torso-attached bone: `Some(set)` where `set(bin)` tells whether
    /// the bin is valid; `None` for other bones.
    #[must_use]
    pub fn occupancy(&self, bone: Bone) -> Option<impl Fn(Bin) -> bool + '_> {
        match &self.parts[bone.judged_index()?] {
            Part::Occupancy(map) => Some(move |b: Bin| {
                b.azimuth < self.azimuth_bins
                    && map.get(b.azimuth + self.azimuth_bins * b.elevation).copied().unwrap_or(false)
            }),
            Part::Rules(_) => None,
        }
    }

    /// The fraction of the unit sphere (by area) where a torso-attached bone's occupancy map
    /// is set; `None` for other bones.
    #[must_use]
    pub fn occupied_sphere_fraction(&self, bone: Bone) -> Option<f64> {
        let Part::Occupancy(map) = &self.parts[bone.judged_index()?] else { return None };
        let step = self.bin_deg.to_radians();
        let mut area = 0.0;
        // The last bin of each axis holds only the edge value (180°, 90°): no area.
        for p in 0..self.elevation_bins - 1 {
            let band =
                (-90.0f64.to_radians() + step * (p + 1) as f64).sin() - (-90.0f64.to_radians() + step * p as f64).sin();
            let set = (0..self.azimuth_bins - 1).filter(|&t| map[t + self.azimuth_bins * p]).count();
            area += band * step * set as f64;
        }
        Some(area / (4.0 * std::f64::consts::PI))
    }

    /// The release's `isValid` on a pose given as 17 points in single precision (see
    /// [`Self::is_valid_f64`]).
    #[must_use]
    pub fn is_valid(&self, pose: &[Vec3; 17]) -> BoneVerdicts {
        self.is_valid_f64(&pose.map(|p| p.as_dvec3()))
    }

    /// The release's `isValid` on a pose: the 17 points in the release's order
    /// ([`crate::Point`]), in any right-handed coordinates and any unit. The method depends only
    /// on bone directions and cross products, so a rotation, translation or scaling of the
    /// pose leaves the verdicts unchanged; a mirror image does not (it swaps front and back).
    #[must_use]
    pub fn is_valid_f64(&self, pose: &[DVec3; 17]) -> BoneVerdicts {
        let ds = bone_vectors(pose);
        let torso = [torso_frame_of(&ds, TorsoFrame::Shoulders), torso_frame_of(&ds, TorsoFrame::Hips)];
        let mut out = BoneVerdicts {
            verdicts: [BoneVerdict::NotJudged(NotJudgedReason::Torso); 16],
            directions: [None; 16],
            bins: [None; 16],
            frames: [None; 16],
        };
        // The release carries the previous loop iteration's frame into `getNormal`; in its
        // visiting order that is always the parent's frame, which is what is used here.
        for bone in Bone::JUDGED {
            let k = bone as usize;
            let (frame, parent_bin) = match bone.kind() {
                BoneKind::TorsoAttached(which) => (torso[which as usize], None),
                BoneKind::Conditioned(parent) => {
                    let p = parent as usize;
                    let frame = out.frames[p]
                        .and_then(|f| child_frame(f, ds[p], self.static_pose.a(), self.static_pose.di(parent)));
                    match out.bins[p] {
                        Some(bin) => (frame, Some(bin)),
                        None => {
                            out.verdicts[k] = BoneVerdict::NotJudged(NotJudgedReason::ParentNotJudged);
                            continue;
                        }
                    }
                }
                BoneKind::Torso => continue,
            };
            out.frames[k] = frame;
            let local = frame.map(|f| f.transpose() * ds[k]);
            let judged = local.and_then(|x| Some((x, self.bin(x)?)));
            let Some((local, bin)) = judged else {
                out.verdicts[k] = BoneVerdict::NotJudged(NotJudgedReason::Degenerate);
                continue;
            };
            out.directions[k] = Some(local / local.x.hypot(local.y).hypot(local.z));
            out.bins[k] = Some(bin);
            out.verdicts[k] = self.judge(bone, bin, parent_bin, local);
        }
        out
    }

    /// The verdict on one bone pointing along `direction` (its bone vector, towards the parent
    /// joint, any length) in its local frame, for sweeping directions as in the papers'
    /// figures.
    ///
    /// For a torso-attached bone `direction` is in its torso frame and `parent_direction` is
    /// ignored. For a conditioned bone, `parent_direction` is the parent bone's vector in the
    /// parent's own local frame (it selects the rule), and `direction` is in the bone's frame
    /// (see [`Self::child_frame_in_parent`] to express it in the parent's frame instead).
    #[must_use]
    pub fn direction_verdict(&self, bone: Bone, parent_direction: Option<DVec3>, direction: DVec3) -> BoneVerdict {
        let parent_bin = match bone.kind() {
            BoneKind::Torso => return BoneVerdict::NotJudged(NotJudgedReason::Torso),
            BoneKind::TorsoAttached(_) => None,
            BoneKind::Conditioned(_) => match parent_direction.and_then(|d| self.bin(d)) {
                Some(bin) => Some(bin),
                None => return BoneVerdict::NotJudged(NotJudgedReason::ParentNotJudged),
            },
        };
        match self.bin(direction) {
            Some(bin) => self.judge(bone, bin, parent_bin, direction),
            None => BoneVerdict::NotJudged(NotJudgedReason::Degenerate),
        }
    }

    /// The local frame of a conditioned bone expressed in its parent's local frame, given the
    /// parent's bone vector there: columns `u` (the parent's direction), `v` (`a × u`
    /// normalised, or `u × di` when `u` is within 1e-4 of `±a`) and `w = u × v`. A bone vector
    /// `x` in the parent's frame is `frameᵀ · x` in the bone's frame. `None` for a bone that
    /// is not conditioned or a degenerate direction.
    #[must_use]
    pub fn child_frame_in_parent(&self, bone: Bone, parent_direction: DVec3) -> Option<DMat3> {
        let BoneKind::Conditioned(parent) = bone.kind() else { return None };
        child_frame(DMat3::IDENTITY, parent_direction, self.static_pose.a(), self.static_pose.di(parent))
    }

    /// The tests of the release's loop body, for a judged bone with local vector `x` in `bin`.
    fn judge(&self, bone: Bone, bin: Bin, parent_bin: Option<Bin>, x: DVec3) -> BoneVerdict {
        let Some(i) = bone.judged_index() else { return BoneVerdict::NotJudged(NotJudgedReason::Torso) };
        match (&self.parts[i], parent_bin) {
            (Part::Occupancy(map), _) => {
                if map[bin.azimuth + self.azimuth_bins * bin.elevation] {
                    BoneVerdict::Valid
                } else {
                    BoneVerdict::Invalid(InvalidReason::OutsideOccupancy)
                }
            }
            (Part::Rules(rules), Some(pb)) => {
                let c = x / x.x.hypot(x.y).hypot(x.z);
                rule_verdict(&rules[pb.azimuth + self.azimuth_bins * pb.elevation], c)
            }
            (Part::Rules(_), None) => BoneVerdict::NotJudged(NotJudgedReason::ParentNotJudged),
        }
    }
}

/// The release's conditioned test for a unit bone vector `c`. Comparisons with NaN are false,
/// as in MATLAB: a bin with a plane but no basis or box accepts every direction on the plane's
/// valid side.
fn rule_verdict(rule: &BinRule, c: DVec3) -> BoneVerdict {
    let [n1, n2, n3, d] = rule.plane;
    if rule.plane.iter().any(|x| x.is_nan()) {
        return BoneVerdict::Invalid(InvalidReason::EmptyParentBin);
    }
    if n1 * c.x + n2 * c.y + n3 * c.z + d > 0.0 {
        return BoneVerdict::Invalid(InvalidReason::BeyondPlane);
    }
    let u1 = rule.axes[0].dot(c);
    let u2 = rule.axes[1].dot(c);
    let [lo1, hi1, lo2, hi2] = rule.bounds;
    if u1 < lo1 || u1 > hi1 || u2 < lo2 || u2 > hi2 {
        BoneVerdict::Invalid(InvalidReason::OutsideBox)
    } else {
        BoneVerdict::Valid
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spherical_matches_cart2sph() {
        let (az, el) = spherical_deg(DVec3::new(0.0, 1.0, 0.0)).unwrap();
        assert!((az - 90.0).abs() < 1e-12 && el.abs() < 1e-12);
        let (az, el) = spherical_deg(DVec3::new(-1.0, 0.0, 0.0)).unwrap();
        assert!((az - 180.0).abs() < 1e-12 && el.abs() < 1e-12);
        let (_, el) = spherical_deg(DVec3::new(1.0, 0.0, -1.0)).unwrap();
        assert!((el + 45.0).abs() < 1e-12);
        assert_eq!(spherical_deg(DVec3::ZERO), None);
        assert_eq!(spherical_deg(DVec3::new(f64::NAN, 0.0, 1.0)), None);
    }

    #[test]
    fn gram_schmidt_orthonormalises_in_column_order() {
        let [e1, e2, e3] =
            gram_schmidt([DVec3::new(2.0, 0.0, 0.0), DVec3::new(1.0, 1.0, 0.0), DVec3::new(1.0, 1.0, 1.0)]);
        assert_eq!(e1, DVec3::X);
        assert!((e2 - DVec3::Y).length() < 1e-15);
        assert!((e3 - DVec3::Z).length() < 1e-15);
        let [_, bad, _] = gram_schmidt([DVec3::X, DVec3::X * 3.0, DVec3::Z]);
        assert!(!bad.is_finite());
    }

    #[test]
    fn torso_frame_axes_point_left_down_back() {
        // An upright subject in our convention: y up, facing +z, its left along +x.
        let mut pose = [DVec3::ZERO; 17];
        pose[1] = DVec3::new(0.0, 4.0, 0.0);
        pose[2] = DVec3::new(2.0, 4.5, 0.0);
        pose[5] = DVec3::new(-2.0, 4.5, 0.0);
        let f = torso_frame(&pose, TorsoFrame::Shoulders).unwrap();
        assert!((f.x_axis - DVec3::X).length() < 1e-12, "u is the subject's left");
        assert!((f.y_axis + DVec3::Y).length() < 1e-12, "v runs down the spine");
        assert!((f.z_axis + DVec3::Z).length() < 1e-12, "w points backwards");
        assert_eq!(torso_frame(&[DVec3::ZERO; 17], TorsoFrame::Hips), None);
    }
}
