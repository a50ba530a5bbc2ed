//! The object's CAD model as ViSP reads it: a `.cao` file (V1) with 3D points and faces from
//! points. The same file feeds the tracker, the renderer and the ideal perception, so they
//! cannot disagree on the object.

use crate::input::{read_text, readable};
use nalgebra::Vector3;
use std::path::Path;

/// Most points a model may declare (ViSP's own init files stop at 100000 too).
pub const MAX_POINTS: usize = 100_000;
/// Most faces a model may declare.
pub const MAX_FACES: usize = 100_000;
/// Most points one face may have.
pub const MAX_FACE_POINTS: usize = 1_000;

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
    /// A `load("part.cao")` line (ViSP's chateau models) is followed, relative to the folder
    /// of the file that holds it, and the part's points and faces join the model's.
    pub fn read(path: &Path) -> Result<Self, CadError> {
        read_with_parts(path, 0)
    }

    /// Outward unit normal of a face, in the object frame.
    pub fn face_normal(&self, face: usize) -> Vector3<f64> {
        let f = &self.faces[face];
        let (a, b, c) = (self.nodes[f[0]], self.nodes[f[1]], self.nodes[f[2]]);
        (b - a).cross(&(c - a)).normalize()
    }
}

/// Deepest chain of `load()` followed (a file loading itself would never end).
pub const MAX_LOAD_DEPTH: usize = 16;

fn read_with_parts(path: &Path, depth: usize) -> Result<CadModel, CadError> {
    let shown = path.display().to_string();
    let format = |message: String| CadError::Format { path: shown.clone(), message };
    if depth > MAX_LOAD_DEPTH {
        return Err(format(format!("load() nested deeper than {MAX_LOAD_DEPTH} files")));
    }
    let text = read_text(path).map_err(|source| CadError::Read { path: shown.clone(), source })?;
    let folder = path.parent().unwrap_or(Path::new(""));
    let mut model = CadModel { nodes: Vec::new(), faces: Vec::new() };
    let mut own = String::with_capacity(text.len());
    for (number, line) in text.lines().enumerate() {
        let content = line.split('#').next().unwrap_or("").trim();
        if let Some(inner) = content.strip_prefix("load(") {
            let part = inner
                .trim_end()
                .strip_suffix(')')
                .map(str::trim)
                .and_then(|q| q.strip_prefix('"'))
                .and_then(|q| q.strip_suffix('"'))
                .ok_or_else(|| format(format!("line {}: `{content}` is not load(\"file.cao\")", number + 1)))?;
            model.append(read_with_parts(&folder.join(part), depth + 1)?);
            own.push('\n');
        } else {
            own.push_str(line);
            own.push('\n');
        }
    }
    model.append(parse_cao(&own).map_err(format)?);
    Ok(model)
}

impl CadModel {
    /// Adds another model's nodes and faces (its indices shifted past ours).
    fn append(&mut self, other: CadModel) {
        let offset = self.nodes.len();
        self.nodes.extend(other.nodes);
        self.faces.extend(other.faces.into_iter().map(|f| f.into_iter().map(|i| i + offset).collect()));
    }
}

/// Tokens of a `.cao` with their line numbers; `#` starts a comment; a face's attributes
/// (`name=floor`, ViSP's `key=value` after its indices) are left out.
fn tokens(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.lines()
        .enumerate()
        .flat_map(|(n, line)| line.split('#').next().unwrap_or("").split_whitespace().map(move |t| (n + 1, t)))
        .filter(|(_, t)| !t.contains('='))
}

/// Parses the text of a `.cao` (see [`CadModel::read`]). Counts are bounded ([`MAX_POINTS`],
/// [`MAX_FACES`], [`MAX_FACE_POINTS`]) and nothing is reserved from a count before its items
/// are read.
pub fn parse_cao(text: &str) -> Result<CadModel, String> {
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
            .ok_or_else(|| format!("line {line}: {what} `{}` is not a number", crate::input::shorten(token)))
    };
    let count = |value: f64, what: &str, max: usize| -> Result<usize, String> {
        if value < 0.0 || value.fract() != 0.0 {
            return Err(format!("{what} `{}` is not a count", readable(value)));
        }
        if value > max as f64 {
            return Err(format!("{what} {} is outside the allowed range 0..={max}", readable(value)));
        }
        Ok(value as usize)
    };
    let point_count = count(number("the number of points")?, "number of points", MAX_POINTS)?;
    let mut nodes = Vec::new();
    for _ in 0..point_count {
        nodes.push(Vector3::new(number("a coordinate")?, number("a coordinate")?, number("a coordinate")?));
    }
    if count(number("the number of lines")?, "number of lines", usize::MAX)? != 0 {
        return Err("3D lines are not supported (faces from points only)".into());
    }
    if count(number("the number of faces from lines")?, "number of faces from lines", usize::MAX)? != 0 {
        return Err("faces from lines are not supported (faces from points only)".into());
    }
    let face_count = count(number("the number of faces")?, "number of faces", MAX_FACES)?;
    let mut faces = Vec::new();
    for f in 0..face_count {
        let n = count(number("a face size")?, "face size", MAX_FACE_POINTS)?;
        if n < 3 {
            return Err(format!("face {f} has {n} points, fewer than 3"));
        }
        let mut face = Vec::new();
        for _ in 0..n {
            let index = count(number("a point index")?, "point index", usize::MAX)?;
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
        let model = parse_cao(text).expect("valid cube");
        assert_eq!(model.nodes.len(), 8);
        assert!((model.face_normal(0) - Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-12);
    }

    /// ViSP's chateau model is four `load()`ed parts and nothing of its own.
    #[test]
    fn load_is_followed_relative_to_the_file() {
        let chateau = Path::new("/usr/share/visp-images-data/ViSP-images/mbt-depth/castel/chateau.cao");
        let model = CadModel::read(chateau).expect("chateau with its parts");
        let floor = CadModel::read(&chateau.with_file_name("chateau_parts/chateau_floor.cao")).expect("floor");
        assert_eq!(floor.nodes.len(), 6);
        assert!(model.nodes.len() > floor.nodes.len() && !model.faces.is_empty(), "{} nodes", model.nodes.len());
        assert_eq!(model.nodes[..6], floor.nodes[..], "the parts in the order loaded");
    }

    #[test]
    fn errors_name_the_line() {
        let error = parse_cao("V1\n2\n0 0 0\n1 x 0\n").err().unwrap_or_default();
        assert!(error.contains("line 4"), "{error}");
        let error = parse_cao("V1\n1\n0 0 0\n0\n0\n1\n3 0 0 5\n").err().unwrap_or_default();
        assert!(error.contains("point 5"), "{error}");
        let error = parse_cao("V1\n1e15\n0 0 0\n").err().unwrap_or_default();
        assert!(error.contains("1e15") && error.contains("0..=100000"), "{error}");
        let error = parse_cao("V1\n1e18\n").err().unwrap_or_default();
        assert!(error.contains("1e18"), "{error}");
        let error = parse_cao("V1\n100000\n0 0 0\n").err().unwrap_or_default();
        assert!(error.contains("file ends"), "{error}");
    }
}
