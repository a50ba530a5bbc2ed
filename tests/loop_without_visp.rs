//! The servo loop on nalgebra alone: this file builds and runs with `--no-default-features`
//! (the README's test command runs it both ways). The campaign of §V-F with ideal perception on
//! a free-flying camera, through the one loop: the paper's law with eye-in-hand visibility
//! (case 1) converges on every pair of a small seeded pose set, with every node kept in the image.

use constrained_servo::campaign::laws::{plant_of, PlantKind};
use constrained_servo::campaign::pairs::Pairs;
use constrained_servo::campaign::pose_set::PoseSet;
use constrained_servo::campaign::poses::{random_poses, PoseSampling};
use constrained_servo::campaign::run::{campaign_perception, Campaign};
use constrained_servo::campaign::servoing::{ServoingSetup, StopReason};
use constrained_servo::closed_loop::{Method, PerceptionMode};
use constrained_servo::experiment::config::Experiment;
use constrained_servo::perception::trust::LandmarkQuality;
use constrained_servo::tasks::Case;
use constrained_servo::world::scene::Scene;
use nalgebra::Point3;
use std::path::Path;

fn campaign_of(method: Method, poses: usize, seed: u64) -> (Vec<StopReason>, Vec<f64>, Vec<usize>, Vec<usize>) {
    let experiment = Experiment::read(Path::new("data/scenarios/experiment_default.toml")).expect("experiment");
    let (scenario, scene) = Scene::load(&experiment.world_path).expect("world");
    let nodes: Vec<Point3<f64>> = scene.object.nodes.iter().map(|n| Point3::from(*n)).collect();
    let camera = scene.eye_in_hand;
    let set = PoseSet {
        poses: random_poses(
            poses,
            seed,
            &nodes,
            &camera.intrinsics,
            (camera.width, camera.height),
            &PoseSampling::default(),
        )
        .expect("poses"),
        joints: None,
    };
    let laws = [ServoingSetup::paper(method, &experiment, &scenario)];
    let campaign = Campaign {
        world: (&scenario, &scene),
        poses: &set,
        laws: &laws,
        mode: PerceptionMode::Ideal,
        perception: campaign_perception(LandmarkQuality::default()),
        pairs: 0..Pairs { poses }.count(),
        threads: 1,
    };
    let rows: Vec<_> = campaign.pairs.clone().map(|pair| campaign.run_one(0, pair, &|| false)).collect();
    for row in &rows {
        assert_eq!(row.error, None, "pair {} → {}", row.from, row.to);
    }
    (
        rows.iter().map(|r| r.outcome.stop_reason).collect(),
        rows.iter().map(|r| r.outcome.min_margin_px).collect(),
        rows.iter().map(|r| r.outcome.violations).collect(),
        rows.iter().map(|r| r.outcome.iterations).collect(),
    )
}

#[test]
fn the_visibility_law_servoes_a_free_flying_camera_without_visp() {
    let method = Method::Weighted(Case::EyeInHandVisibility);
    assert_eq!(plant_of(method), PlantKind::FreeFlying);
    let (stops, margins, violations, iterations) = campaign_of(method, 4, 1);
    assert_eq!(stops.len(), 12);
    assert!(stops.iter().all(|s| *s == StopReason::Converged), "{stops:?}");
    assert!(violations.iter().all(|&v| v == 0), "{violations:?}");
    assert!(margins.iter().all(|&m| m > 0.0), "every node inside the image: {margins:?}");
    // About 6 s at 30 Hz for these moves (174–201 iterations when this test was written).
    assert!(iterations.iter().all(|k| (100..400).contains(k)), "{iterations:?}");
}

/// The gantry is `vpAfma6`: without ViSP a law on it is refused with a message naming the
/// feature, not run on something else.
#[cfg(not(feature = "visp"))]
#[test]
fn a_law_on_the_gantry_names_the_missing_feature() {
    let experiment = Experiment::read(Path::new("data/scenarios/experiment_default.toml")).expect("experiment");
    let (scenario, scene) = Scene::load(&experiment.world_path).expect("world");
    let set = PoseSet { poses: vec![scene.c_m_o(&scene.f_m_o); 2], joints: None };
    let laws = [ServoingSetup::paper(Method::Weighted(Case::JointLimits), &experiment, &scenario)];
    let campaign = Campaign {
        world: (&scenario, &scene),
        poses: &set,
        laws: &laws,
        mode: PerceptionMode::Ideal,
        perception: campaign_perception(LandmarkQuality::default()),
        pairs: 0..1,
        threads: 1,
    };
    let row = campaign.run_one(0, 0, &|| false);
    assert!(row.error.as_deref().is_some_and(|e| e.contains("needs the `visp` feature")), "{:?}", row.error);
}
