//! What watches a run ([`super::Observer`]): the facts the paper's figures state, the run record
//! (`log.jsonl`), the series behind the figures, the annotated views, the check against
//! ViSP's `vpServo`, a progress bar for people, and the raw camera streams for replay.

mod facts;
mod frames;
mod history;
mod progress;
mod records;
mod streams;
mod visp_check;

pub use facts::{Facts, JointPass};
pub use frames::Frames;
pub use history::History;
pub use progress::{progress_bar, Progress};
pub use records::Records;
pub use streams::{Replay, Streams};
pub use visp_check::VispPbvsCheck;
