//! `vpServo` as the reference our controller is checked against: eye-in-hand PBVS
//! (`vpFeatureTranslation(cdMc)` + `vpFeatureThetaU(cdRc)`) in joint-space form
//! (`EYEINHAND_L_cVe_eJe`), with a stack of extra image points, and `vpAdaptiveGain`.

use super::error::{call, Result, VispError};
use crate::geometry::{matrix6_to_row_major, to_row_major, Pose};
use nalgebra::{DMatrix, DVector, Matrix6, Vector3, Vector6};
use std::ptr::NonNull;
use visp_sys as sys;

/// Which interaction matrix `vpServo` uses (`vpServo::vpServoIteractionMatrixType`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ServoInteraction {
    Current,
    Desired,
    Mean,
}

pub struct Servo {
    raw: NonNull<sys::vs_servo>,
    points: usize,
}

unsafe impl Send for Servo {}

impl Servo {
    /// A PBVS task followed by `points` image-point features (6 + 2·points rows); gain 1.
    pub fn new_pbvs(interaction: ServoInteraction, points: usize) -> Result<Self> {
        let kind = match interaction {
            ServoInteraction::Current => sys::vs_interaction::VS_INTERACTION_CURRENT,
            ServoInteraction::Desired => sys::vs_interaction::VS_INTERACTION_DESIRED,
            ServoInteraction::Mean => sys::vs_interaction::VS_INTERACTION_MEAN,
        };
        let mut raw = std::ptr::null_mut();
        call("vpServo (PBVS)", |e| unsafe { sys::vs_servo_new_pbvs(&mut raw, kind as i32, points, e) })?;
        NonNull::new(raw)
            .map(|raw| Servo { raw, points })
            .ok_or_else(|| VispError::invalid("vpServo (PBVS)", "null handle"))
    }

    pub fn set_constant_gain(&mut self, lambda: f64) -> Result<()> {
        call("vpServo::setLambda", |e| unsafe { sys::vs_servo_set_constant_gain(self.raw.as_ptr(), lambda, e) })
    }

    /// `vpAdaptiveGain(at_zero, at_infinity, slope_at_zero)`, evaluated by ViSP on ‖e‖∞.
    pub fn set_adaptive_gain(&mut self, at_zero: f64, at_infinity: f64, slope_at_zero: f64) -> Result<()> {
        call("vpServo::setLambda(adaptive)", |e| unsafe {
            sys::vs_servo_set_adaptive_gain(self.raw.as_ptr(), at_zero, at_infinity, slope_at_zero, e)
        })
    }

    /// The robot: `cVe` (effector → camera twist) and `eJe(q)`.
    pub fn set_robot(&mut self, c_v_e: &Matrix6<f64>, e_j_e: &Matrix6<f64>) -> Result<()> {
        let c_v_e = matrix6_to_row_major(c_v_e);
        let e_j_e = matrix6_to_row_major(e_j_e);
        call("vpServo::set_cVe/set_eJe", |e| unsafe {
            sys::vs_servo_set_robot(self.raw.as_ptr(), c_v_e.as_ptr(), e_j_e.as_ptr(), e)
        })
    }

    /// The PBVS features from `c*Mc`, the current camera pose in the desired one.
    pub fn set_pbvs(&mut self, cd_m_c: &Pose) -> Result<()> {
        let m = to_row_major(cd_m_c);
        call("vpFeatureTranslation/ThetaU::buildFrom", |e| unsafe {
            sys::vs_servo_set_pbvs(self.raw.as_ptr(), m.as_ptr(), e)
        })
    }

    /// Point `i`: current and desired (x, y, Z), normalized coordinates and depth.
    pub fn set_point(&mut self, i: usize, current: &Vector3<f64>, desired: &Vector3<f64>) -> Result<()> {
        if i >= self.points {
            return Err(VispError::invalid("vpFeaturePoint::buildFrom", format!("point {i} of {}", self.points)));
        }
        call("vpFeaturePoint::buildFrom", |e| unsafe {
            sys::vs_servo_set_point(
                self.raw.as_ptr(),
                i,
                current.x,
                current.y,
                current.z,
                desired.x,
                desired.y,
                desired.z,
                e,
            )
        })
    }

    /// Rows of the task: 6 + 2·points.
    pub fn rows(&self) -> usize {
        unsafe { sys::vs_servo_rows(self.raw.as_ptr()) }
    }

    /// `vpServo::computeControlLaw`: the joint velocities q̇ = −λ J⁺ e.
    pub fn compute(&mut self) -> Result<Vector6<f64>> {
        let mut q_dot = Vector6::zeros();
        call("vpServo::computeControlLaw", |e| unsafe {
            sys::vs_servo_compute(self.raw.as_ptr(), q_dot.as_mut_ptr(), e)
        })?;
        Ok(q_dot)
    }

    /// The task Jacobian J = L cVe eJe of the last `compute` (rows × 6).
    pub fn task_jacobian(&self) -> Result<DMatrix<f64>> {
        let rows = self.rows();
        let mut data = vec![0.0; rows * 6];
        call("vpServo::getTaskJacobian", |e| unsafe {
            sys::vs_servo_task_jacobian(self.raw.as_ptr(), data.as_mut_ptr(), data.len(), e)
        })?;
        Ok(DMatrix::from_row_slice(rows, 6, &data))
    }

    /// The task error e = s − s* of the last `compute`.
    pub fn task_error(&self) -> Result<DVector<f64>> {
        let mut data = vec![0.0; self.rows()];
        call("vpServo::getError", |e| unsafe {
            sys::vs_servo_task_error(self.raw.as_ptr(), data.as_mut_ptr(), data.len(), e)
        })?;
        Ok(DVector::from_vec(data))
    }

    /// `vpServo::secondaryTaskJointLimitAvoidance` after a `compute` (ViSP's own joint-limit
    /// avoidance, projected on the null space of the task).
    #[allow(clippy::too_many_arguments)]
    pub fn joint_limit_avoidance(
        &mut self,
        q: &Vector6<f64>,
        q_dot: &Vector6<f64>,
        q_min: &Vector6<f64>,
        q_max: &Vector6<f64>,
        rho: f64,
        rho1: f64,
        lambda_tune: f64,
    ) -> Result<Vector6<f64>> {
        let mut out = Vector6::zeros();
        call("vpServo::secondaryTaskJointLimitAvoidance", |e| unsafe {
            sys::vs_servo_joint_limit_avoidance(
                self.raw.as_ptr(),
                q.as_ptr(),
                q_dot.as_ptr(),
                q_min.as_ptr(),
                q_max.as_ptr(),
                rho,
                rho1,
                lambda_tune,
                out.as_mut_ptr(),
                e,
            )
        })?;
        Ok(out)
    }
}

impl Drop for Servo {
    fn drop(&mut self) {
        unsafe { sys::vs_servo_free(self.raw.as_ptr()) }
    }
}

/// `vpAdaptiveGain(at_zero, at_infinity, slope_at_zero)` at `norm` (eq 50 in ViSP).
pub fn adaptive_gain_value(at_zero: f64, at_infinity: f64, slope_at_zero: f64, norm: f64) -> Result<f64> {
    let mut out = 0.0;
    call("vpAdaptiveGain::value", |e| unsafe {
        sys::vs_adaptive_gain_value(at_zero, at_infinity, slope_at_zero, norm, &mut out, e)
    })?;
    Ok(out)
}
