//! `train`: build look-up maps and train joint-limit discriminators from mocap.
//!
//! A thin binary over the `train` library: parse arguments, run, print errors with context.

use clap::Parser;
use joint_limits::shown_path;
use train::cli::{Cli, Command};
use train::{audit, bench, compare, eval, export, maps, pipeline};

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
    let format_option = cli.format_option();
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
