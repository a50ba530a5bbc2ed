//! Issues 4, 5 and 13: the landmark in the eye-to-hand image (tag, 30 dots, pose), the tag
//! detector on ViSP's own benchmark image, a landmark leaving the view being flagged lost in time
//! with what was not found, the target file (the default is the experiment's landmark, wrong
//! fields are named), and targets of a tag alone localized on ViSP's AprilTag images in every
//! family libapriltag ships.

use constrained_servo::geometry::Pose;
use constrained_servo::image::GrayImage;
use constrained_servo::perception::landmark::{LandmarkModel, LandmarkQuality, LandmarkStatus, LandmarkTracker};
use constrained_servo::perception::landmark_target::LandmarkTarget;
use constrained_servo::render::scene::SceneRenderer;
use constrained_servo::visp::{AprilTagFamily, DetectorSettings, TagDetector};
use constrained_servo::world::robot::Robot;
use constrained_servo::world::scenario::{CameraModel, Scenario};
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
                    // What was not found: the tag, or how many of the 30 dots.
                    let reason = measured.reason().expect("a reason");
                    let dots = reason.split_once(" of 30 dots found").is_some_and(|(n, _)| n.parse::<usize>().is_ok());
                    assert!(dots || reason.starts_with("tag 3 of tag36h11 not found (found: "), "{reason}");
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
    let noisy = constrained_servo::world::scenario::RenderSection {
        noise_sigma: 3.0,
        blur_sigma: 0.0,
        seed: 11,
        object_texture: false,
    };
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
    let jumped =
        matches!(&frame.status, LandmarkStatus::Lost(reason) if reason.starts_with("29 of 30 dots found (dot 5 found"));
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

const VISP_APRILTAG: &str = "/usr/share/visp-images-data/ViSP-images/AprilTag";

/// A target of one tag alone.
fn tag_alone(family: AprilTagFamily, id: u32, size: f64) -> LandmarkTarget {
    let text = format!("[tag]\nfamily = \"{family}\"\nid = {id}\nsize = {size}\n");
    LandmarkTarget::parse(&text, "test").expect("target")
}

/// ViSP's tag frame (z out of the tag) turned to ours (z into it, y down): about x by π.
fn from_visp_tag_frame(c_m_o: &Pose) -> Pose {
    c_m_o
        * Pose::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
        )
}

fn pose_from_visp_vector(v: &[f64]) -> Pose {
    let axis_angle = Vector3::new(v[3], v[4], v[5]);
    Pose::from_parts(Translation3::new(v[0], v[1], v[2]), UnitQuaternion::from_scaled_axis(axis_angle))
}

/// `AprilTag.pgm` with the camera and tag size of ViSP's regression test: each of its 12 tags,
/// as a target alone, gets the pose of `ground_truth_pose.txt` to ViSP's own tolerance there
/// (5 mm per component; 0.005 rad, here on the angle between the rotations).
#[test]
fn tags_alone_get_visps_ground_truth_poses() {
    let image = GrayImage::read(&Path::new(VISP_APRILTAG).join("AprilTag.pgm")).expect("ViSP's AprilTag image");
    let truth_text = std::fs::read_to_string(Path::new(VISP_APRILTAG).join("ground_truth_pose.txt")).expect("truth");
    let words: Vec<&str> = truth_text.split_whitespace().collect();
    let camera = CameraModel {
        intrinsics: constrained_servo::camera::Intrinsics {
            px: 615.1674805,
            py: 615.1675415,
            u0: 312.1889954,
            v0: 243.4373779,
        },
        width: image.width(),
        height: image.height(),
    };
    let mut checked = 0;
    let (mut worst_m, mut worst_rad) = (0.0f64, 0.0f64);
    for block in words.chunks(7) {
        let id: u32 = block[0].trim_start_matches("36h11_id:_").parse().expect("tag id");
        let values: Vec<f64> = block[1..].iter().map(|v| v.parse().expect("number")).collect();
        let truth = from_visp_tag_frame(&pose_from_visp_vector(&values));
        let model = LandmarkModel::from_target(&tag_alone(AprilTagFamily::Tag36h11, id, 0.053));
        let frame = LandmarkTracker::new(model, camera, LandmarkQuality::default())
            .expect("tracker")
            .process(&image)
            .expect("process");
        assert!(frame.is_ok() && frame.from_tag, "tag {id}: {:?}", frame.status);
        let pose = frame.c2_m_o2.expect("pose");
        let dt = (pose.translation.vector - truth.translation.vector).amax();
        let dr = (truth.rotation.inverse() * pose.rotation).angle();
        println!("tag {id}: {:.2} mm, {dr:.5} rad, rms {:.3} px", 1e3 * dt, frame.rms_px.unwrap_or(f64::NAN));
        assert!(dt < 0.005 && dr < 0.005, "tag {id}: {dt} m, {dr} rad from ViSP's pose");
        worst_m = worst_m.max(dt);
        worst_rad = worst_rad.max(dr);
        checked += 1;
    }
    assert_eq!(checked, 12);
    println!("12 tags: worst {:.2} mm per component, {worst_rad:.5} rad", 1e3 * worst_m);
}

/// ViSP's benchmark images, one per family, 5 tags each: every tag, as a target alone, gets the
/// pose of `cMo_K.txt` within ViSP's thresholds per tag (RMS over the translation's components;
/// for the rotation, the angle between the rotations, √3 times stricter than ViSP's RMS over θu).
#[test]
fn every_family_is_localized_on_visps_benchmark() {
    let dir = Path::new(VISP_APRILTAG).join("benchmark/640x480");
    let files = [
        (AprilTagFamily::Tag16h5, "tag16_05"),
        (AprilTagFamily::Tag25h9, "tag25_09"),
        (AprilTagFamily::Tag36h11, "tag36_11"),
        (AprilTagFamily::TagCircle21h7, "tag21_07"),
        (AprilTagFamily::TagCircle49h12, "tag49_12"),
        (AprilTagFamily::TagCustom48h12, "tag48_12"),
        (AprilTagFamily::TagStandard41h12, "tag41_12"),
        (AprilTagFamily::TagStandard52h13, "tag52_13"),
    ];
    let translation_limit = [0.025, 0.09, 0.05, 0.13, 0.09];
    let rotation_limit = [0.04, 0.075, 0.07, 0.18, 0.13];
    let truth: Vec<Pose> = (0..5)
        .map(|k| {
            let text = std::fs::read_to_string(dir.join(format!("cMo_{k}.txt"))).expect("cMo");
            let m: Vec<f64> = text.split_whitespace().map(|v| v.parse().expect("number")).collect();
            constrained_servo::geometry::from_row_major(&m[..16].try_into().expect("16 numbers"))
        })
        .collect();
    let camera = CameraModel {
        intrinsics: constrained_servo::camera::Intrinsics { px: 700.0, py: 700.0, u0: 320.0, v0: 240.0 },
        width: 640,
        height: 480,
    };
    for (family, name) in files {
        let image = GrayImage::read(&dir.join(format!("{name}_640x480.png"))).expect("benchmark image");
        let (detected, whole) = family.cells();
        for (id, truth) in truth.iter().enumerate() {
            // ViSP's sizes: 0.25 m across the whole tag for ids 0–2, half that for 3 and 4.
            let across = if id < 3 { 0.25 } else { 0.125 };
            let size = across * f64::from(detected) / f64::from(whole);
            let model = LandmarkModel::from_target(&tag_alone(family, id as u32, size));
            let frame = LandmarkTracker::new(model, camera, LandmarkQuality { max_rms_px: 1.0, ..Default::default() })
                .expect("tracker")
                .process(&image)
                .expect("process");
            assert!(frame.is_ok(), "{family} tag {id}: {:?}", frame.status);
            let pose = frame.c2_m_o2.expect("pose");
            let truth = from_visp_tag_frame(truth);
            let rms = |v: Vector3<f64>| (v.norm_squared() / 3.0).sqrt();
            let dt = rms(pose.translation.vector - truth.translation.vector);
            let dr = (truth.rotation.inverse() * pose.rotation).angle();
            println!("{family} tag {id}: {:.1} mm, {dr:.4} rad", 1e3 * dt);
            assert!(dt < translation_limit[id] && dr < rotation_limit[id], "{family} tag {id}: {dt} m, {dr} rad");
        }
    }
}

/// The default target file is the experiment's landmark: `paper_world.toml`'s layout.
#[test]
fn the_default_target_is_the_paper_worlds_landmark() {
    let target = LandmarkTarget::read(Path::new("data/targets/paper_landmark.toml")).expect("default target");
    let scenario = Scenario::read(Path::new("data/scenarios/paper_world.toml")).expect("paper world");
    assert_eq!(target, LandmarkTarget::from_layout(&scenario.landmark.layout));
    let model = LandmarkModel::from_target(&target);
    assert_eq!(model, LandmarkModel::from_layout(&scenario.landmark.layout));
    assert_eq!(model.dots, scenario.landmark.layout.dots());
}

#[test]
fn wrong_targets_name_their_field() {
    let tag = "[tag]\nfamily = \"tag36h11\"\nid = 3\nsize = 0.06\ncentre = [-0.115, 0.0]\n";
    let cases = [
        (format!("{tag}[dots]\ncolumns = 6\nrows = 5\nspacing = 0.025\ndiameter = 0.03\n"), "dots.diameter"),
        (format!("{tag}[dots]\ncolumns = 12\nrows = 5\nspacing = 0.025\ndiameter = 0.01\n"), "dots"),
        (format!("{tag}[dots]\ncolumns = 6\nrows = 101\nspacing = 0.025\ndiameter = 0.01\n"), "dots.rows"),
        (format!("{tag}[dots]\ncolumns = 6\nrows = 5\nspacing = 0.0\ndiameter = 0.01\n"), "dots.spacing"),
        (
            format!("{tag}[dots]\ncolumns = 6\nrows = 5\nspacing = 0.025\ndiameter = 0.01\noffset = [1e9, 0]\n"),
            "dots.offset",
        ),
        ("[tag]\nfamily = \"tag36h11\"\nid = 3\nsize = -1\n".to_owned(), "tag.size"),
        ("[tag]\nfamily = \"tagCircle21h7\"\nid = 38\nsize = 0.1\n".to_owned(), "tag.id"),
        ("[tag]\nfamily = \"tag36h11\"\nid = 3\nsize = 0.1\ncentre = [nan, 0]\n".to_owned(), "tag.centre"),
    ];
    for (text, field) in &cases {
        let error = LandmarkTarget::parse(text, "t.toml").expect_err(field).to_string();
        assert!(error.starts_with(&format!("target t.toml: field `{field}`: ")), "{field}: {error}");
    }
    let unknown = LandmarkTarget::parse(&format!("{tag}colour = 1\n"), "t.toml").expect_err("unknown field");
    assert!(unknown.to_string().contains("colour"), "{unknown}");
    // The dots on the tag in the layout above: 12 columns reach x = −0.1375 m.
    assert!(LandmarkTarget::parse(tag, "t.toml").is_ok());
}
