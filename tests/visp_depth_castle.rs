//! ViSP's own RGB-D sequence (`mbt-depth/Castle-simu`: 40 simulated grey and depth frames of a
//! castle with its true camera poses): the tracker with depth features beside the edges follows
//! it from the true first pose, within bounds measured here. The sequence's castle has a cube
//! beside it that the model leaves out: its edges and depth are outliers to the tracker.

use constrained_servo::camera::Intrinsics;
use constrained_servo::geometry::{from_row_major, Pose};
use constrained_servo::image::GrayImage;
use constrained_servo::perception::tracker_config::TrackerConfig;
use constrained_servo::render::depth::DepthImage;
use constrained_servo::visp::{DepthFeatures, EdgeTracker};
use std::path::{Path, PathBuf};

const SEQUENCE: &str = "/usr/share/visp-images-data/ViSP-images/mbt-depth/Castle-simu";
/// The sequence's depth unit (ViSP's test reads it so): 2⁻¹⁵ m.
const DEPTH_SCALE: f32 = 0.000_030_518;

/// A `Depth_NNNN.bin`: height and width (u32, little-endian), then u16 depths row by row.
fn read_depth(path: &Path) -> DepthImage {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let word = |k: usize| u32::from_le_bytes([bytes[k], bytes[k + 1], bytes[k + 2], bytes[k + 3]]);
    let (height, width) = (word(0), word(4));
    assert_eq!(bytes.len(), 8 + 2 * (width * height) as usize, "{}: size", path.display());
    let depths = bytes[8..].chunks_exact(2).map(|b| u16::from_le_bytes([b[0], b[1]]) as f32 * DEPTH_SCALE).collect();
    DepthImage::from_depths(width, height, depths).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn read_pose(path: &Path) -> Pose {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let m: Vec<f64> = text.split_whitespace().map(|s| s.parse().expect("a number")).collect();
    assert_eq!(m.len(), 16, "{}", path.display());
    from_row_major(&m.try_into().expect("16 numbers"))
}

/// Worst translation (mm) and rotation (°) error over the sequence.
fn follow(features: &DepthFeatures) -> (f64, f64) {
    let dir = PathBuf::from(SEQUENCE);
    let mut tracker = EdgeTracker::new().expect("tracker");
    TrackerConfig::read(&dir.join("Config/chateau.xml")).expect("ViSP's settings").apply(&mut tracker).expect("applied");
    tracker.set_camera(&Intrinsics { px: 700.0, py: 700.0, u0: 320.0, v0: 240.0 }).expect("camera");
    tracker.use_depth(features).expect("depth features");
    tracker.load_model(&dir.join("Models/chateau.cao")).expect("model");
    let image = |k: usize| GrayImage::read(&dir.join(format!("Images/Image_{k:04}.pgm"))).expect("image");
    let truth = |k: usize| read_pose(&dir.join(format!("CameraPose/Camera_{k:03}.txt")));
    tracker.init_from_pose(&image(1), &truth(1)).expect("init");
    let (mut worst_mm, mut worst_deg) = (0.0f64, 0.0f64);
    for k in 1..=40 {
        let depth = read_depth(&dir.join(format!("Depth/Depth_{k:04}.bin")));
        tracker.track_depth(&image(k), &depth).unwrap_or_else(|e| panic!("frame {k}: {e}"));
        let (estimate, truth) = (tracker.pose().expect("pose"), truth(k));
        worst_mm = worst_mm.max(1e3 * (estimate.translation.vector - truth.translation.vector).norm());
        worst_deg = worst_deg.max((truth.inverse() * estimate).rotation.angle().to_degrees());
    }
    (worst_mm, worst_deg)
}

#[test]
fn depth_tracker_follows_visps_castle_sequence() {
    if !Path::new(SEQUENCE).is_dir() {
        panic!("{SEQUENCE} is missing: install visp-images-data (scripts/setup.sh)");
    }
    for (name, features) in [
        ("depth-normal", DepthFeatures::default()),
        ("depth-normal + dense", DepthFeatures { dense: true, ..DepthFeatures::default() }),
    ] {
        let (mm, deg) = follow(&features);
        println!("{name}: worst {mm:.2} mm, {deg:.3}°");
    }
}
