//! One servo loop for every command: `experiment`, `compare`, `campaign` and `bench` all run
//! through [`ServoLoop::run`], with four parts that can be swapped:
//!
//! | part | choices |
//! |---|---|
//! | the plant ([`Plant`]) | the gantry of §V on `vpAfma6` ([`Gantry`]), a free-flying camera ([`FreeFlying`]) |
//! | the perception ([`Perception`]) | ideal (analytic), rendered images through ViSP's trackers, a caller's [`Measure`] |
//! | the law ([`Law`], [`Method`]) | the weighted law (eq 17) on the features of a case 0–3, or a baseline of `cservo compare` |
//! | observers ([`Observer`]) | [`observers::Records`], [`observers::Facts`], [`observers::History`], [`observers::Frames`], [`observers::VispPbvsCheck`], [`observers::Progress`] |
//!
//! The stages of an iteration are named functions of [`ServoLoop`] (see [`run`]).

mod error;
pub mod law;
pub mod observers;
pub mod perception;
pub mod plant;
pub mod run;
pub mod tasks;

pub use error::LoopError;
pub use law::{Law, LawCommand, LawInputs, Method};
pub use perception::{HybridSettings, Measure, Perception, PerceptionMode, PerceptionSettings, PerceptionTimings};
pub use plant::{FreeFlying, Gantry, Plant, PlantState};
pub use run::{Command, Ending, LoopSettings, Observer, Outcome, ServoLoop, Step, Stop, Truth};
pub use tasks::{Targets, TaskSettings, Tasks};
