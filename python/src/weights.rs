//! The weight functions of each equation, on floats or elementwise on arrays.

use crate::arrays::{elementwise, matrix, parse_name, to_matrix, to_vector, value_error, vector, Matrix, Vector};
use crate::control::Limits;
use constrained_servo::control::weights::{self, AdaptiveGain, BandReading, Progress};
use constrained_servo::control::{control_law as law_of, RankSettings, RankStatus, Weighting};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

pub fn register(module: &Bound<'_, PyModule>) -> PyResult<()> {
    module.add_function(wrap_pyfunction!(generic_weight, module)?)?;
    module.add_function(wrap_pyfunction!(injection, module)?)?;
    module.add_function(wrap_pyfunction!(band_sigmoid, module)?)?;
    module.add_function(wrap_pyfunction!(constraint_weight, module)?)?;
    module.add_function(wrap_pyfunction!(minimal_weight, module)?)?;
    module.add_function(wrap_pyfunction!(minimal_coefficients, module)?)?;
    module.add_function(wrap_pyfunction!(minimal_weight_at, module)?)?;
    module.add_function(wrap_pyfunction!(adjugate_symmetric, module)?)?;
    module.add_function(wrap_pyfunction!(progress, module)?)?;
    module.add_function(wrap_pyfunction!(adaptive_gain, module)?)?;
    module.add_function(wrap_pyfunction!(control_law, module)?)?;
    module.add_class::<Escape>()?;
    Ok(())
}

fn band_of(band: &str) -> PyResult<BandReading> {
    parse_name("band", band)
}

/// The controller's default saturation of every constraint weight.
fn default_max_weight() -> f64 {
    constrained_servo::control::ControllerSettings::default().max_weight
}

/// eq 12: h(s) = (s − s^s⁺)/(s⁺ − s) above the safe interval, (s^s⁻ − s)/(s − s⁻) below it, 0 in
/// it; saturated at `max_weight` (at and beyond the bounds). `s` a float or an array.
#[pyfunction]
#[pyo3(signature = (s, limits, max_weight = None))]
fn generic_weight<'py>(s: &Bound<'py, PyAny>, limits: &Limits, max_weight: Option<f64>) -> PyResult<Bound<'py, PyAny>> {
    let max_weight = max_weight.unwrap_or_else(default_max_weight);
    elementwise(s, |s| weights::generic_weight(s, &limits.0, max_weight))
}

/// eq 44: the injection μ(s), 0 at the safe limits s^s, 1 at the activation limits s^a, C^∞
/// between; `band` "normalised" (default, Fig. 3's curve) or "literal". `s` a float or an array.
#[pyfunction]
#[pyo3(signature = (s, limits, band = "normalised"))]
fn injection<'py>(s: &Bound<'py, PyAny>, limits: &Limits, band: &str) -> PyResult<Bound<'py, PyAny>> {
    let band = band_of(band)?;
    elementwise(s, |s| weights::injection(s, &limits.0, band))
}

/// The sigmoid of eq 44 and eq 49, ½(1 + tanh(1/(w − x) − 1/x)), 0 at x ≤ 0, 1 at x ≥ w.
#[pyfunction]
#[pyo3(signature = (x, w, band = "normalised"))]
fn band_sigmoid<'py>(x: &Bound<'py, PyAny>, w: f64, band: &str) -> PyResult<Bound<'py, PyAny>> {
    let band = band_of(band)?;
    elementwise(x, |x| weights::band_sigmoid(x, w, band))
}

/// §III-C5: the constraint weight hᶜ. With "minimal", μ(s) h^min (eq 43, 44) inside
/// [s^a⁻, s^a⁺] and eq 12 outside; with "generic", eq 12. `h_min` is eq 42's (None counts as 0).
#[pyfunction]
#[pyo3(signature = (s, limits, weighting, h_min = None, max_weight = None, band = "normalised"))]
fn constraint_weight<'py>(
    s: &Bound<'py, PyAny>,
    limits: &Limits,
    weighting: &str,
    h_min: Option<f64>,
    max_weight: Option<f64>,
    band: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let weighting: Weighting = parse_name("weighting", weighting)?;
    let band = band_of(band)?;
    let max_weight = max_weight.unwrap_or_else(default_max_weight);
    elementwise(s, |s| weights::constraint_weight(s, &limits.0, weighting, h_min, max_weight, band))
}

/// eq 42: h^min = sqrt(c / a) when c and a share their sign (C1, approaching the bound), 0
/// otherwise (C2).
#[pyfunction]
fn minimal_weight(c: f64, a: f64) -> f64 {
    weights::minimal_weight(c, a)
}

/// eq 39 and eq 42 from A = adj(Ĵᵀ H² Ĵ) (n × n), the row J_i (n), Σ_{j≠i} h_j² J_jᵀ e_j (n) and
/// e_i: returns (c_i, a_i, h_i^min).
#[pyfunction]
fn minimal_coefficients(
    row: Vector<'_>,
    adjugate: Matrix<'_>,
    others: Vector<'_>,
    error: f64,
) -> PyResult<(f64, f64, f64)> {
    let (row, adjugate, others) = (vector(&row), matrix(&adjugate), vector(&others));
    let n = row.len();
    if adjugate.shape() != (n, n) || others.len() != n {
        return Err(value_error(format!(
            "row has {n} columns: adjugate must be {n} × {n} (is {} × {}), others of length {n} (is {})",
            adjugate.nrows(),
            adjugate.ncols(),
            others.len()
        )));
    }
    let w = weights::minimal_coefficients(&row, &adjugate, &others, error);
    Ok((w.c, w.a, w.value))
}

/// eq 39 and eq 42 for row `i` of a weighted system (Ĵ m × n, h m, e m): (c_i, a_i, h_i^min),
/// with A = adj(Ĵᵀ H² Ĵ) (which does not depend on h_i, §III-C2).
#[pyfunction]
fn minimal_weight_at(
    jacobian: Matrix<'_>,
    weights: Vector<'_>,
    error: Vector<'_>,
    i: usize,
) -> PyResult<(f64, f64, f64)> {
    let (jacobian, h, e) = (matrix(&jacobian), vector(&weights), vector(&error));
    let m = jacobian.nrows();
    if h.len() != m || e.len() != m {
        return Err(value_error(format!(
            "jacobian has {m} rows: weights and error need {m} values (have {} and {})",
            h.len(),
            e.len()
        )));
    }
    if i >= m {
        return Err(value_error(format!("row {i} out of the jacobian's {m} rows")));
    }
    let w = weights::minimal_weight_at(&jacobian, &h, &e, i);
    Ok((w.c, w.a, w.value))
}

/// adj(M) of a symmetric matrix (also when M is singular), the A of eq 39.
#[pyfunction]
fn adjugate_symmetric<'py>(py: Python<'py>, m: Matrix<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let m = matrix(&m);
    if m.nrows() != m.ncols() {
        return Err(value_error(format!("a square matrix is needed, not {} × {}", m.nrows(), m.ncols())));
    }
    Ok(to_matrix(py, &weights::adjugate_symmetric(&m)))
}

/// eq 49: the progress parameter ξ(‖e_t‖), 0 for ‖e_t‖ ≤ e0, 1 for ‖e_t‖ ≥ e1, smooth between.
#[pyfunction]
#[pyo3(signature = (task_error_norm, e0, e1, band = "normalised"))]
fn progress<'py>(task_error_norm: &Bound<'py, PyAny>, e0: f64, e1: f64, band: &str) -> PyResult<Bound<'py, PyAny>> {
    let band = band_of(band)?;
    let thresholds = Progress { e0, e1 };
    elementwise(task_error_norm, |x| weights::progress(x, &thresholds, band))
}

/// eq 50: λ(x) = (λ0 − λ∞) exp(−λ'0 x / (λ0 − λ∞)) + λ∞; the paper's (1, 0.1, 0.5) by default.
#[pyfunction]
#[pyo3(signature = (norm, at_zero = None, at_infinity = None, slope_at_zero = None))]
fn adaptive_gain<'py>(
    norm: &Bound<'py, PyAny>,
    at_zero: Option<f64>,
    at_infinity: Option<f64>,
    slope_at_zero: Option<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    let paper = AdaptiveGain::default();
    let gain = AdaptiveGain {
        at_zero: at_zero.unwrap_or(paper.at_zero),
        at_infinity: at_infinity.unwrap_or(paper.at_infinity),
        slope_at_zero: slope_at_zero.unwrap_or(paper.slope_at_zero),
    };
    elementwise(norm, |x| weights::adaptive_gain(x, &gain))
}

/// eq 17: q̇ = −λ (H Ĵ)⁺ H e with H = diag(`weights`), Ĵ m × n. When H Ĵ is rank-deficient
/// (σ_min < `rank_tolerance` σ_max), damped least squares with δ = `damping` σ_max.
/// Returns (q̇, rank) with rank None when H Ĵ has full column rank.
#[pyfunction]
#[pyo3(signature = (jacobian, weights, error, gain, rank_tolerance = None, damping = None))]
fn control_law<'py>(
    py: Python<'py>,
    jacobian: Matrix<'py>,
    weights: Vector<'py>,
    error: Vector<'py>,
    gain: f64,
    rank_tolerance: Option<f64>,
    damping: Option<f64>,
) -> PyResult<(Bound<'py, PyArray1<f64>>, Option<usize>)> {
    let (jacobian, h, e) = (matrix(&jacobian), vector(&weights), vector(&error));
    let m = jacobian.nrows();
    if h.len() != m || e.len() != m {
        return Err(value_error(format!(
            "jacobian has {m} rows: weights and error need {m} values (have {} and {})",
            h.len(),
            e.len()
        )));
    }
    let paper = RankSettings::default();
    let rank = RankSettings {
        tolerance: rank_tolerance.unwrap_or(paper.tolerance),
        damping: damping.unwrap_or(paper.damping),
    };
    let solution = law_of(&jacobian, &h, &e, gain, &rank);
    let deficient = match solution.rank {
        RankStatus::Full { .. } => None,
        RankStatus::Deficient { rank, .. } => Some(rank),
    };
    Ok((to_vector(py, solution.q_dot.as_slice()), deficient))
}

/// Algorithm 1: the escape factor α multiplying the constraint weights, with α⁺ = `increase`,
/// α⁻ = `decrease` and eq 46's local-minimum thresholds v_ε, e_ε (the paper's by default).
#[pyclass(module = "constrained_servo")]
pub struct Escape(weights::Escape);

#[pymethods]
impl Escape {
    #[new]
    #[pyo3(signature = (*, enabled = true, increase = None, decrease = None, velocity_threshold = None, error_threshold = None))]
    fn new(
        enabled: bool,
        increase: Option<f64>,
        decrease: Option<f64>,
        velocity_threshold: Option<f64>,
        error_threshold: Option<f64>,
    ) -> Self {
        let paper = weights::EscapeSettings::default();
        Escape(weights::Escape::new(weights::EscapeSettings {
            enabled,
            increase: increase.unwrap_or(paper.increase),
            decrease: decrease.unwrap_or(paper.decrease),
            velocity_threshold: velocity_threshold.unwrap_or(paper.velocity_threshold),
            error_threshold: error_threshold.unwrap_or(paper.error_threshold),
            ..paper
        }))
    }

    /// α
    #[getter]
    fn alpha(&self) -> f64 {
        self.0.alpha
    }

    /// eq 46: a local minimum is ‖v‖ < v_ε with ‖H e‖ > e_ε.
    fn is_local_minimum(&self, velocity_norm: f64, weighted_error_norm: f64) -> bool {
        self.0.is_local_minimum(velocity_norm, weighted_error_norm)
    }

    /// One pass of Algorithm 1: α ← α⁺ α in a local minimum, else α ← 1 + α⁻ (α − 1). Returns
    /// whether a local minimum was detected.
    fn update(&mut self, velocity_norm: f64, weighted_error_norm: f64) -> bool {
        self.0.update(velocity_norm, weighted_error_norm)
    }
}
