//! `cservo compare`: the default scenario driven by ViSP's own servo tasks, a velocity-damper QP
//! and the weighted law (cases 1–3), side by side.

use super::experiment::ExperimentError;
use crate::closed_loop::{Method, Perception, PerceptionMode};
use crate::experiment::config::Experiment;
use crate::experiment::figures::trajectories;
use crate::experiment::run::{run_method, CaseRun, Outputs};
use crate::tasks::Case;
use crate::world::scene::Scene;
use std::fmt::Write as _;
use std::path::PathBuf;

/// `cservo compare`: its command-line arguments.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Experiment file (TOML).
    #[arg(long, default_value_os_t = super::experiment::default_scenario())]
    pub scenario: PathBuf,
    /// Rendered images with tracking, or the analytic (ideal) values; default: the file's.
    #[arg(long, value_enum)]
    pub perception: Option<PerceptionMode>,
    /// Output folder: DIR/<method>/{log.jsonl,summary.json}, DIR/compare.{md,csv}, DIR/trajectories.png.
    #[arg(long, default_value = "out/compare")]
    pub out: PathBuf,
}

/// Runs `cservo compare` and prints its table.
pub fn main(args: Args) -> Result<(), String> {
    let request = CompareRequest { scenario: args.scenario, perception: args.perception, out: args.out };
    let (_, table) = run(&request).map_err(|e| e.to_string())?;
    print!("{table}");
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

/// Runs every method; writes `DIR/<method>/`, `DIR/compare.md`, `DIR/compare.csv` and
/// `DIR/trajectories.png`.
pub fn run(request: &CompareRequest) -> Result<(Vec<CaseRun>, String), ExperimentError> {
    let experiment = Experiment::read(&request.scenario)?;
    let (scenario, scene) = Scene::load(&experiment.world_path)?;
    let mode = request.perception.unwrap_or(experiment.config.perception);
    let mut runs = Vec::new();
    for method in METHODS {
        let dir = request.out.join(method.slug());
        let failed = |source| ExperimentError::Loop { case: method.features().number(), source };
        let mut perception =
            Perception::new(mode, &scenario, &scene, &experiment.perception_settings()).map_err(failed)?;
        let run = run_method(&experiment, &scenario, &scene, method, &mut perception, Outputs::record(&dir), false)
            .map_err(failed)?;
        runs.push(run);
    }
    trajectories(&runs, &scene, &request.out.join("trajectories.png"))?;
    let mut markdown = String::from(
        "| method | converged | iterations | final error | min margin eye-in-hand (px) | min margin eye-to-hand (px) | min margin joints (m or rad) | every constraint held | law time per step (µs) |\n|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut csv = String::from(
        "method,converged,iterations,final_translation_error_mm,final_rotation_error_deg,min_margin_eye_in_hand_px,min_margin_eye_to_hand_px,min_margin_joints,constraints_held,law_us_per_step,stop_reason\n",
    );
    for run in &runs {
        let f = &run.facts;
        let _ = writeln!(
            markdown,
            "| {} | {} | {} | {:.2} mm, {:.2}° | {:.1} | {:.1} | {:.4} | {} | {:.1} |",
            f.method,
            if f.converged { "yes" } else { "no" },
            f.iterations,
            f.final_translation_error_mm,
            f.final_rotation_error_deg,
            f.eye_in_hand_min_margin_px,
            f.eye_to_hand_min_margin_px,
            f.joint_min_margin,
            if all_held(run) { "yes" } else { "no" },
            f.mean_law_us
        );
        let _ = writeln!(
            csv,
            "{:?},{},{},{:.4},{:.4},{:.2},{:.2},{:.5},{},{:.2},{:?}",
            f.method,
            f.converged,
            f.iterations,
            f.final_translation_error_mm,
            f.final_rotation_error_deg,
            f.eye_in_hand_min_margin_px,
            f.eye_to_hand_min_margin_px,
            f.joint_min_margin,
            all_held(run),
            f.mean_law_us,
            f.stop_reason
        );
    }
    for (name, text) in [("compare.md", &markdown), ("compare.csv", &csv)] {
        let path = request.out.join(name);
        std::fs::write(&path, text)
            .map_err(|e| ExperimentError::Output { path: path.display().to_string(), message: e.to_string() })?;
    }
    Ok((runs, markdown))
}
