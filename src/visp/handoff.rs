//! Hand-offs between threads made visible to race checkers (helgrind, DRD), which do not follow
//! Rust's channels (atomics and futexes): the shim's valgrind annotations.

use visp_sys as sys;

/// Before handing what this thread made (e.g. a row sent through a channel) to another thread,
/// which calls [`handoff_after`] with the same `token` once it has received it.
pub fn handoff_before<T>(token: &T) {
    unsafe { sys::vs_handoff_before(token as *const T as *const std::ffi::c_void) }
}

/// After receiving what another thread handed over with [`handoff_before`] on `token`.
pub fn handoff_after<T>(token: &T) {
    unsafe { sys::vs_handoff_after(token as *const T as *const std::ffi::c_void) }
}
