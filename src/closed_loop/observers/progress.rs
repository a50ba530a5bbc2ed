//! A progress bar for people watching a run: iterations against the limit and the PBVS error the
//! controller measures, drawn on stderr. Hidden when stderr is not a terminal (a log file, a
//! pipe) or when asked to be quiet, so it never mixes into what programs read.

use super::super::run::{Ending, Observer, Step};
use super::super::LoopError;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;

/// A bar of `length` steps on stderr, `{pos}/{len} {unit}` after `label` (a count alone when
/// the length is unknown: a live stream); hidden unless `visible` and stderr is a terminal.
/// Shared by the loop and `cservo track`.
pub fn progress_bar(length: Option<u64>, label: &str, unit: &str, visible: bool) -> ProgressBar {
    let target = if visible && std::io::stderr().is_terminal() {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    };
    let bar = ProgressBar::with_draw_target(length, target);
    let template = match length {
        Some(_) => format!("{{prefix}} {{bar:24}} {{pos}}/{{len}} {unit} {{elapsed}} {{msg}}"),
        None => format!("{{prefix}} {{spinner}} {{pos}} {unit} {{elapsed}} {{msg}}"),
    };
    bar.set_style(ProgressStyle::with_template(&template).unwrap_or_else(|_| ProgressStyle::default_bar()));
    bar.set_prefix(label.to_owned());
    bar
}

/// The loop's bar: one step per command, the measured error as its message.
pub struct Progress {
    bar: ProgressBar,
}

impl Progress {
    /// A bar for a run of at most `max_iterations` commands, named `label` (`case 3`, a method).
    pub fn new(label: &str, max_iterations: usize, visible: bool) -> Self {
        Progress { bar: progress_bar(Some(max_iterations as u64), label, "iterations", visible) }
    }
}

impl Observer for Progress {
    fn step(&mut self, step: &Step) -> Result<(), LoopError> {
        if self.bar.is_hidden() {
            return Ok(());
        }
        self.bar.set_position(step.truth.iteration as u64 + 1);
        let error = step.measured_cd_m_c;
        self.bar.set_message(format!(
            "error {:.1} mm {:.2}°",
            1e3 * error.translation.vector.norm(),
            error.rotation.angle().to_degrees()
        ));
        Ok(())
    }

    fn end(&mut self, _end: &Ending) -> Result<(), LoopError> {
        self.bar.finish_and_clear();
        Ok(())
    }
}

impl Drop for Progress {
    /// A run stopped by an error clears its bar too, so the error reads on a clean line.
    fn drop(&mut self) {
        self.bar.finish_and_clear();
    }
}
