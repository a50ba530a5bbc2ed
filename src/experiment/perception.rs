//! The perception of a closed-loop run: ideal (analytic) or from rendered images.

use super::closed_loop::LoopError;
use super::config::PerceptionMode;
use crate::geometry::Pose;
use crate::perception::measurement::{ideal_measurement, Measurement};
use crate::world::scene::Scene;

/// Where measurements come from.
pub enum Perception {
    Ideal,
}

impl Perception {
    pub fn mode(&self) -> PerceptionMode {
        match self {
            Perception::Ideal => PerceptionMode::Ideal,
        }
    }

    /// The measurement with the eye-in-hand camera at `f_m_c` (true pose, for rendering or
    /// for the analytic values).
    pub fn perceive(&mut self, scene: &Scene, f_m_c: &Pose, _iteration: usize) -> Result<Measurement, LoopError> {
        match self {
            Perception::Ideal => Ok(ideal_measurement(scene, f_m_c)),
        }
    }
}
