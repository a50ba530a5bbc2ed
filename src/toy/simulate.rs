use super::scenario::{Scenario, Variant};
use crate::control::{ControlError, Controller, FeatureGroup, MinimalRow, StepOutput};
use crate::record::{IterationRecord, RecordError, RunRecorder};
use nalgebra::{DMatrix, DVector, Vector2};

/// Why a run stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopReason {
    Converged,
    /// eq 46 held for `stall_iterations` steps with the escape disabled.
    LocalMinimum,
    MaxIterations,
}

impl StopReason {
    pub fn as_str(&self) -> &'static str {
        match self {
            StopReason::Converged => "converged",
            StopReason::LocalMinimum => "local_minimum",
            StopReason::MaxIterations => "max_iterations",
        }
    }
}

/// What the loop saw at one iteration.
#[derive(Debug, Clone, PartialEq)]
pub struct ToyIteration {
    pub position: Vector2<f64>,
    pub velocity: Vector2<f64>,
    pub distances: Vec<f64>,
    pub wall_weights: Vec<f64>,
    pub minimal: Vec<MinimalRow>,
    pub lambda: f64,
    pub alpha: f64,
    pub weighted_error_norm: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct ToyRun {
    pub iterations: Vec<ToyIteration>,
    pub stop: StopReason,
    pub final_position: Vector2<f64>,
}

#[derive(Debug, thiserror::Error)]
pub enum ToyError {
    #[error(transparent)]
    Control(#[from] ControlError),
    #[error(transparent)]
    Record(#[from] RecordError),
}

/// Runs one variant of the scenario; with a recorder, logs every iteration.
pub fn run(scenario: &Scenario, variant: &Variant, mut recorder: Option<&mut RunRecorder>) -> Result<ToyRun, ToyError> {
    let walls = scenario.walls.len();
    let mut controller = Controller::new(variant.settings);
    let position = FeatureGroup::task(
        "position",
        DVector::from_row_slice(&scenario.start),
        DVector::from_row_slice(&variant.goal.unwrap_or(scenario.goal)),
        DMatrix::identity(2, 2),
    );
    let mut distance = FeatureGroup::new("walls", walls, 2)
        .constrained(vec![scenario.limits; walls], variant.weighting)
        .with_progress();
    distance.desired.fill(scenario.constraint.desired);
    let mut groups = [position, distance];
    let mut p = Vector2::from(scenario.start);
    let mut iterations = Vec::new();
    let mut stalled = 0;
    let mut stop = StopReason::MaxIterations;
    for iter in 0..scenario.max_iterations {
        groups[0].value.copy_from_slice(p.as_slice());
        for (k, wall) in scenario.walls.iter().enumerate() {
            let (d, gradient) = wall.distance(&p);
            groups[1].value[k] = d;
            groups[1].jacobian.row_mut(k).copy_from(&gradient.transpose());
        }
        let step: StepOutput = controller.step(&groups)?;
        let v = Vector2::new(step.q_dot[0], step.q_dot[1]);
        if let Some(r) = recorder.as_deref_mut() {
            r.log(&IterationRecord::from_step(iter, p.as_slice(), &groups, &step))?;
        }
        iterations.push(ToyIteration {
            position: p,
            velocity: v,
            distances: groups[1].value.iter().copied().collect(),
            wall_weights: step.groups[1].weights.iter().copied().collect(),
            minimal: step.groups[1].minimal.clone(),
            lambda: step.lambda,
            alpha: step.alpha,
            weighted_error_norm: step.weighted_error_norm,
        });
        if step.task_error_norm < scenario.tolerance {
            stop = StopReason::Converged;
            break;
        }
        stalled = if step.local_minimum && !variant.settings.escape.enabled { stalled + 1 } else { 0 };
        if stalled >= scenario.stall_iterations.max(1) {
            stop = StopReason::LocalMinimum;
            break;
        }
        p += v * scenario.dt;
    }
    Ok(ToyRun { iterations, stop, final_position: p })
}
