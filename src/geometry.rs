//! Poses, twists and their ViSP encodings.
//!
//! A pose `a_m_b` is the pose of frame b in frame a (ViSP's `aMb`), an [`Isometry3`]. A twist is
//! (v, ω), translation first, as in ViSP. Rotations are exchanged as θu vectors.

use nalgebra::{Isometry3, Matrix3, Matrix6, Rotation3, Translation3, UnitQuaternion, Vector3, Vector6};
use std::path::Path;

/// A rigid transform between two frames (`a_m_b`: frame b expressed in frame a).
pub type Pose = Isometry3<f64>;

/// Builds a pose from ViSP's pose vector (tx, ty, tz, θux, θuy, θuz).
pub fn pose_from_vector(p: &[f64; 6]) -> Pose {
    let rotation = Rotation3::from_scaled_axis(Vector3::new(p[3], p[4], p[5]));
    Isometry3::from_parts(Translation3::new(p[0], p[1], p[2]), UnitQuaternion::from_rotation_matrix(&rotation))
}

/// ViSP's pose vector (tx, ty, tz, θux, θuy, θuz) of a pose, θ in [0, π].
pub fn pose_to_vector(pose: &Pose) -> [f64; 6] {
    let t = pose.translation.vector;
    let tu = pose.rotation.scaled_axis();
    [t.x, t.y, t.z, tu.x, tu.y, tu.z]
}

/// θu of a rotation (angle times unit axis), as `vpThetaUVector`. Through the unit quaternion,
/// whose angle is an atan2: the rotation matrix's own is the acos of its trace, NaN once rounding
/// puts the trace past 3, as at a measured pose on the goal.
pub fn theta_u(rotation: &Rotation3<f64>) -> Vector3<f64> {
    UnitQuaternion::from_rotation_matrix(rotation).scaled_axis()
}

/// Whether every component of the pose (translation and unit quaternion) is finite: what a
/// pose must be before ViSP is handed it.
pub fn is_finite_pose(pose: &Pose) -> bool {
    pose.translation.vector.iter().chain(pose.rotation.coords.iter()).all(|v| v.is_finite())
}

/// Row-major 4×4 homogeneous matrix, ViSP's layout.
pub fn to_row_major(pose: &Pose) -> [f64; 16] {
    let m = pose.to_homogeneous();
    let mut out = [0.0; 16];
    for i in 0..4 {
        for j in 0..4 {
            out[4 * i + j] = m[(i, j)];
        }
    }
    out
}

/// Pose from a row-major 4×4 homogeneous matrix. The rotation goes through a unit quaternion
/// (direct, non-iterative), which absorbs rounding in an almost orthonormal matrix.
pub fn from_row_major(m: &[f64; 16]) -> Pose {
    let r = Matrix3::new(m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]);
    let rotation = Rotation3::from_matrix_unchecked(r);
    Isometry3::from_parts(Translation3::new(m[3], m[7], m[11]), UnitQuaternion::from_rotation_matrix(&rotation))
}

/// Skew-symmetric matrix `[t]×` such that `[t]× u = t × u`.
pub fn skew(t: &Vector3<f64>) -> Matrix3<f64> {
    t.cross_matrix()
}

/// Velocity twist transform `aWb` (eq 3): maps a twist expressed in b to the same motion in a.
pub fn twist_transform(a_m_b: &Pose) -> Matrix6<f64> {
    let r = a_m_b.rotation.to_rotation_matrix().into_inner();
    let t = a_m_b.translation.vector;
    let mut w = Matrix6::zeros();
    w.fixed_view_mut::<3, 3>(0, 0).copy_from(&r);
    w.fixed_view_mut::<3, 3>(0, 3).copy_from(&(skew(&t) * r));
    w.fixed_view_mut::<3, 3>(3, 3).copy_from(&r);
    w
}

/// The displacement of a frame moving at the constant twist (v, ω), expressed in itself, during
/// `dt` (ViSP's `vpExponentialMap::direct`): the new frame's pose in the old one.
pub fn exponential_map(twist: &Vector6<f64>, dt: f64) -> Pose {
    let v = Vector3::new(twist[0], twist[1], twist[2]) * dt;
    let w = Vector3::new(twist[3], twist[4], twist[5]) * dt;
    let theta = w.norm();
    let wx = skew(&w);
    // V = I + (1 − cos θ)/θ² [w]× + (θ − sin θ)/θ³ [w]×², with its series near θ = 0.
    let (a, b) = if theta < 1e-6 {
        (0.5 - theta * theta / 24.0, 1.0 / 6.0 - theta * theta / 120.0)
    } else {
        ((1.0 - theta.cos()) / (theta * theta), (theta - theta.sin()) / (theta * theta * theta))
    };
    let translation = (Matrix3::identity() + a * wx + b * wx * wx) * v;
    Isometry3::from_parts(Translation3::from(translation), UnitQuaternion::from_scaled_axis(w))
}

/// Row-major 6×6 matrix as ViSP exchanges it.
pub fn matrix6_to_row_major(m: &Matrix6<f64>) -> [f64; 36] {
    let mut out = [0.0; 36];
    for i in 0..6 {
        for j in 0..6 {
            out[6 * i + j] = m[(i, j)];
        }
    }
    out
}

/// 6×6 matrix from ViSP's row-major layout.
pub fn matrix6_from_row_major(m: &[f64; 36]) -> Matrix6<f64> {
    Matrix6::from_row_slice(m)
}

/// A twist (v, ω) from a slice of 6.
pub fn twist(v: &[f64; 6]) -> Vector6<f64> {
    Vector6::from_row_slice(v)
}

/// Largest rotation angle |θu| a pose vector may carry: beyond a turn it is not an angle but a
/// typo (1e9 rad wraps to some rotation the user never meant).
pub const MAX_ROTATION_ANGLE: f64 = 2.0 * std::f64::consts::PI;

/// Largest translation component a pose vector may carry, metres.
pub const MAX_TRANSLATION_M: f64 = 1e3;

/// Checks a pose vector (tx, ty, tz, θux, θuy, θuz) read from a file: finite, translation
/// within [`MAX_TRANSLATION_M`], rotation angle |θu| at most [`MAX_ROTATION_ANGLE`].
pub fn check_pose_vector(p: &[f64; 6]) -> Result<(), String> {
    let names = ["tx", "ty", "tz", "θux", "θuy", "θuz"];
    if let Some(i) = p.iter().position(|v| !v.is_finite()) {
        return Err(format!("{} = {} is not finite", names[i], p[i]));
    }
    if let Some(i) = (0..3).find(|&i| p[i].abs() > MAX_TRANSLATION_M) {
        return Err(format!(
            "{} = {} m is outside the allowed range [-{MAX_TRANSLATION_M}, {MAX_TRANSLATION_M}]",
            names[i],
            crate::input::readable(p[i])
        ));
    }
    let angle = Vector3::new(p[3], p[4], p[5]).norm();
    if angle > MAX_ROTATION_ANGLE {
        return Err(format!(
            "rotation angle |θu| = {} rad is more than 2π: not a rotation angle",
            crate::input::readable(angle)
        ));
    }
    Ok(())
}

/// Errors reading a ViSP `.pos` pose file.
#[derive(Debug, thiserror::Error)]
pub enum PoseFileError {
    #[error("cannot read pose file {path}: {source}")]
    Read { path: String, source: std::io::Error },
    #[error("pose file {path}: {message}")]
    Format { path: String, message: String },
}

/// Reads a ViSP `.pos` file: six numbers tx ty tz θux θuy θuz, whitespace separated (ViSP
/// writes one per line). Text after `#` on a line is a comment.
pub fn read_pose_file(path: &Path) -> Result<Pose, PoseFileError> {
    let shown = path.display().to_string();
    let text = crate::input::read_text(path).map_err(|source| PoseFileError::Read { path: shown.clone(), source })?;
    parse_pose_text(&text).map_err(|message| PoseFileError::Format { path: shown, message })
}

/// Parses the content of a `.pos` file (see [`read_pose_file`]); the pose vector is checked
/// with [`check_pose_vector`].
pub fn parse_pose_text(text: &str) -> Result<Pose, String> {
    let mut values = Vec::with_capacity(6);
    for (number, line) in text.lines().enumerate() {
        let content = line.split('#').next().unwrap_or("");
        for token in content.split_whitespace() {
            let shown = crate::input::shorten(token);
            let value: f64 = token.parse().map_err(|_| format!("line {}: `{shown}` is not a number", number + 1))?;
            if !value.is_finite() {
                return Err(format!("line {}: `{shown}` is not finite", number + 1));
            }
            if values.len() == 6 {
                return Err(format!("more than 6 numbers (tx ty tz θux θuy θuz): line {} has more", number + 1));
            }
            values.push(value);
        }
    }
    if values.len() != 6 {
        return Err(format!("expected 6 numbers (tx ty tz θux θuy θuz), found {}", values.len()));
    }
    let mut p = [0.0; 6];
    p.copy_from_slice(&values);
    check_pose_vector(&p)?;
    Ok(pose_from_vector(&p))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn theta_u_is_finite_where_the_trace_rounds_past_three() {
        // A rotation of 1e-9 rad about z whose trace rounding puts above 3: acos of it is NaN.
        let d = 1.0 + 2.0 * f64::EPSILON;
        let m = Matrix3::new(d, -1e-9, 0.0, 1e-9, d, 0.0, 0.0, 0.0, d);
        let rotation = Rotation3::from_matrix_unchecked(m);
        assert!(rotation.scaled_axis().iter().any(|v| v.is_nan()), "the matrix's own angle");
        let tu = theta_u(&rotation);
        assert_relative_eq!(tu, Vector3::new(0.0, 0.0, 1e-9), epsilon = 1e-15);
        let pose = Isometry3::from_parts(Translation3::identity(), UnitQuaternion::from_rotation_matrix(&rotation));
        assert!(pose_to_vector(&pose).iter().all(|v| v.is_finite()));
    }

    #[test]
    fn pose_vector_round_trip() {
        let p = [0.1, -0.2, 0.5, 0.3, -1.1, 0.7];
        let q = pose_to_vector(&pose_from_vector(&p));
        for (a, b) in p.iter().zip(q.iter()) {
            assert_relative_eq!(a, b, epsilon = 1e-12);
        }
    }

    #[test]
    fn row_major_round_trip() {
        let pose = pose_from_vector(&[0.1, 0.2, 0.3, 0.4, 0.5, 0.6]);
        let back = from_row_major(&to_row_major(&pose));
        assert_relative_eq!(pose.to_homogeneous(), back.to_homogeneous(), epsilon = 1e-12);
    }

    #[test]
    fn twist_transform_moves_a_point_velocity() {
        // A pure rotation about b's origin seen from a: v_a = [t]× R ω.
        let a_m_b = pose_from_vector(&[0.3, -0.1, 0.2, 0.0, 0.0, 0.5]);
        let w = twist_transform(&a_m_b);
        let omega_b = Vector3::new(0.0, 0.0, 1.0);
        let v = w * Vector6::new(0.0, 0.0, 0.0, omega_b.x, omega_b.y, omega_b.z);
        let r = a_m_b.rotation * omega_b;
        let expected = a_m_b.translation.vector.cross(&r);
        assert_relative_eq!(Vector3::new(v[0], v[1], v[2]), expected, epsilon = 1e-12);
    }

    #[test]
    fn exponential_map_integrates_a_constant_twist() {
        let twist = Vector6::new(0.1, -0.2, 0.3, 0.4, -0.1, 0.2);
        let whole = exponential_map(&twist, 1.0);
        let mut steps = Pose::identity();
        for _ in 0..1000 {
            steps *= exponential_map(&twist, 1e-3);
        }
        assert_relative_eq!(whole.to_homogeneous(), steps.to_homogeneous(), epsilon = 1e-12);
        let pure = exponential_map(&Vector6::new(1.0, 2.0, 3.0, 0.0, 0.0, 0.0), 0.5);
        assert_relative_eq!(pure.translation.vector, Vector3::new(0.5, 1.0, 1.5), epsilon = 1e-15);
    }

    #[test]
    fn pose_text_errors_name_the_line() {
        assert!(parse_pose_text("1 2 3\n4 x 6").unwrap_err().contains("line 2"));
        assert!(parse_pose_text("1 2 3").unwrap_err().contains("found 3"));
        assert!(parse_pose_text("1 2 3 4 5 6 7").unwrap_err().contains("more than 6"));
        assert!(parse_pose_text("0 0 0.5 1e9 0 0").unwrap_err().contains("1e9 rad"));
        assert!(parse_pose_text("0.1\n0.2\n0.3\n0 # c\n0\n0\n").is_ok());
    }
}
