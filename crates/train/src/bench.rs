//! `train bench`: training and inference speed with one fixed configuration, on one thread.
//!
//! The configuration is the one a PyTorch 2.15 reference was measured with (one CPU thread):
//! 8 tanh hidden units, binary cross-entropy, Adam at a constant 1e-2, the 70 000 training
//! samples of a 200 000-sample synthetic set, 20 epochs, batches of 256, one thread. The map is
//! the shipped RightUpLeg map unless `--maps` names another set.
//!
//! Every figure is the best of many short rounds: on a shared machine the fastest round is
//! the one least disturbed by other processes (training: the fastest of `--rounds`
//! networks; inference: of 200 batched calls of 65 536 queries, and of 1000 loops of 4096
//! single queries; map building: of 3 passes; map queries: of 300 passes over 4096 rotations
//! near each joint's region). Every figure but training's also repeats its rounds for at least
//! 1 s: a neighbour's burst on a shared host can outlast a short figure's rounds and slow
//! every one of them.

use crate::mlp::{self, TrainConfig, TrainingSet};
use crate::scan::LimitsArg;
use crate::{data, pipeline};
use anyhow::{Context, Result};
use joint_limits::glam::Quat;
use joint_limits::sampling::{SyntheticDataset, near_boundary, rng, stream, uniform_cube, uniform_so3};
use joint_limits::{Activation, Composition, Grid, JointModel, Judge, LimitSet, Metrics, SwingTwist, shown_path};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::hint::black_box;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// `train bench --help`'s text after the options: the reference, the output, every JSON field.
const FIELDS: &str = "Example:
  cargo run --release -p train -- bench --json

Reference (PyTorch 2.15, one CPU thread, h=8, trained on the shipped h36m/paper RightUpLeg map's
70 000 samples): 1.94 s per network, 21 M queries/s batched, 15.8 µs per single query. The
training line compares with it only in that configuration (no --maps, or --maps h36m/paper);
the inference lines always (an h=8 network's cost does not depend on its map).

Output: one line per measurement, naming what it timed. Each figure is the best (fastest) of
repeated runs on one thread, the run least disturbed by other processes: training's of
--rounds networks, every other of runs repeated for at least 1 s. Times, lower is better;
rates, higher is better. A figure that could not be measured reads 'not measured',
and a last line per such figure says why: no data (without --data and no default data), a
set without discriminators (maps only), or too few rotations that a joint's judge rejects.

JSON (--json): one object; a figure not measured is null, and not_measured says why.
  train_s_per_net          seconds to train one network on config.train_samples (lower is better)
  test_accuracy_pct        accuracy of the first network trained, % of the synthetic test split
                           of the same map (higher is better; a check, not a speed)
  batch_queries_per_s      discriminator probabilities per second, in batched calls of
                           config.batch_queries swing-twists (higher is better)
  single_query_ns          ns for one probability from a quaternion, decomposition included
                           (lower is better)
  map_build_mb_per_s       MB (10^6 bytes) of uncompressed exp-map text per second through gzip
                           decoding, parsing, decomposition and binning into maps (higher is
                           better); null without data
  pose_judge_ns            ns to judge one whole pose from its local quaternions by the set's
                           discriminators (lower is better); null without data or discriminators
  pose_judge_map_ns        the same by the look-up maps alone (lower is better); null without data
  map_query_ns             ns per look-up map query of the limits benched (--maps), on rotations
                           near each joint's region (lower is better)
  calibrated_map_query_ns  the same for the shipped h36m/calibrated limits, whatever --maps says
                           (map_query_ns itself when --maps names them)
  project_map_ns           ns to project a rotation just outside a joint's map onto the map, over
                           every joint of the set (lower is better); null when a joint's map
                           rejects too few of the rotations drawn near its boundary
  project_net_ns           ns to project a rotation near the map's boundary that the discriminator
                           rejects onto the discriminator's region (lower is better); null without
                           discriminators or when a joint's network rejects too few of them
  project_map_far_ns       ns to project a rotation uniform on SO(3) that the map rejects onto the
                           map (lower is better); null when a joint's map rejects too few
  score_grad_ns            ns for a discriminator's logit with its gradients from a quaternion,
                           on project_map_ns's rotations (lower is better); null without
                           discriminators or those rotations
  ffi_overhead_ns          ns the C call jl_is_valid costs over the Rust JointModel::is_valid
                           (lower is better; a small negative value is timing noise)
  not_measured             for every null figure, its field name and the reason
  config                   what was measured, how:
    joint                  the joint whose map the training samples come from
    maps                   the set of limits measured (shipped h36m/paper, or a folder)
    pytorch_reference      true when the training figure's configuration is the PyTorch
                           reference's, so that the two compare
    hidden                 hidden units of the networks
    activation             their hidden activation
    loss                   the training loss
    optimizer              the optimiser
    learning_rate          its constant step size
    train_samples          training samples (balanced: half valid, half invalid)
    epochs                 epochs per network (no early stopping)
    batch                  samples per mini-batch (half valid, half invalid)
    threads                threads every figure ran on
    batch_queries          queries per batched call
    map_build_input        what map_build_mb_per_s read, and its size; null when not measured
    pose_input             what the pose figures judged; null when not measured
    timing                 how many runs each figure is the best of, at least";

/// Arguments of `train bench`.
#[derive(clap::Args, Debug, Clone)]
#[command(after_help = FIELDS)]
pub struct BenchArgs {
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// The set measured, a folder or a shipped set (a method alone is Human3.6M's here): its
    /// RightUpLeg map gives the training samples, all its joints the pose and enforcing
    /// figures [default: h36m/paper].
    #[arg(long, value_name = "DIR|NAME")]
    pub maps: Option<LimitsArg>,
    /// Exp-map files for the map-building and pose figures (a directory or a file; an error
    /// if it holds none). Default: $JOINT_LIMITS_DATA/h36m/S1, else ../shared/data/h36m/S1 from
    /// the current folder, and those figures are not measured if it holds none.
    #[arg(long, value_name = "DIR")]
    pub data: Option<PathBuf>,
    /// Networks trained for the training figure, 1 to 1000 (the fastest counts; all have the
    /// same data).
    #[arg(long, value_name = "N", default_value_t = 5, value_parser = crate::count_in(1..=1000), allow_negative_numbers = true)]
    pub rounds: usize,
}

/// The fixed configuration, as reported.
#[derive(Clone, Debug, serde::Serialize)]
pub struct BenchConfig {
    /// Joint whose map the samples come from.
    pub joint: String,
    /// The set that map is of (`shipped h36m/paper`, or the folder).
    pub maps: String,
    /// Whether the training figure's configuration is the PyTorch reference's (the shipped
    /// h36m/paper map's 70 000 samples); the text compares with it only then.
    pub pytorch_reference: bool,
    /// Hidden units.
    pub hidden: usize,
    /// Hidden activation.
    pub activation: &'static str,
    /// Loss.
    pub loss: &'static str,
    /// Optimiser and its constant step size.
    pub optimizer: &'static str,
    /// Step size.
    pub learning_rate: f32,
    /// Training samples (balanced).
    pub train_samples: usize,
    /// Epochs (no early stopping).
    pub epochs: usize,
    /// Mini-batch size (half valid, half invalid).
    pub batch: usize,
    /// Threads.
    pub threads: usize,
    /// Queries per batched call.
    pub batch_queries: usize,
    /// What the map-building figure read, and in which unit; `None` if not measured.
    pub map_build_input: Option<String>,
    /// What the pose figures judged; `None` if not measured.
    pub pose_input: Option<String>,
    /// How timings were taken.
    pub timing: String,
}

/// The figures of `train bench --json`.
#[derive(Clone, Debug, serde::Serialize)]
pub struct BenchReport {
    /// Seconds to train one network.
    pub train_s_per_net: f64,
    /// Test accuracy of the first of these networks, %.
    pub test_accuracy_pct: f32,
    /// Batched probabilities per second, one thread.
    pub batch_queries_per_s: f64,
    /// Nanoseconds for one probability from a quaternion (decomposition included).
    pub single_query_ns: f64,
    /// Megabytes of uncompressed exp-map text per second through gzip decoding, parsing,
    /// decomposition and binning, one thread; `None` without the data.
    pub map_build_mb_per_s: Option<f64>,
    /// Nanoseconds to judge one whole 14-joint pose from its local quaternions with the
    /// discriminators ([`joint_limits::BoundLimits::judge_into`]); `None` without the data or
    /// without discriminators.
    pub pose_judge_ns: Option<f64>,
    /// The same with the look-up maps alone.
    pub pose_judge_map_ns: Option<f64>,
    /// Nanoseconds for one look-up map query (`LookupMap::is_valid` on a swing-twist) of the
    /// limits benched, on rotations near each joint's region (every joint).
    pub map_query_ns: f64,
    /// The same for the shipped calibrated limits (all 14 joints).
    pub calibrated_map_query_ns: f64,
    /// Nanoseconds to project one invalid rotation onto a joint's look-up map (all 14 joints
    /// of the limits, rotations near each map's boundary); `None` if too few were found.
    pub project_map_ns: Option<f64>,
    /// The same rotations, invalid by the discriminator, projected onto it; `None` if too few
    /// were found or without discriminators.
    pub project_net_ns: Option<f64>,
    /// The same rotations far from the limits (uniform on SO(3)) projected onto the map;
    /// `None` if too few were found.
    pub project_map_far_ns: Option<f64>,
    /// Nanoseconds for the discriminator's score with its gradients from a quaternion; `None`
    /// without discriminators.
    pub score_grad_ns: Option<f64>,
    /// Nanoseconds `jl_is_valid` costs over `JointModel::is_valid` (the C call through a
    /// function pointer, as C makes it).
    pub ffi_overhead_ns: f64,
    /// Why each figure that is `None` was not measured, by its field's name.
    pub not_measured: BTreeMap<&'static str, String>,
    /// The configuration.
    pub config: BenchConfig,
}

/// The bench's training configuration.
#[must_use]
pub fn config() -> TrainConfig {
    TrainConfig {
        hidden: 8,
        activation: Activation::Tanh,
        learning_rate: 1e-2,
        final_lr_fraction: 1.0,
        batch: 256,
        max_epochs: 20,
        patience: None,
    }
}

/// The reference, measured with PyTorch 2.15 on one CPU thread for the same configuration:
/// seconds per network, batched queries per second (h=8), ns per single query.
const PYTORCH: (f64, f64, f64) = (1.94, 21e6, 15.8e3);

const JOINT: &str = "RightUpLeg";
const BATCH_QUERIES: usize = 1 << 16;

/// The training samples of the PyTorch reference.
const REFERENCE_SAMPLES: usize = 70_000;

/// Whether training on `samples` from the maps labelled `maps` is the PyTorch reference's
/// configuration (the rest of it is fixed).
fn is_reference(maps: &str, samples: usize) -> bool {
    maps == pipeline::shipped_maps().label() && samples == REFERENCE_SAMPLES
}

/// The least time over which [`best_of`] repeats its rounds. On this project's shared 2-core
/// host the fastest of 200 rounds of whole poses judged (11 ms) was half as slow again in 24
/// of 25 runs; repeated for 0.5 s, in 19 of 25; for 1.5 s, in 8 of 25. A longer window keeps
/// lowering that share without reaching zero; 1 s keeps a whole bench near 15 s.
const WINDOW: Duration = Duration::from_secs(1);

/// The best (smallest) timing of `f`, in seconds, over at least `rounds` rounds and at least
/// [`WINDOW`].
fn best_of(rounds: usize, mut f: impl FnMut()) -> f64 {
    let start = Instant::now();
    let mut best = f64::INFINITY;
    let mut done = 0;
    while done < rounds.max(1) || start.elapsed() < WINDOW {
        let t = Instant::now();
        f();
        best = best.min(t.elapsed().as_secs_f64());
        done += 1;
    }
    best
}

/// The exp-map files of the map-building and pose figures, and what they were found in.
struct MapData {
    /// The folder or file given (or the default folder).
    source: PathBuf,
    /// The files found in it.
    files: Vec<PathBuf>,
}

/// The default folder of the map-building and pose figures.
fn default_data() -> PathBuf {
    data::shared_data_dir().join("h36m/S1")
}

/// The files of `--data` (an error if it is missing or holds none: the user asked for them),
/// else those of [`default_data`], or `None` if it holds none.
fn map_files(data: Option<&Path>) -> Result<Option<MapData>> {
    match data {
        Some(dir) => {
            let files = data::find_files(dir).with_context(|| {
                format!(
                    "--data {}: expected the exp-map files of the map-building and pose figures (a folder or a file); pass a folder holding them, or leave --data out for {}",
                    shown_path(dir),
                    shown_path(&default_data())
                )
            })?;
            Ok(Some(MapData { source: dir.to_owned(), files }))
        }
        None => {
            let dir = default_data();
            Ok(data::find_files(&std::fs::canonicalize(&dir).unwrap_or_else(|_| dir.clone()))
                .ok()
                .map(|files| MapData { source: dir, files }))
        }
    }
}

/// What the map-building figure read: the folder or file given, not a folder of its files.
fn map_input_label(data: &MapData, bytes: u64) -> String {
    let n = data.files.len();
    let mb = bytes as f64 / 1e6;
    if data.source.is_dir() {
        format!(
            "{} of {}: {mb:.1} MB of text (uncompressed)",
            joint_limits::counted(n, "file"),
            shown_path(&data.source)
        )
    } else {
        format!("{}: {mb:.1} MB of text (uncompressed)", shown_path(&data.source))
    }
}

/// Uncompressed size of `files`.
fn text_bytes(files: &[PathBuf]) -> Result<u64> {
    let mut total = 0u64;
    for f in files {
        let file = std::fs::File::open(f).with_context(|| format!("{}: cannot open", shown_path(f)))?;
        let mut input: Box<dyn Read> = if f.extension().is_some_and(|e| e == "gz") {
            Box::new(flate2::read::MultiGzDecoder::new(file))
        } else {
            Box::new(file)
        };
        total += std::io::copy(&mut input, &mut std::io::sink())
            .with_context(|| format!("{}: cannot read", shown_path(f)))?;
    }
    Ok(total)
}

/// The map query of `set`: 4,096 rotations per joint drawn near its region
/// (`sampling::near_region`, as its discriminator's training samples are), the fastest of 300
/// passes.
fn map_query(set: &LimitSet) -> f64 {
    let mut rng = rng(4);
    let queries: Vec<(&joint_limits::LookupMap, Vec<SwingTwist>)> = set
        .models()
        .map(|m| {
            let map = m.map();
            let st = (0..4096).filter_map(|_| joint_limits::sampling::near_region(map, &mut rng)).collect();
            (map, st)
        })
        .collect();
    let n: usize = queries.iter().map(|(_, st)| st.len()).sum();
    let s = best_of(300, || {
        for (map, st) in &queries {
            let valid = st.iter().filter(|&&q| map.is_valid(black_box(q))).count();
            black_box(valid);
        }
    });
    s * 1e9 / n.max(1) as f64
}

/// The samples of the synthetic set whose training split the networks train on.
const SAMPLES: usize = 200_000;

/// The training figure.
struct Training {
    /// The fastest network's seconds.
    seconds: f64,
    /// The first network.
    discriminator: joint_limits::Discriminator,
    /// Its accuracy on the synthetic test split, %.
    accuracy_pct: f32,
    /// Training samples.
    samples: usize,
}

/// Trains `rounds` networks (different seeds, same data) on the training split of a synthetic
/// set of `samples` from `model`'s map.
///
/// # Errors
/// If the split cannot fill the batches (a map too small), as `train --joint` says it.
fn training(model: &JointModel, samples: usize, cfg: &TrainConfig, rounds: usize) -> Result<Training> {
    let ds = SyntheticDataset::generate(model.map(), samples, 1);
    pipeline::check_training_samples(model.joint(), &ds.train, &format!("bench draws a fixed {samples} samples"))?;
    let set = TrainingSet::new(&ds.train);
    let mut runs: Vec<(f64, mlp::Trained)> = (0..rounds)
        .map(|i| {
            let t = Instant::now();
            let trained = mlp::train(cfg, &set, &ds.validation, &mut stream(1, i as u64));
            (t.elapsed().as_secs_f64(), trained)
        })
        .collect();
    // The accuracy is the first network's, whichever ran fastest.
    let seconds = runs.iter().map(|r| r.0).fold(f64::INFINITY, f64::min);
    let discriminator = runs.swap_remove(0).1.discriminator;
    let accuracy_pct = mlp::evaluate(&discriminator, &ds.test).accuracy;
    Ok(Training { seconds, discriminator, accuracy_pct, samples: ds.train.len() })
}

/// The pose figures on every 10th frame of `file`: ns per whole pose by the discriminators
/// (`None`, its reason in `not_measured`, where `no_net` says why not) and by the maps alone,
/// and what they judged.
fn pose_figures(
    limits: &LimitSet,
    file: &Path,
    no_net: Option<&str>,
    not_measured: &mut BTreeMap<&'static str, String>,
) -> Result<(Option<f64>, f64, String)> {
    let motion = joint_limits::Motion::read(file, None)?;
    let bound = limits.bind(&motion.skeleton).with_context(|| format!("{}: pose figures", shown_path(file)))?;
    let poses: Vec<&[Quat]> = motion.frames.iter().step_by(10).map(|f| f.rotations.as_slice()).collect();
    let mut verdict = joint_limits::PoseVerdict::default();
    let mut per_pose = |judge: Judge| {
        let s = best_of(200, || {
            for p in &poses {
                bound.judge_into(black_box(p), judge, &mut verdict);
                black_box(&verdict);
            }
        });
        s * 1e9 / poses.len().max(1) as f64
    };
    let net = match no_net {
        Some(reason) => {
            not_measured.insert("pose_judge_ns", reason.to_owned());
            None
        }
        None => Some(per_pose(Judge::Discriminator)),
    };
    let map = per_pose(Judge::Map);
    Ok((net, map, format!("{} poses of {} ({} joints judged)", poses.len(), shown_path(file), bound.len())))
}

/// Measures everything on one thread.
///
/// # Errors
/// If the map cannot be read.
pub fn measure(args: &BenchArgs) -> Result<BenchReport> {
    // The set is loaded once: its RightUpLeg map trains, all its joints give the other figures.
    let maps = args.maps.clone().unwrap_or_else(pipeline::shipped_maps);
    let maps_label = maps.label();
    let limits = maps.load()?;
    let model = limits
        .get(JOINT)
        .cloned()
        .ok_or_else(|| pipeline::no_map_of(&maps_label, JOINT, limits.models().map(JointModel::joint)))?;
    // The data first: a --data that holds none is an error before any training.
    let map_data = map_files(args.data.as_deref())?;
    let no_data = || {
        format!(
            "no exp-map files found in {} (pass --data, or set JOINT_LIMITS_DATA to the folder holding h36m/S1)",
            shown_path(&default_data())
        )
    };
    let rounds = args.rounds;
    let mut not_measured = BTreeMap::new();

    let cfg = config();
    let train = training(&model, SAMPLES, &cfg, rounds).with_context(|| {
        format!(
            "--maps {maps_label}: the training figure trains on its {JOINT} map; pass a set whose {JOINT} map was built from more frames (or leave --maps out for {})",
            pipeline::SHIPPED_MAPS
        )
    })?;
    let (train_s, accuracy, d) = (train.seconds, train.accuracy_pct, train.discriminator);

    // Batched inference over cube samples.
    let mut rng = rng(2);
    let st: Vec<SwingTwist> = (0..BATCH_QUERIES).map(|_| uniform_cube(&mut rng)).collect();
    let mut out = vec![0.0f32; st.len()];
    let batch_s = best_of(200, || d.probabilities(black_box(&st), &mut out));
    let batch_qps = st.len() as f64 / batch_s;

    // Single queries from quaternions, through the joint model (frame, decomposition, net).
    let provenance = model.provenance().clone();
    let joint = model.with_discriminator(d, Metrics::default(), provenance);
    let quats: Vec<joint_limits::glam::Quat> =
        st[..4096].iter().map(|s| s.to_quat_in_frame(joint.frame(), joint.composition())).collect();
    let single_s = best_of(1000, || {
        let sum: f32 = quats.iter().map(|&q| joint.probability(black_box(q))).sum();
        black_box(sum);
    });
    let single_ns = single_s * 1e9 / quats.len() as f64;

    // Map building on one thread.
    let (map_mb_s, map_input) = match &map_data {
        Some(input) => {
            let files = &input.files;
            let bytes = text_bytes(files)?;
            let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
            let hidden = indicatif::ProgressBar::hidden();
            let mut result = Ok(());
            let s = best_of(3, || {
                if let Err(e) = pool.install(|| data::build_maps(files, None, Grid::PAPER, &hidden)) {
                    result = Err(e);
                }
            });
            result?;
            (Some(bytes as f64 / 1e6 / s), Some(map_input_label(input, bytes)))
        }
        None => {
            not_measured.insert("map_build_mb_per_s", no_data());
            (None, None)
        }
    };

    // Whole poses of real motion (every 10th frame of the first file), judged by the set the
    // map came from.
    let no_net = missing_discriminators(&limits);
    let (pose_ns, pose_map_ns, pose_input) = match map_data.as_ref().and_then(|d| d.files.first()) {
        Some(file) => {
            let (net, map, input) = pose_figures(&limits, file, no_net.as_deref(), &mut not_measured)?;
            (net, Some(map), Some(input))
        }
        None => {
            not_measured.insert("pose_judge_ns", no_data());
            not_measured.insert("pose_judge_map_ns", no_data());
            (None, None, None)
        }
    };
    // Enforcing: projections, scores and the C call, on every joint of the limits.
    let enforce = enforcing(&limits, no_net.as_deref())?;
    not_measured.extend(enforce.not_measured);
    let map_query_ns = map_query(&limits);
    let calibrated = LimitsArg::shipped("h36m/calibrated").context("a shipped set")?;
    // Timed once when --maps names that very set.
    let calibrated_map_query_ns =
        if maps_label == calibrated.label() { map_query_ns } else { map_query(&calibrated.load()?) };

    Ok(BenchReport {
        train_s_per_net: train_s,
        test_accuracy_pct: accuracy,
        batch_queries_per_s: batch_qps,
        single_query_ns: single_ns,
        map_build_mb_per_s: map_mb_s,
        pose_judge_ns: pose_ns,
        pose_judge_map_ns: pose_map_ns,
        map_query_ns,
        calibrated_map_query_ns,
        project_map_ns: enforce.project_map_ns,
        project_net_ns: enforce.project_net_ns,
        project_map_far_ns: enforce.project_map_far_ns,
        score_grad_ns: enforce.score_grad_ns,
        ffi_overhead_ns: enforce.ffi_overhead_ns,
        not_measured,
        config: BenchConfig {
            joint: JOINT.to_owned(),
            pytorch_reference: is_reference(&maps_label, train.samples),
            maps: maps_label,
            hidden: cfg.hidden,
            activation: cfg.activation.name(),
            loss: "binary cross-entropy",
            optimizer: "Adam",
            learning_rate: cfg.learning_rate,
            train_samples: train.samples,
            epochs: cfg.max_epochs,
            batch: cfg.batch,
            threads: 1,
            batch_queries: BATCH_QUERIES,
            map_build_input: map_input,
            pose_input,
            timing: format!(
                "best of: {rounds} networks trained; and of these, each repeated for at least {window} s and at least as often as given: 200 batched calls; 1000 loops of 4096 single queries (distinct quaternions); 200 passes over the poses; 3 map builds; 200 loops of {PER_JOINT} projections per joint of all the limits' joints (invalid rotations near each map's boundary, or uniform on SO(3), from at most {PER_JOINT} × {TRIES_PER_ROTATION} draws per joint); 300 loops of those rotations' scores; 300 loops of 4096 C and Rust validity calls; 300 passes over 4096 rotations near each map of the limits, and of the shipped calibrated limits",
                window = WINDOW.as_secs_f64()
            ),
        },
    })
}

/// The enforcing figures of [`BenchReport`]; `None` where not measured, with the reason in
/// `not_measured`.
struct Enforcing {
    project_map_ns: Option<f64>,
    project_net_ns: Option<f64>,
    project_map_far_ns: Option<f64>,
    score_grad_ns: Option<f64>,
    ffi_overhead_ns: f64,
    not_measured: Vec<(&'static str, String)>,
}

/// Rotations of each joint wanted for the enforcing figures.
const PER_JOINT: usize = 64;

/// Draws allowed per rotation wanted: a joint whose judge rejects fewer than one draw in this
/// many leaves its figure not measured rather than drawing for ever.
const TRIES_PER_ROTATION: usize = 200;

/// Rotations of joints, each with its joint's model.
type Queries<'a> = [(&'a JointModel, Quat)];

/// The invalid rotations of [`invalid_rotations`].
struct Invalid<'a> {
    /// Up to `per_joint` rotations of each joint.
    rotations: Vec<(&'a JointModel, Quat)>,
    /// The joints with fewer, how many they have, and whether the search stopped because the
    /// joint's map is empty (nothing to draw near).
    short: Vec<(&'a str, usize, bool)>,
    /// Rotations wanted per joint.
    per_joint: usize,
    /// Draws allowed per joint.
    tries: usize,
}

impl Invalid<'_> {
    /// The rotations if every joint has its `per_joint`, else why the figure of `what` is not
    /// measured: a figure of some of the joints is not one of all of them.
    fn all(&self, what: &str) -> Result<&Queries<'_>, String> {
        if self.short.is_empty() {
            return Ok(&self.rotations);
        }
        let joints: Vec<String> = self
            .short
            .iter()
            .map(|(j, n, empty)| {
                if *empty {
                    format!("{j} ({n}: its map is empty)")
                } else {
                    format!("{j} ({n} in {} draws)", self.tries)
                }
            })
            .collect();
        Err(format!(
            "found fewer than {} {what} for {}; the figure is of all the set's joints or not measured",
            self.per_joint,
            joints.join(", ")
        ))
    }
}

/// Up to `per_joint` local rotations of every model of `set` that `judge` rejects, near each
/// map's boundary (`near`) or uniform on SO(3), from at most `per_joint × TRIES_PER_ROTATION`
/// draws per joint (deterministic: the same set gives the same rotations).
fn invalid_rotations(set: &LimitSet, per_joint: usize, near: bool, judge: Judge) -> Invalid<'_> {
    let mut rng = rng(7);
    let tries = per_joint * TRIES_PER_ROTATION;
    let mut out = Invalid { rotations: Vec::new(), short: Vec::new(), per_joint, tries };
    for m in set.models() {
        let (mut n, mut empty) = (0, false);
        for _ in 0..tries {
            if n == per_joint {
                break;
            }
            let q = if near {
                near_boundary(m.map(), &mut rng).map(|st| st.to_quat_in_frame(m.frame(), m.composition()))
            } else {
                Some(uniform_so3(&mut rng).to_quat(Composition::Intrinsic))
            };
            let Some(q) = q else {
                empty = true;
                break;
            };
            let valid = match judge {
                Judge::Map => m.swing_twist(q).is_some_and(|s| m.map().is_valid(s)),
                Judge::Discriminator => m.is_valid(q),
            };
            if !valid {
                out.rotations.push((m, q));
                n += 1;
            }
        }
        if n < per_joint {
            out.short.push((m.joint(), n, empty));
        }
    }
    out
}

/// The rotations of the figure `field`, or `None` with its reason pushed onto `not_measured`.
fn measurable<'q>(
    field: &'static str,
    rotations: Result<&'q Queries<'q>, String>,
    not_measured: &mut Vec<(&'static str, String)>,
) -> Option<&'q Queries<'q>> {
    rotations.map_err(|reason| not_measured.push((field, reason))).ok()
}

/// Why the discriminator figures of `set` are not measured: `None` if every joint has a
/// discriminator. A figure of some joints' discriminators would not be one of the set's, and
/// without one a joint's "discriminator" figure would time its map (or nothing).
fn missing_discriminators(set: &LimitSet) -> Option<String> {
    let without: Vec<&str> = set.models().filter(|m| m.discriminator().is_none()).map(JointModel::joint).collect();
    if without.is_empty() {
        None
    } else if without.len() == set.len() {
        Some("the set has no discriminators (maps only, as `train maps` writes them; `train table --maps DIR` trains them)".to_owned())
    } else {
        Some(format!(
            "no discriminator for {} of the set's {} joints ({}); `train table --maps DIR` trains them",
            without.len(),
            set.len(),
            without.join(", ")
        ))
    }
}

/// Times projections, scores and the C call on `set`; `no_net` is why its discriminator
/// figures are not measured ([`missing_discriminators`]).
fn enforcing(set: &LimitSet, no_net: Option<&str>) -> Result<Enforcing> {
    // Every map's search tables are built before timing (once per map, on first use).
    for m in set.models() {
        let _ = m.project(Quat::from_xyzw(1.0, 0.0, 0.0, 0.0), Judge::Map);
    }
    let per_call = |queries: &Queries, judge: Judge| {
        let s = best_of(200, || {
            let moved: f32 =
                queries.iter().map(|(m, q)| m.project(black_box(*q), judge).map_or(0.0, |p| p.angle)).sum();
            black_box(moved);
        });
        s * 1e9 / queries.len().max(1) as f64
    };
    let mut not_measured = Vec::new();
    let mut rotations_of = |field, rotations| measurable(field, rotations, &mut not_measured);
    let near_map = invalid_rotations(set, PER_JOINT, true, Judge::Map);
    // Not searched for without discriminators: `is_valid` would judge them by the maps.
    let near_net = no_net.is_none().then(|| invalid_rotations(set, PER_JOINT, true, Judge::Discriminator));
    let net_rotations = |near: &str| -> Result<&Queries, String> {
        match (&near_net, no_net) {
            (Some(r), _) => r.all(near),
            (None, reason) => Err(reason.unwrap_or_default().to_owned()),
        }
    };
    let far = invalid_rotations(set, PER_JOINT, false, Judge::Map);
    const NEAR_MAP: &str = "rotations near the map's boundary that the map rejects";
    let project_map_ns = rotations_of("project_map_ns", near_map.all(NEAR_MAP)).map(|r| per_call(r, Judge::Map));
    let project_net_ns = rotations_of(
        "project_net_ns",
        net_rotations("rotations near the map's boundary that the discriminator rejects"),
    )
    .map(|r| per_call(r, Judge::Discriminator));
    let project_map_far_ns =
        rotations_of("project_map_far_ns", far.all("rotations uniform on SO(3) that the map rejects"))
            .map(|r| per_call(r, Judge::Map));
    let score_rotations = match no_net {
        Some(reason) => Err(reason.to_owned()),
        None => near_map.all(NEAR_MAP),
    };
    let score_grad_ns = rotations_of("score_grad_ns", score_rotations).map(|r| {
        let s = best_of(300, || {
            let sum: f32 = r.iter().map(|(m, q)| m.score(black_box(*q)).map_or(0.0, |s| s.logit)).sum();
            black_box(sum);
        });
        s * 1e9 / r.len().max(1) as f64
    });

    // The C call through a function pointer, against the Rust call, on RightUpLeg (or the
    // first joint).
    let joint = set.models().position(|m| m.joint() == JOINT).unwrap_or(0);
    let model = set.models().nth(joint).context("limits without a joint")?;
    let handle = joint_limits_ffi::JlLimits::from_set(set.clone());
    let mut rng = rng(3);
    let quats: Vec<Quat> = (0..4096).map(|_| uniform_so3(&mut rng).to_quat(Composition::Intrinsic)).collect();
    let arrays: Vec<[f32; 4]> = quats.iter().map(|q| q.to_array()).collect();
    type Valid =
        unsafe extern "C" fn(*const joint_limits_ffi::JlLimits, std::ffi::c_int, *const f32) -> std::ffi::c_int;
    let valid: Valid = black_box(joint_limits_ffi::jl_is_valid);
    let index = std::ffi::c_int::try_from(joint)?;
    let rust_s = best_of(300, || {
        black_box(quats.iter().filter(|&&q| model.is_valid(black_box(q))).count());
    });
    let c_s = best_of(300, || {
        // SAFETY: `handle` is live for this function and each array holds 4 floats.
        black_box(
            arrays.iter().filter(|a| unsafe { valid(black_box(&raw const *handle), index, a.as_ptr()) } == 1).count(),
        );
    });
    let ffi_overhead_ns = (c_s - rust_s) * 1e9 / quats.len() as f64;
    Ok(Enforcing { project_map_ns, project_net_ns, project_map_far_ns, score_grad_ns, ffi_overhead_ns, not_measured })
}

/// Runs `train bench`.
///
/// # Errors
/// If the map cannot be read.
pub fn run(args: &BenchArgs) -> Result<()> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    let r = pool.install(|| measure(args))?;
    if args.json {
        return crate::print(format_args!("{}\n", serde_json::to_string(&r)?));
    }
    crate::print(format_args!("{}", text(&r)))
}

/// A figure in nanoseconds with `decimals`, or "not measured".
fn ns(figure: Option<f64>, decimals: usize) -> String {
    figure.map_or_else(|| "not measured".to_owned(), |v| format!("{v:.decimals$} ns"))
}

/// The text output: a line per measurement, then why each figure not measured was not.
fn text(r: &BenchReport) -> String {
    let c = &r.config;
    let pose = match &c.pose_input {
        Some(input) => format!(
            "whole pose ({input}): {} by the discriminators, {} by the maps",
            ns(r.pose_judge_ns, 0),
            ns(r.pose_judge_map_ns, 0)
        ),
        None => "whole pose: not measured".to_owned(),
    };
    let map_building = match (r.map_build_mb_per_s, &c.map_build_input) {
        (Some(mb), Some(input)) => format!("map building ({input}): {mb:.0} MB/s"),
        _ => "map building: not measured".to_owned(),
    };
    let reference = if c.pytorch_reference {
        format!("{:.0}× faster than PyTorch's {} s", PYTORCH.0 / r.train_s_per_net, PYTORCH.0)
    } else {
        format!(
            "not compared with PyTorch's {} s, which trained on the shipped {}'s {REFERENCE_SAMPLES} samples",
            PYTORCH.0,
            pipeline::SHIPPED_MAPS
        )
    };
    let lines = [
        format!(
            "training ({} of {} × h={} {}, {}, {} lr {}, {} samples, {} epochs, batch {}, 1 thread): {:.3} s per network ({reference}), test accuracy {:.2} %",
            c.joint,
            c.maps,
            c.hidden,
            c.activation,
            c.loss,
            c.optimizer,
            c.learning_rate,
            c.train_samples,
            c.epochs,
            c.batch,
            r.train_s_per_net,
            r.test_accuracy_pct
        ),
        format!(
            "batched inference (h=8, {} queries a call): {:.0} M queries/s (PyTorch: {:.0} M)",
            c.batch_queries,
            r.batch_queries_per_s / 1e6,
            PYTORCH.1 / 1e6
        ),
        format!("single query from a quaternion: {:.1} ns (PyTorch: {} µs)", r.single_query_ns, PYTORCH.2 / 1e3),
        pose,
        format!(
            "look-up map query near each joint's region: {:.1} ns ({}), {:.1} ns (shipped h36m/calibrated)",
            r.map_query_ns, c.maps, r.calibrated_map_query_ns
        ),
        map_building,
        format!(
            "projection per joint: {} onto the map, {} onto the discriminator (near the boundary), {} onto the map from SO(3)-uniform rotations",
            ns(r.project_map_ns, 0),
            ns(r.project_net_ns, 0),
            ns(r.project_map_far_ns, 0)
        ),
        format!(
            "score with its gradients: {}; the C call over the Rust call: {:.1} ns",
            ns(r.score_grad_ns, 1),
            r.ffi_overhead_ns
        ),
    ];
    let mut out = lines.join("\n");
    for (field, reason) in &r.not_measured {
        let _ = write!(out, "\nnot measured: {field}: {reason}");
    }
    out.push('\n');
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        bench: BenchArgs,
    }

    fn parse(args: &[&str]) -> Result<BenchArgs, clap::Error> {
        Cli::try_parse_from(std::iter::once("bench").chain(args.iter().copied())).map(|c| c.bench)
    }

    #[test]
    fn a_data_given_that_holds_no_files_is_an_error() {
        let empty = tempfile::tempdir().unwrap();
        for dir in [Path::new("/nonexistent/bench-data"), empty.path()] {
            let err = map_files(Some(dir)).err().unwrap_or_else(|| panic!("{}: accepted", dir.display()));
            let text = format!("{err:#}");
            assert!(text.starts_with("--data ") && text.contains("expected the exp-map files"), "{text}");
        }
    }

    #[test]
    fn the_map_building_label_names_the_folder_given() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir(dir.path().join("S1")).unwrap();
        for name in ["a.txt", "b.txt"] {
            std::fs::write(dir.path().join("S1").join(name), "0 0 0\n").unwrap();
        }
        let data = map_files(Some(dir.path())).unwrap().unwrap();
        assert_eq!(data.files.len(), 2);
        let label = map_input_label(&data, 2_500_000);
        assert_eq!(label, format!("2 files of {}: 2.5 MB of text (uncompressed)", dir.path().display()));
        let file = dir.path().join("S1/a.txt");
        let one = map_files(Some(&file)).unwrap().unwrap();
        assert_eq!(map_input_label(&one, 6), format!("{}: 0.0 MB of text (uncompressed)", file.display()));
    }

    /// The shipped RightUpLeg model with a map of the one rotation `st`.
    fn tiny_map_model(st: SwingTwist) -> JointModel {
        let set = pipeline::SHIPPED_MAPS.parse::<LimitsArg>().unwrap().load().unwrap();
        let model = set.get(JOINT).unwrap().clone();
        let mut builder = joint_limits::LookupMapBuilder::new(Grid::PAPER);
        builder.add(st);
        let provenance = model.provenance().clone();
        model.with_map(builder.build(), provenance)
    }

    #[test]
    fn a_map_too_small_to_train_on_is_an_error_not_a_panic() {
        let model = tiny_map_model(SwingTwist::new(0.1, 0.2, 0.3));
        let err = training(&model, 4000, &config(), 1).err().expect("a one-bin map trained");
        let text = format!("{err:#}");
        assert!(text.contains("RightUpLeg: the map's valid region is too small"), "{text}");
    }

    /// The set of `models`, as a loaded set holds them.
    fn set_of(models: &[JointModel]) -> LimitSet {
        let files: Vec<(String, Vec<u8>)> =
            models.iter().map(|m| (format!("{}.jlim", m.joint()), m.to_bytes().unwrap())).collect();
        LimitSet::from_bytes("test", files.iter().map(|(n, b)| (n.as_str(), b.as_slice()))).unwrap()
    }

    /// The shipped RightUpLeg model with a discriminator that accepts every rotation.
    fn accepting_everything() -> JointModel {
        let set = pipeline::SHIPPED_MAPS.parse::<LimitsArg>().unwrap().load().unwrap();
        let model = set.get(JOINT).unwrap().clone();
        let weights = joint_limits::DiscriminatorWeights {
            activation: Activation::Tanh,
            w1: vec![0.0; 3],
            b1: vec![0.0],
            w2: vec![0.0],
            b2: 10.0,
        };
        let d = joint_limits::Discriminator::new(weights).unwrap();
        let provenance = model.provenance().clone();
        model.with_discriminator(d, Metrics::default(), provenance)
    }

    #[test]
    fn a_discriminator_rejecting_nothing_near_the_boundary_leaves_its_projection_not_measured() {
        let set = set_of(&[accepting_everything()]);
        // On a thread, so that a search that never ends fails the test rather than hanging it.
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let _ = tx.send(
                enforcing(&set, missing_discriminators(&set).as_deref())
                    .map(|e| (e.project_net_ns, e.project_map_ns, e.not_measured)),
            );
        });
        let (net, map, not_measured) = rx
            .recv_timeout(std::time::Duration::from_secs(120))
            .expect("the search for invalid rotations hung")
            .unwrap();
        assert_eq!(net, None);
        assert!(map.is_some_and(f64::is_finite), "{map:?}");
        let reasons: Vec<&str> = not_measured.iter().map(|(f, _)| *f).collect();
        assert_eq!(reasons, ["project_net_ns"]);
        let reason = &not_measured[0].1;
        assert!(reason.contains("RightUpLeg (0 in 12800 draws)"), "{reason}");
    }

    #[test]
    fn an_empty_map_is_named_as_such_not_as_a_search_of_every_draw() {
        let set = pipeline::SHIPPED_MAPS.parse::<LimitsArg>().unwrap().load().unwrap();
        let model = set.get(JOINT).unwrap().clone();
        let provenance = model.provenance().clone();
        let empty = set_of(&[model.with_map(joint_limits::LookupMapBuilder::new(Grid::PAPER).build(), provenance)]);
        let invalid = invalid_rotations(&empty, 4, true, Judge::Map);
        let reason = invalid.all("invalid rotations").expect_err("an empty map gave rotations near its boundary");
        assert_eq!(
            reason,
            "found fewer than 4 invalid rotations for RightUpLeg (0: its map is empty); \
             the figure is of all the set's joints or not measured"
        );
    }

    /// The shipped paper set's `joints`, their discriminators dropped.
    fn maps_only(joints: &[&str]) -> Vec<JointModel> {
        let set = pipeline::SHIPPED_MAPS.parse::<LimitsArg>().unwrap().load().unwrap();
        joints
            .iter()
            .map(|j| {
                let m = set.get(j).unwrap().clone();
                let (map, provenance) = (m.map().clone(), m.provenance().clone());
                m.with_map(map, provenance)
            })
            .collect()
    }

    #[test]
    fn a_set_without_discriminators_has_its_discriminator_figures_not_measured() {
        let set = set_of(&maps_only(&[JOINT]));
        let no_net = missing_discriminators(&set);
        let reason = no_net.clone().unwrap();
        assert!(reason.starts_with("the set has no discriminators"), "{reason}");
        let e = enforcing(&set, no_net.as_deref()).unwrap();
        assert_eq!((e.project_net_ns, e.score_grad_ns), (None, None));
        assert!(e.project_map_ns.is_some() && e.project_map_far_ns.is_some());
        let fields: Vec<&str> = e.not_measured.iter().map(|(f, _)| *f).collect();
        assert_eq!(fields, ["project_net_ns", "score_grad_ns"]);
        assert!(e.not_measured.iter().all(|(_, r)| *r == reason));

        // The pose by the maps is measured, by the discriminators not.
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("walking_1.txt");
        let frame = vec!["0.1000000"; 99].join(",");
        std::fs::write(&file, format!("{frame}\n").repeat(20)).unwrap();
        let limits = set_of(&maps_only(&["LeftUpLeg", JOINT]));
        let mut not_measured = BTreeMap::new();
        let no_net = missing_discriminators(&limits);
        let (net, map, input) = pose_figures(&limits, &file, no_net.as_deref(), &mut not_measured).unwrap();
        assert_eq!(net, None);
        assert!(map.is_finite() && map > 0.0, "{map}");
        assert!(input.starts_with("2 poses of "), "{input}");
        assert_eq!(not_measured.keys().copied().collect::<Vec<_>>(), ["pose_judge_ns"]);

        // Some joints without: none of the discriminator figures, naming them.
        let mut mixed = maps_only(&["LeftUpLeg"]);
        mixed.push(accepting_everything());
        let reason = missing_discriminators(&set_of(&mixed)).unwrap();
        assert!(reason.starts_with("no discriminator for 1 of the set's 2 joints (LeftUpLeg)"), "{reason}");
        let shipped = pipeline::SHIPPED_MAPS.parse::<LimitsArg>().unwrap().load().unwrap();
        assert_eq!(missing_discriminators(&shipped), None);
    }

    /// A report of made-up figures, every nullable one null.
    fn report(maps: &str, samples: usize) -> BenchReport {
        BenchReport {
            train_s_per_net: 0.05,
            test_accuracy_pct: 99.0,
            batch_queries_per_s: 3e8,
            single_query_ns: 50.0,
            map_build_mb_per_s: None,
            pose_judge_ns: None,
            pose_judge_map_ns: None,
            map_query_ns: 11.0,
            calibrated_map_query_ns: 13.0,
            project_map_ns: None,
            project_net_ns: None,
            project_map_far_ns: None,
            score_grad_ns: None,
            ffi_overhead_ns: 5.0,
            not_measured: BTreeMap::from([("project_net_ns", "a reason".to_owned())]),
            config: BenchConfig {
                joint: JOINT.to_owned(),
                maps: maps.to_owned(),
                pytorch_reference: is_reference(maps, samples),
                hidden: 8,
                activation: "tanh",
                loss: "binary cross-entropy",
                optimizer: "Adam",
                learning_rate: 1e-2,
                train_samples: samples,
                epochs: 20,
                batch: 256,
                threads: 1,
                batch_queries: BATCH_QUERIES,
                map_build_input: None,
                pose_input: None,
                timing: String::new(),
            },
        }
    }

    #[test]
    fn training_is_compared_with_pytorch_only_in_its_configuration() {
        let shipped = |name: &str| name.parse::<LimitsArg>().unwrap().label();
        assert!(is_reference(&shipped("h36m/paper"), 70_000));
        assert!(is_reference(&shipped("paper"), 70_000));
        let training = |r: &BenchReport| text(r).lines().next().unwrap().to_owned();
        let line = training(&report(&shipped("h36m/paper"), 70_000));
        assert!(
            line.contains("of shipped h36m/paper ×") && line.contains("39× faster than PyTorch's 1.94 s"),
            "{line}"
        );
        for (maps, samples) in
            [(shipped("cmu/paper"), 8358), ("md/a".to_owned(), 70_000), (shipped("h36m/paper"), 69_000)]
        {
            let r = report(&maps, samples);
            assert!(!r.config.pytorch_reference, "{maps} {samples}");
            let line = training(&r);
            assert!(!line.contains("faster") && line.contains("not compared with PyTorch's 1.94 s"), "{line}");
        }
        let t = text(&report("md/a", 1));
        assert!(t.ends_with("\nnot measured: project_net_ns: a reason\n"));
        assert!(t.contains(
            "\nlook-up map query near each joint's region: 11.0 ns (md/a), 13.0 ns (shipped h36m/calibrated)\n"
        ));
    }

    #[test]
    fn the_help_names_every_json_field() {
        let json = serde_json::to_value(report("md/a", 1)).unwrap();
        let config = json["config"].as_object().unwrap();
        let fields = json.as_object().unwrap().keys().chain(config.keys());
        let help_lines: Vec<&str> = FIELDS.lines().map(str::trim_start).collect();
        for field in fields {
            assert!(
                help_lines.iter().any(|l| l.strip_prefix(field.as_str()).is_some_and(|rest| rest.starts_with("  "))),
                "--help does not explain `{field}`"
            );
        }
        assert_eq!(json.as_object().unwrap().len(), 16);
        assert!(FIELDS.contains("null"));
        let words = FIELDS.split_whitespace().collect::<Vec<_>>().join(" ");
        assert!(words.contains(&format!("repeated for at least {} s", WINDOW.as_secs_f64())), "{words}");
    }

    #[test]
    fn a_figure_runs_its_rounds_and_at_least_its_window() {
        let (mut calls, start) = (0, Instant::now());
        let best = best_of(3, || calls += 1);
        assert!(start.elapsed() >= WINDOW && calls > 3, "{calls} calls in {:?}", start.elapsed());
        assert!(best < 0.01, "{best}");
        // Rounds that outlast the window: exactly the rounds asked for (the window alone
        // would stop after two).
        let mut calls = 0;
        let best = best_of(3, || {
            calls += 1;
            std::thread::sleep(WINDOW.mul_f64(0.6));
        });
        assert_eq!(calls, 3);
        assert!(best >= WINDOW.as_secs_f64() * 0.6, "{best}");
    }

    #[test]
    fn rounds_out_of_range_are_refused_at_parse_time() {
        assert!(parse(&["--rounds", "-1"]).is_err());
        for bad in ["0", "1001"] {
            let err = parse(&["--rounds", bad]).err().unwrap_or_else(|| panic!("--rounds {bad} was accepted"));
            assert!(err.to_string().contains("--rounds"), "{err}");
        }
        assert_eq!(parse(&["--rounds", "1"]).map(|a| a.rounds).ok(), Some(1));
        assert_eq!(parse(&[]).map(|a| a.rounds).ok(), Some(5));
    }
}
