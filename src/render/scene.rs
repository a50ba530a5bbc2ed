//! Both camera images of the world, rendered from its true state in pure Rust: shaded object
//! faces (back faces culled, the rest drawn front to back by [`Raster`]), the landmark plate
//! with its dots and tag, over a backdrop that is not uniform; then optional blur and noise.
//!
//! Object faces get three gray levels so that every edge has contrast: faces that look up or down
//! (|n_z| > 0.7 in the object frame) are mid-gray, the others alternate dark and light by index,
//! and all are brighter than the backdrop. A little Lambertian shading (light fixed in the base
//! frame) varies them with the pose. With `object_texture`, each face also carries dark speckles
//! ([`crate::render::texture`]).

use crate::camera::Intrinsics;
use crate::geometry::Pose;
use crate::image::{fresh_stamp, GrayImage};
use crate::render::raster::{Raster, NOTHING_DRAWN};
use crate::render::texture::{speckles, Speckle};
use crate::visp::{AprilTagError, TagFamily, TagPattern};
use crate::world::scenario::{CameraModel, RenderSection};
use crate::world::scene::Scene;
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::cell::RefCell;
use std::sync::Arc;

/// Gray levels of the scene.
pub mod shade {
    pub const PLATE: f32 = 215.0;
    pub const DOT: f32 = 25.0;
    pub const TAG: f32 = 20.0;
    /// Albedos of object faces: horizontal faces, then the two alternating side levels.
    pub const ALBEDO_LEVEL: f64 = 0.62;
    pub const ALBEDO_DARK: f64 = 0.40;
    pub const ALBEDO_LIGHT: f64 = 0.95;
}

/// Vertices of the polygon standing for a dot.
const DOT_SIDES: usize = 24;

#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error(transparent)]
    Tag(#[from] AprilTagError),
    #[error("render: {0}")]
    Invalid(String),
}

/// One camera's buffers.
struct View {
    camera: CameraModel,
    raster: Raster,
    background: Arc<[u8]>,
    /// Scratch: the object's nodes in this view.
    nodes: Vec<Vector3<f64>>,
    /// The stamp of the last image drawn without blur or noise, and the columns of each row
    /// its shapes drew ([`Raster::resolve`]): handed back untouched, only those are redrawn.
    stamp: Option<u64>,
    drawn: Vec<(usize, usize)>,
}

impl View {
    fn new(camera: CameraModel, phase: f64) -> Result<Self, RenderError> {
        Ok(View {
            camera,
            raster: Raster::new(camera.width, camera.height).map_err(RenderError::Invalid)?,
            background: shared_backdrop(camera.width, camera.height, phase),
            nodes: Vec::new(),
            stamp: None,
            drawn: vec![NOTHING_DRAWN; camera.height as usize],
        })
    }
}

/// Renders the scene's two cameras.
pub struct SceneRenderer {
    scene: Scene,
    settings: RenderSection,
    eye_in_hand: View,
    eye_to_hand: View,
    /// The tag's black cells on the plate as rectangles (plate frame, metres).
    tag_rectangles: Vec<[Vector3<f64>; 4]>,
    /// The dots' centres and a dot's outline around its centre (plate frame, metres).
    dots: Vec<Vector3<f64>>,
    dot_outline: [Vector3<f64>; DOT_SIDES],
    /// Direction towards the light, base frame.
    light: Vector3<f64>,
    /// Each face's speckles (empty without `object_texture`).
    speckles: Vec<Vec<Speckle>>,
    rng: ChaCha8Rng,
}

impl SceneRenderer {
    pub fn new(scene: &Scene, settings: RenderSection) -> Result<Self, RenderError> {
        if !(settings.noise_sigma >= 0.0 && settings.blur_sigma >= 0.0) {
            return Err(RenderError::Invalid(format!(
                "noise_sigma {} and blur_sigma {} must be non-negative",
                settings.noise_sigma, settings.blur_sigma
            )));
        }
        let tag = TagFamily::tag36h11()?.pattern(scene.landmark.tag_id)?;
        let tag_rectangles = tag_rectangles(&scene.landmark, &tag);
        let dot_outline = std::array::from_fn(|k| {
            let a = std::f64::consts::TAU * k as f64 / DOT_SIDES as f64;
            scene.landmark.dot_radius * Vector3::new(a.cos(), a.sin(), 0.0)
        });
        Ok(SceneRenderer {
            scene: scene.clone(),
            settings,
            eye_in_hand: View::new(scene.eye_in_hand, 0.0)?,
            eye_to_hand: View::new(scene.eye_to_hand, 1.7)?,
            tag_rectangles,
            dots: scene.landmark.dots(),
            dot_outline,
            light: Vector3::new(0.3, -0.2, -1.0).normalize(),
            speckles: if settings.object_texture { speckles(&scene.object, settings.seed) } else { Vec::new() },
            rng: ChaCha8Rng::seed_from_u64(settings.seed),
        })
    }

    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The eye-in-hand image with the camera at `f_m_c`.
    pub fn render_eye_in_hand(&mut self, f_m_c: &Pose) -> Result<GrayImage, RenderError> {
        self.render_eye_in_hand_over(f_m_c, None)
    }

    /// The eye-to-hand image with the eye-in-hand camera (carrying the landmark) at `f_m_c`.
    pub fn render_eye_to_hand(&mut self, f_m_c: &Pose) -> Result<GrayImage, RenderError> {
        self.render_eye_to_hand_over(f_m_c, None)
    }

    /// Both images: (eye-in-hand, eye-to-hand).
    pub fn render(&mut self, f_m_c: &Pose) -> Result<(GrayImage, GrayImage), RenderError> {
        self.render_over(f_m_c, None)
    }

    /// Both images, drawn over the buffers of an earlier pair the caller is done with (a stream
    /// keeps its last frame anyway): no fresh 300 kB buffers, no page faults, per frame. The
    /// images are the same as [`SceneRenderer::render`]'s.
    pub fn render_over(
        &mut self,
        f_m_c: &Pose,
        done_with: Option<(GrayImage, GrayImage)>,
    ) -> Result<(GrayImage, GrayImage), RenderError> {
        let (eye_in_hand, eye_to_hand) = done_with.map_or((None, None), |(a, b)| (Some(a), Some(b)));
        Ok((self.render_eye_in_hand_over(f_m_c, eye_in_hand)?, self.render_eye_to_hand_over(f_m_c, eye_to_hand)?))
    }

    fn render_eye_in_hand_over(
        &mut self,
        f_m_c: &Pose,
        done_with: Option<GrayImage>,
    ) -> Result<GrayImage, RenderError> {
        let c_m_f = f_m_c.inverse();
        let c_m_o2 = self.scene.c_m_o2.truth;
        self.render_view(true, &c_m_f, &c_m_o2, done_with)
    }

    fn render_eye_to_hand_over(
        &mut self,
        f_m_c: &Pose,
        done_with: Option<GrayImage>,
    ) -> Result<GrayImage, RenderError> {
        let c2_m_f = self.scene.f_m_c2.truth.inverse();
        let c2_m_o2 = self.scene.c2_m_o2(f_m_c);
        self.render_view(false, &c2_m_f, &c2_m_o2, done_with)
    }

    fn render_view(
        &mut self,
        eye_in_hand: bool,
        x_m_f: &Pose,
        x_m_o2: &Pose,
        done_with: Option<GrayImage>,
    ) -> Result<GrayImage, RenderError> {
        let x_m_o = x_m_f * self.scene.f_m_o;
        let light = x_m_f.rotation * self.light;
        let view = if eye_in_hand { &mut self.eye_in_hand } else { &mut self.eye_to_hand };
        let intrinsics = view.camera.intrinsics;
        view.raster.clear();
        let object_depth = nearest_depth(self.scene.object.nodes.iter().map(|n| x_m_o * nalgebra::Point3::from(*n)));
        let landmark_depth =
            nearest_depth(self.scene.landmark.plate_corners().iter().map(|p| x_m_o2 * nalgebra::Point3::from(*p)));
        let landmark = Landmark {
            scene: &self.scene,
            tag: &self.tag_rectangles,
            dots: &self.dots,
            dot_outline: &self.dot_outline,
        };
        let object = Object { scene: &self.scene, speckles: &self.speckles };
        if landmark_depth < object_depth {
            landmark.draw(&mut view.raster, &intrinsics, x_m_o2);
            object.draw(&mut view.raster, &intrinsics, &x_m_o, &light, &mut view.nodes);
        } else {
            object.draw(&mut view.raster, &intrinsics, &x_m_o, &light, &mut view.nodes);
            landmark.draw(&mut view.raster, &intrinsics, x_m_o2);
        }
        let (width, height) = (view.camera.width, view.camera.height);
        let same_size = |image: &GrayImage| (image.width(), image.height()) == (width, height);
        let mut image = match done_with {
            // The last image of this view, untouched: the raster puts the background back in the
            // columns its shapes drew.
            Some(image) if same_size(&image) && view.stamp.is_some() && image.drawn() == view.stamp => image,
            // Any other image of the size: all of the background.
            Some(mut image) if same_size(&image) => {
                image.pixels_mut().copy_from_slice(&view.background);
                view.drawn.fill(NOTHING_DRAWN);
                image
            }
            _ => {
                view.drawn.fill(NOTHING_DRAWN);
                GrayImage::from_pixels(width, height, view.background.to_vec())
                    .map_err(|e| RenderError::Invalid(e.to_string()))?
            }
        };
        view.raster.resolve(image.pixels_mut(), &view.background, &mut view.drawn);
        view.stamp = None;
        if self.settings.blur_sigma > 0.0 {
            image = blur(&image, self.settings.blur_sigma)?;
        }
        if self.settings.noise_sigma > 0.0 {
            add_noise(image.pixels_mut(), self.settings.noise_sigma, &mut self.rng);
        }
        if self.settings.blur_sigma == 0.0 && self.settings.noise_sigma == 0.0 {
            let stamp = fresh_stamp();
            image.stamp_drawn(stamp);
            view.stamp = Some(stamp);
        }
        Ok(image)
    }
}

fn nearest_depth(points: impl Iterator<Item = nalgebra::Point3<f64>>) -> f64 {
    points.map(|p| p.z).filter(|z| *z > 0.0).fold(f64::INFINITY, f64::min)
}

/// Gray level of an object face (see the module doc).
fn face_intensity(scene: &Scene, face: usize, normal_in_view: &Vector3<f64>, light: &Vector3<f64>) -> f32 {
    let n_object = scene.object.face_normal(face);
    let albedo = if n_object.z.abs() > 0.7 {
        shade::ALBEDO_LEVEL
    } else if face.is_multiple_of(2) {
        shade::ALBEDO_LIGHT
    } else {
        shade::ALBEDO_DARK
    };
    let lambert = normal_in_view.dot(light).max(0.0);
    (255.0 * albedo * (0.85 + 0.15 * lambert)) as f32
}

/// What the object is drawn from.
struct Object<'a> {
    scene: &'a Scene,
    speckles: &'a [Vec<Speckle>],
}

impl Object<'_> {
    /// The faces seen from the front, each after its speckles (they lie on it, in front of it);
    /// `nodes` is scratch for the nodes in the view.
    fn draw(
        &self,
        raster: &mut Raster,
        intrinsics: &Intrinsics,
        x_m_o: &Pose,
        light: &Vector3<f64>,
        nodes: &mut Vec<Vector3<f64>>,
    ) {
        let scene = self.scene;
        nodes.clear();
        nodes.extend(scene.object.nodes.iter().map(|n| (x_m_o * nalgebra::Point3::from(*n)).coords));
        let mut vertices = Vec::new();
        for (f, face) in scene.object.faces.iter().enumerate() {
            let normal = x_m_o.rotation * scene.object.face_normal(f);
            // Back faces: the camera (the origin) is behind the face's plane.
            if normal.dot(&nodes[face[0]]) >= 0.0 {
                continue;
            }
            let intensity = face_intensity(scene, f, &normal, light);
            for speckle in self.speckles.get(f).into_iter().flatten() {
                let corners = speckle.corners.map(|c| (x_m_o * nalgebra::Point3::from(c)).coords);
                raster.polygon(intrinsics, &corners, intensity * speckle.shade);
            }
            vertices.clear();
            vertices.extend(face.iter().map(|&i| nodes[i]));
            raster.polygon(intrinsics, &vertices, intensity);
        }
    }
}

/// What the landmark is drawn from.
struct Landmark<'a> {
    scene: &'a Scene,
    tag: &'a [[Vector3<f64>; 4]],
    dots: &'a [Vector3<f64>],
    dot_outline: &'a [Vector3<f64>; DOT_SIDES],
}

impl Landmark<'_> {
    /// Dots and tag first (they lie on the plate, in front of it), then the plate.
    fn draw(&self, raster: &mut Raster, intrinsics: &Intrinsics, x_m_o2: &Pose) {
        let layout = &self.scene.landmark;
        let to_view = |p: &Vector3<f64>| (x_m_o2 * nalgebra::Point3::from(*p)).coords;
        let plate = layout.plate_corners().map(|p| to_view(&p));
        let normal = x_m_o2.rotation * Vector3::new(0.0, 0.0, -1.0);
        if normal.dot(&plate[0]) >= 0.0 {
            return;
        }
        for dot in self.dots {
            let outline = self.dot_outline.map(|offset| to_view(&(dot + offset)));
            raster.polygon(intrinsics, &outline, shade::DOT);
        }
        for rectangle in self.tag {
            raster.polygon(intrinsics, &rectangle.map(|corner| to_view(&corner)), shade::TAG);
        }
        raster.polygon(intrinsics, &plate, shade::PLATE);
    }
}

/// The tag's black cells where the layout puts them on the plate, as few rectangles: each row's
/// runs of black cells, merged down the rows while a run repeats (the tag's sides).
fn tag_rectangles(layout: &crate::world::landmark::LandmarkLayout, tag: &TagPattern) -> Vec<[Vector3<f64>; 4]> {
    let (total, at_border) = (tag.total_width, tag.width_at_border);
    let origin = layout.tag_cell_origin(total, at_border, 0, 0);
    let cell = layout.tag_size / at_border as f64;
    // Runs (first column, last column, first row, last row), open while the rows repeat them.
    let mut open: Vec<(u32, u32, u32, u32)> = Vec::new();
    let mut closed = Vec::new();
    for row in 0..total {
        let mut runs = Vec::new();
        let mut column = 0;
        while column < total {
            if tag.is_black(column, row) {
                let first = column;
                while column + 1 < total && tag.is_black(column + 1, row) {
                    column += 1;
                }
                runs.push((first, column));
            }
            column += 1;
        }
        let (kept, ended): (Vec<_>, Vec<_>) = open.into_iter().partition(|r| runs.contains(&(r.0, r.1)));
        closed.extend(ended);
        open = kept.into_iter().map(|(a, b, top, _)| (a, b, top, row)).collect();
        for (a, b) in runs {
            if !open.iter().any(|r| (r.0, r.1) == (a, b)) {
                open.push((a, b, row, row));
            }
        }
    }
    closed.extend(open);
    closed
        .into_iter()
        .map(|(first, last, top, bottom)| {
            let (x0, x1) = (origin.x + first as f64 * cell, origin.x + (last + 1) as f64 * cell);
            let (y0, y1) = (origin.y + top as f64 * cell, origin.y + (bottom + 1) as f64 * cell);
            [Vector3::new(x0, y0, 0.0), Vector3::new(x0, y1, 0.0), Vector3::new(x1, y1, 0.0), Vector3::new(x1, y0, 0.0)]
        })
        .collect()
}

/// [`backdrop`], made once a thread for each size and phase: it is a pure function of them, and
/// a campaign builds a renderer for every servoing. Per thread, not per process: a lock shared
/// by the campaign's workers would hide the hand-over from helgrind (std's locks are futexes).
fn shared_backdrop(width: u32, height: u32, phase: f64) -> Arc<[u8]> {
    /// Width, height and the phase's bits, with the pixels.
    type Made = RefCell<Vec<((u32, u32, u64), Arc<[u8]>)>>;
    thread_local! {
        static MADE: Made = const { RefCell::new(Vec::new()) };
    }
    let key = (width, height, phase.to_bits());
    MADE.with(|made| {
        if let Some((_, pixels)) = made.borrow().iter().find(|(k, _)| *k == key) {
            return Arc::clone(pixels);
        }
        let pixels: Arc<[u8]> = backdrop(width, height, phase).into();
        made.borrow_mut().push((key, Arc::clone(&pixels)));
        pixels
    })
}

/// A dark backdrop with smooth variations and a fine fixed texture (no strong edges).
fn backdrop(width: u32, height: u32, phase: f64) -> Vec<u8> {
    use std::f64::consts::TAU;
    let mut out = Vec::with_capacity(width as usize * height as usize);
    for v in 0..height {
        // The terms of the row, once a row (the same values as in the sum written out whole).
        let vf = v as f64;
        let (row_wave, row_shade) = (1.3 * (TAU * vf / 173.0 + phase).sin(), 7.0 * (TAU * vf / 97.0 + phase).cos());
        for u in 0..width {
            let uf = u as f64;
            let smooth = 35.0 + 14.0 * (TAU * uf / 211.0 + row_wave).sin() + row_shade;
            let hash = (u.wrapping_mul(73_856_093) ^ v.wrapping_mul(19_349_663)).wrapping_mul(2_654_435_761) >> 28;
            out.push((smooth + hash as f64 * 0.5 - 4.0).round().clamp(0.0, 255.0) as u8);
        }
    }
    out
}

fn blur(image: &GrayImage, sigma: f64) -> Result<GrayImage, RenderError> {
    use opencv::core::{Mat, Size, BORDER_REPLICATE};
    let src = image.to_mat().map_err(RenderError::Invalid)?;
    let mut dst = Mat::default();
    opencv::imgproc::gaussian_blur(&src, &mut dst, Size::new(0, 0), sigma, sigma, BORDER_REPLICATE)
        .map_err(|e| RenderError::Invalid(format!("blur: {}", e.message)))?;
    GrayImage::from_mat(&dst).map_err(RenderError::Invalid)
}

/// Additive Gaussian noise (Box–Muller), saturated to 0–255.
fn add_noise(pixels: &mut [u8], sigma: f64, rng: &mut ChaCha8Rng) {
    for pair in pixels.chunks_mut(2) {
        let u1: f64 = rng.random::<f64>().max(f64::MIN_POSITIVE);
        let u2: f64 = rng.random();
        let radius = sigma * (-2.0 * u1.ln()).sqrt();
        let angle = std::f64::consts::TAU * u2;
        for (p, n) in pair.iter_mut().zip([radius * angle.cos(), radius * angle.sin()]) {
            *p = (*p as f64 + n).round().clamp(0.0, 255.0) as u8;
        }
    }
}
