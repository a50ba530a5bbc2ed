//! `vpDot2`: a blob tracked frame to frame from a pixel inside it.

use super::error::{call, Result, VispError};
use crate::image::GrayImage;
use std::ptr::NonNull;
use visp_sys as sys;

pub struct Dot2 {
    raw: NonNull<sys::vs_dot>,
    /// Width and height of the image the dot was started on: every tracked image must match.
    size: Option<(u32, u32)>,
}

unsafe impl Send for Dot2 {}

impl Dot2 {
    pub fn new() -> Result<Self> {
        let mut raw = std::ptr::null_mut();
        call("vpDot2::vpDot2", |e| unsafe { sys::vs_dot_new(&mut raw, e) })?;
        NonNull::new(raw)
            .map(|raw| Dot2 { raw, size: None })
            .ok_or_else(|| VispError::invalid("vpDot2::vpDot2", "null handle"))
    }

    /// Starts tracking the blob that contains pixel (u, v).
    pub fn init(&mut self, image: &GrayImage, u: f64, v: f64) -> Result<()> {
        const CALL: &str = "vpDot2::initTracking";
        self.size = None;
        let (width, height) = (image.width(), image.height());
        if !(u >= 0.0 && v >= 0.0 && u < f64::from(width) && v < f64::from(height)) {
            return Err(VispError::invalid(CALL, format!("pixel ({u}, {v}) is outside the {width}x{height} image")));
        }
        call(CALL, |e| unsafe {
            sys::vs_dot_init(self.raw.as_ptr(), image.pixels().as_ptr(), width, height, u, v, e)
        })?;
        self.size = Some((width, height));
        Ok(())
    }

    /// How ellipse-like the blob must be, in [0, 1] (ViSP's default 0.65; 0 disables the test).
    /// Small dots (tens of pixels) fail the default on their pixel staircase.
    pub fn set_ellipsoid_shape_precision(&mut self, precision: f64) -> Result<()> {
        call("vpDot2::setEllipsoidShapePrecision", |e| unsafe {
            sys::vs_dot_set_ellipsoid_shape_precision(self.raw.as_ptr(), precision, e)
        })
    }

    pub fn track(&mut self, image: &GrayImage) -> Result<()> {
        const CALL: &str = "vpDot2::track";
        let actual = (image.width(), image.height());
        match self.size {
            None => return Err(VispError::invalid(CALL, "dot not started: call init first")),
            Some(started) if started != actual => {
                return Err(VispError::invalid(
                    CALL,
                    format!(
                        "image is {}x{} but the dot was started on {}x{}",
                        actual.0, actual.1, started.0, started.1
                    ),
                ))
            }
            Some(_) => {}
        }
        call(CALL, |e| unsafe {
            sys::vs_dot_track(self.raw.as_ptr(), image.pixels().as_ptr(), image.width(), image.height(), e)
        })
    }

    /// Centre of gravity (u, v) in pixels.
    pub fn cog(&self) -> Result<(f64, f64)> {
        let mut out = [0.0; 2];
        call("vpDot2::getCog", |e| unsafe { sys::vs_dot_cog(self.raw.as_ptr(), out.as_mut_ptr(), e) })?;
        Ok((out[0], out[1]))
    }

    /// Area in pixels.
    pub fn area(&self) -> Result<f64> {
        let mut out = 0.0;
        call("vpDot2::getArea", |e| unsafe { sys::vs_dot_area(self.raw.as_ptr(), &mut out, e) })?;
        Ok(out)
    }
}

impl Drop for Dot2 {
    fn drop(&mut self) {
        unsafe { sys::vs_dot_free(self.raw.as_ptr()) }
    }
}
