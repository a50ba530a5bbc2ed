//! The feature groups of the paper's §V, assembled from measurements and robot models:
//! PBVS (§V-A), image-point visibility in a camera on the effector (§V-B) or fixed (§V-C), and
//! joint positions (§V-D). Each builder takes the 6 × n matrix that maps joint velocities to
//! the camera twist (`c_w_j` = ᶜW_e ᵉJ_q, or I₆ for a free-flying camera); the `fill_*` forms
//! update a group in place, so a loop reuses its buffers from one iteration to the next.
//!
//! | paper | here |
//! |---|---|
//! | cases 0–3 of §V: which groups the law uses | [`Case`] |
//! | s_3d = (c*t_c, θu), H_3d = I₆ (§V-A) | [`pbvs_group`], [`fill_pbvs`] |
//! | the positioning task: PBVS (§V-A) or image points (IBVS, Fig. 7's "visual servoing") | [`Positioning`], [`image_points_task`] |
//! | s_2d, eye-in-hand visibility (§V-B) | [`visibility_group`], [`fill_points`] |
//! | s_ext, eye-to-hand visibility (§V-C) | [`eye_to_hand_group`], [`fill_eye_to_hand`] |
//! | q, joint limits with eq 49 (§V-D) | [`joint_group`] |

mod case;

pub use case::{Case, JointReference, Positioning};

use crate::camera::Intrinsics;
use crate::control::features::{eye_to_hand_point, image_point, pbvs};
use crate::control::{FeatureGroup, Limits, Weighting};
use crate::geometry::Pose;
use nalgebra::{DMatrix, DVector, Matrix6, Vector2, Vector3};

/// The image borders in normalized coordinates: x ∈ [x⁻, x⁺], y ∈ [y⁻, y⁺].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImageBounds {
    pub x: (f64, f64),
    pub y: (f64, f64),
}

impl ImageBounds {
    /// Pixels (0, 0) to (width, height) in normalized coordinates.
    pub fn of_image(camera: &Intrinsics, width: u32, height: u32) -> Self {
        Self::inset(camera, width, height, 0.0)
    }

    /// The borders moved `inset` pixels inwards (for features measurable only away from them).
    pub fn inset(camera: &Intrinsics, width: u32, height: u32, inset: f64) -> Self {
        let top_left = camera.to_normalized(&Vector2::new(inset, inset));
        let bottom_right = camera.to_normalized(&Vector2::new(width as f64 - inset, height as f64 - inset));
        ImageBounds { x: (top_left.x, bottom_right.x), y: (top_left.y, bottom_right.y) }
    }

    /// One (lower, upper) pair per row of stacked (x, y) features of `points` points.
    pub fn per_row(&self, points: usize) -> Vec<(f64, f64)> {
        (0..points).flat_map(|_| [self.x, self.y]).collect()
    }
}

/// The PBVS task s_3d = (c*t_c, θu) with s* = 0 and H_3d = I₆ (§V-A).
pub fn pbvs_group(cd_m_c: &Pose, c_w_j: &DMatrix<f64>) -> FeatureGroup {
    let mut group = FeatureGroup::task("pbvs", DVector::zeros(6), DVector::zeros(6), DMatrix::zeros(6, c_w_j.ncols()));
    group.desired_jacobian = Some(DMatrix::zeros(6, c_w_j.ncols()));
    fill_pbvs(&mut group, cd_m_c, c_w_j);
    group
}

/// Updates a PBVS group (from [`pbvs_group`]) at c*Mc: s_3d, Ĵ = L_3d ᶜW_e ᵉJ_q and, when the group
/// keeps one, Ĵ at s* = 0.
pub fn fill_pbvs(group: &mut FeatureGroup, cd_m_c: &Pose, c_w_j: &DMatrix<f64>) {
    pbvs::jacobian_into(&pbvs::interaction(cd_m_c), c_w_j, &mut group.jacobian);
    if let Some(desired) = group.desired_jacobian.as_mut() {
        pbvs::jacobian_into(&pbvs::desired_interaction(), c_w_j, desired);
    }
    group.value.copy_from_slice(&pbvs::features(cd_m_c).as_slice()[..6]);
}

/// Visibility of points (x, y, Z) in a camera whose twist is `c_w_j` q̇ (eye-in-hand, §V-B):
/// a constraint group (hᵗ = 0) with the image borders as bounds.
pub fn visibility_group(
    name: &str,
    points: &[Vector3<f64>],
    desired: &[Vector3<f64>],
    c_w_j: &DMatrix<f64>,
    limits: Vec<Limits>,
    weighting: Weighting,
) -> FeatureGroup {
    image_points_group(name, points, desired, c_w_j, limits, weighting)
}

/// Visibility of points carried by the effector, seen by a fixed camera c2 (§V-C): the points
/// move, so the apparent camera twist is −ᶜ²W_e ᵉJ_q q̇ (see `eye_to_hand_point`).
pub fn eye_to_hand_group(
    name: &str,
    points: &[Vector3<f64>],
    desired: &[Vector3<f64>],
    c2_m_e: &Pose,
    e_j_e: &DMatrix<f64>,
    limits: Vec<Limits>,
    weighting: Weighting,
) -> FeatureGroup {
    let apparent = eye_to_hand_point::apparent_twist_jacobian(c2_m_e, e_j_e);
    image_points_group(name, points, desired, &apparent, limits, weighting)
}

/// The object's image points as the positioning task (hᵗ = 1, no bounds): IBVS, where the 2p
/// features outnumber the 6 joints and local minima can exist (§IV-A, Fig. 7).
pub fn image_points_task(points: &[Vector3<f64>], desired: &[Vector3<f64>], c_w_j: &DMatrix<f64>) -> FeatureGroup {
    let rows = 2 * points.len();
    let joints = c_w_j.ncols();
    let mut group = FeatureGroup::new(IMAGE_POINTS_TASK, rows, joints);
    image_point::values_into(desired, &mut group.desired);
    group.desired_jacobian = Some(DMatrix::zeros(rows, joints));
    fill_points(&mut group, points, desired, c_w_j);
    group
}

/// The name of the [`image_points_task`] group in records.
pub const IMAGE_POINTS_TASK: &str = "image_points";

fn image_points_group(
    name: &str,
    points: &[Vector3<f64>],
    desired: &[Vector3<f64>],
    twist_jacobian: &DMatrix<f64>,
    limits: Vec<Limits>,
    weighting: Weighting,
) -> FeatureGroup {
    let rows = 2 * points.len();
    let joints = twist_jacobian.ncols();
    let mut group = FeatureGroup::new(name, rows, joints).constrained(limits, weighting);
    image_point::values_into(desired, &mut group.desired);
    group.desired_jacobian = Some(DMatrix::zeros(rows, joints));
    fill_points(&mut group, points, desired, twist_jacobian);
    group
}

/// Updates an image-point group at the measured points (x, y, Z): s, Ĵ = L_p · `twist_jacobian`
/// and, when the group keeps one, Ĵ at the desired points.
pub fn fill_points(
    group: &mut FeatureGroup,
    points: &[Vector3<f64>],
    desired: &[Vector3<f64>],
    twist_jacobian: &DMatrix<f64>,
) {
    image_point::values_into(points, &mut group.value);
    image_point::jacobian_into(points, twist_jacobian, &mut group.jacobian);
    if let Some(at_desired) = group.desired_jacobian.as_mut() {
        image_point::jacobian_into(desired, twist_jacobian, at_desired);
    }
}

/// Updates an eye-to-hand group (from [`eye_to_hand_group`]) with the effector seen at c2Me.
pub fn fill_eye_to_hand(
    group: &mut FeatureGroup,
    points: &[Vector3<f64>],
    desired: &[Vector3<f64>],
    c2_m_e: &Pose,
    e_j_e: &DMatrix<f64>,
) {
    let apparent = eye_to_hand_point::apparent_twist_jacobian(c2_m_e, e_j_e);
    fill_points(group, points, desired, &apparent);
}

/// Joint positions s = q, s* = `reference` ([`JointReference`]), Ĵ = I (§V-D), as a constraint
/// with the progress parameter (the desired pose may lie outside the joints' safe interval,
/// §IV-B).
pub fn joint_group(
    q: &DVector<f64>,
    reference: &DVector<f64>,
    limits: Vec<Limits>,
    weighting: Weighting,
) -> FeatureGroup {
    let joints = q.len();
    FeatureGroup::task(
        "joints",
        q.clone(),
        reference.clone(),
        crate::control::features::joint_position::jacobian(joints),
    )
    .constrained(limits, weighting)
    .with_progress()
}

/// (x, y, Z) of object points seen from the camera at `c_m_o`.
pub fn observe(c_m_o: &Pose, points: &[nalgebra::Point3<f64>]) -> Vec<Vector3<f64>> {
    points.iter().map(|p| image_point::project(&(c_m_o * p).coords)).collect()
}

/// The 6 × 6 identity as a dynamic matrix: the "robot" of a free-flying camera.
pub fn free_flying() -> DMatrix<f64> {
    DMatrix::from_column_slice(6, 6, Matrix6::<f64>::identity().as_slice())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::pose_from_vector;

    #[test]
    fn image_bounds_are_the_borders() {
        let camera = Intrinsics { px: 500.0, py: 400.0, u0: 320.0, v0: 240.0 };
        let b = ImageBounds::of_image(&camera, 640, 480);
        assert!((b.x.0 + 0.64).abs() < 1e-12 && (b.x.1 - 0.64).abs() < 1e-12);
        assert!((b.y.0 + 0.6).abs() < 1e-12 && (b.y.1 - 0.6).abs() < 1e-12);
        assert_eq!(b.per_row(2), vec![b.x, b.y, b.x, b.y]);
    }

    #[test]
    fn free_flying_pbvs_rows_are_the_interaction_matrix() {
        let cd_m_c = pose_from_vector(&[0.1, 0.0, -0.1, 0.0, 0.3, 0.1]);
        let group = pbvs_group(&cd_m_c, &free_flying());
        let l = pbvs::interaction(&cd_m_c);
        assert!((group.jacobian.clone() - DMatrix::from_column_slice(6, 6, l.as_slice())).abs().max() < 1e-15);
        assert_eq!(group.task_weight, 1.0);
    }
}
