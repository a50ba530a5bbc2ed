//! A recorded (or live) grayscale stream tracked from an initial pose, the session behind
//! `cservo track`, the replay of `experiment --save-streams` and its stream observer.
//!
//! Writes, row by row as the frames are tracked, `DIR/poses.csv`
//! (`frame,tx,ty,tz,tux,tuy,tuz,projection_error_deg,edge_features,status,reason,translation_error_m,rotation_error_rad,klt_points`:
//! cMo of each frame, θu in radians; pose fields empty when the frame is lost, the reason then
//! given; the error columns against the truth), then `DIR/summary.json` (how the run ended, the
//! counts, the worst and mean errors), and with overlays one PNG per frame with the model
//! projected at the tracked pose.

use crate::camera::CameraChoice;
use crate::geometry::{pose_to_vector, Pose, PoseFileError};
use crate::image::GrayImage;
use crate::input::read_text;
use crate::perception::init_pose::{parse_matrix_pose, read_init_pose, read_init_pose_with_pixels, InitFormat};
use crate::perception::model_tracking::{
    tracker_from_files, FieldOfView, FrameStatus, ObjectTracker, TrackedFrame, TrackerKind, TrackerSetupError,
    TrackingHealth,
};
use crate::perception::stream::{frame_number, not_a_file, open_stream, Frame, FrameRange, ImageStream, StreamError};
use crate::record::{csv_text, write_whole, write_whole_bytes, RunEnd};
use crate::render::annotate::{colour, Canvas};
use crate::visp::VispError;
use crate::world::cad::CadModel;
use nalgebra::Point3;
use serde_json::{json, Map, Value};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The header of `poses.csv`.
pub const POSES_HEADER: &str = "frame,tx,ty,tz,tux,tuy,tuz,projection_error_deg,edge_features,status,reason,translation_error_m,rotation_error_rad,klt_points";

/// What to do with a lost frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum OnLoss {
    /// The run ends at the first lost frame (its row and reason written).
    Stop,
    /// The frame is flagged lost and the tracker restarts from the last trusted pose, as ViSP's
    /// own tracking loop goes on.
    Continue,
}

/// What `cservo track` is asked to do.
#[derive(Debug, Clone)]
pub struct TrackRequest {
    pub images: String,
    /// Which frames of the stream.
    pub frames: FrameRange,
    pub model: PathBuf,
    pub camera: PathBuf,
    /// The `<name>` of the camera to read from a file of several (`vpXmlParserCamera`'s
    /// `cam_name`); the one calibrated for the images' size is chosen either way.
    pub camera_name: Option<String>,
    pub init: PathBuf,
    /// The pixels (`u v` per point) of an `initClick` `init`, when given apart.
    pub init_pixels: Option<PathBuf>,
    pub out: PathBuf,
    pub overlay: bool,
    pub health: TrackingHealth,
    pub on_loss: OnLoss,
    /// Ground-truth cMo file or folder (see `--truth`).
    pub truth: Option<PathBuf>,
    pub tracker: TrackerKind,
}

#[derive(Debug, thiserror::Error)]
pub enum TrackError {
    #[error(transparent)]
    Stream(#[from] StreamError),
    #[error(transparent)]
    Pose(#[from] PoseFileError),
    #[error(transparent)]
    Setup(#[from] TrackerSetupError),
    #[error("stream {stream}: no frame in the range asked")]
    NoFrame { stream: String },
    #[error("frame {frame} ({path}): {source}")]
    Frame { frame: usize, path: String, source: VispError },
    #[error("--truth {path}: {message}")]
    Truth { path: String, message: String },
    #[error("output {path}: {message}")]
    Output { path: String, message: String },
}

/// One row of `poses.csv`.
#[derive(Debug, Clone)]
pub struct TrackRow {
    pub frame: usize,
    pub tracked: TrackedFrame,
    /// Against the truth (metres, radians), when it has this frame and the frame has a pose.
    pub error: Option<(f64, f64)>,
}

/// What a run did.
#[derive(Debug, Clone)]
pub struct TrackReport {
    pub rows: Vec<TrackRow>,
    /// Mean wall time of `track` per frame, milliseconds (image reading excluded).
    pub mean_track_ms: f64,
    pub csv: PathBuf,
    /// How the initial pose was read.
    pub init_format: InitFormat,
    /// `folder`, `pattern`, `video` or `camera`.
    pub stream_kind: &'static str,
    /// How the run ended (`summary.json`'s `status`).
    pub end: RunEnd,
    /// Why the run stopped, in words.
    pub stop_reason: String,
    /// How the frames paired with the truth by number, when there is a truth.
    pub pairing: Option<TruthPairing>,
}

/// The frames tracked and the truth's entries, paired by frame number.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TruthPairing {
    /// Frames tracked with no truth entry of their number.
    pub frames_without_truth: usize,
    /// Truth entries whose number is no frame tracked (outside the range, past a stop).
    pub truth_without_frame: usize,
}

impl TruthPairing {
    fn of(rows: &[TrackRow], truth: &TruthPoses) -> Self {
        let tracked: std::collections::BTreeSet<usize> = rows.iter().map(|r| r.frame).collect();
        TruthPairing {
            frames_without_truth: tracked.iter().filter(|f| !truth.poses.contains_key(f)).count(),
            truth_without_frame: truth.poses.keys().filter(|f| !tracked.contains(f)).count(),
        }
    }
}

/// The error of the tracked poses against the truth, over the frames that have both.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TruthErrors {
    pub frames: usize,
    pub mean_translation_m: f64,
    pub worst_translation_m: f64,
    pub worst_translation_frame: usize,
    pub mean_rotation_rad: f64,
    pub worst_rotation_rad: f64,
    pub worst_rotation_frame: usize,
}

impl TrackReport {
    pub fn lost_frames(&self) -> usize {
        self.rows.iter().filter(|r| r.tracked.status != FrameStatus::Ok).count()
    }

    /// Mean and worst errors against the truth; `None` without a frame measured against it.
    pub fn truth_errors(&self) -> Option<TruthErrors> {
        let measured: Vec<(usize, (f64, f64))> =
            self.rows.iter().filter_map(|r| r.error.map(|e| (r.frame, e))).collect();
        if measured.is_empty() {
            return None;
        }
        let n = measured.len() as f64;
        let worst = |pick: fn(&(f64, f64)) -> f64| {
            measured
                .iter()
                .map(|(f, e)| (*f, pick(e)))
                .fold((0, f64::NEG_INFINITY), |a, b| if b.1 > a.1 { b } else { a })
        };
        let (worst_translation_frame, worst_translation_m) = worst(|e| e.0);
        let (worst_rotation_frame, worst_rotation_rad) = worst(|e| e.1);
        Some(TruthErrors {
            frames: measured.len(),
            mean_translation_m: measured.iter().map(|(_, e)| e.0).sum::<f64>() / n,
            worst_translation_m,
            worst_translation_frame,
            mean_rotation_rad: measured.iter().map(|(_, e)| e.1).sum::<f64>() / n,
            worst_rotation_rad,
            worst_rotation_frame,
        })
    }
}

/// Tracks the stream into `request.out` (created if missing; the command line's `--out` policy
/// is the command's), never interrupted.
pub fn run(request: &TrackRequest) -> Result<TrackReport, TrackError> {
    let session = Session::open(request)?;
    std::fs::create_dir_all(&request.out).map_err(|e| output(&request.out, e.to_string()))?;
    session.run(request, &|_| {}, &|| None)
}

fn output(path: &Path, message: String) -> TrackError {
    TrackError::Output { path: path.display().to_string(), message }
}

/// Everything a run needs, read and checked, the tracker started on the first frame: nothing
/// is written yet.
pub struct Session {
    stream: ImageStream,
    first: Frame,
    tracker: ObjectTracker,
    init: Pose,
    init_format: InitFormat,
    truth: Option<TruthPoses>,
    /// Checks that could not be made, said once before the run.
    pub warnings: Vec<String>,
}

impl Session {
    pub fn open(request: &TrackRequest) -> Result<Self, TrackError> {
        let mut stream = open_stream(&request.images, request.frames)?;
        let first = stream.next().ok_or_else(|| TrackError::NoFrame { stream: request.images.clone() })??;
        let choice = CameraChoice {
            name: request.camera_name.clone(),
            image_size: Some((first.image.width(), first.image.height())),
        };
        let (tracker, camera) = tracker_from_files(&request.model, &request.camera, &choice, None, request.tracker)?;
        let (init, init_format) = match &request.init_pixels {
            Some(pixels) => read_init_pose_with_pixels(&request.init, pixels, &camera)?,
            None => read_init_pose(&request.init, &camera)?,
        };
        let truth = request.truth.as_deref().map(TruthPoses::read).transpose()?;
        let mut tracker =
            ObjectTracker::start(tracker, &first.image, &init, request.health).map_err(|e| frame_error(&first, e))?;
        let mut warnings = Vec::new();
        match CadModel::read(&request.model) {
            Ok(model) => {
                tracker = tracker.with_field_of_view(FieldOfView {
                    nodes: model.nodes.iter().map(|n| Point3::from(*n)).collect(),
                    camera,
                    size: (first.image.width(), first.image.height()),
                })
            }
            Err(e) => warnings.push(format!("--max-outside-fraction is not checked: {e}")),
        }
        Ok(Session { stream, first, tracker, init, init_format, truth, warnings })
    }

    /// Frames the run will track, the first included, when the stream's length is known.
    pub fn length(&self) -> Option<usize> {
        self.stream.remaining().map(|rest| rest + 1)
    }

    /// Tracks every frame, each row written and flushed as it comes; `summary.json` is written
    /// however the run ends (completed, lost with `--on-loss stop`, interrupted, failed).
    /// `on_row(row)` is called after each frame; `interrupted` is polled after each frame and
    /// names the signal that ends the stream.
    pub fn run(
        self,
        request: &TrackRequest,
        on_row: &dyn Fn(&TrackRow),
        interrupted: &dyn Fn() -> Option<&'static str>,
    ) -> Result<TrackReport, TrackError> {
        let Session { mut stream, first, mut tracker, init, init_format, truth, .. } = self;
        let overlay_dir = request.out.join("overlay");
        if request.overlay {
            std::fs::create_dir_all(&overlay_dir).map_err(|e| output(&overlay_dir, e.to_string()))?;
        }
        let csv = request.out.join("poses.csv");
        let mut rows_file = PosesFile::create(&csv).map_err(|e| output(&csv, e.to_string()))?;
        let mut run = Progress { rows: Vec::new(), tracking_time: 0.0, last_good: init };
        let mut frames = std::iter::once(Ok(first)).chain(&mut stream);
        let ended = loop {
            let frame = match frames.next() {
                None => break Ok("end of the stream".to_owned()),
                Some(Err(e)) => break Err(TrackError::from(e)),
                Some(Ok(frame)) => frame,
            };
            let row = match run.track(&mut tracker, &frame, truth.as_ref(), request.on_loss) {
                Ok(row) => row,
                Err(e) => break Err(e),
            };
            if let Err(e) = rows_file.write(&row) {
                break Err(output(&csv, e.to_string()));
            }
            if request.overlay {
                let file = overlay_dir.join(format!("frame_{:04}.png", frame.index));
                if let Err(m) = draw_overlay(&tracker, &frame.image, &row.tracked, &file) {
                    break Err(output(&file, m));
                }
            }
            on_row(&row);
            let lost = match &row.tracked.status {
                FrameStatus::Lost(reason) => Some(format!("lost at frame {}: {reason}", row.frame)),
                FrameStatus::Ok => None,
            };
            run.rows.push(row);
            if let (Some(reason), OnLoss::Stop) = (lost, request.on_loss) {
                break Ok(reason);
            }
            if let Some(signal) = interrupted() {
                break Ok(format!("interrupted by {signal} after frame {}", frame.index));
            }
        };
        let end = match (&ended, interrupted()) {
            (Err(e), _) => RunEnd::Failed(e.to_string()),
            (Ok(_), Some(signal)) => RunEnd::Interrupted(signal.to_owned()),
            (Ok(_), None) => RunEnd::Completed,
        };
        let report = TrackReport {
            pairing: truth.as_ref().map(|t| TruthPairing::of(&run.rows, t)),
            mean_track_ms: 1e3 * run.tracking_time / run.rows.len().max(1) as f64,
            rows: run.rows,
            csv,
            init_format,
            stream_kind: stream.kind(),
            stop_reason: match &ended {
                Ok(reason) => reason.clone(),
                Err(e) => format!("failed: {e}"),
            },
            end,
        };
        let summary = request.out.join("summary.json");
        let written = write_whole(&summary, &summary_json(request, &report, truth.as_ref()))
            .map_err(|e| output(&summary, e.to_string()));
        ended?;
        written?;
        Ok(report)
    }
}

fn frame_error(frame: &Frame, source: VispError) -> TrackError {
    TrackError::Frame { frame: frame.index, path: frame.name.clone(), source }
}

/// The rows so far, the time in the tracker and the pose a lost tracker restarts from.
struct Progress {
    rows: Vec<TrackRow>,
    tracking_time: f64,
    last_good: Pose,
}

impl Progress {
    /// One frame: tracked, measured against the truth; with `continue`, a lost tracker restarts
    /// on this image from the last trusted pose.
    fn track(
        &mut self,
        tracker: &mut ObjectTracker,
        frame: &Frame,
        truth: Option<&TruthPoses>,
        on_loss: OnLoss,
    ) -> Result<TrackRow, TrackError> {
        let start = Instant::now();
        let tracked = tracker.track(&frame.image).map_err(|e| frame_error(frame, e))?;
        match (&tracked.status, tracked.c_m_o) {
            (FrameStatus::Ok, Some(pose)) => self.last_good = pose,
            _ if on_loss == OnLoss::Continue => {
                tracker.resume(&frame.image, &self.last_good).map_err(|e| frame_error(frame, e))?
            }
            _ => {}
        }
        self.tracking_time += start.elapsed().as_secs_f64();
        let error = tracked.c_m_o.zip(truth.and_then(|t| t.poses.get(&frame.index))).map(|(measured, truth)| {
            let gap = truth.inverse() * measured;
            ((measured.translation.vector - truth.translation.vector).norm(), gap.rotation.angle())
        });
        Ok(TrackRow { frame: frame.index, tracked, error })
    }
}

/// Ground-truth cMo by frame index.
#[derive(Debug, Clone)]
pub struct TruthPoses {
    pub poses: BTreeMap<usize, Pose>,
    pub source: PathBuf,
}

impl TruthPoses {
    /// A CSV with `frame,tx,ty,tz,tux,tuy,tuz` columns, or a folder of 4×4 matrices (see `--truth`).
    pub fn read(path: &Path) -> Result<Self, TrackError> {
        let shown = path.display().to_string();
        let fail = |message: String| TrackError::Truth { path: shown.clone(), message };
        let poses = if path.is_dir() { read_matrix_folder(path) } else { read_truth_csv(path) }.map_err(fail)?;
        if poses.is_empty() {
            return Err(TrackError::Truth { path: shown, message: "holds no pose".to_owned() });
        }
        Ok(TruthPoses { poses, source: path.to_owned() })
    }
}

/// Most truth rows or files read (a day at 30 Hz is under 3 million).
const MAX_TRUTH_POSES: usize = 10_000_000;

fn read_truth_csv(path: &Path) -> Result<BTreeMap<usize, Pose>, String> {
    let text = read_text(path).map_err(|e| e.to_string())?;
    let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = lines.next().ok_or("is empty")?;
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let column = |name: &str| {
        names.iter().position(|n| *n == name).ok_or_else(|| {
            format!("its header has no `{name}` column (expected frame,tx,ty,tz,tux,tuy,tuz; a folder of 4x4 matrices is the other layout)")
        })
    };
    let frame_at = column("frame")?;
    let pose_at = ["tx", "ty", "tz", "tux", "tuy", "tuz"].map(column);
    let mut pose_columns = [0; 6];
    for (k, at) in pose_at.into_iter().enumerate() {
        pose_columns[k] = at?;
    }
    let mut poses = BTreeMap::new();
    for (number, line) in lines {
        let line_no = number + 1;
        if poses.len() == MAX_TRUTH_POSES {
            return Err(format!("more than {MAX_TRUTH_POSES} rows"));
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let field = |at: usize| fields.get(at).copied().unwrap_or("");
        let frame: usize = field(frame_at).parse().map_err(|_| {
            format!("line {line_no}: frame `{}` is not a frame index", crate::input::shorten(field(frame_at)))
        })?;
        let mut vector = [0.0; 6];
        for (k, at) in pose_columns.iter().enumerate() {
            let text = field(*at);
            vector[k] = text.parse::<f64>().map_err(|_| {
                format!("line {line_no}: {} = `{}` is not a number", names[*at], crate::input::shorten(text))
            })?;
        }
        crate::geometry::check_pose_vector(&vector).map_err(|m| format!("line {line_no}: {m}"))?;
        if poses.insert(frame, crate::geometry::pose_from_vector(&vector)).is_some() {
            return Err(format!("line {line_no}: frame {frame} appears twice"));
        }
    }
    Ok(poses)
}

/// ViSP's one-pose-per-file layout: each file is the cMo of the frame whose number its name
/// carries (`Camera_001.txt` is frame 1), as the images' numbers pair them.
fn read_matrix_folder(folder: &Path) -> Result<BTreeMap<usize, Pose>, String> {
    let mut files = BTreeMap::new();
    for entry in std::fs::read_dir(folder).map_err(|e| e.to_string())? {
        let path = entry.map_err(|e| e.to_string())?.path();
        let hidden = path.file_name().and_then(|n| n.to_str()).is_none_or(|n| n.starts_with('.'));
        if hidden {
            continue;
        }
        if let Some(why) = not_a_file(&path) {
            return Err(why);
        }
        if files.len() == MAX_TRUTH_POSES {
            return Err(format!("more than {MAX_TRUTH_POSES} files"));
        }
        let number = frame_number(&path)
            .ok_or_else(|| format!("{} has no frame number in its name (Camera_001.txt is frame 1)", path.display()))?;
        if let Some(other) = files.insert(number, path.clone()) {
            return Err(format!("{} and {} both carry frame number {number}", other.display(), path.display()));
        }
    }
    let mut poses = BTreeMap::new();
    for (number, file) in files {
        let text = read_text(&file).map_err(|e| format!("{}: {e}", file.display()))?;
        poses.insert(number, parse_matrix_pose(&text).map_err(|m| format!("{}: {m}", file.display()))?);
    }
    Ok(poses)
}

/// `poses.csv`, one flushed row per frame: a run stopped at any point leaves whole rows.
struct PosesFile {
    file: std::io::BufWriter<std::fs::File>,
}

impl PosesFile {
    fn create(path: &Path) -> std::io::Result<Self> {
        let mut file = std::io::BufWriter::new(std::fs::File::create(path)?);
        writeln!(file, "{POSES_HEADER}")?;
        file.flush()?;
        Ok(PosesFile { file })
    }

    fn write(&mut self, row: &TrackRow) -> std::io::Result<()> {
        let tracked = &row.tracked;
        let pose = tracked
            .c_m_o
            .map(|p| pose_to_vector(&p).map(|v| format!("{v:.9}")).join(","))
            .unwrap_or_else(|| ",,,,,".to_owned());
        let error = tracked.projection_error_deg.map(|e| format!("{e:.6}")).unwrap_or_default();
        let (status, reason) = match &tracked.status {
            FrameStatus::Ok => ("ok", String::new()),
            FrameStatus::Lost(reason) => ("lost", csv_text(reason)),
        };
        let truth = row.error.map(|(t, r)| format!("{t:.9},{r:.9}")).unwrap_or_else(|| ",".to_owned());
        let frame = row.frame;
        let (edges, klt) = (tracked.edge_features, tracked.klt_points);
        writeln!(self.file, "{frame},{pose},{error},{edges},{status},{reason},{truth},{klt}")?;
        self.file.flush()
    }
}

/// `summary.json`: how the run ended and what it measured.
fn summary_json(request: &TrackRequest, report: &TrackReport, truth: Option<&TruthPoses>) -> String {
    let mut summary = match serde_json::to_value(&report.end) {
        Ok(Value::Object(map)) => map,
        _ => Map::new(),
    };
    let first_lost = report.rows.iter().find(|r| r.tracked.status != FrameStatus::Ok).map(|r| r.frame);
    let errors = report.truth_errors();
    let fields = [
        ("stop_reason", json!(report.stop_reason)),
        ("frames", json!(report.rows.len())),
        ("frames_ok", json!(report.rows.len() - report.lost_frames())),
        ("frames_lost", json!(report.lost_frames())),
        ("first_lost_frame", json!(first_lost)),
        ("on_loss", json!(request.on_loss)),
        ("tracker", json!(request.tracker)),
        ("images", json!(request.images)),
        ("stream_kind", json!(report.stream_kind)),
        ("init", json!(request.init.display().to_string())),
        ("init_format", json!(report.init_format.to_string())),
        ("mean_track_s", json!(1e-3 * report.mean_track_ms)),
        ("truth", json!(truth.map(|t| t.source.display().to_string()))),
        ("frames_against_truth", json!(errors.map_or(0, |e| e.frames))),
        ("frames_without_truth", json!(report.pairing.map(|p| p.frames_without_truth))),
        ("truth_without_frame", json!(report.pairing.map(|p| p.truth_without_frame))),
        ("mean_translation_error_m", json!(errors.map(|e| e.mean_translation_m))),
        ("worst_translation_error_m", json!(errors.map(|e| e.worst_translation_m))),
        ("worst_translation_error_frame", json!(errors.map(|e| e.worst_translation_frame))),
        ("mean_rotation_error_rad", json!(errors.map(|e| e.mean_rotation_rad))),
        ("worst_rotation_error_rad", json!(errors.map(|e| e.worst_rotation_rad))),
        ("worst_rotation_error_frame", json!(errors.map(|e| e.worst_rotation_frame))),
    ];
    for (key, value) in fields {
        summary.insert(key.to_owned(), value);
    }
    let mut text = serde_json::to_string_pretty(&Value::Object(summary)).unwrap_or_default();
    text.push('\n');
    text
}

fn draw_overlay(tracker: &ObjectTracker, image: &GrayImage, tracked: &TrackedFrame, file: &Path) -> Result<(), String> {
    let mut canvas = Canvas::from_gray(image)?;
    match (&tracked.status, tracked.c_m_o) {
        (FrameStatus::Ok, Some(c_m_o)) => {
            for segment in model_segments(tracker, image, &c_m_o)? {
                canvas.segment(&segment, colour::green(), 2)?;
            }
            let text = format!("projection error {:.1} deg", tracked.projection_error_deg.unwrap_or(f64::NAN));
            canvas.label(&text, 10, 20, colour::green())?;
        }
        (FrameStatus::Lost(reason), _) => canvas.label(&format!("LOST: {reason}"), 10, 20, colour::red())?,
        (FrameStatus::Ok, None) => {}
    }
    // Whole or not at all: a SIGKILL or a full disk never leaves an unreadable PNG.
    write_whole_bytes(file, &canvas.png()?).map_err(|e| e.to_string())
}

fn model_segments(tracker: &ObjectTracker, image: &GrayImage, c_m_o: &Pose) -> Result<Vec<[f64; 4]>, String> {
    tracker.tracker().model_segments(image.width(), image.height(), c_m_o).map_err(|e| e.to_string())
}
