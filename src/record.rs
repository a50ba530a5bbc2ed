//! The record of a closed-loop run, shared by the toy robot and the robot experiment:
//! `DIR/log.jsonl` (one JSON object per command), `DIR/log_fields.json` (what each of its arrays
//! holds, row by row, with units) and `DIR/summary.json` (how the run ended). Every field of
//! every file `cservo` writes is described in `docs/formats.md`.
//!
//! Nothing is lost when a run stops early: each log line is written whole and flushed as soon as
//! it is produced (a SIGKILL loses at most the line being written), and `summary.json` is
//! written on every ending, with its `status` (`completed`, `interrupted` or `failed`, see
//! [`RunEnd`]). Units are SI (m, rad, s) throughout, pixels for image quantities.
//!
//! Each log line has `iter`, `q`, `q_dot`, `lambda`, `alpha`, `weights` and `errors` (group →
//! array), `margins` (constraint group → smallest distance to its physical bound), `weighting`
//! (constraint group → the weighting of each row: safe, minimal, generic or capped), `h_min` and
//! `injection` (group with minimal weights → {row: value} of h^min (eq 42) and μ (eq 44) for
//! the rows where they were computed; a NaN would show as a null, so none is ever written),
//! `local_minimum`, `rank_deficient`, plus any caller fields. The summary has `status` (and
//! `detail`), `converged`, `iterations`, `stop_reason`, per constraint group `max_weight`,
//! `min_margin`, `violations` (steps with a feature at or beyond its bound), plus the caller's
//! fields, none of which may repeat a key of its own.

use crate::control::{AppliedWeighting, FeatureGroup, RankStatus, StepOutput, Weighting};
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    #[error("{path}: {message}")]
    Io { path: String, message: String },
}

fn io_error(path: &Path, e: impl std::fmt::Display) -> RecordError {
    RecordError::Io { path: path.display().to_string(), message: e.to_string() }
}

/// How a run ended, as `summary.json` states it (`"status"`, and `"detail"` but when completed).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "status", content = "detail")]
pub enum RunEnd {
    /// The run went to its own end (converged, a sensor lost, the iteration limit…).
    Completed,
    /// Stopped by a signal (`SIGINT` or `SIGTERM`); what was finished is kept.
    Interrupted(String),
    /// Stopped by an error, with its message.
    Failed(String),
}

impl RunEnd {
    /// `completed`, `interrupted (SIGINT)`, `failed: …`, for tables.
    pub fn describe(&self) -> String {
        match self {
            RunEnd::Completed => "completed".to_owned(),
            RunEnd::Interrupted(signal) => format!("interrupted ({signal})"),
            RunEnd::Failed(cause) => format!("failed: {cause}"),
        }
    }
}

/// Writes `text` to `path` whole or not at all (a temporary file renamed over it), so a reader
/// never sees half a summary or table.
pub fn write_whole(path: &Path, text: &str) -> Result<(), RecordError> {
    write_whole_with(path, |temporary| std::fs::write(temporary, text))
}

/// Writes the file at `path` whole or not at all: `write` makes it under a temporary name
/// beside it (`name.partial.ext`: the same extension, for writers that choose the format by
/// it, as a PNG encoder does), renamed over `path` once written; a failed write removes it.
pub fn write_whole_with<E: std::fmt::Display>(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), E>,
) -> Result<(), RecordError> {
    let mut name = path.file_stem().unwrap_or_default().to_owned();
    name.push(".partial");
    if let Some(extension) = path.extension() {
        name.push(".");
        name.push(extension);
    }
    let temporary = path.with_file_name(name);
    if let Err(e) = write(&temporary) {
        let _ = std::fs::remove_file(&temporary);
        return Err(io_error(path, e));
    }
    std::fs::rename(&temporary, path).map_err(|e| {
        let _ = std::fs::remove_file(&temporary);
        io_error(path, e)
    })
}

/// A file of rows written as they come (CSV, JSON lines): each row goes to the file in one
/// call, unbuffered, and a write that fails (a full disk) is undone, the file cut back to its
/// last whole row: whatever stops the run, the file holds only whole rows.
pub struct RowFile {
    path: PathBuf,
    file: File,
    /// Bytes of whole rows written.
    length: u64,
}

impl RowFile {
    /// Creates (or empties) `path`, with `header` as its first row when given.
    pub fn create(path: &Path, header: Option<&str>) -> std::io::Result<Self> {
        let file = File::create(path)?;
        let mut rows = RowFile { path: path.to_path_buf(), file, length: 0 };
        if let Some(header) = header {
            rows.append_line(header)?;
        }
        Ok(rows)
    }

    /// Appends `line` and its newline as one row.
    pub fn append_line(&mut self, line: &str) -> std::io::Result<()> {
        let mut row = Vec::with_capacity(line.len() + 1);
        row.extend_from_slice(line.as_bytes());
        row.push(b'\n');
        self.append(&row)
    }

    /// Appends `row` (ending with its newline) whole, or leaves the file as it was.
    pub fn append(&mut self, row: &[u8]) -> std::io::Result<()> {
        use std::io::{Seek, SeekFrom};
        match self.file.write_all(row) {
            Ok(()) => {
                self.length += row.len() as u64;
                Ok(())
            }
            Err(e) => {
                // Cutting frees space, so it works on a full disk too.
                let _ = self.file.set_len(self.length).and_then(|()| self.file.seek(SeekFrom::Start(self.length)));
                Err(e)
            }
        }
    }

    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// [`write_whole`] for any bytes (an image): the previous whole file, if any, stays when the
/// write fails.
pub fn write_whole_bytes(path: &Path, bytes: &[u8]) -> Result<(), RecordError> {
    write_whole_with(path, |temporary| std::fs::write(temporary, bytes))
}

/// A free text as one CSV field: on one line, quoted when it holds a comma or a quote.
pub fn csv_text(text: &str) -> String {
    let line = text.split_whitespace().collect::<Vec<_>>().join(" ");
    if line.contains([',', '"']) {
        format!("\"{}\"", line.replace('"', "\"\""))
    } else {
        line
    }
}

/// One line of `log.jsonl`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IterationRecord {
    pub iter: usize,
    pub q: Vec<f64>,
    /// The command sent, q̇ (one entry per row of `q`).
    pub q_dot: Vec<f64>,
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
            // Only the groups with rows where h^min was computed: `h_min` and `injection` are left
            // out of the line when no row had one (docs/formats.md).
            if constraint.weighting == Weighting::Minimal && !out.minimal.is_empty() {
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
    pub fn unweighted(iter: usize, q: &[f64], q_dot: &[f64], lambda: f64, groups: &[FeatureGroup]) -> Self {
        let applied =
            groups.iter().map(|g| (vec![g.task_weight; g.rows()], g.error().iter().copied().collect())).collect();
        Self::with_groups(iter, q, q_dot, lambda, groups, applied)
    }

    /// Weights and errors per group (in `groups` order), margins from the groups' constraints.
    fn with_groups(
        iter: usize,
        q: &[f64],
        q_dot: &[f64],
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
            q_dot: q_dot.to_vec(),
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

/// What the rows of one array of `log.jsonl` are.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Rows {
    pub meaning: String,
    /// One name per row.
    pub rows: Vec<String>,
    /// The unit of each row (`1`: dimensionless).
    pub units: Vec<String>,
}

impl Rows {
    /// The gantry's joints: q1–q3 prismatic (m), q4–q6 revolute (rad).
    pub fn gantry_joints(meaning: &str) -> Self {
        Rows {
            meaning: meaning.to_owned(),
            rows: (1..=6).map(|k| format!("q{k}")).collect(),
            units: ["m", "m", "m", "rad", "rad", "rad"].map(String::from).to_vec(),
        }
    }

    /// The same rows with each unit per second (a velocity).
    fn per_second(&self, meaning: &str) -> Self {
        let units = self.units.iter().map(|u| if u == "1" { "1/s".to_owned() } else { format!("{u}/s") }).collect();
        Rows { meaning: meaning.to_owned(), rows: self.rows.clone(), units }
    }

    /// Rows known by index only.
    fn numbered(meaning: &str, count: usize, unit: &str) -> Self {
        Rows {
            meaning: meaning.to_owned(),
            rows: (0..count).map(|k| k.to_string()).collect(),
            units: vec![unit.into(); count],
        }
    }

    /// The x and y rows of `points` image points in normalized coordinates (X/Z, Y/Z).
    fn points(meaning: &str, points: usize) -> Self {
        Rows {
            meaning: meaning.to_owned(),
            rows: (0..points).flat_map(|k| [format!("x{k}"), format!("y{k}")]).collect(),
            units: vec!["1".to_owned(); 2 * points],
        }
    }

    /// The feature rows of a group this project builds, by its name (see `docs/formats.md`).
    pub fn of_group(name: &str, count: usize) -> Self {
        match name {
            "pbvs" if count == 6 => Rows {
                meaning: "s_3d = (c*t_c, θu of c*R_c): the camera pose in the desired camera frame (§V-A)".into(),
                rows: ["tx", "ty", "tz", "tux", "tuy", "tuz"].map(String::from).to_vec(),
                units: ["m", "m", "m", "rad", "rad", "rad"].map(String::from).to_vec(),
            },
            "image_points" => Self::points(
                "the positioning task: object node k in the eye-in-hand camera, normalized (Fig. 7)",
                count / 2,
            ),
            "eye_in_hand" => {
                Self::points("s_2d: object node k in the eye-in-hand camera, normalized (§V-B)", count / 2)
            }
            "eye_to_hand" => {
                Self::points("s_ext: landmark dot k in the eye-to-hand camera, normalized (§V-C)", count / 2)
            }
            "joints" if count == 6 => Self::gantry_joints("the gantry's joint positions (§V-D)"),
            "position" if count == 2 => Rows {
                meaning: "the toy robot's position (§III-C4)".into(),
                rows: vec!["x".into(), "y".into()],
                units: vec!["toy".into(), "toy".into()],
            },
            "walls" => Rows {
                meaning: "signed distance of the toy robot to wall k (§III-C4)".into(),
                rows: (0..count).map(|k| format!("wall{k}")).collect(),
                units: vec!["toy".into(); count],
            },
            _ => Self::numbered("rows by index", count, "see docs/formats.md"),
        }
    }
}

/// `log_fields.json`: what each field of a `log.jsonl` line is, and the rows of its arrays.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LogFields {
    /// Field → its meaning and unit.
    pub fields: BTreeMap<String, String>,
    pub q: Rows,
    pub q_dot: Rows,
    /// Group → the rows of `weights.<group>`, `errors.<group>` and `weighting.<group>` (and the
    /// row numbers of `h_min.<group>`, `injection.<group>`).
    pub groups: BTreeMap<String, Rows>,
}

impl LogFields {
    /// The description of a log whose first line is `record`, with `q` as given.
    fn of(record: &IterationRecord, q: Option<&Rows>) -> Self {
        let q = match q {
            Some(rows) if rows.rows.len() == record.q.len() => rows.clone(),
            _ => Rows::numbered("the robot's configuration", record.q.len(), "see docs/formats.md"),
        };
        let groups = record.weights.iter().map(|(name, w)| (name.clone(), Rows::of_group(name, w.len()))).collect();
        let mut fields: BTreeMap<String, String> =
            LOG_FIELDS.iter().map(|(k, v)| ((*k).to_owned(), (*v).to_owned())).collect();
        fields.retain(|name, _| record.extra.contains_key(name) || !EXTRA_FIELDS.contains(&name.as_str()));
        LogFields { fields, q_dot: q.per_second("the command sent, q̇"), q, groups }
    }
}

/// The fields of a log line, with their units.
const LOG_FIELDS: [(&str, &str); 16] = [
    ("iter", "iteration k (0 is the first command)"),
    ("time", "k × the control period, s"),
    ("q", "the robot's configuration at k (rows: see `q`)"),
    ("q_dot", "the command sent for one period (rows: see `q_dot`)"),
    ("lambda", "the gain λ of the step (eq 50), 1/s"),
    ("alpha", "the escape factor α of Algorithm 1 on the constraint weights (1 outside a local minimum)"),
    ("weights", "group → the weight h = hᵗ + α ξ hᶜ of each row as applied, dimensionless"),
    ("errors", "group → e = s − s* of each row, in the group's feature units"),
    (
        "margins",
        "constraint group → smallest signed distance of a row to its physical bound, feature units (≤ 0: violated)",
    ),
    ("weighting", "constraint group → how each row was weighted: safe, minimal, generic or capped"),
    ("h_min", "group with minimal weights → {row: h^min (eq 42)} where computed"),
    ("injection", "group with minimal weights → {row: μ (eq 44)} where computed"),
    ("local_minimum", "the law found itself in a local minimum (§IV)"),
    ("rank_deficient", "the weighted Jacobian lost rank at this step"),
    ("step_scale", "this project's step guard factor on the command (1 without it)"),
    ("camera_position", "the eye-in-hand camera's position in the base frame (x, y, z), m"),
];

/// Fields of [`LOG_FIELDS`] that only some callers write.
const EXTRA_FIELDS: [&str; 3] = ["time", "step_scale", "camera_position"];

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
    #[serde(flatten)]
    pub end: RunEnd,
    pub converged: bool,
    pub iterations: usize,
    pub stop_reason: String,
    pub constraints: BTreeMap<String, ConstraintSummary>,
    #[serde(flatten)]
    pub extra: Map<String, Value>,
}

/// The keys [`Summary`] writes itself: a caller's field may not take one.
const SUMMARY_KEYS: [&str; 6] = ["status", "detail", "converged", "iterations", "stop_reason", "constraints"];

/// Writes the log as the run goes and gathers the summary.
pub struct RunRecorder {
    dir: PathBuf,
    log_path: PathBuf,
    /// Unbuffered: each line goes to the file in one write as soon as it is made, whole or not.
    log: RowFile,
    line: Vec<u8>,
    q_rows: Option<Rows>,
    iterations: usize,
    constraints: BTreeMap<String, ConstraintSummary>,
}

impl RunRecorder {
    /// Creates `dir` and `dir/log.jsonl`.
    pub fn create(dir: &Path) -> Result<Self, RecordError> {
        std::fs::create_dir_all(dir).map_err(|e| io_error(dir, e))?;
        let log_path = dir.join("log.jsonl");
        let log = RowFile::create(&log_path, None).map_err(|e| io_error(&log_path, e))?;
        Ok(RunRecorder {
            dir: dir.to_path_buf(),
            log_path,
            log,
            line: Vec::new(),
            q_rows: None,
            iterations: 0,
            constraints: BTreeMap::new(),
        })
    }

    /// Names the rows of `q` (and so of `q_dot`) in `log_fields.json`; call before the first line.
    pub fn name_configuration(&mut self, rows: Rows) {
        self.q_rows = Some(rows);
    }

    /// Appends one iteration, whole and flushed; constraint statistics are taken from its
    /// weights and margins. The first line also writes `log_fields.json`.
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
        if self.iterations == 0 {
            let path = self.dir.join("log_fields.json");
            let fields = LogFields::of(record, self.q_rows.as_ref());
            let text = serde_json::to_string_pretty(&fields).map_err(|e| io_error(&path, e))?;
            write_whole(&path, &(text + "\n"))?;
        }
        self.line.clear();
        serde_json::to_writer(&mut self.line, record).map_err(|e| io_error(&self.log_path, e))?;
        self.line.push(b'\n');
        self.log.append(&self.line).map_err(|e| io_error(&self.log_path, e))?;
        self.iterations += 1;
        Ok(())
    }

    /// Lines logged so far.
    pub fn iterations(&self) -> usize {
        self.iterations
    }

    /// Writes `summary.json` for a run that went to its own end.
    pub fn finish(self, converged: bool, stop_reason: &str, extra: Map<String, Value>) -> Result<Summary, RecordError> {
        self.finish_as(RunEnd::Completed, converged, stop_reason, extra)
    }

    /// Writes `summary.json` (whole) for a run that ended as `end`; the caller's `extra` fields
    /// may not repeat a key of the summary's own.
    pub fn finish_as(
        mut self,
        end: RunEnd,
        converged: bool,
        stop_reason: &str,
        extra: Map<String, Value>,
    ) -> Result<Summary, RecordError> {
        let path = self.dir.join("summary.json");
        if let Some(key) = SUMMARY_KEYS.iter().find(|k| extra.contains_key(**k)) {
            return Err(io_error(&path, format!("the field `{key}` would be written twice")));
        }
        let summary = Summary {
            end,
            converged,
            iterations: self.iterations,
            stop_reason: stop_reason.to_string(),
            constraints: std::mem::take(&mut self.constraints),
            extra,
        };
        let text = serde_json::to_string_pretty(&summary).map_err(|e| io_error(&path, e))?;
        write_whole(&path, &(text + "\n"))?;
        Ok(summary)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_summary_states_its_end_and_reads_back() {
        let dir = std::env::temp_dir().join(format!("cservo-record-{}", std::process::id()));
        let recorder = RunRecorder::create(&dir).expect("recorder");
        let mut extra = Map::new();
        extra.insert("case".into(), Value::from(3));
        let summary = recorder
            .finish_as(RunEnd::Interrupted("SIGINT".into()), false, "interrupted at iteration 0", extra)
            .expect("summary");
        let text = std::fs::read_to_string(dir.join("summary.json")).expect("summary.json");
        let value: Value = serde_json::from_str(&text).expect("JSON");
        assert_eq!((value["status"].as_str(), value["detail"].as_str()), (Some("interrupted"), Some("SIGINT")));
        let back: Summary = serde_json::from_str(&text).expect("reads back");
        assert_eq!(back, summary);
        assert!(!dir.join("summary.json.partial").exists());
        std::fs::remove_dir_all(&dir).expect("clean");
    }

    #[test]
    fn a_caller_field_never_repeats_a_summary_key() {
        let dir = std::env::temp_dir().join(format!("cservo-record-twice-{}", std::process::id()));
        let recorder = RunRecorder::create(&dir).expect("recorder");
        let mut extra = Map::new();
        extra.insert("converged".into(), Value::from(true));
        let refused = recorder.finish(true, "converged", extra).expect_err("converged twice");
        assert!(refused.to_string().contains("`converged` would be written twice"), "{refused}");
        std::fs::remove_dir_all(&dir).expect("clean");
    }
}
