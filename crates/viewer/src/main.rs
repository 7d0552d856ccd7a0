//! `viewer`: the interactive joint-limit validator (see `viewer --help`).

use clap::Parser as _;
use std::time::Instant;
use viewer::cli::Args;
use viewer::{AppState, ViewerApp};

fn main() -> std::process::ExitCode {
    let start = Instant::now();
    let args = match Args::try_parse() {
        Ok(args) => args,
        Err(e) => return viewer::cli::clap_exit(&e),
    };
    let state = AppState::new(&args.start_options());
    for e in &state.errors {
        viewer::log(format_args!("viewer: {e}"));
    }
    let mut app = ViewerApp::new(state);
    if let Some(seconds) = args.measure {
        viewer::log(format_args!(
            "viewer: measure: state ready {:.0} ms after start",
            start.elapsed().as_secs_f64() * 1e3
        ));
        app = app.with_measure(start, seconds);
    }
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_inner_size(args.size)
            .with_min_inner_size(viewer::cli::MIN_SIZE)
            .with_title("joint-limits viewer"),
        ..Default::default()
    };
    match eframe::run_native("joint-limits viewer", options, Box::new(|_| Ok(Box::new(app)))) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            viewer::log(format_args!(
                "viewer: cannot open a window: {e}; a display is needed (on a headless machine: xvfb-run -a viewer)"
            ));
            std::process::ExitCode::FAILURE
        }
    }
}
