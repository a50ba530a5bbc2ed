/// Parameters of eq 50 (λ0 = λ(0), λ∞, λ'0 the slope at 0); defaults are the paper's.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize, serde::Serialize)]
pub struct AdaptiveGain {
    pub at_zero: f64,
    pub at_infinity: f64,
    pub slope_at_zero: f64,
}

impl Default for AdaptiveGain {
    fn default() -> Self {
        AdaptiveGain { at_zero: 1.0, at_infinity: 0.1, slope_at_zero: 0.5 }
    }
}

/// eq 50: λ(x) = (λ0 − λ∞) exp(−λ'0 x / (λ0 − λ∞)) + λ∞.
pub fn adaptive_gain(norm: f64, gain: &AdaptiveGain) -> f64 {
    let span = gain.at_zero - gain.at_infinity;
    span * (-gain.slope_at_zero * norm / span).exp() + gain.at_infinity
}
