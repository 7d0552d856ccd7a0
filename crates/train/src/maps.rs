//! `train maps` (in progress).

/// Arguments of `train maps`.
#[derive(clap::Args, Debug)]
pub struct MapsArgs {}

/// Runs `train maps`.
///
/// # Errors
/// Always, until this job is built.
pub fn run(_args: &MapsArgs) -> anyhow::Result<()> {
    anyhow::bail!("`train maps` is not built yet")
}
