//! Weights h_i = h_iᵗ + h_iᶜ (eq 9) and the gains built on them.

mod adaptive_gain;
mod escape;
mod generic;
mod injection;
mod minimal;
mod progress;
mod sigmoid;

pub use adaptive_gain::{adaptive_gain, AdaptiveGain};
pub use escape::{Escape, EscapeSettings, StallVelocity};
pub use generic::generic_weight;
pub use injection::injection;
pub use minimal::{adjugate_symmetric, minimal_coefficients, minimal_weight, minimal_weight_at, MinimalWeight};
pub use progress::{progress, Progress};
pub use sigmoid::{band_sigmoid, BandReading, EXAMPLE_BAND_WIDTH};

use super::group::{Limits, Weighting};

/// The constraint weight h^c of one feature, §III-C5: with [`Weighting::Minimal`], μ(s) h^min
/// inside [s^a⁻, s^a⁺] (eq 43) and the generic weight (eq 12) outside, for both bounds; with
/// [`Weighting::Generic`], eq 12. `h_min` is only read in the first case (`None` counts as 0).
/// Never negative nor NaN; at most `max_weight`. `band` is eq 44's reading.
pub fn constraint_weight(
    s: f64,
    limits: &Limits,
    weighting: Weighting,
    h_min: Option<f64>,
    max_weight: f64,
    band: BandReading,
) -> f64 {
    match weighting {
        Weighting::Minimal if limits.in_activation(s) => {
            (injection(s, limits, band) * h_min.unwrap_or(0.0)).min(max_weight)
        }
        _ => generic_weight(s, limits, max_weight),
    }
}
