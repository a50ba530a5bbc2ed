//! `cservo toy`: the 2D point robot of the paper. Each variant of a robot scenario runs into
//! `DIR/VARIANT/` (`log.jsonl`, `summary.json`, `weights.png`); `DIR/trajectory.png` shows
//! all variants with the walls. A weight-curve scenario (Fig. 6) writes `DIR/weights.png` and
//! `DIR/curve.csv`.

use crate::control::{Gain, Weighting};
use crate::plot::{line_chart, stacked_charts, Chart, PlotError, Series};
use crate::record::{RecordError, RunRecorder, Summary};
use crate::toy::{
    simulate, Scenario, ScenarioError, StopReason, ToyError, ToyScenario, Variant, WeightCurve, WeightSample,
};
use serde_json::{json, Map};
use std::path::{Path, PathBuf};

/// `cservo toy`: its command-line arguments.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario TOML (see data/scenarios/toy_*.toml).
    #[arg(long)]
    pub scenario: PathBuf,
    /// Output folder: DIR/VARIANT/{log.jsonl,summary.json,weights.png}, DIR/trajectory.png;
    /// for a weight curve DIR/{weights.png,curve.csv}.
    #[arg(long, default_value = "out/toy")]
    pub out: PathBuf,
    /// Replace an earlier output of cservo in --out (a folder cservo did not write is never
    /// emptied; without it a non-empty --out is refused).
    #[arg(long)]
    pub force: bool,
}

/// Runs `cservo toy` and prints one line per variant (or one for the weight curve).
pub fn main(args: Args) -> Result<(), String> {
    let plot_errors = match run_file_into(&super::defaults::shipped(&args.scenario)?, &args.out, Some(args.force))
        .map_err(|e| e.to_string())?
    {
        ToyOutput::Robot(report) => {
            for v in &report.variants {
                print_variant(v);
            }
            report.plot_errors
        }
        ToyOutput::WeightCurve(report) => {
            super::print_report(&format!(
                "weight curve: {} samples, h = {} at s^a⁺ = {} (C1) and {} at s^a⁻ = {} (C2), eq 12 beyond; {}\n",
                report.samples,
                report.at_activation_upper,
                report.curve.limits.activation_upper,
                report.at_activation_lower,
                report.curve.limits.activation_lower,
                report.csv.display()
            ));
            report.plot_errors
        }
    };
    for e in &plot_errors {
        super::run_control::warn(&format!("plot skipped: {e}"));
    }
    Ok(())
}

fn print_variant(v: &VariantReport) {
    let s = &v.summary;
    let constraints: Vec<String> = s
        .constraints
        .iter()
        .map(|(g, c)| {
            format!(
                "{g}: max weight {:.3}, min signed distance {:.3}, {} violations",
                c.max_weight, c.min_margin, c.violations
            )
        })
        .collect();
    super::print_report(&format!(
        "{}: {} after {} iterations ({}); {}\n",
        v.name,
        s.stop_reason,
        s.iterations,
        constraints.join("; "),
        v.dir.display()
    ));
}

#[derive(Debug, thiserror::Error)]
pub enum ToyCommandError {
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    #[error("variant `{variant}`: {source}")]
    Run { variant: String, source: ToyError },
    #[error(transparent)]
    Record(#[from] RecordError),
    #[error("{0}")]
    Output(String),
}

/// One variant's outcome.
#[derive(Debug, Clone)]
pub struct VariantReport {
    pub name: String,
    pub dir: PathBuf,
    pub summary: Summary,
}

#[derive(Debug)]
pub struct ToyReport {
    pub variants: Vec<VariantReport>,
    /// Plots not drawn (e.g. no font), with why.
    pub plot_errors: Vec<PlotError>,
}

/// What a weight-curve scenario wrote.
#[derive(Debug)]
pub struct CurveReport {
    pub curve: WeightCurve,
    pub samples: usize,
    /// h at s^a⁺ and s^a⁻ (the minimal weight's end of the step).
    pub at_activation_upper: f64,
    pub at_activation_lower: f64,
    pub csv: PathBuf,
    pub plot_errors: Vec<PlotError>,
}

#[derive(Debug)]
pub enum ToyOutput {
    Robot(ToyReport),
    WeightCurve(CurveReport),
}

/// Reads the scenario at `path` and runs it into `out`.
pub fn run_file(path: &Path, out: &Path) -> Result<ToyOutput, ToyCommandError> {
    run_file_into(path, out, None)
}

/// [`run_file`], readying `out` with the `--out` policy once the scenario is read (`Some(force)`).
fn run_file_into(path: &Path, out: &Path, force: Option<bool>) -> Result<ToyOutput, ToyCommandError> {
    let scenario = ToyScenario::read(path)?;
    if let Some(force) = force {
        super::run_control::prepare_out(out, force, &[("--scenario", path)]).map_err(ToyCommandError::Output)?;
    }
    Ok(match scenario {
        ToyScenario::Robot(scenario) => ToyOutput::Robot(run_robot(&scenario, out)?),
        ToyScenario::WeightCurve(curve) => ToyOutput::WeightCurve(draw_weight_curve(&curve, out)?),
    })
}

/// Reads a robot scenario at `path` and runs it into `out`.
pub fn run_scenario(path: &Path, out: &Path) -> Result<ToyReport, ToyCommandError> {
    run_robot(&Scenario::read(path)?, out)
}

/// What a variant is, for the legends: its weighting, gain and escape, and its own goal.
pub fn describe(variant: &Variant) -> String {
    let weighting = match variant.weighting {
        Weighting::Minimal => "minimal weight (eq 42–44)",
        Weighting::Generic => "generic weight (eq 12)",
    };
    let gain = match variant.settings.gain {
        Gain::Constant(lambda) => format!("constant λ = {lambda}"),
        Gain::Adaptive(a) => format!("adaptive λ (eq 50: {}, {}, {})", a.at_zero, a.at_infinity, a.slope_at_zero),
    };
    let escape = if variant.settings.escape.enabled { ", Algorithm 1" } else { "" };
    let goal = variant.goal.map_or_else(String::new, |g| format!(", goal ({}, {})", g[0], g[1]));
    format!("{weighting}, {gain}{escape}{goal}")
}

/// The series a run's figures need, kept while it runs (at most `max_iterations` each).
struct Plotted {
    path: Vec<(f64, f64)>,
    weights: Vec<Vec<f64>>,
    lambda: Vec<f64>,
    alpha: Vec<f64>,
}

/// `(x, y)` as the paper writes a point.
fn point_text(p: [f64; 2]) -> String {
    format!("({}, {})", p[0], p[1])
}

/// A variant's `weights.png`: the wall weights, then λ and α each on its own axis when they
/// vary (a constant one is said in the title).
fn draw_weights(scenario: &Scenario, variant: &Variant, kept: Plotted, path: &Path) -> Result<(), PlotError> {
    let walls: Vec<Series> = scenario
        .walls
        .iter()
        .zip(kept.weights)
        .enumerate()
        .map(|(k, (w, h))| Series::vs_iteration(format!("wall {k}, {} to {}", point_text(w.from), point_text(w.to)), h))
        .collect();
    let varies = |values: &[f64]| values.iter().any(|v| v != &values[0]);
    let constant = |name: &str, values: &[f64]| match values.first() {
        Some(v) if !varies(values) => format!(", {name} = {v} throughout"),
        _ => String::new(),
    };
    let head = scenario.figures.weights.clone().unwrap_or_else(|| "Weights of the walls".into());
    // With Algorithm 1 on, α staying 1 is worth saying; without it, α is 1 by definition.
    let alpha_note = if variant.settings.escape.enabled { constant("α", &kept.alpha) } else { String::new() };
    let title = format!("{head}: {}{alpha_note}", describe(variant));
    let lambda = [Series::vs_iteration("gain λ", kept.lambda.iter().copied())];
    let alpha = [Series::vs_iteration("escape factor α (Algorithm 1)", kept.alpha.iter().copied())];
    let mut charts = vec![Chart { include_zero: true, ..Chart::new(&title, "iteration", "weight h", &walls) }];
    if varies(&kept.lambda) {
        charts.push(Chart { include_zero: true, ..Chart::new("gain λ (eq 50)", "iteration", "λ (1/s)", &lambda) });
    }
    if varies(&kept.alpha) {
        charts.push(Chart::new("escape factor α of Algorithm 1", "iteration", "α", &alpha));
    }
    stacked_charts(path, &charts)
}

/// Runs every variant of `scenario` into `out/<variant>/`, then draws `out/trajectory.png`.
pub fn run_robot(scenario: &Scenario, out: &Path) -> Result<ToyReport, ToyCommandError> {
    let mut variants = Vec::new();
    let mut plot_errors = Vec::new();
    let mut paths = Vec::new();
    let walls = scenario.walls.len();
    for variant in &scenario.variants {
        // The name was checked to be one path component ([A-Za-z0-9_-]) and unique.
        let dir = out.join(&variant.name);
        let mut recorder = RunRecorder::create(&dir)?;
        let mut kept =
            Plotted { path: Vec::new(), weights: vec![Vec::new(); walls], lambda: Vec::new(), alpha: Vec::new() };
        let outcome = simulate(scenario, variant, Some(&mut recorder), |i| {
            kept.path.push((i.position.x, i.position.y));
            for (series, &h) in kept.weights.iter_mut().zip(&i.wall_weights) {
                series.push(h);
            }
            kept.lambda.push(i.lambda);
            kept.alpha.push(i.alpha);
        })
        .map_err(|source| ToyCommandError::Run { variant: variant.name.clone(), source })?;
        let mut extra = Map::new();
        extra.insert("variant".into(), json!(variant.name));
        extra.insert("final_position".into(), json!([outcome.final_position.x, outcome.final_position.y]));
        extra.insert("final_weighted_error".into(), json!(outcome.final_weighted_error));
        let summary = recorder.finish(outcome.stop == StopReason::Converged, outcome.stop.as_str(), extra)?;
        paths.push(Series::new(describe(variant), std::mem::take(&mut kept.path)));
        let weights = dir.join("weights.png");
        if let Err(e) = crate::plot::whole_png(&weights, |temporary| draw_weights(scenario, variant, kept, temporary)) {
            plot_errors.push(e);
        }
        variants.push(VariantReport { name: variant.name.clone(), dir, summary });
    }
    let segments: Vec<[(f64, f64); 2]> =
        scenario.walls.iter().map(|w| [(w.from[0], w.from[1]), (w.to[0], w.to[1])]).collect();
    let goals: Vec<(f64, f64)> = std::iter::once(scenario.goal)
        .chain(scenario.variants.iter().filter_map(|v| v.goal))
        .map(|g| (g[0], g[1]))
        .collect();
    let title = scenario.figures.trajectory.clone().unwrap_or_else(|| {
        let plural = if walls == 1 { "" } else { "s" };
        format!("Paths of the 2D point robot among {walls} wall{plural}, from {}", point_text(scenario.start))
    });
    let chart = Chart {
        segments: &segments,
        segments_label: "walls",
        markers: &goals,
        markers_label: if goals.len() == 1 { "goal" } else { "goals" },
        equal_aspect: true,
        mark_ends: true,
        ..Chart::new(&title, "x", "y", &paths)
    };
    if let Err(e) = whole_chart(&out.join("trajectory.png"), &chart) {
        plot_errors.push(e);
    }
    Ok(ToyReport { variants, plot_errors })
}

/// Fig. 6: writes `out/curve.csv` (s, weight, generic) and draws `out/weights.png`.
pub fn draw_weight_curve(curve: &WeightCurve, out: &Path) -> Result<CurveReport, ToyCommandError> {
    let io =
        |path: &Path, e: std::io::Error| RecordError::Io { path: path.display().to_string(), message: e.to_string() };
    std::fs::create_dir_all(out).map_err(|e| io(out, e))?;
    let samples = curve.curve();
    let csv = out.join("curve.csv");
    let mut text = String::from("s,weight,generic\n");
    for p in &samples {
        text.push_str(&format!("{},{},{}\n", p.s, p.weight, p.generic));
    }
    crate::record::write_whole(&csv, &text)?;

    let l = &curve.limits;
    let c = &curve.config;
    let middle = 0.5 * (l.lower + l.upper);
    // eq 12 grows to ∞ at the bounds: only what fits under `shown_weight` is drawn.
    let points = |keep: &dyn Fn(f64) -> bool, value: &dyn Fn(&WeightSample) -> f64| -> Vec<(f64, f64)> {
        samples.iter().filter(|p| keep(p.s)).map(|p| (p.s, value(p))).filter(|&(_, h)| h <= c.shown_weight).collect()
    };
    let series = [
        Series::new("generic weight alone (eq 12)", points(&|_| true, &|p| p.generic)),
        Series::new(
            format!("C1, upper bound: μ h^min (eq 43), h^min = {}, in [s^s⁺, s^a⁺]; eq 12 beyond", c.upper_h_min),
            points(&|s| s >= middle, &|p| p.weight),
        )
        .coloured((214, 39, 40)),
        Series::new(
            format!("C2, lower bound: μ h^min, h^min = {}, in [s^a⁻, s^s⁻]; eq 12 beyond", c.lower_h_min),
            points(&|s| s <= middle, &|p| p.weight),
        )
        .coloured((44, 160, 44)),
    ];
    let title = format!(
        "Fig. 6: weight of one feature over s ∈ [{}, {}], activation [{}, {}], safe [{}, {}]",
        l.lower, l.upper, l.activation_lower, l.activation_upper, l.safe_lower, l.safe_upper
    );
    let chart = Chart::new(&title, "s", "weight h^c", &series);
    let plot_errors = whole_chart(&out.join("weights.png"), &chart).err().into_iter().collect();
    Ok(CurveReport {
        curve: *curve,
        samples: samples.len(),
        at_activation_upper: curve.sample(l.activation_upper).weight,
        at_activation_lower: curve.sample(l.activation_lower).weight,
        csv,
        plot_errors,
    })
}

/// [`line_chart`] written whole (a temporary PNG renamed), its error as the plot's.
fn whole_chart(path: &Path, chart: &Chart) -> Result<(), crate::plot::PlotError> {
    crate::plot::whole_png(path, |temporary| line_chart(temporary, chart))
}
