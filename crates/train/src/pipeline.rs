//! The one-joint pipeline and `train table` (in progress).

/// Arguments of the one-joint pipeline (`train --joint NAME`).
#[derive(clap::Args, Debug)]
pub struct PipelineArgs {
    /// The joint to learn, e.g. RightUpLeg.
    #[arg(long, required = true)]
    pub joint: Option<String>,
}

/// Arguments of `train table`.
#[derive(clap::Args, Debug)]
pub struct TableArgs {}

/// Runs the pipeline for one joint.
///
/// # Errors
/// Always, until this job is built.
pub fn run_joint(_args: &PipelineArgs) -> anyhow::Result<()> {
    anyhow::bail!("the one-joint pipeline is not built yet")
}

/// Runs `train table`.
///
/// # Errors
/// Always, until this job is built.
pub fn run_table(_args: &TableArgs) -> anyhow::Result<()> {
    anyhow::bail!("`train table` is not built yet")
}
