//! The servo loop on nalgebra alone: this file builds and runs with `--no-default-features`
//! (the README's test command runs it both ways). The campaign of §V-F with ideal perception on
//! a free-flying camera, through the one loop: the paper's law with eye-in-hand visibility
//! (case 1) converges on every pair of a small seeded pose set, with every node kept in the image;
//! and the same loop on a 7-joint arm.

use constrained_servo::campaign::laws::{plant_of, PlantKind};
use constrained_servo::campaign::pairs::Pairs;
use constrained_servo::campaign::pose_set::PoseSet;
use constrained_servo::campaign::poses::{random_poses, PoseSampling};
use constrained_servo::campaign::run::{campaign_perception, Campaign, RunRow};
use constrained_servo::campaign::servoing::{ServoingSetup, StopReason};
use constrained_servo::closed_loop::observers::Facts;
use constrained_servo::closed_loop::{Law, Perception, ServoLoop, Stop, Targets, Tasks};
use constrained_servo::closed_loop::{Method, PerceptionMode, StallSettings};
use constrained_servo::experiment::config::Experiment;
use constrained_servo::geometry::pose_from_vector;
use constrained_servo::perception::trust::LandmarkQuality;
use constrained_servo::perception::trust::TrackingHealth;
use constrained_servo::robot::{Panda, PandaSettings, VelocityRobot};
use constrained_servo::tasks::Case;
use constrained_servo::world::scenario::Scenario;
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

/// A one-thread campaign of `pairs` with ideal perception.
fn ideal_campaign<'a>(
    world: (&'a Scenario, &'a Scene),
    poses: &'a PoseSet,
    laws: &'a [ServoingSetup],
    pairs: std::ops::Range<usize>,
) -> Campaign<'a> {
    Campaign {
        world,
        poses,
        laws,
        mode: PerceptionMode::Ideal,
        perception: campaign_perception(LandmarkQuality::default()),
        pairs,
        threads: 1,
    }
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
    let campaign = ideal_campaign((&scenario, &scene), &set, &laws, 0..Pairs { poses }.count());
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
    let campaign = ideal_campaign((&scenario, &scene), &set, &laws, 0..1);
    let row = campaign.run_one(0, 0, &|| false);
    assert!(row.error.as_deref().is_some_and(|e| e.contains("needs the `visp` feature")), "{:?}", row.error);
}

/// The same loop drives a 7-joint arm: the Panda carries the eye-in-hand camera of §V's world
/// over the object, and the paper's law brings it to §V's desired view from 8 cm further and 90°
/// about the optical axis. With eye-in-hand visibility (case 1) it converges with every node
/// kept in the image; PBVS alone (case 0) loses a node on the way.
#[test]
fn the_loop_drives_a_seven_joint_arm() {
    let (stop, iterations, margin, q) = panda_run(Case::EyeInHandVisibility);
    assert_eq!(stop, Stop::Converged, "case 1: {stop:?}");
    assert!(margin > 0.0, "every node kept inside the image: {margin} px");
    assert!((100..400).contains(&iterations), "{iterations}");
    assert_eq!(q.len(), 7);
    assert!(Panda::physical_limits().contains(&q));
    let (stop, _, margin, _) = panda_run(Case::Pbvs);
    assert!(margin < 0.0 && matches!(stop, Stop::Lost(_)), "PBVS alone: {stop:?}, margin {margin} px");
}

/// One run of `case` on the Panda: how it stopped, its iterations, the smallest signed margin of
/// the object's nodes to the image border (pixels), the last joints.
fn panda_run(case: Case) -> (Stop, usize, f64, nalgebra::DVector<f64>) {
    let experiment = Experiment::read(Path::new("data/scenarios/experiment_default.toml")).expect("experiment");
    let (_, mut scene) = Scene::load(&experiment.world_path).expect("world");
    let mut arm = Panda::new(&Panda::READY, PandaSettings::default()).expect("Panda");
    assert_eq!(arm.joint_count(), 7);
    let cd_m_o = experiment.desired_c_m_o;
    let c_m_o = pose_from_vector(&[0.0, 0.0, 0.08, 0.0, 0.0, std::f64::consts::FRAC_PI_2]) * cd_m_o;
    scene.f_m_o = arm.camera_pose().expect("fMc") * c_m_o;
    let tasks = experiment.task_settings();
    let targets = Targets::new(&scene, cd_m_o, None, &arm, case, &tasks).expect("targets");
    let mut law = Law::new(Method::Weighted(case), experiment.controller, targets.nodes.len()).expect("law");
    let mut perception = Perception::Ideal(TrackingHealth { max_outside_fraction: 0.0, ..TrackingHealth::default() });
    let mut facts = Facts::new(scene.eye_in_hand, scene.eye_to_hand, None);
    let servo = ServoLoop {
        scene: &scene,
        plant: &mut arm,
        perception: &mut perception,
        law: &mut law,
        targets: &targets,
        tasks: Tasks::new(case, &targets, &tasks),
        settings: experiment.loop_settings(),
    };
    let outcome = servo.run(&mut [&mut facts], &|| false).expect("run");
    if outcome.converged() {
        assert!(outcome.true_error.0 < 1e-3 && outcome.true_error.1 < 0.1f64.to_radians(), "{:?}", outcome.true_error);
    }
    (outcome.stop, outcome.iterations, facts.eye_in_hand_min_margin_px, arm.joint_positions().expect("joints"))
}
