//! The Franka Emika Panda, a 7-joint arm, from its published kinematics and limits, on nalgebra
//! alone: forward kinematics, the effector Jacobian, numerical inverse kinematics, and joint
//! velocities integrated at a fixed period with per-joint saturation, stopped at the physical
//! limits (as the simulated Afma6 of §V).
//!
//! Source of every number: Franka Emika, "Robot and interface specifications"
//! (<https://frankaemika.github.io/docs/control_parameters.html>): the modified (Craig)
//! Denavit–Hartenberg parameters, the flange (d = 0.107 m) and, in "Limits for Panda", the joint
//! position limits q_min, q_max and the joint velocity limits q̇_max.

use super::{check_command, JointLimits, RobotError, VelocityRobot};
use crate::geometry::{is_finite_pose, theta_u, twist_transform, Pose};
use nalgebra::{DMatrix, DVector, Isometry3, Matrix6, SMatrix, Translation3, UnitQuaternion, Vector3, Vector6};
use std::f64::consts::FRAC_PI_2;

/// Number of joints.
const PANDA_JOINTS: usize = 7;

/// One row of the modified (Craig) DH table: ⁱ⁻¹Tᵢ = Rot_x(α) Trans_x(a) Rot_z(θᵢ) Trans_z(d).
#[derive(Debug, Clone, Copy, PartialEq)]
struct ModifiedDh {
    a: f64,
    d: f64,
    alpha: f64,
}

/// Joints 1 to 7 (Franka's table, metres and radians).
const DH: [ModifiedDh; PANDA_JOINTS] = [
    ModifiedDh { a: 0.0, d: 0.333, alpha: 0.0 },
    ModifiedDh { a: 0.0, d: 0.0, alpha: -FRAC_PI_2 },
    ModifiedDh { a: 0.0, d: 0.316, alpha: FRAC_PI_2 },
    ModifiedDh { a: 0.0825, d: 0.0, alpha: FRAC_PI_2 },
    ModifiedDh { a: -0.0825, d: 0.384, alpha: -FRAC_PI_2 },
    ModifiedDh { a: 0.0, d: 0.0, alpha: FRAC_PI_2 },
    ModifiedDh { a: 0.088, d: 0.0, alpha: FRAC_PI_2 },
];

/// The flange (the effector frame e) after joint 7: a = 0, d = 0.107 m, α = 0.
const FLANGE_D: f64 = 0.107;

/// "Limits for Panda": q_min and q_max, radians.
const Q_MIN: [f64; PANDA_JOINTS] = [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973];
const Q_MAX: [f64; PANDA_JOINTS] = [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973];

/// "Limits for Panda": q̇_max, rad/s.
const Q_DOT_MAX: [f64; PANDA_JOINTS] = [2.1750, 2.1750, 2.1750, 2.1750, 2.6100, 2.6100, 2.6100];

/// Inverse kinematics: stop once the pose error is below these (m, rad).
const IK_TOLERANCE: f64 = 1e-9;
/// Inverse kinematics: damping μ of the least squares (J Jᵀ + μ² I), iterations, largest step
/// of a joint per iteration (rad).
const IK_DAMPING: f64 = 1e-3;
const IK_ITERATIONS: usize = 200;
const IK_MAX_STEP: f64 = 0.5;

/// How the simulated Panda is built.
#[derive(Debug, Clone, PartialEq)]
pub struct PandaSettings {
    /// Integration period, s (a camera's frame rate: 1/30 s by default).
    pub period: f64,
    /// The camera on the flange, eMc. Default [`Panda::default_camera`].
    pub e_m_c: Pose,
    /// The joints' interval the controller is told to keep ([`VelocityRobot::joint_limits`]),
    /// inside the physical one; `None`: the physical limits. Narrower limits make an experiment
    /// possible where the real ones are far, as the paper's §V-C did on its gantry.
    pub experiment_limits: Option<JointLimits>,
}

impl Default for PandaSettings {
    fn default() -> Self {
        PandaSettings { period: 1.0 / 30.0, e_m_c: Panda::default_camera(), experiment_limits: None }
    }
}

/// The simulated Panda: joint positions integrated deterministically (no wall clock).
#[derive(Debug, Clone, PartialEq)]
pub struct Panda {
    q: [f64; PANDA_JOINTS],
    period: f64,
    e_m_c: Pose,
    limits: JointLimits,
}

impl Panda {
    /// The "ready" pose libfranka's examples start from: the flange above the table, facing down.
    pub const READY: [f64; PANDA_JOINTS] = [
        0.0,
        -std::f64::consts::FRAC_PI_4,
        0.0,
        -3.0 * std::f64::consts::FRAC_PI_4,
        0.0,
        FRAC_PI_2,
        std::f64::consts::FRAC_PI_4,
    ];

    /// A Panda at joints `q`. Fails, naming the value at fault, when `q` is not 7 finite values
    /// inside the physical limits, the period is not positive, eMc is not finite, or the
    /// experiment limits are not 7 intervals inside the physical ones.
    pub fn new(q: &[f64], settings: PandaSettings) -> Result<Self, RobotError> {
        let invalid = |message: String| Err(RobotError::Invalid(message));
        if !(settings.period.is_finite() && settings.period > 0.0) {
            return invalid(format!("Panda: period {} s is not positive", settings.period));
        }
        if !is_finite_pose(&settings.e_m_c) {
            return invalid("Panda: the camera mounting eMc is not finite".to_owned());
        }
        let physical = Self::physical_limits();
        let limits = match settings.experiment_limits {
            None => physical.clone(),
            Some(limits) => {
                if limits.len() != PANDA_JOINTS {
                    return invalid(format!("Panda: experiment limits for {} joints, not 7", limits.len()));
                }
                // physical lower ≤ lower < upper ≤ physical upper (NaN fails it).
                if let Some(i) = (0..PANDA_JOINTS).find(|&i| {
                    !(limits.lower[i] >= physical.lower[i]
                        && limits.lower[i] < limits.upper[i]
                        && limits.upper[i] <= physical.upper[i])
                }) {
                    return invalid(format!(
                        "Panda: experiment limits of joint {} [{}, {}] are not an interval inside the physical ones [{}, {}]",
                        i + 1,
                        limits.lower[i],
                        limits.upper[i],
                        physical.lower[i],
                        physical.upper[i]
                    ));
                }
                limits
            }
        };
        let q = Self::checked_joints(q)?;
        Ok(Panda { q, period: settings.period, e_m_c: settings.e_m_c, limits })
    }

    /// The camera 5 cm ahead of the flange, its optical axis along the flange's z axis (its x
    /// and y along the flange's).
    pub fn default_camera() -> Pose {
        Pose::translation(0.0, 0.0, 0.05)
    }

    /// Franka's joint position limits ("Limits for Panda").
    pub fn physical_limits() -> JointLimits {
        JointLimits { lower: DVector::from_column_slice(&Q_MIN), upper: DVector::from_column_slice(&Q_MAX) }
    }

    /// Franka's joint velocity limits q̇_max, rad/s ("Limits for Panda").
    pub fn max_joint_velocity() -> [f64; PANDA_JOINTS] {
        Q_DOT_MAX
    }

    /// 7 finite joints inside the physical limits, or the error naming the joint.
    fn checked_joints(q: &[f64]) -> Result<[f64; PANDA_JOINTS], RobotError> {
        let q: [f64; PANDA_JOINTS] = q
            .try_into()
            .map_err(|_| RobotError::Invalid(format!("Panda: {} joint positions for 7 joints", q.len())))?;
        match (0..PANDA_JOINTS).find(|&i| !(q[i] >= Q_MIN[i] && q[i] <= Q_MAX[i])) {
            Some(i) => Err(RobotError::Invalid(format!(
                "Panda: joint {} at {} rad is outside its physical limits [{}, {}]",
                i + 1,
                q[i],
                Q_MIN[i],
                Q_MAX[i]
            ))),
            None => Ok(q),
        }
    }

    /// Scales `q_dot` so that no joint exceeds q̇_max, keeping the direction of motion (as ViSP's
    /// `vpRobot::saturateVelocities`).
    pub fn saturate(q_dot: &DVector<f64>) -> DVector<f64> {
        let excess = q_dot.iter().zip(&Q_DOT_MAX).map(|(v, max)| v.abs() / max).fold(0.0, f64::max);
        if excess > 1.0 {
            q_dot / excess
        } else {
            q_dot.clone()
        }
    }
}

/// ⁱ⁻¹Tᵢ of one row of the table at joint angle θ.
fn link(dh: &ModifiedDh, theta: f64) -> Pose {
    let twist = Isometry3::from_parts(
        Translation3::new(dh.a, 0.0, 0.0),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), dh.alpha),
    );
    twist * Isometry3::rotation(Vector3::z() * theta) * Pose::translation(0.0, 0.0, dh.d)
}

/// The frames of joints 1 to 7 (each on its joint's axis, z along it) and the flange, in the base
/// frame.
fn frames(q: &[f64; PANDA_JOINTS]) -> ([Pose; PANDA_JOINTS], Pose) {
    let mut joints = [Pose::identity(); PANDA_JOINTS];
    let mut f_m_i = Pose::identity();
    for (i, dh) in DH.iter().enumerate() {
        f_m_i *= link(dh, q[i]);
        joints[i] = f_m_i;
    }
    (joints, f_m_i * Pose::translation(0.0, 0.0, FLANGE_D))
}

/// The flange pose fMe(q).
fn forward_kinematics(q: &[f64; PANDA_JOINTS]) -> Pose {
    frames(q).1
}

/// ᵉJₑ(q), 6 × 7: joint velocities to the flange's twist (v, ω) in its own frame, v the velocity
/// of its origin (ViSP's `get_eJe`). Each revolute joint i, of axis zᵢ through pᵢ, gives the
/// base-frame column (zᵢ × (pₑ − pᵢ), zᵢ), turned into the flange frame by ᶠRₑᵀ.
fn effector_jacobian(q: &[f64; PANDA_JOINTS]) -> SMatrix<f64, 6, PANDA_JOINTS> {
    let (joints, f_m_e) = frames(q);
    let r_e_t = f_m_e.rotation.inverse();
    let p_e = f_m_e.translation.vector;
    let mut e_j_e = SMatrix::<f64, 6, PANDA_JOINTS>::zeros();
    for (i, f_m_i) in joints.iter().enumerate() {
        let z = f_m_i.rotation * Vector3::z();
        let v = z.cross(&(p_e - f_m_i.translation.vector));
        e_j_e.fixed_view_mut::<3, 1>(0, i).copy_from(&(r_e_t * v));
        e_j_e.fixed_view_mut::<3, 1>(3, i).copy_from(&(r_e_t * z));
    }
    e_j_e
}

/// The pose error from fMe to the target fMt in the effector frame, (ᶠRₑᵀ (tₜ − tₑ), θu(ᵉRₜ)):
/// to first order the twist ᵉJₑ δq must produce.
fn pose_error(f_m_e: &Pose, f_m_t: &Pose) -> Vector6<f64> {
    let r_e_t = f_m_e.rotation.inverse();
    let translation = r_e_t * (f_m_t.translation.vector - f_m_e.translation.vector);
    let rotation = theta_u(&(r_e_t * f_m_t.rotation).to_rotation_matrix());
    Vector6::new(translation.x, translation.y, translation.z, rotation.x, rotation.y, rotation.z)
}

/// Joints that put the flange at `f_m_t`, from `start` (the method: [`Panda`]'s `joints_at`).
fn inverse_kinematics(f_m_t: &Pose, start: &[f64; PANDA_JOINTS]) -> Option<[f64; PANDA_JOINTS]> {
    let mut q = *start;
    for _ in 0..IK_ITERATIONS {
        let error = pose_error(&forward_kinematics(&q), f_m_t);
        if error.fixed_rows::<3>(0).norm() < IK_TOLERANCE && error.fixed_rows::<3>(3).norm() < IK_TOLERANCE {
            return Some(q);
        }
        let j = effector_jacobian(&q);
        let damped = j * j.transpose() + Matrix6::identity() * IK_DAMPING * IK_DAMPING;
        let mut step = j.transpose() * damped.cholesky()?.solve(&error);
        let largest = step.amax();
        if largest > IK_MAX_STEP {
            step *= IK_MAX_STEP / largest;
        }
        for i in 0..PANDA_JOINTS {
            q[i] = (q[i] + step[i]).clamp(Q_MIN[i], Q_MAX[i]);
        }
    }
    None
}

impl VelocityRobot for Panda {
    fn joint_count(&self) -> usize {
        PANDA_JOINTS
    }

    fn period(&self) -> f64 {
        self.period
    }

    fn joint_positions(&self) -> Option<DVector<f64>> {
        Some(DVector::from_column_slice(&self.q))
    }

    fn joint_limits(&self) -> Option<JointLimits> {
        Some(self.limits.clone())
    }

    fn effector_pose(&self) -> Result<Pose, RobotError> {
        Ok(forward_kinematics(&self.q))
    }

    fn camera_pose(&self) -> Result<Pose, RobotError> {
        Ok(forward_kinematics(&self.q) * self.e_m_c)
    }

    fn camera_from_effector(&self) -> Matrix6<f64> {
        twist_transform(&self.e_m_c.inverse())
    }

    fn effector_jacobian(&self) -> Result<DMatrix<f64>, RobotError> {
        Ok(DMatrix::from_column_slice(6, PANDA_JOINTS, effector_jacobian(&self.q).as_slice()))
    }

    /// Joints putting the flange at fMc · eMc⁻¹, by numerical inverse kinematics from the current
    /// joints: damped least squares on the pose error, δq = ᵉJₑᵀ (ᵉJₑ ᵉJₑᵀ + μ² I)⁻¹ e with
    /// μ = 10⁻³, each step at most 0.5 rad per joint, the joints kept inside the physical limits;
    /// the redundant seventh degree of freedom stays near the current joints (least squares take
    /// the smallest step). `Ok(None)` unless the error falls under 10⁻⁹ m and 10⁻⁹ rad within
    /// 200 iterations (out of reach, or held at a limit).
    fn joints_at(&self, f_m_c: &Pose) -> Result<Option<DVector<f64>>, RobotError> {
        if !is_finite_pose(f_m_c) {
            return Err(RobotError::Invalid(
                "Panda: the camera pose asked of the inverse kinematics is not finite".to_owned(),
            ));
        }
        let f_m_e = f_m_c * self.e_m_c.inverse();
        Ok(inverse_kinematics(&f_m_e, &self.q).map(|q| DVector::from_column_slice(&q)))
    }

    /// Saturation ([`Panda::saturate`]), explicit Euler integration over the period, each joint
    /// stopped at its physical limit (its applied velocity then the one that took it there, 0 for
    /// a joint already on it).
    fn apply_joint_velocity(&mut self, q_dot: &DVector<f64>) -> Result<DVector<f64>, RobotError> {
        check_command(q_dot, PANDA_JOINTS)?;
        let mut applied = Self::saturate(q_dot);
        for i in 0..PANDA_JOINTS {
            let next = self.q[i] + self.period * applied[i];
            let clamped = next.clamp(Q_MIN[i], Q_MAX[i]);
            if clamped != next {
                applied[i] = (clamped - self.q[i]) / self.period;
            }
            self.q[i] = clamped;
        }
        Ok(applied)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::pose_from_vector;

    fn configurations() -> [[f64; PANDA_JOINTS]; 4] {
        [
            Panda::READY,
            [0.3, 0.2, -0.4, -1.5, 0.6, 1.2, -0.8],
            [-1.2, -0.9, 1.0, -2.4, -1.5, 2.5, 2.0],
            [2.0, 1.1, -2.2, -0.6, 2.3, 0.4, -2.5],
        ]
    }

    /// Each column of ᵉJₑ is the twist of the flange, in its own frame, when that joint alone
    /// moves: central differences of fMe, log(fMe(q)⁻¹ fMe(q + h eᵢ)) / h.
    #[test]
    fn the_jacobian_is_the_derivative_of_the_forward_kinematics() {
        let h = 1e-6;
        for q in configurations() {
            let j = effector_jacobian(&q);
            let f_m_e = forward_kinematics(&q);
            for i in 0..PANDA_JOINTS {
                let (mut plus, mut minus) = (q, q);
                plus[i] += h;
                minus[i] -= h;
                let twist = |moved: &[f64; PANDA_JOINTS]| pose_error(&f_m_e, &forward_kinematics(moved));
                let numeric = (twist(&plus) - twist(&minus)) / (2.0 * h);
                let error = (numeric - j.column(i)).amax();
                assert!(error < 1e-6, "q = {q:?}, joint {}: |ΔJ| = {error:e}", i + 1);
            }
        }
    }

    /// At q = 0 the arm stands upright, the flange at x = a₄ + a₅ + a₇ = 0.088 m, z = 0.333 +
    /// 0.316 + 0.384 − 0.107 = 0.926 m, facing down. At "ready" the flange is at (0.306891, 0,
    /// 0.590282) m (as published for the Panda's home pose), facing down, its x axis along the
    /// base's (1, −1, 0) (Franka's hand, turned −π/4 about the flange's z, then has the base's
    /// x axis and the opposite y and z: O_T_EE's rotation at "ready").
    #[test]
    fn published_poses() {
        let zero = forward_kinematics(&[0.0; PANDA_JOINTS]);
        assert!((zero.translation.vector - Vector3::new(0.088, 0.0, 0.926)).norm() < 1e-12, "{zero}");
        assert!((zero.rotation * Vector3::z() + Vector3::z()).norm() < 1e-12, "facing down");
        let ready = forward_kinematics(&Panda::READY);
        let t = ready.translation.vector;
        assert!((t - Vector3::new(0.306891, 0.0, 0.590282)).norm() < 1e-6, "{t}");
        let hand = ready.rotation * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -std::f64::consts::FRAC_PI_4);
        let expected = nalgebra::Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0);
        assert!((hand.to_rotation_matrix().matrix() - expected).amax() < 1e-12, "{hand}");
    }

    #[test]
    fn the_inverse_kinematics_finds_the_pose_back() {
        let panda = Panda::new(&Panda::READY, PandaSettings::default()).expect("panda");
        let goal = [0.4, -0.5, 0.3, -2.0, 0.2, 1.9, 1.1];
        let f_m_c = forward_kinematics(&goal) * Panda::default_camera();
        let q = panda.joints_at(&f_m_c).expect("finite").expect("in reach");
        let reached = forward_kinematics(&q.fixed_rows::<7>(0).into()) * Panda::default_camera();
        let error = reached.inverse() * f_m_c;
        assert!(error.translation.vector.norm() < 1e-9 && error.rotation.angle() < 1e-9, "{error}");
        assert!(Panda::physical_limits().contains(&q));
        let far = pose_from_vector(&[2.0, 0.0, 0.5, 0.0, 3.0, 0.0]);
        assert_eq!(panda.joints_at(&far).expect("finite"), None, "2 m away: out of reach");
    }

    #[test]
    fn saturation_keeps_the_direction_and_the_limits_stop_the_joints() {
        let mut panda = Panda::new(&Panda::READY, PandaSettings::default()).expect("panda");
        // Joint 5 at 5.22 rad/s is twice its 2.61: everything halved.
        let command = DVector::from_column_slice(&[1.0, 0.0, 0.0, 0.0, 5.22, 0.0, -0.5]);
        let applied = panda.apply_joint_velocity(&command).expect("apply");
        assert!((&applied - &command * 0.5).amax() < 1e-12, "{applied}");
        let q = panda.joint_positions().expect("joints");
        assert!((q[4] - 2.61 / 30.0).abs() < 1e-12 && (q[0] - 0.5 / 30.0).abs() < 1e-12);
        // Joint 4 at −0.4 rad, 2 rad/s over 0.1 s: −0.2, inside; the next step would pass the
        // upper limit −0.0698, so it stops there and reports the speed that took it there; then
        // nothing moves it further.
        let start = [0.0, 0.0, 0.0, -0.4, 0.0, 1.0, 0.0];
        let mut panda = Panda::new(&start, PandaSettings { period: 0.1, ..PandaSettings::default() }).expect("panda");
        let up = DVector::from_column_slice(&[0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0]);
        assert_eq!(panda.apply_joint_velocity(&up).expect("apply"), up);
        let applied = panda.apply_joint_velocity(&up).expect("apply");
        assert!((applied[3] - (-0.0698 + 0.2) / 0.1).abs() < 1e-9, "{applied}");
        assert_eq!(panda.joint_positions().expect("joints")[3], -0.0698);
        let applied = panda.apply_joint_velocity(&up).expect("apply");
        assert_eq!(applied[3], 0.0, "already on the limit: nothing applied");
        assert_eq!(panda.joint_positions().expect("joints")[3], -0.0698);
    }

    #[test]
    fn bad_commands_and_settings_are_refused() {
        let mut panda = Panda::new(&Panda::READY, PandaSettings::default()).expect("panda");
        let nan = DVector::from_column_slice(&[0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0]);
        assert!(panda.apply_joint_velocity(&nan).unwrap_err().to_string().contains("joint velocity 3 is NaN"));
        let six = DVector::zeros(6);
        assert!(panda.apply_joint_velocity(&six).unwrap_err().to_string().contains("6 values for 7 joints"));
        assert_eq!(panda.joint_positions().expect("joints").as_slice(), &Panda::READY, "refused: not moved");

        let wide = JointLimits::new(&[-2.0, -1.0, -2.0, -3.1, -2.0, 0.0, -2.0], &[2.0, 1.0, 2.0, -0.1, 2.0, 3.0, 2.0])
            .expect("limits");
        let settings = PandaSettings { experiment_limits: Some(wide), ..PandaSettings::default() };
        let message = Panda::new(&Panda::READY, settings).unwrap_err().to_string();
        assert!(
            message.contains("joint 4 [-3.1, -0.1] are not an interval inside the physical ones [-3.0718, -0.0698]"),
            "{message}"
        );
        let mut inverted = Panda::physical_limits();
        inverted.lower[2] = 1.0;
        inverted.upper[2] = f64::NAN;
        let settings = PandaSettings { experiment_limits: Some(inverted), ..PandaSettings::default() };
        let message = Panda::new(&Panda::READY, settings).unwrap_err().to_string();
        assert!(message.contains("joint 3 [1, NaN] are not an interval"), "{message}");
        let message =
            Panda::new(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], PandaSettings::default()).unwrap_err().to_string();
        assert!(message.contains("joint 4 at 0 rad is outside"), "{message}");
        let message = Panda::new(&[0.0; 6], PandaSettings::default()).unwrap_err().to_string();
        assert!(message.contains("6 joint positions for 7 joints"), "{message}");
        let zero_period = PandaSettings { period: 0.0, ..PandaSettings::default() };
        assert!(Panda::new(&Panda::READY, zero_period).unwrap_err().to_string().contains("period 0 s"));
        assert!(panda.joints_at(&Pose::translation(f64::NAN, 0.0, 0.0)).is_err());

        let narrow = JointLimits::new(&[-1.0, -1.0, -1.0, -2.8, -1.0, 0.5, 0.0], &[1.0, 1.0, 1.0, -0.5, 1.0, 2.5, 1.5])
            .expect("limits");
        let settings = PandaSettings { experiment_limits: Some(narrow.clone()), ..PandaSettings::default() };
        let panda = Panda::new(&Panda::READY, settings).expect("narrower limits");
        assert_eq!(panda.joint_limits(), Some(narrow), "the controller is told the experiment limits");
    }

    /// ᶜJ = ᶜVₑ ᵉJₑ: the camera's twist from the flange's, checked against the camera pose's own
    /// finite differences.
    #[test]
    fn the_camera_jacobian_moves_the_camera() {
        let mounting = pose_from_vector(&[0.02, -0.01, 0.06, 0.1, 0.2, -0.3]);
        let mut panda = Panda::new(
            &configurations()[1],
            PandaSettings { e_m_c: mounting, period: 1e-6, ..PandaSettings::default() },
        )
        .expect("panda");
        let c_j_c = panda.camera_jacobian().expect("jacobian");
        let before = panda.camera_pose().expect("pose");
        let q_dot = DVector::from_column_slice(&[0.3, -0.2, 0.1, 0.4, -0.5, 0.2, 0.6]);
        panda.apply_joint_velocity(&q_dot).expect("apply");
        let moved = pose_error(&before, &panda.camera_pose().expect("pose")) / 1e-6;
        let predicted = &c_j_c * &q_dot;
        assert!((DVector::from_column_slice(moved.as_slice()) - predicted).amax() < 1e-5);
        // A camera twist (vpRobot::CAMERA_FRAME) is sent as the least-norm q̇ that produces it.
        let twist = DVector::from_column_slice(&[0.05, -0.02, 0.01, 0.1, 0.0, -0.2]);
        let c_j_c = panda.camera_jacobian().expect("jacobian");
        let applied = panda.set_velocity(crate::robot::VelocityFrame::Camera, &twist).expect("set_velocity");
        assert!((&c_j_c * &applied - &twist).amax() < 1e-9);
    }
}
