//! Mocap files → per-joint look-up map builders, in parallel over files (paper §4.1).
//!
//! Each file is streamed by the core crate's [`MotionSamples`]: each frame's rotation of every
//! limited joint is decomposed in that joint's frame (intrinsic composition) and added to the
//! joint's [`LookupMapBuilder`]. Files are read in parallel with rayon. Partial builders merge
//! exactly (sums, minima and maxima), so the result is the same whatever the thread count or
//! the order in which files finish; memory is a few builders per thread, whatever the number
//! of frames. Every file must fit the first file's limited joints by the same rule that binds
//! limits to a skeleton ([`JointSpec::find`]).

use anyhow::{Context, Result, bail};
use indicatif::ProgressBar;
use joint_limits::{Decomposition, Format, Grid, JointSpec, LookupMapBuilder, MotionReader, MotionSamples, Skeleton};
use joint_limits::{SkipReason, Skipped, UnitsDoubt, motion_files, shown, shown_path};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The limited joints of `skeleton` (three-DoF, non-root, with a twist axis) in skeleton
/// order: the 14 of Table 1 for Human3.6M.
#[must_use]
pub fn limited_specs(skeleton: &Skeleton) -> Vec<JointSpec> {
    skeleton.limited_joints().into_iter().filter_map(|j| JointSpec::from_skeleton(skeleton, j)).collect()
}

/// The first of `files`, the format it reads in, and the limited joints of its skeleton: what
/// a build of a data set takes from its first file, which every other file must match
/// ([`open_matching`]).
///
/// # Errors
/// If `files` is empty, the first cannot be opened, or its skeleton has no joint to limit.
pub fn first_file(files: &[PathBuf], format: Option<Format>) -> Result<(&Path, Format, Vec<JointSpec>)> {
    let Some(first) = files.first() else { bail!("no mocap files to read") };
    let reader = MotionReader::open(first, format)?;
    let specs = limited_specs(reader.skeleton());
    if specs.is_empty() {
        bail!("{}: its skeleton has no three-DoF joint with a child to learn limits for", shown_path(first));
    }
    Ok((first, reader.format(), specs))
}

/// The mocap files of `data` (a file, or a directory searched recursively), sorted, each once;
/// what the search passed over is printed on stderr ([`skipped_warnings`]).
///
/// # Errors
/// If `data` does not exist, cannot be listed, or holds no mocap file.
pub fn find_files(data: &Path) -> Result<Vec<PathBuf>> {
    if !data.exists() {
        bail!("{}: no such file or directory; expected mocap data (a directory or a file)", shown_path(data));
    }
    let found = motion_files(data)?;
    for line in skipped_warnings(&found.skipped) {
        crate::note!("{line}");
    }
    let files = found.files;
    if files.is_empty() {
        bail!(
            "{}: no mocap files found (expected .txt, .csv, .bvh or .amc files, each optionally .gz, searched recursively)",
            shown_path(data)
        );
    }
    Ok(files)
}

/// One warning line per kind of path the search of a data folder passed over (a path reaching
/// a file or folder already taken, a named pipe, a socket, a device): how many, and the first.
#[must_use]
pub fn skipped_warnings(skipped: &[Skipped]) -> Vec<String> {
    let mut kinds: Vec<(&SkipReason, &Skipped, usize)> = Vec::new();
    for s in skipped {
        let same = |r: &SkipReason| match (r, &s.reason) {
            (SkipReason::Duplicate(_), SkipReason::Duplicate(_)) => true,
            (SkipReason::NotRegular(a), SkipReason::NotRegular(b)) => a == b,
            _ => false,
        };
        match kinds.iter_mut().find(|(r, _, _)| same(r)) {
            Some(k) => k.2 += 1,
            None => kinds.push((&s.reason, s, 1)),
        }
    }
    kinds
        .into_iter()
        .map(|(reason, first, n)| {
            let paths = joint_limits::counted(n, "path");
            match reason {
                SkipReason::Duplicate(taken) => format!(
                    "warning: skipped {paths} reaching a file or folder already read (a symbolic link or a link loop), each read once; the first: {} (the same as {})",
                    shown_path(&first.path),
                    shown_path(taken)
                ),
                SkipReason::NotRegular(kind) => format!(
                    "warning: skipped {paths} named like mocap but {kind}, not a regular file, so not opened; the first: {}",
                    shown_path(&first.path)
                ),
            }
        })
        .collect()
}

/// The shared data folder a command reads without its data option: `JOINT_LIMITS_DATA`, else
/// `../shared/data` from the current folder (beside a clone of this repository).
#[must_use]
pub fn shared_data_dir() -> PathBuf {
    std::env::var_os("JOINT_LIMITS_DATA").map_or_else(|| PathBuf::from("../shared/data"), PathBuf::from)
}

/// The name of the data set read in `format`, for provenance.
#[must_use]
pub fn dataset_name(format: Format) -> &'static str {
    match format {
        Format::H36mExpmap => "Human3.6M exp maps",
        Format::CmuExpmap => "CMU exp maps",
        Format::Bvh => "BVH motion capture",
        Format::AsfAmc => "ASF/AMC motion capture",
    }
}

/// The subjects of a set of files: the sorted, distinct names of the folders that hold them
/// (`S1`, `S5`, … for Human3.6M), as [`subject_of`] names them.
#[must_use]
pub fn subjects(files: &[PathBuf]) -> Vec<String> {
    let mut names: Vec<String> = files.iter().filter_map(|f| subject_of(f)).collect();
    names.sort();
    names.dedup();
    names
}

/// The subject of `file`: the name of the folder that holds it, as written (a linked folder
/// keeps its own name), or resolved where the path names none (`take.bvh` in the current
/// folder, `./take.bvh`, `../take.bvh`). `None` for a file at the file system's root.
#[must_use]
pub fn subject_of(file: &Path) -> Option<String> {
    let parent = file.parent()?;
    let name = match parent.file_name() {
        Some(name) => name.to_owned(),
        None => {
            crate::absolute(if parent.as_os_str().is_empty() { Path::new(".") } else { parent }).file_name()?.to_owned()
        }
    };
    Some(name.to_string_lossy().into_owned())
}

/// Parses one name of a `--subjects` list: a folder's name, so not empty.
///
/// # Errors
/// If `s` is empty (as in `S1,,S5`).
pub fn subject_name(s: &str) -> Result<String, String> {
    if s.is_empty() {
        Err("a subject's name is empty; expected folder names such as S1,S5".to_owned())
    } else {
        Ok(s.to_owned())
    }
}

/// The files of `subjects` among `files` (those directly in a folder of one of these names),
/// found under `data`, which errors name.
///
/// # Errors
/// If a subject is named twice or holds no file of `files`: the message lists the subjects
/// `files` has.
pub fn select_subjects(data: &Path, files: Vec<PathBuf>, subjects: &[String]) -> Result<Vec<PathBuf>> {
    if let Some((_, twice)) = subjects.iter().enumerate().find(|&(i, s)| subjects[..i].contains(s)) {
        bail!("the subject {} is named twice; name each once", shown(twice));
    }
    let present = self::subjects(&files);
    let missing: Vec<String> = subjects.iter().filter(|s| !present.contains(s)).map(|s| shown(s).to_string()).collect();
    if !missing.is_empty() {
        bail!(
            "{}: no files of the subject(s) {}; its subjects are {}",
            shown_path(data),
            missing.join(", "),
            present.iter().map(|s| shown(s).to_string()).collect::<Vec<_>>().join(", ")
        );
    }
    Ok(files.into_iter().filter(|f| subject_of(f).is_none_or(|s| subjects.contains(&s))).collect())
}

/// Per-joint builders over a data set and what was read.
#[derive(Clone, Debug)]
pub struct MapBuild {
    /// The format of the first file.
    pub format: Format,
    /// The limited joints, one per builder.
    pub specs: Vec<JointSpec>,
    /// One builder per joint of [`Self::specs`].
    pub builders: Vec<LookupMapBuilder>,
    /// Frames read.
    pub frames: u64,
    /// Files read.
    pub files: usize,
    /// Bytes of the files on disk (compressed size for `.gz`).
    pub bytes: u64,
    /// The files whose rotations look as if written in another unit ([`UnitsDoubts::note`]),
    /// for the command to say.
    pub units_note: Option<String>,
}

/// The files whose rotations look as if written in another unit than their format's
/// ([`UnitsDoubt`]), gathered from the threads that read them and said once, in file order.
#[derive(Debug, Default)]
pub struct UnitsDoubts(Mutex<Vec<(PathBuf, UnitsDoubt)>>);

impl UnitsDoubts {
    /// Records `path`'s doubt, if any.
    pub fn add(&self, path: &Path, doubt: Option<UnitsDoubt>) {
        if let Some(doubt) = doubt {
            self.0.lock().unwrap_or_else(std::sync::PoisonError::into_inner).push((path.to_owned(), doubt));
        }
    }

    /// The note for `files` (the files read, in their order): the first file in doubt and how
    /// many are; `None` if none is.
    #[must_use]
    pub fn note(self, files: &[PathBuf]) -> Option<String> {
        let mut doubts = self.0.into_inner().unwrap_or_else(std::sync::PoisonError::into_inner);
        doubts.sort_by_cached_key(|(path, _)| files.iter().position(|f| f == path));
        let (path, doubt) = doubts.first()?;
        let others = match doubts.len() {
            1 => String::new(),
            n => format!(" ({n} of {} files are so; the first is named)", files.len()),
        };
        Some(format!("note: {}: {doubt}{others}", shown_path(path)))
    }

    /// Writes [`Self::note`] on stderr, `progress` hidden meanwhile.
    pub fn say(self, files: &[PathBuf], progress: &ProgressBar) {
        if let Some(note) = self.note(files) {
            progress.suspend(|| crate::note!("{note}"));
        }
    }
}

/// Adds every frame of `samples` to `builders` (one per joint of its decomposition, same
/// order) and returns the number of frames.
///
/// # Errors
/// The reader's error, which names the file and the line.
pub fn add_frames(samples: &mut MotionSamples<'_>, builders: &mut [LookupMapBuilder]) -> Result<u64> {
    while let Some(frame) = samples.next_frame()? {
        for (st, builder) in frame.iter().zip(builders.iter_mut()) {
            // Readers give finite rotations; a degenerate one would be skipped, not binned.
            if let Some(st) = st {
                builder.add(*st);
            }
        }
    }
    Ok(samples.frames_read())
}

/// Opens `path` and pairs its skeleton with the limited joints `specs` of the first file.
///
/// # Errors
/// If the file cannot be opened, or its skeleton lacks one of `specs` or holds it
/// differently (the message names the joint and the first file).
pub fn open_matching(
    path: &Path,
    format: Option<Format>,
    first: &Path,
    specs: &[JointSpec],
) -> Result<(MotionReader, Decomposition)> {
    let reader = MotionReader::open(path, format)?;
    let decomposition = Decomposition::of_specs(reader.skeleton(), specs).map_err(|m| {
        anyhow::anyhow!(
            "{}: its skeleton differs from that of {} ({m}); read one data set at a time",
            shown_path(path),
            shown_path(first)
        )
    })?;
    Ok((reader, decomposition))
}

/// Accumulated builders of some files, and the first failure among them.
struct Partial {
    builders: Vec<LookupMapBuilder>,
    frames: u64,
    error: Option<(usize, anyhow::Error)>,
}

impl Partial {
    fn new(grid: Grid, joints: usize) -> Self {
        Self { builders: vec![LookupMapBuilder::new(grid); joints], frames: 0, error: None }
    }

    fn fail(&mut self, index: usize, e: anyhow::Error) {
        if self.error.as_ref().is_none_or(|(i, _)| index < *i) {
            self.error = Some((index, e));
        }
    }

    fn merge(mut self, other: Self) -> Self {
        for (a, b) in self.builders.iter_mut().zip(&other.builders) {
            a.merge(b);
        }
        self.frames += other.frames;
        if let Some((i, e)) = other.error {
            self.fail(i, e);
        }
        self
    }
}

/// Reads `files` in parallel into one look-up map builder per limited joint of their
/// skeleton, on the current rayon pool. `format` forces the format of every file (else each
/// is detected); every file must hold the first file's limited joints. `progress` advances
/// by each file's size on disk as it completes.
///
/// The result does not depend on the thread count. On failure, the error is that of the
/// first failing file in the order of `files`.
///
/// # Errors
/// If `files` is empty or holds no frame, a file cannot be read (naming the file and the
/// line), or its skeleton differs from the first file's.
pub fn build_maps(files: &[PathBuf], format: Option<Format>, grid: Grid, progress: &ProgressBar) -> Result<MapBuild> {
    let (first, first_format, specs) = first_file(files, format)?;
    let sizes: Vec<u64> = files
        .iter()
        .map(|f| std::fs::metadata(f).map(|m| m.len()).with_context(|| format!("{}: cannot read", shown_path(f))))
        .collect::<Result<_>>()?;
    // Files after a known failure are skipped; files before it still run, so the error
    // reported is always that of the first failing file.
    let failed = AtomicUsize::new(usize::MAX);
    let doubts = UnitsDoubts::default();
    let total = files
        .par_iter()
        .zip(&sizes)
        .enumerate()
        .fold(
            || Partial::new(grid, specs.len()),
            |mut acc, (i, (path, &size))| {
                if i < failed.load(Ordering::Relaxed) {
                    let result = open_matching(path, format, first, &specs).and_then(|(reader, decomposition)| {
                        let mut samples = MotionSamples::new(reader, &decomposition);
                        let frames = add_frames(&mut samples, &mut acc.builders)?;
                        doubts.add(path, samples.units_doubt());
                        Ok(frames)
                    });
                    match result {
                        Ok(frames) => acc.frames += frames,
                        Err(e) => {
                            failed.fetch_min(i, Ordering::Relaxed);
                            acc.fail(i, e);
                        }
                    }
                }
                progress.inc(size);
                acc
            },
        )
        .reduce_with(Partial::merge)
        .expect("at least one file");
    if let Some((_, e)) = total.error {
        return Err(e);
    }
    if total.frames == 0 {
        bail!(
            "{}: no frames in {} file(s); limits need at least one frame of motion",
            files.first().map_or_else(String::new, |f| shown_path(f).to_string()),
            files.len()
        );
    }
    Ok(MapBuild {
        format: first_format,
        specs,
        builders: total.builders,
        frames: total.frames,
        files: files.len(),
        bytes: sizes.iter().sum(),
        units_note: doubts.note(files),
    })
}
#[cfg(test)]
mod tests {
    use super::*;
    use std::fmt::Write as _;

    #[test]
    fn the_units_note_names_the_first_file_in_doubt_and_counts_them() {
        let files: Vec<PathBuf> = ["a.bvh", "b.bvh", "c.bvh"].iter().map(PathBuf::from).collect();
        let radians = |widest| UnitsDoubt::of_bvh(widest);
        assert_eq!(UnitsDoubts::default().note(&files), None);
        let doubts = UnitsDoubts::default();
        // Recorded out of order, as threads finish.
        doubts.add(&files[2], radians(1.5));
        doubts.add(&files[0], None);
        doubts.add(&files[1], radians(3.0));
        let note = doubts.note(&files).unwrap();
        assert!(
            note.starts_with(
                "note: b.bvh: every rotation in it lies within ±3.00 (read as degrees: 3.00°), as if written in radians"
            ),
            "{note}"
        );
        assert!(note.ends_with(" (2 of 3 files are so; the first is named)"), "{note}");
        let one = UnitsDoubts::default();
        one.add(&files[2], radians(1.5));
        assert!(one.note(&files).unwrap().ends_with("multiply them by 180/π"));
    }

    #[test]
    fn a_file_s_subject_is_the_folder_that_holds_it_however_the_path_is_written() {
        let here = std::env::current_dir().unwrap();
        let folder = here.file_name().unwrap().to_string_lossy().into_owned();
        for path in ["take.bvh", "./take.bvh"] {
            assert_eq!(subject_of(Path::new(path)).as_deref(), Some(folder.as_str()), "{path}");
        }
        assert_eq!(subject_of(Path::new("../S9/take.bvh")).as_deref(), Some("S9"));
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir(dir.path().join("S1")).unwrap();
        let name = std::fs::canonicalize(dir.path()).unwrap().file_name().unwrap().to_string_lossy().into_owned();
        assert_eq!(subject_of(&dir.path().join("S1/../take.bvh")), Some(name));
        assert_eq!(subject_of(Path::new("/take.bvh")), None);
        let mut want = [folder, "S1".to_owned()];
        want.sort();
        assert_eq!(subjects(&[PathBuf::from("take.bvh"), PathBuf::from("S1/a.bvh")]), want);
    }

    #[test]
    fn an_empty_subject_name_is_refused_at_parse_time() {
        assert_eq!(subject_name("S1"), Ok("S1".to_owned()));
        assert_eq!(subject_name(""), Err("a subject's name is empty; expected folder names such as S1,S5".to_owned()));
        #[derive(clap::Parser)]
        struct Cli {
            #[arg(long, value_delimiter = ',', value_parser = subject_name)]
            subjects: Vec<String>,
        }
        let e = <Cli as clap::Parser>::try_parse_from(["x", "--subjects", "S1,,S5"]).err().unwrap().to_string();
        assert!(e.contains("invalid value '' for '--subjects <SUBJECTS>': a subject's name is empty"), "{e}");
    }

    /// Exp-map text of `frames` frames whose joints swing and twist with the frame number.
    fn h36m_text(frames: usize, phase: f32) -> String {
        let mut s = String::new();
        for f in 0..frames {
            let t = f as f32 * 0.05 + phase;
            let values: Vec<String> = (0..99)
                .map(|c| {
                    if c < 6 {
                        "0.0000000".into()
                    } else {
                        format!("{:.7}", 0.6 * (t * (1.0 + c as f32 * 0.013)).sin())
                    }
                })
                .collect();
            writeln!(s, "{}", values.join(",")).unwrap();
        }
        s
    }

    #[test]
    fn parallel_build_equals_serial_and_is_thread_independent() {
        let dir = tempfile::tempdir().unwrap();
        let mut files = Vec::new();
        for (k, subject) in ["S1", "S5", "S5"].iter().enumerate() {
            let path = dir.path().join(subject).join(format!("walk_{k}.txt"));
            std::fs::create_dir_all(path.parent().unwrap()).unwrap();
            std::fs::write(&path, h36m_text(400 + 100 * k, k as f32)).unwrap();
            files.push(path);
        }
        let grid = Grid::new(2.0).unwrap();
        let run = |threads| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| build_maps(&files, None, grid, &ProgressBar::hidden())).unwrap()
        };
        let (one, two) = (run(1), run(2));
        assert_eq!(one.frames, 400 + 500 + 600);
        assert_eq!(one.specs.len(), 14);
        assert_eq!(one.builders, two.builders);
        // Serial: one reader after another into one set of builders.
        let mut serial = vec![LookupMapBuilder::new(grid); 14];
        for f in &files {
            let (reader, d) = open_matching(f, None, &files[0], &one.specs).unwrap();
            add_frames(&mut MotionSamples::new(reader, &d), &mut serial).unwrap();
        }
        assert_eq!(serial, one.builders);
        assert!(one.builders.iter().all(|b| b.samples() == 1500 && b.build().occupied_bins() > 10));
        assert_eq!(subjects(&files), ["S1", "S5"]);

        assert_eq!(dataset_name(one.format), "Human3.6M exp maps");
    }

    #[test]
    fn first_failing_file_is_reported() {
        let dir = tempfile::tempdir().unwrap();
        let good = h36m_text(50, 0.0);
        let mut files = Vec::new();
        for k in 0..6 {
            let path = dir.path().join(format!("f{k}.txt"));
            let text = if k == 2 || k == 4 { good.replacen("0.0000000", "x", 1) } else { good.clone() };
            std::fs::write(&path, text).unwrap();
            files.push(path);
        }
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let e = pool.install(|| build_maps(&files, None, Grid::PAPER, &ProgressBar::hidden())).unwrap_err();
            assert!(format!("{e:#}").contains("f2.txt:1: column 1: 'x' is not a number"), "{e:#}");
        }
    }

    #[cfg(unix)]
    #[test]
    fn links_and_named_pipes_passed_over_are_one_warning_per_kind() {
        let dir = tempfile::tempdir().unwrap();
        let s1 = dir.path().join("S1");
        std::fs::create_dir(&s1).unwrap();
        std::fs::write(s1.join("walk.txt"), h36m_text(5, 0.0)).unwrap();
        std::os::unix::fs::symlink(s1.join("walk.txt"), s1.join("walk_again.txt")).unwrap();
        std::os::unix::fs::symlink("..", s1.join("up")).unwrap();
        for pipe in ["a.txt", "b.txt"] {
            assert!(std::process::Command::new("mkfifo").arg(s1.join(pipe)).status().unwrap().success());
        }
        let found = motion_files(dir.path()).unwrap();
        assert_eq!(found.files, [s1.join("walk.txt")]);
        let lines = skipped_warnings(&found.skipped);
        assert_eq!(lines.len(), 2, "{lines:#?}");
        assert!(lines[0].starts_with("warning: skipped 2 paths named like mocap but a named pipe (FIFO), not a regular file, so not opened; the first: "), "{}", lines[0]);
        assert!(lines[0].ends_with("S1/a.txt"), "{}", lines[0]);
        assert!(lines[1].starts_with("warning: skipped 2 paths reaching a file or folder already read (a symbolic link or a link loop), each read once; the first: "), "{}", lines[1]);
        assert!(lines[1].contains("S1/up (the same as "), "{}", lines[1]);
        assert!(skipped_warnings(&[]).is_empty());
    }

    #[test]
    fn mixed_skeletons_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a.txt");
        std::fs::write(&a, h36m_text(5, 0.0)).unwrap();
        let b = dir.path().join("b.txt");
        std::fs::write(&b, vec!["0.1"; 117].join(",") + "\n").unwrap();
        let e = build_maps(&[a, b], None, Grid::PAPER, &ProgressBar::hidden()).unwrap_err();
        assert!(format!("{e:#}").contains("b.txt: its skeleton differs"), "{e:#}");
        // No frames at all is an error, not 14 empty maps.
        let blank = dir.path().join("blank.txt");
        std::fs::write(&blank, "\n\n").unwrap();
        let e = build_maps(&[blank], Some(Format::H36mExpmap), Grid::PAPER, &ProgressBar::hidden()).unwrap_err();
        assert!(format!("{e:#}").contains("no frames"), "{e:#}");
        assert!(find_files(&dir.path().join("nothing")).is_err());
        let empty = tempfile::tempdir().unwrap();
        assert!(format!("{:#}", find_files(empty.path()).unwrap_err()).contains("no mocap files"));
    }
}
