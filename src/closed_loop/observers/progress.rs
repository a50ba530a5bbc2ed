//! Progress for people watching a run, drawn on stderr: a bar with its total where the total is
//! known (the frames of a folder or a video, the pairs of a campaign, the worlds of `--perturb`),
//! a count alone where it is not (a loop's iterations: it ends when it converges, not at its
//! limit; a camera). Hidden when stderr is not a terminal (a log file, a pipe) or when asked to be
//! quiet, so it never mixes into what programs read.

use super::super::run::{Ending, Observer, Step};
use super::super::LoopError;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressState, ProgressStyle};
use std::io::IsTerminal;

/// A bar of `length` steps on stderr, `{pos}/{len} {unit}` after `label`, with the rate and the
/// time left (a count, the rate and the time elapsed alone when the length is unknown); hidden
/// unless `visible` and stderr is a terminal. Shared by the loop and the commands.
pub fn progress_bar(length: Option<u64>, label: &str, unit: &str, visible: bool) -> ProgressBar {
    let target = if visible && std::io::stderr().is_terminal() {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    };
    let bar = ProgressBar::with_draw_target(length, target);
    let template = match length {
        Some(_) => format!("{{prefix}} {{bar:24}} {{pos}}/{{len}} {unit}, {{rate}}, {{elapsed}}, {{eta}} left {{msg}}"),
        None => format!("{{prefix}} {{spinner}} {{pos}} {unit}, {{rate}}, {{elapsed}} {{msg}}"),
    };
    let style = ProgressStyle::with_template(&template).unwrap_or_else(|_| ProgressStyle::default_bar()).with_key(
        "rate",
        |state: &ProgressState, w: &mut dyn std::fmt::Write| {
            let _ = write!(w, "{}/s", rate_text(state.per_sec()));
        },
    );
    bar.set_style(style);
    bar.set_prefix(label.to_owned());
    bar
}

/// A rate for people: three significant figures at most (`2.62`, `26.2`, `262`), never `2.6213`.
pub fn rate_text(per_second: f64) -> String {
    match per_second {
        r if !r.is_finite() => "—".to_owned(),
        r if r >= 100.0 => format!("{r:.0}"),
        r if r >= 10.0 => format!("{r:.1}"),
        r => format!("{r:.2}"),
    }
}

/// The loop's bar: one step per command, the measured error as its message.
pub struct Progress {
    bar: ProgressBar,
}

impl Progress {
    /// The iterations of a run named `label` (a law id), counted: the run ends when it
    /// converges, so its iteration limit is no total.
    pub fn new(label: &str, visible: bool) -> Self {
        Progress { bar: progress_bar(None, label, "iterations", visible) }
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

#[cfg(test)]
mod tests {
    use super::rate_text;

    #[test]
    fn rates_are_rounded_to_three_figures() {
        assert_eq!(rate_text(2.6213), "2.62");
        assert_eq!(rate_text(26.213), "26.2");
        assert_eq!(rate_text(262.13), "262");
        assert_eq!(rate_text(0.0123), "0.01");
        assert_eq!(rate_text(f64::NAN), "—");
    }
}
