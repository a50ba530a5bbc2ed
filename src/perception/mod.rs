//! Perception: from images to the poses and points the controller needs.
//!
//! - [`stream`]: recorded image streams (a printf pattern or a folder);
//! - [`model_tracking`]: the eye-in-hand object, tracked with ViSP's edge tracker.

pub mod measurement;
pub mod model_tracking;
pub mod stream;
