//! `train eval` (in progress).

/// Arguments of `train eval`.
#[derive(clap::Args, Debug)]
pub struct EvalArgs {}

/// Runs `train eval`.
///
/// # Errors
/// Always, until this job is built.
pub fn run(_args: &EvalArgs) -> anyhow::Result<()> {
    anyhow::bail!("`train eval` is not built yet")
}
