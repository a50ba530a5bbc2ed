//! The poses of a campaign: seeded random camera poses around the object with the whole object
//! in view, or a user's file of cMo vectors.

use crate::camera::Intrinsics;
use crate::geometry::{check_pose_vector, pose_from_vector, Pose};
use nalgebra::{Isometry3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;

/// Where random camera poses are drawn, and how far inside the image the object must stay.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PoseSampling {
    /// Camera distance to the object centre, metres.
    pub distance: (f64, f64),
    /// Largest angle between the camera's line of sight and the object's +z axis (radians).
    pub max_tilt: f64,
    /// Largest offset of the aimed point from the object centre, metres.
    pub aim_offset: f64,
    /// Every node must project at least this far inside the image border, as a fraction of the
    /// image size (the safe region of eq 11 when equal to ρ).
    pub image_margin: f64,
    /// Cameras look from the object's +z side (1) or −z side (−1): a gantry above a table needs
    /// the side the object's frame points away from the table.
    pub side: f64,
}

impl Default for PoseSampling {
    fn default() -> Self {
        PoseSampling { distance: (0.45, 0.8), max_tilt: 0.9, aim_offset: 0.03, image_margin: 0.05, side: 1.0 }
    }
}

/// Most poses a campaign takes: N(N−1) runs per law, each kept as a row in memory until the
/// end (1000 poses are about 10⁶ runs, some 100 MB).
pub const MAX_POSES: usize = 1000;

/// Column names a poses file's header may give, in order.
pub const POSE_COLUMNS: [&str; 6] = ["tx", "ty", "tz", "tux", "tuy", "tuz"];

#[derive(Debug, thiserror::Error)]
pub enum PosesError {
    #[error("cannot read poses file {path}: {source}")]
    Read { path: String, source: std::io::Error },
    #[error("poses file {path}, line {line}: {message}")]
    Line { path: String, line: usize, message: String },
    #[error("poses file {path}: {message}")]
    Content { path: String, message: String },
    #[error("could not draw {wanted} poses with the object in view after {tries} tries: widen the sampling")]
    Sampling { wanted: usize, tries: usize },
    #[error("{count} poses asked, outside the allowed range 2..={MAX_POSES}")]
    Count { count: usize },
}

/// True when every node is in front of the camera and projects inside the image, `margin`
/// (fraction of the size) away from its border.
pub fn object_in_view(c_m_o: &Pose, nodes: &[Point3<f64>], camera: &Intrinsics, size: (u32, u32), margin: f64) -> bool {
    let (w, h) = (size.0 as f64, size.1 as f64);
    nodes.iter().all(|node| {
        let p = c_m_o * node;
        match camera.project(&p.coords) {
            Some(px) => {
                px.x >= margin * w && px.x <= (1.0 - margin) * w && px.y >= margin * h && px.y <= (1.0 - margin) * h
            }
            None => false,
        }
    })
}

/// `count` seeded random poses cMo: the camera looks at a point near the object centre from a
/// random direction in the cone `max_tilt` around the object's +z axis, at a random distance,
/// rolled at random about its optical axis; kept only when the whole object is in view.
pub fn random_poses(
    count: usize,
    seed: u64,
    nodes: &[Point3<f64>],
    camera: &Intrinsics,
    size: (u32, u32),
    sampling: &PoseSampling,
) -> Result<Vec<Pose>, PosesError> {
    if !(2..=MAX_POSES).contains(&count) {
        return Err(PosesError::Count { count });
    }
    let centre = nodes.iter().fold(Vector3::zeros(), |sum, p| sum + p.coords) / nodes.len().max(1) as f64;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut poses = Vec::with_capacity(count);
    let max_tries = 1000 * count.max(1);
    let mut tries = 0;
    while poses.len() < count {
        tries += 1;
        if tries > max_tries {
            return Err(PosesError::Sampling { wanted: count, tries: max_tries });
        }
        let tilt = sampling.max_tilt * rng.random::<f64>().sqrt();
        let azimuth = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
        let distance = rng.random_range(sampling.distance.0..=sampling.distance.1);
        let direction =
            Vector3::new(tilt.sin() * azimuth.cos(), tilt.sin() * azimuth.sin(), sampling.side * tilt.cos());
        let aim = centre
            + Vector3::new(
                rng.random_range(-1.0..=1.0) * sampling.aim_offset,
                rng.random_range(-1.0..=1.0) * sampling.aim_offset,
                rng.random_range(-1.0..=1.0) * sampling.aim_offset,
            );
        let roll = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
        let o_m_c = look_at(&(aim + distance * direction), &aim, roll);
        let c_m_o = o_m_c.inverse();
        if object_in_view(&c_m_o, nodes, camera, size, sampling.image_margin) {
            poses.push(c_m_o);
        }
    }
    Ok(poses)
}

/// Camera pose in the object frame, at `eye`, optical axis (+z) towards `target`, rolled by
/// `roll` about that axis.
fn look_at(eye: &Vector3<f64>, target: &Vector3<f64>, roll: f64) -> Pose {
    let z = (target - eye).normalize();
    let helper = if z.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
    let x = helper.cross(&z).normalize();
    let y = z.cross(&x);
    let base = Rotation3::from_basis_unchecked(&[x, y, z]);
    let rotation = base * Rotation3::from_axis_angle(&Vector3::z_axis(), roll);
    Isometry3::from_parts(Translation3::from(*eye), UnitQuaternion::from_rotation_matrix(&rotation))
}

/// Reads cMo poses, one `tx ty tz tux tuy tuz` per line (θu in radians), comma- or
/// whitespace-separated; blank lines and `#` comments are skipped. A first line naming the
/// columns ([`POSE_COLUMNS`]) is a header; any other line that is not six numbers is an error
/// naming it. A pose that puts any object node behind the camera is rejected with its line.
pub fn read_poses_file(path: &Path, nodes: &[Point3<f64>]) -> Result<Vec<Pose>, PosesError> {
    let shown = path.display().to_string();
    let text = crate::input::read_text(path).map_err(|source| PosesError::Read { path: shown.clone(), source })?;
    parse_poses(&text, nodes).map_err(|(line, message)| match line {
        Some(line) => PosesError::Line { path: shown, line, message },
        None => PosesError::Content { path: shown, message },
    })
}

/// Parses the text of a poses file (see [`read_poses_file`]); the error carries the line.
pub fn parse_poses(text: &str, nodes: &[Point3<f64>]) -> Result<Vec<Pose>, (Option<usize>, String)> {
    let mut poses = Vec::new();
    let mut first_content = true;
    for (index, raw) in text.lines().enumerate() {
        let line = index + 1;
        let content = raw.split('#').next().unwrap_or("").trim();
        if content.is_empty() {
            continue;
        }
        let fields: Vec<&str> =
            content.split(|c: char| c == ',' || c.is_whitespace()).filter(|f| !f.is_empty()).collect();
        let is_header = first_content
            && fields.len() == POSE_COLUMNS.len()
            && fields.iter().zip(POSE_COLUMNS).all(|(f, name)| f.eq_ignore_ascii_case(name));
        first_content = false;
        if is_header {
            continue;
        }
        if fields.len() != 6 {
            return Err((
                Some(line),
                format!("expected 6 columns tx ty tz tux tuy tuz (or that header), found {}", fields.len()),
            ));
        }
        let mut vector = [0.0; 6];
        for (k, field) in fields.iter().enumerate() {
            vector[k] = field.parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| {
                (Some(line), format!("column {} is `{}`, not a number", k + 1, crate::input::shorten(field)))
            })?;
        }
        check_pose_vector(&vector).map_err(|m| (Some(line), m))?;
        let c_m_o = pose_from_vector(&vector);
        if let Some(node) = nodes.iter().position(|p| (c_m_o * p).z <= 0.0) {
            return Err((Some(line), format!("node {node} of the object is behind the camera")));
        }
        if poses.len() == MAX_POSES {
            return Err((Some(line), format!("more than {MAX_POSES} poses")));
        }
        poses.push(c_m_o);
    }
    if poses.len() < 2 {
        return Err((None, format!("needs at least 2 poses, found {}", poses.len())));
    }
    Ok(poses)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube() -> Vec<Point3<f64>> {
        let s = 0.05;
        (0..8)
            .map(|i| {
                Point3::new(
                    if i & 1 == 0 { -s } else { s },
                    if i & 2 == 0 { -s } else { s },
                    if i & 4 == 0 { 0.0 } else { 2.0 * s },
                )
            })
            .collect()
    }

    fn camera() -> Intrinsics {
        Intrinsics { px: 600.0, py: 600.0, u0: 320.0, v0: 240.0 }
    }

    #[test]
    fn random_poses_keep_the_object_in_view_and_repeat() {
        let nodes = cube();
        let sampling = PoseSampling::default();
        let a = random_poses(50, 1, &nodes, &camera(), (640, 480), &sampling).expect("poses");
        let b = random_poses(50, 1, &nodes, &camera(), (640, 480), &sampling).expect("poses");
        assert_eq!(a.len(), 50);
        for (p, q) in a.iter().zip(&b) {
            assert_eq!(p.to_homogeneous(), q.to_homogeneous());
            assert!(object_in_view(p, &nodes, &camera(), (640, 480), sampling.image_margin));
        }
        let c = random_poses(50, 2, &nodes, &camera(), (640, 480), &sampling).expect("poses");
        assert_ne!(a[0].to_homogeneous(), c[0].to_homogeneous());
    }

    #[test]
    fn poses_file_errors_name_the_line() {
        let dir = std::env::temp_dir().join(format!("cservo-poses-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let write = |name: &str, text: &str| {
            let path = dir.join(name);
            std::fs::write(&path, text).expect("write");
            path
        };
        let nodes = cube();
        let good = write("good.csv", "tx,ty,tz,tux,tuy,tuz\n0,0,0.5,3.14159,0,0\n\n0.01,0,0.6,3.1,0.1,0 # second\n");
        assert_eq!(read_poses_file(&good, &nodes).expect("good file").len(), 2);
        let columns = write("columns.csv", "0,0,0.5,3.14,0,0\n0,0,0.5,3.14,0\n");
        let message = read_poses_file(&columns, &nodes).expect_err("columns").to_string();
        assert!(message.contains("line 2") && message.contains("found 5"), "{message}");
        let text = write("text.csv", "0,0,0.5,3.14,0,0\n0,0,abc,3.14,0,0\n");
        let message = read_poses_file(&text, &nodes).expect_err("text").to_string();
        assert!(message.contains("line 2") && message.contains("abc"), "{message}");
        let spaces = write("spaces.txt", "0 0 0.5 3.14159 0 0\n0.01\t0 0.6 3.1 0.1 0\n");
        assert_eq!(read_poses_file(&spaces, &nodes).expect("whitespace-separated").len(), 2);
        let header = write("header.csv", "x,y,z,a,b,c\n0,0,0.5,3.14,0,0\n0,0,0.6,3.14,0,0\n");
        let message = read_poses_file(&header, &nodes).expect_err("unnamed header").to_string();
        assert!(message.contains("line 1") && message.contains("`x`"), "{message}");
        let turns = write("turns.csv", "0,0,0.5,3.14,0,0\n0,0,0.5,1e9,0,0\n");
        let message = read_poses_file(&turns, &nodes).expect_err("turns").to_string();
        assert!(message.contains("line 2") && message.contains("2π"), "{message}");
        let behind = write("behind.csv", "0,0,0.5,3.14,0,0\n0,0,-0.5,3.14,0,0\n");
        let message = read_poses_file(&behind, &nodes).expect_err("behind").to_string();
        assert!(message.contains("line 2") && message.contains("behind the camera"), "{message}");
    }
}
