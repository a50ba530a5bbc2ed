//! `vpPose` recovers exact poses from noise-free points; too few points is an error.

use constrained_servo::geometry::{pose_from_vector, Pose};
use constrained_servo::visp::{pose_from_points, refine_pose, ErrorKind};
use nalgebra::{Vector2, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn project(c_m_o: &Pose, points: &[Vector3<f64>]) -> Vec<Vector2<f64>> {
    points
        .iter()
        .map(|p| {
            let c = c_m_o.transform_point(&(*p).into());
            Vector2::new(c.x / c.z, c.y / c.z)
        })
        .collect()
}

/// A pose in front of the camera: x and y within 10 cm, z in `depth`, the tilts about x and y
/// within ±`tilt` rad, any turn about the optical axis (θu components, drawn in that order).
fn random_pose(rng: &mut ChaCha8Rng, depth: std::ops::Range<f64>, tilt: f64) -> Pose {
    pose_from_vector(&[
        rng.random_range(-0.1..0.1),
        rng.random_range(-0.1..0.1),
        rng.random_range(depth),
        rng.random_range(-tilt..tilt),
        rng.random_range(-tilt..tilt),
        rng.random_range(-3.0..3.0),
    ])
}

fn assert_pose_close(found: &Pose, truth: &Pose, tolerance: f64) {
    let t = (found.translation.vector - truth.translation.vector).norm();
    let r = (found.rotation.inverse() * truth.rotation).angle();
    assert!(t < tolerance && r < tolerance, "translation error {t:e} m, rotation error {r:e} rad");
}

#[test]
fn square_corners_and_centre() {
    let half = 0.05;
    let square = [
        Vector3::new(-half, -half, 0.0),
        Vector3::new(half, -half, 0.0),
        Vector3::new(half, half, 0.0),
        Vector3::new(-half, half, 0.0),
        Vector3::new(0.0, 0.0, 0.0),
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for _ in 0..20 {
        let truth = random_pose(&mut rng, 0.3..1.0, 0.5);
        let estimate = pose_from_points(&square, &project(&truth, &square)).expect("pose of a square");
        assert_pose_close(&estimate.c_m_o, &truth, 1e-6);
        assert!(estimate.residual < 1e-12, "residual {}", estimate.residual);
    }
}

#[test]
fn thirty_random_points() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for _ in 0..20 {
        let points: Vec<Vector3<f64>> = (0..30)
            .map(|_| {
                Vector3::new(rng.random_range(-0.1..0.1), rng.random_range(-0.1..0.1), rng.random_range(-0.1..0.1))
            })
            .collect();
        let truth = random_pose(&mut rng, 0.5..1.5, 1.0);
        let estimate = pose_from_points(&points, &project(&truth, &points)).expect("pose of 30 points");
        assert_pose_close(&estimate.c_m_o, &truth, 1e-6);
    }
}

#[test]
fn three_points_are_not_enough() {
    let points = [Vector3::new(0.0, 0.0, 0.0), Vector3::new(0.1, 0.0, 0.0), Vector3::new(0.0, 0.1, 0.0)];
    let truth = pose_from_vector(&[0.0, 0.0, 0.5, 0.1, 0.2, 0.3]);
    let err = pose_from_points(&points, &project(&truth, &points)).expect_err("3 points");
    assert_eq!(err.kind, ErrorKind::InvalidArgument, "{err}");
    assert!(err.message.contains("3 point pairs") && err.message.contains("at least 4"), "{err}");
}

#[test]
fn points_that_are_not_finite_are_refused() {
    let square = [
        Vector3::new(-0.05, -0.05, 0.0),
        Vector3::new(0.05, -0.05, 0.0),
        Vector3::new(0.05, 0.05, 0.0),
        Vector3::new(-0.05, 0.05, 0.0),
    ];
    let truth = pose_from_vector(&[0.0, 0.0, 0.5, 0.1, 0.2, 0.3]);
    let mut image = project(&truth, &square);
    image[2].y = f64::NAN;
    let err = pose_from_points(&square, &image).expect_err("NaN");
    assert_eq!(err.kind, ErrorKind::InvalidArgument, "{err}");
    assert!(err.message.contains("point pair 2 is not finite"), "{err}");
}

#[test]
fn mismatched_counts_are_refused() {
    let err = pose_from_points(&[Vector3::zeros(); 4], &[Vector2::zeros(); 3]).expect_err("4 vs 3");
    assert_eq!(err.kind, ErrorKind::InvalidArgument);
}

/// Refined from a guess a frame's motion away (2 cm, 3°), as the landmark tracker does from its
/// last pose, VIRTUAL_VS alone finds the exact pose; a guess that is not finite is refused before
/// ViSP sees it.
#[test]
fn refined_from_a_nearby_guess() {
    let grid: Vec<Vector3<f64>> =
        (0..30).map(|k| Vector3::new(0.025 * (k % 6) as f64 - 0.06, 0.025 * (k / 6) as f64 - 0.05, 0.0)).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for _ in 0..20 {
        let truth = random_pose(&mut rng, 0.4..1.0, 0.6);
        let nudge = pose_from_vector(&[0.02, -0.01, 0.01, 0.03, -0.03, 0.04]);
        let estimate = refine_pose(&grid, &project(&truth, &grid), &(nudge * truth)).expect("refined pose");
        assert_pose_close(&estimate.c_m_o, &truth, 1e-6);
        assert!(estimate.residual < 1e-12, "residual {}", estimate.residual);
    }
    let mut bad = Pose::identity();
    bad.translation.vector.z = f64::NAN;
    let err = refine_pose(&grid, &project(&pose_from_vector(&[0.0, 0.0, 0.5, 0.0, 0.0, 0.0]), &grid), &bad)
        .expect_err("a NaN guess is refused");
    assert_eq!(err.kind, ErrorKind::InvalidArgument);
    assert!(err.message.contains("guess"), "{}", err.message);
}
