//! Each mechanism of the method switched off (or read the other way) on the default world, with
//! ideal perception, and what that changes (`cservo experiment --ablation`): a mechanism counts
//! when switching it off changes the run.
//!
//! | mechanism | variants | on | measured |
//! |---|---|---|---|
//! | joint weighting (§III-C2) | minimal (eq 43), generic (eq 12) | case 3 | path deviation from case 0's line, peak joint weight |
//! | progress parameter (eq 49) | on, off | case 3, and case 3 with the desired q3 beyond its activation limit | whether the goal is reached |
//! | adaptive gain (eq 50) | eq 50, λ = 1, λ = 0.1 | case 3 | iterations, oscillations, violations |
//! | eq 44's band | normalised, literal | case 3 | the largest command step against the median |
//! | Algorithm 1 (§IV-A) | on, off | Fig. 7's scenario | whether the local minimum is left |

use super::config::Experiment;
use super::run::{run_case, CaseRun, Outputs};
use crate::closed_loop::{LoopError, Method, Perception, PerceptionMode};
use crate::control::weights::BandReading;
use crate::control::{Gain, Weighting};
use crate::tasks::Case;
use crate::world::scenario::Scenario;
use crate::world::scene::Scene;
use nalgebra::Vector3;
use std::path::Path;

/// One variant of one mechanism.
pub struct Variant {
    pub mechanism: &'static str,
    pub variant: &'static str,
    /// The paper's law (the default of this project).
    pub default: bool,
    pub case: Case,
    pub experiment: Experiment,
    /// The world, when not the experiment's own file.
    pub world: Option<Scenario>,
}

/// q3's experiment upper limit that puts the default world's desired q3 (0.201 m) beyond its
/// activation limit (0.1845 m), in the last 5 % of its range: the desired pose "outside the safe
/// joint interval" where eq 49 decides whether the goal is reached (§IV-B).
pub const EQ49_Q3_UPPER: f64 = 0.22;
/// eq 49's thresholds on that world (‖e_t‖, PBVS, m and rad): the joint weights fade from 0.05.
pub const EQ49_PROGRESS: (f64, f64) = (0.005, 0.05);

/// What one variant's run did.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct AblationRow {
    pub mechanism: &'static str,
    pub variant: &'static str,
    pub default: bool,
    /// The law that ran, by its id (`case3`, as `runs.csv` and the folders name it).
    pub law: String,
    /// Its case, for the table people read.
    #[serde(skip)]
    pub case: u8,
    pub converged: bool,
    pub iterations: usize,
    pub stop_reason: String,
    pub final_translation_error_m: Option<f64>,
    pub final_rotation_error_rad: Option<f64>,
    /// Iterations with a constraint of the case past its bound (summed over the groups).
    pub violations: usize,
    pub peak_joint_weight: f64,
    pub peak_weight: f64,
    /// Largest distance of the camera from the straight line from its start to its goal (case
    /// 0's PBVS path), metres.
    pub path_deviation_m: f64,
    /// Sign changes of the camera twist's components (each above 1e-4 m/s or rad/s).
    pub oscillations: usize,
    /// Largest change of the joint command between two iterations, and its ratio to the median
    /// change.
    pub max_command_step: f64,
    pub command_step_ratio: f64,
    /// Largest change of the command relative to the command before it (‖Δq̇‖ / ‖q̇‖), and its
    /// ratio to the median: an exponential decay keeps it at λ·T, a weight's jump shows as a spike.
    pub max_relative_step: f64,
    pub relative_step_ratio: f64,
}

/// The variants on the default experiment `base` (world `world`) and Fig. 7's experiment
/// `fig7`.
pub fn variants(base: &Experiment, world: &Scenario, fig7: &Experiment) -> Vec<Variant> {
    let with = |mechanism, variant, default, case, change: &dyn Fn(&mut Experiment)| {
        let mut experiment = base.clone();
        change(&mut experiment);
        Variant { mechanism, variant, default, case, experiment, world: None }
    };
    let mut beyond = world.clone();
    beyond.robot.experiment_q_max[2] = EQ49_Q3_UPPER;
    let eq49 = |variant, on: bool| {
        let mut experiment = base.clone();
        let (e0, e1) = EQ49_PROGRESS;
        experiment.controller.progress = on.then_some(crate::control::weights::Progress { e0, e1 });
        Variant {
            mechanism: "progress parameter (eq 49), desired q3 beyond its activation limit",
            variant,
            default: on,
            case: Case::JointLimits,
            experiment,
            world: Some(beyond.clone()),
        }
    };
    let limits = Case::JointLimits;
    let mut out = vec![
        with("joint weighting", "minimal (eq 43)", true, limits, &|_| {}),
        with("joint weighting", "generic (eq 12)", false, limits, &|e| e.config.joints.weighting = Weighting::Generic),
        with("progress parameter (eq 49)", "on", true, limits, &|_| {}),
        with("progress parameter (eq 49)", "off", false, limits, &|e| e.controller.progress = None),
        eq49("on", true),
        eq49("off", false),
        with("adaptive gain (eq 50)", "eq 50", true, limits, &|_| {}),
        with("adaptive gain (eq 50)", "λ = 1", false, limits, &|e| e.controller.gain = Gain::Constant(1.0)),
        with("adaptive gain (eq 50)", "λ = 0.1", false, limits, &|e| e.controller.gain = Gain::Constant(0.1)),
        with("eq 44's band", "normalised", true, limits, &|e| e.controller.band = BandReading::Normalised),
        with("eq 44's band", "literal", false, limits, &|e| e.controller.band = BandReading::Literal),
    ];
    let mut escape = |variant, enabled| {
        let mut experiment = fig7.clone();
        experiment.controller.escape.enabled = enabled;
        let mechanism = "Algorithm 1 (Fig. 7)";
        out.push(Variant { mechanism, variant, default: enabled, case: limits, experiment, world: None });
    };
    escape("on", true);
    escape("off", false);
    out
}

/// Runs one variant (records in `scratch`, removed after) and measures it.
pub fn run_variant(variant: &Variant, scratch: &Path) -> Result<AblationRow, LoopError> {
    let scenario = match &variant.world {
        Some(world) => world.clone(),
        None => Scenario::read(&variant.experiment.world_path).map_err(|e| LoopError::setup(e.to_string()))?,
    };
    let scene = Scene::from_scenario(&scenario).map_err(|e| LoopError::setup(e.to_string()))?;
    let experiment = &variant.experiment;
    let mut perception = Perception::new(PerceptionMode::Ideal, &scenario, &scene, &experiment.perception_settings())?;
    let run = run_case(experiment, &scenario, &scene, variant.case, &mut perception, Outputs::record(scratch), false);
    let _ = std::fs::remove_dir_all(scratch);
    let run = run?;
    let goal = (scene.f_m_o * experiment.desired_c_m_o.inverse()).translation.vector;
    Ok(measure(variant, &run, &goal))
}

fn measure(variant: &Variant, run: &CaseRun, goal: &Vector3<f64>) -> AblationRow {
    let f = &run.facts;
    let h = &run.history;
    let peak = |name: &str| h.weights.get(name).map_or(0.0, |rows| rows.iter().flatten().copied().fold(0.0, f64::max));
    let peak_weight = h
        .weights
        .iter()
        .filter(|(name, _)| run.summary.constraints.contains_key(*name))
        .map(|(name, _)| peak(name))
        .fold(0.0, f64::max);
    let start = h.camera_position.first().copied().unwrap_or_else(Vector3::zeros);
    let path_deviation_m = h.camera_position.iter().map(|p| distance_to_segment(p, &start, goal)).fold(0.0, f64::max);
    let oscillations = (0..6)
        .map(|axis| {
            let signs: Vec<f64> =
                h.camera_velocity.iter().map(|v| v[axis]).filter(|v| v.abs() > 1e-4).map(f64::signum).collect();
            signs.windows(2).filter(|w| w[0] != w[1]).count()
        })
        .sum();
    let steps: Vec<f64> = h.q_dot.windows(2).map(|w| (&w[1] - &w[0]).norm()).collect();
    let relative: Vec<f64> =
        h.q_dot.windows(2).filter(|w| w[0].norm() > 0.0).map(|w| (&w[1] - &w[0]).norm() / w[0].norm()).collect();
    let (max_command_step, command_step_ratio) = largest_against_median(steps);
    let (max_relative_step, relative_step_ratio) = largest_against_median(relative);
    AblationRow {
        mechanism: variant.mechanism,
        variant: variant.variant,
        default: variant.default,
        law: Method::Weighted(variant.case).slug(),
        case: variant.case.number(),
        converged: f.converged,
        iterations: f.iterations,
        stop_reason: f.stop_reason.clone(),
        final_translation_error_m: f.final_translation_error_m,
        final_rotation_error_rad: f.final_rotation_error_rad,
        violations: run.summary.constraints.values().map(|c| c.violations).sum(),
        peak_joint_weight: peak("joints"),
        peak_weight,
        path_deviation_m,
        oscillations,
        max_command_step,
        command_step_ratio,
        max_relative_step,
        relative_step_ratio,
    }
}

/// The largest value and its ratio to the median (0 when the median is 0).
fn largest_against_median(mut values: Vec<f64>) -> (f64, f64) {
    let largest = values.iter().copied().fold(0.0, f64::max);
    values.sort_by(f64::total_cmp);
    let median = values.get(values.len() / 2).copied().unwrap_or(0.0);
    (largest, if median > 0.0 { largest / median } else { 0.0 })
}

/// Distance from `p` to the segment [a, b].
fn distance_to_segment(p: &Vector3<f64>, a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let ab = b - a;
    let t = if ab.norm_squared() > 0.0 { ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0) } else { 0.0 };
    (p - (a + ab * t)).norm()
}

/// The rows as a markdown table.
pub fn table(rows: &[AblationRow]) -> String {
    let mut out = String::from(
        "| mechanism | variant | case | converged | iterations | final error | violations | peak joint weight | peak weight | path deviation | oscillations | largest command step (× median) | largest relative step (× median) |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let error = match (r.final_translation_error_m, r.final_rotation_error_rad) {
            (Some(t), Some(a)) => format!("{:.2} mm, {:.2}°", 1e3 * t, a.to_degrees()),
            _ => "—".into(),
        };
        out.push_str(&format!(
            "| {} | {}{} | {} | {} | {} | {error} | {} | {:.2} | {:.2} | {:.1} mm | {} | {:.3} ({:.0}×) | {:.3} ({:.1}×) |\n",
            r.mechanism,
            r.variant,
            if r.default { " (default)" } else { "" },
            r.case,
            if r.converged { "yes" } else { "no" },
            r.iterations,
            r.violations,
            r.peak_joint_weight,
            r.peak_weight,
            1e3 * r.path_deviation_m,
            r.oscillations,
            r.max_command_step,
            r.command_step_ratio,
            r.max_relative_step,
            r.relative_step_ratio
        ));
    }
    out
}
