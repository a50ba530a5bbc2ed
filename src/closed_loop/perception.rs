//! The perception of a closed-loop run: ideal (analytic), from rendered images through ViSP's
//! edge tracker (eye-in-hand) and the landmark tracker (eye-to-hand), or any measurement
//! function of the caller's ([`Measure`]).

use super::error::LoopError;
use crate::geometry::Pose;
use crate::perception::measurement::{ideal_measurement, Measurement};
use crate::perception::trust::{LandmarkQuality, TrackingHealth};
use crate::world::scenario::Scenario;
use crate::world::scene::Scene;
use nalgebra::Vector6;
#[cfg(feature = "visp")]
use {
    crate::geometry::{exponential_map, pose_from_vector, pose_to_vector},
    crate::image::GrayImage,
    crate::perception::landmark::{LandmarkModel, LandmarkTracker},
    crate::perception::measurement::{LandmarkMeasurement, Lost, Sensor},
    crate::perception::model_tracking::{FieldOfView, FrameStatus, ObjectTracker},
    crate::perception::object_fusion::ObjectFusion,
    crate::perception::rgbd::RgbdSettings,
    crate::render::depth::{DepthImage, DepthRenderer},
    crate::render::scene::SceneRenderer,
    crate::visp::{EdgeTracker, KltSettings, MovingEdgeSettings, NativeReplay, ReplayCall, VispError},
    nalgebra::{Point3, Vector2, Vector3},
};

/// How feature values are obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[cfg_attr(feature = "visp", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum PerceptionMode {
    /// Rendered images, ViSP's edge tracker and the landmark localizer.
    Images,
    /// The analytic values from the true world state (control isolated from perception).
    Ideal,
}

/// When each sensor's measurement is trusted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PerceptionSettings {
    pub health: TrackingHealth,
    pub landmark: LandmarkQuality,
    /// With images, ViSP's edge + KLT hybrid instead of the edge tracker alone (KLT needs a
    /// textured object: `render.object_texture`).
    #[cfg(feature = "visp")]
    pub hybrid: Option<HybridSettings>,
    /// With images, the object's pose fused over frames with the camera's odometry
    /// ([`crate::perception::object_fusion::ObjectFusion`]); this project's addition, not the
    /// paper's. Off by default.
    pub object_fusion: bool,
    /// With images, an RGB-D eye-in-hand camera: its depth image beside the grey one, and
    /// ViSP's depth features beside the edges; this project's addition, not the paper's.
    #[cfg(feature = "visp")]
    pub depth: Option<RgbdSettings>,
}

/// The edge + KLT hybrid: this project's choice for textured objects, not the paper's.
#[cfg(feature = "visp")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HybridSettings {
    /// Under the tracker file's `<klt>` values.
    pub klt: KltSettings,
    /// Faces are tracked up to these angles from their normal (appear, disappear; degrees),
    /// over the tracker file's: KLT points inside a face seen at a grazing angle hold the depth
    /// that its two close edges alone mislead.
    pub face_angles_deg: (f64, f64),
}

#[cfg(feature = "visp")]
impl Default for HybridSettings {
    /// ViSP's tutorial KLT settings, faces to 85° / 88°.
    fn default() -> Self {
        HybridSettings { klt: KltSettings::default(), face_angles_deg: (85.0, 88.0) }
    }
}

/// A measurement function of the caller's: the camera is truly at `f_m_c`; `landmark` says
/// whether the law needs the eye-to-hand landmark.
pub trait Measure {
    fn measure(&mut self, scene: &Scene, f_m_c: &Pose, landmark: bool) -> Result<Measurement, LoopError>;
}

/// What the image path keeps between iterations.
#[cfg(feature = "visp")]
pub struct ImagePerception {
    renderer: SceneRenderer,
    /// Started on the first image, at the true initial pose (the paper initializes its tracker
    /// on a known pose too).
    object: Option<ObjectTracker>,
    setup: Option<EdgeTracker>,
    health: TrackingHealth,
    /// This project's addition (opt-in, [`Perception::predicting_from_command`]): start each
    /// frame's edge search from the last tracked pose moved by the commanded camera twist.
    predict_from_command: bool,
    /// The last tracked cMo, then the pose predicted from it for the next frame.
    predicted: Option<Pose>,
    /// With [`PerceptionSettings::object_fusion`]: `fMo` fused over the frames; each frame's
    /// tracker then starts from it, and the law reads it.
    fusion: Option<ObjectFusion>,
    /// With [`PerceptionSettings::depth`]: the eye-in-hand depth image, and the last one's buffer.
    depth: Option<DepthRenderer>,
    last_depth: Option<DepthImage>,
    landmark: LandmarkTracker,
    dots: Vec<Point3<f64>>,
    /// The images of the last iteration (eye-in-hand, eye-to-hand), for annotated frames.
    pub last: Option<(GrayImage, GrayImage)>,
    pub timings: PerceptionTimings,
    /// The eye-in-hand frames and the tracker's calls on them, when kept
    /// ([`Perception::recording_tracker`]).
    record: Option<TrackerRecord>,
}

/// The first eye-in-hand frames of a run with the calls its edge tracker made on them and their
/// time, to replay them in a native ViSP program ([`Perception::native_replay`]).
#[cfg(feature = "visp")]
#[derive(Debug, Default)]
pub struct TrackerRecord {
    /// Frames kept at most.
    pub limit: usize,
    pub frames: Vec<RecordedFrame>,
}

/// One frame of a [`TrackerRecord`].
#[cfg(feature = "visp")]
#[derive(Debug)]
pub struct RecordedFrame {
    pub image: GrayImage,
    pub call: ReplayCall,
    /// The tracker's part of the frame in the loop (as [`PerceptionTimings::object`]), seconds.
    pub seconds: f64,
}

/// Where the image path spends its time (seconds, summed over the iterations).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct PerceptionTimings {
    pub frames: usize,
    /// Rendering both views.
    pub render: f64,
    /// The edge tracker on the eye-in-hand image.
    pub object: f64,
    /// The landmark tracker on the eye-to-hand image (frames where the case uses it).
    pub landmark: f64,
    pub landmark_frames: usize,
}

/// Where measurements come from.
pub enum Perception {
    Ideal(TrackingHealth),
    #[cfg(feature = "visp")]
    Images(Box<ImagePerception>),
    Custom(Box<dyn Measure>),
}

#[cfg(feature = "visp")]
fn no_fused_pose() -> Lost {
    Lost { sensor: Sensor::EyeInHand, reason: "no fused pose".to_owned() }
}

#[cfg(feature = "visp")]
fn setup(e: impl std::fmt::Display) -> LoopError {
    LoopError::setup(e)
}

/// The eye-in-hand tracker the image path uses, not started: the ViSP XML next to the model
/// (`model.xml`) when there is one, the scene's intrinsics, the hybrid's faces and KLT when
/// asked, the covariance when the object's pose is fused.
#[cfg(feature = "visp")]
pub fn eye_in_hand_tracker(
    scenario: &Scenario,
    scene: &Scene,
    settings: &PerceptionSettings,
) -> Result<EdgeTracker, LoopError> {
    let mut tracker = EdgeTracker::new()?;
    let config = scenario.tracker_config().map_err(setup)?;
    if let Some(config) = &config {
        config.apply(&mut tracker)?;
    }
    tracker.set_camera(&scene.eye_in_hand.intrinsics)?;
    if let Some(hybrid) = &settings.hybrid {
        let (appear, disappear) = hybrid.face_angles_deg;
        tracker.set_face_angles(Some(appear.to_radians()), Some(disappear.to_radians()))?;
        tracker.use_klt(&config.map_or(hybrid.klt, |c| c.klt.over(&hybrid.klt)))?;
    }
    if let Some(depth) = &settings.depth {
        if settings.hybrid.is_some() {
            return Err(setup("depth features and the edge + KLT hybrid are not combined: choose one"));
        }
        if let Some((appear, disappear)) = depth.face_angles_deg {
            tracker.set_face_angles(Some(appear.to_radians()), Some(disappear.to_radians()))?;
        }
        if let Some(sampling) = depth.edge_sampling {
            let moving_edge = tracker.moving_edge()?;
            tracker.set_moving_edge(&MovingEdgeSettings {
                sample_step: sampling.sample_step_px,
                range: sampling.range_px,
                ..moving_edge
            })?;
        }
        tracker.use_depth(&depth.features)?;
    }
    if settings.object_fusion {
        tracker.compute_covariance()?;
    }
    tracker.load_model(&scenario.object.model)?;
    Ok(tracker)
}

impl Perception {
    /// The perception of a run in `mode`. With images (the `visp` feature), the edge tracker
    /// starts at the true pose of the first frame.
    pub fn new(
        mode: PerceptionMode,
        scenario: &Scenario,
        scene: &Scene,
        settings: &PerceptionSettings,
    ) -> Result<Self, LoopError> {
        if mode == PerceptionMode::Ideal {
            return Ok(Perception::Ideal(settings.health));
        }
        Self::images(scenario, scene, settings)
    }

    /// With images, each frame's edge tracker starts from the pose predicted by the commanded
    /// camera twist ([`Self::moved`]), as a tracker on a robot that reads its own velocity
    /// does; this project's addition, not the paper's. No effect on the other perceptions.
    #[cfg_attr(not(feature = "visp"), allow(unused_mut))]
    pub fn predicting_from_command(mut self) -> Self {
        #[cfg(feature = "visp")]
        if let Perception::Images(p) = &mut self {
            p.predict_from_command = true;
        }
        self
    }

    /// A measurement function of the caller's.
    pub fn custom(measure: impl Measure + 'static) -> Self {
        Perception::Custom(Box::new(measure))
    }

    /// The mode, `None` for a caller's function.
    pub fn mode(&self) -> Option<PerceptionMode> {
        match self {
            Perception::Ideal(_) => Some(PerceptionMode::Ideal),
            #[cfg(feature = "visp")]
            Perception::Images(_) => Some(PerceptionMode::Images),
            Perception::Custom(_) => None,
        }
    }

    /// Time spent in the image path, when there is one.
    pub fn timings(&self) -> Option<PerceptionTimings> {
        match self {
            #[cfg(feature = "visp")]
            Perception::Images(p) => Some(p.timings),
            Perception::Ideal(_) | Perception::Custom(_) => None,
        }
    }

    /// The camera moved by `camera_twist` (its own frame) over `period` seconds: with
    /// prediction, the next frame starts from c'Mo = exp(v dt)⁻¹ cMo, the last tracked pose
    /// carried by that motion (ViSP's `vpExponentialMap::direct`).
    pub fn moved(&mut self, camera_twist: &Vector6<f64>, period: f64) {
        #[cfg(feature = "visp")]
        if let Perception::Images(p) = self {
            if p.predict_from_command {
                p.predicted = p.predicted.map(|c_m_o| exponential_map(camera_twist, period).inverse() * c_m_o);
            }
        }
        #[cfg(not(feature = "visp"))]
        let _ = (camera_twist, period);
    }

    /// The measurement with the eye-in-hand camera at `f_m_c` (true pose: what is rendered, or
    /// what the analytic values are computed from). The landmark is localized only when the case
    /// uses it (`landmark`); otherwise it is reported lost with that reason.
    pub fn perceive(&mut self, scene: &Scene, f_m_c: &Pose, landmark: bool) -> Result<Measurement, LoopError> {
        match self {
            Perception::Ideal(health) => Ok(ideal_measurement(scene, f_m_c, health, landmark)),
            Perception::Custom(measure) => measure.measure(scene, f_m_c, landmark),
            #[cfg(feature = "visp")]
            Perception::Images(p) => p.perceive(scene, f_m_c, landmark),
        }
    }

    #[cfg(not(feature = "visp"))]
    fn images(_: &Scenario, _: &Scene, _: &PerceptionSettings) -> Result<Self, LoopError> {
        Err(LoopError::setup("perception from images needs the `visp` feature (ViSP's trackers and the renderer)"))
    }
}

#[cfg(feature = "visp")]
impl Perception {
    /// The image path: the renderer, the edge tracker ([`eye_in_hand_tracker`]), started at the
    /// true pose of the first frame, and the landmark tracker.
    fn images(scenario: &Scenario, scene: &Scene, settings: &PerceptionSettings) -> Result<Self, LoopError> {
        let renderer = SceneRenderer::new(scene, scenario.render).map_err(setup)?;
        let tracker = eye_in_hand_tracker(scenario, scene, settings)?;
        let model = LandmarkModel::from_layout(&scene.landmark);
        let landmark = LandmarkTracker::new(model, scene.eye_to_hand, settings.landmark).map_err(setup)?;
        Ok(Perception::Images(Box::new(ImagePerception {
            renderer,
            object: None,
            setup: Some(tracker),
            health: settings.health,
            predict_from_command: false,
            predicted: None,
            fusion: settings.object_fusion.then(ObjectFusion::new),
            depth: settings.depth.map(|d| DepthRenderer::new(scene, d.noise)).transpose().map_err(setup)?,
            last_depth: None,
            landmark,
            dots: scene.landmark.dots().iter().map(|d| Point3::from(*d)).collect(),
            last: None,
            timings: PerceptionTimings::default(),
            record: None,
        })))
    }

    /// With images, keeps the first `limit` eye-in-hand frames, the edge tracker's calls on them
    /// and their time ([`TrackerRecord`]); no effect on the other perceptions.
    pub fn recording_tracker(mut self, limit: usize) -> Self {
        if let Perception::Images(p) = &mut self {
            p.record = Some(TrackerRecord { limit, frames: Vec::new() });
        }
        self
    }

    /// The frames kept by [`Self::recording_tracker`].
    pub fn tracker_record(&self) -> Option<&TrackerRecord> {
        match self {
            Perception::Images(p) => p.record.as_ref(),
            Perception::Ideal(_) | Perception::Custom(_) => None,
        }
    }

    /// The frames kept by [`Self::recording_tracker`] replayed by a native ViSP program with the
    /// same tracker settings ([`EdgeTracker::native_replay`]): with the calls the loop made, or,
    /// `plain`, started at the first frame's pose and tracking every frame as ViSP's own loop
    /// does. `None` without a record or a started tracker.
    pub fn native_replay(&self, plain: bool) -> Option<Result<NativeReplay, VispError>> {
        let Perception::Images(p) = self else { return None };
        let (record, object) = (p.record.as_ref()?, p.object.as_ref()?);
        let images: Vec<&GrayImage> = record.frames.iter().map(|f| &f.image).collect();
        let calls: Vec<ReplayCall> = if plain {
            let start = record.frames.first().and_then(|f| f.call.start);
            (0..record.frames.len())
                .map(|k| ReplayCall { start: if k == 0 { start } else { None }, track: true, ..ReplayCall::default() })
                .collect()
        } else {
            record.frames.iter().map(|f| f.call).collect()
        };
        Some(object.tracker().native_replay(&images, &calls))
    }

    /// The images of the last iteration, when rendered.
    pub fn last_images(&self) -> Option<&(GrayImage, GrayImage)> {
        match self {
            Perception::Images(p) => p.last.as_ref(),
            Perception::Ideal(_) | Perception::Custom(_) => None,
        }
    }

    /// The tracked model's visible segments at `c_m_o`, for overlays (images only).
    pub fn model_segments(&self, c_m_o: &Pose) -> Option<Vec<[f64; 4]>> {
        match self {
            Perception::Images(p) => {
                let (image, _) = p.last.as_ref()?;
                p.object.as_ref()?.tracker().model_segments(image.width(), image.height(), c_m_o).ok()
            }
            Perception::Ideal(_) | Perception::Custom(_) => None,
        }
    }
}

#[cfg(feature = "visp")]
impl ImagePerception {
    /// Renders both views with the camera at `f_m_c`, tracks the object, and the landmark when
    /// the case uses it.
    fn perceive(&mut self, scene: &Scene, f_m_c: &Pose, landmark: bool) -> Result<Measurement, LoopError> {
        let p = self;
        let clock = std::time::Instant::now();
        // The last pair's buffers: its observers are done with it.
        let (eye_in_hand, eye_to_hand) = p.renderer.render_over(f_m_c, p.last.take()).map_err(setup)?;
        let depth = p.depth.as_mut().map(|d| d.render(f_m_c, p.last_depth.take()));
        p.timings.render += clock.elapsed().as_secs_f64();
        p.timings.frames += 1;
        let clock = std::time::Instant::now();
        let mut call = ReplayCall::default();
        if let Some(tracker) = p.setup.take() {
            // The true cMo as ViSP's `.pos` carries it (t, θu): the streams' `eye_in_hand.pos`
            // holds these very bits, so that a replay starts, and then tracks, exactly as here.
            let start = pose_from_vector(&pose_to_vector(&scene.c_m_o(f_m_c)));
            call.start = Some(start);
            let field_of_view = FieldOfView {
                nodes: scene.object.nodes.iter().map(|n| Point3::from(*n)).collect(),
                camera: scene.eye_in_hand.intrinsics.into(),
                size: (scene.eye_in_hand.width, scene.eye_in_hand.height),
            };
            p.object =
                Some(ObjectTracker::start(tracker, &eye_in_hand, &start, p.health)?.with_field_of_view(field_of_view));
        }
        let object = p.object.as_mut().ok_or_else(|| setup("object tracker not started"))?;
        // With fusion, the odometry's camera pose and the fused object predict the frame.
        let predicted = match &p.fusion {
            Some(fusion) => fusion.c_m_o(f_m_c),
            None => p.predicted.take(),
        };
        call.track = !object.is_lost();
        call.restart = predicted.filter(|_| call.track);
        let tracked = match (predicted, &depth) {
            (Some(predicted), None) => object.track_from(&eye_in_hand, &predicted)?,
            (None, None) => object.track(&eye_in_hand)?,
            (Some(predicted), Some(depth)) => object.track_depth_from(&eye_in_hand, depth, &predicted)?,
            (None, Some(depth)) => object.track_depth(&eye_in_hand, depth)?,
        };
        p.last_depth = depth;
        if p.predict_from_command {
            p.predicted = tracked.c_m_o;
        }
        let seconds = clock.elapsed().as_secs_f64();
        p.timings.object += seconds;
        if let Some(record) = p.record.as_mut().filter(|r| r.frames.len() < r.limit) {
            call.refresh = call.track && object.refreshed();
            record.frames.push(RecordedFrame { image: eye_in_hand.clone(), call, seconds });
        }
        let c_m_o = match (tracked.status, tracked.c_m_o) {
            (FrameStatus::Ok, Some(pose)) => match &mut p.fusion {
                None => Ok(pose),
                Some(fusion) => {
                    let covariance = object.tracker().pose_covariance()?;
                    match fusion.fuse(f_m_c, &pose, &covariance) {
                        Ok(_) => fusion.c_m_o(f_m_c).ok_or_else(no_fused_pose),
                        Err(e) => Err(Lost { sensor: Sensor::EyeInHand, reason: format!("not fused: {e}") }),
                    }
                }
            },
            (FrameStatus::Lost(reason), _) => Err(Lost { sensor: Sensor::EyeInHand, reason }),
            (FrameStatus::Ok, None) => Err(Lost { sensor: Sensor::EyeInHand, reason: "no pose".to_owned() }),
        };
        if !landmark {
            p.last = Some((eye_in_hand, eye_to_hand));
            let unused =
                Lost { sensor: Sensor::EyeToHand, reason: "not localized: the case does not use it".to_owned() };
            return Ok(Measurement { c_m_o, landmark: Err(unused) });
        }
        let clock = std::time::Instant::now();
        let frame = p.landmark.process(&eye_to_hand).map_err(setup)?;
        p.timings.landmark += clock.elapsed().as_secs_f64();
        p.timings.landmark_frames += 1;
        let landmark = match (frame.c2_m_o2, frame.is_ok()) {
            (Some(c2_m_o2), true) => {
                let camera = &scene.eye_to_hand.intrinsics;
                let dot_pixels: Vec<Vector2<f64>> = frame.dots.iter().flatten().copied().collect();
                // s_ext: measured (x, y), depth from the localized pose.
                let dots = dot_pixels
                    .iter()
                    .zip(&p.dots)
                    .map(|(px, model)| {
                        let n = camera.to_normalized(px);
                        Vector3::new(n.x, n.y, (c2_m_o2 * model).z)
                    })
                    .collect();
                Ok(LandmarkMeasurement { c2_m_o2, dots, dot_pixels })
            }
            _ => {
                let reason = match frame.status {
                    crate::perception::landmark::LandmarkStatus::Lost(reason) => reason,
                    crate::perception::landmark::LandmarkStatus::Ok => "no pose".to_owned(),
                };
                Err(Lost { sensor: Sensor::EyeToHand, reason })
            }
        };
        p.last = Some((eye_in_hand, eye_to_hand));
        Ok(Measurement { c_m_o, landmark })
    }
}
