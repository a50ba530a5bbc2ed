//! The object's CAD model as ViSP reads it: a `.cao` file (V1) with 3D points and faces from
//! points. The same file feeds the tracker, the renderer and the ideal perception, so they
//! cannot disagree on the object.

use nalgebra::Vector3;
use std::path::Path;

/// A polyhedron: nodes in the object frame (metres) and convex faces as node indices, listed
/// counter-clockwise seen from outside (ViSP's order: the normal of (p1 − p0) × (p2 − p0)
/// points out).
#[derive(Debug, Clone, PartialEq)]
pub struct CadModel {
    pub nodes: Vec<Vector3<f64>>,
    pub faces: Vec<Vec<usize>>,
}

#[derive(Debug, thiserror::Error)]
pub enum CadError {
    #[error("cannot read CAD model {path}: {source}")]
    Read { path: String, source: std::io::Error },
    #[error("CAD model {path}: {message}")]
    Format { path: String, message: String },
}

impl CadModel {
    /// Reads a `.cao`; lines, faces from lines, cylinders and circles must be absent (count 0).
    pub fn read(path: &Path) -> Result<Self, CadError> {
        let shown = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| CadError::Read { path: shown.clone(), source })?;
        parse_cao(&text).map_err(|message| CadError::Format { path: shown, message })
    }

    /// Outward unit normal of a face, in the object frame.
    pub fn face_normal(&self, face: usize) -> Vector3<f64> {
        let f = &self.faces[face];
        let (a, b, c) = (self.nodes[f[0]], self.nodes[f[1]], self.nodes[f[2]]);
        (b - a).cross(&(c - a)).normalize()
    }
}

/// Tokens of a `.cao` with their line numbers; `#` starts a comment.
fn tokens(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.lines()
        .enumerate()
        .flat_map(|(n, line)| line.split('#').next().unwrap_or("").split_whitespace().map(move |t| (n + 1, t)))
}

fn parse_cao(text: &str) -> Result<CadModel, String> {
    let mut it = tokens(text).peekable();
    if let Some(&(_, "V1")) = it.peek() {
        it.next();
    }
    let mut number = |what: &str| -> Result<f64, String> {
        let (line, token) = it.next().ok_or_else(|| format!("file ends before {what}"))?;
        token
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("line {line}: {what} `{token}` is not a number"))
    };
    let count = |value: f64, what: &str| -> Result<usize, String> {
        if value < 0.0 || value.fract() != 0.0 {
            return Err(format!("{what} `{value}` is not a count"));
        }
        Ok(value as usize)
    };
    let point_count = count(number("the number of points")?, "number of points")?;
    let mut nodes = Vec::with_capacity(point_count);
    for _ in 0..point_count {
        nodes.push(Vector3::new(number("a coordinate")?, number("a coordinate")?, number("a coordinate")?));
    }
    if count(number("the number of lines")?, "number of lines")? != 0 {
        return Err("3D lines are not supported (faces from points only)".into());
    }
    if count(number("the number of faces from lines")?, "number of faces from lines")? != 0 {
        return Err("faces from lines are not supported (faces from points only)".into());
    }
    let face_count = count(number("the number of faces")?, "number of faces")?;
    let mut faces = Vec::with_capacity(face_count);
    for f in 0..face_count {
        let n = count(number("a face size")?, "face size")?;
        if n < 3 {
            return Err(format!("face {f} has {n} points, fewer than 3"));
        }
        let mut face = Vec::with_capacity(n);
        for _ in 0..n {
            let index = count(number("a point index")?, "point index")?;
            if index >= nodes.len() {
                return Err(format!("face {f} uses point {index}, but there are {} points", nodes.len()));
            }
            face.push(index);
        }
        faces.push(face);
    }
    Ok(CadModel { nodes, faces })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_a_cube_and_its_normals() {
        let text = "V1\n8\n0 0 0\n-1 0 0\n-1 1 0\n0 1 0\n0 0 1\n-1 0 1\n-1 1 1\n0 1 1\n0\n0\n1\n4 0 4 5 1\n0\n0\n";
        let model = parse_cao(text).ok().expect("valid cube");
        assert_eq!(model.nodes.len(), 8);
        assert!((model.face_normal(0) - Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn errors_name_the_line() {
        let error = parse_cao("V1\n2\n0 0 0\n1 x 0\n").err().unwrap_or_default();
        assert!(error.contains("line 4"), "{error}");
        let error = parse_cao("V1\n1\n0 0 0\n0\n0\n1\n3 0 0 5\n").err().unwrap_or_default();
        assert!(error.contains("point 5"), "{error}");
    }
}
