//! A QP controller with velocity dampers (Faverjon & Tournassoud; Kanoun et al. 2011), solved by
//! `vpQuadProg::solveQPi`: the task is tracked in the least-squares sense, and each bounded
//! feature may approach its bound only at a speed that vanishes at a security distance.
//!
//! min ‖J_t q̇ + λ e_t‖²  s.t.  −J_i q̇ ≤ ξ (d⁻ − d_s) / (d_i − d_s) when d⁻ = s_i − s⁻ < d_i,
//!                              J_i q̇ ≤ ξ (d⁺ − d_s) / (d_i − d_s) when d⁺ = s⁺ − s_i < d_i,
//! with the influence distance d_i = ρ (s⁺ − s⁻), the security distance d_s = ρ_s (s⁺ − s⁻) and
//! the damping ξ (Kanoun et al.'s form): inside the influence zone a feature approaches its
//! security distance at most exponentially.
//!
//! ViSP 3.5's `vpQuadProg::solveQPi` writes past a matrix (`vpMatrix::qrPivot`, its GSL branch)
//! when the constraints it starts from are linearly dependent, which dampers on many image points
//! near one border can be. So the QP receives at most n linearly independent dampers, the
//! features nearest their bounds first (`independent_dampers`); the others are counted as dropped.

use crate::visp::{solve_qpi, VispError};
use nalgebra::{DMatrix, DVector, RowDVector};

/// One bounded feature: its value, bounds and Jacobian row (1 × n).
#[derive(Debug, Clone)]
pub struct BoundedRow {
    pub value: f64,
    pub lower: f64,
    pub upper: f64,
    pub jacobian: RowDVector<f64>,
}

/// Damper settings, as fractions of each feature's range.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DamperSettings {
    /// Influence distance ratio: dampers act within ρ of a bound.
    pub influence: f64,
    /// Security distance ratio: the approach speed reaches 0 at ρ_s of a bound.
    pub security: f64,
    /// Damping rate ξ (1/s).
    pub damping: f64,
}

impl Default for DamperSettings {
    /// The weighted law's margins of §V-D (ρ = 10 %, ρᵃ = 5 %) and a unit damping.
    fn default() -> Self {
        DamperSettings { influence: 0.1, security: 0.05, damping: 1.0 }
    }
}

/// What the QP gave.
#[derive(Debug, Clone, PartialEq)]
pub enum QpCommand {
    /// Joint velocities, how many dampers the QP held and how many were dropped because they
    /// depend on those held (or exceed n).
    Velocity { q_dot: DVector<f64>, active_dampers: usize, dropped_dampers: usize },
    /// The dampers cannot all hold: the robot must stop.
    Infeasible,
}

/// One step of the damped QP: task Jacobian `task_jacobian` (m × n), task error, gain λ.
pub fn damped_qp_step(
    task_jacobian: &DMatrix<f64>,
    task_error: &DVector<f64>,
    lambda: f64,
    rows: &[BoundedRow],
    settings: &DamperSettings,
) -> Result<QpCommand, VispError> {
    let n = task_jacobian.ncols();
    let mut dampers: Vec<Damper> = Vec::new();
    for row in rows {
        let range = row.upper - row.lower;
        let influence = settings.influence * range;
        let security = settings.security * range;
        let rate = settings.damping / (influence - security);
        let lower_gap = row.value - row.lower;
        if lower_gap < influence {
            dampers.push(Damper { row: -&row.jacobian, bound: rate * (lower_gap - security), gap: lower_gap / range });
        }
        let upper_gap = row.upper - row.value;
        if upper_gap < influence {
            dampers.push(Damper {
                row: row.jacobian.clone(),
                bound: rate * (upper_gap - security),
                gap: upper_gap / range,
            });
        }
    }
    let count = dampers.len();
    let kept = independent_dampers(dampers, n);
    let mut c = DMatrix::zeros(kept.len(), n);
    let mut d = DVector::zeros(kept.len());
    for (i, damper) in kept.iter().enumerate() {
        c.set_row(i, &damper.row);
        d[i] = damper.bound;
    }
    let r = -lambda * task_error;
    Ok(match solve_qpi(task_jacobian, &r, &c, &d)? {
        Some(q_dot) if q_dot.iter().all(|v| v.is_finite()) => {
            QpCommand::Velocity { q_dot, active_dampers: kept.len(), dropped_dampers: count - kept.len() }
        }
        _ => QpCommand::Infeasible,
    })
}

/// A damper: `row · q̇ ≤ bound`, for a feature at `gap` (fraction of its range) from its bound.
#[derive(Debug)]
struct Damper {
    row: RowDVector<f64>,
    bound: f64,
    gap: f64,
}

/// The smallest singular value a set of unit damper rows must keep: far above the 1e-6 below
/// which `vpQuadProg` counts a rank as lost.
const MIN_SINGULAR_VALUE: f64 = 1e-3;

/// The dampers nearest their bounds first, each scaled to a unit row (the same half-space) and
/// kept only when the rows kept so far stay well conditioned (smallest singular value above
/// `MIN_SINGULAR_VALUE`): at most n rows of full row rank, which `vpQuadProg` handles (see the
/// module doc).
fn independent_dampers(mut dampers: Vec<Damper>, n: usize) -> Vec<Damper> {
    dampers.sort_by(|a, b| a.gap.total_cmp(&b.gap));
    let mut kept: Vec<Damper> = Vec::new();
    for damper in dampers {
        if kept.len() == n {
            break;
        }
        let norm = damper.row.norm();
        if !(norm.is_finite() && norm > 0.0) {
            continue;
        }
        let unit = Damper { row: &damper.row / norm, bound: damper.bound / norm, gap: damper.gap };
        let rows: Vec<RowDVector<f64>> = kept.iter().map(|k| k.row.clone()).chain([unit.row.clone()]).collect();
        let singular = DMatrix::from_rows(&rows).singular_values();
        if singular.min() > MIN_SINGULAR_VALUE {
            kept.push(unit);
        }
    }
    kept
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn free_task_is_plain_least_squares() {
        let j = DMatrix::identity(2, 2);
        let e = DVector::from_vec(vec![1.0, -2.0]);
        let command = damped_qp_step(&j, &e, 0.5, &[], &DamperSettings::default()).expect("qp");
        match command {
            QpCommand::Velocity { q_dot, active_dampers, .. } => {
                assert_eq!(active_dampers, 0);
                assert!((q_dot[0] + 0.5).abs() < 1e-9 && (q_dot[1] - 1.0).abs() < 1e-9, "{q_dot}");
            }
            QpCommand::Infeasible => panic!("feasible problem"),
        }
    }

    #[test]
    fn damper_slows_the_approach_to_a_bound() {
        // The task pulls x0 down fast; x0 is within the influence zone of its lower bound 0.
        let j = DMatrix::identity(2, 2);
        let e = DVector::from_vec(vec![10.0, 0.0]);
        let row = BoundedRow { value: 0.08, lower: 0.0, upper: 1.0, jacobian: RowDVector::from_vec(vec![1.0, 0.0]) };
        let settings = DamperSettings::default();
        let command = damped_qp_step(&j, &e, 1.0, &[row], &settings).expect("qp");
        let QpCommand::Velocity { q_dot, active_dampers, .. } = command else { panic!("feasible") };
        assert_eq!(active_dampers, 1);
        // ẋ0 ≥ −ξ (0.08 − 0.05) / (0.1 − 0.05) = −0.6.
        assert!((q_dot[0] + 0.6).abs() < 1e-9, "{q_dot}");
    }

    #[test]
    fn dependent_dampers_are_dropped_nearest_first() {
        // Three dampers on x0 (two of them the same row) and one on x0 + x1: in 2D the first two
        // independent rows, by gap, are held.
        let j = DMatrix::identity(2, 2);
        let e = DVector::from_vec(vec![10.0, 10.0]);
        let row = |value: f64, jacobian: [f64; 2]| BoundedRow {
            value,
            lower: 0.0,
            upper: 1.0,
            jacobian: RowDVector::from_vec(jacobian.to_vec()),
        };
        let rows = [row(0.07, [1.0, 0.0]), row(0.06, [2.0, 0.0]), row(0.09, [1.0, 1.0]), row(0.08, [0.0, 3.0])];
        let command = damped_qp_step(&j, &e, 1.0, &rows, &DamperSettings::default()).expect("qp");
        let QpCommand::Velocity { q_dot, active_dampers, dropped_dampers } = command else { panic!("feasible") };
        assert_eq!((active_dampers, dropped_dampers), (2, 2));
        // Held: 2 ẋ0 ≥ −0.2 (gap 0.06) and 3 ẋ1 ≥ −0.6 (gap 0.08).
        assert!((q_dot[0] + 0.1).abs() < 1e-9 && (q_dot[1] + 0.2).abs() < 1e-9, "{q_dot}");
    }
}
