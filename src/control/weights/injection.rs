use crate::control::group::Limits;

/// eq 44: μ(s), 0 at the safe limits s^s, 1 at the activation limits s^a, C^∞ in between.
///
/// In the safe interval μ = 0 (the constraint is inactive); beyond s^a, μ = 1 (eq 44's "else";
/// there the generic weight takes over anyway, §III-C5).
pub fn injection(s: f64, limits: &Limits) -> f64 {
    if s > limits.safe_upper && s < limits.activation_upper {
        0.5 * (1.0 + (1.0 / (limits.activation_upper - s) - 1.0 / (s - limits.safe_upper)).tanh())
    } else if s > limits.activation_lower && s < limits.safe_lower {
        0.5 * (1.0 - (1.0 / (limits.activation_lower - s) - 1.0 / (s - limits.safe_lower)).tanh())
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
        let l = Limits::lower_only(0.0, 1.0, 3.0).unwrap();
        assert!((injection(2.0, &l) - 0.5).abs() < 1e-15);
        assert_eq!(injection(3.0, &l), 0.0);
        assert_eq!(injection(1.0, &l), 1.0);
        assert!(injection(1.0 + 1e-9, &l) > 1.0 - 1e-12);
        assert!(injection(3.0 - 1e-9, &l) < 1e-12);
        let both = Limits::from_ratios(0.0, 10.0, 0.3, 0.1).unwrap();
        assert!((injection(8.0, &both) - 0.5).abs() < 1e-15);
        assert!(injection(7.5, &both) < injection(8.5, &both));
    }
}
