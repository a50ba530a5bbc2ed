//! A camera moved directly by its twist (the paper's simulations, §V-F): its six "joints" are
//! the twist, so ᶜV_e = ᵉJ_e = I₆ and it has no joint positions or limits.

use super::{check_command, JointLimits, RobotError, VelocityRobot};
use crate::geometry::{exponential_map, Pose};
use nalgebra::{DMatrix, DVector, Matrix6, Vector6};

/// A free-flying camera, optionally bounded in speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FreeFlying {
    f_m_c: Pose,
    period: f64,
    /// Largest translation (m/s) and rotation (rad/s) speed; the twist is scaled down as a whole
    /// to respect both (as `vpRobot::saturateVelocities`), so its direction is kept. `None`, the
    /// paper's simulations: unbounded.
    pub max_velocity: Option<(f64, f64)>,
}

impl FreeFlying {
    pub fn new(f_m_c: Pose, period: f64) -> Self {
        FreeFlying { f_m_c, period, max_velocity: None }
    }
}

impl VelocityRobot for FreeFlying {
    fn joint_count(&self) -> usize {
        6
    }

    fn period(&self) -> f64 {
        self.period
    }

    fn joint_positions(&self) -> Option<DVector<f64>> {
        None
    }

    fn joint_limits(&self) -> Option<JointLimits> {
        None
    }

    fn effector_pose(&self) -> Result<Pose, RobotError> {
        Ok(self.f_m_c)
    }

    fn camera_pose(&self) -> Result<Pose, RobotError> {
        Ok(self.f_m_c)
    }

    fn camera_from_effector(&self) -> Matrix6<f64> {
        Matrix6::identity()
    }

    fn effector_jacobian(&self) -> Result<DMatrix<f64>, RobotError> {
        Ok(DMatrix::identity(6, 6))
    }

    fn joints_at(&self, _: &Pose) -> Result<Option<DVector<f64>>, RobotError> {
        Err(RobotError::Invalid("a free-flying camera has no joints: this law needs a robot with joints".to_owned()))
    }

    /// The camera moves by exp(v dt) in its own frame: fMc' = fMc exp(v dt).
    fn apply_joint_velocity(&mut self, q_dot: &DVector<f64>) -> Result<DVector<f64>, RobotError> {
        check_command(q_dot, 6)?;
        let mut twist = Vector6::from_column_slice(q_dot.as_slice());
        if let Some((translation, rotation)) = self.max_velocity {
            let v = twist.fixed_rows::<3>(0).norm() / translation;
            let w = twist.fixed_rows::<3>(3).norm() / rotation;
            let excess = v.max(w);
            if excess > 1.0 {
                twist /= excess;
            }
        }
        self.f_m_c *= exponential_map(&twist, self.period);
        Ok(DVector::from_column_slice(twist.as_slice()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::VelocityFrame;

    /// The bound scales the twist as a whole: the larger excess sets the factor, the direction
    /// is kept, and what the camera applied is what it reports.
    #[test]
    fn the_bound_keeps_the_direction() {
        let mut camera = FreeFlying::new(Pose::identity(), 0.1);
        camera.max_velocity = Some((0.2, 0.7));
        let command = DVector::from_column_slice(&[0.3, 0.0, 0.4, 0.0, 0.7, 0.0]);
        let applied = camera.set_velocity(VelocityFrame::Camera, &command).expect("set_velocity");
        assert!((applied.fixed_rows::<3>(0).norm() - 0.2).abs() < 1e-12, "0.5 m/s scaled to 0.2");
        assert!((&applied - &command * 0.4).norm() < 1e-12);
        let twist = Vector6::from_column_slice(applied.as_slice());
        let f_m_c = camera.camera_pose().expect("pose");
        assert!((f_m_c.translation.vector - exponential_map(&twist, 0.1).translation.vector).norm() < 1e-12);
        let slow = DVector::from_column_slice(&[0.01, 0.0, 0.0, 0.0, 0.0, 0.1]);
        assert_eq!(camera.apply_joint_velocity(&slow).expect("apply"), slow, "under the bound: unchanged");
    }

    #[test]
    fn a_command_of_the_wrong_size_or_not_finite_is_refused() {
        let mut camera = FreeFlying::new(Pose::identity(), 0.1);
        let short = DVector::from_column_slice(&[0.0; 5]);
        assert!(camera.apply_joint_velocity(&short).unwrap_err().to_string().contains("5 values for 6 joints"));
        let nan = DVector::from_column_slice(&[0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0]);
        assert!(camera.apply_joint_velocity(&nan).unwrap_err().to_string().contains("joint velocity 2 is NaN"));
        assert_eq!(camera.camera_pose().expect("pose"), Pose::identity(), "refused: not moved");
    }
}
