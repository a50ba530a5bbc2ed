//! Scenario files (TOML): robot, cameras, object, landmark and rendering of one experiment.
//!
//! Poses are ViSP pose vectors `[tx, ty, tz, θux, θuy, θuz]` (metres, radians). Rough
//! calibration (§V) is a pose offset `[dx, dy, dz, rx, ry, rz]` in millimetres and degrees:
//! the calibrated pose the controller believes is `true ∘ offset` (the offset expressed in the
//! true pose's own frame). Relative paths are relative to the scenario file.

use crate::camera::{Intrinsics, IMAGE_SIDE_RANGE};
use crate::geometry::{check_pose_vector, pose_from_vector, Pose};
use crate::input::{read_text, readable, TomlKind};
#[cfg(feature = "visp")]
use crate::perception::tracker_config::{TrackerConfig, TrackerConfigError};
use crate::world::cad::{CadError, CadModel};
use crate::world::landmark::LandmarkLayout;
use crate::world::robot::{JointLimits, RobotSettings};
use nalgebra::{DVector, Vector6};
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    pub robot: RobotSection,
    pub eye_in_hand: CameraSection,
    pub object: ObjectSection,
    pub landmark: LandmarkSection,
    pub eye_to_hand: EyeToHandSection,
    #[serde(default)]
    pub render: RenderSection,
}

#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSection {
    /// Initial joint positions (m, m, m, rad, rad, rad).
    pub q_start: [f64; 6],
    /// Integration period, s.
    #[serde(default = "default_period")]
    pub period: f64,
    /// Per-joint speed saturation (m/s, rad/s).
    pub max_joint_velocity: [f64; 6],
    /// The experiment's joint limits (inside `vpAfma6`'s physical ones).
    pub experiment_q_min: [f64; 6],
    pub experiment_q_max: [f64; 6],
}

fn default_period() -> f64 {
    1.0 / 30.0
}

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraSection {
    pub px: f64,
    pub py: f64,
    pub u0: f64,
    pub v0: f64,
    pub width: u32,
    pub height: u32,
}

#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectSection {
    /// The `.cao` model (12 nodes in the paper's experiment).
    pub model: PathBuf,
    /// Object pose in the base frame, `fMo`.
    pub f_m_o: [f64; 6],
}

#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LandmarkSection {
    /// True landmark pose in the eye-in-hand camera frame, `cMo2` (used for rendering).
    pub c_m_o2: [f64; 6],
    /// Calibration error `[mm, mm, mm, deg, deg, deg]`: calibrated = true ∘ offset.
    #[serde(default)]
    pub calibration_error: [f64; 6],
    /// Plate, dots and tag (`[landmark.layout]`).
    pub layout: LandmarkLayout,
}

#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EyeToHandSection {
    /// Intrinsics and image size (`[eye_to_hand.camera]`).
    pub camera: CameraSection,
    /// True pose of the eye-to-hand camera in the base frame, `fMc2`.
    pub f_m_c2: [f64; 6],
    /// Calibration error `[mm, mm, mm, deg, deg, deg]`: calibrated = true ∘ offset.
    #[serde(default)]
    pub calibration_error: [f64; 6],
}

/// Image degradations applied after rendering.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RenderSection {
    /// Standard deviation of additive Gaussian noise, gray levels (0: none).
    #[serde(default)]
    pub noise_sigma: f64,
    /// Standard deviation of a Gaussian blur, pixels (0: none).
    #[serde(default)]
    pub blur_sigma: f64,
    /// Seed of the noise.
    #[serde(default)]
    pub seed: u64,
    /// Dark speckles printed on the object's faces, as a real object's texture: what ViSP's KLT
    /// tracks in the hybrid tracker. Off by default: the uniform faces of §V's figures.
    #[serde(default)]
    pub object_texture: bool,
}

impl Default for RenderSection {
    fn default() -> Self {
        RenderSection { noise_sigma: 0.0, blur_sigma: 0.0, seed: 0, object_texture: false }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    #[error("cannot read scenario {path}: {source}")]
    Read { path: String, source: std::io::Error },
    #[error("scenario {path}: {message}")]
    Parse { path: String, message: String },
    #[error("scenario {path}: field `{field}`: {message}")]
    Field { path: String, field: String, message: String },
    #[error("{}field `object.model`: {source}", .world.as_ref().map(|w| format!("world {w}: ")).unwrap_or_default())]
    Model { world: Option<String>, source: CadError },
    #[cfg(feature = "visp")]
    #[error(transparent)]
    TrackerConfig(#[from] TrackerConfigError),
}

/// A camera: intrinsics and image size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraModel {
    pub intrinsics: Intrinsics,
    pub width: u32,
    pub height: u32,
}

/// A pose as it is (rendering) and as the controller believes it (rough calibration).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Calibrated {
    pub truth: Pose,
    pub calibrated: Pose,
}

impl Scenario {
    /// Reads and validates a scenario file.
    pub fn read(path: &Path) -> Result<Self, ScenarioError> {
        let shown = path.display().to_string();
        let text = read_text(path).map_err(|source| ScenarioError::Read { path: shown.clone(), source })?;
        let mut scenario: Scenario = toml::from_str(&text)
            .map_err(|e| ScenarioError::Parse { path: shown.clone(), message: TomlKind::World.explain(&text, e) })?;
        if scenario.object.model.is_relative() {
            let base = path.parent().unwrap_or(Path::new("."));
            scenario.object.model = base.join(&scenario.object.model);
        }
        scenario.validate().map_err(|(field, message)| ScenarioError::Field { path: shown.clone(), field, message })?;
        // A missing or bad model is blamed on this file's field now, not on the model alone later.
        CadModel::read(&scenario.object.model).map_err(|source| ScenarioError::Model { world: Some(shown), source })?;
        // A bad tracker XML beside the model is refused now, not in every run that renders images.
        #[cfg(feature = "visp")]
        scenario.tracker_config()?;
        Ok(scenario)
    }

    /// Parses and checks the text of a scenario (relative paths are kept as they are, the
    /// model is not read).
    pub fn parse(text: &str) -> Result<Self, String> {
        let scenario: Scenario = toml::from_str(text).map_err(|e| TomlKind::World.explain(text, e))?;
        scenario.validate().map_err(|(field, message)| format!("field `{field}`: {message}"))?;
        Ok(scenario)
    }

    /// Range checks; the error names the field (`section.key`).
    pub fn validate(&self) -> Result<(), (String, String)> {
        let field = |name: &str, message: String| Err((name.to_owned(), message));
        let finite = |name: &str, v: &[f64]| -> Result<(), (String, String)> {
            match v.iter().position(|x| !x.is_finite()) {
                Some(i) => field(name, format!("component {i} is {}", v[i])),
                None => Ok(()),
            }
        };
        let pose = |name: &str, v: &[f64; 6]| check_pose_vector(v).map_err(|m| (name.to_owned(), m));
        let calibration = |name: &str, v: &[f64; 6]| -> Result<(), (String, String)> {
            let norm = |part: &[f64]| part.iter().map(|x| x * x).sum::<f64>().sqrt();
            in_calibration_range(norm(&v[..3]), norm(&v[3..])).map_err(|m| (name.to_owned(), m))
        };
        let r = &self.robot;
        finite("robot.q_start", &r.q_start)?;
        finite("robot.experiment_q_min", &r.experiment_q_min)?;
        finite("robot.experiment_q_max", &r.experiment_q_max)?;
        if !(r.period.is_finite() && r.period > 0.0) {
            return field("robot.period", format!("{} s is not positive", r.period));
        }
        if let Some(i) = r.max_joint_velocity.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
            return field(
                "robot.max_joint_velocity",
                format!("joint {} speed {} is not positive", i + 1, r.max_joint_velocity[i]),
            );
        }
        if let Some(i) = (0..6).find(|&i| r.experiment_q_min[i] >= r.experiment_q_max[i]) {
            return field(
                "robot.experiment_q_min",
                format!(
                    "joint {}: {} is not below experiment_q_max {}",
                    i + 1,
                    r.experiment_q_min[i],
                    r.experiment_q_max[i]
                ),
            );
        }
        check_camera("eye_in_hand", &self.eye_in_hand)?;
        check_camera("eye_to_hand", &self.eye_to_hand.camera)?;
        pose("object.f_m_o", &self.object.f_m_o)?;
        pose("landmark.c_m_o2", &self.landmark.c_m_o2)?;
        finite("landmark.calibration_error", &self.landmark.calibration_error)?;
        calibration("landmark.calibration_error", &self.landmark.calibration_error)?;
        pose("eye_to_hand.f_m_c2", &self.eye_to_hand.f_m_c2)?;
        finite("eye_to_hand.calibration_error", &self.eye_to_hand.calibration_error)?;
        calibration("eye_to_hand.calibration_error", &self.eye_to_hand.calibration_error)?;
        self.landmark.layout.validate().map_err(|(name, m)| (format!("landmark.layout.{name}"), m))?;
        let render = &self.render;
        crate::input::in_range("noise_sigma", render.noise_sigma, NOISE_SIGMA_RANGE)
            .map_err(|m| ("render.noise_sigma".to_owned(), format!("{m} gray levels")))?;
        crate::input::in_range("blur_sigma", render.blur_sigma, BLUR_SIGMA_RANGE_PX)
            .map_err(|m| ("render.blur_sigma".to_owned(), format!("{m} pixels")))?;
        Ok(())
    }

    pub fn q_start(&self) -> Vector6<f64> {
        Vector6::from_row_slice(&self.robot.q_start)
    }

    pub fn robot_settings(&self) -> RobotSettings {
        let r = &self.robot;
        RobotSettings {
            period: r.period,
            max_joint_velocity: Vector6::from_row_slice(&r.max_joint_velocity),
            experiment_limits: JointLimits {
                lower: DVector::from_row_slice(&r.experiment_q_min),
                upper: DVector::from_row_slice(&r.experiment_q_max),
            },
        }
    }

    pub fn eye_in_hand_camera(&self) -> CameraModel {
        self.eye_in_hand.model()
    }

    pub fn eye_to_hand_camera(&self) -> CameraModel {
        self.eye_to_hand.camera.model()
    }

    /// `fMo`.
    pub fn f_m_o(&self) -> Pose {
        pose_from_vector(&self.object.f_m_o)
    }

    /// `cMo2`, true and calibrated.
    pub fn c_m_o2(&self) -> Calibrated {
        calibrated(&self.landmark.c_m_o2, &self.landmark.calibration_error)
    }

    /// `fMc2`, true and calibrated.
    pub fn f_m_c2(&self) -> Calibrated {
        calibrated(&self.eye_to_hand.f_m_c2, &self.eye_to_hand.calibration_error)
    }

    /// The edge-tracker settings beside the model (`model.xml`), checked, when there is such a file.
    #[cfg(feature = "visp")]
    pub fn tracker_config(&self) -> Result<Option<TrackerConfig>, ScenarioError> {
        let path = self.object.model.with_extension("xml");
        if !path.is_file() {
            return Ok(None);
        }
        Ok(Some(TrackerConfig::read(&path)?))
    }

    /// Reads the object model named by the scenario.
    pub fn object_model(&self) -> Result<CadModel, ScenarioError> {
        CadModel::read(&self.object.model).map_err(|source| ScenarioError::Model { world: None, source })
    }
}

impl CameraSection {
    pub fn model(&self) -> CameraModel {
        CameraModel {
            intrinsics: Intrinsics { px: self.px, py: self.py, u0: self.u0, v0: self.v0 },
            width: self.width,
            height: self.height,
        }
    }
}

/// Image noise accepted, gray levels (standard deviation).
pub const NOISE_SIGMA_RANGE: std::ops::RangeInclusive<f64> = 0.0..=255.0;
/// Image blur accepted, pixels (standard deviation).
pub const BLUR_SIGMA_RANGE_PX: std::ops::RangeInclusive<f64> = 0.0..=100.0;
/// Largest calibration error, translation part: a metre is no longer a calibration.
pub const MAX_CALIBRATION_ERROR_MM: f64 = 1000.0;
/// Largest calibration error, rotation part.
pub const MAX_CALIBRATION_ERROR_DEG: f64 = 180.0;

/// Checks the size of a calibration error (translation mm, rotation degrees).
pub fn in_calibration_range(translation_mm: f64, rotation_deg: f64) -> Result<(), String> {
    if !(translation_mm.is_finite() && (0.0..=MAX_CALIBRATION_ERROR_MM).contains(&translation_mm)) {
        return Err(format!(
            "translation error {} mm is outside the allowed range [0, {MAX_CALIBRATION_ERROR_MM}]",
            readable(translation_mm)
        ));
    }
    if !(rotation_deg.is_finite() && (0.0..=MAX_CALIBRATION_ERROR_DEG).contains(&rotation_deg)) {
        return Err(format!(
            "rotation error {}° is outside the allowed range [0, {MAX_CALIBRATION_ERROR_DEG}]",
            readable(rotation_deg)
        ));
    }
    Ok(())
}

fn check_camera(section: &str, c: &CameraSection) -> Result<(), (String, String)> {
    let intrinsics = Intrinsics { px: c.px, py: c.py, u0: c.u0, v0: c.v0 };
    intrinsics.check().map_err(|m| {
        let name = m.split(' ').next().unwrap_or("px").to_owned();
        (format!("{section}.{name}"), m)
    })?;
    for (name, side) in [("width", c.width), ("height", c.height)] {
        if !IMAGE_SIDE_RANGE.contains(&side) {
            return Err((
                format!("{section}.{name}"),
                format!(
                    "{side} pixels is outside the allowed range {}..={}",
                    IMAGE_SIDE_RANGE.start(),
                    IMAGE_SIDE_RANGE.end()
                ),
            ));
        }
    }
    Ok(())
}

/// Pose offset from millimetres and degrees (see the module doc).
pub fn calibration_offset(error: &[f64; 6]) -> Pose {
    let mm = 1e-3;
    let deg = std::f64::consts::PI / 180.0;
    pose_from_vector(&[error[0] * mm, error[1] * mm, error[2] * mm, error[3] * deg, error[4] * deg, error[5] * deg])
}

fn calibrated(truth: &[f64; 6], error: &[f64; 6]) -> Calibrated {
    let truth = pose_from_vector(truth);
    Calibrated { truth, calibrated: truth * calibration_offset(error) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn calibration_offset_has_the_asked_size() {
        let c = calibrated(&[0.1, 0.2, 0.3, 0.0, 0.5, 0.0], &[3.0, 4.0, 0.0, 0.0, 0.0, 2.0]);
        let delta = c.truth.inverse() * c.calibrated;
        assert!((delta.translation.vector.norm() - 0.005).abs() < 1e-12);
        assert!((delta.rotation.angle().to_degrees() - 2.0).abs() < 1e-9);
    }
}
