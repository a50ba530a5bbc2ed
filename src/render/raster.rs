//! A small anti-aliased rasterizer for convex polygons, front to back with coverage saturation.
//!
//! Each pixel accumulates colour and coverage; a polygon only adds the coverage still free
//! (OpenGL's "saturate" polygon antialiasing). Drawn nearest first, this removes hidden
//! surfaces, and faces sharing an edge split its pixels exactly, without the background bleeding
//! through the seam (which alpha blending would do). Pixel centres are at integer coordinates,
//! as in ViSP (u = column, v = row).

use crate::camera::{Intrinsics, IMAGE_SIDE_RANGE};
use nalgebra::{Matrix3, Vector2, Vector3};

/// Points closer than this to the camera plane are clipped (metres).
pub const NEAR: f64 = 0.01;

/// Colour and coverage accumulators of one image, reset lazily over the region last drawn.
pub struct Raster {
    width: usize,
    height: usize,
    colour: Vec<f32>,
    coverage: Vec<f32>,
    /// Drawn region (u_min, v_min, u_max, v_max), inclusive.
    dirty: Option<[usize; 4]>,
}

/// A straight edge `a u + b v + c`, positive inside, (a, b) of unit norm: the signed distance.
#[derive(Clone, Copy)]
struct Edge {
    a: f64,
    b: f64,
    c: f64,
}

impl Raster {
    /// Buffers for a `width`×`height` image, each side in [`IMAGE_SIDE_RANGE`] (a side of 4e9
    /// would ask for exabytes).
    pub fn new(width: u32, height: u32) -> Result<Self, String> {
        for (name, side) in [("width", width), ("height", height)] {
            if !IMAGE_SIDE_RANGE.contains(&side) {
                return Err(format!(
                    "image {name} {side} is outside the allowed range {}..={} pixels",
                    IMAGE_SIDE_RANGE.start(),
                    IMAGE_SIDE_RANGE.end()
                ));
            }
        }
        let n = width as usize * height as usize;
        Ok(Raster {
            width: width as usize,
            height: height as usize,
            colour: vec![0.0; n],
            coverage: vec![0.0; n],
            dirty: None,
        })
    }

    pub fn width(&self) -> usize {
        self.width
    }

    pub fn height(&self) -> usize {
        self.height
    }

    /// Clears what the previous image drew.
    pub fn clear(&mut self) {
        if let Some([u0, v0, u1, v1]) = self.dirty.take() {
            for v in v0..=v1 {
                let row = v * self.width;
                self.colour[row + u0..=row + u1].fill(0.0);
                self.coverage[row + u0..=row + u1].fill(0.0);
            }
        }
    }

    fn mark(&mut self, u0: usize, v0: usize, u1: usize, v1: usize) {
        self.dirty = Some(match self.dirty {
            None => [u0, v0, u1, v1],
            Some([a, b, c, d]) => [a.min(u0), b.min(v0), c.max(u1), d.max(v1)],
        });
    }

    /// A convex polygon given by its vertices in the camera frame (any winding), clipped at the
    /// near plane, of uniform `intensity` (0–255).
    pub fn polygon(&mut self, camera: &Intrinsics, vertices: &[Vector3<f64>], intensity: f32) {
        let clipped = clip_near(vertices);
        if clipped.len() < 3 {
            return;
        }
        let pixels: Vec<Vector2<f64>> =
            clipped.iter().map(|p| camera.to_pixel(&Vector2::new(p.x / p.z, p.y / p.z))).collect();
        self.polygon_2d(&pixels, intensity);
    }

    /// A convex polygon in pixel coordinates.
    pub fn polygon_2d(&mut self, pixels: &[Vector2<f64>], intensity: f32) {
        let Some(edges) = edges_of(pixels) else { return };
        let (mut v_lo, mut v_hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for p in pixels {
            v_lo = v_lo.min(p.y);
            v_hi = v_hi.max(p.y);
        }
        let first_row = (v_lo - 1.0).ceil().max(0.0);
        let last_row = (v_hi + 1.0).floor().min(self.height as f64 - 1.0);
        if first_row > last_row {
            return;
        }
        let (mut u_min, mut u_max) = (usize::MAX, 0);
        let (first_row, last_row) = (first_row as usize, last_row as usize);
        for v in first_row..=last_row {
            let vf = v as f64;
            let Some((lo, hi)) = span(&edges, vf, -0.5, self.width) else { continue };
            let inner = span(&edges, vf, 0.5, self.width);
            let row = v * self.width;
            for u in lo..=hi {
                let full = inner.is_some_and(|(a, b)| u >= a && u <= b);
                let cover = if full {
                    1.0
                } else {
                    let uf = u as f64;
                    let d = edges.iter().map(|e| e.a * uf + e.b * vf + e.c).fold(f64::INFINITY, f64::min);
                    (d + 0.5).clamp(0.0, 1.0) as f32
                };
                self.add(row + u, cover, intensity);
            }
            u_min = u_min.min(lo);
            u_max = u_max.max(hi);
        }
        if u_min <= u_max {
            self.mark(u_min, first_row, u_max, last_row);
        }
    }

    /// A planar decal: for every pixel of the box (u_min, v_min, u_max, v_max), `n × n` samples
    /// are mapped to plane coordinates by `image_to_plane` (a homography) and `opaque` says which
    /// are covered; the covered share is drawn with `intensity`.
    pub fn textured(
        &mut self,
        bbox: [f64; 4],
        image_to_plane: &Matrix3<f64>,
        samples: usize,
        intensity: f32,
        opaque: impl Fn(f64, f64) -> bool,
    ) {
        let u0 = bbox[0].floor().max(0.0);
        let v0 = bbox[1].floor().max(0.0);
        let u1 = bbox[2].ceil().min(self.width as f64 - 1.0);
        let v1 = bbox[3].ceil().min(self.height as f64 - 1.0);
        if u0 > u1 || v0 > v1 || samples == 0 {
            return;
        }
        let (u0, v0, u1, v1) = (u0 as usize, v0 as usize, u1 as usize, v1 as usize);
        let step = 1.0 / samples as f64;
        let weight = 1.0 / (samples * samples) as f32;
        let h = image_to_plane;
        for v in v0..=v1 {
            for u in u0..=u1 {
                let mut hits = 0u32;
                for i in 0..samples {
                    let sv = v as f64 - 0.5 + (i as f64 + 0.5) * step;
                    for j in 0..samples {
                        let su = u as f64 - 0.5 + (j as f64 + 0.5) * step;
                        let w = h[(2, 0)] * su + h[(2, 1)] * sv + h[(2, 2)];
                        let x = (h[(0, 0)] * su + h[(0, 1)] * sv + h[(0, 2)]) / w;
                        let y = (h[(1, 0)] * su + h[(1, 1)] * sv + h[(1, 2)]) / w;
                        if opaque(x, y) {
                            hits += 1;
                        }
                    }
                }
                if hits > 0 {
                    self.add(v * self.width + u, hits as f32 * weight, intensity);
                }
            }
        }
        self.mark(u0, v0, u1, v1);
    }

    #[inline]
    fn add(&mut self, index: usize, cover: f32, intensity: f32) {
        let free = 1.0 - self.coverage[index];
        let taken = cover.min(free);
        if taken > 0.0 {
            self.coverage[index] += taken;
            self.colour[index] += taken * intensity;
        }
    }

    /// Composites the drawn pixels over `background` into `out` (both width × height).
    pub fn resolve(&self, background: &[u8], out: &mut [u8]) {
        out.copy_from_slice(background);
        let Some([u0, v0, u1, v1]) = self.dirty else { return };
        for v in v0..=v1 {
            let row = v * self.width;
            for i in row + u0..=row + u1 {
                let c = self.coverage[i];
                if c > 0.0 {
                    let value = self.colour[i] + (1.0 - c) * background[i] as f32;
                    out[i] = value.round().clamp(0.0, 255.0) as u8;
                }
            }
        }
    }
}

/// Columns `lo..=hi` of row `v` where every edge distance exceeds `threshold`.
fn span(edges: &[Edge], v: f64, threshold: f64, width: usize) -> Option<(usize, usize)> {
    let (mut lo, mut hi) = (0.0f64, width as f64 - 1.0);
    for e in edges {
        let k = e.b * v + e.c;
        if e.a.abs() < 1e-12 {
            if k <= threshold {
                return None;
            }
        } else {
            let bound = (threshold - k) / e.a;
            if e.a > 0.0 {
                lo = lo.max(bound);
            } else {
                hi = hi.min(bound);
            }
        }
    }
    let (lo, hi) = (lo.ceil(), hi.floor());
    (lo <= hi).then_some((lo as usize, hi as usize))
}

/// Inward edge lines of a convex polygon; `None` when it is degenerate.
fn edges_of(pixels: &[Vector2<f64>]) -> Option<Vec<Edge>> {
    let n = pixels.len();
    let area: f64 = (0..n).map(|i| pixels[i].perp(&pixels[(i + 1) % n])).sum::<f64>() * 0.5;
    if !area.is_finite() || area.abs() < 1e-9 {
        return None;
    }
    let sign = area.signum();
    let mut edges = Vec::with_capacity(n);
    for i in 0..n {
        let (p, q) = (pixels[i], pixels[(i + 1) % n]);
        let d = q - p;
        let length = d.norm();
        if length < 1e-12 {
            continue;
        }
        // Inside is on the left of p → q for a counter-clockwise (area > 0) polygon.
        let (a, b) = (-d.y * sign / length, d.x * sign / length);
        edges.push(Edge { a, b, c: -(a * p.x + b * p.y) });
    }
    (edges.len() >= 3).then_some(edges)
}

/// Sutherland–Hodgman clipping against the plane z = [`NEAR`].
pub fn clip_near(vertices: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
    let n = vertices.len();
    let mut out = Vec::with_capacity(n + 2);
    for i in 0..n {
        let (p, q) = (vertices[i], vertices[(i + 1) % n]);
        let (p_in, q_in) = (p.z >= NEAR, q.z >= NEAR);
        if p_in {
            out.push(p);
        }
        if p_in != q_in {
            let t = (NEAR - p.z) / (q.z - p.z);
            out.push(p + t * (q - p));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_square_covers_its_area() {
        let mut raster = Raster::new(40, 30).expect("raster");
        let square =
            [Vector2::new(10.3, 5.2), Vector2::new(20.3, 5.2), Vector2::new(20.3, 15.2), Vector2::new(10.3, 15.2)];
        raster.polygon_2d(&square, 200.0);
        let area: f32 = raster.coverage.iter().sum();
        // Coverage from the nearest edge is exact along edges and slightly generous at corners
        // (about 0.1 px² each).
        assert!((area - 100.0).abs() < 0.5, "area {area}");
    }

    #[test]
    fn two_faces_sharing_an_edge_leave_no_seam() {
        let mut raster = Raster::new(40, 30).expect("raster");
        let left = [Vector2::new(5.0, 5.0), Vector2::new(17.4, 5.0), Vector2::new(17.4, 20.0), Vector2::new(5.0, 20.0)];
        let right =
            [Vector2::new(17.4, 5.0), Vector2::new(30.0, 5.0), Vector2::new(30.0, 20.0), Vector2::new(17.4, 20.0)];
        raster.polygon_2d(&left, 100.0);
        raster.polygon_2d(&right, 200.0);
        let seam = raster.coverage[10 * 40 + 17];
        assert!((seam - 1.0).abs() < 1e-6, "coverage on the shared edge {seam}");
    }

    #[test]
    fn absurd_sizes_are_refused() {
        assert!(Raster::new(4_000_000_000, 480).is_err_and(|m| m.contains("width 4000000000")));
        assert!(Raster::new(640, 100_000).is_err_and(|m| m.contains("height")));
    }

    #[test]
    fn near_plane_clips_what_is_behind() {
        let quad = [
            Vector3::new(-1.0, 0.0, -1.0),
            Vector3::new(1.0, 0.0, -1.0),
            Vector3::new(1.0, 0.0, 1.0),
            Vector3::new(-1.0, 0.0, 1.0),
        ];
        let clipped = clip_near(&quad);
        assert_eq!(clipped.len(), 4);
        assert!(clipped.iter().all(|p| p.z >= NEAR - 1e-12));
    }
}
