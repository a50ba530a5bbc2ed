//! `cservo track` against ViSP's own edge tracker set up by ViSP's loaders alone
//! (`loadConfigFile`, `loadModel`, `initFromPose`, `vpImageIo::read`) from the same files, on
//! ViSP's own sequences: `mbt/cube`, `mbt-depth/castel` with its unmodified `chateau.xml` (whose
//! `<sample>` is at the top level) and `mbt-depth/Castle-simu` (started from its 4x4 truth
//! matrix). Both start on the first image and track it too: the poses must be equal frame by
//! frame, the first included, to 1e-6 m and 1e-6 rad, up to the frame where ViSP's tracker gives
//! up, which ours must lose for ViSP's reason.

use constrained_servo::geometry::Pose;
use constrained_servo::perception::model_tracking::{FrameStatus, TrackerKind, TrackingHealth};
use constrained_servo::perception::stream::{FrameRange, ImagePattern};
use constrained_servo::perception::track_session::{run, OnLoss, TrackRequest};
use constrained_servo::visp::{reference_track, ReferenceInit};
use std::path::{Path, PathBuf};

const IMAGES: &str = "/usr/share/visp-images-data/ViSP-images";

fn data(file: &str) -> PathBuf {
    Path::new(IMAGES).join(file)
}

struct Sequence {
    name: &'static str,
    images: &'static str,
    numbers: std::ops::RangeInclusive<usize>,
    config: &'static str,
    model: &'static str,
    init: &'static str,
    init_kind: ReferenceInit,
    /// The frame where ViSP's tracker gives up, if it does.
    visp_fails_at: Option<usize>,
}

fn compare(sequence: &Sequence) {
    let out = std::env::temp_dir().join(format!("cservo-visp-reference-{}-{}", std::process::id(), sequence.name));
    let _ = std::fs::remove_dir_all(&out);
    let pattern = data(sequence.images).to_string_lossy().into_owned();
    // Every frame kept whatever its health: the comparison is of the poses alone.
    let health = TrackingHealth {
        max_projection_error_deg: 90.0,
        min_edge_features: 0,
        max_outside_fraction: 1.0,
        refresh_every: 0,
    };
    let request = TrackRequest {
        images: pattern.clone(),
        frames: FrameRange { first: Some(*sequence.numbers.start()), last: Some(*sequence.numbers.end()), step: 1 },
        model: data(sequence.model),
        camera: data(sequence.config),
        camera_name: None,
        init: data(sequence.init),
        init_pixels: None,
        out: out.clone(),
        overlay: false,
        health,
        on_loss: OnLoss::Continue,
        truth: None,
        tracker: TrackerKind::Edge,
    };
    let ours = run(&request).unwrap_or_else(|e| panic!("{}: cservo track: {e}", sequence.name));
    let files = ImagePattern::parse(&pattern).expect("pattern");
    let images: Vec<PathBuf> = sequence.numbers.clone().map(|k| files.path(k)).collect();
    let visp = reference_track(
        &data(sequence.config),
        None,
        &data(sequence.model),
        &data(sequence.init),
        sequence.init_kind,
        &images,
    )
    .unwrap_or_else(|e| panic!("{}: ViSP's tracker: {e}", sequence.name));
    assert_eq!(ours.rows.len(), images.len(), "{}", sequence.name);
    let (mut worst_t, mut worst_r) = (0.0f64, 0.0f64);
    for (row, (number, theirs)) in ours.rows.iter().zip(sequence.numbers.clone().zip(&visp.poses)) {
        assert_eq!(row.frame, number, "{}: frames numbered as their files", sequence.name);
        let mine: Pose = row.tracked.c_m_o.unwrap_or_else(|| panic!("{} frame {number}: no pose", sequence.name));
        let t = (mine.translation.vector - theirs.translation.vector).norm();
        let r = (theirs.rotation.inverse() * mine.rotation).angle();
        assert!(t <= 1e-6 && r <= 1e-6, "{} frame {number}: {t:e} m, {r:e} rad from ViSP's own tracker", sequence.name);
        worst_t = worst_t.max(t);
        worst_r = worst_r.max(r);
    }
    // Where ViSP's tracker gives up, ours loses the frame for ViSP's own reason.
    let failed_at = visp.failure.as_ref().map(|_| sequence.numbers.start() + visp.poses.len());
    assert_eq!(failed_at, sequence.visp_fails_at, "{}: {:?}", sequence.name, visp.failure);
    if let (Some(number), Some(failure)) = (failed_at, &visp.failure) {
        let row = &ours.rows[visp.poses.len()];
        let FrameStatus::Lost(reason) = &row.tracked.status else {
            panic!("{} frame {number}: ViSP fails ({failure}), ours tracks", sequence.name)
        };
        assert!(reason.contains(failure.message.trim()), "{} frame {number}: {reason} / {failure}", sequence.name);
    }
    let visp = visp.poses;
    let first = &visp[0];
    let last = &visp[visp.len() - 1];
    let moved = (last.translation.vector - first.translation.vector).norm();
    assert!(moved > 1e-3, "{}: the camera moves {moved} m: a frozen tracker would show", sequence.name);
    eprintln!("{}: {} frames, worst {worst_t:e} m, {worst_r:e} rad from ViSP's own tracker", sequence.name, visp.len());
}

#[test]
fn the_cube_as_visp_tracks_it() {
    compare(&Sequence {
        name: "cube",
        images: "mbt/cube/image%04d.pgm",
        numbers: 0..=217,
        config: "mbt/cube.xml",
        model: "mbt/cube.cao",
        init: "mbt/cube.0.pos",
        init_kind: ReferenceInit::PoseFile,
        visp_fails_at: None,
    });
}

/// `chateau.xml` as ViSP ships it, its `<sample><step>` at the top level.
#[test]
fn castel_with_its_unmodified_settings_as_visp_tracks_it() {
    compare(&Sequence {
        name: "castel",
        images: "mbt-depth/castel/castel/image_%04d.pgm",
        numbers: 0..=29,
        config: "mbt-depth/castel/chateau.xml",
        model: "mbt-depth/castel/chateau.cao",
        init: "mbt-depth/castel/chateau.0.pos",
        init_kind: ReferenceInit::PoseFile,
        visp_fails_at: None,
    });
}

/// Numbered from 1, started from its first truth matrix.
#[test]
fn castle_simu_as_visp_tracks_it() {
    compare(&Sequence {
        name: "castle-simu",
        images: "mbt-depth/Castle-simu/Images/Image_%04d.pgm",
        numbers: 1..=40,
        config: "mbt-depth/Castle-simu/Config/chateau.xml",
        model: "mbt-depth/Castle-simu/Models/chateau.cao",
        init: "mbt-depth/Castle-simu/CameraPose/Camera_001.txt",
        init_kind: ReferenceInit::Matrix,
        // The edge tracker alone (no depth) runs out of moving edges there, ViSP's and ours.
        visp_fails_at: Some(28),
    });
}
