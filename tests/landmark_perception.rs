//! Issues 4 and 5: the landmark in the eye-to-hand image (tag, 30 dots, pose), the tag detector
//! on ViSP's own benchmark image, and a landmark leaving the view being flagged lost in time.

use constrained_servo::geometry::Pose;
use constrained_servo::image::GrayImage;
use constrained_servo::perception::landmark::{LandmarkModel, LandmarkQuality, LandmarkStatus, LandmarkTracker};
use constrained_servo::render::scene::SceneRenderer;
use constrained_servo::visp::{DetectorSettings, TagDetector};
use constrained_servo::world::robot::Robot;
use constrained_servo::world::scene::Scene;
use nalgebra::{Translation3, UnitQuaternion, Vector2, Vector3};
use std::path::Path;

fn world() -> (Scene, SceneRenderer, Pose) {
    let (scenario, scene) = Scene::load(Path::new("data/scenarios/world_default.toml")).expect("scenario");
    let robot = Robot::new(scenario.q_start(), scenario.robot_settings()).expect("robot");
    let renderer = SceneRenderer::new(&scene, scenario.render).expect("renderer");
    (scene, renderer, robot.f_m_c().expect("fMc"))
}

fn errors(truth: &Pose, estimate: &Pose) -> (f64, f64) {
    let mm = 1e3 * (truth.translation.vector - estimate.translation.vector).norm();
    let deg = (truth.inverse() * estimate).rotation.angle().to_degrees();
    (mm, deg)
}

#[test]
fn landmark_is_found_and_localized_in_the_eye_to_hand_image() {
    let (scene, mut renderer, f_m_c) = world();
    let image = renderer.render_eye_to_hand(&f_m_c).expect("render");
    let mut tracker = LandmarkTracker::new(
        LandmarkModel::from_layout(&scene.landmark),
        scene.eye_to_hand,
        LandmarkQuality::default(),
    )
    .expect("tracker");
    let frame = tracker.process(&image).expect("process");
    assert!(frame.is_ok(), "{:?}", frame.status);
    assert!(frame.from_tag);
    assert_eq!(frame.dots.iter().flatten().count(), 30);
    let truth = scene.c2_m_o2(&f_m_c);
    let (mm, deg) = errors(&truth, &frame.c2_m_o2.expect("pose"));
    println!("landmark pose error {mm:.3} mm, {deg:.4}°, rms {:.3} px", frame.rms_px.unwrap_or(f64::NAN));
    assert!(mm <= 3.0 && deg <= 1.0, "{mm:.3} mm, {deg:.3}°");
    for (found, truth) in frame.dots.iter().flatten().zip(scene.landmark_dots_in_c2(&f_m_c)) {
        let projected = scene.eye_to_hand.intrinsics.project(&truth).expect("in front");
        assert!((found - projected).norm() < 0.5, "dot at {found:?}, projects to {projected:?}");
    }
    // The next frames are tracked (not re-detected).
    let moved = Pose::from_parts(Translation3::new(0.0, 0.004, -0.003), UnitQuaternion::identity()) * f_m_c;
    let frame = tracker.process(&renderer.render_eye_to_hand(&moved).expect("render")).expect("process");
    assert!(frame.is_ok() && !frame.from_tag, "{:?}", frame.status);
    let (mm, deg) = errors(&scene.c2_m_o2(&moved), &frame.c2_m_o2.expect("pose"));
    assert!(mm <= 3.0 && deg <= 1.0, "{mm:.3} mm, {deg:.3}°");
}

/// Reads ViSP's `corners_tag36_11.txt`: blocks of an id line then four `u v` lines.
fn benchmark_corners(path: &Path) -> Vec<(u32, [Vector2<f64>; 4])> {
    let text = std::fs::read_to_string(path).expect("corners file");
    let lines: Vec<&str> = text.lines().map(str::trim).filter(|l| !l.is_empty()).collect();
    lines
        .chunks(5)
        .map(|block| {
            let id = block[0].parse().expect("tag id");
            let corner = |l: &str| {
                let v: Vec<f64> = l.split_whitespace().map(|t| t.parse().expect("coordinate")).collect();
                Vector2::new(v[0], v[1])
            };
            (id, [corner(block[1]), corner(block[2]), corner(block[3]), corner(block[4])])
        })
        .collect()
}

#[test]
fn tag_detector_finds_the_visp_benchmark_corners() {
    let dir = Path::new("/usr/share/visp-images-data/ViSP-images/AprilTag/benchmark/640x480");
    let image = GrayImage::read(&dir.join("tag36_11_640x480.png")).expect("benchmark image");
    let expected = benchmark_corners(&dir.join("corners_tag36_11.txt"));
    assert!(!expected.is_empty());
    let mut detector = TagDetector::new(&DetectorSettings::default()).expect("detector");
    let found = detector.detect(&image).expect("detect");
    let mut worst = 0.0f64;
    for (id, corners) in &expected {
        let detection = found.iter().find(|d| d.id == *id).unwrap_or_else(|| panic!("tag {id} not detected"));
        for (k, (a, b)) in detection.corners.iter().zip(corners).enumerate() {
            let error = (a - b).norm();
            worst = worst.max(error);
            assert!(error <= 1.0, "tag {id} corner {k}: {a:?} vs {b:?} ({error:.3} px)");
        }
    }
    println!("{} tags, worst corner error {worst:.3} px", expected.len());
}

#[test]
fn landmark_leaving_the_view_is_flagged_lost_in_time() {
    let (scene, mut renderer, f_m_c0) = world();
    let mut tracker = LandmarkTracker::new(
        LandmarkModel::from_layout(&scene.landmark),
        scene.eye_to_hand,
        LandmarkQuality::default(),
    )
    .expect("tracker");
    let (width, height) = (scene.eye_to_hand.width as f64, scene.eye_to_hand.height as f64);
    // Up then sideways in the eye-to-hand image (the base frame's −z and +y), 4 mm per frame.
    for direction in [Vector3::new(0.0, 0.0, -1.0), Vector3::new(0.0, 1.0, 0.0)] {
        let mut quarter_out_at = None;
        let mut lost_at = None;
        for frame in 0..120 {
            let shift = Translation3::from(0.004 * frame as f64 * direction);
            let f_m_c = Pose::from_parts(shift, UnitQuaternion::identity()) * f_m_c0;
            let outside = scene
                .landmark_dots_in_c2(&f_m_c)
                .iter()
                .filter(|d| {
                    scene
                        .eye_to_hand
                        .intrinsics
                        .project(d)
                        .is_none_or(|p| p.x < 0.0 || p.y < 0.0 || p.x > width - 1.0 || p.y > height - 1.0)
                })
                .count();
            if outside * 4 >= 30 && quarter_out_at.is_none() {
                quarter_out_at = Some(frame);
            }
            if quarter_out_at.is_some_and(|q| frame > q + 8) {
                break;
            }
            let measured = tracker.process(&renderer.render_eye_to_hand(&f_m_c).expect("render")).expect("process");
            match measured.c2_m_o2 {
                Some(pose) => {
                    let (mm, _) = errors(&scene.c2_m_o2(&f_m_c), &pose);
                    assert!(mm <= 10.0, "frame {frame}: ok with an error of {mm:.1} mm");
                    if let Some(q) = quarter_out_at {
                        assert!(frame < q + 3, "frame {frame}: still ok, a quarter out since frame {q}");
                    }
                }
                None => {
                    lost_at.get_or_insert(frame);
                }
            }
        }
        let (q, l) = (quarter_out_at.expect("the landmark leaves"), lost_at.expect("flagged lost"));
        println!("direction {direction:?}: quarter out at frame {q}, lost at frame {l}");
        assert!(l <= q + 3);
        tracker = LandmarkTracker::new(
            LandmarkModel::from_layout(&scene.landmark),
            scene.eye_to_hand,
            LandmarkQuality::default(),
        )
        .expect("tracker");
    }
}

#[test]
fn landmark_is_localized_through_image_noise() {
    let (scenario, scene) = Scene::load(Path::new("data/scenarios/world_default.toml")).expect("scenario");
    let robot = Robot::new(scenario.q_start(), scenario.robot_settings()).expect("robot");
    let noisy = constrained_servo::world::scenario::RenderSection { noise_sigma: 3.0, blur_sigma: 0.0, seed: 11 };
    let mut renderer = SceneRenderer::new(&scene, noisy).expect("renderer");
    let f_m_c0 = robot.f_m_c().expect("fMc");
    let mut tracker = LandmarkTracker::new(
        LandmarkModel::from_layout(&scene.landmark),
        scene.eye_to_hand,
        LandmarkQuality::default(),
    )
    .expect("tracker");
    let (mut worst_mm, mut worst_deg, mut worst_px) = (0.0f64, 0.0f64, 0.0f64);
    for frame in 0..20 {
        let shift = Translation3::new(0.0, 0.002 * frame as f64, -0.001 * frame as f64);
        let f_m_c = Pose::from_parts(shift, UnitQuaternion::identity()) * f_m_c0;
        let measured = tracker.process(&renderer.render_eye_to_hand(&f_m_c).expect("render")).expect("process");
        assert!(measured.is_ok(), "frame {frame}: {:?}", measured.status);
        let (mm, deg) = errors(&scene.c2_m_o2(&f_m_c), &measured.c2_m_o2.expect("pose"));
        for (found, truth) in measured.dots.iter().flatten().zip(scene.landmark_dots_in_c2(&f_m_c)) {
            let projected = scene.eye_to_hand.intrinsics.project(&truth).expect("in front");
            worst_px = worst_px.max((found - projected).norm());
        }
        worst_mm = worst_mm.max(mm);
        worst_deg = worst_deg.max(deg);
    }
    println!("noise σ = 3: worst {worst_mm:.3} mm, {worst_deg:.3}°, dots {worst_px:.3} px");
    assert!(worst_mm <= 6.0 && worst_deg <= 2.0 && worst_px <= 3.0);
}

/// Joints of iteration 1117 of case 3 in the experiment's previous world (kept as a fixture),
/// where one dot (about 40 pixels) fails `vpDot2`'s default ellipse-shape test and a dot started
/// on it jumps to its neighbour.
/// With the tracker's shape precision every dot is found on its own disc.
#[test]
fn small_dots_are_found_on_their_own_disc() {
    let (scenario, scene) = Scene::load(Path::new("tests/fixtures/small_dots_world.toml")).expect("scenario");
    let q = [
        -0.2324721350917101,
        -0.28965297395603723,
        0.1190041140478946,
        -1.1479712209955772,
        -0.05456165104372207,
        0.05303332703987695,
    ];
    let mut robot = Robot::new(scenario.q_start(), scenario.robot_settings()).expect("robot");
    robot.set_q(nalgebra::Vector6::from_row_slice(&q)).expect("joints");
    let f_m_c = robot.f_m_c().expect("fMc");
    let image =
        SceneRenderer::new(&scene, scenario.render).expect("renderer").render_eye_to_hand(&f_m_c).expect("render");
    let model = LandmarkModel::from_layout(&scene.landmark);
    let truth: Vec<Vector2<f64>> = scene
        .landmark_dots_in_c2(&f_m_c)
        .iter()
        .map(|p| scene.eye_to_hand.intrinsics.project(p).expect("in front"))
        .collect();
    let visp_default = LandmarkQuality { dot_shape_precision: 0.65, ..LandmarkQuality::default() };
    let frame = LandmarkTracker::new(model.clone(), scene.eye_to_hand, visp_default)
        .expect("tracker")
        .process(&image)
        .expect("process");
    let jumped = matches!(&frame.status, LandmarkStatus::Lost(reason) if reason.starts_with("dot 5 found"));
    assert!(jumped, "with ViSP's 0.65, dot 5 is expected to jump to a neighbour here: {:?}", frame.status);
    let frame = LandmarkTracker::new(model, scene.eye_to_hand, LandmarkQuality::default())
        .expect("tracker")
        .process(&image)
        .expect("process");
    assert!(frame.is_ok(), "{:?}", frame.status);
    for (k, (found, truth)) in frame.dots.iter().flatten().zip(&truth).enumerate() {
        assert!((found - truth).norm() < 0.5, "dot {k} at {found:?}, projects to {truth:?}");
    }
}
