//! The run record: one `log.jsonl` line per command, written and flushed as the run goes (see
//! [`crate::record`]), and `summary.json` when the caller finishes it, however the run ended.

use super::super::run::{Observer, Step};
use super::super::LoopError;
use crate::record::{IterationRecord, Rows, RunEnd, RunRecorder, Summary};
use serde_json::{json, Map, Value};
use std::path::Path;

pub struct Records {
    recorder: RunRecorder,
}

impl Records {
    /// Creates `dir/log.jsonl`.
    pub fn create(dir: &Path) -> Result<Self, LoopError> {
        Ok(Records { recorder: RunRecorder::create(dir)? })
    }

    /// Commands logged so far.
    pub fn iterations(&self) -> usize {
        self.recorder.iterations()
    }

    /// Writes `dir/summary.json` for a run that went to its own end, with the caller's fields.
    pub fn finish(self, converged: bool, stop_reason: &str, extra: Map<String, Value>) -> Result<Summary, LoopError> {
        self.finish_as(RunEnd::Completed, converged, stop_reason, extra)
    }

    /// Writes `dir/summary.json`: how the run ended (completed, interrupted, failed), and the
    /// caller's fields.
    pub fn finish_as(
        self,
        end: RunEnd,
        converged: bool,
        stop_reason: &str,
        extra: Map<String, Value>,
    ) -> Result<Summary, LoopError> {
        Ok(self.recorder.finish_as(end, converged, stop_reason, extra)?)
    }
}

impl Observer for Records {
    fn step(&mut self, step: &Step) -> Result<(), LoopError> {
        let truth = step.truth;
        let q: &[f64] = truth.plant.q.as_ref().map_or(&[], |q| q.as_slice());
        if self.recorder.iterations() == 0 && q.len() == 6 {
            self.recorder.name_configuration(Rows::gantry_joints("the gantry's joint positions"));
        }
        let command = step.command;
        let mut record = match &command.step {
            Some(output) => IterationRecord::from_step(truth.iteration, q, step.groups, output),
            None => {
                IterationRecord::unweighted(truth.iteration, q, command.q_dot.as_slice(), command.lambda, step.groups)
            }
        };
        // The command as sent (after this project's step guard, when it is on).
        record.q_dot = command.q_dot.iter().copied().collect();
        record.extra.insert("time".into(), json!(truth.time));
        record.extra.insert("step_scale".into(), json!(command.scale));
        record.extra.insert("camera_position".into(), json!(truth.plant.f_m_c.translation.vector.as_slice()));
        Ok(self.recorder.log(&record)?)
    }
}
