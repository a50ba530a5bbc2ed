//! One servo loop for every command: `experiment`, `compare`, `campaign` and `bench` all run
//! through [`ServoLoop::run`], with four parts that can be swapped:
//!
//! | part | choices |
//! |---|---|
#![cfg_attr(
    feature = "visp",
    doc = " | the robot ([`crate::robot::VelocityRobot`]) | the gantry of §V on `vpAfma6` ([`crate::world::robot::Robot`]), a free-flying camera ([`crate::robot::FreeFlying`]), a caller's robot |"
)]
#![cfg_attr(
    not(feature = "visp"),
    doc = " | the robot (`crate::robot::VelocityRobot`) | the gantry of §V on `vpAfma6` (`crate::world::robot::Robot`), a free-flying camera (`crate::robot::FreeFlying`), a caller's robot |"
)]
//! | the perception ([`Perception`]) | ideal (analytic), rendered images through ViSP's trackers, a caller's [`Measure`] |
//! | the law ([`Law`], [`Method`]) | the weighted law (eq 17) on the features of a case 0–3, or a baseline of `cservo compare` |
#![cfg_attr(
    feature = "visp",
    doc = " | observers ([`Observer`]) | [`observers::Records`], [`observers::Facts`], [`observers::History`], [`observers::Frames`], [`observers::VispPbvsCheck`], [`observers::Progress`] |"
)]
#![cfg_attr(
    not(feature = "visp"),
    doc = " | observers (`Observer`) | `observers::Records`, `observers::Facts`, `observers::History`, `observers::Frames`, `observers::VispPbvsCheck`, `observers::Progress` |"
)]
//!
//! The stages of an iteration are named functions of [`ServoLoop`] (see [`run`]).

mod error;
pub mod law;
pub mod observers;
pub mod perception;
pub mod plant;
pub mod run;
pub mod stall;
pub mod tasks;

pub use error::LoopError;
pub use law::{Law, LawCommand, LawInputs, Method};
#[cfg(feature = "visp")]
pub use perception::HybridSettings;
pub use perception::{Measure, Perception, PerceptionMode, PerceptionSettings, PerceptionTimings};
pub use plant::PlantState;
pub use run::{Command, Ending, LoopSettings, Observer, Outcome, ServoLoop, Step, Stop, Truth};
pub use stall::StallSettings;
pub use tasks::{Targets, TaskSettings, Tasks};
