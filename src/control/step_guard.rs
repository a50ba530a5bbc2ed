//! This project's addition, not the paper's, and off by default: a guard against the
//! discretization of the law. eq 12 stops a feature only in continuous time; at a finite period
//! one step can carry a feature across its whole margin band (between the safe interval and the
//! bound) and past its bound before any weight has grown. The guard scales q̇ so that no
//! constrained feature moves toward its nearer bound by more than a fraction of its margin band
//! [s⁻, s^s⁻] (or [s^s⁺, s⁺]) in one period, to first order (ṡ = Ĵ q̇).
//!
//! What it changes in discrete time: each step keeps the direction of eq 17's q̇ but is shorter,
//! so the robot reaches different states than the paper's law would, at which the weights, the
//! gain and hence the next directions differ: the path itself changes, not only its speed (only
//! in the continuous-time limit is it the same path, slowed). Opt in with `--step-guard F` in
//! `cservo campaign` or `step_guard = F` in an experiment file.

use super::FeatureGroup;
use nalgebra::DVector;

/// The factor in (0, 1] to apply to `q_dot` for a step of `period` seconds, so that each
/// constrained feature moves toward its bound by at most `band_fraction` of its margin band.
pub fn step_scale(groups: &[FeatureGroup], q_dot: &DVector<f64>, period: f64, band_fraction: f64) -> f64 {
    let mut scale: f64 = 1.0;
    for group in groups {
        let Some(constraint) = &group.constraint else { continue };
        for (r, limits) in constraint.limits.iter().enumerate() {
            let motion = group.jacobian.row(r).dot(&q_dot.transpose()) * period;
            let band = if motion < 0.0 { limits.safe_lower - limits.lower } else { limits.upper - limits.safe_upper };
            let allowed = band_fraction * band;
            if motion.abs() > allowed && allowed.is_finite() && allowed > 0.0 {
                scale = scale.min(allowed / motion.abs());
            }
        }
    }
    scale
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::{Limits, Weighting};
    use nalgebra::DMatrix;

    #[test]
    fn slows_a_feature_that_would_jump_its_band() {
        // s ∈ [0, 1], ρ = 0.1: margin bands of width 0.1. ṡ = q̇0.
        let limits = vec![Limits::from_ratios(0.0, 1.0, 0.1, 0.0).expect("limits")];
        let group = FeatureGroup::task(
            "s",
            DVector::from_element(1, 0.5),
            DVector::zeros(1),
            DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
        )
        .constrained(limits, Weighting::Generic);
        let fast = DVector::from_vec(vec![-3.0, 7.0]);
        // One 0.1 s step would move s by −0.3: limited to half the band, 0.05.
        let scale = step_scale(std::slice::from_ref(&group), &fast, 0.1, 0.5);
        assert!((scale - 0.05 / 0.3).abs() < 1e-12, "{scale}");
        let slow = DVector::from_vec(vec![0.2, 7.0]);
        assert_eq!(step_scale(&[group], &slow, 0.1, 0.5), 1.0);
    }
}
