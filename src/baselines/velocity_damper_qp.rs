//! A QP controller with velocity dampers (Faverjon & Tournassoud; Kanoun et al. 2011), solved by
//! `vpQuadProg::solveQPi`: the task is tracked in the least-squares sense, and each bounded
//! feature may approach its bound only at a speed that vanishes at a security distance.
//!
//! min ‖J_t q̇ + λ e_t‖²  s.t.  −J_i q̇ ≤ ξ (d⁻ − d_s) when d⁻ = s_i − s⁻ < d_i,
//!                              J_i q̇ ≤ ξ (d⁺ − d_s) when d⁺ = s⁺ − s_i < d_i,
//! with the influence distance d_i = ρ (s⁺ − s⁻), the security distance d_s = ρ_s (s⁺ − s⁻) and
//! the damping ξ: inside the influence zone a feature approaches its security distance at most
//! exponentially, at rate ξ.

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
    /// Joint velocities and how many dampers were active.
    Velocity { q_dot: DVector<f64>, active_dampers: usize },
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
    let mut constraints: Vec<(RowDVector<f64>, f64)> = Vec::new();
    for row in rows {
        let range = row.upper - row.lower;
        let influence = settings.influence * range;
        let security = settings.security * range;
        let lower_gap = row.value - row.lower;
        if lower_gap < influence {
            constraints.push((-&row.jacobian, settings.damping * (lower_gap - security)));
        }
        let upper_gap = row.upper - row.value;
        if upper_gap < influence {
            constraints
                .push((row.jacobian.clone(), settings.damping * (upper_gap - security) / (influence - security)));
        }
    }
    let mut c = DMatrix::zeros(constraints.len(), n);
    let mut d = DVector::zeros(constraints.len());
    for (i, (jacobian, bound)) in constraints.iter().enumerate() {
        c.set_row(i, jacobian);
        d[i] = *bound;
    }
    let r = -lambda * task_error;
    Ok(match solve_qpi(task_jacobian, &r, &c, &d)? {
        Some(q_dot) if q_dot.iter().all(|v| v.is_finite()) => {
            QpCommand::Velocity { q_dot, active_dampers: constraints.len() }
        }
        _ => QpCommand::Infeasible,
    })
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
            QpCommand::Velocity { q_dot, active_dampers } => {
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
        let QpCommand::Velocity { q_dot, active_dampers } = command else { panic!("feasible") };
        assert_eq!(active_dampers, 1);
        // ẋ0 ≥ −ξ (0.08 − 0.05) = −0.03.
        assert!((q_dot[0] + 0.03).abs() < 1e-9, "{q_dot}");
    }
}
