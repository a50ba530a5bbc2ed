//! The 6-DOF gantry of §V on ViSP's `vpAfma6` kinematics: joint velocities integrated at a fixed
//! period with per-joint saturation, stopped at the model's physical limits.
//!
//! Two sets of limits: the *physical* ones are `vpAfma6`'s and the robot cannot pass them (a joint
//! reaching one stops there); the *experiment* ones come from the scenario, narrower, as in §V-C
//! ("not the real limit so that it has been possible to realize this experiment"). The robot
//! only reports the experiment limits: keeping inside them is the controller's job (eq 52).

use crate::geometry::Pose;
use crate::visp::{Afma6, VispError};
use nalgebra::{Matrix6, Vector6};

/// Joint bounds (m, m, m, rad, rad, rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    pub lower: Vector6<f64>,
    pub upper: Vector6<f64>,
}

impl JointLimits {
    pub fn contains(&self, q: &Vector6<f64>) -> bool {
        (0..6).all(|i| q[i] >= self.lower[i] && q[i] <= self.upper[i])
    }
}

/// How the robot is driven, from the scenario.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotSettings {
    /// Integration period, s (the paper's camera rate: 1/30 s).
    pub period: f64,
    /// Largest speed of each joint (m/s, rad/s).
    pub max_joint_velocity: Vector6<f64>,
    /// The experiment's joint limits, inside the physical ones.
    pub experiment_limits: JointLimits,
}

#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    #[error(transparent)]
    Visp(#[from] VispError),
    #[error("robot: {0}")]
    Invalid(String),
}

/// What one [`Robot::step`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// The velocity actually applied, after saturation (and zeroed on joints stopped at a limit).
    pub applied: Vector6<f64>,
    /// True when the command exceeded the saturation and was scaled down.
    pub saturated: bool,
    /// Joints that reached a physical limit during this step.
    pub at_physical_limit: [bool; 6],
}

/// The simulated gantry: joint positions, integrated deterministically (no wall clock).
pub struct Robot {
    model: Afma6,
    q: Vector6<f64>,
    settings: RobotSettings,
    physical: JointLimits,
}

impl Robot {
    /// vpAfma6's physical joint limits, without a robot.
    pub fn afma6_limits() -> Result<JointLimits, RobotError> {
        let (lower, upper) = Afma6::new()?.joint_limits()?;
        Ok(JointLimits { lower, upper })
    }

    /// A robot at joint positions `q`. Fails when `q` or the experiment limits are outside the
    /// physical ones, or a setting is not positive and finite.
    pub fn new(q: Vector6<f64>, settings: RobotSettings) -> Result<Self, RobotError> {
        let model = Afma6::new()?;
        let physical = Self::afma6_limits()?;
        let JointLimits { lower, upper } = physical;
        if !(settings.period.is_finite() && settings.period > 0.0) {
            return Err(RobotError::Invalid(format!("period {} s is not positive", settings.period)));
        }
        if let Some(i) =
            (0..6).find(|&i| !(settings.max_joint_velocity[i].is_finite() && settings.max_joint_velocity[i] > 0.0))
        {
            return Err(RobotError::Invalid(format!(
                "max_joint_velocity[{i}] = {} is not positive",
                settings.max_joint_velocity[i]
            )));
        }
        let experiment = settings.experiment_limits;
        for i in 0..6 {
            if experiment.lower[i].partial_cmp(&experiment.upper[i]) != Some(std::cmp::Ordering::Less) {
                return Err(RobotError::Invalid(format!(
                    "experiment limits of joint {}: lower {} is not below upper {}",
                    i + 1,
                    experiment.lower[i],
                    experiment.upper[i]
                )));
            }
            if experiment.lower[i] < lower[i] || experiment.upper[i] > upper[i] {
                return Err(RobotError::Invalid(format!(
                    "experiment limits of joint {} [{}, {}] exceed the physical ones [{}, {}]",
                    i + 1,
                    experiment.lower[i],
                    experiment.upper[i],
                    lower[i],
                    upper[i]
                )));
            }
        }
        if !physical.contains(&q) {
            return Err(RobotError::Invalid(format!(
                "initial joints {:?} are outside the physical limits",
                q.as_slice()
            )));
        }
        Ok(Robot { model, q, settings, physical })
    }

    pub fn q(&self) -> &Vector6<f64> {
        &self.q
    }

    pub fn settings(&self) -> &RobotSettings {
        &self.settings
    }

    pub fn period(&self) -> f64 {
        self.settings.period
    }

    /// `vpAfma6`'s joint limits.
    pub fn physical_limits(&self) -> &JointLimits {
        &self.physical
    }

    /// The scenario's (narrower) joint limits, for the controller.
    pub fn experiment_limits(&self) -> &JointLimits {
        &self.settings.experiment_limits
    }

    /// Scales `q_dot` so that no joint exceeds its maximal speed, keeping the direction of motion
    /// (as ViSP's `vpRobot::saturateVelocities`).
    pub fn saturate(&self, q_dot: &Vector6<f64>) -> (Vector6<f64>, bool) {
        let excess = (0..6).map(|i| q_dot[i].abs() / self.settings.max_joint_velocity[i]).fold(0.0, f64::max);
        if excess > 1.0 {
            (q_dot / excess, true)
        } else {
            (*q_dot, false)
        }
    }

    /// Applies `q_dot` for one period: saturation, explicit Euler integration, joints stopped at
    /// their physical limits. A non-finite command is refused (the robot does not move).
    pub fn step(&mut self, q_dot: &Vector6<f64>) -> Result<Step, RobotError> {
        if let Some(i) = (0..6).find(|&i| !q_dot[i].is_finite()) {
            return Err(RobotError::Invalid(format!("joint velocity {} is {}", i + 1, q_dot[i])));
        }
        let (mut applied, saturated) = self.saturate(q_dot);
        let mut at_physical_limit = [false; 6];
        let dt = self.settings.period;
        for i in 0..6 {
            let next = self.q[i] + dt * applied[i];
            let clamped = next.clamp(self.physical.lower[i], self.physical.upper[i]);
            if clamped != next {
                at_physical_limit[i] = true;
                applied[i] = (clamped - self.q[i]) / dt;
            }
            self.q[i] = clamped;
        }
        Ok(Step { applied, saturated, at_physical_limit })
    }

    /// Moves the joints directly (for tests and scripted motions), within the physical limits.
    pub fn set_q(&mut self, q: Vector6<f64>) -> Result<(), RobotError> {
        if !self.physical.contains(&q) {
            return Err(RobotError::Invalid(format!("joints {:?} are outside the physical limits", q.as_slice())));
        }
        self.q = q;
        Ok(())
    }

    /// Camera pose in the base frame, `fMc(q)`.
    pub fn f_m_c(&self) -> Result<Pose, RobotError> {
        Ok(self.model.f_m_c(&self.q)?)
    }

    /// Effector pose in the base frame, `fMe(q)`.
    pub fn f_m_e(&self) -> Result<Pose, RobotError> {
        Ok(self.model.f_m_e(&self.q)?)
    }

    /// `eMc`, the camera mounting of the model.
    pub fn e_m_c(&self) -> Result<Pose, RobotError> {
        Ok(self.model.e_m_c()?)
    }

    /// Robot Jacobian in the effector frame, `eJe(q)`.
    pub fn e_j_e(&self) -> Result<Matrix6<f64>, RobotError> {
        Ok(self.model.e_j_e(&self.q)?)
    }

    /// Twist transform from effector to camera, `cVe`.
    pub fn c_v_e(&self) -> Result<Matrix6<f64>, RobotError> {
        Ok(self.model.c_v_e()?)
    }

    /// The kinematic model, e.g. for inverse kinematics.
    pub fn model(&self) -> &Afma6 {
        &self.model
    }
}
