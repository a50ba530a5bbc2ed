//! One campaign servoing: the camera driven from cMo_i to cMo_j by a law through the one servo
//! loop ([`crate::closed_loop`]), free-flying (its twist applied directly, as in the paper's
//! simulations) or on the gantry, with ideal perception or through rendered images.

use super::laws::{plant_of, PlantKind};
use crate::closed_loop::observers::Facts;
use crate::closed_loop::{
    Law, LoopError, LoopSettings, Method, Observer, Perception, ServoLoop, Stop, Targets, TaskSettings, Tasks,
};
use crate::control::ControllerSettings;
use crate::experiment::config::Experiment;
use crate::geometry::Pose;
use crate::perception::measurement::Sensor;
use crate::robot::{FreeFlying, VelocityRobot};
#[cfg(feature = "visp")]
use crate::world::robot::Robot;
use crate::world::robot::RobotSettings;
use crate::world::scenario::Scenario;
use crate::world::scene::Scene;
use nalgebra::{DVector, Vector6};

/// Everything a servoing needs besides its two poses and the world.
#[derive(Debug, Clone)]
pub struct ServoingSetup {
    pub method: Method,
    pub plant: PlantKind,
    pub controller: ControllerSettings,
    /// The constraints' settings (§V-B to §V-D).
    pub tasks: TaskSettings,
    /// Iteration limit, tolerances and this project's optional step guard.
    pub settings: LoopSettings,
    /// The free-flying camera's period, seconds.
    pub period: f64,
    /// This project's addition: the free-flying camera's speed bound (m/s, rad/s), as a real
    /// robot has ([`FreeFlying::max_velocity`]); `None`, the paper's simulations.
    pub max_velocity: Option<(f64, f64)>,
    /// This project's addition: with images, the edge tracker starts each frame from the pose
    /// predicted by the commanded camera twist ([`Perception::predicting_from_command`]).
    pub predict_from_command: bool,
    /// The gantry: period, joint speeds and the experiment's joint limits.
    pub robot: RobotSettings,
    /// The first guess of the gantry's inverse kinematics (the experiment's start).
    pub q_guess: Vector6<f64>,
}

impl ServoingSetup {
    /// `method` on its plant in the experiment's world, with the paper's settings: the
    /// constraints of §V-B to §V-D as the experiment file sets them (ρ = 5 % visibility, joints
    /// ρ = 10 %, ρᵃ = 5 %, eq 49 from its `[controller.progress]`), λ adaptive (1, 0.1, 0.5), no
    /// escape, 30 Hz, at most 3000 iterations, 1 mm and 0.1°, the law as is (no step guard);
    /// this project's stall stop with its defaults (`closed_loop::stall`).
    pub fn paper(method: Method, experiment: &Experiment, scenario: &Scenario) -> Self {
        let mut settings = LoopSettings {
            translation_tolerance: experiment.config.convergence.translation,
            rotation_tolerance: experiment.config.convergence.rotation_deg.to_radians(),
            ..LoopSettings::default()
        };
        settings.step_guard = None;
        ServoingSetup {
            method,
            plant: plant_of(method),
            controller: ControllerSettings {
                progress: experiment.controller.progress,
                band: experiment.controller.band,
                ..ControllerSettings::default()
            },
            tasks: experiment.task_settings(),
            settings,
            period: scenario.robot.period,
            max_velocity: None,
            predict_from_command: false,
            robot: scenario.robot_settings(),
            q_guess: scenario.q_start(),
        }
    }
}

/// Why a servoing ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    Converged,
    /// A node left the image: a real tracker would have lost the object.
    ObjectLeftImage,
    IterationLimit,
    /// No progress toward the goal for the stall criterion's window (`closed_loop::stall`,
    /// this project's stop).
    Stalled,
    /// The law gave a non-finite command (never sent).
    NonFiniteCommand,
    /// The run was interrupted before it ended (Ctrl-C).
    Interrupted,
    /// The image path lost the object while every node was still in the image.
    TrackingLost,
    /// A landmark dot left the eye-to-hand image.
    LandmarkLeftImage,
    /// The landmark tracker lost the landmark while every dot was still in the image.
    LandmarkLost,
    /// The law could not give a command (QP infeasible).
    LawStopped,
    /// A pose of the pair is out of the gantry's reach: not a servoing the robot can make.
    OutsideWorkspace,
    /// The measured pose reached the goal while the true one is more than ten times the
    /// tolerances away: the tracker holds a wrong pose.
    TrackerOff,
    /// The run could not be made (see the row's error).
    Failed,
}

impl StopReason {
    pub fn as_str(&self) -> &'static str {
        match self {
            StopReason::Converged => "converged",
            StopReason::ObjectLeftImage => "object_left_image",
            StopReason::IterationLimit => "iteration_limit",
            StopReason::Stalled => "stalled",
            StopReason::NonFiniteCommand => "non_finite_command",
            StopReason::Interrupted => "interrupted",
            StopReason::TrackingLost => "tracking_lost",
            StopReason::LandmarkLeftImage => "landmark_left_image",
            StopReason::LandmarkLost => "landmark_lost",
            StopReason::LawStopped => "law_stopped",
            StopReason::OutsideWorkspace => "outside_workspace",
            StopReason::TrackerOff => "tracker_off",
            StopReason::Failed => "failed",
        }
    }
}

/// What one servoing did.
#[derive(Debug, Clone, PartialEq)]
pub struct ServoingOutcome {
    pub stop_reason: StopReason,
    /// How it stopped, in words (the loss's cause, the true error of a tracker off…); `None`
    /// when it converged or was not made.
    pub stop_detail: Option<String>,
    pub iterations: usize,
    /// Final true PBVS errors: metres, radians.
    pub translation_error: f64,
    pub rotation_error: f64,
    /// Largest constraint weight over the run (0 without constraints).
    pub max_weight: f64,
    /// Smallest distance of a node to the image border over the run, pixels (negative: outside).
    pub min_margin_px: f64,
    /// Iterations with a node outside the eye-in-hand image (truth).
    pub violations: usize,
    /// On the gantry: iterations with a landmark dot outside the eye-to-hand image, and with a
    /// joint past its experiment limit (truth).
    pub eye_to_hand_violations: usize,
    pub joint_violations: usize,
}

impl ServoingOutcome {
    pub fn converged(&self) -> bool {
        self.stop_reason == StopReason::Converged
    }

    /// A servoing the gantry cannot make: a pose out of its reach.
    #[cfg(feature = "visp")]
    fn outside_workspace() -> Self {
        Self::ended(StopReason::OutsideWorkspace)
    }

    /// A servoing that could not be made.
    pub fn failed() -> Self {
        Self::ended(StopReason::Failed)
    }

    fn ended(stop_reason: StopReason) -> Self {
        ServoingOutcome {
            stop_reason,
            stop_detail: None,
            iterations: 0,
            translation_error: f64::NAN,
            rotation_error: f64::NAN,
            max_weight: 0.0,
            min_margin_px: f64::NAN,
            violations: 0,
            eye_to_hand_violations: 0,
            joint_violations: 0,
        }
    }
}

/// The gantry at the start: its joints `q` when known, else the inverse kinematics of cMo; `None`
/// when the start or the goal is out of its reach or outside its joint limits.
#[cfg(feature = "visp")]
fn gantry(
    scene: &Scene,
    start: (&Pose, Option<&Vector6<f64>>),
    goal: (&Pose, Option<&Vector6<f64>>),
    setup: &ServoingSetup,
) -> Result<Option<(Robot, DVector<f64>)>, LoopError> {
    let model = crate::visp::Afma6::new()?;
    let limits = &setup.robot.experiment_limits;
    let inside = |q: &Vector6<f64>| (0..6).all(|i| q[i] > limits.lower[i] && q[i] < limits.upper[i]);
    let joints = |pose: &Pose, known: Option<&Vector6<f64>>, guess: &Vector6<f64>| match known {
        Some(q) => Ok(Some(*q)),
        None => model.inverse(&(scene.f_m_o * pose.inverse()), guess),
    };
    let Some(q) = joints(start.0, start.1, &setup.q_guess)? else { return Ok(None) };
    let Some(q_goal) = joints(goal.0, goal.1, &q)? else { return Ok(None) };
    if !(inside(&q) && inside(&q_goal)) {
        return Ok(None);
    }
    Ok(Some((Robot::new(q, setup.robot.clone())?, DVector::from_column_slice(q_goal.as_slice()))))
}

/// Servoes from `start` to `goal` (cMo, and the gantry's joints there when known) in `scene`
/// with `perception`; `observers` watch it besides the campaign's facts; `interrupted` is polled
/// every iteration.
pub fn servo(
    scene: &Scene,
    start: (&Pose, Option<&Vector6<f64>>),
    goal: (&Pose, Option<&Vector6<f64>>),
    setup: &ServoingSetup,
    perception: &mut Perception,
    observers: &mut [&mut dyn Observer],
    interrupted: &dyn Fn() -> bool,
) -> Result<ServoingOutcome, LoopError> {
    let mut free = FreeFlying::new(scene.f_m_o * start.0.inverse(), setup.period);
    free.max_velocity = setup.max_velocity;
    let (mut on_gantry, q_goal): (Option<Box<dyn VelocityRobot>>, Option<DVector<f64>>) = match setup.plant {
        PlantKind::FreeFlying => (None, None),
        #[cfg(feature = "visp")]
        PlantKind::Gantry => match gantry(scene, start, goal, setup)? {
            Some((gantry, q_goal)) => (Some(Box::new(gantry)), Some(q_goal)),
            None => return Ok(ServoingOutcome::outside_workspace()),
        },
        #[cfg(not(feature = "visp"))]
        PlantKind::Gantry => {
            return Err(LoopError::setup(format!(
                "{} runs on the gantry (vpAfma6): it needs the `visp` feature",
                setup.method.name()
            )))
        }
    };
    let plant: &mut dyn VelocityRobot = match on_gantry.as_mut() {
        Some(gantry) => gantry.as_mut(),
        None => &mut free,
    };
    let case = setup.method.features();
    let targets = Targets::new(scene, *goal.0, q_goal.as_ref(), plant, case, &setup.tasks)?;
    let mut controller = setup.controller;
    if !case.uses_joints() {
        controller.progress = None;
    }
    let mut law = Law::new(setup.method, controller, targets.nodes.len())?;
    let joint_limits = (setup.plant == PlantKind::Gantry).then(|| setup.robot.experiment_limits.clone());
    let mut facts = Facts::new(scene.eye_in_hand, scene.eye_to_hand, joint_limits);
    let mut settings = setup.settings;
    settings.watch_eye_to_hand = setup.plant == PlantKind::Gantry;
    let servo = ServoLoop {
        scene,
        plant,
        perception,
        law: &mut law,
        targets: &targets,
        tasks: Tasks::new(case, &targets, &setup.tasks),
        settings,
    };
    let mut watching: Vec<&mut dyn Observer> = Vec::with_capacity(1 + observers.len());
    watching.push(&mut facts);
    for o in observers.iter_mut() {
        watching.push(&mut **o);
    }
    let outcome = servo.run(&mut watching, interrupted)?;
    drop(watching);
    let stop_reason = match &outcome.stop {
        Stop::Converged => StopReason::Converged,
        Stop::Lost(lost) if lost.sensor == Sensor::EyeInHand && facts.object_left_view_at.is_some() => {
            StopReason::ObjectLeftImage
        }
        Stop::Lost(lost) if lost.sensor == Sensor::EyeInHand => StopReason::TrackingLost,
        Stop::Lost(_) if facts.landmark_left_view_at.is_some() => StopReason::LandmarkLeftImage,
        Stop::Lost(_) => StopReason::LandmarkLost,
        Stop::TrackerOff { .. } => StopReason::TrackerOff,
        Stop::LawStopped(_) => StopReason::LawStopped,
        Stop::NonFiniteCommand => StopReason::NonFiniteCommand,
        Stop::IterationLimit(_) => StopReason::IterationLimit,
        Stop::Stalled { .. } => StopReason::Stalled,
        Stop::Interrupted => StopReason::Interrupted,
    };
    let stop_detail = (outcome.stop != Stop::Converged).then(|| outcome.stop.describe(outcome.iterations));
    Ok(ServoingOutcome {
        stop_reason,
        stop_detail,
        iterations: outcome.iterations,
        translation_error: outcome.true_error.0,
        rotation_error: outcome.true_error.1,
        max_weight: facts.max_constraint_weight(),
        min_margin_px: facts.eye_in_hand_min_margin_px,
        violations: facts.eye_in_hand_violations,
        eye_to_hand_violations: facts.eye_to_hand_violations,
        joint_violations: facts.joint_violations,
    })
}
