//! Image point (x, y) in normalized coordinates with depth Z, seen by a camera on the effector
//! (eye-in-hand): Ĵ = L_p ᶜW_e ᵉJ_q (eq 4).

use nalgebra::{DMatrix, Matrix2x6, Vector3};

/// The classical point interaction matrix (2 × 6) at (x, y, Z).
pub fn interaction(point: &Vector3<f64>) -> Matrix2x6<f64> {
    let (x, y, z) = (point.x, point.y, point.z);
    let iz = 1.0 / z;
    Matrix2x6::new(-iz, 0.0, x * iz, x * y, -(1.0 + x * x), y, 0.0, -iz, y * iz, 1.0 + y * y, -x * y, -x)
}

/// (x, y, Z) of a point given in the camera frame.
pub fn project(point_in_camera: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(point_in_camera.x / point_in_camera.z, point_in_camera.y / point_in_camera.z, point_in_camera.z)
}

/// Rows 2k, 2k+1 of Ĵ for each point k: L_p(x_k, y_k, Z_k) · `c_w_j` (`c_w_j = ᶜW_e ᵉJ_q`, 6 × n).
/// The 2 × 6 by 6 × n products are written out: a general matrix product costs more than them.
pub fn jacobian_into(points: &[Vector3<f64>], c_w_j: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    let rows = out.nrows();
    // A free-flying camera's "robot" is I₆: Ĵ is L itself.
    let identity = c_w_j.shape() == (6, 6)
        && c_w_j.as_slice().iter().enumerate().all(|(k, &v)| v == f64::from(u8::from(k % 7 == 0)));
    let c_w_j = c_w_j.as_slice();
    let out = out.as_mut_slice();
    for (k, p) in points.iter().enumerate() {
        let l = interaction(p);
        if identity {
            for c in 0..6 {
                out[c * rows + 2 * k] = l[(0, c)];
                out[c * rows + 2 * k + 1] = l[(1, c)];
            }
            continue;
        }
        for (c, column) in c_w_j.chunks_exact(6).enumerate() {
            for i in 0..2 {
                out[c * rows + 2 * k + i] = (0..6).map(|j| l[(i, j)] * column[j]).sum();
            }
        }
    }
}

/// The stacked (x, y) of the points.
pub fn values_into(points: &[Vector3<f64>], out: &mut nalgebra::DVector<f64>) {
    for (k, p) in points.iter().enumerate() {
        out[2 * k] = p.x;
        out[2 * k + 1] = p.y;
    }
}
