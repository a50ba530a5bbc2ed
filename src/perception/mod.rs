//! Perception: from images to the poses and points the controller needs.
//!
//! - [`stream`]: recorded image streams (a printf pattern or a folder);
//! - [`model_tracking`]: the eye-in-hand object, tracked with ViSP's edge tracker;
//! - [`landmark`]: the landmark in the eye-to-hand image (tag, dots, pose).

pub mod landmark;
pub mod measurement;
pub mod model_tracking;
pub mod stream;
