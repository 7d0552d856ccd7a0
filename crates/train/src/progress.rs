//! Progress bars on stderr for long jobs.
//!
//! Bars draw only when stderr is a terminal and `CI` is not `true`, so logs and pipes stay
//! clean; results always go to stdout.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// A bar of `len` units of `unit` (`"bytes"` shows sizes and rates in bytes) with `message`
/// before it, drawn on stderr when that is a terminal outside CI, hidden otherwise.
#[must_use]
pub fn bar(len: u64, unit: &str, message: &str) -> ProgressBar {
    let in_ci = std::env::var("CI").as_deref() == Ok("true");
    let target = if in_ci { ProgressDrawTarget::hidden() } else { ProgressDrawTarget::stderr() };
    let template = if unit == "bytes" {
        "{msg} [{bar:30}] {bytes}/{total_bytes} {bytes_per_sec} eta {eta}".to_owned()
    } else {
        format!("{{msg}} [{{bar:30}}] {{pos}}/{{len}} {unit} eta {{eta}}")
    };
    let style = ProgressStyle::with_template(&template).expect("the template is valid").progress_chars("=> ");
    ProgressBar::with_draw_target(Some(len), target).with_style(style).with_message(message.to_owned())
}
