//! `cservo toy`: the 2D point robot of the paper. Each variant of a robot scenario runs into
//! `DIR/VARIANT/` (`log.jsonl`, `summary.json`, `weights.png`); `DIR/trajectory.png` shows
//! all variants with the walls. A weight-curve scenario (Fig. 6) writes `DIR/weights.png` and
//! `DIR/curve.csv`.

use crate::control::{Gain, Weighting};
use crate::plot::{line_chart, Chart, PlotError, Series};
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
        super::run_control::prepare_out(out, force).map_err(ToyCommandError::Output)?;
    }
    Ok(match scenario {
        ToyScenario::Robot(scenario) => {
            let title = path.file_stem().map_or_else(|| "toy".into(), |s| s.to_string_lossy().into_owned());
            ToyOutput::Robot(run_robot(&scenario, &title, out)?)
        }
        ToyScenario::WeightCurve(curve) => ToyOutput::WeightCurve(draw_weight_curve(&curve, out)?),
    })
}

/// Reads a robot scenario at `path` and runs it into `out`.
pub fn run_scenario(path: &Path, out: &Path) -> Result<ToyReport, ToyCommandError> {
    let scenario = Scenario::read(path)?;
    let title = path.file_stem().map_or_else(|| "toy".into(), |s| s.to_string_lossy().into_owned());
    run_robot(&scenario, &title, out)
}

/// What a variant is, for the legends: its weighting, gain and escape.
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
    format!("{}: {weighting}, {gain}{escape}", variant.name)
}

/// The series a run's figures need, kept while it runs (at most `max_iterations` each).
struct Plotted {
    path: Vec<(f64, f64)>,
    weights: Vec<Vec<f64>>,
    lambda: Vec<f64>,
    alpha: Vec<f64>,
}

/// Runs every variant of `scenario` into `out/<variant>/`, then draws `out/trajectory.png`.
pub fn run_robot(scenario: &Scenario, title: &str, out: &Path) -> Result<ToyReport, ToyCommandError> {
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
        let mut series: Vec<Series> = scenario
            .walls
            .iter()
            .zip(kept.weights)
            .enumerate()
            .map(|(k, (w, h))| Series::vs_iteration(format!("h of wall {k}, {:?}–{:?}", w.from, w.to), h))
            .collect();
        series.push(Series::vs_iteration("gain λ", kept.lambda));
        series.push(Series::vs_iteration("escape factor α (Algorithm 1)", kept.alpha));
        let chart_title = format!("{}: wall weights, λ and α", describe(variant));
        let chart = Chart {
            title: &chart_title,
            x_label: "iteration",
            y_label: "h, λ, α",
            series: &series,
            segments: &[],
            markers: &[],
            equal_aspect: false,
        };
        if let Err(e) = line_chart(&dir.join("weights.png"), &chart) {
            plot_errors.push(e);
        }
        paths.push(Series { label: describe(variant), points: kept.path });
        variants.push(VariantReport { name: variant.name.clone(), dir, summary });
    }
    let segments: Vec<[(f64, f64); 2]> =
        scenario.walls.iter().map(|w| [(w.from[0], w.from[1]), (w.to[0], w.to[1])]).collect();
    let goals: Vec<(f64, f64)> = std::iter::once(scenario.goal)
        .chain(scenario.variants.iter().filter_map(|v| v.goal))
        .map(|g| (g[0], g[1]))
        .collect();
    let chart_title = format!("{title}: paths (walls in black, goals ×)");
    let chart = Chart {
        title: &chart_title,
        x_label: "x",
        y_label: "y",
        series: &paths,
        segments: &segments,
        markers: &goals,
        equal_aspect: true,
    };
    if let Err(e) = line_chart(&out.join("trajectory.png"), &chart) {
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
    std::fs::write(&csv, text).map_err(|e| io(&csv, e))?;

    let l = &curve.limits;
    let c = &curve.config;
    let middle = 0.5 * (l.lower + l.upper);
    // eq 12 grows to ∞ at the bounds: only what fits under `shown_weight` is drawn.
    let points = |keep: &dyn Fn(f64) -> bool, value: &dyn Fn(&WeightSample) -> f64| -> Vec<(f64, f64)> {
        samples.iter().filter(|p| keep(p.s)).map(|p| (p.s, value(p))).filter(|&(_, h)| h <= c.shown_weight).collect()
    };
    let series = [
        Series { label: "generic weight alone (eq 12)".into(), points: points(&|_| true, &|p| p.generic) },
        Series {
            label: format!(
                "C1, upper bound: μ h^min (eq 43), h^min = {}, in [s^s⁺, s^a⁺]; eq 12 beyond",
                c.upper_h_min
            ),
            points: points(&|s| s >= middle, &|p| p.weight),
        },
        Series {
            label: format!("C2, lower bound: μ h^min, h^min = {}, in [s^a⁻, s^s⁻]; eq 12 beyond", c.lower_h_min),
            points: points(&|s| s <= middle, &|p| p.weight),
        },
    ];
    let title = format!(
        "Fig. 6: h^c over s ∈ [{}, {}], activation [{}, {}], safe [{}, {}]",
        l.lower, l.upper, l.activation_lower, l.activation_upper, l.safe_lower, l.safe_upper
    );
    let chart = Chart {
        title: &title,
        x_label: "s",
        y_label: "h^c",
        series: &series,
        segments: &[],
        markers: &[],
        equal_aspect: false,
    };
    let plot_errors = line_chart(&out.join("weights.png"), &chart).err().into_iter().collect();
    Ok(CurveReport {
        curve: *curve,
        samples: samples.len(),
        at_activation_upper: curve.sample(l.activation_upper).weight,
        at_activation_lower: curve.sample(l.activation_lower).weight,
        csv,
        plot_errors,
    })
}
