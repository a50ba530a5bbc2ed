//! What the loop reads of its robot ([`crate::robot::VelocityRobot`]) at one iteration: the
//! gantry of §V, a free-flying camera (the paper's simulations, §V-F, whose "robot" is then
//! ᶜV_e = ᵉJ_e = I₆), the 7-joint arm, or a caller's robot.

use super::error::LoopError;
use crate::geometry::Pose;
use crate::robot::VelocityRobot;
use nalgebra::{DMatrix, DVector, Matrix6};

/// The robot's state at one iteration.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantState {
    /// Joint positions; `None` for a free-flying camera.
    pub q: Option<DVector<f64>>,
    /// Eye-in-hand camera pose in the base frame, `fMc`.
    pub f_m_c: Pose,
    /// Effector pose in the base frame, `fMe`.
    pub f_m_e: Pose,
    /// Twist transform from the effector to the camera, `cVe`.
    pub c_v_e: Matrix6<f64>,
    /// Robot Jacobian in the effector frame, `eJe(q)` (6 × n).
    pub e_j_e: DMatrix<f64>,
    /// ᶜW_e ᵉJ_q = cVe eJe: joint velocities to the camera twist (6 × n).
    pub c_w_j: DMatrix<f64>,
}

impl PlantState {
    /// Reads `robot` now.
    pub fn read(robot: &dyn VelocityRobot) -> Result<Self, LoopError> {
        let c_v_e = robot.camera_from_effector();
        let e_j_e = robot.effector_jacobian()?;
        let c_w_j = DMatrix::from_column_slice(6, 6, c_v_e.as_slice()) * &e_j_e;
        Ok(PlantState {
            q: robot.joint_positions(),
            f_m_c: robot.camera_pose()?,
            f_m_e: robot.effector_pose()?,
            c_v_e,
            e_j_e,
            c_w_j,
        })
    }

    /// Number of joints.
    pub fn joints(&self) -> usize {
        self.e_j_e.ncols()
    }
}
