//! One case of the experiment (or one law of `cservo compare`) in closed loop on the gantry:
//! the loop of [`crate::closed_loop`] with the gantry at the scenario's start, the experiment's
//! perception, and observers for the record, the facts, the figures and the frames.
//!
//! The robot stops (zero velocity) as soon as a sensor the case uses is lost, and the run ends
//! with the sensor and the iteration in its stop reason: a command is never computed from a
//! measurement that was not trusted. Facts about the constraints (object or landmark out of
//! view, a joint past its experiment limit) are taken from the true world state.

use super::config::Experiment;
use crate::closed_loop::observers::{Facts, Frames, History, JointPass, Progress, Records, Streams, VispPbvsCheck};
use crate::closed_loop::PerceptionMode;
use crate::closed_loop::{Law, LoopError, Method, Observer, Outcome, Perception, ServoLoop, Stop, Targets, Tasks};
use crate::record::{RunEnd, Summary};
use crate::render::frames::FrameWriter;
use crate::tasks::Case;
use crate::world::robot::Robot;
use crate::world::scenario::Scenario;
use crate::world::scene::Scene;
use serde_json::{Map, Value};
use std::path::Path;
use std::time::Instant;

/// What the paper's figures show, as data: the fields of `summary.json` beside the record's own
/// (`status`, `converged`, `iterations`, `stop_reason`, `constraints`, which are not repeated).
/// SI units: metres, radians, seconds; pixels where named `_px`.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CaseFacts {
    pub case: u8,
    pub description: &'static str,
    /// The law that drove the robot: its id ([`Method::slug`]: `case3`, `visp_pbvs`, …), as
    /// `runs.csv`, `compare.csv` and the folders name it.
    pub law: String,
    /// The same law in words, for the tables people read (not in `summary.json`).
    #[serde(skip)]
    pub method: String,
    /// `None` for a caller's measurement function.
    pub perception: Option<PerceptionMode>,
    /// How the run ended (`summary.json`'s `status`).
    #[serde(skip)]
    pub end: RunEnd,
    #[serde(skip)]
    pub converged: bool,
    /// Commands sent.
    #[serde(skip)]
    pub iterations: usize,
    #[serde(skip)]
    pub stop_reason: String,
    /// True PBVS error at the end (`None`: the run failed before the robot was seen).
    pub final_translation_error_m: Option<f64>,
    pub final_rotation_error_rad: Option<f64>,
    /// The PBVS error the controller saw last (the one `converged` tests); `None` when nothing
    /// was measured.
    pub final_measured_translation_error_m: Option<f64>,
    pub final_measured_rotation_error_rad: Option<f64>,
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
    /// Smallest distance of a joint to its experiment limit (m for q1–q3, rad for q4–q6;
    /// negative: passed).
    pub joint_min_margin: f64,
    /// The same per joint, q1 first.
    pub joint_min_margins: Vec<f64>,
    /// Smallest over the run of the ⌈n/3⌉-th smallest dot margin: a third of the landmark's
    /// dots are at least this far inside the eye-to-hand image (negative: outside), pixels.
    pub eye_to_hand_third_min_margin_px: f64,
    /// Distance from the eye-in-hand camera to the object's origin at the start and at its
    /// largest, metres (the camera "moves away from the object", §V-B).
    pub object_distance_start_m: Option<f64>,
    pub object_distance_max_m: f64,
    /// Every constraint the case uses held over the iterations that ran (no feature beyond its
    /// bound, no sensor lost).
    pub constraints_held: bool,
    /// Mean time of the law alone (weights, Jacobian products and solve) per command, seconds
    /// (`None` when the run failed).
    pub mean_law_s: Option<f64>,
    /// Mean wall time of an iteration (perception, law, observers, robot), seconds.
    pub mean_iteration_s: f64,
    /// Largest |q̇_ours − q̇_vpServo| over the run, when compared (case 0), m/s or rad/s.
    pub visp_pbvs_max_q_dot_difference: Option<f64>,
}

/// The calibration errors (calibrated = true ∘ offset; tx, ty, tz in m, θux, θuy, θuz in rad)
/// and the image noise a run had.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct RunConditions {
    pub c_m_o2_calibration_error: [f64; 6],
    pub f_m_c2_calibration_error: [f64; 6],
    /// Standard deviation of the image noise applied, gray levels (0–255; 0 without images).
    pub noise_sigma: f64,
    pub noise_seed: u64,
}

impl RunConditions {
    /// The conditions of a run on `scenario` with `perception` (noise only where images are).
    fn of(scenario: &Scenario, perception: Option<PerceptionMode>) -> Self {
        let images = perception == Some(PerceptionMode::Images);
        // The world file gives them in mm and degrees.
        let si = |e: &[f64; 6]| {
            [1e-3 * e[0], 1e-3 * e[1], 1e-3 * e[2], e[3].to_radians(), e[4].to_radians(), e[5].to_radians()]
        };
        RunConditions {
            c_m_o2_calibration_error: si(&scenario.landmark.calibration_error),
            f_m_c2_calibration_error: si(&scenario.eye_to_hand.calibration_error),
            noise_sigma: if images { scenario.render.noise_sigma } else { 0.0 },
            noise_seed: scenario.render.seed,
        }
    }
}

/// A finished case (completed or interrupted; a failed one is an error, its summary written).
#[derive(Debug, Clone)]
pub struct CaseRun {
    pub facts: CaseFacts,
    pub summary: Summary,
    pub history: History,
}

/// Where a run writes: its record in `dir`, the annotated views when given a writer, and a
/// progress bar on stderr when asked (and stderr is a terminal). `interrupted` is polled once
/// per iteration and names the signal that stops the run (its record kept).
pub struct Outputs<'a> {
    pub dir: &'a Path,
    pub frames: Option<FrameWriter>,
    /// The raw streams for replay (`--save-streams`).
    pub streams: Option<Streams>,
    pub interrupted: &'a dyn Fn() -> Option<&'static str>,
    pub progress: bool,
}

impl<'a> Outputs<'a> {
    /// The record only, never interrupted, no progress bar.
    pub fn record(dir: &'a Path) -> Self {
        Outputs { dir, frames: None, streams: None, interrupted: &|| None, progress: false }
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

/// What watches one run.
struct Watchers {
    records: Records,
    facts: Facts,
    history: History,
    frames: Option<Frames>,
    streams: Option<Streams>,
    visp: Option<VispPbvsCheck>,
    progress: Option<Progress>,
}

/// How a run ended, for its facts.
struct CaseEnd {
    end: RunEnd,
    converged: bool,
    iterations: usize,
    stop_reason: String,
    /// A sensor the case uses was lost.
    sensor_lost: bool,
    true_error: Option<(f64, f64)>,
    measured_error: Option<(f64, f64)>,
    law_seconds: Option<f64>,
    loop_seconds: f64,
}

/// Runs the scenario with any law of [`Method`]. `summary.json` is written however the run ends:
/// completed, interrupted, or failed (then with the error, which is also returned).
pub fn run_method(
    experiment: &Experiment,
    scenario: &Scenario,
    scene: &Scene,
    method: Method,
    perception: &mut Perception,
    outputs: Outputs,
    compare_with_visp: bool,
) -> Result<CaseRun, LoopError> {
    let clock = Instant::now();
    let limits = scenario.robot_settings().experiment_limits;
    let mut watchers = Watchers {
        records: Records::create(outputs.dir)?,
        facts: Facts::new(scene.eye_in_hand, scene.eye_to_hand, Some(limits)),
        history: History::default(),
        frames: outputs.frames.map(|writer| {
            Frames::new(writer, scene, experiment.config.visibility.rho, experiment.config.eye_to_hand.rho)
        }),
        streams: outputs.streams,
        visp: None,
        progress: outputs.progress.then(|| Progress::new(&method.slug(), true)),
    };
    let polled = || (outputs.interrupted)().is_some();
    let world = (experiment, scenario, scene);
    let driven = drive(world, method, perception, &mut watchers, &polled, compare_with_visp);
    let mode = perception.mode();
    let Watchers { records, facts, history, visp, .. } = watchers;
    let (ending, failure) = match driven {
        Ok(outcome) => {
            let end = match outcome.stop {
                Stop::Interrupted => RunEnd::Interrupted((outputs.interrupted)().unwrap_or("a signal").to_owned()),
                _ => RunEnd::Completed,
            };
            let ending = CaseEnd {
                end,
                converged: outcome.converged(),
                iterations: outcome.iterations,
                stop_reason: outcome.stop_reason(),
                sensor_lost: matches!(outcome.stop, Stop::Lost(_)),
                true_error: Some(outcome.true_error),
                measured_error: outcome.measured_error,
                law_seconds: Some(outcome.law_seconds),
                loop_seconds: outcome.loop_seconds,
            };
            (ending, None)
        }
        Err(error) => {
            let iterations = records.iterations();
            let true_error =
                history.pbvs_error.last().map(|e| (e.fixed_rows::<3>(0).norm(), e.fixed_rows::<3>(3).norm()));
            let ending = CaseEnd {
                end: RunEnd::Failed(error.to_string()),
                converged: false,
                iterations,
                stop_reason: format!("failed at iteration {iterations}: {error}"),
                sensor_lost: false,
                true_error,
                measured_error: None,
                law_seconds: None,
                loop_seconds: clock.elapsed().as_secs_f64(),
            };
            (ending, Some(error))
        }
    };
    let case_facts = case_facts(method, scenario, mode, &facts, visp.as_ref(), ending);
    let extra = match serde_json::to_value(&case_facts) {
        Ok(Value::Object(map)) => map,
        _ => Map::new(),
    };
    let written = records.finish_as(case_facts.end.clone(), case_facts.converged, &case_facts.stop_reason, extra);
    match (failure, written) {
        (None, Ok(summary)) => Ok(CaseRun { facts: case_facts, summary, history }),
        (None, Err(e)) => Err(e),
        (Some(error), Ok(_)) => Err(error),
        (Some(error), Err(e)) => Err(LoopError::setup(format!("{error} (and its summary.json: {e})"))),
    }
}

/// The loop of one run with its observers; the video is closed here on success, by its drop
/// otherwise.
fn drive(
    (experiment, scenario, scene): (&Experiment, &Scenario, &Scene),
    method: Method,
    perception: &mut Perception,
    watchers: &mut Watchers,
    interrupted: &dyn Fn() -> bool,
    compare_with_visp: bool,
) -> Result<Outcome, LoopError> {
    let case = method.features();
    let mut plant = Robot::new(scenario.q_start(), scenario.robot_settings())?;
    let tasks = experiment.task_settings();
    let targets = Targets::new(scene, experiment.desired_c_m_o, None, &plant, case, &tasks)?;
    let mut controller = experiment.controller;
    if !case.uses_joints() {
        controller.progress = None;
    }
    let mut law = Law::new(method, controller, targets.nodes.len())?;
    if compare_with_visp && method == Method::Weighted(Case::Pbvs) {
        watchers.visp = Some(VispPbvsCheck::new()?);
    }
    let outcome = {
        let Watchers { records, facts, history, frames, streams, visp, progress } = watchers;
        let mut observers: Vec<&mut dyn Observer> = vec![facts, history, records];
        if let Some(frames) = frames.as_mut() {
            observers.push(frames);
        }
        if let Some(streams) = streams.as_mut() {
            observers.push(streams);
        }
        if let Some(visp) = visp.as_mut() {
            observers.push(visp);
        }
        if let Some(progress) = progress.as_mut() {
            observers.push(progress);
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
        servo.run(&mut observers, interrupted)?
    };
    if let Some(frames) = watchers.frames.take() {
        frames.finish()?;
    }
    Ok(outcome)
}

/// The facts of a run from its observers and its end.
fn case_facts(
    method: Method,
    scenario: &Scenario,
    perception: Option<PerceptionMode>,
    facts: &Facts,
    visp: Option<&VispPbvsCheck>,
    ending: CaseEnd,
) -> CaseFacts {
    let case = method.features();
    let constraints_held = facts.object_lost_at.is_none()
        && !(case.uses_eye_in_hand_visibility() && facts.object_left_view_at.is_some())
        && !(case.uses_eye_to_hand() && facts.landmark_left_view_at.is_some())
        && !(case.uses_joints() && facts.joint_limit_passed().is_some())
        && !ending.sensor_lost;
    let per_command = |seconds: f64| seconds / ending.iterations.max(1) as f64;
    CaseFacts {
        case: case.number(),
        description: case.description(),
        law: method.slug(),
        method: method.name(),
        perception,
        end: ending.end,
        converged: ending.converged,
        iterations: ending.iterations,
        stop_reason: ending.stop_reason,
        final_translation_error_m: ending.true_error.map(|e| e.0),
        final_rotation_error_rad: ending.true_error.map(|e| e.1),
        final_measured_translation_error_m: ending.measured_error.map(|e| e.0),
        final_measured_rotation_error_rad: ending.measured_error.map(|e| e.1),
        conditions: RunConditions::of(scenario, perception),
        object_lost_at: facts.object_lost_at,
        object_left_view_at: facts.object_left_view_at,
        landmark_left_view_at: facts.landmark_left_view_at,
        joint_limit_passed: facts.joint_limit_passed(),
        joints_passed: facts.joints_passed.clone(),
        eye_in_hand_min_margin_px: facts.eye_in_hand_min_margin_px,
        eye_to_hand_min_margin_px: facts.eye_to_hand_min_margin_px,
        joint_min_margin: facts.joint_min_margin,
        joint_min_margins: facts.joint_min_margins.clone(),
        eye_to_hand_third_min_margin_px: facts.eye_to_hand_third_min_margin_px,
        object_distance_start_m: facts.object_distance_start_m,
        object_distance_max_m: facts.object_distance_max_m,
        constraints_held,
        mean_law_s: ending.law_seconds.map(per_command),
        mean_iteration_s: per_command(ending.loop_seconds),
        visp_pbvs_max_q_dot_difference: visp.map(|v| v.max_difference),
    }
}

/// The summary of a run that failed before its loop could start (its perception or its output
/// folder): what it was, and the cause.
pub fn record_failure(
    dir: &Path,
    method: Method,
    perception: Option<PerceptionMode>,
    scenario: &Scenario,
    cause: &str,
) -> Result<Summary, LoopError> {
    let case = method.features();
    let mut extra = Map::new();
    extra.insert("case".into(), Value::from(case.number()));
    extra.insert("description".into(), Value::from(case.description()));
    extra.insert("law".into(), Value::from(method.slug()));
    extra.insert("perception".into(), serde_json::to_value(perception).unwrap_or(Value::Null));
    extra.insert(
        "conditions".into(),
        serde_json::to_value(RunConditions::of(scenario, perception)).unwrap_or(Value::Null),
    );
    let records = Records::create(dir)?;
    records.finish_as(
        RunEnd::Failed(cause.to_owned()),
        false,
        &format!("failed before the first iteration: {cause}"),
        extra,
    )
}
