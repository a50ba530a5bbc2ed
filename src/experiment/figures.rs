//! The paper's figures from a run's history: weights with the adaptive gain (Fig. 14/15/18),
//! camera velocity, PBVS error and joints within their limits (Fig. 19), and the camera paths of
//! all cases seen from the eye-to-hand camera (Fig. 20).

use super::run::CaseRun;
use crate::plot::{line_chart, Chart, PlotError, Series};
use crate::world::robot::JointLimits;
use crate::world::scene::Scene;
use nalgebra::Point3;
use std::path::{Path, PathBuf};

const AXES: [&str; 6] = ["x", "y", "z", "θx", "θy", "θz"];

fn chart<'a>(title: &'a str, y_label: &'a str, series: &'a [Series]) -> Chart<'a> {
    Chart { title, x_label: "iteration", y_label, series, segments: &[], markers: &[], equal_aspect: false }
}

/// Writes the per-case figures into `dir`; returns their paths.
pub fn case_figures(run: &CaseRun, limits: &JointLimits, dir: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let mut written = Vec::new();
    let h = &run.history;
    let case = run.facts.case;
    for (group, rows) in &h.weights {
        if group == "pbvs" {
            continue;
        }
        let count = rows.first().map_or(0, Vec::len);
        let mut series: Vec<Series> = (0..count)
            .map(|r| {
                let weight = || rows.iter().map(|w| w.get(r).copied().unwrap_or(0.0));
                // The six joints are named in the legend when they weigh; the 24 or 60 image
                // coordinates would only crowd it.
                let label =
                    if group == "joints" && weight().any(|w| w != 0.0) { format!("q{}", r + 1) } else { String::new() };
                Series::vs_iteration(label, weight())
            })
            .collect();
        series.push(Series::vs_iteration("adaptive gain λ", h.lambda.iter().copied()));
        let path = dir.join(format!("weights_{group}.png"));
        let title = format!("case {case}: {group} weights and λ");
        line_chart(&path, &chart(&title, "weight", &series))?;
        written.push(path);
    }
    let per_axis = |values: &[nalgebra::Vector6<f64>], scale: f64, units: [&str; 2]| -> Vec<Series> {
        (0..6)
            .map(|k| {
                let unit = if k < 3 { units[0] } else { units[1] };
                Series::vs_iteration(
                    format!("{} ({unit})", AXES[k]),
                    values.iter().map(|v| v[k] * if k < 3 { scale } else { 1.0 }),
                )
            })
            .collect()
    };
    let velocity = per_axis(&h.camera_velocity, 100.0, ["cm/s", "rad/s"]);
    let path = dir.join("camera_velocity.png");
    line_chart(&path, &chart(&format!("case {case}: camera velocity"), "velocity", &velocity))?;
    written.push(path);
    let error: Vec<Series> = (0..6)
        .map(|k| {
            let (unit, scale) = if k < 3 { ("cm", 100.0) } else { ("deg", 180.0 / std::f64::consts::PI) };
            Series::vs_iteration(format!("{} ({unit})", AXES[k]), h.pbvs_error.iter().map(|e| e[k] * scale))
        })
        .collect();
    let path = dir.join("pbvs_error.png");
    line_chart(&path, &chart(&format!("case {case}: PBVS error"), "error", &error))?;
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
