//! Fig. 6 (§III-C5): the weight of one bounded feature over s with the minimal weighting.
//!
//! The feature approaches its upper bound with h^min > 0 (configuration C1) and its lower
//! bound with h^min = 0 (C2, the other features already drive it away). Inside
//! [s^a⁻, s^a⁺] the weight is μ(s) h^min (eq 43–44), outside it the generic weight (eq 12).
//! At s^a itself the minimal weight applies (μ = 1, h = h^min) and just beyond it eq 12: the
//! curve steps there, from h^min to (s^a⁺ − s^s⁺) / (s⁺ − s^a⁺). That is the paper's reading of
//! §III-C5 and the controller's ([`constraint_weight`]).
//!
//! ```toml
//! [weight_curve]
//! bounds = [0.0, 10.0]  # [s⁻, s⁺]
//! rho = 0.3             # eq 11: safe interval [s^s⁻, s^s⁺]
//! rho_a = 0.1           # eq 41: activation interval [s^a⁻, s^a⁺], rho_a < rho
//! upper_h_min = 0.5     # h^min (eq 42) on the upper side, C1
//! lower_h_min = 0.0     # h^min on the lower side, C2
//! samples = 401         # points of s over [s⁻, s⁺], 2 to 100 000
//! shown_weight = 4.0    # top of the figure (eq 12 → ∞ at the bounds)
//! ```

use super::scenario::{invalid_error, parse_error, ScenarioError, MAX_COORDINATE, MAX_ITERATIONS};
use crate::control::config::{invalid, ConfigError, RatioConstraintConfig};
use crate::control::weights::{constraint_weight, generic_weight, BandReading};
use crate::control::{ControllerSettings, Limits, Weighting};
use serde::Deserialize;

#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WeightCurveConfig {
    pub bounds: [f64; 2],
    pub rho: f64,
    pub rho_a: f64,
    pub upper_h_min: f64,
    pub lower_h_min: f64,
    pub samples: usize,
    pub shown_weight: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct WeightCurveFile {
    weight_curve: WeightCurveConfig,
}

/// A validated `[weight_curve]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WeightCurve {
    pub config: WeightCurveConfig,
    pub limits: Limits,
    /// The controller's saturation of every constraint weight (its default).
    pub max_weight: f64,
}

/// One point of the curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WeightSample {
    pub s: f64,
    /// The minimal weighting's h^c with the h^min of the nearer bound's side.
    pub weight: f64,
    /// eq 12 alone, for comparison.
    pub generic: f64,
}

impl WeightCurve {
    pub fn parse(text: &str) -> Result<Self, ScenarioError> {
        let file: WeightCurveFile = toml::from_str(text).map_err(parse_error)?;
        Self::new(file.weight_curve).map_err(invalid_error)
    }

    pub fn new(config: WeightCurveConfig) -> Result<Self, ConfigError> {
        let f = |name: &str| format!("weight_curve.{name}");
        let [lower, upper] = config.bounds;
        if !(lower.abs() <= MAX_COORDINATE && upper.abs() <= MAX_COORDINATE && lower < upper) {
            return Err(invalid(
                &f("bounds"),
                format!("{:?}", config.bounds),
                format!("need s⁻ < s⁺, finite, within ±{MAX_COORDINATE:e}"),
            ));
        }
        let ratios =
            RatioConstraintConfig { rho: config.rho, rho_a: Some(config.rho_a), weighting: Weighting::Minimal };
        let limits = ratios.limits("weight_curve", &[(lower, upper)])?.remove(0);
        for (name, h) in [("upper_h_min", config.upper_h_min), ("lower_h_min", config.lower_h_min)] {
            if !(0.0..=MAX_COORDINATE).contains(&h) {
                return Err(invalid(&f(name), format!("{h:?}"), "must be non-negative and finite (eq 42)"));
            }
        }
        if !(2..=MAX_ITERATIONS).contains(&config.samples) {
            return Err(invalid(&f("samples"), config.samples, format!("must be in [2, {MAX_ITERATIONS}]")));
        }
        if !(config.shown_weight > 0.0 && config.shown_weight <= MAX_COORDINATE) {
            return Err(invalid(
                &f("shown_weight"),
                format!("{:?}", config.shown_weight),
                "must be positive and finite",
            ));
        }
        Ok(WeightCurve { config, limits, max_weight: ControllerSettings::default().max_weight })
    }

    /// h^min of the side of s: the upper bound's above the middle of [s⁻, s⁺], else the lower's.
    pub fn h_min_at(&self, s: f64) -> f64 {
        let middle = 0.5 * (self.limits.lower + self.limits.upper);
        if s > middle {
            self.config.upper_h_min
        } else {
            self.config.lower_h_min
        }
    }

    /// The weight at s ([`constraint_weight`] with the minimal weighting, §III-C5; eq 44's band
    /// read the controller's default way, which on Fig. 6's 2-unit bands is also the literal one).
    pub fn sample(&self, s: f64) -> WeightSample {
        let h_min = Some(self.h_min_at(s));
        WeightSample {
            s,
            weight: constraint_weight(
                s,
                &self.limits,
                Weighting::Minimal,
                h_min,
                self.max_weight,
                BandReading::default(),
            ),
            generic: generic_weight(s, &self.limits, self.max_weight),
        }
    }

    /// `samples` evenly spaced values of s over [s⁻, s⁺], plus each threshold and the value just
    /// outside s^a⁻ and s^a⁺, so that the figure shows the step there; in increasing s.
    pub fn curve(&self) -> Vec<WeightSample> {
        let l = &self.limits;
        let n = self.config.samples;
        let span = l.upper - l.lower;
        let just = 1e-9 * span;
        let mut s: Vec<f64> = (0..n).map(|k| l.lower + span * k as f64 / (n - 1) as f64).collect();
        s.extend([
            l.activation_lower - just,
            l.activation_lower,
            l.safe_lower,
            l.safe_upper,
            l.activation_upper,
            l.activation_upper + just,
        ]);
        s.retain(|v| (l.lower..=l.upper).contains(v));
        s.sort_by(f64::total_cmp);
        s.dedup();
        s.into_iter().map(|v| self.sample(v)).collect()
    }
}
