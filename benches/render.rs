//! Rendering both 640×480 views per frame pair, single thread (target: at most 0.5 ms): on the
//! experiment's world (`experiment_default.toml` names it) and on `world_default.toml`, whose
//! figure stays comparable from version to version while the experiment's world is redesigned.
//! Each frame is drawn over the last pair's buffers, as the closed loop does; the default world
//! is also measured with fresh buffers every frame (`SceneRenderer::render`, the earlier figures).

use constrained_servo::commands::bench::nudged;
use constrained_servo::experiment::config::Experiment;
use constrained_servo::render::scene::SceneRenderer;
use constrained_servo::world::robot::Robot;
use constrained_servo::world::scene::Scene;
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::path::{Path, PathBuf};

/// Both views from the world's start pose, moved a little every frame so that frames differ
/// (the poses of `cservo bench`'s rendering alone); over the last pair unless `fresh`.
fn render_pair(c: &mut Criterion, name: &str, world: &Path, fresh: bool) {
    let Ok((scenario, scene)) = Scene::load(world) else {
        panic!("{} must load (run from the crate root)", world.display());
    };
    let Ok(robot) = Robot::new(scenario.q_start(), scenario.robot_settings()) else { panic!("robot") };
    let Ok(f_m_c0) = robot.f_m_c() else { panic!("fMc") };
    let Ok(mut renderer) = SceneRenderer::new(&scene, scenario.render) else { panic!("renderer") };
    let mut frame = 0u32;
    let mut last = None;
    c.bench_function(name, |b| {
        b.iter(|| {
            frame = frame.wrapping_add(1);
            let pose = nudged(&f_m_c0, frame);
            let images = if fresh { renderer.render(&pose) } else { renderer.render_over(&pose, last.take()) };
            let Ok(images) = images else { panic!("render failed at frame {frame}") };
            last = Some(black_box(images));
        })
    });
}

fn experiment_world() -> PathBuf {
    let file = Path::new("data/scenarios/experiment_default.toml");
    match Experiment::read(file) {
        Ok(experiment) => experiment.world_path,
        Err(e) => panic!("{}: {e} (run from the crate root)", file.display()),
    }
}

fn render_both_views(c: &mut Criterion) {
    let default_world = Path::new("data/scenarios/world_default.toml");
    render_pair(c, "render eye-in-hand + eye-to-hand 640x480, experiment world", &experiment_world(), false);
    render_pair(c, "render eye-in-hand + eye-to-hand 640x480", default_world, false);
    render_pair(c, "render eye-in-hand + eye-to-hand 640x480, fresh buffers", default_world, true);
}

criterion_group!(benches, render_both_views);
criterion_main!(benches);
