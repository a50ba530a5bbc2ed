//! The Monte-Carlo campaign of §V-F: servoings between every ordered pair of N camera poses.

pub mod poses;
pub mod run;
pub mod servoing;
