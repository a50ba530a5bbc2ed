//! The landmark carried by the eye-in-hand camera (§V, Fig. 10a): a plate with a grid of 30 dots
//! and an AprilTag (tag36h11) that identifies it and gives a first pose.
//!
//! Frame o2: origin at the centre of the dot grid, on the plate; x to the right and y down as the
//! eye-to-hand camera sees the plate; z into the plate (ViSP's target convention), so a camera
//! facing the plate has its optical axis along +z.

use crate::input::{in_range, readable};
use nalgebra::{Vector2, Vector3};
use std::ops::RangeInclusive;

/// Dots per row or per column accepted.
pub const DOT_GRID_SIDE_RANGE: RangeInclusive<usize> = 1..=100;
/// Lengths on the plate accepted (spacing, radius, tag size, plate corners), metres.
pub const PLATE_LENGTH_RANGE_M: RangeInclusive<f64> = 1e-4..=10.0;
/// Highest tag id of the tag36h11 family (587 codes).
pub const MAX_TAG36H11_ID: u32 = 586;

/// Plate, dots and tag in the landmark frame o2 (metres).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LandmarkLayout {
    /// Grid of dots: columns along x, rows along y, centred on the origin.
    pub dot_columns: usize,
    pub dot_rows: usize,
    /// Distance between neighbouring dot centres.
    pub dot_spacing: f64,
    pub dot_radius: f64,
    /// AprilTag tag36h11 id.
    pub tag_id: u32,
    /// Side of the tag's black square (what AprilTag calls the tag size).
    pub tag_size: f64,
    /// Centre of the tag on the plate (x, y).
    pub tag_centre: [f64; 2],
    /// Plate rectangle (x_min, y_min, x_max, y_max).
    pub plate: [f64; 4],
}

impl LandmarkLayout {
    /// Dot centres, row by row (row 0 first, columns left to right).
    pub fn dots(&self) -> Vec<Vector3<f64>> {
        let x0 = -0.5 * (self.dot_columns as f64 - 1.0) * self.dot_spacing;
        let y0 = -0.5 * (self.dot_rows as f64 - 1.0) * self.dot_spacing;
        (0..self.dot_rows)
            .flat_map(|r| (0..self.dot_columns).map(move |c| (r, c)))
            .map(|(r, c)| Vector3::new(x0 + c as f64 * self.dot_spacing, y0 + r as f64 * self.dot_spacing, 0.0))
            .collect()
    }

    /// Corners of the tag's black square in AprilTag's detection order: (−s, +s), (+s, +s),
    /// (+s, −s), (−s, −s) about the centre, x right and y down (bottom-left first,
    /// counter-clockwise as seen in the image).
    pub fn tag_corners(&self) -> [Vector3<f64>; 4] {
        let s = 0.5 * self.tag_size;
        let [cx, cy] = self.tag_centre;
        [(-s, s), (s, s), (s, -s), (-s, -s)].map(|(x, y)| Vector3::new(cx + x, cy + y, 0.0))
    }

    /// Position on the plate of the top-left corner of tag cell (column, row), the tag being
    /// `total_width` cells wide of which the central `width_at_border` form the black square.
    pub fn tag_cell_origin(&self, total_width: u32, width_at_border: u32, column: u32, row: u32) -> Vector2<f64> {
        let cell = self.tag_size / width_at_border as f64;
        let half = 0.5 * total_width as f64 * cell;
        Vector2::new(self.tag_centre[0] - half + column as f64 * cell, self.tag_centre[1] - half + row as f64 * cell)
    }

    /// Plate corners, counter-clockwise seen from the front (from −z): the plate faces −z.
    pub fn plate_corners(&self) -> [Vector3<f64>; 4] {
        let [x0, y0, x1, y1] = self.plate;
        [Vector3::new(x0, y0, 0.0), Vector3::new(x0, y1, 0.0), Vector3::new(x1, y1, 0.0), Vector3::new(x1, y0, 0.0)]
    }

    /// Checks sizes and that dots and tag lie on the plate; the error names the field (`dot_columns`, ...).
    pub fn validate(&self) -> Result<(), (String, String)> {
        let field = |name: &str, message: String| (name.to_owned(), message);
        let positive =
            [("dot_spacing", self.dot_spacing), ("dot_radius", self.dot_radius), ("tag_size", self.tag_size)];
        for (name, value) in positive {
            in_range(name, value, PLATE_LENGTH_RANGE_M).map_err(|m| field(name, format!("{m} m")))?;
        }
        for (name, value) in [("dot_columns", self.dot_columns), ("dot_rows", self.dot_rows)] {
            if !DOT_GRID_SIDE_RANGE.contains(&value) {
                return Err(field(
                    name,
                    format!(
                        "{value} is outside the allowed range {}..={}",
                        DOT_GRID_SIDE_RANGE.start(),
                        DOT_GRID_SIDE_RANGE.end()
                    ),
                ));
            }
        }
        if self.tag_id > MAX_TAG36H11_ID {
            return Err(field("tag_id", format!("{} is outside the tag36h11 ids 0..={MAX_TAG36H11_ID}", self.tag_id)));
        }
        let limit = *PLATE_LENGTH_RANGE_M.end();
        for (name, values) in [("plate", &self.plate[..]), ("tag_centre", &self.tag_centre[..])] {
            if let Some(v) = values.iter().find(|v| !(v.is_finite() && v.abs() <= limit)) {
                return Err(field(name, format!("{} m is outside [-{limit}, {limit}]", readable(*v))));
            }
        }
        if 2.0 * self.dot_radius >= self.dot_spacing {
            return Err(field(
                "dot_radius",
                format!("{} makes neighbouring dots touch (spacing {})", self.dot_radius, self.dot_spacing),
            ));
        }
        let [x0, y0, x1, y1] = self.plate;
        if !(x0 < x1 && y0 < y1) {
            return Err(field("plate", format!("{:?} is not (x_min, y_min, x_max, y_max)", self.plate)));
        }
        let on_plate = |x: f64, y: f64| x >= x0 && x <= x1 && y >= y0 && y <= y1;
        for d in self.dots() {
            if !on_plate(d.x - self.dot_radius, d.y - self.dot_radius)
                || !on_plate(d.x + self.dot_radius, d.y + self.dot_radius)
            {
                return Err(field("plate", format!("{:?} does not hold the dot at ({}, {})", self.plate, d.x, d.y)));
            }
        }
        // The tag with its one-cell white margin (tag36h11: 10 cells for an 8-cell black square).
        let margin = 0.5 * self.tag_size * 10.0 / 8.0;
        let [cx, cy] = self.tag_centre;
        if !on_plate(cx - margin, cy - margin) || !on_plate(cx + margin, cy + margin) {
            return Err(field(
                "plate",
                format!("{:?} does not hold the tag at {:?} with its white margin", self.plate, self.tag_centre),
            ));
        }
        let overlaps = self
            .dots()
            .iter()
            .any(|d| (d.x - cx).abs() < margin + self.dot_radius && (d.y - cy).abs() < margin + self.dot_radius);
        if overlaps {
            return Err(field("tag_centre", format!("{:?} puts the tag over dots", self.tag_centre)));
        }
        Ok(())
    }
}
