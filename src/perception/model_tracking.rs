//! The eye-in-hand object: ViSP's edge tracker on a CAD model, with a health check that marks
//! a frame lost instead of reporting a wrong pose.

use crate::camera::{read_camera_xml, CalibratedCamera, CameraChoice, CameraFileError};
use crate::geometry::Pose;
use crate::image::GrayImage;
use crate::perception::tracker_config::{TrackerConfig, TrackerConfigError};
use crate::render::depth::DepthImage;
use crate::visp::{EdgeTracker, ErrorKind, KltSettings, MovingEdgeSettings, VispError};
use std::path::Path;

#[derive(Debug, thiserror::Error)]
pub enum TrackerSetupError {
    #[error(transparent)]
    Camera(#[from] CameraFileError),
    #[error(transparent)]
    Config(#[from] TrackerConfigError),
    #[error(transparent)]
    Visp(#[from] VispError),
    #[error(transparent)]
    Model(#[from] crate::world::cad::CadError),
}

/// Builds an edge tracker from a model file and a ViSP XML (its camera the one `choice` selects,
/// as `vpXmlParserCamera::parse`). A tracker configuration
/// (`<conf>`, as `mbt/cube.xml`) is checked in Rust and applied whole (moving edges, camera,
/// faces, clipping, level of detail); a camera file sets the intrinsics, and the tracker
/// configuration beside the model (`model.xml` for `model.cao`, as the experiment reads it),
/// when there is one, the rest. `moving_edge`, when given, sets the edges over either. The
/// camera file's distortion (`perspectiveProjWithDistortion`) goes to ViSP's tracker with it. The
/// [`TrackerKind::Hybrid`] is ViSP's edge + KLT, with that file's `<klt>` values over
/// [`KltSettings::default`].
pub fn tracker_from_files(
    model: &Path,
    camera: &Path,
    choice: &CameraChoice,
    moving_edge: Option<&MovingEdgeSettings>,
    kind: TrackerKind,
) -> Result<(EdgeTracker, CalibratedCamera), TrackerSetupError> {
    let file = read_camera_xml(camera, choice)?;
    let mut tracker = EdgeTracker::new()?;
    let beside_model = model.with_extension("xml");
    let config = if file.is_tracker_config {
        Some(TrackerConfig::read(camera)?)
    } else if beside_model.is_file() {
        Some(TrackerConfig::read(&beside_model)?)
    } else {
        None
    };
    match &config {
        Some(config) => config.apply(&mut tracker)?,
        None => tracker.set_moving_edge(&MovingEdgeSettings::default())?,
    }
    if let Some(me) = moving_edge {
        tracker.set_moving_edge(me)?;
    }
    if kind == TrackerKind::Hybrid {
        let klt = config.map_or_else(KltSettings::default, |c| c.klt.over(&KltSettings::default()));
        tracker.use_klt(&klt)?;
    }
    let camera = file.camera();
    tracker.set_calibrated_camera(&camera)?;
    // ViSP's loadCAOModel checks nothing (a face of no point crashes it): the file is read first.
    crate::world::cad::check_for_visp(model)?;
    tracker.load_model(model)?;
    if camera.distortion.is_some() {
        // ViSP 3.5's edge tracker gives each model line its camera through downScale, which
        // rebuilds the camera from its matrix K alone: lines loaded after the camera was set
        // lose kud and kdu. Set again once the lines exist, they keep them.
        tracker.set_calibrated_camera(&camera)?;
    }
    Ok((tracker, camera))
}

pub use super::trust::{TrackerKind, TrackingHealth};

/// The model nodes and the image, for the field-of-view check of [`TrackingHealth`].
#[derive(Debug, Clone)]
pub struct FieldOfView {
    pub nodes: Vec<nalgebra::Point3<f64>>,
    pub camera: CalibratedCamera,
    pub size: (u32, u32),
}

impl FieldOfView {
    /// How many nodes are not in the image at `c_m_o` (behind the camera or off the sensor).
    pub fn outside(&self, c_m_o: &Pose) -> usize {
        let (w, h) = (self.size.0 as f64, self.size.1 as f64);
        self.nodes
            .iter()
            .filter(|n| {
                !matches!(self.camera.project(&(c_m_o * *n).coords), Some(p) if p.x >= 0.0 && p.x <= w && p.y >= 0.0 && p.y <= h)
            })
            .count()
    }
}

/// The tracker's verdict on one frame.
#[derive(Debug, Clone, PartialEq)]
pub enum FrameStatus {
    Ok,
    /// Not trusted, with the reason; no pose is reported.
    Lost(String),
}

/// One tracked frame.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackedFrame {
    /// `cMo`, only when the frame is `Ok`.
    pub c_m_o: Option<Pose>,
    pub projection_error_deg: Option<f64>,
    pub edge_features: u32,
    /// KLT points the pose rests on (0 for the edge tracker, or when lost).
    pub klt_points: u32,
    pub status: FrameStatus,
}

/// Tracks a stream frame by frame. Once lost it stays lost until [`ObjectTracker::resume`].
pub struct ObjectTracker {
    tracker: EdgeTracker,
    health: TrackingHealth,
    field_of_view: Option<FieldOfView>,
    lost: Option<String>,
    frames: u32,
    /// Whether the last frame's moving edges were restarted from its pose (the refresh).
    refreshed: bool,
}

impl ObjectTracker {
    /// Starts at a known pose on the first image.
    pub fn start(
        mut tracker: EdgeTracker,
        first: &GrayImage,
        c_m_o: &Pose,
        health: TrackingHealth,
    ) -> Result<Self, VispError> {
        tracker.init_from_pose(first, c_m_o)?;
        Ok(ObjectTracker { tracker, health, field_of_view: None, lost: None, frames: 0, refreshed: false })
    }

    /// Also marks the object lost when too many of its nodes leave the image.
    pub fn with_field_of_view(mut self, field_of_view: FieldOfView) -> Self {
        self.field_of_view = Some(field_of_view);
        self
    }

    pub fn tracker(&self) -> &EdgeTracker {
        &self.tracker
    }

    /// Whether a frame has been lost (the next ones are not tracked until [`Self::resume`]).
    pub fn is_lost(&self) -> bool {
        self.lost.is_some()
    }

    /// Whether the last frame tracked ended with the refresh of its moving edges
    /// ([`TrackingHealth::refresh_every`]).
    pub fn refreshed(&self) -> bool {
        self.refreshed
    }

    /// Restarts a lost tracker on `image` at `c_m_o` (the last trusted pose), as ViSP's own loop
    /// goes on after a failure: the next frames are tracked again.
    pub fn resume(&mut self, image: &GrayImage, c_m_o: &Pose) -> Result<(), VispError> {
        self.tracker.init_from_pose(image, c_m_o)?;
        self.lost = None;
        Ok(())
    }

    /// Tracks one image. Tracking failures become `Lost`; misuse (wrong size) is an `Err`.
    pub fn track(&mut self, image: &GrayImage) -> Result<TrackedFrame, VispError> {
        if let Some(reason) = &self.lost {
            return Ok(lost(format!("lost earlier: {reason}"), None, 0));
        }
        let tracked = self.tracker.track(image);
        self.judge(image, tracked, "tracker failed")
    }

    /// Tracks one image from a predicted pose (this project's addition, opt-in): the moving
    /// edges restart on `image` where the model projects at `predicted` (e.g. the last pose moved
    /// by the commanded camera velocity), then the pose is tracked and judged as in
    /// [`Self::track`]. The search then covers only the prediction's error, not the whole motion
    /// of a period. The hybrid's KLT points are carried to where `predicted` puts them and keep
    /// their history.
    pub fn track_from(&mut self, image: &GrayImage, predicted: &Pose) -> Result<TrackedFrame, VispError> {
        if let Some(reason) = &self.lost {
            return Ok(lost(format!("lost earlier: {reason}"), None, 0));
        }
        let tracked = self.tracker.track_from(image, predicted);
        self.judge(image, tracked, "tracker failed from the predicted pose")
    }

    /// [`Self::track`] with the depth image beside the grey one (an RGB-D camera; the tracker
    /// was given depth features, [`EdgeTracker::use_depth`]).
    pub fn track_depth(&mut self, image: &GrayImage, depth: &DepthImage) -> Result<TrackedFrame, VispError> {
        if let Some(reason) = &self.lost {
            return Ok(lost(format!("lost earlier: {reason}"), None, 0));
        }
        let tracked = self.tracker.track_depth(image, depth);
        self.judge(image, tracked, "tracker failed")
    }

    /// [`Self::track_from`] with the depth image beside the grey one.
    pub fn track_depth_from(
        &mut self,
        image: &GrayImage,
        depth: &DepthImage,
        predicted: &Pose,
    ) -> Result<TrackedFrame, VispError> {
        if let Some(reason) = &self.lost {
            return Ok(lost(format!("lost earlier: {reason}"), None, 0));
        }
        let tracked = self.tracker.track_depth_from(image, depth, predicted);
        self.judge(image, tracked, "tracker failed from the predicted pose")
    }

    /// The frame as the health rules see it, once ViSP has tracked it (`tracked`).
    fn judge(
        &mut self,
        image: &GrayImage,
        tracked: Result<(), VispError>,
        failure: &str,
    ) -> Result<TrackedFrame, VispError> {
        self.refreshed = false;
        match tracked {
            Ok(()) => {}
            Err(e) if e.kind == ErrorKind::Tracking || e.kind == ErrorKind::Matrix => {
                let reason = format!("{failure}: {}", e.message.trim());
                self.lost = Some(reason.clone());
                return Ok(lost(reason, None, 0));
            }
            Err(e) => return Err(e),
        }
        // ViSP's measure; where rounding makes it NaN, the same measure with its cosines clamped
        // (ours: ViSP 3.5 reads the frame as lost).
        let error = match self.tracker.projection_error()? {
            nan if nan.is_nan() => self.tracker.projection_error_clamped(image)?,
            error => error,
        };
        let features = self.tracker.edge_features()?;
        let pose = self.tracker.pose()?;
        let reason = if !error.is_finite() || error > self.health.max_projection_error_deg {
            Some(format!("projection error {error:.1}° above {}°", self.health.max_projection_error_deg))
        } else if features < self.health.min_edge_features {
            Some(format!("{features} moving edges, fewer than {}", self.health.min_edge_features))
        } else if !pose.translation.vector.iter().all(|v| v.is_finite()) || pose.translation.vector.z <= 0.0 {
            Some("pose is not in front of the camera".to_owned())
        } else {
            self.field_of_view.as_ref().and_then(|fov| self.health.out_of_view(fov.outside(&pose), fov.nodes.len()))
        };
        if let Some(reason) = reason {
            self.lost = Some(reason.clone());
            return Ok(lost(reason, Some(error), features));
        }
        self.frames += 1;
        if self.health.refresh_every > 0 && self.frames.is_multiple_of(self.health.refresh_every) {
            self.tracker.init_from_pose(image, &pose)?;
            self.refreshed = true;
        }
        Ok(TrackedFrame {
            c_m_o: Some(pose),
            projection_error_deg: Some(error),
            edge_features: features,
            klt_points: self.tracker.klt_points()?,
            status: FrameStatus::Ok,
        })
    }
}

fn lost(reason: String, projection_error_deg: Option<f64>, edge_features: u32) -> TrackedFrame {
    TrackedFrame { c_m_o: None, projection_error_deg, edge_features, klt_points: 0, status: FrameStatus::Lost(reason) }
}
