//! Feeds every file of `corpus/<target>/` to its target and fails if any panics: the fuzz
//! corpus as a regression test, on a stable toolchain and without libFuzzer.
//!
//! `cargo test --release [-- --verbose] [-- FOLDER]`: FOLDER holds `corpus/` (default: this
//! crate's folder). `--verbose` names each file before running it, so an input that aborts the
//! process (an allocation past the caps) can be found.

use joint_limits_fuzz::TARGETS;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

fn main() -> ExitCode {
    let mut verbose = false;
    let mut root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    for arg in std::env::args().skip(1) {
        match arg.as_str() {
            "--verbose" => verbose = true,
            // Options cargo passes to every test binary.
            a if a.starts_with('-') => {}
            a => root = PathBuf::from(a),
        }
    }
    // Panics are reported below with the file that caused them.
    std::panic::set_hook(Box::new(|info| eprintln!("  {info}")));
    let (mut passed, mut failed) = (0usize, 0usize);
    for target in TARGETS {
        let dir = root.join("corpus").join(target.name);
        let mut files: Vec<PathBuf> = match std::fs::read_dir(&dir) {
            Ok(entries) => entries.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.is_file()).collect(),
            Err(e) => {
                eprintln!("{}: cannot list the corpus of target {}: {e}", dir.display(), target.name);
                failed += 1;
                continue;
            }
        };
        files.sort();
        let start = Instant::now();
        let mut bytes = 0;
        for file in &files {
            if verbose {
                eprintln!("{}", file.display());
            }
            let data = match std::fs::read(file) {
                Ok(d) => d,
                Err(e) => {
                    eprintln!("{}: cannot read: {e}", file.display());
                    failed += 1;
                    continue;
                }
            };
            bytes += data.len();
            if std::panic::catch_unwind(|| (target.run)(&data)).is_ok() {
                passed += 1;
            } else {
                eprintln!("{}: target {} panicked", file.display(), target.name);
                failed += 1;
            }
        }
        println!(
            "{}: {} inputs ({} bytes) replayed in {:.2} s",
            target.name,
            files.len(),
            bytes,
            start.elapsed().as_secs_f64()
        );
    }
    println!("{passed} passed, {failed} failed");
    if failed == 0 { ExitCode::SUCCESS } else { ExitCode::FAILURE }
}
