//! Case 0 against ViSP: at each command, `vpServo` PBVS (joint space, same features, same gain)
//! computes its own q̇ from what the law saw; the largest difference is kept.

use super::super::run::{Observer, Step};
use super::super::LoopError;
use crate::visp::{Servo, ServoInteraction};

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
        self.servo.set_robot(&plant.c_v_e, &plant.e_j_e)?;
        self.servo.set_pbvs(step.measured_cd_m_c)?;
        let theirs = self.servo.compute()?;
        self.max_difference = self.max_difference.max((theirs - step.command.q_dot).abs().max());
        Ok(())
    }
}
