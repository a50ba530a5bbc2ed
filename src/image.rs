//! 8-bit grayscale images owned by Rust, and their files (read and written with OpenCV).

use opencv::core::{Mat, MatTraitConst, MatTraitConstManual, MatTraitManual, Scalar, Vector, CV_8UC1};
use opencv::imgcodecs;
use std::path::Path;

/// A row-major 8-bit grayscale image; `pixels.len() == width * height` always holds.
#[derive(Debug, Clone)]
pub struct GrayImage {
    width: u32,
    height: u32,
    pixels: Vec<u8>,
    /// Set by the writer of every pixel (the renderer, [`GrayImage::stamp_drawn`]), cleared by
    /// any change: a renderer handed back its own untouched image redraws only what it drew.
    drawn: Option<u64>,
}

/// Two images are equal when their pixels are, whoever drew them.
impl PartialEq for GrayImage {
    fn eq(&self, other: &Self) -> bool {
        (self.width, self.height) == (other.width, other.height) && self.pixels == other.pixels
    }
}

impl Eq for GrayImage {}

#[derive(Debug, thiserror::Error)]
pub enum ImageError {
    #[error("image {path}: cannot be read as an image (missing, unreadable or not an image)")]
    Unreadable { path: String },
    #[error("image {path}: {message}")]
    OpenCv { path: String, message: String },
    #[error("image of {width}x{height} needs {expected} pixels, got {actual}")]
    Size { width: u32, height: u32, expected: usize, actual: usize },
    #[error("cannot write image {path}")]
    Write { path: String },
}

impl GrayImage {
    /// A uniform image.
    pub fn filled(width: u32, height: u32, value: u8) -> Self {
        GrayImage { width, height, pixels: vec![value; width as usize * height as usize], drawn: None }
    }

    /// An image over row-major pixels; their count must be width·height.
    pub fn from_pixels(width: u32, height: u32, pixels: Vec<u8>) -> Result<Self, ImageError> {
        let expected = width as usize * height as usize;
        if pixels.len() != expected || width == 0 || height == 0 {
            return Err(ImageError::Size { width, height, expected, actual: pixels.len() });
        }
        Ok(GrayImage { width, height, pixels, drawn: None })
    }

    pub fn width(&self) -> u32 {
        self.width
    }

    pub fn height(&self) -> u32 {
        self.height
    }

    pub fn pixels(&self) -> &[u8] {
        &self.pixels
    }

    /// The pixels, to change: the image no longer holds what its writer drew.
    pub fn pixels_mut(&mut self) -> &mut [u8] {
        self.drawn = None;
        &mut self.pixels
    }

    /// The stamp its writer left ([`GrayImage::stamp_drawn`]), while no pixel has changed since.
    pub(crate) fn drawn(&self) -> Option<u64> {
        self.drawn
    }

    /// Marks the image as drawn by its writer, whole: `stamp` is the writer's, unique to this
    /// image's content ([`fresh_stamp`]).
    pub(crate) fn stamp_drawn(&mut self, stamp: u64) {
        self.drawn = Some(stamp);
    }

    /// Pixel at column u, row v.
    pub fn get(&self, u: u32, v: u32) -> u8 {
        self.pixels[v as usize * self.width as usize + u as usize]
    }

    /// Reads any image file OpenCV can decode (PGM, PNG, ...), converted to grayscale.
    pub fn read(path: &Path) -> Result<Self, ImageError> {
        let shown = path.display().to_string();
        if !path.is_file() {
            return Err(ImageError::Unreadable { path: shown });
        }
        let text = path.to_str().ok_or_else(|| ImageError::Unreadable { path: shown.clone() })?;
        let mat = imgcodecs::imread(text, imgcodecs::IMREAD_GRAYSCALE)
            .map_err(|e| ImageError::OpenCv { path: shown.clone(), message: e.message })?;
        if mat.empty() {
            return Err(ImageError::Unreadable { path: shown });
        }
        Self::from_mat(&mat).map_err(|message| ImageError::OpenCv { path: shown, message })
    }

    /// Copies a single-channel 8-bit `Mat`.
    pub fn from_mat(mat: &Mat) -> Result<Self, String> {
        if mat.typ() != CV_8UC1 {
            return Err(format!("expected an 8-bit single-channel image, got OpenCV type {}", mat.typ()));
        }
        let (width, height) = (mat.cols() as u32, mat.rows() as u32);
        let mut pixels = Vec::with_capacity(width as usize * height as usize);
        for row in 0..mat.rows() {
            let data = mat.at_row::<u8>(row).map_err(|e| e.message)?;
            pixels.extend_from_slice(&data[..width as usize]);
        }
        Ok(GrayImage { width, height, pixels, drawn: None })
    }

    /// A single-channel 8-bit `Mat` holding a copy of the pixels.
    pub fn to_mat(&self) -> Result<Mat, String> {
        let mut mat = Mat::new_rows_cols_with_default(self.height as i32, self.width as i32, CV_8UC1, Scalar::all(0.0))
            .map_err(|e| e.message)?;
        mat.data_bytes_mut().map_err(|e| e.message)?.copy_from_slice(&self.pixels);
        Ok(mat)
    }

    /// Writes the image; the format follows the extension (PNG, PGM, ...).
    pub fn write(&self, path: &Path) -> Result<(), ImageError> {
        let shown = path.display().to_string();
        let mat = self.to_mat().map_err(|message| ImageError::OpenCv { path: shown.clone(), message })?;
        write_mat(&mat, path)
    }
}

/// A stamp no image has had in this process.
pub(crate) fn fresh_stamp() -> u64 {
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);
    NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
}

/// Writes any `Mat` OpenCV can encode at `path`, whole or not at all (through a temporary file
/// of the same extension, renamed): a full disk or a kill never leaves half a PNG.
pub fn write_mat(mat: &Mat, path: &Path) -> Result<(), ImageError> {
    let mut failure = None;
    crate::record::write_whole_with(path, |temporary| {
        encode(mat, temporary).map_err(|e| {
            let message = e.to_string();
            failure = Some(e);
            message
        })
    })
    .map_err(|e| failure.unwrap_or(ImageError::OpenCv { path: path.display().to_string(), message: e.to_string() }))
}

fn encode(mat: &Mat, path: &Path) -> Result<(), ImageError> {
    let shown = path.display().to_string();
    let text = path.to_str().ok_or_else(|| ImageError::Write { path: shown.clone() })?;
    match imgcodecs::imwrite(text, mat, &Vector::new()) {
        Ok(true) => Ok(()),
        Ok(false) => Err(ImageError::Write { path: shown }),
        Err(e) => Err(ImageError::OpenCv { path: shown, message: e.message }),
    }
}
