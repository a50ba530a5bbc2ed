//! The one error type of the ViSP boundary: what failed, of which kind, with ViSP's own text.

use std::ffi::CStr;
use std::fmt;
use visp_sys as sys;

/// The kind of failure, from the C++ exception class that the shim caught.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorKind {
    /// `vpException` of no more specific class.
    Visp,
    /// `vpTrackingException`: the tracker lost the object, or was misused.
    Tracking,
    /// `vpIoException`: a file could not be read or parsed.
    Io,
    /// `vpMatrixException`: a matrix operation failed (rank, size).
    Matrix,
    /// `vpPoseException`: not enough points, or a degenerate configuration.
    Pose,
    /// `vpRobotException`.
    Robot,
    /// `vpServoException` or `vpFeatureException`.
    Servo,
    /// A `std::exception` from the standard library or a dependency.
    Std,
    /// Something thrown that is no exception class.
    Unknown,
    /// Rejected by the shim or this layer before reaching ViSP (bad size, wrong state).
    InvalidArgument,
}

/// A failed call into ViSP.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct VispError {
    /// What was called, e.g. `vpMbGenericTracker::track`.
    pub call: &'static str,
    pub kind: ErrorKind,
    /// ViSP's exception code (0 when there is none).
    pub code: i32,
    /// ViSP's message.
    pub message: String,
}

impl VispError {
    pub(crate) fn invalid(call: &'static str, message: impl Into<String>) -> Self {
        VispError { call, kind: ErrorKind::InvalidArgument, code: 0, message: message.into() }
    }
}

impl fmt::Display for VispError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} failed ({:?}", self.call, self.kind)?;
        if self.code != 0 {
            write!(f, ", code {}", self.code)?;
        }
        write!(f, "): {}", self.message.trim())
    }
}

impl std::error::Error for VispError {}

pub type Result<T> = std::result::Result<T, VispError>;

fn kind_of(kind: i32) -> ErrorKind {
    use sys::vs_kind as k;
    match kind {
        x if x == k::VS_TRACKING as i32 => ErrorKind::Tracking,
        x if x == k::VS_IO as i32 => ErrorKind::Io,
        x if x == k::VS_MATRIX as i32 => ErrorKind::Matrix,
        x if x == k::VS_POSE as i32 => ErrorKind::Pose,
        x if x == k::VS_ROBOT as i32 => ErrorKind::Robot,
        x if x == k::VS_SERVO as i32 => ErrorKind::Servo,
        x if x == k::VS_STD as i32 => ErrorKind::Std,
        x if x == k::VS_INVALID as i32 => ErrorKind::InvalidArgument,
        x if x == k::VS_UNKNOWN as i32 => ErrorKind::Unknown,
        _ => ErrorKind::Visp,
    }
}

/// Runs one shim function with a fresh error record and turns a non-zero status into `Err`.
pub(crate) fn call(what: &'static str, f: impl FnOnce(*mut sys::vs_error) -> i32) -> Result<()> {
    let mut err = sys::vs_error::default();
    let status = f(&mut err);
    if status == 0 {
        return Ok(());
    }
    // The shim always NUL-terminates (snprintf); read up to the first NUL, never past the array.
    let bytes: Vec<u8> = err.message.iter().map(|&c| c as u8).collect();
    let message = CStr::from_bytes_until_nul(&bytes)
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|_| String::from_utf8_lossy(&bytes).into_owned());
    Err(VispError { call: what, kind: kind_of(status), code: err.code, message })
}
