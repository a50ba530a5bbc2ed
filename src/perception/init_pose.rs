//! The initial pose cMo of a tracked stream, from any of ViSP's init files:
//!
//! - `.pos`: the pose vector tx ty tz θux θuy θuz (`vpPoseVector`, as `mbt/cube.0.pos`);
//! - a 4×4 matrix in text, 16 numbers row by row (`vpHomogeneousMatrix::save`, the `--truth`
//!   format, as `mbt-depth/Castle-simu/CameraPose/Camera_001.txt`);
//! - `.yml`/`.yaml`: what `vpHomogeneousMatrix::saveYAML` (or `vpPoseVector::saveYAML`) writes —
//!   optional header lines, `rows: 4`, `cols: 4`, `data:`, then one `- [a, b, c, d]` per row
//!   (or `rows: 6`, `cols: 1` and six `- [v]`);
//! - `.init`: the file of `vpMbTracker::initFromPoints(I, file)`: a count N (at least 4), N lines
//!   of 3D points `X Y Z` (metres, object frame), then a count N again and N lines of their pixels
//!   `v u` (row first, then column, as ViSP reads them). This is the non-interactive form of
//!   `initClick`: an `initClick` file (the 3D points only, as `mbt/cube.init`) becomes one by
//!   appending the pixels where those points are seen in the first image. cMo is computed from
//!   the pairs with ViSP's `vpPose` through the camera's intrinsics.
//!
//! An `initClick` file (3D points only) is used with the pixels where those points are seen
//! given apart, one `u v` per point in order ([`read_init_pose_with_pixels`], `--init-pixels`).
//!
//! The extension decides (`pos`, `yml`/`yaml`, `init`); a file with another extension (`.txt`)
//! is recognized by its content: 6 numbers a pose vector, 16 a matrix.

use crate::camera::CalibratedCamera;
use crate::geometry::{check_pose_vector, from_row_major, parse_pose_text, pose_from_vector, Pose, PoseFileError};
use crate::input::{read_text, readable, shorten};
use crate::visp::MAX_POSE_POINT_M;
use nalgebra::{Matrix3, Vector2, Vector3};
use std::path::Path;

/// Most points an `.init` file may hold (ViSP's own limit).
pub const MAX_INIT_POINTS: usize = 100_000;

/// Largest pixel coordinate of an `.init` file: far outside any image, yet small enough for
/// vpPose's SVD.
pub const MAX_INIT_PIXEL: f64 = 1e6;

/// How far from orthonormal a YAML rotation may be (ViSP writes 6 significant digits).
pub const ROTATION_TOLERANCE: f64 = 1e-4;

/// Which init format a file was read as.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum InitFormat {
    /// ViSP `.pos` pose vector.
    PoseVector,
    /// A 4×4 matrix in text (`vpHomogeneousMatrix::save`).
    Matrix,
    /// `vpHomogeneousMatrix::saveYAML` (4×4).
    YamlMatrix,
    /// `vpPoseVector::saveYAML` (6×1).
    YamlPoseVector,
    /// `initFromPoints` 3D–2D pairs, with the RMS reprojection error of the computed pose (pixels).
    Points { count: usize, rms_px: f64 },
}

impl std::fmt::Display for InitFormat {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            InitFormat::PoseVector => write!(f, "ViSP pose vector (.pos)"),
            InitFormat::Matrix => write!(f, "ViSP 4x4 matrix (vpHomogeneousMatrix::save)"),
            InitFormat::YamlMatrix => write!(f, "ViSP YAML matrix (vpHomogeneousMatrix::saveYAML)"),
            InitFormat::YamlPoseVector => write!(f, "ViSP YAML pose vector (vpPoseVector::saveYAML)"),
            InitFormat::Points { count, rms_px } => {
                write!(f, "ViSP initFromPoints file ({count} 3D-2D points, reprojection RMS {rms_px:.2} px)")
            }
        }
    }
}

/// Reads an initial pose in any of the three formats (see the module doc); `camera` turns the
/// pixels of an `.init` file into normalized coordinates.
pub fn read_init_pose(path: &Path, camera: &CalibratedCamera) -> Result<(Pose, InitFormat), PoseFileError> {
    let shown = path.display().to_string();
    let text = read_text(path).map_err(|source| PoseFileError::Read { path: shown.clone(), source })?;
    let extension = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    parse_init_pose(&text, extension.as_deref(), camera)
        .map_err(|message| PoseFileError::Format { path: shown, message })
}

/// Parses an init file's text; `extension` (lower case, without the dot) decides the format
/// when it is `pos`, `yml`, `yaml` or `init`, the content otherwise.
pub fn parse_init_pose(
    text: &str,
    extension: Option<&str>,
    camera: &CalibratedCamera,
) -> Result<(Pose, InitFormat), String> {
    let format = match extension {
        Some("pos") => "pos",
        Some("yml" | "yaml") => "yaml",
        Some("init") => "init",
        _ if text.lines().any(|l| l.trim_start().starts_with("rows:")) => "yaml",
        _ if numbers(text).is_some_and(|n| n == 6) => "pos",
        _ if numbers(text).is_some_and(|n| n == 16) => "matrix",
        _ => "init",
    };
    match format {
        "pos" => parse_pose_text(text).map(|p| (p, InitFormat::PoseVector)),
        "matrix" => parse_matrix_pose(text).map(|p| (p, InitFormat::Matrix)),
        "yaml" => {
            let vector = text.lines().any(|l| l.trim() == "rows: 6");
            let kind = if vector { InitFormat::YamlPoseVector } else { InitFormat::YamlMatrix };
            parse_yaml_pose(text).map(|p| (p, kind))
        }
        _ => parse_init_points(text, camera),
    }
}

/// An `initClick` file (the 3D points, as `mbt/cube.init`) with the pixels where those points
/// are seen in the first image, from a file of one `u v` (column, row) per point in order: cMo
/// through ViSP's `vpPose`, as `initFromPoints` computes it.
pub fn read_init_pose_with_pixels(
    init: &Path,
    pixels: &Path,
    camera: &CalibratedCamera,
) -> Result<(Pose, InitFormat), PoseFileError> {
    let read = |path: &Path| {
        read_text(path).map_err(|source| PoseFileError::Read { path: path.display().to_string(), source })
    };
    let (points_text, pixels_text) = (read(init)?, read(pixels)?);
    let fail = |path: &Path, message: String| PoseFileError::Format { path: path.display().to_string(), message };
    let points = parse_click_points(&points_text).map_err(|m| fail(init, m))?;
    let uv = parse_pixels(&pixels_text, points.len()).map_err(|m| fail(pixels, m))?;
    pose_of_pairs(&points, &uv, camera).map_err(|m| fail(init, m))
}

/// The 3D points of an `initClick` file: a count N (at least 4), then N lines `X Y Z`; any
/// pixels after them are refused (that is an `initFromPoints` file, for `--init` alone).
fn parse_click_points(text: &str) -> Result<Vec<Vector3<f64>>, String> {
    let mut lines = meaningful_lines(text);
    let (line, n) = lines.next().ok_or("empty file: expected the number of 3D points")?;
    let count = whole_count(line, n, "number of 3D points")?;
    let mut points = Vec::with_capacity(count);
    for k in 0..count {
        let (line, content) = lines.next().ok_or_else(|| format!("file ends after {k} of the {count} 3D points"))?;
        let p = values(line, content, "a 3D point X Y Z", 3)?;
        points.push(Vector3::new(p[0], p[1], p[2]));
    }
    if let Some((line, _)) = lines.next() {
        return Err(format!(
            "line {line}: text after the {count} 3D points: an initFromPoints file (with its pixels) is given to --init alone"
        ));
    }
    Ok(points)
}

/// `--init-pixels`: one `u v` (column, row, pixels) per 3D point, in order.
fn parse_pixels(text: &str, count: usize) -> Result<Vec<Vector2<f64>>, String> {
    let mut pixels = Vec::with_capacity(count);
    for (line, content) in meaningful_lines(text) {
        if pixels.len() == count {
            return Err(format!("line {line}: more pixels than the {count} 3D points of the init file"));
        }
        let p = values(line, content, "a pixel u v", 2)?;
        pixels.push(Vector2::new(p[0], p[1]));
    }
    if pixels.len() < count {
        return Err(format!(
            "{} pixels for the {count} 3D points of the init file (one `u v` line each)",
            pixels.len()
        ));
    }
    Ok(pixels)
}

/// Lines with their numbers (from 1), `#` comments and blank lines left out.
fn meaningful_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.lines()
        .enumerate()
        .map(|(n, l)| (n + 1, l.split('#').next().unwrap_or("").trim()))
        .filter(|(_, l)| !l.is_empty())
}

fn values(line: usize, content: &str, what: &str, width: usize) -> Result<Vec<f64>, String> {
    let values = content
        .split_whitespace()
        .map(|t| {
            t.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| format!("line {line}: `{}` in {what} is not a number", shorten(t)))
        })
        .collect::<Result<Vec<f64>, String>>()?;
    if values.len() != width {
        return Err(format!("line {line}: {what} has {} values, expected {width}", values.len()));
    }
    Ok(values)
}

fn whole_count(line: usize, content: &str, what: &str) -> Result<usize, String> {
    let value = values(line, content, what, 1)?[0];
    if value.fract() != 0.0 || !(4.0..=MAX_INIT_POINTS as f64).contains(&value) {
        return Err(format!(
            "line {line}: {what} {} is outside the allowed range 4..={MAX_INIT_POINTS}",
            readable(value)
        ));
    }
    Ok(value as usize)
}

/// One 4×4 homogeneous matrix: 16 numbers row by row (`vpHomogeneousMatrix::save`), or the
/// YAML of `saveYAML`.
pub fn parse_matrix_pose(text: &str) -> Result<Pose, String> {
    if text.lines().any(|l| l.trim_start().starts_with("rows:")) {
        return parse_yaml_pose(text);
    }
    let mut m = Vec::with_capacity(16);
    for token in text.lines().flat_map(|l| l.split('#').next().unwrap_or("").split_whitespace()) {
        let value = token
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("`{}` is not a number", shorten(token)))?;
        if m.len() == 16 {
            return Err("more than the 16 numbers of a 4x4 matrix".to_owned());
        }
        m.push(value);
    }
    let flat: [f64; 16] =
        m.as_slice().try_into().map_err(|_| format!("{} numbers, not the 16 of a 4x4 matrix", m.len()))?;
    homogeneous_pose(&flat)
}

/// How many whitespace-separated numbers the text holds outside `#` comments, when it holds
/// nothing else.
fn numbers(text: &str) -> Option<usize> {
    let mut count = 0;
    for line in text.lines() {
        for token in line.split('#').next().unwrap_or("").split_whitespace() {
            token.parse::<f64>().ok()?;
            count += 1;
        }
    }
    Some(count)
}

/// A `vpHomogeneousMatrix` (4×4) or `vpPoseVector` (6×1) as `saveYAML` writes it.
pub fn parse_yaml_pose(text: &str) -> Result<Pose, String> {
    let (mut rows, mut cols, mut data) = (None, None, None);
    let mut values: Vec<Vec<f64>> = Vec::new();
    for (number, line) in text.lines().enumerate() {
        let line_no = number + 1;
        let trimmed = line.trim();
        if data.is_some() {
            if trimmed.is_empty() {
                continue;
            }
            let inner = trimmed
                .strip_prefix('-')
                .map(str::trim)
                .and_then(|t| t.strip_prefix('['))
                .and_then(|t| t.strip_suffix(']'))
                .ok_or_else(|| format!("line {line_no}: `{}` is not a row `- [a, b, ...]`", shorten(trimmed)))?;
            if values.len() == 6 {
                return Err(format!("line {line_no}: more rows than a pose has"));
            }
            let row = inner
                .split(',')
                .map(|v| {
                    let v = v.trim();
                    v.parse::<f64>()
                        .ok()
                        .filter(|x| x.is_finite())
                        .ok_or_else(|| format!("line {line_no}: `{}` is not a number", shorten(v)))
                })
                .take(5)
                .collect::<Result<Vec<f64>, String>>()?;
            values.push(row);
        } else if let Some(v) = trimmed.strip_prefix("rows:") {
            rows = Some(v.trim().to_owned());
        } else if let Some(v) = trimmed.strip_prefix("cols:") {
            cols = Some(v.trim().to_owned());
        } else if let Some(after) = trimmed.strip_prefix("data:") {
            if !after.trim().is_empty() {
                return Err(format!(
                    "line {line_no}: rows must follow `data:` on their own lines, as saveYAML writes them"
                ));
            }
            data = Some(line_no);
        }
    }
    let shape = (rows.as_deref(), cols.as_deref());
    if data.is_none() {
        return Err("no `data:` line (expected rows: 4, cols: 4, data: as vpHomogeneousMatrix::saveYAML writes)".into());
    }
    let widths: Vec<usize> = values.iter().map(Vec::len).collect();
    match shape {
        (Some("4"), Some("4")) => {
            if widths != [4, 4, 4, 4] {
                return Err(format!("rows: 4, cols: 4, but the data rows have {widths:?} values"));
            }
            let m: Vec<f64> = values.concat();
            let mut flat = [0.0; 16];
            flat.copy_from_slice(&m);
            homogeneous_pose(&flat)
        }
        (Some("6"), Some("1")) => {
            if widths != [1, 1, 1, 1, 1, 1] {
                return Err(format!("rows: 6, cols: 1, but the data rows have {widths:?} values"));
            }
            let mut p = [0.0; 6];
            for (k, row) in values.iter().enumerate() {
                p[k] = row[0];
            }
            check_pose_vector(&p)?;
            Ok(pose_from_vector(&p))
        }
        (r, c) => Err(format!(
            "rows: {}, cols: {}: expected a 4x4 vpHomogeneousMatrix or a 6x1 vpPoseVector",
            shorten(r.unwrap_or("missing")),
            shorten(c.unwrap_or("missing"))
        )),
    }
}

/// A pose from a row-major homogeneous matrix, after checking that it is one.
pub fn homogeneous_pose(m: &[f64; 16]) -> Result<Pose, String> {
    if (m[12].abs() + m[13].abs() + m[14].abs() + (m[15] - 1.0).abs()) > ROTATION_TOLERANCE {
        return Err(format!("last row is [{}, {}, {}, {}], not [0, 0, 0, 1]", m[12], m[13], m[14], m[15]));
    }
    let r = Matrix3::new(m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]);
    let off = (r.transpose() * r - Matrix3::identity()).abs().max();
    if off > ROTATION_TOLERANCE || r.determinant() < 0.0 {
        return Err(format!(
            "the 3x3 block is not a rotation (|RᵀR − I| = {}, det = {})",
            readable(off),
            readable(r.determinant())
        ));
    }
    if let Some(i) = [3, 7, 11].into_iter().find(|&i| m[i].abs() > crate::geometry::MAX_TRANSLATION_M) {
        return Err(format!("translation {} m is outside ±{} m", readable(m[i]), crate::geometry::MAX_TRANSLATION_M));
    }
    Ok(from_row_major(m))
}

/// The 3D–2D pairs of an `initFromPoints` file: 3D points (object frame) and pixels (u, v).
pub type InitPoints = (Vec<Vector3<f64>>, Vec<Vector2<f64>>);

/// Reads the pairs of an `initFromPoints` file (see the module doc); lines and counts are checked.
pub fn parse_init_points_text(text: &str) -> Result<InitPoints, String> {
    let mut lines = meaningful_lines(text);
    let mut row = |what: &str, width: usize| -> Result<Option<(usize, Vec<f64>)>, String> {
        let Some((line, content)) = lines.next() else { return Ok(None) };
        Ok(Some((line, values(line, content, what, width)?)))
    };
    let count = |line: usize, value: f64, what: &str| -> Result<usize, String> {
        if value.fract() != 0.0 || !(4.0..=MAX_INIT_POINTS as f64).contains(&value) {
            return Err(format!(
                "line {line}: {what} {} is outside the allowed range 4..={MAX_INIT_POINTS}",
                readable(value)
            ));
        }
        Ok(value as usize)
    };
    let (line, n) = row("the number of 3D points", 1)?.ok_or("empty file: expected the number of 3D points")?;
    let n3d = count(line, n[0], "number of 3D points")?;
    let mut points = Vec::new();
    let bounded = |line: usize, values: &[f64], what: &str, bound: f64, unit: &str| -> Result<(), String> {
        match values.iter().find(|v| v.abs() > bound) {
            Some(v) => Err(format!("line {line}: {what} {} is outside ±{bound} {unit}", readable(*v))),
            None => Ok(()),
        }
    };
    for k in 0..n3d {
        let (line, p) =
            row("a 3D point X Y Z", 3)?.ok_or_else(|| format!("file ends after {k} of the {n3d} 3D points"))?;
        bounded(line, &p, "3D point coordinate", MAX_POSE_POINT_M, "m")?;
        points.push(Vector3::new(p[0], p[1], p[2]));
    }
    let Some((line, n)) = row("the number of 2D points", 1)? else {
        return Err(format!(
            "{n3d} 3D points but no pixels: this is an initClick file; give the pixels where the points are \
             seen in the first image with --init-pixels (one `u v` line per point, in order), or append the \
             number of points and one `v u` line (row, column) per point, as initFromPoints reads them"
        ));
    };
    let n2d = count(line, n[0], "number of 2D points")?;
    if n2d != n3d {
        return Err(format!("line {line}: {n2d} 2D points for {n3d} 3D points"));
    }
    let mut pixels = Vec::new();
    for k in 0..n2d {
        let (line, p) = row("a pixel v u", 2)?.ok_or_else(|| format!("file ends after {k} of the {n2d} pixels"))?;
        bounded(line, &p, "pixel coordinate", MAX_INIT_PIXEL, "px")?;
        pixels.push(Vector2::new(p[1], p[0]));
    }
    if let Some((line, _)) = lines.next() {
        return Err(format!("line {line}: text after the {n2d} pixels"));
    }
    Ok((points, pixels))
}

/// cMo from an `initFromPoints` file through the camera's intrinsics (ViSP's `vpPose`).
pub fn parse_init_points(text: &str, camera: &CalibratedCamera) -> Result<(Pose, InitFormat), String> {
    let (points, pixels) = parse_init_points_text(text)?;
    pose_of_pairs(&points, &pixels, camera)
}

/// cMo from 3D points and their pixels (u, v) through the camera's intrinsics and distortion
/// (ViSP's `vpPose`, the pixels undistorted as `initFromPoints` does), with the RMS
/// reprojection error.
fn pose_of_pairs(
    points: &[Vector3<f64>],
    pixels: &[Vector2<f64>],
    camera: &CalibratedCamera,
) -> Result<(Pose, InitFormat), String> {
    camera.check().map_err(|m| format!("camera: {m}"))?;
    let normalized: Vec<Vector2<f64>> = pixels.iter().map(|p| camera.to_normalized(p)).collect();
    let estimate =
        crate::visp::pose_from_points(points, &normalized).map_err(|e| format!("pose from the points: {e}"))?;
    let c_m_o = estimate.c_m_o;
    let mut squared = 0.0;
    for (k, (point, pixel)) in points.iter().zip(pixels).enumerate() {
        let seen = camera
            .project(&(c_m_o * nalgebra::Point3::from(*point)).coords)
            .filter(|p| p.iter().all(|v| v.is_finite()))
            .ok_or_else(|| format!("point {} is behind the camera at the computed pose", k + 1))?;
        squared += (seen - pixel).norm_squared();
    }
    let rms_px = (squared / points.len() as f64).sqrt();
    let vector = crate::geometry::pose_to_vector(&c_m_o);
    check_pose_vector(&vector).map_err(|m| format!("computed pose: {m}"))?;
    Ok((c_m_o, InitFormat::Points { count: points.len(), rms_px }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yaml_matrix_as_visp_writes_it() {
        let text = "rows: 4\ncols: 4\ndata: \n  - [1, 0, 0, 0.1]\n  - [0, -1, 0, 0.2]\n  - [0, 0, -1, 0.5]\n  - [0, 0, 0, 1]\n";
        let pose = parse_yaml_pose(text).expect("valid");
        assert!((pose.translation.vector - Vector3::new(0.1, 0.2, 0.5)).norm() < 1e-12);
        let skewed = text.replace("[1, 0, 0, 0.1]", "[2, 0, 0, 0.1]");
        assert!(parse_yaml_pose(&skewed).is_err_and(|m| m.contains("not a rotation")));
        let vector = "rows: 6\ncols: 1\ndata:\n  - [0.1]\n  - [0]\n  - [0.5]\n  - [0]\n  - [0]\n  - [1e9]\n";
        assert!(parse_yaml_pose(vector).is_err_and(|m| m.contains("2π")));
    }

    #[test]
    fn init_points_need_pixels() {
        let click = "4\n0 0 0\n0 0 0.084\n-0.084 0 0.084\n-0.084 0.084 0.084\n";
        assert!(parse_init_points_text(click).is_err_and(|m| m.contains("initClick")));
        let both = format!("{click}4\n10 20\n30 40\n50 60\n70 80\n");
        let (points, pixels) = parse_init_points_text(&both).expect("pairs");
        assert_eq!(points.len(), 4);
        assert_eq!(pixels[0], Vector2::new(20.0, 10.0));
        assert!(parse_init_points_text("1e18\n").is_err_and(|m| m.contains("4..=100000")));
    }
}
