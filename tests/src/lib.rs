//! Shared helpers of the end-to-end tests.

use std::path::PathBuf;

/// The shared data directory: `JOINT_LIMITS_DATA`, else `../shared/data` beside the repository.
#[must_use]
pub fn data_root() -> PathBuf {
    std::env::var_os("JOINT_LIMITS_DATA")
        .map_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/data"), PathBuf::from)
}

/// `sub` under the shared data directory, or `None` when it is missing outside CI, so a fresh
/// clone without the data passes.
///
/// # Panics
/// When the data is missing and `CI=true`: real-data tests must not skip in CI.
#[must_use]
pub fn shared_data(sub: &str) -> Option<PathBuf> {
    let path = data_root().join(sub);
    if path.exists() {
        return Some(path);
    }
    assert!(
        std::env::var("CI").as_deref() != Ok("true"),
        "shared data {} is missing; set JOINT_LIMITS_DATA to the data directory",
        path.display()
    );
    eprintln!("skipping: shared data {} not found (set JOINT_LIMITS_DATA)", path.display());
    None
}
