//! The experiment file (TOML): which world, the desired pose, the controller and the constraint
//! settings of §V, the perception and the stopping rules. Every error names the field at fault.

use crate::closed_loop::PerceptionMode;
use crate::closed_loop::{LoopSettings, PerceptionSettings, StallSettings, TaskSettings};
use crate::control::config::{ConfigError, ControllerConfig, RatioConstraintConfig};
use crate::control::{ControllerSettings, Weighting};
use crate::geometry::{pose_from_vector, Pose};
use crate::input::TomlKind;
use crate::perception::trust::{LandmarkQuality, TrackingHealth};
use crate::tasks::{JointReference, Positioning};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The figures `figures::case_figures` draws, by the stem of their file: the keys of a scenario's
/// `[figures]` table.
pub const CASE_FIGURES: [&str; 6] =
    ["weights_eye_in_hand", "weights_eye_to_hand", "weights_joints", "camera_velocity", "pbvs_error", "joints"];

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExperimentConfig {
    /// The world scenario (robot, cameras, object, landmark), relative to this file.
    pub world: PathBuf,
    /// Desired object pose in the eye-in-hand camera, c*Mo (tx ty tz θux θuy θuz).
    pub desired_c_m_o: [f64; 6],
    #[serde(default = "default_iterations")]
    pub max_iterations: usize,
    #[serde(default)]
    pub convergence: Convergence,
    #[serde(default = "default_perception")]
    pub perception: PerceptionMode,
    #[serde(default)]
    pub tracking: TrackingHealthConfig,
    #[serde(default)]
    pub controller: ControllerConfig,
    /// Which positioning task the law gets.
    #[serde(default)]
    pub tasks: TasksConfig,
    /// Eye-in-hand visibility (§V-B): ρ = 5 %, generic weights.
    #[serde(default = "default_visibility")]
    pub visibility: RatioConstraintConfig,
    /// Eye-to-hand visibility (§V-C): as the eye-in-hand one.
    #[serde(default = "default_visibility")]
    pub eye_to_hand: RatioConstraintConfig,
    /// Joint limits (§V-D): ρ = 10 %, ρᵃ = 5 %, minimal weights, progress parameter.
    #[serde(default = "default_joints")]
    pub joints: RatioConstraintConfig,
    /// The dots of the landmark are measured only while their discs are in the image: the
    /// bounds of s_ext are the image borders moved inwards by this many pixels.
    #[serde(default = "default_inset")]
    pub eye_to_hand_inset_px: f64,
    /// This project's discrete-time guard (`control::step_guard`), not the paper's: the fraction
    /// of a margin band a constrained feature may cross in one period. Absent (the default), the
    /// paper's law is applied as is.
    #[serde(default)]
    pub step_guard: Option<f64>,
    /// Titles of the per-case figures, by file stem (`joints = "Fig. 7a: …"`); without one,
    /// §V's figures carry the paper's numbers and the others a title in words.
    #[serde(default)]
    pub figures: std::collections::BTreeMap<String, String>,
}

/// `[tasks]`: the positioning task (PBVS by default, the paper's §V).
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TasksConfig {
    /// `"pbvs"` (§V-A) or `"image_points"` (IBVS on the object's nodes, Fig. 7).
    pub positioning: Positioning,
    /// The joint features' s*: `"centre"` of their range (default) or `"goal"` (the joints at
    /// the desired pose, where eq 49 can change nothing).
    pub joint_reference: JointReference,
}

#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Convergence {
    /// PBVS translation error, metres.
    pub translation: f64,
    /// PBVS rotation error, degrees.
    pub rotation_deg: f64,
}

impl Default for Convergence {
    /// The 1 mm and 0.1°.
    fn default() -> Self {
        Convergence { translation: 1e-3, rotation_deg: 0.1 }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrackingHealthConfig {
    pub max_projection_error_deg: f64,
    pub min_edge_features: u32,
    pub max_outside_fraction: f64,
    /// Largest RMS distance (pixels) between the dots found and the dots reprojected at the
    /// landmark's pose: above it, a dot was mistracked and the landmark is lost.
    pub max_landmark_rms_px: f64,
    /// How ellipse-like a landmark dot must be for `vpDot2`, in [0, 1]
    /// (`LandmarkQuality::dot_shape_precision`).
    pub landmark_dot_shape_precision: f64,
    /// Restart the edge tracker's moving edges from its own pose every this many frames.
    pub refresh_every: u32,
}

impl Default for TrackingHealthConfig {
    fn default() -> Self {
        let h = TrackingHealth::default();
        TrackingHealthConfig {
            max_projection_error_deg: h.max_projection_error_deg,
            min_edge_features: h.min_edge_features,
            max_outside_fraction: h.max_outside_fraction,
            // The plate is often seen at a grazing angle, where a dot's centroid and its centre's
            // projection part by a pixel or so; a mistracked dot is much farther.
            max_landmark_rms_px: 2.5,
            landmark_dot_shape_precision: LandmarkQuality::default().dot_shape_precision,
            refresh_every: h.refresh_every,
        }
    }
}

fn default_inset() -> f64 {
    16.0
}

/// The largest `max_iterations` accepted: about an hour of the gantry at 30 Hz, and a log of
/// about 400 MB in case 3 (4 kB a line).
pub const MAX_ITERATIONS: usize = 100_000;

fn default_iterations() -> usize {
    1500
}

fn default_perception() -> PerceptionMode {
    PerceptionMode::Images
}

fn default_visibility() -> RatioConstraintConfig {
    RatioConstraintConfig { rho: 0.05, rho_a: None, weighting: Weighting::Generic }
}

fn default_joints() -> RatioConstraintConfig {
    RatioConstraintConfig { rho: 0.1, rho_a: Some(0.05), weighting: Weighting::Minimal }
}

#[derive(Debug, thiserror::Error)]
pub enum ExperimentConfigError {
    #[error("cannot read experiment {path}: {source}")]
    Read { path: String, source: std::io::Error },
    #[error("experiment {path}: {message}")]
    Parse { path: String, message: String },
    #[error("experiment {path}: {source}")]
    Invalid { path: String, source: ConfigError },
    #[error("experiment {path}: field `{field}`: {message}")]
    Field { path: String, field: String, message: String },
}

/// A read and checked experiment file.
#[derive(Debug, Clone)]
pub struct Experiment {
    pub config: ExperimentConfig,
    pub controller: ControllerSettings,
    /// `world`, resolved against the experiment file's folder.
    pub world_path: PathBuf,
    pub desired_c_m_o: Pose,
    pub health: TrackingHealth,
    /// This project's stop for a run without progress (`closed_loop::stall`): the defaults
    /// unless the command line says otherwise (`--stall-window`).
    pub stall: Option<StallSettings>,
}

impl Experiment {
    /// The constraint settings of the cases.
    pub fn task_settings(&self) -> TaskSettings {
        TaskSettings {
            positioning: self.config.tasks.positioning,
            visibility: self.config.visibility,
            eye_to_hand: self.config.eye_to_hand,
            joints: self.config.joints,
            eye_to_hand_inset_px: self.config.eye_to_hand_inset_px,
            interaction: self.controller.interaction,
            joint_reference: self.config.tasks.joint_reference,
        }
    }

    /// The loop's stopping rules; the landmark is watched in every case (case 1 loses it).
    pub fn loop_settings(&self) -> LoopSettings {
        LoopSettings {
            max_iterations: self.config.max_iterations,
            translation_tolerance: self.config.convergence.translation,
            rotation_tolerance: self.config.convergence.rotation_deg.to_radians(),
            step_guard: self.config.step_guard,
            stall: self.stall,
            watch_eye_to_hand: true,
            ..LoopSettings::default()
        }
    }

    /// When the trackers' measurements are trusted.
    pub fn perception_settings(&self) -> PerceptionSettings {
        let t = &self.config.tracking;
        PerceptionSettings {
            health: self.health,
            landmark: LandmarkQuality {
                max_rms_px: t.max_landmark_rms_px,
                dot_shape_precision: t.landmark_dot_shape_precision,
                ..LandmarkQuality::default()
            },
            #[cfg(feature = "visp")]
            hybrid: None,
            object_fusion: false,
            #[cfg(feature = "visp")]
            depth: None,
        }
    }

    pub fn read(path: &Path) -> Result<Self, ExperimentConfigError> {
        let shown = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|source| ExperimentConfigError::Read { path: shown.clone(), source })?;
        Self::parse(&text, path)
    }

    /// Parses the text of the file at `path` (for relative paths and messages).
    pub fn parse(text: &str, path: &Path) -> Result<Self, ExperimentConfigError> {
        let shown = path.display().to_string();
        let config: ExperimentConfig = toml::from_str(text).map_err(|e| ExperimentConfigError::Parse {
            path: shown.clone(),
            message: TomlKind::Experiment.explain(text, e),
        })?;
        let invalid = |source| ExperimentConfigError::Invalid { path: shown.clone(), source };
        let field = |field: &str, message: String| ExperimentConfigError::Field {
            path: shown.clone(),
            field: field.to_owned(),
            message,
        };
        let controller = config.controller.validate("controller").map_err(invalid)?;
        // Ratios are checked here on a unit interval; the bounds themselves come from the world.
        for (name, constraint) in
            [("visibility", &config.visibility), ("eye_to_hand", &config.eye_to_hand), ("joints", &config.joints)]
        {
            constraint.limits(name, &[(0.0, 1.0)]).map_err(invalid)?;
        }
        if let Some(i) = config.desired_c_m_o.iter().position(|v| !v.is_finite()) {
            return Err(field("desired_c_m_o", format!("component {i} is {}", config.desired_c_m_o[i])));
        }
        if config.desired_c_m_o[2] <= 0.0 {
            return Err(field(
                "desired_c_m_o",
                format!("tz = {} puts the object behind the camera", config.desired_c_m_o[2]),
            ));
        }
        if !(1..=MAX_ITERATIONS).contains(&config.max_iterations) {
            return Err(field(
                "max_iterations",
                format!(
                    "{} is not in 1..={MAX_ITERATIONS} (the record holds one line per iteration)",
                    config.max_iterations
                ),
            ));
        }
        let c = config.convergence;
        if !(c.translation > 0.0 && c.translation.is_finite()) {
            return Err(field("convergence.translation", format!("{} is not positive", c.translation)));
        }
        if !(c.rotation_deg > 0.0 && c.rotation_deg.is_finite()) {
            return Err(field("convergence.rotation_deg", format!("{} is not positive", c.rotation_deg)));
        }
        if let Some(g) = config.step_guard {
            if !(g > 0.0 && g <= 1.0) {
                return Err(field("step_guard", format!("{g} is not in (0, 1]")));
            }
        }
        if let Some(stem) = config.figures.keys().find(|k| !CASE_FIGURES.contains(&k.as_str())) {
            return Err(field(
                &format!("figures.{stem}"),
                format!("is not a figure; the figures are {}", CASE_FIGURES.join(", ")),
            ));
        }
        let inset = config.eye_to_hand_inset_px;
        if !(0.0..100.0).contains(&inset) {
            return Err(field("eye_to_hand_inset_px", format!("{inset} is not in [0, 100) pixels")));
        }
        let t = config.tracking;
        if !(t.max_projection_error_deg > 0.0 && t.max_projection_error_deg <= 90.0) {
            return Err(field(
                "tracking.max_projection_error_deg",
                format!("{} is not in (0, 90]", t.max_projection_error_deg),
            ));
        }
        if !(t.max_outside_fraction > 0.0 && t.max_outside_fraction <= 1.0) {
            return Err(field("tracking.max_outside_fraction", format!("{} is not in (0, 1]", t.max_outside_fraction)));
        }
        if !(t.max_landmark_rms_px > 0.0 && t.max_landmark_rms_px.is_finite()) {
            return Err(field("tracking.max_landmark_rms_px", format!("{} is not positive", t.max_landmark_rms_px)));
        }
        if !(0.0..=1.0).contains(&t.landmark_dot_shape_precision) {
            return Err(field(
                "tracking.landmark_dot_shape_precision",
                format!("{} is not in [0, 1]", t.landmark_dot_shape_precision),
            ));
        }
        let world_path = if config.world.is_relative() {
            path.parent().unwrap_or(Path::new(".")).join(&config.world)
        } else {
            config.world.clone()
        };
        Ok(Experiment {
            desired_c_m_o: pose_from_vector(&config.desired_c_m_o),
            health: TrackingHealth {
                max_projection_error_deg: t.max_projection_error_deg,
                min_edge_features: t.min_edge_features,
                max_outside_fraction: t.max_outside_fraction,
                refresh_every: t.refresh_every,
            },
            controller,
            world_path,
            config,
            stall: LoopSettings::default().stall,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Experiment, ExperimentConfigError> {
        Experiment::parse(text, Path::new("/data/experiment.toml"))
    }

    #[test]
    fn defaults_are_the_papers() {
        let e = parse("world = \"w.toml\"\ndesired_c_m_o = [0, 0, 0.5, 0, 0, 0]\n").expect("valid");
        assert_eq!(e.world_path, PathBuf::from("/data/w.toml"));
        assert_eq!(e.config.visibility.rho, 0.05);
        assert_eq!((e.config.joints.rho, e.config.joints.rho_a), (0.1, Some(0.05)));
        assert_eq!(e.config.joints.weighting, Weighting::Minimal);
        assert_eq!(e.config.perception, PerceptionMode::Images);
        assert_eq!(e.config.tasks.positioning, Positioning::Pbvs);
        let points = parse(
            "world = \"w.toml\"\ndesired_c_m_o = [0, 0, 0.5, 0, 0, 0]\n[tasks]\npositioning = \"image_points\"\n",
        );
        assert_eq!(points.expect("valid").task_settings().positioning, Positioning::ImagePoints);
    }

    #[test]
    fn bad_values_name_their_field() {
        let base = "world = \"w.toml\"\n";
        let cases = [
            (format!("{base}desired_c_m_o = [0, 0, -0.5, 0, 0, 0]\n"), "desired_c_m_o"),
            (format!("{base}desired_c_m_o = [0, 0, 0.5, 0, 0, 0]\n[joints]\nrho = 0.1\nrho_a = 0.2\nweighting = \"minimal\"\n"), "joints.rho_a"),
            (format!("{base}desired_c_m_o = [0, 0, 0.5, 0, 0, 0]\n[visibility]\nrho = 0.7\nweighting = \"generic\"\n"), "visibility.rho"),
            (format!("{base}desired_c_m_o = [0, 0, 0.5, 0, 0, 0]\nstep_guard = 2.0\n"), "step_guard"),
            (format!("{base}desired_c_m_o = [0, 0, 0.5, 0, 0, 0]\n[controller.gain]\nat_zero = -1.0\n"), "controller.gain.at_zero"),
            (format!("{base}desired_c_m_o = [0, 0, 0.5, 0, 0, 0]\nunknown_field = 1\n"), "unknown_field"),
            (format!("{base}desired_c_m_o = [0, 0, 0.5, 0, 0, 0]\n[tasks]\npositioning = \"ibvs\"\n"), "positioning"),
            (format!("{base}desired_c_m_o = [0, 0, 0.5, 0, 0, 0]\nmax_iterations = 0\n"), "max_iterations"),
            (format!("{base}desired_c_m_o = [0, 0, 0.5, 0, 0, 0]\n[figures]\njoint = \"Fig. 7\"\n"), "figures.joint"),
            (format!("{base}desired_c_m_o = [0, 0, 0.5, 0, 0, 0]\nmax_iterations = 100001\n"), "1..=100000"),
            (
                format!("{base}desired_c_m_o = [0, 0, 0.5, 0, 0, 0]\n[tracking]\nlandmark_dot_shape_precision = 1.5\n"),
                "tracking.landmark_dot_shape_precision",
            ),
        ];
        for (text, name) in cases {
            let message = parse(&text).expect_err(name).to_string();
            assert!(message.contains(name), "expected `{name}` in: {message}");
        }
    }
}
