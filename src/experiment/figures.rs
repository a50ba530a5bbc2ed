//! The paper's figures from a run's history: weights with the adaptive gain (Fig. 14/15/18),
//! camera velocity, PBVS error and joints within their limits (Fig. 19), and the camera paths of
//! all cases seen from the eye-to-hand camera (Fig. 20).

use super::run::CaseRun;
use crate::plot::{line_chart, stacked_charts, Chart, PlotError, Series};
use crate::world::robot::JointLimits;
use crate::world::scene::Scene;
use nalgebra::Point3;
use std::path::{Path, PathBuf};

const AXES: [&str; 6] = ["x", "y", "z", "θx", "θy", "θz"];

fn chart<'a>(title: &'a str, y_label: &'a str, series: &'a [Series]) -> Chart<'a> {
    Chart { title, x_label: "iteration", y_label, series, segments: &[], markers: &[], equal_aspect: false }
}

/// What a row of a group's weights stands for: `node 3 y` (eye-in-hand), `dot 12 x`
/// (eye-to-hand), `q2` (joints).
fn row_name(group: &str, row: usize) -> String {
    let axis = if row.is_multiple_of(2) { "x" } else { "y" };
    match group {
        "eye_in_hand" => format!("node {} {axis}", row / 2),
        "eye_to_hand" => format!("dot {} {axis}", row / 2),
        "joints" => format!("q{}", row + 1),
        _ => format!("row {row}"),
    }
}

/// How many of a group's rows the legend names: those that peak highest.
const NAMED_PEAKS: usize = 4;

/// Writes the per-case figures into `dir`; returns their paths.
pub fn case_figures(run: &CaseRun, limits: &JointLimits, dir: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let mut written = Vec::new();
    let h = &run.history;
    let case = run.facts.case;
    for (group, rows) in &h.weights {
        // The positioning task's weights are hᵗ = 1 throughout.
        if group == "pbvs" || group == crate::tasks::IMAGE_POINTS_TASK {
            continue;
        }
        let count = rows.first().map_or(0, Vec::len);
        let peak = |r: usize| rows.iter().map(|w| w.get(r).copied().unwrap_or(0.0)).fold(0.0, f64::max);
        // The rows that peak highest are named in the legend (Figs 14, 15, 18 comment on them);
        // the others would only crowd it.
        let mut by_peak: Vec<usize> = (0..count).filter(|&r| peak(r) > 0.0).collect();
        by_peak.sort_by(|&a, &b| peak(b).total_cmp(&peak(a)));
        by_peak.truncate(NAMED_PEAKS);
        let mut series: Vec<Series> = (0..count)
            .map(|r| {
                let label = if by_peak.contains(&r) {
                    let at = rows
                        .iter()
                        .map(|w| w.get(r).copied().unwrap_or(0.0))
                        .enumerate()
                        .fold((0, 0.0), |best, (k, w)| if w > best.1 { (k, w) } else { best });
                    format!("{} (max {:.1} at iteration {})", row_name(group, r), at.1, at.0)
                } else {
                    String::new()
                };
                Series::vs_iteration(label, rows.iter().map(|w| w.get(r).copied().unwrap_or(0.0)))
            })
            .collect();
        series.push(Series::vs_iteration("adaptive gain λ", h.lambda.iter().copied()));
        if h.alpha.iter().any(|&a| a != 1.0) {
            series.push(Series::vs_iteration("escape factor α (Algorithm 1)", h.alpha.iter().copied()));
        }
        let path = dir.join(format!("weights_{group}.png"));
        let title = format!("case {case}: {group} weights and λ");
        line_chart(&path, &chart(&title, "weight (λ: 1/s)", &series))?;
        written.push(path);
    }
    // Translation and rotation on their own axes: their units differ.
    let split = |values: &[nalgebra::Vector6<f64>], scale: [f64; 2], units: [&str; 2]| -> [Vec<Series>; 2] {
        [0, 1].map(|part| {
            (0..3)
                .map(|k| {
                    let axis = 3 * part + k;
                    Series::vs_iteration(
                        format!("{} ({})", AXES[axis], units[part]),
                        values.iter().map(|v| v[axis] * scale[part]),
                    )
                })
                .collect()
        })
    };
    let degrees = 180.0 / std::f64::consts::PI;
    let [v, w] = split(&h.camera_velocity, [100.0, degrees], ["cm/s", "deg/s"]);
    let path = dir.join("camera_velocity.png");
    let (t1, t2) =
        (format!("case {case}: camera velocity, translation"), format!("case {case}: camera velocity, rotation"));
    stacked_charts(&path, &[chart(&t1, "cm/s", &v), chart(&t2, "deg/s", &w)])?;
    written.push(path);
    let [t, r] = split(&h.pbvs_error, [100.0, degrees], ["cm", "deg"]);
    let path = dir.join("pbvs_error.png");
    let (t1, t2) =
        (format!("case {case}: PBVS error, translation c*t_c"), format!("case {case}: PBVS error, rotation θu"));
    stacked_charts(&path, &[chart(&t1, "cm", &t), chart(&t2, "deg", &r)])?;
    written.push(path);
    // Joints normalized to their experiment range: the limits are the lines 0 and 1.
    let joints: Vec<Series> = (0..6)
        .map(|j| {
            let (lo, hi) = (limits.lower[j], limits.upper[j]);
            Series::vs_iteration(format!("q{}", j + 1), h.q.iter().map(|q| (q[j] - lo) / (hi - lo)))
        })
        .collect();
    let n = h.q.len().max(1) as f64;
    let bounds = [[(0.0, 0.0), (n, 0.0)], [(0.0, 1.0), (n, 1.0)]];
    let path = dir.join("joints.png");
    let title = format!("case {case}: joints in their experiment range (0 = lower, 1 = upper limit)");
    line_chart(&path, &Chart { segments: &bounds, ..chart(&title, "normalized position", &joints) })?;
    written.push(path);
    Ok(written)
}

/// Fig. 20: the camera paths of every case projected in the eye-to-hand image (pixels, v up
/// the page as in the image), framed on the paths, which cover a small part of the image.
pub fn trajectories(runs: &[CaseRun], scene: &Scene, path: &Path) -> Result<(), PlotError> {
    let camera = &scene.eye_to_hand;
    let c2_m_f = scene.f_m_c2.truth.inverse();
    let series: Vec<Series> = runs
        .iter()
        .map(|run| Series {
            label: format!("case {}", run.facts.case),
            points: run
                .history
                .camera_position
                .iter()
                .filter_map(|p| camera.intrinsics.project(&(c2_m_f * Point3::from(*p)).coords))
                .map(|px| (px.x, -px.y))
                .collect(),
        })
        .collect();
    let markers: Vec<(f64, f64)> = series.iter().filter_map(|s| s.points.first().copied()).take(1).collect();
    line_chart(
        path,
        &Chart {
            title: "camera paths in the eye-to-hand image (start: cross)",
            x_label: "u (pixels)",
            y_label: "−v (pixels)",
            series: &series,
            segments: &[],
            markers: &markers,
            equal_aspect: true,
        },
    )
}
