//! constrained-servo: multi-sensor robot control under constraints, after Kermorgant &
//! Chaumette, "Dealing with constraints in sensor-based robot control" (IEEE T-RO 2014).
//!
//! - [`visp`]: safe wrappers over ViSP (tracker, pose, servo, Afma6, QP, dots);
//! - [`geometry`], [`camera`], [`image`]: poses and twists, intrinsics, grayscale images;
//! - [`perception`]: from images to poses (model-based tracking of recorded streams).

pub mod baselines;
pub mod camera;
pub mod campaign;
pub mod closed_loop;
pub mod commands;
pub mod control;
pub mod experiment;
pub mod geometry;
pub mod image;
pub mod input;
pub mod perception;
pub mod plot;
pub mod record;
pub mod render;
pub mod tasks;
pub mod toy;
pub mod visp;
pub mod world;
