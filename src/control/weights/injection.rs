use super::sigmoid::{band_sigmoid, BandReading};
use crate::control::group::Limits;

/// eq 44: μ(s), 0 at the safe limits s^s, 1 at the activation limits s^a, C^∞ in between, the
/// band read as `reading` says (by default scaled to §III-C4's width, Fig. 3's curve).
///
/// In the safe interval μ = 0 (the constraint is inactive); beyond s^a, μ = 1 (eq 44's "else";
/// there the generic weight takes over anyway, §III-C5). For the upper band,
/// 1/(s^a⁺ − s) − 1/(s − s^s⁺) = 1/(w − x) − 1/x with x = s − s^s⁺, w = s^a⁺ − s^s⁺; the lower
/// band's ½(1 − tanh(…)) is the same with x = s^s⁻ − s, w = s^s⁻ − s^a⁻.
pub fn injection(s: f64, limits: &Limits, reading: BandReading) -> f64 {
    if s > limits.safe_upper && s < limits.activation_upper {
        band_sigmoid(s - limits.safe_upper, limits.activation_upper - limits.safe_upper, reading)
    } else if s > limits.activation_lower && s < limits.safe_lower {
        band_sigmoid(limits.safe_lower - s, limits.safe_lower - limits.activation_lower, reading)
    } else if s >= limits.safe_lower && s <= limits.safe_upper {
        0.0
    } else {
        1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_at_safe_one_at_activation_half_in_the_middle() {
        // §III-C4: dᵃ = 1, dˢ = 3, d = 2 gives μ = 0.5.
        for reading in [BandReading::Normalised, BandReading::Literal] {
            let l = Limits::lower_only(0.0, 1.0, 3.0).unwrap();
            assert!((injection(2.0, &l, reading) - 0.5).abs() < 1e-15);
            assert_eq!(injection(3.0, &l, reading), 0.0);
            assert_eq!(injection(1.0, &l, reading), 1.0);
            assert!(injection(1.0 + 1e-9, &l, reading) > 1.0 - 1e-12);
            assert!(injection(3.0 - 1e-9, &l, reading) < 1e-12);
            let both = Limits::from_ratios(0.0, 10.0, 0.3, 0.1).unwrap();
            assert!((injection(8.0, &both, reading) - 0.5).abs() < 1e-15);
            assert!((injection(2.0, &both, reading) - 0.5).abs() < 1e-15);
            assert!(injection(7.5, &both, reading) < injection(8.5, &both, reading));
            assert!(injection(2.5, &both, reading) < injection(1.5, &both, reading));
        }
    }

    #[test]
    fn the_lower_band_mirrors_the_upper_one() {
        let l = Limits::from_ratios(0.0, 1.0, 0.1, 0.05).unwrap();
        for reading in [BandReading::Normalised, BandReading::Literal] {
            for x in [0.051, 0.06, 0.075, 0.09, 0.099] {
                let (low, high) = (injection(x, &l, reading), injection(1.0 - x, &l, reading));
                assert!((low - high).abs() < 1e-9, "{x}: {low} vs {high}");
            }
        }
    }
}
