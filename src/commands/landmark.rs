//! `cservo landmark`: the landmark localized in a recorded eye-to-hand stream.
//!
//! Writes `DIR/landmark.csv` (`frame,tx,ty,tz,tux,tuy,tuz,rms_px,from_tag,status`: c2Mo2 of each
//! frame, θu in radians; pose fields empty when the frame is lost) and `DIR/dots.csv`
//! (`frame,dot,u,v`: every dot found, pixels). The landmark geometry comes from a scenario file.

use crate::camera::{read_camera_xml, CameraFileError};
use crate::commands::track::{FrameArgs, IMAGES_HELP};
use crate::geometry::pose_to_vector;
use crate::perception::landmark::{
    LandmarkError, LandmarkFrame, LandmarkModel, LandmarkQuality, LandmarkStatus, LandmarkTracker,
};
use crate::perception::stream::{open_stream, FrameRange, StreamError};
use crate::world::scenario::{CameraModel, Scenario, ScenarioError};
use std::io::Write;
use std::path::{Path, PathBuf};

/// `cservo landmark`: its command-line arguments.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[arg(long, help = IMAGES_HELP)]
    pub images: String,
    #[command(flatten)]
    pub frames: FrameArgs,
    /// ViSP camera XML with the eye-to-hand intrinsics.
    #[arg(long)]
    pub camera: PathBuf,
    /// Scenario holding the landmark layout.
    #[arg(long, default_value = "data/scenarios/world_default.toml")]
    pub scenario: PathBuf,
    /// Output folder.
    #[arg(long, default_value = "out/landmark")]
    pub out: PathBuf,
}

/// Runs `cservo landmark` and prints its one-line report.
pub fn main(args: Args) -> Result<(), String> {
    let request = LandmarkRequest {
        images: args.images,
        frames: args.frames.range(),
        camera: args.camera,
        scenario: args.scenario,
        out: args.out,
        quality: LandmarkQuality::default(),
    };
    let report = run(&request).map_err(|e| e.to_string())?;
    super::print_report(&format!(
        "{} frames ({} lost); poses in {}, dots in {}\n",
        report.frames.len(),
        report.lost_frames(),
        report.poses_csv.display(),
        report.dots_csv.display()
    ));
    Ok(())
}

/// What `cservo landmark` is asked to do.
#[derive(Debug, Clone)]
pub struct LandmarkRequest {
    pub images: String,
    /// Which frames of the stream.
    pub frames: FrameRange,
    /// ViSP camera XML (intrinsics; the image size is taken from the images).
    pub camera: PathBuf,
    /// Scenario holding the landmark layout.
    pub scenario: PathBuf,
    pub out: PathBuf,
    pub quality: LandmarkQuality,
}

#[derive(Debug, thiserror::Error)]
pub enum LandmarkCommandError {
    #[error(transparent)]
    Stream(#[from] StreamError),
    #[error(transparent)]
    Camera(#[from] CameraFileError),
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    #[error("frame {frame} ({path}): {source}")]
    Frame { frame: usize, path: String, source: LandmarkError },
    #[error("stream {stream}: no frame in the range asked")]
    NoFrame { stream: String },
    #[error("output {path}: {message}")]
    Output { path: String, message: String },
}

/// What a run did.
#[derive(Debug, Clone)]
pub struct LandmarkReport {
    pub frames: Vec<(usize, LandmarkFrame)>,
    pub poses_csv: PathBuf,
    pub dots_csv: PathBuf,
}

impl LandmarkReport {
    pub fn lost_frames(&self) -> usize {
        self.frames.iter().filter(|(_, f)| !f.is_ok()).count()
    }
}

pub fn run(request: &LandmarkRequest) -> Result<LandmarkReport, LandmarkCommandError> {
    let mut stream = open_stream(&request.images, request.frames)?;
    let camera = read_camera_xml(&request.camera)?;
    let scenario = Scenario::read(&request.scenario)?;
    let output =
        |path: &Path, message: String| LandmarkCommandError::Output { path: path.display().to_string(), message };
    std::fs::create_dir_all(&request.out).map_err(|e| output(&request.out, e.to_string()))?;

    let first = stream.next().ok_or_else(|| LandmarkCommandError::NoFrame { stream: request.images.clone() })??;
    let model = CameraModel { intrinsics: camera.intrinsics, width: first.image.width(), height: first.image.height() };
    let landmark = LandmarkModel::from_layout(&scenario.landmark.layout);
    let frame_error = |frame: usize, name: &str, source: LandmarkError| LandmarkCommandError::Frame {
        frame,
        path: name.to_owned(),
        source,
    };
    let mut tracker =
        LandmarkTracker::new(landmark, model, request.quality).map_err(|e| frame_error(first.index, &first.name, e))?;
    let mut frames = Vec::new();
    for frame in std::iter::once(Ok(first)).chain(&mut stream) {
        let frame = frame?;
        let measured = tracker.process(&frame.image).map_err(|e| frame_error(frame.index, &frame.name, e))?;
        frames.push((frame.index, measured));
    }
    let poses_csv = request.out.join("landmark.csv");
    write_poses(&poses_csv, &frames).map_err(|e| output(&poses_csv, e.to_string()))?;
    let dots_csv = request.out.join("dots.csv");
    write_dots(&dots_csv, &frames).map_err(|e| output(&dots_csv, e.to_string()))?;
    Ok(LandmarkReport { frames, poses_csv, dots_csv })
}

fn write_poses(path: &Path, frames: &[(usize, LandmarkFrame)]) -> std::io::Result<()> {
    let mut file = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(file, "frame,tx,ty,tz,tux,tuy,tuz,rms_px,from_tag,status")?;
    for (index, frame) in frames {
        let pose = frame
            .c2_m_o2
            .map(|p| pose_to_vector(&p).map(|v| format!("{v:.9}")).join(","))
            .unwrap_or_else(|| ",,,,,".to_owned());
        let rms = frame.rms_px.map(|r| format!("{r:.6}")).unwrap_or_default();
        let status = match frame.status {
            LandmarkStatus::Ok => "ok",
            LandmarkStatus::Lost(_) => "lost",
        };
        writeln!(file, "{index},{pose},{rms},{},{status}", frame.from_tag)?;
    }
    file.flush()
}

fn write_dots(path: &Path, frames: &[(usize, LandmarkFrame)]) -> std::io::Result<()> {
    let mut file = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(file, "frame,dot,u,v")?;
    for (index, frame) in frames {
        for (dot, pixel) in frame.dots.iter().enumerate() {
            if let Some(p) = pixel {
                writeln!(file, "{index},{dot},{:.4},{:.4}", p.x, p.y)?;
            }
        }
    }
    file.flush()
}
