//! The landmark in the eye-to-hand image (§V-C): its AprilTag identifies it and gives a first
//! pose, from which the 30 dots are found (ViSP's `vpDot2`) and then tracked frame to frame; the
//! pose `c2Mo2` comes from the dots through `vpPose`. A frame whose dots are missing, too close to
//! the border or inconsistent with the pose is marked lost, and the next frame starts again from
//! the tag.

use crate::camera::Intrinsics;
use crate::geometry::Pose;
use crate::image::GrayImage;
use crate::visp::{pose_from_points, AprilTagError, DetectorSettings, Dot2, TagDetector, VispError};
use crate::world::landmark::LandmarkLayout;
use crate::world::scenario::CameraModel;
use nalgebra::{Point3, Vector2, Vector3};

/// What perception knows of the landmark: its geometry in its own frame o2.
#[derive(Debug, Clone, PartialEq)]
pub struct LandmarkModel {
    pub dots: Vec<Vector3<f64>>,
    pub dot_radius: f64,
    pub tag_id: u32,
    /// Tag corners in libapriltag's detection order.
    pub tag_corners: [Vector3<f64>; 4],
}

impl LandmarkModel {
    pub fn from_layout(layout: &LandmarkLayout) -> Self {
        LandmarkModel {
            dots: layout.dots(),
            dot_radius: layout.dot_radius,
            tag_id: layout.tag_id,
            tag_corners: layout.tag_corners(),
        }
    }
}

/// When a landmark measurement is trusted.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LandmarkQuality {
    /// Largest RMS distance between the dots found and the dots reprojected at the pose, pixels.
    pub max_rms_px: f64,
    /// A dot whose rim comes closer than this to the image border is not trusted, pixels.
    pub border_margin_px: f64,
    /// Largest distance between a dot found at initialization and its tag-based prediction,
    /// as a share of the dot's radius in the image.
    pub max_init_offset: f64,
    /// How ellipse-like a dot must be for `vpDot2`, in [0, 1]. A dot of a few tens of pixels
    /// fails ViSP's default 0.65 on its pixel staircase now and then, and `vpDot2` then takes
    /// another blob of its search window that passes: a neighbour.
    pub dot_shape_precision: f64,
}

impl Default for LandmarkQuality {
    fn default() -> Self {
        LandmarkQuality { max_rms_px: 0.5, border_margin_px: 2.0, max_init_offset: 0.5, dot_shape_precision: 0.5 }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum LandmarkError {
    #[error(transparent)]
    Tag(#[from] AprilTagError),
    #[error(transparent)]
    Visp(#[from] VispError),
    #[error("landmark: image is {actual:?} but the camera is {expected:?}")]
    ImageSize { expected: (u32, u32), actual: (u32, u32) },
}

#[derive(Debug, Clone, PartialEq)]
pub enum LandmarkStatus {
    Ok,
    /// Not trusted, with the reason; no pose is reported.
    Lost(String),
}

/// One frame's landmark measurement.
#[derive(Debug, Clone, PartialEq)]
pub struct LandmarkFrame {
    /// `c2Mo2`, only when the frame is `Ok`.
    pub c2_m_o2: Option<Pose>,
    /// Dot centres in pixels, in model order (`None`: not found); all present when `Ok`.
    pub dots: Vec<Option<Vector2<f64>>>,
    /// True when this frame (re)started from the tag.
    pub from_tag: bool,
    pub rms_px: Option<f64>,
    pub status: LandmarkStatus,
}

impl LandmarkFrame {
    pub fn is_ok(&self) -> bool {
        self.status == LandmarkStatus::Ok
    }

    fn lost(dots: Vec<Option<Vector2<f64>>>, from_tag: bool, reason: String) -> Self {
        LandmarkFrame { c2_m_o2: None, dots, from_tag, rms_px: None, status: LandmarkStatus::Lost(reason) }
    }
}

/// Dots found so far (model order) and why the frame is not trusted.
type Failure = (Vec<Option<Vector2<f64>>>, String);
/// Dots started at initialization with their first centres.
type Started = (Vec<Dot2>, Vec<Vector2<f64>>);

/// Localizes the landmark frame after frame.
pub struct LandmarkTracker {
    model: LandmarkModel,
    camera: CameraModel,
    quality: LandmarkQuality,
    detector: TagDetector,
    /// The tracked dots with the pose of the last good frame; `None` until (re)initialized.
    tracked: Option<(Vec<Dot2>, Pose)>,
}

impl LandmarkTracker {
    pub fn new(model: LandmarkModel, camera: CameraModel, quality: LandmarkQuality) -> Result<Self, LandmarkError> {
        let detector = TagDetector::new(&DetectorSettings::default())?;
        Ok(LandmarkTracker { model, camera, quality, detector, tracked: None })
    }

    pub fn model(&self) -> &LandmarkModel {
        &self.model
    }

    /// Processes one eye-to-hand image.
    pub fn process(&mut self, image: &GrayImage) -> Result<LandmarkFrame, LandmarkError> {
        let expected = (self.camera.width, self.camera.height);
        if (image.width(), image.height()) != expected {
            return Err(LandmarkError::ImageSize { expected, actual: (image.width(), image.height()) });
        }
        let (from_tag, found) = match self.tracked.take() {
            Some((mut dots, pose)) => (false, self.track(image, &mut dots, &pose).map(|found| (dots, found))),
            None => (true, self.initialize(image)?),
        };
        let (dots, found) = match found {
            Ok(ok) => ok,
            Err((found, reason)) => return Ok(LandmarkFrame::lost(found, from_tag, reason)),
        };
        match self.localize(&found)? {
            Ok((pose, rms)) => {
                self.tracked = Some((dots, pose));
                Ok(LandmarkFrame {
                    c2_m_o2: Some(pose),
                    dots: found.into_iter().map(Some).collect(),
                    from_tag,
                    rms_px: Some(rms),
                    status: LandmarkStatus::Ok,
                })
            }
            Err(reason) => Ok(LandmarkFrame::lost(found.into_iter().map(Some).collect(), from_tag, reason)),
        }
    }

    /// Tag detection, pose from its corners, dots started at their predicted pixels.
    fn initialize(&mut self, image: &GrayImage) -> Result<Result<Started, Failure>, LandmarkError> {
        let none = vec![None; self.model.dots.len()];
        let detections = self.detector.detect(image)?;
        let Some(tag) = detections.iter().find(|d| d.id == self.model.tag_id) else {
            return Ok(Err((none, format!("tag {} not found", self.model.tag_id))));
        };
        let intrinsics = self.camera.intrinsics;
        let normalized: Vec<Vector2<f64>> = tag.corners.iter().map(|c| intrinsics.to_normalized(c)).collect();
        let prediction = match pose_from_points(&self.model.tag_corners, &normalized) {
            Ok(estimate) => estimate.c_m_o,
            Err(e) => return Ok(Err((none, format!("no pose from the tag corners: {}", e.message.trim())))),
        };
        let mut dots = Vec::with_capacity(self.model.dots.len());
        let mut found = Vec::with_capacity(self.model.dots.len());
        for (i, point) in self.model.dots.iter().enumerate() {
            let Some((pixel, radius)) = self.predict(&prediction, point) else {
                return Ok(Err((none, format!("dot {i} is predicted behind the camera"))));
            };
            if !self.clear_of_border(&pixel, radius) {
                return Ok(Err((none, format!("dot {i} is predicted at the image border"))));
            }
            let mut dot = Dot2::new()?;
            dot.set_ellipsoid_shape_precision(self.quality.dot_shape_precision)?;
            if let Err(e) = dot.init(image, pixel.x, pixel.y) {
                return Ok(Err((none, format!("dot {i} not found: {}", e.message.trim()))));
            }
            let (u, v) = dot.cog()?;
            let cog = Vector2::new(u, v);
            if (cog - pixel).norm() > self.quality.max_init_offset * radius {
                return Ok(Err((none, format!("dot {i} found {:.1} px from its prediction", (cog - pixel).norm()))));
            }
            dots.push(dot);
            found.push(cog);
        }
        Ok(Ok((dots, found)))
    }

    /// Tracks the dots; fails when one is lost or comes too close to the border.
    fn track(&self, image: &GrayImage, dots: &mut [Dot2], last: &Pose) -> Result<Vec<Vector2<f64>>, Failure> {
        let mut found: Vec<Option<Vector2<f64>>> = vec![None; dots.len()];
        let mut failure = None;
        for (i, dot) in dots.iter_mut().enumerate() {
            let cog = dot.track(image).and_then(|_| dot.cog());
            match cog {
                Ok((u, v)) => {
                    let cog = Vector2::new(u, v);
                    let radius = self.predict(last, &self.model.dots[i]).map_or(0.0, |(_, r)| r);
                    if !self.clear_of_border(&cog, radius) && failure.is_none() {
                        failure = Some(format!("dot {i} at the image border"));
                    }
                    found[i] = Some(cog);
                }
                Err(e) => {
                    if failure.is_none() {
                        failure = Some(format!("dot {i} lost: {}", e.message.trim()));
                    }
                }
            }
        }
        if failure.is_none() {
            failure = self.separate(image, dots, &mut found, last);
        }
        match failure {
            Some(reason) => Err((found, reason)),
            None => Ok(found.into_iter().flatten().collect()),
        }
    }

    /// On a plate seen at a grazing angle a dot can slide onto a neighbour between two frames.
    /// A dot found farther from its prediction at the last pose than 0.3 of the distance to its
    /// nearest neighbour's prediction restarts at that prediction; if it lands on the neighbour
    /// again the frame is not trusted.
    fn separate(
        &self,
        image: &GrayImage,
        dots: &mut [Dot2],
        found: &mut [Option<Vector2<f64>>],
        last: &Pose,
    ) -> Option<String> {
        let predicted: Vec<Option<Vector2<f64>>> =
            self.model.dots.iter().map(|p| self.predict(last, p).map(|(pixel, _)| pixel)).collect();
        for k in 0..dots.len() {
            let (Some(cog), Some(prediction)) = (found[k], predicted[k]) else { continue };
            let spacing = predicted
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != k)
                .filter_map(|(_, p)| p.map(|p| (p - prediction).norm()))
                .fold(f64::INFINITY, f64::min);
            if (cog - prediction).norm() <= 0.3 * spacing {
                continue;
            }
            match dots[k].init(image, prediction.x, prediction.y).and_then(|_| dots[k].cog()) {
                Ok((u, v)) => {
                    let cog = Vector2::new(u, v);
                    found[k] = Some(cog);
                    if (cog - prediction).norm() > 0.3 * spacing {
                        return Some(format!("dot {k} slid onto a neighbour at ({u:.1}, {v:.1}) and stays there"));
                    }
                }
                Err(e) => return Some(format!("dot {k} slid off and was not found again: {}", e.message.trim())),
            }
        }
        None
    }

    /// Pose from all dots and its RMS reprojection error; `Err` with the reason when untrusted.
    fn localize(&self, found: &[Vector2<f64>]) -> Result<Result<(Pose, f64), String>, LandmarkError> {
        let intrinsics = self.camera.intrinsics;
        let normalized: Vec<Vector2<f64>> = found.iter().map(|p| intrinsics.to_normalized(p)).collect();
        let estimate = match pose_from_points(&self.model.dots, &normalized) {
            Ok(estimate) => estimate,
            Err(e) => return Ok(Err(format!("no pose from the dots: {}", e.message.trim()))),
        };
        let pose = estimate.c_m_o;
        let mut sum = 0.0;
        for (point, pixel) in self.model.dots.iter().zip(found) {
            let Some(projected) = intrinsics.project(&pose.transform_point(&Point3::from(*point)).coords) else {
                return Ok(Err("pose puts a dot behind the camera".to_owned()));
            };
            sum += (projected - pixel).norm_squared();
        }
        let rms = (sum / found.len() as f64).sqrt();
        if !rms.is_finite() || rms > self.quality.max_rms_px {
            return Ok(Err(format!("dots {rms:.2} px RMS from the pose, above {} px", self.quality.max_rms_px)));
        }
        Ok(Ok((pose, rms)))
    }

    /// Pixel of a model dot at pose `c2_m_o2` and its radius in the image.
    fn predict(&self, c2_m_o2: &Pose, point: &Vector3<f64>) -> Option<(Vector2<f64>, f64)> {
        let p = c2_m_o2.transform_point(&Point3::from(*point)).coords;
        let pixel = self.camera.intrinsics.project(&p)?;
        Some((pixel, radius_in_image(&self.camera.intrinsics, self.model.dot_radius, p.z)))
    }

    fn clear_of_border(&self, pixel: &Vector2<f64>, radius: f64) -> bool {
        let margin = radius + self.quality.border_margin_px;
        pixel.x >= margin
            && pixel.y >= margin
            && pixel.x <= self.camera.width as f64 - 1.0 - margin
            && pixel.y <= self.camera.height as f64 - 1.0 - margin
    }
}

fn radius_in_image(intrinsics: &Intrinsics, radius: f64, depth: f64) -> f64 {
    intrinsics.px.max(intrinsics.py) * radius / depth
}
