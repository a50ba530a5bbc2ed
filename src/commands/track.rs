//! `cservo track`: a recorded (or live) grayscale stream tracked from an initial pose.
//!
//! Writes `DIR/poses.csv` (`frame,tx,ty,tz,tux,tuy,tuz,projection_error_deg,status`: cMo of each
//! frame, θu in radians; pose fields empty when the frame is lost) and, with overlays, one PNG
//! per frame with the model projected at the tracked pose.

use crate::geometry::{pose_to_vector, Pose, PoseFileError};
use crate::image::GrayImage;
use crate::perception::init_pose::{read_init_pose, InitFormat};
use crate::perception::model_tracking::{
    tracker_from_files, FrameStatus, ObjectTracker, TrackedFrame, TrackerSetupError, TrackingHealth,
};
use crate::perception::stream::{open_stream, FrameRange, StreamError};
use crate::render::annotate::{colour, Canvas};
use crate::visp::VispError;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Help of `--images`, shared by the commands that read a stream.
pub const IMAGES_HELP: &str = "The image stream: a folder of images (pgm, ppm, png, jpg, jpeg, bmp, tif, tiff; \
    indexed 0, 1, ... in name order), a printf pattern with %d or %0Nd in the file name (e.g. dir/image%04d.pgm; \
    indexed by the number; a missing index is an error), a video file (avi, mp4, mkv, mov, webm, mpg, mpeg, m4v, \
    ogv; converted to grayscale, indexed by frame from 0) or a camera (/dev/video0 or camera:0)";

/// `--first`, `--last` and `--step`, shared by the commands that read a stream.
#[derive(Debug, Clone, Copy, clap::Args)]
pub struct FrameArgs {
    /// First frame index of the stream to use (default: the stream's first).
    #[arg(long)]
    pub first: Option<usize>,
    /// Last frame index of the stream to use (default: the stream's last).
    #[arg(long)]
    pub last: Option<usize>,
    /// Use every STEP-th frame from --first.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    pub step: u32,
}

impl FrameArgs {
    pub fn range(&self) -> FrameRange {
        FrameRange { first: self.first, last: self.last, step: self.step as usize }
    }
}

/// `cservo track`: its command-line arguments.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[arg(long, help = IMAGES_HELP)]
    pub images: String,
    #[command(flatten)]
    pub frames: FrameArgs,
    /// CAD model (.cao).
    #[arg(long)]
    pub model: PathBuf,
    /// ViSP camera XML or tracker XML (its camera element: px, py, u0, v0).
    #[arg(long)]
    pub camera: PathBuf,
    /// Initial pose cMo on the first frame used: a ViSP .pos (tx ty tz θux θuy θuz), a
    /// vpHomogeneousMatrix (or vpPoseVector) saved with saveYAML (.yml, .yaml), or an
    /// initFromPoints .init file: N, N lines `X Y Z` (metres, object frame), N, N lines `v u`
    /// (pixel row, column). The format follows the extension, else the content.
    #[arg(long)]
    pub init: PathBuf,
    /// Output folder.
    #[arg(long, default_value = "out/track")]
    pub out: PathBuf,
    /// Write one PNG per frame with the projected model.
    #[arg(long)]
    pub overlay: bool,
    /// Frames whose projection error exceeds this (degrees, in (0, 90]) are marked lost.
    #[arg(long, allow_hyphen_values = true, default_value_t = TrackingHealth::default().max_projection_error_deg, value_parser = parse_projection_error)]
    pub max_projection_error: f64,
    /// No progress bar on stderr (it is drawn only when stderr is a terminal anyway).
    #[arg(long)]
    pub quiet: bool,
}

/// A projection-error bound in (0, 90] degrees: NaN or ∞ would turn the check off.
fn parse_projection_error(text: &str) -> Result<f64, String> {
    let value: f64 = text.trim().parse().map_err(|_| format!("`{text}` is not a number of degrees"))?;
    if value.is_finite() && value > 0.0 && value <= 90.0 {
        Ok(value)
    } else {
        Err(format!("{text} is outside (0, 90] degrees"))
    }
}

/// Runs `cservo track` and prints its one-line report; SIGINT or SIGTERM stops it after the
/// frame being tracked, with the rows so far written.
pub fn main(args: Args) -> Result<(), String> {
    super::run_control::catch_signals();
    let health = TrackingHealth { max_projection_error_deg: args.max_projection_error, ..TrackingHealth::default() };
    let request = TrackRequest {
        images: args.images,
        frames: args.frames.range(),
        model: args.model,
        camera: args.camera,
        init: args.init,
        out: args.out,
        overlay: args.overlay,
        health,
    };
    let bar = crate::closed_loop::observers::progress_bar(None, "track", "frames", !args.quiet);
    let report = run_watched(&request, &|done| bar.set_position(done as u64));
    bar.finish_and_clear();
    let report = report.map_err(|e| e.to_string())?;
    super::print_report(&format!(
        "tracked {} frames of a {} ({} lost), {:.2} ms per frame; initial pose from {} as a {}; poses in {}\n",
        report.rows.len(),
        report.stream_kind,
        report.lost_frames(),
        report.mean_track_ms,
        request.init.display(),
        report.init_format,
        report.csv.display()
    ));
    Ok(())
}

/// What `cservo track` is asked to do.
#[derive(Debug, Clone)]
pub struct TrackRequest {
    pub images: String,
    /// Which frames of the stream.
    pub frames: FrameRange,
    pub model: PathBuf,
    pub camera: PathBuf,
    pub init: PathBuf,
    pub out: PathBuf,
    pub overlay: bool,
    pub health: TrackingHealth,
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
    #[error("output {path}: {message}")]
    Output { path: String, message: String },
}

/// One row of `poses.csv`.
#[derive(Debug, Clone)]
pub struct TrackRow {
    pub frame: usize,
    pub tracked: TrackedFrame,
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
}

impl TrackReport {
    pub fn lost_frames(&self) -> usize {
        self.rows.iter().filter(|r| r.tracked.status != FrameStatus::Ok).count()
    }
}

pub fn run(request: &TrackRequest) -> Result<TrackReport, TrackError> {
    run_watched(request, &|_| {})
}

/// [`run`], with `on_frame(frames done)` after each frame; a caught signal ends the stream.
pub fn run_watched(request: &TrackRequest, on_frame: &dyn Fn(usize)) -> Result<TrackReport, TrackError> {
    let mut stream = open_stream(&request.images, request.frames)?;
    let (tracker, camera) = tracker_from_files(&request.model, &request.camera, None)?;
    let (init, init_format) = read_init_pose(&request.init, &camera)?;
    let output = |path: &Path, message: String| TrackError::Output { path: path.display().to_string(), message };
    std::fs::create_dir_all(&request.out).map_err(|e| output(&request.out, e.to_string()))?;
    let overlay_dir = request.out.join("overlay");
    if request.overlay {
        std::fs::create_dir_all(&overlay_dir).map_err(|e| output(&overlay_dir, e.to_string()))?;
    }

    let first = stream.next().ok_or_else(|| TrackError::NoFrame { stream: request.images.clone() })??;
    let frame_error =
        |frame: usize, name: &str, source: VispError| TrackError::Frame { frame, path: name.to_owned(), source };
    let mut tracker = ObjectTracker::start(tracker, &first.image, &init, request.health)
        .map_err(|e| frame_error(first.index, &first.name, e))?;

    let mut rows = Vec::new();
    let mut tracking_time = 0.0;
    for frame in std::iter::once(Ok(first)).chain(&mut stream) {
        let frame = frame?;
        let start = Instant::now();
        let tracked = tracker.track(&frame.image).map_err(|e| frame_error(frame.index, &frame.name, e))?;
        tracking_time += start.elapsed().as_secs_f64();
        if request.overlay {
            let file = overlay_dir.join(format!("frame_{:04}.png", frame.index));
            draw_overlay(&tracker, &frame.image, &tracked, &file).map_err(|m| output(&file, m))?;
        }
        rows.push(TrackRow { frame: frame.index, tracked });
        on_frame(rows.len());
        if super::run_control::interrupted().is_some() {
            break;
        }
    }
    let csv = request.out.join("poses.csv");
    write_csv(&csv, &rows).map_err(|e| output(&csv, e.to_string()))?;
    Ok(TrackReport {
        mean_track_ms: 1e3 * tracking_time / rows.len() as f64,
        rows,
        csv,
        init_format,
        stream_kind: stream.kind(),
    })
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
    canvas.write(file).map_err(|e| e.to_string())
}

fn model_segments(tracker: &ObjectTracker, image: &GrayImage, c_m_o: &Pose) -> Result<Vec<[f64; 4]>, String> {
    tracker.tracker().model_segments(image.width(), image.height(), c_m_o).map_err(|e| e.to_string())
}

fn write_csv(path: &Path, rows: &[TrackRow]) -> std::io::Result<()> {
    let mut file = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(file, "frame,tx,ty,tz,tux,tuy,tuz,projection_error_deg,status")?;
    for row in rows {
        let pose = row
            .tracked
            .c_m_o
            .map(|p| pose_to_vector(&p).map(|v| format!("{v:.9}")).join(","))
            .unwrap_or_else(|| ",,,,,".to_owned());
        let error = row.tracked.projection_error_deg.map(|e| format!("{e:.6}")).unwrap_or_default();
        let status = match row.tracked.status {
            FrameStatus::Ok => "ok",
            FrameStatus::Lost(_) => "lost",
        };
        writeln!(file, "{},{pose},{error},{status}", row.frame)?;
    }
    file.flush()
}
