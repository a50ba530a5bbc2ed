//! Issue 4: the robot model (vpAfma6 limits, integration, saturation).

use constrained_servo::world::robot::{JointLimits, Robot, RobotSettings};
use constrained_servo::world::scenario::Scenario;
use nalgebra::Vector6;
use std::path::Path;

fn settings() -> RobotSettings {
    RobotSettings {
        period: 1.0 / 30.0,
        max_joint_velocity: Vector6::new(0.2, 0.2, 0.2, 0.7, 0.7, 0.7),
        experiment_limits: JointLimits::new(&[-0.3, -0.2, -0.3, -1.5, -0.05, -1.5], &[0.3, 0.2, 0.3, 1.5, 1.2, 1.5])
            .expect("limits"),
    }
}

#[test]
fn physical_limits_are_the_notes_ones() {
    let robot = Robot::new(Vector6::zeros(), settings()).expect("robot");
    let limits = robot.physical_limits();
    let q_min = [-0.6501, -0.6001, -0.5001, -2.7301, -0.1001, -1.5901];
    let q_max = [0.7001, 0.5201, 0.4601, 2.7301, 2.4801, 1.5901];
    for i in 0..6 {
        assert!((limits.lower[i] - q_min[i]).abs() < 1e-9, "q_min[{i}] = {}", limits.lower[i]);
        assert!((limits.upper[i] - q_max[i]).abs() < 1e-9, "q_max[{i}] = {}", limits.upper[i]);
    }
    assert_eq!(robot.experiment_limits(), &settings().experiment_limits);
}

#[test]
fn constant_velocity_for_one_second_lands_where_expected() {
    let q0 = Vector6::new(0.05, -0.1, 0.02, 0.3, 0.6, -0.2);
    let mut robot = Robot::new(q0, settings()).expect("robot");
    let q_dot = Vector6::new(0.05, -0.1, 0.08, 0.2, -0.3, 0.5);
    for _ in 0..30 {
        let step = robot.step(&q_dot).expect("step");
        assert!(!step.saturated);
    }
    let expected = q0 + q_dot;
    assert!((robot.q() - expected).norm() < 1e-12, "{:?} vs {:?}", robot.q(), expected);
    // The camera moved with the joints: translation joints move fMc by their displacement.
    let mut start = Robot::new(q0, settings()).expect("robot");
    let moved = robot.f_m_c().expect("fMc").translation.vector - start.f_m_c().expect("fMc").translation.vector;
    assert!(moved.norm() > 0.05);
    start.set_q(expected).expect("within limits");
    assert!(
        (start.f_m_c().expect("fMc").translation.vector - robot.f_m_c().expect("fMc").translation.vector).norm()
            < 1e-12
    );
}

#[test]
fn velocity_beyond_saturation_is_clipped() {
    let mut robot = Robot::new(Vector6::zeros(), settings()).expect("robot");
    let q_dot = Vector6::new(0.1, 0.0, 0.0, 1.4, 0.0, 0.0);
    let step = robot.step(&q_dot).expect("step");
    assert!(step.saturated);
    // Joint 4 asks twice its limit: everything is halved, the direction kept.
    assert!((step.applied[3] - 0.7).abs() < 1e-12, "{}", step.applied[3]);
    assert!((step.applied[0] - 0.05).abs() < 1e-12, "{}", step.applied[0]);
    assert!((robot.q()[3] - 0.7 / 30.0).abs() < 1e-12);
}

#[test]
fn joints_stop_at_physical_limits_and_bad_commands_are_refused() {
    let mut robot = Robot::new(Vector6::new(0.699, 0.0, 0.0, 0.0, 0.0, 0.0), settings()).expect("robot");
    let step = robot.step(&Vector6::new(0.2, 0.0, 0.0, 0.0, 0.0, 0.0)).expect("step");
    assert!(step.at_physical_limit[0]);
    assert!((robot.q()[0] - 0.7001).abs() < 1e-12);
    assert!(robot.step(&Vector6::new(f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0)).is_err());
    assert!((robot.q()[0] - 0.7001).abs() < 1e-12);
}

#[test]
fn the_default_scenario_builds_a_robot() {
    let scenario = Scenario::read(Path::new("data/scenarios/world_default.toml")).expect("scenario");
    let robot = Robot::new(scenario.q_start(), scenario.robot_settings()).expect("robot");
    assert!((robot.period() - 1.0 / 30.0).abs() < 1e-9);
}

#[test]
fn scenario_errors_name_the_field() {
    let text = std::fs::read_to_string("data/scenarios/world_default.toml").expect("scenario");
    let dir = std::env::temp_dir().join("cservo_world_robot_test");
    std::fs::create_dir_all(&dir).expect("temp dir");
    let bad = text.replace("dot_radius = 0.007", "dot_radius = -0.007").replace("../models/", "data/models/");
    let path = dir.join("bad.toml");
    std::fs::write(&path, bad).expect("write");
    let message = Scenario::read(&path).err().map(|e| e.to_string()).unwrap_or_default();
    assert!(message.contains("dot_radius"), "{message}");
    let bad = text.replace("px = 800.0", "px = 0.0");
    std::fs::write(&path, bad).expect("write");
    let message = Scenario::read(&path).err().map(|e| e.to_string()).unwrap_or_default();
    assert!(message.contains("eye_in_hand.px"), "{message}");
    let bad = text.replace("period = ", "perriod = ");
    std::fs::write(&path, bad).expect("write");
    let message = Scenario::read(&path).err().map(|e| e.to_string()).unwrap_or_default();
    assert!(message.contains("perriod"), "{message}");
}
