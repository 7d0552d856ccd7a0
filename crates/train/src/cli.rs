//! The command line of the `train` binary: its subcommands and their options.

use crate::{audit, bench, compare, eval, export, maps, pipeline};
use clap::{Parser, Subcommand};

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
pub struct Cli {
    /// The subcommand; none runs the whole pipeline for one joint.
    #[command(subcommand)]
    pub command: Option<Command>,
    /// The one-joint pipeline's options.
    #[command(flatten)]
    pub pipeline: pipeline::PipelineArgs,
}

/// The subcommands.
#[derive(Subcommand)]
pub enum Command {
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

impl Cli {
    /// The option that forces the input's format for this command, which a message about a
    /// file whose format cannot be told names; `None` for commands without one.
    #[must_use]
    pub fn format_option(&self) -> Option<&'static str> {
        match &self.command {
            Some(Command::Maps(_) | Command::Table(_) | Command::Eval(_) | Command::Audit(_)) | None => {
                Some("--format")
            }
            Some(Command::Export(_)) => Some("--data-format"),
            Some(Command::Bench(_) | Command::CompareAkhter(_)) => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;
    use clap::error::ErrorKind;
    use std::any::TypeId;

    /// Every option of `command` (and of its subcommands, with the words that reach them)
    /// that takes a number, and whether it takes whole numbers only.
    fn numeric_options(command: &clap::Command, words: &[String], out: &mut Vec<(Vec<String>, String, bool)>) {
        let whole = [TypeId::of::<usize>(), TypeId::of::<u64>()];
        let real = [TypeId::of::<f32>(), TypeId::of::<f64>()];
        for arg in command.get_arguments() {
            let id = arg.get_value_parser().type_id();
            if let Some(long) = arg.get_long()
                && arg.get_action().takes_values()
                && whole.iter().chain(&real).any(|t| id == *t)
            {
                out.push((words.to_vec(), format!("--{long}"), whole.iter().any(|t| id == *t)));
            }
        }
        for sub in command.get_subcommands() {
            let words: Vec<String> = words.iter().cloned().chain([sub.get_name().to_owned()]).collect();
            numeric_options(sub, &words, out);
        }
    }

    #[test]
    fn a_negative_or_fractional_number_is_told_what_every_numeric_option_wants() {
        // clap takes `-5` for an unknown flag unless the option allows negative numbers, and
        // answers "unexpected argument '-5' found" without saying what the option wants; Rust's
        // integer parse answers "invalid digit found in string".
        let mut options = Vec::new();
        numeric_options(&Cli::command(), &["train".to_owned()], &mut options);
        assert!(options.iter().filter(|o| o.2).count() > 20, "{options:?}");
        let mut not_told = Vec::new();
        for (words, long, whole) in &options {
            // 1.5 is a fine blur or coverage.
            for bad in if *whole { &["-5", "1.5"][..] } else { &["-5"] } {
                let args = words.iter().map(String::as_str).chain([long.as_str(), bad]);
                let e = Cli::try_parse_from(args).err().expect("out of every option's range");
                let told = matches!(e.kind(), ErrorKind::ValueValidation | ErrorKind::InvalidValue)
                    && (!whole || e.to_string().contains(&format!("'{bad}' is not a whole number from ")));
                if !told {
                    not_told.push(format!("{} {long} {bad}: {e}", words.join(" ")));
                }
            }
        }
        assert!(not_told.is_empty(), "not told what is wanted: {not_told:#?}");
    }

    #[test]
    fn the_format_option_is_the_commands_own() {
        let option = |args: &[&str]| Cli::try_parse_from(args).unwrap().format_option();
        assert_eq!(option(&["train", "--joint", "Head"]), Some("--format"));
        assert_eq!(option(&["train", "eval", "--data", "d"]), Some("--format"));
        assert_eq!(option(&["train", "export", "--format", "constraints"]), Some("--data-format"));
        assert_eq!(option(&["train", "bench"]), None);
    }
}
