//! What stops a closed-loop run with an error (as opposed to a [`super::Stop`], which is how a
//! run ends): a robot, ViSP or record failure, or a set-up the loop cannot run. It has its own
//! file because every stage of the loop returns it.

use crate::record::RecordError;
use crate::robot::RobotError;

#[derive(Debug, thiserror::Error)]
pub enum LoopError {
    #[error(transparent)]
    Robot(#[from] RobotError),
    #[cfg(feature = "visp")]
    #[error(transparent)]
    Visp(#[from] crate::visp::VispError),
    #[error(transparent)]
    Record(#[from] RecordError),
    #[error("{0}")]
    Setup(String),
}

impl LoopError {
    /// A set-up error from any message.
    pub fn setup(message: impl std::fmt::Display) -> Self {
        LoopError::Setup(message.to_string())
    }
}
