//! An RGB-D eye-in-hand camera (this project's addition, not the paper's): the depth image
//! beside the grey one, and the depth features ViSP's tracker fuses with the edges.

use crate::render::depth::DepthNoise;
use crate::visp::DepthFeatures;

/// The eye-in-hand camera also measures depth, aligned with its grey image.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RgbdSettings {
    pub features: DepthFeatures,
    /// `None`: the exact depth of each pixel centre.
    pub noise: Option<DepthNoise>,
    /// Faces are tracked up to these angles from their normal (appear, disappear; degrees),
    /// over the tracker file's. Seen near-frontally, the top face's plane leaves free the roll
    /// about its normal, which its edges then fix alone, beside the side faces' slivers; the
    /// slivers' own planes and edges, tracked further, fix it. 80° / 85°: on the campaign's hard
    /// pairs, 88° loses frames (too few good moving edges, projection error above the
    /// health check's), 75° leaves the roll 0.56° off on a goal view.
    pub face_angles_deg: (f64, f64),
}

impl Default for RgbdSettings {
    /// [`DepthFeatures::default`], exact depth, faces to 80° / 85°.
    fn default() -> Self {
        RgbdSettings { features: DepthFeatures::default(), noise: None, face_angles_deg: (80.0, 85.0) }
    }
}
