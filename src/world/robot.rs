//! The 6-DOF gantry of §V on ViSP's `vpAfma6` kinematics: joint velocities integrated at a fixed
//! period with per-joint saturation, stopped at the model's physical limits.
//!
//! Two sets of limits: the *physical* ones are `vpAfma6`'s and the robot cannot pass them (a joint
//! reaching one stops there); the *experiment* ones come from the scenario, narrower, as in §V-C
//! ("not the real limit so that it has been possible to realize this experiment"). The robot
//! only reports the experiment limits: keeping inside them is the controller's job (eq 52).

pub use crate::robot::{JointLimits, RobotError};
use nalgebra::Vector6;
#[cfg(feature = "visp")]
use {
    crate::geometry::Pose,
    crate::robot::{check_command, VelocityRobot},
    crate::visp::Afma6,
    nalgebra::{DMatrix, DVector, Matrix6},
};

/// How the robot is driven, from the scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotSettings {
    /// Integration period, s (the paper's camera rate: 1/30 s).
    pub period: f64,
    /// Largest speed of each joint (m/s, rad/s).
    pub max_joint_velocity: Vector6<f64>,
    /// The experiment's joint limits (six), inside the physical ones.
    pub experiment_limits: JointLimits,
}

/// What one `Robot::step` did.
#[cfg(feature = "visp")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// The velocity actually applied, after saturation (and zeroed on joints stopped at a limit).
    pub applied: Vector6<f64>,
    /// True when the command exceeded the saturation and was scaled down.
    pub saturated: bool,
    /// Joints that reached a physical limit during this step.
    pub at_physical_limit: [bool; 6],
}

#[cfg(feature = "visp")]
/// The simulated gantry: joint positions, integrated deterministically (no wall clock).
pub struct Robot {
    model: Afma6,
    q: Vector6<f64>,
    settings: RobotSettings,
    physical: JointLimits,
    /// `cVe`, fixed by the camera mounting.
    c_v_e: Matrix6<f64>,
}

#[cfg(feature = "visp")]
impl Robot {
    /// vpAfma6's physical joint limits, without a robot.
    pub fn afma6_limits() -> Result<JointLimits, RobotError> {
        let (lower, upper) = Afma6::new()?.joint_limits()?;
        JointLimits::new(lower.as_slice(), upper.as_slice())
    }

    /// A robot at joint positions `q`. Fails when `q` or the experiment limits are outside the
    /// physical ones, or a setting is not positive and finite.
    pub fn new(q: Vector6<f64>, settings: RobotSettings) -> Result<Self, RobotError> {
        let model = Afma6::new()?;
        let physical = Self::afma6_limits()?;
        let (lower, upper) = (&physical.lower, &physical.upper);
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
        let experiment = &settings.experiment_limits;
        if experiment.len() != 6 {
            return Err(RobotError::Invalid(format!("{} experiment joint limits for 6 joints", experiment.len())));
        }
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
        if !physical.contains(&DVector::from_column_slice(q.as_slice())) {
            return Err(RobotError::Invalid(format!(
                "initial joints {:?} are outside the physical limits",
                q.as_slice()
            )));
        }
        let c_v_e = model.c_v_e()?;
        Ok(Robot { model, q, settings, physical, c_v_e })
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
        if !self.physical.contains(&DVector::from_column_slice(q.as_slice())) {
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
    pub fn c_v_e(&self) -> Matrix6<f64> {
        self.c_v_e
    }

    /// The kinematic model, e.g. for inverse kinematics.
    pub fn model(&self) -> &Afma6 {
        &self.model
    }
}

#[cfg(feature = "visp")]
/// The gantry as the servo loop drives it: joints saturated and stopped at the physical limits,
/// the experiment's limits for the controller to keep.
impl VelocityRobot for Robot {
    fn joint_count(&self) -> usize {
        6
    }

    fn period(&self) -> f64 {
        self.settings.period
    }

    fn joint_positions(&self) -> Option<DVector<f64>> {
        Some(DVector::from_column_slice(self.q.as_slice()))
    }

    fn joint_limits(&self) -> Option<JointLimits> {
        Some(self.settings.experiment_limits.clone())
    }

    fn effector_pose(&self) -> Result<Pose, RobotError> {
        self.f_m_e()
    }

    fn camera_pose(&self) -> Result<Pose, RobotError> {
        self.f_m_c()
    }

    fn camera_from_effector(&self) -> Matrix6<f64> {
        self.c_v_e
    }

    fn effector_jacobian(&self) -> Result<DMatrix<f64>, RobotError> {
        Ok(DMatrix::from_column_slice(6, 6, self.e_j_e()?.as_slice()))
    }

    fn joints_at(&self, f_m_c: &Pose) -> Result<Option<DVector<f64>>, RobotError> {
        Ok(self.model.inverse(f_m_c, &self.q)?.map(|q| DVector::from_column_slice(q.as_slice())))
    }

    fn apply_joint_velocity(&mut self, q_dot: &DVector<f64>) -> Result<DVector<f64>, RobotError> {
        check_command(q_dot, 6)?;
        let step = self.step(&Vector6::from_column_slice(q_dot.as_slice()))?;
        Ok(DVector::from_column_slice(step.applied.as_slice()))
    }
}
