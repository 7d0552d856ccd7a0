//! Whole-set writes: a folder of files replaced entirely or not at all ([`SetWriter`]).

use crate::echo::{shown, shown_path};
use crate::manifest::{ManifestEntry, ManifestError, SetManifest, SetProblem, check_name, is_model_name};
use crate::{MANIFEST_FILE, MODEL_EXTENSION};
use std::fmt;
use std::fs::{self, File};
use std::io::{self, Read as _, Write as _};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, PoisonError, RwLock};

/// Why a set could not be written. The target is then as it was.
#[derive(Debug)]
pub enum SetWriteError {
    /// A file operation failed.
    Io {
        /// The file or folder.
        path: PathBuf,
        /// What was being done, e.g. "cannot write".
        action: &'static str,
        /// The operating system's error.
        error: io::Error,
    },
    /// The target exists and is not a folder.
    NotAFolder(PathBuf),
    /// Another writer (this process or another) is writing the same target.
    Busy {
        /// The target.
        target: PathBuf,
        /// The lock file it holds.
        lock: PathBuf,
        /// What the lock file says of its holder (`pid 4242 run …`), if anything: at most 120
        /// characters of its first line, bytes that are not UTF-8 replaced.
        holder: String,
    },
    /// The target holds something that is not part of a set, which replacing the folder
    /// whole would lose.
    Foreign {
        /// The target.
        target: PathBuf,
        /// The first such entry.
        entry: PathBuf,
        /// Why it is not part of the set.
        why: String,
    },
    /// The target's own manifest does not match its model files, so its files cannot be kept
    /// ([`SetWriter::carry_existing`]).
    Mismatch {
        /// The target.
        target: PathBuf,
        /// The run its manifest names.
        run: String,
        /// How its files differ.
        problems: Vec<SetProblem>,
    },
    /// The target's manifest cannot be read, so its files cannot be kept.
    Manifest(ManifestError),
    /// A file name that is not a plain relative path inside the set.
    BadName {
        /// The name given.
        name: String,
        /// What is wrong with it.
        why: &'static str,
    },
    /// Nothing was written: an empty set would replace the previous one with nothing.
    Empty(PathBuf),
    /// [`abandon_pending_sets`] was called: the program is stopping.
    Interrupted(PathBuf),
}

impl fmt::Display for SetWriteError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Io { path, action, error } => write!(f, "{}: {action}: {error}", shown_path(path)),
            Self::NotAFolder(p) => {
                write!(f, "{}: not a folder; expected a folder to write a set of files into", shown_path(p))
            }
            Self::Busy { target, lock, holder } => {
                write!(f, "{}: another run is writing this folder (it holds {}", shown_path(target), shown_path(lock))?;
                if !holder.is_empty() {
                    write!(f, ": {}", shown(holder))?;
                }
                f.write_str("); wait for it to finish, or write elsewhere")
            }
            Self::Foreign { target, entry, why } => write!(
                f,
                "{}: {why}; {} is replaced whole by the new set of limits, so it may only hold a set written by `train` (model files .jlim and pictures .png): move that away or write elsewhere",
                shown_path(entry),
                shown_path(target),
            ),
            Self::Mismatch { target, run, problems } => {
                write!(f, "{}: {}", shown_path(target), mismatch_text(run, problems))?;
                f.write_str("; its files cannot be kept in the new set: rebuild it, or pass another folder")
            }
            Self::Manifest(e) => write!(f, "{e}"),
            Self::BadName { name, why } => {
                write!(f, "{}: not a file name inside a set: {why}", crate::echo::echo(name.as_bytes()))
            }
            Self::Empty(target) => {
                write!(
                    f,
                    "{}: no files to write; the previous set is kept rather than replaced by nothing",
                    shown_path(target)
                )
            }
            Self::Interrupted(target) => write!(f, "{}: interrupted; the folder is left as it was", shown_path(target)),
        }
    }
}

/// Every message already holds the text of the error it wraps, so none is given as the
/// source: a caller printing the chain (`{:#}` in `anyhow`) shows each cause once.
impl std::error::Error for SetWriteError {}

/// The text of a set whose model files do not match its manifest, naming the files (the
/// first ten; then how many more).
pub(crate) fn mismatch_text(run: &str, problems: &[SetProblem]) -> String {
    const SHOWN: usize = 10;
    let mut listed: Vec<String> = problems.iter().take(SHOWN).map(ToString::to_string).collect();
    if problems.len() > SHOWN {
        listed.push(format!("and {} more", problems.len() - SHOWN));
    }
    format!(
        "the files do not match the set's manifest ({MANIFEST_FILE}, run {}), so they come from different runs or were changed: {}",
        crate::echo::echo(run.as_bytes()),
        listed.join("; ")
    )
}

/// A set written and swapped in.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct WrittenSet {
    /// The folder that now holds the set.
    pub dir: PathBuf,
    /// Its manifest, as written into it.
    pub manifest: SetManifest,
    /// The previous set, moved aside beside the folder, when it could not be removed (files
    /// the process may not delete); the next writer of the folder tries again.
    pub leftover: Option<PathBuf>,
}

/// The sets being written by this process, and the distinct targets it has written, for
/// [`abandon_pending_sets`].
struct Registry {
    abandoned: bool,
    pending: Vec<Pending>,
    written: Vec<PathBuf>,
}

struct Pending {
    id: u64,
    target: PathBuf,
    tmp: PathBuf,
    lock: PathBuf,
}

/// Writes into temporary folders hold it shared; creating, committing, dropping and
/// abandoning hold it exclusively, so an abandon never races a file being created.
static REGISTRY: RwLock<Registry> =
    RwLock::new(Registry { abandoned: false, pending: Vec::new(), written: Vec::new() });

fn registry_read() -> std::sync::RwLockReadGuard<'static, Registry> {
    REGISTRY.read().unwrap_or_else(PoisonError::into_inner)
}

fn registry_write() -> std::sync::RwLockWriteGuard<'static, Registry> {
    REGISTRY.write().unwrap_or_else(PoisonError::into_inner)
}

/// What [`abandon_pending_sets`] did, for the message a stopping program prints.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct AbandonedSets {
    /// The targets being written, each left as it was.
    pub left: Vec<PathBuf>,
    /// The other targets this process had written (committed) in full, each once, in the order
    /// first written.
    pub written: Vec<PathBuf>,
}

/// Removes the temporary folder of every set this process is writing and refuses further
/// writes ([`SetWriteError::Interrupted`]); returns those targets, each left as it was, and the
/// ones already written. Meant for a program's interrupt handler, just before it exits: a file
/// being written when it is called is finished first, none is started after, and a commit
/// under way either completes (its target is then among the written, its lock released) or
/// has not begun.
pub fn abandon_pending_sets() -> AbandonedSets {
    let mut registry = registry_write();
    registry.abandoned = true;
    let pending = std::mem::take(&mut registry.pending);
    for p in &pending {
        // Best effort: the process is stopping, and what cannot be removed now the next
        // writer of the target removes.
        let _ = fs::remove_dir_all(&p.tmp);
        let _ = fs::remove_file(&p.lock);
    }
    let left: Vec<PathBuf> = pending.into_iter().map(|p| p.target).collect();
    // A target written and then being written again is reported as left as it was.
    let written = registry.written.iter().filter(|t| !left.contains(t)).cloned().collect();
    AbandonedSets { left, written }
}

/// The most characters of a busy lock file's first line that [`SetWriteError::Busy`] keeps.
const HOLDER_CHARS: usize = 120;

/// The exclusive lock on `.<name>.lock` beside a target.
struct Lock {
    path: PathBuf,
    file: File,
}

impl Lock {
    /// Takes the lock at `path`, or says who holds it.
    fn take(path: &Path, target: &Path, run: &str) -> Result<Self, SetWriteError> {
        let io = |action, error| SetWriteError::Io { path: path.to_owned(), action, error };
        // A holder removes the file when it is done: a lock taken on a file that is no longer
        // at `path` is someone else's past lock, so take it again.
        for _ in 0..8 {
            let mut file = fs::OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(path)
                .map_err(|e| io("cannot create the lock file", e))?;
            match file.try_lock() {
                Ok(()) => {}
                Err(fs::TryLockError::WouldBlock) => {
                    // Only the head is read, since a lock file can hold anything, of any size; 4 bytes a
                    // character (UTF-8's most) always hold the characters kept.
                    let mut head = Vec::new();
                    let _ = (&file).take(4 * HOLDER_CHARS as u64).read_to_end(&mut head);
                    let holder = String::from_utf8_lossy(&head)
                        .lines()
                        .next()
                        .unwrap_or("")
                        .chars()
                        .take(HOLDER_CHARS)
                        .collect();
                    return Err(SetWriteError::Busy { target: target.to_owned(), lock: path.to_owned(), holder });
                }
                Err(fs::TryLockError::Error(e)) => return Err(io("cannot lock", e)),
            }
            if !same_file(&file, path) {
                continue;
            }
            file.set_len(0).map_err(|e| io("cannot write", e))?;
            writeln!(file, "pid {} run {run}", std::process::id()).map_err(|e| io("cannot write", e))?;
            return Ok(Self { path: path.to_owned(), file });
        }
        Err(io("cannot lock", io::Error::other("the lock file kept being replaced")))
    }

    /// Removes the lock file while still holding it, then lets it go.
    fn release(self) {
        let _ = fs::remove_file(&self.path);
        drop(self.file);
    }
}

#[cfg(unix)]
fn same_file(file: &File, path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (file.metadata(), fs::metadata(path)) {
        (Ok(a), Ok(b)) => (a.dev(), a.ino()) == (b.dev(), b.ino()),
        _ => false,
    }
}

#[cfg(not(unix))]
fn same_file(_: &File, path: &Path) -> bool {
    path.exists()
}

/// A run id: seconds and nanoseconds of the clock, the process id and a counter, joined by
/// `-`. Digits and dashes only, so a temporary folder's name tells its target apart from a
/// target whose own name holds dots.
fn run_id() -> String {
    static NEXT: AtomicU64 = AtomicU64::new(0);
    let now = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap_or_default();
    let n = NEXT.fetch_add(1, Ordering::Relaxed);
    format!("{}-{:09}-{}-{n}", now.as_secs(), now.subsec_nanos(), std::process::id())
}

fn is_run_id(s: &str) -> bool {
    let parts: Vec<&str> = s.split('-').collect();
    parts.len() == 4 && parts.iter().all(|p| !p.is_empty() && p.bytes().all(|b| b.is_ascii_digit()))
}

/// Whether a file name is a temporary file of [`write_atomic`](crate::write_atomic).
fn is_stale_temporary(name: &str) -> bool {
    name.starts_with('.') && name.ends_with(".tmp")
}

/// Writes one set of files into a temporary folder and swaps it in for the target's previous
/// set, so that the target is replaced entirely or not at all. Files may be written from
/// several threads at once.
///
/// The writer writes every file of a new set into a fresh folder beside the target,
/// `.<name>.<run>.tmp`, each file synced as it is written. [`SetWriter::commit`] then writes
/// the [`SetManifest`] ([`MANIFEST_FILE`]) last, syncs the folder, and swaps it in for the
/// previous set: on Linux in one atomic exchange of the two folders (`renameat2` with
/// `RENAME_EXCHANGE`), elsewhere (or on a file system without it) by moving the previous set
/// aside to `.<name>.<run>.old` and the new one into place. The previous set is then removed.
/// A reader of the target sees the old set or the new one, never a mix.
///
/// What is left when a run stops early:
/// - an error part-way (a full disk, a write refused), or a writer dropped without
///   [`SetWriter::commit`]: the temporary folder is removed, the target untouched;
/// - an interrupt: a program that calls [`abandon_pending_sets`] from its signal handler (as
///   `train` does for Ctrl-C) removes every temporary folder before it exits;
/// - a kill (SIGKILL, a power cut): the temporary folder stays beside the target, which holds
///   the old set or the new one. [`LimitSet::load`](crate::LimitSet::load) never looks at
///   it; the next writer of the same target removes it (and, should a kill have fallen between
///   the two moves of the fallback, first puts the moved-aside set back).
///
/// One writer at a time per target: a writer holds an exclusive lock on `.<name>.lock` beside
/// the target from [`SetWriter::create`] until it commits or is dropped, then removes it, so a
/// second run writing the same folder is refused at once ([`SetWriteError::Busy`]) and stale
/// temporary folders can be told from those of a live run.
///
/// The target is replaced whole, so a writer refuses to replace a folder holding anything it
/// did not write ([`SetWriteError::Foreign`]): a folder may be replaced if it is empty, if it is
/// a set whose every file its manifest lists, or, without a manifest, if it holds only model
/// files (`.jlim`) and pictures (`.png`), in it or in subfolders. Temporary files of an interrupted [`write_atomic`](crate::write_atomic)
/// (`.<file>.<pid>.<n>.tmp`) count as part of the set and go with it.
#[derive(Debug)]
pub struct SetWriter {
    target: PathBuf,
    tmp: PathBuf,
    run: String,
    id: u64,
    lock: Option<LockSlot>,
    entries: Mutex<Vec<ManifestEntry>>,
    folders: Mutex<Vec<PathBuf>>,
    done: bool,
}

/// The lock, kept out of `Debug`.
struct LockSlot(Lock);

impl fmt::Debug for LockSlot {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Lock({})", self.0.path.display())
    }
}

impl SetWriter {
    /// Starts a set that will replace the folder `target` (created with its parents
    /// if missing): takes the target's lock, removes temporary folders an earlier killed run
    /// left beside it, checks that the target may be replaced, and creates the temporary
    /// folder. A symbolic link as the target is followed: the folder it points to is replaced.
    ///
    /// # Errors
    /// [`SetWriteError`]: the target is not a folder, another run is writing it, it holds
    /// something that is not part of a set, a folder cannot be created, or the
    /// process is stopping.
    pub fn create(target: impl AsRef<Path>) -> Result<Self, SetWriteError> {
        let given = target.as_ref();
        let io = |path: &Path, action, error| SetWriteError::Io { path: path.to_owned(), action, error };
        let target = match fs::metadata(given) {
            Ok(m) if !m.is_dir() => return Err(SetWriteError::NotAFolder(given.to_owned())),
            Ok(_) => fs::canonicalize(given).map_err(|e| io(given, "cannot resolve the folder", e))?,
            Err(e) if e.kind() == io::ErrorKind::NotFound => {
                std::path::absolute(given).map_err(|e| io(given, "cannot resolve the folder", e))?
            }
            Err(e) => return Err(io(given, "cannot examine the folder", e)),
        };
        let (Some(parent), Some(name)) = (target.parent(), target.file_name().and_then(|n| n.to_str())) else {
            return Err(SetWriteError::BadName {
                name: given.display().to_string(),
                why: "expected a folder with a UTF-8 name, inside another folder",
            });
        };
        fs::create_dir_all(parent).map_err(|e| io(parent, "cannot create the folder", e))?;
        let run = run_id();
        let mut registry = registry_write();
        if registry.abandoned {
            return Err(SetWriteError::Interrupted(target));
        }
        let lock = Lock::take(&parent.join(format!(".{name}.lock")), &target, &run)?;
        let prepared = clean_stale(parent, name, &target).and_then(|()| check_replaceable(&target));
        if let Err(e) = prepared {
            lock.release();
            return Err(e);
        }
        let tmp = parent.join(format!(".{name}.{run}.tmp"));
        if let Err(e) = fs::create_dir(&tmp) {
            lock.release();
            return Err(io(&tmp, "cannot create the temporary folder of the new set", e));
        }
        static IDS: AtomicU64 = AtomicU64::new(0);
        let id = IDS.fetch_add(1, Ordering::Relaxed);
        registry.pending.push(Pending { id, target: target.clone(), tmp: tmp.clone(), lock: lock.path.clone() });
        Ok(Self {
            target,
            tmp,
            run,
            id,
            lock: Some(LockSlot(lock)),
            entries: Mutex::new(Vec::new()),
            folders: Mutex::new(Vec::new()),
            done: false,
        })
    }

    /// The folder the set will replace (absolute, links resolved).
    #[must_use]
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// The run id the manifest will carry.
    #[must_use]
    pub fn run(&self) -> &str {
        &self.run
    }

    /// The path `name` will have in the target once the set is committed.
    #[must_use]
    pub fn final_path(&self, name: &str) -> PathBuf {
        self.target.join(name)
    }

    /// Writes the file `name` (a relative path inside the set, `/`-separated: `Head.jlim`,
    /// `plots/Head_swing.png`) into the temporary folder and syncs it.
    ///
    /// # Errors
    /// [`SetWriteError::BadName`] for a name that is not a plain relative path, starts a part
    /// with `.`, is the manifest's or is a model file (`.jlim`) in a subfolder, which a set
    /// would not load; [`SetWriteError::Io`] if the file cannot be written (a
    /// full disk, a name written twice); [`SetWriteError::Interrupted`] once the process is
    /// stopping.
    pub fn write(&self, name: &str, bytes: &[u8]) -> Result<(), SetWriteError> {
        check_name(name).map_err(|why| SetWriteError::BadName { name: name.to_owned(), why })?;
        if name == MANIFEST_FILE {
            return Err(SetWriteError::BadName { name: name.to_owned(), why: "the manifest's name is reserved" });
        }
        // A set loads the model files at its top only: one in a subfolder would be lost.
        if name.contains('/') && Path::new(name).extension().is_some_and(|e| e == MODEL_EXTENSION) {
            return Err(SetWriteError::BadName {
                name: name.to_owned(),
                why: "a model file goes at the top of the set",
            });
        }
        let registry = registry_read();
        if registry.abandoned {
            return Err(SetWriteError::Interrupted(self.target.clone()));
        }
        let path = self.tmp.join(name);
        let fail = |action, error| SetWriteError::Io { path: self.final_path(name), action, error };
        if let Some(dir) = path.parent().filter(|d| *d != self.tmp) {
            fs::create_dir_all(dir).map_err(|e| fail("cannot create the folder in the new set", e))?;
            let mut folders = self.folders.lock().unwrap_or_else(PoisonError::into_inner);
            if !folders.iter().any(|f| f == dir) {
                folders.push(dir.to_owned());
            }
        }
        let written = File::create_new(&path).and_then(|mut f| {
            f.write_all(bytes)?;
            f.sync_all()
        });
        if let Err(e) = written {
            let _ = fs::remove_file(&path);
            return Err(fail("cannot write the file into the new set", e));
        }
        self.entries.lock().unwrap_or_else(PoisonError::into_inner).push(ManifestEntry::of(name, bytes));
        Ok(())
    }

    /// Copies the target's present files into the new set, except those named in `except`,
    /// its manifest and temporary files; returns the names copied, sorted. For a run that
    /// updates some files of a set and keeps the others.
    ///
    /// # Errors
    /// [`SetWriteError::Mismatch`] if the target has a manifest its model files do not match
    /// (they would be carried into a set that vouches for them), or
    /// [`SetWriteError::Manifest`] if that manifest cannot be read; else as [`Self::write`].
    pub fn carry_existing(&self, except: &[&str]) -> Result<Vec<String>, SetWriteError> {
        if !self.target.is_dir() {
            return Ok(Vec::new());
        }
        let mut files = Vec::new();
        collect_files(&self.target, &self.target, "", 0, &mut files)?;
        let read = |path: &Path| {
            fs::read(path).map_err(|error| SetWriteError::Io { path: path.to_owned(), action: "cannot read", error })
        };
        let manifest_path = self.target.join(MANIFEST_FILE);
        if manifest_path.exists() {
            let manifest = SetManifest::load(&manifest_path).map_err(SetWriteError::Manifest)?;
            let mut models = Vec::new();
            for (name, path) in files.iter().filter(|(n, _)| is_model_name(n)) {
                models.push(ManifestEntry::of(name, &read(path)?));
            }
            let problems = manifest.check_models(&models);
            if !problems.is_empty() {
                return Err(SetWriteError::Mismatch {
                    target: self.target.clone(),
                    run: manifest.run().to_owned(),
                    problems,
                });
            }
        }
        files.retain(|(name, _)| name != MANIFEST_FILE && !except.contains(&name.as_str()));
        let mut names = Vec::with_capacity(files.len());
        for (name, path) in files {
            self.write(&name, &read(&path)?)?;
            names.push(name);
        }
        names.sort();
        Ok(names)
    }

    /// Writes the manifest last, syncs the new set and swaps it in for the previous one,
    /// which is then removed.
    ///
    /// # Errors
    /// [`SetWriteError::Empty`] if no file was written; [`SetWriteError::Foreign`] if
    /// something foreign appeared in the target meanwhile; [`SetWriteError::Io`] if a step
    /// fails; [`SetWriteError::Interrupted`] once the process is stopping. The target then
    /// holds the previous set and the temporary folder is removed.
    pub fn commit(mut self) -> Result<WrittenSet, SetWriteError> {
        // All under the registry's lock, so that an abandon sees the set either pending or
        // written, with its lock released.
        let mut registry = registry_write();
        let written = self.swap_in(registry.abandoned);
        if written.is_ok() {
            registry.pending.retain(|p| p.id != self.id);
            // Each target once, so a process that rewrites one folder does not grow the list.
            if !registry.written.contains(&self.target) {
                registry.written.push(self.target.clone());
            }
            self.done = true;
            if let Some(lock) = self.lock.take() {
                lock.0.release();
            }
        }
        // Before `self` is dropped: its Drop takes the registry's lock again.
        drop(registry);
        written
    }

    fn swap_in(&self, abandoned: bool) -> Result<WrittenSet, SetWriteError> {
        if abandoned {
            return Err(SetWriteError::Interrupted(self.target.clone()));
        }
        let entries = self.entries.lock().unwrap_or_else(PoisonError::into_inner).clone();
        if entries.is_empty() {
            return Err(SetWriteError::Empty(self.target.clone()));
        }
        let io = |path: &Path, action, error| SetWriteError::Io { path: path.to_owned(), action, error };
        let manifest = SetManifest::new(&self.run, entries);
        let manifest_path = self.tmp.join(MANIFEST_FILE);
        File::create_new(&manifest_path)
            .and_then(|mut f| {
                f.write_all(&manifest.to_bytes())?;
                f.sync_all()
            })
            .map_err(|e| io(&self.final_path(MANIFEST_FILE), "cannot write the manifest into the new set", e))?;
        let mut folders = self.folders.lock().unwrap_or_else(PoisonError::into_inner).clone();
        // Deepest first, then the set's own folder: each folder's entries are durable before
        // the folder that names it.
        folders.sort_by_key(|f| std::cmp::Reverse(f.components().count()));
        for dir in folders.iter().chain([&self.tmp]) {
            sync_dir(dir).map_err(|e| io(dir, "cannot sync the new set's folder", e))?;
        }
        check_replaceable(&self.target)?;
        let parent = self.target.parent().expect("a target has a parent (checked at create)");
        let old = if self.target.exists() {
            #[cfg(test)]
            let exchanged = if tests::NO_EXCHANGE.load(Ordering::Relaxed) {
                Err(io::Error::from(io::ErrorKind::Unsupported))
            } else {
                exchange(&self.tmp, &self.target)
            };
            #[cfg(not(test))]
            let exchanged = exchange(&self.tmp, &self.target);
            match exchanged {
                // The previous set is now at the temporary name.
                Ok(()) => self.tmp.clone(),
                Err(_) => {
                    let old = self.tmp.with_extension("old");
                    fs::rename(&self.target, &old)
                        .map_err(|e| io(&self.target, "cannot move the previous set aside", e))?;
                    if let Err(e) = fs::rename(&self.tmp, &self.target) {
                        let _ = fs::rename(&old, &self.target);
                        return Err(io(&self.target, "cannot move the new set into place", e));
                    }
                    old
                }
            }
        } else {
            fs::rename(&self.tmp, &self.target)
                .map_err(|e| io(&self.target, "cannot move the new set into place", e))?;
            PathBuf::new()
        };
        // The swap is done; syncing the parent makes it durable, and a failure there (or in
        // removing the previous set, which the next writer would remove) does not undo it.
        let _ = sync_dir(parent);
        #[cfg(test)]
        let remove = |old: &Path| !tests::NO_REMOVE.get() && fs::remove_dir_all(old).is_ok();
        #[cfg(not(test))]
        let remove = |old: &Path| fs::remove_dir_all(old).is_ok();
        let leftover = (!old.as_os_str().is_empty() && !remove(&old)).then_some(old);
        Ok(WrittenSet { dir: self.target.clone(), manifest, leftover })
    }
}

impl Drop for SetWriter {
    fn drop(&mut self) {
        if self.done {
            return;
        }
        {
            let mut registry = registry_write();
            // Gone from the registry: abandoned, and cleaned up by the abandon.
            let Some(at) = registry.pending.iter().position(|p| p.id == self.id) else { return };
            registry.pending.remove(at);
            let _ = fs::remove_dir_all(&self.tmp);
        }
        if let Some(lock) = self.lock.take() {
            lock.0.release();
        }
    }
}

/// Writes `files`, `(name, bytes)`, as the whole set of limits in `dir`, replacing the set it
/// held ([`SetWriter`]).
///
/// # Errors
/// As [`SetWriter::create`], [`SetWriter::write`] and [`SetWriter::commit`]; `dir` is then as
/// it was.
pub fn write_set<'a>(
    dir: impl AsRef<Path>,
    files: impl IntoIterator<Item = (&'a str, &'a [u8])>,
) -> Result<WrittenSet, SetWriteError> {
    let writer = SetWriter::create(dir)?;
    for (name, bytes) in files {
        writer.write(name, bytes)?;
    }
    writer.commit()
}

fn sync_dir(dir: &Path) -> io::Result<()> {
    #[cfg(unix)]
    {
        File::open(dir)?.sync_all()
    }
    #[cfg(not(unix))]
    {
        let _ = dir;
        Ok(())
    }
}

/// Exchanges two folders atomically.
#[cfg(target_os = "linux")]
fn exchange(a: &Path, b: &Path) -> io::Result<()> {
    use std::ffi::CString;
    use std::os::unix::ffi::OsStrExt;
    let a = CString::new(a.as_os_str().as_bytes())?;
    let b = CString::new(b.as_os_str().as_bytes())?;
    // SAFETY: both arguments are NUL-terminated paths that outlive the call, which only reads
    // them; renameat2 has no other memory effects.
    let r = unsafe {
        libc::syscall(
            libc::SYS_renameat2,
            libc::AT_FDCWD,
            a.as_ptr(),
            libc::AT_FDCWD,
            b.as_ptr(),
            libc::RENAME_EXCHANGE,
        )
    };
    if r == 0 { Ok(()) } else { Err(io::Error::last_os_error()) }
}

#[cfg(not(target_os = "linux"))]
fn exchange(_: &Path, _: &Path) -> io::Result<()> {
    Err(io::Error::new(io::ErrorKind::Unsupported, "no atomic exchange of folders here"))
}

/// Removes the temporary folders a killed writer of `target` left in `parent` (called with the
/// target's lock held, so none is a live writer's). A set moved aside by the fallback swap
/// while the target is missing is put back first.
fn clean_stale(parent: &Path, name: &str, target: &Path) -> Result<(), SetWriteError> {
    let entries = fs::read_dir(parent).map_err(|error| SetWriteError::Io {
        path: parent.to_owned(),
        action: "cannot list the folder",
        error,
    })?;
    let prefix = format!(".{name}.");
    let mut stale: Vec<(PathBuf, bool)> = Vec::new();
    for entry in entries.flatten() {
        let file_name = entry.file_name();
        let Some(rest) = file_name.to_str().and_then(|n| n.strip_prefix(&prefix)) else { continue };
        let (run, old) = match (rest.strip_suffix(".tmp"), rest.strip_suffix(".old")) {
            (Some(run), _) => (run, false),
            (_, Some(run)) => (run, true),
            _ => continue,
        };
        if is_run_id(run) && entry.file_type().is_ok_and(|t| t.is_dir()) {
            stale.push((entry.path(), old));
        }
    }
    stale.sort();
    if !target.exists()
        && let Some((old, _)) = stale.iter().rev().find(|(_, old)| *old)
    {
        fs::rename(old, target).map_err(|error| SetWriteError::Io {
            path: old.clone(),
            action: "cannot put back the set an interrupted run moved aside",
            error,
        })?;
    }
    for (path, _) in &stale {
        if path.exists() {
            let _ = fs::remove_dir_all(path);
        }
    }
    Ok(())
}

/// The deepest subfolder a replaceable set may have (`plots/` is one level).
const MAX_DEPTH: usize = 4;

/// The files under `dir` (`prefix` is its path inside the set), skipping temporary files;
/// anything else than files and folders, folders nested deeper than [`MAX_DEPTH`] and names
/// that are not plain are refused as [`SetWriteError::Foreign`].
fn collect_files(
    target: &Path,
    dir: &Path,
    prefix: &str,
    depth: usize,
    out: &mut Vec<(String, PathBuf)>,
) -> Result<(), SetWriteError> {
    let list_err = |error| SetWriteError::Io { path: dir.to_owned(), action: "cannot list the folder", error };
    let mut entries: Vec<fs::DirEntry> =
        fs::read_dir(dir).map_err(list_err)?.collect::<Result<_, _>>().map_err(list_err)?;
    entries.sort_by_key(fs::DirEntry::file_name);
    for entry in entries {
        let path = entry.path();
        let foreign =
            |why: &str| SetWriteError::Foreign { target: target.to_owned(), entry: path.clone(), why: why.to_owned() };
        let Some(file_name) = entry.file_name().to_str().map(str::to_owned) else {
            return Err(foreign("a name that is not UTF-8, which no set has"));
        };
        if is_stale_temporary(&file_name) {
            continue;
        }
        let name = if prefix.is_empty() { file_name } else { format!("{prefix}/{file_name}") };
        if check_name(&name).is_err() {
            return Err(foreign("a name no set has"));
        }
        let meta = fs::metadata(&path).map_err(|error| SetWriteError::Io {
            path: path.clone(),
            action: "cannot examine",
            error,
        })?;
        if meta.is_dir() {
            if depth >= MAX_DEPTH {
                return Err(foreign("a folder nested deeper than a set's"));
            }
            collect_files(target, &path, &name, depth + 1, out)?;
        } else if meta.is_file() {
            out.push((name, path));
        } else {
            return Err(foreign("not a regular file"));
        }
    }
    Ok(())
}

/// The extensions of the files a set written without a manifest (by hand, or by an earlier
/// version of `train`) may hold for the folder to be replaced.
const SET_EXTENSIONS: [&str; 2] = [MODEL_EXTENSION, "png"];

/// Whether the folder `target` may be replaced whole (see [`SetWriter`]).
fn check_replaceable(target: &Path) -> Result<(), SetWriteError> {
    if !target.exists() {
        return Ok(());
    }
    let mut files = Vec::new();
    collect_files(target, target, "", 0, &mut files)?;
    let foreign =
        |path: &Path, why: String| SetWriteError::Foreign { target: target.to_owned(), entry: path.to_owned(), why };
    let manifest = files
        .iter()
        .any(|(n, _)| n == MANIFEST_FILE)
        .then(|| SetManifest::load(&target.join(MANIFEST_FILE)).ok())
        .flatten();
    let odd = match &manifest {
        Some(m) => files.iter().find(|(n, _)| n != MANIFEST_FILE && m.get(n).is_none()),
        None => files.iter().find(|(n, _)| {
            n != MANIFEST_FILE
                && !Path::new(n).extension().and_then(|e| e.to_str()).is_some_and(|e| SET_EXTENSIONS.contains(&e))
        }),
    };
    match (odd, manifest) {
        (None, _) => Ok(()),
        (Some((_, path)), Some(m)) => Err(foreign(path, format!("not listed in the set's manifest (run {})", m.run()))),
        (Some((_, path)), None) => Err(foreign(path, "not a model file (.jlim) nor a picture (.png)".to_owned())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{
        Grid, JointModel, JointSpec, LimitSet, LimitSetError, LookupMapBuilder, Provenance, Skeleton, SwingTwist,
    };
    use std::sync::atomic::AtomicBool;

    #[test]
    fn a_manifest_s_run_id_is_quoted_with_a_bound() {
        let text = mismatch_text(&format!("\u{1b}[31m{}", "R".repeat(900_000)), &[]);
        assert!(text.len() < 300 && !text.contains('\u{1b}'), "{text}");
    }

    /// Makes commits take the two-move fallback instead of the atomic exchange.
    pub(super) static NO_EXCHANGE: AtomicBool = AtomicBool::new(false);

    thread_local! {
        /// Makes this thread's commits fail to remove the previous set, as a folder whose files
        /// the process may not delete does (which root, running the tests, always may).
        pub(super) static NO_REMOVE: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
    }

    #[test]
    fn a_previous_set_that_cannot_be_removed_is_named_and_removed_by_the_next_writer() {
        let root = tempfile::tempdir().unwrap();
        let target = root.path().join("paper");
        let (head, neck) = (model("Head", 5.0), model("Neck", 5.0));
        assert_eq!(write_set(&target, [("Head.jlim", &head[..])]).unwrap().leftover, None);
        NO_REMOVE.set(true);
        let written = write_set(&target, [("Neck.jlim", &neck[..])]);
        NO_REMOVE.set(false);
        let old = written.unwrap().leftover.expect("the previous set is left");
        assert_eq!(beside(&target), [old.file_name().unwrap().to_str().unwrap()]);
        assert_eq!(names(&old), ["Head.jlim", MANIFEST_FILE]);
        assert_eq!(names(&target), ["Neck.jlim", MANIFEST_FILE]);
        assert_eq!(write_set(&target, [("Head.jlim", &head[..])]).unwrap().leftover, None);
        assert!(beside(&target).is_empty(), "{:?}", beside(&target));
    }

    /// The bytes of a small model of `joint`; `seen` makes runs differ.
    fn model(joint: &str, seen: f32) -> Vec<u8> {
        let mut b = LookupMapBuilder::new(Grid::new(10.0).unwrap());
        b.add(SwingTwist::from_degrees(seen, 5.0, 0.0));
        let s = Skeleton::h36m();
        let spec = JointSpec::from_skeleton(&s, s.index_of(joint).unwrap()).unwrap();
        JointModel::from_map(spec, b.build(), Provenance::default()).to_bytes().unwrap()
    }

    /// Every file under `dir`, `(path inside it, bytes)`, sorted.
    fn listing(dir: &Path) -> Vec<(String, Vec<u8>)> {
        let mut out = Vec::new();
        let mut stack = vec![(dir.to_owned(), String::new())];
        while let Some((d, prefix)) = stack.pop() {
            for e in fs::read_dir(&d).unwrap() {
                let e = e.unwrap();
                let name = format!("{prefix}{}", e.file_name().to_str().unwrap());
                if e.file_type().unwrap().is_dir() {
                    stack.push((e.path(), format!("{name}/")));
                } else {
                    out.push((name, fs::read(e.path()).unwrap()));
                }
            }
        }
        out.sort();
        out
    }

    fn names(dir: &Path) -> Vec<String> {
        listing(dir).into_iter().map(|(n, _)| n).collect()
    }

    /// What lies beside the target: its lock or temporary folders.
    fn beside(target: &Path) -> Vec<String> {
        let prefix = format!(".{}.", target.file_name().unwrap().to_str().unwrap());
        let mut v: Vec<String> = fs::read_dir(target.parent().unwrap())
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .filter(|n| n.starts_with(&prefix))
            .collect();
        v.sort();
        v
    }

    #[test]
    fn a_set_replaces_the_previous_one_whole_with_its_manifest_and_nothing_beside_it() {
        let root = tempfile::tempdir().unwrap();
        let target = root.path().join("limits").join("paper");
        let (head, neck) = (model("Head", 5.0), model("Neck", 5.0));
        let written = write_set(&target, [("Head.jlim", &head[..]), ("Neck.jlim", &neck[..])]).unwrap();
        assert_eq!(written.dir, fs::canonicalize(&target).unwrap());
        assert_eq!(names(&target), ["Head.jlim", "Neck.jlim", MANIFEST_FILE]);
        assert!(beside(&target).is_empty(), "{:?}", beside(&target));
        let manifest = SetManifest::load(&target.join(MANIFEST_FILE)).unwrap();
        assert_eq!(manifest, written.manifest);
        assert_eq!(manifest.get("Head.jlim"), Some(&ManifestEntry::of("Head.jlim", &head)));
        assert!(is_run_id(manifest.run()), "{}", manifest.run());
        assert_eq!(LimitSet::load(&target).unwrap().len(), 2);

        // The next set replaces it entirely: Neck is gone, not kept from the old set.
        let spine = model("Spine", 5.0);
        for fallback in [false, true] {
            NO_EXCHANGE.store(fallback, Ordering::Relaxed);
            let again = write_set(&target, [("Spine.jlim", &spine[..])]);
            NO_EXCHANGE.store(false, Ordering::Relaxed);
            assert_ne!(again.unwrap().manifest.run(), manifest.run());
            assert_eq!(names(&target), ["Spine.jlim", MANIFEST_FILE], "fallback {fallback}");
            assert!(beside(&target).is_empty(), "fallback {fallback}: {:?}", beside(&target));
        }
        let set = LimitSet::load(&target).unwrap();
        assert_eq!(set.models().map(JointModel::joint).collect::<Vec<_>>(), ["Spine"]);
    }

    #[test]
    fn a_write_error_part_way_leaves_the_previous_set_and_no_temporary_folder() {
        let root = tempfile::tempdir().unwrap();
        let target = root.path().join("paper");
        let (head, neck) = (model("Head", 5.0), model("Neck", 5.0));
        write_set(&target, [("Head.jlim", &head[..]), ("Neck.jlim", &neck[..])]).unwrap();
        let before = listing(&target);

        let writer = SetWriter::create(&target).unwrap();
        let new_head = model("Head", 25.0);
        writer.write("Head.jlim", &new_head).unwrap();
        // The second write of one name fails in the file system (the file exists), after a
        // first file of the new set was written.
        let e = writer.write("Head.jlim", &new_head).unwrap_err();
        assert!(matches!(&e, SetWriteError::Io { error, .. } if error.kind() == io::ErrorKind::AlreadyExists), "{e}");
        assert!(e.to_string().contains("paper/Head.jlim: cannot write the file into the new set"), "{e}");
        assert_eq!(beside(&target).len(), 2, "the lock and the temporary folder while it runs");
        drop(writer);
        assert_eq!(listing(&target), before, "the previous set, byte for byte");
        assert!(beside(&target).is_empty(), "{:?}", beside(&target));

        let writer = SetWriter::create(&target).unwrap();
        for (bad, why) in [
            ("../Head.jlim", "names"),
            ("/etc/x", "names"),
            (".hidden", "names"),
            (MANIFEST_FILE, "reserved"),
            ("Armature/Leg.jlim", "at the top"),
        ] {
            let e = writer.write(bad, b"x").unwrap_err();
            assert!(matches!(e, SetWriteError::BadName { .. }) && e.to_string().contains(why), "{bad}: {e}");
        }
        let e = writer.commit().unwrap_err();
        assert!(matches!(e, SetWriteError::Empty(_)), "{e}");
        assert!(e.to_string().contains("the previous set is kept"), "{e}");
        assert_eq!(listing(&target), before);
        assert!(beside(&target).is_empty(), "{:?}", beside(&target));
    }

    #[test]
    fn a_folder_holding_anything_else_is_never_replaced() {
        let root = tempfile::tempdir().unwrap();
        let target = root.path().join("out");
        fs::create_dir_all(target.join("plots")).unwrap();
        fs::write(target.join("Head.jlim"), model("Head", 5.0)).unwrap();
        fs::write(target.join("notes.txt"), "mine").unwrap();
        let before = listing(&target);
        let e = SetWriter::create(&target).unwrap_err();
        assert!(matches!(&e, SetWriteError::Foreign { entry, .. } if entry.ends_with("notes.txt")), "{e}");
        let text = e.to_string();
        assert!(text.contains("notes.txt: not a model file (.jlim) nor a picture (.png)"), "{text}");
        assert!(text.contains("is replaced whole by the new set of limits"), "{text}");
        assert_eq!(listing(&target), before);
        assert!(beside(&target).is_empty(), "the lock is released: {:?}", beside(&target));

        // A set of an earlier version, pictures and an interrupted write_atomic's file in it:
        // replaced, and all of it goes.
        fs::remove_file(target.join("notes.txt")).unwrap();
        fs::write(target.join("plots/Head_swing.png"), b"png").unwrap();
        fs::write(target.join(".Head.jlim.4242.11.tmp"), b"").unwrap();
        let neck = model("Neck", 5.0);
        write_set(&target, [("Neck.jlim", &neck[..])]).unwrap();
        assert_eq!(names(&target), ["Neck.jlim", MANIFEST_FILE]);

        // A file added by hand to a set written with a manifest is not lost either.
        fs::write(target.join("Head.png"), b"png").unwrap();
        let e = SetWriter::create(&target).unwrap_err();
        assert!(e.to_string().contains("Head.png: not listed in the set's manifest (run "), "{e}");
        let file = root.path().join("file");
        fs::write(&file, "x").unwrap();
        assert!(matches!(SetWriter::create(&file), Err(SetWriteError::NotAFolder(_))));
    }

    #[test]
    fn a_second_writer_of_the_same_folder_is_refused_while_the_first_runs() {
        let root = tempfile::tempdir().unwrap();
        let target = root.path().join("paper");
        let first = SetWriter::create(&target).unwrap();
        let e = SetWriter::create(&target).unwrap_err();
        assert!(matches!(e, SetWriteError::Busy { .. }), "{e}");
        let text = e.to_string();
        assert!(text.contains("another run is writing this folder"), "{text}");
        assert!(text.contains(&format!("pid {} run {}", std::process::id(), first.run())), "{text}");
        // Whatever the lock file holds, its holder is the head of its first line, read lossily.
        let mut odd = b"\xffpid 7 ".to_vec();
        odd.extend(std::iter::repeat_n(b'x', 10_000));
        fs::write(root.path().join(".paper.lock"), &odd).unwrap();
        match SetWriter::create(&target) {
            Err(SetWriteError::Busy { holder, .. }) => {
                assert_eq!(holder.chars().count(), HOLDER_CHARS);
                assert!(holder.starts_with("\u{fffd}pid 7 xxx"), "{holder:?}");
            }
            other => panic!("expected Busy, got {other:?}"),
        }
        drop(first);
        assert!(!target.exists(), "nothing was written");
        assert!(beside(&target).is_empty(), "{:?}", beside(&target));
        let second = SetWriter::create(&target).unwrap();
        second.write("Head.jlim", &model("Head", 5.0)).unwrap();
        second.commit().unwrap();
        assert_eq!(names(&target), ["Head.jlim", MANIFEST_FILE]);
    }

    #[test]
    fn a_killed_run_s_leftovers_are_ignored_by_the_loader_and_removed_by_the_next_run() {
        let root = tempfile::tempdir().unwrap();
        let target = root.path().join("paper");
        let head = model("Head", 5.0);
        write_set(&target, [("Head.jlim", &head[..])]).unwrap();
        let before = listing(&target);
        // As a SIGKILL part-way leaves them: a half-written set, an unlocked lock file.
        let stale = root.path().join(".paper.1765806360-000000001-77-0.tmp");
        fs::create_dir(&stale).unwrap();
        fs::write(stale.join("Neck.jlim"), &model("Neck", 5.0)[..10]).unwrap();
        fs::write(root.path().join(".paper.lock"), "pid 77 run 1765806360-000000001-77-0\n").unwrap();
        // The temporary folder of another target, `paper.v2`, is not this target's.
        let other = root.path().join(".paper.v2.1765806360-000000001-78-0.tmp");
        fs::create_dir(&other).unwrap();
        assert_eq!(LimitSet::load(&target).unwrap().len(), 1, "the loader sees the old set alone");

        let neck = model("Neck", 5.0);
        write_set(&target, [("Neck.jlim", &neck[..])]).unwrap();
        assert_eq!(beside(&target), [".paper.v2.1765806360-000000001-78-0.tmp"]);
        assert_eq!(names(&target), ["Neck.jlim", MANIFEST_FILE]);

        // Killed between the two moves of the fallback: the target is missing, the previous
        // set moved aside. The next run puts it back before anything else.
        fs::remove_dir_all(&target).unwrap();
        let aside = root.path().join(".paper.1765806361-000000002-79-0.old");
        fs::create_dir(&aside).unwrap();
        for (name, bytes) in &before {
            fs::write(aside.join(name), bytes).unwrap();
        }
        let writer = SetWriter::create(&target).unwrap();
        assert_eq!(listing(&target), before, "put back");
        drop(writer);
        assert_eq!(listing(&target), before);
        assert_eq!(beside(&target), [".paper.v2.1765806360-000000001-78-0.tmp"]);
    }

    #[test]
    fn files_kept_from_the_previous_set_must_match_its_manifest() {
        let root = tempfile::tempdir().unwrap();
        let target = root.path().join("discriminators");
        let (head, neck) = (model("Head", 5.0), model("Neck", 5.0));
        write_set(&target, [("Head.jlim", &head[..]), ("Neck.jlim", &neck[..])]).unwrap();
        let writer = SetWriter::create(&target).unwrap();
        assert_eq!(writer.carry_existing(&["Neck.jlim"]).unwrap(), ["Head.jlim"]);
        let new_neck = model("Neck", 30.0);
        writer.write("Neck.jlim", &new_neck).unwrap();
        writer.commit().unwrap();
        let files = listing(&target);
        assert_eq!(files[0], ("Head.jlim".to_owned(), head.clone()));
        assert_eq!(files[1], ("Neck.jlim".to_owned(), new_neck));
        assert_eq!(LimitSet::load(&target).unwrap().len(), 2);

        fs::write(target.join("Head.jlim"), model("Head", 40.0)).unwrap();
        let writer = SetWriter::create(&target).unwrap();
        let e = writer.carry_existing(&["Neck.jlim"]).unwrap_err();
        assert!(matches!(&e, SetWriteError::Mismatch { problems, .. } if problems.len() == 1), "{e}");
        assert!(e.to_string().contains("Head.jlim is not the file the set was written with"), "{e}");
    }

    #[cfg(unix)]
    #[test]
    fn a_link_to_a_folder_replaces_the_folder_it_points_to() {
        let root = tempfile::tempdir().unwrap();
        let real = root.path().join("real");
        let link = root.path().join("link");
        write_set(&real, [("Head.jlim", &model("Head", 5.0)[..])]).unwrap();
        std::os::unix::fs::symlink(&real, &link).unwrap();
        write_set(&link, [("Neck.jlim", &model("Neck", 5.0)[..])]).unwrap();
        assert!(fs::symlink_metadata(&link).unwrap().file_type().is_symlink());
        assert_eq!(names(&real), ["Neck.jlim", MANIFEST_FILE]);
    }

    /// Abandoning is for the end of a process (it refuses every later write), so it runs in a
    /// child: this test binary again, on this test alone.
    #[test]
    fn abandoning_removes_every_temporary_folder_and_refuses_later_writes() {
        const CHILD: &str = "JOINT_LIMITS_ABANDON_CHILD";
        let Some(root) = std::env::var_os(CHILD).map(PathBuf::from) else {
            let root = tempfile::tempdir().unwrap();
            let target = root.path().join("paper");
            let head = model("Head", 5.0);
            write_set(&target, [("Head.jlim", &head[..])]).unwrap();
            let before = listing(&target);
            let out = std::process::Command::new(std::env::current_exe().unwrap())
                .args([
                    "--exact",
                    "set_writer::tests::abandoning_removes_every_temporary_folder_and_refuses_later_writes",
                ])
                .env(CHILD, root.path())
                .output()
                .unwrap();
            assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stdout));
            assert!(String::from_utf8_lossy(&out.stdout).contains("1 passed"), "the child ran the test");
            assert_eq!(listing(&target), before);
            assert!(beside(&target).is_empty(), "{:?}", beside(&target));
            assert!(beside(&root.path().join("fresh")).is_empty());
            assert!(!root.path().join("fresh").exists());
            return;
        };
        let a = SetWriter::create(root.join("paper")).unwrap();
        a.write("Neck.jlim", &model("Neck", 5.0)).unwrap();
        let b = SetWriter::create(root.join("fresh")).unwrap();
        b.write("plots/x.png", b"png").unwrap();
        // One set written in full before the stop: it is reported as written, with no lock
        // left beside it.
        let commit = |name: &str| {
            let c = SetWriter::create(root.join(name)).unwrap();
            c.write("Neck.jlim", &model("Neck", 5.0)).unwrap();
            c.commit().unwrap();
        };
        commit("done");
        commit("twice");
        commit("twice");
        // Written, then being written again when the stop comes: left as it was.
        commit("again");
        let again = SetWriter::create(root.join("again")).unwrap();
        again.write("Neck.jlim", &model("Neck", 9.0)).unwrap();
        let AbandonedSets { mut left, written } = abandon_pending_sets();
        left.sort();
        let real = fs::canonicalize(&root).unwrap();
        assert_eq!(left, [real.join("again"), real.join("fresh"), real.join("paper")]);
        assert_eq!(written, [real.join("done"), real.join("twice")]);
        assert!(beside(&root.join("done")).is_empty(), "{:?}", beside(&root.join("done")));
        assert!(matches!(a.write("Spine.jlim", b"x"), Err(SetWriteError::Interrupted(_))));
        assert!(matches!(a.commit(), Err(SetWriteError::Interrupted(_))));
        assert!(matches!(SetWriter::create(root.join("other")), Err(SetWriteError::Interrupted(_))));
        drop((b, again));
    }

    #[test]
    fn a_mixed_folder_is_refused_by_the_loader_naming_each_odd_file() {
        let root = tempfile::tempdir().unwrap();
        let target = root.path().join("paper");
        let (head, neck) = (model("Head", 5.0), model("Neck", 5.0));
        write_set(&target, [("Head.jlim", &head[..]), ("Neck.jlim", &neck[..])]).unwrap();
        let run = SetManifest::load(&target.join(MANIFEST_FILE)).unwrap().run().to_owned();
        // Neck from another run, Spine added, Head removed.
        fs::write(target.join("Neck.jlim"), model("Neck", 45.0)).unwrap();
        fs::write(target.join("Spine.jlim"), model("Spine", 5.0)).unwrap();
        fs::remove_file(target.join("Head.jlim")).unwrap();
        let e = LimitSet::load(&target).unwrap_err();
        let LimitSetError::Mismatch { problems, run: found, .. } = &e else { panic!("{e}") };
        assert_eq!(found, &run);
        assert_eq!(problems.iter().map(SetProblem::name).collect::<Vec<_>>(), ["Head.jlim", "Neck.jlim", "Spine.jlim"]);
        let text = e.to_string();
        for part in [
            "the files do not match the set's manifest (manifest.jlset, run ",
            "Head.jlim is missing",
            "Neck.jlim is not the file the set was written with",
            "Spine.jlim is not part of the set",
            "delete manifest.jlset to load the files as they are",
        ] {
            assert!(text.contains(part), "{part}: {text}");
        }
        // In memory, as the shipped sets are checked.
        let manifest = fs::read(target.join(MANIFEST_FILE)).unwrap();
        let ok = LimitSet::from_bytes_checked("mem", [("Head.jlim", &head[..]), ("Neck.jlim", &neck[..])], &manifest);
        assert_eq!(ok.unwrap().len(), 2);
        let e = LimitSet::from_bytes_checked("mem", [("Head.jlim", &neck[..]), ("Neck.jlim", &neck[..])], &manifest)
            .unwrap_err();
        assert!(e.to_string().starts_with("mem: the files do not match") && e.to_string().contains("Head.jlim"), "{e}");
        // Without the manifest, the folder loads as it is: a set assembled by hand.
        fs::remove_file(target.join(MANIFEST_FILE)).unwrap();
        assert_eq!(LimitSet::load(&target).unwrap().len(), 2);
        // A damaged manifest is an error naming its line.
        fs::write(target.join(MANIFEST_FILE), "joint-limits set\nversion one\n").unwrap();
        let e = LimitSet::load(&target).unwrap_err();
        assert!(matches!(e, LimitSetError::Manifest(_)), "{e}");
        assert!(e.to_string().contains("manifest.jlset:2: version 'one'; expected a whole number"), "{e}");
    }
}
