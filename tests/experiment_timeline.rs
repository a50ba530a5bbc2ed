//! The timeline of §V on the default scenario with ideal perception, read from the records
//! (`caseN/log.jsonl`, `caseN/summary.json`) as a reader of Figs 13–19 would: nothing is endangered
//! at the start, the constraints become endangered mid-run, case 1 loses the landmark then, case 2
//! passes the limit of joint 2 only, and case 3 slows down while a joint is held by its minimal
//! weight (eq 43) and both views are constrained, then recovers and converges.

use constrained_servo::closed_loop::PerceptionMode;
use constrained_servo::commands::experiment::{default_scenario, run, ExperimentRequest};
use constrained_servo::control::Limits;
use constrained_servo::experiment::config::Experiment;
use constrained_servo::tasks::Case;
use constrained_servo::world::conditions::Conditions;
use constrained_servo::world::scenario::Scenario;
use serde_json::Value;
use std::path::Path;

/// Fewest consecutive iterations (0.67 s at 30 Hz) that count as a sustained stretch.
const SUSTAINED: usize = 20;

/// λ at or below this counts as slowed down: with eq 44's band normalised (the default) λ falls
/// to 0.24 at the crux, from 0.88 before it (0.165 with the literal reading's steps).
const SLOWED: f64 = 0.25;

struct CaseRecord {
    summary: Value,
    log: Vec<Value>,
}

fn read(dir: &Path, case: u8) -> CaseRecord {
    let case_dir = dir.join(format!("case{case}"));
    let summary = std::fs::read_to_string(case_dir.join("summary.json")).expect("summary.json");
    let log = std::fs::read_to_string(case_dir.join("log.jsonl")).expect("log.jsonl");
    CaseRecord {
        summary: serde_json::from_str(&summary).expect("summary is JSON"),
        log: log.lines().map(|l| serde_json::from_str(l).expect("a JSON line")).collect(),
    }
}

fn numbers(v: &Value) -> Vec<f64> {
    v.as_array().expect("an array").iter().map(|x| x.as_f64().expect("a number")).collect()
}

fn max_weight(record: &Value, group: &str) -> f64 {
    numbers(&record["weights"][group]).into_iter().fold(0.0, f64::max)
}

fn lambda(record: &Value) -> f64 {
    record["lambda"].as_f64().expect("lambda")
}

/// Inside the activation interval but outside the safe one: where eq 43 (injected by eq 44)
/// gives the joint its weight (§III-C5).
fn in_minimal_band(q: f64, l: &Limits) -> bool {
    (q >= l.activation_lower && q < l.safe_lower) || (q > l.safe_upper && q <= l.activation_upper)
}

/// The longest run of consecutive iterations where `flag` holds: (first, last).
fn longest_stretch(flags: &[bool]) -> Option<(usize, usize)> {
    let mut best: Option<(usize, usize)> = None;
    let mut start = None;
    for (i, &f) in flags.iter().chain(std::iter::once(&false)).enumerate() {
        match (f, start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                if best.is_none_or(|(a, b)| i - s > b + 1 - a) {
                    best = Some((s, i - 1));
                }
                start = None;
            }
            _ => {}
        }
    }
    best
}

#[test]
fn the_default_experiment_follows_the_timeline_of_section_v() {
    let dir = std::env::temp_dir().join(format!("cservo-timeline-{}", std::process::id()));
    let request = ExperimentRequest {
        cases: Case::ALL.to_vec(),
        scenario: default_scenario().expect("the default experiment"),
        perception: Some(PerceptionMode::Ideal),
        out: dir.clone(),
        frame_every: 50,
        save_streams: false,
        conditions: Conditions::default(),
    };
    run(&request).expect("experiment");
    let experiment = Experiment::read(&default_scenario().expect("the default experiment")).expect("experiment file");
    let scenario = Scenario::read(&experiment.world_path).expect("world");
    let bounds: Vec<(f64, f64)> =
        (0..6).map(|j| (scenario.robot.experiment_q_min[j], scenario.robot.experiment_q_max[j])).collect();
    let joints = experiment.config.joints.limits("joints", &bounds).expect("joint limits");
    let cases: Vec<CaseRecord> = (0..4).map(|c| read(&dir, c)).collect();

    // The start: no joint inside its margin band (all six weights 0), gain at least 0.5.
    for (c, record) in cases.iter().enumerate() {
        let first = &record.log[0];
        assert!(lambda(first) >= 0.5, "case {c}: λ = {} at iteration 0", lambda(first));
        let q = numbers(&first["q"]);
        for (j, l) in joints.iter().enumerate() {
            assert!(
                q[j] >= l.safe_lower && q[j] <= l.safe_upper,
                "case {c}: q{} = {} starts outside {l:?}",
                j + 1,
                q[j]
            );
        }
    }
    assert!(numbers(&cases[3].log[0]["weights"]["joints"]).iter().all(|&w| w == 0.0), "{}", cases[3].log[0]);

    // Case 0: PBVS loses the object after a few iterations (within its first 2 s).
    let lost = cases[0].summary["object_lost_at"].as_u64().expect("case 0 loses the object");
    assert!(lost > 0 && lost <= 60, "case 0 lost the object at iteration {lost}");

    // Case 1: the object stays in view, the landmark leaves the eye-to-hand view mid-run.
    let case1 = &cases[1].summary;
    assert_eq!(case1["converged"], true, "{}", case1["stop_reason"]);
    assert_eq!(case1["object_left_view_at"], Value::Null);
    let left = case1["landmark_left_view_at"].as_u64().expect("case 1 loses the landmark") as f64;
    let n1 = case1["iterations"].as_u64().expect("iterations") as f64;
    assert!(left >= 0.1 * n1 && left <= 0.9 * n1, "case 1: landmark left at {left} of {n1}: not mid-run");

    // Case 2: both views held; joint 2 (horizontal in the eye-to-hand view) passes its limit,
    // and no other joint ever leaves its experiment interval.
    let case2 = &cases[2].summary;
    assert_eq!(case2["object_left_view_at"], Value::Null);
    assert_eq!(case2["landmark_left_view_at"], Value::Null);
    assert_eq!(case2["joint_limit_passed"]["joint"], 2, "{case2}");
    for record in &cases[2].log {
        let q = numbers(&record["q"]);
        for (j, l) in joints.iter().enumerate().filter(|(j, _)| *j != 1) {
            assert!(q[j] >= l.lower && q[j] <= l.upper, "case 2: q{} = {} at {}", j + 1, q[j], record["iter"]);
        }
    }

    // Case 3: a sustained stretch where a joint row uses the minimal weight while both views
    // have weights above 1; the gain falls to SLOWED or less there and comes back up afterwards.
    let log3 = &cases[3].log;
    let together: Vec<bool> = log3
        .iter()
        .map(|r| {
            let q = numbers(&r["q"]);
            let w = numbers(&r["weights"]["joints"]);
            let minimal = (0..6).any(|j| w[j] > 0.0 && in_minimal_band(q[j], &joints[j]));
            minimal && max_weight(r, "eye_in_hand") > 1.0 && max_weight(r, "eye_to_hand") > 1.0
        })
        .collect();
    let (first, last) = longest_stretch(&together).expect("constraints endangered together");
    let n3 = log3.len();
    assert!(last + 1 - first >= SUSTAINED, "case 3: together only over {first}..={last}");
    assert!(first > 0 && last < n3 * 9 / 10, "case 3: {first}..={last} of {n3} is not mid-run");
    let slowest = log3[first..=last].iter().map(lambda).fold(f64::INFINITY, f64::min);
    assert!(slowest <= SLOWED, "case 3: λ only fell to {slowest} over {first}..={last}");
    assert!(log3[last + 1..].iter().any(|r| lambda(r) > SLOWED), "case 3: λ never recovers after {last}");
    assert!(lambda(&log3[n3 - 1]) > SLOWED, "case 3: λ = {} at the end", lambda(&log3[n3 - 1]));
    let slow = log3.iter().filter(|r| lambda(r) <= SLOWED).count();
    assert!(2 * slow <= n3, "case 3: λ ≤ {SLOWED} for {slow} of {n3} iterations");

    // Case 3 converges with every constraint held, its PBVS error decreasing overall: lower at
    // the end than at the start, and lower over each fifth of the run than over the one before.
    let case3 = &cases[3].summary;
    assert_eq!(case3["converged"], true, "{}", case3["stop_reason"]);
    assert_eq!(case3["constraints_held"], true, "{case3}");
    let norm = |r: &Value| numbers(&r["errors"]["pbvs"]).iter().map(|e| e * e).sum::<f64>().sqrt();
    let errors: Vec<f64> = log3.iter().map(norm).collect();
    assert!(errors[n3 - 1] < errors[0], "PBVS error {} at the end, {} at the start", errors[n3 - 1], errors[0]);
    let fifths: Vec<f64> = errors.chunks(n3.div_ceil(5)).map(|c| c.iter().sum::<f64>() / c.len() as f64).collect();
    assert!(fifths.windows(2).all(|w| w[1] < w[0]), "PBVS error by fifths: {fifths:?}");
}
