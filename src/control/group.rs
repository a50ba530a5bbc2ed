//! A feature group: one sensor's features (or the joints), their desired values, their Jacobian
//! wrt the joints (eq 6) and, when the group is a constraint, its bounds and weighting (eq 9).

use super::error::ControlError;
use nalgebra::{DMatrix, DVector};

/// Thresholds of one constrained feature: physical bounds [s⁻, s⁺], activation interval
/// [s^a⁻, s^a⁺] (eq 41) and safe interval [s^s⁻, s^s⁺] (eq 11), ordered
/// `lower ≤ activation_lower ≤ safe_lower ≤ safe_upper ≤ activation_upper ≤ upper`, `lower < upper`.
/// A one-sided constraint (a distance to a wall) has its upper thresholds at +∞.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    pub lower: f64,
    pub activation_lower: f64,
    pub safe_lower: f64,
    pub safe_upper: f64,
    pub activation_upper: f64,
    pub upper: f64,
}

impl Limits {
    /// eq 11 and eq 41: safe and activation intervals from the ratios 0 ≤ ρᵃ ≤ ρ ≤ 0.5.
    pub fn from_ratios(lower: f64, upper: f64, rho: f64, rho_a: f64) -> Result<Self, ControlError> {
        let span = upper - lower;
        if !((0.0..=0.5).contains(&rho) && (0.0..=rho).contains(&rho_a)) {
            return Err(ControlError::Limits(format!("need 0 <= rho_a ({rho_a}) <= rho ({rho}) <= 0.5")));
        }
        Self::new(lower, lower + rho_a * span, lower + rho * span, upper - rho * span, upper - rho_a * span, upper)
    }

    /// A lower bound only (s ≥ s⁻), activation and safe values given directly (§III-C4: d⁻ = 0,
    /// dᵃ, dˢ).
    pub fn lower_only(lower: f64, activation: f64, safe: f64) -> Result<Self, ControlError> {
        Self::new(lower, activation, safe, f64::INFINITY, f64::INFINITY, f64::INFINITY)
    }

    /// Checks the ordering of the thresholds (infinite upper thresholds allowed).
    pub fn new(
        lower: f64,
        activation_lower: f64,
        safe_lower: f64,
        safe_upper: f64,
        activation_upper: f64,
        upper: f64,
    ) -> Result<Self, ControlError> {
        let limits = Limits { lower, activation_lower, safe_lower, safe_upper, activation_upper, upper };
        let one_sided = safe_upper == f64::INFINITY && activation_upper == f64::INFINITY && upper == f64::INFINITY;
        let ordered = lower.is_finite()
            && lower <= activation_lower
            && activation_lower <= safe_lower
            && safe_lower.is_finite()
            && lower < upper
            && (one_sided
                || (upper.is_finite()
                    && safe_lower <= safe_upper
                    && safe_upper <= activation_upper
                    && activation_upper <= upper));
        if ordered {
            Ok(limits)
        } else {
            Err(ControlError::Limits(format!("thresholds not ordered: {limits:?}")))
        }
    }

    /// Distance to the nearest physical bound, negative beyond it.
    pub fn margin(&self, s: f64) -> f64 {
        (s - self.lower).min(self.upper - s)
    }

    /// The feature is at or beyond a physical bound (a discretization crossing).
    pub fn violated(&self, s: f64) -> bool {
        s <= self.lower || s >= self.upper
    }

    /// Inside the activation interval [s^a⁻, s^a⁺], where the minimal weight applies (§III-C5).
    pub fn in_activation(&self, s: f64) -> bool {
        s >= self.activation_lower && s <= self.activation_upper
    }
}

/// How a constraint's weight h^c is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Weighting {
    /// eq 12 everywhere.
    Generic,
    /// §III-C5: injected minimal weight μ h^min (eq 42–44) inside [s^a⁻, s^a⁺], eq 12 outside.
    Minimal,
}

/// The constraint part of a group: one [`Limits`] per row and the weighting.
#[derive(Debug, Clone, PartialEq)]
pub struct Constraint {
    pub limits: Vec<Limits>,
    pub weighting: Weighting,
}

/// One sensor's features, or the joints (m_i rows, n joint columns).
#[derive(Debug, Clone, PartialEq)]
pub struct FeatureGroup {
    pub name: String,
    /// s
    pub value: DVector<f64>,
    /// s*
    pub desired: DVector<f64>,
    /// Ĵ at the current s (m_i × n): L ⁱW_e ᵉJ_q (eq 6).
    pub jacobian: DMatrix<f64>,
    /// Ĵ at s* (interaction matrix at the desired features, §III-A a); `None` when it equals
    /// `jacobian` (joints) or only the current matrix is used.
    pub desired_jacobian: Option<DMatrix<f64>>,
    /// hᵗ (eq 9): 1 for the task, 0 for a constraint only.
    pub task_weight: f64,
    pub constraint: Option<Constraint>,
    /// Whether the progress parameter ξ (eq 49) fades this group's constraint weights.
    pub progress: bool,
}

impl FeatureGroup {
    /// A zeroed group of `rows` features over `joints` joints, task weight 1, no constraint.
    pub fn new(name: impl Into<String>, rows: usize, joints: usize) -> Self {
        FeatureGroup {
            name: name.into(),
            value: DVector::zeros(rows),
            desired: DVector::zeros(rows),
            jacobian: DMatrix::zeros(rows, joints),
            desired_jacobian: None,
            task_weight: 1.0,
            constraint: None,
            progress: false,
        }
    }

    /// A task group (hᵗ = 1) from its values, desired values and Jacobian.
    pub fn task(name: impl Into<String>, value: DVector<f64>, desired: DVector<f64>, jacobian: DMatrix<f64>) -> Self {
        FeatureGroup {
            name: name.into(),
            value,
            desired,
            jacobian,
            desired_jacobian: None,
            task_weight: 1.0,
            constraint: None,
            progress: false,
        }
    }

    /// Turns the group into a constraint (hᵗ = 0, §II-B2) with these limits and weighting.
    pub fn constrained(mut self, limits: Vec<Limits>, weighting: Weighting) -> Self {
        self.task_weight = 0.0;
        self.constraint = Some(Constraint { limits, weighting });
        self
    }

    /// Lets the progress parameter (eq 49) fade this group's constraint weights.
    pub fn with_progress(mut self) -> Self {
        self.progress = true;
        self
    }

    pub fn rows(&self) -> usize {
        self.value.len()
    }

    /// e = s − s*
    pub fn error(&self) -> DVector<f64> {
        &self.value - &self.desired
    }
}
