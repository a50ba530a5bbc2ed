//! The series behind the experiment's figures (Figs 14, 15, 18–20).

use super::super::run::{Observer, Step, Truth};
use super::super::LoopError;
use nalgebra::{DVector, Vector3, Vector6};
use std::collections::BTreeMap;

/// Per-iteration series.
#[derive(Debug, Clone, Default)]
pub struct History {
    /// Joints at every iteration (empty vectors for a robot without joints).
    pub q: Vec<DVector<f64>>,
    /// The joint command sent to the robot, per command.
    pub q_dot: Vec<DVector<f64>>,
    /// Camera twist in the camera frame (v, ω), per command.
    pub camera_velocity: Vec<Vector6<f64>>,
    /// True s_3d − s*_3d at every iteration.
    pub pbvs_error: Vec<Vector6<f64>>,
    /// λ per command.
    pub lambda: Vec<f64>,
    /// Algorithm 1's escape factor α per command (1 for a law without it).
    pub alpha: Vec<f64>,
    /// Group name → weights of its rows, per command.
    pub weights: BTreeMap<String, Vec<Vec<f64>>>,
    /// Camera position in the base frame at every iteration.
    pub camera_position: Vec<Vector3<f64>>,
}

impl Observer for History {
    fn truth(&mut self, truth: &Truth) -> Result<(), LoopError> {
        self.q.push(truth.plant.q.clone().unwrap_or_else(|| DVector::zeros(0)));
        self.pbvs_error.push(Vector6::from_row_slice(&crate::geometry::pose_to_vector(&truth.cd_m_c)));
        self.camera_position.push(truth.plant.f_m_c.translation.vector);
        Ok(())
    }

    fn step(&mut self, step: &Step) -> Result<(), LoopError> {
        let command = step.command;
        for (k, group) in step.groups.iter().enumerate() {
            let weights: Vec<f64> = match &command.step {
                Some(output) => output.groups[k].weights.iter().copied().collect(),
                None => vec![group.task_weight; group.rows()],
            };
            self.weights.entry(group.name.clone()).or_default().push(weights);
        }
        self.lambda.push(command.lambda);
        self.alpha.push(command.step.as_ref().map_or(1.0, |s| s.alpha));
        self.camera_velocity.push(command.camera_velocity);
        self.q_dot.push(command.q_dot.clone());
        Ok(())
    }
}
