//! # joint-limits-akhter
//!
//! Akhter & Black's pose-conditioned joint-angle limits ("Pose-conditioned joint angle limits
//! for 3D human pose reconstruction", CVPR 2015), the baseline Murthy et al. compare with:
//! a reader of their released model (`jointAngleModel_v2`, `staticPose`, `testingSet`, as
//! `.json.gz`) and their `isValid`, following the released MATLAB code (`isValid.m`,
//! `global2local.m`, `getNormal.m`).
//!
//! ## The method
//!
//! A pose is 17 points ([`Point`]) joined by 16 bones ([`Bone`], the release's `edges`). A
//! bone's vector is its first point minus its second (towards the parent joint). Five bones
//! form a rigid torso and are never judged. The other 11 are expressed in local frames:
//!
//! - the upper arms and the head in the shoulder frame, the thighs in the hip frame
//!   ([`TorsoFrame`]: `u` across the shoulders or hips towards the subject's left, `v` down
//!   the spine, `w = u × v` backwards, through Gram–Schmidt);
//! - every other bone in a frame built from its parent bone: `u` along the parent's vector,
//!   `v = R·a × u` normalised, where `R` is the frame the parent was expressed in and `a` the
//!   static pose's fixed vector (`R·di` of the parent replaces it when `u` is within 1e-4 of
//!   `±R·a`), `w = u × v`.
//!
//! A local vector `x` becomes azimuth `atan2(x.y, x.x)` (−180°..180°) and elevation
//! `atan2(x.z, hypot(x.x, x.y))` (−90°..90°), binned by `jmp` = 3° into a 121 × 61 grid
//! (azimuth the first MATLAB index, so the fastest in memory; [`Bin`]). A torso-attached bone
//! is valid where its occupancy map (`angleSprd`) is set. Any other bone is judged by the rule
//! of its parent's bin: with the bin's separating plane `(n, d)` (`sepPlane`, divided by
//! `|n|`) the unit vector `c` must satisfy `n·c + d <= 0`, and its coordinates on the second
//! and third axes of `gramschmidt([n, E2, n × E2])` must lie in the bin's box (`bounds`:
//! `[u1 min, u1 max, u2 min, u2 max]`). A NaN plane marks a parent bin never seen: the child
//! is invalid there. There is no twist: only bone directions are seen.
//!
//! ## Coordinates
//!
//! The verdicts depend only on bone directions and cross products: rotating, translating or
//! scaling a pose changes nothing, so the model needs no axis convention — only right-handed
//! coordinates, since a mirror image swaps front and back. The release's data are y up with
//! the subject facing −x and its left along +z, in units of about 6 cm; ours (Human3.6M) are y
//! up, facing +z at rest with the left along +x, in millimetres. The one conversion is the
//! choice of points, in [`h36m`].
//!
//! Sides are the subject's own. The release's readme labels bones from the viewer's side
//! ([`Bone::release_label`]): its "R-Uarm" is the subject's left upper arm.
//!
//! ```no_run
//! use joint_limits_akhter::{AkhterModel, Bone, PoseVerdict};
//!
//! let model = AkhterModel::load("../shared/data/akhter")?;
//! let verdicts = model.is_valid_f64(model.static_pose().points());
//! assert_eq!(verdicts.overall(), PoseVerdict::Valid);
//! println!("left upper arm: {:?}", verdicts.verdict(Bone::LeftUpperArm));
//! # Ok::<(), joint_limits_akhter::AkhterError>(())
//! ```

mod array;
mod error;
pub mod h36m;
mod json;
mod model;
mod skeleton;
#[cfg(test)]
mod test_support;
mod testing_set;
mod valid;

pub use error::AkhterError;
pub use h36m::{H36mMapping, MappingError, akhter_bone};
pub use model::{AkhterModel, MODEL_FILE, STATIC_POSE_FILE, StaticPose};
pub use skeleton::{Bone, BoneKind, Point, TorsoFrame};
pub use testing_set::{TESTING_SET_FILE, TestingSet};
pub use valid::{
    Bin, BoneVerdict, BoneVerdicts, InvalidReason, NotJudgedReason, PoseVerdict, bone_vectors, spherical_deg,
    torso_frame,
};
