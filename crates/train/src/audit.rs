//! `train audit`: the frames and joints of a data set that lie outside the learned limits.
//!
//! The paper's introduction proposes pruning mocap artefacts and outliers with learned joint
//! constraints; this lists, per joint, how many frames fall outside, and the worst frames
//! (most joints outside, then lowest discriminator probability) with their file and time, so
//! a data set can be cleaned.

use crate::scan::{FrameVerdict, JudgedData, Scan, joint_names};
use anyhow::{Result, bail};
use std::path::PathBuf;

/// Which verdict `train audit` counts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Judge {
    /// The discriminators (the default when every joint has one).
    Net,
    /// The look-up maps (Eq. 6).
    Map,
}

/// Arguments of `train audit`.
#[derive(clap::Args, Debug)]
pub struct AuditArgs {
    /// The data to audit and the limits.
    #[command(flatten)]
    pub input: JudgedData,
    /// Judge by the discriminators or the maps [default: net if every joint has one, else map].
    #[arg(long, value_enum)]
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
    /// The verdict counted.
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
/// If the data or the limits cannot be read or do not fit each other, or `--judge net` is
/// asked of limits without discriminators.
pub fn audit(args: &AuditArgs) -> Result<Audit> {
    let set = args.input.load_limits()?;
    let all_nets = set.models().iter().all(|m| m.discriminator.is_some());
    let judge = args.judge.unwrap_or(if all_nets { Judge::Net } else { Judge::Map });
    if judge == Judge::Net && !all_nets {
        bail!("{}: not every joint has a discriminator; train them with `train table --out` or audit with --judge map", set.dir().display());
    }
    let Scan { skeleton, frame_rate: rate, files: scans } = args.input.scan(&set, "auditing frames")?;
    let names = joint_names(&skeleton);
    let bits = |v: &FrameVerdict| if judge == Judge::Net { v.net_invalid } else { v.map_invalid };
    let frames: u64 = scans.iter().map(|s| s.frames.len() as u64).sum();
    let joints = names
        .iter()
        .enumerate()
        .map(|(k, name)| {
            let outside = scans.iter().flat_map(|s| &s.frames).filter(|v| bits(v) >> k & 1 == 1).count() as u64;
            JointAudit { joint: name.clone(), outside, fraction: outside as f64 / frames.max(1) as f64 }
        })
        .collect();
    let mut bad: Vec<(&PathBuf, usize, &FrameVerdict)> = scans
        .iter()
        .flat_map(|s| s.frames.iter().enumerate().filter(|(_, v)| bits(v) != 0).map(move |(i, v)| (&s.path, i, v)))
        .collect();
    let outside_frames = bad.len() as u64;
    // Most joints outside first, then the least probable; ties in file and frame order.
    bad.sort_by(|a, b| {
        bits(b.2).count_ones().cmp(&bits(a.2).count_ones()).then(a.2.min_probability.total_cmp(&b.2.min_probability))
    });
    let worst = bad
        .iter()
        .take(args.top)
        .map(|&(path, frame, v)| BadFrame {
            file: path.clone(),
            frame,
            time_s: frame as f64 / f64::from(rate),
            invalid: names.iter().enumerate().filter(|(k, _)| bits(v) >> k & 1 == 1).map(|(_, n)| n.clone()).collect(),
            min_probability: v.min_probability,
        })
        .collect();
    let files = scans
        .iter()
        .map(|s| FileAudit { file: s.path.clone(), frames: s.frames.len(), outside_frames: s.frames.iter().filter(|v| bits(v) != 0).count() })
        .collect();
    Ok(Audit { judge, frames, outside_frames, joints, files, worst })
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
    println!(
        "{} of {} frames ({:.2} %) have a joint outside the limits `{}` (judged by the {}).\n",
        a.outside_frames,
        a.frames,
        pct(a.outside_frames),
        args.input.limits,
        if a.judge == Judge::Net { "discriminators" } else { "look-up maps" }
    );
    println!("| joint | frames outside | % |\n|---|---:|---:|");
    for j in &a.joints {
        println!("| {} | {} | {:.2} |", j.joint, j.outside, 100.0 * j.fraction);
    }
    if !a.worst.is_empty() {
        println!("\nWorst frames:\n\n| file | frame | time (s) | joints outside | min p |\n|---|---:|---:|---|---:|");
        for w in &a.worst {
            println!("| {} | {} | {:.2} | {} | {:.3} |", w.file.display(), w.frame, w.time_s, w.invalid.join(", "), w.min_probability);
        }
    }
    Ok(())
}
