//! The campaign with rendered images: each servoing renders the eye-in-hand view of the
//! free-flying camera and measures cMo with ViSP's edge tracker, started at the run's first pose.

use crate::geometry::Pose;
use crate::perception::model_tracking::{FieldOfView, FrameStatus, ObjectTracker, TrackingHealth};
use crate::render::scene::SceneRenderer;
use crate::visp::EdgeTracker;
use crate::world::scenario::Scenario;
use crate::world::scene::Scene;
use nalgebra::Point3;

/// The image path of one servoing.
pub struct ImageMeasurement {
    renderer: SceneRenderer,
    tracker: ObjectTracker,
    f_m_o: Pose,
}

impl ImageMeasurement {
    /// Renders the first view at `c_m_o` and starts the tracker there. The tracker settings are
    /// the ViSP XML next to the model when there is one.
    pub fn start(scenario: &Scenario, scene: &Scene, c_m_o: &Pose) -> Result<Self, String> {
        let mut renderer = SceneRenderer::new(scene, scenario.render).map_err(|e| e.to_string())?;
        let mut tracker = EdgeTracker::new().map_err(|e| e.to_string())?;
        let settings = scenario.object.model.with_extension("xml");
        if settings.is_file() {
            tracker.load_config(&settings).map_err(|e| e.to_string())?;
        }
        tracker.set_camera(&scene.eye_in_hand.intrinsics).map_err(|e| e.to_string())?;
        tracker.load_model(&scenario.object.model).map_err(|e| e.to_string())?;
        let f_m_o = scene.f_m_o;
        let first = renderer.render_eye_in_hand(&(f_m_o * c_m_o.inverse())).map_err(|e| e.to_string())?;
        let field_of_view = FieldOfView {
            nodes: scene.object.nodes.iter().map(|n| Point3::from(*n)).collect(),
            camera: scene.eye_in_hand.intrinsics,
            size: (scene.eye_in_hand.width, scene.eye_in_hand.height),
        };
        // As in the experiment: over a long servo the moving-edge sites drift; restart them from
        // the tracker's own pose every 10 frames.
        let health = TrackingHealth { refresh_every: 10, ..TrackingHealth::default() };
        let tracker = ObjectTracker::start(tracker, &first, c_m_o, health)
            .map_err(|e| e.to_string())?
            .with_field_of_view(field_of_view);
        Ok(ImageMeasurement { renderer, tracker, f_m_o })
    }

    /// The tracked cMo with the camera truly at `c_m_o`.
    pub fn measure(&mut self, c_m_o: &Pose) -> Result<Pose, String> {
        let image = self.renderer.render_eye_in_hand(&(self.f_m_o * c_m_o.inverse())).map_err(|e| e.to_string())?;
        let tracked = self.tracker.track(&image).map_err(|e| e.to_string())?;
        match (tracked.status, tracked.c_m_o) {
            (FrameStatus::Ok, Some(pose)) => Ok(pose),
            (FrameStatus::Lost(reason), _) => Err(reason),
            (FrameStatus::Ok, None) => Err("no pose".to_owned()),
        }
    }
}
