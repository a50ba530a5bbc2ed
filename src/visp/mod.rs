//! Safe wrappers over ViSP (through `visp-sys`). Every ViSP handle is owned here and freed on
//! drop; every call returns `Result<_, VispError>` carrying ViSP's message. This module and
//! `visp-sys` are the only places with `unsafe`.

mod afma6;
mod apriltag;
mod depth_tracker;
mod dot;
mod error;
mod handoff;
mod pose;
mod quadprog;
mod servo;
mod tracker;

pub use afma6::Afma6;
pub use apriltag::{AprilTagError, AprilTagFamily, DetectorSettings, TagDetection, TagDetector, TagFamily, TagPattern};
pub use depth_tracker::{DepthFeatures, DepthNormalMethod};
pub use dot::Dot2;
pub use error::{ErrorKind, Result, VispError};
pub use handoff::{handoff_after, handoff_before};
pub use pose::{pose_from_points, refine_pose, PoseEstimate, MAX_NORMALIZED, MAX_POSE_POINT_M};
pub use quadprog::solve_qpi;
pub use servo::{adaptive_gain_value, Servo, ServoInteraction};
pub use tracker::{
    cblas_library, covariance_vvs_both, reference_track, EdgeTracker, KltSettings, LevelOfDetail, MovingEdgeSettings,
    NativeReplay, ReferenceCamera, ReferenceInit, ReferenceRun, ReplayCall,
};
