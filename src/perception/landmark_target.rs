//! The landmark target file (TOML): which AprilTag identifies the target, and the optional grid
//! of dots the pose is measured on. `data/targets/paper_landmark.toml`, the experiment's landmark,
//! is the default of `cservo landmark`.
//!
//! Frame o2, the target's: x right and y down as a camera facing the target sees it, z into the
//! target (ViSP's convention for its tags with `setZAlignedWithCameraAxis(true)`). Lengths in
//! metres.
//!
//! ```toml
//! [tag]
//! family = "tag36h11"    # tag16h5 tag25h9 tag36h11 tagCircle21h7 tagCircle49h12 tagCustom48h12
//!                        # tagStandard41h12 tagStandard52h13
//! id = 3
//! size = 0.06            # side of the square whose corners AprilTag detects
//! centre = [-0.115, 0.0] # optional, [0, 0] when absent
//!
//! [dots]                 # optional: without it the pose comes from the tag's corners
//! columns = 6            # along x
//! rows = 5               # along y
//! spacing = 0.025        # between neighbouring centres
//! offset = [0.0, 0.0]    # the grid's centre, optional
//! diameter = 0.010
//! ```

use crate::input::{in_range, readable, TomlKind};
use crate::visp::AprilTagFamily;
use crate::world::landmark::{LandmarkLayout, DOT_GRID_SIDE_RANGE, PLATE_LENGTH_RANGE_M};
use nalgebra::Vector3;
use std::ops::RangeInclusive;
use std::path::{Path, PathBuf};

/// Dots per row or column of a target's grid: a line of dots gives no pose.
pub const TARGET_GRID_SIDE_RANGE: RangeInclusive<usize> = 2..=*DOT_GRID_SIDE_RANGE.end();

/// A landmark target: its tag and, when it has one, its dot grid.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LandmarkTarget {
    pub tag: TargetTag,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dots: Option<DotGrid>,
}

#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetTag {
    /// libapriltag's name (`tag36h11`, ...); an unknown one is refused with the list.
    pub family: AprilTagFamily,
    pub id: u32,
    /// Side of the square whose corners AprilTag detects, metres.
    pub size: f64,
    /// The tag's centre in the target frame (x, y), metres.
    #[serde(default)]
    pub centre: [f64; 2],
}

#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DotGrid {
    pub columns: usize,
    pub rows: usize,
    /// Distance between neighbouring dot centres, metres.
    pub spacing: f64,
    /// The grid's centre in the target frame (x, y), metres.
    #[serde(default)]
    pub offset: [f64; 2],
    pub diameter: f64,
}

impl DotGrid {
    /// Dot centres, row by row (row 0 first, columns left to right).
    pub fn centres(&self) -> Vec<Vector3<f64>> {
        let x0 = self.offset[0] - 0.5 * (self.columns as f64 - 1.0) * self.spacing;
        let y0 = self.offset[1] - 0.5 * (self.rows as f64 - 1.0) * self.spacing;
        (0..self.rows)
            .flat_map(|r| (0..self.columns).map(move |c| (r, c)))
            .map(|(r, c)| Vector3::new(x0 + c as f64 * self.spacing, y0 + r as f64 * self.spacing, 0.0))
            .collect()
    }
}

#[derive(Debug, thiserror::Error)]
pub enum TargetError {
    #[error("target {path}: {message}")]
    Read { path: String, message: String },
    #[error("target {path}: field `{field}`: {message}")]
    Field { path: String, field: String, message: String },
}

impl LandmarkTarget {
    /// The target of a scenario's `[landmark.layout]` (its dot grid centred on the origin).
    pub fn from_layout(layout: &LandmarkLayout) -> Self {
        LandmarkTarget {
            tag: TargetTag {
                family: AprilTagFamily::Tag36h11,
                id: layout.tag_id,
                size: layout.tag_size,
                centre: layout.tag_centre,
            },
            dots: Some(DotGrid {
                columns: layout.dot_columns,
                rows: layout.dot_rows,
                spacing: layout.dot_spacing,
                offset: [0.0, 0.0],
                diameter: 2.0 * layout.dot_radius,
            }),
        }
    }

    /// Parses and validates a target file's text; `origin` names it in the error, which names
    /// the field at fault.
    pub fn parse(text: &str, origin: &str) -> Result<Self, TargetError> {
        let target: LandmarkTarget = toml::from_str(text)
            .map_err(|e| TargetError::Read { path: origin.to_owned(), message: TomlKind::Target.explain(text, e) })?;
        target.validate().map_err(|(field, message)| TargetError::Field { path: origin.to_owned(), field, message })?;
        Ok(target)
    }

    pub fn read(path: &Path) -> Result<Self, TargetError> {
        let shown = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| TargetError::Read { path: shown.clone(), message: e.to_string() })?;
        Self::parse(&text, &shown)
    }

    /// Corners of the tag's detected square in AprilTag's detection order: (−s, +s), (+s, +s),
    /// (+s, −s), (−s, −s) about the centre (bottom-left first, counter-clockwise in the image).
    pub fn tag_corners(&self) -> [Vector3<f64>; 4] {
        let s = 0.5 * self.tag.size;
        let [cx, cy] = self.tag.centre;
        [(-s, s), (s, s), (s, -s), (-s, -s)].map(|(x, y)| Vector3::new(cx + x, cy + y, 0.0))
    }

    /// Checks every field against its allowed range, and that no dot lies on the tag.
    pub fn validate(&self) -> Result<(), (String, String)> {
        let field = |name: &str, message: String| (name.to_owned(), message);
        let family = self.tag.family;
        if self.tag.id >= family.code_count() {
            let last = family.code_count() - 1;
            return Err(field("tag.id", format!("{} is outside the {family} ids 0..={last}", self.tag.id)));
        }
        let metres = |name: &str, value: f64| {
            in_range(name, value, PLATE_LENGTH_RANGE_M).map_err(|m| field(name, format!("{m} m")))
        };
        metres("tag.size", self.tag.size)?;
        let limit = *PLATE_LENGTH_RANGE_M.end();
        let within = |name: &str, values: &[f64; 2]| match values.iter().find(|v| !(v.is_finite() && v.abs() <= limit))
        {
            Some(v) => Err(field(name, format!("{} m is outside [-{limit}, {limit}]", readable(*v)))),
            None => Ok(()),
        };
        within("tag.centre", &self.tag.centre)?;
        let Some(dots) = &self.dots else { return Ok(()) };
        for (name, value) in [("dots.columns", dots.columns), ("dots.rows", dots.rows)] {
            if !TARGET_GRID_SIDE_RANGE.contains(&value) {
                return Err(field(
                    name,
                    format!(
                        "{value} is outside the allowed range {}..={} (a pose needs a grid, not a line)",
                        TARGET_GRID_SIDE_RANGE.start(),
                        TARGET_GRID_SIDE_RANGE.end()
                    ),
                ));
            }
        }
        metres("dots.spacing", dots.spacing)?;
        metres("dots.diameter", dots.diameter)?;
        within("dots.offset", &dots.offset)?;
        if dots.diameter >= dots.spacing {
            return Err(field(
                "dots.diameter",
                format!("{} m makes neighbouring dots touch (spacing {} m)", dots.diameter, dots.spacing),
            ));
        }
        // The tag with its white margin must stay clear of every dot.
        let (detected, whole) = family.cells();
        let half = 0.5 * self.tag.size * f64::from(whole) / f64::from(detected);
        let radius = 0.5 * dots.diameter;
        let [cx, cy] = self.tag.centre;
        if let Some(d) =
            dots.centres().iter().find(|d| (d.x - cx).abs() < half + radius && (d.y - cy).abs() < half + radius)
        {
            return Err(field(
                "dots",
                format!(
                    "the dot at ({:.4}, {:.4}) m lies on the tag (centre {:?} m, {:.4} m across with its margin)",
                    d.x,
                    d.y,
                    self.tag.centre,
                    2.0 * half
                ),
            ));
        }
        Ok(())
    }
}

/// Where a run's target comes from, as its summary states it.
#[derive(Debug, Clone, PartialEq)]
pub enum TargetSource {
    /// The embedded default (`data/targets/paper_landmark.toml`).
    Default,
    /// A target file (`--target`).
    File(PathBuf),
    /// A scenario's `[landmark.layout]` (`--scenario`).
    Scenario(PathBuf),
}

impl std::fmt::Display for TargetSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TargetSource::Default => f.write_str("the default target (data/targets/paper_landmark.toml)"),
            TargetSource::File(path) => write!(f, "target {}", path.display()),
            TargetSource::Scenario(path) => write!(f, "the landmark layout of scenario {}", path.display()),
        }
    }
}
