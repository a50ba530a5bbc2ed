//! The renderer against the images it made before it was optimized (commit e3abee8): both
//! views at fixed camera poses of two worlds, pixel by pixel. The worlds are copies under
//! `tests/data/render/` so that redesigns of `data/` leave the references alone. Set
//! `CSERVO_WRITE_RENDER_REFERENCE=1` to rewrite the PNGs, only when the rendering is meant to
//! change.

use constrained_servo::geometry::{pose_from_vector, Pose};
use constrained_servo::image::GrayImage;
use constrained_servo::render::scene::SceneRenderer;
use constrained_servo::world::scenario::RenderSection;
use constrained_servo::world::scene::Scene;
use nalgebra::{Translation3, UnitQuaternion};
use std::path::{Path, PathBuf};

/// `fMc` of the eye-in-hand camera: along case 3 of the experiment (start, iterations 150, 500
/// and the goal), case 0 as the object leaves the view, case 1 as the landmark leaves the
/// eye-to-hand view, and two poses of the default world.
const SHOTS: [(&str, &str, [f64; 6]); 8] = [
    (
        "paper_world",
        "case3_start",
        [
            -0.03263559787578295,
            -0.22048630253497786,
            0.11667699296918144,
            -0.07144950639049914,
            0.04499328156933015,
            -0.011660952816932421,
        ],
    ),
    (
        "paper_world",
        "case3_iter150",
        [
            -0.06484822668288812,
            -0.19594676589257248,
            0.11019044107577107,
            -0.047137419993831794,
            0.06359251789903217,
            -0.3129270089458811,
        ],
    ),
    (
        "paper_world",
        "case3_iter500",
        [
            -0.06486067767078005,
            -0.14450111411649033,
            0.11608039099717757,
            -0.019586078280679382,
            0.07449237200149245,
            -0.9252456834511413,
        ],
    ),
    (
        "paper_world",
        "case3_goal",
        [
            -0.05068419649380973,
            -0.13615332301419314,
            0.11839043971479352,
            -0.012301441618819475,
            0.0737973434025189,
            -1.1405155523098731,
        ],
    ),
    (
        "paper_world",
        "case0_object_leaving",
        [
            -0.03395975924401808,
            -0.2138436140840708,
            0.11679607535790187,
            -0.06719588688566028,
            0.04740246085515932,
            -0.10486482317791537,
        ],
    ),
    (
        "paper_world",
        "case1_landmark_leaving",
        [
            -0.045423911911354614,
            -0.19850944506657286,
            0.11365518894085852,
            -0.03826650729592063,
            0.05761481345022635,
            -0.549040580558812,
        ],
    ),
    (
        "world_default",
        "start",
        [
            -0.06486566687048868,
            0.15850843661344455,
            0.16316727837416942,
            0.7565188194003897,
            0.07872546434536956,
            0.05563623678866109,
        ],
    ),
    (
        "world_default",
        "turned",
        [
            -0.051760122786741886,
            0.1337989607307813,
            0.15817623830722263,
            0.6131669258874329,
            -0.05009659630318973,
            0.18378990084734903,
        ],
    ),
];

fn data() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/render")
}

fn renderer(world: &str, settings: Option<RenderSection>) -> SceneRenderer {
    let (scenario, scene) = Scene::load(&data().join(format!("{world}.toml"))).expect("world");
    SceneRenderer::new(&scene, settings.unwrap_or(scenario.render)).expect("renderer")
}

/// Compares with the reference PNG (or writes it): (largest, mean) absolute difference.
fn check(image: &GrayImage, name: &str) -> (u8, f64) {
    let path = data().join(format!("{name}.png"));
    if std::env::var_os("CSERVO_WRITE_RENDER_REFERENCE").is_some() {
        image.write(&path).expect("write reference");
    }
    let reference = GrayImage::read(&path).expect("reference PNG");
    assert_eq!((reference.width(), reference.height()), (image.width(), image.height()), "{name}: size");
    let diffs = image.pixels().iter().zip(reference.pixels()).map(|(a, b)| a.abs_diff(*b));
    let (max, sum) = diffs.fold((0u8, 0u64), |(m, s), d| (m.max(d), s + d as u64));
    (max, sum as f64 / image.pixels().len() as f64)
}

/// The optimized renderer is held to the reference exactly: no pixel may differ.
fn assert_close(image: &GrayImage, name: &str) {
    let (max, mean) = check(image, name);
    assert!(max == 0, "{name}: differs from its reference by up to {max} gray levels, {mean:.4} on average");
}

#[test]
fn both_views_match_the_reference_images() {
    for (world, name, f_m_c) in SHOTS {
        let mut renderer = renderer(world, None);
        let (eye_in_hand, eye_to_hand) = renderer.render(&pose_from_vector(&f_m_c)).expect("render");
        assert_close(&eye_in_hand, &format!("{world}_{name}_eye_in_hand"));
        assert_close(&eye_to_hand, &format!("{world}_{name}_eye_to_hand"));
    }
}

#[test]
fn one_renderer_over_a_sequence_matches_fresh_renders() {
    // Buffers kept between frames must not leak one frame into the next.
    let mut renderer = renderer("paper_world", None);
    for (world, name, f_m_c) in SHOTS.iter().filter(|s| s.0 == "paper_world") {
        let (eye_in_hand, eye_to_hand) = renderer.render(&pose_from_vector(f_m_c)).expect("render");
        assert_close(&eye_in_hand, &format!("{world}_{name}_eye_in_hand"));
        assert_close(&eye_to_hand, &format!("{world}_{name}_eye_to_hand"));
    }
}

#[test]
fn clipped_faces_and_noise_match_the_reference_images() {
    let start = pose_from_vector(&SHOTS[6].2);
    // Inside the object: faces cross the near plane.
    let inside = start * Pose::from_parts(Translation3::new(0.0, 0.0, 0.5), UnitQuaternion::identity());
    let image = renderer("world_default", None).render_eye_in_hand(&inside).expect("render");
    assert_close(&image, "world_default_inside_object_eye_in_hand");
    // Seeded noise over blur, both views in order: the noise stream is part of the result.
    let noisy = RenderSection { noise_sigma: 2.0, blur_sigma: 0.8, seed: 5, object_texture: false };
    let (eye_in_hand, eye_to_hand) =
        renderer("paper_world", Some(noisy)).render(&pose_from_vector(&SHOTS[0].2)).expect("render");
    assert_close(&eye_in_hand, "paper_world_noisy_eye_in_hand");
    assert_close(&eye_to_hand, "paper_world_noisy_eye_to_hand");
}
