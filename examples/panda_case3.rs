//! The paper's case 3 on a 7-joint arm (the Franka Emika Panda of `robot::Panda`), with ideal
//! perception: PBVS (§V-A) under the eye-in-hand visibility of the object's corners (§V-B,
//! generic weights, ρ = 5 %) and the joint limits (§V-D, minimal weights, ρ = 10 %, ρᵃ = 5 %,
//! with the progress parameter of eq 49). No ViSP: `cargo run --example panda_case3` (also
//! `--no-default-features`).
//!
//! The camera, 5 cm ahead of the flange, looks down at a square 18 cm wide. The goal is 9 cm
//! closer with the square turned by 90° about the optical axis. PBVS alone turns and approaches
//! along a straight line: a third of the way in, the turning square's corners no longer fit the
//! 480 pixels of the image; and its least-norm joint velocities turn the camera mostly with
//! joint 7, to −0.53 rad, past the −0.2 rad the experiment's limits allow. Case 3 holds the corners in the
//! image and uses the arm's seventh degree of freedom to reach the same pose with joint 7 inside
//! its limits. Both runs are shown: PBVS alone, then case 3.

use constrained_servo::camera::Intrinsics;
use constrained_servo::control::weights::{EscapeSettings, Progress};
use constrained_servo::control::{Controller, ControllerSettings, FeatureGroup, Limits, Weighting};
use constrained_servo::geometry::{pose_from_vector, Pose};
use constrained_servo::robot::{JointLimits, Panda, PandaSettings, VelocityRobot};
use constrained_servo::tasks::{joint_group, observe, pbvs_group, visibility_group, ImageBounds};
use nalgebra::{DVector, Point3};
use std::error::Error;

/// Which groups the law is given.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Task {
    /// PBVS alone (case 0): the constraints are only measured.
    PbvsAlone,
    /// PBVS + eye-in-hand visibility + joint limits (case 3 without the eye-to-hand camera).
    Case3,
}

/// The scene and the goal.
pub struct Scenario {
    pub camera: Intrinsics,
    pub width: u32,
    pub height: u32,
    /// The object's corners in its own frame.
    pub object: Vec<Point3<f64>>,
    /// Start joints.
    pub start: [f64; 7],
    /// The object's pose in the camera at the start and at the goal.
    pub c_m_o: Pose,
    pub cd_m_o: Pose,
    /// The joints' interval the law keeps (inside the Panda's physical limits).
    pub experiment_limits: JointLimits,
    pub max_iterations: usize,
}

impl Scenario {
    /// The scenario of the module's doc.
    pub fn turn_and_approach() -> Result<Self, Box<dyn Error>> {
        let half = 0.09;
        let object = [(-half, -half), (half, -half), (half, half), (-half, half)]
            .iter()
            .map(|&(x, y)| Point3::new(x, y, 0.0))
            .collect();
        let physical = Panda::physical_limits();
        // Joint 7 kept above −0.2 rad (physically −2.8973).
        let mut lower = physical.lower.clone();
        lower[6] = -0.2;
        let experiment_limits = JointLimits::new(lower.as_slice(), physical.upper.as_slice())?;
        Ok(Scenario {
            camera: Intrinsics { px: 800.0, py: 800.0, u0: 320.0, v0: 240.0 },
            width: 640,
            height: 480,
            object,
            start: Panda::READY,
            c_m_o: pose_from_vector(&[0.0, 0.0, 0.45, 0.0, 0.0, 0.0]),
            cd_m_o: pose_from_vector(&[0.0, 0.0, 0.36, 0.0, 0.0, std::f64::consts::FRAC_PI_2]),
            experiment_limits,
            max_iterations: 2000,
        })
    }
}

/// What a run measured.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// Iterations until the goal (or `max_iterations`).
    pub iterations: usize,
    pub converged: bool,
    /// Final c*Mc: translation (m) and rotation (rad).
    pub translation_error: f64,
    pub rotation_error: f64,
    /// Smallest signed distance of a corner to the image border over the run, pixels (negative:
    /// outside the image).
    pub min_image_margin_px: f64,
    /// Smallest signed distance of a joint to its experiment limit over the run, rad.
    pub min_joint_margin: f64,
    /// The first iteration with a corner on or outside the image border.
    pub image_left_at: Option<usize>,
    /// The first iteration with a joint on or past its limit, and that joint (1 to 7).
    pub joint_passed_at: Option<(usize, usize)>,
    /// Smallest gain λ of eq 50 over the run (1 while no constraint weighs).
    pub min_lambda: f64,
    /// Final joints.
    pub q: DVector<f64>,
}

/// Servoes the Panda from the scenario's start with `task`: at each period the camera pose
/// from the robot, the object seen from it (ideal perception), the groups, one step of the law
/// and one of the robot. Every constraint's signed margin is measured before each step and at
/// the end.
pub fn run(scenario: &Scenario, task: Task) -> Result<Run, Box<dyn Error>> {
    let settings = PandaSettings { experiment_limits: Some(scenario.experiment_limits.clone()), ..Default::default() };
    let mut panda = Panda::new(&scenario.start, settings)?;
    // The object stays where the start view puts it.
    let f_m_o = panda.camera_pose()? * scenario.c_m_o;
    let desired = observe(&scenario.cd_m_o, &scenario.object);
    let image = ImageBounds::of_image(&scenario.camera, scenario.width, scenario.height);
    let image_limits: Vec<Limits> = image
        .per_row(scenario.object.len())
        .into_iter()
        .map(|(lower, upper)| Limits::from_ratios(lower, upper, 0.05, 0.0))
        .collect::<Result<_, _>>()?;
    let joints = panda.joint_limits().ok_or("the Panda has joint limits")?;
    let joint_limits: Vec<Limits> = (0..joints.len())
        .map(|i| Limits::from_ratios(joints.lower[i], joints.upper[i], 0.1, 0.05))
        .collect::<Result<_, _>>()?;
    let centre = (&joints.lower + &joints.upper) / 2.0;
    // The paper's law (eq 17, adaptive gain (1, 0.1, 0.5)), with Algorithm 1 and the progress
    // parameter as in the experiment of §V.
    let mut controller = Controller::new(ControllerSettings {
        progress: Some(Progress { e0: 0.002, e1: 0.02 }),
        escape: EscapeSettings { enabled: true, ..Default::default() },
        ..Default::default()
    });

    let mut measured = Run {
        iterations: 0,
        converged: false,
        translation_error: f64::INFINITY,
        rotation_error: f64::INFINITY,
        min_image_margin_px: f64::INFINITY,
        min_joint_margin: f64::INFINITY,
        image_left_at: None,
        joint_passed_at: None,
        min_lambda: f64::INFINITY,
        q: DVector::zeros(7),
    };
    for iteration in 0..=scenario.max_iterations {
        let q = panda.joint_positions().ok_or("the Panda has joints")?;
        let c_m_o = panda.camera_pose()?.inverse() * f_m_o;
        let cd_m_c = scenario.cd_m_o * c_m_o.inverse();
        let points = observe(&c_m_o, &scenario.object);
        // (x, y) of each corner against the image borders, in pixels (px = py); a corner behind
        // the camera is as far outside as can be.
        let image_margin = points
            .iter()
            .flat_map(|p| [p.x, p.y].map(|s| if p.z > 0.0 { s } else { f64::INFINITY }))
            .zip(&image_limits)
            .map(|(s, l)| l.margin(s) * scenario.camera.px)
            .fold(f64::INFINITY, f64::min);
        let joint_margin = joint_limits.iter().zip(q.iter()).map(|(l, &s)| l.margin(s)).fold(f64::INFINITY, f64::min);
        measured.min_image_margin_px = measured.min_image_margin_px.min(image_margin);
        measured.min_joint_margin = measured.min_joint_margin.min(joint_margin);
        if image_margin <= 0.0 && measured.image_left_at.is_none() {
            measured.image_left_at = Some(iteration);
        }
        if let (None, Some(joint)) =
            (measured.joint_passed_at, joint_limits.iter().zip(q.iter()).position(|(l, &s)| l.margin(s) <= 0.0))
        {
            measured.joint_passed_at = Some((iteration, joint + 1));
        }
        measured.iterations = iteration;
        measured.translation_error = cd_m_c.translation.vector.norm();
        measured.rotation_error = cd_m_c.rotation.angle();
        measured.q = q.clone();
        if measured.translation_error < 1e-3 && measured.rotation_error < 0.1f64.to_radians() {
            measured.converged = true;
            break;
        }
        if iteration == scenario.max_iterations {
            break;
        }
        let c_j_c = panda.camera_jacobian()?;
        let mut groups: Vec<FeatureGroup> = vec![pbvs_group(&cd_m_c, &c_j_c)];
        if task == Task::Case3 {
            groups.push(visibility_group(
                "visibility",
                &points,
                &desired,
                &c_j_c,
                image_limits.clone(),
                Weighting::Generic,
            ));
            groups.push(joint_group(&q, &centre, joint_limits.clone(), Weighting::Minimal));
        }
        let step = controller.step(&groups)?;
        measured.min_lambda = measured.min_lambda.min(step.lambda);
        panda.apply_joint_velocity(&step.q_dot)?;
    }
    Ok(measured)
}

fn main() -> Result<(), Box<dyn Error>> {
    let scenario = Scenario::turn_and_approach()?;
    for task in [Task::PbvsAlone, Task::Case3] {
        let r = run(&scenario, task)?;
        let status = if r.converged { "converged" } else { "not converged" };
        println!(
            "{task:?}: {status} after {} iterations ({:.3} mm, {:.4}°), smallest λ {:.2}",
            r.iterations,
            1e3 * r.translation_error,
            r.rotation_error.to_degrees(),
            r.min_lambda
        );
        println!(
            "  smallest margins: a corner {:.1} px from the image border, a joint {:.3} rad from its limit (negative: past it)",
            r.min_image_margin_px, r.min_joint_margin
        );
        if let Some(i) = r.image_left_at {
            println!("  a corner left the image at iteration {i}");
        }
        if let Some((i, joint)) = r.joint_passed_at {
            println!("  joint {joint} passed its limit at iteration {i}");
        }
        println!("  final joints {:.3?}", r.q.as_slice());
    }
    Ok(())
}
