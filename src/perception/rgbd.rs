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
}
