//! Fig. 7 (§IV-A a): Algorithm 1 escaping a local minimum of joint-limit avoidance in visual
//! servoing, read from the records of `cservo experiment --scenario
//! data/scenarios/fig7_joint_limits.toml --case 3` and of the same run without Algorithm 1
//! (`fig7_joint_limits_no_escape.toml`). What the paper says of Fig. 7, and what is asserted:
//! the local minimum comes near the start, α grows, joint 3's weight is far above the others,
//! the joints barely move for a while, then the robot leaves the minimum and converges; without
//! the algorithm the robot stays where it stopped.

use constrained_servo::closed_loop::StallSettings;
use constrained_servo::commands::experiment::{run, ExperimentRequest};
use constrained_servo::tasks::Case;
use constrained_servo::world::conditions::Conditions;
use serde_json::Value;
use std::path::{Path, PathBuf};

struct Record {
    summary: Value,
    log: Vec<Value>,
    dir: PathBuf,
}

/// Runs case 3 of `scenario` (its own perception: ideal) and reads `case3/`.
fn run_scenario(scenario: &str) -> Record {
    let dir = std::env::temp_dir().join(format!("cservo-fig7-{scenario}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let request = ExperimentRequest {
        cases: vec![Case::JointLimits],
        scenario: Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("data/scenarios/{scenario}.toml")),
        perception: None,
        out: dir.clone(),
        frame_every: 50,
        conditions: Conditions::default(),
        save_streams: false,
    };
    run(&request).expect("experiment");
    let case_dir = dir.join("case3");
    let summary = std::fs::read_to_string(case_dir.join("summary.json")).expect("summary.json");
    let log = std::fs::read_to_string(case_dir.join("log.jsonl")).expect("log.jsonl");
    Record {
        summary: serde_json::from_str(&summary).expect("summary is JSON"),
        log: log.lines().map(|l| serde_json::from_str(l).expect("a JSON line")).collect(),
        dir,
    }
}

fn numbers(v: &Value) -> Vec<f64> {
    v.as_array().expect("an array").iter().map(|x| x.as_f64().expect("a number")).collect()
}

fn alpha(r: &Value) -> f64 {
    r["alpha"].as_f64().expect("alpha")
}

fn joint_weights(r: &Value) -> Vec<f64> {
    numbers(&r["weights"]["joints"])
}

fn first_local_minimum(log: &[Value]) -> Option<usize> {
    log.iter().position(|r| r["local_minimum"].as_bool().expect("local_minimum"))
}

/// The largest change of any joint between iterations k and k + `span`, over k in `from..=to`.
fn largest_motion(log: &[Value], from: usize, to: usize, span: usize) -> f64 {
    (from..=to)
        .map(|k| {
            let (a, b) = (numbers(&log[k]["q"]), numbers(&log[k + span]["q"]));
            a.iter().zip(&b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
        })
        .fold(0.0, f64::max)
}

#[test]
fn algorithm_1_escapes_the_local_minimum_of_fig_7() {
    let on = run_scenario("fig7_joint_limits");
    let log = &on.log;

    // Fig. 7 is about the joints alone: the visibility groups case 3 stacks never weigh.
    for r in log {
        for group in ["eye_in_hand", "eye_to_hand"] {
            let peak = numbers(&r["weights"][group]).into_iter().fold(0.0, f64::max);
            assert_eq!(peak, 0.0, "iteration {}: {group} weight {peak}", r["iter"]);
        }
    }

    // The local minimum near the start (the paper: around iteration 10), and α growing from it.
    let found = first_local_minimum(log).expect("a local minimum is detected");
    assert!(found <= 15, "local minimum first detected at iteration {found}");
    let first_alpha = log.iter().position(|r| alpha(r) > 1.0).expect("α > 1 somewhere");
    assert!(first_alpha <= found + 1, "α > 1 only from iteration {first_alpha}");
    let peak_alpha = log.iter().map(alpha).fold(0.0, f64::max);
    assert!(peak_alpha > 1.5, "α peaks at {peak_alpha}");

    // While α > 1 (and some joint weighs), joint 3's weight is the largest joint weight, and
    // over the run it peaks far above every other joint's.
    let weighing: Vec<&Value> =
        log.iter().filter(|r| alpha(r) > 1.0 && joint_weights(r).iter().any(|&w| w > 0.0)).collect();
    assert!(weighing.len() > 500, "only {} iterations with α > 1 and a joint weight", weighing.len());
    let q3_largest = weighing
        .iter()
        .filter(|r| {
            let w = joint_weights(r);
            (0..6).all(|j| w[2] >= w[j])
        })
        .count();
    // 1034 of 1106 (93 %) with eq 44's band normalised, the default; 98 % read literally.
    assert!(
        q3_largest as f64 >= 0.9 * weighing.len() as f64,
        "q3 has the largest weight at {q3_largest} of {} iterations with α > 1",
        weighing.len()
    );
    let peaks: Vec<f64> = (0..6).map(|j| log.iter().map(|r| joint_weights(r)[j]).fold(0.0, f64::max)).collect();
    for j in [0, 1, 3, 4, 5] {
        assert!(peaks[2] > 2.0 * peaks[j], "q3 peaks at {}, q{} at {}", peaks[2], j + 1, peaks[j]);
    }

    // The joints barely move for a while (the paper: from iteration 20 to 70): from 100 to 400
    // no joint moves by more than 5 cm or 0.05 rad in 50 iterations (at most 4.9 cm with eq 44's
    // band normalised, the default; under 2 cm read literally, where μ switches in a sliver).
    let creep = largest_motion(log, 100, 350, 50);
    assert!(creep < 0.05, "a joint moves by {creep} in 50 iterations between 100 and 400");

    // Then the robot leaves the minimum and converges.
    assert_eq!(on.summary["converged"], Value::Bool(true), "{}", on.summary["stop_reason"]);
    let escape = largest_motion(log, 500, log.len() - 51, 50);
    assert!(escape > 0.2, "the joints move by at most {escape} in 50 iterations after 500");
    // Figs 7a and 7b: the joints and their weights with α.
    for figure in ["joints.png", "weights_joints.png"] {
        assert!(on.dir.join("case3").join(figure).is_file(), "{figure} is drawn");
    }

    // Without Algorithm 1 the same minimum is detected, α stays 1 and the robot stays stuck
    // until this project's stall stop ends the run (its window of no progress).
    let off = run_scenario("fig7_joint_limits_no_escape");
    let log = &off.log;
    assert_eq!(off.summary["converged"], Value::Bool(false));
    assert!(
        off.summary["stop_reason"].as_str().expect("stop_reason").starts_with("stalled"),
        "{}",
        off.summary["stop_reason"]
    );
    let found = first_local_minimum(log).expect("a local minimum is detected without the escape too");
    assert!(found <= 15, "local minimum first detected at iteration {found}");
    assert!(log.iter().all(|r| alpha(r) == 1.0), "α moved without Algorithm 1");
    let window = StallSettings::default().window;
    assert!(log.len() >= window, "{} iterations", log.len());
    let stuck = largest_motion(log, log.len() - 1 - window / 2, log.len() - 1 - window / 2, window / 2);
    // It still creeps there (4.8 mm over those 300 iterations when this was written; under
    // 1 mm over the last 1000 of 3000 without the stall stop), its error no lower.
    assert!(stuck < 1e-2, "a joint moves by {stuck} over the last {} iterations", window / 2);
    let rotation = off.summary["final_rotation_error_rad"].as_f64().expect("final rotation error");
    assert!(rotation.to_degrees() > 150.0, "stuck {:.1}° from the goal", rotation.to_degrees());

    let _ = std::fs::remove_dir_all(&on.dir);
    let _ = std::fs::remove_dir_all(&off.dir);
}
