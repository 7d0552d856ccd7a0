//! With the `shipped` feature: embeds every model file under the repository's `assets/`
//! folder (`assets/<dataset>/<method>/<Joint>.jlim`) in the crate, listed by set, with the
//! set's manifest (`manifest.jlset`) when it has one, so that loading checks the files
//! against it.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

fn main() {
    println!("cargo::rerun-if-env-changed=CARGO_FEATURE_SHIPPED");
    if std::env::var_os("CARGO_FEATURE_SHIPPED").is_none() {
        return;
    }
    let manifest = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    let assets = manifest.join("../../assets");
    println!("cargo::rerun-if-changed={}", assets.display());
    let mut code = String::from("/// Every shipped set, sorted by name.\npub static SETS: &[ShippedLimits] = &[\n");
    for dataset in sorted_dirs(&assets) {
        for set in sorted_dirs(&dataset) {
            let mut files: Vec<PathBuf> = std::fs::read_dir(&set)
                .expect("the shipped set's folder is readable")
                .map(|e| e.expect("a readable folder entry").path())
                .filter(|p| p.extension().is_some_and(|e| e == "jlim"))
                .collect();
            if files.is_empty() {
                continue;
            }
            files.sort();
            let name = format!("{}/{}", file_name(&dataset), file_name(&set));
            writeln!(code, "    ShippedLimits {{ name: {name:?}, dataset: {:?}, files: &[", file_name(&dataset))
                .unwrap();
            for f in &files {
                let path = f.canonicalize().expect("the model file exists");
                writeln!(code, "        ({:?}, include_bytes!({:?})),", file_name(f), path.display().to_string())
                    .unwrap();
            }
            let manifest = set.join("manifest.jlset");
            if manifest.is_file() {
                let path = manifest.canonicalize().expect("the manifest exists");
                writeln!(code, "    ], manifest: Some(include_bytes!({:?})) }},", path.display().to_string()).unwrap();
            } else {
                code.push_str("    ], manifest: None },\n");
            }
        }
    }
    code.push_str("];\n");
    let out = PathBuf::from(std::env::var_os("OUT_DIR").expect("cargo sets OUT_DIR")).join("shipped_sets.rs");
    std::fs::write(out, code).expect("OUT_DIR is writable");
}

fn sorted_dirs(dir: &Path) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(dir) else { return Vec::new() };
    let mut dirs: Vec<PathBuf> = entries.filter_map(Result::ok).map(|e| e.path()).filter(|p| p.is_dir()).collect();
    dirs.sort();
    dirs
}

fn file_name(p: &Path) -> String {
    p.file_name().expect("a named path").to_string_lossy().into_owned()
}
