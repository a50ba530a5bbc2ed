//! Position-based features s = (c*t_c, θu) of §V-A, with ViSP's convention
//! (`vpFeatureTranslation(cdMc)` + `vpFeatureThetaU(cdRc)`): L_3d = [[c*R_c, 0], [0, L_θu]].

use crate::geometry::{pose_to_vector, Pose};
use nalgebra::{DMatrix, Matrix3, Matrix6, Vector3, Vector6};

/// s_3d = (c*t_c, θu of c*R_c) from c*Mc, the current camera pose in the desired one.
pub fn features(cd_m_c: &Pose) -> Vector6<f64> {
    Vector6::from_row_slice(&pose_to_vector(cd_m_c))
}

/// L_θu = I + θ/2 \[u\]× + (1 − sinc θ / sinc²(θ/2)) \[u\]×², from θu (ViSP's `vpFeatureThetaU`, cdRc).
pub fn theta_u_interaction(theta_u: &Vector3<f64>) -> Matrix3<f64> {
    let theta = theta_u.norm();
    let mut l = Matrix3::identity();
    if theta > 1e-12 {
        let u = theta_u / theta;
        let ux = u.cross_matrix();
        let sinc = |x: f64| x.sin() / x;
        l += ux * (theta / 2.0) + ux * ux * (1.0 - sinc(theta) / sinc(theta / 2.0).powi(2));
    }
    l
}

/// L_3d (§V-A), block diagonal: translation rows `c*R_c`, rotation rows `L_θu`.
pub fn interaction(cd_m_c: &Pose) -> Matrix6<f64> {
    let s = features(cd_m_c);
    let mut l = Matrix6::zeros();
    l.fixed_view_mut::<3, 3>(0, 0).copy_from(cd_m_c.rotation.to_rotation_matrix().matrix());
    l.fixed_view_mut::<3, 3>(3, 3).copy_from(&theta_u_interaction(&s.fixed_rows::<3>(3).into_owned()));
    l
}

/// L_3d at s* = 0 (c*Mc = I): the identity.
pub fn desired_interaction() -> Matrix6<f64> {
    Matrix6::identity()
}

/// Ĵ = L_3d ᶜW_e ᵉJ_q (6 × n) into `out`, with `c_w_j = ᶜW_e ᵉJ_q`.
pub fn jacobian_into(interaction: &Matrix6<f64>, c_w_j: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    if let (6, Some(out)) = (c_w_j.ncols(), out.as_mut_slice().get_mut(..36)) {
        // The usual 6 × 6 case on the stack: a general product costs several times more.
        let product = interaction * nalgebra::Matrix6::from_column_slice(c_w_j.as_slice());
        out.copy_from_slice(product.as_slice());
    } else {
        out.gemm(1.0, interaction, c_w_j, 0.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::pose_from_vector;

    #[test]
    fn translation_rows_give_the_velocity_of_the_camera_in_the_desired_frame() {
        let cd_m_c = pose_from_vector(&[0.1, -0.2, 0.3, 0.2, -0.4, 0.3]);
        let v = Vector6::new(0.01, -0.02, 0.03, 0.02, 0.01, -0.03);
        let dt = 1e-6;
        let delta = pose_from_vector(&[v[0] * dt, v[1] * dt, v[2] * dt, v[3] * dt, v[4] * dt, v[5] * dt]);
        // A camera twist v (in c) moves c*Mc to c*Mc · exp(v dt).
        let numeric = (features(&(cd_m_c * delta)) - features(&cd_m_c)) / dt;
        let analytic = interaction(&cd_m_c) * v;
        assert!((numeric - analytic).norm() < 1e-5, "{numeric} vs {analytic}");
    }
}
