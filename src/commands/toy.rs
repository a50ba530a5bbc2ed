//! `cservo toy`: the 2D point robot of the paper. Each variant of the scenario runs into
//! `DIR/<variant>/` (`log.jsonl`, `summary.json`, `weights.png`); `DIR/trajectory.png` shows
//! all variants with the walls.

use crate::plot::{line_chart, Chart, PlotError, Series};
use crate::record::{RecordError, RunRecorder, Summary};
use crate::toy::{run, Scenario, ScenarioError, StopReason, ToyError};
use serde_json::{json, Map};
use std::path::{Path, PathBuf};

/// `cservo toy`: its command-line arguments.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario TOML (see data/scenarios/toy_*.toml).
    #[arg(long)]
    pub scenario: PathBuf,
    /// Output folder: DIR/<variant>/{log.jsonl,summary.json,weights.png}, DIR/trajectory.png.
    #[arg(long, default_value = "out/toy")]
    pub out: PathBuf,
}

/// Runs `cservo toy` and prints one line per variant.
pub fn main(args: Args) -> Result<(), String> {
    let report = run_scenario(&args.scenario, &args.out).map_err(|e| e.to_string())?;
    for v in &report.variants {
        let s = &v.summary;
        let constraints: Vec<String> = s
            .constraints
            .iter()
            .map(|(g, c)| {
                format!(
                    "{g}: max weight {:.3}, min margin {:.3}, {} violations",
                    c.max_weight, c.min_margin, c.violations
                )
            })
            .collect();
        println!(
            "{}: {} after {} iterations ({}); {}",
            v.name,
            s.stop_reason,
            s.iterations,
            constraints.join("; "),
            v.dir.display()
        );
    }
    for e in &report.plot_errors {
        eprintln!("cservo: plot skipped: {e}");
    }
    Ok(())
}

#[derive(Debug, thiserror::Error)]
pub enum ToyCommandError {
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    #[error("variant `{variant}`: {source}")]
    Run { variant: String, source: ToyError },
    #[error(transparent)]
    Record(#[from] RecordError),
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

pub fn run_scenario(scenario_path: &Path, out: &Path) -> Result<ToyReport, ToyCommandError> {
    let scenario = Scenario::read(scenario_path)?;
    let mut variants = Vec::new();
    let mut plot_errors = Vec::new();
    let mut paths = Vec::new();
    for variant in &scenario.variants {
        let dir = out.join(&variant.name);
        let mut recorder = RunRecorder::create(&dir)?;
        let toy = run(&scenario, variant, Some(&mut recorder))
            .map_err(|source| ToyCommandError::Run { variant: variant.name.clone(), source })?;
        let last = toy.iterations.last();
        let mut extra = Map::new();
        extra.insert("variant".into(), json!(variant.name));
        extra.insert("final_position".into(), json!([toy.final_position.x, toy.final_position.y]));
        extra.insert("final_weighted_error".into(), json!(last.map_or(0.0, |l| l.weighted_error_norm)));
        let summary = recorder.finish(toy.stop == StopReason::Converged, toy.stop.as_str(), extra)?;
        let walls = scenario.walls.len();
        let mut series: Vec<Series> = (0..walls)
            .map(|k| Series::vs_iteration(format!("h wall {k}"), toy.iterations.iter().map(|i| i.wall_weights[k])))
            .collect();
        series.push(Series::vs_iteration("lambda", toy.iterations.iter().map(|i| i.lambda)));
        series.push(Series::vs_iteration("alpha", toy.iterations.iter().map(|i| i.alpha)));
        let title = format!("{}: weights", variant.name);
        let chart = Chart {
            title: &title,
            x_label: "iteration",
            y_label: "",
            series: &series,
            segments: &[],
            markers: &[],
            equal_aspect: false,
        };
        if let Err(e) = line_chart(&dir.join("weights.png"), &chart) {
            plot_errors.push(e);
        }
        paths.push(Series {
            label: variant.name.clone(),
            points: toy.iterations.iter().map(|i| (i.position.x, i.position.y)).collect(),
        });
        variants.push(VariantReport { name: variant.name.clone(), dir, summary });
    }
    let segments: Vec<[(f64, f64); 2]> =
        scenario.walls.iter().map(|w| [(w.from[0], w.from[1]), (w.to[0], w.to[1])]).collect();
    let goals: Vec<(f64, f64)> = std::iter::once(scenario.goal)
        .chain(scenario.variants.iter().filter_map(|v| v.goal))
        .map(|g| (g[0], g[1]))
        .collect();
    let chart = Chart {
        title: "trajectory",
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
