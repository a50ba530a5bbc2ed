//! How closely the campaign's eye-in-hand tracker holds each campaign pose on a still image: the
//! pose it settles on after some frames, started at the true pose and at three offsets of a few
//! millimetres and tenths of a degree. A servo that reads one view's pose can end no closer to
//! its goal than the tracker holds that goal's view, whatever the law.
//!
//! Each frame starts from the last tracked pose, as the campaign's tracker starts from its
//! prediction (a camera standing still predicts no motion). Run:
//! `cargo run --release --example goal_view_accuracy -- --poses 100 --tracker edge`.

use clap::Parser;
use constrained_servo::campaign::poses::{random_poses, PoseSampling};
use constrained_servo::campaign::run::campaign_perception;
use constrained_servo::closed_loop::perception::eye_in_hand_tracker;
use constrained_servo::closed_loop::{HybridSettings, PerceptionSettings};
use constrained_servo::experiment::config::Experiment;
use constrained_servo::geometry::{exponential_map, Pose};
use constrained_servo::perception::landmark::LandmarkQuality;
use constrained_servo::perception::model_tracking::ObjectTracker;
use constrained_servo::perception::object_fusion::rotation_deviation;
use constrained_servo::render::scene::SceneRenderer;
use constrained_servo::world::scene::Scene;
use nalgebra::{Point3, Vector3, Vector6};
use std::path::PathBuf;

#[derive(Parser)]
struct Args {
    /// Random poses of `cservo campaign` (the same seed and count give the same poses).
    #[arg(long, default_value_t = 20)]
    poses: usize,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// `edge` or `hybrid`, as `cservo campaign --tracker`.
    #[arg(long, default_value = "edge")]
    tracker: String,
    /// Faces tracked up to these angles from their normal, degrees (appear,disappear), over the
    /// tracker's own (the model's XML, or the hybrid's 85,88).
    #[arg(long, value_parser = parse_angles)]
    face_angles: Option<(f64, f64)>,
    /// Frames tracked on each still image.
    #[arg(long, default_value_t = 30)]
    frames: usize,
    #[arg(long, default_value = "data/scenarios/experiment_default.toml")]
    scenario: PathBuf,
}

/// Camera-frame offsets of the start (translation m, rotation rad): 2–4 mm and 0.2–0.6°, a few
/// pixels in the image, inside the moving edges' 7-pixel search.
const OFFSETS: [[f64; 6]; 3] = [
    [0.002, 0.0, 0.0, 0.0, 0.004, 0.0],
    [0.0, -0.002, 0.003, 0.004, 0.0, 0.0],
    [-0.002, 0.002, -0.004, -0.003, -0.003, 0.01],
];

/// The campaign's tolerance on the true final error: 5 mm and 0.5°.
const TOLERANCE: (f64, f64) = (5.0, 0.5);

fn parse_angles(text: &str) -> Result<(f64, f64), String> {
    let angles: Vec<f64> = text
        .split(',')
        .map(|a| a.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|e| format!("{text}: {e}"))?;
    match angles[..] {
        [appear, disappear] if 0.0 < appear && appear <= disappear && disappear < 90.0 => Ok((appear, disappear)),
        _ => Err(format!("{text}: expected appear,disappear in degrees, 0 < appear ≤ disappear < 90")),
    }
}

/// Distance between two poses: millimetres, degrees.
fn distance(a: &Pose, b: &Pose) -> (f64, f64) {
    let d = a * b.inverse();
    (1e3 * d.translation.vector.norm(), d.rotation.angle().to_degrees())
}

fn within(e: (f64, f64)) -> bool {
    e.0 <= TOLERANCE.0 && e.1 <= TOLERANCE.1
}

fn main() -> std::process::ExitCode {
    match run(Args::parse()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn run(args: Args) -> Result<(), Box<dyn std::error::Error>> {
    let hybrid = match args.tracker.as_str() {
        "edge" => false,
        "hybrid" => true,
        other => return Err(format!("--tracker {other}: expected edge or hybrid").into()),
    };
    let experiment = Experiment::read(&args.scenario)?;
    let (mut scenario, scene) = Scene::load(&experiment.world_path)?;
    scenario.render.object_texture = hybrid;
    let settings = PerceptionSettings {
        hybrid: hybrid.then(HybridSettings::default),
        object_fusion: true,
        depth: None,
        ..campaign_perception(LandmarkQuality::default())
    };
    let health = settings.health;
    let new_tracker = || -> Result<_, Box<dyn std::error::Error>> {
        let mut tracker = eye_in_hand_tracker(&scenario, &scene, &settings)?;
        if let Some((appear, disappear)) = args.face_angles {
            tracker.set_face_angles(Some(appear.to_radians()), Some(disappear.to_radians()))?;
        }
        Ok(tracker)
    };
    let nodes: Vec<Point3<f64>> = scene.object.nodes.iter().map(|n| Point3::from(*n)).collect();
    let camera = scene.eye_in_hand;
    let size = (camera.width, camera.height);
    let poses = random_poses(args.poses, args.seed, &nodes, &camera.intrinsics, size, &PoseSampling::default())?;
    let mut renderer = SceneRenderer::new(&scene, scenario.render)?;

    println!(
        "pose | distance m | axis angle ° | from the true pose: mm, °, ViSP's σθ ° | worst of {} offsets: mm, °",
        OFFSETS.len()
    );
    let (mut held_from_truth, mut held_from_all) = (0, 0);
    for (k, c_m_o) in poses.iter().enumerate() {
        let (image, _) = renderer.render(&(scene.f_m_o * c_m_o.inverse()))?;
        let starts = std::iter::once(*c_m_o)
            .chain(OFFSETS.iter().map(|v| exponential_map(&Vector6::from_row_slice(v), 1.0) * c_m_o));
        let mut settled = Vec::with_capacity(1 + OFFSETS.len());
        let mut sigma_deg = f64::NAN;
        for start in starts {
            let mut tracker = ObjectTracker::start(new_tracker()?, &image, &start, health)?;
            let mut pose = Some(start);
            for _ in 0..args.frames {
                let Some(last) = pose else { break };
                pose = tracker.track_from(&image, &last)?.c_m_o;
            }
            if settled.is_empty() && pose.is_some() {
                sigma_deg = rotation_deviation(&tracker.tracker().pose_covariance()?).to_degrees();
            }
            settled.push(pose.map(|p| distance(&p, c_m_o)));
        }
        // The angle between the optical axis and the object's z axis: 0 sees the hexagon head-on.
        let axis = (c_m_o.rotation * Vector3::z()).z.abs().clamp(0.0, 1.0).acos().to_degrees();
        let shown = |e: Option<(f64, f64)>| e.map_or("lost".to_owned(), |(t, r)| format!("{t:.1}, {r:.2}"));
        let worst = settled[1..].iter().copied().max_by(|a, b| {
            let key = |e: &Option<(f64, f64)>| e.map_or(f64::INFINITY, |(t, r)| (t / TOLERANCE.0).max(r / TOLERANCE.1));
            key(a).total_cmp(&key(b))
        });
        println!(
            "{k} | {:.3} | {axis:.1} | {}, {sigma_deg:.2} | {}",
            c_m_o.translation.vector.norm(),
            shown(settled[0]),
            shown(worst.flatten()),
        );
        if settled[0].is_some_and(within) {
            held_from_truth += 1;
            if settled.iter().all(|e| e.is_some_and(within)) {
                held_from_all += 1;
            }
        }
    }
    let n = poses.len();
    println!(
        "{held_from_truth} of {n} poses held within {} mm and {}° from the true pose; {held_from_all} also from every offset",
        TOLERANCE.0, TOLERANCE.1
    );
    Ok(())
}
