//! Limits, feature groups, the controller and its step output.

use crate::arrays::{matrix, name_of, parse_name, to_matrix, to_vector, value_error, vector, Matrix, Vector};
use constrained_servo::control::config::{ControllerConfig, GainConfig};
use constrained_servo::control::weights::Progress;
use constrained_servo::control::{self as law, RankStatus, Weighting};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

pub fn register(module: &Bound<'_, PyModule>) -> PyResult<()> {
    module.add_class::<Limits>()?;
    module.add_class::<FeatureGroup>()?;
    module.add_class::<Controller>()?;
    module.add_class::<StepOutput>()?;
    module.add_class::<GroupOutput>()?;
    module.add_class::<MinimalRow>()?;
    module.add_function(wrap_pyfunction!(limits_from_ratios, module)?)?;
    Ok(())
}

/// Thresholds of one constrained feature: physical bounds [s⁻, s⁺], activation interval
/// [s^a⁻, s^a⁺] (eq 41) and safe interval [s^s⁻, s^s⁺] (eq 11), ordered
/// lower ≤ activation_lower ≤ safe_lower ≤ safe_upper ≤ activation_upper ≤ upper, lower < upper.
/// A one-sided constraint has its three upper thresholds at +inf. Raises ValueError otherwise.
#[pyclass(frozen, eq, from_py_object, module = "constrained_servo")]
#[derive(Clone, PartialEq)]
pub struct Limits(pub law::Limits);

#[pymethods]
impl Limits {
    #[new]
    fn new(
        lower: f64,
        activation_lower: f64,
        safe_lower: f64,
        safe_upper: f64,
        activation_upper: f64,
        upper: f64,
    ) -> PyResult<Self> {
        law::Limits::new(lower, activation_lower, safe_lower, safe_upper, activation_upper, upper)
            .map(Limits)
            .map_err(value_error)
    }

    /// eq 11 and eq 41: the safe and activation intervals from the ratios 0 ≤ ρᵃ ≤ ρ ≤ 0.5 of the
    /// span s⁺ − s⁻.
    #[staticmethod]
    #[pyo3(signature = (lower, upper, rho, rho_a = 0.0))]
    fn from_ratios(lower: f64, upper: f64, rho: f64, rho_a: f64) -> PyResult<Self> {
        law::Limits::from_ratios(lower, upper, rho, rho_a).map(Limits).map_err(value_error)
    }

    /// A lower bound only (s ≥ s⁻), activation and safe values given directly (§III-C4: d⁻ = 0,
    /// dᵃ, dˢ).
    #[staticmethod]
    fn lower_only(lower: f64, activation: f64, safe: f64) -> PyResult<Self> {
        law::Limits::lower_only(lower, activation, safe).map(Limits).map_err(value_error)
    }

    #[getter]
    fn lower(&self) -> f64 {
        self.0.lower
    }
    #[getter]
    fn activation_lower(&self) -> f64 {
        self.0.activation_lower
    }
    #[getter]
    fn safe_lower(&self) -> f64 {
        self.0.safe_lower
    }
    #[getter]
    fn safe_upper(&self) -> f64 {
        self.0.safe_upper
    }
    #[getter]
    fn activation_upper(&self) -> f64 {
        self.0.activation_upper
    }
    #[getter]
    fn upper(&self) -> f64 {
        self.0.upper
    }

    /// Distance to the nearest physical bound, negative beyond it.
    fn margin(&self, s: f64) -> f64 {
        self.0.margin(s)
    }

    /// At or beyond a physical bound.
    fn violated(&self, s: f64) -> bool {
        self.0.violated(s)
    }

    /// Inside the activation interval [s^a⁻, s^a⁺], where the minimal weight applies (§III-C5).
    fn in_activation(&self, s: f64) -> bool {
        self.0.in_activation(s)
    }

    fn __repr__(&self) -> String {
        let l = &self.0;
        format!(
            "Limits({}, {}, {}, {}, {}, {})",
            py_float(l.lower),
            py_float(l.activation_lower),
            py_float(l.safe_lower),
            py_float(l.safe_upper),
            py_float(l.activation_upper),
            py_float(l.upper)
        )
    }
}

/// A float as Python spells it (`inf`, `1.0`).
fn py_float(x: f64) -> String {
    if x.is_infinite() {
        if x > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        }
    } else {
        format!("{x:?}")
    }
}

/// eq 11 and eq 41 for every row: one Limits per (s⁻, s⁺) row of `bounds` (m × 2).
#[pyfunction]
#[pyo3(signature = (bounds, rho, rho_a = 0.0))]
fn limits_from_ratios(bounds: Matrix<'_>, rho: f64, rho_a: f64) -> PyResult<Vec<Limits>> {
    let bounds = matrix(&bounds);
    if bounds.ncols() != 2 {
        return Err(value_error(format!("bounds: {} columns, expected 2 (s⁻, s⁺)", bounds.ncols())));
    }
    bounds
        .row_iter()
        .map(|row| law::Limits::from_ratios(row[0], row[1], rho, rho_a).map(Limits).map_err(value_error))
        .collect()
}

/// One sensor's features, or the joints: m rows over n joint columns.
///
/// `value` s and `desired` s* (m), `jacobian` Ĵ = L ⁱW_e ᵉJ_q (m × n, eq 6). Without `limits` a
/// task group (hᵗ = 1); with `limits` (one Limits per row, or one for every row) a constraint
/// (hᵗ = 0, §II-B2) weighted by `weighting`: "generic" (eq 12) or "minimal" (§III-C5, eq 39–44).
/// `task_weight` overrides hᵗ (eq 9); `progress` lets ξ (eq 49) fade the constraint weights;
/// `desired_jacobian` is Ĵ at s* (§III-A a). Sizes are checked by Controller.step.
#[pyclass(module = "constrained_servo")]
#[derive(Clone)]
pub struct FeatureGroup(pub law::FeatureGroup);

#[pymethods]
impl FeatureGroup {
    #[new]
    #[pyo3(signature = (name, value, desired, jacobian, limits = None, weighting = "generic", task_weight = None, progress = false, desired_jacobian = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        name: String,
        value: Vector<'_>,
        desired: Vector<'_>,
        jacobian: Matrix<'_>,
        limits: Option<&Bound<'_, PyAny>>,
        weighting: &str,
        task_weight: Option<f64>,
        progress: bool,
        desired_jacobian: Option<Matrix<'_>>,
    ) -> PyResult<Self> {
        let weighting: Weighting = parse_name("weighting", weighting)?;
        let mut group = law::FeatureGroup::task(name, vector(&value), vector(&desired), matrix(&jacobian));
        if let Some(limits) = limits {
            let limits: Vec<law::Limits> = match limits.extract::<Limits>() {
                Ok(one) => vec![one.0; group.rows()],
                Err(_) => limits.extract::<Vec<Limits>>()?.into_iter().map(|l| l.0).collect(),
            };
            group = group.constrained(limits, weighting);
        }
        if let Some(h) = task_weight {
            group.task_weight = h;
        }
        group.progress = progress;
        group.desired_jacobian = desired_jacobian.map(|d| matrix(&d));
        Ok(FeatureGroup(group))
    }

    #[getter]
    fn name(&self) -> &str {
        &self.0.name
    }
    /// s
    #[getter]
    fn value<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_vector(py, self.0.value.as_slice())
    }
    #[setter(value)]
    fn set_value(&mut self, value: Vector<'_>) {
        self.0.value = vector(&value);
    }
    /// s*
    #[getter]
    fn desired<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_vector(py, self.0.desired.as_slice())
    }
    #[setter(desired)]
    fn set_desired(&mut self, desired: Vector<'_>) {
        self.0.desired = vector(&desired);
    }
    /// Ĵ (m × n)
    #[getter]
    fn jacobian<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_matrix(py, &self.0.jacobian)
    }
    #[setter(jacobian)]
    fn set_jacobian(&mut self, jacobian: Matrix<'_>) {
        self.0.jacobian = matrix(&jacobian);
    }
    /// e = s − s*
    #[getter]
    fn error<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_vector(py, self.0.error().as_slice())
    }
    /// hᵗ (eq 9)
    #[getter]
    fn task_weight(&self) -> f64 {
        self.0.task_weight
    }
    #[getter]
    fn progress(&self) -> bool {
        self.0.progress
    }
    /// The limits of each row, None for a task group.
    #[getter]
    fn limits(&self) -> Option<Vec<Limits>> {
        self.0.constraint.as_ref().map(|c| c.limits.iter().copied().map(Limits).collect())
    }
    /// "generic" or "minimal", None for a task group.
    #[getter]
    fn weighting(&self) -> Option<String> {
        self.0.constraint.as_ref().map(|c| name_of(&c.weighting))
    }
    #[getter]
    fn rows(&self) -> usize {
        self.0.rows()
    }
    #[getter]
    fn joints(&self) -> usize {
        self.0.jacobian.ncols()
    }

    fn __repr__(&self) -> String {
        let kind = self.weighting().map_or("task".to_owned(), |w| format!("constraint, {w}"));
        format!("FeatureGroup({:?}, {} × {}, {kind})", self.0.name, self.0.rows(), self.joints())
    }
}

/// The weighted multi-sensor controller: weights (eq 9–12, 39–44, 49), Algorithm 1 (eq 46),
/// the gain (eq 50) and the law q̇ = −λ (H Ĵ)⁺ H e (eq 17).
///
/// Every setting defaults to the paper's (the crate's ControllerSettings::default()):
/// `gain` a constant λ (None: the adaptive gain of eq 50 with `adaptive_gain` = (λ0, λ∞, λ'0),
/// (1, 0.1, 0.5)); `interaction` "current" | "desired" | "mean" (§III-A a); `escape` enables
/// Algorithm 1 with α⁺ = `escape_increase`, α⁻ = `escape_decrease` and eq 46's thresholds
/// `velocity_threshold` v_ε (on ‖q̇‖, or ‖ᵉJ_e q̇‖ with `stall_velocity` = "effector") and
/// `error_threshold` e_ε (on ‖H e‖); `progress` = (e0, e1) of eq 49; `max_weight` saturates every
/// constraint weight; `rank_tolerance`, `damping` the damped least squares when H Ĵ is
/// rank-deficient; `gain_norm` "largest_constraint_weight" | "constraint_frobenius" |
/// "whole_matrix" (eq 50's norm); `activation_step` "generic" | "at_least_minimal" (§III-C5);
/// `band` "normalised" | "literal" (eq 44, 49). Invalid values raise ValueError naming the field.
#[pyclass(module = "constrained_servo")]
pub struct Controller(law::Controller);

#[pymethods]
impl Controller {
    #[new]
    #[pyo3(signature = (*, gain = None, adaptive_gain = None, interaction = None, escape = None, escape_increase = None, escape_decrease = None, velocity_threshold = None, error_threshold = None, stall_velocity = None, progress = None, max_weight = None, rank_tolerance = None, damping = None, gain_norm = None, activation_step = None, band = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        gain: Option<f64>,
        adaptive_gain: Option<(f64, f64, f64)>,
        interaction: Option<&str>,
        escape: Option<bool>,
        escape_increase: Option<f64>,
        escape_decrease: Option<f64>,
        velocity_threshold: Option<f64>,
        error_threshold: Option<f64>,
        stall_velocity: Option<&str>,
        progress: Option<(f64, f64)>,
        max_weight: Option<f64>,
        rank_tolerance: Option<f64>,
        damping: Option<f64>,
        gain_norm: Option<&str>,
        activation_step: Option<&str>,
        band: Option<&str>,
    ) -> PyResult<Self> {
        let mut config = ControllerConfig::default();
        if adaptive_gain.is_some() && gain.is_some() {
            return Err(value_error("give either `gain` (a constant λ) or `adaptive_gain` (eq 50), not both"));
        }
        config.gain = match (gain, adaptive_gain) {
            (Some(constant), _) => GainConfig { adaptive: false, constant, ..config.gain },
            (None, Some((at_zero, at_infinity, slope_at_zero))) => {
                GainConfig { adaptive: true, at_zero, at_infinity, slope_at_zero, ..config.gain }
            }
            (None, None) => config.gain,
        };
        if let Some(name) = interaction {
            config.interaction = parse_name("interaction", name)?;
        }
        let e = &mut config.escape;
        e.enabled = escape.unwrap_or(e.enabled);
        e.increase = escape_increase.unwrap_or(e.increase);
        e.decrease = escape_decrease.unwrap_or(e.decrease);
        e.velocity_threshold = velocity_threshold.unwrap_or(e.velocity_threshold);
        e.error_threshold = error_threshold.unwrap_or(e.error_threshold);
        if let Some(name) = stall_velocity {
            e.velocity = parse_name("stall_velocity", name)?;
        }
        if let Some((e0, e1)) = progress {
            config.progress = Some(Progress { e0, e1 });
        }
        config.max_weight = max_weight.unwrap_or(config.max_weight);
        config.rank_tolerance = rank_tolerance.unwrap_or(config.rank_tolerance);
        config.damping = damping.unwrap_or(config.damping);
        if let Some(name) = gain_norm {
            config.gain_norm = parse_name("gain_norm", name)?;
        }
        if let Some(name) = activation_step {
            config.activation_step = parse_name("activation_step", name)?;
        }
        if let Some(name) = band {
            config.band = parse_name("band", name)?;
        }
        let settings = config.validate("controller").map_err(value_error)?;
        Ok(Controller(law::Controller::new(settings)))
    }

    /// A controller from a `[controller]` table's TOML text (the fields of the crate's
    /// ControllerConfig, as in a scenario file's `[variants.controller]`).
    #[staticmethod]
    fn from_toml(text: &str) -> PyResult<Self> {
        law::config::parse_controller(text).map(|s| Controller(law::Controller::new(s))).map_err(value_error)
    }

    /// One control step over `groups` (all with the same number n of joint columns): the
    /// weights of every row (eq 9–12, 39–44, 49), Algorithm 1, λ (eq 50) and q̇ (eq 17).
    /// Raises ValueError on inconsistent sizes or non-finite inputs, naming the group and row.
    fn step(&mut self, py: Python<'_>, groups: Vec<PyRef<'_, FeatureGroup>>) -> PyResult<StepOutput> {
        let groups: Vec<law::FeatureGroup> = groups.iter().map(|g| g.0.clone()).collect();
        let step = self.0.step(&groups).map_err(value_error)?;
        StepOutput::new(py, &groups, step)
    }

    /// The current escape factor α of Algorithm 1.
    #[getter]
    fn alpha(&self) -> f64 {
        self.0.alpha()
    }

    /// ᵉJ_e (6 × n) for eq 46's ‖v_e‖ with `stall_velocity="effector"`.
    fn set_effector_jacobian(&mut self, e_j_e: Matrix<'_>) {
        self.0.set_effector_jacobian(&matrix(&e_j_e));
    }
}

/// A minimal weight computed at a step for row `row` of its group: μ(s) (eq 44) and the c, a,
/// h^min of eq 39 and eq 42.
#[pyclass(frozen, get_all, module = "constrained_servo")]
#[derive(Clone)]
pub struct MinimalRow {
    pub row: usize,
    pub injection: f64,
    pub c: f64,
    pub a: f64,
    pub h_min: f64,
}

#[pymethods]
impl MinimalRow {
    fn __repr__(&self) -> String {
        format!(
            "MinimalRow(row={}, injection={:?}, c={:?}, a={:?}, h_min={:?})",
            self.row, self.injection, self.c, self.a, self.h_min
        )
    }
}

/// One group's part of a step.
#[pyclass(frozen, module = "constrained_servo")]
pub struct GroupOutput {
    name: String,
    weights: Vec<f64>,
    errors: Vec<f64>,
    /// "safe", "minimal", "generic" or "capped" per row of a constraint group.
    #[pyo3(get)]
    weighting: Vec<String>,
    /// The rows where the injected minimal weight was computed.
    #[pyo3(get)]
    minimal: Vec<MinimalRow>,
}

#[pymethods]
impl GroupOutput {
    #[getter]
    fn name(&self) -> &str {
        &self.name
    }
    /// h = hᵗ + α ξ hᶜ as applied (eq 9).
    #[getter]
    fn weights<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_vector(py, &self.weights)
    }
    /// e = s − s*
    #[getter]
    fn errors<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_vector(py, &self.errors)
    }
}

/// The result of Controller.step.
#[pyclass(frozen, module = "constrained_servo")]
pub struct StepOutput {
    q_dot: Vec<f64>,
    /// λ (eq 50, or the constant gain).
    #[pyo3(get, name = "lambda_")]
    lambda: f64,
    /// α of Algorithm 1.
    #[pyo3(get)]
    alpha: f64,
    /// ξ (eq 49), 1 without progress settings.
    #[pyo3(get)]
    progress: f64,
    groups: Vec<Py<GroupOutput>>,
    /// "full" or "deficient".
    #[pyo3(get)]
    rank: String,
    /// The rank of H Ĵ when deficient, None when full.
    #[pyo3(get)]
    rank_deficient_at: Option<usize>,
    /// A bound on σ_max / σ_min of H Ĵ.
    #[pyo3(get)]
    condition: f64,
    /// (group index, row, value, margin) of each feature at or beyond its bound.
    #[pyo3(get)]
    crossings: Vec<(usize, usize, f64, f64)>,
    /// ‖H e‖
    #[pyo3(get)]
    weighted_error_norm: f64,
    /// ‖e_t‖ over the groups with hᵗ > 0.
    #[pyo3(get)]
    task_error_norm: f64,
    /// eq 46 held.
    #[pyo3(get)]
    local_minimum: bool,
}

impl StepOutput {
    fn new(py: Python<'_>, groups: &[law::FeatureGroup], step: law::StepOutput) -> PyResult<Self> {
        let (rank, rank_deficient_at, condition) = match step.rank {
            RankStatus::Full { condition } => ("full", None, condition),
            RankStatus::Deficient { rank, condition } => ("deficient", Some(rank), condition),
        };
        let groups = groups
            .iter()
            .zip(step.groups)
            .map(|(group, out)| {
                Py::new(
                    py,
                    GroupOutput {
                        name: group.name.clone(),
                        weights: out.weights.as_slice().to_vec(),
                        errors: out.errors.as_slice().to_vec(),
                        weighting: out.weighting.iter().map(name_of).collect(),
                        minimal: out.minimal.iter().map(minimal_row).collect(),
                    },
                )
            })
            .collect::<PyResult<_>>()?;
        Ok(StepOutput {
            q_dot: step.q_dot.as_slice().to_vec(),
            lambda: step.lambda,
            alpha: step.alpha,
            progress: step.progress,
            groups,
            rank: rank.to_owned(),
            rank_deficient_at,
            condition,
            crossings: step.crossings.iter().map(|c| (c.group, c.row, c.value, c.margin)).collect(),
            weighted_error_norm: step.weighted_error_norm,
            task_error_norm: step.task_error_norm,
            local_minimum: step.local_minimum,
        })
    }
}

pub fn minimal_row(m: &law::MinimalRow) -> MinimalRow {
    MinimalRow { row: m.row, injection: m.injection, c: m.weight.c, a: m.weight.a, h_min: m.weight.value }
}

#[pymethods]
impl StepOutput {
    /// q̇ (n), eq 17.
    #[getter]
    fn q_dot<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_vector(py, &self.q_dot)
    }
    /// Per group, in the order given to step.
    #[getter]
    fn groups(&self, py: Python<'_>) -> Vec<Py<GroupOutput>> {
        self.groups.iter().map(|g| g.clone_ref(py)).collect()
    }
    /// The applied weights h of each group, in the order given to step.
    #[getter]
    fn weights<'py>(&self, py: Python<'py>) -> Vec<Bound<'py, PyArray1<f64>>> {
        self.groups.iter().map(|g| to_vector(py, &g.get().weights)).collect()
    }
    fn __repr__(&self) -> String {
        format!(
            "StepOutput(q_dot={:?}, lambda_={:?}, alpha={:?}, rank={:?})",
            self.q_dot, self.lambda, self.alpha, self.rank
        )
    }
}
