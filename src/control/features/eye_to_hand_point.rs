//! Image points carried by the effector and seen by a fixed camera c2 (eye-to-hand). The point
//! moves, the camera does not: ṡ = −L_p ᶜ²W_e ᵉJ_q q̇, with ᶜ²W_e = `twist_transform(c2Me)` (eq 2–3).

use super::image_point;
use crate::geometry::{twist_transform, Pose};
use nalgebra::{DMatrix, Vector3};

/// −ᶜ²W_e ᵉJ_q (6 × n): the apparent camera twist per joint velocity.
pub fn apparent_twist_jacobian(c2_m_e: &Pose, e_j_e: &DMatrix<f64>) -> DMatrix<f64> {
    let w = twist_transform(c2_m_e);
    -(DMatrix::from_column_slice(6, 6, w.as_slice()) * e_j_e)
}

/// Rows of Ĵ for points (x, y, Z) in c2, given `apparent = −ᶜ²W_e ᵉJ_q`.
pub fn jacobian_into(points: &[Vector3<f64>], apparent: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    image_point::jacobian_into(points, apparent, out);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::pose_from_vector;
    use nalgebra::{Point3, Vector6};

    #[test]
    fn matches_finite_differences_of_a_moving_point() {
        let c2_m_e = pose_from_vector(&[0.1, -0.05, 1.2, 0.3, -0.2, 0.5]);
        let points_in_e = [Point3::new(0.05, 0.02, 0.01), Point3::new(-0.03, 0.04, -0.02)];
        // A 6-joint "robot" whose Jacobian is a fixed full matrix.
        let e_j_e = DMatrix::from_fn(6, 6, |i, j| ((i * 7 + j * 3) % 5) as f64 * 0.1 + if i == j { 1.0 } else { 0.0 });
        let q_dot = Vector6::new(0.1, -0.2, 0.05, 0.3, -0.1, 0.2);
        let observe = |c2_m_e: &Pose| -> Vec<Vector3<f64>> {
            points_in_e.iter().map(|p| image_point::project(&(c2_m_e * p).coords)).collect()
        };
        let points = observe(&c2_m_e);
        let mut jacobian = DMatrix::zeros(4, 6);
        jacobian_into(&points, &apparent_twist_jacobian(&c2_m_e, &e_j_e), &mut jacobian);
        let dt = 1e-7;
        let v_e = &e_j_e * q_dot * dt;
        let moved = c2_m_e * pose_from_vector(&[v_e[0], v_e[1], v_e[2], v_e[3], v_e[4], v_e[5]]);
        let after = observe(&moved);
        for k in 0..2 {
            let numeric = [(after[k].x - points[k].x) / dt, (after[k].y - points[k].y) / dt];
            let analytic = jacobian.rows(2 * k, 2) * q_dot;
            assert!((numeric[0] - analytic[0]).abs() < 1e-5 && (numeric[1] - analytic[1]).abs() < 1e-5);
        }
    }
}
