//! The raw interface keeps its promises: errors as values with a message, never a crash.

use std::ffi::CStr;
use visp_sys::*;

fn message(err: &vs_error) -> String {
    unsafe { CStr::from_ptr(err.message.as_ptr()) }.to_string_lossy().into_owned()
}

#[test]
fn null_handles_are_rejected_with_a_message() {
    let mut err = vs_error::default();
    let image = [0u8; 16];
    let status = unsafe { vs_tracker_track(std::ptr::null_mut(), image.as_ptr(), 4, 4, &mut err) };
    assert_eq!(status, vs_kind::VS_INVALID as i32);
    assert_eq!(err.kind, vs_kind::VS_INVALID as i32);
    assert!(message(&err).contains("null"), "{}", message(&err));
    // A NULL error record is allowed.
    let status = unsafe { vs_tracker_track(std::ptr::null_mut(), image.as_ptr(), 4, 4, std::ptr::null_mut()) };
    assert_eq!(status, vs_kind::VS_INVALID as i32);
}

#[test]
fn free_accepts_null() {
    unsafe {
        vs_tracker_free(std::ptr::null_mut());
        vs_servo_free(std::ptr::null_mut());
        vs_afma6_free(std::ptr::null_mut());
        vs_dot_free(std::ptr::null_mut());
    }
}

#[test]
fn visp_exceptions_become_status_codes() {
    let mut err = vs_error::default();
    let mut tracker = std::ptr::null_mut();
    assert_eq!(unsafe { vs_tracker_new(&mut tracker, &mut err) }, 0);
    let path = c"/nonexistent/model.cao";
    let status = unsafe { vs_tracker_load_model(tracker, path.as_ptr(), &mut err) };
    assert_ne!(status, 0, "loading a missing model must fail");
    assert_eq!(status, err.kind);
    assert!(!message(&err).is_empty());
    unsafe { vs_tracker_free(tracker) };
}

#[test]
fn success_clears_the_error_record() {
    let mut err = vs_error { kind: 99, code: 5, ..Default::default() };
    let mut gain = 0.0;
    assert_eq!(unsafe { vs_adaptive_gain_value(1.0, 0.1, 0.5, 0.0, &mut gain, &mut err) }, 0);
    assert_eq!((err.kind, err.code), (0, 0));
    assert!((gain - 1.0).abs() < 1e-15);
}

/// GSL (ViSP 3.5's LAPACK on Debian) aborts the process by default when vpPose's SVD does not
/// converge (points of 1e50 m): the shim's handler turns it into an error.
#[test]
fn a_gsl_failure_is_an_error_not_an_abort() {
    let mut err = vs_error::default();
    let points = [0.0, 0.0, 0.0, 1e50, 0.0, 0.0, 1e50, 1e50, 0.0, 0.0, 1e50, 0.0];
    let image = [0.1, 0.1, 0.1, 0.2, 0.2, 0.2, 0.2, 0.1];
    let (mut c_m_o, mut residual) = ([0.0; 16], 0.0);
    let status =
        unsafe { vs_pose_compute(points.as_ptr(), image.as_ptr(), 4, c_m_o.as_mut_ptr(), &mut residual, &mut err) };
    assert_ne!(status, 0, "a pose from 1e50 m points");
    assert!(message(&err).contains("GSL"), "{}", message(&err));
    // The next call starts clean.
    let mut gain = 0.0;
    assert_eq!(unsafe { vs_adaptive_gain_value(1.0, 0.1, 0.5, 0.0, &mut gain, &mut err) }, 0);
}
