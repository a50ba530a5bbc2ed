//! The renderer against the images it made before it was optimized (commit e3abee8): both
//! views at fixed camera poses of two worlds, pixel by pixel. The worlds are copies under
//! `tests/data/render/` so that redesigns of `data/` leave the references alone. Set
//! `CSERVO_WRITE_RENDER_REFERENCE=1` to rewrite the PNGs, only when the rendering is meant to
//! change.
//!
//! One change was meant: the tag's black cells are drawn as polygons, antialiased from the
//! distance to their edges as every other shape, where the references sampled 4 × 4 points a
//! pixel. Outside the tag's square every pixel is the reference's still; inside, the change is
//! bounded (the cells' edges move by a fraction of a gray ramp, not by a cell).

use constrained_servo::geometry::{pose_from_vector, Pose};
use constrained_servo::image::GrayImage;
use constrained_servo::render::scene::SceneRenderer;
use constrained_servo::visp::TagFamily;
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

/// The reference PNG (written first with `CSERVO_WRITE_RENDER_REFERENCE`).
fn reference(image: &GrayImage, name: &str) -> GrayImage {
    let path = data().join(format!("{name}.png"));
    if std::env::var_os("CSERVO_WRITE_RENDER_REFERENCE").is_some() {
        image.write(&path).expect("write reference");
    }
    let reference = GrayImage::read(&path).expect("reference PNG");
    assert_eq!((reference.width(), reference.height()), (image.width(), image.height()), "{name}: size");
    reference
}

/// The optimized renderer is held to the reference exactly: no pixel may differ.
fn assert_close(image: &GrayImage, name: &str) {
    let reference = reference(image, name);
    let diffs = image.pixels().iter().zip(reference.pixels()).map(|(a, b)| a.abs_diff(*b));
    let (max, sum) = diffs.fold((0u8, 0u64), |(m, s), d| (m.max(d), s + d as u64));
    let mean = sum as f64 / image.pixels().len() as f64;
    assert!(max == 0, "{name}: differs from its reference by up to {max} gray levels, {mean:.4} on average");
}

/// The tag's square in the eye-to-hand image, white border included, grown by `margin` pixels:
/// (u_min, v_min, u_max, v_max); `None` when the tag faces away or is behind the camera.
fn tag_box(world: &str, f_m_c: &Pose, margin: f64) -> Option<[f64; 4]> {
    let (_, scene) = Scene::load(&data().join(format!("{world}.toml"))).expect("world");
    let layout = &scene.landmark;
    let pattern = TagFamily::tag36h11().expect("family").pattern(layout.tag_id).expect("tag");
    let (total, at_border) = (pattern.total_width, pattern.width_at_border);
    let origin = layout.tag_cell_origin(total, at_border, 0, 0);
    let side = layout.tag_size / at_border as f64 * total as f64;
    let c2_m_o2 = scene.c2_m_o2(f_m_c);
    let corners = [(0.0, 0.0), (side, 0.0), (side, side), (0.0, side)]
        .map(|(dx, dy)| c2_m_o2 * nalgebra::Point3::new(origin.x + dx, origin.y + dy, 0.0));
    if corners.iter().any(|c| c.z <= 0.0) {
        return None;
    }
    let pixels = corners.map(|c| scene.eye_to_hand.intrinsics.to_pixel(&nalgebra::Vector2::new(c.x / c.z, c.y / c.z)));
    Some(pixels.iter().fold([f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY], |b, p| {
        [b[0].min(p.x - margin), b[1].min(p.y - margin), b[2].max(p.x + margin), b[3].max(p.y + margin)]
    }))
}

/// The eye-to-hand view: the reference's pixels exactly outside the tag's square (grown by
/// `margin`: the blur spreads the change), and inside it at most `MOVED` pixels more than a
/// quarter of the gray range off, and a mean change below one gray level per pixel.
fn assert_close_but_the_tag(image: &GrayImage, name: &str, tag: Option<[f64; 4]>) {
    const MOVED: usize = 10;
    let reference = reference(image, name);
    let width = image.width() as usize;
    let inside = |k: usize| {
        let (u, v) = ((k % width) as f64, (k / width) as f64);
        tag.is_some_and(|b| (b[0]..=b[2]).contains(&u) && (b[1]..=b[3]).contains(&v))
    };
    let (mut outside_max, mut inside_sum, mut inside_count, mut moved) = (0u8, 0u64, 0usize, 0usize);
    for (k, (a, b)) in image.pixels().iter().zip(reference.pixels()).enumerate() {
        let d = a.abs_diff(*b);
        if inside(k) {
            inside_sum += d as u64;
            inside_count += 1;
            moved += (d > 64) as usize;
        } else {
            outside_max = outside_max.max(d);
        }
    }
    assert_eq!(outside_max, 0, "{name}: differs from its reference outside the tag by up to {outside_max} gray levels");
    let mean = inside_sum as f64 / inside_count.max(1) as f64;
    assert!(mean < 1.0, "{name}: the tag's square differs from its reference by {mean:.3} gray levels on average");
    assert!(moved <= MOVED, "{name}: {moved} of the tag's pixels differ by more than 64 gray levels (at most {MOVED})");
}

#[test]
fn both_views_match_the_reference_images() {
    for (world, name, f_m_c) in SHOTS {
        let mut renderer = renderer(world, None);
        let f_m_c = pose_from_vector(&f_m_c);
        let (eye_in_hand, eye_to_hand) = renderer.render(&f_m_c).expect("render");
        assert_close(&eye_in_hand, &format!("{world}_{name}_eye_in_hand"));
        assert_close_but_the_tag(&eye_to_hand, &format!("{world}_{name}_eye_to_hand"), tag_box(world, &f_m_c, 2.0));
    }
}

#[test]
fn one_renderer_over_a_sequence_matches_fresh_renders() {
    // Buffers kept between frames must not leak one frame into the next.
    let mut renderer = renderer("paper_world", None);
    for (world, name, f_m_c) in SHOTS.iter().filter(|s| s.0 == "paper_world") {
        let f_m_c = pose_from_vector(f_m_c);
        let (eye_in_hand, eye_to_hand) = renderer.render(&f_m_c).expect("render");
        assert_close(&eye_in_hand, &format!("{world}_{name}_eye_in_hand"));
        assert_close_but_the_tag(&eye_to_hand, &format!("{world}_{name}_eye_to_hand"), tag_box(world, &f_m_c, 2.0));
    }
}

#[test]
fn drawing_over_the_last_images_gives_fresh_renders_bit_for_bit() {
    // Handed back untouched, a pair is redrawn only where shapes were and are; handed back
    // changed, or someone else's, it is drawn whole: every frame must equal a fresh render.
    let mut over = renderer("paper_world", None);
    let mut fresh = renderer("paper_world", None);
    let shots: Vec<Pose> = SHOTS.iter().filter(|s| s.0 == "paper_world").map(|s| pose_from_vector(&s.2)).collect();
    let mut last: Option<(GrayImage, GrayImage)> = None;
    for (k, f_m_c) in shots.iter().chain(shots.iter().rev()).enumerate() {
        let handed_back = last.take().map(|(mut eye_in_hand, eye_to_hand)| {
            match k % 3 {
                // A caller that drew on the image: its stamp is gone with the change.
                1 => eye_in_hand.pixels_mut()[1000] ^= 0xff,
                // Another image of the same size.
                2 => eye_in_hand = GrayImage::filled(eye_in_hand.width(), eye_in_hand.height(), 7),
                _ => {}
            }
            (eye_in_hand, eye_to_hand)
        });
        let drawn = over.render_over(f_m_c, handed_back).expect("render over");
        let expected = fresh.render(f_m_c).expect("render");
        assert!(drawn.0 == expected.0, "frame {k}: the eye-in-hand image drawn over the last differs from a fresh one");
        assert!(drawn.1 == expected.1, "frame {k}: the eye-to-hand image drawn over the last differs from a fresh one");
        last = Some(drawn);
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
    let f_m_c = pose_from_vector(&SHOTS[0].2);
    let (eye_in_hand, eye_to_hand) = renderer("paper_world", Some(noisy)).render(&f_m_c).expect("render");
    assert_close(&eye_in_hand, "paper_world_noisy_eye_in_hand");
    assert_close_but_the_tag(&eye_to_hand, "paper_world_noisy_eye_to_hand", tag_box("paper_world", &f_m_c, 4.0));
}
