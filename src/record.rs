//! The record of a closed-loop run, shared by the toy robot and the robot experiment:
//! `DIR/log.jsonl` (one JSON object per iteration) and `DIR/summary.json`.
//!
//! Each log line has `iter`, `q`, `v`, `lambda`, `alpha`, `weights` and `errors` (group → array),
//! `margins` (constraint group → smallest distance to its physical bound), `weighting`
//! (constraint group → the weighting of each row: safe, minimal, generic or capped), `h_min` and
//! `injection` (group with minimal weights → {row: value} of h^min (eq 42) and μ (eq 44) for
//! the rows where they were computed; a NaN would show as a null, so none is ever written),
//! `local_minimum`, `rank_deficient`, plus any caller fields. The summary has `converged`, `iterations`,
//! `stop_reason`, per constraint group `max_weight`, `min_margin`, `violations` (steps with a
//! feature at or beyond its bound), plus any caller fields.

use crate::control::{AppliedWeighting, FeatureGroup, RankStatus, StepOutput, Weighting};
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    #[error("{path}: {message}")]
    Io { path: String, message: String },
}

fn io_error(path: &Path, e: impl std::fmt::Display) -> RecordError {
    RecordError::Io { path: path.display().to_string(), message: e.to_string() }
}

/// One line of `log.jsonl`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IterationRecord {
    pub iter: usize,
    pub q: Vec<f64>,
    pub v: Vec<f64>,
    pub lambda: f64,
    pub alpha: f64,
    pub weights: BTreeMap<String, Vec<f64>>,
    pub errors: BTreeMap<String, Vec<f64>>,
    pub margins: BTreeMap<String, f64>,
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub weighting: BTreeMap<String, Vec<AppliedWeighting>>,
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub h_min: BTreeMap<String, BTreeMap<usize, f64>>,
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub injection: BTreeMap<String, BTreeMap<usize, f64>>,
    pub local_minimum: bool,
    pub rank_deficient: bool,
    #[serde(flatten)]
    pub extra: Map<String, Value>,
}

impl IterationRecord {
    /// The record of a controller step over `groups` (the ones given to `step`), robot state `q`.
    pub fn from_step(iter: usize, q: &[f64], groups: &[FeatureGroup], step: &StepOutput) -> Self {
        let applied: Vec<(Vec<f64>, Vec<f64>)> = step
            .groups
            .iter()
            .map(|out| (out.weights.iter().copied().collect(), out.errors.iter().copied().collect()))
            .collect();
        let mut record = Self::with_groups(iter, q, step.q_dot.as_slice(), step.lambda, groups, applied);
        for (group, out) in groups.iter().zip(&step.groups) {
            let Some(constraint) = &group.constraint else { continue };
            record.weighting.insert(group.name.clone(), out.weighting.clone());
            if constraint.weighting == Weighting::Minimal {
                record.h_min.insert(group.name.clone(), out.minimal.iter().map(|m| (m.row, m.weight.value)).collect());
                record.injection.insert(group.name.clone(), out.minimal.iter().map(|m| (m.row, m.injection)).collect());
            }
        }
        record.alpha = step.alpha;
        record.local_minimum = step.local_minimum;
        record.rank_deficient = matches!(step.rank, RankStatus::Deficient { .. });
        record
    }

    /// The record of a law with no weights of its own (ViSP's tasks, a QP): each group at its
    /// task weight hᵗ.
    pub fn unweighted(iter: usize, q: &[f64], v: &[f64], lambda: f64, groups: &[FeatureGroup]) -> Self {
        let applied =
            groups.iter().map(|g| (vec![g.task_weight; g.rows()], g.error().iter().copied().collect())).collect();
        Self::with_groups(iter, q, v, lambda, groups, applied)
    }

    /// Weights and errors per group (in `groups` order), margins from the groups' constraints.
    fn with_groups(
        iter: usize,
        q: &[f64],
        v: &[f64],
        lambda: f64,
        groups: &[FeatureGroup],
        applied: Vec<(Vec<f64>, Vec<f64>)>,
    ) -> Self {
        let mut weights = BTreeMap::new();
        let mut errors = BTreeMap::new();
        let mut margins = BTreeMap::new();
        for (group, (w, e)) in groups.iter().zip(applied) {
            weights.insert(group.name.clone(), w);
            errors.insert(group.name.clone(), e);
            if let Some(c) = &group.constraint {
                let margin =
                    c.limits.iter().zip(group.value.iter()).map(|(l, &s)| l.margin(s)).fold(f64::INFINITY, f64::min);
                margins.insert(group.name.clone(), margin);
            }
        }
        IterationRecord {
            iter,
            q: q.to_vec(),
            v: v.to_vec(),
            lambda,
            alpha: 1.0,
            weights,
            errors,
            margins,
            weighting: BTreeMap::new(),
            h_min: BTreeMap::new(),
            injection: BTreeMap::new(),
            local_minimum: false,
            rank_deficient: false,
            extra: Map::new(),
        }
    }
}

/// Per constraint group facts of a run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ConstraintSummary {
    pub max_weight: f64,
    pub min_margin: f64,
    pub violations: usize,
}

/// `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    pub converged: bool,
    pub iterations: usize,
    pub stop_reason: String,
    pub constraints: BTreeMap<String, ConstraintSummary>,
    #[serde(flatten)]
    pub extra: Map<String, Value>,
}

/// Writes the log as the run goes and gathers the summary.
pub struct RunRecorder {
    dir: PathBuf,
    log: BufWriter<File>,
    iterations: usize,
    constraints: BTreeMap<String, ConstraintSummary>,
}

impl RunRecorder {
    /// Creates `dir` and `dir/log.jsonl`.
    pub fn create(dir: &Path) -> Result<Self, RecordError> {
        std::fs::create_dir_all(dir).map_err(|e| io_error(dir, e))?;
        let path = dir.join("log.jsonl");
        let log = BufWriter::new(File::create(&path).map_err(|e| io_error(&path, e))?);
        Ok(RunRecorder { dir: dir.to_path_buf(), log, iterations: 0, constraints: BTreeMap::new() })
    }

    /// Appends one iteration; constraint statistics are taken from its weights and margins.
    pub fn log(&mut self, record: &IterationRecord) -> Result<(), RecordError> {
        for (name, &margin) in &record.margins {
            let max_weight = record.weights.get(name).map_or(0.0, |w| w.iter().copied().fold(0.0, f64::max));
            let entry = self.constraints.entry(name.clone()).or_insert(ConstraintSummary {
                max_weight: 0.0,
                min_margin: f64::INFINITY,
                violations: 0,
            });
            entry.max_weight = entry.max_weight.max(max_weight);
            entry.min_margin = entry.min_margin.min(margin);
            entry.violations += usize::from(margin <= 0.0);
        }
        self.iterations += 1;
        let path = self.dir.join("log.jsonl");
        serde_json::to_writer(&mut self.log, record).map_err(|e| io_error(&path, e))?;
        self.log.write_all(b"\n").map_err(|e| io_error(&path, e))
    }

    /// Flushes the log and writes `summary.json`.
    pub fn finish(
        mut self,
        converged: bool,
        stop_reason: &str,
        extra: Map<String, Value>,
    ) -> Result<Summary, RecordError> {
        let log_path = self.dir.join("log.jsonl");
        self.log.flush().map_err(|e| io_error(&log_path, e))?;
        let summary = Summary {
            converged,
            iterations: self.iterations,
            stop_reason: stop_reason.to_string(),
            constraints: self.constraints,
            extra,
        };
        let path = self.dir.join("summary.json");
        let text = serde_json::to_string_pretty(&summary).map_err(|e| io_error(&path, e))?;
        std::fs::write(&path, text + "\n").map_err(|e| io_error(&path, e))?;
        Ok(summary)
    }
}
