//! A free-flying camera servoed to a desired pose by PBVS under the visibility constraint of
//! four points (the paper's case 1), with the controller alone: no ViSP, no images. As with
//! ViSP's `vpServo`, each iteration gives the features and their Jacobians, the controller gives
//! the velocity. Run: `cargo run --example free_flying_pbvs` (also `--no-default-features`).

use constrained_servo::camera::Intrinsics;
use constrained_servo::control::{Controller, ControllerSettings, Limits, Weighting};
use constrained_servo::geometry::{exponential_map, pose_from_vector};
use constrained_servo::tasks::{free_flying, observe, pbvs_group, visibility_group, ImageBounds};
use nalgebra::{Point3, Vector6};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let camera = Intrinsics { px: 800.0, py: 800.0, u0: 320.0, v0: 240.0 };
    let corners = [(-0.06, -0.06), (0.06, -0.06), (0.06, 0.06), (-0.06, 0.06)];
    let points: Vec<Point3<f64>> = corners.iter().map(|&(x, y)| Point3::new(x, y, 0.0)).collect();
    // Object in the camera frame, cMo (tx ty tz θux θuy θuz), now and at the goal.
    let mut c_m_o = pose_from_vector(&[0.04, -0.03, 0.42, 0.1, -0.1, 1.0]);
    let cd_m_o = pose_from_vector(&[0.0, 0.0, 0.5, 0.0, 0.0, 0.0]);
    // The image borders as bounds of every x and y, with a 5 % safe margin (eq 11, ρ = 0.05).
    let bounds = ImageBounds::of_image(&camera, 640, 480).per_row(points.len());
    let limits: Vec<Limits> = bounds
        .into_iter()
        .map(|(lower, upper)| Limits::from_ratios(lower, upper, 0.05, 0.0))
        .collect::<Result<_, _>>()?;
    // The paper's law: eq 17 with the adaptive gain (1, 0.1, 0.5) of eq 50.
    let mut controller = Controller::new(ControllerSettings::default());
    let period = 1.0 / 30.0;
    for iteration in 0..1000 {
        let cd_m_c = cd_m_o * c_m_o.inverse();
        let (t, r) = (cd_m_c.translation.vector.norm(), cd_m_c.rotation.angle());
        if t < 1e-3 && r < 0.1f64.to_radians() {
            println!("converged at iteration {iteration}: {:.2} mm, {:.3}°", 1e3 * t, r.to_degrees());
            return Ok(());
        }
        let visible = observe(&c_m_o, &points);
        let groups = [
            pbvs_group(&cd_m_c, &free_flying()),
            visibility_group(
                "visibility",
                &visible,
                &observe(&cd_m_o, &points),
                &free_flying(),
                limits.clone(),
                Weighting::Generic,
            ),
        ];
        let step = controller.step(&groups)?;
        let peak = step.groups[1].weights.max();
        if iteration % 50 == 0 {
            println!(
                "{iteration:4}: error {:.1} mm, λ = {:.2}, largest visibility weight {peak:.2}",
                1e3 * t,
                step.lambda
            );
        }
        // The camera moves by its twist v for one period: c'Mo = exp(v dt)⁻¹ cMo.
        c_m_o = exponential_map(&Vector6::from_column_slice(step.q_dot.as_slice()), period).inverse() * c_m_o;
    }
    Err("not converged in 1000 iterations".into())
}
