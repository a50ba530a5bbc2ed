//! The depth image of the eye-in-hand view, as an RGB-D camera aligned with the grey one gives
//! it (this project's addition: the paper's camera has no depth). Exact: at each pixel centre,
//! the depth of the front-most surface (object faces, landmark plate) is solved from that
//! face's plane, not interpolated. Optional seeded noise follows a structured-light sensor's
//! model, σ growing with Z² ([`DepthNoise`]).

use crate::camera::Intrinsics;
use crate::geometry::Pose;
use crate::render::raster::clip_near;
use crate::world::scenario::CameraModel;
use crate::world::scene::Scene;
use nalgebra::{Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Depth along the optical axis (Z in the camera frame, metres) of each pixel, row-major; 0
/// where nothing is seen. Every depth is finite and ≥ 0 by construction (what ViSP is handed).
#[derive(Debug, Clone, PartialEq)]
pub struct DepthImage {
    width: u32,
    height: u32,
    depth: Vec<f32>,
    /// A box holding every measured pixel: u0, v0, u1, v1 (inclusive); empty when u0 > u1.
    measured: [u32; 4],
}

const NO_BOX: [u32; 4] = [1, 1, 0, 0];

impl DepthImage {
    /// An image of `width × height` pixels where nothing is seen.
    pub fn empty(width: u32, height: u32) -> Self {
        DepthImage { width, height, depth: vec![0.0; width as usize * height as usize], measured: NO_BOX }
    }

    /// A depth image from row-major depths (metres, 0: no measure), e.g. a sensor's; the
    /// message names the first pixel that is not a finite depth ≥ 0.
    pub fn from_depths(width: u32, height: u32, depth: Vec<f32>) -> Result<Self, String> {
        if depth.len() != width as usize * height as usize {
            return Err(format!("{} depths for a {width}x{height} image", depth.len()));
        }
        if let Some(k) = depth.iter().position(|z| !(z.is_finite() && *z >= 0.0)) {
            let w = width as usize;
            return Err(format!("depth at pixel ({}, {}) is {}: expected finite and >= 0", k % w, k / w, depth[k]));
        }
        let mut measured = NO_BOX;
        for (k, _) in depth.iter().enumerate().filter(|(_, z)| **z > 0.0) {
            let (u, v) = ((k % width as usize) as u32, (k / width as usize) as u32);
            grow(&mut measured, [u, v, u, v]);
        }
        Ok(DepthImage { width, height, depth, measured })
    }

    /// A box (u0, v0, u1, v1, inclusive) outside which every pixel is 0; empty when u0 > u1.
    pub fn measured_box(&self) -> [u32; 4] {
        self.measured
    }

    pub fn width(&self) -> u32 {
        self.width
    }

    pub fn height(&self) -> u32 {
        self.height
    }

    /// Row-major depths, metres.
    pub fn depths(&self) -> &[f32] {
        &self.depth
    }

    /// The depth at column `u`, row `v`; `None` outside the image.
    pub fn get(&self, u: u32, v: u32) -> Option<f32> {
        (u < self.width && v < self.height).then(|| self.depth[v as usize * self.width as usize + u as usize])
    }
}

/// `measured` grown to hold `other` (both u0, v0, u1, v1; an empty box holds nothing).
fn grow(measured: &mut [u32; 4], other: [u32; 4]) {
    if measured[0] > measured[2] {
        *measured = other;
    } else {
        *measured = [
            measured[0].min(other[0]),
            measured[1].min(other[1]),
            measured[2].max(other[2]),
            measured[3].max(other[3]),
        ];
    }
}

/// Noise of a structured-light depth sensor: Gaussian, σ(Z) = `sigma_at_half_metre` · (Z / 0.5 m)²,
/// independent between pixels, from `seed`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DepthNoise {
    /// σ at 0.5 m, metres.
    pub sigma_at_half_metre: f64,
    pub seed: u64,
}

impl Default for DepthNoise {
    /// 1 mm at 0.5 m, as a short-range structured-light sensor.
    fn default() -> Self {
        DepthNoise { sigma_at_half_metre: 0.001, seed: 0 }
    }
}

/// Draws the eye-in-hand camera's depth images of a scene.
pub struct DepthRenderer {
    scene: Scene,
    camera: CameraModel,
    noise: Option<(DepthNoise, ChaCha8Rng)>,
    /// Scratch: one face's vertices in the view.
    vertices: Vec<Vector3<f64>>,
}

impl DepthRenderer {
    /// For the scene's eye-in-hand camera; `noise` must have a finite non-negative σ.
    pub fn new(scene: &Scene, noise: Option<DepthNoise>) -> Result<Self, String> {
        if let Some(n) = &noise {
            if !(n.sigma_at_half_metre.is_finite() && n.sigma_at_half_metre >= 0.0) {
                return Err(format!(
                    "depth noise σ at 0.5 m = {} must be finite and non-negative",
                    n.sigma_at_half_metre
                ));
            }
        }
        Ok(DepthRenderer {
            scene: scene.clone(),
            camera: scene.eye_in_hand,
            noise: noise.map(|n| (n, ChaCha8Rng::seed_from_u64(n.seed))),
            vertices: Vec::new(),
        })
    }

    /// The depth image with the eye-in-hand camera at `f_m_c`, drawn over `done_with` when it
    /// has the camera's size (no fresh buffer a frame).
    pub fn render(&mut self, f_m_c: &Pose, done_with: Option<DepthImage>) -> DepthImage {
        let (width, height) = (self.camera.width, self.camera.height);
        let mut image = match done_with {
            Some(mut image) if (image.width, image.height) == (width, height) => {
                // Every depth outside the measured box is 0 already: clear the box alone.
                let [u0, v0, u1, v1] = image.measured;
                if u0 <= u1 {
                    let w = width as usize;
                    for v in v0 as usize..=v1 as usize {
                        image.depth[v * w + u0 as usize..=v * w + u1 as usize].fill(0.0);
                    }
                }
                image.measured = NO_BOX;
                image
            }
            _ => DepthImage::empty(width, height),
        };
        let c_m_o = self.scene.c_m_o(f_m_c);
        let intrinsics = self.camera.intrinsics;
        let mut vertices = std::mem::take(&mut self.vertices);
        let object = &self.scene.object;
        for (f, face) in object.faces.iter().enumerate() {
            vertices.clear();
            vertices.extend(face.iter().map(|&i| (c_m_o * Point3::from(object.nodes[i])).coords));
            let normal = c_m_o.rotation * object.face_normal(f);
            draw_plane(&mut image, &intrinsics, &vertices, &normal);
        }
        let c_m_o2 = self.scene.c_m_o2.truth;
        vertices.clear();
        vertices.extend(self.scene.landmark.plate_corners().iter().map(|p| (c_m_o2 * Point3::from(*p)).coords));
        draw_plane(&mut image, &intrinsics, &vertices, &(c_m_o2.rotation * Vector3::new(0.0, 0.0, -1.0)));
        self.vertices = vertices;
        if let Some((noise, rng)) = &mut self.noise {
            // Only measured pixels get noise, in row order: the box's rows hold them all.
            let [_, v0, _, v1] = image.measured;
            if v0 <= v1 {
                let w = width as usize;
                let rows = &mut image.depth[v0 as usize * w..(v1 as usize + 1) * w];
                add_depth_noise(rows, noise.sigma_at_half_metre, rng);
            }
        }
        image
    }
}

/// Writes, at every pixel centre the convex polygon `vertices` (camera frame, front side
/// towards the camera along `normal`, pointing out of the object) covers, its plane's depth
/// where it is nearer than what is there. Back faces and polygons behind the near plane draw
/// nothing.
fn draw_plane(image: &mut DepthImage, camera: &Intrinsics, vertices: &[Vector3<f64>], normal: &Vector3<f64>) {
    let Some(first) = vertices.first() else { return };
    // The plane n·X = d; seen from the front when the camera (the origin) is on its outer side.
    let d = normal.dot(first);
    if d >= 0.0 {
        return;
    }
    let clipped = clip_near(vertices);
    if clipped.len() < 3 {
        return;
    }
    let n = clipped.len();
    // A ray r = (x, y, 1) passes inside the convex polygon when r·(Vi × Vi+1) keeps one sign.
    let sides: Vec<Vector3<f64>> = (0..n).map(|i| clipped[i].cross(&clipped[(i + 1) % n])).collect();
    let centroid = clipped.iter().sum::<Vector3<f64>>() / n as f64;
    let orientation = if sides.iter().map(|s| s.dot(&centroid)).sum::<f64>() >= 0.0 { 1.0 } else { -1.0 };
    let (mut u_lo, mut u_hi, mut v_lo, mut v_hi) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for p in &clipped {
        let (u, v) = (camera.u0 + camera.px * p.x / p.z, camera.v0 + camera.py * p.y / p.z);
        (u_lo, u_hi, v_lo, v_hi) = (u_lo.min(u), u_hi.max(u), v_lo.min(v), v_hi.max(v));
    }
    let (w, h) = (image.width as f64, image.height as f64);
    let (u0, u1) = (u_lo.ceil().max(0.0), u_hi.floor().min(w - 1.0));
    let (v0, v1) = (v_lo.ceil().max(0.0), v_hi.floor().min(h - 1.0));
    if !(u0 <= u1 && v0 <= v1) {
        return;
    }
    grow(&mut image.measured, [u0 as u32, v0 as u32, u1 as u32, v1 as u32]);
    let width = image.width as usize;
    for v in v0 as usize..=v1 as usize {
        let y = (v as f64 - camera.v0) / camera.py;
        // Along the row, each side's test o·s·r(u) ≥ 0 is a·u + b ≥ 0: the covered pixels are
        // one span, bounded by the sides (widened by a hair so that a pixel centre exactly on
        // an edge two faces share is not lost to rounding).
        let (mut lo, mut hi) = (u0, u1);
        for side in &sides {
            let a = orientation * side.x / camera.px;
            let b = orientation * (side.y * y + side.z - side.x * camera.u0 / camera.px);
            if a > 0.0 {
                lo = lo.max((-b / a - 1e-9).ceil());
            } else if a < 0.0 {
                hi = hi.min((-b / a + 1e-9).floor());
            } else if b < 0.0 {
                hi = lo - 1.0;
            }
        }
        if lo > hi {
            continue;
        }
        // 1/Z = n·r / d is affine in u.
        let inverse_at = |u: f64| (normal.x * (u - camera.u0) / camera.px + normal.y * y + normal.z) / d;
        let (inverse_lo, step) = (inverse_at(lo), normal.x / camera.px / d);
        let row = &mut image.depth[v * width..(v + 1) * width];
        // Without branches (and k an i32, which SSE2 converts four at a time), so that the
        // compiler vectorises the division: the same values as a pixel-by-pixel test.
        for (there, k) in row[lo as usize..=hi as usize].iter_mut().zip(0i32..) {
            let inverse = inverse_lo + step * f64::from(k);
            let z = (1.0 / inverse) as f32;
            let nearer = (inverse > 0.0) & ((*there == 0.0) | (z < *there));
            *there = if nearer { z } else { *there };
        }
    }
}

/// Adds σ(Z) = σ½ (Z / 0.5)² Gaussian noise (Box–Muller) to the measured pixels; a depth made
/// non-positive by it is dropped (0: no measure), as a sensor drops what it cannot match.
fn add_depth_noise(depth: &mut [f32], sigma_at_half_metre: f64, rng: &mut ChaCha8Rng) {
    if sigma_at_half_metre == 0.0 {
        return;
    }
    for z in depth.iter_mut().filter(|z| **z > 0.0) {
        let u1: f64 = rng.random::<f64>().max(f64::MIN_POSITIVE);
        let u2: f64 = rng.random();
        let gaussian = (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
        let zf = *z as f64;
        let noisy = zf + sigma_at_half_metre * (zf / 0.5).powi(2) * gaussian;
        *z = if noisy > 0.0 { noisy as f32 } else { 0.0 };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const CAMERA: Intrinsics = Intrinsics { px: 600.0, py: 600.0, u0: 320.0, v0: 240.0 };

    /// A tilted square plane in front of the camera: every covered pixel has the plane's depth
    /// along its ray, to f32's precision.
    #[test]
    fn plane_depth_is_exact_at_each_pixel_centre() {
        let mut image = DepthImage::empty(640, 480);
        // Plane through (0, 0, 0.5) with normal towards the camera, tilted 20° about x.
        let tilt = 20f64.to_radians();
        let normal = Vector3::new(0.0, tilt.sin(), -tilt.cos());
        let (e1, e2) = (Vector3::new(1.0, 0.0, 0.0), normal.cross(&Vector3::new(1.0, 0.0, 0.0)));
        let centre = Vector3::new(0.0, 0.0, 0.5);
        let square: Vec<Vector3<f64>> = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
            .iter()
            .map(|&(a, b)| centre + 0.1 * (a * e1 + b * e2))
            .collect();
        draw_plane(&mut image, &CAMERA, &square, &normal);
        let mut covered = 0;
        let mut worst: f64 = 0.0;
        for v in 0..480 {
            for u in 0..640 {
                let z = image.get(u, v).unwrap_or(0.0) as f64;
                if z == 0.0 {
                    continue;
                }
                covered += 1;
                let ray = Vector3::new((u as f64 - 320.0) / 600.0, (v as f64 - 240.0) / 600.0, 1.0);
                // The point z·ray lies on the plane: n·(z r − c) = 0.
                worst = worst.max((normal.dot(&(z * ray - centre))).abs());
            }
        }
        assert!(covered > 10_000, "{covered} pixels covered");
        assert!(worst < 1e-7, "largest distance to the plane {worst} m");
        // The centre pixel sees the plane's centre.
        let at_centre = image.get(320, 240).unwrap_or(0.0) as f64;
        assert!((at_centre - 0.5).abs() < 1e-7, "{at_centre}");
        // Pixels outside the square's image see nothing.
        assert_eq!(image.get(5, 5), Some(0.0));
    }

    /// Seen from behind, a face draws nothing; the nearer of two overlapping planes wins.
    #[test]
    fn back_faces_are_culled_and_the_nearest_surface_wins() {
        let square = |z: f64| -> Vec<Vector3<f64>> {
            [(-0.1, -0.1), (0.1, -0.1), (0.1, 0.1), (-0.1, 0.1)].iter().map(|&(x, y)| Vector3::new(x, y, z)).collect()
        };
        let mut image = DepthImage::empty(640, 480);
        draw_plane(&mut image, &CAMERA, &square(0.5), &Vector3::new(0.0, 0.0, 1.0));
        assert!(image.depths().iter().all(|z| *z == 0.0));
        draw_plane(&mut image, &CAMERA, &square(0.6), &Vector3::new(0.0, 0.0, -1.0));
        draw_plane(&mut image, &CAMERA, &square(0.4), &Vector3::new(0.0, 0.0, -1.0));
        draw_plane(&mut image, &CAMERA, &square(0.7), &Vector3::new(0.0, 0.0, -1.0));
        assert_eq!(image.get(320, 240), Some(0.4));
        let [u0, v0, u1, v1] = image.measured_box();
        assert!(u0 <= 320 && u1 >= 320 && v0 <= 240 && v1 >= 240 && u1 < 640 && v1 < 480);
        let outside = (0..480u32)
            .flat_map(|v| (0..640u32).map(move |u| (u, v)))
            .filter(|&(u, v)| u < u0 || u > u1 || v < v0 || v > v1);
        assert!(outside.into_iter().all(|(u, v)| image.get(u, v) == Some(0.0)));
    }

    #[test]
    fn depths_from_a_sensor_are_checked_and_boxed() {
        let mut depths = vec![0.0f32; 12];
        depths[5] = 0.7;
        let image = DepthImage::from_depths(4, 3, depths.clone()).expect("valid depths");
        assert_eq!(image.measured_box(), [1, 1, 1, 1]);
        depths[7] = f32::NAN;
        assert!(DepthImage::from_depths(4, 3, depths).is_err_and(|m| m.contains("(3, 1)")));
        assert!(DepthImage::from_depths(4, 4, vec![0.0; 12]).is_err());
    }

    #[test]
    fn noise_grows_with_the_square_of_depth() {
        let mut near = vec![0.5f32; 20_000];
        let mut far = vec![1.0f32; 20_000];
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        add_depth_noise(&mut near, 0.001, &mut rng);
        add_depth_noise(&mut far, 0.001, &mut rng);
        let sigma =
            |d: &[f32], z: f64| (d.iter().map(|x| (*x as f64 - z).powi(2)).sum::<f64>() / d.len() as f64).sqrt();
        let (s_near, s_far) = (sigma(&near, 0.5), sigma(&far, 1.0));
        assert!((s_near - 0.001).abs() < 5e-5, "σ at 0.5 m: {s_near}");
        assert!((s_far - 0.004).abs() < 2e-4, "σ at 1 m: {s_far}");
    }
}
