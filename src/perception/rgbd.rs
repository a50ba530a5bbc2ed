//! An RGB-D eye-in-hand camera (this project's addition, not the paper's): the depth image
//! beside the grey one, and the depth features ViSP's tracker fuses with the edges.

use crate::render::depth::DepthNoise;
use crate::visp::DepthFeatures;

/// The eye-in-hand camera also measures depth, aligned with its grey image.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RgbdSettings {
    pub features: DepthFeatures,
    /// `None`: the exact depth of each pixel centre.
    pub noise: Option<DepthNoise>,
    /// Faces are tracked up to these angles from their normal (appear, disappear; degrees)
    /// instead of the tracker file's; `None`: the file's. Measured on §V-F's campaign (starts
    /// 0–4, all 495 pairs): with the file's 70° / 75°, no start is lost; with 80° / 85°, the 12
    /// pairs from start 3 lose the tracker within 65 iterations (projection error above the
    /// health check's), its side faces' slivers then tracked at grazing angles.
    pub face_angles_deg: Option<(f64, f64)>,
    /// The moving edges' sampling instead of the tracker file's; `None`: the file's.
    pub edge_sampling: Option<EdgeSampling>,
}

/// With the depth holding each face's plane, the edges need fewer sites and, with the tracker
/// started from a predicted pose, a shorter search.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EdgeSampling {
    /// Distance between sites along an edge (`<sample><step>`), pixels.
    pub sample_step_px: f64,
    /// Search range along the normal (`<range><tracking>`), pixels.
    pub range_px: u32,
}
