//! Drawing for people: annotated copies of camera images.

pub mod annotate;
pub mod depth;
pub mod frames;
pub mod raster;
pub mod scene;
pub mod texture;
