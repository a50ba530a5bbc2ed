//! The campaign of §V-F with ideal perception: every law on every ordered pair of seeded random
//! poses, through the crate's servo loop, its rows as a dict of numpy arrays.

use crate::arrays::{column, value_error};
use constrained_servo::campaign::laws::{parse_laws, PlantKind};
use constrained_servo::campaign::pairs::Pairs;
use constrained_servo::campaign::pose_set::PoseSet;
use constrained_servo::campaign::poses::{random_poses, PoseSampling};
use constrained_servo::campaign::run::{campaign_perception, Campaign, RunRow};
use constrained_servo::campaign::servoing::ServoingSetup;
use constrained_servo::closed_loop::PerceptionMode;
use constrained_servo::experiment::config::{Experiment, ExperimentConfigError};
use constrained_servo::perception::trust::LandmarkQuality;
use constrained_servo::world::scene::Scene;
use nalgebra::Point3;
use numpy::ndarray::Array1;
use numpy::IntoPyArray;
use pyo3::exceptions::PyOSError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

pub fn register(module: &Bound<'_, PyModule>) -> PyResult<()> {
    module.add_function(wrap_pyfunction!(campaign, module)?)?;
    Ok(())
}

/// §V-F's campaign with ideal perception: each law of `laws` (ids separated by commas, as
/// `cservo campaign --law` takes them: case0…case3, visp_pbvs, …; "all") on every ordered pair
/// of `poses` random poses drawn with `seed`, in the world of the `experiment` file
/// (data/scenarios/experiment_default.toml), servoed through the crate's loop. The laws on the
/// free-flying camera (case0, case1) run without ViSP; a law on the gantry gives rows that
/// failed, their `detail` naming the missing feature.
///
/// Returns the columns of runs.csv (docs/formats.md) as 1-D numpy arrays, ready for
/// pandas.DataFrame: law, plant, i, j, converged, stop_reason, iterations,
/// final_translation_error_m, final_rotation_error_rad, max_weight, eye_in_hand_min_margin_px,
/// violations_eye_in_hand, violations_eye_to_hand, violations_joints, detail.
#[pyfunction]
#[pyo3(signature = (experiment, laws = "case1", poses = 4, seed = 1))]
fn campaign<'py>(
    py: Python<'py>,
    experiment: PathBuf,
    laws: &str,
    poses: usize,
    seed: u64,
) -> PyResult<Bound<'py, PyDict>> {
    let methods = parse_laws(laws).map_err(|e| value_error(format!("laws: {e}")))?;
    let experiment = Experiment::read(&experiment).map_err(|e| match e {
        ExperimentConfigError::Read { .. } => PyOSError::new_err(e.to_string()),
        e => value_error(e),
    })?;
    let (scenario, scene) = Scene::load(&experiment.world_path).map_err(value_error)?;
    let nodes: Vec<Point3<f64>> = scene.object.nodes.iter().map(|n| Point3::from(*n)).collect();
    let camera = scene.eye_in_hand;
    let sampling = PoseSampling::default();
    let drawn = random_poses(poses, seed, &nodes, &camera.intrinsics, (camera.width, camera.height), &sampling)
        .map_err(value_error)?;
    let set = PoseSet { poses: drawn, joints: None };
    let setups: Vec<ServoingSetup> =
        methods.iter().map(|&method| ServoingSetup::paper(method, &experiment, &scenario)).collect();
    let campaign = Campaign {
        world: (&scenario, &scene),
        poses: &set,
        laws: &setups,
        mode: PerceptionMode::Ideal,
        perception: campaign_perception(LandmarkQuality::default()),
        pairs: 0..Pairs { poses }.count(),
        threads: 1,
    };
    let rows: Vec<RunRow> = py.detach(|| {
        (0..setups.len())
            .flat_map(|law| campaign.pairs.clone().map(move |pair| (law, pair)))
            .map(|(law, pair)| campaign.run_one(law, pair, &|| false))
            .collect()
    });
    columns(py, &rows, &setups)
}

fn columns<'py>(py: Python<'py>, rows: &[RunRow], setups: &[ServoingSetup]) -> PyResult<Bound<'py, PyDict>> {
    let numpy = py.import("numpy")?;
    let strings = |values: Vec<String>| numpy.call_method1("array", (values,));
    let integers =
        |f: &dyn Fn(&RunRow) -> usize| rows.iter().map(|r| f(r) as i64).collect::<Array1<i64>>().into_pyarray(py);
    let floats = |f: &dyn Fn(&RunRow) -> f64| column(py, rows.iter().map(f));
    let d = PyDict::new(py);
    d.set_item("law", strings(rows.iter().map(|r| setups[r.law].method.slug()).collect())?)?;
    let plant = |r: &RunRow| match setups[r.law].plant {
        PlantKind::FreeFlying => "free_flying".to_owned(),
        PlantKind::Gantry => "gantry".to_owned(),
    };
    d.set_item("plant", strings(rows.iter().map(plant).collect())?)?;
    d.set_item("i", integers(&|r| r.from))?;
    d.set_item("j", integers(&|r| r.to))?;
    d.set_item("converged", rows.iter().map(|r| r.outcome.converged()).collect::<Array1<bool>>().into_pyarray(py))?;
    d.set_item("stop_reason", strings(rows.iter().map(|r| r.outcome.stop_reason.as_str().to_owned()).collect())?)?;
    d.set_item("iterations", integers(&|r| r.outcome.iterations))?;
    d.set_item("final_translation_error_m", floats(&|r| r.outcome.translation_error))?;
    d.set_item("final_rotation_error_rad", floats(&|r| r.outcome.rotation_error))?;
    d.set_item("max_weight", floats(&|r| r.outcome.max_weight))?;
    d.set_item("eye_in_hand_min_margin_px", floats(&|r| r.outcome.min_margin_px))?;
    d.set_item("violations_eye_in_hand", integers(&|r| r.outcome.violations))?;
    d.set_item("violations_eye_to_hand", integers(&|r| r.outcome.eye_to_hand_violations))?;
    d.set_item("violations_joints", integers(&|r| r.outcome.joint_violations))?;
    let detail = |r: &RunRow| r.error.clone().or_else(|| r.outcome.stop_detail.clone()).unwrap_or_default();
    d.set_item("detail", strings(rows.iter().map(detail).collect())?)?;
    Ok(d)
}
