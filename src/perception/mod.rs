//! Perception: from images to the poses and points the controller needs.
//!
#![cfg_attr(feature = "visp", doc = " - [`stream`]: image streams (a folder, a printf pattern, a video or a camera);")]
#![cfg_attr(
    not(feature = "visp"),
    doc = " - `stream`: image streams (a folder, a printf pattern, a video or a camera);"
)]
#![cfg_attr(
    feature = "visp",
    doc = " - [`init_pose`]: the initial pose of a stream (ViSP's .pos, YAML matrix or initFromPoints file);"
)]
#![cfg_attr(
    not(feature = "visp"),
    doc = " - `init_pose`: the initial pose of a stream (ViSP's .pos, YAML matrix or initFromPoints file);"
)]
#![cfg_attr(feature = "visp", doc = " - [`model_tracking`]: the eye-in-hand object, tracked with ViSP's edge tracker;")]
#![cfg_attr(
    not(feature = "visp"),
    doc = " - `model_tracking`: the eye-in-hand object, tracked with ViSP's edge tracker;"
)]
//! - [`object_fusion`]: the object's pose fused over frames with the robot's odometry (ours, opt-in);
#![cfg_attr(
    feature = "visp",
    doc = " - [`track_session`]: a stream tracked into `poses.csv` and `summary.json`, paired with its truth;"
)]
#![cfg_attr(
    not(feature = "visp"),
    doc = " - `track_session`: a stream tracked into `poses.csv` and `summary.json`, paired with its truth;"
)]
#![cfg_attr(feature = "visp", doc = " - [`tracker_config`]: ViSP's tracker XML, checked in Rust;")]
#![cfg_attr(not(feature = "visp"), doc = " - `tracker_config`: ViSP's tracker XML, checked in Rust;")]
#![cfg_attr(feature = "visp", doc = " - [`landmark`]: the landmark in the eye-to-hand image (tag, dots, pose);")]
#![cfg_attr(not(feature = "visp"), doc = " - `landmark`: the landmark in the eye-to-hand image (tag, dots, pose);")]
#![cfg_attr(
    feature = "visp",
    doc = " - [`landmark_target`]: the landmark target file (tag family, id and size, dot grid);"
)]
#![cfg_attr(
    not(feature = "visp"),
    doc = " - `landmark_target`: the landmark target file (tag family, id and size, dot grid);"
)]
//! - [`measurement`], [`trust`]: what perception hands to the law, and when it is trusted.
//!
//! Without the `visp` feature, only [`measurement`], [`trust`] and [`object_fusion`]: what the
//! servo loop needs for ideal perception or a caller's own.

#[cfg(feature = "visp")]
pub mod init_pose;
#[cfg(feature = "visp")]
pub mod landmark;
#[cfg(feature = "visp")]
pub mod landmark_target;
pub mod measurement;
#[cfg(feature = "visp")]
pub mod model_tracking;
pub mod object_fusion;
#[cfg(feature = "visp")]
pub mod rgbd;
#[cfg(feature = "visp")]
pub mod stream;
#[cfg(feature = "visp")]
pub mod track_session;
#[cfg(feature = "visp")]
pub mod tracker_config;
pub mod trust;
