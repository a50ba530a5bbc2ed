//! The poses of a campaign and their file `poses.csv`: cMo of each (and, when they were drawn on
//! the gantry, the joints that reach it), so that any pair can be run again (`--pair I,J`).
//!
//! On the gantry the poses are drawn in its joint space: every joint uniform inside its
//! activation interval [s^a⁻, s^a⁺] of the experiment's limits (eq 41), kept when the whole
//! object is inside the eye-in-hand safe region and every landmark dot inside the eye-to-hand
//! one (eq 11): the pairs are then within the gantry's reach and both cameras' fields of view.

use super::poses::{read_poses_file, PosesError};
use crate::geometry::{pose_from_vector, pose_to_vector, Pose};
use nalgebra::{Point3, Vector6};
use std::path::Path;
#[cfg(feature = "visp")]
use {
    super::poses::object_in_view,
    crate::closed_loop::TaskSettings,
    crate::visp::Afma6,
    crate::world::robot::JointLimits,
    crate::world::scene::Scene,
    rand::{Rng, SeedableRng},
    rand_chacha::ChaCha8Rng,
};

/// The poses of a campaign.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseSet {
    /// cMo of each pose.
    pub poses: Vec<Pose>,
    /// The gantry's joints at each pose, when drawn on the gantry.
    pub joints: Option<Vec<Vector6<f64>>>,
}

/// Draws `count` poses on the gantry (see the module doc).
#[cfg(feature = "visp")]
pub fn sample_on_gantry(
    count: usize,
    seed: u64,
    scene: &Scene,
    limits: &JointLimits,
    tasks: &TaskSettings,
) -> Result<PoseSet, String> {
    let model = Afma6::new().map_err(|e| e.to_string())?;
    let nodes: Vec<Point3<f64>> = scene.object.nodes.iter().map(|n| Point3::from(*n)).collect();
    let dots: Vec<Point3<f64>> = scene.landmark.dots().iter().map(|d| Point3::from(*d)).collect();
    let rho_a = tasks.joints.rho_a.unwrap_or(0.0);
    let band = |i: usize| rho_a * (limits.upper[i] - limits.lower[i]);
    let camera = scene.eye_in_hand;
    let c2 = scene.eye_to_hand;
    let (inset, rho_c2) = (tasks.eye_to_hand_inset_px, tasks.eye_to_hand.rho);
    let landmark_in_view = |f_m_c: &Pose| {
        let c2_m_o2 = scene.f_m_c2.truth.inverse() * f_m_c * scene.c_m_o2.truth;
        let (w, h) = (c2.width as f64, c2.height as f64);
        let (mu, mv) = (inset + rho_c2 * (w - 2.0 * inset), inset + rho_c2 * (h - 2.0 * inset));
        dots.iter().all(|d| match c2.intrinsics.project(&(c2_m_o2 * d).coords) {
            Some(p) => p.x >= mu && p.x <= w - mu && p.y >= mv && p.y <= h - mv,
            None => false,
        })
    };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut poses, mut joints) = (Vec::with_capacity(count), Vec::with_capacity(count));
    let max_tries = 100_000usize.saturating_mul(count.max(1));
    let mut tries = 0usize;
    while poses.len() < count {
        tries += 1;
        if tries > max_tries {
            return Err(format!(
                "drew only {} of {count} poses on the gantry after {max_tries} tries: within the experiment's joint limits the object and the landmark are rarely both in view",
                poses.len()
            ));
        }
        let q = Vector6::from_fn(|i, _| rng.random_range(limits.lower[i] + band(i)..=limits.upper[i] - band(i)));
        let f_m_c = model.f_m_c(&q).map_err(|e| e.to_string())?;
        let c_m_o = f_m_c.inverse() * scene.f_m_o;
        if object_in_view(&c_m_o, &nodes, &camera.intrinsics, (camera.width, camera.height), tasks.visibility.rho)
            && landmark_in_view(&f_m_c)
        {
            poses.push(c_m_o);
            joints.push(q);
        }
    }
    Ok(PoseSet { poses, joints: Some(joints) })
}

/// Writes `poses.csv`: `index,tx,ty,tz,tux,tuy,tuz` (cMo, metres and radians), then `q1`…`q6`
/// (m, m, m, rad, rad, rad) when the poses were drawn on the gantry.
pub fn write_poses_csv(path: &Path, set: &PoseSet) -> Result<(), crate::record::RecordError> {
    use std::fmt::Write;
    let joints = if set.joints.is_some() { ",q1,q2,q3,q4,q5,q6" } else { "" };
    let mut text = format!("index,tx,ty,tz,tux,tuy,tuz{joints}\n");
    for (k, pose) in set.poses.iter().enumerate() {
        let v = pose_to_vector(pose);
        let _ = write!(text, "{k},{:.17e},{:.17e},{:.17e},{:.17e},{:.17e},{:.17e}", v[0], v[1], v[2], v[3], v[4], v[5]);
        if let Some(q) = set.joints.as_ref().and_then(|j| j.get(k)) {
            for value in q.iter() {
                let _ = write!(text, ",{value:.17e}");
            }
        }
        text.push('\n');
    }
    crate::record::write_whole(path, &text)
}

/// Reads a campaign's own `poses.csv` (its header starts with `index,`), or else a user's file
/// of cMo poses ([`read_poses_file`]).
pub fn read_pose_set(path: &Path, nodes: &[Point3<f64>]) -> Result<PoseSet, PosesError> {
    let shown = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| PosesError::Read { path: shown.clone(), source })?;
    let mut lines = text.lines().enumerate();
    let Some((_, header)) = lines.next().filter(|(_, h)| h.starts_with("index,")) else {
        return Ok(PoseSet { poses: read_poses_file(path, nodes)?, joints: None });
    };
    let columns: Vec<&str> = header.split(',').map(str::trim).collect();
    let with_joints = columns.len() == 13;
    if columns.len() != 7 && !with_joints {
        return Err(PosesError::Line {
            path: shown,
            line: 1,
            message: format!("a campaign poses.csv has 7 or 13 columns, this header has {}", columns.len()),
        });
    }
    let (mut poses, mut joints) = (Vec::new(), Vec::new());
    for (number, line) in lines {
        let line_error = |message: String| PosesError::Line { path: shown.clone(), line: number + 1, message };
        let values: Vec<f64> = line
            .split(',')
            .map(|f| f.trim().parse::<f64>().ok().filter(|v| v.is_finite()))
            .collect::<Option<_>>()
            .ok_or_else(|| line_error("a field is not a finite number".to_owned()))?;
        if values.len() != columns.len() {
            return Err(line_error(format!("{} fields, the header has {}", values.len(), columns.len())));
        }
        if values[0] != poses.len() as f64 {
            return Err(line_error(format!("index {} where {} was expected", values[0], poses.len())));
        }
        let vector = [values[1], values[2], values[3], values[4], values[5], values[6]];
        poses.push(pose_from_vector(&vector));
        if with_joints {
            joints.push(Vector6::from_row_slice(&values[7..13]));
        }
    }
    if poses.len() < 2 {
        return Err(PosesError::Content {
            path: shown,
            message: format!("needs at least 2 poses, found {}", poses.len()),
        });
    }
    Ok(PoseSet { poses, joints: with_joints.then_some(joints) })
}
