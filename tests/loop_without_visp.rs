//! The servo loop on nalgebra alone: this file builds and runs with `--no-default-features`
//! (the README's test command runs it both ways). The campaign of §V-F with ideal perception on
//! a free-flying camera, through the one loop: the paper's law with eye-in-hand visibility
//! (case 1) converges on every pair of a small seeded pose set, with every node kept in the image.

use constrained_servo::campaign::laws::{plant_of, PlantKind};
use constrained_servo::campaign::pairs::Pairs;
use constrained_servo::campaign::pose_set::PoseSet;
use constrained_servo::campaign::poses::{random_poses, PoseSampling};
use constrained_servo::campaign::run::{campaign_perception, Campaign, RunRow};
use constrained_servo::campaign::servoing::{ServoingSetup, StopReason};
use constrained_servo::closed_loop::{Method, PerceptionMode, StallSettings};
use constrained_servo::experiment::config::Experiment;
use constrained_servo::perception::trust::LandmarkQuality;
use constrained_servo::tasks::Case;
use constrained_servo::world::scene::Scene;
use nalgebra::Point3;
use std::path::Path;

fn campaign_of(method: Method, poses: usize, seed: u64) -> (Vec<StopReason>, Vec<f64>, Vec<usize>, Vec<usize>) {
    let rows = campaign_rows(method, poses, seed, |_| {});
    (
        rows.iter().map(|r| r.outcome.stop_reason).collect(),
        rows.iter().map(|r| r.outcome.min_margin_px).collect(),
        rows.iter().map(|r| r.outcome.violations).collect(),
        rows.iter().map(|r| r.outcome.iterations).collect(),
    )
}

/// Every pair of `poses` seeded poses with `method`, its paper settings changed by `change`.
fn campaign_rows(method: Method, poses: usize, seed: u64, change: impl Fn(&mut ServoingSetup)) -> Vec<RunRow> {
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
    let mut setup = ServoingSetup::paper(method, &experiment, &scenario);
    change(&mut setup);
    let laws = [setup];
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
    rows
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

/// This project's stall stop (a window of 300 iterations, 5 %): a camera that cannot move (its
/// speed bounded to 1 nm/s) stops as stalled after the window, with the error it stayed at; a
/// camera bounded to 1 cm/s and 2°/s converges after several windows, exactly as it does with
/// the criterion off.
#[test]
fn a_run_without_progress_stops_as_stalled_and_a_slow_one_is_not_cut() {
    let method = Method::Weighted(Case::EyeInHandVisibility);
    let stall = StallSettings { window: 300, decrease: 0.05 };
    let window = stall.window;
    let blocked = campaign_rows(method, 2, 1, |s| {
        s.max_velocity = Some((1e-9, 1e-9));
        s.settings.stall = Some(stall);
    });
    for row in &blocked {
        assert_eq!(row.outcome.stop_reason, StopReason::Stalled, "{:?}", row.outcome.stop_detail);
        assert_eq!(row.outcome.iterations, window);
        let detail = row.outcome.stop_detail.as_deref().expect("a stalled run says why");
        assert!(detail.starts_with(&format!("stalled at iteration {window}: no progress in {window} iterations")));
    }
    let slow = |stall: Option<StallSettings>| {
        campaign_rows(method, 2, 1, |s| {
            s.max_velocity = Some((0.01, 2f64.to_radians()));
            s.settings.stall = stall;
        })
    };
    let (with, without) = (slow(Some(stall)), slow(None));
    for (a, b) in with.iter().zip(&without) {
        assert_eq!(a.outcome, b.outcome, "pair {} → {}", a.from, a.to);
        assert_eq!(a.outcome.stop_reason, StopReason::Converged, "{:?}", a.outcome.stop_detail);
        assert!(a.outcome.iterations > 3 * window, "{} iterations", a.outcome.iterations);
    }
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
