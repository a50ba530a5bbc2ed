//! `vpPose`: a camera pose from 2D–3D point pairs.

use super::error::{call, Result, VispError};
use crate::geometry::{from_row_major, is_finite_pose, to_row_major, Pose};
use nalgebra::{Vector2, Vector3};
use visp_sys as sys;

/// Fewest 2D–3D pairs `vpPose`'s linear methods accept.
const MIN_POSE_POINTS: usize = 4;

/// Largest object coordinate passed to `vpPose`, metres: the bound of a pose's translation.
/// Far larger numbers (1e40) overflow the squares inside its SVD, which GSL cannot decompose.
pub const MAX_POSE_POINT_M: f64 = crate::geometry::MAX_TRANSLATION_M;

/// Largest normalized image coordinate passed to `vpPose` (X/Z: a ray 89.994° off the axis).
pub const MAX_NORMALIZED: f64 = 1e4;

/// A pose found by `vpPose` and ViSP's residual for it (sum of squared reprojection errors in
/// normalized coordinates).
#[derive(Debug, Clone, Copy)]
pub struct PoseEstimate {
    pub c_m_o: Pose,
    pub residual: f64,
}

/// Pose `cMo` from object points (metres, object frame) and their normalized image
/// coordinates (x = X/Z, y = Y/Z). DEMENTHON and LAGRANGE are tried, the better one is
/// refined by VIRTUAL_VS. At least 4 points are needed.
pub fn pose_from_points(points: &[Vector3<f64>], image: &[Vector2<f64>]) -> Result<PoseEstimate> {
    const CALL: &str = "vpPose::computePose";
    let (flat_points, flat_image) = flat_pairs(CALL, points, image)?;
    let mut m = [0.0; 16];
    let mut residual = 0.0;
    call(CALL, |e| unsafe {
        sys::vs_pose_compute(flat_points.as_ptr(), flat_image.as_ptr(), points.len(), m.as_mut_ptr(), &mut residual, e)
    })?;
    Ok(PoseEstimate { c_m_o: from_row_major(&m), residual })
}

/// The same pairs refined by VIRTUAL_VS alone from `guess`: a pose tracked from frame to frame,
/// where the last one is close and the linear methods' start is not needed.
pub fn refine_pose(points: &[Vector3<f64>], image: &[Vector2<f64>], guess: &Pose) -> Result<PoseEstimate> {
    const CALL: &str = "vpPose::computePose(VIRTUAL_VS)";
    let (flat_points, flat_image) = flat_pairs(CALL, points, image)?;
    if !is_finite_pose(guess) || guess.translation.vector.amax() > MAX_POSE_POINT_M {
        return Err(VispError::invalid(
            CALL,
            format!("the guess {guess:?} is not finite or lies beyond {MAX_POSE_POINT_M} m"),
        ));
    }
    let mut m = to_row_major(guess);
    let mut residual = 0.0;
    call(CALL, |e| unsafe {
        sys::vs_pose_refine(flat_points.as_ptr(), flat_image.as_ptr(), points.len(), m.as_mut_ptr(), &mut residual, e)
    })?;
    Ok(PoseEstimate { c_m_o: from_row_major(&m), residual })
}

/// The pairs checked (as many of each, at least 4, all finite and within [`MAX_POSE_POINT_M`]
/// and [`MAX_NORMALIZED`]) and laid out for the shim.
fn flat_pairs(call: &'static str, points: &[Vector3<f64>], image: &[Vector2<f64>]) -> Result<(Vec<f64>, Vec<f64>)> {
    if points.len() != image.len() {
        return Err(VispError::invalid(
            call,
            format!("{} object points but {} image points", points.len(), image.len()),
        ));
    }
    if points.len() < MIN_POSE_POINTS {
        return Err(VispError::invalid(
            call,
            format!("{} point pairs: a pose needs at least {MIN_POSE_POINTS}", points.len()),
        ));
    }
    let finite = |values: &[f64]| values.iter().all(|x| x.is_finite());
    if let Some(i) = (0..points.len()).find(|&i| !finite(points[i].as_slice()) || !finite(image[i].as_slice())) {
        return Err(VispError::invalid(
            call,
            format!("point pair {i} is not finite: object {:?}, image {:?}", points[i].as_slice(), image[i].as_slice()),
        ));
    }
    let within = |values: &[f64], bound: f64| values.iter().all(|x| x.abs() <= bound);
    if let Some(i) = (0..points.len()).find(|&i| !within(points[i].as_slice(), MAX_POSE_POINT_M)) {
        return Err(VispError::invalid(
            call,
            format!(
                "object point {i} {:?} is outside ±{MAX_POSE_POINT_M} m (vpPose's SVD would not converge)",
                points[i].as_slice()
            ),
        ));
    }
    if let Some(i) = (0..image.len()).find(|&i| !within(image[i].as_slice(), MAX_NORMALIZED)) {
        return Err(VispError::invalid(
            call,
            format!(
                "image point {i} {:?} (normalized) is outside ±{MAX_NORMALIZED}: a ray beyond 89.99° off the axis",
                image[i].as_slice()
            ),
        ));
    }
    Ok((points.iter().flat_map(|p| [p.x, p.y, p.z]).collect(), image.iter().flat_map(|p| [p.x, p.y]).collect()))
}
