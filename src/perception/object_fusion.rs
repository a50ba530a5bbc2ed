//! The object's pose in the robot's odometry frame, fused over frames (this project's addition,
//! opt-in; not the paper's).
//!
//! The object does not move; the camera's pose in a fixed frame is known from the robot's
//! odometry. Each tracked `cMo` is then a measurement of one constant `fMo = fMc cMo`, with the
//! tracker's covariance. The information-weighted mean keeps what earlier views measured well
//! when later ones hardly constrain it: a planar face seen head-on fixes its tilt only to second
//! order, and the edge tracker settles degrees away there. A view's error is a bias, the same
//! frame after frame, so a frame is fused only once the camera has moved ([`KeyframeSpacing`]),
//! and it grows faster than the tracker's covariance says, so each view's covariance is scaled
//! by its own rotation deviation ([`bias_scale`]).

use crate::geometry::{pose_from_vector, pose_to_vector, Pose};
use nalgebra::{Matrix6, SymmetricEigen, Vector6};

/// Eigenvalues of a covariance below this share of its largest are taken as "not measured"
/// (no information), as ViSP's pseudo-inverse drops them the other way round.
const RELATIVE_TOLERANCE: f64 = 1e-12;

/// The rotation deviation at which [`bias_scale`] leaves a covariance as it is (0.1°). Only
/// the ratio of two views' weights matters to the mean: this sets units, not weights.
const REFERENCE_DEVIATION_RAD: f64 = 0.1 * std::f64::consts::PI / 180.0;

/// Step of the numerical Jacobian (metres, radians): the map is smooth, near the identity.
const JACOBIAN_STEP: f64 = 1e-6;

/// Why a measurement was not fused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FusionError {
    #[error("covariance of the tracked pose, or the fused pose, is not finite")]
    NotFinite,
    #[error("the tracked pose's parameters do not move the fused ones (singular Jacobian)")]
    Singular,
    #[error("covariance of the tracked pose is not positive semi-definite (eigenvalue {0:e})")]
    Indefinite(f64),
}

/// `fMo` as `reference · pose(x)`: `reference` is the first measurement, so every `x`
/// (translation, θu) stays near zero, where averaging them is averaging poses.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectFusion {
    reference: Option<Pose>,
    estimate: Vector6<f64>,
    information: Matrix6<f64>,
    fused: usize,
    spacing: KeyframeSpacing,
    /// The camera at the last fused frame.
    last_keyframe: Option<Pose>,
}

/// How far the camera moves between two fused frames. Frames from nearly one viewpoint repeat
/// one error (a bias of that view, not noise): fusing each would count it again and again, and
/// the last viewpoint, where the servo lingers, would outweigh all the others.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KeyframeSpacing {
    pub translation_m: f64,
    pub rotation_deg: f64,
}

impl Default for KeyframeSpacing {
    /// 1 cm or 1°: at the campaign's speed bound (0.2 m/s, 40°/s) every frame of the approach
    /// is fused, and near the goal one in many.
    fn default() -> Self {
        KeyframeSpacing { translation_m: 0.01, rotation_deg: 1.0 }
    }
}

impl KeyframeSpacing {
    /// Whether the camera at `f_m_c` is far enough from the last keyframe's `last`.
    fn apart(&self, last: &Pose, f_m_c: &Pose) -> bool {
        let motion = last.inverse() * f_m_c;
        motion.translation.vector.norm() >= self.translation_m
            || motion.rotation.angle().to_degrees() >= self.rotation_deg
    }
}

impl Default for ObjectFusion {
    fn default() -> Self {
        ObjectFusion {
            reference: None,
            estimate: Vector6::zeros(),
            information: Matrix6::zeros(),
            fused: 0,
            spacing: KeyframeSpacing::default(),
            last_keyframe: None,
        }
    }
}

impl ObjectFusion {
    /// Fuses a frame each time the camera has moved by [`KeyframeSpacing::default`].
    pub fn new() -> Self {
        Self::default()
    }

    /// Fuses a frame each time the camera has moved by `spacing` (zero: every frame).
    pub fn with_spacing(spacing: KeyframeSpacing) -> Self {
        ObjectFusion { spacing, ..Self::default() }
    }

    /// Frames fused so far.
    pub fn fused(&self) -> usize {
        self.fused
    }

    /// The fused `fMo`, once a frame has been fused.
    pub fn f_m_o(&self) -> Option<Pose> {
        self.reference.map(|reference| reference * pose_from_vector(&self.estimate.into()))
    }

    /// The fused object seen from the camera at `f_m_c`.
    pub fn c_m_o(&self, f_m_c: &Pose) -> Option<Pose> {
        self.f_m_o().map(|f_m_o| f_m_c.inverse() * f_m_o)
    }

    /// Fuses one tracked `c_m_o`, taken with the camera at `f_m_c`, whose covariance over ViSP's
    /// pose vector of `cMo` (translation, θu) is `covariance`. The weighted mean of the
    /// measurements with their information (inverse covariance), expressed around the first.
    /// `false` when the camera has not moved enough since the last fused frame (not fused).
    pub fn fuse(&mut self, f_m_c: &Pose, c_m_o: &Pose, covariance: &Matrix6<f64>) -> Result<bool, FusionError> {
        if let Some(last) = &self.last_keyframe {
            if !self.spacing.apart(last, f_m_c) {
                return Ok(false);
            }
        }
        // The covariance is checked as ViSP gave it; scaling by a positive factor divides its
        // information (a factor of 0, no rotation deviation, leaves nothing measured).
        let scale = bias_scale(covariance);
        let information_c = information(covariance)? * if scale > 0.0 { 1.0 / scale } else { 0.0 };
        let reference = self.reference.unwrap_or(f_m_c * c_m_o);
        let to_reference = |p: &Vector6<f64>| -> Vector6<f64> {
            let f_m_o = f_m_c * pose_from_vector(&(*p).into());
            Vector6::from(pose_to_vector(&(reference.inverse() * f_m_o)))
        };
        let p = Vector6::from(pose_to_vector(c_m_o));
        let measured = to_reference(&p);
        // J = ∂x/∂p, central differences: the measurement's information moved to x is Jᵀ⁻¹ Λ J⁻¹.
        let mut jacobian = Matrix6::zeros();
        for k in 0..6 {
            let mut step = Vector6::zeros();
            step[k] = JACOBIAN_STEP;
            let column = (to_reference(&(p + step)) - to_reference(&(p - step))) / (2.0 * JACOBIAN_STEP);
            jacobian.set_column(k, &column);
        }
        let information_x = match jacobian.try_inverse() {
            Some(inverse) => inverse.transpose() * information_c * inverse,
            None => return Err(FusionError::Singular),
        };
        let total = self.information + information_x;
        let weighted = self.information * self.estimate + information_x * measured;
        let estimate = pseudo_inverse(&total) * weighted;
        if !estimate.iter().all(|v| v.is_finite()) {
            return Err(FusionError::NotFinite);
        }
        self.reference = Some(reference);
        self.last_keyframe = Some(*f_m_c);
        self.estimate = estimate;
        self.information = total;
        self.fused += 1;
        Ok(true)
    }
}

/// The largest standard deviation of a pose covariance's rotation (θu) block, radians.
pub fn rotation_deviation(covariance: &Matrix6<f64>) -> f64 {
    let block = covariance.fixed_view::<3, 3>(3, 3);
    SymmetricEigen::new((block + block.transpose()) * 0.5).eigenvalues.max().max(0.0).sqrt()
}

/// The factor each view's covariance is scaled by before fusing: its rotation deviation σθ
/// (over 0.1°, which sets only units). The view's error, a bias, grows as σθ to a power of
/// about 1.5, where a covariance predicts 1. On still images of the 100 campaign poses
/// (`examples/goal_view_accuracy`, edge tracker), the 58 views with ViSP's σθ below 0.1° erred
/// by at most 0.20°, and 16 of the 18 with σθ above 0.2° by more than 0.5° (up to 11°); the
/// log-log slope of the error over σθ is 1.41. Scaled so, the variance goes as σθ³, the
/// deviation as σθ^1.5: the ill-conditioned views (a face seen head-on) weigh as little as
/// their errors are large.
pub fn bias_scale(covariance: &Matrix6<f64>) -> f64 {
    rotation_deviation(covariance) / REFERENCE_DEVIATION_RAD
}

/// The information of a covariance: its pseudo-inverse, nothing along what was not measured.
fn information(covariance: &Matrix6<f64>) -> Result<Matrix6<f64>, FusionError> {
    if !covariance.iter().all(|v| v.is_finite()) {
        return Err(FusionError::NotFinite);
    }
    let symmetric = (covariance + covariance.transpose()) * 0.5;
    let eigen = SymmetricEigen::new(symmetric);
    let largest = eigen.eigenvalues.max();
    let smallest = eigen.eigenvalues.min();
    if smallest < -largest.abs() * 1e-9 {
        return Err(FusionError::Indefinite(smallest));
    }
    Ok(inverse_of_positive(&eigen))
}

fn pseudo_inverse(m: &Matrix6<f64>) -> Matrix6<f64> {
    inverse_of_positive(&SymmetricEigen::new((m + m.transpose()) * 0.5))
}

fn inverse_of_positive(eigen: &SymmetricEigen<f64, nalgebra::U6>) -> Matrix6<f64> {
    let largest = eigen.eigenvalues.max();
    let mut inverse = Matrix6::zeros();
    for (k, value) in eigen.eigenvalues.iter().enumerate() {
        if *value > largest * RELATIVE_TOLERANCE && *value > 0.0 {
            let v = eigen.eigenvectors.column(k);
            inverse += v * v.transpose() / *value;
        }
    }
    inverse
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion, Vector3};

    fn pose(t: [f64; 3], tu: [f64; 3]) -> Pose {
        Pose::from_parts(
            Translation3::new(t[0], t[1], t[2]),
            UnitQuaternion::from_scaled_axis(Vector3::new(tu[0], tu[1], tu[2])),
        )
    }

    #[test]
    fn equal_covariances_give_the_mean_and_the_camera_motion_cancels() {
        let f_m_o = pose([0.1, -0.2, 0.8], [0.3, 0.1, -0.2]);
        let cameras = [pose([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]), pose([0.2, 0.1, -0.1], [0.1, -0.4, 0.2])];
        let offsets = [pose([0.002, 0.0, 0.0], [0.0, 0.0, 0.01]), pose([-0.002, 0.0, 0.0], [0.0, 0.0, -0.01])];
        let mut fusion = ObjectFusion::new();
        for (f_m_c, offset) in cameras.iter().zip(&offsets) {
            let c_m_o = f_m_c.inverse() * f_m_o * offset;
            fusion.fuse(f_m_c, &c_m_o, &(Matrix6::identity() * 1e-6)).expect("fused");
        }
        let fused = fusion.f_m_o().expect("an estimate");
        // Within a tenth of the ±2 mm, ±0.01 rad offsets (the mean of θu is second-order off).
        let error = f_m_o.inverse() * fused;
        assert!(error.translation.vector.norm() < 2e-4, "{error:?}");
        assert!(error.rotation.angle() < 1e-3, "{error:?}");
        assert_eq!(fusion.fused(), 2);
    }

    #[test]
    fn a_direction_a_frame_hardly_measures_keeps_the_earlier_value() {
        let f_m_o = pose([0.0, 0.0, 1.0], [0.0, 0.0, 0.0]);
        let f_m_c = Pose::identity();
        let every_frame = KeyframeSpacing { translation_m: 0.0, rotation_deg: 0.0 };
        let mut fusion = ObjectFusion::with_spacing(every_frame);
        assert!(fusion.fuse(&f_m_c, &f_m_o, &(Matrix6::identity() * 1e-6)).expect("fused"));
        // A frame 10° off about x, with a variance about x a million times larger.
        let tilted = f_m_o * pose([0.0, 0.0, 0.0], [10f64.to_radians(), 0.0, 0.0]);
        let mut loose = Matrix6::identity() * 1e-6;
        loose[(3, 3)] = 1.0;
        for _ in 0..100 {
            fusion.fuse(&f_m_c, &tilted, &loose).expect("fused");
        }
        let error = f_m_o.inverse() * fusion.f_m_o().expect("an estimate");
        assert!(error.rotation.angle().to_degrees() < 0.01, "{}", error.rotation.angle().to_degrees());
        // With equal covariances the 100 tilted frames would pull it to 9.9°.
        let mut equal = ObjectFusion::with_spacing(every_frame);
        equal.fuse(&f_m_c, &f_m_o, &(Matrix6::identity() * 1e-6)).expect("fused");
        for _ in 0..100 {
            equal.fuse(&f_m_c, &tilted, &(Matrix6::identity() * 1e-6)).expect("fused");
        }
        let error = f_m_o.inverse() * equal.f_m_o().expect("an estimate");
        assert!((error.rotation.angle().to_degrees() - 9.9).abs() < 0.01);
    }

    #[test]
    fn a_view_with_twice_the_rotation_deviation_weighs_an_eighth() {
        let f_m_o = pose([0.0, 0.0, 1.0], [0.0, 0.0, 0.0]);
        let every_frame = KeyframeSpacing { translation_m: 0.0, rotation_deg: 0.0 };
        let mut fusion = ObjectFusion::with_spacing(every_frame);
        fusion.fuse(&Pose::identity(), &f_m_o, &(Matrix6::identity() * 1e-6)).expect("fused");
        // Twice the deviation: a quarter of the information from the covariance, half again
        // from the bias scaling; the mean lies at 1/9 of the way to the second view.
        let shifted = pose([0.01, 0.0, 1.0], [0.0, 0.0, 0.0]);
        fusion.fuse(&Pose::identity(), &shifted, &(Matrix6::identity() * 4e-6)).expect("fused");
        let fused = fusion.f_m_o().expect("an estimate");
        assert!((fused.translation.vector.x - 0.01 / 9.0).abs() < 1e-9, "{}", fused.translation.vector.x);
        assert!((rotation_deviation(&(Matrix6::identity() * 4e-6)) - 2e-3).abs() < 1e-12);
    }

    #[test]
    fn a_frame_is_fused_once_the_camera_has_moved_1_cm_or_1_degree() {
        let f_m_o = pose([0.0, 0.0, 1.0], [0.0, 0.0, 0.0]);
        let covariance = Matrix6::identity() * 1e-6;
        let mut fusion = ObjectFusion::new();
        let fuse_at = |fusion: &mut ObjectFusion, f_m_c: Pose| {
            fusion.fuse(&f_m_c, &(f_m_c.inverse() * f_m_o), &covariance).expect("a covariance")
        };
        assert!(fuse_at(&mut fusion, Pose::identity()));
        assert!(!fuse_at(&mut fusion, pose([0.009, 0.0, 0.0], [0.0, 0.0, 0.0])));
        assert!(!fuse_at(&mut fusion, pose([0.0, 0.0, 0.0], [0.0, 0.9f64.to_radians(), 0.0])));
        assert!(fuse_at(&mut fusion, pose([0.0, 0.0, 0.0101], [0.0, 0.0, 0.0])));
        // Measured from the last fused camera, not the first.
        assert!(!fuse_at(&mut fusion, pose([0.0, 0.0, 0.0151], [0.0, 0.0, 0.0])));
        assert!(fuse_at(&mut fusion, pose([0.0, 0.0, 0.0101], [1.01f64.to_radians(), 0.0, 0.0])));
        assert_eq!(fusion.fused(), 3);
    }

    #[test]
    fn a_covariance_that_is_not_one_is_refused() {
        let mut fusion = ObjectFusion::new();
        let mut bad = Matrix6::identity();
        bad[(0, 0)] = f64::NAN;
        assert_eq!(fusion.fuse(&Pose::identity(), &Pose::identity(), &bad), Err(FusionError::NotFinite));
        let mut indefinite = Matrix6::identity();
        indefinite[(2, 2)] = -1.0;
        assert!(matches!(
            fusion.fuse(&Pose::identity(), &Pose::identity(), &indefinite),
            Err(FusionError::Indefinite(_))
        ));
        // Checked as given, before the bias scaling (a zero rotation block scales it to zero).
        let mut no_rotation = Matrix6::zeros();
        no_rotation[(0, 0)] = -1.0;
        assert!(matches!(
            fusion.fuse(&Pose::identity(), &Pose::identity(), &no_rotation),
            Err(FusionError::Indefinite(_))
        ));
        assert_eq!(fusion.f_m_o(), None);
    }
}
