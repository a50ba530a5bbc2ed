//! The 2D Cartesian robot scenarios shipped in data/scenarios reproduce Fig. 5, 8 and 9.

use constrained_servo::toy::{run, Scenario, StopReason, ToyRun};
use std::path::PathBuf;

fn scenario(name: &str) -> Scenario {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/scenarios").join(name);
    Scenario::read(&path).unwrap()
}

fn variant(s: &Scenario, name: &str) -> ToyRun {
    let v = s.variants.iter().find(|v| v.name == name).unwrap();
    run(s, v, None).unwrap()
}

#[test]
fn fig5_first_iteration_has_the_papers_numbers() {
    let s = scenario("toy_fig5.toml");
    let to_x1 = variant(&s, "minimal");
    let first = &to_x1.iterations[0];
    assert_eq!(first.distances, vec![2.0]);
    let m = first.minimal[0];
    assert!((m.weight.c + 2.0).abs() < 1e-12, "c = {}", m.weight.c);
    assert!((m.weight.a + 2.0).abs() < 1e-12, "a = {}", m.weight.a);
    assert!((m.weight.value - 1.0).abs() < 1e-12);
    assert!((m.injection - 0.5).abs() < 1e-12);
    assert!((first.wall_weights[0] - 0.5).abs() < 1e-12);

    let to_x2 = variant(&s, "minimal_to_x2");
    let m = to_x2.iterations[0].minimal[0];
    assert!((m.weight.c - 2.0).abs() < 1e-12, "c = {}", m.weight.c);
    assert_eq!(m.weight.value, 0.0);
    assert_eq!(to_x2.iterations[0].wall_weights[0], 0.0);
}

#[test]
fn fig5_minimal_weight_keeps_the_robot_above_activation_and_reaches_x1() {
    let s = scenario("toy_fig5.toml");
    let minimal = variant(&s, "minimal");
    assert_eq!(minimal.stop, StopReason::Converged);
    let closest = minimal.iterations.iter().map(|i| i.distances[0]).fold(f64::INFINITY, f64::min);
    assert!(closest >= s.constraint.activation, "came within {closest} of the wall");
    // The wall's weight vanishes once its end is passed (self-avoidance, §III-C4).
    assert_eq!(minimal.iterations.last().unwrap().wall_weights[0], 0.0);
    // The generic weight keeps the robot farther from the wall (dotted line of Fig. 5a).
    let generic = variant(&s, "generic");
    assert_eq!(generic.stop, StopReason::Converged);
    let closest_generic = generic.iterations.iter().map(|i| i.distances[0]).fold(f64::INFINITY, f64::min);
    assert!(closest_generic > closest);
}

#[test]
fn fig8_plain_law_is_stuck_and_algorithm_1_escapes() {
    let s = scenario("toy_fig8_local_minimum.toml");
    let plain = variant(&s, "plain");
    assert_eq!(plain.stop, StopReason::LocalMinimum);
    let last = plain.iterations.last().unwrap();
    let e_eps = s.variants[0].settings.escape.error_threshold;
    assert!(last.weighted_error_norm > e_eps, "‖He‖ = {}", last.weighted_error_norm);
    let escape = variant(&s, "escape");
    assert_eq!(escape.stop, StopReason::Converged);
    assert!((escape.final_position - nalgebra::Vector2::from(s.goal)).norm() < 2.0 * s.tolerance);
    assert!(escape.iterations.iter().any(|i| i.alpha > 1.5));
    let closest = escape.iterations.iter().flat_map(|i| i.distances.iter().copied()).fold(f64::INFINITY, f64::min);
    assert!(closest > s.constraint.activation);
}

/// Sign changes of the lateral velocity inside the corridor (|v_y| > 1e-3 counts).
fn lateral_sign_changes(run: &ToyRun) -> usize {
    let vy: Vec<f64> = run
        .iterations
        .iter()
        .filter(|i| (0.0..=8.0).contains(&i.position.x) && i.velocity.y.abs() > 1e-3)
        .map(|i| i.velocity.y)
        .collect();
    vy.windows(2).filter(|w| w[0] * w[1] < 0.0).count()
}

#[test]
fn fig9_adaptive_gain_halves_the_oscillations_at_least() {
    let s = scenario("toy_fig9_corridor.toml");
    let constant = variant(&s, "constant_gain");
    let adaptive = variant(&s, "adaptive_gain");
    let (c, a) = (lateral_sign_changes(&constant), lateral_sign_changes(&adaptive));
    assert!(c >= 10, "constant gain: {c} sign changes");
    assert!(2 * a <= c, "adaptive {a} vs constant {c}");
    assert_eq!(adaptive.stop, StopReason::Converged);
    assert!(adaptive.iterations.iter().all(|i| i.lambda <= 1.0));
}

#[test]
fn invalid_scenarios_name_the_field() {
    let base = std::fs::read_to_string(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/scenarios/toy_fig5.toml"))
        .unwrap();
    let bad = base.replace("safe = 3.0", "safe = 0.5");
    let message = Scenario::parse(&bad).unwrap_err().to_string();
    assert!(message.contains("constraint.safe") && message.contains("0.5"), "{message}");
    let bad = base.replacen("constant = 1.0", "constant = -2.0", 1);
    let message = Scenario::parse(&bad).unwrap_err().to_string();
    assert!(message.contains("variants[0].controller.gain.constant") && message.contains("-2"), "{message}");
}

#[test]
fn cservo_toy_writes_the_run_record() {
    let out = std::env::temp_dir().join(format!("cservo-toy-record-{}", std::process::id()));
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/scenarios/toy_fig5.toml");
    let report = constrained_servo::commands::toy::run_scenario(&path, &out).unwrap();
    assert_eq!(report.variants.len(), 3);
    let dir = out.join("minimal");
    let log = std::fs::read_to_string(dir.join("log.jsonl")).unwrap();
    let lines: Vec<serde_json::Value> = log.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(lines.len(), report.variants[0].summary.iterations);
    let first = &lines[0];
    for key in ["iter", "q", "v", "lambda", "alpha", "weights", "errors"] {
        assert!(first.get(key).is_some(), "missing {key}");
    }
    assert_eq!(first["weights"]["walls"][0].as_f64(), Some(0.5));
    assert_eq!(first["errors"]["position"], serde_json::json!([2.0, 4.0]));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["converged"], serde_json::json!(true));
    assert_eq!(summary["stop_reason"], serde_json::json!("converged"));
    let walls = &summary["constraints"]["walls"];
    assert!(walls["max_weight"].as_f64().unwrap() >= 0.5);
    assert!(walls["min_margin"].as_f64().unwrap() >= 1.0);
    assert_eq!(walls["violations"], serde_json::json!(0));
    if report.plot_errors.is_empty() {
        assert!(out.join("trajectory.png").is_file() && dir.join("weights.png").is_file());
    }
    std::fs::remove_dir_all(&out).unwrap();
}
