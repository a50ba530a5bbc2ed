//! Case 0 against ViSP: at each command, `vpServo` PBVS (joint space, same features, same gain)
//! computes its own q̇ from what the law saw; the largest difference is kept.

use super::super::run::{Observer, Step};
use super::super::LoopError;
use crate::visp::{Servo, ServoInteraction};
use nalgebra::{Matrix6, Vector6};

pub struct VispPbvsCheck {
    servo: Servo,
    /// Largest |q̇_ours − q̇_vpServo| so far.
    pub max_difference: f64,
}

impl VispPbvsCheck {
    pub fn new() -> Result<Self, LoopError> {
        Ok(VispPbvsCheck { servo: Servo::new_pbvs(ServoInteraction::Current, 0)?, max_difference: 0.0 })
    }
}

impl Observer for VispPbvsCheck {
    fn step(&mut self, step: &Step) -> Result<(), LoopError> {
        let plant = &step.truth.plant;
        self.servo.set_constant_gain(step.command.lambda)?;
        if plant.e_j_e.shape() != (6, 6) {
            return Err(LoopError::setup("the check against vpServo drives six joints"));
        }
        self.servo.set_robot(&plant.c_v_e, &Matrix6::from_column_slice(plant.e_j_e.as_slice()))?;
        self.servo.set_pbvs(step.measured_cd_m_c)?;
        let theirs = self.servo.compute()?;
        let ours = Vector6::from_column_slice(step.command.q_dot.as_slice());
        self.max_difference = self.max_difference.max((theirs - ours).abs().max());
        Ok(())
    }
}
