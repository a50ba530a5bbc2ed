//! One campaign servoing: a free-flying camera driven from cMo_i to cMo_j by the weighted law
//! (its velocity applied directly, as in the paper's simulations), with ideal perception or
//! through rendered images.

use crate::camera::Intrinsics;
use crate::control::step_guard::step_scale;
use crate::control::{ControlError, Controller, ControllerSettings, FeatureGroup, Limits, Weighting};
use crate::geometry::{exponential_map, Pose};
use crate::tasks::{free_flying, observe, pbvs_group, visibility_group, ImageBounds};
use crate::visp::Afma6;
use nalgebra::{DMatrix, Point3, Vector6};

/// Which features the law uses (§V): PBVS alone, or PBVS with the visibility constraint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum CampaignCase {
    /// Case 0: H = I₆.
    Pbvs,
    /// Case 1: + the nodes' image coordinates, hᵗ = 0, generic weights.
    Visibility,
}

/// Everything a servoing needs besides its two poses.
#[derive(Debug, Clone)]
pub struct ServoingSetup {
    pub case: CampaignCase,
    pub nodes: Vec<Point3<f64>>,
    pub camera: Intrinsics,
    pub image_size: (u32, u32),
    /// Image borders of each node row with ρ = 5 % (eq 11).
    pub limits: Vec<Limits>,
    pub controller: ControllerSettings,
    /// Control period, seconds.
    pub period: f64,
    pub max_iterations: usize,
    /// Convergence: PBVS translation error below this (metres) ...
    pub translation_tolerance: f64,
    /// ... and rotation error below this (radians).
    pub rotation_tolerance: f64,
    /// When set, q̇ is scaled so that no node moves by more than this fraction of its margin
    /// band in one period (see `control::step_guard`); `None` applies the law as is.
    pub step_guard: Option<f64>,
    /// `Some(fMo)`: the camera rides the gantry (`vpAfma6`, joints integrated within their
    /// physical limits) with the object at fMo; `None`: a free-flying camera.
    pub gantry: Option<Pose>,
}

impl ServoingSetup {
    /// The paper's settings: ρ = 5 %, λ adaptive (1, 0.1, 0.5), 30 Hz, 3000 iterations,
    /// 1 mm and 0.1°.
    pub fn paper(
        case: CampaignCase,
        nodes: Vec<Point3<f64>>,
        camera: Intrinsics,
        image_size: (u32, u32),
    ) -> Result<Self, ControlError> {
        let bounds = ImageBounds::of_image(&camera, image_size.0, image_size.1);
        let limits = bounds
            .per_row(nodes.len())
            .into_iter()
            .map(|(lower, upper)| Limits::from_ratios(lower, upper, 0.05, 0.0))
            .collect::<Result<_, _>>()?;
        Ok(ServoingSetup {
            case,
            nodes,
            camera,
            image_size,
            limits,
            controller: ControllerSettings::default(),
            period: 1.0 / 30.0,
            max_iterations: 3000,
            translation_tolerance: 1e-3,
            rotation_tolerance: 0.1f64.to_radians(),
            step_guard: Some(0.5),
            gantry: None,
        })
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
    /// The law gave a non-finite command (never sent).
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
}

/// A servoing the gantry cannot make: a pose out of its reach.
fn outside_workspace() -> ServoingOutcome {
    ServoingOutcome {
        stop_reason: StopReason::OutsideWorkspace,
        iterations: 0,
        translation_error: f64::NAN,
        rotation_error: f64::NAN,
        max_weight: 0.0,
        min_margin_px: f64::NAN,
        violations: 0,
    }
}

/// The camera on the gantry: joints integrated at the control period, stopped at the model's
/// physical limits; the command is q̇, the camera twist cVe eJe q̇.
struct Gantry {
    model: Afma6,
    q: Vector6<f64>,
    f_m_o: Pose,
    q_min: Vector6<f64>,
    q_max: Vector6<f64>,
}

impl Gantry {
    /// The gantry at the start pose when both poses are within its reach and joint limits.
    fn reach(f_m_o: &Pose, start: &Pose, goal: &Pose) -> Option<Self> {
        let model = Afma6::new().ok()?;
        let (q_min, q_max) = model.joint_limits().ok()?;
        let middle = (q_min + q_max) / 2.0;
        let inside = |q: &Vector6<f64>| (0..6).all(|i| q[i] > q_min[i] && q[i] < q_max[i]);
        let q = model.inverse(&(f_m_o * start.inverse()), &middle).ok()??;
        let q_goal = model.inverse(&(f_m_o * goal.inverse()), &q).ok()??;
        (inside(&q) && inside(&q_goal)).then_some(Gantry { model, q, f_m_o: *f_m_o, q_min, q_max })
    }

    /// ᶜW_e ᵉJ_q at the current joints.
    fn c_w_j(&self) -> Option<DMatrix<f64>> {
        let m = self.model.c_v_e().ok()? * self.model.e_j_e(&self.q).ok()?;
        Some(DMatrix::from_column_slice(6, 6, m.as_slice()))
    }

    /// Integrates q̇ for `dt`; the new cMo.
    fn step(&mut self, q_dot: &Vector6<f64>, dt: f64) -> Option<Pose> {
        for i in 0..6 {
            self.q[i] = (self.q[i] + dt * q_dot[i]).clamp(self.q_min[i], self.q_max[i]);
        }
        Some(self.model.f_m_c(&self.q).ok()?.inverse() * self.f_m_o)
    }
}

/// Servoes from `c_m_o` to `cd_m_o`; `interrupted` is polled every iteration.
pub fn servo(start: &Pose, cd_m_o: &Pose, setup: &ServoingSetup, interrupted: &dyn Fn() -> bool) -> ServoingOutcome {
    servo_measured(start, cd_m_o, setup, interrupted, &mut |c_m_o| Ok(*c_m_o))
}

/// As [`servo`], with the features computed from `measure(true cMo)` (the pose an image path
/// measures, or `Err` with the reason when the object is lost) instead of the truth.
pub fn servo_measured(
    start: &Pose,
    cd_m_o: &Pose,
    setup: &ServoingSetup,
    interrupted: &dyn Fn() -> bool,
    measure: &mut dyn FnMut(&Pose) -> Result<Pose, String>,
) -> ServoingOutcome {
    let desired = observe(cd_m_o, &setup.nodes);
    let mut robot = free_flying();
    let mut controller = Controller::new(setup.controller);
    let mut c_m_o = *start;
    let mut gantry = match setup.gantry {
        None => None,
        Some(f_m_o) => match Gantry::reach(&f_m_o, start, cd_m_o) {
            Some(gantry) => Some(gantry),
            None => return outside_workspace(),
        },
    };
    let mut outcome = ServoingOutcome {
        stop_reason: StopReason::IterationLimit,
        iterations: 0,
        translation_error: f64::INFINITY,
        rotation_error: f64::INFINITY,
        max_weight: 0.0,
        min_margin_px: f64::INFINITY,
        violations: 0,
    };
    let mut groups: Vec<FeatureGroup> = Vec::with_capacity(2);
    for iteration in 0..=setup.max_iterations {
        outcome.iterations = iteration;
        let cd_m_c = cd_m_o * c_m_o.inverse();
        outcome.translation_error = cd_m_c.translation.vector.norm();
        outcome.rotation_error = cd_m_c.rotation.angle();
        let in_camera: Vec<nalgebra::Vector3<f64>> = setup.nodes.iter().map(|n| (c_m_o * n).coords).collect();
        let margin = setup.camera.border_margin(&in_camera, setup.image_size);
        outcome.min_margin_px = outcome.min_margin_px.min(margin);
        if margin < 0.0 {
            outcome.violations += 1;
            outcome.stop_reason = StopReason::ObjectLeftImage;
            return outcome;
        }
        let Ok(measured) = measure(&c_m_o) else {
            outcome.stop_reason = StopReason::TrackingLost;
            return outcome;
        };
        // Converged is the controller's own test, on the pose it measures (as in the
        // experiment); the errors kept are the true ones.
        let measured_error = cd_m_o * measured.inverse();
        if measured_error.translation.vector.norm() < setup.translation_tolerance
            && measured_error.rotation.angle() < setup.rotation_tolerance
        {
            let truly = outcome.translation_error < 10.0 * setup.translation_tolerance
                && outcome.rotation_error < 10.0 * setup.rotation_tolerance;
            outcome.stop_reason = if truly { StopReason::Converged } else { StopReason::TrackerOff };
            return outcome;
        }
        if iteration == setup.max_iterations {
            break;
        }
        if interrupted() {
            outcome.stop_reason = StopReason::Interrupted;
            return outcome;
        }
        let measured_points = observe(&measured, &setup.nodes);
        if let Some(g) = &gantry {
            match g.c_w_j() {
                Some(c_w_j) => robot = c_w_j,
                None => return outside_workspace(),
            }
        }
        groups.clear();
        groups.push(pbvs_group(&measured_error, &robot));
        if setup.case == CampaignCase::Visibility {
            groups.push(visibility_group(
                "visibility",
                &measured_points,
                &desired,
                &robot,
                setup.limits.clone(),
                Weighting::Generic,
            ));
        }
        let step = match controller.step(&groups) {
            Ok(step) => step,
            Err(_) => {
                outcome.stop_reason = StopReason::NonFiniteCommand;
                return outcome;
            }
        };
        if let Some(visibility) = step.groups.get(1) {
            outcome.max_weight = visibility.weights.iter().copied().fold(outcome.max_weight, f64::max);
        }
        if !step.q_dot.iter().all(|v| v.is_finite()) {
            outcome.stop_reason = StopReason::NonFiniteCommand;
            return outcome;
        }
        let scale = setup.step_guard.map_or(1.0, |fraction| step_scale(&groups, &step.q_dot, setup.period, fraction));
        let command = Vector6::from_column_slice(step.q_dot.as_slice()) * scale;
        match gantry.as_mut() {
            // The camera moves by exp(v dt) in its own frame: c'Mo = exp(v dt)⁻¹ cMo.
            None => c_m_o = exponential_map(&command, setup.period).inverse() * c_m_o,
            Some(g) => match g.step(&command, setup.period) {
                Some(next) => c_m_o = next,
                None => return outside_workspace(),
            },
        }
    }
    outcome.stop_reason = StopReason::IterationLimit;
    outcome
}
