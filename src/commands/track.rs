//! `cservo track`: a recorded (or live) grayscale stream tracked from an initial pose; its
//! arguments and its report (the session itself is [`crate::perception::track_session`]).

use crate::perception::model_tracking::{FrameStatus, TrackerKind, TrackingHealth};
use crate::perception::stream::FrameRange;
use crate::perception::track_session::{OnLoss, Session, TrackRequest, TrackRow};
use std::path::{Path, PathBuf};

/// Help of `--images`, shared by the commands that read a stream.
pub const IMAGES_HELP: &str = "The image stream: a folder of images (pgm, ppm, png, jpg, jpeg, bmp, tif, tiff; \
    each frame indexed by the number in its file name, Image_0001.pgm is frame 1, as ViSP numbers its sequences, \
    or by name order from 0 when no name carries a number; \
    a link that does not resolve or a non-file among them is an error), a printf pattern with %d or %0Nd in the file name (e.g. dir/image%04d.pgm; \
    indexed by the number; a missing index is an error), a single image file (a one-frame stream), a video file \
    (avi, mp4, mkv, mov, webm, mpg, mpeg, m4v, ogv, as ViSP's video/cube.mpeg; converted to grayscale, indexed by \
    frame from 0; its length is what decodes, and a frame that does not decode is an error naming it) or a camera \
    (/dev/video0 or camera:0)";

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
    /// ViSP camera XML or tracker XML (its camera element: px, py, u0, v0). A camera XML's
    /// perspectiveProjWithDistortion model (kud, kdu) is used when it has one, else its
    /// perspectiveProjWithoutDistortion model. A tracker XML (`<conf>`) also sets the moving edges, faces, clipping and level of detail; with a camera
    /// XML the tracker XML beside the model (model.xml for model.cao), when there is one, does.
    #[arg(long)]
    pub camera: PathBuf,
    /// The camera to read from a camera XML of several, by its `<name>` (ViSP's cam_name); of
    /// those, the one calibrated for the images' size (less than 15 px off, as ViSP) is read.
    #[arg(long, value_name = "NAME")]
    pub camera_name: Option<String>,
    /// Initial pose cMo on the first frame used: a ViSP .pos (tx ty tz θux θuy θuz, as
    /// mbt/cube.0.pos), a 4x4 matrix in text (16 numbers, vpHomogeneousMatrix::save, the --truth
    /// format, as mbt-depth/Castle-simu/CameraPose/Camera_001.txt), a vpHomogeneousMatrix or
    /// vpPoseVector saved with saveYAML (.yml, .yaml), an initFromPoints .init file (N, N lines
    /// `X Y Z` in metres in the object frame, N, N lines `v u`: pixel row, column), or an
    /// initClick .init file (the 3D points only, as mbt/cube.init) with --init-pixels. The format
    /// follows the extension (pos, yml, yaml, init), else the content (6 numbers: a pose vector,
    /// 16: a matrix); the summary says which it read.
    #[arg(long)]
    pub init: PathBuf,
    /// For an initClick .init (3D points only, as ViSP's mbt/cube.init): the pixels where those
    /// points are seen in the first frame, one `u v` line (column, row) per point in the init
    /// file's order; the pose is computed from the pairs as initFromPoints does (ViSP's vpPose).
    #[arg(long, value_name = "FILE")]
    pub init_pixels: Option<PathBuf>,
    /// Ground truth cMo (object in the camera frame, metres and radians) to measure every frame
    /// against: a CSV with a header holding `frame,tx,ty,tz,tux,tuy,tuz` (rows matched by the
    /// stream's frame index; the eye_in_hand_truth.csv that `experiment --save-streams` writes),
    /// or ViSP's layout, a folder of files each holding one 4x4 cMo matrix (16 numbers, as
    /// vpHomogeneousMatrix::save writes, or saveYAML): the file whose name carries the number k
    /// (Castle-simu's CameraPose/Camera_001.txt: k = 1) is the truth of frame k, the frame whose
    /// file name carries k. Frames without truth and truth without a frame are counted in the
    /// summary. cMo only: cMw (camera in the world) is not
    /// supported, since it needs the object's world pose; such a folder cannot be told apart
    /// and would be read as cMo.
    #[arg(long, value_name = "F")]
    pub truth: Option<PathBuf>,
    /// Output folder: DIR/poses.csv, DIR/summary.json, DIR/overlay/ (docs/formats.md). It must
    /// be new or empty (see --force).
    #[arg(long, default_value = "out/track")]
    pub out: PathBuf,
    /// Replace the output of an earlier run in --out: the folder is emptied first, and only when
    /// cservo wrote it (it holds cservo's marker file); any other non-empty folder is refused.
    #[arg(long)]
    pub force: bool,
    /// Write one PNG per frame with the projected model.
    #[arg(long)]
    pub overlay: bool,
    /// A lost frame ends the run (stop), or is flagged and the tracker restarts from the last
    /// trusted pose (continue, as ViSP's own loop goes on).
    #[arg(long, value_enum, default_value_t = OnLoss::Stop)]
    pub on_loss: OnLoss,
    /// Frames whose projection error exceeds this (degrees, in (0, 90]) are marked lost. Where
    /// ViSP 3.5's error is NaN (its acos of a cosine rounded past 1), ours recomputes it over
    /// the same sites with the cosine clamped (this project's addition).
    #[arg(long, allow_hyphen_values = true, default_value_t = TrackingHealth::default().max_projection_error_deg, value_parser = parse_projection_error)]
    pub max_projection_error: f64,
    /// Frames whose pose rests on fewer moving edges than this are marked lost.
    #[arg(long, default_value_t = TrackingHealth::default().min_edge_features, value_parser = clap::value_parser!(u32).range(0..=1_000_000))]
    pub min_edge_features: u32,
    /// Frames where at least this share of the model's nodes (in (0, 1]) project outside the
    /// image are marked lost (the model must be one this project reads: points and faces).
    #[arg(long, allow_hyphen_values = true, default_value_t = TrackingHealth::default().max_outside_fraction, value_parser = parse_fraction)]
    pub max_outside_fraction: f64,
    /// Ours, not ViSP's: restart the moving edges from the tracked pose every N trusted frames
    /// (0: never), as `experiment` does with its `tracking.refresh_every`.
    #[arg(long, value_name = "N", default_value_t = TrackingHealth::default().refresh_every)]
    pub refresh_every: u32,
    /// `edge`: ViSP's edge tracker; `hybrid`: ViSP's edge + KLT tracker (corners followed inside
    /// the faces, for a textured object), with the tracker XML's `<klt>` values over ViSP's
    /// tutorial ones (300 features, window 5, quality 0.015, min distance 8, Harris 0.01, block
    /// 3, 3 levels, mask border 5).
    #[arg(long, value_enum, default_value = "edge")]
    pub tracker: TrackerKind,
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

/// A share of the model's nodes in (0, 1].
fn parse_fraction(text: &str) -> Result<f64, String> {
    let value: f64 = text.trim().parse().map_err(|_| format!("`{text}` is not a number"))?;
    if value > 0.0 && value <= 1.0 {
        Ok(value)
    } else {
        Err(format!("{text} is outside (0, 1]"))
    }
}

/// Runs `cservo track` and prints each lost frame and the one-line report. Every file is read
/// and checked before `--out` is touched; SIGINT or SIGTERM stops the run after the frame being
/// tracked, with the rows so far kept and the summary saying so.
pub fn main(args: Args) -> Result<(), String> {
    super::run_control::catch_signals();
    let health = TrackingHealth {
        max_projection_error_deg: args.max_projection_error,
        min_edge_features: args.min_edge_features,
        max_outside_fraction: args.max_outside_fraction,
        refresh_every: args.refresh_every,
    };
    let request = TrackRequest {
        images: args.images,
        frames: args.frames.range(),
        model: args.model,
        camera: args.camera,
        camera_name: args.camera_name,
        init: args.init,
        init_pixels: args.init_pixels,
        out: args.out,
        overlay: args.overlay,
        health,
        on_loss: args.on_loss,
        truth: args.truth,
        tracker: args.tracker,
    };
    let session = Session::open(&request).map_err(|e| e.to_string())?;
    for warning in &session.warnings {
        super::run_control::warn(warning);
    }
    let truth = request.truth.as_deref().map(|path| ("--truth", path));
    let inputs = [
        ("--images", Path::new(&request.images)),
        ("--model", &request.model),
        ("--camera", &request.camera),
        ("--init", &request.init),
    ];
    super::run_control::prepare_out(&request.out, args.force, &[&inputs[..], truth.as_slice()].concat())?;
    let length = session.length().map(|n| n as u64);
    let bar = crate::closed_loop::observers::progress_bar(length, "track", "frames", !args.quiet);
    let done = std::cell::Cell::new(0u64);
    let lost = |row: &TrackRow| {
        if let FrameStatus::Lost(reason) = &row.tracked.status {
            bar.suspend(|| super::print_report(&format!("frame {} lost: {reason}\n", row.frame)));
        }
        done.set(done.get() + 1);
        bar.set_position(done.get());
    };
    let report = session.run(&request, &lost, &super::run_control::interrupted_by);
    bar.finish_and_clear();
    let report = report.map_err(|e| e.to_string())?;
    let mut truth = match report.truth_errors() {
        Some(e) => format!(
            "; against the truth ({} frames): mean {:.2} mm, {:.3}°, worst {:.2} mm, {:.3}°",
            e.frames,
            1e3 * e.mean_translation_m,
            e.mean_rotation_rad.to_degrees(),
            1e3 * e.worst_translation_m,
            e.worst_rotation_rad.to_degrees()
        ),
        None => String::new(),
    };
    if let Some(p) = report.pairing {
        truth.push_str(&format!(
            " ({} frames without truth, {} truth poses without a frame)",
            p.frames_without_truth, p.truth_without_frame
        ));
    }
    super::print_report(&format!(
        "tracked {} frames of a {} ({} lost), {:.2} ms per frame; {}; initial pose from {} as a {}{truth}; poses in {}\n",
        report.rows.len(),
        report.stream_kind,
        report.lost_frames(),
        report.mean_track_ms,
        report.stop_reason,
        request.init.display(),
        report.init_format,
        report.csv.display()
    ));
    Ok(())
}
