//! The free-flying campaign: deterministic whatever the threads, and the visibility constraint
//! keeps the object in view where PBVS alone loses it.

use constrained_servo::campaign::poses::{random_poses, PoseSampling};
use constrained_servo::campaign::run::{run_pairs, summarize};
use constrained_servo::campaign::servoing::{CampaignCase, ServoingSetup};
use constrained_servo::closed_loop::PerceptionMode;
use constrained_servo::geometry::Pose;
use constrained_servo::world::scenario::Scenario;
use constrained_servo::world::scene::Scene;
use nalgebra::Point3;
use std::path::Path;
use std::sync::atomic::AtomicBool;

fn world() -> (Scenario, Scene) {
    Scene::load(Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/data/scenarios/world_default.toml"))).expect("world")
}

fn poses(scene: &Scene, count: usize, seed: u64) -> Vec<Pose> {
    let nodes: Vec<Point3<f64>> = scene.object.nodes.iter().map(|n| Point3::from(*n)).collect();
    let camera = scene.eye_in_hand;
    random_poses(count, seed, &nodes, &camera.intrinsics, (camera.width, camera.height), &PoseSampling::default())
        .expect("poses")
}

#[test]
fn same_seed_same_rows_whatever_the_threads() {
    let (scenario, scene) = world();
    let setup = ServoingSetup::paper(CampaignCase::Visibility);
    let poses = poses(&scene, 8, 42);
    let never = AtomicBool::new(false);
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("pool");
    let two = rayon::ThreadPoolBuilder::new().num_threads(2).build().expect("pool");
    let run = || run_pairs((&scenario, &scene), &poses, &setup, PerceptionMode::Ideal, &never, &|| {});
    let a = one.install(run);
    let b = two.install(run);
    assert_eq!(a.len(), 56);
    assert_eq!(a, b);
}

/// §V-F: with the visibility constraint (the paper's law, no step guard) nearly every run
/// converges and keeps the object in view; PBVS alone loses it in many runs.
#[test]
fn visibility_keeps_the_object_in_view() {
    let (scenario, scene) = world();
    let poses = poses(&scene, 12, 5);
    let never = AtomicBool::new(false);
    let run = |case| {
        let rows =
            run_pairs((&scenario, &scene), &poses, &ServoingSetup::paper(case), PerceptionMode::Ideal, &never, &|| {});
        summarize(&rows, 132, 0.0, false)
    };
    let with = run(CampaignCase::Visibility);
    let without = run(CampaignCase::Pbvs);
    eprintln!("with visibility: {with:?}\nPBVS alone: {without:?}");
    assert!(with.converged_ratio >= 0.9, "converged {}", with.converged_ratio);
    assert!(with.violations * 10 <= with.runs, "{} of {} runs lost a node", with.violations, with.runs);
    assert!(without.violations > 2 * with.violations.max(1), "PBVS alone should lose the object far more often");
}

#[test]
fn ctrl_c_keeps_the_finished_runs() {
    let out = std::env::temp_dir().join(format!("cservo-campaign-interrupt-{}", std::process::id()));
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_cservo"))
        .args(["campaign", "--poses", "150", "--out"])
        .arg(&out)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("start cservo campaign");
    std::thread::sleep(std::time::Duration::from_millis(1500));
    // SIGINT, as Ctrl-C sends it.
    let sent = std::process::Command::new("kill").args(["-INT", &child.id().to_string()]).status().expect("kill");
    assert!(sent.success());
    let status = child.wait().expect("wait");
    assert_eq!(status.code(), Some(130), "an interrupted campaign writes its files and exits 130 (SIGINT)");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary.json")).expect("JSON");
    assert_eq!(summary["interrupted"], true);
    let runs = summary["runs"].as_u64().expect("runs");
    assert!(runs > 0 && runs < 150 * 149, "{runs} runs kept");
    let rows = std::fs::read_to_string(out.join("runs.csv")).expect("runs.csv").lines().count() as u64;
    assert_eq!(rows, runs + 1, "one row per finished run, plus the header");
}

/// With a measured pose, `converged` is the controller's own test on what it measures; a
/// tracker that holds a pose far from the truth ends the run as `tracker_off`, not converged.
#[test]
fn convergence_is_measured_and_a_wrong_pose_is_flagged() {
    use constrained_servo::campaign::servoing::{servo, StopReason};
    use constrained_servo::closed_loop::{LoopError, Measure, Perception};
    use constrained_servo::perception::measurement::{Lost, Measurement, Sensor};
    use nalgebra::{Translation3, UnitQuaternion};

    /// The true cMo seen through a constant offset.
    struct Biased(Pose);
    impl Measure for Biased {
        fn measure(&mut self, scene: &Scene, f_m_c: &Pose, _: bool) -> Result<Measurement, LoopError> {
            let unused = Lost { sensor: Sensor::EyeToHand, reason: "unused".to_owned() };
            Ok(Measurement { c_m_o: Ok(self.0 * scene.c_m_o(f_m_c)), landmark: Err(unused) })
        }
    }
    let (_, scene) = world();
    let setup = ServoingSetup::paper(CampaignCase::Visibility);
    let goal = Pose::from_parts(Translation3::new(0.0, 0.0, 0.5), UnitQuaternion::identity());
    let start =
        Pose::from_parts(Translation3::new(0.03, -0.02, 0.55), UnitQuaternion::from_euler_angles(0.0, 0.0, 0.3));
    let biased = |bias: f64| {
        let offset = Pose::from_parts(Translation3::new(bias, 0.0, 0.0), UnitQuaternion::identity());
        let mut perception = Perception::custom(Biased(offset));
        servo(&scene, &start, &goal, &setup, &mut perception, &|| false).expect("servo")
    };
    let small = biased(0.002);
    assert_eq!(small.stop_reason, StopReason::Converged, "{small:?}");
    assert!((small.translation_error - 0.002).abs() < 1e-3, "the true error is kept: {small:?}");
    let large = biased(0.05);
    assert_eq!(large.stop_reason, StopReason::TrackerOff, "{large:?}");
    assert!(!large.converged());
}
