//! A small anti-aliased rasterizer for convex polygons, front to back with coverage saturation.
//!
//! Each pixel accumulates colour and coverage; a shape only adds the coverage still free
//! (OpenGL's "saturate" polygon antialiasing). Drawn nearest first, this removes hidden
//! surfaces, and faces sharing an edge split its pixels exactly, without the background bleeding
//! through the seam (which alpha blending would do). Pixel centres are at integer coordinates,
//! as in ViSP (u = column, v = row).
//!
//! Shapes are queued, then [`Raster::resolve`] draws them row by row, each row through every
//! shape in the order queued: the accumulators are one row long and stay in the processor's
//! cache, and a pixel sees the same shapes in the same order as when drawing shape by shape.
//! A polygon's fully covered pixels that no earlier shape of the row touched take their final
//! gray level at once (coverage 1 leaves nothing to the background, and nothing to the shapes
//! after it): the row keeps these spans and the ones touched, and the accumulators see only the
//! rest. Each row also restores the background only where an earlier image's shapes were: the
//! whole background is copied once, not every frame (at 640×480, that copy cost more than
//! drawing the shapes).

use crate::camera::{Intrinsics, IMAGE_SIDE_RANGE};
use nalgebra::{Vector2, Vector3};
use std::ops::Range;

/// Points closer than this to the camera plane are clipped (metres).
pub const NEAR: f64 = 0.01;

/// A row's columns drawn, when none were: an empty range.
pub const NOTHING_DRAWN: (usize, usize) = (1, 0);

/// 2⁵²: adding and subtracting it rounds a smaller f64 to an integer (to nearest).
const ROUND_F64: f64 = 4_503_599_627_370_496.0;
/// 2²³, the same for f32.
const ROUND_F32: f32 = 8_388_608.0;

/// `q.floor()` without a call to the maths library (baseline x86-64 has no rounding
/// instruction).
#[inline]
fn floor(q: f64) -> f64 {
    if q.abs() < ROUND_F64 {
        // Sums beyond 2⁵² in magnitude are spaced by 1: the rounding is to an integer.
        let nearest = if q < 0.0 { (q - ROUND_F64) + ROUND_F64 } else { (q + ROUND_F64) - ROUND_F64 };
        if nearest > q {
            nearest - 1.0
        } else {
            nearest
        }
    } else {
        q.floor()
    }
}

#[inline]
fn ceil(q: f64) -> f64 {
    -floor(-q)
}

/// Colour and coverage accumulators of one image row, and the shapes queued for the image.
pub struct Raster {
    width: usize,
    height: usize,
    colour: Vec<f32>,
    coverage: Vec<f32>,
    edges: Vec<Edge>,
    shapes: Vec<Polygon>,
    /// Scratch of [`Raster::polygon`], kept to draw without allocating.
    clipped: Vec<Vector3<f64>>,
    pixels: Vec<Vector2<f64>>,
    /// The row being drawn: the columns some shape touched, and those already final in the image.
    touched: Spans,
    solid: Spans,
    /// Scratch: a polygon row's columns found fresh.
    fresh: Vec<(usize, usize)>,
}

/// Sorted, disjoint, non-adjacent inclusive column ranges of one row.
#[derive(Debug, Default)]
struct Spans(Vec<(usize, usize)>);

impl Spans {
    fn clear(&mut self) {
        self.0.clear();
    }

    /// Adds `lo..=hi`, merging it with the ranges it overlaps or touches.
    fn insert(&mut self, lo: usize, hi: usize) {
        let ranges = &mut self.0;
        // First range that ends at or after lo - 1 (could merge), and the first after hi + 1.
        let start = ranges.partition_point(|&(_, b)| b + 1 < lo);
        let end = ranges.partition_point(|&(a, _)| a <= hi + 1);
        if start == end {
            ranges.insert(start, (lo, hi));
        } else {
            let merged = (lo.min(ranges[start].0), hi.max(ranges[end - 1].1));
            ranges[start] = merged;
            ranges.drain(start + 1..end);
        }
    }

    /// Calls `f` on each maximal range of `lo..=hi` that no range holds.
    #[inline]
    fn for_each_gap(&self, lo: usize, hi: usize, mut f: impl FnMut(usize, usize)) {
        let mut next = lo;
        for &(a, b) in &self.0 {
            if b < next {
                continue;
            }
            if a > hi {
                break;
            }
            if a > next {
                f(next, a - 1);
            }
            next = b + 1;
            if next > hi {
                return;
            }
        }
        if next <= hi {
            f(next, hi);
        }
    }
}

/// A straight edge `a u + b v + c`, positive inside, (a, b) of unit norm: the signed distance.
#[derive(Clone, Copy)]
struct Edge {
    a: f64,
    b: f64,
    c: f64,
}

/// A convex polygon: its edges in [`Raster::edges`], rows `first..=last`.
struct Polygon {
    edges: Range<usize>,
    rows: (usize, usize),
    intensity: f32,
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
        Ok(Raster {
            width: width as usize,
            height: height as usize,
            colour: vec![0.0; width as usize],
            coverage: vec![0.0; width as usize],
            edges: Vec::new(),
            shapes: Vec::new(),
            clipped: Vec::new(),
            pixels: Vec::new(),
            touched: Spans::default(),
            solid: Spans::default(),
            fresh: Vec::new(),
        })
    }

    pub fn width(&self) -> usize {
        self.width
    }

    pub fn height(&self) -> usize {
        self.height
    }

    /// Forgets the shapes of the previous image.
    pub fn clear(&mut self) {
        self.edges.clear();
        self.shapes.clear();
    }

    /// A convex polygon given by its vertices in the camera frame (any winding), clipped at the
    /// near plane, of uniform `intensity` (0–255).
    pub fn polygon(&mut self, camera: &Intrinsics, vertices: &[Vector3<f64>], intensity: f32) {
        let (mut clipped, mut pixels) = (std::mem::take(&mut self.clipped), std::mem::take(&mut self.pixels));
        clipped.clear();
        for_each_clipped(vertices, |p| clipped.push(p));
        if clipped.len() >= 3 {
            pixels.clear();
            pixels.extend(clipped.iter().map(|p| camera.to_pixel(&Vector2::new(p.x / p.z, p.y / p.z))));
            self.polygon_2d(&pixels, intensity);
        }
        (self.clipped, self.pixels) = (clipped, pixels);
    }

    /// A convex polygon in pixel coordinates.
    pub fn polygon_2d(&mut self, pixels: &[Vector2<f64>], intensity: f32) {
        let start = self.edges.len();
        if !push_edges(pixels, &mut self.edges) {
            self.edges.truncate(start);
            return;
        }
        let (mut v_lo, mut v_hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for p in pixels {
            v_lo = v_lo.min(p.y);
            v_hi = v_hi.max(p.y);
        }
        let first_row = (v_lo - 1.0).ceil().max(0.0);
        let last_row = (v_hi + 1.0).floor().min(self.height as f64 - 1.0);
        if first_row > last_row {
            self.edges.truncate(start);
            return;
        }
        let rows = (first_row as usize, last_row as usize);
        self.shapes.push(Polygon { edges: start..self.edges.len(), rows, intensity });
    }

    /// Draws the queued shapes over `image` (width × height), which holds `background` but in
    /// the columns `drawn` gives for each row (an earlier image's shapes, [`NOTHING_DRAWN`] for
    /// none): those are restored first, row by row as they are drawn, and `drawn` then holds the
    /// columns drawn here. Nothing else is written: a renderer handed back its last image
    /// redraws only where shapes were and are, not the whole background.
    pub fn resolve(&mut self, image: &mut [u8], background: &[u8], drawn: &mut [(usize, usize)]) {
        let width = self.width;
        let rows = self.shapes.iter().map(|s| s.rows).fold(None, |all: Option<(usize, usize)>, (a, b)| {
            Some(all.map_or((a, b), |(lo, hi)| (lo.min(a), hi.max(b))))
        });
        for (v, drawn) in drawn.iter_mut().enumerate().take(self.height) {
            let shapes_here = rows.is_some_and(|(first, last)| (first..=last).contains(&v));
            let (a, b) = std::mem::replace(drawn, NOTHING_DRAWN);
            if a > b && !shapes_here {
                continue;
            }
            let row = &mut image[v * width..(v + 1) * width];
            if a <= b {
                row[a..=b].copy_from_slice(&background[v * width + a..=v * width + b]);
            }
            if !shapes_here {
                continue;
            }
            self.draw_row(v, row);
            let Raster { colour, coverage, touched, solid, .. } = self;
            for &(lo, hi) in &touched.0 {
                solid.for_each_gap(lo, hi, |a, b| {
                    let (colour, coverage) = (&mut colour[a..=b], &mut coverage[a..=b]);
                    for ((out, colour), coverage) in
                        row[a..=b].iter_mut().zip(colour.iter_mut()).zip(coverage.iter_mut())
                    {
                        // Uncovered pixels keep the background: 0 + 1 · background.
                        *out = round_to_u8(*colour + (1.0 - *coverage) * *out as f32);
                        *colour = 0.0;
                        *coverage = 0.0;
                    }
                });
            }
            if let (Some(&(lo, _)), Some(&(_, hi))) = (touched.0.first(), touched.0.last()) {
                *drawn = (lo, hi);
            }
        }
    }

    /// Draws row `v` of every shape: the pixels a polygon covers first and fully into `row`
    /// (the image's row), the others into the accumulators. Leaves the row's touched and final
    /// columns in `self.touched` and `self.solid`.
    fn draw_row(&mut self, v: usize, row: &mut [u8]) {
        let Raster { width, colour, coverage, edges, shapes, touched, solid, fresh, .. } = self;
        touched.clear();
        solid.clear();
        for shape in shapes.iter() {
            let (first, last) = shape.rows;
            if v < first || v > last {
                continue;
            }
            let mut target = RowTarget { colour, coverage, image: row, touched, solid, fresh };
            if let Some((lo, hi)) = polygon_row(&edges[shape.edges.clone()], v, shape.intensity, *width, &mut target) {
                touched.insert(lo, hi);
            }
        }
    }
}

/// Where a shape's row is drawn: the accumulators, the image's row, and the row's spans.
struct RowTarget<'a> {
    colour: &'a mut [f32],
    coverage: &'a mut [f32],
    image: &'a mut [u8],
    touched: &'a Spans,
    solid: &'a mut Spans,
    fresh: &'a mut Vec<(usize, usize)>,
}

/// Adds `cover` of `intensity`, within the coverage still free.
#[inline]
fn add(colour: &mut f32, coverage: &mut f32, cover: f32, intensity: f32) {
    let free = 1.0 - *coverage;
    let taken = cover.min(free);
    if taken > 0.0 {
        *coverage += taken;
        *colour += taken * intensity;
    }
}

/// Row `v` of a convex polygon; the columns it spans.
fn polygon_row(
    edges: &[Edge],
    v: usize,
    intensity: f32,
    width: usize,
    target: &mut RowTarget,
) -> Option<(usize, usize)> {
    let vf = v as f64;
    let [outer, inner] = spans(edges, vf, width);
    let (lo, hi) = outer?;
    // Pixels at least half a pixel inside every edge are fully covered; the inner span lies
    // within the outer one, clamped to it all the same.
    let (full_lo, full_hi) = match inner {
        Some((a, b)) if a.max(lo) <= b.min(hi) => (a.max(lo), b.min(hi)),
        _ => (hi + 1, hi),
    };
    let RowTarget { colour, coverage, image, touched, solid, fresh } = target;
    if full_lo <= full_hi {
        // Fully covered and untouched: coverage 0 + 1, colour 0 + 1 · intensity, so the pixel
        // resolves to round(intensity + 0 · background), and no later shape adds to it.
        fresh.clear();
        touched.for_each_gap(full_lo, full_hi, |a, b| fresh.push((a, b)));
        if !fresh.is_empty() {
            let level = round_to_u8(intensity);
            for &(a, b) in fresh.iter() {
                image[a..=b].fill(level);
                solid.insert(a, b);
            }
        }
    }
    let partial = |u: usize| {
        let uf = u as f64;
        (nearest_edge(edges, uf, vf) + 0.5).clamp(0.0, 1.0) as f32
    };
    // A final pixel has coverage 1: this shape would add nothing to it.
    solid.for_each_gap(lo, hi, |a, b| {
        for u in a..(b + 1).min(full_lo) {
            add(&mut colour[u], &mut coverage[u], partial(u), intensity);
        }
        let (f_lo, f_hi) = (a.max(full_lo), b.min(full_hi));
        if f_lo <= f_hi {
            for (colour, coverage) in colour[f_lo..=f_hi].iter_mut().zip(&mut coverage[f_lo..=f_hi]) {
                // `add` with cover 1, without the branch: adding 0 changes nothing.
                let taken = 1.0 - *coverage;
                let taken = if taken > 0.0 { taken } else { 0.0 };
                *coverage += taken;
                *colour += taken * intensity;
            }
        }
        for u in a.max(full_hi + 1)..=b {
            add(&mut colour[u], &mut coverage[u], partial(u), intensity);
        }
    });
    Some((lo, hi))
}

/// `value.round().clamp(0.0, 255.0) as u8` (NaN gives 0), in operations that vectorize.
#[inline]
fn round_to_u8(value: f32) -> u8 {
    // NaN fails the comparison and gives 0, as `NaN as u8` does.
    let value = if value >= 0.0 { value.min(255.0) } else { 0.0 };
    // Below 2²³, adding 2²³ rounds to the nearest integer (ties to even) and holds it in the low
    // mantissa bits.
    let bits = (value + ROUND_F32).to_bits();
    let nearest = f32::from_bits(bits) - ROUND_F32;
    // Ties to even and half away from zero differ only on a tie rounded down; value − nearest
    // is exact.
    let tie_down = (value - nearest == 0.5) as u32;
    ((bits + tie_down) & 0xff) as u8
}

/// Columns `lo..=hi` of row `v` where every edge distance exceeds -0.5 (the pixels touched)
/// and where it exceeds 0.5 (the pixels covered).
fn spans(edges: &[Edge], v: f64, width: usize) -> [Option<(usize, usize)>; 2] {
    const THRESHOLDS: [f64; 2] = [-0.5, 0.5];
    let mut lo = [0.0f64; 2];
    let mut hi = [width as f64 - 1.0; 2];
    let mut empty = [false; 2];
    for e in edges {
        let k = e.b * v + e.c;
        for (t, threshold) in THRESHOLDS.into_iter().enumerate() {
            if e.a.abs() < 1e-12 {
                empty[t] |= k <= threshold;
            } else {
                let bound = (threshold - k) / e.a;
                if e.a > 0.0 {
                    lo[t] = lo[t].max(bound);
                } else {
                    hi[t] = hi[t].min(bound);
                }
            }
        }
    }
    std::array::from_fn(|t| {
        let (lo, hi) = (ceil(lo[t]), floor(hi[t]));
        (!empty[t] && lo <= hi).then_some((lo as usize, hi as usize))
    })
}

/// The smallest of the edges' signed distances at (u, v); min is exact, so four running
/// minima (shorter chains of dependent operations) give the same value as one.
#[inline]
fn nearest_edge(edges: &[Edge], u: f64, v: f64) -> f64 {
    let mut least = [f64::INFINITY; 4];
    let mut chunks = edges.chunks_exact(4);
    for chunk in &mut chunks {
        for (least, e) in least.iter_mut().zip(chunk) {
            *least = least.min(e.a * u + e.b * v + e.c);
        }
    }
    let rest = chunks.remainder().iter().map(|e| e.a * u + e.b * v + e.c).fold(f64::INFINITY, f64::min);
    least[0].min(least[1]).min(least[2].min(least[3])).min(rest)
}

/// Appends the inward edge lines of a convex polygon; false when it is degenerate.
fn push_edges(pixels: &[Vector2<f64>], edges: &mut Vec<Edge>) -> bool {
    let n = pixels.len();
    let area: f64 = (0..n).map(|i| pixels[i].perp(&pixels[(i + 1) % n])).sum::<f64>() * 0.5;
    if !area.is_finite() || area.abs() < 1e-9 {
        return false;
    }
    let sign = area.signum();
    let start = edges.len();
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
    edges.len() - start >= 3
}

/// Sutherland–Hodgman clipping against the plane z = [`NEAR`].
pub fn clip_near(vertices: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
    let mut out = Vec::with_capacity(vertices.len() + 2);
    for_each_clipped(vertices, |p| out.push(p));
    out
}

fn for_each_clipped(vertices: &[Vector3<f64>], mut emit: impl FnMut(Vector3<f64>)) {
    let n = vertices.len();
    for i in 0..n {
        let (p, q) = (vertices[i], vertices[(i + 1) % n]);
        let (p_in, q_in) = (p.z >= NEAR, q.z >= NEAR);
        if p_in {
            emit(p);
        }
        if p_in != q_in {
            let t = (NEAR - p.z) / (q.z - p.z);
            emit(p + t * (q - p));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Coverage of every pixel after drawing the queued shapes (1 where a pixel was final at once).
    fn coverage(raster: &mut Raster) -> Vec<f32> {
        let mut all = vec![0.0; raster.width * raster.height];
        let mut row = vec![0u8; raster.width];
        for v in 0..raster.height {
            raster.draw_row(v, &mut row);
            let line = &mut all[v * raster.width..(v + 1) * raster.width];
            line.copy_from_slice(&raster.coverage);
            for &(a, b) in &raster.solid.0 {
                line[a..=b].fill(1.0);
            }
            raster.coverage.fill(0.0);
            raster.colour.fill(0.0);
        }
        all
    }

    #[test]
    fn spans_merge_and_give_their_gaps() {
        let mut spans = Spans::default();
        for (a, b) in [(10, 12), (20, 25), (13, 14), (30, 30), (26, 28), (0, 1)] {
            spans.insert(a, b);
        }
        assert_eq!(spans.0, vec![(0, 1), (10, 14), (20, 28), (30, 30)]);
        let mut gaps = Vec::new();
        spans.for_each_gap(0, 40, |a, b| gaps.push((a, b)));
        assert_eq!(gaps, vec![(2, 9), (15, 19), (29, 29), (31, 40)]);
        gaps.clear();
        spans.for_each_gap(11, 21, |a, b| gaps.push((a, b)));
        assert_eq!(gaps, vec![(15, 19)]);
        gaps.clear();
        spans.for_each_gap(21, 27, |a, b| gaps.push((a, b)));
        assert!(gaps.is_empty());
        spans.insert(2, 29);
        assert_eq!(spans.0, vec![(0, 30)]);
    }

    #[test]
    fn a_square_covers_its_area() {
        let mut raster = Raster::new(40, 30).expect("raster");
        let square =
            [Vector2::new(10.3, 5.2), Vector2::new(20.3, 5.2), Vector2::new(20.3, 15.2), Vector2::new(10.3, 15.2)];
        raster.polygon_2d(&square, 200.0);
        let area: f32 = coverage(&mut raster).iter().sum();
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
        let seam = coverage(&mut raster)[10 * 40 + 17];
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

    #[test]
    fn rounding_matches_the_library_round() {
        for value in
            [-3.0f32, -0.5, -0.49, 0.0, 0.49999997, 0.5, 1.5, 2.5, 127.49, 254.5, 254.99, 255.2, 300.0, f32::NAN]
        {
            assert_eq!(round_to_u8(value), value.round().clamp(0.0, 255.0) as u8, "{value}");
        }
        // Every tie and its two neighbours, where ties to even and half away from zero part.
        for k in 0..257 {
            let tie = k as f32 + 0.5;
            for value in [f32::from_bits(tie.to_bits() - 1), tie, f32::from_bits(tie.to_bits() + 1)] {
                assert_eq!(round_to_u8(value), value.round().clamp(0.0, 255.0) as u8, "{value}");
            }
        }
        let mut value = -2.0f32;
        while value < 258.0 {
            assert_eq!(round_to_u8(value), value.round().clamp(0.0, 255.0) as u8, "{value}");
            value += 0.001;
        }
    }
}
