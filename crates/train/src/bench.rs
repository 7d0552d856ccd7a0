//! `train bench` (in progress).

/// Arguments of `train bench`.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {}

/// Runs `train bench`.
///
/// # Errors
/// Always, until this job is built.
pub fn run(_args: &BenchArgs) -> anyhow::Result<()> {
    anyhow::bail!("`train bench` is not built yet")
}
