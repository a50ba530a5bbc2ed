//! The 2D Cartesian point robot of §III-C4, §IV-A b and §IV-C: q = (x, y), q̇ = v, walls as
//! distance constraints (one feature per wall, signed: negative beyond the wall), integrated
//! with a fixed step; and the weight curve of one feature (Fig. 6).

mod scenario;
mod simulate;
mod wall;
mod weight_curve;

pub use scenario::{
    Scenario, ScenarioError, ToyScenario, Variant, WallConstraint, MAX_COORDINATE, MAX_DT, MAX_ITERATIONS,
    MAX_NAME_LENGTH, MAX_VARIANTS, MAX_WALLS, TOLERANCE_RANGE,
};
pub use simulate::{run, simulate, StopReason, ToyError, ToyIteration, ToyOutcome, ToyRun};
pub use wall::{Wall, WallSide};
pub use weight_curve::{WeightCurve, WeightCurveConfig, WeightSample};
