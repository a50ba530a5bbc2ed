//! Issue 4: rendered model nodes and dot centres agree with the analytic pinhole projection within
//! 0.5 px, measured on the rendered images (sub-pixel corners for nodes, intensity centroids for
//! dots), for poses that put the object and the landmark across the image borders.

use constrained_servo::geometry::Pose;
use constrained_servo::image::GrayImage;
use constrained_servo::render::scene::{shade, SceneRenderer};
use constrained_servo::world::robot::Robot;
use constrained_servo::world::scene::Scene;
use nalgebra::{Translation3, UnitQuaternion, Vector2, Vector3};
use std::path::Path;

/// A model edge as its two node indices.
type Edge = (usize, usize);
/// An image line through two points.
type Line = (Vector2<f64>, Vector2<f64>);

const TOLERANCE_PX: f64 = 0.5;
/// Corners and dots closer than this to the border are not measured (their window is cut).
const MARGIN_PX: f64 = 10.0;

fn world() -> (Scene, SceneRenderer, Pose) {
    let (scenario, scene) = Scene::load(Path::new("data/scenarios/world_default.toml")).expect("scenario");
    let robot = Robot::new(scenario.q_start(), scenario.robot_settings()).expect("robot");
    let renderer = SceneRenderer::new(&scene, scenario.render).expect("renderer");
    (scene, renderer, robot.f_m_c().expect("fMc"))
}

/// Camera shifted in its own frame (metres) and turned about its optical axis.
fn shifted(f_m_c0: &Pose, dx: f64, dy: f64, dz: f64, roll: f64) -> Pose {
    f_m_c0 * Pose::from_parts(Translation3::new(dx, dy, dz), UnitQuaternion::from_axis_angle(&Vector3::z_axis(), roll))
}

fn inside(p: &Vector2<f64>, image: &GrayImage) -> bool {
    p.x >= MARGIN_PX
        && p.y >= MARGIN_PX
        && p.x <= image.width() as f64 - 1.0 - MARGIN_PX
        && p.y <= image.height() as f64 - 1.0 - MARGIN_PX
}

/// Nodes on at least one face turned towards the camera.
fn visible_nodes(scene: &Scene, c_m_o: &Pose) -> Vec<usize> {
    let mut visible = vec![false; scene.object.nodes.len()];
    for (f, face) in scene.object.faces.iter().enumerate() {
        let normal = c_m_o.rotation * scene.object.face_normal(f);
        let point = c_m_o.transform_point(&scene.object.nodes[face[0]].into()).coords;
        if normal.dot(&point) < -1e-3 * point.norm() {
            face.iter().for_each(|&i| visible[i] = true);
        }
    }
    (0..visible.len()).filter(|&i| visible[i]).collect()
}

/// Bilinear intensity at (u, v).
fn sample(image: &GrayImage, u: f64, v: f64) -> f64 {
    let (u0, v0) = (u.floor(), v.floor());
    let (a, b) = (u - u0, v - v0);
    let at = |du: f64, dv: f64| image.get((u0 + du) as u32, (v0 + dv) as u32) as f64;
    (1.0 - b) * ((1.0 - a) * at(0.0, 0.0) + a * at(1.0, 0.0)) + b * ((1.0 - a) * at(0.0, 1.0) + a * at(1.0, 1.0))
}

/// The image line along the analytic segment p → q, fitted to sub-pixel edge points found on the
/// rendered image (mid-level crossings of profiles across the segment's middle half):
/// (a point, a unit direction).
fn measured_line(image: &GrayImage, p: &Vector2<f64>, q: &Vector2<f64>) -> Option<(Vector2<f64>, Vector2<f64>)> {
    let length = (q - p).norm();
    if length < 16.0 {
        return None;
    }
    let d = (q - p) / length;
    let n = Vector2::new(-d.y, d.x);
    let mut points = Vec::new();
    let mut s = 0.25 * length;
    while s <= 0.75 * length {
        let c = p + s * d;
        let profile: Vec<(f64, f64)> =
            (-16..=16).map(|k| k as f64 * 0.25).map(|t| (t, sample(image, c.x + t * n.x, c.y + t * n.y))).collect();
        let mean = |lo: f64, hi: f64| {
            let values: Vec<f64> = profile.iter().filter(|(t, _)| *t >= lo && *t <= hi).map(|(_, i)| *i).collect();
            values.iter().sum::<f64>() / values.len() as f64
        };
        let (minus, plus) = (mean(-4.0, -2.5), mean(2.5, 4.0));
        if (plus - minus).abs() >= 20.0 {
            let mid = 0.5 * (minus + plus);
            let crossing =
                profile.windows(2).find(|w| (w[0].1 - mid) * (w[1].1 - mid) <= 0.0 && w[0].0 >= -2.5 && w[1].0 <= 2.5);
            if let Some(w) = crossing {
                let t = w[0].0 + (mid - w[0].1) / (w[1].1 - w[0].1) * (w[1].0 - w[0].0);
                points.push(c + t * n);
            }
        }
        s += 2.0;
    }
    if points.len() < 5 {
        return None;
    }
    let centre = points.iter().sum::<Vector2<f64>>() / points.len() as f64;
    let scatter = points.iter().map(|x| (x - centre) * (x - centre).transpose()).sum::<nalgebra::Matrix2<f64>>();
    let eigen = scatter.symmetric_eigen();
    let major = if eigen.eigenvalues[0] > eigen.eigenvalues[1] { 0 } else { 1 };
    Some((centre, eigen.eigenvectors.column(major).into_owned()))
}

fn intersect(a: &(Vector2<f64>, Vector2<f64>), b: &(Vector2<f64>, Vector2<f64>)) -> Vector2<f64> {
    // a.0 + s a.1 = b.0 + t b.1
    let m = nalgebra::Matrix2::from_columns(&[a.1, -b.1]);
    let st = m.try_inverse().map(|inv| inv * (b.0 - a.0)).unwrap_or_default();
    a.0 + st.x * a.1
}

/// Darkness-weighted centroid in a disc of `radius` around `at`.
fn dot_centroid(image: &GrayImage, at: &Vector2<f64>, radius: f64) -> Vector2<f64> {
    let (mut sum, mut su, mut sv) = (0.0, 0.0, 0.0);
    let r = radius.ceil() as i64;
    for dv in -r..=r {
        for du in -r..=r {
            let (u, v) = (at.x.round() as i64 + du, at.y.round() as i64 + dv);
            if ((u as f64 - at.x).powi(2) + (v as f64 - at.y).powi(2)).sqrt() > radius {
                continue;
            }
            let w = (shade::PLATE as f64 - image.get(u as u32, v as u32) as f64).max(0.0);
            sum += w;
            su += w * u as f64;
            sv += w * v as f64;
        }
    }
    Vector2::new(su / sum, sv / sum)
}

#[test]
fn model_nodes_are_rendered_where_they_project() {
    let (scene, mut renderer, f_m_c0) = world();
    let poses = [
        shifted(&f_m_c0, 0.0, 0.0, 0.0, 0.0),
        shifted(&f_m_c0, 0.0, 0.0, 0.05, 0.6),
        shifted(&f_m_c0, 0.15, 0.0, 0.0, 0.0),     // object across the left border
        shifted(&f_m_c0, -0.14, 0.05, 0.0, 0.3),   // right border
        shifted(&f_m_c0, 0.0, 0.12, 0.0, -0.4),    // top border
        shifted(&f_m_c0, 0.05, -0.11, -0.05, 0.0), // bottom border
    ];
    let (mut measured, mut worst, mut cut) = (0, 0.0f64, 0);
    for (k, f_m_c) in poses.iter().enumerate() {
        let image = renderer.render_eye_in_hand(f_m_c).expect("render");
        let c_m_o = scene.c_m_o(f_m_c);
        let nodes = scene.object_nodes_in_camera(f_m_c);
        let projected: Vec<Option<Vector2<f64>>> =
            nodes.iter().map(|n| scene.eye_in_hand.intrinsics.project(n)).collect();
        if projected.iter().flatten().any(|p| !inside(p, &image)) {
            cut += 1;
        }
        // Edges of faces turned towards the camera, measured as image lines.
        // An edge of a face seen as a sliver (less than 6 px across) has no uniform side to
        // measure against: it is left out.
        let mut lines: Vec<(Edge, Line)> = Vec::new();
        let mut thin: Vec<(usize, usize)> = Vec::new();
        let front = |f: usize| {
            let face = &scene.object.faces[f];
            (c_m_o.rotation * scene.object.face_normal(f)).dot(&nodes[face[0]]) < 0.0
        };
        for (f, face) in scene.object.faces.iter().enumerate().filter(|(f, _)| front(*f)) {
            for k in 0..face.len() {
                let (a, b) = (face[k], face[(k + 1) % face.len()]);
                let (Some(pa), Some(pb)) = (projected[a], projected[b]) else { continue };
                let d = (pb - pa).normalize();
                let across =
                    face.iter().filter_map(|&j| projected[j]).map(|x| (x - pa).perp(&d).abs()).fold(0.0, f64::max);
                if across < 6.0 {
                    thin.push((a.min(b), a.max(b)));
                }
            }
            let _ = f;
        }
        for (_, face) in scene.object.faces.iter().enumerate().filter(|(f, _)| front(*f)) {
            for k in 0..face.len() {
                let (a, b) = (face[k].min(face[(k + 1) % face.len()]), face[k].max(face[(k + 1) % face.len()]));
                if lines.iter().any(|(e, _)| *e == (a, b)) || thin.contains(&(a, b)) {
                    continue;
                }
                let (Some(pa), Some(pb)) = (projected[a], projected[b]) else { continue };
                if !inside(&pa, &image) || !inside(&pb, &image) {
                    continue;
                }
                if let Some(line) = measured_line(&image, &pa, &pb) {
                    lines.push(((a, b), line));
                }
            }
        }
        for i in visible_nodes(&scene, &c_m_o) {
            let Some(p) = projected[i].filter(|p| inside(p, &image)) else { continue };
            let incident: Vec<&(Vector2<f64>, Vector2<f64>)> =
                lines.iter().filter(|(e, _)| e.0 == i || e.1 == i).map(|(_, l)| l).collect();
            // The best-conditioned pair of incident lines (closest to perpendicular, 20° at least).
            let mut best: Option<(f64, Vector2<f64>)> = None;
            for (x, a) in incident.iter().enumerate() {
                for b in &incident[x + 1..] {
                    let sine = a.1.perp(&b.1).abs();
                    if sine > 0.34 && best.is_none_or(|(s, _)| sine > s) {
                        best = Some((sine, intersect(a, b)));
                    }
                }
            }
            let Some((_, found)) = best else { continue };
            let error = (found - p).norm();
            assert!(
                error <= TOLERANCE_PX,
                "pose {k}, node {i}: rendered at {found:?}, projects to {p:?} ({error:.3} px)"
            );
            worst = worst.max(error);
            measured += 1;
        }
    }
    assert!(cut >= 4, "only {cut} poses reach the border");
    assert!(measured >= 30, "only {measured} corners measured");
    println!("{measured} nodes, worst {worst:.3} px");
}

#[test]
fn landmark_dots_are_rendered_where_they_project() {
    let (scene, mut renderer, f_m_c0) = world();
    // The eye-in-hand camera moves (with its landmark) in the base frame: the landmark crosses the
    // eye-to-hand image borders.
    let moved = |dy: f64, dz: f64, turn: f64| {
        Pose::from_parts(Translation3::new(0.0, dy, dz), UnitQuaternion::from_axis_angle(&Vector3::x_axis(), turn))
            * f_m_c0
    };
    let poses = [
        moved(0.0, 0.0, 0.0),
        moved(0.0, 0.0, 0.4),
        moved(-0.25, 0.0, 0.0),
        moved(0.25, 0.0, 0.0),
        moved(0.0, -0.2, 0.0),
        moved(0.1, 0.2, -0.3),
    ];
    let (mut measured, mut worst, mut cut) = (0, 0.0f64, 0);
    for (k, f_m_c) in poses.iter().enumerate() {
        let image = renderer.render_eye_to_hand(f_m_c).expect("render");
        let dots = scene.landmark_dots_in_c2(f_m_c);
        let c2_m_o2 = scene.c2_m_o2(f_m_c);
        let mut outside = false;
        for (i, d) in dots.iter().enumerate() {
            let Some(p) = scene.eye_to_hand.intrinsics.project(d) else { continue };
            // Window: the dot's projected radius plus 2 px (the plate around it is uniform).
            let radius = scene.eye_to_hand.intrinsics.px * scene.landmark.dot_radius / d.z + 2.0;
            let in_image = p.x >= radius + 1.0
                && p.y >= radius + 1.0
                && p.x <= image.width() as f64 - radius - 2.0
                && p.y <= image.height() as f64 - radius - 2.0;
            if !in_image {
                outside = true;
                continue;
            }
            let found = dot_centroid(&image, &p, radius);
            let error = (found - p).norm();
            assert!(error <= TOLERANCE_PX, "pose {k}, dot {i}: centroid {found:?}, projects to {p:?} ({error:.3} px)");
            worst = worst.max(error);
            measured += 1;
        }
        let _ = c2_m_o2;
        cut += outside as usize;
    }
    assert!(cut >= 3, "only {cut} poses reach the border");
    assert!(measured >= 100, "only {measured} dots measured");
    println!("{measured} dots, worst {worst:.3} px");
}
