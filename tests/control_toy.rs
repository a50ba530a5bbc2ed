//! The 2D Cartesian robot scenarios shipped in data/scenarios reproduce Fig. 5, 6, 8 and 9;
//! distances to walls are signed and every sample beyond a wall is a violation.

use constrained_servo::commands::toy::{run_file, run_robot, run_scenario, ToyOutput};
use constrained_servo::toy::{run, Scenario, StopReason, ToyRun, ToyScenario, Wall, WeightCurve};
use nalgebra::Vector2;
use std::path::{Path, PathBuf};

fn scenario_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/scenarios").join(name)
}

fn scenario(name: &str) -> Scenario {
    Scenario::read(&scenario_path(name)).expect("scenario")
}

fn variant(s: &Scenario, name: &str) -> ToyRun {
    let v = s.variants.iter().find(|v| v.name == name).expect("variant");
    run(s, v).expect("run")
}

fn temp_dir(what: &str) -> PathBuf {
    std::env::temp_dir().join(format!("cservo-toy-{what}-{}", std::process::id()))
}

fn closest(run: &ToyRun) -> f64 {
    run.iterations.iter().flat_map(|i| i.distances.iter().copied()).fold(f64::INFINITY, f64::min)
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
    let closest_minimal = closest(&minimal);
    assert!(closest_minimal >= s.constraint.activation, "came within {closest_minimal} of the wall");
    // The wall's weight vanishes once its end is passed (self-avoidance, §III-C4).
    assert_eq!(minimal.iterations.last().expect("iterations").wall_weights[0], 0.0);
    // The generic weight keeps the robot farther from the wall (dotted line of Fig. 5a).
    let generic = variant(&s, "generic");
    assert_eq!(generic.stop, StopReason::Converged);
    assert!(closest(&generic) > closest_minimal);
}

#[test]
fn fig8_plain_law_is_stuck_and_algorithm_1_escapes() {
    let s = scenario("toy_fig8_local_minimum.toml");
    let plain = variant(&s, "plain");
    assert_eq!(plain.stop, StopReason::LocalMinimum);
    let last = plain.iterations.last().expect("iterations");
    let e_eps = s.variants[0].settings.escape.error_threshold;
    assert!(last.weighted_error_norm > e_eps, "‖He‖ = {}", last.weighted_error_norm);
    let escape = variant(&s, "escape");
    assert_eq!(escape.stop, StopReason::Converged);
    assert!((escape.final_position - Vector2::from(s.goal)).norm() < 2.0 * s.tolerance);
    assert!(escape.iterations.iter().any(|i| i.alpha > 1.5));
    // It goes round the end of the floor wall to a goal below it: not through it.
    assert!(closest(&escape) > s.constraint.activation, "closest {}", closest(&escape));
    assert!(escape.final_position.y < s.walls[0].from[1]);
}

/// Sign changes of the lateral velocity (|v_y| > 1e-3 counts).
fn lateral_sign_changes(run: &ToyRun) -> usize {
    let vy: Vec<f64> = run.iterations.iter().filter(|i| i.velocity.y.abs() > 1e-3).map(|i| i.velocity.y).collect();
    vy.windows(2).filter(|w| w[0] * w[1] < 0.0).count()
}

/// Every sample is between the corridor's walls (y = ±0.5, x in [0, 8]), at a positive signed
/// distance from both.
fn assert_inside_the_corridor(run: &ToyRun, name: &str) {
    for (k, i) in run.iterations.iter().enumerate() {
        let p = i.position;
        assert!((0.0..=8.0).contains(&p.x) && p.y.abs() < 0.5, "{name}: iteration {k} at {p:?}");
        assert!(i.distances.iter().all(|&d| d > 0.0), "{name}: iteration {k} distances {:?}", i.distances);
    }
}

#[test]
fn fig9_constant_gain_oscillates_between_the_walls_adaptive_gain_is_smooth() {
    let s = scenario("toy_fig9_corridor.toml");
    let constant = variant(&s, "constant_gain");
    let adaptive = variant(&s, "adaptive_gain");
    assert_inside_the_corridor(&constant, "constant_gain");
    assert_inside_the_corridor(&adaptive, "adaptive_gain");

    let bounces = lateral_sign_changes(&constant);
    assert!(bounces >= 30, "constant gain: {bounces} sign changes of v_y");
    // Between the walls, not a jitter about the centre line: the bounce spans half the corridor.
    let swing = |run: &ToyRun, range: std::ops::Range<usize>| {
        run.iterations[range].iter().map(|i| i.position.y.abs()).fold(0.0, f64::max)
    };
    assert!(swing(&constant, 20..30) > 0.2, "constant gain swing {}", swing(&constant, 20..30));
    assert!(closest(&constant) < 0.3, "constant gain comes within {} of a wall", closest(&constant));

    assert_eq!(lateral_sign_changes(&adaptive), 0, "adaptive gain path is not monotone in y");
    assert_eq!(adaptive.stop, StopReason::Converged);
    assert!((adaptive.final_position - Vector2::from(s.goal)).norm() < s.tolerance);
    assert!(adaptive.iterations.iter().all(|i| i.lambda <= 1.0));
    assert!(swing(&adaptive, 20..30) < 0.01, "adaptive gain swing {}", swing(&adaptive, 20..30));
}

/// Whether the step a → b properly crosses the segment `wall` (orientation test).
fn step_crosses(wall: &Wall, a: Vector2<f64>, b: Vector2<f64>) -> bool {
    let (p, q) = (Vector2::from(wall.from), Vector2::from(wall.to));
    let orient = |o: Vector2<f64>, u: Vector2<f64>, v: Vector2<f64>| (u - o).perp(&(v - o));
    orient(p, q, a) * orient(p, q, b) < 0.0 && orient(a, b, p) * orient(a, b, q) < 0.0
}

/// Runs every variant of `s` through the command; checks that the summary counts exactly the
/// samples at or beyond a wall, and that after each step through a wall (found here by plain
/// segment intersection) the distance to that wall is negative. Returns the violations.
fn violations_are_counted(s: &Scenario, out: &Path) -> usize {
    let report = run_robot(s, out).expect("run");
    let mut total = 0;
    for (v, reported) in s.variants.iter().zip(&report.variants) {
        let toy = run(s, v).expect("run");
        let beyond = toy.iterations.iter().filter(|i| i.distances.iter().any(|&d| d <= 0.0)).count();
        let counted = reported.summary.constraints["walls"].violations;
        assert_eq!(counted, beyond, "{}: {beyond} samples at or beyond a wall, {counted} counted", v.name);
        for (k, step) in toy.iterations.windows(2).enumerate() {
            for (w, wall) in s.walls.iter().enumerate() {
                if step_crosses(wall, step[0].position, step[1].position) {
                    assert!(
                        step[1].distances[w] * step[0].distances[w] < 0.0,
                        "{}: step {k} goes through walls[{w}] but d goes {} → {}",
                        v.name,
                        step[0].distances[w],
                        step[1].distances[w]
                    );
                }
            }
        }
        total += counted;
    }
    total
}

#[test]
fn every_toy_scenario_counts_the_samples_beyond_a_wall() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/scenarios");
    let mut robots = 0;
    for entry in std::fs::read_dir(&dir).expect("data/scenarios") {
        let path = entry.expect("entry").path();
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        if !(name.starts_with("toy_") && name.ends_with(".toml")) {
            continue;
        }
        if let ToyScenario::Robot(s) = ToyScenario::read(&path).expect("every toy scenario loads") {
            let out = temp_dir(&format!("count-{name}"));
            assert_eq!(violations_are_counted(&s, &out), 0, "{name} crosses a wall");
            std::fs::remove_dir_all(&out).expect("clean");
            robots += 1;
        }
    }
    assert!(robots >= 3, "found {robots} robot scenarios");
}

/// The corridor of Fig. 9 with a step twice too long and the walls' desired distance twice the
/// corridor width: the robot jumps over the upper wall (the scenario shipped before the
/// distances were signed, which reported 0 violations).
const JUMPING_CORRIDOR: &str = r#"
start = [-0.5, 0.4]
goal = [7.0, 0.3]
dt = 0.5
max_iterations = 400
tolerance = 1e-2
stall_iterations = 50
[constraint]
activation = 0.05
safe = 0.45
desired = 2.0
[[walls]]
from = [0.0, 0.5]
to = [8.0, 0.5]
[[walls]]
from = [0.0, -0.5]
to = [8.0, -0.5]
[[variants]]
name = "constant_gain"
weighting = "generic"
[variants.controller.progress]
e0 = 0.05
e1 = 0.5
[variants.controller.gain]
adaptive = false
constant = 1.0
"#;

#[test]
fn a_robot_that_jumps_over_a_wall_is_counted() {
    let s = Scenario::parse(JUMPING_CORRIDOR).expect("scenario");
    let out = temp_dir("jump");
    let violations = violations_are_counted(&s, &out);
    std::fs::remove_dir_all(&out).expect("clean");
    let toy = run(&s, &s.variants[0]).expect("run");
    let above = toy.iterations.iter().filter(|i| i.position.y > 0.5 && (0.0..=8.0).contains(&i.position.x)).count();
    assert!(above > 0 && violations >= above, "{above} samples above the upper wall, {violations} violations");
    assert!(closest(&toy) < 0.0);
}

/// eq 12 for one feature in [lo, hi] with safe interval [ss−, ss+].
fn eq12(s: f64, lo: f64, ss_lo: f64, ss_hi: f64, hi: f64) -> f64 {
    if s > ss_hi {
        (s - ss_hi) / (hi - s)
    } else if s < ss_lo {
        (ss_lo - s) / (s - lo)
    } else {
        0.0
    }
}

/// eq 44 between s^s⁺ and s^a⁺.
fn eq44_upper(s: f64, ss_hi: f64, sa_hi: f64) -> f64 {
    0.5 * (1.0 + (1.0 / (sa_hi - s) - 1.0 / (s - ss_hi)).tanh())
}

#[test]
fn fig6_weight_is_minimal_inside_activation_and_generic_outside() {
    let curve = match ToyScenario::read(&scenario_path("toy_fig6_weights.toml")).expect("scenario") {
        ToyScenario::WeightCurve(c) => c,
        other => panic!("not a weight curve: {other:?}"),
    };
    // [0, 10], ρ = 0.3, ρᵃ = 0.1: safe [3, 7], activation [1, 9].
    let l = curve.limits;
    assert_eq!((l.activation_lower, l.safe_lower, l.safe_upper, l.activation_upper), (1.0, 3.0, 7.0, 9.0));
    let h = |s: f64| curve.sample(s).weight;
    let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
    // Safe interval: null.
    for s in [3.0, 5.0, 7.0] {
        assert_eq!(h(s), 0.0, "s = {s}");
    }
    // C1, upper side: μ(s) h^min with h^min = 0.5 (eq 43, 44); μ(8) = 1/2.
    assert!(close(h(8.0), 0.25), "h(8) = {}", h(8.0));
    for s in [7.5, 8.3, 8.9] {
        assert!(close(h(s), 0.5 * eq44_upper(s, 7.0, 9.0)), "s = {s}: {}", h(s));
    }
    // At s^a⁺ the minimal weight (μ = 1): h = h^min; just beyond, eq 12: a step up to 2.
    assert!(close(h(9.0), 0.5));
    let beyond = 9.0 + 1e-9;
    assert!(close(h(beyond), eq12(beyond, 0.0, 3.0, 7.0, 10.0)) && (h(beyond) - 2.0).abs() < 1e-6);
    assert!(close(h(9.5), 5.0), "h(9.5) = {}", h(9.5));
    // C2, lower side: h^min = 0 in all of [s^a⁻, s^s⁻], eq 12 below s^a⁻.
    for s in [1.0, 1.5, 2.0, 2.9] {
        assert_eq!(h(s), 0.0, "s = {s}");
    }
    let below = 1.0 - 1e-9;
    assert!((h(below) - 2.0).abs() < 1e-6, "h just below s^a⁻ = {}", h(below));
    assert!(close(h(0.5), eq12(0.5, 0.0, 3.0, 7.0, 10.0)) && close(h(0.5), 5.0));
    // At the bounds eq 12 is infinite: the controller's saturation.
    assert_eq!(h(0.0), curve.max_weight);
    assert_eq!(h(10.0), curve.max_weight);

    // The drawn curve holds both ends of each step and goes through the samples above.
    let points = curve.curve();
    assert!(points.windows(2).all(|w| w[0].s < w[1].s));
    for s in [1.0, 9.0, 8.0] {
        let p = points.iter().find(|p| p.s == s).expect("threshold sampled");
        assert_eq!(p.weight, h(s));
    }
    assert!(points.iter().any(|p| p.s > 9.0 && p.s < 9.0 + 1e-6 && p.weight > 1.99));

    let out = temp_dir("fig6");
    let report = match run_file(&scenario_path("toy_fig6_weights.toml"), &out).expect("run") {
        ToyOutput::WeightCurve(r) => r,
        ToyOutput::Robot(_) => panic!("not a weight curve"),
    };
    assert_eq!((report.at_activation_upper, report.at_activation_lower), (0.5, 0.0));
    let csv = std::fs::read_to_string(&report.csv).expect("curve.csv");
    assert_eq!(csv.lines().count(), points.len() + 1);
    assert!(csv.lines().any(|line| line == "8,0.25,0.5"), "no row for s = 8");
    if report.plot_errors.is_empty() {
        assert!(out.join("weights.png").is_file());
    }
    std::fs::remove_dir_all(&out).expect("clean");
}

fn fig5_text() -> String {
    std::fs::read_to_string(scenario_path("toy_fig5.toml")).expect("toy_fig5.toml")
}

fn error_of(text: &str) -> String {
    match ToyScenario::parse(text) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn invalid_scenarios_name_the_field() {
    let base = fig5_text();
    let cases: &[(&str, &str, &str, &str)] = &[
        ("safe = 3.0", "safe = 0.5", "constraint.safe", "0.5"),
        ("constant = 1.0", "constant = -2.0", "variants[0].controller.gain.constant", "-2"),
        ("tolerance = 1e-3", "tolerance = inf", "tolerance", "inf"),
        ("tolerance = 1e-3", "tolerance = 1e-300", "tolerance", "1e-300"),
        ("tolerance = 1e-3", "tolerance = nan", "tolerance", "NaN"),
        ("max_iterations = 3000", "max_iterations = 1000000000000", "max_iterations", "1000000000000"),
        ("max_iterations = 3000", "max_iterations = 0", "max_iterations", "0"),
        ("dt = 0.02", "dt = 0.0", "dt", "0"),
        ("dt = 0.02", "dt = inf", "dt", "inf"),
        ("dt = 0.02", "dt = 5.0", "dt", "5"),
        ("stall_iterations = 50", "stall_iterations = 0", "stall_iterations", "0"),
        ("stall_iterations = 50", "stall_iterations = 5000", "stall_iterations", "5000"),
        ("activation = 1.0", "activation = nan", "constraint.activation", "NaN"),
        ("desired = 4.0", "desired = inf", "constraint.desired", "inf"),
        ("start = [0.0, 4.0]", "start = [nan, 4.0]", "start", "NaN"),
        ("start = [0.0, 4.0]", "start = [-2.0, 4.0]", "start", "walls[0]"),
        ("start = [0.0, 4.0]", "start = [1e300, 4.0]", "start", "1e300"),
        ("goal = [-2.0, 0.0]", "goal = [-2.0, 5.0]", "goal", "walls[0]"),
        ("goal = [-2.0, 0.0]", "goal = [0.0, 4.0]", "goal", "tolerance"),
        ("goal = [2.0, 0.0]", "goal = [2.0, inf]", "variants[2].goal", "inf"),
        ("to = [-2.0, 8.0]", "to = [-2.0, 2.0]", "walls[0].to", "no segment"),
        ("to = [-2.0, 8.0]", "to = [-2.0, nan]", "walls[0].to", "NaN"),
    ];
    for &(from, to, field, value) in cases {
        assert!(base.contains(from), "{from}");
        let message = error_of(&base.replacen(from, to, 1));
        assert!(message.contains(&format!("`{field}`")) && message.contains(value), "{to}: {message}");
    }
    let mut many_walls = base.clone();
    for _ in 0..constrained_servo::toy::MAX_WALLS {
        many_walls.push_str("[[walls]]\nfrom = [5.0, 0.0]\nto = [6.0, 0.0]\n");
    }
    assert!(error_of(&many_walls).contains("`walls`"));
    let bound = constrained_servo::toy::MAX_ITERATIONS;
    let longest = base.replace("max_iterations = 3000", &format!("max_iterations = {bound}"));
    assert!(Scenario::parse(&longest).is_ok());
    let message = error_of(&base.replace("max_iterations = 3000", &format!("max_iterations = {}", bound + 1)));
    assert!(message.contains("`max_iterations`") && message.contains("100000"), "{message}");

    let curve = std::fs::read_to_string(scenario_path("toy_fig6_weights.toml")).expect("fig6");
    for (from, to, field) in [
        ("rho = 0.3", "rho = 0.7", "weight_curve.rho"),
        ("rho_a = 0.1", "rho_a = 0.3", "weight_curve.rho_a"),
        ("upper_h_min = 0.5", "upper_h_min = -1.0", "weight_curve.upper_h_min"),
        ("samples = 401", "samples = 1", "weight_curve.samples"),
        ("bounds = [0.0, 10.0]", "bounds = [10.0, 0.0]", "weight_curve.bounds"),
        ("shown_weight = 4.0", "shown_weight = nan", "weight_curve.shown_weight"),
    ] {
        assert!(curve.contains(from), "{from}");
        let message = error_of(&curve.replacen(from, to, 1));
        assert!(message.contains(&format!("`{field}`")), "{to}: {message}");
    }
    assert!(WeightCurve::parse(&curve).is_ok());
}

#[test]
fn variant_names_are_single_unique_folder_names() {
    let base = fig5_text();
    let long = "a".repeat(constrained_servo::toy::MAX_NAME_LENGTH + 1);
    for bad in ["../../x", "/tmp/x", "", "a b", "x/y", "..", long.as_str(), "é"] {
        let message = error_of(&base.replacen("name = \"minimal\"", &format!("name = {bad:?}"), 1));
        assert!(message.contains("`variants[0].name`") && message.contains("[A-Za-z0-9_-]"), "{bad:?}: {message}");
    }
    let duplicate = base.replacen("name = \"generic\"", "name = \"minimal\"", 1);
    let message = error_of(&duplicate);
    assert!(message.contains("`variants[1].name`") && message.contains("variants[0]"), "{message}");
    let ok = "a".repeat(constrained_servo::toy::MAX_NAME_LENGTH);
    assert!(Scenario::parse(&base.replacen("name = \"minimal\"", &format!("name = {ok:?}"), 1)).is_ok());

    // Refused before anything is written.
    let out = temp_dir("escape");
    let file = temp_dir("escape-scenario.toml");
    std::fs::write(&file, base.replacen("name = \"minimal\"", "name = \"../outside\"", 1)).expect("write");
    let message = run_file(&file, &out).err().map(|e| e.to_string()).unwrap_or_default();
    assert!(message.contains("`variants[0].name`"), "{message}");
    assert!(!out.exists() && !out.with_file_name("outside").exists());
    std::fs::remove_file(&file).expect("clean");
}

#[test]
fn cservo_toy_writes_the_run_record() {
    let out = temp_dir("record");
    let report = run_scenario(&scenario_path("toy_fig5.toml"), &out).expect("run");
    assert_eq!(report.variants.len(), 3);
    let dir = out.join("minimal");
    let log = std::fs::read_to_string(dir.join("log.jsonl")).expect("log");
    let lines: Vec<serde_json::Value> = log.lines().map(|l| serde_json::from_str(l).expect("json")).collect();
    assert_eq!(lines.len(), report.variants[0].summary.iterations);
    let first = &lines[0];
    for key in ["iter", "q", "q_dot", "lambda", "alpha", "weights", "errors"] {
        assert!(first.get(key).is_some(), "missing {key}");
    }
    assert_eq!(first["weights"]["walls"][0].as_f64(), Some(0.5));
    assert_eq!(first["errors"]["position"], serde_json::json!([2.0, 4.0]));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).expect("summary")).expect("json");
    assert_eq!(summary["converged"], serde_json::json!(true));
    assert_eq!(summary["stop_reason"], serde_json::json!("converged"));
    let walls = &summary["constraints"]["walls"];
    assert!(walls["max_weight"].as_f64().expect("max_weight") >= 0.5);
    assert!(walls["min_margin"].as_f64().expect("min_margin") >= 1.0);
    assert_eq!(walls["violations"], serde_json::json!(0));
    if report.plot_errors.is_empty() {
        assert!(out.join("trajectory.png").is_file() && dir.join("weights.png").is_file());
    }
    std::fs::remove_dir_all(&out).expect("clean");
}
