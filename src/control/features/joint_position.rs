//! Joint positions as features (joint-limit avoidance, §V-D): s = q, Ĵ = I_n.

use nalgebra::DMatrix;

/// Ĵ = I_n.
pub fn jacobian(joints: usize) -> DMatrix<f64> {
    DMatrix::identity(joints, joints)
}
