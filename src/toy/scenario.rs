//! A toy scenario file (TOML): the robot, the walls and the variants to compare.
//!
//! ```toml
//! start = [0.0, 4.0]
//! goal = [-2.0, 0.0]
//! dt = 0.05                # integration step (s), in (0, 1]
//! max_iterations = 2000    # at most 100 000
//! tolerance = 1e-3         # converged when ‖e_t‖ = ‖x − x*‖ < tolerance, in [1e-12, 1]
//! stall_iterations = 50    # eq 46 held this many steps in a row (escape off): local minimum
//! [constraint]             # every wall: d ≥ d⁻ = 0, dᵃ = activation, dˢ = safe, d* = desired
//! activation = 1.0
//! safe = 3.0
//! desired = 4.0
//! [[walls]]                # at most 16; d < 0 once a step has passed through the segment
//! from = [-2.0, 2.0]
//! to = [-2.0, 8.0]
//! [figures]                # optional titles: trajectory.png, each variant's weights.png
//! trajectory = "Fig. 5a: robot paths, minimal against generic weight"
//! weights = "Fig. 5b: weight of the wall"
//! [[variants]]             # at most 8, one run each, in DIR/<name>/
//! name = "minimal"         # [A-Za-z0-9_-], 1 to 64 characters, unique
//! weighting = "minimal"
//! [variants.controller]    # see control::config::ControllerConfig
//! ```
//!
//! A file with a `[weight_curve]` table instead is a [`WeightCurve`] (Fig. 6).

use super::wall::Wall;
use super::weight_curve::WeightCurve;
use crate::control::config::{invalid, ConfigError, ControllerConfig};
use crate::control::{ControllerSettings, Limits, Weighting};
use nalgebra::Vector2;
use serde::Deserialize;
use std::path::Path;

/// Bounds of a scenario's numbers: they bound a run's time, memory (the plotted series) and
/// log size, about 40 bytes per wall and iteration (16 walls for 100 000 iterations: 64 MB of
/// log, 1.3 s, 131 MB resident).
pub const MAX_ITERATIONS: usize = 100_000;
pub const MAX_WALLS: usize = 16;
pub const MAX_VARIANTS: usize = 8;
pub const MAX_NAME_LENGTH: usize = 64;
/// |coordinate| of a start, goal or wall end.
pub const MAX_COORDINATE: f64 = 1e6;
/// The range of `tolerance`: below 1e-12 a scene of unit size cannot resolve it.
pub const TOLERANCE_RANGE: (f64, f64) = (1e-12, 1.0);
/// The largest `dt`: λ dt > 1 overshoots the goal with λ0 = 1.
pub const MAX_DT: f64 = 1.0;

#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    #[error("cannot read scenario {path}: {message}")]
    Read { path: String, message: String },
    #[error("scenario {path}: {message}")]
    Parse { path: String, message: String },
    #[error("scenario {path}: {source}")]
    Invalid { path: String, source: ConfigError },
}

impl ScenarioError {
    fn at(self, shown: &str) -> Self {
        let path = shown.to_string();
        match self {
            ScenarioError::Parse { message, .. } => ScenarioError::Parse { path, message },
            ScenarioError::Invalid { source, .. } => ScenarioError::Invalid { path, source },
            other => other,
        }
    }
}

pub(super) fn parse_error(e: impl std::fmt::Display) -> ScenarioError {
    ScenarioError::Parse { path: String::new(), message: e.to_string() }
}

pub(super) fn invalid_error(source: ConfigError) -> ScenarioError {
    ScenarioError::Invalid { path: String::new(), source }
}

/// What a toy file asks for.
#[derive(Debug, Clone, PartialEq)]
pub enum ToyScenario {
    /// The robot among walls, one run per variant.
    Robot(Scenario),
    /// One feature's weight over s (Fig. 6).
    WeightCurve(WeightCurve),
}

impl ToyScenario {
    pub fn read(path: &Path) -> Result<Self, ScenarioError> {
        let shown = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| ScenarioError::Read { path: shown.clone(), message: e.to_string() })?;
        Self::parse(&text).map_err(|e| e.at(&shown))
    }

    pub fn parse(text: &str) -> Result<Self, ScenarioError> {
        let table: toml::Table = toml::from_str(text).map_err(parse_error)?;
        let parsed = if table.contains_key("weight_curve") {
            WeightCurve::parse(text).map(ToyScenario::WeightCurve)
        } else {
            Scenario::parse(text).map(ToyScenario::Robot)
        };
        parsed.map_err(|e| match e {
            ScenarioError::Parse { path, message } => {
                ScenarioError::Parse { path, message: crate::input::TomlKind::Toy.explain(text, message) }
            }
            e => e,
        })
    }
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
    /// The figures' titles, when the scenario reproduces a figure of the paper.
    #[serde(default)]
    pub figures: ToyFigures,
    /// Lower bound 0, activation dᵃ and safe dˢ, from `constraint`.
    #[serde(skip, default = "placeholder_limits")]
    pub limits: Limits,
}

/// `[figures]`: the titles of `trajectory.png` and of each variant's `weights.png` (followed by
/// what the variant is), e.g. `trajectory = "Fig. 5a: robot paths"`.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ToyFigures {
    pub trajectory: Option<String>,
    pub weights: Option<String>,
}

fn placeholder_limits() -> Limits {
    Limits { lower: 0.0, activation_lower: 0.0, safe_lower: 0.0, safe_upper: 0.0, activation_upper: 0.0, upper: 0.0 }
}

/// A point of the scene: finite, within ±[`MAX_COORDINATE`].
fn point(field: &str, p: [f64; 2]) -> Result<Vector2<f64>, ConfigError> {
    if p.iter().all(|c| c.is_finite() && c.abs() <= MAX_COORDINATE) {
        Ok(Vector2::from(p))
    } else {
        Err(invalid(field, format!("{p:?}"), format!("coordinates must be finite, within ±{MAX_COORDINATE:e}")))
    }
}

/// A variant's name is a directory under `--out`: one path component, no `..`.
fn check_name(field: &str, name: &str) -> Result<(), ConfigError> {
    let allowed = |c: char| c.is_ascii_alphanumeric() || c == '_' || c == '-';
    if name.is_empty() || name.len() > MAX_NAME_LENGTH || !name.chars().all(allowed) {
        return Err(invalid(
            field,
            format!("{name:?}"),
            format!("must be 1 to {MAX_NAME_LENGTH} characters of [A-Za-z0-9_-] (it names the output folder)"),
        ));
    }
    Ok(())
}

impl Scenario {
    pub fn read(path: &Path) -> Result<Self, ScenarioError> {
        match ToyScenario::read(path)? {
            ToyScenario::Robot(scenario) => Ok(scenario),
            ToyScenario::WeightCurve(_) => Err(ScenarioError::Parse {
                path: path.display().to_string(),
                message: "a weight curve, not a robot scenario".into(),
            }),
        }
    }

    /// Parses and validates a scenario text.
    pub fn parse(text: &str) -> Result<Self, ScenarioError> {
        let mut scenario: Scenario = toml::from_str(text).map_err(parse_error)?;
        scenario.validate().map_err(invalid_error)?;
        Ok(scenario)
    }

    /// The goal of `variant`.
    pub fn goal_of(&self, variant: &Variant) -> [f64; 2] {
        variant.goal.unwrap_or(self.goal)
    }

    fn validate(&mut self) -> Result<(), ConfigError> {
        if !(self.dt > 0.0 && self.dt <= MAX_DT) {
            return Err(invalid("dt", format!("{:?}", self.dt), format!("must be in (0, {MAX_DT}]")));
        }
        if !(1..=MAX_ITERATIONS).contains(&self.max_iterations) {
            return Err(invalid("max_iterations", self.max_iterations, format!("must be in [1, {MAX_ITERATIONS}]")));
        }
        let (low, high) = TOLERANCE_RANGE;
        if !(self.tolerance >= low && self.tolerance <= high) {
            return Err(invalid("tolerance", format!("{:?}", self.tolerance), format!("must be in [{low:e}, {high}]")));
        }
        if !(1..=self.max_iterations).contains(&self.stall_iterations) {
            return Err(invalid("stall_iterations", self.stall_iterations, "must be in [1, max_iterations]"));
        }
        let c = self.constraint;
        if !(c.activation > 0.0 && c.activation <= MAX_COORDINATE) {
            return Err(invalid(
                "constraint.activation",
                format!("{:?}", c.activation),
                "must be positive and finite (dᵃ > d⁻ = 0)",
            ));
        }
        if !(c.safe > c.activation && c.safe <= MAX_COORDINATE) {
            return Err(invalid(
                "constraint.safe",
                format!("{:?}", c.safe),
                "must exceed constraint.activation, finite",
            ));
        }
        if !(c.desired > c.safe && c.desired <= MAX_COORDINATE) {
            return Err(invalid(
                "constraint.desired",
                format!("{:?}", c.desired),
                "must exceed constraint.safe (d* in the safe area)",
            ));
        }
        self.limits = Limits::lower_only(0.0, c.activation, c.safe)
            .map_err(|_| invalid("constraint", format!("{c:?}"), "thresholds not ordered"))?;
        let start = point("start", self.start)?;
        point("goal", self.goal)?;
        if self.walls.len() > MAX_WALLS {
            return Err(invalid("walls", self.walls.len(), format!("at most {MAX_WALLS} walls")));
        }
        for (k, wall) in self.walls.iter().enumerate() {
            let from = point(&format!("walls[{k}].from"), wall.from)?;
            if point(&format!("walls[{k}].to"), wall.to)? == from {
                return Err(invalid(&format!("walls[{k}].to"), format!("{:?}", wall.to), "equals `from`: no segment"));
            }
            if wall.distance(&start).0 <= 0.0 {
                return Err(invalid("start", format!("{:?}", self.start), format!("lies on walls[{k}]")));
            }
        }
        if self.variants.is_empty() || self.variants.len() > MAX_VARIANTS {
            return Err(invalid("variants", self.variants.len(), format!("need 1 to {MAX_VARIANTS} variants")));
        }
        for k in 0..self.variants.len() {
            let v = &self.variants[k];
            let field = |name: &str| format!("variants[{k}].{name}");
            check_name(&field("name"), &v.name)?;
            if let Some(j) = self.variants[..k].iter().position(|other| other.name == v.name) {
                return Err(invalid(
                    &field("name"),
                    format!("{:?}", v.name),
                    format!("already the name of variants[{j}]"),
                ));
            }
            let goal_field = if v.goal.is_some() { field("goal") } else { "goal".to_string() };
            let goal = point(&goal_field, self.goal_of(v))?;
            if (goal - start).norm() <= self.tolerance {
                let shown = format!("{:?}", self.goal_of(v));
                return Err(invalid(&goal_field, shown, "within `tolerance` of `start`: nothing to do"));
            }
            if let Some(j) = self.walls.iter().position(|w| w.distance(&goal).0 <= 0.0) {
                return Err(invalid(&goal_field, format!("{:?}", self.goal_of(v)), format!("lies on walls[{j}]")));
            }
            let settings = v.controller.validate(&field("controller"))?;
            self.variants[k].settings = settings;
        }
        Ok(())
    }
}
