//! What watches a run ([`super::Observer`]): the facts the paper's figures state, the run record
//! (`log.jsonl`), the series behind the figures, the annotated views, the check against
//! ViSP's `vpServo`, a progress bar for people, and the raw camera streams for replay.

//!
//! Without the `visp` feature: the facts, the record and the series.

mod facts;
#[cfg(feature = "visp")]
mod frames;
mod history;
#[cfg(feature = "visp")]
mod progress;
mod records;
#[cfg(feature = "visp")]
mod streams;
#[cfg(feature = "visp")]
mod visp_check;

pub use facts::{Facts, JointPass};
#[cfg(feature = "visp")]
pub use frames::Frames;
pub use history::History;
#[cfg(feature = "visp")]
pub use progress::{progress_bar, Progress};
pub use records::Records;
#[cfg(feature = "visp")]
pub use streams::{Replay, Streams};
#[cfg(feature = "visp")]
pub use visp_check::VispPbvsCheck;
