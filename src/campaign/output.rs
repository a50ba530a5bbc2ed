//! What a campaign writes at its end, from the rows of `runs.csv` as written: `summary.json`
//! (what ran and the figures per law), `campaign.md` (the table), `timing.json` and the
//! histograms per law. Every file is written whole, through a temporary file and a rename.

use super::pairs::Shard;
use super::run::read_rows;
use super::summary::{has_constraint_weights, parse_row, summarize, table, LawSummary};
use crate::closed_loop::PerceptionMode;
use crate::perception::trust::TrackerKind;
use crate::plot::{line_chart, Chart, Series};
use crate::record::{write_whole, write_whole_with, RunEnd};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// What the campaign ran, as `summary.json` states it: two shards of one campaign share it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CampaignSpec {
    pub scenario: String,
    pub laws: Vec<String>,
    /// λ (1/s), or eq 50's λ0, λ∞, λ'0, as `--gain` takes them.
    pub gain: Vec<f64>,
    pub poses: usize,
    pub poses_from: String,
    pub seed: u64,
    pub perception: PerceptionMode,
    pub step_guard: Option<f64>,
    /// The free-flying camera's speed bound (m/s, rad/s); absent in summaries written before it.
    #[serde(default)]
    pub max_velocity: Option<(f64, f64)>,
    /// With images, the tracker started from the pose the command predicts.
    #[serde(default)]
    pub tracker_prediction: bool,
    /// With images, the object's pose fused over frames; absent (off) in summaries before it.
    #[serde(default)]
    pub object_fusion: bool,
    /// With images, the eye-in-hand tracker; absent (edge) in summaries written before it.
    #[serde(default = "edge_tracker")]
    pub tracker: TrackerKind,
    /// With images, the RGB-D eye-in-hand camera's depth features (`normal`, `dense`,
    /// `normal-dense`); absent (none: grey images only) in summaries written before it.
    #[serde(default)]
    pub eye_in_hand_depth: Option<String>,
    /// Its depth noise, σ at 0.5 m in metres (growing with Z²); absent: exact depth.
    #[serde(default)]
    pub depth_noise_m: Option<f64>,
    /// Its tracker's tuning: faces tracked to (appear, disappear) degrees instead of the tracker
    /// file's (null: the file's), the edge, depth-normal and dense factors, and the least share
    /// of good moving edges; null without depth and in summaries written before them.
    #[serde(default)]
    pub depth_face_angles_deg: Option<(f64, f64)>,
    #[serde(default)]
    pub depth_factors: Option<(f64, f64, f64)>,
    #[serde(default)]
    pub good_edge_ratio: Option<f64>,
    /// With depth, the depth-normal and dense sampling steps, and the moving edges' sample step
    /// and search range when they replace the tracker file's (null: the file's), pixels; null
    /// without depth and in summaries written before them.
    #[serde(default)]
    pub depth_steps_px: Option<(u32, u32)>,
    #[serde(default)]
    pub depth_edges_px: Option<(f64, u32)>,
    pub max_iterations: usize,
    /// The stall criterion's window (`closed_loop::stall`); absent (off) in summaries before it.
    #[serde(default)]
    pub stall_window: Option<usize>,
    /// Every pair of the campaign.
    pub pairs: usize,
}

fn edge_tracker() -> TrackerKind {
    TrackerKind::Edge
}

/// `summary.json`: reproducible (no times; they are in `timing.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CampaignSummary {
    #[serde(flatten)]
    pub status: RunEnd,
    pub campaign: CampaignSpec,
    pub shard: Shard,
    /// The pairs this run covered (all of them, merged).
    pub pairs_run: (usize, usize),
    pub laws: Vec<LawSummary>,
    /// A merge with `--partial`: law → the pair index ranges [start, end) with no run.
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub missing_pairs: BTreeMap<String, Vec<(usize, usize)>>,
}

/// The figures of each of `laws` from rows of `runs.csv`.
pub fn summarize_lines(laws: &[String], lines: &[String]) -> Result<Vec<LawSummary>, String> {
    let rows = lines.iter().map(|l| parse_row(l)).collect::<Result<Vec<_>, _>>()?;
    Ok(summarize(laws, &rows))
}

/// `value` as pretty JSON, written whole.
pub fn write_json(path: &Path, value: &impl Serialize) -> Result<(), String> {
    let text = serde_json::to_string_pretty(value).map_err(|e| format!("{}: {e}", path.display()))?;
    write_whole(path, &(text + "\n")).map_err(|e| e.to_string())
}

/// Writes `summary.json`, `campaign.md` and the histograms of the rows of `out/runs.csv`
/// (`summary.json` first: the file that says how the run ended, written again as failed, where
/// the disk allows, when a file after it cannot be written); returns the table.
pub fn write_summary(out: &Path, summary: &CampaignSummary, seconds: &BTreeMap<String, f64>) -> Result<String, String> {
    let path = out.join("summary.json");
    write_json(&path, summary)?;
    write_tables(out, summary, seconds).inspect_err(|e| {
        if !matches!(summary.status, RunEnd::Failed(_)) {
            let _ = write_json(&path, &CampaignSummary { status: RunEnd::Failed(e.clone()), ..summary.clone() });
        }
    })
}

fn write_tables(out: &Path, summary: &CampaignSummary, seconds: &BTreeMap<String, f64>) -> Result<String, String> {
    let names: BTreeMap<String, String> = super::laws::ALL.iter().map(|m| (m.slug(), m.name())).collect();
    let mut text = table(&summary.laws, &names, seconds);
    match &summary.status {
        RunEnd::Interrupted(signal) if summary.missing_pairs.is_empty() => {
            text.push_str(&format!("\nInterrupted by {signal}: the runs that ended are kept.\n"))
        }
        RunEnd::Interrupted(why) => text.push_str(&format!("\nPartial: {why}.\n")),
        RunEnd::Failed(why) => text.push_str(&format!("\nFailed: {why}.\n")),
        RunEnd::Completed => {}
    }
    write_whole(&out.join("campaign.md"), &text).map_err(|e| e.to_string())?;
    let rows = read_rows(&out.join("runs.csv"))?.iter().map(|l| parse_row(l)).collect::<Result<Vec<_>, _>>()?;
    for law in &summary.laws {
        let of_law: Vec<_> = rows.iter().filter(|r| r.law == law.law && r.stop_reason != "outside_workspace").collect();
        let plots = [
            (
                "iterations",
                "iterations to the end of each run",
                of_law.iter().map(|r| r.iterations as f64).collect::<Vec<_>>(),
            ),
            ("max_weight", "largest constraint weight of each run", of_law.iter().map(|r| r.max_weight).collect()),
        ];
        for (name, title, values) in plots {
            // The weights' histogram for the laws that weigh constraints, all zeros included (no
            // constraint ever active is a result); none for a law without weights.
            if values.is_empty() || (name == "max_weight" && !has_constraint_weights(&law.law)) {
                continue;
            }
            let path = out.join(format!("{name}_{}.png", law.law));
            let x_label = if name == "max_weight" { "largest constraint weight" } else { "iterations" };
            let title = format!("§V-F, law {}: {title}", law.law);
            write_whole_with(&path, |temporary| histogram(temporary, &title, x_label, &values))
                .map_err(|e| e.to_string())?;
        }
    }
    Ok(text)
}

/// A histogram drawn as the outline of its bars (30 bins); none for no value.
fn histogram(path: &Path, title: &str, x_label: &str, values: &[f64]) -> Result<(), crate::plot::PlotError> {
    let (lo, hi) = values.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    if !lo.is_finite() {
        return Ok(());
    }
    let bins = 30;
    let width = ((hi - lo) / bins as f64).max(1e-9);
    let mut counts = vec![0usize; bins];
    for &v in values {
        counts[(((v - lo) / width) as usize).min(bins - 1)] += 1;
    }
    let mut points = vec![(lo, 0.0)];
    for (k, &c) in counts.iter().enumerate() {
        let x = lo + k as f64 * width;
        points.extend([(x, c as f64), (x + width, c as f64)]);
    }
    points.push((hi, 0.0));
    let series = [Series::new(format!("{} runs", values.len()), points)];
    line_chart(path, &Chart::new(title, x_label, "runs", &series))
}
