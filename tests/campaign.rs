//! The free-flying campaign: deterministic whatever the threads, and the visibility constraint
//! keeps the object in view where PBVS alone loses it.

use constrained_servo::camera::Intrinsics;
use constrained_servo::campaign::poses::{random_poses, PoseSampling};
use constrained_servo::campaign::run::{run_pairs, summarize};
use constrained_servo::campaign::servoing::{CampaignCase, ServoingSetup};
use nalgebra::Point3;
use std::sync::atomic::AtomicBool;

/// An extruded L: 6 profile vertices at two heights, 12 nodes (centred on the origin).
fn l_block() -> Vec<Point3<f64>> {
    let profile = [(0.0, 0.0), (0.12, 0.0), (0.12, 0.05), (0.05, 0.05), (0.05, 0.12), (0.0, 0.12)];
    [0.0, 0.06].iter().flat_map(|&z| profile.iter().map(move |&(x, y)| Point3::new(x - 0.05, y - 0.05, z))).collect()
}

fn setup(case: CampaignCase) -> ServoingSetup {
    let camera = Intrinsics { px: 600.0, py: 600.0, u0: 320.0, v0: 240.0 };
    ServoingSetup::paper(case, l_block(), camera, (640, 480)).expect("setup")
}

#[test]
fn same_seed_same_rows_whatever_the_threads() {
    let setup = setup(CampaignCase::Visibility);
    let poses =
        random_poses(8, 42, &setup.nodes, &setup.camera, setup.image_size, &PoseSampling::default()).expect("poses");
    let never = AtomicBool::new(false);
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("pool");
    let two = rayon::ThreadPoolBuilder::new().num_threads(2).build().expect("pool");
    let a = one.install(|| run_pairs(&poses, &setup, &never, &|| {}, None));
    let b = two.install(|| run_pairs(&poses, &setup, &never, &|| {}, None));
    assert_eq!(a.len(), 56);
    assert_eq!(a, b);
}

#[test]
fn visibility_keeps_the_object_in_view() {
    let poses =
        random_poses(12, 5, &l_block(), &setup(CampaignCase::Pbvs).camera, (640, 480), &PoseSampling::default())
            .expect("poses");
    let never = AtomicBool::new(false);
    let with = run_pairs(&poses, &setup(CampaignCase::Visibility), &never, &|| {}, None);
    let without = run_pairs(&poses, &setup(CampaignCase::Pbvs), &never, &|| {}, None);
    let with = summarize(&with, 132, 0.0, false);
    let without = summarize(&without, 132, 0.0, false);
    eprintln!("with visibility: {with:?}\nPBVS alone: {without:?}");
    assert_eq!(with.violations, 0, "the constraint must hold in every run");
    assert!(with.converged_ratio >= 0.9, "converged {}", with.converged_ratio);
    assert!(without.violations > 0, "PBVS alone should lose the object in some runs");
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
    assert!(status.success(), "an interrupted campaign still writes its files and exits 0");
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
    use constrained_servo::campaign::servoing::{servo_measured, StopReason};
    use constrained_servo::geometry::Pose;
    use nalgebra::{Translation3, UnitQuaternion};
    let setup = setup(CampaignCase::Visibility);
    let goal = Pose::from_parts(Translation3::new(0.0, 0.0, 0.5), UnitQuaternion::identity());
    let start =
        Pose::from_parts(Translation3::new(0.03, -0.02, 0.55), UnitQuaternion::from_euler_angles(0.0, 0.0, 0.3));
    let never = || false;
    let biased = |bias: f64| {
        let offset = Pose::from_parts(Translation3::new(bias, 0.0, 0.0), UnitQuaternion::identity());
        servo_measured(&start, &goal, &setup, &never, &mut |c_m_o: &Pose| Ok(offset * c_m_o))
    };
    let small = biased(0.002);
    assert_eq!(small.stop_reason, StopReason::Converged, "{small:?}");
    assert!((small.translation_error - 0.002).abs() < 1e-3, "the true error is kept: {small:?}");
    let large = biased(0.05);
    assert_eq!(large.stop_reason, StopReason::TrackerOff, "{large:?}");
    assert!(!large.converged());
}
