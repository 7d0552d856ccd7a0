//! `train audit` (in progress).

/// Arguments of `train audit`.
#[derive(clap::Args, Debug)]
pub struct AuditArgs {}

/// Runs `train audit`.
///
/// # Errors
/// Always, until this job is built.
pub fn run(_args: &AuditArgs) -> anyhow::Result<()> {
    anyhow::bail!("`train audit` is not built yet")
}
