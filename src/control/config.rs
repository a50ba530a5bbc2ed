//! TOML configuration of the controller and of ratio-based constraints, validated: every error
//! names the field and the value at fault.

use super::group::{Limits, Weighting};
use super::law::{ActivationStep, ControllerSettings, Gain, GainNorm, Interaction, RankSettings};
use super::weights::{AdaptiveGain, BandReading, EscapeSettings, Progress};
use serde::Deserialize;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    #[error("{0}")]
    Parse(String),
    #[error("`{field}` = {value}: {reason}")]
    Invalid { field: String, value: String, reason: String },
}

/// The error for `field` holding `value`.
pub fn invalid(field: &str, value: impl std::fmt::Display, reason: impl Into<String>) -> ConfigError {
    ConfigError::Invalid { field: field.to_string(), value: value.to_string(), reason: reason.into() }
}

/// The gain: eq 50 with its three parameters, or a constant.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GainConfig {
    pub adaptive: bool,
    /// λ when `adaptive` is false.
    pub constant: f64,
    pub at_zero: f64,
    pub at_infinity: f64,
    pub slope_at_zero: f64,
}

impl Default for GainConfig {
    fn default() -> Self {
        let a = AdaptiveGain::default();
        GainConfig {
            adaptive: true,
            constant: 1.0,
            at_zero: a.at_zero,
            at_infinity: a.at_infinity,
            slope_at_zero: a.slope_at_zero,
        }
    }
}

/// `[controller]` of a scenario or experiment file.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ControllerConfig {
    pub interaction: Interaction,
    pub gain: GainConfig,
    pub escape: EscapeSettings,
    pub progress: Option<Progress>,
    pub max_weight: f64,
    pub rank_tolerance: f64,
    pub damping: f64,
    /// The norm eq 50 is evaluated on (the paper's "activation matrix norm").
    pub gain_norm: GainNorm,
    /// The weight beyond s^a with the minimal weighting (§III-C5).
    pub activation_step: ActivationStep,
    /// How eq 44 and eq 49 read their bands: `normalised` (default, Fig. 3's curve) or `literal`.
    pub band: BandReading,
}

impl Default for ControllerConfig {
    fn default() -> Self {
        let s = ControllerSettings::default();
        ControllerConfig {
            interaction: s.interaction,
            gain: GainConfig::default(),
            escape: s.escape,
            progress: s.progress,
            max_weight: s.max_weight,
            rank_tolerance: s.rank.tolerance,
            damping: s.rank.damping,
            gain_norm: s.gain_norm,
            activation_step: s.activation_step,
            band: s.band,
        }
    }
}

fn positive(field: &str, value: f64) -> Result<f64, ConfigError> {
    if value > 0.0 && value.is_finite() {
        Ok(value)
    } else {
        Err(invalid(field, value, "must be positive and finite"))
    }
}

impl ControllerConfig {
    /// Range checks; `prefix` is the TOML path of this table (e.g. `controller`).
    pub fn validate(&self, prefix: &str) -> Result<ControllerSettings, ConfigError> {
        let f = |name: &str| format!("{prefix}.{name}");
        let g = &self.gain;
        let gain = if g.adaptive {
            positive(&f("gain.at_infinity"), g.at_infinity)?;
            positive(&f("gain.slope_at_zero"), g.slope_at_zero)?;
            if positive(&f("gain.at_zero"), g.at_zero)? <= g.at_infinity {
                return Err(invalid(&f("gain.at_zero"), g.at_zero, "must exceed gain.at_infinity"));
            }
            Gain::Adaptive(AdaptiveGain {
                at_zero: g.at_zero,
                at_infinity: g.at_infinity,
                slope_at_zero: g.slope_at_zero,
            })
        } else {
            Gain::Constant(positive(&f("gain.constant"), g.constant)?)
        };
        let e = &self.escape;
        if positive(&f("escape.increase"), e.increase)? <= 1.0 {
            return Err(invalid(&f("escape.increase"), e.increase, "α⁺ must exceed 1"));
        }
        if positive(&f("escape.decrease"), e.decrease)? >= 1.0 {
            return Err(invalid(&f("escape.decrease"), e.decrease, "α⁻ must be below 1"));
        }
        if e.increase * e.decrease <= 1.0 {
            return Err(invalid(&f("escape.decrease"), e.decrease, "α⁺ α⁻ must exceed 1 to escape (§IV-A)"));
        }
        positive(&f("escape.velocity_threshold"), e.velocity_threshold)?;
        positive(&f("escape.error_threshold"), e.error_threshold)?;
        if let Some(p) = &self.progress {
            if !(p.e0 >= 0.0 && p.e0.is_finite()) {
                return Err(invalid(&f("progress.e0"), p.e0, "must be non-negative"));
            }
            if !(p.e1 > p.e0 && p.e1.is_finite()) {
                return Err(invalid(&f("progress.e1"), p.e1, "must exceed progress.e0"));
            }
        }
        positive(&f("max_weight"), self.max_weight)?;
        if positive(&f("rank_tolerance"), self.rank_tolerance)? >= 1.0 {
            return Err(invalid(&f("rank_tolerance"), self.rank_tolerance, "must be below 1"));
        }
        positive(&f("damping"), self.damping)?;
        Ok(ControllerSettings {
            interaction: self.interaction,
            gain,
            escape: self.escape,
            progress: self.progress,
            max_weight: self.max_weight,
            rank: RankSettings { tolerance: self.rank_tolerance, damping: self.damping },
            gain_norm: self.gain_norm,
            activation_step: self.activation_step,
            band: self.band,
        })
    }
}

/// A constraint on bounded features ([s⁻, s⁺] per row, e.g. joints or image borders) with
/// the ratios of eq 11 and eq 41.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RatioConstraintConfig {
    pub rho: f64,
    /// Required with the minimal weighting; unused (0) with the generic one.
    pub rho_a: Option<f64>,
    pub weighting: Weighting,
}

impl RatioConstraintConfig {
    /// Checks ρ ∈ [0, 0.5] and ρᵃ < ρ, then builds one [`Limits`] per (lower, upper) pair,
    /// with s⁻ < s⁺.
    pub fn limits(&self, prefix: &str, bounds: &[(f64, f64)]) -> Result<Vec<Limits>, ConfigError> {
        let f = |name: &str| format!("{prefix}.{name}");
        if !(0.0..=0.5).contains(&self.rho) {
            return Err(invalid(&f("rho"), self.rho, "must be in [0, 0.5]"));
        }
        let rho_a = match (self.weighting, self.rho_a) {
            (Weighting::Minimal, None) => {
                return Err(invalid(&f("rho_a"), "missing", "required by the minimal weighting"))
            }
            (_, Some(r)) if !(r >= 0.0 && r < self.rho) => return Err(invalid(&f("rho_a"), r, "must be in [0, rho)")),
            (_, r) => r.unwrap_or(0.0),
        };
        bounds
            .iter()
            .enumerate()
            .map(|(k, &(lower, upper))| {
                if !(lower < upper && lower.is_finite() && upper.is_finite()) {
                    return Err(invalid(
                        &format!("{prefix}.bounds[{k}]"),
                        format!("[{lower}, {upper}]"),
                        "need s⁻ < s⁺",
                    ));
                }
                Limits::from_ratios(lower, upper, self.rho, rho_a).map_err(|e| {
                    invalid(&format!("{prefix}.bounds[{k}]"), format!("[{lower}, {upper}]"), e.to_string())
                })
            })
            .collect()
    }
}

/// Parses a `[controller]`-only TOML text (the table's fields at the top level).
pub fn parse_controller(text: &str) -> Result<ControllerSettings, ConfigError> {
    let config: ControllerConfig = toml::from_str(text).map_err(|e| ConfigError::Parse(e.to_string()))?;
    config.validate("controller")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_papers() {
        let s = parse_controller("").unwrap();
        assert_eq!(s.gain, Gain::Adaptive(AdaptiveGain { at_zero: 1.0, at_infinity: 0.1, slope_at_zero: 0.5 }));
        assert_eq!((s.escape.increase, s.escape.decrease), (1.05, 0.99));
    }
}
