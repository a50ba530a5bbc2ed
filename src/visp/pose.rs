//! `vpPose`: a camera pose from 2D–3D point pairs.

use super::error::{call, Result, VispError};
use crate::geometry::{from_row_major, Pose};
use nalgebra::{Vector2, Vector3};
use visp_sys as sys;

/// Fewest 2D–3D pairs `vpPose`'s linear methods accept.
const MIN_POSE_POINTS: usize = 4;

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
    if points.len() != image.len() {
        return Err(VispError::invalid(
            CALL,
            format!("{} object points but {} image points", points.len(), image.len()),
        ));
    }
    if points.len() < MIN_POSE_POINTS {
        return Err(VispError::invalid(
            CALL,
            format!("{} point pairs: a pose needs at least {MIN_POSE_POINTS}", points.len()),
        ));
    }
    let finite = |values: &[f64]| values.iter().all(|x| x.is_finite());
    if let Some(i) = (0..points.len()).find(|&i| !finite(points[i].as_slice()) || !finite(image[i].as_slice())) {
        return Err(VispError::invalid(
            CALL,
            format!("point pair {i} is not finite: object {:?}, image {:?}", points[i].as_slice(), image[i].as_slice()),
        ));
    }
    let flat_points: Vec<f64> = points.iter().flat_map(|p| [p.x, p.y, p.z]).collect();
    let flat_image: Vec<f64> = image.iter().flat_map(|p| [p.x, p.y]).collect();
    let mut m = [0.0; 16];
    let mut residual = 0.0;
    call("vpPose::computePose", |e| unsafe {
        sys::vs_pose_compute(flat_points.as_ptr(), flat_image.as_ptr(), points.len(), m.as_mut_ptr(), &mut residual, e)
    })?;
    Ok(PoseEstimate { c_m_o: from_row_major(&m), residual })
}
