//! `train compare-akhter`: our limits beside Akhter & Black's pose-conditioned limits (CVPR
//! 2015), the baseline of the paper's Table 2 and Figs. 2 and 9.
//!
//! Three figures:
//!
//! 1. **Their testing set**: the share of the 11 judged bones of the release's 1000 testing
//!    poses that their model marks valid (the release's check of an implementation).
//! 2. **Table 2**: the test split of the paper's synthetic set of a joint (cube-uniform
//!    `(s1, s2, τ)` samples labelled by our look-up map, balanced, §4.1–4.2), each sample judged
//!    by our discriminator (rows) and by theirs (columns). Their method sees 17 points, not a
//!    joint rotation: the sample becomes the joint's local rotation in a *base pose* (every
//!    other joint at the per-joint mean rotation of the frames the limits were built from, see
//!    [`mean_pose`]), the pose is mapped to their points ([`H36mMapping`]) and their verdict is
//!    read for the bone that joint moves.
//!    With `--limits`, whose training's samples and seed are not checked, the split is of a
//!    synthetic set drawn from a stream no training uses ([`Table2Samples::Independent`]).
//! 3. **Held out**: the same matrix on the real frames of a subject the limits never saw (S8,
//!    limits from S1, S5, S6, S7), every frame judged as it is.
//!
//! Rows are ours valid / ours invalid, columns theirs valid / theirs invalid, each row in %
//! summing to 100. Bones their method cannot judge (a degenerate frame) are counted apart.
//!
//! # Which joint is the paper's "left shoulder"
//!
//! The paper names joints after Human3.6M (its Table 1 lists "Left shoulder" and "Left arm"
//! apart), so its Table 2 "left shoulder" is, by name, `LeftShoulder`: the collar joint at the
//! base of the neck. Its own bone (neck → shoulder) is their bone 2, part of their rigid torso,
//! which they never judge. The bone their method judges at the shoulder is bone 3, the upper
//! arm, the own bone of `LeftArm` (the glenohumeral joint). [`TABLE2_JOINT`] is therefore
//! `LeftArm`; `LeftShoulder` is compared too, by its effect on bone 3 (a collar rotation
//! carries the whole arm, and its twist turns the upper arm about the collar), and `RightUpLeg`
//! (bone 14, the paper's Fig. 2) beside them.
//!
//! # Limits
//!
//! By default the command builds the paper's look-up maps from the training subjects and
//! trains the three joints' discriminators as `train table` does (the same seeds and
//! settings), so S8 is never judged by limits that saw it. `--limits` takes a folder (or a
//! shipped set) instead; its provenance must name the subjects it was built from, and the
//! held-out subject must not be among them.

mod figures;

use crate::pipeline::{self, LearnArgs};
use crate::{data, progress};
use anyhow::{Context, Result, bail};
use joint_limits::glam::{Quat, Vec3};
use joint_limits::sampling::{Labelled, SyntheticDataset};
use joint_limits::shipped::LimitsArg;
use joint_limits::{Grid, JointModel, MotionReader, Provenance, Skeleton, shown_path};
use joint_limits_akhter::{
    AkhterModel, Bone, BoneVerdict, H36mMapping, MODEL_FILE, STATIC_POSE_FILE, TESTING_SET_FILE,
};
use joint_limits_akhter::{TestingSet, akhter_bone};
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

pub use figures::{Region, SwingFractions, SwingRegions, SwingShares};

/// The paper's Table 2 (left shoulder, rows ours valid / invalid, columns Akhter & Black valid
/// / invalid, %), as printed.
pub const PAPER_TABLE_2: [[f64; 2]; 2] = [[99.92, 0.08], [36.65, 63.35]];

/// The joint whose matrices are the JSON's `table2` and `heldout_table`: the one whose own
/// bone is the release's left upper arm (see the module documentation).
pub const TABLE2_JOINT: &str = "LeftArm";

/// The joints compared, with the release's bone read for each, in output order.
pub const COMPARED: [(&str, Bone); 3] =
    [("LeftArm", Bone::LeftUpperArm), ("LeftShoulder", Bone::LeftUpperArm), ("RightUpLeg", Bone::RightThigh)];

/// The subjects the limits are built from by default (Human3.6M's, less the held-out one).
pub const TRAINING_SUBJECTS: [&str; 4] = ["S1", "S5", "S6", "S7"];

/// The subject held out by default.
pub const HELDOUT_SUBJECT: &str = "S8";

/// Arguments of `train compare-akhter`.
#[derive(clap::Args, Debug, Clone)]
#[command(after_help = "Figures (rows: ours valid / ours invalid; columns: theirs valid / theirs invalid; \
    each row in % summing to 100):\n  \
    testing set   their model on their 1000 testing poses: the share of the 11 judged bones it marks valid \
    (the release's check of an implementation; about 98 %).\n  \
    Table 2       the test split of the paper's synthetic set of the joint (cube-uniform (s1, s2, τ) samples \
    labelled by our map, balanced), judged by our discriminator and, with the sample as the joint's rotation in the \
    base pose (every other joint at its mean rotation over the training frames), by theirs on the bone the joint \
    moves; beside the paper's [[99.92, 0.08], [36.65, 63.35]]. With --limits, whose training's samples and seed \
    are not checked, the test split of a set drawn independently of any training (JSON table2_samples: \
    independent; else own_test_split), so that no judged sample is one the network was trained on.\n  \
    held out      the same matrix on every real frame of the held-out subject (S8), which the limits never saw.\n  \
    swing regions the share of the joint's swing disk |(s1, s2)| <= 180° (and of bone directions on the sphere) \
    where each method accepts some twist, and at the base pose's twist of the joint: theirs, our map, our discriminator (--plot draws them).\n\n\
    The paper's \"left shoulder\" is the H36M LeftShoulder (collar) joint, whose own bone their rigid torso never \
    judges; the table is made on LeftArm, whose own bone is their bone 3 (left upper arm), and repeated for \
    LeftShoulder (its effect on bone 3) and RightUpLeg (bone 14).\n\n\
    Example:\n  cargo run --release -p train -- compare-akhter --plot docs/akhter\n\n\
    Output: the tables on stdout (--json: one object with testing_set_valid_fraction (0-1), table2, \
    paper_table2, heldout_table (rows in %) and the details); progress on stderr.")]
pub struct CompareArgs {
    /// Print one JSON object instead of tables.
    #[arg(long)]
    pub json: bool,
    /// Limits to compare: a folder of JOINT.jlim files with discriminators for LeftArm,
    /// LeftShoulder and RightUpLeg, or a shipped set; their provenance must name the subjects
    /// they were built from, without the held-out one [default: built here from --subjects
    /// with the paper's method, discriminators trained as `train table` does].
    #[arg(long, value_name = "DIR|NAME")]
    pub limits: Option<LimitsArg>,
    /// Akhter & Black's release: the folder holding jointAngleModel_v2.json.gz,
    /// staticPose.json.gz and testingSet.json.gz [default: $JOINT_LIMITS_DATA/akhter, else
    /// ../shared/data/akhter].
    #[arg(long, value_name = "DIR")]
    pub model: Option<PathBuf>,
    /// Human3.6M exp-map data, one folder per subject [default: $JOINT_LIMITS_DATA/h36m, else
    /// ../shared/data/h36m].
    #[arg(long, value_name = "DIR")]
    pub data: Option<PathBuf>,
    /// The subjects the limits and the base pose are built from, comma-separated.
    #[arg(long, value_name = "NAMES", value_delimiter = ',', default_values_t = TRAINING_SUBJECTS.map(String::from), value_parser = data::subject_name)]
    pub subjects: Vec<String>,
    /// The subject whose frames give the held-out matrix.
    #[arg(long, value_name = "NAME", default_value = HELDOUT_SUBJECT, value_parser = data::subject_name)]
    pub heldout: String,
    /// Also draw the swing regions of both methods, JOINT_swing_regions.png, into DIR.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
    /// Save the limits built here (JOINT.jlim with map, network and provenance) into DIR, for
    /// a later --limits DIR; the folder is replaced whole, as `train maps --out` replaces it.
    #[arg(long, value_name = "DIR", conflicts_with = "limits")]
    pub out: Option<PathBuf>,
    /// Cube samples of the synthetic set before balancing, as `train table --samples`; Table 2
    /// is its 15 % test split (with --limits, of a set drawn independently of their training).
    #[arg(long, value_name = "N", default_value_t = 200_000, value_parser = crate::pipeline::samples, allow_negative_numbers = true)]
    pub samples: usize,
    /// Seed of the synthetic set and of the networks, as `train table --seed`.
    #[arg(long, value_name = "S", default_value_t = 1, allow_negative_numbers = true, value_parser = crate::seed)]
    pub seed: u64,
    /// Hidden sizes tried when training here, as `train table --hidden` (each 1 to 1024).
    #[arg(long, value_name = "H,…", value_delimiter = ',', default_value = "4,8,16,32", value_parser = crate::count_in(1..=pipeline::MAX_HIDDEN), allow_negative_numbers = true)]
    pub hidden: Vec<usize>,
    /// Networks per hidden size when training here, as `train table --ensemble` (1 to 1000).
    #[arg(long, value_name = "N", default_value_t = 20, value_parser = crate::count_in(1..=pipeline::MAX_ENSEMBLE), allow_negative_numbers = true)]
    pub ensemble: usize,
    /// Epochs at most per network when training here, as `train table --epochs` (1 to 10000).
    #[arg(long, value_name = "N", default_value_t = 60, value_parser = crate::count_in(1..=pipeline::MAX_EPOCHS), allow_negative_numbers = true)]
    pub epochs: usize,
    /// Worker threads, at most 256. Default: one per core. The results do not depend on it.
    #[arg(long, value_name = "N", value_parser = crate::count_in(1..=crate::MAX_THREADS), allow_negative_numbers = true)]
    pub threads: Option<usize>,
}

impl CompareArgs {
    /// The arguments of `train compare-akhter` with every option at its command-line default:
    /// for callers such as tests.
    #[must_use]
    pub fn new() -> Self {
        #[derive(clap::Parser)]
        struct Cli {
            #[command(flatten)]
            compare: CompareArgs,
        }
        <Cli as clap::Parser>::parse_from(["compare-akhter"]).compare
    }

    /// The release's folder: `--model`, else `$JOINT_LIMITS_DATA/akhter`, else
    /// `../shared/data/akhter`.
    #[must_use]
    pub fn model_dir(&self) -> PathBuf {
        self.model.clone().unwrap_or_else(|| data::shared_data_dir().join("akhter"))
    }

    /// The Human3.6M data: `--data`, else `$JOINT_LIMITS_DATA/h36m`, else `../shared/data/h36m`.
    #[must_use]
    pub fn data_dir(&self) -> PathBuf {
        self.data.clone().unwrap_or_else(|| data::shared_data_dir().join("h36m"))
    }
}

impl Default for CompareArgs {
    fn default() -> Self {
        Self::new()
    }
}

/// A 2×2 agreement matrix: counts of (ours, theirs) verdicts, rows ours valid / invalid,
/// columns theirs valid / invalid, and the bones their method could not judge.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Agreement {
    /// `counts[ours invalid][theirs invalid]`.
    pub counts: [[u64; 2]; 2],
    /// Samples whose bone their method could not judge (degenerate points), left out.
    pub not_judged: u64,
}

impl Agreement {
    /// Adds one sample: our verdict and theirs.
    pub fn add(&mut self, ours_valid: bool, theirs: BoneVerdict) {
        match theirs {
            BoneVerdict::Valid => self.counts[usize::from(!ours_valid)][0] += 1,
            BoneVerdict::Invalid(_) => self.counts[usize::from(!ours_valid)][1] += 1,
            BoneVerdict::NotJudged(_) => self.not_judged += 1,
        }
    }

    /// The matrix of both sets of samples.
    #[must_use]
    pub fn merged(mut self, other: &Self) -> Self {
        for (a, b) in self.counts.iter_mut().flatten().zip(other.counts.iter().flatten()) {
            *a += b;
        }
        self.not_judged += other.not_judged;
        self
    }

    /// Samples judged by both.
    #[must_use]
    pub fn judged(&self) -> u64 {
        self.counts.iter().flatten().sum()
    }

    /// Each row in % of its total (NaN for a row without samples, `null` in JSON).
    #[must_use]
    pub fn percent(&self) -> [[f64; 2]; 2] {
        self.counts.map(|row| {
            let n = (row[0] + row[1]) as f64;
            row.map(|c| if n > 0.0 { 100.0 * c as f64 / n } else { f64::NAN })
        })
    }
}

impl serde::Serialize for Agreement {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct as _;
        let mut st = s.serialize_struct("Agreement", 3)?;
        st.serialize_field("percent", &self.percent())?;
        st.serialize_field("counts", &self.counts)?;
        st.serialize_field("not_judged", &self.not_judged)?;
        st.end()
    }
}

/// The release's testing set judged by the release's model.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct TestingSetFigure {
    /// Poses.
    pub poses: usize,
    /// Judged bones: the 11 per pose that the method judges, less those it cannot
    /// ([`BoneVerdict::NotJudged`]: a bone of zero length, a degenerate torso, a parent not
    /// judged).
    pub judged_bones: usize,
    /// Of those, marked valid.
    pub valid_bones: usize,
}

impl TestingSetFigure {
    /// Valid share of the judged bones, 0–1.
    #[must_use]
    pub fn fraction(&self) -> f64 {
        self.valid_bones as f64 / self.judged_bones.max(1) as f64
    }
}

/// One compared joint: its matrices and swing regions.
#[derive(Clone, Debug, serde::Serialize)]
pub struct JointComparison {
    /// Our joint (Human3.6M name).
    pub joint: String,
    /// The release's bone read (its number, 1–16).
    pub bone: usize,
    /// The bone's name, subject's side.
    pub bone_name: &'static str,
    /// Whether the joint's twist moves the bone (then their verdict depends on the twist).
    pub twist_moves_bone: bool,
    /// Table 2 on the synthetic samples [`Comparison::table2_samples`] names.
    pub table2: Agreement,
    /// Why ours rejects the synthetic samples theirs accepts.
    pub table2_disagreement: Disagreement,
    /// The same on the held-out subject's frames.
    pub heldout: Agreement,
    /// Shares of the swing disk each method accepts.
    pub swing: SwingShares,
    /// Our discriminator's hidden units.
    pub hidden: usize,
}

/// Where the compared limits come from.
#[derive(Clone, Debug, serde::Serialize)]
pub struct LimitsInfo {
    /// `built here` or the `--limits` label.
    pub source: String,
    /// The subjects their provenance names (shared by the compared joints).
    pub subjects: Vec<String>,
    /// The command that built the maps.
    pub map_command: String,
    /// The command that trained the discriminators.
    pub training_command: Option<String>,
}

/// Everything `train compare-akhter` measures; its JSON is the command's `--json` output.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Comparison {
    /// Valid share (0–1) of the judged bones of the release's testing set.
    pub testing_set_valid_fraction: f64,
    /// Table 2 on [`TABLE2_JOINT`], rows in %.
    pub table2: [[f64; 2]; 2],
    /// [`PAPER_TABLE_2`].
    pub paper_table2: [[f64; 2]; 2],
    /// The held-out matrix on [`TABLE2_JOINT`], rows in %.
    pub heldout_table: [[f64; 2]; 2],
    /// [`TABLE2_JOINT`].
    pub joint: String,
    /// Which synthetic samples Table 2 judges.
    pub table2_samples: Table2Samples,
    /// The testing-set counts.
    pub testing_set: TestingSetFigure,
    /// Every compared joint, in [`COMPARED`] order.
    pub joints: Vec<JointComparison>,
    /// How each synthetic sample was posed.
    pub base_pose: String,
    /// The limits compared.
    pub limits: LimitsInfo,
    /// The held-out subject.
    pub heldout_subject: String,
    /// Its frames judged.
    pub heldout_frames: u64,
    /// Frames the base pose was averaged over.
    pub base_frames: u64,
    /// Wall time of the command, seconds.
    pub seconds: f64,
}

/// Poses of a skeleton judged by Akhter & Black: forward kinematics, the 17 points, their
/// verdict on one bone.
pub struct Poser<'a> {
    skeleton: &'a Skeleton,
    mapping: H36mMapping,
    model: &'a AkhterModel,
}

impl<'a> Poser<'a> {
    /// A poser of `skeleton` (Human3.6M's) for `model`.
    ///
    /// # Errors
    /// If the skeleton lacks a joint of the 17-point mapping.
    pub fn new(skeleton: &'a Skeleton, model: &'a AkhterModel) -> Result<Self> {
        let mapping = H36mMapping::new(skeleton).context("the data's skeleton cannot be mapped to Akhter & Black's")?;
        Ok(Self { skeleton, mapping, model })
    }

    /// Their verdict on `bone` of the pose of local rotations `locals` (one per joint), with
    /// `positions` and `globals` as scratch (one entry per joint).
    ///
    /// # Errors
    /// If a slice does not have one entry per joint.
    pub fn verdict(
        &self,
        locals: &[Quat],
        bone: Bone,
        positions: &mut [Vec3],
        globals: &mut [Quat],
    ) -> Result<BoneVerdict> {
        let n = self.skeleton.len();
        if locals.len() != n || positions.len() != n || globals.len() != n {
            bail!("a pose of {} rotations for a skeleton of {n} joints", locals.len());
        }
        self.skeleton.forward_kinematics_into(Vec3::ZERO, locals, positions, globals);
        let points = self.mapping.pose(positions)?;
        Ok(self.model.is_valid_f64(&points).verdict(bone))
    }

    /// The skeleton.
    #[must_use]
    pub fn skeleton(&self) -> &Skeleton {
        self.skeleton
    }

    /// The skeleton index of `model`'s joint.
    ///
    /// # Errors
    /// If the skeleton does not hold the joint the model was learned on.
    pub fn joint_of(&self, model: &JointModel) -> Result<usize> {
        model.spec().find(self.skeleton).map_err(|m| anyhow::anyhow!("the limits do not fit the data's skeleton: {m}"))
    }
}

/// The base pose of a set of files: per joint, the mean of its local rotations over every
/// frame (the principal eigenvector of `Σ q qᵀ`, which ignores the sign of `q`), the root at
/// identity (their method ignores the pose's orientation); and the frames read.
///
/// Files are read in parallel and summed in file order, so the result does not depend on the
/// thread count.
///
/// # Errors
/// If a file cannot be read or its skeleton differs from the first file's.
pub fn mean_pose(files: &[PathBuf]) -> Result<(Skeleton, Vec<Quat>, u64)> {
    let Some(first) = files.first() else { bail!("no files to average a pose over") };
    let skeleton = MotionReader::open(first, None)?.skeleton().clone();
    let n = skeleton.len();
    let sums: Vec<(Vec<[[f64; 4]; 4]>, u64)> = files
        .par_iter()
        .map(|path| {
            let mut reader = MotionReader::open(path, None)?;
            if *reader.skeleton() != skeleton {
                bail!("{}: its skeleton differs from that of {}", shown_path(path), shown_path(first));
            }
            let mut sum = vec![[[0.0f64; 4]; 4]; n];
            let mut frame = joint_limits::Frame::default();
            let mut frames = 0u64;
            while reader.next_frame(&mut frame)? {
                for (m, q) in sum.iter_mut().zip(&frame.rotations) {
                    let q = q.normalize().to_array().map(f64::from);
                    if q.iter().all(|x| x.is_finite()) {
                        for (r, row) in m.iter_mut().enumerate() {
                            for (c, v) in row.iter_mut().enumerate() {
                                *v += q[r] * q[c];
                            }
                        }
                    }
                }
                frames += 1;
            }
            Ok((sum, frames))
        })
        .collect::<Result<_>>()?;
    let mut total = vec![[[0.0f64; 4]; 4]; n];
    let mut frames = 0;
    for (sum, f) in &sums {
        for (t, s) in total.iter_mut().zip(sum) {
            for (a, b) in t.iter_mut().flatten().zip(s.iter().flatten()) {
                *a += b;
            }
        }
        frames += f;
    }
    if frames == 0 {
        bail!("{}: no frames to average a pose over in {} file(s)", shown_path(first), files.len());
    }
    let mut pose: Vec<Quat> = total.iter().map(principal_quat).collect();
    pose[0] = Quat::IDENTITY;
    Ok((skeleton, pose, frames))
}

/// The unit eigenvector of the largest eigenvalue of a symmetric positive semi-definite 4×4
/// matrix, as a quaternion `(x, y, z, w)` with `w ≥ 0`: repeated squaring (the matrix to the
/// power 2⁴⁰) then its largest column; the identity for a zero matrix.
fn principal_quat(m: &[[f64; 4]; 4]) -> Quat {
    let mut a = *m;
    for _ in 0..40 {
        let mut sq = [[0.0f64; 4]; 4];
        for (r, row) in sq.iter_mut().enumerate() {
            for (c, v) in row.iter_mut().enumerate() {
                *v = (0..4).map(|k| a[r][k] * a[k][c]).sum();
            }
        }
        let scale = sq.iter().flatten().fold(0.0f64, |x, v| x.max(v.abs()));
        if !(scale > 0.0 && scale.is_finite()) {
            break;
        }
        a = sq.map(|row| row.map(|v| v / scale));
    }
    let norm = |c: usize| (0..4).map(|r| a[r][c] * a[r][c]).sum::<f64>();
    let best = (0..4).max_by(|&x, &y| norm(x).total_cmp(&norm(y))).unwrap_or(3);
    let v: [f64; 4] = std::array::from_fn(|r| a[r][best]);
    let len = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    if !(len > 0.0 && len.is_finite()) {
        return Quat::IDENTITY;
    }
    #[allow(clippy::cast_possible_truncation, reason = "a unit quaternion in single precision")]
    let q = Quat::from_array(v.map(|x| (x / len) as f32)).normalize();
    if q.w < 0.0 { -q } else { q }
}

/// The release's testing set judged by the release's model.
///
/// # Errors
/// If the testing set cannot be read.
pub fn testing_set_figure(model: &AkhterModel, dir: &Path) -> Result<TestingSetFigure> {
    let set = TestingSet::load(dir.join(TESTING_SET_FILE))?;
    // A bone the method cannot judge (of zero length, under a degenerate torso or a parent not
    // judged) is counted neither valid nor judged.
    let (judged_bones, valid_bones) = set
        .poses()
        .par_iter()
        .map(|p| {
            let v = model.is_valid_f64(p);
            let verdicts = Bone::JUDGED.map(|b| v.verdict(b));
            let judged = verdicts.iter().filter(|v| !matches!(v, BoneVerdict::NotJudged(_))).count();
            (judged, verdicts.iter().filter(|v| v.is_valid()).count())
        })
        .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
    Ok(TestingSetFigure { poses: set.poses().len(), judged_bones, valid_bones })
}

/// Why our discriminator rejects the synthetic samples theirs accepts (Table 2's lower left
/// cell): counts of those samples.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct Disagreement {
    /// Samples ours rejects and theirs accepts.
    pub samples: u64,
    /// Of those, samples whose swing lies beyond `|(s1, s2)| = 180°`: corners of the paper's
    /// cube, the same rotations as swings inside the disk, which our map never holds and
    /// their method sees as the rotation they are.
    pub beyond_pi: u64,
    /// Of those inside the disk, samples whose swing our discriminator accepts with another
    /// twist: rejected for their twist, which their method cannot see.
    pub twist_only: u64,
}

impl Disagreement {
    fn merged(self, other: &Self) -> Self {
        Self {
            samples: self.samples + other.samples,
            beyond_pi: self.beyond_pi + other.beyond_pi,
            twist_only: self.twist_only + other.twist_only,
        }
    }
}

/// Which synthetic samples Table 2 judges: always ones the discriminator was not trained on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Table2Samples {
    /// Limits trained here: the test split of the synthetic set their discriminators were
    /// trained on ([`SyntheticDataset`] with `train table`'s seed), the paper's protocol.
    OwnTestSplit,
    /// Limits passed with `--limits`, whose training's samples and seed are not checked here
    /// (trained with another `--samples` and the same seed, they share their draws with that
    /// split): the test split of a synthetic set of the same sampling drawn from a stream no
    /// training draws from ([`pipeline::independent_dataset_seed`]).
    Independent,
}

impl Table2Samples {
    /// The samples of `model`'s joint: the test split of `samples` draws from `seed`'s stream.
    #[must_use]
    pub fn draw(self, model: &JointModel, samples: usize, seed: u64) -> Vec<Labelled> {
        let seed = match self {
            Self::OwnTestSplit => pipeline::dataset_seed(seed, model.joint()),
            Self::Independent => pipeline::independent_dataset_seed(seed, model.joint()),
        };
        SyntheticDataset::generate(model.map(), samples, seed).test
    }

    /// How the samples read in a table's heading.
    fn heading(self) -> &'static str {
        match self {
            Self::OwnTestSplit => "the joint's synthetic test split",
            Self::Independent => "a synthetic test split independent of the limits' training",
        }
    }
}

/// Table 2 of one joint: the synthetic samples `source` names, each judged by our
/// discriminator and, as the joint's local rotation in `base`, by theirs on `bone`; and why
/// ours rejects what theirs accepts.
///
/// # Errors
/// If the model has no discriminator or its joint is not in the poser's skeleton.
pub fn synthetic_table(
    poser: &Poser<'_>,
    base: &[Quat],
    model: &JointModel,
    bone: Bone,
    samples: &[Labelled],
) -> Result<(Agreement, Disagreement)> {
    let d = model.discriminator().with_context(|| format!("{}: no discriminator to compare", model.joint()))?;
    let j = poser.joint_of(model)?;
    let parts = samples
        .par_chunks(1024)
        .map(|chunk| {
            let mut locals = base.to_vec();
            let (mut positions, mut globals) = (vec![Vec3::ZERO; base.len()], vec![Quat::IDENTITY; base.len()]);
            let (mut a, mut why) = (Agreement::default(), Disagreement::default());
            for l in chunk {
                locals[j] = l.st.to_quat_in_frame(model.frame(), model.composition());
                let (ours, theirs) = (d.is_valid(l.st), poser.verdict(&locals, bone, &mut positions, &mut globals)?);
                a.add(ours, theirs);
                if !ours && theirs.is_valid() {
                    why.samples += 1;
                    if l.st.s1.hypot(l.st.s2) > std::f32::consts::PI {
                        why.beyond_pi += 1;
                    } else if figures::accepts_some_twist(d, l.st.s1, l.st.s2) {
                        why.twist_only += 1;
                    }
                }
            }
            Ok((a, why))
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(parts.iter().fold(Default::default(), |(a, w), (b, v)| (a.merged(b), w.merged(v))))
}

/// The held-out matrices: every frame of `files`, each model's discriminator on its joint's
/// rotation (rows) and theirs on the model's bone in that frame (columns), one matrix per
/// model; and the frames read.
///
/// # Errors
/// If a file cannot be read, or its skeleton is not the poser's.
pub fn heldout_tables(
    poser: &Poser<'_>,
    files: &[PathBuf],
    models: &[(&JointModel, Bone)],
    bar: &indicatif::ProgressBar,
) -> Result<(Vec<Agreement>, u64)> {
    let joints: Vec<usize> = models.iter().map(|(m, _)| poser.joint_of(m)).collect::<Result<_>>()?;
    let per_file = files
        .par_iter()
        .map(|path| {
            let mut reader = MotionReader::open(path, None)?;
            if reader.skeleton() != poser.skeleton() {
                bail!("{}: its skeleton is not the one the limits are compared on", shown_path(path));
            }
            let n = poser.skeleton().len();
            let (mut positions, mut globals) = (vec![Vec3::ZERO; n], vec![Quat::IDENTITY; n]);
            let mut frame = joint_limits::Frame::default();
            let mut tables = vec![Agreement::default(); models.len()];
            let mut frames = 0u64;
            while reader.next_frame(&mut frame)? {
                for ((table, &(model, bone)), &j) in tables.iter_mut().zip(models).zip(&joints) {
                    let theirs = poser.verdict(&frame.rotations, bone, &mut positions, &mut globals)?;
                    table.add(model.is_valid(frame.rotations[j]), theirs);
                }
                frames += 1;
            }
            bar.inc(std::fs::metadata(path).map_or(0, |m| m.len()));
            Ok((tables, frames))
        })
        .collect::<Result<Vec<_>>>()?;
    let mut tables = vec![Agreement::default(); models.len()];
    let mut frames = 0;
    for (t, f) in &per_file {
        for (a, b) in tables.iter_mut().zip(t) {
            *a = a.merged(b);
        }
        frames += f;
    }
    Ok((tables, frames))
}

/// The arguments `train table` trains with, from ours.
fn learn_args(args: &CompareArgs) -> LearnArgs {
    #[derive(clap::Parser)]
    struct Cli {
        #[command(flatten)]
        learn: LearnArgs,
    }
    let mut learn = <Cli as clap::Parser>::parse_from(["table"]).learn;
    learn.hidden.clone_from(&args.hidden);
    learn.ensemble = args.ensemble;
    learn.epochs = args.epochs;
    learn.samples = args.samples;
    learn.seed = args.seed;
    learn.threads = args.threads;
    learn
}

/// The command line that remakes limits built here, for provenance (no output folder).
fn training_command(args: &CompareArgs, data: &Path) -> String {
    let hidden: Vec<String> = args.hidden.iter().map(usize::to_string).collect();
    format!(
        "train compare-akhter --data {} --subjects {} --hidden {} --ensemble {} --seed {} --epochs {} --samples {}",
        data.display(),
        args.subjects.join(","),
        hidden.join(","),
        args.ensemble,
        args.seed,
        args.epochs,
        args.samples
    )
}

/// Builds the paper's maps of the compared joints from `files` and trains their
/// discriminators as `train table` does.
fn build_limits(args: &CompareArgs, data: &Path, files: &[PathBuf]) -> Result<Vec<JointModel>> {
    let learn = learn_args(args);
    let bytes = files.iter().map(|f| std::fs::metadata(f).map_or(0, |m| m.len())).sum();
    let bar = progress::bar(bytes, "bytes", "reading the training subjects");
    let build = data::build_maps(files, None, Grid::PAPER, &bar)?;
    bar.finish_and_clear();
    let provenance = Provenance {
        dataset: data::dataset_name(build.format).to_owned(),
        subjects: data::subjects(files),
        map_command: format!("{} --subjects {}", crate::maps::data_command(data, None), args.subjects.join(",")),
        training_command: None,
        version: env!("CARGO_PKG_VERSION").to_owned(),
        seed: None,
    };
    let command = training_command(args, data);
    let bar = progress::bar((COMPARED.len() * learn.hidden.len() * learn.ensemble) as u64, "networks", "training");
    let mut models = Vec::new();
    for (joint, _) in COMPARED {
        let k = build
            .specs
            .iter()
            .position(|s| s.name() == joint)
            .with_context(|| format!("{}: the data's skeleton has no joint {joint}", shown_path(data)))?;
        let map = JointModel::from_map(build.specs[k].clone(), build.builders[k].build(), provenance.clone());
        let result = pipeline::learn_joint(&learn, &map, &bar)?;
        models.push(pipeline::learned_model(&map, &result, &command, args.seed));
    }
    bar.finish_and_clear();
    Ok(models)
}

/// The compared joints' models from `--limits`, checked to have discriminators and to have
/// been built without the held-out subject.
fn given_limits(arg: &LimitsArg, heldout: &str) -> Result<Vec<JointModel>> {
    let set = arg.load()?;
    if let Err(e) = set.bind(&Skeleton::h36m()) {
        bail!(
            "--limits {}: the comparison takes Human3.6M limits, and these do not fit its skeleton: {e}",
            arg.label()
        );
    }
    COMPARED
        .iter()
        .map(|(joint, _)| {
            let m = set.get(joint).with_context(|| format!("--limits {}: no model of {joint}", arg.label()))?;
            if m.discriminator().is_none() {
                bail!(
                    "--limits {}: {joint} has no discriminator; train one with `train table --maps DIR --out DIR`",
                    arg.label()
                );
            }
            let subjects = &m.provenance().subjects;
            if subjects.is_empty() {
                bail!(
                    "--limits {}: {joint}'s provenance names no subjects, so it cannot be shown not to have seen {heldout}; pass limits built by `train maps --subjects`",
                    arg.label()
                );
            }
            if subjects.iter().any(|s| s == heldout) {
                // The limits' other subjects, or the protocol's if they saw the held-out one alone.
                let mut rest: Vec<&str> = subjects.iter().map(String::as_str).filter(|s| *s != heldout).collect();
                if rest.is_empty() {
                    rest = TRAINING_SUBJECTS.into_iter().filter(|s| *s != heldout).collect();
                }
                bail!(
                    "--limits {}: {joint} was built from {} including the held-out subject {heldout}; pass limits built without it (`train maps --subjects {}`, then `train table`), or a --heldout subject they do not include",
                    arg.label(),
                    subjects.join(", "),
                    rest.join(",")
                );
            }
            Ok(m.clone())
        })
        .collect()
}

/// The file name of `joint`'s swing-region picture.
fn picture_name(joint: &str) -> String {
    format!("{joint}_swing_regions.png")
}

/// Runs the comparison without printing.
///
/// # Errors
/// If the release, the data or the limits cannot be read, the held-out subject is among the
/// limits' subjects, or a picture cannot be written.
pub fn compare(args: &CompareArgs) -> Result<Comparison> {
    let start = Instant::now();
    if args.subjects.contains(&args.heldout) {
        bail!("--subjects {} includes the held-out subject {}", args.subjects.join(","), args.heldout);
    }
    let model_dir = args.model_dir();
    if model_dir.is_file() {
        let given = if args.model.is_some() { "--model " } else { "the release folder " };
        bail!(
            "{given}{}: a file, not a folder; pass the folder holding {MODEL_FILE}, {STATIC_POSE_FILE} and {TESTING_SET_FILE}",
            shown_path(&model_dir)
        );
    }
    for file in [MODEL_FILE, STATIC_POSE_FILE, TESTING_SET_FILE] {
        // Only whether it is there: a folder or device in its place is the reader's error.
        if !model_dir.join(file).exists() {
            bail!(
                "{}: no {file}; Akhter & Black's release (jointAngleModel_v2.json.gz, staticPose.json.gz, testingSet.json.gz) is needed: pass --model DIR, the folder holding it, or set JOINT_LIMITS_DATA to the data folder holding akhter/",
                shown_path(&model_dir)
            );
        }
    }
    // Both output folders are checked, and the set's taken, before the work: one that cannot be
    // written fails now, not after minutes of training. The set is written last, once every
    // figure and picture is made, so that a failure leaves it as it was.
    if let Some(dir) = &args.plot {
        crate::plot::check_picture_folder("--plot", dir)?;
        crate::plot::check_targets(dir, COMPARED.map(|(joint, _)| picture_name(joint)).iter().map(String::as_str))?;
    }
    let set = args.out.as_ref().map(crate::out_set).transpose()?;
    if let (Some(set), Some(dir)) = (&set, &args.plot)
        && crate::plot::resolved(dir)?.starts_with(crate::plot::resolved(set.target())?)
    {
        bail!(
            "--plot {} lies in the --out set, which holds only limits; pass another folder for the pictures",
            shown_path(dir)
        );
    }
    let pool = pipeline::pool(args.threads)?;
    pool.install(|| {
        let data = args.data_dir();
        let files = data::find_files(&data)?;
        let train_files = data::select_subjects(&data, files.clone(), &args.subjects)?;
        let heldout_files = data::select_subjects(&data, files, std::slice::from_ref(&args.heldout))?;
        crate::note!("reading Akhter & Black's model from {}", shown_path(&model_dir));
        let akhter = AkhterModel::load(&model_dir)?;
        let testing_set = testing_set_figure(&akhter, &model_dir)?;
        let (models, source, table2_samples) = match &args.limits {
            Some(arg) => (given_limits(arg, &args.heldout)?, arg.label(), Table2Samples::Independent),
            None => (build_limits(args, &data, &train_files)?, "built here".to_owned(), Table2Samples::OwnTestSplit),
        };
        let (skeleton, base, base_frames) = mean_pose(&train_files)?;
        let poser = Poser::new(&skeleton, &akhter)?;
        let pairs: Vec<(&JointModel, Bone)> = models.iter().zip(COMPARED).map(|(m, (_, b))| (m, b)).collect();
        let bytes = heldout_files.iter().map(|f| std::fs::metadata(f).map_or(0, |m| m.len())).sum();
        let bar = progress::bar(bytes, "bytes", &format!("judging {}", args.heldout));
        let (heldout, heldout_frames) = heldout_tables(&poser, &heldout_files, &pairs, &bar)?;
        bar.finish_and_clear();
        let (mut joints, mut pictures) = (Vec::new(), Vec::new());
        for ((model, bone), heldout) in pairs.iter().zip(heldout) {
            let samples = table2_samples.draw(model, args.samples, args.seed);
            let (table2, table2_disagreement) = synthetic_table(&poser, &base, model, *bone, &samples)?;
            let regions = SwingRegions::sweep(&poser, &base, model, *bone)?;
            if args.plot.is_some() {
                pictures.push((picture_name(model.joint()), regions.picture(&args.subjects)?));
            }
            joints.push(JointComparison {
                joint: model.joint().to_owned(),
                bone: bone.number(),
                bone_name: bone.name(),
                twist_moves_bone: regions.twist_moves_bone,
                table2,
                table2_disagreement,
                heldout,
                swing: regions.fractions(),
                hidden: model.discriminator().map_or(0, joint_limits::Discriminator::hidden),
            });
        }
        if let Some(set) = &set {
            for m in &models {
                set.write(&format!("{}.jlim", m.joint()), &m.to_bytes()?)?;
            }
        }
        if let Some(dir) = &args.plot {
            crate::plot::write_pictures(dir, &pictures)?;
        }
        if let Some(set) = set {
            crate::commit_set(set)?;
        }
        let main = joints.iter().find(|j| j.joint == TABLE2_JOINT).context("the Table 2 joint is compared")?;
        let provenance = models[0].provenance();
        Ok(Comparison {
            testing_set_valid_fraction: testing_set.fraction(),
            table2: main.table2.percent(),
            paper_table2: PAPER_TABLE_2,
            heldout_table: main.heldout.percent(),
            joint: TABLE2_JOINT.to_owned(),
            table2_samples,
            testing_set,
            base_pose: format!(
                "every joint other than the compared one at its mean local rotation over the {base_frames} frames of {} (root at identity)",
                args.subjects.join(", ")
            ),
            limits: LimitsInfo {
                source,
                subjects: provenance.subjects.clone(),
                map_command: provenance.map_command.clone(),
                training_command: provenance.training_command.clone(),
            },
            heldout_subject: args.heldout.clone(),
            heldout_frames,
            base_frames,
            joints,
            seconds: start.elapsed().as_secs_f64(),
        })
    })
}

/// `a / b` with the paper's figure beside ours: `99.9 / 99.92`.
fn beside(ours: f64, paper: Option<f64>) -> String {
    // An empty row has no shares: a dash, not NaN.
    let ours = if ours.is_nan() { "–".to_owned() } else { format!("{ours:.2}") };
    match paper {
        Some(p) => format!("{ours} / {p:.2}"),
        None => ours,
    }
}

/// A matrix as markdown, with the paper's figures beside ours when given.
fn matrix_markdown(a: &Agreement, paper: Option<&[[f64; 2]; 2]>) -> String {
    let p = a.percent();
    let mut t = String::new();
    let head = if paper.is_some() { " (ours / paper)" } else { "" };
    writeln!(t, "| | theirs valid %{head} | theirs invalid %{head} | samples |").expect("writing to a String");
    writeln!(t, "|---|---:|---:|---:|").expect("writing to a String");
    for (r, name) in ["ours valid", "ours invalid"].iter().enumerate() {
        writeln!(
            t,
            "| {name} | {} | {} | {} |",
            beside(p[r][0], paper.map(|m| m[r][0])),
            beside(p[r][1], paper.map(|m| m[r][1])),
            a.counts[r][0] + a.counts[r][1]
        )
        .expect("writing to a String");
    }
    if a.not_judged > 0 {
        writeln!(t, "\n{} samples their method could not judge are left out.", a.not_judged)
            .expect("writing to a String");
    }
    t
}

/// The comparison as printed without `--json`.
#[must_use]
pub fn markdown(c: &Comparison) -> String {
    let mut t = String::new();
    let ts = &c.testing_set;
    writeln!(
        t,
        "Akhter & Black's model on their testing set: {:.2} % of the judged bones valid ({} of {}, {} poses).\n",
        100.0 * ts.fraction(),
        ts.valid_bones,
        ts.judged_bones,
        ts.poses
    )
    .expect("writing to a String");
    writeln!(
        t,
        "Limits: {} (subjects {}); held out: {}, {} frames. Base pose: {}.\n",
        c.limits.source,
        c.limits.subjects.join(", "),
        c.heldout_subject,
        c.heldout_frames,
        c.base_pose
    )
    .expect("writing to a String");
    for j in &c.joints {
        let name = format!("{} (their bone {}, {})", j.joint, j.bone, j.bone_name);
        let paper = (j.joint == TABLE2_JOINT).then_some(&PAPER_TABLE_2);
        let label = if paper.is_some() { "Table 2 beside the paper's" } else { "As Table 2" };
        writeln!(t, "### {name}\n\n{label}, on {} ({} samples):\n", c.table2_samples.heading(), j.table2.judged())
            .expect("writing to a String");
        t.push_str(&matrix_markdown(&j.table2, paper));
        let w = &j.table2_disagreement;
        let share = |n: u64| 100.0 * n as f64 / w.samples.max(1) as f64;
        writeln!(
            t,
            "\nOf the {} samples ours rejects and theirs accepts, {:.1} % swing beyond 180° (cube corners, aliases of swings inside) and {:.1} % have a swing our discriminator accepts with another twist.",
            w.samples,
            share(w.beyond_pi),
            share(w.twist_only)
        )
        .expect("writing to a String");
        writeln!(t, "\nHeld out, every frame of {} ({} frames):\n", c.heldout_subject, j.heldout.judged())
            .expect("writing to a String");
        t.push_str(&matrix_markdown(&j.heldout, None));
        let line = |s: &SwingFractions, when: &str| {
            format!(
                "| {when} | {:.1} / {:.1} | {:.1} / {:.1} | {:.1} / {:.1} | {:.1} / {:.1} |\n",
                100.0 * s.theirs_disk,
                100.0 * s.theirs_sphere,
                100.0 * s.map_disk,
                100.0 * s.map_sphere,
                100.0 * s.net_disk,
                100.0 * s.net_sphere,
                100.0 * s.map_outside_theirs,
                100.0 * s.net_outside_theirs
            )
        };
        t.push_str("\nSwing accepted, % of the swing disk / % of bone directions; last column: % of our map's / discriminator's swings that theirs rejects:\n\n");
        t.push_str(
            "| twist | theirs | our map | our discriminator | ours outside theirs |\n|---|---:|---:|---:|---:|\n",
        );
        t.push_str(&line(&j.swing.some_twist, "some twist"));
        t.push_str(&line(&j.swing.at_base_twist, &format!("base pose's, {:.0}°", j.swing.base_twist_deg)));
        t.push('\n');
    }
    t
}

/// Runs `train compare-akhter`.
///
/// # Errors
/// As [`compare`].
pub fn run(args: &CompareArgs) -> Result<()> {
    let c = compare(args)?;
    if args.json {
        crate::print(format_args!("{}\n", serde_json::to_string(&c)?))?;
    } else {
        crate::print(markdown(&c))?;
        crate::note!("{:.1} s", c.seconds);
    }
    if let Some(dir) = &args.plot {
        crate::note!("wrote {} pictures to {}", c.joints.len(), shown_path(dir));
    }
    Ok(())
}

/// Whether `joint`'s twist turns `bone`: when the bone is not the joint's own (the joint then
/// sits before the bone's parent joint, and its twist swings the bone about the joint's axis).
#[must_use]
pub fn twist_moves_bone(joint: &str, bone: Bone) -> bool {
    akhter_bone(joint) != Some(bone)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A set trained with more samples and the same seed drew every sample of a smaller run's
    /// test split first: Table 2 of `--limits` judged samples its network was trained on.
    #[test]
    fn table2_of_given_limits_never_judges_their_training_samples() {
        use joint_limits::{JointSpec, LookupMapBuilder, SwingTwist};
        use rand::RngExt as _;
        use std::collections::HashSet;
        let mut b = LookupMapBuilder::new(Grid::PAPER);
        let mut rng = joint_limits::sampling::rng(3);
        for _ in 0..20_000 {
            let (s1, s2) = (rng.random_range(-1.2..1.5), rng.random_range(-1.0..1.1));
            b.add(SwingTwist::new(s1, s2, rng.random_range(-1.5..1.0 + s1)));
        }
        let s = Skeleton::h36m();
        let spec = JointSpec::from_skeleton(&s, s.index_of("LeftArm").unwrap()).unwrap();
        let model = JointModel::from_map(spec, b.build(), Provenance::default());
        let key = |l: &Labelled| [l.st.s1.to_bits(), l.st.s2.to_bits(), l.st.tau.to_bits()];
        let trained: HashSet<_> = SyntheticDataset::generate(model.map(), 8000, pipeline::dataset_seed(1, "LeftArm"))
            .train
            .iter()
            .map(key)
            .collect();
        let shared =
            |samples: Vec<Labelled>| (samples.len(), samples.iter().filter(|l| trained.contains(&key(l))).count());
        let (n, leaked) = shared(Table2Samples::OwnTestSplit.draw(&model, 4000, 1));
        // All its valid samples were drawn by the larger run, 70 % of them into its training
        // split; a third of its invalid ones were kept, 70 % of those too.
        assert!(n >= 280 && leaked > n / 3, "{leaked} of {n}");
        let (n, leaked) = shared(Table2Samples::Independent.draw(&model, 4000, 1));
        assert_eq!((n >= 280, leaked), (true, 0));
    }

    #[test]
    fn rows_are_normalised_and_empty_rows_are_nan() {
        let mut a = Agreement::default();
        for _ in 0..3 {
            a.add(true, BoneVerdict::Valid);
        }
        a.add(true, BoneVerdict::Invalid(joint_limits_akhter::InvalidReason::OutsideOccupancy));
        a.add(false, BoneVerdict::NotJudged(joint_limits_akhter::NotJudgedReason::Degenerate));
        assert_eq!(a.counts, [[3, 1], [0, 0]]);
        assert_eq!((a.judged(), a.not_judged), (4, 1));
        let p = a.percent();
        assert_eq!(p[0], [75.0, 25.0]);
        assert!(p[1].iter().all(|x| x.is_nan()));
        // Printed, an empty row is a dash with its count of 0, never NaN.
        let md = matrix_markdown(&a, None);
        assert!(md.contains("| ours invalid | – | – | 0 |") && !md.contains("NaN"), "{md}");
        let json = serde_json::to_value(a).unwrap();
        assert_eq!(json["percent"][1], serde_json::json!([null, null]));
        assert_eq!(json["counts"][0][1], 1);
        let b = a.merged(&a);
        assert_eq!((b.counts, b.not_judged), ([[6, 2], [0, 0]], 2));
    }

    #[test]
    fn principal_quaternion_is_the_mean_rotation_whatever_the_signs() {
        let q = Quat::from_rotation_z(0.7) * Quat::from_rotation_x(-0.3);
        let mut m = [[0.0f64; 4]; 4];
        for (k, jitter) in [-0.05f32, 0.0, 0.05].iter().enumerate() {
            let s = q * Quat::from_rotation_y(*jitter);
            // q and −q are one rotation: alternate the signs.
            let v = (if k % 2 == 0 { s } else { -s }).to_array().map(f64::from);
            for r in 0..4 {
                for c in 0..4 {
                    m[r][c] += v[r] * v[c];
                }
            }
        }
        let mean = principal_quat(&m);
        assert!(mean.angle_between(q) < 1e-5, "{mean} vs {q}");
        assert!(mean.w >= 0.0);
        assert_eq!(principal_quat(&[[0.0; 4]; 4]), Quat::IDENTITY);
    }

    #[test]
    fn twist_moves_only_bones_beyond_the_joint_s_own() {
        assert!(!twist_moves_bone("LeftArm", Bone::LeftUpperArm));
        assert!(!twist_moves_bone("RightUpLeg", Bone::RightThigh));
        assert!(twist_moves_bone("LeftShoulder", Bone::LeftUpperArm));
    }

    #[test]
    fn limits_that_saw_the_held_out_subject_are_refused_with_a_command_without_it() {
        let shipped = LimitsArg::shipped("h36m/paper").unwrap();
        let e = given_limits(&shipped, "S8").unwrap_err().to_string();
        assert!(
            e.contains(
                "including the held-out subject S8; pass limits built without it (`train maps --subjects S1,S5,S6,S7`"
            ),
            "{e}"
        );
        let e = given_limits(&shipped, "S1").unwrap_err().to_string();
        assert!(e.contains("(`train maps --subjects S5,S6,S7,S8`"), "{e}");
        let cmu = LimitsArg::shipped("cmu/paper").unwrap();
        let e = given_limits(&cmu, "S8").unwrap_err().to_string();
        assert!(
            e.starts_with(
                "--limits shipped cmu/paper: the comparison takes Human3.6M limits, and these do not fit its skeleton: "
            ),
            "{e}"
        );
    }

    #[test]
    fn a_file_given_for_the_release_folder_is_named_as_a_file() {
        let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("Cargo.toml");
        let args = CompareArgs { model: Some(file.clone()), ..CompareArgs::new() };
        let e = compare(&args).unwrap_err().to_string();
        assert!(
            e.starts_with(&format!("--model {}: a file, not a folder; pass the folder holding ", file.display())),
            "{e}"
        );
    }

    #[test]
    fn defaults_hold_the_protocol() {
        let a = CompareArgs::new();
        assert_eq!(a.subjects, TRAINING_SUBJECTS);
        assert_eq!((a.heldout.as_str(), a.samples, a.seed, a.ensemble), (HELDOUT_SUBJECT, 200_000, 1, 20));
        assert_eq!(a.hidden, [4, 8, 16, 32]);
        let l = learn_args(&a);
        assert_eq!((l.samples, l.seed, l.ensemble, l.epochs), (200_000, 1, 20, 60));
    }
}
