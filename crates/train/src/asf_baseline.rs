//! The hand-made per-channel limits of a CMU ASF file (`limits` of each bone's `dof`) as a
//! baseline beside learned limits, for `train eval --asf`.
//!
//! A bone's AMC angles are Euler angles about its own axes: with `C` the bone's `axis` (world
//! axes to bone axes), a local rotation `q` in world-aligned rest axes is `C · M · C⁻¹`, and the
//! ASF limits bound the angles of `M` in the bone's channel order ([`AsfSkeleton::local_rotation`]).
//! A rotation is within the limits when *some* Euler decomposition of `M` has every angle within
//! its channel's range: for three channels there are two, `(a, b, c)` with the middle angle in
//! `[−90°, 90°]` and `(a + 180°, 180° − b, c + 180°)`. The CMU exp-map joints turn in the ASF's
//! world-aligned rest axes, so an exp-map joint is judged by its ASF bone (`CMU_EXPMAP_ASF_BONES`);
//! a joint of an ASF/AMC data set by the bone of its own name; Human3.6M data only once retargeted
//! into the CMU exp-map skeleton. Only bones with three rotation
//! channels take part, as only three-DoF joints have learned limits.

use anyhow::{Context, Result};
use joint_limits::glam::{EulerRot, Quat};
use joint_limits::{AsfSkeleton, KnownSkeleton, Skeleton, shown_path};
use std::f32::consts::PI;
use std::path::Path;

/// The CMU exp-map skeleton's three-DoF joints and the ASF bones they are (the bone starting at
/// the joint).
pub const CMU_EXPMAP_ASF_BONES: [(&str, &str); 10] = [
    ("LeftUpLeg", "lfemur"),
    ("RightUpLeg", "rfemur"),
    ("LowerBack", "lowerback"),
    ("Spine", "upperback"),
    ("Spine1", "thorax"),
    ("Neck", "lowerneck"),
    ("Neck1", "upperneck"),
    ("Head", "head"),
    ("LeftArm", "lhumerus"),
    ("RightArm", "rhumerus"),
];

/// One bone's limits: its axis and, per rotation channel in order, the axis and the range
/// (radians).
#[derive(Clone, Debug, PartialEq)]
struct BoneLimits {
    axis: Quat,
    order: EulerRot,
    ranges: [(f32, f32); 3],
}

/// The ASF limits of a skeleton's three-channel bones.
#[derive(Clone, Debug)]
pub struct AsfBaseline {
    asf: AsfSkeleton,
    bones: Vec<Option<BoneLimits>>,
}

/// The angle `v` in `(−π, π]`.
fn wrap(v: f32) -> f32 {
    let w = (v + PI).rem_euclid(2.0 * PI) - PI;
    if w <= -PI { w + 2.0 * PI } else { w }
}

impl AsfBaseline {
    /// Reads the ASF at `path`.
    ///
    /// # Errors
    /// The reader's error, naming the file and the line.
    pub fn load(path: &Path) -> Result<Self> {
        let asf = AsfSkeleton::from_file(path).with_context(|| format!("--asf {}", shown_path(path)))?;
        Ok(Self::new(asf))
    }

    /// The baseline of a parsed ASF.
    #[must_use]
    pub fn new(asf: AsfSkeleton) -> Self {
        let bones = asf
            .joints()
            .iter()
            .enumerate()
            .map(|(j, a)| {
                let order = a.euler_order()?;
                let ranges: Vec<(f32, f32)> = a
                    .channels
                    .iter()
                    .zip(&a.limits)
                    .filter(|(c, _)| c.rotation_axis().is_some())
                    .map(|(_, l)| (l.min, l.max))
                    .collect();
                let [r0, r1, r2] = ranges.as_slice() else { return None };
                // The root's rotation is `O · M`, not a conjugation: it has no learned limits.
                (j > 0).then_some(BoneLimits { axis: a.axis, order, ranges: [*r0, *r1, *r2] })
            })
            .collect();
        Self { asf, bones }
    }

    /// The ASF.
    #[must_use]
    pub fn asf(&self) -> &AsfSkeleton {
        &self.asf
    }

    /// The ASF joint that judges joint `name` of `skeleton`, the skeleton whose local
    /// rotations are judged: for the CMU exp-map skeleton its bone ([`CMU_EXPMAP_ASF_BONES`]),
    /// for a skeleton of this ASF's bones (an ASF/AMC data set) the bone of that name. `None`
    /// for any other skeleton, whose rest axes are not the ASF's, and for a bone without
    /// three-channel limits.
    #[must_use]
    pub fn joint_for(&self, skeleton: &Skeleton, name: &str) -> Option<usize> {
        let bones = self.asf.skeleton();
        let bone = if KnownSkeleton::of(skeleton) == Some(KnownSkeleton::CmuExpmap) {
            CMU_EXPMAP_ASF_BONES.iter().find(|(j, _)| *j == name)?.1
        } else if skeleton.joints().iter().all(|j| bones.index_of(&j.name).is_some()) {
            name
        } else {
            return None;
        };
        let j = bones.index_of(bone)?;
        self.bones[j].is_some().then_some(j)
    }

    /// Whether the local rotation `local` (world-aligned rest axes) of ASF joint `j` lies
    /// within the joint's ASF limits (module documentation); false for a joint without
    /// three-channel limits.
    #[must_use]
    pub fn contains(&self, j: usize, local: Quat) -> bool {
        let Some(Some(b)) = self.bones.get(j) else { return false };
        let m = b.axis.inverse() * local * b.axis;
        let (a0, a1, a2) = m.to_euler(b.order);
        let inside = |angles: [f32; 3]| angles.iter().zip(&b.ranges).all(|(&v, &(lo, hi))| lo <= v && v <= hi);
        inside([a0, a1, a2]) || inside([wrap(a0 + PI), wrap(PI - a1), wrap(a2 + PI)])
    }

    /// The share of SO(3) (Haar measure) within joint `j`'s ASF limits, exact when the middle
    /// angle's range lies within `[−90°, 90°]` and the others span at most 360°:
    /// `Δa · Δc · (sin b_max − sin b_min) / 8π²`. `None` otherwise, or without limits.
    #[must_use]
    pub fn volume(&self, j: usize) -> Option<f64> {
        let b = self.bones.get(j)?.as_ref()?;
        let [(a0, a1), (b0, b1), (c0, c1)] = b.ranges.map(|(lo, hi)| (f64::from(lo), f64::from(hi)));
        let half = std::f64::consts::FRAC_PI_2;
        let tau = std::f64::consts::TAU;
        // Ranges come as f32 radians: ±90° may lie a rounding past ±π/2.
        let slack = 1e-6;
        if b0 < -half - slack || b1 > half + slack || a1 - a0 > tau + slack || c1 - c0 > tau + slack {
            return None;
        }
        let (b0, b1) = (b0.max(-half), b1.min(half));
        Some((a1 - a0).min(tau) * (c1 - c0).min(tau) * (b1.sin() - b0.sin()) / (4.0 * tau * std::f64::consts::PI))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use joint_limits::sampling::{rng, uniform_so3};
    use joint_limits::{Composition, JointFrame};

    const ASF: &str = "\
:version 1.10
:name test
:units
  mass 1.0
  length 1
  angle deg
:root
   order TX TY TZ RX RY RZ
   axis XYZ
   position 0 0 0
   orientation 0 0 0
:bonedata
  begin
     id 1
     name lfemur
     direction 0.34202 -0.939693 0
     length 7
     axis 0 0 20  XYZ
    dof rx ry rz
    limits (-160.0 20.0)
           (-70.0 70.0)
           (-60.0 70.0)
  end
  begin
     id 2
     name ltibia
     direction 0.34202 -0.939693 0
     length 7
     axis 0 0 20  XYZ
    dof rx
    limits (-10.0 170.0)
  end
  begin
     id 3
     name rfemur
     direction -0.34202 -0.939693 0
     length 7
     axis 0 0 0  XYZ
    dof rx ry rz
    limits (-10.0 10.0)
           (100.0 150.0)
           (-10.0 10.0)
  end
:hierarchy
  begin
    root lfemur rfemur
    lfemur ltibia
  end
";

    fn baseline() -> AsfBaseline {
        AsfBaseline::new(AsfSkeleton::from_text(Path::new("test.asf"), ASF).unwrap())
    }

    #[test]
    fn limits_judge_the_bone_s_euler_angles() {
        let b = baseline();
        let own = b.asf().skeleton();
        let femur = b.joint_for(own, "lfemur").unwrap();
        assert_eq!(b.joint_for(&Skeleton::cmu_expmap(), "LeftUpLeg"), Some(femur), "the exp-map name of the bone");
        assert_eq!(b.joint_for(&Skeleton::cmu_expmap(), "LeftLeg"), None, "not three-DoF");
        assert_eq!(b.joint_for(&Skeleton::h36m(), "LeftUpLeg"), None, "other rest axes");
        assert_eq!(b.joint_for(own, "ltibia"), None, "one channel: no three-DoF limits");
        let at = |x: f32, y: f32, z: f32| b.asf().local_rotation(femur, &[x, y, z].map(f32::to_radians));
        assert!(b.contains(femur, at(-150.0, 60.0, -50.0)));
        assert!(b.contains(femur, at(10.0, -65.0, 65.0)));
        assert!(!b.contains(femur, at(30.0, 0.0, 0.0)), "rx above 20°");
        assert!(!b.contains(femur, at(0.0, 75.0, 0.0)), "ry above 70°");
        assert!(!b.contains(femur, at(0.0, 0.0, -65.0)), "rz below -60°");
        assert!(b.contains(femur, at(-159.0, 0.0, 0.0)));
        // A middle angle beyond 90° is read back as (180°, 60°, 180°): only the second
        // decomposition finds it inside.
        let odd = b.joint_for(own, "rfemur").unwrap();
        let q = b.asf().local_rotation(odd, &[0.0, 120f32.to_radians(), 0.0]);
        assert!(b.asf().rotation_to_angles(odd, q).unwrap()[1].to_degrees() < 90.0);
        assert!(b.contains(odd, q));
        assert!(!b.contains(odd, b.asf().local_rotation(odd, &[0.0, 90f32.to_radians(), 0.0])));
        assert_eq!(b.volume(odd), None, "no closed form past ±90°");
    }

    #[test]
    fn the_second_euler_solution_is_the_same_rotation() {
        for k in 0..200 {
            let t = k as f32 * 0.37;
            let q = Quat::from_euler(EulerRot::XYZEx, 3.0 * t.sin(), 1.4 * (1.3 * t).cos(), 3.0 * (0.7 * t).sin());
            let (a, b, c) = q.to_euler(EulerRot::XYZEx);
            let other = Quat::from_euler(EulerRot::XYZEx, wrap(a + PI), wrap(PI - b), wrap(c + PI));
            assert!(q.dot(other).abs() > 1.0 - 1e-5, "{k}");
        }
        assert_eq!(wrap(PI), PI);
        assert!((wrap(-PI) - PI).abs() < 1e-6);
        assert!((wrap(3.5 * PI) + 0.5 * PI).abs() < 1e-5);
    }

    #[test]
    fn sampled_volume_matches_the_haar_measure() {
        let b = baseline();
        let femur = b.joint_for(b.asf().skeleton(), "lfemur").unwrap();
        let exact = b.volume(femur).unwrap();
        let expected = std::f64::consts::PI * 130f64.to_radians() * 2.0 * 70f64.to_radians().sin()
            / (8.0 * std::f64::consts::PI.powi(2));
        assert!((exact - expected).abs() < 1e-6, "{exact} {expected}");
        let mut r = rng(5);
        let n = 200_000;
        let inside = (0..n)
            .filter(|_| {
                let q = uniform_so3(&mut r).to_quat_in_frame(JointFrame::IDENTITY, Composition::Intrinsic);
                b.contains(femur, q)
            })
            .count();
        let sampled = inside as f64 / f64::from(n);
        // Three standard errors of a share near 0.17 from 200,000 samples.
        assert!((sampled - exact).abs() < 3.0 * (exact * (1.0 - exact) / f64::from(n)).sqrt(), "{sampled} {exact}");
    }
}
