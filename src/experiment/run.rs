//! One case of the experiment (or one law of `cservo compare`) in closed loop on the gantry:
//! the loop of [`crate::closed_loop`] with the gantry at the scenario's start, the experiment's
//! perception, and observers for the record, the facts, the figures and the frames.
//!
//! The robot stops (zero velocity) as soon as a sensor the case uses is lost, and the run ends
//! with the sensor and the iteration in its stop reason: a command is never computed from a
//! measurement that was not trusted. Facts about the constraints (object or landmark out of
//! view, a joint past its experiment limit) are taken from the true world state.

use super::config::Experiment;
use crate::closed_loop::observers::{Facts, Frames, History, JointPass, Records, VispPbvsCheck};
use crate::closed_loop::PerceptionMode;
use crate::closed_loop::{Gantry, Law, LoopError, Method, Observer, Perception, ServoLoop, Stop, Targets, Tasks};
use crate::record::Summary;
use crate::render::frames::FrameWriter;
use crate::tasks::Case;
use crate::world::robot::Robot;
use crate::world::scenario::Scenario;
use crate::world::scene::Scene;
use serde_json::{Map, Value};
use std::path::Path;

/// What the paper's figures show, as data (`summary.json`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CaseFacts {
    pub case: u8,
    pub description: &'static str,
    /// `None` for a caller's measurement function.
    pub perception: Option<PerceptionMode>,
    pub converged: bool,
    pub iterations: usize,
    pub stop_reason: String,
    /// True PBVS error at the end, mm and degrees.
    pub final_translation_error_mm: f64,
    pub final_rotation_error_deg: f64,
    /// The PBVS error the controller saw last (the one `converged` tests), mm and degrees.
    pub final_measured_translation_error_mm: f64,
    pub final_measured_rotation_error_deg: f64,
    /// Calibration errors and image noise of the run.
    pub conditions: RunConditions,
    /// Iteration at which the eye-in-hand measurement was lost (case 0's tracker failure).
    pub object_lost_at: Option<usize>,
    /// First iteration with an object node outside the eye-in-hand image (truth).
    pub object_left_view_at: Option<usize>,
    /// First iteration with a landmark dot outside the eye-to-hand image (truth).
    pub landmark_left_view_at: Option<usize>,
    /// The first joint past its experiment limit, and every joint that passed its limit.
    pub joint_limit_passed: Option<JointPass>,
    pub joints_passed: Vec<JointPass>,
    /// Smallest distance of a node / dot to its image border over the run, pixels (truth).
    pub eye_in_hand_min_margin_px: f64,
    pub eye_to_hand_min_margin_px: f64,
    /// Smallest distance of a joint to its experiment limit (m or rad; negative: passed).
    pub joint_min_margin: f64,
    /// Every constraint the case uses held (no feature beyond its bound, no sensor lost).
    pub constraints_held: bool,
    /// The law that drove the robot.
    pub method: String,
    /// Mean time of the law alone (weights, Jacobian products and solve), microseconds.
    pub mean_law_us: f64,
    /// Largest |q̇_ours − q̇_vpServo| over the run, when compared (case 0).
    pub visp_pbvs_max_difference: Option<f64>,
    pub mean_iteration_ms: f64,
}

/// The calibration errors ([mm, mm, mm, deg, deg, deg], calibrated = true ∘ offset) and the
/// image noise a run had.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct RunConditions {
    pub c_m_o2_calibration_error: [f64; 6],
    pub f_m_c2_calibration_error: [f64; 6],
    pub noise_sigma: f64,
    pub noise_seed: u64,
}

impl RunConditions {
    fn of(scenario: &Scenario) -> Self {
        RunConditions {
            c_m_o2_calibration_error: scenario.landmark.calibration_error,
            f_m_c2_calibration_error: scenario.eye_to_hand.calibration_error,
            noise_sigma: scenario.render.noise_sigma,
            noise_seed: scenario.render.seed,
        }
    }
}

/// A finished case.
#[derive(Debug, Clone)]
pub struct CaseRun {
    pub facts: CaseFacts,
    pub summary: Summary,
    pub history: History,
}

/// Where a run writes: its record in `dir`, and the annotated views when given a writer;
/// `interrupted` is polled once per iteration (a signal stops the run, its record kept).
pub struct Outputs<'a> {
    pub dir: &'a Path,
    pub frames: Option<FrameWriter>,
    pub interrupted: &'a dyn Fn() -> bool,
}

impl<'a> Outputs<'a> {
    /// The record only, never interrupted.
    pub fn record(dir: &'a Path) -> Self {
        Outputs { dir, frames: None, interrupted: &|| false }
    }
}

/// Runs one case of the weighted law from the scenario's start to convergence, loss or the
/// iteration limit; with `compare_with_visp`, case 0 is checked against `vpServo` each step.
pub fn run_case(
    experiment: &Experiment,
    scenario: &Scenario,
    scene: &Scene,
    case: Case,
    perception: &mut Perception,
    outputs: Outputs,
    compare_with_visp: bool,
) -> Result<CaseRun, LoopError> {
    run_method(experiment, scenario, scene, Method::Weighted(case), perception, outputs, compare_with_visp)
}

/// Runs the scenario with any law of [`Method`].
pub fn run_method(
    experiment: &Experiment,
    scenario: &Scenario,
    scene: &Scene,
    method: Method,
    perception: &mut Perception,
    outputs: Outputs,
    compare_with_visp: bool,
) -> Result<CaseRun, LoopError> {
    let case = method.features();
    let mut plant = Gantry::new(Robot::new(scenario.q_start(), scenario.robot_settings())?)?;
    let tasks = experiment.task_settings();
    let targets = Targets::new(scene, experiment.desired_c_m_o, None, &plant, case, &tasks)?;
    let mut controller = experiment.controller;
    if !case.uses_joints() {
        controller.progress = None;
    }
    let mut law = Law::new(method, controller, targets.nodes.len())?;
    let limits = scenario.robot_settings().experiment_limits;
    let mut facts = Facts::new(scene.eye_in_hand, scene.eye_to_hand, Some(limits));
    let mut history = History::default();
    let mut records = Records::create(outputs.dir)?;
    let mut frames = outputs
        .frames
        .map(|writer| Frames::new(writer, scene, experiment.config.visibility.rho, experiment.config.eye_to_hand.rho));
    let mut visp = match (compare_with_visp, method) {
        (true, Method::Weighted(Case::Pbvs)) => Some(VispPbvsCheck::new()?),
        _ => None,
    };
    let outcome = {
        let mut observers: Vec<&mut dyn Observer> = vec![&mut facts, &mut history, &mut records];
        if let Some(frames) = frames.as_mut() {
            observers.push(frames);
        }
        if let Some(visp) = visp.as_mut() {
            observers.push(visp);
        }
        let servo = ServoLoop {
            scene,
            plant: &mut plant,
            perception,
            law: &mut law,
            targets: &targets,
            tasks: Tasks::new(case, &targets, &tasks),
            settings: experiment.loop_settings(),
        };
        servo.run(&mut observers, outputs.interrupted)?
    };
    if let Some(frames) = frames {
        frames.finish()?;
    }
    let constraints_held = facts.object_lost_at.is_none()
        && !(case.uses_eye_in_hand_visibility() && facts.object_left_view_at.is_some())
        && !(case.uses_eye_to_hand() && facts.landmark_left_view_at.is_some())
        && !(case.uses_joints() && facts.joint_limit_passed().is_some())
        && !matches!(outcome.stop, Stop::Lost(_));
    let (measured_mm, measured_deg) =
        outcome.measured_error.map_or((f64::NAN, f64::NAN), |(t, r)| (1e3 * t, r.to_degrees()));
    let iterations = outcome.iterations.max(1) as f64;
    let case_facts = CaseFacts {
        case: case.number(),
        description: case.description(),
        perception: perception.mode(),
        converged: outcome.converged(),
        iterations: outcome.iterations,
        stop_reason: outcome.stop_reason(),
        final_translation_error_mm: 1e3 * outcome.true_error.0,
        final_rotation_error_deg: outcome.true_error.1.to_degrees(),
        final_measured_translation_error_mm: measured_mm,
        final_measured_rotation_error_deg: measured_deg,
        conditions: RunConditions::of(scenario),
        object_lost_at: facts.object_lost_at,
        object_left_view_at: facts.object_left_view_at,
        landmark_left_view_at: facts.landmark_left_view_at,
        joint_limit_passed: facts.joint_limit_passed(),
        joints_passed: facts.joints_passed.clone(),
        eye_in_hand_min_margin_px: facts.eye_in_hand_min_margin_px,
        eye_to_hand_min_margin_px: facts.eye_to_hand_min_margin_px,
        joint_min_margin: facts.joint_min_margin,
        constraints_held,
        method: method.name(),
        mean_law_us: 1e6 * outcome.law_seconds / iterations,
        visp_pbvs_max_difference: visp.map(|v| v.max_difference),
        mean_iteration_ms: 1e3 * outcome.loop_seconds / iterations,
    };
    let extra = match serde_json::to_value(&case_facts) {
        Ok(Value::Object(map)) => map,
        _ => Map::new(),
    };
    let summary = records.finish(case_facts.converged, &case_facts.stop_reason, extra)?;
    Ok(CaseRun { facts: case_facts, summary, history })
}
