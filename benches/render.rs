//! Rendering both 640×480 views of the default scenario, per frame pair, single thread
//! (target: under 3 ms).

use constrained_servo::geometry::Pose;
use constrained_servo::render::scene::SceneRenderer;
use constrained_servo::world::robot::Robot;
use constrained_servo::world::scene::Scene;
use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{Translation3, UnitQuaternion, Vector3};
use std::hint::black_box;
use std::path::Path;

fn render_both_views(c: &mut Criterion) {
    let Ok((scenario, scene)) = Scene::load(Path::new("data/scenarios/world_default.toml")) else {
        panic!("data/scenarios/world_default.toml must load (run from the crate root)");
    };
    let Ok(robot) = Robot::new(scenario.q_start(), scenario.robot_settings()) else { panic!("robot") };
    let Ok(f_m_c0) = robot.f_m_c() else { panic!("fMc") };
    let Ok(mut renderer) = SceneRenderer::new(&scene, scenario.render) else { panic!("renderer") };
    let mut frame = 0u32;
    c.bench_function("render eye-in-hand + eye-to-hand 640x480", |b| {
        b.iter(|| {
            // A small motion so that every frame pair differs.
            frame = (frame + 1) % 100;
            let angle = 0.002 * frame as f64;
            let f_m_c = f_m_c0
                * Pose::from_parts(
                    Translation3::new(0.0005 * frame as f64, 0.0, 0.0),
                    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), angle),
                );
            black_box(renderer.render(&f_m_c).map(|(a, b)| (a.pixels()[0], b.pixels()[0])).ok())
        })
    });
}

criterion_group!(benches, render_both_views);
criterion_main!(benches);
