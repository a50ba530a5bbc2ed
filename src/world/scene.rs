//! The world of §V: the eye-in-hand camera on the gantry looking at a fixed object, the landmark it
//! carries, and the fixed eye-to-hand camera looking at that landmark. Given the eye-in-hand camera
//! pose `fMc` (from the robot), these pure functions give the analytic truth that rendering and the
//! "ideal perception" use.

use crate::geometry::Pose;
use crate::world::cad::CadModel;
use crate::world::landmark::LandmarkLayout;
use crate::world::scenario::{Calibrated, CameraModel, Scenario, ScenarioError};
use nalgebra::Vector3;
use std::path::Path;

/// Everything fixed in the world, true and calibrated.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    pub eye_in_hand: CameraModel,
    pub eye_to_hand: CameraModel,
    pub object: CadModel,
    /// Object pose in the base frame, `fMo`.
    pub f_m_o: Pose,
    pub landmark: LandmarkLayout,
    /// Landmark pose in the eye-in-hand camera frame, `cMo2`.
    pub c_m_o2: Calibrated,
    /// Eye-to-hand camera pose in the base frame, `fMc2`.
    pub f_m_c2: Calibrated,
}

impl Scene {
    pub fn from_scenario(scenario: &Scenario) -> Result<Self, ScenarioError> {
        Ok(Scene {
            eye_in_hand: scenario.eye_in_hand_camera(),
            eye_to_hand: scenario.eye_to_hand_camera(),
            object: scenario.object_model()?,
            f_m_o: scenario.f_m_o(),
            landmark: scenario.landmark.layout.clone(),
            c_m_o2: scenario.c_m_o2(),
            f_m_c2: scenario.f_m_c2(),
        })
    }

    /// Reads a scenario file and builds its scene.
    pub fn load(path: &Path) -> Result<(Scenario, Scene), ScenarioError> {
        let scenario = Scenario::read(path)?;
        let scene = Scene::from_scenario(&scenario)?;
        Ok((scenario, scene))
    }

    /// True object pose in the eye-in-hand camera, `cMo = fMc⁻¹ fMo`.
    pub fn c_m_o(&self, f_m_c: &Pose) -> Pose {
        f_m_c.inverse() * self.f_m_o
    }

    /// The model nodes in the eye-in-hand camera frame (the 3D points of s_2d, §V-B).
    pub fn object_nodes_in_camera(&self, f_m_c: &Pose) -> Vec<Vector3<f64>> {
        let c_m_o = self.c_m_o(f_m_c);
        self.object.nodes.iter().map(|n| c_m_o.transform_point(&(*n).into()).coords).collect()
    }

    /// True landmark pose in the eye-to-hand camera, `c2Mo2 = fMc2⁻¹ fMc cMo2`.
    pub fn c2_m_o2(&self, f_m_c: &Pose) -> Pose {
        self.f_m_c2.truth.inverse() * f_m_c * self.c_m_o2.truth
    }

    /// The landmark dots in the eye-to-hand camera frame (the 3D points of s_ext, §V-C).
    pub fn landmark_dots_in_c2(&self, f_m_c: &Pose) -> Vec<Vector3<f64>> {
        let c2_m_o2 = self.c2_m_o2(f_m_c);
        self.landmark.dots().iter().map(|d| c2_m_o2.transform_point(&(*d).into()).coords).collect()
    }

    /// True object pose in the eye-to-hand camera, `c2Mo = fMc2⁻¹ fMo`.
    pub fn c2_m_o(&self) -> Pose {
        self.f_m_c2.truth.inverse() * self.f_m_o
    }
}
