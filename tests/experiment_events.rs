//! §V's events on the default world and on the square world with ideal perception, each with its margin
//! (`experiment::events`), and the effect of switching each mechanism off
//! (`experiment::ablation`), as the README states them.

use constrained_servo::commands::defaults;
use constrained_servo::experiment::ablation::{run_variant, variants, AblationRow};
use constrained_servo::experiment::config::Experiment;
use constrained_servo::experiment::perturb::world_events;
use constrained_servo::world::scenario::Scenario;
use std::path::PathBuf;

fn scratch(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("cservo-events-{name}-{}", std::process::id()))
}

fn default_experiment() -> Experiment {
    Experiment::read(&defaults::experiment().expect("the default experiment")).expect("experiment file")
}

/// The events that hold on the default world (README, "The experiment"); the others are
/// reported by `cservo experiment --perturb`, not asserted.
const HOLDING: &[&str] = &[
    "case0_object_leaves_early",
    "case1_object_held",
    "case2_views_held",
    "case3_all_held",
    "case3_crux",
    "case3_crux_early",
];

#[test]
fn the_events_that_hold_on_the_default_world_hold_with_their_margins() {
    assert_events_hold(&default_experiment(), HOLDING, "default");
}

/// The events that hold on the square world built from §V's description
/// (`data/scenarios/square/`, `examples/square_world.rs`).
const SQUARE_HOLDING: &[&str] = &[
    "case0_object_leaves_early",
    "case1_object_held",
    "case1_backs_away",
    "case1_landmark_leaves",
    "case2_views_held",
    "case2_q2_pass",
    "case2_pass_caused_by_landmark",
    "case2_pass_while_views_compete",
    "case3_all_held",
    "case3_crux",
    "case3_eye_in_hand_peak",
    "case3_long_run",
];

#[test]
fn the_events_that_hold_on_the_square_world_hold_with_their_margins() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/scenarios/square/experiment_square.toml");
    assert_events_hold(&Experiment::read(&path).expect("the square world's experiment"), SQUARE_HOLDING, "square");
}

/// Runs the four cases with ideal perception and checks that exactly the events of `holding`
/// hold, each with a non-negative margin.
fn assert_events_hold(experiment: &Experiment, holding: &[&str], name: &str) {
    let scenario = Scenario::read(&experiment.world_path).expect("world");
    let events = world_events(experiment, &scenario, &scratch(name), 0).expect("four cases");
    let table: Vec<String> =
        events.checks.iter().map(|c| format!("{} {} {:.3} {}", c.id, c.holds, c.margin, c.measured)).collect();
    for id in holding {
        let check = events.checks.iter().find(|c| c.id == *id).expect("an event of events.rs");
        assert!(check.holds && check.margin >= 0.0, "{id}: {}\n{}", check.measured, table.join("\n"));
    }
    // A check can fail: every event's margin is signed, and the ones not listed do not hold.
    for check in events.checks.iter().filter(|c| !holding.contains(&c.id)) {
        assert!(!check.holds && check.margin < 0.0, "{} now holds: list it\n{}", check.id, table.join("\n"));
    }
}

fn row<'a>(rows: &'a [AblationRow], mechanism: &str, variant: &str) -> &'a AblationRow {
    rows.iter().find(|r| r.mechanism == mechanism && r.variant.starts_with(variant)).expect("a variant")
}

const ADAPTIVE: &str = "adaptive gain (eq 50)";

#[test]
fn switching_each_mechanism_off_changes_the_run() {
    let experiment = default_experiment();
    let fig7 = Experiment::read(&defaults::fig7_experiment().expect("Fig. 7")).expect("Fig. 7's experiment");
    let world = Scenario::read(&experiment.world_path).expect("world");
    let rows: Vec<AblationRow> = variants(&experiment, &world, &fig7)
        .iter()
        .map(|v| run_variant(v, &scratch(&format!("{}-{}", v.mechanism.len(), v.variant.len()))).expect("a run"))
        .collect();
    // eq 49: on the default world the desired q3 lies inside its activation limit, where the
    // minimal weight vanishes at the goal: both converge. With the desired q3 beyond it, without
    // eq 49 the joint weight holds the robot at a compromise, centimetres from the goal.
    let (on, off) = (row(&rows, "progress parameter (eq 49)", "on"), row(&rows, "progress parameter (eq 49)", "off"));
    assert!(on.converged && off.converged, "{on:?} {off:?}");
    let beyond = "progress parameter (eq 49), desired q3 beyond its activation limit";
    let (on, off) = (row(&rows, beyond, "on"), row(&rows, beyond, "off"));
    assert!(on.converged, "{on:?}");
    assert!(!off.converged && off.final_translation_error_m.unwrap_or(0.0) > 0.01, "{off:?}");
    // eq 50 against constant gains: λ = 0.1 is several times slower, λ = 1 faster.
    let (adaptive, one, tenth) =
        (row(&rows, ADAPTIVE, "eq 50"), row(&rows, ADAPTIVE, "λ = 1"), row(&rows, ADAPTIVE, "λ = 0.1"));
    assert!(adaptive.converged && one.converged && tenth.converged);
    assert!(tenth.iterations > 3 * adaptive.iterations, "{tenth:?} {adaptive:?}");
    assert!(one.iterations < adaptive.iterations, "{one:?} {adaptive:?}");
    // Algorithm 1 leaves Fig. 7's local minimum; without it the robot stays there.
    let (escape, stuck) = (row(&rows, "Algorithm 1 (Fig. 7)", "on"), row(&rows, "Algorithm 1 (Fig. 7)", "off"));
    assert!(escape.converged && !stuck.converged, "{escape:?} {stuck:?}");
    // Minimal against generic joint weights, and the band's two readings: both converge, and the
    // runs differ (the measured differences are the README's table).
    let (minimal, generic) = (row(&rows, "joint weighting", "minimal"), row(&rows, "joint weighting", "generic"));
    assert!(generic.converged, "{generic:?}");
    assert!(minimal.converged && minimal.violations == 0, "{minimal:?}");
    assert_ne!(minimal.iterations, generic.iterations);
    let (normalised, literal) = (row(&rows, "eq 44's band", "normalised"), row(&rows, "eq 44's band", "literal"));
    assert!(normalised.converged && normalised.violations == 0, "{normalised:?}");
    assert_ne!(normalised.max_command_step, literal.max_command_step);
    // The command changes by at most 10× its median step relative to itself: no weight jumps.
    assert!(normalised.relative_step_ratio <= 10.0, "{normalised:?}");
}
