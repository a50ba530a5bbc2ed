//! Speed figures of `cservo bench` beyond a clock: the edge tracker of a run against a native
//! ViSP program on the same frames, and what the stall criterion saves on a campaign.

use super::run::{read_rows, Campaign};
use super::servoing::{ServoingSetup, StopReason};
use super::summary::{parse_row, RowFacts};
#[cfg(feature = "visp")]
use crate::closed_loop::Perception;
#[cfg(feature = "visp")]
use crate::visp::VispError;
use std::path::Path;

/// A run's edge tracker in the loop against a native ViSP program on the frames it kept.
#[derive(Debug, Clone, PartialEq)]
pub struct NativeComparison {
    /// Frames both tracked (the native program stops at its first failure).
    pub frames: usize,
    /// Ours in the loop, seconds per frame.
    pub ours_s: f64,
    /// The native program, seconds per frame.
    pub native_s: f64,
    /// Why the native program stopped early.
    pub failure: Option<String>,
}

impl NativeComparison {
    /// Our time over the native program's: below 1, ours does less.
    pub fn ratio(&self) -> f64 {
        self.ours_s / self.native_s
    }
}

/// The frames `perception` kept ([`Perception::recording_tracker`]) against a native program
/// with the same tracker settings: with the loop's own calls, or, `plain`, ViSP's own loop (a
/// start on the first frame, then a track of each). `None` without a record or a frame done.
#[cfg(feature = "visp")]
pub fn against_native(perception: &Perception, plain: bool) -> Result<Option<NativeComparison>, VispError> {
    let (Some(record), Some(replay)) = (perception.tracker_record(), perception.native_replay(plain)) else {
        return Ok(None);
    };
    let replay = replay?;
    let frames = replay.seconds.len().min(record.frames.len());
    if frames == 0 {
        return Ok(None);
    }
    let ours = record.frames[..frames].iter().map(|f| f.seconds).sum::<f64>();
    let native = replay.seconds[..frames].iter().sum::<f64>();
    Ok(Some(NativeComparison {
        frames,
        ours_s: ours / frames as f64,
        native_s: native / frames as f64,
        failure: replay.failure.map(|e| e.to_string()),
    }))
}

/// A campaign with the stall criterion against the same runs without it.
#[derive(Debug, Clone, PartialEq)]
pub struct StallSavings {
    pub runs: usize,
    /// Runs stopped as stalled.
    pub stalled: usize,
    /// Of those, runs that converge without the criterion (a cut it should not make).
    pub converged_cut: usize,
    /// Iterations of all runs, with and without the criterion.
    pub iterations_with: usize,
    pub iterations_without: usize,
    /// Wall time of each campaign, seconds.
    pub seconds_with: f64,
    pub seconds_without: f64,
}

impl StallSavings {
    /// Compares the rows of `runs.csv` of the same runs made with the criterion (`with`, in
    /// `seconds_with`) and without it; the message names the file and the row that differ.
    pub fn compare(with: (&Path, f64), without: (&Path, f64)) -> Result<StallSavings, String> {
        let rows = |path: &Path| -> Result<Vec<RowFacts>, String> {
            read_rows(path)?
                .iter()
                .map(|line| parse_row(line).map_err(|e| format!("{}: {e}", path.display())))
                .collect()
        };
        let (rows_with, rows_without) = (rows(with.0)?, rows(without.0)?);
        if rows_with.len() != rows_without.len() {
            return Err(format!(
                "{} has {} runs, {} has {}",
                with.0.display(),
                rows_with.len(),
                without.0.display(),
                rows_without.len()
            ));
        }
        let mut savings = StallSavings {
            runs: rows_with.len(),
            stalled: 0,
            converged_cut: 0,
            iterations_with: 0,
            iterations_without: 0,
            seconds_with: with.1,
            seconds_without: without.1,
        };
        for (a, b) in rows_with.iter().zip(&rows_without) {
            if (&a.law, a.from, a.to) != (&b.law, b.from, b.to) {
                return Err(format!("run {} {}→{} has no match in {}", a.law, a.from, a.to, without.0.display()));
            }
            savings.iterations_with += a.iterations;
            savings.iterations_without += b.iterations;
            if a.stop_reason == StopReason::Stalled.as_str() {
                savings.stalled += 1;
                savings.converged_cut += b.converged as usize;
            }
        }
        Ok(savings)
    }
}

/// Runs `campaign`'s pairs again with every law's stall criterion off, into `csv`; its wall
/// time in seconds, `None` when interrupted.
pub fn without_stall(
    campaign: &Campaign,
    csv: &Path,
    interrupted: &(dyn Fn() -> bool + Sync),
) -> std::io::Result<Option<f64>> {
    let laws: Vec<ServoingSetup> = campaign
        .laws
        .iter()
        .cloned()
        .map(|mut setup| {
            setup.settings.stall = None;
            setup
        })
        .collect();
    let without = Campaign {
        world: campaign.world,
        poses: campaign.poses,
        laws: &laws,
        mode: campaign.mode,
        perception: campaign.perception,
        pairs: campaign.pairs.clone(),
        threads: campaign.threads,
    };
    let start = std::time::Instant::now();
    without.run(csv, interrupted, &mut |_| {})?;
    Ok((!interrupted()).then(|| start.elapsed().as_secs_f64()))
}
