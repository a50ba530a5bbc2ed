//! The landmark in the eye-to-hand image (§V-C): its AprilTag identifies it and gives a first
//! pose, from which the 30 dots are found (ViSP's `vpDot2`) and then tracked frame to frame; the
//! pose `c2Mo2` comes from the dots through `vpPose`. A frame whose dots are missing, too close to
//! the border or inconsistent with the pose is marked lost, with what was not found, and the
//! next frame starts again from the tag. A target without dots (a tag alone) is localized from
//! the tag's corners in every frame.

use crate::camera::Intrinsics;
use crate::geometry::Pose;
use crate::image::GrayImage;
use crate::perception::landmark_target::LandmarkTarget;
use crate::visp::{
    pose_from_points, refine_pose, AprilTagError, AprilTagFamily, DetectorSettings, Dot2, TagDetector, VispError,
};
use crate::world::landmark::LandmarkLayout;
use crate::world::scenario::CameraModel;
use nalgebra::{Point3, Vector2, Vector3};

/// What perception knows of the landmark: its geometry in its own frame o2.
#[derive(Debug, Clone, PartialEq)]
pub struct LandmarkModel {
    /// Dot centres; empty for a tag alone, whose pose then comes from its corners.
    pub dots: Vec<Vector3<f64>>,
    pub dot_radius: f64,
    pub tag_family: AprilTagFamily,
    pub tag_id: u32,
    /// Tag corners in libapriltag's detection order.
    pub tag_corners: [Vector3<f64>; 4],
}

impl LandmarkModel {
    pub fn from_layout(layout: &LandmarkLayout) -> Self {
        Self::from_target(&LandmarkTarget::from_layout(layout))
    }

    pub fn from_target(target: &LandmarkTarget) -> Self {
        let grid = target.dots.as_ref();
        LandmarkModel {
            dots: grid.map(|g| g.centres()).unwrap_or_default(),
            dot_radius: grid.map_or(0.0, |g| 0.5 * g.diameter),
            tag_family: target.tag.family,
            tag_id: target.tag.id,
            tag_corners: target.tag_corners(),
        }
    }
}

pub use super::trust::LandmarkQuality;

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
    /// The tag's corners in pixels (detection order) when it was detected in this frame.
    pub tag_corners: Option<[Vector2<f64>; 4]>,
    /// RMS distance between the points found (dots, or the tag's corners for a tag alone) and
    /// their reprojection at the pose, pixels.
    pub rms_px: Option<f64>,
    pub status: LandmarkStatus,
}

impl LandmarkFrame {
    pub fn is_ok(&self) -> bool {
        self.status == LandmarkStatus::Ok
    }

    /// Why the frame is lost (`None` when it is not).
    pub fn reason(&self) -> Option<&str> {
        match &self.status {
            LandmarkStatus::Ok => None,
            LandmarkStatus::Lost(reason) => Some(reason),
        }
    }
}

/// Dots found so far (model order) and why the frame is not trusted.
type Failure = (Vec<Option<Vector2<f64>>>, String);
/// Dots started at initialization with their first centres.
type Started = (Vec<Dot2>, Vec<Vector2<f64>>);

/// `n of N dots found`, the start of every reason given at the dots.
fn dots_found(found: &[Option<Vector2<f64>>]) -> String {
    format!("{} of {} dots found", found.iter().flatten().count(), found.len())
}

/// Localizes the landmark frame after frame.
pub struct LandmarkTracker {
    model: LandmarkModel,
    camera: CameraModel,
    quality: LandmarkQuality,
    /// Checked at construction; the detector is built at its first use (its decoding table
    /// takes tens of milliseconds, which a run that never localizes the landmark need not pay).
    settings: DetectorSettings,
    detector: Option<TagDetector>,
    /// The tracked dots with the pose of the last good frame; `None` until (re)initialized.
    tracked: Option<(Vec<Dot2>, Pose)>,
}

impl LandmarkTracker {
    pub fn new(model: LandmarkModel, camera: CameraModel, quality: LandmarkQuality) -> Result<Self, LandmarkError> {
        // With dots, the tag's corners only say where the dots start (each dot's centre is its
        // whole blob's, wherever in the blob it starts), so quads are looked for at half the
        // resolution, libapriltag's own default and four times fewer pixels; a tag alone gives
        // the pose from its corners, found at full resolution.
        let quad_decimate = if model.dots.is_empty() { 1.0 } else { 2.0 };
        let settings = DetectorSettings { family: model.tag_family, quad_decimate, ..DetectorSettings::default() };
        settings.check()?;
        Ok(LandmarkTracker { model, camera, quality, settings, detector: None, tracked: None })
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
        let lost = |dots, from_tag, tag_corners, reason| LandmarkFrame {
            c2_m_o2: None,
            dots,
            from_tag,
            tag_corners,
            rms_px: None,
            status: LandmarkStatus::Lost(reason),
        };
        // `last`: the pose of the frame before, that the dots are tracked from.
        let (from_tag, tag_corners, last, found) = match self.tracked.take() {
            Some((mut dots, pose)) => {
                (false, None, Some(pose), self.track(image, &mut dots, &pose).map(|found| (dots, found)))
            }
            None => {
                let none = vec![None; self.model.dots.len()];
                let (corners, prediction) = match self.detect_tag(image)? {
                    Ok(tag) => tag,
                    Err((corners, reason)) => return Ok(lost(none, true, corners, reason)),
                };
                if self.model.dots.is_empty() {
                    return Ok(self.tag_alone(corners, prediction));
                }
                (true, Some(corners), None, self.initialize(image, &prediction)?)
            }
        };
        let (dots, found) = match found {
            Ok(ok) => ok,
            Err((found, reason)) => return Ok(lost(found, from_tag, tag_corners, reason)),
        };
        let all = found.iter().copied().map(Some).collect::<Vec<_>>();
        match self.localize(&self.model.dots, &found, last.as_ref())? {
            Ok((pose, rms)) => {
                self.tracked = Some((dots, pose));
                Ok(LandmarkFrame {
                    c2_m_o2: Some(pose),
                    dots: all,
                    from_tag,
                    tag_corners,
                    rms_px: Some(rms),
                    status: LandmarkStatus::Ok,
                })
            }
            Err(reason) => Ok(lost(all.clone(), from_tag, tag_corners, format!("{}, but {reason}", dots_found(&all)))),
        }
    }

    /// The target's tag and the pose its corners give; `Err` with the corners (when the tag
    /// was found) and what was not found.
    #[allow(clippy::type_complexity)]
    fn detect_tag(
        &mut self,
        image: &GrayImage,
    ) -> Result<Result<([Vector2<f64>; 4], Pose), (Option<[Vector2<f64>; 4]>, String)>, LandmarkError> {
        let detector = match &mut self.detector {
            Some(detector) => detector,
            None => self.detector.insert(TagDetector::new(&self.settings)?),
        };
        let detections = detector.detect(image)?;
        let Some(tag) = detections.iter().find(|d| d.id == self.model.tag_id) else {
            let mut ids: Vec<u32> = detections.iter().map(|d| d.id).collect();
            ids.sort_unstable();
            ids.dedup();
            let found = match ids.is_empty() {
                true => "no tag of the family".to_owned(),
                false => format!("ids {}", ids.iter().map(u32::to_string).collect::<Vec<_>>().join(" ")),
            };
            let reason = format!("tag {} of {} not found (found: {found})", self.model.tag_id, self.model.tag_family);
            return Ok(Err((None, reason)));
        };
        let intrinsics = self.camera.intrinsics;
        let normalized: Vec<Vector2<f64>> = tag.corners.iter().map(|c| intrinsics.to_normalized(c)).collect();
        match pose_from_points(&self.model.tag_corners, &normalized) {
            Ok(estimate) => Ok(Ok((tag.corners, estimate.c_m_o))),
            Err(e) => Ok(Err((
                Some(tag.corners),
                format!("tag {} found, but no pose from its corners: {}", self.model.tag_id, e.message.trim()),
            ))),
        }
    }

    /// A target without dots: the pose from the tag's corners, trusted under the same RMS bound.
    fn tag_alone(&self, corners: [Vector2<f64>; 4], pose: Pose) -> LandmarkFrame {
        let mut frame = LandmarkFrame {
            c2_m_o2: None,
            dots: Vec::new(),
            from_tag: true,
            tag_corners: Some(corners),
            rms_px: None,
            status: LandmarkStatus::Ok,
        };
        match self.reprojection_rms(&pose, &self.model.tag_corners, &corners) {
            Ok(rms) => {
                frame.c2_m_o2 = Some(pose);
                frame.rms_px = Some(rms);
            }
            Err(reason) => {
                frame.status = LandmarkStatus::Lost(format!("tag {} found, but {reason}", self.model.tag_id))
            }
        }
        frame
    }

    /// The dots started at their pixels predicted from the tag's pose; every dot is tried, so
    /// that a failure says how many were found.
    fn initialize(&self, image: &GrayImage, prediction: &Pose) -> Result<Result<Started, Failure>, LandmarkError> {
        let count = self.model.dots.len();
        let mut dots = Vec::with_capacity(count);
        let mut found = vec![None; count];
        let mut first_failure = None;
        for (i, point) in self.model.dots.iter().enumerate() {
            let failure = match self.predict(prediction, point) {
                None => Some(format!("dot {i} is predicted behind the camera")),
                Some((pixel, radius)) if !self.clear_of_border(&pixel, radius) => {
                    Some(format!("dot {i} is predicted at the image border"))
                }
                Some((pixel, radius)) => {
                    let mut dot = Dot2::new()?;
                    dot.set_ellipsoid_shape_precision(self.quality.dot_shape_precision)?;
                    match dot.init(image, pixel.x, pixel.y).and_then(|_| dot.cog()) {
                        Err(e) => Some(format!("dot {i} not found: {}", e.message.trim())),
                        Ok((u, v)) => {
                            let cog = Vector2::new(u, v);
                            let offset = (cog - pixel).norm();
                            if offset > self.quality.max_init_offset * radius {
                                Some(format!("dot {i} found {offset:.1} px from its prediction"))
                            } else {
                                found[i] = Some(cog);
                                dots.push(dot);
                                None
                            }
                        }
                    }
                }
            };
            if first_failure.is_none() {
                first_failure = failure;
            }
        }
        Ok(match first_failure {
            Some(reason) => Err((found.clone(), format!("{} ({reason})", dots_found(&found)))),
            None => Ok((dots, found.into_iter().flatten().collect())),
        })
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
            Some(reason) => {
                let summary = dots_found(&found);
                Err((found, format!("{summary} ({reason})")))
            }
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
    /// Tracked from `last`, the pose of the frame before, it is refined from that pose alone
    /// (ViSP's virtual visual servoing, as its trackers do from frame to frame); when that fails
    /// or is untrusted, it is found anew from the linear methods.
    fn localize(
        &self,
        points: &[Vector3<f64>],
        found: &[Vector2<f64>],
        last: Option<&Pose>,
    ) -> Result<Result<(Pose, f64), String>, LandmarkError> {
        let intrinsics = self.camera.intrinsics;
        let normalized: Vec<Vector2<f64>> = found.iter().map(|p| intrinsics.to_normalized(p)).collect();
        if let Some(Ok(estimate)) = last.map(|last| refine_pose(points, &normalized, last)) {
            if let Ok(rms) = self.reprojection_rms(&estimate.c_m_o, points, found) {
                return Ok(Ok((estimate.c_m_o, rms)));
            }
        }
        let estimate = match pose_from_points(points, &normalized) {
            Ok(estimate) => estimate,
            Err(e) => return Ok(Err(format!("no pose from the dots: {}", e.message.trim()))),
        };
        let pose = estimate.c_m_o;
        Ok(self.reprojection_rms(&pose, points, found).map(|rms| (pose, rms)))
    }

    /// RMS distance, pixels, between `found` and `points` reprojected at `pose`; `Err` above
    /// the quality bound or when a point falls behind the camera.
    fn reprojection_rms(&self, pose: &Pose, points: &[Vector3<f64>], found: &[Vector2<f64>]) -> Result<f64, String> {
        let intrinsics = self.camera.intrinsics;
        let mut sum = 0.0;
        for (point, pixel) in points.iter().zip(found) {
            let Some(projected) = intrinsics.project(&pose.transform_point(&Point3::from(*point)).coords) else {
                return Err("the pose puts a point behind the camera".to_owned());
            };
            sum += (projected - pixel).norm_squared();
        }
        let rms = (sum / found.len().max(1) as f64).sqrt();
        if !rms.is_finite() || rms > self.quality.max_rms_px {
            return Err(format!("the points are {rms:.2} px RMS from the pose, above {} px", self.quality.max_rms_px));
        }
        Ok(rms)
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
