//! `train eval`: how well learned limits accept the real frames of a data set, and how loose
//! they are.
//!
//! For every limited joint: the fraction of the data's frames the look-up map and the
//! discriminator accept; the accepted volume, the fraction of rotations sampled uniformly on
//! SO(3) that each accepts; and the discriminator's accuracy against the map's labels on
//! SO(3)-uniform and near-boundary samples, beside its accuracy on the paper's cube test split
//! (Table 1). For calibrated limits, the same acceptance and volume at every coverage their
//! calibration kept: the acceptance–volume curve, with `--compare` limits as points beside it
//! and a picture per joint with `--plot`. Evaluate on subjects the limits were not built from to
//! see how they generalise.

use crate::asf_baseline::AsfBaseline;
use crate::scan::{JudgedData, LimitsArg, Scan, level_slot};
use anyhow::{Context, Result, bail};
use joint_limits::sampling::{near_boundary, rng, uniform_so3};
use joint_limits::{JointModel, Judge, KnownSkeleton, LimitSet, SwingTwist, shown_path};
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// What every column of `train eval` means, and what a good value is.
pub const COLUMNS: &str = "\
Columns (percentages):
  map accept      share of the data's frames the look-up map accepts. On people the limits were
                  built from: near 100 for calibrated maps, 87-97 for the paper's (its smoothed
                  bins drop some); on unseen people it is the share of ordinary poses that
                  pass. Good: at least the coverage the limits promise (99 for calibrated).
                  100.00 means every frame: a share below 100 % that would round up to it is
                  shown as 99.99, here and in every acceptance column.
  net accept      the same for the discriminator (the network trained on the map's labels).
  map volume      share of all rotations (uniform on SO(3)) the map accepts: how tight it is.
                  Lower is tighter at the same acceptance; a joint that accepts half of all
                  rotations hardly limits anything.
  net volume      the same for the discriminator. Good, for calibrated limits: within 15 % of
                  the map volume, or the network has learned a different region (the shipped
                  set: 1-13 % above). The paper's networks are 2.3-6 times their maps, which
                  is expected: they fill the maps' one-bin voids (see net acc. boundary).
  net acc. SO(3)  agreement of discriminator and map on rotations uniform on SO(3). Most are
                  far from the region and easy, so it is high, and lower for large regions,
                  which put more of SO(3) near their boundary: on S8, calibrated 91-99.7
                  (lowest LeftHand, 45 % of SO(3)), paper 88-98. Well below 90 for a small
                  region: the network has not learned its map.
  net acc. boundary
                  agreement on rotations near the map's boundary: the hard cases; 100 is a
                  network that follows the boundary exactly. Read it against the share of
                  those rotations the map accepts (`boundary_valid` in --json): a network that
                  rejects them all scores 100 minus that share. Calibrated maps accept about
                  half (46-60 % on the shipped Human3.6M set), and their networks reach about
                  65-90. The paper's Human3.6M maps accept 30-40 %, so rejecting all would score 60-70, and their
                  networks' 40-50 is below that. It is expected, not a fault of the training:
                  the paper's boundary is full of one-bin voids that the network fills (its
                  volume is several times the map's), so it accepts many near-boundary
                  rotations the map rejects.
  net acc. cube   accuracy on the synthetic test split the network was trained with, as in
                  the paper's Table 1: the paper's cube samples for paper sets; for calibrated
                  sets, half uniform on SO(3) and half near the region. The paper reports
                  94.4-99.4; the shipped paper set 96.6-99.5, the calibrated set 87.7-98.2,
                  its samples crowding a tighter boundary.
  ASF accept      with --asf: share of the frames within the ASF's hand-made per-channel limits
                  of the joint's bone (every Euler angle of the bone's dof in its range).
  ASF volume      with --asf: share of all rotations within those limits. Read the two beside
                  the learned limits': hand-made limits that accept less of real frames at
                  a larger volume both refuse real poses and allow impossible ones.
A '–' in the network columns: the set has no discriminators (maps only, as `train maps` writes
them; `train table --maps DIR` trains them).
Calibrated limits add their curve: at every coverage their calibration kept (the cross-validated
share of an unseen person's frames), the map's acceptance / volume on this data. The coverage in
[brackets] is the one the limits use. Pick the lowest coverage whose acceptance on people like
yours is high enough for your use: each step up costs volume.

JSON (--json): {data, evaluations: [{limits, joints: [...]}]}, one object per joint
with the figures as fractions 0-1 rather than percentages, null where the table shows '–' (and
boundary_valid null where there is no network): joint, frames, map_accept, net_accept, map_volume, net_volume, so3_accuracy (net acc. SO(3)),
boundary_accuracy (net acc. boundary), boundary_valid (the share of the near-boundary rotations
the map accepts), cube_accuracy (net acc. cube), asf_accept, asf_volume, and curve[] (coverage,
chosen, accept, volume).";

/// Arguments of `train eval`.
#[derive(clap::Args, Debug)]
#[command(after_long_help = COLUMNS)]
pub struct EvalArgs {
    /// The data to evaluate on and the limits.
    #[command(flatten)]
    pub input: JudgedData,
    /// Other limits (a folder or a shipped name, as --limits) judged on the same data and shown
    /// beside the first: a table each, points on the --plot pictures. Repeatable.
    #[arg(long, value_name = "DIR|NAME")]
    pub compare: Vec<LimitsArg>,
    /// Write a picture per joint, JOINT_tradeoff.png, into DIR: acceptance against volume, the
    /// calibrated curve and every map and discriminator as a point.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
    /// With --retarget and a --compare: write a picture per joint the two built-in skeletons
    /// share, JOINT_shared.png, into DIR: the swing bins --limits and the first --compare allow,
    /// in the joint frames of the data's skeleton, and the share of SO(3) each and both accept.
    #[arg(long, value_name = "DIR", requires = "retarget", requires = "compare")]
    pub plot_shared: Option<PathBuf>,
    /// A CMU ASF file whose hand-made per-channel limits (`limits`) are judged beside the
    /// learned ones: the ASF accept and ASF volume columns. They judge CMU exp-map and ASF/AMC
    /// data, and Human3.6M data with --retarget cmu-expmap.
    #[arg(long, value_name = "FILE")]
    pub asf: Option<PathBuf>,
    /// Rotations sampled per joint for the volumes and the SO(3) and near-boundary accuracies
    /// (1000 to 10⁷; a volume's sampling error is about √(v(1−v)/N)).
    #[arg(long, default_value_t = 200_000, value_parser = crate::count_in(1000..=10_000_000), allow_negative_numbers = true)]
    pub samples: usize,
    /// Seed of the samples.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true, value_parser = crate::seed)]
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
    /// Fraction of those near-boundary rotations the map accepts: a network that answers
    /// "invalid" to all of them scores `1 − boundary_valid`.
    pub boundary_valid: Option<f64>,
    /// Accuracy on the paper's cube test split (Table 1), as trained.
    pub cube_accuracy: Option<f64>,
    /// For calibrated limits, the map at every coverage its calibration kept; else empty.
    pub curve: Vec<CurvePoint>,
    /// With an ASF: the fraction of frames within its limits of the joint's bone.
    pub asf_accept: Option<f64>,
    /// With an ASF: the fraction of the SO(3)-uniform rotations within those limits.
    pub asf_volume: Option<f64>,
}

/// Calibrated limits at one coverage of their calibration.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct CurvePoint {
    /// The cross-validated share of an unseen fold's frames the level was chosen to accept.
    pub coverage: f64,
    /// Whether the limits use this level.
    pub chosen: bool,
    /// Fraction of the data's frames accepted at this level.
    pub accept: f64,
    /// Fraction of SO(3)-uniform rotations accepted at this level.
    pub volume: f64,
}

/// The figures of one set of limits on one data set.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Evaluation {
    /// The limits' label (`shipped h36m/paper`, a folder).
    pub limits: String,
    /// One entry per joint, in skeleton order.
    pub joints: Vec<JointEval>,
}

/// Per level of a calibrated model's calibration, the fraction of `rotations` it accepts; empty
/// for the paper's maps.
fn level_volumes(model: &JointModel, rotations: &[SwingTwist]) -> Vec<f64> {
    let Some(c) = model.map().source().calibration() else { return Vec::new() };
    let mut lowest = vec![0u64; c.levels.len() + 1];
    for &st in rotations {
        lowest[level_slot(c, Some(st))] += 1;
    }
    cumulative(&lowest)
}

/// From counts by lowest accepting level (the last: none), the fraction accepted at each level.
fn cumulative(lowest: &[u64]) -> Vec<f64> {
    let total = lowest.iter().sum::<u64>().max(1) as f64;
    let mut running = 0;
    lowest[..lowest.len().saturating_sub(1)]
        .iter()
        .map(|&n| {
            running += n;
            running as f64 / total
        })
        .collect()
}

/// What [`sampled`] measures: volumes and accuracies.
struct Sampled {
    map_volume: f64,
    net_volume: Option<f64>,
    so3_accuracy: Option<f64>,
    boundary_accuracy: Option<f64>,
    boundary_valid: Option<f64>,
    levels: Vec<f64>,
    asf_volume: Option<f64>,
}

/// The volumes and sampled accuracies of one model, its calibrated levels' volumes, and the
/// volume of ASF joint `asf`'s limits (on the same rotations, as local rotations of the joint).
fn sampled(model: &JointModel, n: usize, seed: u64, asf: Option<(&AsfBaseline, usize)>) -> Sampled {
    let mut rng = rng(seed);
    let map = model.map();
    let so3: Vec<SwingTwist> = (0..n).map(|_| uniform_so3(&mut rng)).collect();
    let asf_volume = asf.map(|(a, j)| {
        let inside =
            so3.iter().filter(|&&st| a.contains(j, st.to_quat_in_frame(model.frame(), model.composition()))).count();
        inside as f64 / n.max(1) as f64
    });
    let levels = level_volumes(model, &so3);
    let labels: Vec<bool> = so3.iter().map(|&st| map.is_valid(st)).collect();
    let frac = |v: &[bool]| v.iter().filter(|&&b| b).count() as f64 / v.len().max(1) as f64;
    let map_volume = frac(&labels);
    let Some(d) = model.discriminator() else {
        return Sampled {
            map_volume,
            net_volume: None,
            so3_accuracy: None,
            boundary_accuracy: None,
            boundary_valid: None,
            levels,
            asf_volume,
        };
    };
    let mut net = vec![false; n];
    d.classify(&so3, &mut net);
    let agree = |a: &[bool], b: &[bool]| a.iter().zip(b).filter(|(x, y)| x == y).count() as f64 / a.len().max(1) as f64;
    let boundary: Vec<SwingTwist> = (0..n).filter_map(|_| near_boundary(map, &mut rng)).collect();
    let boundary_labels: Vec<bool> = boundary.iter().map(|&st| map.is_valid(st)).collect();
    let mut boundary_net = vec![false; boundary.len()];
    d.classify(&boundary, &mut boundary_net);
    Sampled {
        map_volume,
        net_volume: Some(frac(&net)),
        so3_accuracy: Some(agree(&net, &labels)),
        boundary_accuracy: Some(agree(&boundary_net, &boundary_labels)),
        boundary_valid: Some(frac(&boundary_labels)),
        levels,
        asf_volume,
    }
}

/// Evaluates the limits `input.limits` on `input.data` with `samples` rotations per joint
/// drawn from `seed`.
///
/// # Errors
/// If the data or the limits cannot be read, or do not fit each other.
pub fn evaluate(input: &JudgedData, samples: usize, seed: u64) -> Result<Evaluation> {
    evaluate_with(input, samples, seed, None)
}

/// [`evaluate`], with the hand-made limits of `asf` judged beside the learned ones.
///
/// # Errors
/// As [`evaluate`]. Joints without a bone of three-channel limits in `asf` (all of them, for a
/// skeleton other than CMU's) get no ASF figures.
pub fn evaluate_with(input: &JudgedData, samples: usize, seed: u64, asf: Option<&AsfBaseline>) -> Result<Evaluation> {
    let scan: Scan = input.scan_with("judging frames", 0, asf)?;
    let frames = scan.frames();
    let joints = scan
        .bound
        .joints()
        .par_iter()
        .enumerate()
        .map(|(k, joint)| {
            let model = joint.model();
            let accept = |judge: Judge| {
                let outside: u64 = scan.files.iter().map(|s| s.tally(judge).outside[k]).sum();
                (frames - outside) as f64 / frames.max(1) as f64
            };
            let asf_joint = scan.asf_joints.get(k).copied().flatten();
            let s = sampled(model, samples, seed.wrapping_add(joint.index() as u64), asf.zip(asf_joint));
            let asf_accept = asf_joint.map(|_| {
                let inside: u64 = scan.files.iter().filter_map(|f| f.asf_inside[k]).sum();
                inside as f64 / frames.max(1) as f64
            });
            let curve = model.map().source().calibration().map_or_else(Vec::new, |c| {
                let mut lowest = vec![0u64; c.levels.len() + 1];
                for f in &scan.files {
                    lowest.iter_mut().zip(&f.levels[k]).for_each(|(a, b)| *a += b);
                }
                c.levels
                    .iter()
                    .zip(cumulative(&lowest))
                    .zip(s.levels)
                    .enumerate()
                    .map(|(l, ((level, accept), volume))| CurvePoint {
                        coverage: level.coverage,
                        chosen: l == c.chosen,
                        accept,
                        volume,
                    })
                    .collect()
            });
            JointEval {
                joint: model.joint().to_owned(),
                frames,
                map_accept: accept(Judge::Map),
                net_accept: model.discriminator().is_some().then(|| accept(Judge::Discriminator)),
                map_volume: s.map_volume,
                net_volume: s.net_volume,
                so3_accuracy: s.so3_accuracy,
                boundary_accuracy: s.boundary_accuracy,
                boundary_valid: s.boundary_valid,
                cube_accuracy: model.metrics().map(|m| decimal(m.accuracy) / 100.0),
                curve,
                asf_accept,
                asf_volume: s.asf_volume,
            }
        })
        .collect();
    Ok(Evaluation { limits: scan.label(), joints })
}

/// Runs `train eval`: a markdown table per set of limits (and the calibrated curve), or JSON
/// with `--json`, on stdout; pictures with `--plot`.
///
/// # Errors
/// As [`evaluate`], or if a picture cannot be written.
pub fn run(args: &EvalArgs) -> Result<()> {
    // Before the work, so that a picture folder that cannot be one fails at once.
    for (option, dir) in [("--plot", &args.plot), ("--plot-shared", &args.plot_shared)] {
        if let Some(dir) = dir {
            crate::plot::check_picture_folder(option, dir)?;
        }
    }
    let asf = args.asf.as_deref().map(AsfBaseline::load).transpose()?;
    let mut all = vec![evaluate_with(&args.input, args.samples, args.seed, asf.as_ref())?];
    for other in &args.compare {
        let input = JudgedData { limits: Some(other.clone()), ..args.input.clone() };
        all.push(
            evaluate_with(&input, args.samples, args.seed, asf.as_ref())
                .with_context(|| format!("--compare {other}"))?,
        );
    }
    if asf.is_some() && all.iter().all(|e| e.joints.iter().all(|j| j.asf_accept.is_none())) {
        bail!(
            "--asf: its limits judge the CMU exp-map skeleton's joints or an ASF/AMC data set's bones, none of \
             the joints judged here; for Human3.6M data add --retarget cmu-expmap and CMU limits"
        );
    }
    if let Some(dir) = &args.plot {
        crate::plot::tradeoffs(&all, dir)?;
        crate::note!("wrote {} pictures to {}", all[0].joints.len(), shown_path(dir));
    }
    if let Some(dir) = &args.plot_shared {
        plot_shared(args, dir)?;
    }
    if args.json {
        return crate::print(format_args!("{}\n", serde_json::json!({ "data": args.input.data, "evaluations": all })));
    }
    crate::print(all.iter().map(|e| table(e, &args.input.data)).collect::<String>())
}

/// The two sets `--plot-shared` compares, `input`'s limits and `compare`, as the tables judge
/// with them, and the data's skeleton it views them in.
///
/// # Errors
/// If the data or the limits cannot be read, or the data is in neither built-in skeleton.
pub fn shared_sets(input: &JudgedData, compare: &LimitsArg) -> Result<(KnownSkeleton, [(LimitsArg, LimitSet); 2])> {
    let files = crate::data::find_files(&input.data)?;
    let first = joint_limits::MotionReader::open(&files[0], input.format)?;
    let view = KnownSkeleton::of(first.skeleton())
        .with_context(|| format!("--plot-shared: {} is in neither built-in skeleton", shown_path(&files[0])))?;
    let a = input.load_limits(input.limits.as_ref(), first.skeleton(), &files[0])?;
    let b = input.load_limits(Some(compare), first.skeleton(), &files[0])?;
    Ok((view, [a, b]))
}

/// The `--plot-shared` pictures of `args`: its limits against its first `--compare`, viewed in
/// the data's skeleton.
fn plot_shared(args: &EvalArgs, dir: &Path) -> Result<()> {
    let b = args.compare.first().context("--plot-shared needs a --compare")?;
    let (view, [(a, sa), (b, sb)]) = shared_sets(&args.input, b)?;
    let compared = crate::shared::compare(&sa, &sb, view, args.samples, args.seed)?;
    let (la, lb) = (a.label(), b.label());
    let (la, lb) = (la.trim_start_matches("shipped "), lb.trim_start_matches("shipped "));
    let pictures = compared
        .iter()
        .map(|s| Ok((format!("{}_shared.png", s.joint), crate::shared::picture(s, la, lb, view)?)))
        .collect::<Result<Vec<_>>>()?;
    crate::plot::write_pictures(dir, &pictures)?;
    for s in &compared {
        crate::note!(
            "{}: {la} {:.2} %, {lb} {:.2} %, both {:.2} % of SO(3)",
            s.joint,
            100.0 * s.volume_a,
            100.0 * s.volume_b,
            100.0 * s.volume_both
        );
    }
    crate::note!("wrote {} pictures to {}", pictures.len(), shown_path(dir));
    Ok(())
}

/// A percentage with two decimals, `–` for none.
fn pct(v: Option<f64>) -> String {
    v.map_or("–".to_owned(), |v| format!("{:.2}", 100.0 * v))
}

/// An acceptance as a percentage with two decimals, `–` for none ([`accepted_percent`]).
fn accept_pct(v: Option<f64>) -> String {
    v.map_or("–".to_owned(), accepted_percent)
}

/// A fraction of frames accepted as a percentage with two decimals, except that one below 1
/// shows as 99.99 rather than rounding up to 100.00, which would say that no frame was
/// rejected.
#[must_use]
pub fn accepted_percent(v: f64) -> String {
    if v < 1.0 && 100.0 * v >= 99.995 { "99.99".to_owned() } else { format!("{:.2}", 100.0 * v) }
}

/// The decimal a stored `f32` figure was written as (its shortest form), as an `f64`: a
/// plain widening would show the binary rounding (96.34 as 96.33999633789062).
fn decimal(x: f32) -> f64 {
    x.to_string().parse().unwrap_or_else(|_| f64::from(x))
}

/// The markdown tables of one evaluation: the figures per joint, then the calibrated curve.
#[must_use]
pub fn table(e: &Evaluation, data: &Path) -> String {
    use std::fmt::Write as _;
    let mut t = format!(
        "Limits `{}` on `{}` ({} frames); percentages (`train eval --help` explains each column).\n\n",
        e.limits,
        data.display(),
        e.joints.first().map_or(0, |j| j.frames)
    );
    let asf = e.joints.iter().any(|j| j.asf_accept.is_some());
    t.push_str("| joint | map accept | net accept | map volume | net volume | net acc. SO(3) | net acc. boundary | net acc. cube |");
    t.push_str(if asf { " ASF accept | ASF volume |\n" } else { "\n" });
    t.push_str("|---|---:|---:|---:|---:|---:|---:|---:|");
    t.push_str(if asf { "---:|---:|\n" } else { "\n" });
    for j in &e.joints {
        write!(
            t,
            "| {} | {} | {} | {} | {} | {} | {} | {} |",
            j.joint,
            accept_pct(Some(j.map_accept)),
            accept_pct(j.net_accept),
            pct(Some(j.map_volume)),
            pct(j.net_volume),
            pct(j.so3_accuracy),
            pct(j.boundary_accuracy),
            pct(j.cube_accuracy)
        )
        .expect("writing to a String");
        if asf {
            write!(t, " {} | {} |", accept_pct(j.asf_accept), pct(j.asf_volume)).expect("writing to a String");
        }
        t.push('\n');
    }
    t.push('\n');
    let mut header: Option<Vec<String>> = None;
    for j in e.joints.iter().filter(|j| !j.curve.is_empty()) {
        // Joints calibrated at other coverages (a folder of mixed runs) get a header of their own.
        let labels: Vec<String> = j.curve.iter().map(coverage_label).collect();
        if header.as_ref() != Some(&labels) {
            if header.is_none() {
                t.push_str("Acceptance / volume of the calibrated map at each coverage (in brackets: the one used):\n");
            }
            write!(t, "\n| joint | {} |\n|---|{}\n", labels.join(" | "), "---:|".repeat(labels.len()))
                .expect("writing to a String");
            header = Some(labels);
        }
        write!(t, "| {} |", j.joint).expect("writing to a String");
        for p in &j.curve {
            write!(t, " {} / {} |", accept_pct(Some(p.accept)), pct(Some(p.volume))).expect("writing to a String");
        }
        t.push('\n');
    }
    if header.is_some() {
        t.push('\n');
    }
    t
}

/// A coverage as a column label, in its shortest exact form: `0.99`, `0.9995`, `[0.99]` for the
/// level in use; a tiny one with an exponent (`1e-300`, not 300 digits).
#[must_use]
pub fn coverage_label(p: &CurvePoint) -> String {
    if p.chosen { format!("[{:?}]", p.coverage) } else { format!("{:?}", p.coverage) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        eval: EvalArgs,
    }

    #[test]
    fn sample_counts_are_bounded_before_anything_is_allocated() {
        let parse = |n: &str| Cli::try_parse_from(["eval", "--data", "d", "--samples", n]).map(|c| c.eval.samples);
        assert_eq!(parse("10000000").unwrap(), 10_000_000);
        for bad in ["1000000000000", "0", "999", "-1"] {
            assert!(parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn retarget_and_asf_parse() {
        let a = Cli::try_parse_from(["eval", "--data", "d"]).unwrap().eval;
        assert_eq!((a.input.retarget, a.asf), (None, None));
        let a =
            Cli::try_parse_from(["eval", "--data", "d", "--retarget", "cmu-expmap", "--asf", "x.asf"]).unwrap().eval;
        assert_eq!((a.input.retarget, a.asf.as_deref()), (Some(KnownSkeleton::CmuExpmap), Some(Path::new("x.asf"))));
        let e = Cli::try_parse_from(["eval", "--data", "d", "--retarget", "bvh"]).err().unwrap().to_string();
        assert!(e.contains("unknown skeleton 'bvh'; expected one of: h36m, cmu-expmap"), "{e}");
        let e = Cli::try_parse_from(["eval", "--data", "d", "--retarget", "h36m", "--plot-shared", "p"]).err().unwrap();
        assert!(e.to_string().contains("--compare"), "{e}");
        let a = Cli::try_parse_from([
            "eval",
            "--data",
            "d",
            "--retarget",
            "h36m",
            "--compare",
            "paper",
            "--plot-shared",
            "p",
        ])
        .unwrap()
        .eval;
        assert_eq!(a.plot_shared.as_deref(), Some(Path::new("p")));
    }

    /// A joint with only a map and, if `curve`, a calibrated curve at `coverages`.
    fn map_only(name: &str, map_accept: f64, coverages: &[(f64, bool)]) -> JointEval {
        JointEval {
            joint: name.into(),
            frames: 10,
            map_accept,
            net_accept: None,
            map_volume: 0.1,
            net_volume: None,
            so3_accuracy: None,
            boundary_accuracy: None,
            boundary_valid: None,
            cube_accuracy: None,
            curve: coverages
                .iter()
                .map(|&(coverage, chosen)| CurvePoint { coverage, chosen, accept: map_accept, volume: 0.1 })
                .collect(),
            asf_accept: None,
            asf_volume: None,
        }
    }

    #[test]
    fn an_acceptance_shows_100_only_when_no_frame_is_rejected() {
        assert_eq!(accept_pct(Some(1.0)), "100.00");
        assert_eq!(accept_pct(Some(1.0 - 2.0 / 65_035.0)), "99.99");
        assert_eq!(accept_pct(Some(0.99994)), "99.99");
        assert_eq!(accept_pct(Some(0.99986)), "99.99");
        assert_eq!(accept_pct(Some(0.99984)), "99.98");
        assert_eq!(accept_pct(None), "–");
        let t = table(
            &Evaluation { limits: "l".into(), joints: vec![map_only("Head", 0.99997, &[(0.99, true)])] },
            Path::new("d"),
        );
        assert!(t.contains("| Head | 99.99 | – | 10.00 |") && t.contains("| Head | 99.99 / 10.00 |"), "{t}");
    }

    #[test]
    fn coverages_are_labelled_exactly_and_each_list_of_them_gets_its_header() {
        let label = |coverage, chosen| coverage_label(&CurvePoint { coverage, chosen, accept: 1.0, volume: 0.0 });
        assert_eq!(
            (label(0.9995, true), label(0.9985, false), label(0.99, false), label(1e-300, true)),
            ("[0.9995]".into(), "0.9985".into(), "0.99".into(), "[1e-300]".into())
        );
        let (a, b) = (&[(0.9, false), (0.99, true)][..], &[(0.5, true), (0.9, false)][..]);
        let joints = vec![
            map_only("Spine", 1.0, a),
            map_only("Neck", 1.0, a),
            map_only("Head", 1.0, b),
            map_only("Hips", 1.0, &[]),
        ];
        let t = table(&Evaluation { limits: "l".into(), joints }, Path::new("d"));
        let curve = &t[t.find("Acceptance / volume").unwrap()..];
        assert_eq!(
            curve,
            "Acceptance / volume of the calibrated map at each coverage (in brackets: the one used):\n\n\
             | joint | 0.9 | [0.99] |\n|---|---:|---:|\n| Spine | 100.00 / 10.00 | 100.00 / 10.00 |\n\
             | Neck | 100.00 / 10.00 | 100.00 / 10.00 |\n\n\
             | joint | [0.5] | 0.9 |\n|---|---:|---:|\n| Head | 100.00 / 10.00 | 100.00 / 10.00 |\n\n"
        );
    }

    #[test]
    fn a_stored_figure_keeps_its_decimals() {
        assert_eq!(decimal(96.34), 96.34);
        assert_eq!(decimal(0.1), 0.1);
    }

    #[test]
    fn asf_columns_only_with_an_asf() {
        let joint =
            |asf: Option<f64>| JointEval { asf_accept: asf, asf_volume: asf, ..map_only("LeftUpLeg", 0.5, &[]) };
        let plain = table(&Evaluation { limits: "l".into(), joints: vec![joint(None)] }, Path::new("d"));
        assert!(!plain.contains("ASF") && plain.contains("| LeftUpLeg | 50.00 | – | 10.00 |"), "{plain}");
        let with = table(&Evaluation { limits: "l".into(), joints: vec![joint(Some(0.25))] }, Path::new("d"));
        assert!(with.contains("ASF accept | ASF volume |\n|---|") && with.contains("| 25.00 | 25.00 |\n"), "{with}");
    }
}
