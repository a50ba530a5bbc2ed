//! Every ordered pair of poses, servoed in parallel; rows in (i, j) order whatever the number
//! of threads, so that a seed always gives the same `runs.csv`.

use super::servoing::{servo, ServoingOutcome, ServoingSetup, StopReason};
use crate::closed_loop::{Perception, PerceptionMode, PerceptionSettings};
use crate::geometry::Pose;
use crate::perception::landmark::LandmarkQuality;
use crate::perception::model_tracking::TrackingHealth;
use crate::world::scenario::Scenario;
use crate::world::scene::Scene;
use rayon::prelude::*;
use std::io::Write;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

/// One servoing of the campaign, from pose `from` to pose `to`.
#[derive(Debug, Clone, PartialEq)]
pub struct RunRow {
    pub from: usize,
    pub to: usize,
    pub outcome: ServoingOutcome,
    /// Why the run could not be made (set-up, tracker or output failure), when it failed.
    pub error: Option<String>,
}

/// How a campaign's runs are trusted: the object is lost as soon as one node leaves the image
/// (the visibility constraint is about every node); with images, the moving edges restart from
/// the tracker's own pose every 10 frames, as in the experiment.
pub fn campaign_perception() -> PerceptionSettings {
    PerceptionSettings {
        health: TrackingHealth { max_outside_fraction: 0.0, refresh_every: 10, ..TrackingHealth::default() },
        landmark: LandmarkQuality::default(),
    }
}

/// Servoes every ordered pair (i, j), i ≠ j, in `scene` with `mode`'s perception. Once
/// `interrupted` is set, no new run starts and runs under way stop; only the runs that ended on
/// their own are returned. `on_done` is called after each run (progress bars).
pub fn run_pairs(
    world: (&Scenario, &Scene),
    poses: &[Pose],
    setup: &ServoingSetup,
    mode: PerceptionMode,
    interrupted: &AtomicBool,
    on_done: &(dyn Fn() + Sync),
) -> Vec<RunRow> {
    let (scenario, scene) = world;
    let n = poses.len();
    let pairs: Vec<(usize, usize)> =
        (0..n).flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j))).collect();
    let stop = || interrupted.load(Ordering::Relaxed);
    let settings = campaign_perception();
    let mut rows: Vec<RunRow> = pairs
        .par_iter()
        .filter_map(|&(from, to)| {
            if stop() {
                return None;
            }
            let result = Perception::new(mode, scenario, scene, &settings)
                .and_then(|mut perception| servo(scene, &poses[from], &poses[to], setup, &mut perception, &stop));
            on_done();
            let (outcome, error) = match result {
                Ok(outcome) => (outcome, None),
                Err(e) => (ServoingOutcome::failed(), Some(e.to_string())),
            };
            (outcome.stop_reason != StopReason::Interrupted).then_some(RunRow { from, to, outcome, error })
        })
        .collect();
    rows.sort_by_key(|r| (r.from, r.to));
    rows
}

/// `runs.csv`: one row per run.
pub fn write_runs_csv(path: &Path, rows: &[RunRow]) -> std::io::Result<()> {
    let mut file = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(
        file,
        "i,j,converged,iterations,translation_error_m,rotation_error_deg,max_weight_visibility,min_margin_px_visibility,violations_visibility,stop_reason"
    )?;
    for row in rows {
        let o = &row.outcome;
        writeln!(
            file,
            "{},{},{},{},{:.6e},{:.6e},{:.6},{:.3},{},{}",
            row.from,
            row.to,
            o.converged(),
            o.iterations,
            o.translation_error,
            o.rotation_error.to_degrees(),
            o.max_weight,
            o.min_margin_px,
            o.violations,
            o.stop_reason.as_str()
        )?;
    }
    file.flush()
}

/// The p-th percentile (0–100) of sorted values, nearest rank.
pub fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let rank = ((p / 100.0) * sorted.len() as f64).ceil() as usize;
    sorted[rank.clamp(1, sorted.len()) - 1]
}

/// `summary.json` of a campaign.
#[derive(Debug, Clone, serde::Serialize)]
pub struct CampaignSummary {
    pub runs: usize,
    /// Pairs asked for; more than `runs` when interrupted.
    pub pairs: usize,
    pub converged: usize,
    pub converged_ratio: f64,
    /// Runs with a feature beyond its physical bound (a node out of the image).
    pub violations: usize,
    /// Pairs out of the gantry's reach (`--robot`), counted apart: not in `runs`.
    pub outside_workspace: usize,
    pub stop_reasons: std::collections::BTreeMap<String, usize>,
    pub max_weight: WeightStatistics,
    /// Share of the runs whose visibility weight stayed below 20 (the paper's figure).
    pub max_weight_below_20_ratio: f64,
    pub iterations_p50: f64,
    pub iterations_p95: f64,
    pub wall_seconds: f64,
    pub threads: usize,
    pub interrupted: bool,
}

#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct WeightStatistics {
    pub max: f64,
    pub p50: f64,
    pub p95: f64,
    pub p99: f64,
}

pub fn summarize(all: &[RunRow], pairs: usize, wall_seconds: f64, interrupted: bool) -> CampaignSummary {
    let outside_workspace = all.iter().filter(|r| r.outcome.stop_reason == StopReason::OutsideWorkspace).count();
    let rows: Vec<RunRow> =
        all.iter().filter(|r| r.outcome.stop_reason != StopReason::OutsideWorkspace).cloned().collect();
    let rows = rows.as_slice();
    let runs = rows.len();
    let converged = rows.iter().filter(|r| r.outcome.converged()).count();
    let mut weights: Vec<f64> = rows.iter().map(|r| r.outcome.max_weight).collect();
    weights.sort_by(f64::total_cmp);
    let mut iterations: Vec<f64> = rows.iter().map(|r| r.outcome.iterations as f64).collect();
    iterations.sort_by(f64::total_cmp);
    let mut stop_reasons = std::collections::BTreeMap::new();
    for row in rows {
        *stop_reasons.entry(row.outcome.stop_reason.as_str().to_owned()).or_insert(0) += 1;
    }
    let ratio = |count: usize| if runs == 0 { 0.0 } else { count as f64 / runs as f64 };
    CampaignSummary {
        runs,
        pairs,
        converged,
        converged_ratio: ratio(converged),
        violations: rows.iter().filter(|r| r.outcome.violations > 0).count(),
        outside_workspace,
        stop_reasons,
        max_weight: WeightStatistics {
            max: weights.last().copied().unwrap_or(0.0),
            p50: percentile(&weights, 50.0),
            p95: percentile(&weights, 95.0),
            p99: percentile(&weights, 99.0),
        },
        max_weight_below_20_ratio: ratio(weights.iter().filter(|&&w| w < 20.0).count()),
        iterations_p50: percentile(&iterations, 50.0),
        iterations_p95: percentile(&iterations, 95.0),
        wall_seconds,
        threads: rayon::current_num_threads(),
        interrupted,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_by_nearest_rank() {
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(percentile(&v, 50.0), 50.0);
        assert_eq!(percentile(&v, 95.0), 95.0);
        assert_eq!(percentile(&v, 100.0), 100.0);
        assert_eq!(percentile(&[3.0], 99.0), 3.0);
        assert!(percentile(&[], 50.0).is_nan());
    }
}
