//! A toy scenario file (TOML): the robot, the walls and the variants to compare.
//!
//! ```toml
//! start = [0.0, 4.0]
//! goal = [-2.0, 0.0]
//! dt = 0.05                # integration step (s)
//! max_iterations = 2000
//! tolerance = 1e-3         # converged when ‖e_t‖ = ‖x − x*‖ < tolerance
//! stall_iterations = 50    # eq 46 held this many steps in a row (escape off): local minimum
//! [constraint]             # every wall: d ≥ 0, dᵃ = activation, dˢ = safe, d* = desired
//! activation = 1.0
//! safe = 3.0
//! desired = 4.0
//! [[walls]]
//! from = [-2.0, 2.0]
//! to = [-2.0, 8.0]
//! [[variants]]             # one run each, in DIR/<name>/
//! name = "minimal"
//! weighting = "minimal"
//! [variants.controller]    # see control::config::ControllerConfig
//! ```

use super::wall::Wall;
use crate::control::config::{invalid, ConfigError, ControllerConfig};
use crate::control::{ControllerSettings, Limits, Weighting};
use serde::Deserialize;
use std::path::Path;

#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    #[error("cannot read scenario {path}: {message}")]
    Read { path: String, message: String },
    #[error("scenario {path}: {message}")]
    Parse { path: String, message: String },
    #[error("scenario {path}: {source}")]
    Invalid { path: String, source: ConfigError },
}

/// The distance constraint shared by the walls.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallConstraint {
    pub activation: f64,
    pub safe: f64,
    pub desired: f64,
}

/// One run of the scenario.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Variant {
    pub name: String,
    pub weighting: Weighting,
    /// Replaces the scenario's goal for this run.
    pub goal: Option<[f64; 2]>,
    #[serde(default)]
    pub controller: ControllerConfig,
    /// Validated from `controller` when the scenario is loaded.
    #[serde(skip)]
    pub settings: ControllerSettings,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    pub start: [f64; 2],
    pub goal: [f64; 2],
    pub dt: f64,
    pub max_iterations: usize,
    pub tolerance: f64,
    pub stall_iterations: usize,
    pub constraint: WallConstraint,
    pub walls: Vec<Wall>,
    pub variants: Vec<Variant>,
    /// Lower bound 0, activation dᵃ and safe dˢ, from `constraint`.
    #[serde(skip, default = "placeholder_limits")]
    pub limits: Limits,
}

fn placeholder_limits() -> Limits {
    Limits { lower: 0.0, activation_lower: 0.0, safe_lower: 0.0, safe_upper: 0.0, activation_upper: 0.0, upper: 0.0 }
}

impl Scenario {
    pub fn read(path: &Path) -> Result<Self, ScenarioError> {
        let shown = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| ScenarioError::Read { path: shown.clone(), message: e.to_string() })?;
        Self::parse(&text).map_err(|e| match e {
            ScenarioError::Parse { message, .. } => ScenarioError::Parse { path: shown, message },
            ScenarioError::Invalid { source, .. } => ScenarioError::Invalid { path: shown, source },
            other => other,
        })
    }

    /// Parses and validates a scenario text.
    pub fn parse(text: &str) -> Result<Self, ScenarioError> {
        let mut scenario: Scenario =
            toml::from_str(text).map_err(|e| ScenarioError::Parse { path: String::new(), message: e.to_string() })?;
        scenario.validate().map_err(|source| ScenarioError::Invalid { path: String::new(), source })?;
        Ok(scenario)
    }

    fn validate(&mut self) -> Result<(), ConfigError> {
        if !(self.dt > 0.0 && self.dt.is_finite()) {
            return Err(invalid("dt", self.dt, "must be positive"));
        }
        if self.tolerance.is_nan() || self.tolerance <= 0.0 {
            return Err(invalid("tolerance", self.tolerance, "must be positive"));
        }
        if self.max_iterations == 0 {
            return Err(invalid("max_iterations", 0, "must be positive"));
        }
        let c = self.constraint;
        if c.activation.is_nan() || c.activation <= 0.0 {
            return Err(invalid("constraint.activation", c.activation, "must be positive (dᵃ > d⁻ = 0)"));
        }
        if !(c.safe > c.activation && c.safe.is_finite()) {
            return Err(invalid("constraint.safe", c.safe, "must exceed constraint.activation"));
        }
        if !(c.desired > c.safe && c.desired.is_finite()) {
            return Err(invalid("constraint.desired", c.desired, "must exceed constraint.safe (d* in the safe area)"));
        }
        self.limits = Limits::lower_only(0.0, c.activation, c.safe)
            .map_err(|_| invalid("constraint", format!("{c:?}"), "thresholds not ordered"))?;
        if self.variants.is_empty() {
            return Err(invalid("variants", "[]", "at least one variant"));
        }
        for (k, v) in self.variants.iter_mut().enumerate() {
            v.settings = v.controller.validate(&format!("variants[{k}].controller"))?;
        }
        Ok(())
    }
}
