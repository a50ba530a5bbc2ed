//! Recorded image streams: a printf-style pattern (`image%04d.pgm`) or a folder of images.

use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum StreamError {
    #[error("image stream {0}: no image found (for a pattern, none of the indices 0..=9 exists)")]
    Empty(String),
    #[error("image stream {pattern}: {message}")]
    Pattern { pattern: String, message: String },
    #[error("image folder {path}: {source}")]
    Folder { path: String, source: std::io::Error },
}

/// The frames of a stream, in order, with their index in the stream.
#[derive(Debug, Clone)]
pub struct ImageStream {
    pub frames: Vec<(usize, PathBuf)>,
}

/// Lists a stream. A pattern holds one `%d` or `%0Nd`; frames run from the first index that
/// exists (0 to 9 are tried) until the first one missing. A folder lists its image files
/// (pgm, ppm, png, jpg, jpeg, bmp, tif, tiff) in name order.
pub fn open_stream(spec: &str) -> Result<ImageStream, StreamError> {
    let path = Path::new(spec);
    if path.is_dir() {
        return list_folder(path);
    }
    let pattern = Pattern::parse(spec)?;
    let first = (0..10).find(|&i| pattern.path(i).is_file()).ok_or_else(|| StreamError::Empty(spec.to_owned()))?;
    let frames = (first..).map(|i| (i, pattern.path(i))).take_while(|(_, p)| p.is_file()).collect();
    Ok(ImageStream { frames })
}

fn list_folder(path: &Path) -> Result<ImageStream, StreamError> {
    const EXTENSIONS: [&str; 8] = ["pgm", "ppm", "png", "jpg", "jpeg", "bmp", "tif", "tiff"];
    let shown = path.display().to_string();
    let entries = std::fs::read_dir(path).map_err(|source| StreamError::Folder { path: shown.clone(), source })?;
    let mut files = Vec::new();
    for entry in entries {
        let entry = entry.map_err(|source| StreamError::Folder { path: shown.clone(), source })?;
        let file = entry.path();
        let is_image = file
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| EXTENSIONS.contains(&e.to_ascii_lowercase().as_str()));
        if file.is_file() && is_image {
            files.push(file);
        }
    }
    files.sort();
    if files.is_empty() {
        return Err(StreamError::Empty(shown));
    }
    Ok(ImageStream { frames: files.into_iter().enumerate().collect() })
}

/// A printf pattern with exactly one integer conversion.
struct Pattern {
    prefix: String,
    suffix: String,
    width: usize,
}

impl Pattern {
    fn parse(spec: &str) -> Result<Self, StreamError> {
        let error = |message: &str| StreamError::Pattern { pattern: spec.to_owned(), message: message.to_owned() };
        let start = spec.find('%').ok_or_else(|| error("neither a folder nor a pattern with %d or %0Nd"))?;
        let rest = &spec[start + 1..];
        let end = rest.find('d').ok_or_else(|| error("the % conversion must be d (e.g. %04d)"))?;
        let digits = &rest[..end];
        if !digits.chars().all(|c| c.is_ascii_digit()) {
            return Err(error("the % conversion must be %d or %0Nd"));
        }
        let suffix = &rest[end + 1..];
        if suffix.contains('%') {
            return Err(error("only one % conversion is allowed"));
        }
        let width = if digits.is_empty() { 0 } else { digits.parse().map_err(|_| error("bad field width"))? };
        Ok(Pattern { prefix: spec[..start].to_owned(), suffix: suffix.to_owned(), width })
    }

    fn path(&self, index: usize) -> PathBuf {
        PathBuf::from(format!("{}{:0width$}{}", self.prefix, index, self.suffix, width = self.width))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pattern_formats_with_width() {
        let p = Pattern::parse("/a/image%04d.pgm").expect("valid pattern");
        assert_eq!(p.path(7), PathBuf::from("/a/image0007.pgm"));
        let p = Pattern::parse("f%d.png").expect("valid pattern");
        assert_eq!(p.path(12), PathBuf::from("f12.png"));
    }

    #[test]
    fn bad_patterns_are_rejected() {
        assert!(Pattern::parse("image.pgm").is_err());
        assert!(Pattern::parse("image%s.pgm").is_err());
        assert!(Pattern::parse("a%d%d").is_err());
    }
}
