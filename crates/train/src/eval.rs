//! `train eval`: how well learned limits accept the real frames of a data set, and how loose
//! they are.
//!
//! For every limited joint: the fraction of the data's frames the look-up map and the
//! discriminator accept; the accepted volume, the fraction of rotations sampled uniformly on
//! SO(3) that each accepts; and the discriminator's accuracy against the map's labels on
//! SO(3)-uniform and near-boundary samples, beside its accuracy on the paper's cube test split
//! (Table 1). Evaluate on subjects the limits were not built from to see how they generalise.

use crate::scan::{JudgedData, Scan};
use anyhow::Result;
use joint_limits::sampling::{near_boundary, rng, uniform_so3};
use joint_limits::{JointModel, Judge, SwingTwist};
use rayon::prelude::*;

/// Arguments of `train eval`.
#[derive(clap::Args, Debug)]
pub struct EvalArgs {
    /// The data to evaluate on and the limits.
    #[command(flatten)]
    pub input: JudgedData,
    /// Rotations sampled per joint for the volumes and the SO(3) and near-boundary accuracies.
    #[arg(long, default_value_t = 200_000)]
    pub samples: usize,
    /// Seed of the samples.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// The figures of one joint; fractions 0–1, `None` where the joint has no discriminator.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct JointEval {
    /// The joint.
    pub joint: String,
    /// Frames evaluated.
    pub frames: u64,
    /// Fraction of frames the look-up map accepts.
    pub map_accept: f64,
    /// Fraction of frames the discriminator accepts.
    pub net_accept: Option<f64>,
    /// Fraction of SO(3)-uniform rotations the map accepts.
    pub map_volume: f64,
    /// Fraction of SO(3)-uniform rotations the discriminator accepts.
    pub net_volume: Option<f64>,
    /// Discriminator agreement with the map on SO(3)-uniform rotations.
    pub so3_accuracy: Option<f64>,
    /// Discriminator agreement with the map near the map's boundary.
    pub boundary_accuracy: Option<f64>,
    /// Accuracy on the paper's cube test split (Table 1), as trained.
    pub cube_accuracy: Option<f64>,
}

/// The volumes and sampled accuracies of one model.
fn sampled(model: &JointModel, n: usize, seed: u64) -> (f64, Option<f64>, Option<f64>, Option<f64>) {
    let mut rng = rng(seed);
    let map = model.map();
    let so3: Vec<SwingTwist> = (0..n).map(|_| uniform_so3(&mut rng)).collect();
    let labels: Vec<bool> = so3.iter().map(|&st| map.is_valid(st)).collect();
    let frac = |v: &[bool]| v.iter().filter(|&&b| b).count() as f64 / v.len().max(1) as f64;
    let map_volume = frac(&labels);
    let Some(d) = model.discriminator() else { return (map_volume, None, None, None) };
    let mut net = vec![false; n];
    d.classify(&so3, &mut net);
    let agree = |a: &[bool], b: &[bool]| a.iter().zip(b).filter(|(x, y)| x == y).count() as f64 / a.len().max(1) as f64;
    let boundary: Vec<SwingTwist> = (0..n).filter_map(|_| near_boundary(map, &mut rng)).collect();
    let boundary_labels: Vec<bool> = boundary.iter().map(|&st| map.is_valid(st)).collect();
    let mut boundary_net = vec![false; boundary.len()];
    d.classify(&boundary, &mut boundary_net);
    (map_volume, Some(frac(&net)), Some(agree(&net, &labels)), Some(agree(&boundary_net, &boundary_labels)))
}

/// Evaluates the limits `args.input.limits` on `args.input.data`; the joints in skeleton
/// order, and the limits' label.
///
/// # Errors
/// If the data or the limits cannot be read, or do not fit each other.
pub fn evaluate(args: &EvalArgs) -> Result<(Vec<JointEval>, String)> {
    let scan: Scan = args.input.scan("judging frames")?;
    let frames = scan.frames();
    let joints = scan
        .bound
        .joints()
        .par_iter()
        .enumerate()
        .map(|(k, joint)| {
            let model = joint.model();
            let accept = |judge: Judge| {
                let inside: usize = scan
                    .files
                    .iter()
                    .map(|s| (0..s.verdicts.len()).filter(|&f| !s.verdicts.is_invalid(f, k, judge)).count())
                    .sum();
                inside as f64 / frames.max(1) as f64
            };
            let (map_volume, net_volume, so3_accuracy, boundary_accuracy) =
                sampled(model, args.samples, args.seed.wrapping_add(joint.index() as u64));
            JointEval {
                joint: model.joint().to_owned(),
                frames,
                map_accept: accept(Judge::Map),
                net_accept: model.discriminator().is_some().then(|| accept(Judge::Discriminator)),
                map_volume,
                net_volume,
                so3_accuracy,
                boundary_accuracy,
                cube_accuracy: model.metrics().map(|m| f64::from(m.accuracy) / 100.0),
            }
        })
        .collect();
    Ok((joints, scan.limits.label()))
}

/// Runs `train eval`: a markdown table, or JSON with `--json`, on stdout.
///
/// # Errors
/// As [`evaluate`].
pub fn run(args: &EvalArgs) -> Result<()> {
    let (joints, limits) = evaluate(args)?;
    if args.json {
        println!("{}", serde_json::json!({ "limits": limits, "data": args.input.data, "joints": joints }));
        return Ok(());
    }
    let pct = |v: Option<f64>| v.map_or("–".to_owned(), |v| format!("{:.2}", 100.0 * v));
    println!(
        "Limits `{limits}` on `{}` ({} frames); percentages.\n",
        args.input.data.display(),
        joints.first().map_or(0, |j| j.frames)
    );
    println!(
        "| joint | map accept | net accept | map volume | net volume | net acc. SO(3) | net acc. boundary | net acc. cube |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|");
    for j in &joints {
        println!(
            "| {} | {} | {} | {} | {} | {} | {} | {} |",
            j.joint,
            pct(Some(j.map_accept)),
            pct(j.net_accept),
            pct(Some(j.map_volume)),
            pct(j.net_volume),
            pct(j.so3_accuracy),
            pct(j.boundary_accuracy),
            pct(j.cube_accuracy)
        );
    }
    Ok(())
}
