//! `cservo landmark` on a rendered eye-to-hand stream: per-frame poses and dots in CSV.

use constrained_servo::geometry::Pose;
use constrained_servo::render::scene::SceneRenderer;
use constrained_servo::world::robot::Robot;
use constrained_servo::world::scene::Scene;
use nalgebra::{Translation3, UnitQuaternion};
use std::path::Path;
use std::process::Command;

#[test]
fn landmark_command_writes_poses_and_dots() {
    let scenario_path = Path::new("data/scenarios/world_default.toml");
    let (scenario, scene) = Scene::load(scenario_path).expect("scenario");
    let robot = Robot::new(scenario.q_start(), scenario.robot_settings()).expect("robot");
    let mut renderer = SceneRenderer::new(&scene, scenario.render).expect("renderer");
    let dir = std::env::temp_dir().join(format!("cservo_landmark_cli_{}", std::process::id()));
    let images = dir.join("images");
    std::fs::create_dir_all(&images).expect("temp dir");
    let f_m_c0 = robot.f_m_c().expect("fMc");
    let frames = 5;
    for k in 0..frames {
        let shift = Pose::from_parts(Translation3::new(0.0, 0.003 * k as f64, 0.0), UnitQuaternion::identity());
        let image = renderer.render_eye_to_hand(&(shift * f_m_c0)).expect("render");
        image.write(&images.join(format!("frame{k:04}.png"))).expect("write");
    }
    let c = scene.eye_to_hand.intrinsics;
    let xml = format!(
        "<?xml version=\"1.0\"?><root><camera><name>eye_to_hand</name><image_width>640</image_width>\
         <image_height>480</image_height><model><type>perspectiveProjWithoutDistortion</type><px>{}</px>\
         <py>{}</py><u0>{}</u0><v0>{}</v0></model></camera></root>",
        c.px, c.py, c.u0, c.v0
    );
    let camera = dir.join("camera.xml");
    std::fs::write(&camera, xml).expect("camera xml");
    let out = dir.join("out");
    let status = Command::new(env!("CARGO_BIN_EXE_cservo"))
        .args(["landmark", "--images"])
        .arg(images.join("frame%04d.png"))
        .arg("--camera")
        .arg(&camera)
        .arg("--scenario")
        .arg(scenario_path)
        .arg("--out")
        .arg(&out)
        .status()
        .expect("cservo runs");
    assert!(status.success());
    let poses = std::fs::read_to_string(out.join("landmark.csv")).expect("landmark.csv");
    let rows: Vec<&str> = poses.lines().skip(1).collect();
    assert_eq!(rows.len(), frames);
    assert!(rows.iter().all(|r| r.ends_with(",ok")), "{poses}");
    assert!(rows[0].contains(",true,") && rows[1].contains(",false,"), "{poses}");
    let dots = std::fs::read_to_string(out.join("dots.csv")).expect("dots.csv");
    assert_eq!(dots.lines().count(), 1 + 30 * frames);
    // The first pose agrees with the truth within 3 mm.
    let fields: Vec<f64> = rows[0].split(',').skip(1).take(3).map(|v| v.parse().expect("number")).collect();
    let truth = scene.c2_m_o2(&f_m_c0).translation.vector;
    let error = ((fields[0] - truth.x).powi(2) + (fields[1] - truth.y).powi(2) + (fields[2] - truth.z).powi(2)).sqrt();
    assert!(error < 3e-3, "{error}");
    let _ = std::fs::remove_dir_all(&dir);
}
