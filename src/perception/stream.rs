//! Recorded or live image streams, read one frame at a time as (index, grayscale image).
//!
//! A stream is one of:
//! - a folder of images (pgm, ppm, png, jpg, jpeg, bmp, tif, tiff), each indexed by the number
//!   in its file name (`image_0042.pgm` is frame 42), as a pattern is; when no name carries a
//!   number, by name order from 0;
//! - a printf pattern with one `%d` or `%0Nd` in the file name (`dir/image%04d.pgm`), indexed by
//!   the number in the name;
//! - a single image file, a one-frame stream (its frame the number in its name, else 0);
//! - a video file (avi, mp4, mkv, mov, webm, mpg, mpeg, m4v, ogv), indexed by frame from 0,
//!   decoded by OpenCV and converted to grayscale; its length is what decodes, counted when it is
//!   opened (a container announcing more frames than decode is refused: a cut or torn file);
//! - a camera device, `/dev/videoN` or `camera:N`, indexed by frame from 0.
//!
//! [`FrameRange`] keeps the frames `first..=last` every `step` (indices of the stream). A pattern
//! is listed whole first: a missing index in the range is an error that names it and says how
//! many frames were found. Every frame must have the size of the first.

use crate::image::{GrayImage, ImageError};
use crate::input::shorten;
use opencv::core::{Mat, MatTraitConst};
use opencv::videoio::{
    VideoCapture, VideoCaptureTrait, VideoCaptureTraitConst, CAP_ANY, CAP_PROP_FRAME_COUNT, CAP_V4L2,
};
use std::path::{Path, PathBuf};

/// Image files a folder stream takes.
pub const IMAGE_EXTENSIONS: [&str; 8] = ["pgm", "ppm", "png", "jpg", "jpeg", "bmp", "tif", "tiff"];
/// Video files OpenCV is asked to decode.
pub const VIDEO_EXTENSIONS: [&str; 9] = ["avi", "mp4", "mkv", "mov", "webm", "mpg", "mpeg", "m4v", "ogv"];
/// Widest `%0Nd` accepted (an index has at most 18 digits here).
pub const MAX_PATTERN_WIDTH: usize = 18;
/// Highest camera number accepted in `camera:N`.
pub const MAX_CAMERA_INDEX: u32 = 63;

#[derive(Debug, thiserror::Error)]
pub enum StreamError {
    #[error("image stream {0}: no image found")]
    Empty(String),
    #[error("image stream {stream}: {message}")]
    Spec { stream: String, message: String },
    #[error("image folder {path}: {source}")]
    Folder { path: String, source: std::io::Error },
    #[error("image stream {stream}: frame {index} ({path}) is missing; {found} of the {wanted} frames from {first} to {last} every {step} exist")]
    Missing {
        stream: String,
        index: usize,
        path: String,
        found: usize,
        wanted: usize,
        first: usize,
        last: usize,
        step: usize,
    },
    #[error("image stream {stream}: {message}")]
    Video { stream: String, message: String },
    #[error("image stream {stream}: frame {index}: {source}")]
    Frame { stream: String, index: usize, source: ImageError },
    #[error("image stream {stream}: frame {index} ({name}) is {actual:?}, the first frame was {expected:?}")]
    Size { stream: String, index: usize, name: String, expected: (u32, u32), actual: (u32, u32) },
}

/// Which frames of a stream to take: indices `first..=last`, every `step`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FrameRange {
    /// First index taken (default: the stream's first).
    pub first: Option<usize>,
    /// Last index taken (default: the stream's last; a camera runs until it stops).
    pub last: Option<usize>,
    /// Distance between indices taken, at least 1.
    pub step: usize,
}

impl Default for FrameRange {
    fn default() -> Self {
        FrameRange { first: None, last: None, step: 1 }
    }
}

impl FrameRange {
    fn check(&self, stream: &str) -> Result<(), StreamError> {
        let spec = |message: String| StreamError::Spec { stream: stream.to_owned(), message };
        if self.step == 0 {
            return Err(spec("--step 0: the step must be at least 1".into()));
        }
        if let (Some(first), Some(last)) = (self.first, self.last) {
            if last < first {
                return Err(spec(format!("--last {last} is before --first {first}")));
            }
        }
        Ok(())
    }

    fn keeps(&self, index: usize, origin: usize) -> bool {
        let first = self.first.unwrap_or(origin);
        index >= first && self.last.is_none_or(|last| index <= last) && (index - first).is_multiple_of(self.step)
    }
}

/// What a stream specification names, before anything is opened.
#[derive(Debug, Clone, PartialEq)]
pub enum StreamSpec {
    Folder(PathBuf),
    /// One image file: a one-frame stream.
    Image(PathBuf),
    Pattern(ImagePattern),
    Video(PathBuf),
    /// A camera by number (`camera:N`) or device path (`/dev/videoN`).
    Camera(CameraDevice),
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CameraDevice {
    Index(u32),
    Path(PathBuf),
}

impl StreamSpec {
    /// Recognizes a stream from its text: `camera:N` and `/dev/video*` are cameras, an existing
    /// folder is a folder, text with `%` a pattern, a file with a video extension a video.
    pub fn parse(spec: &str) -> Result<StreamSpec, String> {
        if let Some(number) = spec.strip_prefix("camera:") {
            let index = number
                .parse::<u32>()
                .ok()
                .filter(|i| *i <= MAX_CAMERA_INDEX)
                .ok_or_else(|| format!("camera number `{}` is not in 0..={MAX_CAMERA_INDEX}", shorten(number)))?;
            return Ok(StreamSpec::Camera(CameraDevice::Index(index)));
        }
        if spec.starts_with("/dev/video") {
            return Ok(StreamSpec::Camera(CameraDevice::Path(PathBuf::from(spec))));
        }
        let path = Path::new(spec);
        if path.is_dir() {
            return Ok(StreamSpec::Folder(path.to_owned()));
        }
        if spec.contains('%') {
            return ImagePattern::parse(spec).map(StreamSpec::Pattern);
        }
        let extension = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).unwrap_or_default();
        if VIDEO_EXTENSIONS.contains(&extension.as_str()) {
            return Ok(StreamSpec::Video(path.to_owned()));
        }
        if IMAGE_EXTENSIONS.contains(&extension.as_str()) {
            return Ok(StreamSpec::Image(path.to_owned()));
        }
        Err(format!(
            "not a folder, an image file ({}), a pattern with %d or %0Nd, a video ({}), /dev/videoN or camera:N",
            IMAGE_EXTENSIONS.join(", "),
            VIDEO_EXTENSIONS.join(", ")
        ))
    }

    /// The kind, for reports.
    pub fn kind(&self) -> &'static str {
        match self {
            StreamSpec::Folder(_) => "folder",
            StreamSpec::Image(_) => "image",
            StreamSpec::Pattern(_) => "pattern",
            StreamSpec::Video(_) => "video",
            StreamSpec::Camera(_) => "camera",
        }
    }
}

/// A printf pattern with exactly one integer conversion, `%d` or `%0Nd`, in the file name.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ImagePattern {
    folder: PathBuf,
    prefix: String,
    suffix: String,
    width: usize,
}

impl ImagePattern {
    pub fn parse(spec: &str) -> Result<Self, String> {
        let path = Path::new(spec);
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        let folder = path.parent().map(Path::to_path_buf).unwrap_or_default();
        if folder.to_string_lossy().contains('%') || !name.contains('%') {
            return Err("the % conversion must be in the file name (e.g. dir/image%04d.pgm)".into());
        }
        let start = name.find('%').unwrap_or(0);
        let rest = &name[start + 1..];
        let end = rest.find('d').ok_or("the % conversion must be d (e.g. %04d)")?;
        let digits = &rest[..end];
        if !digits.chars().all(|c| c.is_ascii_digit()) || (!digits.is_empty() && !digits.starts_with('0')) {
            return Err("the % conversion must be %d or %0Nd".into());
        }
        let suffix = &rest[end + 1..];
        if suffix.contains('%') {
            return Err("only one % conversion is allowed".into());
        }
        let width = if digits.is_empty() { 0 } else { digits.parse::<usize>().unwrap_or(usize::MAX) };
        if width > MAX_PATTERN_WIDTH {
            return Err(format!(
                "field width {} is outside the allowed range 0..={MAX_PATTERN_WIDTH}",
                shorten(digits)
            ));
        }
        Ok(ImagePattern { folder, prefix: name[..start].to_owned(), suffix: suffix.to_owned(), width })
    }

    /// The file of frame `index`.
    pub fn path(&self, index: usize) -> PathBuf {
        self.folder.join(format!("{}{:0width$}{}", self.prefix, index, self.suffix, width = self.width))
    }

    /// The index a file name stands for, when it is one of the pattern's.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        let middle = name.strip_prefix(&self.prefix)?.strip_suffix(&self.suffix)?;
        let canonical = middle.len() >= self.width.max(1)
            && middle.len() <= MAX_PATTERN_WIDTH
            && middle.bytes().all(|b| b.is_ascii_digit())
            && (middle.len() == self.width.max(1) || !middle.starts_with('0'));
        canonical.then(|| middle.parse().ok()).flatten()
    }

    /// Every index with a file, sorted.
    fn list(&self, stream: &str) -> Result<Vec<usize>, StreamError> {
        let folder = if self.folder.as_os_str().is_empty() { Path::new(".") } else { self.folder.as_path() };
        let shown = folder.display().to_string();
        let entries =
            std::fs::read_dir(folder).map_err(|source| StreamError::Folder { path: shown.clone(), source })?;
        let mut indices = Vec::new();
        for entry in entries {
            let entry = entry.map_err(|source| StreamError::Folder { path: shown.clone(), source })?;
            if let Some(index) = entry.file_name().to_str().and_then(|n| self.index_of(n)) {
                if let Some(why) = not_a_file(&entry.path()) {
                    return Err(StreamError::Spec { stream: stream.to_owned(), message: why });
                }
                indices.push(index);
            }
        }
        indices.sort_unstable();
        if indices.is_empty() {
            return Err(StreamError::Empty(stream.to_owned()));
        }
        Ok(indices)
    }
}

/// One frame of a stream.
#[derive(Debug, Clone)]
pub struct Frame {
    /// Index in the stream (the number in the file name, or the frame of the video from 0).
    pub index: usize,
    /// The file, or `frame N of VIDEO`, for messages.
    pub name: String,
    pub image: GrayImage,
}

enum Source {
    Files(std::vec::IntoIter<(usize, PathBuf)>),
    /// A video (with the number of frames it decodes to) or a camera (`frames: None`).
    Capture {
        capture: Box<VideoCapture>,
        next: usize,
        frames: Option<usize>,
    },
}

/// An open stream: an iterator of frames, read one at a time.
pub struct ImageStream {
    spec: String,
    kind: &'static str,
    range: FrameRange,
    source: Source,
    size: Option<(u32, u32)>,
    finished: bool,
}

/// Opens a stream (see the module doc) and keeps the frames of `range`.
pub fn open_stream(spec: &str, range: FrameRange) -> Result<ImageStream, StreamError> {
    range.check(spec)?;
    let parsed = StreamSpec::parse(spec).map_err(|message| StreamError::Spec { stream: spec.to_owned(), message })?;
    let kind = parsed.kind();
    let source = match parsed {
        StreamSpec::Folder(folder) => Source::Files(list_folder(&folder, spec, &range)?.into_iter()),
        StreamSpec::Pattern(pattern) => Source::Files(pattern_frames(&pattern, spec, &range)?.into_iter()),
        StreamSpec::Image(path) => {
            if !path.exists() && !path.is_symlink() {
                return Err(StreamError::Spec {
                    stream: spec.to_owned(),
                    message: "no such image file (nor a folder, a pattern with %d or %0Nd, a video or a camera)".into(),
                });
            }
            if let Some(why) = not_a_file(&path) {
                return Err(StreamError::Spec { stream: spec.to_owned(), message: why });
            }
            let index = frame_number(&path).unwrap_or(0);
            for (what, asked) in [("--first", range.first), ("--last", range.last)] {
                if let Some(asked) = asked.filter(|a| *a != index) {
                    return Err(StreamError::Spec {
                        stream: spec.to_owned(),
                        message: format!("{what} {asked}: this one image is frame {index}"),
                    });
                }
            }
            Source::Files(vec![(index, path)].into_iter())
        }
        StreamSpec::Video(path) => {
            if !path.is_file() {
                return Err(StreamError::Video { stream: spec.to_owned(), message: "no such video file".into() });
            }
            open_capture(spec, &CameraDevice::Path(path), CAP_ANY, &range, true)?
        }
        // Cameras through Video4Linux directly: the other backends only add warnings.
        StreamSpec::Camera(device) => open_capture(spec, &device, CAP_V4L2, &range, false)?,
    };
    Ok(ImageStream { spec: spec.to_owned(), kind, range, source, size: None, finished: false })
}

impl ImageStream {
    /// `folder`, `pattern`, `video` or `camera`.
    pub fn kind(&self) -> &'static str {
        self.kind
    }

    /// How many frames are still to come, when that is known: the files of a folder or a pattern,
    /// the frames of a video in the range; `None` for a camera.
    pub fn remaining(&self) -> Option<usize> {
        match &self.source {
            Source::Files(files) => Some(files.len()),
            Source::Capture { frames: Some(count), next, .. } => {
                let last = self.range.last.map_or(*count, |last| (last + 1).min(*count));
                Some((*next..last).filter(|&index| self.range.keeps(index, 0)).count())
            }
            Source::Capture { frames: None, .. } => None,
        }
    }

    /// Size of the frames, once the first is read.
    pub fn frame_size(&self) -> Option<(u32, u32)> {
        self.size
    }

    fn next_frame(&mut self) -> Result<Option<Frame>, StreamError> {
        let frame = match &mut self.source {
            Source::Files(files) => {
                let Some((index, path)) = files.next() else { return Ok(None) };
                let image = GrayImage::read(&path).map_err(|source| StreamError::Frame {
                    stream: self.spec.clone(),
                    index,
                    source,
                })?;
                Frame { index, name: path.display().to_string(), image }
            }
            Source::Capture { capture, next, frames } => {
                let video = |message: String| StreamError::Video { stream: self.spec.clone(), message };
                loop {
                    if self.range.last.is_some_and(|last| *next > last) {
                        return Ok(None);
                    }
                    let index = *next;
                    *next += 1;
                    if !self.range.keeps(index, 0) {
                        if !capture.grab().map_err(|e| video(e.message))? {
                            return Ok(None);
                        }
                        continue;
                    }
                    let mut mat = Mat::default();
                    let read = capture.read(&mut mat).map_err(|e| video(e.message))? && !mat.empty();
                    if !read {
                        return match frames {
                            Some(count) if index < *count => Err(video(format!(
                                "frame {index} does not decode on this second reading ({count} frames decoded when the video was opened)"
                            ))),
                            _ => Ok(None),
                        };
                    }
                    let image = gray(&mat).map_err(|m| video(format!("frame {index}: {m}")))?;
                    break Frame { index, name: format!("frame {index} of {}", self.spec), image };
                }
            }
        };
        let actual = (frame.image.width(), frame.image.height());
        match self.size {
            None => self.size = Some(actual),
            Some(expected) if expected != actual => {
                return Err(StreamError::Size {
                    stream: self.spec.clone(),
                    index: frame.index,
                    name: frame.name,
                    expected,
                    actual,
                })
            }
            Some(_) => {}
        }
        Ok(Some(frame))
    }
}

impl Iterator for ImageStream {
    type Item = Result<Frame, StreamError>;

    /// The next frame; after an error the stream ends.
    fn next(&mut self) -> Option<Self::Item> {
        if self.finished {
            return None;
        }
        let item = self.next_frame().transpose();
        if !matches!(item, Some(Ok(_))) {
            self.finished = true;
        }
        item
    }
}

/// The number a frame's file name carries: the last run of digits in its stem
/// (`image_0042.pgm` is frame 42), as ViSP numbers its sequences.
pub fn frame_number(file: &Path) -> Option<usize> {
    let stem = file.file_stem()?.to_str()?;
    let end = stem.rfind(|c: char| c.is_ascii_digit())? + 1;
    let start = stem[..end].rfind(|c: char| !c.is_ascii_digit()).map_or(0, |k| k + 1);
    let digits = &stem[start..end];
    (digits.len() <= MAX_PATTERN_WIDTH).then(|| digits.parse().ok()).flatten()
}

/// Why `file`, listed as a frame (or a truth pose), is not a readable regular file: a link that
/// does not resolve, a folder, a FIFO, a device; `None` for a regular file.
pub fn not_a_file(file: &Path) -> Option<String> {
    let shown = file.display();
    match std::fs::metadata(file) {
        Err(_) if file.is_symlink() => Some(format!("{shown} is a link that does not resolve")),
        Err(e) => Some(format!("{shown}: {e}")),
        Ok(meta) if meta.is_file() => None,
        Ok(meta) if meta.is_dir() => Some(format!("{shown} is a folder, not an image file")),
        Ok(_) => Some(format!("{shown} is not a regular file (a FIFO, socket or device)")),
    }
}

/// The images of a folder, each indexed by the number in its name ([`frame_number`]); when no
/// name carries a number (`AprilTag.pgm`), by name order from 0.
fn list_folder(path: &Path, stream: &str, range: &FrameRange) -> Result<Vec<(usize, PathBuf)>, StreamError> {
    let shown = path.display().to_string();
    let spec = |message: String| StreamError::Spec { stream: stream.to_owned(), message };
    let entries = std::fs::read_dir(path).map_err(|source| StreamError::Folder { path: shown.clone(), source })?;
    let mut images = Vec::new();
    for entry in entries {
        let entry = entry.map_err(|source| StreamError::Folder { path: shown.clone(), source })?;
        let file = entry.path();
        let is_image = file
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| IMAGE_EXTENSIONS.contains(&e.to_ascii_lowercase().as_str()));
        if !is_image {
            continue;
        }
        if let Some(why) = not_a_file(&file) {
            return Err(spec(why));
        }
        images.push(file);
    }
    images.sort();
    let mut files = std::collections::BTreeMap::new();
    let numbered = images.iter().any(|f| frame_number(f).is_some());
    if !numbered {
        files.extend(images.iter().cloned().enumerate());
    }
    for file in images.into_iter().filter(|_| numbered) {
        let number = frame_number(&file).ok_or_else(|| {
            spec(format!(
                "{} has no frame number in its name, where the other images have one (a frame is the number in its file name)",
                file.display()
            ))
        })?;
        if let Some(other) = files.insert(number, file.clone()) {
            return Err(spec(format!("{} and {} both carry frame number {number}", other.display(), file.display())));
        }
    }
    let (Some(&lowest), Some(&highest)) = (files.keys().next(), files.keys().next_back()) else {
        return Err(StreamError::Empty(shown));
    };
    let count = files.len();
    let beyond = |index: usize, what: &str| {
        spec(format!("{what} {index} is past the folder's last image (frame {highest}, {count} images)"))
    };
    if let Some(first) = range.first.filter(|f| *f > highest) {
        return Err(beyond(first, "--first"));
    }
    if let Some(last) = range.last.filter(|l| *l > highest) {
        return Err(beyond(last, "--last"));
    }
    Ok(files.into_iter().filter(|(i, _)| range.keeps(*i, lowest)).collect())
}

/// The files of `range` in a pattern; a missing one is an error naming it.
fn pattern_frames(
    pattern: &ImagePattern,
    stream: &str,
    range: &FrameRange,
) -> Result<Vec<(usize, PathBuf)>, StreamError> {
    let existing = pattern.list(stream)?;
    let first = range.first.unwrap_or(existing[0]);
    let last = range.last.unwrap_or(existing[existing.len() - 1]).max(first);
    let wanted = (last - first) / range.step + 1;
    let taken = |i: &usize| *i >= first && *i <= last && (*i - first).is_multiple_of(range.step);
    let found = existing.iter().filter(|i| taken(i)).count();
    if found < wanted {
        // Lazily: the first index missing comes within `found + 1` steps.
        let missing = (first..=last).step_by(range.step).find(|i| existing.binary_search(i).is_err()).unwrap_or(last);
        return Err(StreamError::Missing {
            stream: stream.to_owned(),
            index: missing,
            path: pattern.path(missing).display().to_string(),
            found,
            wanted,
            first,
            last,
            step: range.step,
        });
    }
    Ok(existing.into_iter().filter(|i| taken(i)).map(|i| (i, pattern.path(i))).collect())
}

/// A camera, or a video file (`file`: counted by decoding it whole, then opened again).
fn open_capture(
    stream: &str,
    device: &CameraDevice,
    backend: i32,
    range: &FrameRange,
    file: bool,
) -> Result<Source, StreamError> {
    let video = |message: String| StreamError::Video { stream: stream.to_owned(), message };
    let capture = match device {
        CameraDevice::Index(index) => VideoCapture::new(*index as i32, backend),
        CameraDevice::Path(path) => {
            let text = path.to_str().ok_or_else(|| video("the path is not UTF-8".into()))?;
            VideoCapture::from_file(text, backend)
        }
    }
    .map_err(|e| video(e.message))?;
    if !capture.is_opened().map_err(|e| video(e.message))? {
        return Err(video("OpenCV cannot open it (no such device, or a format it cannot decode)".into()));
    }
    let (CameraDevice::Path(path), true) = (device, file) else {
        return Ok(Source::Capture { capture: Box::new(capture), next: 0, frames: None });
    };
    // A file's length is what decodes: the container's count can be wrong (ViSP's cube.mpeg
    // announces 1 frame and holds 79) or promise frames a cut file no longer has.
    let announced = capture.get(CAP_PROP_FRAME_COUNT).unwrap_or(0.0);
    let decoded = count_decoded(capture, &video)?;
    if decoded == 0 {
        return Err(video("no frame decodes".into()));
    }
    if announced.is_finite() && announced > decoded as f64 {
        return Err(video(format!(
            "frame {decoded} does not decode (torn or missing): the container announces {announced} frames and \
             only frames 0 to {} decode; the file is cut or damaged",
            decoded - 1
        )));
    }
    let beyond = |what: &str, index: usize| {
        video(format!("{what} {index} is past the video's last frame (frame {}, {decoded} frames decode)", decoded - 1))
    };
    if let Some(first) = range.first.filter(|f| *f >= decoded) {
        return Err(beyond("--first", first));
    }
    if let Some(last) = range.last.filter(|l| *l >= decoded) {
        return Err(beyond("--last", last));
    }
    let text = path.to_str().ok_or_else(|| video("the path is not UTF-8".into()))?;
    let capture = VideoCapture::from_file(text, backend).map_err(|e| video(e.message))?;
    if !capture.is_opened().map_err(|e| video(e.message))? {
        return Err(video("OpenCV cannot open it a second time".into()));
    }
    Ok(Source::Capture { capture: Box::new(capture), next: 0, frames: Some(decoded) })
}

/// The frames a video file decodes to, each read whole (the capture is used up).
fn count_decoded(mut capture: VideoCapture, video: &dyn Fn(String) -> StreamError) -> Result<usize, StreamError> {
    let mut count = 0;
    let mut mat = Mat::default();
    while capture.read(&mut mat).map_err(|e| video(e.message))? && !mat.empty() {
        count += 1;
    }
    Ok(count)
}

/// An 8-bit grayscale copy of a decoded frame (gray, BGR or BGRA).
fn gray(mat: &Mat) -> Result<GrayImage, String> {
    use opencv::imgproc::{cvt_color, COLOR_BGR2GRAY, COLOR_BGRA2GRAY};
    let code = match mat.channels() {
        1 => return GrayImage::from_mat(mat),
        3 => COLOR_BGR2GRAY,
        4 => COLOR_BGRA2GRAY,
        n => return Err(format!("{n} channels, expected 1, 3 or 4")),
    };
    let mut out = Mat::default();
    cvt_color(mat, &mut out, code, 0).map_err(|e| e.message)?;
    GrayImage::from_mat(&out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pattern_formats_with_width() {
        let p = ImagePattern::parse("/a/image%04d.pgm").expect("valid pattern");
        assert_eq!(p.path(7), PathBuf::from("/a/image0007.pgm"));
        assert_eq!(p.index_of("image0007.pgm"), Some(7));
        assert_eq!(p.index_of("image12345.pgm"), Some(12345));
        assert_eq!(p.index_of("image007.pgm"), None);
        assert_eq!(p.index_of("image00007.pgm"), None);
        let p = ImagePattern::parse("f%d.png").expect("valid pattern");
        assert_eq!(p.path(12), PathBuf::from("f12.png"));
        assert_eq!(p.index_of("f012.png"), None);
    }

    #[test]
    fn bad_patterns_are_rejected() {
        for bad in ["image%s.pgm", "a%d%d", "x%65536d.pgm", "a%4d.pgm", "dir%d/image.pgm"] {
            assert!(ImagePattern::parse(bad).is_err(), "{bad}");
        }
        assert_eq!(StreamSpec::parse("image.pgm").map(|s| s.kind()), Ok("image"));
        assert!(StreamSpec::parse("notes.txt").is_err());
        assert!(StreamSpec::parse("camera:1000").is_err());
        assert_eq!(StreamSpec::parse("camera:0"), Ok(StreamSpec::Camera(CameraDevice::Index(0))));
        assert_eq!(StreamSpec::parse("run.MP4").map(|s| s.kind()), Ok("video"));
    }

    #[test]
    fn a_frame_is_the_number_in_its_name() {
        assert_eq!(frame_number(Path::new("Castle-simu/Images/Image_0001.pgm")), Some(1));
        assert_eq!(frame_number(Path::new("castel/image0042.pgm")), Some(42));
        assert_eq!(frame_number(Path::new("CameraPose/Camera_012.txt")), Some(12));
        assert_eq!(frame_number(Path::new("run2/frame_7_left.png")), Some(7));
        assert_eq!(frame_number(Path::new("cube.ppm")), None);
    }

    #[test]
    fn range_keeps_every_step_from_first() {
        let range = FrameRange { first: Some(3), last: Some(9), step: 3 };
        let kept: Vec<usize> = (0..20).filter(|i| range.keeps(*i, 0)).collect();
        assert_eq!(kept, [3, 6, 9]);
    }
}
