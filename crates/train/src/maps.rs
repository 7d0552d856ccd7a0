//! `train maps`: look-up maps (paper §4.1, Eqs. 3–6) for every three-DoF joint of a data set.
//!
//! Reads every mocap file of `--data` in parallel ([`crate::data::build_maps`]), builds each
//! limited joint's map with the paper's masked 3×3 Gaussian smoothing, writes one model file
//! `<Joint>.jlim` per joint (no discriminator, provenance inside) and prints a table per
//! joint. `--limits calibrated` builds calibrated limits instead ([`crate::calibrate`]), their
//! blur and level chosen per joint by leave-one-fold-out over the data read. `--plot` adds the
//! pictures of [`crate::plot`].

use crate::calibrate::{self, Folds};
use crate::data::{self, MapBuild};
use crate::{plot, progress};
use anyhow::{Context, Result, bail};
use joint_limits::{
    CalibrationOptions, Format, Grid, JointModel, LimitsMode, LookupMap, Provenance, SetWriter, shown_path,
};
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `train maps`.
#[derive(clap::Args, Debug, Clone)]
#[command(after_help = "Example (the shipped maps):\n  \
    cargo run --release -p train -- maps --data ../shared/data/h36m --out assets/h36m/paper\n\n\
    Output: one <Joint>.jlim per joint in --out (default joint-limits/<mode> in the current \
    folder); the tables on stdout; progress, timing and the folder written on stderr, and a \
    note naming BVH files whose rotations look written in radians (BVH rotations are \
    degrees; they are read so).\n\n\
    Per joint: frames read; occupied, the swing bins holding data (Eq. 4); swing %, the \
    share of the swing disk |s| <= 180° they cover; cube %, the valid share of the [-180°, \
    180°]³ cube (Eq. 6; not the share of SO(3), which `train eval` gives); twist range, the \
    lowest and highest twist allowed in any bin. With --limits calibrated the calibration's \
    table comes first: the blurs chosen (swing σ°, twist σ°); mass p, the level: the region \
    is the densest voxels, in classes of densities within about 0.1 % of each other, until \
    they hold at least p of the blurred density (a joint that never moves holds it all in one class, at any p); CV accept and CV min, the mean and lowest share of a \
    held-out fold's frames its fold's region accepts (the mean reaches --coverage, or the \
    row says '(coverage not reached)'; a low minimum marks a fold unlike the others); CV vol \
    %, those regions' share of SO(3); volume %, the final region's, built from every fold.\n\n\
    Choosing --coverage: 0.99 (the default) for a pose estimator that must not refuse real \
    people; 0.95 for synthesis that must not produce odd poses, at about half the volume on \
    the wide joints (`train eval` prints the whole curve). A joint whose chosen blur is the \
    first or last of a list says so, naming the option to extend. On all of Human3.6M, 8 of \
    the 14 joints say so (10 lines) with the default lists, which trade a few percent of volume for \
    build time (wider lists were tried there); extend a list for data much denser or \
    sparser than Human3.6M, or where that volume is worth a longer build.")]
pub struct MapsArgs {
    /// Mocap data: a directory (searched recursively for .txt, .csv, .bvh and .amc files, each
    /// optionally gzipped, an .amc with its .asf beside it) or a single file. Every file must
    /// share one skeleton.
    #[arg(long, value_name = "DIR")]
    pub data: PathBuf,
    /// Folder for the model files JOINT.jlim, replaced whole: the previous set entirely or not
    /// at all, even if the run is stopped, its discriminators too (the run says how many); it
    /// may only hold a set written by train [default: joint-limits/MODE in the current
    /// folder]. Use assets/h36m/paper only to update the shipped maps.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Swing bin edge of paper maps in degrees, from 0.5 to 90 [default: 1, the paper's]. The
    /// grid covers s1, s2 in [−180°, 180°]. Calibrated limits have their own 2° voxels.
    #[arg(long = "bin-deg", value_name = "DEG", value_parser = parse_grid, allow_negative_numbers = true)]
    pub grid: Option<Grid>,
    /// Force the format of every file of --data (h36m, cmu-expmap, bvh, asf-amc) instead of
    /// detecting it from its name and first line.
    #[arg(long, value_name = "FORMAT")]
    pub format: Option<Format>,
    /// Also write two PNG pictures per joint: JOINT_swing.png (occupied swing bins coloured
    /// by the twist bounds, as the paper's Fig. 2) and JOINT_samples.png (synthetic valid and
    /// invalid samples and slices of isValid, as Fig. 4); with --limits calibrated also
    /// JOINT_paper_vs_calibrated.png (isValid slices of both). Into DIR if given (added to its
    /// files once all are drawn and the maps written), else into OUT/plots, part of the set.
    #[arg(long, value_name = "DIR", num_args = 0..=1)]
    pub plot: Option<Option<PathBuf>>,
    /// Synthetic samples drawn per joint for the --plot pictures (a quarter valid).
    #[arg(long, value_name = "N", default_value_t = 4000, value_parser = crate::count_in(1..=1_000_000), allow_negative_numbers = true)]
    pub plot_samples: usize,
    /// Seed of the --plot samples.
    #[arg(long, value_name = "SEED", default_value_t = 1, allow_negative_numbers = true, value_parser = crate::seed)]
    pub seed: u64,
    /// Worker threads, at most 256. Default: one per core. The maps do not depend on it.
    #[arg(long, value_name = "N", value_parser = crate::count_in(1..=crate::MAX_THREADS), allow_negative_numbers = true)]
    pub threads: Option<usize>,
    /// Which limits to build: `paper` (the paper's method, §4.1) or `calibrated` (a blurred
    /// density of the frames cut at the level that accepts --coverage of an unseen fold's
    /// frames at the smallest volume, blur and level chosen per joint by leave-one-fold-out).
    #[arg(long, value_name = "MODE", default_value = "paper")]
    pub limits: LimitsMode,
    /// Only the subjects (folders holding the files) named here, comma-separated, e.g.
    /// S1,S5,S6,S7 to keep S8 unseen.
    #[arg(long, value_name = "NAMES", value_delimiter = ',', value_parser = data::subject_name)]
    pub subjects: Vec<String>,
    /// With --limits calibrated (an error without it): the mean share of a held-out fold's
    /// frames to accept, above 0 and below 1 [default: 0.99].
    #[arg(long, value_name = "FRACTION", value_parser = parse_coverage, allow_negative_numbers = true)]
    pub coverage: Option<f64>,
    /// With --limits calibrated (an error without it): what a fold holds out, `subjects` (the
    /// folders holding the files) or `takes` (files dealt into five folds, for data not filed
    /// by subject) [default: subjects].
    #[arg(long, value_name = "FOLDS")]
    pub folds: Option<Folds>,
    /// With --limits calibrated (an error without it): the swing blurs (σ along s1 and s2) the
    /// cross-validation chooses from, degrees, comma-separated, each from 0 to 30 [default:
    /// 2,4,6,8].
    #[arg(long, value_name = "DEG,…", value_delimiter = ',', value_parser = parse_sigma, allow_negative_numbers = true)]
    pub swing_sigmas: Option<Vec<f32>>,
    /// With --limits calibrated (an error without it): the twist blurs (σ along τ) the
    /// cross-validation chooses from, degrees, comma-separated, each from 0 to 30 [default:
    /// 4,6,8,12].
    #[arg(long, value_name = "DEG,…", value_delimiter = ',', value_parser = parse_sigma, allow_negative_numbers = true)]
    pub twist_sigmas: Option<Vec<f32>>,
}

impl MapsArgs {
    /// The arguments of `train maps --data DATA --out OUT` with every other option at its
    /// command-line default: for callers of [`build`] such as tests.
    #[must_use]
    pub fn new(data: &Path, out: &Path) -> Self {
        #[derive(clap::Parser)]
        struct Cli {
            #[command(flatten)]
            maps: MapsArgs,
        }
        let mut args = <Cli as clap::Parser>::parse_from(["maps", "--data", "-"]).maps;
        args.data = data.to_owned();
        args.out = Some(out.to_owned());
        args
    }

    /// The calibration the options ask for, defaults where they are not given.
    #[must_use]
    pub fn calibration_options(&self) -> CalibrationOptions {
        let defaults = CalibrationOptions::default();
        CalibrationOptions {
            coverage: self.coverage.unwrap_or(defaults.coverage),
            swing_sigmas_deg: self.swing_sigmas.clone().unwrap_or(defaults.swing_sigmas_deg),
            twist_sigmas_deg: self.twist_sigmas.clone().unwrap_or(defaults.twist_sigmas_deg),
            levels: defaults.levels,
        }
    }

    /// What a calibration's fold holds out: `--folds`, else subjects.
    #[must_use]
    pub fn folds(&self) -> Folds {
        self.folds.unwrap_or(Folds::Subjects)
    }

    /// The paper maps' swing grid: `--bin-deg`, else the paper's.
    #[must_use]
    pub fn grid(&self) -> Grid {
        self.grid.unwrap_or(Grid::PAPER)
    }

    /// Refuses the options given that the chosen mode does not use: the calibration's for paper
    /// maps, `--bin-deg` for calibrated limits, rather than ignoring them silently.
    fn check_options(&self) -> Result<()> {
        if self.limits == LimitsMode::Calibrated {
            if self.grid.is_some() {
                bail!(
                    "--bin-deg only applies to paper maps: calibrated limits have {}° voxels in (s1, s2, τ); drop it",
                    joint_limits::CALIBRATED_BIN_DEG
                );
            }
            return Ok(());
        }
        let unused: Vec<&str> = [
            ("--coverage", self.coverage.is_some()),
            ("--folds", self.folds.is_some()),
            ("--swing-sigmas", self.swing_sigmas.is_some()),
            ("--twist-sigmas", self.twist_sigmas.is_some()),
        ]
        .into_iter()
        .filter_map(|(name, given)| given.then_some(name))
        .collect();
        match unused.len() {
            0 => Ok(()),
            1 => bail!("{} only applies to calibrated limits: add --limits calibrated, or drop it", unused[0]),
            _ => bail!("{} only apply to calibrated limits: add --limits calibrated, or drop them", unused.join(", ")),
        }
    }

    /// The output folder: `--out`, else `joint-limits/MODE` in the current folder.
    #[must_use]
    pub fn out_dir(&self) -> PathBuf {
        self.out.clone().unwrap_or_else(|| crate::default_out(self.limits.name()))
    }
}

fn parse_coverage(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|_| format!("'{s}' is not a number, such as 0.99"))?;
    joint_limits::check_coverage(v).map(|()| v).map_err(|e| e.to_string())
}

fn parse_sigma(s: &str) -> Result<f32, String> {
    let v: f32 = s.parse().map_err(|_| format!("'{s}' is not a number of degrees"))?;
    // `-0` is no blur, shown as 0.
    joint_limits::check_sigma(v).map(|()| v + 0.0).map_err(|e| e.to_string())
}

fn parse_grid(s: &str) -> Result<Grid, String> {
    let v: f32 = s.parse().map_err(|_| format!("'{s}' is not a number of degrees"))?;
    Grid::new(v).map_err(|e| e.to_string())
}

/// One joint's line of the table.
#[derive(Clone, Debug, PartialEq)]
pub struct JointSummary {
    /// Joint name.
    pub joint: String,
    /// Samples (frames) the map was built from.
    pub frames: u64,
    /// Occupied swing bins (Eq. 4).
    pub occupied_bins: usize,
    /// Fraction of the swing disk the occupied bins cover.
    pub swing_fraction: f64,
    /// Fraction of the `[−180°, 180°]³` cube that is valid (Eq. 6): the chance that one of the
    /// paper's synthetic samples is valid.
    pub cube_fraction: f64,
    /// Smallest and largest smoothed twist bound, degrees.
    pub twist_range_deg: (f32, f32),
}

/// What `train maps` made.
#[derive(Clone, Debug)]
pub struct MapsOutput {
    /// One model per limited joint, in skeleton order.
    pub models: Vec<JointModel>,
    /// The files written.
    pub written: Vec<PathBuf>,
    /// What was read.
    pub frames: u64,
    /// Files read.
    pub files: usize,
    /// Bytes read from disk.
    pub bytes: u64,
    /// How many discriminators the set replaced held (it now holds maps only).
    pub replaced_discriminators: usize,
    /// The names of the set replaced's model files that could not be read, so that their
    /// discriminators, if any, are not in [`Self::replaced_discriminators`]; sorted.
    pub replaced_unreadable: Vec<String>,
}

/// `train maps` reading `data`, its format forced if `format` is given: the start of every
/// maps command recorded in provenance.
#[must_use]
pub fn data_command(data: &Path, format: Option<Format>) -> String {
    format!("train maps {}", data_options(data, format))
}

/// The options that read `data`, its format forced if `format` is given: `--data DATA
/// [--format FORMAT]`, as `train maps`, `table` and `--joint` take them.
#[must_use]
pub fn data_options(data: &Path, format: Option<Format>) -> String {
    let forced = format.map_or_else(String::new, |f| format!(" --format {f}"));
    format!("--data {}{forced}", data.display())
}

/// The command line that rebuilds these maps, for provenance: what was read and how, not
/// where it was written.
fn command_line(args: &MapsArgs) -> String {
    let mut c = data_command(&args.data, args.format);
    if let Some(grid) = args.grid.filter(|&g| g != Grid::PAPER) {
        write!(c, " --bin-deg {}", grid.bin_deg()).expect("writing to a String");
    }
    if args.limits == LimitsMode::Calibrated {
        let options = args.calibration_options();
        write!(c, " --limits calibrated --coverage {:?} --folds {}", options.coverage, args.folds())
            .expect("writing to a String");
        let list = |v: &[f32]| v.iter().map(f32::to_string).collect::<Vec<_>>().join(",");
        let defaults = CalibrationOptions::default();
        if options.swing_sigmas_deg != defaults.swing_sigmas_deg
            || options.twist_sigmas_deg != defaults.twist_sigmas_deg
        {
            write!(
                c,
                " --swing-sigmas {} --twist-sigmas {}",
                list(&options.swing_sigmas_deg),
                list(&options.twist_sigmas_deg)
            )
            .expect("writing to a String");
        }
    }
    if !args.subjects.is_empty() {
        write!(c, " --subjects {}", args.subjects.join(",")).expect("writing to a String");
    }
    c
}

/// Where the maps of `args` come from.
fn provenance(args: &MapsArgs, format: Format, files: &[PathBuf]) -> Provenance {
    Provenance {
        dataset: data::dataset_name(format).to_owned(),
        subjects: data::subjects(files),
        map_command: command_line(args),
        training_command: None,
        version: env!("CARGO_PKG_VERSION").to_owned(),
        seed: None,
    }
}

/// The models of a build: the paper's map per joint with its provenance.
#[must_use]
pub fn models(build: &MapBuild, provenance: &Provenance) -> Vec<JointModel> {
    build
        .specs
        .par_iter()
        .zip(&build.builders)
        .map(|(spec, builder)| JointModel::from_map(spec.clone(), builder.build(), provenance.clone()))
        .collect()
}

/// The table line of a model.
#[must_use]
pub fn summary(model: &JointModel) -> JointSummary {
    let map = model.map();
    let (lo, hi) = map.twist_range().unwrap_or((0.0, 0.0));
    JointSummary {
        joint: model.joint().to_owned(),
        frames: map.samples(),
        occupied_bins: map.occupied_bins(),
        swing_fraction: map.swing_disk_fraction(),
        cube_fraction: map.cube_fraction(),
        twist_range_deg: (lo.to_degrees(), hi.to_degrees()),
    }
}

/// The per-joint table as printed.
#[must_use]
pub fn table(models: &[JointModel]) -> String {
    let w = joint_column(models);
    let mut t = format!(
        "{:<w$} {:>8} {:>9} {:>8} {:>8} {:>16}\n",
        "joint", "frames", "occupied", "swing %", "cube %", "twist range (°)"
    );
    for m in models {
        let s = summary(m);
        writeln!(
            t,
            "{:<w$} {:>8} {:>9} {:>8.2} {:>8.3} {:>7.1} … {:>5.1}",
            s.joint,
            s.frames,
            s.occupied_bins,
            100.0 * s.swing_fraction,
            100.0 * s.cube_fraction,
            s.twist_range_deg.0,
            s.twist_range_deg.1
        )
        .expect("writing to a String");
    }
    t.push_str(
        "occupied: swing bins with data (Eq. 4); swing %: share of the swing disk |s| <= 180° they cover;\n\
         cube %: valid share of the [-180°, 180°]³ cube (Eq. 6); twist range: smoothed bounds over all bins\n",
    );
    t
}

/// The width of a table's joint column: the longest name (a rig's `mixamorig:RightUpLeg`),
/// at least 14.
pub(crate) fn joint_column(models: &[JointModel]) -> usize {
    models.iter().map(|m| m.joint().chars().count()).max().unwrap_or(0).max(14)
}

/// Builds the maps of `args` and writes their model files (and pictures with `--plot`),
/// without printing.
///
/// # Errors
/// If the data cannot be read, or a file cannot be written; the message names the file.
pub fn build(args: &MapsArgs) -> Result<MapsOutput> {
    crate::pipeline::pool(args.threads)?.install(|| build_in_pool(args))
}

/// Where the `--plot` pictures go: into the set of maps under a prefix (`plots/`), or into a
/// folder of their own.
enum Pictures {
    InSet(String),
    Apart(PathBuf),
}

impl Pictures {
    /// The pictures of `args` whose maps go to `out`, if it asks for any.
    fn of(args: &MapsArgs, out: &Path) -> Result<Option<Self>> {
        let Some(plot) = &args.plot else { return Ok(None) };
        let Some(dir) = plot else { return Ok(Some(Self::InSet("plots/".to_owned()))) };
        if let Ok(inside) = plot::resolved(dir)?.strip_prefix(plot::resolved(out)?) {
            let parts: Vec<String> = inside.iter().map(|p| p.to_string_lossy().into_owned()).collect();
            return Ok(Some(Self::InSet(parts.iter().map(|p| format!("{p}/")).collect())));
        }
        plot::check_picture_folder("--plot", dir)?;
        Ok(Some(Self::Apart(dir.clone())))
    }
}

/// Drawn pictures, `(file name, PNG bytes)`.
type Drawn = Vec<(String, Vec<u8>)>;

/// Takes the pictures as they are drawn.
enum PictureSink<'a> {
    /// Into the set of maps, under a prefix.
    Set { set: &'a SetWriter, prefix: &'a str },
    /// Into a folder of their own, which may hold other files: kept until all are drawn and the
    /// maps are in place, then written ([`plot::write_pictures`]).
    Apart { dir: &'a Path, drawn: std::sync::Mutex<Drawn> },
}

impl PictureSink<'_> {
    fn write(&self, name: &str, bytes: Vec<u8>) -> Result<()> {
        match self {
            Self::Set { set, prefix } => set.write(&format!("{prefix}{name}"), &bytes)?,
            Self::Apart { drawn, .. } => {
                drawn.lock().unwrap_or_else(std::sync::PoisonError::into_inner).push((name.to_owned(), bytes));
            }
        }
        Ok(())
    }

    /// The folder the pictures will be in.
    fn dir(&self) -> PathBuf {
        match self {
            Self::Set { set, prefix } => set.final_path(prefix.trim_end_matches('/')),
            Self::Apart { dir, .. } => crate::absolute(dir),
        }
    }

    /// The pictures kept for a folder of their own, and the folder.
    fn into_apart(self) -> Option<(PathBuf, Drawn)> {
        match self {
            Self::Set { .. } => None,
            Self::Apart { dir, drawn } => {
                Some((dir.to_owned(), drawn.into_inner().unwrap_or_else(std::sync::PoisonError::into_inner)))
            }
        }
    }
}

fn build_in_pool(args: &MapsArgs) -> Result<MapsOutput> {
    args.check_options()?;
    let mut files = data::find_files(&args.data)?;
    if !args.subjects.is_empty() {
        files = data::select_subjects(&args.data, files, &args.subjects)?;
    }
    let out = args.out_dir();
    // The folders are taken before the work, so that one that cannot be replaced (or that
    // another run is writing) is refused now rather than after the data is read.
    let pictures = Pictures::of(args, &out)?;
    let set = crate::out_set(&out)?;
    // Counted before the set is replaced, to say what `train table` would have to retrain.
    let (replaced_discriminators, replaced_unreadable) = replaced_networks(&out);
    let sink = pictures.as_ref().map(|p| match p {
        Pictures::InSet(prefix) => PictureSink::Set { set: &set, prefix },
        Pictures::Apart(dir) => PictureSink::Apart { dir, drawn: std::sync::Mutex::new(Vec::new()) },
    });
    let bytes: u64 = files.iter().map(|f| std::fs::metadata(f).map_or(0, |m| m.len())).sum();
    let bar = progress::bar(bytes, "bytes", "reading mocap");
    let start = Instant::now();
    let grid = args.grid();
    let (frames, models): (u64, Vec<JointModel>) = if args.limits == LimitsMode::Calibrated {
        let options = args.calibration_options();
        let built = calibrate::build_calibrated(&files, args.format, args.folds(), &options, &bar)?;
        if let Some(note) = &built.units_note {
            bar.suspend(|| crate::note!("{note}"));
        }
        let provenance = provenance(args, built.format, &files);
        let frames = built.frames;
        let models: Vec<JointModel> = built
            .specs
            .into_par_iter()
            .zip(built.calibrations)
            .zip(built.samples)
            .map(|((spec, c), n)| JointModel::from_map(spec, LookupMap::from_calibration(c, n), provenance.clone()))
            .collect();
        if let Some(sink) = &sink {
            let paper = data::build_maps(&files, args.format, grid, &progress::bar(bytes, "bytes", "paper maps"))?;
            models.par_iter().zip(&paper.builders).try_for_each(|(m, builder)| {
                let p = m.clone().with_map(builder.build(), m.provenance().clone());
                sink.write(&format!("{}_paper_vs_calibrated.png", m.joint()), plot::paper_vs_calibrated(&p, m)?)
            })?;
        }
        (frames, models)
    } else {
        let build = data::build_maps(&files, args.format, grid, &bar)?;
        bar.finish_and_clear();
        if let Some(note) = &build.units_note {
            crate::note!("{note}");
        }
        (build.frames, models(&build, &provenance(args, build.format, &files)))
    };
    let read = start.elapsed().as_secs_f64();
    let written: Vec<PathBuf> = models
        .par_iter()
        .map(|m| {
            let name = format!("{}.jlim", m.joint());
            set.write(&name, &m.to_bytes()?)?;
            Ok(out.join(name))
        })
        .collect::<Result<_>>()?;
    if let Some(sink) = &sink {
        write_plots(&models, sink, args.plot_samples, args.seed)?;
    }
    let dir = sink.as_ref().map(PictureSink::dir);
    let apart = sink.and_then(PictureSink::into_apart);
    crate::commit_set(set)?;
    if let Some((plots, pictures)) = apart {
        plot::write_pictures(&plots, &pictures)?;
    }
    crate::note!(
        "read {} files, {frames} frames, {:.1} MB on disk in {read:.2} s; wrote {} maps to {}",
        files.len(),
        bytes as f64 / 1e6,
        written.len(),
        shown_path(&crate::absolute(&out))
    );
    if let Some(dir) = dir {
        let per_joint = if args.limits == LimitsMode::Calibrated { 3 } else { 2 };
        crate::note!("wrote {} pictures to {}", per_joint * models.len(), shown_path(&dir));
    }
    if replaced_discriminators > 0 || !replaced_unreadable.is_empty() {
        let mut held = Vec::new();
        if replaced_discriminators > 0 {
            held.push(joint_limits::counted(replaced_discriminators, "discriminator"));
        }
        if !replaced_unreadable.is_empty() {
            held.push(format!(
                "{} that could not be read ({})",
                joint_limits::counted(replaced_unreadable.len(), "model file"),
                joint_limits::shown(&replaced_unreadable.join(", "))
            ));
        }
        let out = crate::shell_word(&out.to_string_lossy());
        let out = joint_limits::shown(&out);
        crate::note!(
            "the set replaced held {}; this one holds maps only: train them with `train table --maps {out} --out {out}`",
            held.join(", and ")
        );
    }
    Ok(MapsOutput { models, written, frames, files: files.len(), bytes, replaced_discriminators, replaced_unreadable })
}

/// The discriminators of the model files in `out`, and the names of its model files that
/// could not be read, file by file (one edited file does not hide the others' networks);
/// nothing for a folder that cannot be listed, such as one not made yet.
fn replaced_networks(out: &Path) -> (usize, Vec<String>) {
    let (mut networks, mut unreadable) = (0, Vec::new());
    let Ok(entries) = std::fs::read_dir(out) else { return (networks, unreadable) };
    for path in entries.filter_map(Result::ok).map(|e| e.path()) {
        let name = path.file_name().unwrap_or_default().to_string_lossy().into_owned();
        if !path.is_file() || !joint_limits::is_model_name(&name) {
            continue;
        }
        match JointModel::load(&path) {
            Ok(m) => networks += usize::from(m.discriminator().is_some()),
            Err(_) => unreadable.push(name),
        }
    }
    unreadable.sort_unstable();
    (networks, unreadable)
}

/// Draws both pictures of every model into `sink`.
fn write_plots(models: &[JointModel], sink: &PictureSink<'_>, samples: usize, seed: u64) -> Result<()> {
    let bar = progress::bar(models.len() as u64, "joints", "drawing");
    models.par_iter().enumerate().try_for_each(|(k, m)| {
        sink.write(&format!("{}_swing.png", m.joint()), plot::swing_occupancy(m)?)?;
        sink.write(
            &format!("{}_samples.png", m.joint()),
            plot::synthetic_samples(m, samples, seed.wrapping_add(k as u64))?,
        )?;
        bar.inc(1);
        Ok::<_, anyhow::Error>(())
    })?;
    bar.finish_and_clear();
    Ok(())
}

/// Runs `train maps`: builds, writes, and prints the per-joint table to stdout.
///
/// # Errors
/// As [`build`].
pub fn run(args: &MapsArgs) -> Result<()> {
    let out = build(args).with_context(|| format!("train maps --data {}", shown_path(&args.data)))?;
    let header = out.models.first().map_or_else(String::new, |m| {
        let p = m.provenance();
        format!(
            "Look-up maps of {} ({}), {} files, {} frames, {}° bins:\n",
            p.dataset,
            p.subjects.join(", "),
            out.files,
            out.frames,
            m.map().grid().bin_deg()
        )
    });
    crate::print(format_args!("{header}{}{}", calibrate::table(&out.models), table(&out.models)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        maps: MapsArgs,
    }

    #[test]
    fn options_parse_with_units_and_defaults() {
        let a = Cli::try_parse_from(["maps", "--data", "d"]).unwrap().maps;
        assert_eq!(
            (a.out.clone(), a.grid(), a.plot.clone(), a.format, a.limits),
            (None, Grid::PAPER, None, None, LimitsMode::Paper)
        );
        assert_eq!(a.out_dir(), Path::new("joint-limits/paper"));
        let a =
            Cli::try_parse_from(["maps", "--data", "d", "--plot", "--bin-deg", "2.5", "--format", "bvh", "--out", "o"])
                .unwrap()
                .maps;
        assert_eq!((a.plot.clone(), a.grid().bin_deg(), a.format), (Some(None), 2.5, Some(Format::Bvh)));
        assert_eq!(
            command_line(&a),
            "train maps --data d --format bvh --bin-deg 2.5",
            "no output folder in provenance"
        );
        let a = Cli::try_parse_from(["maps", "--data", "d", "--plot", "pics"]).unwrap().maps;
        assert_eq!(a.plot, Some(Some(PathBuf::from("pics"))));
        for bad in ["0.1", "91", "x", "-1"] {
            let e = Cli::try_parse_from(["maps", "--data", "d", "--bin-deg", bad]).err().unwrap().to_string();
            assert!(e.contains("--bin-deg") && !e.contains("unexpected argument"), "{bad}: {e}");
        }
        assert!(Cli::try_parse_from(["maps", "--data", "d", "--format", "csv"]).is_err());
        let e = Cli::try_parse_from(["maps", "--data", "d", "--limits", "wide"]).err().unwrap().to_string();
        assert!(e.contains("unknown limits mode 'wide'; expected one of: paper, calibrated"), "{e}");
        let a = Cli::try_parse_from(["maps", "--data", "d", "--limits", "calibrated"]).unwrap().maps;
        assert_eq!(a.calibration_options(), CalibrationOptions::default());
        assert_eq!(command_line(&a), "train maps --data d --limits calibrated --coverage 0.99 --folds subjects");
        let a = Cli::try_parse_from([
            "maps",
            "--data",
            "d",
            "--limits",
            "calibrated",
            "--swing-sigmas",
            "4,12.5",
            "--twist-sigmas",
            "24,-0",
            "--coverage",
            "1e-300",
        ])
        .unwrap()
        .maps;
        let o = a.calibration_options();
        assert_eq!(
            (o.swing_sigmas_deg.as_slice(), o.twist_sigmas_deg.as_slice()),
            ([4.0, 12.5].as_slice(), [24.0, 0.0].as_slice())
        );
        // Numbers as short as they were typed, -0 as 0.
        assert_eq!(
            command_line(&a),
            "train maps --data d --limits calibrated --coverage 1e-300 --folds subjects --swing-sigmas 4,12.5 --twist-sigmas 24,0"
        );
        for (option, bad, says) in [
            ("--swing-sigmas", "31", "blur 31° is not in [0, 30] degrees"),
            ("--twist-sigmas", "-2", "blur -2° is not in [0, 30]"),
            ("--swing-sigmas", "x", "'x' is not a number of degrees"),
            ("--coverage", "1", "coverage 1 is not in (0, 1)"),
            ("--coverage", "-0.5", "coverage -0.5 is not in (0, 1)"),
            ("--coverage", "NaN", "coverage NaN is not in (0, 1)"),
            ("--coverage", "99", "coverage 99 is not in (0, 1): a fraction, such as 0.99 for 99 %"),
            ("--coverage", "x", "'x' is not a number, such as 0.99"),
        ] {
            let e = Cli::try_parse_from(["maps", "--data", "d", option, bad]).err().unwrap().to_string();
            assert!(e.contains(says), "{option} {bad}: {e}");
        }
        for bad in ["0", "1000000000000"] {
            assert!(Cli::try_parse_from(["maps", "--data", "d", "--plot-samples", bad]).is_err(), "{bad}");
        }
        // Calibration options without --limits calibrated are named, not silently ignored.
        let a = Cli::try_parse_from(["maps", "--data", "d", "--coverage", "0.95", "--twist-sigmas", "4"]).unwrap().maps;
        let e = build(&a).unwrap_err().to_string();
        assert!(
            e.starts_with("--coverage, --twist-sigmas only apply to calibrated limits: add --limits calibrated"),
            "{e}"
        );
        let a = Cli::try_parse_from(["maps", "--data", "d", "--folds", "takes"]).unwrap().maps;
        let e = build(&a).unwrap_err().to_string();
        assert!(e.starts_with("--folds only applies to calibrated limits: add --limits calibrated, or drop it"), "{e}");
        let a =
            Cli::try_parse_from(["maps", "--data", "d", "--limits", "calibrated", "--coverage", "0.95"]).unwrap().maps;
        assert!(a.check_options().is_ok());
        // And the paper maps' bin edge with calibrated limits.
        let a = Cli::try_parse_from(["maps", "--data", "d", "--limits", "calibrated", "--bin-deg", "2"]).unwrap().maps;
        let e = build(&a).unwrap_err().to_string();
        assert!(e.starts_with("--bin-deg only applies to paper maps: calibrated limits have 2° voxels"), "{e}");
        let n = MapsArgs::new(Path::new("in"), Path::new("out"));
        assert_eq!(
            (n.data.as_path(), n.out_dir(), n.grid(), n.plot, n.threads),
            (Path::new("in"), PathBuf::from("out"), Grid::PAPER, None, None)
        );
    }

    #[test]
    fn the_table_s_columns_line_up_for_long_joint_names() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("rig.bvh");
        let frames: String = (0..50).map(|f| format!("0 0 0 0 0 0 {} 0 0 0 0 0\n", f % 7)).collect();
        let bvh = format!(
            "HIERARCHY\nROOT mixamorig:Hips\n{{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n\
             JOINT mixamorig:RightUpLegAndThigh\n{{\nOFFSET 0 -1 0\nCHANNELS 3 Zrotation Yrotation Xrotation\n\
             JOINT Knee\n{{\nOFFSET 0 -2 0\nCHANNELS 3 Zrotation Yrotation Xrotation\nEnd Site\n{{\nOFFSET 0 -2 0\n}}\n}}\n}}\n}}\n\
             MOTION\nFrames: 50\nFrame Time: 0.01\n{frames}"
        );
        std::fs::write(&file, bvh).unwrap();
        let build = crate::data::build_maps(&[file], None, Grid::PAPER, &indicatif::ProgressBar::hidden()).unwrap();
        let t = table(&models(&build, &Provenance::default()));
        let lines: Vec<&str> = t.lines().take(3).collect();
        assert!(lines[1].starts_with("mixamorig:RightUpLegAndThigh "), "{t}");
        // Every row's frames column ends where the header's does.
        let end = lines[0].find("frames").unwrap() + "frames".len();
        for row in &lines[1..] {
            assert_eq!(row.chars().nth(end - 1), Some('0'), "{t}");
            assert_eq!(row.chars().nth(end), Some(' '), "{t}");
        }
    }
}
