//! `cservo landmark`: the landmark localized in a recorded eye-to-hand stream.
//!
//! Writes `DIR/landmark.csv` (`frame,tx,ty,tz,tux,tuy,tuz,rms_px,from_tag,status`: c2Mo2 of each
//! frame, θu in radians; pose fields empty when the frame is lost) and `DIR/dots.csv`
//! (`frame,dot,u,v`: every dot found, pixels). The landmark geometry comes from a scenario file.

use crate::camera::{read_camera_xml, CameraFileError};
use crate::geometry::pose_to_vector;
use crate::image::{GrayImage, ImageError};
use crate::perception::landmark::{
    LandmarkError, LandmarkFrame, LandmarkModel, LandmarkQuality, LandmarkStatus, LandmarkTracker,
};
use crate::perception::stream::{open_stream, StreamError};
use crate::world::scenario::{CameraModel, Scenario, ScenarioError};
use std::io::Write;
use std::path::{Path, PathBuf};

/// `cservo landmark`: its command-line arguments.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// printf pattern (e.g. `dir/image%04d.png`) or a folder of images.
    #[arg(long)]
    pub images: String,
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
        camera: args.camera,
        scenario: args.scenario,
        out: args.out,
        quality: LandmarkQuality::default(),
    };
    let report = run(&request).map_err(|e| e.to_string())?;
    println!(
        "{} frames ({} lost); poses in {}, dots in {}",
        report.frames.len(),
        report.lost_frames(),
        report.poses_csv.display(),
        report.dots_csv.display()
    );
    Ok(())
}

/// What `cservo landmark` is asked to do.
#[derive(Debug, Clone)]
pub struct LandmarkRequest {
    pub images: String,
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
    Image(#[from] ImageError),
    #[error(transparent)]
    Camera(#[from] CameraFileError),
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    #[error("frame {frame} ({path}): {source}")]
    Frame { frame: usize, path: String, source: LandmarkError },
    #[error("frame {frame} ({path}) is {actual:?}, the first frame was {expected:?}")]
    Size { frame: usize, path: String, expected: (u32, u32), actual: (u32, u32) },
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
    let stream = open_stream(&request.images)?;
    let camera = read_camera_xml(&request.camera)?;
    let scenario = Scenario::read(&request.scenario)?;
    let output =
        |path: &Path, message: String| LandmarkCommandError::Output { path: path.display().to_string(), message };
    std::fs::create_dir_all(&request.out).map_err(|e| output(&request.out, e.to_string()))?;

    let (_, first_path) = &stream.frames[0];
    let first = GrayImage::read(first_path)?;
    let size = (first.width(), first.height());
    let model = CameraModel { intrinsics: camera.intrinsics, width: size.0, height: size.1 };
    let landmark = LandmarkModel::from_layout(&scenario.landmark.layout);
    let frame_error = |frame: usize, path: &Path, source: LandmarkError| LandmarkCommandError::Frame {
        frame,
        path: path.display().to_string(),
        source,
    };
    let mut tracker = LandmarkTracker::new(landmark, model, request.quality)
        .map_err(|e| frame_error(stream.frames[0].0, first_path, e))?;
    let mut frames = Vec::with_capacity(stream.frames.len());
    for (k, (index, path)) in stream.frames.iter().enumerate() {
        let image = if k == 0 { first.clone() } else { GrayImage::read(path)? };
        if (image.width(), image.height()) != size {
            return Err(LandmarkCommandError::Size {
                frame: *index,
                path: path.display().to_string(),
                expected: size,
                actual: (image.width(), image.height()),
            });
        }
        let measured = tracker.process(&image).map_err(|e| frame_error(*index, path, e))?;
        frames.push((*index, measured));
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
