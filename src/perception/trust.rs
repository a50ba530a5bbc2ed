//! When each sensor's measurement is trusted: the thresholds of the eye-in-hand tracker (and
//! which tracker it is) and of the landmark. On their own so that ideal perception, the
//! experiment's settings and the campaign, which name them, build without ViSP.

/// When a tracked pose is trusted.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TrackingHealth {
    /// Largest mean angle between model edges and image gradients, degrees.
    pub max_projection_error_deg: f64,
    /// Fewest moving-edge features the pose may rest on.
    pub min_edge_features: u32,
    /// Share of the model's nodes that may project outside the image before the object counts
    /// as leaving the field of view (the edge tracker itself holds on to the visible part); 0:
    /// none may.
    pub max_outside_fraction: f64,
    /// Restart the moving edges from the tracked pose every this many frames (0: never). On
    /// long sequences ViSP's edge tracker keeps adding sites, more and more of them on wrong
    /// gradients, and its pose drifts; a restart from its own estimate (no truth involved)
    /// sheds them.
    pub refresh_every: u32,
}

impl Default for TrackingHealth {
    fn default() -> Self {
        TrackingHealth {
            max_projection_error_deg: 30.0,
            min_edge_features: 20,
            max_outside_fraction: 0.25,
            refresh_every: 0,
        }
    }
}

impl TrackingHealth {
    /// Why the object counts as out of view when `outside` of `nodes` nodes are outside the image.
    pub fn out_of_view(&self, outside: usize, nodes: usize) -> Option<String> {
        (nodes > 0 && outside > 0 && outside as f64 >= self.max_outside_fraction * nodes as f64)
            .then(|| format!("{outside} of {nodes} model nodes outside the image"))
    }
}

/// When a landmark measurement is trusted.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LandmarkQuality {
    /// Largest RMS distance between the dots found and the dots reprojected at the pose, pixels.
    pub max_rms_px: f64,
    /// A dot whose rim comes closer than this to the image border is not trusted, pixels.
    pub border_margin_px: f64,
    /// Largest distance between a dot found at initialization and its tag-based prediction,
    /// as a share of the dot's radius in the image.
    pub max_init_offset: f64,
    /// How ellipse-like a dot must be for `vpDot2`, in [0, 1]. A dot of a few tens of pixels
    /// fails ViSP's default 0.65 on its pixel staircase now and then, and `vpDot2` then takes
    /// another blob of its search window that passes: a neighbour.
    pub dot_shape_precision: f64,
}

impl Default for LandmarkQuality {
    fn default() -> Self {
        LandmarkQuality { max_rms_px: 0.5, border_margin_px: 2.0, max_init_offset: 0.5, dot_shape_precision: 0.5 }
    }
}

/// Which of ViSP's model-based trackers follows the object.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "visp", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum TrackerKind {
    /// The edge tracker (`EDGE_TRACKER`): model edges against image gradients.
    Edge,
    /// The edge + KLT hybrid (`EDGE_TRACKER | KLT_TRACKER`): also corners tracked inside the
    /// faces, for textured objects.
    Hybrid,
}
