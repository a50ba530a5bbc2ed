//! `cservo track`: a recorded grayscale stream tracked from an initial pose.
//!
//! Writes `DIR/poses.csv` (`frame,tx,ty,tz,tux,tuy,tuz,projection_error_deg,status`: cMo of each
//! frame, θu in radians; pose fields empty when the frame is lost) and, with overlays, one PNG
//! per frame with the model projected at the tracked pose.

use crate::geometry::{pose_to_vector, read_pose_file, Pose, PoseFileError};
use crate::image::{GrayImage, ImageError};
use crate::perception::model_tracking::{
    tracker_from_files, FrameStatus, ObjectTracker, TrackedFrame, TrackerSetupError, TrackingHealth,
};
use crate::perception::stream::{open_stream, StreamError};
use crate::render::annotate::{colour, Canvas};
use crate::visp::VispError;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// `cservo track`: its command-line arguments.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// printf pattern (e.g. `dir/image%04d.pgm`) or a folder of images.
    #[arg(long)]
    pub images: String,
    /// CAD model (.cao).
    #[arg(long)]
    pub model: PathBuf,
    /// ViSP camera XML or tracker XML (with <camera> px, py, u0, v0).
    #[arg(long)]
    pub camera: PathBuf,
    /// Initial pose cMo, ViSP .pos (tx ty tz θux θuy θuz).
    #[arg(long)]
    pub init: PathBuf,
    /// Output folder.
    #[arg(long, default_value = "out/track")]
    pub out: PathBuf,
    /// Write one PNG per frame with the projected model.
    #[arg(long)]
    pub overlay: bool,
    /// Frames whose projection error exceeds this (degrees) are marked lost.
    #[arg(long, default_value_t = TrackingHealth::default().max_projection_error_deg)]
    pub max_projection_error: f64,
}

/// Runs `cservo track` and prints its one-line report.
pub fn main(args: Args) -> Result<(), String> {
    let health = TrackingHealth { max_projection_error_deg: args.max_projection_error, ..TrackingHealth::default() };
    let request = TrackRequest {
        images: args.images,
        model: args.model,
        camera: args.camera,
        init: args.init,
        out: args.out,
        overlay: args.overlay,
        health,
    };
    let report = run(&request).map_err(|e| e.to_string())?;
    println!(
        "tracked {} frames ({} lost), {:.2} ms per frame; poses in {}",
        report.rows.len(),
        report.lost_frames(),
        report.mean_track_ms,
        report.csv.display()
    );
    Ok(())
}

/// What `cservo track` is asked to do.
#[derive(Debug, Clone)]
pub struct TrackRequest {
    pub images: String,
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
    Image(#[from] ImageError),
    #[error(transparent)]
    Pose(#[from] PoseFileError),
    #[error(transparent)]
    Setup(#[from] TrackerSetupError),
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
}

impl TrackReport {
    pub fn lost_frames(&self) -> usize {
        self.rows.iter().filter(|r| r.tracked.status != FrameStatus::Ok).count()
    }
}

pub fn run(request: &TrackRequest) -> Result<TrackReport, TrackError> {
    let stream = open_stream(&request.images)?;
    let init = read_pose_file(&request.init)?;
    let (tracker, _) = tracker_from_files(&request.model, &request.camera, None)?;
    let output = |path: &Path, message: String| TrackError::Output { path: path.display().to_string(), message };
    std::fs::create_dir_all(&request.out).map_err(|e| output(&request.out, e.to_string()))?;
    let overlay_dir = request.out.join("overlay");
    if request.overlay {
        std::fs::create_dir_all(&overlay_dir).map_err(|e| output(&overlay_dir, e.to_string()))?;
    }

    let (first_index, first_path) = &stream.frames[0];
    let first = GrayImage::read(first_path)?;
    let frame_error = |frame: usize, path: &Path, source: VispError| TrackError::Frame {
        frame,
        path: path.display().to_string(),
        source,
    };
    let mut tracker = ObjectTracker::start(tracker, &first, &init, request.health)
        .map_err(|e| frame_error(*first_index, first_path, e))?;

    let mut rows = Vec::with_capacity(stream.frames.len());
    let mut tracking_time = 0.0;
    for (index, path) in &stream.frames {
        let image = if index == first_index { first.clone() } else { GrayImage::read(path)? };
        let start = Instant::now();
        let tracked = tracker.track(&image).map_err(|e| frame_error(*index, path, e))?;
        tracking_time += start.elapsed().as_secs_f64();
        if request.overlay {
            let file = overlay_dir.join(format!("frame_{index:04}.png"));
            draw_overlay(&tracker, &image, &tracked, &file).map_err(|m| output(&file, m))?;
        }
        rows.push(TrackRow { frame: *index, tracked });
    }
    let csv = request.out.join("poses.csv");
    write_csv(&csv, &rows).map_err(|e| output(&csv, e.to_string()))?;
    Ok(TrackReport { mean_track_ms: 1e3 * tracking_time / rows.len() as f64, rows, csv })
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
