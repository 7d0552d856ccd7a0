//! `train`: build look-up maps and train joint-limit discriminators from mocap.
//!
//! A thin binary over the `train` library: parse arguments, run, print errors with context.

use clap::{Parser, Subcommand};
use joint_limits::shown_path;
use train::{audit, bench, compare, eval, export, maps, pipeline};

/// Learn 3D human joint limits from motion capture (Murthy, Butt et al. 2019).
///
/// Without a subcommand, runs the whole pipeline for one joint: look-up map → synthetic
/// labelled samples → an ensemble of MLP discriminators → the paper's Table 1 row.
///
/// Results go to stdout; progress bars and logs go to stderr.
#[derive(Parser)]
#[command(
    name = "train",
    version,
    args_conflicts_with_subcommands = true,
    subcommand_negates_reqs = true,
    arg_required_else_help = true
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    pipeline: pipeline::PipelineArgs,
}

#[derive(Subcommand)]
enum Command {
    /// Build look-up maps (paper Eqs. 3–6) for every three-DoF joint of a data set.
    Maps(maps::MapsArgs),
    /// Reproduce the paper's Table 1 for all 14 joints: ours beside the paper's.
    Table(pipeline::TableArgs),
    /// Measure training and inference speed with a fixed configuration.
    Bench(bench::BenchArgs),
    /// How well limits accept real frames of a data set, and how loose they are.
    Eval(eval::EvalArgs),
    /// List the frames and joints of a data set that lie outside the limits.
    Audit(audit::AuditArgs),
    /// Compare with Akhter & Black's pose-conditioned limits: their testing set, the paper's
    /// Table 2 on the synthetic set, the same on an unseen subject's frames, swing regions.
    CompareAkhter(compare::CompareArgs),
    /// Export the limits for physics engines: per joint a fitted swing cone and twist range.
    Export(export::ExportArgs),
}

/// Prints clap's help, version or usage error and gives its exit status. Help and version go
/// to stdout, and a failure to write them (a full disk) is an error, as it is for any command's
/// output; a closed pipe ends quietly.
fn clap_exit(e: &clap::Error) -> std::process::ExitCode {
    match e.print() {
        Err(err) if !e.use_stderr() && err.kind() != std::io::ErrorKind::BrokenPipe => {
            train::note!("error: cannot write to stdout: {err}");
            std::process::ExitCode::FAILURE
        }
        _ => std::process::ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(2)),
    }
}

fn main() -> std::process::ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return clap_exit(&e),
    };
    // Stopped by Ctrl-C (or SIGTERM, SIGHUP): every folder being written keeps its previous set.
    // The handler runs on a thread of its own, where removing files is safe.
    let handled = ctrlc::set_handler(|| {
        let sets = joint_limits::abandon_pending_sets();
        for dir in &sets.left {
            train::note!("\ninterrupted: {} left as it was; nothing of this run was written to it", shown_path(dir));
        }
        for dir in &sets.written {
            train::note!("\ninterrupted after {} was written: it holds this run's new set, whole", shown_path(dir));
        }
        if sets.left.is_empty() && sets.written.is_empty() {
            train::note!("\ninterrupted");
        }
        std::process::exit(130);
    });
    if let Err(e) = handled {
        train::note!(
            "warning: cannot handle Ctrl-C ({e}); a run stopped by it leaves a temporary folder that the next run removes"
        );
    }
    let format_option = match &cli.command {
        Some(Command::Maps(_) | Command::Table(_) | Command::Eval(_) | Command::Audit(_)) | None => Some("--format"),
        Some(Command::Export(_)) => Some("--data-format"),
        Some(Command::Bench(_) | Command::CompareAkhter(_)) => None,
    };
    let result = match cli.command {
        Some(Command::Maps(a)) => maps::run(&a),
        Some(Command::Table(a)) => pipeline::run_table(&a),
        Some(Command::Bench(a)) => bench::run(&a),
        Some(Command::Eval(a)) => eval::run(&a),
        Some(Command::Audit(a)) => audit::run(&a),
        Some(Command::CompareAkhter(a)) => compare::run(&a),
        Some(Command::Export(a)) => export::run(&a),
        None => pipeline::run_joint(&cli.pipeline),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) if e.downcast_ref::<train::StdoutClosed>().is_some() => std::process::ExitCode::SUCCESS,
        Err(e) => {
            train::note!("error: {}", train::error_text(&e, format_option));
            std::process::ExitCode::FAILURE
        }
    }
}
