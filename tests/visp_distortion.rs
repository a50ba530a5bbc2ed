//! A camera with ViSP's radial distortion (`perspectiveProjWithDistortion`): `cservo track` on
//! ViSP's `mbt/cube` sequence with `tests/data/cube-distortion.xml` (cube.xml's intrinsics, a
//! made-up kud = −0.05 and its fitted inverse kdu) against ViSP's own edge tracker set up by
//! `loadConfigFile(cube.xml)`, `loadModel` and the camera read by `vpXmlParserCamera`: equal
//! poses frame by frame, the first included; and the distortion changes them measurably.

use constrained_servo::camera::{read_camera_xml, CameraChoice};
use constrained_servo::geometry::Pose;
use constrained_servo::perception::model_tracking::{TrackerKind, TrackingHealth};
use constrained_servo::perception::stream::{FrameRange, ImagePattern};
use constrained_servo::perception::track_session::{run, OnLoss, TrackRequest};
use constrained_servo::visp::{reference_track, ReferenceCamera, ReferenceInit};
use std::path::{Path, PathBuf};

const MBT: &str = "/usr/share/visp-images-data/ViSP-images/mbt";
const LAST: usize = 29;

fn mbt(file: &str) -> PathBuf {
    Path::new(MBT).join(file)
}

fn distorted_camera() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/cube-distortion.xml")
}

fn ours(camera: &Path, name: &str) -> Vec<Pose> {
    let out = std::env::temp_dir().join(format!("cservo-distortion-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let request = TrackRequest {
        images: mbt("cube/image%04d.pgm").to_string_lossy().into_owned(),
        frames: FrameRange { first: Some(0), last: Some(LAST), step: 1 },
        model: mbt("cube.cao"),
        camera: camera.to_path_buf(),
        camera_name: None,
        init: mbt("cube.0.pos"),
        init_pixels: None,
        out: out.clone(),
        overlay: false,
        health: TrackingHealth {
            max_projection_error_deg: 90.0,
            min_edge_features: 0,
            max_outside_fraction: 1.0,
            refresh_every: 0,
        },
        on_loss: OnLoss::Continue,
        truth: None,
        tracker: TrackerKind::Edge,
    };
    let report = run(&request).unwrap_or_else(|e| panic!("{name}: cservo track: {e}"));
    let _ = std::fs::remove_dir_all(&out);
    report
        .rows
        .iter()
        .map(|row| row.tracked.c_m_o.unwrap_or_else(|| panic!("{name} frame {}: lost", row.frame)))
        .collect()
}

/// Largest translation (m) and rotation (rad) between two pose sequences, frame by frame.
fn worst(a: &[Pose], b: &[Pose]) -> (f64, f64) {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).fold((0.0f64, 0.0f64), |(t, r), (p, q)| {
        (
            t.max((p.translation.vector - q.translation.vector).norm()),
            r.max((q.rotation.inverse() * p.rotation).angle()),
        )
    })
}

#[test]
fn distorted_cube_as_visp_tracks_it() {
    let file = read_camera_xml(&distorted_camera(), &CameraChoice::default()).expect("camera");
    let distortion = file.distortion.expect("the distortion model is read");
    assert_eq!((distortion.kud, distortion.kdu), (-0.05, 0.05292));
    let pattern = ImagePattern::parse(&mbt("cube/image%04d.pgm").to_string_lossy()).expect("pattern");
    let images: Vec<PathBuf> = (0..=LAST).map(|k| pattern.path(k)).collect();
    let camera = ReferenceCamera { file: &distorted_camera(), name: "cube" };
    let visp = reference_track(
        &mbt("cube.xml"),
        Some(camera),
        &mbt("cube.cao"),
        &mbt("cube.0.pos"),
        ReferenceInit::PoseFile,
        &images,
    )
    .expect("ViSP's tracker");
    assert!(visp.failure.is_none(), "{:?}", visp.failure);
    let distorted = ours(&distorted_camera(), "distorted");
    let (t, r) = worst(&distorted, &visp.poses);
    eprintln!("distorted camera: {} frames, worst {t:e} m, {r:e} rad from ViSP's own tracker", distorted.len());
    assert!(t <= 1e-6 && r <= 1e-6, "{t:e} m, {r:e} rad from ViSP's own tracker");
    let plain = ours(&mbt("cube.xml"), "plain");
    let (t, r) = worst(&distorted, &plain);
    eprintln!("distorted against distortion-free: worst {t:e} m, {r:e} rad");
    assert!(t > 1e-4 || r > 1e-3, "the distortion changes the poses by only {t:e} m, {r:e} rad");
}
