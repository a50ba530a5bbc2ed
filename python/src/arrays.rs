//! numpy ⇄ nalgebra, and the errors of the crate as Python exceptions.

use nalgebra::{DMatrix, DVector};
use numpy::ndarray::{Array1, Array2};
use numpy::{AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayLike1, PyArrayLike2, PyArrayLikeDyn};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyFloat;

/// A 1-D array-like of floats (a list, a tuple, an array of any numeric dtype).
pub type Vector<'py> = PyArrayLike1<'py, f64, AllowTypeChange>;
/// A 2-D array-like of floats.
pub type Matrix<'py> = PyArrayLike2<'py, f64, AllowTypeChange>;

/// The error's message, unchanged, as a `ValueError`.
pub fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

pub fn vector(array: &Vector<'_>) -> DVector<f64> {
    let view = array.as_array();
    DVector::from_iterator(view.len(), view.iter().copied())
}

pub fn matrix(array: &Matrix<'_>) -> DMatrix<f64> {
    let view = array.as_array();
    let (rows, columns) = view.dim();
    DMatrix::from_fn(rows, columns, |r, c| view[[r, c]])
}

pub fn to_vector<'py>(py: Python<'py>, values: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, values)
}

pub fn to_matrix<'py>(py: Python<'py>, m: &DMatrix<f64>) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((m.nrows(), m.ncols()), |(r, c)| m[(r, c)]).into_pyarray(py)
}

/// Rows of equal length as a 2-D array (`columns` columns, also when there is no row).
pub fn rows_to_matrix<'py>(py: Python<'py>, rows: &[Vec<f64>], columns: usize) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((rows.len(), columns), |(r, c)| rows[r][c]).into_pyarray(py)
}

pub fn column<'py>(py: Python<'py>, values: impl Iterator<Item = f64>) -> Bound<'py, PyArray1<f64>> {
    values.collect::<Array1<f64>>().into_pyarray(py)
}

/// `f` of a float (a float back) or elementwise of an array-like (an array of its shape back).
pub fn elementwise<'py>(s: &Bound<'py, PyAny>, f: impl Fn(f64) -> f64) -> PyResult<Bound<'py, PyAny>> {
    let py = s.py();
    if s.is_instance_of::<PyFloat>() || s.extract::<i64>().is_ok() {
        return Ok(PyFloat::new(py, f(s.extract::<f64>()?)).into_any());
    }
    let array: PyArrayLikeDyn<'py, f64, AllowTypeChange> = s.extract()?;
    Ok(array.as_array().mapv(f).into_pyarray(py).into_any())
}

/// An enum of the crate from its name as the crate's files spell it (`"generic"`, `"minimal"`…),
/// with serde's message naming the accepted ones.
pub fn parse_name<T: serde::de::DeserializeOwned>(what: &str, name: &str) -> PyResult<T> {
    serde_json::from_value(serde_json::Value::String(name.to_owned()))
        .map_err(|e| PyValueError::new_err(format!("{what}: {e}")))
}

/// The name of an enum of the crate, as its files spell it.
pub fn name_of<T: serde::Serialize>(value: &T) -> String {
    match serde_json::to_value(value) {
        Ok(serde_json::Value::String(name)) => name,
        _ => String::new(),
    }
}
