//! How the world of §V's experiment is searched for: a (1+1) evolution strategy over the start
//! joints, the desired pose, the eye-to-hand camera's position and the experiment limits of q2
//! and q3, scored by the margins of §V's events (`experiment::events`) on the world and on a few
//! worlds nudged within the tolerances of `cservo experiment --perturb` (fixed seeds, so the
//! score is deterministic). It prints the best world's values to paste into the scenario files.
//! Run: `cargo run --release --example design_world -- --evaluations 400 --worlds 3`.

use clap::Parser;
use constrained_servo::experiment::config::Experiment;
use constrained_servo::experiment::perturb::{perturb, world_events, Tolerances};
use constrained_servo::geometry::{pose_from_vector, pose_to_vector};
use constrained_servo::world::robot::{JointLimits, Robot};
use constrained_servo::world::scenario::Scenario;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::PathBuf;

#[derive(Parser)]
struct Args {
    #[arg(long, default_value = "data/scenarios/experiment_default.toml")]
    experiment: PathBuf,
    #[arg(long, default_value_t = 300)]
    evaluations: usize,
    /// Nudged worlds in the score, beside the world itself.
    #[arg(long, default_value_t = 3)]
    worlds: usize,
    #[arg(long, default_value_t = 7)]
    seed: u64,
    /// Initial step, as a multiple of each parameter's scale.
    #[arg(long, default_value_t = 1.0)]
    step: f64,
    #[arg(long, default_value = "/tmp/design_world")]
    scratch: PathBuf,
}

/// The searched parameters and their scales: 6 start joints, the desired pose (6), the
/// eye-to-hand camera's position (3), q2's lower and upper limits and q3's upper limit, the
/// object's yaw, the landmark's position on the camera (3), the eye-to-hand focal length (px),
/// eq 49's e1 (e0 = e1 / 10).
const N: usize = 24;
const SCALES: [f64; N] = [
    0.02, 0.02, 0.02, 0.05, 0.05, 0.05, 0.02, 0.02, 0.02, 0.05, 0.05, 0.05, 0.02, 0.02, 0.02, 0.01, 0.05, 0.01, 0.1,
    0.01, 0.01, 0.01, 50.0, 0.01,
];

fn apply(base: &(Experiment, Scenario), x: &[f64; N]) -> (Experiment, Scenario) {
    let (mut experiment, mut scenario) = (base.0.clone(), base.1.clone());
    let add = |values: &mut [f64], offsets: &[f64]| values.iter_mut().zip(offsets).for_each(|(v, d)| *v += d);
    add(&mut scenario.robot.q_start, &x[0..6]);
    let mut desired = pose_to_vector(&experiment.desired_c_m_o);
    add(&mut desired, &x[6..12]);
    experiment.desired_c_m_o = pose_from_vector(&desired);
    add(&mut scenario.eye_to_hand.f_m_c2[..3], &x[12..15]);
    scenario.robot.experiment_q_min[1] += x[15];
    scenario.robot.experiment_q_max[1] += x[16];
    scenario.robot.experiment_q_max[2] += x[17];
    scenario.object.f_m_o[5] += x[18];
    add(&mut scenario.landmark.c_m_o2[..3], &x[19..22]);
    let camera = &mut scenario.eye_to_hand.camera;
    let ratio = camera.py / camera.px;
    camera.px = (camera.px + x[22]).max(300.0);
    camera.py = camera.px * ratio;
    if let Some(progress) = experiment.controller.progress.as_mut() {
        progress.e1 = (progress.e1 + x[23]).max(0.005);
        progress.e0 = 0.1 * progress.e1;
    }
    (experiment, scenario)
}

/// Σ over events of the mean over worlds of the margin, capped at 0.5 so that no event buys
/// another's failure; and the count of (world, event) pairs held.
fn score(candidate: &(Experiment, Scenario), nudged: &[Scenario], args: &Args) -> (f64, usize, usize) {
    let (experiment, scenario) = candidate;
    let mut worlds = vec![scenario.clone()];
    // The same nudges applied to the candidate: each nudged world's offsets from the base.
    worlds.extend(nudged.iter().cloned());
    let mut totals: Vec<f64> = Vec::new();
    let (mut held, mut all) = (0, 0);
    for (w, world) in worlds.iter().enumerate() {
        let Ok(events) = world_events(experiment, world, &args.scratch, w) else {
            return (f64::NEG_INFINITY, 0, 0);
        };
        if totals.is_empty() {
            totals = vec![0.0; events.checks.len()];
        }
        for (t, c) in totals.iter_mut().zip(&events.checks) {
            *t += c.margin.min(0.5);
            held += usize::from(c.holds);
            all += 1;
        }
    }
    (totals.iter().sum::<f64>() / worlds.len() as f64, held, all)
}

fn nudges(scenario: &Scenario, physical: &JointLimits, count: usize, seed: u64) -> Vec<Scenario> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..count).map(|_| perturb(scenario, &Tolerances::default(), physical, &mut rng)).collect()
}

fn main() -> Result<(), String> {
    let args = Args::parse();
    let experiment = Experiment::read(&args.experiment).map_err(|e| e.to_string())?;
    let scenario = Scenario::read(&experiment.world_path).map_err(|e| e.to_string())?;
    let physical = Robot::afma6_limits().map_err(|e| e.to_string())?;
    let base = (experiment, scenario);
    let mut rng = ChaCha8Rng::seed_from_u64(args.seed);
    let mut best_x = [0.0; N];
    let evaluate = |x: &[f64; N]| {
        let candidate = apply(&base, x);
        let nudged = nudges(&candidate.1, &physical, args.worlds, 1000 + args.seed);
        score(&candidate, &nudged, &args)
    };
    let mut best = evaluate(&best_x);
    println!("start: score {:.3}, held {} of {}", best.0, best.1, best.2);
    let mut step = args.step;
    let mut successes = 0usize;
    for k in 1..=args.evaluations {
        let mut x = best_x;
        for (i, v) in x.iter_mut().enumerate() {
            let gauss: f64 = (0..12).map(|_| rng.random::<f64>()).sum::<f64>() - 6.0;
            *v += step * SCALES[i] * gauss;
        }
        let s = evaluate(&x);
        // Ties are taken: the search drifts across plateaus of the score.
        if s.0 >= best.0 {
            best = s;
            best_x = x;
            successes += 1;
            println!("{k}: score {:.3}, held {} of {}, step {step:.3}", best.0, best.1, best.2);
        }
        if k % 20 == 0 {
            // The 1/5 rule: widen after many successes, narrow after few.
            step *= if successes > 4 { 1.5 } else { 0.9 };
            if step < 0.05 {
                step = args.step;
            }
            successes = 0;
        }
    }
    let (experiment, scenario) = apply(&base, &best_x);
    println!("best: score {:.3}, held {} of {}", best.0, best.1, best.2);
    println!("q_start = {:?}", scenario.robot.q_start);
    println!("desired_c_m_o = {:?}", pose_to_vector(&experiment.desired_c_m_o));
    println!("f_m_c2 = {:?}", scenario.eye_to_hand.f_m_c2);
    println!("experiment_q_min = {:?}", scenario.robot.experiment_q_min);
    println!("experiment_q_max = {:?}", scenario.robot.experiment_q_max);
    println!("f_m_o = {:?}", scenario.object.f_m_o);
    println!("c_m_o2 = {:?}", scenario.landmark.c_m_o2);
    if let Some(p) = experiment.controller.progress {
        println!("progress e0, e1 = {}, {}", p.e0, p.e1);
    }
    println!("eye_to_hand px, py = {}, {}", scenario.eye_to_hand.camera.px, scenario.eye_to_hand.camera.py);
    Ok(())
}
