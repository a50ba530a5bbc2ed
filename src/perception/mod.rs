//! Perception: from images to the poses and points the controller needs.
//!
//! - [`stream`]: image streams (a folder, a printf pattern, a video or a camera);
//! - [`init_pose`]: the initial pose of a stream (ViSP's .pos, YAML matrix or initFromPoints file);
//! - [`model_tracking`]: the eye-in-hand object, tracked with ViSP's edge tracker;
//! - [`object_fusion`]: the object's pose fused over frames with the robot's odometry (ours, opt-in);
//! - [`track_session`]: a stream tracked into `poses.csv` and `summary.json`, paired with its truth;
//! - [`tracker_config`]: ViSP's tracker XML, checked in Rust;
//! - [`landmark`]: the landmark in the eye-to-hand image (tag, dots, pose);
//! - [`landmark_target`]: the landmark target file (tag family, id and size, dot grid).

pub mod init_pose;
pub mod landmark;
pub mod landmark_target;
pub mod measurement;
pub mod model_tracking;
pub mod object_fusion;
pub mod stream;
pub mod track_session;
pub mod tracker_config;
