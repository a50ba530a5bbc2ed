//! `--stall-window`, shared by `campaign`, `experiment` and `compare`: this project's stop for
//! a run that makes no progress (`closed_loop::stall`).

use crate::closed_loop::{LoopSettings, StallSettings};

/// The stall criterion's option.
#[derive(Debug, Clone, Copy, clap::Args)]
pub struct StallArgs {
    /// This project's addition, not the paper's: stop a run as stalled when its measured PBVS
    /// error (translation and rotation, each over its convergence tolerance, as one norm) has
    /// not fallen below 95 % of its reference for N iterations in a row, where it would go on to the iteration limit;
    /// the count restarts while Algorithm 1's α is above 1.01. `0` or `off`: no such stop.
    /// Default 600 (20 s at 30 Hz).
    #[arg(long, value_name = "N|off", value_parser = parse_window)]
    pub stall_window: Option<usize>,
}

impl StallArgs {
    /// The loop's stall settings: the defaults, another window, or none.
    pub fn settings(&self) -> Option<StallSettings> {
        match self.stall_window {
            None => LoopSettings::default().stall,
            Some(0) => None,
            Some(window) => Some(StallSettings { window, ..StallSettings::default() }),
        }
    }
}

fn parse_window(text: &str) -> Result<usize, String> {
    match text.trim() {
        "off" => Ok(0),
        n => n.parse::<usize>().map_err(|_| format!("`{text}`: expected a number of iterations or `off`")),
    }
}
