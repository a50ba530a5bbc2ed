use super::scenario::{Scenario, Variant};
use super::wall::WallSide;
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
    /// Signed distance to each wall, negative beyond it.
    pub distances: Vec<f64>,
    pub wall_weights: Vec<f64>,
    pub minimal: Vec<MinimalRow>,
    pub lambda: f64,
    pub alpha: f64,
    pub weighted_error_norm: f64,
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToyOutcome {
    pub stop: StopReason,
    pub iterations: usize,
    /// The last position observed (the last iteration's).
    pub final_position: Vector2<f64>,
    pub final_weighted_error: f64,
}

/// A run with every iteration kept.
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

/// Runs one variant, keeping every iteration (at most `max_iterations`).
pub fn run(scenario: &Scenario, variant: &Variant) -> Result<ToyRun, ToyError> {
    let mut iterations = Vec::new();
    let outcome = simulate(scenario, variant, None, |i| iterations.push(i.clone()))?;
    Ok(ToyRun { iterations, stop: outcome.stop, final_position: outcome.final_position })
}

/// Runs one variant: each iteration goes to `observe` and, with a recorder, to the log; none is
/// kept here.
pub fn simulate(
    scenario: &Scenario,
    variant: &Variant,
    mut recorder: Option<&mut RunRecorder>,
    mut observe: impl FnMut(&ToyIteration),
) -> Result<ToyOutcome, ToyError> {
    let walls = scenario.walls.len();
    let mut sides: Vec<WallSide> = scenario.walls.iter().copied().map(WallSide::new).collect();
    let mut controller = Controller::new(variant.settings);
    let position = FeatureGroup::task(
        "position",
        DVector::from_row_slice(&scenario.start),
        DVector::from_row_slice(&scenario.goal_of(variant)),
        DMatrix::identity(2, 2),
    );
    let mut distance = FeatureGroup::new("walls", walls, 2)
        .constrained(vec![scenario.limits; walls], variant.weighting)
        .with_progress();
    distance.desired.fill(scenario.constraint.desired);
    let mut groups = [position, distance];
    let mut p = Vector2::from(scenario.start);
    let mut stalled = 0;
    let mut outcome =
        ToyOutcome { stop: StopReason::MaxIterations, iterations: 0, final_position: p, final_weighted_error: 0.0 };
    for iter in 0..scenario.max_iterations {
        groups[0].value.copy_from_slice(p.as_slice());
        for (k, side) in sides.iter().enumerate() {
            let (d, gradient) = side.distance(&p);
            groups[1].value[k] = d;
            groups[1].jacobian.row_mut(k).copy_from(&gradient.transpose());
        }
        let step: StepOutput = controller.step(&groups)?;
        let v = Vector2::new(step.q_dot[0], step.q_dot[1]);
        if let Some(r) = recorder.as_deref_mut() {
            r.log(&IterationRecord::from_step(iter, p.as_slice(), &groups, &step))?;
        }
        observe(&ToyIteration {
            position: p,
            velocity: v,
            distances: groups[1].value.iter().copied().collect(),
            wall_weights: step.groups[1].weights.iter().copied().collect(),
            minimal: step.groups[1].minimal.clone(),
            lambda: step.lambda,
            alpha: step.alpha,
            weighted_error_norm: step.weighted_error_norm,
        });
        outcome.iterations = iter + 1;
        outcome.final_position = p;
        outcome.final_weighted_error = step.weighted_error_norm;
        if step.task_error_norm < scenario.tolerance {
            outcome.stop = StopReason::Converged;
            break;
        }
        stalled = if step.local_minimum && !variant.settings.escape.enabled { stalled + 1 } else { 0 };
        if stalled >= scenario.stall_iterations {
            outcome.stop = StopReason::LocalMinimum;
            break;
        }
        let next = p + v * scenario.dt;
        for side in &mut sides {
            side.step(&p, &next);
        }
        p = next;
    }
    Ok(outcome)
}
