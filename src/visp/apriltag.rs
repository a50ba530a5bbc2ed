//! AprilTag over Debian's libapriltag 3.3 through `apriltag-sys`: an owned detector of one of
//! the eight families the library ships, and a family's code bits (for rendering tags).
//!
//! Only fields whose layout is the same in the crate's 3.4.5 headers and Debian's 3.3 are read
//! (detection id, hamming, margin, corners, centre; family codes and bit positions). The
//! homography (`matd_t`) differs between the two and is never touched: poses come from the
//! corners through `vpPose`.

use crate::image::GrayImage;
use apriltag_sys as sys;
use nalgebra::Vector2;
use std::ops::RangeInclusive;
use std::ptr::NonNull;

#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum AprilTagError {
    #[error("apriltag: {call} returned null")]
    Null { call: &'static str },
    #[error("apriltag: tag id {id} is not in {family} ({count} codes)")]
    NoSuchTag { family: &'static str, id: u32, count: u32 },
    #[error(
        "apriltag: image of {width}x{height} pixels: the detector needs {min}..={max} pixels on each side \
         (at quad_decimate {decimate})"
    )]
    ImageSize { width: u32, height: u32, min: u32, max: u32, decimate: String },
    #[error("apriltag: detector setting {field} = {value} is outside {allowed}")]
    Setting { field: &'static str, value: String, allowed: &'static str },
}

/// The tag families libapriltag ships (`tag36h10` aside: `apriltag-sys` does not bind it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum AprilTagFamily {
    #[serde(rename = "tag16h5")]
    Tag16h5,
    #[serde(rename = "tag25h9")]
    Tag25h9,
    #[serde(rename = "tag36h11")]
    Tag36h11,
    #[serde(rename = "tagCircle21h7")]
    TagCircle21h7,
    #[serde(rename = "tagCircle49h12")]
    TagCircle49h12,
    #[serde(rename = "tagCustom48h12")]
    TagCustom48h12,
    #[serde(rename = "tagStandard41h12")]
    TagStandard41h12,
    #[serde(rename = "tagStandard52h13")]
    TagStandard52h13,
}

impl AprilTagFamily {
    pub const ALL: [AprilTagFamily; 8] = [
        AprilTagFamily::Tag16h5,
        AprilTagFamily::Tag25h9,
        AprilTagFamily::Tag36h11,
        AprilTagFamily::TagCircle21h7,
        AprilTagFamily::TagCircle49h12,
        AprilTagFamily::TagCustom48h12,
        AprilTagFamily::TagStandard41h12,
        AprilTagFamily::TagStandard52h13,
    ];

    /// libapriltag's name of the family.
    pub fn name(self) -> &'static str {
        match self {
            AprilTagFamily::Tag16h5 => "tag16h5",
            AprilTagFamily::Tag25h9 => "tag25h9",
            AprilTagFamily::Tag36h11 => "tag36h11",
            AprilTagFamily::TagCircle21h7 => "tagCircle21h7",
            AprilTagFamily::TagCircle49h12 => "tagCircle49h12",
            AprilTagFamily::TagCustom48h12 => "tagCustom48h12",
            AprilTagFamily::TagStandard41h12 => "tagStandard41h12",
            AprilTagFamily::TagStandard52h13 => "tagStandard52h13",
        }
    }

    /// How many codes (ids 0..count) the family has, as libapriltag 3.3 defines them: known
    /// here so that an id is checked before any call into the library.
    pub fn code_count(self) -> u32 {
        match self {
            AprilTagFamily::Tag16h5 => 30,
            AprilTagFamily::Tag25h9 => 35,
            AprilTagFamily::Tag36h11 => 587,
            AprilTagFamily::TagCircle21h7 => 38,
            AprilTagFamily::TagCircle49h12 => 65535,
            AprilTagFamily::TagCustom48h12 => 42211,
            AprilTagFamily::TagStandard41h12 => 2115,
            AprilTagFamily::TagStandard52h13 => 48714,
        }
    }

    /// (cells across the square whose corners are detected, cells across the whole tag): the
    /// tag size is the first, the tag with its white margin spans the second.
    pub fn cells(self) -> (u32, u32) {
        match self {
            AprilTagFamily::Tag16h5 => (6, 8),
            AprilTagFamily::Tag25h9 => (7, 9),
            AprilTagFamily::Tag36h11 => (8, 10),
            AprilTagFamily::TagCircle21h7 => (5, 9),
            AprilTagFamily::TagCircle49h12 => (5, 11),
            AprilTagFamily::TagCustom48h12 => (6, 10),
            AprilTagFamily::TagStandard41h12 => (5, 9),
            AprilTagFamily::TagStandard52h13 => (6, 10),
        }
    }

    /// The family named `name` (libapriltag's spelling).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|f| f.name() == name)
    }

    /// Bit errors the detector's decode table covers: 2, as libapriltag's example does, but 1
    /// for the families of tens of thousands of codes, whose 2-bit table takes gigabytes.
    fn decode_bits(self) -> i32 {
        if self.code_count() > 10_000 {
            1
        } else {
            2
        }
    }
}

impl std::fmt::Display for AprilTagFamily {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One AprilTag family, owned.
pub struct TagFamily {
    raw: NonNull<sys::apriltag_family_t>,
    kind: AprilTagFamily,
}

// The family is read-only once created.
unsafe impl Send for TagFamily {}
/// One tag's pattern: `total_width²` cells, row by row, `true` where the cell is black.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TagPattern {
    pub total_width: u32,
    /// Side of the black square, in cells (AprilTag's tag size).
    pub width_at_border: u32,
    black: Vec<bool>,
}

impl TagPattern {
    pub fn is_black(&self, column: u32, row: u32) -> bool {
        column < self.total_width && row < self.total_width && self.black[(row * self.total_width + column) as usize]
    }
}

impl TagFamily {
    pub fn tag36h11() -> Result<Self, AprilTagError> {
        Self::new(AprilTagFamily::Tag36h11)
    }

    pub fn new(kind: AprilTagFamily) -> Result<Self, AprilTagError> {
        // SAFETY: constructors without arguments; null is checked.
        let raw = unsafe {
            match kind {
                AprilTagFamily::Tag16h5 => sys::tag16h5_create(),
                AprilTagFamily::Tag25h9 => sys::tag25h9_create(),
                AprilTagFamily::Tag36h11 => sys::tag36h11_create(),
                AprilTagFamily::TagCircle21h7 => sys::tagCircle21h7_create(),
                AprilTagFamily::TagCircle49h12 => sys::tagCircle49h12_create(),
                AprilTagFamily::TagCustom48h12 => sys::tagCustom48h12_create(),
                AprilTagFamily::TagStandard41h12 => sys::tagStandard41h12_create(),
                AprilTagFamily::TagStandard52h13 => sys::tagStandard52h13_create(),
            }
        };
        NonNull::new(raw).map(|raw| TagFamily { raw, kind }).ok_or(AprilTagError::Null { call: "tag family create" })
    }

    pub fn kind(&self) -> AprilTagFamily {
        self.kind
    }

    fn family(&self) -> &sys::apriltag_family_t {
        // SAFETY: the pointer is valid and unaliased-mutably for the lifetime of self.
        unsafe { self.raw.as_ref() }
    }

    pub fn code_count(&self) -> u32 {
        self.family().ncodes
    }

    /// The cell pattern of tag `id`, laid out as libapriltag's `apriltag_to_image` does: a
    /// one-cell white ring around the black border (for non-reversed families), data bits set
    /// white where the code has a 1.
    pub fn pattern(&self, id: u32) -> Result<TagPattern, AprilTagError> {
        let f = self.family();
        if id >= f.ncodes {
            return Err(AprilTagError::NoSuchTag { family: self.kind.name(), id, count: f.ncodes });
        }
        let total = f.total_width.max(0) as u32;
        let at_border = f.width_at_border.max(0) as u32;
        let nbits = f.nbits as usize;
        // SAFETY: libapriltag allocates `ncodes` codes and `nbits` bit positions.
        let (code, bit_x, bit_y) = unsafe {
            (
                *f.codes.add(id as usize),
                std::slice::from_raw_parts(f.bit_x, nbits),
                std::slice::from_raw_parts(f.bit_y, nbits),
            )
        };
        let mut black = vec![true; (total * total) as usize];
        let mut set_white = |x: u32, y: u32| {
            if x < total && y < total {
                black[(y * total + x) as usize] = false;
            }
        };
        let white_width = at_border + if f.reversed_border { 0 } else { 2 };
        let white_start = (total.saturating_sub(white_width)) / 2;
        for i in 0..white_width.saturating_sub(1) {
            set_white(white_start + i, white_start);
            set_white(total - 1 - white_start, white_start + i);
            set_white(white_start + i + 1, total - white_start - 1);
            set_white(white_start, white_start + 1 + i);
        }
        let border_start = (total.saturating_sub(at_border)) / 2;
        for i in 0..nbits {
            if code & (1u64 << (nbits - i - 1)) != 0 {
                set_white(bit_x[i] + border_start, bit_y[i] + border_start);
            }
        }
        Ok(TagPattern { total_width: total, width_at_border: at_border, black })
    }
}

impl Drop for TagFamily {
    fn drop(&mut self) {
        let raw = self.raw.as_ptr();
        // SAFETY: created by the same family's create function, freed once.
        unsafe {
            match self.kind {
                AprilTagFamily::Tag16h5 => sys::tag16h5_destroy(raw),
                AprilTagFamily::Tag25h9 => sys::tag25h9_destroy(raw),
                AprilTagFamily::Tag36h11 => sys::tag36h11_destroy(raw),
                AprilTagFamily::TagCircle21h7 => sys::tagCircle21h7_destroy(raw),
                AprilTagFamily::TagCircle49h12 => sys::tagCircle49h12_destroy(raw),
                AprilTagFamily::TagCustom48h12 => sys::tagCustom48h12_destroy(raw),
                AprilTagFamily::TagStandard41h12 => sys::tagStandard41h12_destroy(raw),
                AprilTagFamily::TagStandard52h13 => sys::tagStandard52h13_destroy(raw),
            }
        }
    }
}

/// Detector settings (libapriltag's fields of the same names).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DetectorSettings {
    /// Quad detection on an image decimated by this factor (1: full resolution, most accurate).
    pub quad_decimate: f32,
    /// Gaussian blur before quad detection, pixels (0: none).
    pub quad_sigma: f32,
    pub refine_edges: bool,
    pub threads: i32,
    /// Largest number of corrected bits accepted.
    pub max_hamming: u32,
    pub family: AprilTagFamily,
}

impl DetectorSettings {
    /// libapriltag thresholds in 4-pixel tiles and reads before its tile array when the
    /// (decimated) image has no whole tile across or down: invalid reads, a segfault below 3 rows.
    const TILE_PX: f32 = 4.0;
    /// libapriltag's `threshold` asserts (aborts) on a side of 32768 or more.
    const MAX_SIDE_PX: u32 = 32767;
    /// Decimation factors accepted: 1 (none) to 8.
    const DECIMATE_RANGE: RangeInclusive<f32> = 1.0..=8.0;
    /// Blur accepted, pixels.
    const SIGMA_RANGE: RangeInclusive<f32> = 0.0..=10.0;

    /// Each field against its range, naming the one at fault.
    pub fn check(&self) -> Result<(), AprilTagError> {
        let bad = |field, value: &dyn std::fmt::Display, allowed| AprilTagError::Setting {
            field,
            value: value.to_string(),
            allowed,
        };
        if !Self::DECIMATE_RANGE.contains(&self.quad_decimate) {
            return Err(bad("quad_decimate", &self.quad_decimate, "[1, 8]"));
        }
        if !Self::SIGMA_RANGE.contains(&self.quad_sigma) {
            return Err(bad("quad_sigma", &self.quad_sigma, "[0, 10]"));
        }
        if !(1..=64).contains(&self.threads) {
            return Err(bad("threads", &self.threads, "1..=64"));
        }
        Ok(())
    }

    /// Smallest side the detector reads safely: one whole tile after decimation (libapriltag
    /// decimates a side s by a factor f to at least s / f rounded down).
    fn min_side_px(&self) -> u32 {
        (Self::TILE_PX * self.quad_decimate).ceil() as u32
    }
}

impl Default for DetectorSettings {
    fn default() -> Self {
        DetectorSettings {
            quad_decimate: 1.0,
            quad_sigma: 0.0,
            refine_edges: true,
            threads: 1,
            max_hamming: 0,
            family: AprilTagFamily::Tag36h11,
        }
    }
}

/// One detected tag.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TagDetection {
    pub id: u32,
    pub hamming: u32,
    pub decision_margin: f32,
    /// Corners in pixels, libapriltag's order (counter-clockwise in the image, starting at the
    /// tag's bottom-left corner, (−s, +s) in a tag frame with x right, y down).
    pub corners: [Vector2<f64>; 4],
    pub centre: Vector2<f64>,
}

/// A detector of one tag family. Field order matters: the detector is dropped before its family.
pub struct TagDetector {
    raw: NonNull<sys::apriltag_detector_t>,
    family: TagFamily,
    settings: DetectorSettings,
}

unsafe impl Send for TagDetector {}

impl TagDetector {
    pub fn new(settings: &DetectorSettings) -> Result<Self, AprilTagError> {
        settings.check()?;
        let family = TagFamily::new(settings.family)?;
        // SAFETY: constructor; null checked below.
        let raw = NonNull::new(unsafe { sys::apriltag_detector_create() })
            .ok_or(AprilTagError::Null { call: "apriltag_detector_create" })?;
        // A table for more corrected bits than `max_hamming` accepts only decodes tags that
        // `detect` then drops, and its 2-bit table takes tens of milliseconds to build.
        let bits = settings.family.decode_bits().min(settings.max_hamming.min(2) as i32);
        // SAFETY: both handles are valid; the detector does not take ownership of the family.
        unsafe {
            let td = &mut *raw.as_ptr();
            td.quad_decimate = settings.quad_decimate;
            td.quad_sigma = settings.quad_sigma;
            td.refine_edges = settings.refine_edges;
            td.nthreads = settings.threads;
            sys::apriltag_detector_add_family_bits(raw.as_ptr(), family.raw.as_ptr(), bits);
        }
        Ok(TagDetector { raw, family, settings: *settings })
    }

    pub fn family(&self) -> &TagFamily {
        &self.family
    }

    /// Tags found in `image`.
    pub fn detect(&mut self, image: &GrayImage) -> Result<Vec<TagDetection>, AprilTagError> {
        let (width, height) = (image.width(), image.height());
        let (min, max) = (self.settings.min_side_px(), DetectorSettings::MAX_SIDE_PX);
        if !(min..=max).contains(&width) || !(min..=max).contains(&height) {
            return Err(AprilTagError::ImageSize {
                width,
                height,
                min,
                max,
                decimate: self.settings.quad_decimate.to_string(),
            });
        }
        // Both sides are at most MAX_SIDE_PX: they fit an i32.
        let (w, h) = (width as i32, height as i32);
        // A private copy: the C API takes a mutable image.
        let mut pixels = image.pixels().to_vec();
        let mut frame = sys::image_u8_t { width: w, height: h, stride: w, buf: pixels.as_mut_ptr() };
        // SAFETY: `frame` points at width·height bytes alive for the call, and both sides are
        // in the range libapriltag reads within (checked above).
        let list = unsafe { sys::apriltag_detector_detect(self.raw.as_ptr(), &mut frame) };
        if list.is_null() {
            return Err(AprilTagError::Null { call: "apriltag_detector_detect" });
        }
        let mut found = Vec::new();
        // SAFETY: the zarray holds `size` pointers to detections, owned by the list until
        // `apriltag_detections_destroy`.
        unsafe {
            let array = &*list;
            let entries: &[*mut sys::apriltag_detection_t] = if array.data.is_null() || array.size <= 0 {
                &[]
            } else {
                std::slice::from_raw_parts(array.data as *const *mut sys::apriltag_detection_t, array.size as usize)
            };
            for &entry in entries {
                let Some(d) = entry.as_ref() else { continue };
                if d.id < 0 || d.hamming < 0 || d.hamming as u32 > self.settings.max_hamming {
                    continue;
                }
                found.push(TagDetection {
                    id: d.id as u32,
                    hamming: d.hamming as u32,
                    decision_margin: d.decision_margin,
                    corners: d.p.map(|p| Vector2::new(p[0], p[1])),
                    centre: Vector2::new(d.c[0], d.c[1]),
                });
            }
            sys::apriltag_detections_destroy(list);
        }
        Ok(found)
    }
}

impl Drop for TagDetector {
    fn drop(&mut self) {
        // SAFETY: created by apriltag_detector_create, freed once; the family outlives it.
        unsafe { sys::apriltag_detector_destroy(self.raw.as_ptr()) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The table checked before the library is called agrees with the library.
    #[test]
    fn family_tables_agree_with_libapriltag() {
        for kind in AprilTagFamily::ALL {
            let family = TagFamily::new(kind).expect("family");
            let raw = family.family();
            assert_eq!(family.code_count(), kind.code_count(), "{kind}");
            assert_eq!((raw.width_at_border as u32, raw.total_width as u32), kind.cells(), "{kind}");
            assert_eq!(AprilTagFamily::from_name(kind.name()), Some(kind));
        }
    }
}
