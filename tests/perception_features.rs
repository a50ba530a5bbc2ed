//! Issue 5: the features measured on rendered images agree with the ideal ones along a
//! closed-loop-like motion (with and without image noise), and an object leaving the view is
//! flagged in time, never with a wrong pose reported `ok`.

use constrained_servo::closed_loop::{Perception, PerceptionMode};
use constrained_servo::geometry::Pose;
use constrained_servo::perception::measurement::ideal_measurement;
use constrained_servo::perception::model_tracking::{FieldOfView, FrameStatus, ObjectTracker, TrackingHealth};
use constrained_servo::render::scene::SceneRenderer;
use constrained_servo::tasks::observe;
use constrained_servo::visp::EdgeTracker;
use constrained_servo::world::robot::Robot;
use constrained_servo::world::scenario::Scenario;
use constrained_servo::world::scene::Scene;
use nalgebra::{Point3, Translation3, UnitQuaternion, Vector3, Vector6};
use std::path::Path;

fn load(noise: f64) -> (Scenario, Scene) {
    let (mut scenario, _) = Scene::load(Path::new("data/scenarios/world_default.toml")).expect("scenario");
    scenario.render.noise_sigma = noise;
    let scene = Scene::from_scenario(&scenario).expect("scene");
    (scenario, scene)
}

/// A smooth joint motion from the start, as a servo would make: every joint drifts and turns.
fn motion(q_start: &Vector6<f64>, frame: usize, frames: usize) -> Vector6<f64> {
    let t = frame as f64 / frames as f64;
    let s = (std::f64::consts::PI * t).sin();
    q_start + Vector6::new(0.01 * s, -0.01 * s, -0.03 * t, 0.08 * t, -0.03 * s, 0.12 * t)
}

fn tracker(scenario: &Scenario, scene: &Scene) -> EdgeTracker {
    let mut tracker = EdgeTracker::new().expect("tracker");
    let config = scenario.tracker_config().expect("settings").expect("model.xml");
    config.apply(&mut tracker).expect("applied");
    tracker.set_camera(&scene.eye_in_hand.intrinsics).expect("camera");
    tracker.load_model(&scenario.object.model).expect("model");
    tracker
}

/// Worst differences between measured and ideal features over the motion: s_3d (mm, degrees),
/// s_2d and s_ext (pixels).
fn worst_differences(noise: f64) -> (f64, f64, f64, f64) {
    let (scenario, scene) = load(noise);
    let experiment_text = "world = \"unused.toml\"\ndesired_c_m_o = [0.0, 0.0, 0.5, 0.0, 0.0, 0.0]\n";
    let experiment = constrained_servo::experiment::config::Experiment::parse(experiment_text, Path::new("e.toml"))
        .expect("experiment");
    let mut images = Perception::new(PerceptionMode::Images, &scenario, &scene, &experiment.perception_settings())
        .expect("image perception");
    let mut robot = Robot::new(scenario.q_start(), scenario.robot_settings()).expect("robot");
    let cd_m_o = scene.c_m_o(&robot.f_m_c().expect("fMc"));
    let nodes: Vec<Point3<f64>> = scene.object.nodes.iter().map(|n| Point3::from(*n)).collect();
    let (mut mm, mut deg, mut node_px, mut dot_px) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let frames = 120;
    for frame in 0..frames {
        robot.set_q(motion(&scenario.q_start(), frame, frames)).expect("inside the limits");
        let f_m_c = robot.f_m_c().expect("fMc");
        let measured = images.perceive(&scene, &f_m_c, true).expect("perceive");
        let ideal = ideal_measurement(&scene, &f_m_c, &TrackingHealth::default(), true);
        let (measured_c_m_o, ideal_c_m_o) = (measured.c_m_o.expect("object tracked"), ideal.c_m_o.expect("in view"));
        // s_3d through c*Mc.
        let (a, b): (Pose, Pose) = (cd_m_o * measured_c_m_o.inverse(), cd_m_o * ideal_c_m_o.inverse());
        mm = mm.max(1e3 * (a.translation.vector - b.translation.vector).norm());
        deg = deg.max((a.inverse() * b).rotation.angle().to_degrees());
        let camera = &scene.eye_in_hand.intrinsics;
        for (m, i) in observe(&measured_c_m_o, &nodes).iter().zip(observe(&ideal_c_m_o, &nodes)) {
            let pixel = |p: &Vector3<f64>| camera.to_pixel(&nalgebra::Vector2::new(p.x, p.y));
            node_px = node_px.max((pixel(m) - pixel(&i)).norm());
        }
        let (measured_landmark, ideal_landmark) =
            (measured.landmark.expect("landmark localized"), ideal.landmark.expect("landmark in view"));
        for (m, i) in measured_landmark.dot_pixels.iter().zip(&ideal_landmark.dot_pixels) {
            dot_px = dot_px.max((m - i).norm());
        }
    }
    (mm, deg, node_px, dot_px)
}

#[test]
fn measured_features_agree_with_ideal_ones() {
    let (mm, deg, node_px, dot_px) = worst_differences(0.0);
    println!("noise-free: s_3d {mm:.2} mm {deg:.3}°, s_2d {node_px:.2} px, s_ext {dot_px:.2} px");
    assert!(mm <= 3.0 && deg <= 1.0, "s_3d: {mm:.2} mm, {deg:.3}°");
    assert!(node_px <= 1.5, "s_2d: {node_px:.2} px");
    assert!(dot_px <= 1.5, "s_ext: {dot_px:.2} px");
}

#[test]
fn measured_features_agree_through_image_noise() {
    let (mm, deg, node_px, dot_px) = worst_differences(3.0);
    println!("σ = 3: s_3d {mm:.2} mm {deg:.3}°, s_2d {node_px:.2} px, s_ext {dot_px:.2} px");
    assert!(mm <= 6.0 && deg <= 2.0, "s_3d: {mm:.2} mm, {deg:.3}°");
    assert!(node_px <= 3.0, "s_2d: {node_px:.2} px");
    assert!(dot_px <= 3.0, "s_ext: {dot_px:.2} px");
}

#[test]
fn object_leaving_the_view_is_flagged_in_time() {
    let (scenario, scene) = load(0.0);
    let mut renderer = SceneRenderer::new(&scene, scenario.render).expect("renderer");
    let robot = Robot::new(scenario.q_start(), scenario.robot_settings()).expect("robot");
    let f_m_c0 = robot.f_m_c().expect("fMc");
    let health = TrackingHealth::default();
    let nodes: Vec<Point3<f64>> = scene.object.nodes.iter().map(|n| Point3::from(*n)).collect();
    let field_of_view = FieldOfView {
        nodes: nodes.clone(),
        camera: scene.eye_in_hand.intrinsics.into(),
        size: (scene.eye_in_hand.width, scene.eye_in_hand.height),
    };
    let first = renderer.render_eye_in_hand(&f_m_c0).expect("render");
    let mut tracker = ObjectTracker::start(tracker(&scenario, &scene), &first, &scene.c_m_o(&f_m_c0), health)
        .expect("start")
        .with_field_of_view(field_of_view.clone());
    // The camera slides sideways, 3 mm per frame, until the object is out of the image.
    let mut quarter_out = None;
    let mut flagged = None;
    for frame in 0..200 {
        let f_m_c =
            f_m_c0 * Pose::from_parts(Translation3::new(0.003 * frame as f64, 0.0, 0.0), UnitQuaternion::identity());
        let truth = scene.c_m_o(&f_m_c);
        if quarter_out.is_none() && field_of_view.outside(&truth) * 4 >= nodes.len() {
            quarter_out = Some(frame);
        }
        let image = renderer.render_eye_in_hand(&f_m_c).expect("render");
        let tracked = tracker.track(&image).expect("track");
        match tracked.status {
            FrameStatus::Ok => {
                let estimate = tracked.c_m_o.expect("pose of an ok frame");
                let error = (estimate.translation.vector - truth.translation.vector).norm();
                assert!(error < 0.01, "frame {frame}: ok with a pose {:.1} mm off", 1e3 * error);
            }
            FrameStatus::Lost(_) => {
                flagged = Some(frame);
                break;
            }
        }
    }
    let (quarter_out, flagged) = (quarter_out.expect("a quarter went out"), flagged.expect("loss flagged"));
    println!("a quarter out at frame {quarter_out}, flagged at frame {flagged}");
    assert!(flagged <= quarter_out + 3, "flagged at {flagged}, a quarter out at {quarter_out}");
}
