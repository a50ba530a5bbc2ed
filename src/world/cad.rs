//! The object's CAD model as ViSP reads it: a `.cao` file (V1) with 3D points and faces from
//! points. The same file feeds the tracker, the renderer and the ideal perception, so they
//! cannot disagree on the object.

use crate::input::{read_text, readable};
use nalgebra::Vector3;
use std::path::{Path, PathBuf};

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
    /// of the file that holds it, and the part's points and faces join the model's, in the
    /// order loaded.
    pub fn read(path: &Path) -> Result<Self, CadError> {
        read_with_parts(path, 0)
    }

    /// Adds another model's nodes and faces (its indices shifted past ours).
    fn append(&mut self, other: CadModel) {
        let offset = self.nodes.len();
        self.nodes.extend(other.nodes);
        self.faces.extend(other.faces.into_iter().map(|f| f.into_iter().map(|i| i + offset).collect()));
    }

    /// Outward unit normal of a face, in the object frame.
    pub fn face_normal(&self, face: usize) -> Vector3<f64> {
        let f = &self.faces[face];
        let (a, b, c) = (self.nodes[f[0]], self.nodes[f[1]], self.nodes[f[2]]);
        (b - a).cross(&(c - a)).normalize()
    }
}

/// Tokens of a `.cao` with their line numbers: `#` starts a comment; ViSP's `key=value`
/// options after a primitive (`name=`, `useLod=`…) and `load("…")` lines are left out (the
/// includes are listed by [`includes`]).
fn tokens(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.lines()
        .enumerate()
        .map(|(n, line)| (n + 1, line.split('#').next().unwrap_or("")))
        .filter(|(_, line)| !line.trim_start().starts_with("load("))
        .flat_map(|(n, line)| line.split_whitespace().filter(|t| !t.contains('=')).map(move |t| (n, t)))
}

/// The files a `.cao` includes with `load("file")`, as written.
fn includes(text: &str) -> Vec<String> {
    text.lines()
        .filter_map(|line| line.split('#').next().unwrap_or("").trim().strip_prefix("load("))
        .map(|rest| rest.trim_end().trim_end_matches(')').trim().trim_matches('"').to_owned())
        .collect()
}

/// A `.cao` as ViSP's `loadCAOModel` reads it (V1): points, lines, faces from lines, faces from
/// points, cylinders, circles (the last two optional), every count bounded and every index
/// checked against what it points to.
struct CaoFile {
    model: CadModel,
    includes: Vec<String>,
    lines: usize,
    faces_from_lines: usize,
    cylinders: usize,
    circles: usize,
}

/// Parses the text of a `.cao` (see [`CaoFile`]). Counts are bounded ([`MAX_POINTS`],
/// [`MAX_FACES`], [`MAX_FACE_POINTS`]) and nothing is reserved from a count before its items
/// are read. A face needs 3 points or lines: ViSP crashes on a face of none.
fn parse_cao_file(text: &str) -> Result<CaoFile, String> {
    let mut reader = Reader { tokens: tokens(text).peekable() };
    if let Some(&(_, "V1")) = reader.tokens.peek() {
        reader.tokens.next();
    }
    let r = &mut reader;
    let point_count = r.count("the number of points", MAX_POINTS)?;
    let mut nodes = Vec::new();
    for _ in 0..point_count {
        nodes.push(Vector3::new(r.number("a coordinate")?, r.number("a coordinate")?, r.number("a coordinate")?));
    }
    let lines = r.count("the number of lines", MAX_POINTS)?;
    for k in 0..lines {
        for _ in 0..2 {
            r.index("point", &format!("line {k}"), nodes.len())?;
        }
    }
    let faces_from_lines = r.count("the number of faces from lines", MAX_FACES)?;
    for f in 0..faces_from_lines {
        let n = r.count("a face size", MAX_FACE_POINTS)?;
        if n < 3 {
            return Err(format!("face from lines {f} has {n} lines, fewer than 3"));
        }
        for _ in 0..n {
            r.index("line", &format!("face from lines {f}"), lines)?;
        }
    }
    let face_count = r.count("the number of faces", MAX_FACES)?;
    let mut faces = Vec::new();
    for f in 0..face_count {
        let n = r.count("a face size", MAX_FACE_POINTS)?;
        if n < 3 {
            return Err(format!("face {f} has {n} points, fewer than 3"));
        }
        let mut face = Vec::new();
        for _ in 0..n {
            face.push(r.index("point", &format!("face {f}"), nodes.len())?);
        }
        faces.push(face);
    }
    let cylinders = if r.at_end() { 0 } else { r.count("the number of cylinders", MAX_FACES)? };
    for c in 0..cylinders {
        for _ in 0..2 {
            r.index("point", &format!("cylinder {c}"), nodes.len())?;
        }
        r.radius(&format!("cylinder {c}"))?;
    }
    let circles = if r.at_end() { 0 } else { r.count("the number of circles", MAX_FACES)? };
    for c in 0..circles {
        r.radius(&format!("circle {c}"))?;
        for _ in 0..3 {
            r.index("point", &format!("circle {c}"), nodes.len())?;
        }
    }
    Ok(CaoFile {
        model: CadModel { nodes, faces },
        includes: includes(text),
        lines,
        faces_from_lines,
        cylinders,
        circles,
    })
}

/// The numbers of a `.cao`, read one by one with their line numbers.
struct Reader<I: Iterator> {
    tokens: std::iter::Peekable<I>,
}

impl<'a, I: Iterator<Item = (usize, &'a str)>> Reader<I> {
    fn at_end(&mut self) -> bool {
        self.tokens.peek().is_none()
    }

    fn number(&mut self, what: &str) -> Result<f64, String> {
        let (line, token) = self.tokens.next().ok_or_else(|| format!("file ends before {what}"))?;
        token
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("line {line}: {what} `{}` is not a number", crate::input::shorten(token)))
    }

    fn count(&mut self, what: &str, max: usize) -> Result<usize, String> {
        let value = self.number(what)?;
        let what = what.strip_prefix("the ").unwrap_or(what);
        if value < 0.0 || value.fract() != 0.0 {
            return Err(format!("{what} `{}` is not a count", readable(value)));
        }
        if value > max as f64 {
            return Err(format!("{what} {} is outside the allowed range 0..={max}", readable(value)));
        }
        Ok(value as usize)
    }

    /// An index into `total` items of kind `what`, used by `user`.
    fn index(&mut self, what: &str, user: &str, total: usize) -> Result<usize, String> {
        let index = self.count(&format!("{what} index"), usize::MAX)?;
        if index >= total {
            return Err(format!("{user} uses {what} {index}, but there are {total} {what}s"));
        }
        Ok(index)
    }

    fn radius(&mut self, user: &str) -> Result<f64, String> {
        let radius = self.number("a radius")?;
        if radius <= 0.0 {
            return Err(format!("{user} has radius {}, not a positive length", readable(radius)));
        }
        Ok(radius)
    }
}

/// Parses the text of a `.cao` this project draws and measures: points and faces from points
/// only (lines, faces from lines, cylinders, circles and includes are refused).
pub fn parse_cao(text: &str) -> Result<CadModel, String> {
    let file = parse_cao_file(text)?;
    let unsupported = [
        (!file.includes.is_empty(), "load(…) includes are not supported (one file, faces from points only)"),
        (file.lines != 0, "3D lines are not supported (faces from points only)"),
        (file.faces_from_lines != 0, "faces from lines are not supported (faces from points only)"),
        (file.cylinders != 0, "cylinders are not supported (faces from points only)"),
        (file.circles != 0, "circles are not supported (faces from points only)"),
    ];
    match unsupported.iter().find(|(found, _)| *found) {
        Some((_, message)) => Err((*message).to_owned()),
        None => Ok(file.model),
    }
}

/// Most nested `load(…)` levels [`CadModel::read`] and [`check_for_visp`] follow (a file
/// loading itself would never end).
pub const MAX_INCLUDE_DEPTH: usize = 16;

/// A `.cao` and the parts it loads, depth `depth` of the chain of includes.
fn read_with_parts(path: &Path, depth: usize) -> Result<CadModel, CadError> {
    let shown = path.display().to_string();
    let format = |message: String| CadError::Format { path: shown.clone(), message };
    if depth > MAX_INCLUDE_DEPTH {
        return Err(format(format!("load() nested deeper than {MAX_INCLUDE_DEPTH} files")));
    }
    let text = read_text(path).map_err(|source| CadError::Read { path: shown.clone(), source })?;
    let file = parse_cao_file(&text).map_err(format)?;
    let folder = path.parent().unwrap_or(Path::new(""));
    let mut model = CadModel { nodes: Vec::new(), faces: Vec::new() };
    for include in &file.includes {
        model.append(read_with_parts(&folder.join(include), depth + 1)?);
    }
    let own = parse_cao(&strip_includes(&text)).map_err(format)?;
    model.append(own);
    Ok(model)
}

/// The text without its `load(…)` lines (kept as empty lines: the line numbers stay).
fn strip_includes(text: &str) -> String {
    text.lines()
        .map(|line| if line.split('#').next().unwrap_or("").trim().starts_with("load(") { "" } else { line })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Checks a `.cao` ViSP's tracker is to load, and every file it includes (paths relative to the
/// including file's folder, as ViSP resolves them), with the parser of [`parse_cao`] but
/// accepting all of ViSP's primitives: ViSP does not check the file and crashes on some
/// mistakes (a face with no point).
pub fn check_for_visp(path: &Path) -> Result<(), CadError> {
    fn check(path: &Path, depth: usize, seen: &mut Vec<PathBuf>) -> Result<(), CadError> {
        let shown = path.display().to_string();
        let text = read_text(path).map_err(|source| CadError::Read { path: shown.clone(), source })?;
        let file = parse_cao_file(&text).map_err(|message| CadError::Format { path: shown.clone(), message })?;
        let folder = path.parent().unwrap_or(Path::new(""));
        for include in &file.includes {
            let included = folder.join(include);
            if seen.contains(&included) {
                continue;
            }
            if depth >= MAX_INCLUDE_DEPTH {
                return Err(CadError::Format {
                    path: shown,
                    message: format!("load(\"{include}\"): includes nested deeper than {MAX_INCLUDE_DEPTH}"),
                });
            }
            seen.push(included.clone());
            check(&included, depth + 1, seen)?;
        }
        Ok(())
    }
    check(path, 0, &mut vec![path.to_path_buf()])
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

    #[test]
    fn visp_models_are_read_whole_and_a_face_of_no_point_is_refused() {
        let folder = Path::new("/usr/share/visp-images-data/ViSP-images");
        for model in ["mbt/cube.cao", "mbt/cube_and_cylinder.cao", "mbt-depth/castel/chateau.cao"] {
            check_for_visp(&folder.join(model)).unwrap_or_else(|e| panic!("{model}: {e}"));
        }
        let cylinder = std::fs::read_to_string(folder.join("mbt/cube_and_cylinder.cao")).expect("ViSP's model");
        assert!(parse_cao(&cylinder).is_err_and(|m| m.contains("cylinders are not supported")));
        let cube = std::fs::read_to_string(folder.join("mbt/cube.cao")).expect("ViSP's model");
        let empty_face = cube.replacen("4 0 4 5 1", "0", 1);
        assert!(parse_cao_file(&empty_face).is_err_and(|m| m.contains("face 0 has 0 points")));
        let line_out = "V1\n2\n0 0 0\n1 0 0\n1\n0 2\n0\n0\n";
        assert!(parse_cao_file(line_out).is_err_and(|m| m.contains("line 0 uses point 2, but there are 2 points")));
    }
}
