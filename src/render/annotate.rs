//! Annotated colour copies of grayscale images (model overlays, features), written as PNG.

use crate::image::{write_mat, GrayImage, ImageError};
use opencv::core::{Mat, Point, Scalar};
use opencv::imgproc;
use std::path::Path;

/// BGR colours used across the overlays.
pub mod colour {
    use opencv::core::Scalar;
    pub fn green() -> Scalar {
        Scalar::new(0.0, 200.0, 0.0, 0.0)
    }
    /// Active constraint features, as in the paper's figures.
    pub fn orange() -> Scalar {
        Scalar::new(0.0, 140.0, 255.0, 0.0)
    }
    pub fn red() -> Scalar {
        Scalar::new(0.0, 0.0, 255.0, 0.0)
    }
    pub fn blue() -> Scalar {
        Scalar::new(255.0, 120.0, 0.0, 0.0)
    }
    pub fn white() -> Scalar {
        Scalar::new(255.0, 255.0, 255.0, 0.0)
    }
}

/// A colour copy of a grayscale image to draw on.
pub struct Canvas {
    mat: Mat,
}

fn cv(e: opencv::Error) -> String {
    e.message
}

impl Canvas {
    pub fn from_gray(image: &GrayImage) -> Result<Self, String> {
        let gray = image.to_mat()?;
        let mut mat = Mat::default();
        imgproc::cvt_color(&gray, &mut mat, imgproc::COLOR_GRAY2BGR, 0).map_err(cv)?;
        Ok(Canvas { mat })
    }

    /// A segment between pixels (u1, v1) and (u2, v2).
    pub fn segment(&mut self, s: &[f64; 4], colour: Scalar, thickness: i32) -> Result<(), String> {
        let a = Point::new(s[0].round() as i32, s[1].round() as i32);
        let b = Point::new(s[2].round() as i32, s[3].round() as i32);
        imgproc::line(&mut self.mat, a, b, colour, thickness, imgproc::LINE_AA, 0).map_err(cv)
    }

    /// A filled disc at pixel (u, v).
    pub fn disc(&mut self, u: f64, v: f64, radius: i32, colour: Scalar) -> Result<(), String> {
        let centre = Point::new(u.round() as i32, v.round() as i32);
        imgproc::circle(&mut self.mat, centre, radius, colour, -1, imgproc::LINE_AA, 0).map_err(cv)
    }

    /// A text label at pixel (u, v) (bottom-left corner).
    pub fn label(&mut self, text: &str, u: i32, v: i32, colour: Scalar) -> Result<(), String> {
        imgproc::put_text(
            &mut self.mat,
            text,
            Point::new(u, v),
            imgproc::FONT_HERSHEY_SIMPLEX,
            0.5,
            colour,
            1,
            imgproc::LINE_AA,
            false,
        )
        .map_err(cv)
    }

    /// The image as PNG bytes.
    pub fn png(&self) -> Result<Vec<u8>, String> {
        let mut bytes = opencv::core::Vector::<u8>::new();
        let encoded =
            opencv::imgcodecs::imencode(".png", &self.mat, &mut bytes, &opencv::core::Vector::new()).map_err(cv)?;
        if !encoded {
            return Err("OpenCV cannot encode the image as PNG".to_owned());
        }
        Ok(bytes.as_slice().to_vec())
    }

    pub fn mat(&self) -> &Mat {
        &self.mat
    }

    pub fn write(&self, path: &Path) -> Result<(), ImageError> {
        write_mat(&self.mat, path)
    }
}

/// What an annotated copy highlights (as the paper's Fig. 16/17).
#[derive(Debug, Clone, Copy, Default)]
pub struct Highlights<'a> {
    /// Tracked model, (u1, v1, u2, v2) pixels, drawn in green.
    pub model_segments: &'a [[f64; 4]],
    /// Constrained image points (pixels); `active[i]` ones in orange, the others small and green.
    pub points: &'a [nalgebra::Vector2<f64>],
    pub active: &'a [bool],
    /// Borders of the safe region (u_min, v_min, u_max, v_max), pixels, drawn in blue.
    pub safe_region: Option<[f64; 4]>,
}

impl Canvas {
    /// The outline of the rectangle (u_min, v_min, u_max, v_max).
    pub fn rectangle(&mut self, r: &[f64; 4], colour: Scalar, thickness: i32) -> Result<(), String> {
        let [u0, v0, u1, v1] = *r;
        for s in [[u0, v0, u1, v0], [u1, v0, u1, v1], [u1, v1, u0, v1], [u0, v1, u0, v0]] {
            self.segment(&s, colour, thickness)?;
        }
        Ok(())
    }

    /// Draws the tracked model, the safe region and the constrained points, active ones last.
    pub fn highlight(&mut self, h: &Highlights) -> Result<(), String> {
        for s in h.model_segments {
            self.segment(s, colour::green(), 1)?;
        }
        if let Some(region) = &h.safe_region {
            self.rectangle(region, colour::blue(), 1)?;
        }
        let is_active = |i: usize| h.active.get(i).copied().unwrap_or(false);
        for (_, p) in h.points.iter().enumerate().filter(|(i, _)| !is_active(*i)) {
            self.disc(p.x, p.y, 2, colour::green())?;
        }
        for (_, p) in h.points.iter().enumerate().filter(|(i, _)| is_active(*i)) {
            self.disc(p.x, p.y, 5, colour::orange())?;
        }
        Ok(())
    }
}

/// An annotated colour copy of `image`.
pub fn annotate(image: &GrayImage, highlights: &Highlights) -> Result<Canvas, String> {
    let mut canvas = Canvas::from_gray(image)?;
    canvas.highlight(highlights)?;
    Ok(canvas)
}
