//! What perception hands to the controller each iteration, from images or from the true world
//! state (ideal perception), and which sensor is lost when a measurement is not trustworthy.

use crate::geometry::Pose;
use crate::perception::trust::TrackingHealth;
use crate::world::scenario::CameraModel;
use crate::world::scene::Scene;
use nalgebra::{Vector2, Vector3};

/// The two cameras of §V.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Sensor {
    EyeInHand,
    EyeToHand,
}

impl Sensor {
    pub fn name(&self) -> &'static str {
        match self {
            Sensor::EyeInHand => "eye-in-hand",
            Sensor::EyeToHand => "eye-to-hand",
        }
    }
}

/// A sensor whose measurement was not trusted at this iteration.
#[derive(Debug, Clone, PartialEq)]
pub struct Lost {
    pub sensor: Sensor,
    pub reason: String,
}

/// The landmark as the eye-to-hand camera measures it.
#[derive(Debug, Clone, PartialEq)]
pub struct LandmarkMeasurement {
    /// Landmark pose in the eye-to-hand camera, `c2Mo2`.
    pub c2_m_o2: Pose,
    /// The dots as (x, y, Z): measured normalized coordinates, depth from the pose (s_ext).
    pub dots: Vec<Vector3<f64>>,
    /// The dots in pixels, for overlays.
    pub dot_pixels: Vec<Vector2<f64>>,
}

/// One iteration's perception: each part is `Err` when its sensor is lost.
#[derive(Debug, Clone, PartialEq)]
pub struct Measurement {
    /// Object pose in the eye-in-hand camera, `cMo`.
    pub c_m_o: Result<Pose, Lost>,
    pub landmark: Result<LandmarkMeasurement, Lost>,
}

/// Pixels of points given in a camera frame; `None` for a point not in front of the camera.
fn pixels(camera: &CameraModel, points: &[Vector3<f64>]) -> Vec<Option<Vector2<f64>>> {
    points.iter().map(|p| camera.intrinsics.project(p)).collect()
}

/// How many points are not visible (behind the camera or outside the image).
pub fn points_outside(camera: &CameraModel, points: &[Vector3<f64>]) -> usize {
    let (w, h) = (camera.width as f64, camera.height as f64);
    points
        .iter()
        .filter(|p| !matches!(camera.intrinsics.project(p), Some(px) if px.x >= 0.0 && px.x <= w && px.y >= 0.0 && px.y <= h))
        .count()
}

/// Ideal perception: the true values, with the loss rules of the image path: the object is lost
/// when `health` says it is out of view, the landmark as soon as one dot leaves the image (its
/// tracker needs all of them). The landmark is localized only when `landmark` asks for it.
pub fn ideal_measurement(scene: &Scene, f_m_c: &Pose, health: &TrackingHealth, landmark: bool) -> Measurement {
    let nodes = scene.object_nodes_in_camera(f_m_c);
    ideal_from_truth(scene, f_m_c, &scene.c_m_o(f_m_c), &nodes, health, landmark)
}

/// [`ideal_measurement`] from the truth already known: cMo and the nodes in the camera frame.
pub fn ideal_from_truth(
    scene: &Scene,
    f_m_c: &Pose,
    c_m_o: &Pose,
    nodes: &[Vector3<f64>],
    health: &TrackingHealth,
    landmark: bool,
) -> Measurement {
    let outside = points_outside(&scene.eye_in_hand, nodes);
    let c_m_o = match health.out_of_view(outside, nodes.len()) {
        None => Ok(*c_m_o),
        Some(reason) => Err(Lost { sensor: Sensor::EyeInHand, reason }),
    };
    if !landmark {
        let unused = Lost { sensor: Sensor::EyeToHand, reason: "not localized: the law does not use it".to_owned() };
        return Measurement { c_m_o, landmark: Err(unused) };
    }
    let dots = scene.landmark_dots_in_c2(f_m_c);
    let outside = points_outside(&scene.eye_to_hand, &dots);
    let landmark = if outside == 0 {
        let dot_pixels = pixels(&scene.eye_to_hand, &dots).into_iter().flatten().collect();
        let dots = dots.iter().map(|p| Vector3::new(p.x / p.z, p.y / p.z, p.z)).collect();
        Ok(LandmarkMeasurement { c2_m_o2: scene.c2_m_o2(f_m_c), dots, dot_pixels })
    } else {
        Err(Lost {
            sensor: Sensor::EyeToHand,
            reason: format!("{outside} of {} landmark dots out of the image", dots.len()),
        })
    };
    Measurement { c_m_o, landmark }
}
