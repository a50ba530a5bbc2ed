//! `vpMbGenericTracker` in edge mode, or ViSP's edge + KLT hybrid: a CAD model (.cao) tracked on
//! grayscale images.

use super::error::{call, Result, VispError};
use crate::camera::{CalibratedCamera, Intrinsics};
use crate::geometry::{from_row_major, is_finite_pose, matrix6_from_row_major, to_row_major, Pose};
use crate::image::GrayImage;
use nalgebra::Matrix6;
use std::ffi::CString;
use std::ops::RangeInclusive;
use std::path::Path;
use std::ptr::NonNull;
use visp_sys as sys;

/// Moving-edge settings (`vpMe`), as in a tracker XML `<ecm>` block.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MovingEdgeSettings {
    pub mask_size: u32,
    pub mask_number: u32,
    /// Search range along the normal, pixels.
    pub range: u32,
    /// Likelihood threshold (`edge_threshold`).
    pub threshold: f64,
    pub mu1: f64,
    pub mu2: f64,
    /// Distance between sample points along an edge, pixels.
    pub sample_step: f64,
}

impl Default for MovingEdgeSettings {
    /// The settings of ViSP's `mbt/cube.xml`.
    fn default() -> Self {
        MovingEdgeSettings {
            mask_size: 5,
            mask_number: 180,
            range: 7,
            threshold: 5000.0,
            mu1: 0.5,
            mu2: 0.5,
            sample_step: 4.0,
        }
    }
}

impl MovingEdgeSettings {
    /// Moving-edge mask size accepted (`vpMe::initMask` writes out of bounds on 65536).
    pub const MASK_SIZE_RANGE: RangeInclusive<u32> = 3..=31;
    /// Number of mask orientations accepted (one per degree at most).
    pub const MASK_NUMBER_RANGE: RangeInclusive<u32> = 1..=360;
    /// Search range along the normal accepted, pixels.
    pub const SEARCH_RANGE_PX: RangeInclusive<u32> = 1..=100;
    /// Likelihood threshold accepted.
    pub const EDGE_THRESHOLD_RANGE: RangeInclusive<f64> = 0.0..=1e8;
    /// `mu1`, `mu2` are contrast ratios.
    pub const MU_RANGE: RangeInclusive<f64> = 0.0..=1.0;
    /// Distance between sample points accepted, pixels.
    pub const SAMPLE_STEP_RANGE_PX: RangeInclusive<f64> = 0.5..=1000.0;

    /// Checks every value against its named range; the message names the field.
    pub fn check(&self) -> std::result::Result<(), String> {
        let whole = |name: &str, value: u32, range: RangeInclusive<u32>| {
            if range.contains(&value) {
                Ok(())
            } else {
                Err(format!("{name} = {value} is outside the allowed range {}..={}", range.start(), range.end()))
            }
        };
        whole("mask size", self.mask_size, Self::MASK_SIZE_RANGE)?;
        whole("mask number", self.mask_number, Self::MASK_NUMBER_RANGE)?;
        whole("range", self.range, Self::SEARCH_RANGE_PX)?;
        crate::input::in_range("edge threshold", self.threshold, Self::EDGE_THRESHOLD_RANGE)?;
        crate::input::in_range("mu1", self.mu1, Self::MU_RANGE)?;
        crate::input::in_range("mu2", self.mu2, Self::MU_RANGE)?;
        crate::input::in_range("sample step", self.sample_step, Self::SAMPLE_STEP_RANGE_PX)?;
        Ok(())
    }
}

/// Level of detail (`vpMbTracker::setLod`): lines and faces too small in the image are not tracked.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LevelOfDetail {
    pub enabled: bool,
    /// Shortest line tracked, pixels.
    pub min_line_length_px: f64,
    /// Smallest face tracked, square pixels.
    pub min_polygon_area_px2: f64,
}

/// KLT settings (`vpKltOpencv`), as in a tracker XML `<klt>` block.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct KltSettings {
    pub max_features: u32,
    /// Side of the Lucas–Kanade window, pixels (odd).
    pub window_size: u32,
    /// Shi–Tomasi quality level: a corner is kept above this share of the best one.
    pub quality: f64,
    /// Least distance between two features, pixels.
    pub min_distance: f64,
    /// Harris free parameter k.
    pub harris: f64,
    /// Side of the corner detector's block, pixels (odd).
    pub block_size: u32,
    pub pyramid_levels: u32,
    /// Pixels of a face's border where no feature is taken (they would sit on its edges).
    pub mask_border: u32,
}

impl Default for KltSettings {
    /// The `<klt>` values of ViSP's tutorial tracker XML (`mbt/cube.xml` for the hybrid).
    fn default() -> Self {
        KltSettings {
            max_features: 300,
            window_size: 5,
            quality: 0.015,
            min_distance: 8.0,
            harris: 0.01,
            block_size: 3,
            pyramid_levels: 3,
            mask_border: 5,
        }
    }
}

impl KltSettings {
    pub const MAX_FEATURES_RANGE: RangeInclusive<u32> = 1..=100_000;
    pub const WINDOW_SIZE_RANGE_PX: RangeInclusive<u32> = 3..=101;
    pub const QUALITY_RANGE: RangeInclusive<f64> = 1e-6..=0.999;
    pub const MIN_DISTANCE_RANGE_PX: RangeInclusive<f64> = 0.0..=1000.0;
    pub const HARRIS_RANGE: RangeInclusive<f64> = 1e-6..=0.999;
    pub const BLOCK_SIZE_RANGE_PX: RangeInclusive<u32> = 3..=31;
    pub const PYRAMID_LEVELS_RANGE: RangeInclusive<u32> = 0..=8;
    pub const MASK_BORDER_RANGE_PX: RangeInclusive<u32> = 0..=1000;

    /// Checks every value against its named range (OpenCV asserts on an even window); the
    /// message names the field.
    pub fn check(&self) -> std::result::Result<(), String> {
        let whole = |name: &str, value: u32, range: RangeInclusive<u32>, odd: bool| {
            if !range.contains(&value) {
                Err(format!("{name} = {value} is outside the allowed range {}..={}", range.start(), range.end()))
            } else if odd && value.is_multiple_of(2) {
                Err(format!("{name} = {value} must be odd"))
            } else {
                Ok(())
            }
        };
        whole("max features", self.max_features, Self::MAX_FEATURES_RANGE, false)?;
        whole("window size", self.window_size, Self::WINDOW_SIZE_RANGE_PX, true)?;
        crate::input::in_range("quality", self.quality, Self::QUALITY_RANGE)?;
        crate::input::in_range("min distance", self.min_distance, Self::MIN_DISTANCE_RANGE_PX)?;
        crate::input::in_range("harris", self.harris, Self::HARRIS_RANGE)?;
        whole("block size", self.block_size, Self::BLOCK_SIZE_RANGE_PX, true)?;
        whole("pyramid levels", self.pyramid_levels, Self::PYRAMID_LEVELS_RANGE, false)?;
        whole("mask border", self.mask_border, Self::MASK_BORDER_RANGE_PX, false)?;
        Ok(())
    }
}

pub struct EdgeTracker {
    pub(super) raw: NonNull<sys::vs_tracker>,
    /// ViSP applies the level of detail to the faces loaded: kept to apply again after `load_model`.
    level_of_detail: Option<LevelOfDetail>,
    /// The edge + KLT hybrid ([`EdgeTracker::use_klt`]).
    klt: bool,
}

unsafe impl Send for EdgeTracker {}

fn path_string(call: &'static str, path: &Path) -> Result<CString> {
    let text =
        path.to_str().ok_or_else(|| VispError::invalid(call, format!("path {} is not UTF-8", path.display())))?;
    CString::new(text).map_err(|_| VispError::invalid(call, format!("path {} contains a NUL byte", path.display())))
}

impl EdgeTracker {
    /// An edge tracker with projection-error computation on.
    pub fn new() -> Result<Self> {
        let mut raw = std::ptr::null_mut();
        call("vpMbGenericTracker::vpMbGenericTracker", |e| unsafe { sys::vs_tracker_new(&mut raw, e) })?;
        NonNull::new(raw)
            .map(|raw| EdgeTracker { raw, level_of_detail: None, klt: false })
            .ok_or_else(|| VispError::invalid("vpMbGenericTracker::vpMbGenericTracker", "null handle"))
    }

    /// Loads a `.cao` (or `.wrl`) model.
    pub fn load_model(&mut self, path: &Path) -> Result<()> {
        const CALL: &str = "vpMbGenericTracker::loadModel";
        if !path.is_file() {
            return Err(VispError {
                call: CALL,
                kind: super::ErrorKind::Io,
                code: 0,
                message: format!("model file {} does not exist", path.display()),
            });
        }
        let c_path = path_string(CALL, path)?;
        call(CALL, |e| unsafe { sys::vs_tracker_load_model(self.raw.as_ptr(), c_path.as_ptr(), e) }).map_err(
            |mut err| {
                err.message = format!("{}: {}", path.display(), err.message.trim());
                err
            },
        )?;
        match self.level_of_detail {
            Some(lod) => self.set_level_of_detail(&lod),
            None => Ok(()),
        }
    }

    /// Sets the intrinsics after checking them ([`Intrinsics::check`]).
    pub fn set_camera(&mut self, camera: &Intrinsics) -> Result<()> {
        camera.check().map_err(|m| VispError::invalid("vpMbGenericTracker::setCameraParameters", m))?;
        call("vpMbGenericTracker::setCameraParameters", |e| unsafe {
            sys::vs_tracker_set_camera(self.raw.as_ptr(), camera.px, camera.py, camera.u0, camera.v0, e)
        })
    }

    /// Sets the camera, distortion included, after checking it ([`CalibratedCamera::check`]).
    pub fn set_calibrated_camera(&mut self, camera: &CalibratedCamera) -> Result<()> {
        let Some(d) = camera.distortion else {
            return self.set_camera(&camera.intrinsics);
        };
        const CALL: &str = "vpMbGenericTracker::setCameraParameters (perspectiveProjWithDistortion)";
        camera.check().map_err(|m| VispError::invalid(CALL, m))?;
        let c = &camera.intrinsics;
        call(CALL, |e| unsafe {
            sys::vs_tracker_set_camera_with_distortion(self.raw.as_ptr(), c.px, c.py, c.u0, c.v0, d.kud, d.kdu, e)
        })
    }

    /// Camera parameters (px, py, u0, v0) the tracker uses.
    pub fn camera(&self) -> Result<[f64; 4]> {
        let mut out = [0.0; 4];
        call("vpMbGenericTracker::getCameraParameters", |e| unsafe {
            sys::vs_tracker_camera(self.raw.as_ptr(), out.as_mut_ptr(), e)
        })?;
        Ok(out)
    }

    /// Sets the moving edges after checking them ([`MovingEdgeSettings::check`]).
    pub fn set_moving_edge(&mut self, me: &MovingEdgeSettings) -> Result<()> {
        me.check().map_err(|m| VispError::invalid("vpMbGenericTracker::setMovingEdge", m))?;
        let raw = sys::vs_moving_edge {
            mask_size: me.mask_size,
            mask_number: me.mask_number,
            range: me.range,
            threshold: me.threshold,
            mu1: me.mu1,
            mu2: me.mu2,
            sample_step: me.sample_step,
        };
        call("vpMbGenericTracker::setMovingEdge", |e| unsafe {
            sys::vs_tracker_set_moving_edge(self.raw.as_ptr(), &raw, e)
        })
    }

    pub fn moving_edge(&self) -> Result<MovingEdgeSettings> {
        let mut raw = sys::vs_moving_edge::default();
        call("vpMbGenericTracker::getMovingEdge", |e| unsafe {
            sys::vs_tracker_moving_edge(self.raw.as_ptr(), &mut raw, e)
        })?;
        Ok(MovingEdgeSettings {
            mask_size: raw.mask_size,
            mask_number: raw.mask_number,
            range: raw.range,
            threshold: raw.threshold,
            mu1: raw.mu1,
            mu2: raw.mu2,
            sample_step: raw.sample_step,
        })
    }

    /// Makes this ViSP's edge + KLT hybrid (`EDGE_TRACKER | KLT_TRACKER`): the pose then also
    /// rests on corners tracked inside the faces. Before [`Self::load_model`].
    pub fn use_klt(&mut self, klt: &KltSettings) -> Result<()> {
        const CALL: &str = "vpMbGenericTracker::setKltOpencv";
        klt.check().map_err(|m| VispError::invalid(CALL, m))?;
        let raw = sys::vs_klt {
            max_features: klt.max_features,
            window_size: klt.window_size,
            quality: klt.quality,
            min_distance: klt.min_distance,
            harris: klt.harris,
            block_size: klt.block_size,
            pyramid_levels: klt.pyramid_levels,
            mask_border: klt.mask_border,
        };
        call(CALL, |e| unsafe { sys::vs_tracker_use_klt(self.raw.as_ptr(), &raw, e) })?;
        self.klt = true;
        Ok(())
    }

    /// Whether this is the edge + KLT hybrid.
    pub fn uses_klt(&self) -> bool {
        self.klt
    }

    /// KLT points of the last frame (0 for an edge tracker).
    pub fn klt_points(&self) -> Result<u32> {
        let mut out = 0;
        call("vpMbGenericTracker::getKltNbPoints", |e| unsafe {
            sys::vs_tracker_klt_points(self.raw.as_ptr(), &mut out, e)
        })?;
        Ok(out)
    }

    /// Tracks `image` from a predicted pose `c_m_o`: the moving edges restart where the model
    /// projects at it (`initFromPose`) and the track does not search again the sites the restart
    /// has just searched on the same image. With KLT (`setPose`) the KLT points are carried
    /// there by each face's homography, keeping their history. `Err` as [`Self::track`].
    pub fn track_from(&mut self, image: &GrayImage, c_m_o: &Pose) -> Result<()> {
        const CALL: &str = "vpMbGenericTracker::initFromPose + track";
        if !is_finite_pose(c_m_o) {
            return Err(VispError::invalid(CALL, "the predicted pose cMo has a non-finite entry"));
        }
        let m = to_row_major(c_m_o);
        call(CALL, |e| unsafe {
            sys::vs_tracker_track_from(
                self.raw.as_ptr(),
                image.pixels().as_ptr(),
                image.width(),
                image.height(),
                m.as_ptr(),
                e,
            )
        })
    }

    /// Starts tracking at a known pose `cMo` on the first image.
    pub fn init_from_pose(&mut self, image: &GrayImage, c_m_o: &Pose) -> Result<()> {
        let m = to_row_major(c_m_o);
        call("vpMbGenericTracker::initFromPose", |e| unsafe {
            sys::vs_tracker_init_from_pose(
                self.raw.as_ptr(),
                image.pixels().as_ptr(),
                image.width(),
                image.height(),
                m.as_ptr(),
                e,
            )
        })
    }

    /// Tracks one image; `Err` with kind `Tracking` when too few moving edges remain.
    pub fn track(&mut self, image: &GrayImage) -> Result<()> {
        call("vpMbGenericTracker::track", |e| unsafe {
            sys::vs_tracker_track(self.raw.as_ptr(), image.pixels().as_ptr(), image.width(), image.height(), e)
        })
    }

    /// The current pose `cMo`.
    pub fn pose(&self) -> Result<Pose> {
        let mut m = [0.0; 16];
        call("vpMbGenericTracker::getPose", |e| unsafe { sys::vs_tracker_pose(self.raw.as_ptr(), m.as_mut_ptr(), e) })?;
        Ok(from_row_major(&m))
    }

    /// Mean angle in degrees between projected model edges and image gradients (0: perfect).
    pub fn projection_error(&self) -> Result<f64> {
        let mut out = 0.0;
        call("vpMbGenericTracker::getProjectionError", |e| unsafe {
            sys::vs_tracker_projection_error(self.raw.as_ptr(), &mut out, e)
        })?;
        Ok(out)
    }

    /// [`Self::projection_error`] recomputed over the same sites on `image` (the one the last
    /// track got) with each site's cosine clamped to 1: ViSP 3.5 takes `acos` of a dot product
    /// of unit vectors, and one site that rounding puts past 1 makes its whole frame NaN.
    /// Lines only: with a visible cylinder or circle in the model it stays NaN.
    pub fn projection_error_clamped(&self, image: &GrayImage) -> Result<f64> {
        let mut out = 0.0;
        call("vpMbtMeLine::computeProjectionError, clamped", |e| unsafe {
            sys::vs_tracker_projection_error_clamped(
                self.raw.as_ptr(),
                image.pixels().as_ptr(),
                image.width(),
                image.height(),
                &mut out,
                e,
            )
        })?;
        Ok(out)
    }

    /// Number of moving-edge features used at the last iteration.
    pub fn edge_features(&self) -> Result<u32> {
        let mut out = 0;
        call("vpMbGenericTracker::getNbFeaturesEdge", |e| unsafe {
            sys::vs_tracker_edge_features(self.raw.as_ptr(), &mut out, e)
        })?;
        Ok(out)
    }

    /// Computes each pose's covariance from now on ([`Self::pose_covariance`]).
    pub fn compute_covariance(&mut self) -> Result<()> {
        call("vpMbTracker::setCovarianceComputation", |e| unsafe {
            sys::vs_tracker_set_covariance(self.raw.as_ptr(), 1, e)
        })
    }

    /// The last pose's covariance (ViSP's `getCovarianceMatrix`), over the parameters of `cMo`
    /// in ViSP's pose-vector order (translation, then θu): the residual variance times the
    /// inverse of the weighted normal matrix, so large along what the image hardly constrains.
    pub fn pose_covariance(&self) -> Result<Matrix6<f64>> {
        let mut m = [0.0; 36];
        call("vpMbTracker::getCovarianceMatrix", |e| unsafe {
            sys::vs_tracker_covariance(self.raw.as_ptr(), m.as_mut_ptr(), e)
        })?;
        Ok(matrix6_from_row_major(&m))
    }

    /// Visible model segments at `c_m_o` as (u1, v1, u2, v2) pixels, for overlays.
    pub fn model_segments(&self, width: u32, height: u32, c_m_o: &Pose) -> Result<Vec<[f64; 4]>> {
        const CALL: &str = "vpMbGenericTracker::getModelForDisplay";
        let m = to_row_major(c_m_o);
        let mut count = 0usize;
        call(CALL, |e| unsafe {
            sys::vs_tracker_model_segments(
                self.raw.as_ptr(),
                width,
                height,
                m.as_ptr(),
                std::ptr::null_mut(),
                0,
                &mut count,
                e,
            )
        })?;
        let mut flat = vec![0.0; 4 * count];
        let mut written = 0usize;
        call(CALL, |e| unsafe {
            sys::vs_tracker_model_segments(
                self.raw.as_ptr(),
                width,
                height,
                m.as_ptr(),
                flat.as_mut_ptr(),
                count,
                &mut written,
                e,
            )
        })?;
        Ok(flat.chunks_exact(4).take(written.min(count)).map(|c| [c[0], c[1], c[2], c[3]]).collect())
    }

    /// Faces are tracked once seen at less than `appear` from their normal and dropped past
    /// `disappear` (radians, in [0, π/2]; `None`: unchanged).
    pub fn set_face_angles(&mut self, appear: Option<f64>, disappear: Option<f64>) -> Result<()> {
        const CALL: &str = "vpMbGenericTracker::setAngleAppear";
        let right = std::f64::consts::FRAC_PI_2;
        for (name, value) in [("angle appear", appear), ("angle disappear", disappear)] {
            if let Some(v) = value {
                crate::input::in_range(name, v, 0.0..=right).map_err(|m| VispError::invalid(CALL, m))?;
            }
        }
        call(CALL, |e| unsafe {
            sys::vs_tracker_set_face_angles(
                self.raw.as_ptr(),
                appear.is_some() as i32,
                appear.unwrap_or(0.0),
                disappear.is_some() as i32,
                disappear.unwrap_or(0.0),
                e,
            )
        })
    }

    /// Near and far clipping distances, metres (`None`: unchanged), and clipping at the field of view.
    pub fn set_clipping(&mut self, near: Option<f64>, far: Option<f64>, field_of_view: bool) -> Result<()> {
        const CALL: &str = "vpMbGenericTracker::setClipping";
        for (name, value) in [("near clipping", near), ("far clipping", far)] {
            if let Some(v) = value {
                crate::input::in_range(name, v, 1e-6..=1e6).map_err(|m| VispError::invalid(CALL, m))?;
            }
        }
        if let (Some(n), Some(f)) = (near, far) {
            if n >= f {
                return Err(VispError::invalid(CALL, format!("near clipping {n} m is not below far clipping {f} m")));
            }
        }
        call(CALL, |e| unsafe {
            sys::vs_tracker_set_clipping(
                self.raw.as_ptr(),
                near.is_some() as i32,
                near.unwrap_or(0.0),
                far.is_some() as i32,
                far.unwrap_or(0.0),
                field_of_view as i32,
                e,
            )
        })
    }

    /// Level of detail; kept and applied again to every model loaded later.
    pub fn set_level_of_detail(&mut self, lod: &LevelOfDetail) -> Result<()> {
        const CALL: &str = "vpMbGenericTracker::setLod";
        crate::input::in_range("min line length", lod.min_line_length_px, 0.0..=1e5)
            .and_then(|_| crate::input::in_range("min polygon area", lod.min_polygon_area_px2, 0.0..=1e10))
            .map_err(|m| VispError::invalid(CALL, m))?;
        self.level_of_detail = Some(*lod);
        call(CALL, |e| unsafe {
            sys::vs_tracker_set_lod(
                self.raw.as_ptr(),
                lod.enabled as i32,
                lod.min_line_length_px,
                lod.min_polygon_area_px2,
                e,
            )
        })
    }
}

/// What one frame of [`EdgeTracker::native_replay`] calls, in this order.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ReplayCall {
    /// `initFromPose` at this pose first (the tracker's start).
    pub start: Option<Pose>,
    /// Then `initFromPose` at this pose (a restart from a prediction).
    pub restart: Option<Pose>,
    /// Then `track`, and the pose, projection error and edge count read.
    pub track: bool,
    /// Then `initFromPose` at the pose the track found (a periodic refresh).
    pub refresh: bool,
}

/// What a native ViSP program made of a replay ([`EdgeTracker::native_replay`]).
#[derive(Debug, Clone)]
pub struct NativeReplay {
    /// Wall time of each frame's calls, seconds, from the first frame.
    pub seconds: Vec<f64>,
    /// The native tracker's cMo after each frame's calls.
    pub poses: Vec<Pose>,
    /// Why it stopped before the last frame: ViSP's failure on frame `seconds.len()`.
    pub failure: Option<VispError>,
}

impl EdgeTracker {
    /// A native ViSP program beside this tracker: a plain `vpMbGenericTracker` with this one's
    /// settings (camera, moving edges, face angles, clipping, level of detail, covariance;
    /// projection error on) and model makes on `images[k]` the calls `calls[k]` says, each
    /// frame timed. The edge tracker alone, after [`Self::load_model`].
    pub fn native_replay(&self, images: &[&GrayImage], calls: &[ReplayCall]) -> Result<NativeReplay> {
        const CALL: &str = "vpMbGenericTracker (native replay)";
        if images.len() != calls.len() {
            return Err(VispError::invalid(CALL, format!("{} images for {} calls", images.len(), calls.len())));
        }
        let Some(first) = images.first() else {
            return Ok(NativeReplay { seconds: Vec::new(), poses: Vec::new(), failure: None });
        };
        let size = (first.width(), first.height());
        if let Some(k) = images.iter().position(|i| (i.width(), i.height()) != size) {
            return Err(VispError::invalid(CALL, format!("image {k} is not {}x{} as the first", size.0, size.1)));
        }
        let count = u32::try_from(images.len()).map_err(|_| VispError::invalid(CALL, "too many frames"))?;
        let mut poses = vec![0.0; 32 * images.len()];
        let mut bits = Vec::with_capacity(calls.len());
        for (k, call) in calls.iter().enumerate() {
            for (pose, offset) in [(call.start, 16 * k), (call.restart, 16 * (images.len() + k))] {
                if let Some(pose) = pose {
                    if !is_finite_pose(&pose) {
                        return Err(VispError::invalid(CALL, format!("frame {k}'s pose has a non-finite entry")));
                    }
                    poses[offset..offset + 16].copy_from_slice(&to_row_major(&pose));
                }
            }
            bits.push(
                call.start.map_or(0, |_| sys::VS_REPLAY_START)
                    | call.restart.map_or(0, |_| sys::VS_REPLAY_RESTART)
                    | if call.track { sys::VS_REPLAY_TRACK } else { 0 }
                    | if call.refresh { sys::VS_REPLAY_REFRESH } else { 0 },
            );
        }
        let pointers: Vec<*const u8> = images.iter().map(|i| i.pixels().as_ptr()).collect();
        let mut seconds = vec![0.0; images.len()];
        let mut tracked = vec![0.0; 16 * images.len()];
        let mut replayed = 0u32;
        let outcome = call(CALL, |e| unsafe {
            sys::vs_tracker_native_replay(
                self.raw.as_ptr(),
                size.0,
                size.1,
                pointers.as_ptr(),
                bits.as_ptr(),
                poses.as_ptr(),
                count,
                seconds.as_mut_ptr(),
                tracked.as_mut_ptr(),
                &mut replayed,
                e,
            )
        });
        seconds.truncate(replayed as usize);
        let poses = tracked
            .chunks_exact(16)
            .take(replayed as usize)
            .map(|m| {
                let mut flat = [0.0; 16];
                flat.copy_from_slice(m);
                from_row_major(&flat)
            })
            .collect();
        let failure = match outcome {
            Ok(()) => None,
            Err(e) if e.kind == super::ErrorKind::Tracking || replayed > 0 => Some(e),
            Err(e) => return Err(e),
        };
        Ok(NativeReplay { seconds, poses, failure })
    }
}

impl Drop for EdgeTracker {
    fn drop(&mut self) {
        unsafe { sys::vs_tracker_free(self.raw.as_ptr()) }
    }
}

/// The library file `cblas_dgemv` is bound to in this process: GSL's CBLAS, which keeps no
/// state, when the tracker's link to it took effect (netlib's writes globals on every call).
pub fn cblas_library() -> Result<String> {
    let mut out = [0 as std::ffi::c_char; 512];
    call("dladdr", |e| unsafe { sys::vs_cblas_library(out.as_mut_ptr(), out.len(), e) })?;
    // SAFETY: the shim NUL-terminates within the buffer on success (snprintf).
    Ok(unsafe { std::ffi::CStr::from_ptr(out.as_ptr()) }.to_string_lossy().into_owned())
}

/// The covariance ViSP's trackers compute for `rows` moving edges (their
/// `vpMatrix::computeCovarianceMatrixVVS`, diagonal weights) twice: as this process computes
/// it (the shim's definition, which forms the products with the weights from their diagonal)
/// and as ViSP's own library does, for the check that both are the same to the bit; and whether
/// ViSP's trackers in this process call the shim's definition.
pub fn covariance_vvs_both(
    c_m_o: &Pose,
    error: &[f64],
    interaction: &[[f64; 6]],
    weights: &[f64],
) -> Result<(Matrix6<f64>, Matrix6<f64>, bool)> {
    const CALL: &str = "vpMatrix::computeCovarianceMatrixVVS";
    if error.len() != interaction.len() || error.len() != weights.len() {
        return Err(VispError::invalid(CALL, "error, interaction and weights must have as many rows"));
    }
    let rows = u32::try_from(error.len()).map_err(|_| VispError::invalid(CALL, "too many rows"))?;
    let m = to_row_major(c_m_o);
    let flat: Vec<f64> = interaction.iter().flatten().copied().collect();
    let (mut ours, mut visp, mut replaced) = ([0.0; 36], [0.0; 36], 0);
    call(CALL, |e| unsafe {
        sys::vs_covariance_vvs_both(
            m.as_ptr(),
            error.as_ptr(),
            flat.as_ptr(),
            weights.as_ptr(),
            rows,
            ours.as_mut_ptr(),
            visp.as_mut_ptr(),
            &mut replaced,
            e,
        )
    })?;
    Ok((matrix6_from_row_major(&ours), matrix6_from_row_major(&visp), replaced != 0))
}

/// How [`reference_track`] reads its initial pose.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReferenceInit {
    /// A ViSP `.pos` (translation and θu), through `initFromPose(I, file)`.
    PoseFile,
    /// A 4×4 matrix in text, through `vpHomogeneousMatrix::load`.
    Matrix,
}

/// A camera for [`reference_track`] read by ViSP's `vpXmlParserCamera` (its
/// `perspectiveProjWithDistortion` model, at the first image's size), over the configuration's.
#[derive(Debug, Clone, Copy)]
pub struct ReferenceCamera<'a> {
    pub file: &'a Path,
    /// The camera's `<name>` ("" for a camera without one), as ViSP selects it.
    pub name: &'a str,
}

/// What ViSP's own tracker did on a sequence ([`reference_track`]).
#[derive(Debug, Clone)]
pub struct ReferenceRun {
    /// cMo of each image tracked, from the first.
    pub poses: Vec<Pose>,
    /// Why it stopped before the last image: ViSP's failure on image `poses.len()`.
    pub failure: Option<VispError>,
}

/// ViSP's own edge tracker set up by ViSP's loaders alone (`loadConfigFile`, `loadModel`,
/// `vpImageIo::read`, `initFromPose`), started on the first image and tracking every image, the
/// first included, until the last or ViSP's first failure. What `cservo track` is tested against.
pub fn reference_track(
    config: &Path,
    camera: Option<ReferenceCamera>,
    model: &Path,
    init: &Path,
    init_kind: ReferenceInit,
    images: &[std::path::PathBuf],
) -> Result<ReferenceRun> {
    const CALL: &str = "vpMbGenericTracker (ViSP's loaders)";
    let config = path_string(CALL, config)?;
    let camera_file = camera.map(|c| path_string(CALL, c.file)).transpose()?;
    let camera_name = camera
        .map(|c| std::ffi::CString::new(c.name).map_err(|_| VispError::invalid(CALL, "camera name holds a NUL")))
        .transpose()?;
    let model = path_string(CALL, model)?;
    let init = path_string(CALL, init)?;
    let names = images.iter().map(|p| path_string(CALL, p)).collect::<Result<Vec<_>>>()?;
    let pointers: Vec<*const std::os::raw::c_char> = names.iter().map(|n| n.as_ptr()).collect();
    let count = u32::try_from(pointers.len()).map_err(|_| VispError::invalid(CALL, "too many images"))?;
    let mut poses = vec![0.0; 16 * pointers.len()];
    let mut tracked = 0u32;
    let outcome = call(CALL, |e| unsafe {
        sys::vs_reference_track(
            config.as_ptr(),
            camera_file.as_ref().map_or(std::ptr::null(), |c| c.as_ptr()),
            camera_name.as_ref().map_or(std::ptr::null(), |c| c.as_ptr()),
            model.as_ptr(),
            init.as_ptr(),
            i32::from(init_kind == ReferenceInit::Matrix),
            pointers.as_ptr(),
            count,
            poses.as_mut_ptr(),
            &mut tracked,
            e,
        )
    });
    let failure = match outcome {
        Ok(()) => None,
        Err(e) if tracked > 0 => Some(e),
        Err(e) => return Err(e),
    };
    let poses = poses
        .chunks_exact(16)
        .take(tracked as usize)
        .map(|m| {
            let mut flat = [0.0; 16];
            flat.copy_from_slice(m);
            from_row_major(&flat)
        })
        .collect();
    Ok(ReferenceRun { poses, failure })
}
