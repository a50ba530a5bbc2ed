//! The paper's figures from a run's history: weights with the adaptive gain (Figs 14a, 15a–b,
//! 18), camera velocity, PBVS error and joints within their limits (Figs 14b, 15c, 19), and the
//! camera paths of all cases (Fig. 20), seen from the eye-to-hand camera and in 3D.
//!
//! A figure's title is in words with the paper's figure number when the paper draws it (§V's
//! experiment, PBVS positioning), or the title the scenario's `[figures]` table gives it.

use super::run::CaseRun;
use crate::plot::{chart_and_view, line_chart, stacked_charts, Chart, Chart3, Colour, PlotError, Series, Series3};
use crate::world::robot::JointLimits;
use crate::world::scene::Scene;
use nalgebra::Point3;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The joints' colours in the paper's order (q1 blue, q2 green, q3 red, then cyan, magenta,
/// olive): "joint 2 (green)" in Figs 14–15, "h3 (red)" in Fig. 7.
const JOINT_COLOURS: [Colour; 6] =
    [(31, 80, 220), (30, 160, 40), (214, 39, 40), (0, 190, 210), (200, 50, 200), (170, 160, 0)];

pub use super::config::CASE_FIGURES;

/// How the figures are titled.
#[derive(Debug, Clone, Copy)]
pub struct Titles<'a> {
    /// The run is §V's experiment (PBVS positioning): its figures carry the paper's numbers.
    pub paper_experiment: bool,
    /// Titles given by the scenario, by figure file stem ([`CASE_FIGURES`]).
    pub given: &'a BTreeMap<String, String>,
}

/// The paper's number of the figure `stem` of `case` in §V, when the paper draws it.
fn paper_number(case: u8, stem: &str) -> Option<&'static str> {
    Some(match (case, stem) {
        (1, "weights_eye_in_hand") => "Fig. 14a",
        (1, "joints") => "Fig. 14b",
        (2, "weights_eye_in_hand") => "Fig. 15a",
        (2, "weights_eye_to_hand") => "Fig. 15b",
        (2, "joints") => "Fig. 15c",
        (3, "weights_eye_in_hand") => "Fig. 18a",
        (3, "weights_eye_to_hand") => "Fig. 18b",
        (3, "weights_joints") => "Fig. 18c",
        (3, "camera_velocity") => "Fig. 19a",
        (3, "pbvs_error") => "Fig. 19b",
        (3, "joints") => "Fig. 19c",
        _ => return None,
    })
}

/// What the figure `stem` shows, in words.
fn subject(stem: &str) -> String {
    match stem {
        "weights_eye_in_hand" => "eye-in-hand visibility weights".into(),
        "weights_eye_to_hand" => "eye-to-hand visibility weights".into(),
        "weights_joints" => "joint-limit weights".into(),
        "camera_velocity" => "camera velocity".into(),
        "pbvs_error" => "PBVS error".into(),
        "joints" => "joint positions in their experiment range".into(),
        other => other.replace('_', " "),
    }
}

impl Titles<'_> {
    /// "Fig. 18a: eye-in-hand visibility weights, case 3", or the scenario's title, or without a
    /// number when the paper does not draw it.
    pub fn title(&self, case: u8, stem: &str) -> String {
        if let Some(given) = self.given.get(stem) {
            return given.clone();
        }
        match paper_number(case, stem).filter(|_| self.paper_experiment) {
            Some(number) => format!("{number}: {}, case {case}", subject(stem)),
            None => format!("{}, case {case} (not drawn in the paper)", capitalised(&subject(stem))),
        }
    }
}

fn capitalised(text: &str) -> String {
    let mut chars = text.chars();
    chars.next().map_or_else(String::new, |c| c.to_uppercase().chain(chars).collect())
}

fn chart<'a>(title: &'a str, y_label: &'a str, series: &'a [Series]) -> Chart<'a> {
    Chart::new(title, "iteration", y_label, series)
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

/// How many of a group's rows the legend names when it cannot name them all: those that peak
/// highest.
const NAMED_PEAKS: usize = 5;

/// Significant digits enough to tell a small peak from 0 (`0.040`, not `0.0`).
fn weight_text(w: f64) -> String {
    if w == 0.0 {
        "0".into()
    } else if w.abs() >= 10.0 {
        format!("{w:.1}")
    } else if w.abs() >= 1e-3 {
        // Two significant digits.
        let decimals = (1.0 - w.abs().log10().floor()).max(0.0) as usize;
        format!("{w:.decimals$}")
    } else {
        format!("{w:.1e}")
    }
}

/// One series per row of a group's weights (`rows[k][r]`: row r at command k). The rows that
/// peak highest are named with their peak (Figs 14, 15, 18 comment on them), all of them when
/// at most `NAMED_PEAKS` + 1 (6) rise above 0; the others are drawn unnamed and described by the
/// returned text, for the legend's count ("peaking at 0.31 or less, 12 of them never above 0").
pub fn weight_series(group: &str, rows: &[Vec<f64>]) -> (Vec<Series>, String) {
    let count = rows.iter().map(Vec::len).max().unwrap_or(0);
    let value = |k: usize, r: usize| rows[k].get(r).copied().filter(|w| w.is_finite()).unwrap_or(0.0);
    // The first iteration of the highest value: what the legend says of the row.
    let peak =
        |r: usize| (0..rows.len()).fold((0, 0.0), |best, k| if value(k, r) > best.1 { (k, value(k, r)) } else { best });
    let mut by_peak: Vec<usize> = (0..count).filter(|&r| peak(r).1 > 0.0).collect();
    by_peak.sort_by(|&a, &b| peak(b).1.total_cmp(&peak(a).1));
    let named = if by_peak.len() <= NAMED_PEAKS + 1 { by_peak.len() } else { NAMED_PEAKS };
    let (named, rest) = by_peak.split_at(named);
    let series = (0..count)
        .map(|r| {
            let label = if named.contains(&r) {
                let (at, w) = peak(r);
                format!("{} (peak {} at iteration {at})", row_name(group, r), weight_text(w))
            } else {
                String::new()
            };
            let series = Series::vs_iteration(label, (0..rows.len()).map(|k| value(k, r)));
            match JOINT_COLOURS.get(r) {
                Some(&colour) if group == "joints" && named.contains(&r) => series.coloured(colour),
                _ => series,
            }
        })
        .collect();
    let never = count - named.len() - rest.len();
    let others = match (rest.first(), never) {
        (Some(&highest), 0) => format!("peaking at {} or less", weight_text(peak(highest).1)),
        (Some(&highest), n) => {
            format!("peaking at {} or less, {n} of them never above 0", weight_text(peak(highest).1))
        }
        (None, _) => "never above 0".into(),
    };
    (series, others)
}

/// The black of Fig. 18's adaptive gain.
const GAIN_COLOUR: Colour = (0, 0, 0);

/// Writes the per-case figures into `dir`; returns their paths.
pub fn case_figures(
    run: &CaseRun,
    limits: &JointLimits,
    titles: &Titles,
    dir: &Path,
) -> Result<Vec<PathBuf>, PlotError> {
    let mut written = Vec::new();
    let h = &run.history;
    let case = run.facts.case;
    let lambda = [Series::vs_iteration("adaptive gain λ (eq 50)", h.lambda.iter().copied()).coloured(GAIN_COLOUR)];
    let alpha = [Series::vs_iteration("escape factor α (Algorithm 1)", h.alpha.iter().copied())];
    let escaped = h.alpha.iter().any(|&a| a != 1.0);
    for (group, rows) in &h.weights {
        // The positioning task's weights are hᵗ = 1 throughout.
        if group == "pbvs" || group == crate::tasks::IMAGE_POINTS_TASK {
            continue;
        }
        let (series, others) = weight_series(group, rows);
        let stem = format!("weights_{group}");
        let title = titles.title(case, &stem);
        let black = if title.starts_with("Fig. 18") { ", black in Fig. 18" } else { "" };
        let gain_title = format!("adaptive gain λ (eq 50), case {case}{black}");
        let alpha_title = "escape factor α of Algorithm 1 (eq 46–47)".to_string();
        // Weights, λ and α: three units, three axes.
        let mut charts = vec![Chart { others: &others, include_zero: true, ..chart(&title, "weight", &series) }];
        charts.push(Chart { include_zero: true, ..chart(&gain_title, "λ (1/s)", &lambda) });
        if escaped {
            charts.push(chart(&alpha_title, "α", &alpha));
        }
        let path = dir.join(format!("{stem}.png"));
        stacked_charts(&path, &charts)?;
        written.push(path);
    }
    // Translation and rotation on their own axes: their units differ.
    let split = |values: &[nalgebra::Vector6<f64>], scale: [f64; 2], names: [&str; 6]| -> [Vec<Series>; 2] {
        [0, 1].map(|part| {
            (0..3)
                .map(|k| {
                    let axis = 3 * part + k;
                    Series::vs_iteration(names[axis], values.iter().map(|v| v[axis] * scale[part]))
                })
                .collect()
        })
    };
    let degrees = 180.0 / std::f64::consts::PI;
    let [v, w] = split(&h.camera_velocity, [100.0, degrees], ["vx", "vy", "vz", "ωx", "ωy", "ωz"]);
    let path = dir.join("camera_velocity.png");
    let title = titles.title(case, "camera_velocity");
    let (t1, t2) = (format!("{title}: translation v"), format!("{title}: rotation ω"));
    stacked_charts(&path, &[chart(&t1, "cm/s", &v), chart(&t2, "deg/s", &w)])?;
    written.push(path);
    let [t, r] = split(&h.pbvs_error, [100.0, degrees], ["tx", "ty", "tz", "θux", "θuy", "θuz"]);
    let path = dir.join("pbvs_error.png");
    let title = titles.title(case, "pbvs_error");
    let (t1, t2) = (format!("{title}: translation c*t_c"), format!("{title}: rotation θu"));
    stacked_charts(&path, &[chart(&t1, "cm", &t), chart(&t2, "deg", &r)])?;
    written.push(path);
    // Joints normalized to their experiment range: the limits are the lines 0 and 1.
    let joints: Vec<Series> = (0..6)
        .map(|j| {
            let (lo, hi) = (limits.lower[j], limits.upper[j]);
            Series::vs_iteration(format!("q{}", j + 1), h.q.iter().map(|q| (q[j] - lo) / (hi - lo)))
                .coloured(JOINT_COLOURS[j])
        })
        .collect();
    let n = h.q.len().max(1) as f64;
    let bounds = [[(0.0, 0.0), (n, 0.0)], [(0.0, 1.0), (n, 1.0)]];
    let path = dir.join("joints.png");
    let title = titles.title(case, "joints");
    line_chart(
        &path,
        &Chart {
            segments: &bounds,
            segments_label: "experiment limits (0: lower, 1: upper)",
            ..chart(&title, "(q − lower) / (upper − lower)", &joints)
        },
    )?;
    written.push(path);
    Ok(written)
}

/// Fig. 20's colours: PBVS cyan, case 1 blue, case 2 green, case 3 red.
fn case_colour(case: u8) -> Option<Colour> {
    [(0, 190, 210), (31, 80, 220), (30, 160, 40), (214, 39, 40)].get(usize::from(case)).copied()
}

/// Fig. 20: the camera paths of every run, on the left projected in the eye-to-hand image
/// (pixels, v down the page as in the image), zoomed on the paths, which cover a small part of
/// the image; on the right in 3D in the base frame (metres), from the viewpoint that sets them
/// farthest apart. Runs each of its own case are named and coloured by case as in the paper
/// (PBVS cyan, case 1 blue, case 2 green, case 3 red); runs sharing a case (the laws of
/// `cservo compare`) by their law.
pub fn trajectories(runs: &[CaseRun], scene: &Scene, path: &Path) -> Result<(), PlotError> {
    let camera = &scene.eye_to_hand;
    let c2_m_f = scene.f_m_c2.truth.inverse();
    let by_case = runs.iter().enumerate().all(|(k, run)| runs[..k].iter().all(|r| r.facts.case != run.facts.case));
    let label = |run: &CaseRun| {
        if by_case {
            format!("case {}: {}", run.facts.case, run.facts.description)
        } else {
            run.facts.method.clone()
        }
    };
    let colour = |run: &CaseRun| if by_case { case_colour(run.facts.case) } else { None };
    let series: Vec<Series> = runs
        .iter()
        .map(|run| Series {
            label: label(run),
            points: run
                .history
                .camera_position
                .iter()
                .filter_map(|p| camera.intrinsics.project(&(c2_m_f * Point3::from(*p)).coords))
                .map(|px| (px.x, -px.y))
                .collect(),
            colour: colour(run),
        })
        .collect();
    // Up the page is away from the object (the gantry's base z points down, towards the
    // table): (x, ±z, y) in the view's (x, up, depth).
    let object_below = runs
        .first()
        .and_then(|run| run.history.camera_position.first())
        .is_some_and(|start| scene.f_m_o.translation.vector.z > start.z);
    let up = if object_below { -1.0 } else { 1.0 };
    let paths: Vec<Series3> = runs
        .iter()
        .map(|run| Series3 {
            label: label(run),
            points: run.history.camera_position.iter().map(|p| (p.x, up * p.z, p.y)).collect(),
            colour: colour(run),
        })
        .collect();
    let markers: Vec<(f64, f64)> = series.iter().filter_map(|s| s.points.first().copied()).take(1).collect();
    let start: Vec<(f64, f64, f64)> = paths.iter().filter_map(|s| s.points.first().copied()).take(1).collect();
    let (width, height) = (camera.width, camera.height);
    // Fig. 20 is the cases' paths; the laws of `cservo compare` have no figure in the paper.
    let (title, title_3d) = if by_case {
        ("Fig. 20: camera paths seen by the eye-to-hand camera", "Fig. 20, in 3D: camera paths in the base frame")
    } else {
        ("Camera paths of the laws seen by the eye-to-hand camera", "Camera paths of the laws in 3D, base frame")
    };
    let u_label = format!("u (px; the image is {width} × {height}, zoomed on the paths)");
    chart_and_view(
        path,
        &Chart {
            title,
            x_label: &u_label,
            y_label: "v (px)",
            series: &series,
            segments: &[],
            segments_label: "",
            markers: &markers,
            markers_label: "start",
            others: "",
            equal_aspect: true,
            include_zero: false,
            y_negated: true,
            mark_ends: true,
        },
        &Chart3 {
            title: title_3d,
            axis_labels: ["x (m)", if object_below { "−z (m)" } else { "z (m)" }, "y (m)"],
            series: &paths,
            markers: &start,
            markers_label: "start",
            mark_ends: true,
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::legend;

    /// 24 rows as in the eye-in-hand group: 3 rise high, 9 rise a little, 12 stay 0, one (row 6)
    /// is high only at the start.
    fn synthetic_rows() -> Vec<Vec<f64>> {
        (0..50)
            .map(|k| {
                (0..24)
                    .map(|r| match r {
                        0..=2 => (r + 1) as f64 * (k as f64 / 10.0),
                        6 if k < 3 => 2.0,
                        3..=11 => 0.01 * r as f64,
                        _ => 0.0,
                    })
                    .collect()
            })
            .collect()
    }

    #[test]
    fn legend_names_every_series_or_counts_the_rest() {
        let rows = synthetic_rows();
        let (series, others) = weight_series("eye_in_hand", &rows);
        assert_eq!(series.len(), 24);
        let chart = Chart { others: &others, ..Chart::new("t", "iteration", "weight", &series) };
        let entries = legend(&chart);
        let named = series.iter().filter(|s| !s.label.is_empty()).count();
        assert_eq!(named, NAMED_PEAKS);
        let count = entries.last().map(|e| e.label.clone()).unwrap_or_default();
        assert_eq!(count, format!("+ {} others {others}", 24 - named));
        assert_eq!(others, "peaking at 0.10 or less, 12 of them never above 0");
        // The highest peaks are named, with their value and where it is reached: row 6's start.
        let label = |r: usize| series[r].label.as_str();
        assert_eq!(label(2), "node 1 x (peak 14.7 at iteration 49)");
        assert_eq!(label(6), "node 3 x (peak 2.0 at iteration 0)");
        assert!(label(10).is_empty());
    }

    #[test]
    fn every_row_named_when_few_rise() {
        // Fig. 7's joints: 5 of 6 rows rise, one by a hundredth; all 5 are named with their peak.
        let rows: Vec<Vec<f64>> =
            (0..20).map(|k| vec![0.0, 0.3, 0.5 * k as f64, 0.04, 0.7, if k == 10 { 0.01 } else { 0.0 }]).collect();
        let (series, others) = weight_series("joints", &rows);
        let names: Vec<&str> = series.iter().map(|s| s.label.as_str()).collect();
        assert_eq!(
            names,
            [
                "",
                "q2 (peak 0.30 at iteration 0)",
                "q3 (peak 9.5 at iteration 19)",
                "q4 (peak 0.040 at iteration 0)",
                "q5 (peak 0.70 at iteration 0)",
                "q6 (peak 0.010 at iteration 10)",
            ]
        );
        assert_eq!(others, "never above 0");
        let chart = Chart { others: &others, ..Chart::new("t", "iteration", "weight", &series) };
        assert_eq!(legend(&chart).last().map(|e| e.label.as_str()), Some("+ 1 other never above 0"));
    }

    #[test]
    fn titles_carry_the_paper_numbers() {
        let given = BTreeMap::new();
        let paper = Titles { paper_experiment: true, given: &given };
        assert_eq!(paper.title(3, "weights_eye_in_hand"), "Fig. 18a: eye-in-hand visibility weights, case 3");
        assert_eq!(paper.title(2, "joints"), "Fig. 15c: joint positions in their experiment range, case 2");
        assert_eq!(
            paper.title(0, "joints"),
            "Joint positions in their experiment range, case 0 (not drawn in the paper)"
        );
        let other = Titles { paper_experiment: false, given: &given };
        assert!(!other.title(3, "weights_joints").contains("Fig."));
        let given = BTreeMap::from([("joints".to_string(), "Fig. 7a: joint positions".to_string())]);
        assert_eq!(Titles { paper_experiment: false, given: &given }.title(3, "joints"), "Fig. 7a: joint positions");
    }
}
