//! The one-joint pipeline and `train table`: the paper's Table 1 (§4.2, §5).
//!
//! Per joint: the look-up map (shipped, from a folder, or built from `--data`) → the paper's
//! synthetic set (25 % valid / 75 % invalid cube samples, a balanced subset split 70/15/15,
//! [`SyntheticDataset`]) → an ensemble of networks per hidden size ([`mlp::train`]) → per
//! size the best network on validation → the *optimal hidden size*, the smallest at which
//! validation accuracy plateaus (within [`PLATEAU_PP`] of the best size) → that network's
//! test figures, the Table 1 row. The chosen network is saved with the map, its metrics and
//! provenance as `<out>/<Joint>.jlim`.
//!
//! Networks train in parallel on a local rayon pool of `--threads`; each network is one
//! thread's work, seeded from `(seed, joint, hidden size, index)` by [`joint_limits::sampling::stream`], and
//! results are gathered in index order, so the outcome is the same whatever the thread count.

use crate::mlp::{self, Confusion, TrainConfig, TrainingSet};
use crate::scan::LimitsArg;
use crate::{data, maps, progress};
use anyhow::{Context, Result, bail};
use joint_limits::sampling::{Labelled, SampleRng, SyntheticDataset, stream};
use joint_limits::{
    Activation, Format, Grid, JointModel, LimitSet, LimitsMode, Metrics, Provenance, SetWriter, shown_path,
};
use rand::Rng as _;
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// One row of the paper's Table 1 (percentages of the test set).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct PaperRow {
    /// Joint name (Human3.6M).
    #[serde(skip)]
    pub joint: &'static str,
    /// Accuracy, %.
    pub accuracy: f32,
    /// False positives, %.
    pub false_positive: f32,
    /// False negatives, %.
    pub false_negative: f32,
    /// "Optimal hidden layer": hidden units of the reported network.
    pub hidden: usize,
}

const fn row(joint: &'static str, accuracy: f32, false_positive: f32, false_negative: f32, hidden: usize) -> PaperRow {
    PaperRow { joint, accuracy, false_positive, false_negative, hidden }
}

/// The paper's Table 1, in its order (the figures we compare against, as printed).
pub const PAPER_TABLE_1: [PaperRow; 14] = [
    row("RightUpLeg", 98.7, 0.3, 1.0, 8),
    row("RightFoot", 97.7, 1.0, 1.3, 8),
    row("LeftUpLeg", 98.9, 0.3, 0.8, 8),
    row("LeftFoot", 98.2, 0.6, 1.2, 8),
    row("Spine", 99.4, 0.1, 0.5, 16),
    row("Spine1", 99.4, 0.0, 0.6, 16),
    row("Neck", 94.4, 2.3, 3.3, 8),
    row("Head", 97.7, 0.9, 1.4, 8),
    row("LeftShoulder", 97.9, 0.7, 1.5, 16),
    row("LeftArm", 96.8, 0.5, 2.7, 8),
    row("LeftHand", 94.7, 2.1, 3.3, 8),
    row("RightShoulder", 95.1, 1.5, 3.3, 16),
    row("RightArm", 95.5, 1.63, 2.9, 8),
    row("RightHand", 95.0, 2.0, 3.0, 8),
];

/// The paper's row of `joint`, if it has one.
#[must_use]
pub fn paper_row(joint: &str) -> Option<PaperRow> {
    PAPER_TABLE_1.iter().copied().find(|r| r.joint == joint)
}

/// The paper's row of `model`'s joint, if it has one and the model was learned as the paper's
/// was: by the paper's method, from Human3.6M (a CMU joint of the same name is another joint
/// of other people, and a calibrated map another region).
#[must_use]
pub fn paper_row_of(model: &JointModel) -> Option<PaperRow> {
    let h36m = model.provenance().dataset == data::dataset_name(Format::H36mExpmap);
    paper_row(model.joint()).filter(|_| h36m && model.mode() == LimitsMode::Paper)
}

/// A hidden size is on the plateau when its best validation accuracy is within this many
/// percentage points of the best size's: about two standard errors of an accuracy near 98 %
/// measured on the 15 000 validation samples.
pub const PLATEAU_PP: f32 = 0.2;

/// The shipped set the pipeline learns from without `--data` or `--maps`.
pub const SHIPPED_MAPS: &str = "h36m/paper";

/// [`SHIPPED_MAPS`], the shipped set (never a folder of that name in the current folder).
#[must_use]
pub fn shipped_maps() -> LimitsArg {
    LimitsArg::shipped(SHIPPED_MAPS).expect("SHIPPED_MAPS names a shipped set")
}

/// Arguments shared by the one-joint pipeline and `train table`.
#[derive(clap::Args, Debug, Clone)]
pub struct LearnArgs {
    /// Mocap data to build the look-up maps from, as `train maps --data` does (a directory
    /// searched recursively, or a file). Default: the shipped maps (see --maps).
    #[arg(long, value_name = "DIR", conflicts_with = "maps")]
    pub data: Option<PathBuf>,
    /// Force the format of every file of --data (h36m, cmu-expmap, bvh, asf-amc) instead of
    /// detecting it from its name and first line.
    #[arg(long, value_name = "FORMAT", requires = "data")]
    pub format: Option<Format>,
    /// The maps to learn from: a folder of JOINT.jlim files as written by `train maps`, or a
    /// set shipped in this binary (`h36m/paper`, `cmu/calibrated`, …; a method alone is
    /// Human3.6M's here) [default: h36m/paper, the paper's maps of Human3.6M].
    #[arg(long, value_name = "DIR|NAME")]
    pub maps: Option<LimitsArg>,
    /// Hidden sizes to try, comma-separated, each from 1 to 1024 (the paper: 4, 8, 16, 32).
    #[arg(long, value_name = "H,…", value_delimiter = ',', default_value = "4,8,16,32", value_parser = crate::count_in(1..=MAX_HIDDEN), allow_negative_numbers = true)]
    pub hidden: Vec<usize>,
    /// Networks trained per hidden size, from 1 to 1000 (the paper: 20); the best on validation
    /// is kept.
    #[arg(long, value_name = "N", default_value_t = 20, value_parser = crate::count_in(1..=MAX_ENSEMBLE), allow_negative_numbers = true)]
    pub ensemble: usize,
    /// Seed of the synthetic samples and the networks.
    #[arg(long, value_name = "S", default_value_t = 1, allow_negative_numbers = true, value_parser = crate::seed)]
    pub seed: u64,
    /// Worker threads, at most 256. Default: one per core. The results do not depend on it.
    #[arg(long, value_name = "N", value_parser = crate::count_in(1..=crate::MAX_THREADS), allow_negative_numbers = true)]
    pub threads: Option<usize>,
    /// Folder for the chosen discriminators, JOINT.jlim (map, network, metrics and
    /// provenance), replaced whole when the run ends, never part-way: `train table` writes a
    /// new set, `train --joint NAME` the previous set with that joint's file replaced. It may
    /// only hold a set written by train [default: joint-limits/discriminators in the current
    /// folder]. Pass assets/h36m/paper only to update the shipped models.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print JSON instead of a markdown table.
    #[arg(long)]
    pub json: bool,
    /// Hidden activation: tanh or relu.
    #[arg(long, value_name = "NAME", default_value = "tanh")]
    pub activation: Activation,
    /// Epochs at most per network, from 1 to 10000 (training stops earlier after 10 epochs
    /// without a better validation accuracy).
    #[arg(long, value_name = "N", default_value_t = 60, value_parser = crate::count_in(1..=MAX_EPOCHS), allow_negative_numbers = true)]
    pub epochs: usize,
    /// Cube samples drawn per joint before balancing (a quarter valid); 200000 gives the
    /// 70000 training, 15000 validation and 15000 test samples.
    #[arg(long, value_name = "N", default_value_t = 200_000, value_parser = samples, allow_negative_numbers = true)]
    pub samples: usize,
}

/// The largest `--hidden` size: 32 times the paper's largest; a network's batch workspace then
/// stays near a megabyte a thread.
pub const MAX_HIDDEN: usize = 1024;
/// The most `--ensemble` networks per size: 50 times the paper's.
pub const MAX_ENSEMBLE: usize = 1000;
/// The most `--epochs`: training stops long before, after 10 epochs without progress.
pub const MAX_EPOCHS: usize = 10_000;

/// The largest `--samples`: 100 times the paper's, about 1 GB of samples and subsets.
const MAX_SAMPLES: usize = 20_000_000;

/// Parses `--samples`: at least 4000 (the training set needs 128 of each class), at most
/// [`MAX_SAMPLES`].
pub(crate) fn samples(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(n) if (4000..=MAX_SAMPLES).contains(&n) => Ok(n),
        _ => Err(format!(
            "'{s}' is not a whole number from 4000 (the training set needs 128 of each class) to {MAX_SAMPLES}"
        )),
    }
}

impl LearnArgs {
    /// The output folder: `--out`, else `joint-limits/discriminators` in the current folder.
    #[must_use]
    pub fn out_dir(&self) -> PathBuf {
        self.out.clone().unwrap_or_else(|| crate::default_out("discriminators"))
    }
}

/// Arguments of the one-joint pipeline (`train --joint NAME`).
#[derive(clap::Args, Debug, Clone)]
#[command(after_help = "Example (Table 1's first row, from the shipped map):\n  \
    cargo run --release -p train -- --joint RightUpLeg\n\n\
    Output: our row beside the paper's on stdout, with the columns `train table --help` \
    explains; the chosen network in --out; progress on stderr.\n\n\
    --json: one object: joint; hidden, the chosen size; accuracy, false_positive, \
    false_negative, its test figures in % of the test split; seconds, the wall time; paper, \
    the paper's row with the same fields (null for a joint or data set or method the paper \
    has no row for); sizes, per hidden size tried its best network's validation accuracy \
    ({hidden, validation_accuracy}, %).")]
pub struct PipelineArgs {
    /// The joint to learn, e.g. RightUpLeg.
    #[arg(long, required = true)]
    pub joint: Option<String>,
    #[command(flatten)]
    pub learn: LearnArgs,
}

/// Arguments of `train table`.
#[derive(clap::Args, Debug, Clone)]
#[command(after_help = "Example (the README's Table 1):\n  \
    cargo run --release -p train -- table\n\n\
    Output: the markdown table on stdout (--json: {\"joints\": [...], \"seconds\"}, each joint \
    the object `train --help` describes); the chosen \
    networks in --out; progress on stderr.\n\n\
    Columns, on the synthetic test split of the joint's map (the first four as ours / the \
    paper's, Table 1): accuracy %, the share classified as the map does (the paper: \
    94.4-99.4; higher is better); false positive %, invalid samples judged valid (rotations \
    the limits would wrongly allow), and false negative %, valid samples judged invalid \
    (poses wrongly refused), each a share of the test split, lower is better; optimal \
    hidden, the smallest hidden size whose best network is within 0.2 points of the best \
    size's on validation; best validation accuracy at h = 4 / 8 / 16 / 32, the best of the \
    --ensemble networks of each size (a plateau says a larger network buys little).")]
pub struct TableArgs {
    #[command(flatten)]
    pub learn: LearnArgs,
}

/// Early stopping: epochs without a better validation accuracy before a network stops.
pub const PATIENCE: usize = 10;

/// The training configuration of the pipeline for `hidden` units: Adam from 1e-2, decaying
/// linearly to 1e-3, batches of 256 (128 valid, 128 invalid), at most `args.epochs` epochs,
/// early stopping after [`PATIENCE`].
#[must_use]
pub fn train_config(args: &LearnArgs, hidden: usize) -> TrainConfig {
    TrainConfig {
        hidden,
        activation: args.activation,
        learning_rate: 1e-2,
        final_lr_fraction: 0.1,
        batch: 256,
        max_epochs: args.epochs,
        patience: Some(PATIENCE),
    }
}

/// The best network of one hidden size.
#[derive(Clone, Debug)]
pub struct SizeResult {
    /// Hidden units.
    pub hidden: usize,
    /// Index of the best network in the ensemble.
    pub index: usize,
    /// Its validation figures.
    pub validation: Confusion,
    /// Its test figures.
    pub test: Confusion,
    /// The network.
    pub discriminator: joint_limits::Discriminator,
    /// Mean epochs run over the ensemble.
    pub mean_epochs: f32,
}

/// One joint's Table 1 row (the JSON object of the CLI contract).
#[derive(Clone, Debug, serde::Serialize)]
pub struct JointResult {
    /// Joint name.
    pub joint: String,
    /// Optimal hidden size (the plateau rule).
    pub hidden: usize,
    /// Test accuracy of the chosen network, %.
    pub accuracy: f32,
    /// Test false positives, % of the test set.
    pub false_positive: f32,
    /// Test false negatives, % of the test set.
    pub false_negative: f32,
    /// Wall time of this joint: samples, training, selection, saving.
    pub seconds: f64,
    /// The paper's row, if the joint has one and was learned as the paper's was
    /// ([`paper_row_of`]).
    pub paper: Option<PaperRow>,
    /// Every size's best network; in JSON, `sizes`: each `{hidden, validation_accuracy}` (%),
    /// the markdown's last columns.
    #[serde(serialize_with = "sizes_json")]
    pub sizes: Vec<SizeResult>,
}

/// [`JointResult::sizes`] in JSON: each size's hidden units and best validation accuracy.
fn sizes_json<S: serde::Serializer>(sizes: &[SizeResult], s: S) -> Result<S::Ok, S::Error> {
    #[derive(serde::Serialize)]
    struct Size {
        hidden: usize,
        validation_accuracy: f32,
    }
    s.collect_seq(sizes.iter().map(|z| Size { hidden: z.hidden, validation_accuracy: z.validation.accuracy }))
}

/// The smallest size whose validation accuracy is within [`PLATEAU_PP`] of the best size's
/// (`sizes` in any order, not empty).
#[must_use]
pub fn plateau(sizes: &[SizeResult]) -> &SizeResult {
    let top = sizes.iter().map(|s| s.validation.accuracy).fold(f32::NEG_INFINITY, f32::max);
    sizes
        .iter()
        .filter(|s| s.validation.accuracy >= top - PLATEAU_PP)
        .min_by_key(|s| s.hidden)
        .expect("at least one size reaches the top")
}

/// FNV-1a of the parts, separated: the stream index of a seeded job.
fn stream_id(parts: &[&[u8]]) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    for p in parts {
        for &b in p.iter().chain(&[0xff]) {
            h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
    }
    h
}

/// The generator of network `index` of size `hidden` for `joint`.
#[must_use]
pub fn network_rng(seed: u64, joint: &str, hidden: usize, index: usize) -> SampleRng {
    stream(seed, stream_id(&[b"network", joint.as_bytes(), &hidden.to_le_bytes(), &index.to_le_bytes()]))
}

/// The seed of `joint`'s synthetic set.
#[must_use]
pub fn dataset_seed(seed: u64, joint: &str) -> u64 {
    stream(seed, stream_id(&[b"dataset", joint.as_bytes()])).next_u64()
}

/// The seed of a synthetic set of `joint` from a stream no training draws from: samples that
/// no network of this crate was trained on, whatever its `--samples` and `--seed`.
#[must_use]
pub fn independent_dataset_seed(seed: u64, joint: &str) -> u64 {
    stream(seed, stream_id(&[b"independent dataset", joint.as_bytes()])).next_u64()
}

/// Checks that `joint`'s training samples fill batches of 256 (128 valid, 128 invalid), as
/// every training of this crate takes them, before [`mlp::train`] would panic on them.
///
/// # Errors
/// If either class holds fewer than 128 samples: the map's valid region is too small (or too
/// large) for the samples. The message ends with `remedy`, what the caller's user can do.
pub fn check_training_samples(joint: &str, train: &[Labelled], remedy: &str) -> Result<()> {
    let valid = train.iter().filter(|l| l.valid).count();
    let invalid = train.len() - valid;
    if valid < 128 || invalid < 128 {
        let size = if valid < 128 { "small" } else { "large" };
        bail!(
            "{joint}: the map's valid region is too {size}: {valid} valid and {invalid} invalid samples among {} training samples (need 128 of each class); {remedy}",
            train.len()
        );
    }
    Ok(())
}

/// Learns one joint: samples, the ensembles, the choice. `progress` advances per network.
///
/// # Errors
/// If the map holds too few valid samples to fill a batch.
pub fn learn_joint(args: &LearnArgs, model: &JointModel, progress: &indicatif::ProgressBar) -> Result<JointResult> {
    let start = Instant::now();
    let joint = model.joint();
    let ds = SyntheticDataset::generate(model.map(), args.samples, dataset_seed(args.seed, joint));
    let set = TrainingSet::new(&ds.train);
    check_training_samples(
        joint,
        &ds.train,
        &format!("pass a larger --samples (now {}), or check that the map is not empty", args.samples),
    )?;
    let mut hidden = args.hidden.clone();
    hidden.sort_unstable();
    hidden.dedup();
    // Largest networks first, so that the pool does not end waiting on one of them.
    let jobs: Vec<(usize, usize)> =
        hidden.iter().rev().flat_map(|&h| (0..args.ensemble).map(move |i| (h, i))).collect();
    let trained: Vec<mlp::Trained> = jobs
        .par_iter()
        .map(|&(h, i)| {
            let t = mlp::train(&train_config(args, h), &set, &ds.validation, &mut network_rng(args.seed, joint, h, i));
            progress.inc(1);
            t
        })
        .collect();
    let sizes = hidden
        .iter()
        .map(|&h| {
            let of_size: Vec<(usize, &mlp::Trained)> =
                jobs.iter().zip(&trained).filter(|((jh, _), _)| *jh == h).map(|((_, i), t)| (*i, t)).collect();
            // Best validation accuracy; the lowest index among equals.
            let (index, best) = of_size
                .iter()
                .fold(None::<(usize, &mlp::Trained)>, |acc, &(i, t)| match acc {
                    Some((_, b)) if b.validation.accuracy >= t.validation.accuracy => acc,
                    _ => Some((i, t)),
                })
                .expect("a non-empty ensemble");
            let mean_epochs = of_size.iter().map(|(_, t)| t.epochs as f32).sum::<f32>() / of_size.len() as f32;
            SizeResult {
                hidden: h,
                index,
                validation: best.validation,
                test: mlp::evaluate(&best.discriminator, &ds.test),
                discriminator: best.discriminator.clone(),
                mean_epochs,
            }
        })
        .collect::<Vec<_>>();
    let chosen = plateau(&sizes);
    Ok(JointResult {
        joint: joint.to_owned(),
        hidden: chosen.hidden,
        accuracy: chosen.test.accuracy,
        false_positive: chosen.test.false_positive,
        false_negative: chosen.test.false_negative,
        seconds: start.elapsed().as_secs_f64(),
        paper: paper_row_of(model),
        sizes: sizes.clone(),
    })
}

/// The map models to learn from: built from the mocap files of `data` (of `format` if given,
/// else detected), read from `maps`, or the shipped ones; all of them, or only `joint`'s.
/// Sorted in Table 1's order (other joints after, by name).
///
/// # Errors
/// If the data or the maps cannot be read, or `joint` has none.
pub fn source_models(
    data: Option<&Path>,
    format: Option<Format>,
    maps: Option<&LimitsArg>,
    joint: Option<&str>,
) -> Result<Vec<JointModel>> {
    let (mut models, source) = if let Some(dir) = data {
        let files = data::find_files(dir)?;
        let bar = progress::bar(0, "bytes", "reading mocap");
        let build = data::build_maps(&files, format, Grid::PAPER, &bar)?;
        bar.finish_and_clear();
        if let Some(note) = &build.units_note {
            crate::note!("{note}");
        }
        let provenance = Provenance {
            dataset: data::dataset_name(build.format).to_owned(),
            subjects: data::subjects(&files),
            map_command: maps::data_command(dir, format),
            training_command: None,
            version: env!("CARGO_PKG_VERSION").to_owned(),
            seed: None,
        };
        (maps::models(&build, &provenance), shown_path(dir).to_string())
    } else {
        let arg = maps.cloned().unwrap_or_else(shipped_maps);
        let set: LimitSet = arg.load()?;
        // A folder of the name is taken before a shipped set: say which.
        let kind = if matches!(arg, LimitsArg::Folder(_)) { "the folder " } else { "" };
        crate::note!("learning from the maps of {kind}{}", arg.label());
        (set.models().cloned().collect(), arg.label())
    };
    if let Some(j) = joint {
        if !models.iter().any(|m| m.joint() == j) {
            return Err(no_map_of(&source, j, models.iter().map(JointModel::joint)));
        }
        models.retain(|m| m.joint() == j);
    }
    let order = |m: &JointModel| PAPER_TABLE_1.iter().position(|r| r.joint == m.joint()).unwrap_or(usize::MAX);
    models.sort_by(|a, b| order(a).cmp(&order(b)).then_with(|| a.joint().cmp(b.joint())));
    Ok(models)
}

/// The error for a `joint` that `source`, whose joints are `joints`, has no map of, with the
/// name it may have meant.
pub fn no_map_of<'a>(source: &str, joint: &str, joints: impl Iterator<Item = &'a str>) -> anyhow::Error {
    let names: Vec<&str> = joints.collect();
    let hint =
        joint_limits::nearest(joint, names.iter().copied()).map_or_else(String::new, |n| format!("did you mean {n}? "));
    anyhow::anyhow!("{source}: no map of joint '{joint}'; {hint}its joints are: {}", names.join(", "))
}

/// The command line that remakes these results, for provenance.
#[must_use]
pub fn command_line(args: &LearnArgs, joint: Option<&str>) -> String {
    let mut c = String::from("train");
    match joint {
        Some(j) => write!(c, " --joint {j}"),
        None => write!(c, " table"),
    }
    .expect("writing to a String");
    // `--format` is taken only with `--data`.
    if let Some(d) = &args.data {
        write!(c, " {}", maps::data_options(d, args.format)).expect("writing to a String");
    }
    if let Some(m) = &args.maps {
        let name = match m {
            LimitsArg::Folder(dir) => dir.display().to_string(),
            LimitsArg::Shipped(set) | LimitsArg::Method(set) => set.name().to_owned(),
        };
        write!(c, " --maps {name}").expect("writing to a String");
    }
    let hidden: Vec<String> = args.hidden.iter().map(usize::to_string).collect();
    write!(
        c,
        " --hidden {} --ensemble {} --seed {} --activation {} --epochs {} --samples {}",
        hidden.join(","),
        args.ensemble,
        args.seed,
        args.activation,
        args.epochs,
        args.samples
    )
    .expect("writing to a String");
    c
}

/// The model file of a learned joint: the map unchanged, the chosen network, its test figures,
/// and provenance naming the command that trained it (a network trained before is replaced,
/// and so is the command that trained it).
#[must_use]
pub fn learned_model(map: &JointModel, result: &JointResult, command: &str, seed: u64) -> JointModel {
    let chosen = result.sizes.iter().find(|s| s.hidden == result.hidden).expect("the chosen size is among the sizes");
    let provenance = Provenance {
        training_command: Some(command.to_owned()),
        seed: Some(seed),
        version: env!("CARGO_PKG_VERSION").to_owned(),
        ..map.provenance().clone()
    };
    let metrics = Metrics {
        hidden: result.hidden,
        accuracy: result.accuracy,
        false_positive: result.false_positive,
        false_negative: result.false_negative,
    };
    map.clone().with_discriminator(chosen.discriminator.clone(), metrics, provenance)
}

/// Learns `models`, one joint after another (each joint's networks in parallel), writing each
/// chosen network into `set` as it is chosen.
fn learn_all(args: &LearnArgs, models: &[JointModel], command: &str, set: &SetWriter) -> Result<Vec<JointResult>> {
    let total = (models.len() * args.hidden.len() * args.ensemble) as u64;
    let bar = progress::bar(total, "networks", "training");
    let mut results = Vec::with_capacity(models.len());
    for model in models {
        bar.set_message(format!("training {}", model.joint()));
        let result = learn_joint(args, model, &bar)?;
        let sizes: Vec<String> = result
            .sizes
            .iter()
            .map(|s| {
                format!(
                    "h={} val {:.2} test {:.2} (net {}, {:.0} epochs)",
                    s.hidden, s.validation.accuracy, s.test.accuracy, s.index, s.mean_epochs
                )
            })
            .collect();
        bar.suspend(|| {
            crate::note!("{}: {}; chose h={} ({:.1} s)", model.joint(), sizes.join("; "), result.hidden, result.seconds)
        });
        set.write(&format!("{}.jlim", model.joint()), &learned_model(model, &result, command, args.seed).to_bytes()?)?;
        results.push(result);
    }
    bar.finish_and_clear();
    Ok(results)
}

/// A pool of `threads` workers (default: one per core) for [`learn_joint`].
///
/// # Errors
/// If the threads cannot be started.
pub fn pool(threads: Option<usize>) -> Result<rayon::ThreadPool> {
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        b = b.num_threads(n);
    }
    b.build().context("cannot start the worker threads")
}

/// Formats a figure beside the paper's: `99.3 / 98.7` (the paper's with its own decimals,
/// at least one).
fn pair(ours: f32, paper: Option<f32>) -> String {
    match paper {
        Some(p) if (p * 10.0).fract().abs() < 1e-3 => format!("{ours:.1} / {p:.1}"),
        Some(p) => format!("{ours:.1} / {p:.2}"),
        None => format!("{ours:.1} / –"),
    }
}

/// The markdown table of `results` beside the paper's Table 1.
#[must_use]
pub fn markdown(results: &[JointResult]) -> String {
    let mut hidden: Vec<usize> = results.iter().flat_map(|r| r.sizes.iter().map(|s| s.hidden)).collect();
    hidden.sort_unstable();
    hidden.dedup();
    let sizes = hidden.iter().map(usize::to_string).collect::<Vec<_>>().join(" / ");
    let mut t = String::new();
    writeln!(
        t,
        "| Joint | Accuracy % (ours / paper) | False positive % (ours / paper) | False negative % (ours / paper) | Optimal hidden (ours / paper) | Best validation accuracy % at h = {sizes} |"
    )
    .expect("writing to a String");
    writeln!(t, "|---|---|---|---|---|---|").expect("writing to a String");
    for r in results {
        let p = r.paper;
        let per_size: Vec<String> = hidden
            .iter()
            .map(|&h| {
                r.sizes
                    .iter()
                    .find(|s| s.hidden == h)
                    .map_or("–".to_owned(), |s| format!("{:.2}", s.validation.accuracy))
            })
            .collect();
        writeln!(
            t,
            "| {} | {} | {} | {} | {} / {} | {} |",
            r.joint,
            pair(r.accuracy, p.map(|p| p.accuracy)),
            pair(r.false_positive, p.map(|p| p.false_positive)),
            pair(r.false_negative, p.map(|p| p.false_negative)),
            r.hidden,
            p.map_or("–".to_owned(), |p| p.hidden.to_string()),
            per_size.join(" / ")
        )
        .expect("writing to a String");
    }
    t
}

/// Runs the pipeline for one joint.
///
/// # Errors
/// If the joint has no map, the data or maps cannot be read, or the output cannot be written.
pub fn run_joint(args: &PipelineArgs) -> Result<()> {
    let joint = args.joint.as_deref().context("--joint is required")?;
    let start = Instant::now();
    let command = command_line(&args.learn, Some(joint));
    let file = format!("{joint}.jlim");
    // The previous set with this joint's file replaced, swapped in when the joint is learned:
    // the other files are copied once the joint's map is found, so that a folder that cannot
    // be kept, or holds another kind of limits, is refused before the training.
    let pool = pool(args.learn.threads)?;
    let models = pool.install(|| {
        source_models(args.learn.data.as_deref(), args.learn.format, args.learn.maps.as_ref(), Some(joint))
    })?;
    let set = crate::out_set(args.learn.out_dir())?;
    let carried = set.carry_existing(&[file.as_str()])?;
    let other_subjects = check_joins(&set, &carried, &models[0])?;
    let results = pool.install(|| learn_all(&args.learn, &models, &command, &set))?;
    let path = set.final_path(&file);
    crate::commit_set(set)?;
    let mut result = results.into_iter().next().context("no joint learned")?;
    result.seconds = start.elapsed().as_secs_f64();
    if args.learn.json {
        crate::print(format_args!("{}\n", serde_json::to_string(&result)?))?;
    } else {
        crate::print(markdown(std::slice::from_ref(&result)))?;
    }
    crate::note!("saved {} ({:.1} s)", shown_path(&path), result.seconds);
    if !other_subjects.is_empty() {
        let subjects = &models[0].provenance().subjects;
        crate::note!(
            "note: {joint} was learned from {}, and {} of the set from other subjects ({}): the set mixes two builds",
            if subjects.is_empty() { "subjects it does not record".to_owned() } else { subjects.join(", ") },
            joint_limits::counted(other_subjects.len(), "file"),
            joint_limits::shown(&other_subjects.join(", "))
        );
    }
    Ok(())
}

/// Refuses to add `model` to a set whose `carried` models (files of `set`'s target) were
/// learned from another data set or by another method: the set would then fit no skeleton,
/// or mix two kinds of limits. Gives the carried model files learned from other subjects than
/// `model`: a set may hold them, but its user should know that it mixes two builds.
fn check_joins(set: &SetWriter, carried: &[String], model: &JointModel) -> Result<Vec<String>> {
    let kind = |m: &JointModel| format!("{} limits of {}", m.mode(), m.provenance().dataset);
    let mut other_subjects = Vec::new();
    for name in carried.iter().filter(|n| joint_limits::is_model_name(n)) {
        let other = JointModel::load(set.target().join(name))?;
        if other.provenance().subjects != model.provenance().subjects {
            other_subjects.push(name.clone());
        }
        if other.provenance().dataset != model.provenance().dataset || other.mode() != model.mode() {
            bail!(
                "{}: {name} holds {}, and {} is learned as {}; a set holds one kind, so pass another --out, or --maps of the set's kind",
                shown_path(set.target()),
                kind(&other),
                model.joint(),
                kind(model)
            );
        }
    }
    Ok(other_subjects)
}

/// The JSON of `train table --json`.
#[derive(serde::Serialize)]
struct TableJson<'a> {
    joints: &'a [JointResult],
    seconds: f64,
}

/// Runs `train table`.
///
/// # Errors
/// If the data or maps cannot be read, or the output cannot be written.
pub fn run_table(args: &TableArgs) -> Result<()> {
    let start = Instant::now();
    let command = command_line(&args.learn, None);
    let threads = args.learn.threads;
    let pool = pool(threads)?;
    let set = crate::out_set(args.learn.out_dir())?;
    let results = pool.install(|| -> Result<_> {
        let models = source_models(args.learn.data.as_deref(), args.learn.format, args.learn.maps.as_ref(), None)?;
        learn_all(&args.learn, &models, &command, &set)
    })?;
    let out = crate::commit_set(set)?.dir;
    let seconds = start.elapsed().as_secs_f64();
    if args.learn.json {
        crate::print(format_args!("{}\n", serde_json::to_string(&TableJson { joints: &results, seconds })?))?;
    } else {
        let sizes = results.first().map_or(0, |r| r.sizes.len());
        crate::print(format_args!(
            "{}\n{} joints × {} × {}, seed {}, {}: {seconds:.0} s.\n",
            markdown(&results),
            results.len(),
            joint_limits::counted(sizes, "size"),
            joint_limits::counted(args.learn.ensemble, "network"),
            args.learn.seed,
            joint_limits::counted(pool.current_num_threads(), "thread")
        ))?;
    }
    crate::note!("saved {} models in {} ({seconds:.1} s)", results.len(), shown_path(&out));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use joint_limits::Skeleton;

    fn size(hidden: usize, accuracy: f32) -> SizeResult {
        let d = joint_limits::Discriminator::new(joint_limits::DiscriminatorWeights {
            activation: Activation::Tanh,
            w1: vec![0.0; 3],
            b1: vec![0.0],
            w2: vec![0.0],
            b2: 0.0,
        })
        .unwrap();
        let c = Confusion { accuracy, false_positive: 0.0, false_negative: 100.0 - accuracy };
        SizeResult { hidden, index: 0, validation: c, test: c, discriminator: d, mean_epochs: 1.0 }
    }

    #[test]
    fn help_states_the_patience() {
        #[derive(clap::Parser)]
        struct Cli {
            #[command(flatten)]
            learn: LearnArgs,
        }
        let help = <Cli as clap::CommandFactory>::command().render_long_help().to_string();
        let words = help.split_whitespace().collect::<Vec<_>>().join(" ");
        assert!(words.contains(&format!("after {PATIENCE} epochs without")), "{help}");
        // A method alone is recorded by the set it loads, so the command rebuilds the same.
        let learn = <Cli as clap::Parser>::try_parse_from(["x", "--maps", "paper"]).unwrap().learn;
        assert!(command_line(&learn, Some("Head")).starts_with("train --joint Head --maps h36m/paper --hidden"));
        // A forced format is recorded, and is taken only with --data.
        let learn = <Cli as clap::Parser>::try_parse_from(["x", "--data", "d", "--format", "bvh"]).unwrap().learn;
        assert!(command_line(&learn, None).starts_with("train table --data d --format bvh --hidden"));
        assert!(<Cli as clap::Parser>::try_parse_from(["x", "--format", "bvh"]).is_err());
    }

    #[test]
    fn maps_built_from_data_of_a_forced_format_record_it() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("take.dat");
        let row =
            |f: usize| (0..99).map(|c| format!("{:.4}", 0.01 * ((f + c) % 7) as f32)).collect::<Vec<_>>().join(",");
        std::fs::write(&file, (0..50).map(|f| row(f) + "\n").collect::<String>()).unwrap();
        let models = source_models(Some(&file), Some(Format::H36mExpmap), None, Some("Head")).unwrap();
        let expected = format!("train maps --data {} --format h36m", file.display());
        assert_eq!(models[0].provenance().map_command, expected);
        // Detected, the same file is read alike, and the command says nothing of the format.
        let detected = source_models(Some(&file), None, None, Some("Head")).unwrap();
        assert_eq!(detected[0].map(), models[0].map());
        assert_eq!(detected[0].provenance().map_command, format!("train maps --data {}", file.display()));
        // The format given is the one read: exp-map text read as a BVH is refused.
        let e = source_models(Some(&file), Some(Format::Bvh), None, Some("Head")).unwrap_err();
        assert!(format!("{e:#}").contains("expected 'HIERARCHY'"), "{e:#}");
    }

    #[test]
    fn sample_counts_are_bounded() {
        assert_eq!(samples("4000"), Ok(4000));
        assert_eq!(samples("20000000"), Ok(MAX_SAMPLES));
        for bad in ["3999", "20000001", "1000000000000", "x"] {
            assert!(samples(bad).unwrap_err().contains("from 4000"), "{bad}");
        }
    }

    #[test]
    fn plateau_is_the_smallest_size_near_the_best() {
        let sizes = [size(4, 97.0), size(8, 98.85), size(16, 99.0), size(32, 98.9)];
        assert_eq!(plateau(&sizes).hidden, 8);
        let sizes = [size(32, 99.0), size(16, 98.7), size(4, 99.1)];
        assert_eq!(plateau(&sizes).hidden, 4);
        let sizes = [size(4, 97.0), size(8, 98.0), size(16, 99.0)];
        assert_eq!(plateau(&sizes).hidden, 16);
    }

    #[test]
    fn streams_differ_by_every_part_and_not_by_thread() {
        let a = network_rng(1, "Head", 8, 0).next_u64();
        assert_eq!(a, network_rng(1, "Head", 8, 0).next_u64());
        for other in [
            network_rng(2, "Head", 8, 0),
            network_rng(1, "Neck", 8, 0),
            network_rng(1, "Head", 16, 0),
            network_rng(1, "Head", 8, 1),
        ] {
            assert_ne!(a, other.clone().next_u64());
        }
        assert_ne!(dataset_seed(1, "Head"), dataset_seed(1, "Neck"));
        // Parts are separated: ("ab", "c") is not ("a", "bc").
        assert_ne!(stream_id(&[b"ab", b"c"]), stream_id(&[b"a", b"bc"]));
    }

    #[test]
    fn retraining_replaces_the_training_command() {
        let skeleton = joint_limits::Skeleton::h36m();
        let spec = joint_limits::JointSpec::from_skeleton(&skeleton, skeleton.index_of("Neck").unwrap()).unwrap();
        let provenance = Provenance { map_command: "train maps --data d".into(), ..Provenance::default() };
        let map = JointModel::from_map(
            spec,
            joint_limits::LookupMapBuilder::new(Grid::new(10.0).unwrap()).build(),
            provenance,
        );
        let result = JointResult {
            joint: "Neck".into(),
            hidden: 4,
            accuracy: 99.0,
            false_positive: 0.5,
            false_negative: 0.5,
            seconds: 1.0,
            paper: paper_row("Neck"),
            sizes: vec![size(4, 99.0)],
        };
        let once = learned_model(&map, &result, "train table --seed 1", 1);
        let p = once.provenance();
        assert_eq!(
            (p.map_command.as_str(), p.training_command.as_deref()),
            ("train maps --data d", Some("train table --seed 1"))
        );
        assert_eq!(once.metrics().unwrap().accuracy, 99.0);
        let twice = learned_model(&once, &result, "train --joint Neck --seed 2", 2);
        assert_eq!(twice.provenance().training_command.as_deref(), Some("train --joint Neck --seed 2"));
        assert_eq!((twice.provenance().seed, twice.map()), (Some(2), map.map()));
    }

    #[test]
    fn the_json_row_holds_every_size_s_best_validation_accuracy() {
        let result = JointResult {
            joint: "Neck".into(),
            hidden: 8,
            accuracy: 99.0,
            false_positive: 0.5,
            false_negative: 0.5,
            seconds: 1.0,
            paper: None,
            sizes: vec![size(4, 97.5), size(8, 99.25)],
        };
        let json = serde_json::to_value(&result).unwrap();
        assert_eq!(
            json["sizes"],
            serde_json::json!([{"hidden": 4, "validation_accuracy": 97.5}, {"hidden": 8, "validation_accuracy": 99.25}])
        );
    }

    #[test]
    fn figures_are_printed_beside_the_paper_s() {
        assert_eq!(pair(99.16, Some(98.7)), "99.2 / 98.7");
        assert_eq!(pair(0.2, Some(1.0)), "0.2 / 1.0");
        assert_eq!(pair(1.94, Some(1.63)), "1.9 / 1.63");
        assert_eq!(pair(0.4, Some(0.0)), "0.4 / 0.0");
        assert_eq!(pair(50.0, None), "50.0 / –");
    }

    #[test]
    fn paper_table_is_complete_and_in_order() {
        let joints: Vec<&str> = PAPER_TABLE_1.iter().map(|r| r.joint).collect();
        assert_eq!(joints, joint_limits::H36M_LIMITED_JOINTS);
        for r in PAPER_TABLE_1 {
            assert!(r.accuracy > 94.0 && r.accuracy < 100.0);
            assert!([4, 8, 16, 32].contains(&r.hidden));
        }
        assert_eq!(paper_row("Head").unwrap().accuracy, 97.7);
        assert!(paper_row("LeftLeg").is_none());
    }

    #[test]
    fn the_paper_s_row_is_for_human36m_models_only() {
        let load = |name: &str| name.parse::<LimitsArg>().expect("a shipped set").load().expect("loads");
        let h36m = load("h36m/paper");
        let leg = h36m.models().find(|m| m.joint() == "RightUpLeg").expect("RightUpLeg");
        assert_eq!(paper_row_of(leg).map(|r| r.joint), Some("RightUpLeg"));
        // The CMU skeleton's RightUpLeg is another joint of other people.
        let cmu = load("cmu/paper");
        let leg = cmu.models().find(|m| m.joint() == "RightUpLeg").expect("CMU's RightUpLeg");
        assert!(paper_row(leg.joint()).is_some());
        assert_eq!(paper_row_of(leg).map(|r| r.joint), None);
        // A calibrated map is another region than the paper's.
        let calibrated = load("h36m/calibrated");
        let leg = calibrated.models().find(|m| m.joint() == "RightUpLeg").expect("RightUpLeg");
        assert_eq!(paper_row_of(leg).map(|r| r.joint), None);
    }

    #[test]
    fn counts_are_bounded_where_a_slip_would_exhaust_memory_or_threads() {
        #[derive(clap::Parser)]
        struct Cli {
            #[command(flatten)]
            learn: LearnArgs,
        }
        let parse = |args: &[&str]| <Cli as clap::Parser>::try_parse_from([&["x"], args].concat()).map(|c| c.learn);
        let ok = parse(&["--hidden", "1,1024", "--ensemble", "1000", "--threads", "256", "--epochs", "10000"]).unwrap();
        assert_eq!((ok.hidden, ok.ensemble, ok.threads, ok.epochs), (vec![1, 1024], 1000, Some(256), 10_000));
        for bad in [
            ["--hidden", "4,1025"],
            ["--hidden", "0"],
            ["--ensemble", "1001"],
            ["--threads", "257"],
            ["--threads", "0"],
            ["--epochs", "10001"],
        ] {
            let e = parse(&bad).unwrap_err().to_string();
            assert!(e.contains("is not a whole number from 1 to "), "{bad:?}: {e}");
        }
    }

    #[test]
    fn a_map_too_small_for_the_samples_says_to_draw_more() {
        #[derive(clap::Parser)]
        struct Cli {
            #[command(flatten)]
            learn: LearnArgs,
        }
        let args = <Cli as clap::Parser>::try_parse_from(["x", "--samples", "4000"]).unwrap().learn;
        let mut b = joint_limits::LookupMapBuilder::new(Grid::PAPER);
        b.add(joint_limits::SwingTwist::from_degrees(10.0, 5.0, 0.0));
        let s = Skeleton::h36m();
        let spec = joint_limits::JointSpec::from_skeleton(&s, s.index_of("Head").unwrap()).unwrap();
        let model = JointModel::from_map(spec, b.build(), Provenance::default());
        let e = learn_joint(&args, &model, &indicatif::ProgressBar::hidden()).unwrap_err().to_string();
        assert!(e.starts_with("Head: the map's valid region is too small: "), "{e}");
        assert!(e.ends_with("; pass a larger --samples (now 4000), or check that the map is not empty"), "{e}");
    }

    #[test]
    fn a_joint_named_in_the_wrong_case_is_pointed_to() {
        let e = source_models(None, None, None, Some("rightupleg")).unwrap_err().to_string();
        assert!(e.contains("no map of joint 'rightupleg'; did you mean RightUpLeg? its joints are: "), "{e}");
    }

    #[test]
    fn one_joint_is_not_added_to_a_set_of_another_data_set_or_method() {
        let root = tempfile::tempdir().unwrap();
        let out = root.path().join("set");
        let cmu = "cmu/paper".parse::<LimitsArg>().unwrap().load().unwrap();
        let files: Vec<(String, Vec<u8>)> =
            cmu.models().map(|m| (format!("{}.jlim", m.joint()), m.to_bytes().unwrap())).collect();
        joint_limits::write_set(&out, files.iter().map(|(n, b)| (n.as_str(), b.as_slice()))).unwrap();
        let h36m = source_models(None, None, None, Some("Head")).unwrap();
        let set = SetWriter::create(&out).unwrap();
        let carried = set.carry_existing(&["Head.jlim"]).unwrap();
        let e = check_joins(&set, &carried, &h36m[0]).unwrap_err().to_string();
        assert!(
            e.contains("holds paper limits of CMU exp maps, and Head is learned as paper limits of Human3.6M exp maps"),
            "{e}"
        );
        let cmu_head = cmu.get("Head").unwrap();
        assert_eq!(check_joins(&set, &carried, cmu_head).unwrap(), Vec::<String>::new());
        // Learned from other subjects of the same data: joined, and every other file named.
        let provenance = Provenance { subjects: vec!["86".into()], ..cmu_head.provenance().clone() };
        let elsewhere = cmu_head.clone().with_map(cmu_head.map().clone(), provenance);
        let named = check_joins(&set, &carried, &elsewhere).unwrap();
        assert_eq!(named.len(), cmu.len() - 1, "{named:?}");
        assert!(named.iter().all(|n| n.ends_with(".jlim") && n != "Head.jlim"), "{named:?}");
        let calibrated = "cmu/calibrated".parse::<LimitsArg>().unwrap().load().unwrap();
        let e = check_joins(&set, &carried, calibrated.get("Head").unwrap()).unwrap_err().to_string();
        assert!(e.contains("and Head is learned as calibrated limits of CMU exp maps"), "{e}");
    }
}
