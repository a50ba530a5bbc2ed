use crate::control::group::Limits;

/// eq 12: null in the safe interval, growing to ∞ at the physical bounds.
///
/// Saturated at `max_weight`: a feature at or beyond its bound (a crossing between two steps)
/// gets `max_weight`, never a negative, infinite or NaN value.
pub fn generic_weight(s: f64, limits: &Limits, max_weight: f64) -> f64 {
    let h = if s > limits.safe_upper {
        if s >= limits.upper {
            return max_weight;
        }
        (s - limits.safe_upper) / (limits.upper - s)
    } else if s < limits.safe_lower {
        if s <= limits.lower {
            return max_weight;
        }
        (limits.safe_lower - s) / (s - limits.lower)
    } else {
        0.0
    };
    h.min(max_weight)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn null_when_safe_infinite_never() {
        let l = Limits::from_ratios(-1.0, 1.0, 0.25, 0.1).unwrap();
        assert_eq!(generic_weight(0.0, &l, 1e4), 0.0);
        // safe interval [−0.5, 0.5]: (0.6 − 0.5)/(1 − 0.6) = 0.25, (−0.5 + 0.9)/(−0.9 + 1) = 4
        assert!((generic_weight(0.6, &l, 1e4) - 0.25).abs() < 1e-12);
        assert!((generic_weight(-0.9, &l, 1e4) - 4.0).abs() < 1e-12);
        assert_eq!(generic_weight(1.0, &l, 1e4), 1e4);
        assert_eq!(generic_weight(3.0, &l, 1e4), 1e4);
        assert_eq!(generic_weight(-1.0 + 1e-300, &l, 1e4), 1e4);
    }
}
