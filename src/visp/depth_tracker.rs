//! ViSP's generic tracker with depth features beside the edges (`DEPTH_NORMAL_TRACKER`,
//! `DEPTH_DENSE_TRACKER`): one RGB-D camera, its depth image aligned with the grey one. The
//! depth fixes a face's plane directly, which edges seen near-frontally fix only to second
//! order (the tilt of a face facing the camera).

use super::error::{call, Result, VispError};
use super::tracker::EdgeTracker;
use crate::geometry::{is_finite_pose, to_row_major, Pose};
use crate::image::GrayImage;
use crate::render::depth::DepthImage;
use std::ops::RangeInclusive;
use visp_sys as sys;

/// How ViSP estimates a face's plane from its depth points (`vpMbtFaceDepthNormal`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DepthNormalMethod {
    /// `ROBUST_FEATURE_ESTIMATION`, ViSP's default and its castel example's.
    RobustFeature,
    /// `ROBUST_SVD_PLANE_ESTIMATION`.
    RobustSvd,
}

/// Which depth features join the edges, their sampling and their weights
/// (`vpMbGenericTracker::setFeatureFactors`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DepthFeatures {
    /// One plane a visible face (3 features each).
    pub normal: bool,
    /// Point-to-plane distances of the face's sampled pixels.
    pub dense: bool,
    /// Sampling steps, pixels.
    pub normal_step: u32,
    pub dense_step: u32,
    pub normal_method: DepthNormalMethod,
    pub edge_factor: f64,
    pub normal_factor: f64,
    pub dense_factor: f64,
    /// Least share of the moving edges that must be found for a frame to be tracked
    /// (`setGoodMovingEdgesRatioThreshold`, ViSP's default 0.4). With faces tracked to grazing
    /// angles, their short edges lose most of their sites, while the depth holds the pose.
    pub good_edge_ratio: f64,
}

impl Default for DepthFeatures {
    /// Depth-normal features, with the sampling of ViSP's castel example (`chateau_depth.xml`:
    /// normal step 2, dense step 4) and ViSP's factors (1 each).
    fn default() -> Self {
        DepthFeatures {
            normal: true,
            dense: false,
            normal_step: 2,
            dense_step: 4,
            normal_method: DepthNormalMethod::RobustFeature,
            edge_factor: 1.0,
            normal_factor: 1.0,
            dense_factor: 1.0,
            good_edge_ratio: 0.4,
        }
    }
}

impl DepthFeatures {
    pub const STEP_RANGE_PX: RangeInclusive<u32> = 1..=64;
    pub const FACTOR_RANGE: RangeInclusive<f64> = 0.0..=1e6;

    /// Checks every value against its named range; the message names the field.
    pub fn check(&self) -> std::result::Result<(), String> {
        if !(self.normal || self.dense) {
            return Err("depth features: choose depth-normal, dense or both".to_owned());
        }
        for (name, step) in [("normal step", self.normal_step), ("dense step", self.dense_step)] {
            if !Self::STEP_RANGE_PX.contains(&step) {
                return Err(format!("{name} = {step} is outside the allowed range 1..=64"));
            }
        }
        crate::input::in_range("edge factor", self.edge_factor, Self::FACTOR_RANGE)?;
        crate::input::in_range("normal factor", self.normal_factor, Self::FACTOR_RANGE)?;
        crate::input::in_range("dense factor", self.dense_factor, Self::FACTOR_RANGE)?;
        crate::input::in_range("good edge ratio", self.good_edge_ratio, 0.0..=1.0)?;
        Ok(())
    }
}

/// The depth image must match the grey one (ViSP would read past a short buffer); its depths
/// are finite and ≥ 0 by construction ([`DepthImage`]).
fn check_depth(call: &'static str, image: &GrayImage, depth: &DepthImage) -> Result<()> {
    if (depth.width(), depth.height()) != (image.width(), image.height()) {
        return Err(VispError::invalid(
            call,
            format!(
                "depth image is {}x{} but the grey image is {}x{}",
                depth.width(),
                depth.height(),
                image.width(),
                image.height()
            ),
        ));
    }
    Ok(())
}

impl EdgeTracker {
    /// Adds depth features beside the edges; before [`Self::load_model`], not with KLT.
    pub fn use_depth(&mut self, features: &DepthFeatures) -> Result<()> {
        const CALL: &str = "vpMbGenericTracker::setTrackerType (depth)";
        features.check().map_err(|m| VispError::invalid(CALL, m))?;
        let raw = sys::vs_depth {
            normal: features.normal as i32,
            dense: features.dense as i32,
            normal_step: features.normal_step,
            dense_step: features.dense_step,
            normal_method: match features.normal_method {
                DepthNormalMethod::RobustFeature => 0,
                DepthNormalMethod::RobustSvd => 1,
            },
            edge_factor: features.edge_factor,
            normal_factor: features.normal_factor,
            dense_factor: features.dense_factor,
            good_edge_ratio: features.good_edge_ratio,
        };
        call(CALL, |e| unsafe { sys::vs_tracker_use_depth(self.raw.as_ptr(), &raw, e) })
    }

    /// Tracks the grey image with its depth image; `Err` as [`Self::track`].
    pub fn track_depth(&mut self, image: &GrayImage, depth: &DepthImage) -> Result<()> {
        const CALL: &str = "vpMbGenericTracker::track (image + point cloud)";
        check_depth(CALL, image, depth)?;
        call(CALL, |e| unsafe {
            sys::vs_tracker_track_depth(
                self.raw.as_ptr(),
                image.pixels().as_ptr(),
                depth.depths().as_ptr(),
                image.width(),
                image.height(),
                depth.measured_box().as_ptr(),
                e,
            )
        })
    }

    /// [`Self::track_depth`] from a predicted pose: the moving edges restart there first.
    pub fn track_depth_from(&mut self, image: &GrayImage, depth: &DepthImage, c_m_o: &Pose) -> Result<()> {
        const CALL: &str = "vpMbGenericTracker::initFromPose + track (image + point cloud)";
        if !is_finite_pose(c_m_o) {
            return Err(VispError::invalid(CALL, "the predicted pose cMo has a non-finite entry"));
        }
        check_depth(CALL, image, depth)?;
        let m = to_row_major(c_m_o);
        call(CALL, |e| unsafe {
            sys::vs_tracker_track_depth_from(
                self.raw.as_ptr(),
                image.pixels().as_ptr(),
                depth.depths().as_ptr(),
                image.width(),
                image.height(),
                depth.measured_box().as_ptr(),
                m.as_ptr(),
                e,
            )
        })
    }

    /// Depth-normal and dense depth features of the last frame (0, 0 without depth).
    pub fn depth_features(&self) -> Result<(u32, u32)> {
        let mut out = [0u32; 2];
        call("vpMbGenericTracker::getNbFeaturesDepthNormal", |e| unsafe {
            sys::vs_tracker_depth_features(self.raw.as_ptr(), out.as_mut_ptr(), e)
        })?;
        Ok((out[0], out[1]))
    }
}
