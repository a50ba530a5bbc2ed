use nalgebra::{DMatrix, DVector, SymmetricEigen};

/// The coefficients of eq 39 and the minimal weight of eq 42 for one feature.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MinimalWeight {
    /// c_i = −J_i A J_īᵀ H_ī² e_ī
    pub c: f64,
    /// a_i = J_i A J_iᵀ e_i
    pub a: f64,
    /// h_i^min
    pub value: f64,
}

/// eq 42: h^min = sqrt(c/a) when c and a share their sign (C1, approaching the bound), 0 otherwise
/// (C2, self-avoidance).
pub fn minimal_weight(c: f64, a: f64) -> f64 {
    let ratio = c / a;
    if ratio > 0.0 && ratio.is_finite() {
        ratio.sqrt()
    } else {
        0.0
    }
}

/// eq 39 from `adjugate` = A = adj(Ĵᵀ H² Ĵ) (J_i A does not depend on h_i, §III-C2, so any value
/// of h_i may be in it), the row `row` = J_i, `others` = Σ_{j≠i} h_j² J_jᵀ e_j and `error` = e_i.
pub fn minimal_coefficients(
    row: &DVector<f64>,
    adjugate: &DMatrix<f64>,
    others: &DVector<f64>,
    error: f64,
) -> MinimalWeight {
    let w = adjugate * row;
    let c = -w.dot(others);
    let a = row.dot(&w) * error;
    MinimalWeight { c, a, value: minimal_weight(c, a) }
}

/// adj(M) of a symmetric matrix without cofactors. Well-conditioned positive definite M (the
/// usual Ĵᵀ H² Ĵ): adj(M) = det(M) M⁻¹ by Cholesky. Otherwise M = V Λ Vᵀ gives
/// adj(M) = V diag(Π_{j≠k} λ_j) Vᵀ (adj(V) = det(V) Vᵀ for orthogonal V), valid when M is singular.
pub fn adjugate_symmetric(m: &DMatrix<f64>) -> DMatrix<f64> {
    if let Some(cholesky) = m.clone().cholesky() {
        let diagonal = cholesky.l_dirty().diagonal();
        let (low, high) = (diagonal.min(), diagonal.max());
        if low > 1e-6 * high {
            let det = diagonal.iter().map(|d| d * d).product::<f64>();
            return cholesky.inverse() * det;
        }
    }
    let eigen = SymmetricEigen::new(m.clone());
    let n = m.nrows();
    let products = DVector::from_fn(n, |k, _| (0..n).filter(|&j| j != k).map(|j| eigen.eigenvalues[j]).product());
    &eigen.eigenvectors * DMatrix::from_diagonal(&products) * eigen.eigenvectors.transpose()
}

/// h_i^min for row `i` of a weighted system (Ĵ, h, e): eq 39 and eq 42 with A = adj(Ĵᵀ H² Ĵ).
pub fn minimal_weight_at(
    jacobian: &DMatrix<f64>,
    weights: &DVector<f64>,
    error: &DVector<f64>,
    i: usize,
) -> MinimalWeight {
    let h2 = weights.component_mul(weights);
    let weighted = DMatrix::from_fn(jacobian.nrows(), jacobian.ncols(), |r, c| h2[r] * jacobian[(r, c)]);
    let normal = jacobian.transpose() * &weighted;
    let row = jacobian.row(i).transpose();
    let others = weighted.transpose() * error - &row * (h2[i] * error[i]);
    minimal_coefficients(&row, &adjugate_symmetric(&normal), &others, error[i])
}
