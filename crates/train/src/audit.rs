//! `train audit`: the frames and joints of a data set that lie outside the learned limits.
//!
//! The paper's introduction proposes pruning mocap artefacts and outliers with learned joint
//! constraints; this lists, per joint, how many frames fall outside, and the worst frames
//! (most joints outside, then lowest discriminator probability) with their file and time, so
//! a data set can be cleaned.

use crate::scan::{JudgedData, Scan};
use anyhow::{Result, bail};
use joint_limits::Judge;
use std::path::PathBuf;

/// Arguments of `train audit`.
#[derive(clap::Args, Debug)]
pub struct AuditArgs {
    /// The data to audit and the limits.
    #[command(flatten)]
    pub input: JudgedData,
    /// Judge by the discriminators or the look-up maps: discriminator, map [default:
    /// discriminator if every joint has one, else map].
    #[arg(long, value_name = "JUDGE")]
    pub judge: Option<Judge>,
    /// How many of the worst frames to list.
    #[arg(long, default_value_t = 20)]
    pub top: usize,
    /// Print one JSON object instead of tables.
    #[arg(long)]
    pub json: bool,
}

/// Frames outside the limits for one joint.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct JointAudit {
    /// The joint.
    pub joint: String,
    /// Frames in which this joint is outside.
    pub outside: u64,
    /// `outside` as a fraction of all frames.
    pub fraction: f64,
}

/// One frame with joints outside the limits.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct BadFrame {
    /// The file.
    pub file: PathBuf,
    /// The 0-based frame index in the file.
    pub frame: usize,
    /// The frame's time in seconds from the start of the file.
    pub time_s: f64,
    /// The joints outside.
    pub invalid: Vec<String>,
    /// The smallest discriminator probability over the joints (1 without discriminators).
    pub min_probability: f32,
}

/// Frames outside the limits in one file.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct FileAudit {
    /// The file.
    pub file: PathBuf,
    /// Its frames.
    pub frames: usize,
    /// Frames with at least one joint outside.
    pub outside_frames: usize,
}

/// The result of an audit.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Audit {
    /// The limits judged against.
    pub limits: String,
    /// The verdict counted: `discriminator` or `map`.
    #[serde(serialize_with = "crate::serialize_name")]
    pub judge: Judge,
    /// Frames audited.
    pub frames: u64,
    /// Frames with at least one joint outside.
    pub outside_frames: u64,
    /// Per joint, in skeleton order.
    pub joints: Vec<JointAudit>,
    /// Per file, in path order.
    pub files: Vec<FileAudit>,
    /// The worst frames, worst first.
    pub worst: Vec<BadFrame>,
}
/// Audits `args.input.data` against `args.input.limits`.
///
/// # Errors
/// If the data or the limits cannot be read or do not fit each other, or `--judge
/// discriminator` is asked of limits without discriminators.
pub fn audit(args: &AuditArgs) -> Result<Audit> {
    let scan: Scan = args.input.scan("auditing frames")?;
    let all_nets = scan.bound.joints().iter().all(|j| j.model().discriminator().is_some());
    let judge = args.judge.unwrap_or(if all_nets { Judge::Discriminator } else { Judge::Map });
    if judge == Judge::Discriminator && !all_nets {
        bail!(
            "{}: not every joint has a discriminator; train them with `train table --maps DIR --out DIR`, or audit with --judge map",
            scan.limits.label()
        );
    }
    let names: Vec<String> = scan.bound.joints().iter().map(|j| j.name().to_owned()).collect();
    let frames = scan.frames();
    let joints = names
        .iter()
        .enumerate()
        .map(|(k, name)| {
            let outside: u64 = scan
                .files
                .iter()
                .map(|s| (0..s.verdicts.len()).filter(|&f| s.verdicts.is_invalid(f, k, judge)).count() as u64)
                .sum();
            JointAudit { joint: name.clone(), outside, fraction: outside as f64 / frames.max(1) as f64 }
        })
        .collect();
    // (file, frame, joints outside, min probability) of every frame with a joint outside.
    let mut bad: Vec<(usize, usize, u32, f32)> = scan
        .files
        .iter()
        .enumerate()
        .flat_map(|(i, s)| {
            let v = &s.verdicts;
            (0..v.len())
                .filter(move |&f| v.count(f, judge) > 0)
                .map(move |f| (i, f, v.count(f, judge), v.min_probability(f)))
        })
        .collect();
    let outside_frames = bad.len() as u64;
    // Most joints outside first, then the least probable; ties in file and frame order.
    bad.sort_by(|a, b| b.2.cmp(&a.2).then(a.3.total_cmp(&b.3)));
    let worst = bad
        .iter()
        .take(args.top)
        .map(|&(i, frame, _, min_probability)| {
            let s = &scan.files[i];
            BadFrame {
                file: s.path.clone(),
                frame,
                time_s: frame as f64 / f64::from(scan.frame_rate),
                invalid: s.verdicts.invalid(frame, judge).map(|k| names[k].clone()).collect(),
                min_probability,
            }
        })
        .collect();
    let files = scan
        .files
        .iter()
        .map(|s| FileAudit {
            file: s.path.clone(),
            frames: s.verdicts.len(),
            outside_frames: (0..s.verdicts.len()).filter(|&f| s.verdicts.count(f, judge) > 0).count(),
        })
        .collect();
    Ok(Audit { limits: scan.limits.label(), judge, frames, outside_frames, joints, files, worst })
}

/// Runs `train audit`: tables, or JSON with `--json`, on stdout.
///
/// # Errors
/// As [`audit`].
pub fn run(args: &AuditArgs) -> Result<()> {
    let a = audit(args)?;
    if args.json {
        println!("{}", serde_json::to_string(&a)?);
        return Ok(());
    }
    let pct = |x: u64| 100.0 * x as f64 / a.frames.max(1) as f64;
    let by = if a.judge == Judge::Discriminator { "discriminators" } else { "look-up maps" };
    println!(
        "{} of {} frames ({:.2} %) have a joint outside the limits `{}` (judged by the {by}).\n",
        a.outside_frames,
        a.frames,
        pct(a.outside_frames),
        a.limits
    );
    println!("| joint | frames outside | % |\n|---|---:|---:|");
    for j in &a.joints {
        println!("| {} | {} | {:.2} |", j.joint, j.outside, 100.0 * j.fraction);
    }
    if !a.worst.is_empty() {
        println!("\nWorst frames:\n\n| file | frame | time (s) | joints outside | min p |\n|---|---:|---:|---|---:|");
        for w in &a.worst {
            println!(
                "| {} | {} | {:.2} | {} | {:.3} |",
                w.file.display(),
                w.frame,
                w.time_s,
                w.invalid.join(", "),
                w.min_probability
            );
        }
    }
    Ok(())
}
