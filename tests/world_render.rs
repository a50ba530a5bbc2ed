//! Issue 4: renderer properties (backdrop, clipping behind the camera, seeded noise, blur,
//! annotated copies).

use constrained_servo::geometry::Pose;
use constrained_servo::render::annotate::{annotate, Highlights};
use constrained_servo::render::scene::SceneRenderer;
use constrained_servo::world::robot::Robot;
use constrained_servo::world::scenario::RenderSection;
use constrained_servo::world::scene::Scene;
use nalgebra::{Translation3, UnitQuaternion, Vector2, Vector3};
use opencv::core::{MatTraitConst, Vec3b};
use std::path::Path;

fn world(render: Option<RenderSection>) -> (Scene, SceneRenderer, Pose) {
    let (scenario, scene) = Scene::load(Path::new("data/scenarios/world_default.toml")).expect("scenario");
    let robot = Robot::new(scenario.q_start(), scenario.robot_settings()).expect("robot");
    let renderer = SceneRenderer::new(&scene, render.unwrap_or(scenario.render)).expect("renderer");
    (scene, renderer, robot.f_m_c().expect("fMc"))
}

fn spread(pixels: &[u8]) -> (u8, u8) {
    (pixels.iter().copied().min().unwrap_or(0), pixels.iter().copied().max().unwrap_or(0))
}

#[test]
fn backdrop_is_not_uniform_and_object_is_brighter() {
    let (scene, mut renderer, f_m_c) = world(None);
    let (eye_in_hand, eye_to_hand) = renderer.render(&f_m_c).expect("render");
    let corner: Vec<u8> =
        (0..40).flat_map(|v| (0..40).map(move |u| (u, v))).map(|(u, v)| eye_in_hand.get(u, v)).collect();
    let (lo, hi) = spread(&corner);
    assert!(hi - lo >= 5, "backdrop {lo}..{hi}");
    let centre = scene.eye_in_hand.intrinsics.project(&scene.c_m_o(&f_m_c).translation.vector).expect("in front");
    assert!(eye_in_hand.get(centre.x as u32, centre.y as u32) > hi + 40);
    assert_eq!((eye_to_hand.width(), eye_to_hand.height()), (640, 480));
}

#[test]
fn what_is_behind_the_camera_is_not_drawn_and_straddling_faces_are_clipped() {
    let (_, mut renderer, f_m_c) = world(None);
    let reference = renderer.render_eye_in_hand(&f_m_c).expect("render");
    // Turned around: the object is behind the camera, only the backdrop remains.
    let behind = f_m_c
        * Pose::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
        );
    let image = renderer.render_eye_in_hand(&behind).expect("render");
    let (_, hi) = spread(image.pixels());
    assert!(hi < 80, "nothing bright behind the camera, got {hi}");
    // Inside the object: faces cross the near plane; rendering must stay finite and bounded.
    let inside = f_m_c * Pose::from_parts(Translation3::new(0.0, 0.0, 0.5), UnitQuaternion::identity());
    let image = renderer.render_eye_in_hand(&inside).expect("render");
    assert_eq!(image.pixels().len(), reference.pixels().len());
}

#[test]
fn noise_is_seeded_and_blur_smooths() {
    let noisy = RenderSection { noise_sigma: 3.0, blur_sigma: 0.0, seed: 7, object_texture: false };
    let (_, mut a, f_m_c) = world(Some(noisy));
    let (_, mut b, _) = world(Some(noisy));
    let (_, mut clean, _) = world(Some(RenderSection::default()));
    let image_a = a.render_eye_in_hand(&f_m_c).expect("render");
    assert_eq!(image_a, b.render_eye_in_hand(&f_m_c).expect("render"));
    let reference = clean.render_eye_in_hand(&f_m_c).expect("render");
    let n = reference.pixels().len() as f64;
    let variance =
        image_a.pixels().iter().zip(reference.pixels()).map(|(x, y)| (*x as f64 - *y as f64).powi(2)).sum::<f64>() / n;
    assert!((variance.sqrt() - 3.0).abs() < 0.2, "noise σ {}", variance.sqrt());
    let (_, mut blurred, _) =
        world(Some(RenderSection { noise_sigma: 0.0, blur_sigma: 1.5, seed: 0, object_texture: false }));
    let blurred = blurred.render_eye_in_hand(&f_m_c).expect("render");
    let roughness = |img: &constrained_servo::image::GrayImage| {
        img.pixels().windows(2).map(|w| w[0].abs_diff(w[1]) as u64).sum::<u64>()
    };
    assert!(roughness(&blurred) < roughness(&reference));
}

#[test]
fn annotated_copy_shows_active_points_in_orange() {
    let (_, mut renderer, f_m_c) = world(None);
    let image = renderer.render_eye_in_hand(&f_m_c).expect("render");
    let points = [Vector2::new(100.0, 100.0), Vector2::new(300.0, 200.0)];
    let highlights = Highlights {
        model_segments: &[[10.0, 10.0, 200.0, 10.0]],
        points: &points,
        active: &[true, false],
        safe_region: Some([32.0, 24.0, 607.0, 455.0]),
    };
    let canvas = annotate(&image, &highlights).expect("annotate");
    let at = |u: i32, v: i32| *canvas.mat().at_2d::<Vec3b>(v, u).expect("pixel");
    assert_eq!(at(100, 100), Vec3b::from([0, 140, 255]), "active point in orange");
    assert_eq!(at(300, 200), Vec3b::from([0, 200, 0]), "inactive point in green");
    let border = at(100, 24);
    assert!(border[0] > 200 && border[2] < 60, "safe region border in blue, got {border:?}");
}

#[test]
fn drawing_over_an_earlier_pair_gives_the_same_images() {
    let (_, mut fresh, f_m_c) = world(None);
    let (_, mut reusing, _) = world(None);
    let mut last = None;
    for k in 0..6 {
        // Poses that move the object and the landmark across both images, so that every pixel an
        // earlier frame drew is drawn again or must go back to the backdrop.
        let pose = f_m_c
            * Pose::from_parts(
                Translation3::new(0.02 * k as f64, -0.01 * k as f64, 0.03 * k as f64),
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.05 * k as f64),
            );
        let expected = fresh.render(&pose).expect("render");
        let drawn = reusing.render_over(&pose, last.take()).expect("render over");
        assert!(drawn.0.pixels() == expected.0.pixels(), "eye-in-hand differs at frame {k}");
        assert!(drawn.1.pixels() == expected.1.pixels(), "eye-to-hand differs at frame {k}");
        last = Some(drawn);
    }
}
