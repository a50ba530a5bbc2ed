/// Which velocity eq 46 compares with v_ε. The paper writes ‖v_e‖ (the effector's twist) in
/// eq 46 and Algorithm 1; the law's output is q̇ (eq 17). This project compares ‖q̇‖ (they are
/// the same for a free-flying camera, where ᵉJ_e = I); `effector` takes ‖ᵉJ_e q̇‖.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum StallVelocity {
    #[default]
    Command,
    Effector,
}

/// Algorithm 1's parameters: α⁺, α⁻ and the local-minimum detection thresholds of eq 46.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct EscapeSettings {
    /// Whether α is applied; detection (eq 46) is reported either way.
    pub enabled: bool,
    pub increase: f64,
    pub decrease: f64,
    /// v_ε, compared with ‖q̇‖ or ‖v_e‖ (`velocity`).
    pub velocity_threshold: f64,
    /// The velocity compared with v_ε.
    pub velocity: StallVelocity,
    /// e_ε, compared with ‖H e‖.
    pub error_threshold: f64,
}

impl Default for EscapeSettings {
    /// α⁺ = 1.05, α⁻ = 0.99 (§IV-A); thresholds for unit-scale features.
    fn default() -> Self {
        EscapeSettings {
            enabled: false,
            increase: 1.05,
            decrease: 0.99,
            velocity_threshold: 1e-2,
            velocity: StallVelocity::Command,
            error_threshold: 1e-1,
        }
    }
}

/// The escape factor α of Algorithm 1, multiplying the constraint weights.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Escape {
    pub settings: EscapeSettings,
    pub alpha: f64,
}

impl Escape {
    pub fn new(settings: EscapeSettings) -> Self {
        Escape { settings, alpha: 1.0 }
    }

    /// eq 46: a local minimum is a small command with a large weighted error.
    pub fn is_local_minimum(&self, velocity_norm: f64, weighted_error_norm: f64) -> bool {
        velocity_norm < self.settings.velocity_threshold && weighted_error_norm > self.settings.error_threshold
    }

    /// One pass of Algorithm 1: α ← α⁺α in a local minimum, else α ← 1 + α⁻(α − 1). Returns
    /// whether a local minimum was detected. α stays 1 when the escape is disabled.
    pub fn update(&mut self, velocity_norm: f64, weighted_error_norm: f64) -> bool {
        let stuck = self.is_local_minimum(velocity_norm, weighted_error_norm);
        if self.settings.enabled {
            self.alpha = if stuck {
                self.settings.increase * self.alpha
            } else {
                1.0 + self.settings.decrease * (self.alpha - 1.0)
            };
        }
        stuck
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grows_when_stuck_and_relaxes_to_one() {
        let mut e = Escape::new(EscapeSettings { enabled: true, ..EscapeSettings::default() });
        assert!(e.update(0.0, 1.0));
        assert!((e.alpha - 1.05).abs() < 1e-15);
        assert!(!e.update(1.0, 1.0));
        assert!((e.alpha - (1.0 + 0.99 * 0.05)).abs() < 1e-15);
        let mut off = Escape::new(EscapeSettings::default());
        assert!(off.update(0.0, 1.0));
        assert_eq!(off.alpha, 1.0);
    }
}
