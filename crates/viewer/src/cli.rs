//! The command line of `viewer`.

use crate::state::{MAX_SLIDER_DEG, StartOptions};
use clap::Parser;
use joint_limits::Judge;
use joint_limits::shipped::LimitsArg;
use std::path::PathBuf;

/// Prints clap's help, version or usage error and gives the exit status, as `train` does:
/// help and version go to stdout, and a failure to write them (a full disk) is an error; a
/// closed pipe ends quietly.
#[must_use]
pub fn clap_exit(e: &clap::Error) -> std::process::ExitCode {
    match e.print() {
        Err(err) if !e.use_stderr() && err.kind() != std::io::ErrorKind::BrokenPipe => {
            crate::log(format_args!("error: cannot write to stdout: {err}"));
            std::process::ExitCode::FAILURE
        }
        _ => std::process::ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(2)),
    }
}

/// Interactive joint-limit validator (paper §4.2, Fig. 8).
///
/// A stick figure (Human3.6M's, or the skeleton of the limits or of the motion) whose limited
/// joints turn green (valid) or red (invalid) as you drag their swing-twist sliders, judged by
/// the learned discriminators or the look-up maps (Eq. 6); pictures of each joint's rotation
/// space; random poses; and a mocap player that lists the frames with invalid joints.
#[derive(Parser, Debug, Clone, PartialEq)]
#[command(
    name = "viewer",
    version,
    after_help = "Controls: drag the figure to orbit, scroll to zoom, click a joint disc to select it and hover \
it for its probability. Drag the s1, s2, τ sliders (degrees, joint frame) of the selected joint; click or drag \
on the occupancy map to set the swing. Space plays or pauses a motion, the Left and Right arrows step it. Green: valid, red: invalid, amber: map and discriminator disagree, grey: \
not judged.\n\nExamples:\n  viewer\n  viewer ../shared/data/h36m/S8/walking_1.txt.gz --frame 1200\n  viewer --select \
LeftArm --pose LeftArm=0,-120,0\n  viewer --limits h36m/calibrated --judge map\n  viewer --limits joint-limits/paper"
)]
pub struct Args {
    /// A motion to play: Human3.6M or CMU exp-map text (.txt or .csv), BVH, or CMU AMC (its ASF
    /// beside it); each may be gzipped (.gz). A motion of Human3.6M's or CMU's joints whose
    /// bones rest otherwise than those of the skeleton the limits were learned on (another
    /// person, a T-pose) is converted to that skeleton's rest pose before it is judged, as
    /// `train eval` does, taking the file to be y up as that skeleton is (a z-up file is not
    /// turned upright); the sliders are then in that skeleton's joint frames.
    pub motion: Option<PathBuf>,

    /// Force the format of MOTION, and of motions opened in the viewer (h36m, cmu-expmap, bvh,
    /// asf-amc), instead of detecting it.
    #[arg(long, value_name = "FORMAT")]
    pub format: Option<joint_limits::Format>,

    /// The frame of MOTION to show first (0-based), e.g. one that `train audit` reports.
    #[arg(long, value_name = "N", requires = "motion", value_parser = parse_frame, allow_negative_numbers = true)]
    pub frame: Option<usize>,

    /// The limits: a folder of .jlim files (one per joint, as `train` writes them), or a set
    /// shipped in this binary (`h36m/paper`, `cmu/calibrated`, …; a method alone, `paper` or
    /// `calibrated`, takes that method's set that fits the skeleton shown, MOTION's if given)
    /// [default: the shipped set that fits the skeleton shown, paper first].
    #[arg(long, value_name = "DIR|NAME")]
    pub limits: Option<LimitsArg>,

    /// Who judges: discriminator (the look-up map where a joint has none) or map (Eq. 6).
    #[arg(long, default_value = "discriminator", value_name = "JUDGE")]
    pub judge: Judge,

    /// Colours amber the joints where the map and the discriminator disagree.
    #[arg(long)]
    pub disagreement: bool,

    /// The joint to select at start, e.g. LeftArm.
    #[arg(long, value_name = "JOINT")]
    pub select: Option<String>,

    /// Sets a joint's rotation at start, as swing-twist degrees (each within ±180, as on the
    /// sliders) in its joint frame (its limits' frame: for a motion converted through its rest
    /// pose, the joint frame of the skeleton the limits were learned on); repeatable.
    #[arg(long, value_name = "JOINT=S1,S2,TAU", value_parser = parse_pose)]
    pub pose: Vec<(String, [f32; 3])>,

    /// Prints the start-up time, sweeps the selected joint's sliders for SECONDS while timing
    /// every frame, prints the frame times to stderr and exits.
    #[arg(long, value_name = "SECONDS", value_parser = parse_seconds, allow_negative_numbers = true)]
    pub measure: Option<f32>,

    /// Window size in points, at least 800x600 (the side panels take 486 points of width).
    #[arg(long, default_value = "1280x800", value_name = "WxH", value_parser = parse_size)]
    pub size: [f32; 2],
}

impl Args {
    /// What the viewer shows at start.
    #[must_use]
    pub fn start_options(&self) -> StartOptions {
        StartOptions {
            limits: self.limits.clone(),
            disagreement: self.disagreement,
            motion: self.motion.clone(),
            format: self.format,
            frame: self.frame,
            judge: self.judge,
            select: self.select.clone(),
            poses: self.pose.clone(),
        }
    }
}

/// Parses `JOINT=S1,S2,TAU` (degrees, each within ±[`MAX_SLIDER_DEG`], the sliders' range: a
/// slider would pull a value past it back to its end, a different rotation).
///
/// # Errors
/// A message saying what was expected.
pub fn parse_pose(s: &str) -> Result<(String, [f32; 3]), String> {
    let expected =
        || format!("'{s}': expected JOINT=S1,S2,TAU in degrees, each within ±{MAX_SLIDER_DEG}, e.g. LeftArm=150,0,0");
    let (joint, values) = s.split_once('=').ok_or_else(expected)?;
    let v: Vec<f32> =
        values.split(',').map(|x| x.trim().parse::<f32>()).collect::<Result<_, _>>().map_err(|_| expected())?;
    match v[..] {
        [s1, s2, tau] if !joint.trim().is_empty() && v.iter().all(|x| x.abs() <= MAX_SLIDER_DEG) => {
            Ok((joint.trim().to_owned(), [s1, s2, tau]))
        }
        _ => Err(expected()),
    }
}

/// Parses a finite, positive number of seconds.
///
/// # Errors
/// A message saying what was expected.
pub fn parse_seconds(s: &str) -> Result<f32, String> {
    // `nan` would never end the sweep (no elapsed time is >= NaN), `inf` neither.
    match s.trim().parse::<f32>() {
        Ok(x) if x.is_finite() && x > 0.0 => Ok(x),
        _ => Err(format!("'{s}': expected a positive number of seconds, e.g. 5")),
    }
}

/// Parses a frame index: a whole number from 0, as `train audit` lists frames. Negative
/// numbers reach here (not clap's "unexpected argument"), so that they are told what is wanted.
pub fn parse_frame(s: &str) -> Result<usize, String> {
    s.trim()
        .parse()
        .map_err(|_| format!("'{s}': expected a frame index, a whole number from 0 (the first frame), e.g. 1200"))
}

/// The smallest window, points: the side panels (250 + 236 points) and the playback bar
/// leave the figure about 300 points square.
pub const MIN_SIZE: [f32; 2] = [800.0, 600.0];

/// Parses `WIDTHxHEIGHT` (points), each at least [`MIN_SIZE`].
///
/// # Errors
/// A message saying what was expected.
pub fn parse_size(s: &str) -> Result<[f32; 2], String> {
    let [min_w, min_h] = MIN_SIZE;
    let expected = || format!("'{s}': expected WIDTHxHEIGHT in points, at least {min_w}x{min_h}, e.g. 1280x800");
    let (w, h) = s.split_once('x').ok_or_else(expected)?;
    let (w, h) = (w.parse::<f32>().map_err(|_| expected())?, h.parse::<f32>().map_err(|_| expected())?);
    if w >= min_w && h >= min_h && w.is_finite() && h.is_finite() { Ok([w, h]) } else { Err(expected()) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_poses_and_sizes() {
        assert_eq!(parse_pose("LeftArm=150,0,-20.5").unwrap(), ("LeftArm".to_owned(), [150.0, 0.0, -20.5]));
        assert_eq!(parse_pose("LeftArm=180,-180,0").unwrap().1, [180.0, -180.0, 0.0]);
        for bad in [
            "LeftArm",
            "LeftArm=1,2",
            "=1,2,3",
            "LeftArm=1,x,3",
            "LeftArm=1,2,3,4",
            "LeftArm=nan,0,0",
            "LeftArm=1e30,0,0",
            "LeftArm=180.5,0,0",
            "LeftArm=0,0,-180.1",
        ] {
            assert!(parse_pose(bad).unwrap_err().contains("JOINT=S1,S2,TAU"), "{bad}");
        }
        assert_eq!(parse_size("1280x800").unwrap(), [1280.0, 800.0]);
        assert_eq!(parse_size("800x600").unwrap(), MIN_SIZE);
        for bad in ["12x800", "1280", "799x600", "800x599", "200x200", "infxinf"] {
            assert_eq!(
                parse_size(bad).unwrap_err(),
                format!("'{bad}': expected WIDTHxHEIGHT in points, at least 800x600, e.g. 1280x800")
            );
        }
    }

    #[test]
    fn measure_takes_a_positive_finite_number_of_seconds() {
        assert_eq!(Args::try_parse_from(["viewer", "--measure", "2.5"]).unwrap().measure, Some(2.5));
        for bad in ["nan", "inf", "-1", "0", "x"] {
            let e = Args::try_parse_from(["viewer", &format!("--measure={bad}")]).unwrap_err().to_string();
            assert!(e.contains(&format!("'{bad}': expected a positive number of seconds, e.g. 5")), "{e}");
        }
        let e = Args::try_parse_from(["viewer", "--measure", "-1"]).unwrap_err().to_string();
        assert!(e.contains("'-1': expected a positive number of seconds"), "{e}");
    }

    #[test]
    fn frame_takes_a_whole_number_from_0() {
        assert_eq!(Args::try_parse_from(["viewer", "m.bvh", "--frame", "0"]).unwrap().frame, Some(0));
        for bad in ["-1", "1.5", "x", ""] {
            let e = Args::try_parse_from(["viewer", "m.bvh", "--frame", bad]).unwrap_err().to_string();
            assert!(e.contains(&format!("'{bad}': expected a frame index, a whole number from 0")), "{e}");
        }
    }

    #[test]
    fn command_line_maps_to_start_options() {
        let a = Args::try_parse_from([
            "viewer",
            "m.bvh",
            "--frame",
            "7",
            "--limits",
            "calibrated",
            "--judge",
            "map",
            "--disagreement",
            "--pose",
            "Head=0,0,90",
            "--select",
            "Head",
        ])
        .unwrap();
        let o = a.start_options();
        assert_eq!(o.motion, Some(PathBuf::from("m.bvh")));
        assert_eq!(o.frame, Some(7));
        assert!(Args::try_parse_from(["viewer", "--frame", "7"]).is_err(), "--frame needs a motion");
        assert_eq!(o.limits, Some(LimitsArg::Method(joint_limits::shipped::get("h36m/calibrated").unwrap())));
        assert_eq!((o.judge, o.disagreement), (Judge::Map, true));
        assert_eq!(o.poses, [("Head".to_owned(), [0.0, 0.0, 90.0])]);
        assert!(Args::try_parse_from(["viewer", "--judge", "coin"]).is_err());
        let dir = tempfile::tempdir().unwrap();
        let folder = Args::try_parse_from(["viewer", "--limits", dir.path().to_str().unwrap()]).unwrap();
        assert_eq!(folder.start_options().limits, Some(LimitsArg::Folder(dir.path().to_owned())));
        let e = Args::try_parse_from(["viewer", "--limits", "/no/such/limits"]).unwrap_err().to_string();
        assert!(e.contains("is no such folder, nor a shipped set") && e.contains("h36m/paper"), "{e}");
    }
}
