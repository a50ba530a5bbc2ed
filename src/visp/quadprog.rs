//! `vpQuadProg::solveQPi`: least squares under linear inequalities.

use super::error::{call, Result, VispError};
use nalgebra::{DMatrix, DVector};
use visp_sys as sys;

/// Solves min ‖Q x − r‖² subject to C x ≤ d; `None` when ViSP finds the constraints infeasible.
pub fn solve_qpi(
    q: &DMatrix<f64>,
    r: &DVector<f64>,
    c: &DMatrix<f64>,
    d: &DVector<f64>,
) -> Result<Option<DVector<f64>>> {
    const CALL: &str = "vpQuadProg::solveQPi";
    if q.nrows() != r.len() || c.nrows() != d.len() || (c.nrows() > 0 && c.ncols() != q.ncols()) {
        return Err(VispError::invalid(
            CALL,
            format!(
                "sizes do not agree: Q {}x{}, r {}, C {}x{}, d {}",
                q.nrows(),
                q.ncols(),
                r.len(),
                c.nrows(),
                c.ncols(),
                d.len()
            ),
        ));
    }
    // nalgebra is column-major; the shim takes row-major.
    let q_rows: Vec<f64> = q.transpose().iter().copied().collect();
    let c_rows: Vec<f64> = c.transpose().iter().copied().collect();
    let mut x = DVector::zeros(q.ncols());
    let mut feasible = 0;
    call(CALL, |e| unsafe {
        sys::vs_quadprog_solve_qpi(
            q_rows.as_ptr(),
            r.as_ptr(),
            q.nrows(),
            q.ncols(),
            c_rows.as_ptr(),
            d.as_ptr(),
            c.nrows(),
            x.as_mut_ptr(),
            &mut feasible,
            e,
        )
    })?;
    Ok((feasible != 0).then_some(x))
}
