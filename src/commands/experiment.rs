//! `cservo experiment`: the cases of §V in closed loop, with their records, figures and table.

use super::run_control;
use crate::closed_loop::{LoopError, Perception, PerceptionMode};
use crate::experiment::config::{Experiment, ExperimentConfigError};
use crate::experiment::figures::{case_figures, trajectories};
use crate::experiment::run::{run_case, CaseRun, Outputs};
use crate::plot::PlotError;
use crate::render::frames::FrameWriter;
use crate::tasks::Case;
use crate::world::conditions::{parse_noise_sigma, CalibrationErrorSize, Conditions};
use crate::world::scenario::{Scenario, ScenarioError};
use crate::world::scene::Scene;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// `cservo experiment`: its command-line arguments.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// 0, 1, 2, 3 or all.
    #[arg(long, default_value = "all", value_parser = parse_cases)]
    pub case: Cases,
    /// Experiment file (TOML).
    #[arg(long, default_value_os_t = default_scenario())]
    pub scenario: PathBuf,
    /// Rendered images with tracking, or the analytic (ideal) values; default: the file's.
    #[arg(long, value_enum)]
    pub perception: Option<PerceptionMode>,
    /// Output folder: DIR/caseN/{log.jsonl,summary.json,*.png,frames/,views.avi}, DIR/trajectories.png,
    /// DIR/cases.md.
    #[arg(long, default_value = "out/experiment")]
    pub out: PathBuf,
    /// With image perception: an annotated PNG of both views every this many iterations.
    #[arg(long, default_value_t = 20)]
    pub frame_every: usize,
    /// Rough calibration MM,DEG: the world file's calibration errors of cMo2 and fMc2,
    /// rescaled to this size (the paper's is 10,2; at most 1000 mm and 180°).
    #[arg(long, value_name = "MM,DEG", allow_hyphen_values = true)]
    pub calibration_error: Option<CalibrationErrorSize>,
    /// Image noise, standard deviation in gray levels, in [0, 255] (both cameras; the paper's σ = 2).
    #[arg(long, value_name = "SIGMA", allow_hyphen_values = true, value_parser = parse_noise_sigma)]
    pub noise: Option<f64>,
    /// Seed of the image noise.
    #[arg(long)]
    pub noise_seed: Option<u64>,
}

/// The cases asked for on the command line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Cases(pub Vec<Case>);

/// `0`..`3` or `all`.
fn parse_cases(text: &str) -> Result<Cases, String> {
    if text == "all" {
        return Ok(Cases(Case::ALL.to_vec()));
    }
    text.parse::<u8>()
        .ok()
        .and_then(Case::from_number)
        .map(|c| Cases(vec![c]))
        .ok_or_else(|| format!("expected 0, 1, 2, 3 or all, not `{text}`"))
}

/// Runs `cservo experiment` and prints the table of the cases.
pub fn main(args: Args) -> Result<(), String> {
    run_control::catch_signals();
    let conditions =
        Conditions { calibration_error: args.calibration_error, noise_sigma: args.noise, seed: args.noise_seed };
    let request = ExperimentRequest {
        cases: args.case.0,
        scenario: args.scenario,
        perception: args.perception,
        out: args.out,
        frame_every: args.frame_every,
        conditions,
    };
    let (_, table) = run(&request).map_err(|e| e.to_string())?;
    print!("{table}");
    Ok(())
}

#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    #[error(transparent)]
    Config(#[from] ExperimentConfigError),
    #[error(transparent)]
    World(#[from] ScenarioError),
    #[error("case {case}: {source}")]
    Loop { case: u8, source: LoopError },
    #[error(transparent)]
    Plot(#[from] PlotError),
    #[error("output {path}: {message}")]
    Output { path: String, message: String },
}

pub struct ExperimentRequest {
    pub cases: Vec<Case>,
    pub scenario: PathBuf,
    /// Overrides the file's perception when given.
    pub perception: Option<PerceptionMode>,
    pub out: PathBuf,
    /// With images: one annotated PNG every this many iterations (the video has them all).
    pub frame_every: usize,
    /// Rough calibration and image noise over the world file.
    pub conditions: Conditions,
}

/// Runs the cases, writes `DIR/caseN/` (log, summary, figures), `DIR/trajectories.png` and
/// `DIR/cases.md`; returns the runs and the table.
pub fn run(request: &ExperimentRequest) -> Result<(Vec<CaseRun>, String), ExperimentError> {
    let experiment = Experiment::read(&request.scenario)?;
    let scenario = request
        .conditions
        .apply(&Scenario::read(&experiment.world_path)?, &experiment.world_path.display().to_string())?;
    let scene = Scene::from_scenario(&scenario)?;
    let mode = request.perception.unwrap_or(experiment.config.perception);
    let mut runs = Vec::new();
    for &case in &request.cases {
        let dir = request.out.join(format!("case{}", case.number()));
        let failed = |source| ExperimentError::Loop { case: case.number(), source };
        let mut perception =
            Perception::new(mode, &scenario, &scene, &experiment.perception_settings()).map_err(failed)?;
        // Annotated views exist only where images are rendered.
        let frames = match mode {
            PerceptionMode::Images => Some(
                FrameWriter::new(&dir, request.frame_every, true)
                    .map_err(|message| ExperimentError::Output { path: dir.display().to_string(), message })?,
            ),
            PerceptionMode::Ideal => None,
        };
        let outputs = Outputs { dir: &dir, frames, interrupted: &|| run_control::interrupted().is_some() };
        let run = run_case(&experiment, &scenario, &scene, case, &mut perception, outputs, case == Case::Pbvs)
            .map_err(failed)?;
        case_figures(&run, &scenario.robot_settings().experiment_limits, &dir)?;
        runs.push(run);
    }
    trajectories(&runs, &scene, &request.out.join("trajectories.png"))?;
    let table = table(&runs);
    let path = request.out.join("cases.md");
    std::fs::write(&path, &table)
        .map_err(|e| ExperimentError::Output { path: path.display().to_string(), message: e.to_string() })?;
    Ok((runs, table))
}

fn optional(v: Option<usize>) -> String {
    v.map_or("—".to_owned(), |i| format!("iter {i}"))
}

/// The markdown table of the cases.
pub fn table(runs: &[CaseRun]) -> String {
    let mut out = String::from(
        "| case | features | converged | iterations | object left the eye-in-hand view | landmark left the eye-to-hand view | joint past its experiment limit | final error, true (measured) | max weights | stop reason |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for run in runs {
        let f = &run.facts;
        let joint = f.joint_limit_passed.map_or("—".to_owned(), |j| format!("q{} at iter {}", j.joint, j.iteration));
        let weights: Vec<String> =
            run.summary.constraints.iter().map(|(name, c)| format!("{name} {:.1}", c.max_weight)).collect();
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | {} | {} | {:.2} mm, {:.2}° ({:.2} mm, {:.2}°) | {} | {} |",
            f.case,
            f.description,
            if f.converged { "yes" } else { "no" },
            f.iterations,
            optional(f.object_left_view_at.or(f.object_lost_at)),
            optional(f.landmark_left_view_at),
            joint,
            f.final_translation_error_mm,
            f.final_rotation_error_deg,
            f.final_measured_translation_error_mm,
            f.final_measured_rotation_error_deg,
            if weights.is_empty() { "—".to_owned() } else { weights.join(", ") },
            f.stop_reason
        );
    }
    out
}

/// The default experiment file, next to the binary's data.
pub fn default_scenario() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenarios/experiment_default.toml")
}
