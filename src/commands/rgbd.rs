//! The RGB-D eye-in-hand camera's options (this project's addition, not the paper's), shared by
//! the commands that run with images.

use super::run_control;
use crate::input::comma_separated;
use crate::perception::rgbd::{EdgeSampling, RgbdSettings};
use crate::render::depth::DepthNoise;
use crate::visp::{DepthFeatures, MovingEdgeSettings};

/// The eye-in-hand camera with images and the edge tracker, unless --eye-in-hand-depth says
/// otherwise (this project's addition): depth-normal features beside the edges.
pub const DEFAULT_IMAGES_DEPTH: DepthChoice = DepthChoice::Normal;

/// Which of ViSP's depth features join the edges.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum DepthChoice {
    /// Grey images alone, as the paper's camera.
    Off,
    /// Depth-normal features: one plane a visible face.
    Normal,
    /// Dense depth: point-to-plane distances of the sampled pixels.
    Dense,
    /// Both.
    NormalDense,
}

impl DepthChoice {
    pub fn name(self) -> &'static str {
        match self {
            DepthChoice::Off => "off",
            DepthChoice::Normal => "normal",
            DepthChoice::Dense => "dense",
            DepthChoice::NormalDense => "normal-dense",
        }
    }
}

#[derive(Debug, Clone, clap::Args)]
pub struct DepthArgs {
    /// This project's addition, not the paper's: with images, the eye-in-hand camera is an
    /// RGB-D camera, its depth image (exact at each pixel centre, or noisy with
    /// --depth-noise) aligned with the grey one, and ViSP's generic tracker fuses depth features
    /// with the edges (`normal`: a plane a face, `dense`: point-to-plane distances, or both):
    /// the depth fixes the tilt of a face seen near-frontally, which edges fix only to second
    /// order. Default with images and the edge tracker: `normal` (with --object-fusion on, the
    /// configuration that measured best on §V-F's campaign: docs/campaign.md); `off`: grey
    /// images alone, the paper's camera.
    #[arg(long, value_enum, value_name = "off|normal|dense|normal-dense")]
    pub eye_in_hand_depth: Option<DepthChoice>,
    /// With --eye-in-hand-depth: Gaussian depth noise of σ MM millimetres at 0.5 m, growing
    /// with Z² (a structured-light sensor's model), seeded; 0: exact depth.
    #[arg(long, value_name = "MM", default_value_t = 0.0)]
    pub depth_noise: f64,
    /// With --eye-in-hand-depth: the weights of the edge, depth-normal and dense depth
    /// features in ViSP's pose estimation (`setFeatureFactors`), default 1,1,1.
    #[arg(long, value_name = "E,N,D", value_parser = parse_factors)]
    pub depth_factors: Option<(f64, f64, f64)>,
    /// With --eye-in-hand-depth: the least share of moving edges found for a frame to be
    /// tracked (ViSP's `setGoodMovingEdgesRatioThreshold`; ViSP's default 0.4).
    #[arg(long, value_name = "RATIO")]
    pub good_edge_ratio: Option<f64>,
    /// With --eye-in-hand-depth: faces are tracked up to these angles from their normal
    /// (appear, disappear; degrees) instead of the tracker file's (70,75 for the hexagon).
    #[arg(long, value_name = "APPEAR,DISAPPEAR", value_parser = parse_angles)]
    pub depth_face_angles: Option<(f64, f64)>,
    /// With --eye-in-hand-depth: the sampling steps of the depth-normal and dense depth
    /// features, pixels. Default 8,4 (this project's tuning, docs/campaign.md); ViSP's castel
    /// example (`chateau_depth.xml`) samples 2,4.
    #[arg(long, value_name = "NORMAL,DENSE", value_parser = parse_steps)]
    pub depth_steps: Option<(u32, u32)>,
    /// With --eye-in-hand-depth: the moving edges sampled every STEP pixels and searched over
    /// ±RANGE pixels, instead of the tracker file's `<sample><step>` and `<range><tracking>`
    /// (4 and 7 for the hexagon). Default 12,5 (this project's tuning: with the depth holding
    /// each face's plane, a third of the sites, at the same accuracy on §V-F's campaign:
    /// docs/campaign.md); `file`: the file's.
    #[arg(long, value_name = "STEP,RANGE|file", value_parser = parse_edges)]
    pub depth_edges: Option<EdgeChoice>,
}

/// The RGB-D camera's depth sampling unless --depth-steps says otherwise (normal, dense; px).
pub const DEFAULT_DEPTH_STEPS_PX: (u32, u32) = (8, 4);
/// Its moving edges' sampling unless --depth-edges says otherwise.
pub const DEFAULT_DEPTH_EDGES: EdgeSampling = EdgeSampling { sample_step_px: 12.0, range_px: 5 };

/// --depth-edges: a sampling, or the tracker file's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EdgeChoice {
    File,
    Sampling(EdgeSampling),
}

fn parse_edges(text: &str) -> Result<EdgeChoice, String> {
    if text.trim() == "file" {
        return Ok(EdgeChoice::File);
    }
    let expected = || {
        format!(
            "`{text}`: expected STEP,RANGE (a sample step in [{}, {}] px and a whole search range in {}..={} px) or `file`",
            MovingEdgeSettings::SAMPLE_STEP_RANGE_PX.start(),
            MovingEdgeSettings::SAMPLE_STEP_RANGE_PX.end(),
            MovingEdgeSettings::SEARCH_RANGE_PX.start(),
            MovingEdgeSettings::SEARCH_RANGE_PX.end()
        )
    };
    let (step, range) = text.split_once(',').ok_or_else(expected)?;
    let sample_step_px =
        step.trim().parse::<f64>().ok().filter(|s| MovingEdgeSettings::SAMPLE_STEP_RANGE_PX.contains(s));
    let range_px = range.trim().parse::<u32>().ok().filter(|r| MovingEdgeSettings::SEARCH_RANGE_PX.contains(r));
    match (sample_step_px, range_px) {
        (Some(sample_step_px), Some(range_px)) => Ok(EdgeChoice::Sampling(EdgeSampling { sample_step_px, range_px })),
        _ => Err(expected()),
    }
}

fn parse_steps(text: &str) -> Result<(u32, u32), String> {
    let range = DepthFeatures::STEP_RANGE_PX;
    let numbers = comma_separated::<u32>(text, |v| range.contains(v)).ok_or_else(|| {
        format!("`{text}`: expected two steps NORMAL,DENSE in pixels, {}..={}", range.start(), range.end())
    })?;
    match numbers.as_slice() {
        [normal, dense] => Ok((*normal, *dense)),
        _ => Err(format!("`{text}`: expected two steps NORMAL,DENSE")),
    }
}

fn parse_angles(text: &str) -> Result<(f64, f64), String> {
    let numbers = comma_separated::<f64>(text, |v| (0.0..=90.0).contains(v))
        .ok_or_else(|| format!("`{text}`: expected two angles APPEAR,DISAPPEAR in [0, 90] degrees"))?;
    match numbers.as_slice() {
        [appear, disappear] if appear <= disappear => Ok((*appear, *disappear)),
        _ => Err(format!("`{text}`: expected two angles APPEAR <= DISAPPEAR")),
    }
}

fn parse_factors(text: &str) -> Result<(f64, f64, f64), String> {
    let numbers = comma_separated::<f64>(text, |v| v.is_finite() && *v >= 0.0)
        .ok_or_else(|| format!("`{text}`: expected three non-negative weights E,N,D"))?;
    match numbers.as_slice() {
        [e, n, d] => Ok((*e, *n, *d)),
        _ => Err(format!("`{text}`: expected three weights E,N,D")),
    }
}

impl DepthArgs {
    /// The RGB-D settings of a run (`None`: grey images alone), checked; `images` says the run
    /// renders, `hybrid` that it uses the edge + KLT tracker (not combined with depth).
    pub fn settings(&self, images: bool, hybrid: bool) -> Result<Option<RgbdSettings>, String> {
        if !(self.depth_noise.is_finite() && self.depth_noise >= 0.0) {
            return Err(format!("--depth-noise {}: expected a non-negative σ in millimetres", self.depth_noise));
        }
        let (normal, dense) = match self.choice(images, hybrid) {
            DepthChoice::Off => return Ok(None),
            DepthChoice::Normal => (true, false),
            DepthChoice::Dense => (false, true),
            DepthChoice::NormalDense => (true, true),
        };
        if !images {
            return Ok(None);
        }
        if hybrid {
            return Err("--eye-in-hand-depth and --tracker hybrid are not combined: choose one".to_owned());
        }
        let (edge_factor, normal_factor, dense_factor) = self.depth_factors.unwrap_or((1.0, 1.0, 1.0));
        let mut features =
            DepthFeatures { normal, dense, edge_factor, normal_factor, dense_factor, ..DepthFeatures::default() };
        if let Some(ratio) = self.good_edge_ratio {
            features.good_edge_ratio = ratio;
        }
        (features.normal_step, features.dense_step) = self.depth_steps.unwrap_or(DEFAULT_DEPTH_STEPS_PX);
        features.check().map_err(|m| format!("--eye-in-hand-depth: {m}"))?;
        let noise = (self.depth_noise > 0.0)
            .then(|| DepthNoise { sigma_at_half_metre: self.depth_noise * 1e-3, ..DepthNoise::default() });
        Ok(Some(RgbdSettings {
            features,
            noise,
            face_angles_deg: self.depth_face_angles,
            edge_sampling: match self.depth_edges.unwrap_or(EdgeChoice::Sampling(DEFAULT_DEPTH_EDGES)) {
                EdgeChoice::File => None,
                EdgeChoice::Sampling(sampling) => Some(sampling),
            },
        }))
    }

    /// The depth features asked for, or the default: [`DEFAULT_IMAGES_DEPTH`] with images and
    /// the edge tracker, none otherwise (ideal perception has no camera; the hybrid is not
    /// combined with depth).
    pub fn choice(&self, images: bool, hybrid: bool) -> DepthChoice {
        self.eye_in_hand_depth.unwrap_or(if images && !hybrid { DEFAULT_IMAGES_DEPTH } else { DepthChoice::Off })
    }

    /// Warnings for the options that have no effect in this run.
    pub fn warn_unused(&self, images: bool, hybrid: bool) {
        if self.eye_in_hand_depth.is_some_and(|d| d != DepthChoice::Off) && !images {
            run_control::warn("--eye-in-hand-depth has no effect with --perception ideal: no tracker runs");
        }
        let tuned = self.depth_noise > 0.0
            || self.depth_factors.is_some()
            || self.depth_steps.is_some()
            || self.depth_edges.is_some();
        if self.choice(images, hybrid) == DepthChoice::Off && tuned {
            run_control::warn(
                "--depth-noise, --depth-factors, --depth-steps and --depth-edges have no effect with --eye-in-hand-depth off",
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edge_sampling_and_depth_steps_are_read_and_checked() {
        assert_eq!(parse_edges("file"), Ok(EdgeChoice::File));
        assert_eq!(parse_edges(" 12, 5"), Ok(EdgeChoice::Sampling(EdgeSampling { sample_step_px: 12.0, range_px: 5 })));
        for bad in ["12", "0.1,5", "12,0", "12,101", "12,5.5", "nan,5", "12,5,1"] {
            let message = parse_edges(bad).expect_err(bad);
            assert!(message.contains(bad) && message.contains("STEP,RANGE"), "{message}");
        }
        assert_eq!(parse_steps("8,4"), Ok((8, 4)));
        for bad in ["8", "0,4", "8,65", "8,4,2", "a,4"] {
            let message = parse_steps(bad).expect_err(bad);
            assert!(message.contains(bad), "{message}");
        }
    }
}
