//! The 2D Cartesian point robot of §III-C4, §IV-A b and §IV-C: q = (x, y), q̇ = v, walls as
//! distance constraints (one feature per wall), integrated with a fixed step.

mod scenario;
mod simulate;
mod wall;

pub use scenario::{Scenario, ScenarioError, Variant, WallConstraint};
pub use simulate::{run, StopReason, ToyError, ToyIteration, ToyRun};
pub use wall::Wall;
