//! The 2D point robot of §III-C4 and §IV (Figs 5, 8, 9) and one feature's weight curve (Fig. 6).

use crate::arrays::{column, name_of, rows_to_matrix, to_vector, value_error};
use crate::control::{minimal_row, Limits, MinimalRow};
use constrained_servo::toy::{self, ScenarioError, ToyScenario};
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyOSError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

pub fn register(module: &Bound<'_, PyModule>) -> PyResult<()> {
    module.add_class::<Scenario>()?;
    module.add_class::<ToyRun>()?;
    module.add_class::<WeightCurve>()?;
    Ok(())
}

/// A file that cannot be read is an OSError, a text that does not parse or validate a
/// ValueError, both with the crate's message.
fn scenario_error(e: ScenarioError) -> PyErr {
    match e {
        ScenarioError::Read { .. } => PyOSError::new_err(e.to_string()),
        _ => value_error(e),
    }
}

/// A toy scenario (the TOML files of data/scenarios/toy_*.toml): start, goal, walls (each one
/// distance constraint d ≥ 0 with dᵃ, dˢ, d*), the integration step and the variants to compare.
#[pyclass(frozen, module = "constrained_servo")]
pub struct Scenario(toy::Scenario);

#[pymethods]
impl Scenario {
    /// Reads and validates a scenario file.
    #[staticmethod]
    fn read(path: PathBuf) -> PyResult<Self> {
        toy::Scenario::read(&path).map(Scenario).map_err(scenario_error)
    }

    /// Parses and validates a scenario text.
    #[staticmethod]
    fn parse(text: &str) -> PyResult<Self> {
        toy::Scenario::parse(text).map(Scenario).map_err(scenario_error)
    }

    #[getter]
    fn start<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_vector(py, &self.0.start)
    }
    #[getter]
    fn goal<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_vector(py, &self.0.goal)
    }
    /// The integration step (s).
    #[getter]
    fn dt(&self) -> f64 {
        self.0.dt
    }
    #[getter]
    fn max_iterations(&self) -> usize {
        self.0.max_iterations
    }
    /// Converged when ‖x − x*‖ < tolerance.
    #[getter]
    fn tolerance(&self) -> f64 {
        self.0.tolerance
    }
    /// The walls' limits: d⁻ = 0, dᵃ, dˢ (one-sided).
    #[getter]
    fn limits(&self) -> Limits {
        Limits(self.0.limits)
    }
    /// dᵃ
    #[getter]
    fn activation(&self) -> f64 {
        self.0.constraint.activation
    }
    /// dˢ
    #[getter]
    fn safe(&self) -> f64 {
        self.0.constraint.safe
    }
    /// d*
    #[getter]
    fn desired(&self) -> f64 {
        self.0.constraint.desired
    }
    /// The wall segments, k × 2 × 2: walls[k] = [[x_from, y_from], [x_to, y_to]].
    #[getter]
    fn walls<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray3<f64>>> {
        let nested: Vec<Vec<Vec<f64>>> = self.0.walls.iter().map(|w| vec![w.from.to_vec(), w.to.to_vec()]).collect();
        if nested.is_empty() {
            return Ok(numpy::PyArray3::zeros(py, [0, 2, 2], false));
        }
        numpy::PyArray3::from_vec3(py, &nested).map_err(value_error)
    }
    /// The variants' names, in the file's order.
    #[getter]
    fn variants(&self) -> Vec<String> {
        self.0.variants.iter().map(|v| v.name.clone()).collect()
    }
    /// The title of the trajectory figure, when the scenario reproduces one of the paper's.
    #[getter]
    fn trajectory_title(&self) -> Option<String> {
        self.0.figures.trajectory.clone()
    }
    /// The title of each variant's weight figure.
    #[getter]
    fn weights_title(&self) -> Option<String> {
        self.0.figures.weights.clone()
    }

    /// The goal of `variant` (its own, or the scenario's).
    fn goal_of<'py>(&self, py: Python<'py>, variant: &str) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let v = self.variant(variant)?;
        Ok(to_vector(py, &self.0.goal_of(v)))
    }

    /// "generic" (eq 12) or "minimal" (§III-C5) for `variant`.
    fn weighting_of(&self, variant: &str) -> PyResult<String> {
        Ok(name_of(&self.variant(variant)?.weighting))
    }

    /// Runs `variant` to its end (converged, local minimum, iteration limit), keeping every
    /// iteration: the crate's toy loop, eq 17 with the variant's weighting and settings.
    fn run(&self, py: Python<'_>, variant: &str) -> PyResult<ToyRun> {
        let v = self.variant(variant)?;
        let run = py.detach(|| toy::run(&self.0, v)).map_err(value_error)?;
        Ok(ToyRun::new(variant, self.0.walls.len(), run))
    }

    fn __repr__(&self) -> String {
        format!("Scenario({} walls, variants {:?})", self.0.walls.len(), self.variants())
    }
}

impl Scenario {
    fn variant(&self, name: &str) -> PyResult<&toy::Variant> {
        self.0.variants.iter().find(|v| v.name == name).ok_or_else(|| {
            value_error(format!("no variant `{name}` in the scenario (variants: {})", self.variants().join(", ")))
        })
    }
}

/// One toy run, every iteration kept: arrays over the iterations (n), per wall (n × k).
#[pyclass(frozen, module = "constrained_servo")]
pub struct ToyRun {
    /// The variant's name.
    #[pyo3(get)]
    variant: String,
    /// "converged", "local_minimum" or "max_iterations".
    #[pyo3(get)]
    stop: String,
    final_position: [f64; 2],
    walls: usize,
    position: Vec<Vec<f64>>,
    velocity: Vec<Vec<f64>>,
    distances: Vec<Vec<f64>>,
    wall_weights: Vec<Vec<f64>>,
    lambda: Vec<f64>,
    alpha: Vec<f64>,
    weighted_error_norm: Vec<f64>,
    /// Per iteration, the minimal weights computed (one per wall in its activation interval).
    #[pyo3(get)]
    minimal: Vec<Vec<MinimalRow>>,
}

impl ToyRun {
    fn new(variant: &str, walls: usize, run: toy::ToyRun) -> Self {
        let it = &run.iterations;
        ToyRun {
            variant: variant.to_owned(),
            stop: run.stop.as_str().to_owned(),
            final_position: [run.final_position.x, run.final_position.y],
            walls,
            position: it.iter().map(|i| vec![i.position.x, i.position.y]).collect(),
            velocity: it.iter().map(|i| vec![i.velocity.x, i.velocity.y]).collect(),
            distances: it.iter().map(|i| i.distances.clone()).collect(),
            wall_weights: it.iter().map(|i| i.wall_weights.clone()).collect(),
            lambda: it.iter().map(|i| i.lambda).collect(),
            alpha: it.iter().map(|i| i.alpha).collect(),
            weighted_error_norm: it.iter().map(|i| i.weighted_error_norm).collect(),
            minimal: it.iter().map(|i| i.minimal.iter().map(minimal_row).collect()).collect(),
        }
    }

    /// One value per iteration and wall from the minimal rows, NaN where none was computed.
    fn per_wall(&self, value: impl Fn(&MinimalRow) -> f64) -> Vec<Vec<f64>> {
        self.minimal
            .iter()
            .map(|rows| {
                let mut out = vec![f64::NAN; self.walls];
                for m in rows {
                    out[m.row] = value(m);
                }
                out
            })
            .collect()
    }
}

#[pymethods]
impl ToyRun {
    /// The number of iterations.
    #[getter]
    fn iterations(&self) -> usize {
        self.position.len()
    }
    /// The last position observed.
    #[getter]
    fn final_position<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_vector(py, &self.final_position)
    }
    /// x = (x, y) at each iteration (n × 2).
    #[getter]
    fn position<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows_to_matrix(py, &self.position, 2)
    }
    /// q̇ = v (n × 2), eq 17.
    #[getter]
    fn velocity<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows_to_matrix(py, &self.velocity, 2)
    }
    /// Signed distance to each wall, negative beyond it (n × k).
    #[getter]
    fn distances<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows_to_matrix(py, &self.distances, self.walls)
    }
    /// The applied weight h of each wall (n × k).
    #[getter]
    fn wall_weights<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows_to_matrix(py, &self.wall_weights, self.walls)
    }
    /// λ (n).
    #[getter]
    fn lambda_<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_vector(py, &self.lambda)
    }
    /// α (n).
    #[getter]
    fn alpha<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_vector(py, &self.alpha)
    }
    /// ‖H e‖ (n).
    #[getter]
    fn weighted_error_norm<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_vector(py, &self.weighted_error_norm)
    }
    /// μ (eq 44) per wall (n × k), NaN where no minimal weight was computed.
    #[getter]
    fn injection<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows_to_matrix(py, &self.per_wall(|m| m.injection), self.walls)
    }
    /// h^min (eq 42) per wall (n × k), NaN where none was computed.
    #[getter]
    fn h_min<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows_to_matrix(py, &self.per_wall(|m| m.h_min), self.walls)
    }

    /// Every series as a dict of 1-D arrays, ready for pandas.DataFrame: iteration, x, y, vx, vy,
    /// lambda, alpha, weighted_error_norm, and per wall k: distance_k, weight_k, injection_k,
    /// h_min_k (NaN where no minimal weight was computed).
    fn columns<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let n = self.iterations();
        d.set_item("iteration", column(py, (0..n).map(|i| i as f64)))?;
        d.set_item("x", column(py, self.position.iter().map(|p| p[0])))?;
        d.set_item("y", column(py, self.position.iter().map(|p| p[1])))?;
        d.set_item("vx", column(py, self.velocity.iter().map(|v| v[0])))?;
        d.set_item("vy", column(py, self.velocity.iter().map(|v| v[1])))?;
        d.set_item("lambda", to_vector(py, &self.lambda))?;
        d.set_item("alpha", to_vector(py, &self.alpha))?;
        d.set_item("weighted_error_norm", to_vector(py, &self.weighted_error_norm))?;
        let (mu, h_min) = (self.per_wall(|m| m.injection), self.per_wall(|m| m.h_min));
        for k in 0..self.walls {
            d.set_item(format!("distance_{k}"), column(py, self.distances.iter().map(|r| r[k])))?;
            d.set_item(format!("weight_{k}"), column(py, self.wall_weights.iter().map(|r| r[k])))?;
            d.set_item(format!("injection_{k}"), column(py, mu.iter().map(|r| r[k])))?;
            d.set_item(format!("h_min_{k}"), column(py, h_min.iter().map(|r| r[k])))?;
        }
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!("ToyRun({:?}, {}, {} iterations)", self.variant, self.stop, self.iterations())
    }
}

/// Fig. 6 (§III-C5): the weight of one feature bounded by [s⁻, s⁺] over s with the minimal
/// weighting, h^min = `upper_h_min` on the upper side (C1) and `lower_h_min` on the lower (C2);
/// ρ (eq 11) and ρᵃ (eq 41) give the safe and activation intervals.
#[pyclass(frozen, module = "constrained_servo")]
pub struct WeightCurve(toy::WeightCurve);

#[pymethods]
impl WeightCurve {
    #[new]
    #[pyo3(signature = (bounds, rho, rho_a, upper_h_min, lower_h_min, samples = 401, shown_weight = 4.0))]
    fn new(
        bounds: (f64, f64),
        rho: f64,
        rho_a: f64,
        upper_h_min: f64,
        lower_h_min: f64,
        samples: usize,
        shown_weight: f64,
    ) -> PyResult<Self> {
        let config = toy::WeightCurveConfig {
            bounds: [bounds.0, bounds.1],
            rho,
            rho_a,
            upper_h_min,
            lower_h_min,
            samples,
            shown_weight,
        };
        toy::WeightCurve::new(config).map(WeightCurve).map_err(value_error)
    }

    /// Reads a `[weight_curve]` file (data/scenarios/toy_fig6_weights.toml).
    #[staticmethod]
    fn read(path: PathBuf) -> PyResult<Self> {
        match ToyScenario::read(&path).map_err(scenario_error)? {
            ToyScenario::WeightCurve(curve) => Ok(WeightCurve(curve)),
            ToyScenario::Robot(_) => {
                Err(value_error(format!("{}: a robot scenario, not a weight curve", path.display())))
            }
        }
    }

    #[getter]
    fn limits(&self) -> Limits {
        Limits(self.0.limits)
    }
    /// The controller's saturation of the weight (at the bounds, where eq 12 is infinite).
    #[getter]
    fn max_weight(&self) -> f64 {
        self.0.max_weight
    }
    /// The top of the figure.
    #[getter]
    fn shown_weight(&self) -> f64 {
        self.0.config.shown_weight
    }

    /// (h, eq 12 alone) at s.
    fn sample(&self, s: f64) -> (f64, f64) {
        let p = self.0.sample(s);
        (p.weight, p.generic)
    }

    /// The drawn curve: s over [s⁻, s⁺] with every threshold and both sides of each step, as a
    /// dict of arrays s, weight, generic.
    fn curve<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let points = self.0.curve();
        let d = PyDict::new(py);
        d.set_item("s", column(py, points.iter().map(|p| p.s)))?;
        d.set_item("weight", column(py, points.iter().map(|p| p.weight)))?;
        d.set_item("generic", column(py, points.iter().map(|p| p.generic)))?;
        Ok(d)
    }
}
