//! The four cases of §V on worlds nudged within stated tolerances (`cservo experiment
//! --perturb N`): how often each event of [`super::events`] holds when the world is not exactly
//! the one it was designed on.
//!
//! Each world draws, uniformly and independently per axis: the start joints (q1–q3 ± 1 cm,
//! q4–q6 ± 2°: the gantry's effector moved by as much); the object and the eye-to-hand camera
//! (± 1 cm per axis, ± 1° per θu component; the eye-in-hand camera is vpAfma6's fixed tool, so
//! the object moves instead, and the goal with it); every experiment joint limit (± 5 % of its
//! range); the landmark on the camera (± 5 mm per axis). Calibration errors stay as the world
//! file gives them, relative to the moved poses. Perception is ideal.

use super::config::Experiment;
use super::events::{check_events, EventCheck, UNMEASURED};
use super::run::{run_case, CaseRun, Outputs};
use crate::closed_loop::{LoopError, Perception, PerceptionMode};
use crate::record::RowFile;
use crate::tasks::Case;
use crate::world::robot::{JointLimits, Robot};
use crate::world::scenario::Scenario;
use crate::world::scene::Scene;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;

/// The header of `perturb.csv` (one row per world and event).
pub const ROWS_HEADER: &str = "world,law,event,holds,margin,measured";

/// The tolerances of one perturbed world.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Tolerances {
    /// Start joints q1–q3, metres; q4–q6, degrees.
    pub start_m: f64,
    pub start_deg: f64,
    /// The object and the eye-to-hand camera, per axis, metres and degrees.
    pub camera_m: f64,
    pub camera_deg: f64,
    /// Each experiment joint limit, as a share of its range.
    pub joint_limit_share: f64,
    /// The landmark's position on the camera, per axis, metres.
    pub landmark_m: f64,
}

impl Default for Tolerances {
    fn default() -> Self {
        Tolerances {
            start_m: 0.01,
            start_deg: 2.0,
            camera_m: 0.01,
            camera_deg: 1.0,
            joint_limit_share: 0.05,
            landmark_m: 0.005,
        }
    }
}

/// `scenario` nudged within `tolerances` by `rng`; the experiment limits stay inside
/// `physical` (a limit nudged past it is held at it).
pub fn perturb(scenario: &Scenario, tolerances: &Tolerances, physical: &JointLimits, rng: &mut ChaCha8Rng) -> Scenario {
    let mut s = scenario.clone();
    let mut within = |bound: f64| rng.random_range(-bound..=bound);
    for j in 0..3 {
        s.robot.q_start[j] += within(tolerances.start_m);
        s.robot.q_start[j + 3] += within(tolerances.start_deg.to_radians());
    }
    let mut nudge = |pose: &mut [f64; 6], metres: f64, degrees: f64| {
        let (translation, rotation) = pose.split_at_mut(3);
        for t in translation {
            *t += within(metres);
        }
        for r in rotation {
            *r += within(degrees.to_radians());
        }
    };
    nudge(&mut s.object.f_m_o, tolerances.camera_m, tolerances.camera_deg);
    nudge(&mut s.eye_to_hand.f_m_c2, tolerances.camera_m, tolerances.camera_deg);
    nudge(&mut s.landmark.c_m_o2, tolerances.landmark_m, 0.0);
    let (lower, upper) = (scenario.robot.experiment_q_min, scenario.robot.experiment_q_max);
    for j in 0..6 {
        let range = upper[j] - lower[j];
        s.robot.experiment_q_min[j] = (lower[j] + range * within(tolerances.joint_limit_share)).max(physical.lower[j]);
        s.robot.experiment_q_max[j] = (upper[j] + range * within(tolerances.joint_limit_share)).min(physical.upper[j]);
    }
    s
}

/// The events of one world's four cases.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct WorldEvents {
    /// 0 for the world as the file gives it.
    pub world: usize,
    pub checks: Vec<EventCheck>,
}

/// Runs cases 0–3 with ideal perception on `scenario`, their records in `scratch` (emptied
/// after), and checks the events.
pub fn world_events(
    experiment: &Experiment,
    scenario: &Scenario,
    scratch: &Path,
    world: usize,
) -> Result<WorldEvents, LoopError> {
    let scene = Scene::from_scenario(scenario).map_err(|e| LoopError::setup(e.to_string()))?;
    let mut runs: Vec<Option<CaseRun>> = Vec::new();
    let mut failures: Vec<Option<String>> = Vec::new();
    for case in Case::ALL {
        let dir = scratch.join(format!("case{}", case.number()));
        let mut perception =
            Perception::new(PerceptionMode::Ideal, scenario, &scene, &experiment.perception_settings())?;
        // A world where a case fails (a goal out of reach, say) counts its events as not held.
        let run = run_case(experiment, scenario, &scene, case, &mut perception, Outputs::record(&dir), false);
        failures.push(run.as_ref().err().map(|e| format!("the case failed: {e}")));
        runs.push(run.ok());
    }
    // Case 3 once more without the progress parameter: eq 49 is at work when, without it, the
    // run does not reach the goal (§IV-B: a desired position outside the joints' safe interval).
    let mut without = experiment.clone();
    without.controller.progress = None;
    let mut perception = Perception::new(PerceptionMode::Ideal, scenario, &scene, &experiment.perception_settings())?;
    let dir = scratch.join("case3_without_eq49");
    let no_progress =
        run_case(&without, scenario, &scene, Case::JointLimits, &mut perception, Outputs::record(&dir), false).ok();
    let _ = std::fs::remove_dir_all(scratch);
    let limits = scenario.robot_settings().experiment_limits;
    let refs = [runs[0].as_ref(), runs[1].as_ref(), runs[2].as_ref(), runs[3].as_ref()];
    let goal_distance = experiment.desired_c_m_o.translation.vector.norm();
    let mut checks = check_events(refs, &limits, goal_distance);
    checks.push(eq49_check(runs[3].as_ref(), no_progress.as_ref()));
    for check in &mut checks {
        if let Some(failure) = &failures[usize::from(check.case)] {
            check.measured.clone_from(failure);
        }
    }
    Ok(WorldEvents { world, checks })
}

/// Case 3 without eq 49 ends this far from the goal at least, metres.
pub const WITHOUT_EQ49_M: f64 = 0.002;

/// eq 49 at work: case 3 reaches the goal with it (that is `case3_all_held`'s) and stays at
/// least [`WITHOUT_EQ49_M`] from it without it.
fn eq49_check(with: Option<&CaseRun>, without: Option<&CaseRun>) -> EventCheck {
    let id = "case3_needs_eq49";
    let Some(without) = without else {
        let measured = "the run without eq 49 failed".into();
        return EventCheck { case: 3, id, holds: false, margin: UNMEASURED, measured };
    };
    let error = without.facts.final_translation_error_m.unwrap_or(0.0);
    let reached = with.is_some_and(|r| r.facts.converged);
    let margin = if reached { ((error - WITHOUT_EQ49_M) / WITHOUT_EQ49_M).clamp(UNMEASURED, 1.0) } else { -1.0 };
    let measured = format!(
        "with eq 49 converged {reached}; without: {:.1} mm from the goal, {}",
        1e3 * error,
        without.facts.stop_reason
    );
    EventCheck { case: 3, id, holds: margin >= 0.0, margin, measured }
}

/// How often each event held over the perturbed worlds.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct HoldRate {
    pub case: u8,
    pub id: &'static str,
    pub held: usize,
    pub worlds: usize,
    /// On the world as the file gives it.
    pub on_default: bool,
}

/// How many nudged worlds, drawn from which seed, within which tolerances.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Perturbation {
    pub tolerances: Tolerances,
    pub count: usize,
    pub seed: u64,
}

/// The world as given (0) and `perturbation.count` nudged ones; one CSV row per world and event
/// into `rows` as each world finishes.
pub fn hold_rates(
    experiment: &Experiment,
    scenario: &Scenario,
    perturbation: &Perturbation,
    scratch: &Path,
    rows: &mut RowFile,
    mut progress: impl FnMut(usize),
) -> Result<Vec<HoldRate>, LoopError> {
    let Perturbation { tolerances, count, seed } = *perturbation;
    let tolerances = &tolerances;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let physical = Robot::afma6_limits().map_err(|e| LoopError::setup(e.to_string()))?;
    let default = world_events(experiment, scenario, scratch, 0)?;
    let mut rates: Vec<HoldRate> = default
        .checks
        .iter()
        .map(|c| HoldRate { case: c.case, id: c.id, held: 0, worlds: 0, on_default: c.holds })
        .collect();
    write_rows(rows, &default)?;
    for world in 1..=count {
        let nudged = perturb(scenario, tolerances, &physical, &mut rng);
        let events = world_events(experiment, &nudged, scratch, world)?;
        for (rate, check) in rates.iter_mut().zip(&events.checks) {
            rate.worlds += 1;
            rate.held += usize::from(check.holds);
        }
        write_rows(rows, &events)?;
        progress(world);
    }
    Ok(rates)
}

fn write_rows(rows: &mut RowFile, events: &WorldEvents) -> Result<(), LoopError> {
    let mut text = String::new();
    for c in &events.checks {
        let measured = c.measured.replace('"', "'");
        let (world, holds, margin) = (events.world, u8::from(c.holds), c.margin);
        text.push_str(&format!("{world},case{},{},{holds},{margin:.4},\"{measured}\"\n", c.case, c.id));
    }
    rows.append(text.as_bytes()).map_err(|e| LoopError::setup(format!("perturb.csv: {e}")))
}

/// The hold rates as a markdown table.
pub fn table(rates: &[HoldRate]) -> String {
    let mut out =
        String::from("| case | event | holds on the world as given | holds on perturbed worlds |\n|---|---|---|---|\n");
    for r in rates {
        let share = if r.worlds == 0 { 0.0 } else { 100.0 * r.held as f64 / r.worlds as f64 };
        out.push_str(&format!(
            "| {} | {} | {} | {} of {} ({share:.0} %) |\n",
            r.case,
            r.id,
            if r.on_default { "yes" } else { "no" },
            r.held,
            r.worlds
        ));
    }
    out
}
