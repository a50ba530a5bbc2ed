//! Issue 4: ViSP's edge tracker, started at the true pose, follows a rendered 300-frame smooth
//! camera motion around the object, every frame within 3 mm and 1.5° of the truth; with the
//! RGB-D camera (ViSP's depth features beside the edges, this project's addition) closer still.

use constrained_servo::geometry::Pose;
use constrained_servo::perception::model_tracking::{FrameStatus, ObjectTracker, TrackingHealth};
use constrained_servo::perception::tracker_config::TrackerConfig;
use constrained_servo::render::depth::{DepthNoise, DepthRenderer};
use constrained_servo::render::scene::SceneRenderer;
use constrained_servo::visp::{DepthFeatures, EdgeTracker, KltSettings};
use constrained_servo::world::robot::Robot;
use constrained_servo::world::scenario::Scenario;
use constrained_servo::world::scene::Scene;
use nalgebra::{Translation3, UnitQuaternion, Vector3};
use std::path::Path;

/// The camera orbits the vertical axis through the object (±20°) while moving along its optical
/// axis (±6 cm) and rolling (±10°): smooth, periodic, back to the start after 300 frames.
fn camera_motion(scene: &Scene, f_m_c0: &Pose, frame: usize, frames: usize) -> Pose {
    let phase = std::f64::consts::TAU * frame as f64 / frames as f64;
    let centre = scene.f_m_o.translation.vector + Vector3::new(0.0, 0.0, -0.04);
    let to_centre = Translation3::from(centre);
    let orbit = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.35 * phase.sin());
    let orbit = Pose::from_parts(to_centre, orbit) * Pose::from_parts(to_centre.inverse(), UnitQuaternion::identity());
    let along_axis = Pose::from_parts(
        Translation3::new(0.0, 0.0, 0.06 * (2.0 * phase).sin()),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.17 * (1.0 - phase.cos())),
    );
    orbit * f_m_c0 * along_axis
}

/// The default world, the camera's start pose fMc there, and a renderer of its views.
fn orbit_world() -> (Scenario, Scene, Pose, SceneRenderer) {
    let (scenario, scene) = Scene::load(Path::new("data/scenarios/world_default.toml")).expect("default scenario");
    let robot = Robot::new(scenario.q_start(), scenario.robot_settings()).expect("robot");
    let f_m_c0 = robot.f_m_c().expect("fMc");
    let renderer = SceneRenderer::new(&scene, scenario.render).expect("renderer");
    (scenario, scene, f_m_c0, renderer)
}

/// The world's tracker with `hex_prism.xml`; the edge + KLT hybrid with `klt`; with depth
/// features beside the edges (the RGB-D camera, this project's addition) with `depth`.
fn hex_prism_tracker(
    scenario: &Scenario,
    scene: &Scene,
    klt: Option<&KltSettings>,
    depth: Option<&DepthFeatures>,
) -> EdgeTracker {
    let mut tracker = EdgeTracker::new().expect("tracker");
    TrackerConfig::read(Path::new("data/models/hex_prism.xml"))
        .expect("tracker settings")
        .apply(&mut tracker)
        .expect("applied");
    tracker.set_camera(&scene.eye_in_hand.intrinsics).expect("camera");
    if let Some(klt) = klt {
        tracker.use_klt(klt).expect("klt");
    }
    if let Some(depth) = depth {
        tracker.use_depth(depth).expect("depth features");
    }
    tracker.load_model(&scenario.object.model).expect("model");
    tracker
}

#[test]
fn edge_tracker_follows_a_rendered_orbit() {
    let (scenario, scene, f_m_c0, mut renderer) = orbit_world();

    let tracker = hex_prism_tracker(&scenario, &scene, None, None);

    let frames = 300;
    let first = renderer.render_eye_in_hand(&f_m_c0).expect("render");
    let mut tracker =
        ObjectTracker::start(tracker, &first, &scene.c_m_o(&f_m_c0), TrackingHealth::default()).expect("start");
    let (mut worst_mm, mut worst_deg) = (0.0f64, 0.0f64);
    for frame in 0..frames {
        let f_m_c = camera_motion(&scene, &f_m_c0, frame, frames);
        let image = renderer.render_eye_in_hand(&f_m_c).expect("render");
        let tracked = tracker.track(&image).expect("track");
        assert_eq!(tracked.status, FrameStatus::Ok, "frame {frame}");
        let estimate = tracked.c_m_o.expect("pose of an ok frame");
        let truth = scene.c_m_o(&f_m_c);
        let error = truth.inverse() * estimate;
        let mm = 1e3 * (estimate.translation.vector - truth.translation.vector).norm();
        let deg = error.rotation.angle().to_degrees();
        worst_mm = worst_mm.max(mm);
        worst_deg = worst_deg.max(deg);
        assert!(mm <= 3.0 && deg <= 1.5, "frame {frame}: {mm:.2} mm, {deg:.3}°");
    }
    println!("300 frames tracked: worst {worst_mm:.3} mm, {worst_deg:.4}°");
}

/// The edge + KLT hybrid on the speckled object (`render.object_texture`) follows the same orbit,
/// its pose resting on KLT points in every frame as well as on the moving edges.
#[test]
fn hybrid_tracker_follows_the_orbit_on_the_textured_object() {
    let (mut scenario, scene) = Scene::load(Path::new("data/scenarios/world_default.toml")).expect("default scenario");
    scenario.render.object_texture = true;
    let robot = Robot::new(scenario.q_start(), scenario.robot_settings()).expect("robot");
    let f_m_c0 = robot.f_m_c().expect("fMc");
    let mut renderer = SceneRenderer::new(&scene, scenario.render).expect("renderer");
    let mut plain = SceneRenderer::new(&scene, Default::default()).expect("renderer");
    let (textured_first, plain_first) =
        (renderer.render_eye_in_hand(&f_m_c0).expect("render"), plain.render_eye_in_hand(&f_m_c0).expect("render"));
    let differing = textured_first.pixels().iter().zip(plain_first.pixels()).filter(|(a, b)| a != b).count();
    assert!(differing > 500, "the speckles change {differing} pixels");

    let tracker = hex_prism_tracker(&scenario, &scene, Some(&KltSettings::default()), None);
    assert!(tracker.uses_klt());
    let mut tracker = ObjectTracker::start(tracker, &textured_first, &scene.c_m_o(&f_m_c0), TrackingHealth::default())
        .expect("start");
    let frames = 300;
    let (mut worst_mm, mut worst_deg, mut fewest_klt) = (0.0f64, 0.0f64, u32::MAX);
    for frame in 0..frames {
        let f_m_c = camera_motion(&scene, &f_m_c0, frame, frames);
        let image = renderer.render_eye_in_hand(&f_m_c).expect("render");
        let tracked = tracker.track(&image).expect("track");
        assert_eq!(tracked.status, FrameStatus::Ok, "frame {frame}");
        fewest_klt = fewest_klt.min(tracker.tracker().klt_points().expect("klt points"));
        let estimate = tracked.c_m_o.expect("pose of an ok frame");
        let truth = scene.c_m_o(&f_m_c);
        let mm = 1e3 * (estimate.translation.vector - truth.translation.vector).norm();
        let deg = (truth.inverse() * estimate).rotation.angle().to_degrees();
        worst_mm = worst_mm.max(mm);
        worst_deg = worst_deg.max(deg);
        assert!(mm <= 3.0 && deg <= 1.5, "frame {frame}: {mm:.2} mm, {deg:.3}°");
    }
    assert!(fewest_klt >= 20, "as few as {fewest_klt} KLT points in a frame");
    println!("hybrid, 300 frames: worst {worst_mm:.3} mm, {worst_deg:.4}°, at least {fewest_klt} KLT points");
}

/// Worst translation (mm) and rotation (°) error over the orbit, every frame trusted; depth
/// features when `features`, with depth noise when `noise`.
fn depth_orbit(features: Option<DepthFeatures>, noise: Option<DepthNoise>, frames: usize) -> (f64, f64) {
    let (scenario, scene, f_m_c0, mut renderer) = orbit_world();
    let mut depth = DepthRenderer::new(&scene, noise).expect("depth renderer");
    let tracker = hex_prism_tracker(&scenario, &scene, None, features.as_ref());
    let first = renderer.render_eye_in_hand(&f_m_c0).expect("render");
    let mut tracker =
        ObjectTracker::start(tracker, &first, &scene.c_m_o(&f_m_c0), TrackingHealth::default()).expect("start");
    let (mut worst_mm, mut worst_deg) = (0.0f64, 0.0f64);
    for frame in 0..frames {
        let f_m_c = camera_motion(&scene, &f_m_c0, frame, frames);
        let image = renderer.render_eye_in_hand(&f_m_c).expect("render");
        let tracked = match features {
            Some(_) => tracker.track_depth(&image, &depth.render(&f_m_c, None)).expect("track"),
            None => tracker.track(&image).expect("track"),
        };
        assert_eq!(tracked.status, FrameStatus::Ok, "frame {frame}");
        if features.is_some() {
            let (normal, dense) = tracker.tracker().depth_features().expect("depth features");
            assert!(normal + dense > 0, "frame {frame}: no depth feature");
        }
        let estimate = tracked.c_m_o.expect("pose of an ok frame");
        let truth = scene.c_m_o(&f_m_c);
        let mm = 1e3 * (estimate.translation.vector - truth.translation.vector).norm();
        let deg = (truth.inverse() * estimate).rotation.angle().to_degrees();
        worst_mm = worst_mm.max(mm);
        worst_deg = worst_deg.max(deg);
    }
    (worst_mm, worst_deg)
}

/// Measured: edges alone worst 2.354 mm / 0.497°; depth-normal 0.450 mm / 0.152°; dense depth
/// 0.287 mm / 0.187°; depth-normal with 1 mm noise at 0.5 m 0.538 mm / 0.217°. Depth brings the
/// worst translation to under half the edges' and the rotation under theirs, noise included.
#[test]
fn depth_tracker_follows_a_rendered_orbit() {
    let (edge_mm, edge_deg) = depth_orbit(None, None, 100);
    println!("edges alone: worst {edge_mm:.3} mm, {edge_deg:.4}°");
    assert!(edge_mm < 3.0 && edge_deg < 0.6, "edges alone: {edge_mm} mm, {edge_deg}°");
    for (name, features, noise, bound_mm, bound_deg) in [
        ("depth-normal", DepthFeatures::default(), None, 0.6, 0.2),
        ("dense depth", DepthFeatures { normal: false, dense: true, ..DepthFeatures::default() }, None, 0.4, 0.25),
        ("depth-normal, noise 1 mm at 0.5 m", DepthFeatures::default(), Some(DepthNoise::default()), 0.7, 0.3),
    ] {
        let (mm, deg) = depth_orbit(Some(features), noise, 100);
        println!("{name}: worst {mm:.3} mm, {deg:.4}°");
        assert!(mm < bound_mm && deg < bound_deg, "{name}: {mm} mm, {deg}°");
        assert!(
            mm < 0.5 * edge_mm && deg < edge_deg,
            "{name}: {mm} mm, {deg}° against edges' {edge_mm} mm, {edge_deg}°"
        );
    }
}

/// A restart of the RGB-D tracker from a predicted pose leaves out the second moving-edge
/// search but still segments the frame's point cloud: on the orbit it tracks as `init_from_pose`
/// then `track_depth` do, with the same depth features each frame, and on this orbit the same
/// poses bit for bit (they could part only where a site's second search stepped along a tie of
/// its convolution).
#[test]
fn the_rgbd_restart_skips_the_second_edge_search_and_still_segments_the_cloud() {
    let (scenario, scene, f_m_c0, mut renderer) = orbit_world();
    let mut depth = DepthRenderer::new(&scene, None).expect("depth renderer");
    let features = DepthFeatures::default();
    let mut two_calls = hex_prism_tracker(&scenario, &scene, None, Some(&features));
    let mut one_call = hex_prism_tracker(&scenario, &scene, None, Some(&features));
    let first = renderer.render_eye_in_hand(&f_m_c0).expect("render");
    let mut predicted = scene.c_m_o(&f_m_c0);
    two_calls.init_from_pose(&first, &predicted).expect("start");
    one_call.init_from_pose(&first, &predicted).expect("start");
    let (mut same, mut worst_mm, mut worst_deg) = (0, 0.0f64, 0.0f64);
    let frames = 60;
    for frame in 0..frames {
        let f_m_c = camera_motion(&scene, &f_m_c0, frame, 300);
        let image = renderer.render_eye_in_hand(&f_m_c).expect("render");
        let depth_image = depth.render(&f_m_c, None);
        two_calls.init_from_pose(&image, &predicted).expect("restart");
        two_calls.track_depth(&image, &depth_image).expect("track");
        one_call.track_depth_from(&image, &depth_image, &predicted).expect("track from the prediction");
        let (a, b) = (two_calls.pose().expect("pose"), one_call.pose().expect("pose"));
        let (normal_a, _) = two_calls.depth_features().expect("features");
        let (normal_b, _) = one_call.depth_features().expect("features");
        assert!(
            normal_b > 0 && normal_b == normal_a,
            "frame {frame}: depth-normal features {normal_b}, {normal_a} with both calls"
        );
        same += (a.to_homogeneous() == b.to_homogeneous()) as usize;
        worst_mm = worst_mm.max(1e3 * (a.translation.vector - b.translation.vector).norm());
        worst_deg = worst_deg.max((a.inverse() * b).rotation.angle().to_degrees());
        predicted = b;
    }
    println!("{same} of {frames} frames bit for bit; worst {worst_mm:.2e} mm, {worst_deg:.2e}°");
    assert_eq!(same, frames, "frames bit for bit; worst {worst_mm} mm, {worst_deg}° apart");
}
