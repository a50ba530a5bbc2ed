//! Speckles printed on the object's faces: small dark squares scattered at random (seeded) inside
//! each face, away from its edges. A real object has texture and ViSP's KLT needs corners to
//! follow; the uniform faces of the default rendering have none.

use crate::world::cad::CadModel;
use nalgebra::{Vector2, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Side of a speckle, metres.
pub const SIDE_M: (f64, f64) = (0.006, 0.011);
/// Least distance from a speckle's centre to its face's edges, metres: the moving edges search
/// a few pixels either side of the model edges, and a speckle there would pull them.
pub const EDGE_CLEARANCE_M: f64 = 0.016;
/// Least distance between two speckle centres, metres.
pub const SPACING_M: f64 = 0.016;
/// Speckle brightness as a share of its face's, drawn in this range.
pub const SHADE: (f32, f32) = (0.45, 0.75);

/// One speckle: its corners in the object frame, on its face's plane, and its shade.
#[derive(Debug, Clone, PartialEq)]
pub struct Speckle {
    pub corners: [Vector3<f64>; 4],
    pub shade: f32,
}

/// The speckles of every face of `model`, face by face, the same for the same `seed`.
pub fn speckles(model: &CadModel, seed: u64) -> Vec<Vec<Speckle>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..model.faces.len()).map(|f| face_speckles(model, f, &mut rng)).collect()
}

/// Poisson-disc speckles inside one convex face, as many as fit after a fixed number of tries.
fn face_speckles(model: &CadModel, face: usize, rng: &mut ChaCha8Rng) -> Vec<Speckle> {
    let vertices: Vec<Vector3<f64>> = model.faces[face].iter().map(|&i| model.nodes[i]).collect();
    let normal = model.face_normal(face);
    let origin = vertices[0];
    let u = (vertices[1] - origin).normalize();
    let w = normal.cross(&u);
    let flat: Vec<Vector2<f64>> =
        vertices.iter().map(|p| Vector2::new((p - origin).dot(&u), (p - origin).dot(&w))).collect();
    let (lo, hi) =
        flat.iter().fold((Vector2::repeat(f64::INFINITY), Vector2::repeat(f64::NEG_INFINITY)), |(lo, hi), p| {
            (lo.inf(p), hi.sup(p))
        });
    let mut centres: Vec<Vector2<f64>> = Vec::new();
    let mut out = Vec::new();
    for _ in 0..400 {
        let c = Vector2::new(rng.random_range(lo.x..=hi.x), rng.random_range(lo.y..=hi.y));
        let clear = inside_by(&flat, &c) >= EDGE_CLEARANCE_M;
        if !clear || centres.iter().any(|o| (o - c).norm() < SPACING_M) {
            continue;
        }
        let side = rng.random_range(SIDE_M.0..=SIDE_M.1);
        let turn = rng.random_range(0.0..std::f64::consts::FRAC_PI_2);
        let shade = rng.random_range(SHADE.0..=SHADE.1);
        let corners = std::array::from_fn(|k| {
            let a = turn + k as f64 * std::f64::consts::FRAC_PI_2;
            let p = c + 0.5 * std::f64::consts::SQRT_2 * side * Vector2::new(a.cos(), a.sin());
            origin + p.x * u + p.y * w
        });
        centres.push(c);
        out.push(Speckle { corners, shade });
    }
    out
}

/// Distance from `p` to the nearest edge of the convex polygon `flat` (either winding), negative
/// outside.
fn inside_by(flat: &[Vector2<f64>], p: &Vector2<f64>) -> f64 {
    let area2: f64 = (0..flat.len()).map(|i| flat[i].perp(&flat[(i + 1) % flat.len()])).sum();
    let sign = area2.signum();
    (0..flat.len())
        .map(|i| {
            let (a, b) = (flat[i], flat[(i + 1) % flat.len()]);
            sign * (b - a).perp(&(p - a)) / (b - a).norm()
        })
        .fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn slab() -> CadModel {
        // A 0.1 × 0.06 × 0.02 box, faces counter-clockwise seen from outside.
        let (x, y, z) = (0.1, 0.06, 0.02);
        let nodes = (0..8)
            .map(|i| {
                Vector3::new(
                    if i & 1 == 0 { 0.0 } else { x },
                    if i & 2 == 0 { 0.0 } else { y },
                    if i & 4 == 0 { 0.0 } else { z },
                )
            })
            .collect();
        let faces = vec![
            vec![0, 2, 3, 1],
            vec![4, 5, 7, 6],
            vec![0, 1, 5, 4],
            vec![2, 6, 7, 3],
            vec![0, 4, 6, 2],
            vec![1, 3, 7, 5],
        ];
        CadModel { nodes, faces }
    }

    #[test]
    fn speckles_lie_on_their_face_clear_of_its_edges_and_of_each_other() {
        let model = slab();
        let all = speckles(&model, 3);
        assert_eq!(all.len(), 6);
        // The 0.1 × 0.06 faces hold some; the 0.02-wide ones are narrower than twice the clearance.
        assert!(all[0].len() >= 4 && all[1].len() >= 4, "{} {}", all[0].len(), all[1].len());
        assert!(all[2..].iter().all(|f| f.is_empty()));
        for (f, face) in all.iter().enumerate() {
            let normal = model.face_normal(f);
            let origin = model.nodes[model.faces[f][0]];
            for s in face {
                for c in &s.corners {
                    assert!((c - origin).dot(&normal).abs() < 1e-12, "off the face's plane");
                    assert!(c.x > 0.0 && c.x < 0.1 && c.y > 0.0 && c.y < 0.06, "outside the face: {c:?}");
                }
                let centre = s.corners.iter().sum::<Vector3<f64>>() / 4.0;
                for other in face.iter().filter(|o| *o != s) {
                    let d = (other.corners.iter().sum::<Vector3<f64>>() / 4.0 - centre).norm();
                    assert!(d >= SPACING_M - 1e-12, "two speckles {d} m apart");
                }
                assert!(s.shade >= SHADE.0 && s.shade <= SHADE.1);
            }
        }
        assert_eq!(speckles(&model, 3), all, "seeded");
        assert_ne!(speckles(&model, 4), all);
    }

    #[test]
    fn inside_by_is_signed() {
        let square = [Vector2::new(0.0, 0.0), Vector2::new(1.0, 0.0), Vector2::new(1.0, 1.0), Vector2::new(0.0, 1.0)];
        assert!((inside_by(&square, &Vector2::new(0.5, 0.25)) - 0.25).abs() < 1e-12);
        assert!((inside_by(&square, &Vector2::new(1.5, 0.5)) + 0.5).abs() < 1e-12);
        let reversed: Vec<_> = square.iter().rev().copied().collect();
        assert!((inside_by(&reversed, &Vector2::new(0.5, 0.25)) - 0.25).abs() < 1e-12);
    }
}
