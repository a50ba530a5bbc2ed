//! Robots the servo loop can drive, behind one velocity interface in the spirit of ViSP's
//! `vpRobot`: command joint or camera-frame velocities for one period, read the joints, the
//! camera's pose and Jacobian, the joint limits and the period. On nalgebra alone.
//!
//! - [`FreeFlying`]: a camera moved by its own twist (the paper's simulations, §V-F);
//! - [`Panda`]: the Franka Emika Panda, 7 joints, from its published DH parameters and limits;
//! - with the `visp` feature, `world::robot::Robot`: the gantry of §V on `vpAfma6`.

mod free_flying;
mod panda;

pub use free_flying::FreeFlying;
pub use panda::{Panda, PandaSettings};

use crate::geometry::Pose;
use nalgebra::{DMatrix, DVector, Matrix6};

/// Joint bounds, one per joint (metres for prismatic joints, radians for revolute ones).
#[derive(Debug, Clone, PartialEq)]
pub struct JointLimits {
    pub lower: DVector<f64>,
    pub upper: DVector<f64>,
}

impl JointLimits {
    /// Limits from two slices of the same length, each lower strictly below its upper.
    pub fn new(lower: &[f64], upper: &[f64]) -> Result<Self, RobotError> {
        if lower.len() != upper.len() || lower.is_empty() {
            return Err(RobotError::Invalid(format!(
                "joint limits: {} lower and {} upper values (one of each per joint, at least one joint)",
                lower.len(),
                upper.len()
            )));
        }
        for (i, (l, u)) in lower.iter().zip(upper).enumerate() {
            if !(l.is_finite() && u.is_finite() && l < u) {
                return Err(RobotError::Invalid(format!("joint {}: lower {l} is not below upper {u}", i + 1)));
            }
        }
        Ok(JointLimits { lower: DVector::from_column_slice(lower), upper: DVector::from_column_slice(upper) })
    }

    /// Number of joints.
    pub fn len(&self) -> usize {
        self.lower.len()
    }

    pub fn is_empty(&self) -> bool {
        self.lower.is_empty()
    }

    pub fn contains(&self, q: &DVector<f64>) -> bool {
        q.len() == self.len() && (0..self.len()).all(|i| q[i] >= self.lower[i] && q[i] <= self.upper[i])
    }
}

/// What a robot refuses or fails at.
#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    #[cfg(feature = "visp")]
    #[error(transparent)]
    Visp(#[from] crate::visp::VispError),
    #[error("robot: {0}")]
    Invalid(String),
}

/// The frame a velocity command is given in (`vpRobot::JOINT_STATE`, `vpRobot::CAMERA_FRAME`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VelocityFrame {
    /// One velocity per joint, q̇ (n values).
    Joint,
    /// The eye-in-hand camera's twist in its own frame, (v, ω) (6 values).
    Camera,
}

/// A velocity-controlled robot carrying the eye-in-hand camera.
///
/// A robot is driven one period at a time: the loop reads its state, computes q̇, and calls
/// [`VelocityRobot::apply_joint_velocity`]. A real robot's driver implements the same trait:
/// `apply_joint_velocity` sends the command and returns when the period is over.
pub trait VelocityRobot {
    /// Number of joints n ≥ 1 (a free-flying camera has 6, its twist).
    fn joint_count(&self) -> usize;
    /// Control period, seconds.
    fn period(&self) -> f64;
    /// Joint positions q; `None` for a free-flying camera, which has no joint positions.
    fn joint_positions(&self) -> Option<DVector<f64>>;
    /// The joints' safe interval the joint constraint (§V-D) keeps; `None` without joints.
    fn joint_limits(&self) -> Option<JointLimits>;
    /// Effector pose in the base frame, `fMe`.
    fn effector_pose(&self) -> Result<Pose, RobotError>;
    /// Camera pose in the base frame, `fMc`.
    fn camera_pose(&self) -> Result<Pose, RobotError>;
    /// Twist transform from the effector to the camera, `cVe`.
    fn camera_from_effector(&self) -> Matrix6<f64>;
    /// The Jacobian of the effector in its own frame, `eJe(q)` (6 × n).
    fn effector_jacobian(&self) -> Result<DMatrix<f64>, RobotError>;
    /// The Jacobian of the camera in its own frame, ᶜJ_q = ᶜV_e ᵉJ_e (6 × n): joint velocities
    /// to the camera twist.
    fn camera_jacobian(&self) -> Result<DMatrix<f64>, RobotError> {
        let e_j_e = self.effector_jacobian()?;
        let c_v_e = DMatrix::from_column_slice(6, 6, self.camera_from_effector().as_slice());
        Ok(c_v_e * e_j_e)
    }
    /// Joints that put the camera at `f_m_c`, near the current ones; `Ok(None)` when out of
    /// reach; `Err` for a robot without joints.
    fn joints_at(&self, f_m_c: &Pose) -> Result<Option<DVector<f64>>, RobotError>;
    /// Applies joint velocities q̇ (n values) for one period, after the robot's own bounds;
    /// returns the q̇ applied. A non-finite or wrongly sized command is refused, the robot
    /// not moved.
    fn apply_joint_velocity(&mut self, q_dot: &DVector<f64>) -> Result<DVector<f64>, RobotError>;
    /// Applies a velocity in `frame` for one period (`vpRobot::setVelocity`); a camera twist is
    /// sent as q̇ = ᶜJ_q⁺ v. Returns the q̇ applied.
    fn set_velocity(&mut self, frame: VelocityFrame, velocity: &DVector<f64>) -> Result<DVector<f64>, RobotError> {
        match frame {
            VelocityFrame::Joint => self.apply_joint_velocity(velocity),
            VelocityFrame::Camera => {
                if velocity.len() != 6 {
                    return Err(RobotError::Invalid(format!(
                        "a camera velocity has 6 values (v, ω), not {}",
                        velocity.len()
                    )));
                }
                let jacobian = self.camera_jacobian()?;
                let q_dot = jacobian
                    .pseudo_inverse(1e-10)
                    .map_err(|e| RobotError::Invalid(format!("camera Jacobian not invertible: {e}")))?
                    * velocity;
                self.apply_joint_velocity(&q_dot)
            }
        }
    }
}

/// Refuses a command of the wrong size or with a non-finite value, naming the joint.
pub fn check_command(q_dot: &DVector<f64>, joints: usize) -> Result<(), RobotError> {
    if q_dot.len() != joints {
        return Err(RobotError::Invalid(format!("a command of {} values for {joints} joints", q_dot.len())));
    }
    match q_dot.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(RobotError::Invalid(format!("joint velocity {} is {}", i + 1, q_dot[i]))),
        None => Ok(()),
    }
}
