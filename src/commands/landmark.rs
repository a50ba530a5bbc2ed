//! `cservo landmark`: a landmark target localized in a recorded eye-to-hand stream.
//!
//! The target (tag family, id and size, optional dot grid) comes from `--target`, a scenario's
//! `[landmark.layout]` (`--scenario`) or, by default, the experiment's landmark carried by the
//! binary. Writes, row by row as the frames are processed, `DIR/landmark.csv`
//! (`frame,tx,ty,tz,tux,tuy,tuz,rms_px,from_tag,status,reason`: c2Mo2 of each frame, θu in
//! radians; pose fields empty and the reason given when the frame is lost) and `DIR/dots.csv`
//! (`frame,dot,u,v`: every dot found, pixels); `DIR/summary.json` on every ending; with
//! `--overlay`, one PNG per frame.

use super::run_control::{self, RunEnd};
use crate::camera::{read_camera_xml, CameraChoice, CameraFileError};
use crate::commands::track::{FrameArgs, IMAGES_HELP};
use crate::geometry::{pose_to_vector, Pose};
use crate::image::GrayImage;
use crate::perception::landmark::{LandmarkError, LandmarkFrame, LandmarkModel, LandmarkQuality, LandmarkTracker};
use crate::perception::landmark_target::{LandmarkTarget, TargetError, TargetSource};
use crate::perception::stream::{open_stream, FrameRange, StreamError};
use crate::record::{write_whole, RowFile};
use crate::render::annotate::{colour, Canvas};
use crate::world::scenario::{CameraModel, Scenario, ScenarioError};
use nalgebra::{Point3, Vector2, Vector3};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// `cservo landmark`: its command-line arguments.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[arg(long, help = IMAGES_HELP)]
    pub images: String,
    #[command(flatten)]
    pub frames: FrameArgs,
    /// ViSP camera XML with the eye-to-hand intrinsics (the image size is taken from the images);
    /// without distortion (a perspectiveProjWithDistortion model is refused).
    #[arg(long)]
    pub camera: PathBuf,
    /// The camera to read from a camera XML of several, by its `<name>` (ViSP's cam_name); of
    /// those, the one calibrated for the images' size (less than 15 px off, as ViSP) is read.
    #[arg(long, value_name = "NAME")]
    pub camera_name: Option<String>,
    /// Target file (TOML): the tag's family, id, size and centre, and optionally a dot grid; a
    /// tag alone is localized from its corners. See docs/formats.md. (Default: the experiment's
    /// landmark, data/targets/paper_landmark.toml, which the binary carries.)
    #[arg(long, conflicts_with = "scenario")]
    pub target: Option<PathBuf>,
    /// Take the target from a scenario's [landmark.layout] instead of --target.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Output folder: DIR/landmark.csv, DIR/dots.csv, DIR/summary.json, DIR/overlay/. It must be
    /// new or empty: a folder holding anything is refused, so two runs are never mixed (see
    /// --force).
    #[arg(long, default_value = "out/landmark")]
    pub out: PathBuf,
    /// Replace an earlier output of cservo in --out (a folder cservo did not write is never
    /// emptied).
    #[arg(long)]
    pub force: bool,
    /// Write DIR/overlay/frame_NNNN.png per frame: the tag's detected corners (blue), the dots
    /// found (green), the target projected at the estimated pose (orange), and the reason when
    /// the frame is lost.
    #[arg(long)]
    pub overlay: bool,
    /// A frame is lost when the points found (dots, or the tag's corners for a tag alone) are
    /// farther than this from their reprojection at the pose, RMS pixels, in (0, 100]. The
    /// default suits rendered images; a real camera's tag corners may need 1 or 2.
    #[arg(long, default_value_t = LandmarkQuality::default().max_rms_px, value_parser = parse_max_rms)]
    pub max_rms_px: f64,
    /// The target frame of landmark.csv's poses: `ours` (x right, y down, z into the target, as
    /// a camera facing it sees it: ViSP's setZAlignedWithCameraAxis(true)), or `visp` (ViSP's
    /// default tag frame, ours turned 180° about x: y up, z out of the target, as in ViSP's
    /// AprilTag/ground_truth_pose.txt).
    #[arg(long, value_enum, default_value_t = TagFrame::Ours)]
    pub tag_frame: TagFrame,
    /// No progress bar on stderr (it is drawn only when stderr is a terminal anyway).
    #[arg(long)]
    pub quiet: bool,
}

/// An RMS bound in (0, 100] pixels: NaN or ∞ would turn the check off.
fn parse_max_rms(text: &str) -> Result<f64, String> {
    let value: f64 = text.trim().parse().map_err(|_| format!("`{text}` is not a number of pixels"))?;
    if value.is_finite() && value > 0.0 && value <= 100.0 {
        Ok(value)
    } else {
        Err(format!("{text} is outside (0, 100] pixels"))
    }
}

/// Runs `cservo landmark`: each lost frame's reason on stdout as it comes, then a one-line
/// report; SIGINT or SIGTERM stops it after the frame being processed, with the rows so far
/// written.
pub fn main(args: Args) -> Result<(), String> {
    run_control::catch_signals();
    let target = match (args.target, args.scenario) {
        (Some(path), _) => TargetSource::File(path),
        (None, Some(path)) => TargetSource::Scenario(path),
        (None, None) => TargetSource::Default,
    };
    let request = LandmarkRequest {
        images: args.images,
        frames: args.frames.range(),
        camera: args.camera,
        camera_name: args.camera_name,
        target,
        out: args.out,
        force: args.force,
        overlay: args.overlay,
        quality: LandmarkQuality { max_rms_px: args.max_rms_px, ..LandmarkQuality::default() },
        tag_frame: args.tag_frame,
    };
    let report = run_watched(&request, !args.quiet, &mut |index, frame| {
        if let Some(reason) = frame.reason() {
            super::print_report(&format!("frame {index}: lost: {reason}\n"));
        }
    })
    .map_err(|e| e.to_string())?;
    super::print_report(&format!(
        "{} frames ({} lost) of {}; poses in {}, dots in {}\n",
        report.frames.len(),
        report.lost_frames(),
        request.target,
        report.poses_csv.display(),
        report.dots_csv.display()
    ));
    Ok(())
}

/// The frame landmark.csv gives the target's pose in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TagFrame {
    /// x right, y down, z into the target (the project's landmark frame o2).
    Ours,
    /// ViSP's default tag frame: ours turned 180° about x.
    Visp,
}

impl TagFrame {
    /// c2Mo2 in this frame, from c2Mo2 in ours.
    pub fn of(self, c2_m_o2: Pose) -> Pose {
        match self {
            TagFrame::Ours => c2_m_o2,
            TagFrame::Visp => {
                c2_m_o2
                    * Pose::from_parts(
                        nalgebra::Translation3::identity(),
                        nalgebra::UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
                    )
            }
        }
    }
}

/// What `cservo landmark` is asked to do.
#[derive(Debug, Clone)]
pub struct LandmarkRequest {
    pub images: String,
    /// Which frames of the stream.
    pub frames: FrameRange,
    /// ViSP camera XML (intrinsics; the image size is taken from the images).
    pub camera: PathBuf,
    /// The `<name>` of the camera to read from a file of several.
    pub camera_name: Option<String>,
    pub target: TargetSource,
    pub out: PathBuf,
    /// Replace an earlier output of cservo in `out`.
    pub force: bool,
    pub overlay: bool,
    pub quality: LandmarkQuality,
    /// The frame of the poses written.
    pub tag_frame: TagFrame,
}

#[derive(Debug, thiserror::Error)]
pub enum LandmarkCommandError {
    #[error(transparent)]
    Stream(#[from] StreamError),
    #[error(transparent)]
    Camera(#[from] CameraFileError),
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    #[error(transparent)]
    Target(#[from] TargetError),
    #[error("{0}")]
    Defaults(String),
    #[error("frame {frame} ({path}): {source}")]
    Frame { frame: usize, path: String, source: LandmarkError },
    #[error("stream {stream}: no frame in the range asked")]
    NoFrame { stream: String },
    #[error("{0}")]
    Out(String),
    #[error("output {path}: {message}")]
    Output { path: String, message: String },
}

/// What a run did.
#[derive(Debug, Clone)]
pub struct LandmarkReport {
    pub frames: Vec<(usize, LandmarkFrame)>,
    pub poses_csv: PathBuf,
    pub dots_csv: PathBuf,
    pub end: RunEnd,
}

impl LandmarkReport {
    pub fn lost_frames(&self) -> usize {
        self.frames.iter().filter(|(_, f)| !f.is_ok()).count()
    }
}

/// The target a request names, read and checked.
pub fn load_target(source: &TargetSource) -> Result<LandmarkTarget, LandmarkCommandError> {
    Ok(match source {
        TargetSource::Default => {
            LandmarkTarget::read(&super::defaults::landmark_target().map_err(LandmarkCommandError::Defaults)?)?
        }
        TargetSource::File(path) => LandmarkTarget::read(path)?,
        TargetSource::Scenario(path) => LandmarkTarget::from_layout(&Scenario::read(path)?.landmark.layout),
    })
}

pub fn run(request: &LandmarkRequest) -> Result<LandmarkReport, LandmarkCommandError> {
    run_watched(request, false, &mut |_, _| {})
}

/// [`run`], with `on_frame(index, frame)` after each frame is written and, when `progress`, a bar
/// of the frames on stderr (its total when the stream's length is known, as `track`'s); a caught
/// signal ends the stream. Every input is read and checked before anything is written.
pub fn run_watched(
    request: &LandmarkRequest,
    progress: bool,
    on_frame: &mut dyn FnMut(usize, &LandmarkFrame),
) -> Result<LandmarkReport, LandmarkCommandError> {
    let mut stream = open_stream(&request.images, request.frames)?;
    let first = stream.next().ok_or_else(|| LandmarkCommandError::NoFrame { stream: request.images.clone() })??;
    let choice = CameraChoice {
        name: request.camera_name.clone(),
        image_size: Some((first.image.width(), first.image.height())),
    };
    // libapriltag's tag pose is a pinhole one: a distorted camera is refused, not ignored.
    let camera = read_camera_xml(&request.camera, &choice)?
        .undistorted("cservo landmark (libapriltag's tag pose)")
        .map_err(|message| CameraFileError::Field { path: request.camera.display().to_string(), message })?;
    let target = load_target(&request.target)?;
    let model = CameraModel { intrinsics: camera, width: first.image.width(), height: first.image.height() };
    let frame_error = |frame: usize, name: &str, source: LandmarkError| LandmarkCommandError::Frame {
        frame,
        path: name.to_owned(),
        source,
    };
    let mut tracker = LandmarkTracker::new(LandmarkModel::from_target(&target), model, request.quality)
        .map_err(|e| frame_error(first.index, &first.name, e))?;

    let target_file = match &request.target {
        TargetSource::File(path) => Some(("--target", path.as_path())),
        TargetSource::Scenario(path) => Some(("--scenario", path.as_path())),
        TargetSource::Default => None,
    };
    let inputs = [("--images", Path::new(&request.images)), ("--camera", &request.camera)];
    run_control::prepare_out(&request.out, request.force, &[&inputs[..], target_file.as_slice()].concat())
        .map_err(LandmarkCommandError::Out)?;
    let mut rows = Rows::create(&request.out, request.tag_frame)?;
    let overlay_dir = request.out.join("overlay");
    if request.overlay {
        std::fs::create_dir_all(&overlay_dir).map_err(|e| output(&overlay_dir, e.to_string()))?;
    }
    let length = stream.remaining().map(|rest| rest as u64 + 1);
    let bar = crate::closed_loop::observers::progress_bar(length, "landmark", "frames", progress);
    let mut frames = Vec::new();
    let mut failure = None;
    for frame in std::iter::once(Ok(first)).chain(&mut stream) {
        let step = frame.map_err(LandmarkCommandError::from).and_then(|frame| {
            let measured = tracker.process(&frame.image).map_err(|e| frame_error(frame.index, &frame.name, e))?;
            rows.write(frame.index, &measured)?;
            if request.overlay {
                let file = overlay_dir.join(format!("frame_{:04}.png", frame.index));
                draw_overlay(tracker.model(), &model, &frame.image, &measured, &file).map_err(|m| output(&file, m))?;
            }
            Ok((frame.index, measured))
        });
        match step {
            Ok((index, measured)) => {
                bar.suspend(|| on_frame(index, &measured));
                bar.inc(1);
                frames.push((index, measured));
            }
            Err(e) => {
                failure = Some(e);
                break;
            }
        }
        if run_control::interrupted().is_some() {
            break;
        }
    }
    bar.finish_and_clear();
    let end = match (&failure, run_control::interrupted()) {
        (Some(e), _) => RunEnd::Failed(e.to_string()),
        (None, Some(signal)) => RunEnd::Interrupted(signal.name().to_owned()),
        (None, None) => RunEnd::Completed,
    };
    let summary_path = request.out.join("summary.json");
    let summary = summary(&end, request, stream.kind(), &target, &frames);
    let text = serde_json::to_string_pretty(&summary).map_err(|e| output(&summary_path, e.to_string()))?;
    write_whole(&summary_path, &(text + "\n")).map_err(|e| output(&summary_path, e.to_string()))?;
    if let Some(e) = failure {
        return Err(e);
    }
    Ok(LandmarkReport {
        frames,
        poses_csv: rows.poses.path().to_path_buf(),
        dots_csv: rows.dots.path().to_path_buf(),
        end,
    })
}

fn output(path: &Path, message: String) -> LandmarkCommandError {
    LandmarkCommandError::Output { path: path.display().to_string(), message }
}

/// `summary.json`: how the run ended, what it looked for, and why frames were lost.
fn summary(
    end: &RunEnd,
    request: &LandmarkRequest,
    stream_kind: &str,
    target: &LandmarkTarget,
    frames: &[(usize, LandmarkFrame)],
) -> serde_json::Value {
    let mut lost_reasons: BTreeMap<&str, usize> = BTreeMap::new();
    for reason in frames.iter().filter_map(|(_, f)| f.reason()) {
        *lost_reasons.entry(reason).or_default() += 1;
    }
    let rms: Vec<f64> = frames.iter().filter_map(|(_, f)| f.rms_px).collect();
    let mut value = serde_json::json!({
        "images": request.images,
        "stream_kind": stream_kind,
        "camera": request.camera.display().to_string(),
        "target_source": request.target.to_string(),
        "target": target,
        "frames": frames.len(),
        "frames_ok": frames.iter().filter(|(_, f)| f.is_ok()).count(),
        "frames_lost": frames.iter().filter(|(_, f)| !f.is_ok()).count(),
        "max_rms_px": rms.iter().copied().fold(None, |m: Option<f64>, r| Some(m.map_or(r, |m| m.max(r)))),
        "lost_reasons": lost_reasons,
    });
    if let (serde_json::Value::Object(map), Ok(serde_json::Value::Object(status))) =
        (&mut value, serde_json::to_value(end))
    {
        map.extend(status);
    }
    value
}

/// `landmark.csv` and `dots.csv`, each row written whole as its frame is processed.
struct Rows {
    poses: RowFile,
    dots: RowFile,
    tag_frame: TagFrame,
}

impl Rows {
    fn create(out: &Path, tag_frame: TagFrame) -> Result<Self, LandmarkCommandError> {
        let open = |name: &str, header: &str| -> Result<RowFile, LandmarkCommandError> {
            let path = out.join(name);
            RowFile::create(&path, Some(header)).map_err(|e| output(&path, e.to_string()))
        };
        let poses = open("landmark.csv", "frame,tx,ty,tz,tux,tuy,tuz,rms_px,from_tag,status,reason")?;
        let dots = open("dots.csv", "frame,dot,u,v")?;
        Ok(Rows { poses, dots, tag_frame })
    }

    fn write(&mut self, index: usize, frame: &LandmarkFrame) -> Result<(), LandmarkCommandError> {
        let pose = frame
            .c2_m_o2
            .map(|p| pose_to_vector(&self.tag_frame.of(p)).map(|v| format!("{v:.9}")).join(","))
            .unwrap_or_else(|| ",,,,,".to_owned());
        let rms = frame.rms_px.map(|r| format!("{r:.6}")).unwrap_or_default();
        let (status, reason) = match frame.reason() {
            None => ("ok", String::new()),
            Some(reason) => ("lost", csv_text(reason)),
        };
        self.poses
            .append_line(&format!("{index},{pose},{rms},{},{status},{reason}", frame.from_tag))
            .map_err(|e| output(self.poses.path(), e.to_string()))?;
        for (dot, pixel) in frame.dots.iter().enumerate() {
            if let Some(p) = pixel {
                self.dots
                    .append_line(&format!("{index},{dot},{:.4},{:.4}", p.x, p.y))
                    .map_err(|e| output(self.dots.path(), e.to_string()))?;
            }
        }
        Ok(())
    }
}

/// A reason as one CSV field: quoted, inner quotes doubled, on one line.
fn csv_text(text: &str) -> String {
    format!("\"{}\"", text.replace(['\n', '\r'], " ").replace('"', "\"\""))
}

/// The frame with the tag's detected corners, the dots found and the target projected at the
/// estimated pose.
fn draw_overlay(
    model: &LandmarkModel,
    camera: &CameraModel,
    image: &GrayImage,
    frame: &LandmarkFrame,
    file: &Path,
) -> Result<(), String> {
    let mut canvas = Canvas::from_gray(image)?;
    if let Some(corners) = &frame.tag_corners {
        for k in 0..4 {
            let (a, b) = (corners[k], corners[(k + 1) % 4]);
            canvas.segment(&[a.x, a.y, b.x, b.y], colour::blue(), 2)?;
        }
        canvas.disc(corners[0].x, corners[0].y, 4, colour::blue())?;
    }
    for dot in frame.dots.iter().flatten() {
        canvas.disc(dot.x, dot.y, 3, colour::green())?;
    }
    if let Some(pose) = &frame.c2_m_o2 {
        let project = |p: &Vector3<f64>| -> Option<Vector2<f64>> {
            camera.intrinsics.project(&pose.transform_point(&Point3::from(*p)).coords)
        };
        let square: Vec<Option<Vector2<f64>>> = model.tag_corners.iter().map(project).collect();
        for k in 0..4 {
            if let (Some(a), Some(b)) = (square[k], square[(k + 1) % 4]) {
                canvas.segment(&[a.x, a.y, b.x, b.y], colour::orange(), 1)?;
            }
        }
        for centre in model.dots.iter().filter_map(project) {
            canvas.segment(&[centre.x - 4.0, centre.y, centre.x + 4.0, centre.y], colour::orange(), 1)?;
            canvas.segment(&[centre.x, centre.y - 4.0, centre.x, centre.y + 4.0], colour::orange(), 1)?;
        }
        draw_axes(&mut canvas, camera, pose, model)?;
    }
    let (text, tint) = match frame.reason() {
        None => (format!("ok, {:.2} px RMS", frame.rms_px.unwrap_or(f64::NAN)), colour::green()),
        Some(reason) => (format!("LOST: {reason}"), colour::red()),
    };
    canvas.label(&text, 10, 20, tint)?;
    canvas.write(file).map_err(|e| e.to_string())
}

/// The target frame's x (red) and y (green) axes, half a tag long, from its origin.
fn draw_axes(canvas: &mut Canvas, camera: &CameraModel, pose: &Pose, model: &LandmarkModel) -> Result<(), String> {
    let length = 0.5 * (model.tag_corners[1] - model.tag_corners[0]).norm();
    let project = |p: Vector3<f64>| camera.intrinsics.project(&pose.transform_point(&Point3::from(p)).coords);
    let Some(origin) = project(Vector3::zeros()) else { return Ok(()) };
    for (axis, tint) in [(Vector3::x(), colour::red()), (Vector3::y(), colour::green())] {
        if let Some(end) = project(axis * length) {
            canvas.segment(&[origin.x, origin.y, end.x, end.y], tint, 2)?;
        }
    }
    Ok(())
}
