//! `train audit`: the frames and joints of a data set that lie outside the learned limits.
//!
//! The paper's introduction proposes pruning mocap artefacts and outliers with learned joint
//! constraints; this lists, per joint, how many frames fall outside, and the worst frames
//! (most joints outside, then lowest discriminator probability) with their file and time, so
//! a data set can be cleaned.

use crate::scan::{Conversion, JudgedData, LimitsArg, Scan, WorstFrame};
use crate::{absolute, shell_word};
use anyhow::{Result, bail};
use joint_limits::{Format, Judge};
use std::path::{Path, PathBuf};

/// What `train audit` prints, for its `--help`.
const OUTPUT: &str = "\
Output: how many frames have a joint outside the limits; per joint, its frames outside (a
calibrated set at coverage 0.99 flags about 1 % per joint on people it has not seen, the
paper's set several times more); then the worst frames, most joints outside first, then the
lowest discriminator probability:
  file, frame     the file and the frame's 0-based index in it
  time (s)        the frame's time from the start of the file
  joints outside  the joints the judge rejects in that frame
  min p           the lowest discriminator probability of the joints outside (1 where they
                  have no network), in scientific notation below 0.001 (2.23e-5); frames are
                  ranked by its exact value, so two shown alike may differ in later digits,
                  and only exactly equal values are listed in file and frame order
Last, the command that opens the worst frame in the viewer with the same limits and judge (it
selects the first joint outside), to run in the repository; its paths are absolute. For
another listed frame, change FILE and N:
  cargo run --release -p viewer -- FILE --frame N --limits NAME [--judge map] [--format F]
The viewer converts rest poses as the audit does (data whose bones rest other ways than the
limits' skeleton's; the audit's note says so), but does not retarget: after an audit with
--retarget, open the frames with limits learned on the data's skeleton.

JSON (--json): the same figures, fractions 0-1 rather than percentages: frames,
outside_frames, joints[] (joint, outside, fraction), files[] (file, frames, outside_frames),
worst[] (file, frame, time_s, invalid, min_probability) and open_worst (the viewer command, or
null).

Example:
  cargo run --release -p train -- audit --data ../shared/data/h36m/S8 --limits calibrated --top 20";

/// Arguments of `train audit`.
#[derive(clap::Args, Debug)]
#[command(after_long_help = OUTPUT)]
pub struct AuditArgs {
    /// The data to audit and the limits.
    #[command(flatten)]
    pub input: JudgedData,
    /// Judge by the discriminators or the look-up maps: discriminator, map [default:
    /// discriminator if every joint has one, else map].
    #[arg(long, value_name = "JUDGE")]
    pub judge: Option<Judge>,
    /// How many of the worst frames to list.
    #[arg(long, value_name = "N", default_value_t = 20, value_parser = crate::count_in(0..=usize::MAX), allow_negative_numbers = true)]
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
    /// The smallest discriminator probability of the joints outside (1 where none has a
    /// network).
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
    /// The command that opens the worst frame in the viewer with the same limits and judge;
    /// `None` without one, or when the data were retargeted (the viewer does not retarget).
    pub open_worst: Option<String>,
}
/// Audits `args.input.data` against `args.input.limits`.
///
/// # Errors
/// If the data or the limits cannot be read or do not fit each other, or `--judge
/// discriminator` is asked of limits without discriminators.
pub fn audit(args: &AuditArgs) -> Result<Audit> {
    let scan: Scan = args.input.scan_keeping("auditing frames", args.top)?;
    let all_nets = scan.bound.joints().iter().all(|j| j.model().discriminator().is_some());
    let judge = args.judge.unwrap_or(if all_nets { Judge::Discriminator } else { Judge::Map });
    if judge == Judge::Discriminator && !all_nets {
        bail!(
            "{}: not every joint has a discriminator; train them with `train table --maps DIR --out DIR`, or audit with --judge map",
            scan.label()
        );
    }
    let names: Vec<String> = scan.bound.joints().iter().map(|j| j.name().to_owned()).collect();
    let frames = scan.frames();
    let joints = names
        .iter()
        .enumerate()
        .map(|(k, name)| {
            let outside: u64 = scan.files.iter().map(|s| s.tally(judge).outside[k]).sum();
            JointAudit { joint: name.clone(), outside, fraction: outside as f64 / frames.max(1) as f64 }
        })
        .collect();
    let outside_frames = scan.files.iter().map(|s| s.tally(judge).outside_frames).sum();
    // Each file kept its worst frames, so the worst of all are among them. Most joints outside
    // first, then the least probable; ties in file and frame order.
    let mut bad: Vec<(usize, &WorstFrame)> =
        scan.files.iter().enumerate().flat_map(|(i, s)| s.tally(judge).worst.iter().map(move |w| (i, w))).collect();
    bad.sort_by(|(fa, a), (fb, b)| {
        b.invalid
            .len()
            .cmp(&a.invalid.len())
            .then(a.min_probability.total_cmp(&b.min_probability))
            .then(fa.cmp(fb))
            .then(a.frame.cmp(&b.frame))
    });
    let worst: Vec<BadFrame> = bad
        .iter()
        .take(args.top)
        .map(|&(i, w)| BadFrame {
            file: scan.files[i].path.clone(),
            frame: w.frame,
            time_s: w.frame as f64 / f64::from(scan.files[i].frame_rate),
            invalid: w.invalid.iter().map(|&k| names[k].clone()).collect(),
            min_probability: w.min_probability,
        })
        .collect();
    let files = scan
        .files
        .iter()
        .map(|s| FileAudit {
            file: s.path.clone(),
            frames: s.frames as usize,
            outside_frames: s.tally(judge).outside_frames as usize,
        })
        .collect();
    let open_worst = match (&scan.conversion, worst.first()) {
        (None | Some(Conversion::RestPose { .. }), Some(w)) => {
            Some(viewer_command(&w.file, w.frame, &scan.limits, judge, args.input.format))
        }
        _ => None,
    };
    Ok(Audit { limits: scan.label(), judge, frames, outside_frames, joints, files, worst, open_worst })
}

/// Runs `train audit`: tables, or JSON with `--json`, on stdout.
///
/// # Errors
/// As [`audit`], or if stdout cannot be written.
pub fn run(args: &AuditArgs) -> Result<()> {
    let a = audit(args)?;
    if args.json {
        return crate::print(format_args!("{}\n", serde_json::to_string(&a)?));
    }
    crate::print(text(&a))
}

/// The tables `train audit` prints, and the command that opens the worst frame in the viewer.
#[must_use]
pub fn text(a: &Audit) -> String {
    use std::fmt::Write as _;
    let pct = |x: u64| 100.0 * x as f64 / a.frames.max(1) as f64;
    let by = if a.judge == Judge::Discriminator { "discriminators" } else { "look-up maps" };
    let mut t = format!(
        "{} of {} ({:.2} %) have a joint outside the limits `{}` (judged by the {by}).\n\n",
        a.outside_frames,
        joint_limits::counted(usize::try_from(a.frames).unwrap_or(usize::MAX), "frame"),
        pct(a.outside_frames),
        a.limits
    );
    t.push_str("| joint | frames outside | % |\n|---|---:|---:|\n");
    for j in &a.joints {
        writeln!(t, "| {} | {} | {:.2} |", j.joint, j.outside, 100.0 * j.fraction).expect("writing to a String");
    }
    if a.worst.is_empty() {
        return t;
    }
    t.push_str("\nWorst frames:\n\n| file | frame | time (s) | joints outside | min p |\n|---|---:|---:|---|---:|\n");
    for w in &a.worst {
        writeln!(
            t,
            "| {} | {} | {:.2} | {} | {} |",
            joint_limits::shown_path(&w.file),
            w.frame,
            w.time_s,
            w.invalid.join(", "),
            probability_text(w.min_probability)
        )
        .expect("writing to a String");
    }
    match &a.open_worst {
        Some(command) => {
            write!(t, "\nThe worst frame in the viewer (it selects the first joint outside):\n  {command}\n")
        }
        None => write!(
            t,
            "\nThe viewer judges a motion with limits of its own skeleton (as it is or through its rest pose), and \
             does not retarget: open these frames with limits learned on the data's skeleton.\n"
        ),
    }
    .expect("writing to a String");
    t
}

/// The command that opens `frame` of `file` in the viewer, judged and read as the audit judged
/// and read it. Paths are made absolute: `cargo run -p viewer` runs in the repository, which
/// need not be the folder the audit ran in.
fn viewer_command(file: &Path, frame: usize, limits: &LimitsArg, judge: Judge, format: Option<Format>) -> String {
    let judge = if judge == Judge::Map { " --judge map" } else { "" };
    let format = format.map_or_else(String::new, |f| format!(" --format {f}"));
    let file = shell_word(&absolute(file).to_string_lossy());
    let limits = shell_word(&match limits {
        LimitsArg::Folder(dir) => absolute(dir).to_string_lossy().into_owned(),
        named => named.to_string(),
    });
    joint_limits::shown(&format!(
        "cargo run --release -p viewer -- {file} --frame {frame} --limits {limits}{judge}{format}"
    ))
    .to_string()
}

/// A probability as the worst-frames table shows it: three decimals, or three significant
/// digits below 0.001, where three decimals would show distinct frames as equal.
fn probability_text(p: f32) -> String {
    if p > 0.0 && p < 1e-3 { format!("{p:.2e}") } else { format!("{p:.3}") }
}

#[cfg(test)]
mod tests {
    use super::*;
    use joint_limits::{Frame, MotionReader, PoseVerdict};
    use std::fmt::Write as _;

    #[test]
    fn the_viewer_command_opens_the_worst_frame_as_the_audit_judged_it() {
        let shipped: LimitsArg = "h36m/calibrated".parse().unwrap();
        assert_eq!(
            viewer_command(Path::new("/data/S8/walking 1.txt"), 1884, &shipped, Judge::Map, None),
            "cargo run --release -p viewer -- '/data/S8/walking 1.txt' --frame 1884 --limits h36m/calibrated --judge map"
        );
        // Relative paths from the folder the audit ran in.
        let here = std::env::current_dir().unwrap();
        let take = shell_word(&here.join("-take.txt").display().to_string());
        assert_eq!(
            viewer_command(Path::new("-take.txt"), 3, &shipped, Judge::Discriminator, Some(Format::H36mExpmap)),
            format!("cargo run --release -p viewer -- {take} --frame 3 --limits h36m/calibrated --format h36m")
        );
        assert_eq!(shell_word("-x"), "./-x", "a word starting with - is not an option");
        assert_eq!(shell_word("=x"), "'=x'", "zsh expands a word starting with =");
        let folder = LimitsArg::Folder("/my limits/it's".into());
        assert_eq!(
            viewer_command(Path::new("/a.bvh"), 0, &folder, Judge::Discriminator, None),
            "cargo run --release -p viewer -- /a.bvh --frame 0 --limits '/my limits/it'\\''s'"
        );
        let relative = LimitsArg::Folder("maps".into());
        assert!(
            viewer_command(Path::new("/a.bvh"), 0, &relative, Judge::Discriminator, None)
                .ends_with(&format!(" --limits {}", shell_word(&here.join("maps").display().to_string()))),
            "a folder of limits from anywhere"
        );
        let audit = |open_worst: Option<String>| Audit {
            limits: "l".into(),
            judge: Judge::Map,
            frames: 1,
            outside_frames: 1,
            joints: vec![JointAudit { joint: "Head".into(), outside: 1, fraction: 1.0 }],
            files: Vec::new(),
            worst: vec![BadFrame {
                file: "a.txt".into(),
                frame: 0,
                time_s: 0.0,
                invalid: vec!["Head".into()],
                min_probability: 1.0,
            }],
            open_worst,
        };
        let t = text(&audit(Some("cargo run --release -p viewer -- a.txt --frame 0 --limits l --judge map".into())));
        assert!(t.starts_with("1 of 1 frame (100.00 %)"), "{t}");
        assert!(
            t.ends_with(
                "first joint outside):\n  cargo run --release -p viewer -- a.txt --frame 0 --limits l --judge map\n"
            ),
            "{t}"
        );
        assert!(text(&audit(None)).contains("(as it is or through its rest pose), and does not retarget"));
    }

    #[test]
    fn small_probabilities_keep_their_order_in_the_table() {
        assert_eq!(probability_text(2.226e-5), "2.23e-5");
        assert_eq!(probability_text(2.291e-5), "2.29e-5");
        assert_eq!(probability_text(0.0), "0.000");
        assert_eq!(probability_text(0.0421), "0.042");
        assert_eq!(probability_text(1.0), "1.000");
    }

    /// Exp-map text whose joints swing far with the frame number, so that many frames of the
    /// shipped limits' joints are outside.
    fn h36m_text(frames: usize, phase: f32) -> String {
        let mut s = String::new();
        for f in 0..frames {
            let t = f as f32 * 0.05 + phase;
            let values: Vec<String> = (0..99)
                .map(|c| if c < 6 { "0".into() } else { format!("{:.6}", 1.3 * (t * (1.0 + c as f32 * 0.017)).sin()) })
                .collect();
            writeln!(s, "{}", values.join(",")).unwrap();
        }
        s
    }

    /// The audit keeps only a bounded number of frames per file, and lists the same worst
    /// frames, per-joint counts and per-file counts as judging every frame and sorting them all.
    #[test]
    fn the_worst_frames_kept_per_file_are_the_worst_of_all() {
        let dir = tempfile::tempdir().unwrap();
        for (k, n) in [300, 450, 200].into_iter().enumerate() {
            let p = dir.path().join(format!("S{k}/take.txt"));
            std::fs::create_dir_all(p.parent().unwrap()).unwrap();
            std::fs::write(&p, h36m_text(n, k as f32 * 0.7)).unwrap();
        }
        let input = JudgedData::new(dir.path(), None);
        let scan = input.scan("").unwrap();
        let names: Vec<String> = scan.bound.joints().iter().map(|j| j.name().to_owned()).collect();
        for judge in [Judge::Map, Judge::Discriminator] {
            // Every frame judged and kept: (file, frame, joints outside, min probability).
            let mut all = Vec::new();
            let mut per_joint = vec![0u64; names.len()];
            for (i, f) in scan.files.iter().enumerate() {
                let mut reader = MotionReader::open(&f.path, None).unwrap();
                let (mut frame, mut v) = (Frame::default(), PoseVerdict::default());
                let mut n = 0;
                while reader.next_frame(&mut frame).unwrap() {
                    scan.bound.judge_into(&frame.rotations, Judge::Discriminator, &mut v);
                    let out: Vec<usize> = (0..v.joints().len())
                        .filter(|&k| match judge {
                            Judge::Map => !v.joints()[k].map_valid,
                            Judge::Discriminator => !v.joints()[k].is_valid(),
                        })
                        .collect();
                    out.iter().for_each(|&k| per_joint[k] += 1);
                    let p = out.iter().filter_map(|&k| v.joints()[k].probability).fold(1.0, f32::min);
                    if !out.is_empty() {
                        all.push((i, n, out, p));
                    }
                    n += 1;
                }
            }
            all.sort_by(|a, b| b.2.len().cmp(&a.2.len()).then(a.3.total_cmp(&b.3)));
            assert!(all.len() > 100, "{judge}: {} frames outside", all.len());
            for top in [1, 7, 40, 100_000] {
                let a = audit(&AuditArgs { input: input.clone(), judge: Some(judge), top, json: false }).unwrap();
                assert_eq!(a.outside_frames, all.len() as u64);
                assert_eq!(a.joints.iter().map(|j| j.outside).collect::<Vec<_>>(), per_joint);
                assert_eq!(a.files.iter().map(|f| f.frames).sum::<usize>(), 950);
                let want: Vec<(PathBuf, usize, Vec<String>)> = all
                    .iter()
                    .take(top)
                    .map(|(i, n, out, _)| {
                        (scan.files[*i].path.clone(), *n, out.iter().map(|&k| names[k].clone()).collect())
                    })
                    .collect();
                let got: Vec<(PathBuf, usize, Vec<String>)> =
                    a.worst.iter().map(|w| (w.file.clone(), w.frame, w.invalid.clone())).collect();
                assert_eq!(got, want, "{judge}, top {top}");
            }
        }
        // A scan for eval keeps no frame.
        assert!(scan.files.iter().all(|f| f.map.worst.is_empty() && f.discriminator.worst.is_empty()));
    }
}
