//! One campaign servoing: the camera driven from cMo_i to cMo_j by the weighted law through the
//! one servo loop ([`crate::closed_loop`]), free-flying (its twist applied directly, as in the
//! paper's simulations) or on the gantry, with ideal perception or through rendered images.

use crate::closed_loop::observers::Facts;
use crate::closed_loop::{
    FreeFlying, Gantry, Law, LoopError, LoopSettings, Method, Observer, Perception, Plant, ServoLoop, Stop, Targets,
    TaskSettings, Tasks,
};
use crate::control::ControllerSettings;
use crate::geometry::Pose;
use crate::perception::measurement::Sensor;
use crate::tasks::Case;
use crate::visp::Afma6;
use crate::world::robot::{JointLimits, Robot, RobotSettings};
use crate::world::scene::Scene;
use nalgebra::Vector6;

/// Which features the law uses (§V): PBVS alone, or PBVS with the visibility constraint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum CampaignCase {
    /// Case 0: H = I₆.
    Pbvs,
    /// Case 1: + the nodes' image coordinates, hᵗ = 0, generic weights.
    Visibility,
}

impl CampaignCase {
    pub fn case(&self) -> Case {
        match self {
            CampaignCase::Pbvs => Case::Pbvs,
            CampaignCase::Visibility => Case::EyeInHandVisibility,
        }
    }
}

/// Everything a servoing needs besides its two poses and the world.
#[derive(Debug, Clone)]
pub struct ServoingSetup {
    pub case: CampaignCase,
    pub controller: ControllerSettings,
    /// ρ = 5 % on the image borders (eq 11), generic weights.
    pub tasks: TaskSettings,
    /// Iteration limit, tolerances and this project's optional step guard.
    pub settings: LoopSettings,
    /// Control period, seconds.
    pub period: f64,
    /// `Some(fMo)`: the camera rides the gantry (`vpAfma6`, joints integrated within their
    /// physical limits) with the object at fMo; `None`: a free-flying camera.
    pub gantry: Option<Pose>,
}

impl ServoingSetup {
    /// The paper's settings: ρ = 5 %, λ adaptive (1, 0.1, 0.5), 30 Hz, 3000 iterations,
    /// 1 mm and 0.1°, the law as is (no step guard).
    pub fn paper(case: CampaignCase) -> Self {
        ServoingSetup {
            case,
            controller: ControllerSettings::default(),
            tasks: TaskSettings::default(),
            settings: LoopSettings::default(),
            period: 1.0 / 30.0,
            gantry: None,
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
    /// The law gave a non-finite command (never sent), or could not give one.
    NonFiniteCommand,
    /// The run was interrupted before it ended (Ctrl-C).
    Interrupted,
    /// The image path lost the object while every node was still in the image.
    TrackingLost,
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
            StopReason::NonFiniteCommand => "non_finite_command",
            StopReason::Interrupted => "interrupted",
            StopReason::TrackingLost => "tracking_lost",
            StopReason::OutsideWorkspace => "outside_workspace",
            StopReason::TrackerOff => "tracker_off",
            StopReason::Failed => "failed",
        }
    }
}

/// What one servoing did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServoingOutcome {
    pub stop_reason: StopReason,
    pub iterations: usize,
    /// Final true PBVS errors: metres, radians.
    pub translation_error: f64,
    pub rotation_error: f64,
    /// Largest visibility weight over the run (0 in case 0).
    pub max_weight: f64,
    /// Smallest distance of a node to the image border over the run, pixels (negative: outside).
    pub min_margin_px: f64,
    /// Steps with a node beyond the image border.
    pub violations: usize,
}

impl ServoingOutcome {
    pub fn converged(&self) -> bool {
        self.stop_reason == StopReason::Converged
    }

    /// A servoing the gantry cannot make: a pose out of its reach.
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
            iterations: 0,
            translation_error: f64::NAN,
            rotation_error: f64::NAN,
            max_weight: 0.0,
            min_margin_px: f64::NAN,
            violations: 0,
        }
    }
}

/// The gantry at the start pose when both poses are within its reach and joint limits; it
/// integrates at the campaign's period and stops at the physical limits.
fn gantry(f_m_o: &Pose, start: &Pose, goal: &Pose, period: f64) -> Result<Option<Gantry>, LoopError> {
    let model = Afma6::new()?;
    let (lower, upper) = model.joint_limits()?;
    let inside = |q: &Vector6<f64>| (0..6).all(|i| q[i] > lower[i] && q[i] < upper[i]);
    let Some(q) = model.inverse(&(f_m_o * start.inverse()), &((lower + upper) / 2.0))? else { return Ok(None) };
    let Some(q_goal) = model.inverse(&(f_m_o * goal.inverse()), &q)? else { return Ok(None) };
    if !(inside(&q) && inside(&q_goal)) {
        return Ok(None);
    }
    let settings = RobotSettings {
        period,
        // The free-flying camera has no speed bound; neither has this gantry.
        max_joint_velocity: Vector6::repeat(1e9),
        experiment_limits: JointLimits { lower, upper },
    };
    Ok(Some(Gantry::new(Robot::new(q, settings)?)?))
}

/// Servoes from `start` (cMo) to `cd_m_o` in `scene` with `perception`; `interrupted` is polled
/// every iteration.
pub fn servo(
    scene: &Scene,
    start: &Pose,
    cd_m_o: &Pose,
    setup: &ServoingSetup,
    perception: &mut Perception,
    interrupted: &dyn Fn() -> bool,
) -> Result<ServoingOutcome, LoopError> {
    let mut free = FreeFlying::new(scene.f_m_o * start.inverse(), setup.period);
    let mut on_gantry = match setup.gantry {
        None => None,
        Some(f_m_o) => match gantry(&f_m_o, start, cd_m_o, setup.period)? {
            Some(gantry) => Some(gantry),
            None => return Ok(ServoingOutcome::outside_workspace()),
        },
    };
    let plant: &mut dyn Plant = match on_gantry.as_mut() {
        Some(gantry) => gantry,
        None => &mut free,
    };
    let case = setup.case.case();
    let targets = Targets::new(scene, *cd_m_o, plant, case, &setup.tasks)?;
    let mut law = Law::new(Method::Weighted(case), setup.controller, targets.nodes.len())?;
    let mut facts = Facts::new(scene.eye_in_hand, scene.eye_to_hand, None);
    let servo = ServoLoop {
        scene,
        plant,
        perception,
        law: &mut law,
        targets: &targets,
        tasks: Tasks::new(case, &targets, &setup.tasks),
        settings: setup.settings,
    };
    let outcome = servo.run(&mut [&mut facts as &mut dyn Observer], interrupted)?;
    let stop_reason = match &outcome.stop {
        Stop::Converged => StopReason::Converged,
        Stop::Lost(lost) if lost.sensor == Sensor::EyeInHand && facts.object_left_view_at.is_some() => {
            StopReason::ObjectLeftImage
        }
        Stop::Lost(_) => StopReason::TrackingLost,
        Stop::TrackerOff { .. } => StopReason::TrackerOff,
        Stop::LawStopped(_) | Stop::NonFiniteCommand => StopReason::NonFiniteCommand,
        Stop::IterationLimit(_) => StopReason::IterationLimit,
        Stop::Interrupted => StopReason::Interrupted,
    };
    Ok(ServoingOutcome {
        stop_reason,
        iterations: outcome.iterations,
        translation_error: outcome.true_error.0,
        rotation_error: outcome.true_error.1,
        max_weight: facts.max_constraint_weight(),
        min_margin_px: facts.eye_in_hand_min_margin_px,
        violations: facts.eye_in_hand_violations,
    })
}
