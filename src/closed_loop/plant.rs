//! The plant of the loop: what the command moves and what the loop reads of it. Both plants take
//! six velocities: joint velocities q̇ for the gantry of §V (`vpAfma6`), the camera twist for a
//! free-flying camera (the paper's simulations, §V-F), whose "robot" is then ᶜV_e = ᵉJ_e = I₆.

use super::error::LoopError;
use crate::geometry::{exponential_map, Pose};
use crate::world::robot::{JointLimits, Robot};
use nalgebra::{Matrix6, Vector6};

/// What the loop reads of the plant at one iteration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantState {
    /// Joint positions; `None` for a free-flying camera.
    pub q: Option<Vector6<f64>>,
    /// Eye-in-hand camera pose in the base frame, `fMc`.
    pub f_m_c: Pose,
    /// Effector pose in the base frame, `fMe`.
    pub f_m_e: Pose,
    /// Twist transform from the effector to the camera, `cVe`.
    pub c_v_e: Matrix6<f64>,
    /// Robot Jacobian in the effector frame, `eJe(q)`.
    pub e_j_e: Matrix6<f64>,
    /// ᶜW_e ᵉJ_q = cVe eJe: joint velocities to the camera twist.
    pub c_w_j: Matrix6<f64>,
}

/// A plant the loop can drive.
pub trait Plant {
    fn state(&self) -> Result<PlantState, LoopError>;
    /// Control period, seconds.
    fn period(&self) -> f64;
    /// The joint limits the joint constraint (§V-D) keeps, when the plant has joints.
    fn joint_limits(&self) -> Option<JointLimits>;
    /// Joints that put the camera at `f_m_c`, near the current ones (the goal of the joint
    /// features); `Ok(None)` when out of reach; `Err` for a plant without joints.
    fn joints_at(&self, f_m_c: &Pose) -> Result<Option<Vector6<f64>>, LoopError>;
    /// Applies a command (six velocities) for one period; returns the camera twist the plant
    /// applied (after its own bounds), as a robot's controller reports it.
    fn actuate(&mut self, command: &Vector6<f64>) -> Result<Vector6<f64>, LoopError>;
}

/// A camera moved directly by its twist, optionally bounded.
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

impl Plant for FreeFlying {
    fn state(&self) -> Result<PlantState, LoopError> {
        Ok(PlantState {
            q: None,
            f_m_c: self.f_m_c,
            f_m_e: self.f_m_c,
            c_v_e: Matrix6::identity(),
            e_j_e: Matrix6::identity(),
            c_w_j: Matrix6::identity(),
        })
    }

    fn period(&self) -> f64 {
        self.period
    }

    fn joint_limits(&self) -> Option<JointLimits> {
        None
    }

    fn joints_at(&self, _: &Pose) -> Result<Option<Vector6<f64>>, LoopError> {
        Err(LoopError::setup("a free-flying camera has no joints: this law needs the gantry"))
    }

    /// The camera moves by exp(v dt) in its own frame: fMc' = fMc exp(v dt).
    fn actuate(&mut self, command: &Vector6<f64>) -> Result<Vector6<f64>, LoopError> {
        let mut twist = *command;
        if let Some((translation, rotation)) = self.max_velocity {
            let v = twist.fixed_rows::<3>(0).norm() / translation;
            let w = twist.fixed_rows::<3>(3).norm() / rotation;
            let excess = v.max(w);
            if excess > 1.0 {
                twist /= excess;
            }
        }
        self.f_m_c *= exponential_map(&twist, self.period);
        Ok(twist)
    }
}

/// The gantry of §V: [`Robot`] on `vpAfma6`, joints saturated and stopped at the physical limits.
pub struct Gantry {
    robot: Robot,
    c_v_e: Matrix6<f64>,
}

impl Gantry {
    pub fn new(robot: Robot) -> Result<Self, LoopError> {
        let c_v_e = robot.c_v_e()?;
        Ok(Gantry { robot, c_v_e })
    }

    pub fn robot(&self) -> &Robot {
        &self.robot
    }
}

impl Plant for Gantry {
    fn state(&self) -> Result<PlantState, LoopError> {
        let e_j_e = self.robot.e_j_e()?;
        Ok(PlantState {
            q: Some(*self.robot.q()),
            f_m_c: self.robot.f_m_c()?,
            f_m_e: self.robot.f_m_e()?,
            c_v_e: self.c_v_e,
            e_j_e,
            c_w_j: self.c_v_e * e_j_e,
        })
    }

    fn period(&self) -> f64 {
        self.robot.period()
    }

    fn joint_limits(&self) -> Option<JointLimits> {
        Some(*self.robot.experiment_limits())
    }

    fn joints_at(&self, f_m_c: &Pose) -> Result<Option<Vector6<f64>>, LoopError> {
        Ok(self.robot.model().inverse(f_m_c, self.robot.q())?)
    }

    /// The joints move by the saturated, clamped q̇; the camera twist is ᶜV_e ᵉJ_e(q) q̇ at the
    /// joints before the step.
    fn actuate(&mut self, command: &Vector6<f64>) -> Result<Vector6<f64>, LoopError> {
        let c_w_j = self.c_v_e * self.robot.e_j_e()?;
        let step = self.robot.step(command)?;
        Ok(c_w_j * step.applied)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bound scales the twist as a whole: the larger excess sets the factor, the direction
    /// is kept, and what the plant applied is what it reports.
    #[test]
    fn free_flying_bound_keeps_the_direction() {
        let mut plant = FreeFlying::new(Pose::identity(), 0.1);
        plant.max_velocity = Some((0.2, 0.7));
        let command = Vector6::new(0.3, 0.0, 0.4, 0.0, 0.7, 0.0);
        let applied = plant.actuate(&command).expect("actuate");
        assert!((applied.fixed_rows::<3>(0).norm() - 0.2).abs() < 1e-12, "0.5 m/s scaled to 0.2");
        assert!((applied - command * 0.4).norm() < 1e-12);
        let f_m_c = plant.state().expect("state").f_m_c;
        assert!((f_m_c.translation.vector - exponential_map(&applied, 0.1).translation.vector).norm() < 1e-12);
        let slow = Vector6::new(0.01, 0.0, 0.0, 0.0, 0.0, 0.1);
        assert_eq!(plant.actuate(&slow).expect("actuate"), slow, "under the bound: unchanged");
    }
}
