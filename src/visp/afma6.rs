//! `vpAfma6`: the kinematic model of Inria's 6-DOF gantry (3 prismatic + 3 revolute joints).

use super::error::{call, Result, VispError};
use crate::geometry::{from_row_major, matrix6_from_row_major, to_row_major, Pose};
use nalgebra::{Matrix6, Vector6};
use std::ptr::NonNull;
use visp_sys as sys;

/// The Afma6 model with ViSP's default tool and camera mounting.
pub struct Afma6 {
    raw: NonNull<sys::vs_afma6>,
}

// The model holds only numbers; it is used by one thread at a time (no `Sync`).
unsafe impl Send for Afma6 {}

impl Afma6 {
    pub fn new() -> Result<Self> {
        let mut raw = std::ptr::null_mut();
        call("vpAfma6::vpAfma6", |e| unsafe { sys::vs_afma6_new(&mut raw, e) })?;
        NonNull::new(raw).map(|raw| Afma6 { raw }).ok_or_else(|| VispError::invalid("vpAfma6::vpAfma6", "null handle"))
    }

    /// Camera pose in the base frame, `fMc(q)`.
    pub fn f_m_c(&self, q: &Vector6<f64>) -> Result<Pose> {
        let mut m = [0.0; 16];
        call("vpAfma6::get_fMc", |e| unsafe { sys::vs_afma6_f_m_c(self.raw.as_ptr(), q.as_ptr(), m.as_mut_ptr(), e) })?;
        Ok(from_row_major(&m))
    }

    /// Effector pose in the base frame, `fMe(q)`.
    pub fn f_m_e(&self, q: &Vector6<f64>) -> Result<Pose> {
        let mut m = [0.0; 16];
        call("vpAfma6::get_fMe", |e| unsafe { sys::vs_afma6_f_m_e(self.raw.as_ptr(), q.as_ptr(), m.as_mut_ptr(), e) })?;
        Ok(from_row_major(&m))
    }

    /// Camera pose in the effector frame, `eMc`.
    pub fn e_m_c(&self) -> Result<Pose> {
        let mut m = [0.0; 16];
        call("vpAfma6::get_eMc", |e| unsafe { sys::vs_afma6_e_m_c(self.raw.as_ptr(), m.as_mut_ptr(), e) })?;
        Ok(from_row_major(&m))
    }

    /// Robot Jacobian in the effector frame, `eJe(q)`: effector twist = eJe q̇.
    pub fn e_j_e(&self, q: &Vector6<f64>) -> Result<Matrix6<f64>> {
        let mut m = [0.0; 36];
        call("vpAfma6::get_eJe", |e| unsafe { sys::vs_afma6_e_j_e(self.raw.as_ptr(), q.as_ptr(), m.as_mut_ptr(), e) })?;
        Ok(matrix6_from_row_major(&m))
    }

    /// Twist transform from effector to camera, `cVe`.
    pub fn c_v_e(&self) -> Result<Matrix6<f64>> {
        let mut m = [0.0; 36];
        call("vpAfma6::get_cVe", |e| unsafe { sys::vs_afma6_c_v_e(self.raw.as_ptr(), m.as_mut_ptr(), e) })?;
        Ok(matrix6_from_row_major(&m))
    }

    /// Physical joint limits (m, m, m, rad, rad, rad): `(q_min, q_max)`.
    pub fn joint_limits(&self) -> Result<(Vector6<f64>, Vector6<f64>)> {
        let mut q_min = Vector6::zeros();
        let mut q_max = Vector6::zeros();
        call("vpAfma6::getJointMin/Max", |e| unsafe {
            sys::vs_afma6_joint_limits(self.raw.as_ptr(), q_min.as_mut_ptr(), q_max.as_mut_ptr(), e)
        })?;
        Ok((q_min, q_max))
    }

    /// Joint positions reaching camera pose `f_m_c`, the solution nearest to `guess`; `None`
    /// when the pose is out of reach.
    pub fn inverse(&self, f_m_c: &Pose, guess: &Vector6<f64>) -> Result<Option<Vector6<f64>>> {
        let m = to_row_major(f_m_c);
        let mut q = *guess;
        let mut solutions = 0;
        call("vpAfma6::getInverseKinematics", |e| unsafe {
            sys::vs_afma6_inverse(self.raw.as_ptr(), m.as_ptr(), q.as_mut_ptr(), &mut solutions, e)
        })?;
        Ok((solutions > 0).then_some(q))
    }
}

impl Drop for Afma6 {
    fn drop(&mut self) {
        unsafe { sys::vs_afma6_free(self.raw.as_ptr()) }
    }
}
