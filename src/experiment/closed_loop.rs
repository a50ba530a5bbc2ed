//! One case of the experiment in closed loop: perceive → features → weighted law → robot.
//!
//! The robot stops (zero velocity) as soon as a sensor the case uses is lost, and the run ends
//! with the sensor and the iteration in its stop reason: a command is never computed from a
//! measurement that was not trusted. Facts about the constraints (object or landmark out of
//! view, a joint past its experiment limit) are taken from the true world state.

use super::case::Case;
use super::config::{Experiment, PerceptionMode};
use super::frames::FrameWriter;
use super::laws::{Law, LawCommand, LawInputs, Method};
use super::perception::Perception;
use crate::control::step_guard::step_scale;
use crate::control::{FeatureGroup, Limits};
use crate::geometry::Pose;
use crate::perception::measurement::{points_outside, LandmarkMeasurement, Lost, Measurement};
use crate::record::{IterationRecord, RecordError, RunRecorder, Summary};
use crate::render::annotate::Highlights;
use crate::tasks::{eye_to_hand_group, joint_group, observe, pbvs_group, visibility_group, ImageBounds};
use crate::visp::{Afma6, Servo, ServoInteraction, VispError};
use crate::world::robot::{Robot, RobotError};
use crate::world::scenario::{CameraModel, Scenario};
use crate::world::scene::Scene;
use nalgebra::{DMatrix, DVector, Point3, Vector3, Vector6};
use serde_json::{json, Map, Value};
use std::path::Path;
use std::time::Instant;

#[derive(Debug, thiserror::Error)]
pub enum LoopError {
    #[error(transparent)]
    Robot(#[from] RobotError),
    #[error(transparent)]
    Visp(#[from] VispError),
    #[error(transparent)]
    Record(#[from] RecordError),
    #[error("{0}")]
    Setup(String),
}

/// The first time a joint passed its experiment limit.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct JointPass {
    pub iteration: usize,
    /// 1-based, as in the paper's figures.
    pub joint: usize,
    pub value: f64,
    pub limit: f64,
}

/// What the paper's figures show, as data (`summary.json`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CaseFacts {
    pub case: u8,
    pub description: &'static str,
    pub perception: PerceptionMode,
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
    pub joint_limit_passed: Option<JointPass>,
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

/// Per-iteration series kept for the figures.
#[derive(Debug, Clone, Default)]
pub struct History {
    pub q: Vec<Vector6<f64>>,
    /// Camera twist in the camera frame (v, ω).
    pub camera_velocity: Vec<Vector6<f64>>,
    /// s_3d − s*_3d (true).
    pub pbvs_error: Vec<Vector6<f64>>,
    pub lambda: Vec<f64>,
    /// Group name → weights of its rows at each iteration.
    pub weights: std::collections::BTreeMap<String, Vec<Vec<f64>>>,
    /// Camera position in the base frame.
    pub camera_position: Vec<Vector3<f64>>,
}

/// A finished case.
#[derive(Debug, Clone)]
pub struct CaseRun {
    pub facts: CaseFacts,
    pub summary: Summary,
    pub history: History,
}

/// The fixed parts of a case: desired features, bounds, the robot's desired joints.
struct Targets {
    cd_m_o: Pose,
    nodes: Vec<Point3<f64>>,
    desired_nodes: Vec<Vector3<f64>>,
    desired_dots: Vec<Vector3<f64>>,
    q_desired: DVector<f64>,
    eye_in_hand_limits: Vec<Limits>,
    eye_to_hand_limits: Vec<Limits>,
    joint_limits: Vec<Limits>,
}

fn targets(experiment: &Experiment, scenario: &Scenario, scene: &Scene) -> Result<Targets, LoopError> {
    let setup = |m: String| LoopError::Setup(m);
    let cd_m_o = experiment.desired_c_m_o;
    let nodes: Vec<Point3<f64>> = scene.object.nodes.iter().map(|n| Point3::from(*n)).collect();
    let desired_nodes = observe(&cd_m_o, &nodes);
    // The desired camera pose in the base frame, and the landmark seen from c2 there (through
    // the calibrated models, which is all the controller knows).
    let f_m_cd = scene.f_m_o * cd_m_o.inverse();
    let c2_m_o2_desired = scene.f_m_c2.calibrated.inverse() * f_m_cd * scene.c_m_o2.calibrated;
    let dots: Vec<Point3<f64>> = scene.landmark.dots().iter().map(|d| Point3::from(*d)).collect();
    let desired_dots = observe(&c2_m_o2_desired, &dots);
    let model = Afma6::new()?;
    let q_desired = model.inverse(&f_m_cd, &scenario.q_start())?.ok_or_else(|| {
        setup(format!("the desired pose c*Mo = {:?} is out of the gantry's reach", experiment.config.desired_c_m_o))
    })?;
    let bounds = |name: &str,
                  camera: &CameraModel,
                  inset: f64,
                  points: usize,
                  c: &crate::control::config::RatioConstraintConfig| {
        let b = ImageBounds::inset(&camera.intrinsics, camera.width, camera.height, inset);
        c.limits(name, &b.per_row(points)).map_err(|e| setup(e.to_string()))
    };
    let eye_in_hand_limits = bounds("visibility", &scene.eye_in_hand, 0.0, nodes.len(), &experiment.config.visibility)?;
    // A dot is measured only while its whole disc is in the image (landmark tracker): the
    // physical bounds of s_ext are the borders moved inwards.
    let inset = experiment.config.eye_to_hand_inset_px;
    let eye_to_hand_limits =
        bounds("eye_to_hand", &scene.eye_to_hand, inset, dots.len(), &experiment.config.eye_to_hand)?;
    let settings = scenario.robot_settings();
    let joint_bounds: Vec<(f64, f64)> =
        (0..6).map(|i| (settings.experiment_limits.lower[i], settings.experiment_limits.upper[i])).collect();
    let joint_limits = experiment.config.joints.limits("joints", &joint_bounds).map_err(|e| setup(e.to_string()))?;
    Ok(Targets {
        cd_m_o,
        nodes,
        desired_nodes,
        desired_dots,
        q_desired: DVector::from_column_slice(q_desired.as_slice()),
        eye_in_hand_limits,
        eye_to_hand_limits,
        joint_limits,
    })
}

/// Smallest distance (pixels) of points to the border of a camera's image; −∞ behind it.
fn margin_px(camera: &CameraModel, points: &[Vector3<f64>]) -> f64 {
    camera.intrinsics.border_margin(points, (camera.width, camera.height))
}

/// Where a run writes, besides its record.
pub struct Outputs<'a> {
    pub dir: &'a Path,
    /// Annotated views of each iteration (image perception only).
    pub frames: Option<&'a mut FrameWriter>,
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
    let targets = targets(experiment, scenario, scene)?;
    let mut robot = Robot::new(scenario.q_start(), scenario.robot_settings())?;
    let mut settings = experiment.controller;
    if !case.uses_joints() {
        settings.progress = None;
    }
    let mut law = Law::new(method, settings, targets.nodes.len())?;
    let mut law_time = 0.0;
    let mut recorder = RunRecorder::create(outputs.dir)?;
    let mut frames = outputs.frames;
    let mut visp = if compare_with_visp && method == Method::Weighted(Case::Pbvs) {
        Some(Servo::new_pbvs(ServoInteraction::Current, 0)?)
    } else {
        None
    };
    let convergence = experiment.config.convergence;
    let limits = scenario.robot_settings().experiment_limits;
    let mut facts = CaseFacts {
        case: case.number(),
        description: case.description(),
        method: method.name(),
        mean_law_us: 0.0,
        perception: perception.mode(),
        converged: false,
        iterations: 0,
        stop_reason: String::new(),
        final_translation_error_mm: f64::NAN,
        final_rotation_error_deg: f64::NAN,
        final_measured_translation_error_mm: f64::NAN,
        final_measured_rotation_error_deg: f64::NAN,
        conditions: RunConditions::of(scenario),
        object_lost_at: None,
        object_left_view_at: None,
        landmark_left_view_at: None,
        joint_limit_passed: None,
        eye_in_hand_min_margin_px: f64::INFINITY,
        eye_to_hand_min_margin_px: f64::INFINITY,
        joint_min_margin: f64::INFINITY,
        constraints_held: true,
        visp_pbvs_max_difference: visp.as_ref().map(|_| 0.0),
        mean_iteration_ms: 0.0,
    };
    let mut history = History::default();
    let mut groups: Vec<FeatureGroup> = Vec::with_capacity(4);
    let mut elapsed = 0.0;
    let mut stop_reason = format!("iteration limit ({})", experiment.config.max_iterations);
    for iteration in 0..experiment.config.max_iterations {
        let start = Instant::now();
        let q = *robot.q();
        let f_m_c = robot.f_m_c()?;
        let f_m_e = robot.f_m_e()?;

        // Facts from the truth.
        let true_c_m_o = scene.c_m_o(&f_m_c);
        let true_cd_m_c = targets.cd_m_o * true_c_m_o.inverse();
        facts.final_translation_error_mm = 1e3 * true_cd_m_c.translation.vector.norm();
        facts.final_rotation_error_deg = true_cd_m_c.rotation.angle().to_degrees();
        let nodes = scene.object_nodes_in_camera(&f_m_c);
        let dots = scene.landmark_dots_in_c2(&f_m_c);
        facts.eye_in_hand_min_margin_px = facts.eye_in_hand_min_margin_px.min(margin_px(&scene.eye_in_hand, &nodes));
        facts.eye_to_hand_min_margin_px = facts.eye_to_hand_min_margin_px.min(margin_px(&scene.eye_to_hand, &dots));
        if facts.object_left_view_at.is_none() && points_outside(&scene.eye_in_hand, &nodes) > 0 {
            facts.object_left_view_at = Some(iteration);
        }
        if facts.landmark_left_view_at.is_none() && points_outside(&scene.eye_to_hand, &dots) > 0 {
            facts.landmark_left_view_at = Some(iteration);
        }
        for j in 0..6 {
            let margin = (q[j] - limits.lower[j]).min(limits.upper[j] - q[j]);
            facts.joint_min_margin = facts.joint_min_margin.min(margin);
            if margin < 0.0 && facts.joint_limit_passed.is_none() {
                let limit = if q[j] < limits.lower[j] { limits.lower[j] } else { limits.upper[j] };
                facts.joint_limit_passed = Some(JointPass { iteration, joint: j + 1, value: q[j], limit });
            }
        }
        history.q.push(q);
        history.pbvs_error.push(Vector6::from_row_slice(&crate::geometry::pose_to_vector(&true_cd_m_c)));
        history.camera_position.push(f_m_c.translation.vector);

        // Perception, and the sensors this case needs.
        let measurement = perception.perceive(scene, &f_m_c, case.uses_eye_to_hand())?;
        let needed: Result<(Pose, Option<&LandmarkMeasurement>), &Lost> =
            match (&measurement.c_m_o, &measurement.landmark) {
                (Err(lost), _) => Err(lost),
                (Ok(_), Err(lost)) if case.uses_eye_to_hand() => Err(lost),
                (Ok(c_m_o), landmark) => Ok((*c_m_o, landmark.as_ref().ok())),
            };
        let (c_m_o, landmark) = match needed {
            Ok(found) => found,
            Err(lost) => {
                if lost.sensor == crate::perception::measurement::Sensor::EyeInHand {
                    facts.object_lost_at = Some(iteration);
                }
                stop_reason = format!("{} lost at iteration {iteration}: {}", lost.sensor.name(), lost.reason);
                facts.iterations = iteration;
                write_views(&mut frames, perception, scene, experiment, iteration, &measurement, &[], true)?;
                break;
            }
        };

        // Features (eq 52) and the law (eq 17).
        let cd_m_c = targets.cd_m_o * c_m_o.inverse();
        facts.final_measured_translation_error_mm = 1e3 * cd_m_c.translation.vector.norm();
        facts.final_measured_rotation_error_deg = cd_m_c.rotation.angle().to_degrees();
        if cd_m_c.translation.vector.norm() < convergence.translation
            && cd_m_c.rotation.angle().to_degrees() < convergence.rotation_deg
        {
            facts.converged = true;
            facts.iterations = iteration;
            stop_reason = "converged".to_owned();
            write_views(&mut frames, perception, scene, experiment, iteration, &measurement, &[], true)?;
            break;
        }
        let c_v_e = robot.c_v_e()?;
        let e_j_e_fixed = robot.e_j_e()?;
        let c_w_j = DMatrix::from_column_slice(6, 6, (c_v_e * e_j_e_fixed).as_slice());
        let e_j_e = DMatrix::from_column_slice(6, 6, e_j_e_fixed.as_slice());
        groups.clear();
        groups.push(pbvs_group(&cd_m_c, &c_w_j));
        if case.uses_eye_in_hand_visibility() {
            let observed = observe(&c_m_o, &targets.nodes);
            let weighting = experiment.config.visibility.weighting;
            groups.push(visibility_group(
                "eye_in_hand",
                &observed,
                &targets.desired_nodes,
                &c_w_j,
                targets.eye_in_hand_limits.clone(),
                weighting,
            ));
        }
        if let (true, Some(landmark)) = (case.uses_eye_to_hand(), landmark) {
            let c2_m_e = scene.f_m_c2.calibrated.inverse() * f_m_e;
            let weighting = experiment.config.eye_to_hand.weighting;
            groups.push(eye_to_hand_group(
                "eye_to_hand",
                &landmark.dots,
                &targets.desired_dots,
                &c2_m_e,
                &e_j_e,
                targets.eye_to_hand_limits.clone(),
                weighting,
            ));
        }
        if case.uses_joints() {
            let weighting = experiment.config.joints.weighting;
            groups.push(joint_group(
                &DVector::from_column_slice(q.as_slice()),
                &targets.q_desired,
                targets.joint_limits.clone(),
                weighting,
            ));
        }
        let observed_nodes = observe(&c_m_o, &targets.nodes);
        let q_min = limits.lower;
        let q_max = limits.upper;
        let inputs = LawInputs {
            groups: &groups,
            cd_m_c: &cd_m_c,
            c_v_e: &c_v_e,
            e_j_e: &e_j_e_fixed,
            q: &q,
            q_min: &q_min,
            q_max: &q_max,
            nodes: &observed_nodes,
            desired_nodes: &targets.desired_nodes,
        };
        let law_start = Instant::now();
        let command = law.command(&inputs)?;
        law_time += law_start.elapsed().as_secs_f64();
        let (raw_q_dot, lambda, step) = match command {
            LawCommand::Velocity { q_dot, lambda, step } => (q_dot, lambda, step),
            LawCommand::Stop(reason) => {
                stop_reason = format!("{reason} at iteration {iteration}");
                facts.iterations = iteration;
                break;
            }
        };
        let scale = experiment.config.step_guard.map_or(1.0, |f| step_scale(&groups, &raw_q_dot, robot.period(), f));
        let q_dot = Vector6::from_column_slice(raw_q_dot.as_slice()) * scale;
        if !q_dot.iter().all(|v| v.is_finite()) {
            stop_reason = format!("non-finite command at iteration {iteration} (not sent)");
            facts.iterations = iteration;
            break;
        }
        if let (Some(servo), Some(max)) = (visp.as_mut(), facts.visp_pbvs_max_difference.as_mut()) {
            servo.set_constant_gain(lambda)?;
            servo.set_robot(&c_v_e, &e_j_e_fixed)?;
            servo.set_pbvs(&cd_m_c)?;
            let theirs = servo.compute()?;
            *max = max.max((theirs - q_dot).abs().max());
        }

        let mut record = match &step {
            Some(step) => IterationRecord::from_step(iteration, q.as_slice(), &groups, step),
            None => IterationRecord::unweighted(iteration, q.as_slice(), q_dot.as_slice(), lambda, &groups),
        };
        record.extra.insert("step_scale".into(), json!(scale));
        record.extra.insert("camera_position".into(), json!(f_m_c.translation.vector.as_slice()));
        recorder.log(&record)?;
        let group_weights: Vec<DVector<f64>> = match &step {
            Some(step) => step.groups.iter().map(|g| g.weights.clone()).collect(),
            None => groups.iter().map(|g| DVector::from_element(g.rows(), g.task_weight)).collect(),
        };
        for (group, weights) in groups.iter().zip(&group_weights) {
            history.weights.entry(group.name.clone()).or_default().push(weights.iter().copied().collect());
        }
        history.lambda.push(lambda);
        history.camera_velocity.push(c_v_e * e_j_e_fixed * q_dot);
        let weights: Vec<(&str, &DVector<f64>)> =
            groups.iter().zip(&group_weights).map(|(g, w)| (g.name.as_str(), w)).collect();
        let last = iteration + 1 == experiment.config.max_iterations;
        write_views(&mut frames, perception, scene, experiment, iteration, &measurement, &weights, last)?;

        robot.step(&q_dot)?;
        elapsed += start.elapsed().as_secs_f64();
        facts.iterations = iteration + 1;
    }
    if facts.object_lost_at.is_some()
        || (case.uses_eye_in_hand_visibility() && facts.object_left_view_at.is_some())
        || (case.uses_eye_to_hand() && facts.landmark_left_view_at.is_some())
        || (case.uses_joints() && facts.joint_limit_passed.is_some())
    {
        facts.constraints_held = false;
    }
    facts.stop_reason = stop_reason.clone();
    facts.mean_iteration_ms = 1e3 * elapsed / facts.iterations.max(1) as f64;
    facts.mean_law_us = 1e6 * law_time / facts.iterations.max(1) as f64;
    let extra = match serde_json::to_value(&facts) {
        Ok(Value::Object(map)) => map,
        _ => Map::new(),
    };
    let summary = recorder.finish(facts.converged, &stop_reason, extra)?;
    Ok(CaseRun { facts, summary, history })
}

/// Active points of a group: a point is active when the weight of its x or y row is not 0.
fn active_points(weights: &[(&str, &DVector<f64>)], group: &str, points: usize) -> Vec<bool> {
    match weights.iter().find(|(name, _)| *name == group) {
        Some((_, w)) => (0..points).map(|k| w[2 * k] > 0.0 || w[2 * k + 1] > 0.0).collect(),
        None => vec![false; points],
    }
}

/// The safe region of eq 11 in pixels for a camera and ratio ρ.
fn safe_region(camera: &CameraModel, rho: f64) -> [f64; 4] {
    let (w, h) = (camera.width as f64, camera.height as f64);
    [rho * w, rho * h, (1.0 - rho) * w, (1.0 - rho) * h]
}

/// Writes this iteration's annotated views when frames are asked for and images were rendered.
#[allow(clippy::too_many_arguments)]
fn write_views(
    frames: &mut Option<&mut FrameWriter>,
    perception: &Perception,
    scene: &Scene,
    experiment: &Experiment,
    iteration: usize,
    measurement: &Measurement,
    weights: &[(&str, &DVector<f64>)],
    last: bool,
) -> Result<(), LoopError> {
    let (Some(writer), Some((eye_in_hand, eye_to_hand))) = (frames.as_mut(), perception.last_images()) else {
        return Ok(());
    };
    let nodes: Vec<Point3<f64>> = scene.object.nodes.iter().map(|n| Point3::from(*n)).collect();
    let (segments, node_pixels) = match &measurement.c_m_o {
        Ok(c_m_o) => (
            perception.model_segments(c_m_o).unwrap_or_default(),
            nodes.iter().filter_map(|n| scene.eye_in_hand.intrinsics.project(&(c_m_o * n).coords)).collect(),
        ),
        Err(_) => (Vec::new(), Vec::new()),
    };
    let node_active = active_points(weights, "eye_in_hand", node_pixels.len());
    let dot_pixels = measurement.landmark.as_ref().map(|l| l.dot_pixels.clone()).unwrap_or_default();
    let dot_active = active_points(weights, "eye_to_hand", dot_pixels.len());
    let left = Highlights {
        model_segments: &segments,
        points: &node_pixels,
        active: &node_active,
        safe_region: Some(safe_region(&scene.eye_in_hand, experiment.config.visibility.rho)),
    };
    let right = Highlights {
        model_segments: &[],
        points: &dot_pixels,
        active: &dot_active,
        safe_region: Some(safe_region(&scene.eye_to_hand, experiment.config.eye_to_hand.rho)),
    };
    writer.write(iteration, (eye_in_hand, &left), (eye_to_hand, &right), last).map_err(LoopError::Setup)
}
