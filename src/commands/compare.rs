//! `cservo compare`: the default scenario driven by ViSP's own servo tasks, a velocity-damper QP
//! and the weighted law (cases 1–3), side by side.

use super::experiment::{draw_trajectories, error_mm_deg, or_dash, write_table, ExperimentError, FailedRow};
use super::run_control;
use crate::closed_loop::{Method, Perception, PerceptionMode};
use crate::experiment::config::Experiment;
use crate::experiment::run::{record_failure, run_method, CaseRun, Outputs};
use crate::record::{csv_text, RunEnd};
use crate::tasks::Case;
use crate::world::scenario::Scenario;
use crate::world::scene::Scene;
use std::fmt::Write as _;
use std::path::PathBuf;

/// `cservo compare`: its command-line arguments.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Experiment file (TOML): world, desired pose, controller and constraint settings.
    /// (Default: the default experiment, `data/scenarios/experiment_default.toml`, which the
    /// binary carries.)
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Rendered images with tracking, or the analytic (ideal) values; default: the file's.
    #[arg(long, value_enum)]
    pub perception: Option<PerceptionMode>,
    /// Output folder: DIR/METHOD/{log.jsonl,log_fields.json,summary.json}, DIR/compare.{md,csv},
    /// DIR/trajectories.png (docs/formats.md describes every file). It must be new or empty: a
    /// folder holding anything is refused, so two runs are never mixed (see --force).
    #[arg(long, default_value = "out/compare")]
    pub out: PathBuf,
    /// Replace the output of an earlier run in --out: the folder is emptied first, and only when
    /// cservo wrote it (it holds cservo's marker file); any other non-empty folder is refused.
    #[arg(long)]
    pub force: bool,
    /// No progress bar on stderr (it is drawn only when stderr is a terminal anyway).
    #[arg(long)]
    pub quiet: bool,
    #[command(flatten)]
    pub stall: super::stall::StallArgs,
}

/// Runs `cservo compare` and prints its table; the files are checked before `--out` is touched.
pub fn main(args: Args) -> Result<(), String> {
    run_control::catch_signals();
    let scenario = args.scenario.map_or_else(super::experiment::default_scenario, Ok)?;
    let request = CompareRequest { scenario, perception: args.perception, out: args.out };
    let mut loaded = load(&request).map_err(|e| e.to_string())?;
    loaded.experiment.stall = args.stall.settings();
    let inputs = [
        ("--scenario", request.scenario.as_path()),
        ("its world", &loaded.experiment.world_path),
        ("its object model", &loaded.scenario.object.model),
    ];
    run_control::prepare_out(&request.out, args.force, &inputs)?;
    let (_, table) = run_loaded(&request, &loaded, !args.quiet).map_err(|e| e.to_string())?;
    super::print_report(&table);
    Ok(())
}

pub struct CompareRequest {
    pub scenario: PathBuf,
    pub perception: Option<PerceptionMode>,
    pub out: PathBuf,
}

/// The methods compared, in table order.
pub const METHODS: [Method; 7] = [
    Method::VispPbvs,
    Method::VispPbvsJointLimits,
    Method::VispPbvsPoints,
    Method::DampedQp,
    Method::Weighted(Case::EyeInHandVisibility),
    Method::Weighted(Case::EyeToHandVisibility),
    Method::Weighted(Case::JointLimits),
];

/// Every constraint of case 3 held: object and landmark in view, joints inside their limits.
fn all_held(run: &CaseRun) -> bool {
    let f = &run.facts;
    f.object_lost_at.is_none()
        && f.object_left_view_at.is_none()
        && f.landmark_left_view_at.is_none()
        && f.joint_limit_passed.is_none()
}

/// The experiment file and its world, read and checked.
pub struct Loaded {
    pub experiment: Experiment,
    pub scenario: Scenario,
    pub scene: Scene,
    pub mode: PerceptionMode,
}

/// Reads and checks every file of the request (nothing is written).
pub fn load(request: &CompareRequest) -> Result<Loaded, ExperimentError> {
    let experiment = Experiment::read(&request.scenario)?;
    let (scenario, scene) = Scene::load(&experiment.world_path)?;
    let mode = request.perception.unwrap_or(experiment.config.perception);
    Ok(Loaded { experiment, scenario, scene, mode })
}

/// Runs every method; writes `DIR/METHOD/`, `DIR/compare.md`, `DIR/compare.csv` and
/// `DIR/trajectories.png`.
pub fn run(request: &CompareRequest) -> Result<(Vec<CaseRun>, String), ExperimentError> {
    run_loaded(request, &load(request)?, false)
}

/// [`run`] on what [`load`] read, with a progress bar on stderr when `progress`. A signal or a
/// failure stops the method running (its summary says so) and the ones after it; the tables
/// list every method that ran with how it ended.
pub fn run_loaded(
    request: &CompareRequest,
    loaded: &Loaded,
    progress: bool,
) -> Result<(Vec<CaseRun>, String), ExperimentError> {
    let Loaded { experiment, scenario, scene, mode } = loaded;
    let mut runs = Vec::new();
    let mut failure = None;
    for method in METHODS {
        if run_control::interrupted().is_some() {
            break;
        }
        let dir = request.out.join(method.slug());
        let failed = |source| ExperimentError::Method { method: method.name(), source };
        let outcome = match Perception::new(*mode, scenario, scene, &experiment.perception_settings()) {
            Ok(mut perception) => {
                let outputs = Outputs {
                    dir: &dir,
                    frames: None,
                    streams: None,
                    interrupted: &run_control::interrupted_by,
                    progress,
                };
                run_method(experiment, scenario, scene, method, &mut perception, outputs, false).map_err(failed)
            }
            Err(source) => {
                let cause = source.to_string();
                record_failure(&dir, method, Some(*mode), scenario, &cause).map_err(failed)?;
                Err(failed(source))
            }
        };
        match outcome {
            Ok(run) => {
                let stopped = run.facts.end != RunEnd::Completed;
                runs.push(run);
                if stopped {
                    break;
                }
            }
            Err(error) => {
                let row = FailedRow { label: method.slug(), description: method.name(), cause: error.to_string() };
                failure = Some((row, error));
                break;
            }
        }
    }
    let failed_row = failure.as_ref().map(|(row, _)| row);
    let (markdown, csv) = tables(&runs, failed_row);
    let written = write_table(&request.out.join("compare.md"), &markdown)
        .and_then(|()| write_table(&request.out.join("compare.csv"), &csv))
        .and_then(|()| draw_trajectories(&runs, scene, &request.out));
    match failure {
        Some((_, error)) => Err(error),
        None => written.map(|()| (runs, markdown)),
    }
}

/// `compare.md` (for people: mm, degrees, µs) and `compare.csv` (SI: m, rad, s; pixels).
fn tables(runs: &[CaseRun], failed: Option<&FailedRow>) -> (String, String) {
    let mut markdown = String::from(
        "| law | method | status | converged | iterations | final error | min margin eye-in-hand (px) | min margin eye-to-hand (px) | min margin joints (m or rad) | every constraint held | law time per step (µs) |\n|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut csv = String::from(
        "law,status,converged,iterations,final_translation_error_m,final_rotation_error_rad,eye_in_hand_min_margin_px,eye_to_hand_min_margin_px,joint_min_margin,constraints_held,mean_law_s,stop_reason\n",
    );
    let number = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:.6e}"));
    for run in runs {
        let f = &run.facts;
        let status = match &f.end {
            RunEnd::Completed => "completed",
            RunEnd::Interrupted(_) => "interrupted",
            RunEnd::Failed(_) => "failed",
        };
        let _ = writeln!(
            markdown,
            "| {} | {} | {} | {} | {} | {} | {:.1} | {:.1} | {:.4} | {} | {} |",
            f.law,
            f.method,
            f.end.describe(),
            if f.converged { "yes" } else { "no" },
            f.iterations,
            error_mm_deg(f.final_translation_error_m, f.final_rotation_error_rad),
            f.eye_in_hand_min_margin_px,
            f.eye_to_hand_min_margin_px,
            f.joint_min_margin,
            if all_held(run) { "yes" } else { "no" },
            or_dash(f.mean_law_s, |s| format!("{:.1}", 1e6 * s)),
        );
        let _ = writeln!(
            csv,
            "{},{status},{},{},{},{},{:.3},{:.3},{:.6e},{},{},{}",
            f.law,
            f.converged,
            f.iterations,
            number(f.final_translation_error_m),
            number(f.final_rotation_error_rad),
            f.eye_in_hand_min_margin_px,
            f.eye_to_hand_min_margin_px,
            f.joint_min_margin,
            all_held(run),
            number(f.mean_law_s),
            csv_text(&f.stop_reason)
        );
    }
    if let Some(row) = failed {
        let _ = writeln!(
            markdown,
            "| {} | {} | failed: {} | no | — | — | — | — | — | — | — |",
            row.label,
            row.description,
            row.cause.replace('|', "\\|")
        );
        let _ = writeln!(csv, "{},failed,false,,,,,,,,,{}", row.label, csv_text(&row.cause));
    }
    (markdown, csv)
}
