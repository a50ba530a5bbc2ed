//! A §V world built from the paper's description rather than tuned on its own runs: a prism on
//! a square or near-square base (the turn about the optical axis puts its diagonal across the
//! image half way, so the camera must back away at an unchanged distance to keep it in view),
//! the camera turned by −90° about its optical axis between start and goal, the landmark on the
//! optical axis behind the camera, and the eye-to-hand camera placed so that the landmark's top
//! dot starts a set number of pixels below the top of its image. It writes `square_prism.cao`,
//! `square_world.toml` and `experiment_square.toml` into `--out`; score the world with
//! `cservo experiment --scenario OUT/experiment_square.toml --perturb 50`.
//! `data/scenarios/square/` was written by the command in its experiment file's first line.

use clap::Parser;
use constrained_servo::experiment::config::Experiment;
use constrained_servo::geometry::{pose_from_vector, pose_to_vector, Pose};
use constrained_servo::record;
use constrained_servo::visp::Afma6;
use constrained_servo::world::scenario::Scenario;
use constrained_servo::world::scene::Scene;
use nalgebra::{Translation3, UnitQuaternion, Vector3, Vector6};
use std::path::{Path, PathBuf};

#[derive(Parser)]
struct Args {
    /// The prism's base, metres (x and y of the object frame).
    #[arg(long, default_value_t = 0.2333)]
    width: f64,
    #[arg(long, default_value_t = 0.1959)]
    length: f64,
    /// The base ring's height; the top ring is 0.6 of the base, 3 cm above it.
    #[arg(long, default_value_t = 0.0295)]
    height: f64,
    /// The camera's distance to the object's centre at the start and at the goal, metres.
    #[arg(long, default_value_t = 0.4235)]
    distance: f64,
    #[arg(long, default_value_t = 0.4049)]
    goal_distance: f64,
    /// The start: looking down, tilted about the base x axis by this (the optical axis towards
    /// −y), then turned by --roll-deg about the optical axis; the goal is turned by −90° more.
    #[arg(long, default_value_t = 7.0576)]
    base_tilt_deg: f64,
    #[arg(long, default_value_t = 24.4143)]
    roll_deg: f64,
    /// The object's yaw from the start camera's image axes, degrees.
    #[arg(long, default_value_t = 0.2267)]
    yaw_deg: f64,
    /// The landmark plate's centre on the optical axis, this far behind the camera (metres); at
    /// mid-turn the plate faces the eye-to-hand camera as the base world's does, turned by
    /// --landmark-turn-deg more about the optical axis.
    #[arg(long, default_value_t = 0.0814)]
    landmark_behind: f64,
    #[arg(long, default_value_t = -4.3703)]
    landmark_turn_deg: f64,
    /// The eye-to-hand camera: its focal length (px), its distance to the landmark at the start,
    /// the landmark's top dot that many px below the top of its image, and its turn about the
    /// vertical through the landmark (degrees; 0 looks along the base world's direction).
    #[arg(long, default_value_t = 1235.9039)]
    e2h_px: f64,
    #[arg(long, default_value_t = 0.5)]
    e2h_distance: f64,
    #[arg(long, default_value_t = 70.4855)]
    e2h_top_px: f64,
    #[arg(long, default_value_t = 62.6664)]
    e2h_yaw_deg: f64,
    /// Experiment limits of q2 (both) and q3 (upper), metres.
    #[arg(long, default_value_t = -0.1868, allow_negative_numbers = true)]
    q2_min: f64,
    #[arg(long, default_value_t = -0.0843, allow_negative_numbers = true)]
    q2_max: f64,
    #[arg(long, default_value_t = 0.2643)]
    q3_max: f64,
    /// q3's lower experiment limit, metres; absent: the base world's. Set near the lowest q3
    /// case 3 reaches, it holds back the camera's backing away at the crux.
    #[arg(long, allow_negative_numbers = true)]
    q3_min: Option<f64>,
    /// The experiment whose controller, tracking and world (cameras, landmark layout, robot)
    /// the new world starts from.
    #[arg(long, default_value = "data/scenarios/experiment_default.toml")]
    base: PathBuf,
    #[arg(long, default_value = "out/square")]
    out: PathBuf,
}

/// The prism: a base ring on the table (z = 0, the object frame's z pointing down), a ring
/// `height` above it and a smaller one 3 cm higher; 12 nodes, 10 faces.
fn prism_cao(a: &Args) -> String {
    let ring = |half_x: f64, half_y: f64, z: f64| {
        [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)]
            .iter()
            .map(|(sx, sy)| format!("{:.5} {:.5} {z:.5}\n", sx * half_x, sy * half_y))
            .collect::<String>()
    };
    let (half_x, half_y) = (a.width / 2.0, a.length / 2.0);
    let mut s = String::from("V1\n12\n");
    s += &ring(half_x, half_y, 0.0);
    s += &ring(half_x, half_y, -a.height);
    s += &ring(0.6 * half_x, 0.6 * half_y, -(a.height + 0.03));
    s += "0\n0\n10\n4 0 1 2 3\n4 11 10 9 8\n";
    for (from, to) in [(0, 4), (4, 8)] {
        for i in 0..4 {
            let j = (i + 1) % 4;
            s += &format!("4 {} {} {} {}\n", from + i, to + i, to + j, from + j);
        }
    }
    s + "0\n0\n"
}

fn read_error(path: &Path, e: impl std::fmt::Display) -> String {
    format!("{}: {e}", path.display())
}

fn build(a: &Args) -> Result<(Experiment, Scenario), String> {
    let base = Experiment::read(&a.base).map_err(|e| read_error(&a.base, e))?;
    let mut scenario = Scenario::read(&base.world_path).map_err(|e| read_error(&base.world_path, e))?;
    let afma6 = Afma6::new().map_err(|e| e.to_string())?;
    let q_base = Vector6::from_row_slice(&scenario.robot.q_start);
    let f_m_c_base = afma6.f_m_c(&q_base).map_err(|e| e.to_string())?;

    let start = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), a.base_tilt_deg.to_radians())
        * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), a.roll_deg.to_radians());
    let goal = start * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -90f64.to_radians());
    let x_image = start * Vector3::x();
    let f_m_o = [0.0, 0.0, 0.6, 0.0, 0.0, x_image.y.atan2(x_image.x) + a.yaw_deg.to_radians()];
    let centre = Vector3::new(0.0, 0.0, 0.6 - (a.height + 0.03) / 2.0);
    let looking_at =
        |r: UnitQuaternion<f64>, d: f64| Pose::from_parts(Translation3::from(centre - d * (r * Vector3::z())), r);
    let (f_m_c_start, f_m_c_goal) = (looking_at(start, a.distance), looking_at(goal, a.goal_distance));
    let q_start = afma6
        .inverse(&f_m_c_start, &q_base)
        .map_err(|e| e.to_string())?
        .ok_or("the start is out of the Afma6's reach")?;
    scenario.robot.q_start.copy_from_slice(q_start.as_slice());
    scenario.object.model = a.out.join("square_prism.cao");
    scenario.object.f_m_o = f_m_o;

    // The base world's plate orientation at its own mid-turn, kept at the new mid-turn.
    let f_m_cd_base = pose_from_vector(&base_object_pose(&base)?) * base.desired_c_m_o.inverse();
    let mid_base = f_m_c_base.rotation.slerp(&f_m_cd_base.rotation, 0.5);
    let f_r_o2 = mid_base * pose_from_vector(&scenario.landmark.c_m_o2).rotation;
    let mid = start.slerp(&goal, 0.5)
        * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), (a.landmark_turn_deg - a.e2h_yaw_deg).to_radians());
    let c_r_o2 = mid.inverse() * f_r_o2;
    // The plate's 30 dots span 0.125 × 0.1 m from its origin: its centre on the optical axis.
    let plate_centre = c_r_o2 * Vector3::new(-0.025, 0.0, 0.0);
    let c_t_o2 = Vector3::new(0.0, 0.0, -a.landmark_behind) - plate_centre;
    scenario.landmark.c_m_o2 = pose_to_vector(&Pose::from_parts(Translation3::from(c_t_o2), c_r_o2));

    let camera = &mut scenario.eye_to_hand.camera;
    camera.py *= a.e2h_px / camera.px;
    camera.px = a.e2h_px;
    let landmark = (f_m_c_start * pose_from_vector(&scenario.landmark.c_m_o2)).translation.vector;
    let turn = Pose::from_parts(
        Translation3::from(landmark),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), a.e2h_yaw_deg.to_radians()),
    ) * Translation3::from(-landmark);
    scenario.eye_to_hand.f_m_c2 = pose_to_vector(&(turn * pose_from_vector(&scenario.eye_to_hand.f_m_c2)));
    place_eye_to_hand(a, &mut scenario, &f_m_c_start, &f_m_c_goal)?;

    scenario.robot.experiment_q_min[1] = a.q2_min;
    scenario.robot.experiment_q_max[1] = a.q2_max;
    scenario.robot.experiment_q_max[2] = a.q3_max;
    if let Some(q3_min) = a.q3_min {
        scenario.robot.experiment_q_min[2] = q3_min;
    }
    let mut experiment = base;
    experiment.desired_c_m_o = f_m_c_goal.inverse() * pose_from_vector(&f_m_o);
    Ok((experiment, scenario))
}

fn base_object_pose(base: &Experiment) -> Result<[f64; 6], String> {
    Ok(Scenario::read(&base.world_path).map_err(|e| read_error(&base.world_path, e))?.object.f_m_o)
}

/// Moves the eye-to-hand camera in its own frame until, at the start, the landmark's top dot is
/// `e2h_top_px` below the image's top and `e2h_distance` away, and the dots' horizontal sweep
/// along the straight path from start to goal is centred in the image.
fn place_eye_to_hand(a: &Args, scenario: &mut Scenario, start: &Pose, goal: &Pose) -> Result<(), String> {
    for _ in 0..5 {
        let scene = Scene::from_scenario(scenario).map_err(|e| e.to_string())?;
        let cam = scenario.eye_to_hand.camera;
        let (mut u_min, mut u_max, mut top, mut depth) = (f64::INFINITY, f64::NEG_INFINITY, 0.0, 0.0);
        for k in 0..=10 {
            let s = k as f64 / 10.0;
            let f_m_c = Pose::from_parts(
                Translation3::from(start.translation.vector.lerp(&goal.translation.vector, s)),
                start.rotation.slerp(&goal.rotation, s),
            );
            let dots = scene.landmark_dots_in_c2(&f_m_c);
            for p in &dots {
                let u = cam.u0 + cam.px * p.x / p.z;
                (u_min, u_max) = (u_min.min(u), u_max.max(u));
            }
            if k == 0 {
                top = dots.iter().map(|p| cam.v0 + cam.py * p.y / p.z).fold(f64::INFINITY, f64::min);
                depth = dots.iter().map(|p| p.z).sum::<f64>() / dots.len().max(1) as f64;
            }
        }
        let shift = Vector3::new(
            (0.5 * (u_min + u_max) - cam.u0) * depth / cam.px,
            (top - a.e2h_top_px) * depth / cam.py,
            depth - a.e2h_distance,
        );
        scenario.eye_to_hand.f_m_c2 =
            pose_to_vector(&(pose_from_vector(&scenario.eye_to_hand.f_m_c2) * Translation3::from(shift)));
    }
    Ok(())
}

/// Writes `path` whole: a temporary file beside it, then a rename (the error names the file).
fn write_whole(path: &Path, text: &str) -> Result<(), String> {
    record::write_whole(path, text).map_err(|e| e.to_string())
}

fn main() -> Result<(), String> {
    let a = Args::parse();
    std::fs::create_dir_all(&a.out).map_err(|e| read_error(&a.out, e))?;
    write_whole(&a.out.join("square_prism.cao"), &prism_cao(&a))?;
    let (experiment, mut scenario) = build(&a)?;
    // Beside the world file, where `Scenario::read` looks for it.
    scenario.object.model = PathBuf::from("square_prism.cao");
    let command: Vec<String> = std::env::args().skip(1).collect();
    let header = format!("# Written by `cargo run --release --example square_world -- {}`.\n", command.join(" "));
    let world = toml::to_string(&scenario).map_err(|e| e.to_string())?;
    write_whole(&a.out.join("square_world.toml"), &format!("{header}{world}"))?;
    // The base experiment's file with the new world and desired pose: its settings (controller,
    // tracking) and their comments stay; its opening comment, about its own world, goes.
    let text = std::fs::read_to_string(&a.base).map_err(|e| read_error(&a.base, e))?;
    let lines: Vec<String> = text
        .lines()
        .skip_while(|line| line.starts_with('#'))
        .map(|line| {
            if line.starts_with("world =") {
                "world = \"square_world.toml\"".to_string()
            } else if line.starts_with("desired_c_m_o =") {
                format!("desired_c_m_o = {:?}", pose_to_vector(&experiment.desired_c_m_o))
            } else {
                line.to_string()
            }
        })
        .collect();
    write_whole(&a.out.join("experiment_square.toml"), &format!("{header}{}\n", lines.join("\n")))?;
    println!("{}", a.out.join("experiment_square.toml").display());
    Ok(())
}
