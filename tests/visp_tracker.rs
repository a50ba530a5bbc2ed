//! The edge tracker on ViSP's own `mbt/cube` sequence, and its error paths.

use constrained_servo::camera::CameraChoice;
use constrained_servo::geometry::{pose_from_vector, read_pose_file};
use constrained_servo::image::GrayImage;
use constrained_servo::perception::model_tracking::{tracker_from_files, FrameStatus, TrackerKind, TrackingHealth};
use constrained_servo::perception::stream::FrameRange;
use constrained_servo::perception::track_session::{run, OnLoss, TrackRequest};
use constrained_servo::visp::{cblas_library, EdgeTracker, ErrorKind};
use std::path::{Path, PathBuf};

const MBT: &str = "/usr/share/visp-images-data/ViSP-images/mbt";

fn mbt(file: &str) -> PathBuf {
    Path::new(MBT).join(file)
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("cservo-test-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

fn cube_request(out: PathBuf) -> TrackRequest {
    TrackRequest {
        images: mbt("cube/image%04d.pgm").to_string_lossy().into_owned(),
        frames: FrameRange::default(),
        model: mbt("cube.cao"),
        camera: mbt("cube.xml"),
        camera_name: None,
        init: mbt("cube.0.pos"),
        init_pixels: None,
        out,
        overlay: false,
        health: TrackingHealth::default(),
        on_loss: OnLoss::Stop,
        truth: None,
        tracker: TrackerKind::Edge,
    }
}

#[test]
fn whole_cube_sequence_is_tracked_and_repeatable() {
    let first = run(&cube_request(scratch("cube-a"))).expect("tracking the cube sequence");
    assert_eq!(first.rows.len(), 218, "the sequence has 218 frames");
    for row in &first.rows {
        assert_eq!(row.tracked.status, FrameStatus::Ok, "frame {} lost", row.frame);
        let error = row.tracked.projection_error_deg.expect("projection error reported");
        assert!(error > 0.0 && error < 30.0, "frame {}: projection error {error}", row.frame);
        let pose = row.tracked.c_m_o.expect("pose of an ok frame");
        assert!(pose.translation.vector.z > 0.3 && pose.translation.vector.z < 0.8);
    }
    let second = run(&cube_request(scratch("cube-b"))).expect("second run");
    let a = std::fs::read(&first.csv).expect("first csv");
    let b = std::fs::read(&second.csv).expect("second csv");
    assert_eq!(a, b, "two runs must write identical poses.csv");
    let text = String::from_utf8(a).expect("utf8");
    assert!(text.starts_with(&format!("{}\n", constrained_servo::perception::track_session::POSES_HEADER)));
}

#[test]
fn trackers_on_four_threads_give_the_poses_of_one() {
    let request = |name: &str| TrackRequest {
        frames: FrameRange { first: None, last: Some(15), step: 1 },
        ..cube_request(scratch(name))
    };
    let alone = run(&request("alone")).expect("one thread");
    let csv = std::fs::read(&alone.csv).expect("csv");
    let together: Vec<Vec<u8>> = std::thread::scope(|scope| {
        let runs: Vec<_> = (0..4)
            .map(|k| {
                let request = request(&format!("thread{k}"));
                scope.spawn(move || std::fs::read(run(&request).expect("a thread").csv).expect("csv"))
            })
            .collect();
        runs.into_iter().map(|run| run.join().expect("thread")).collect()
    });
    for (k, other) in together.iter().enumerate() {
        assert_eq!(other, &csv, "thread {k} wrote other poses than the run alone");
    }
}

/// Lines one thread prints while another loads models, in `other_threads_output_is_kept_while_models_load`.
const PRINTED_LINES: usize = 400;

#[test]
fn other_threads_output_is_kept_while_models_load() {
    const CHILD: &str = "CSERVO_TEST_PRINT_WHILE_LOADING";
    if std::env::var_os(CHILD).is_some() {
        let printing = std::sync::atomic::AtomicBool::new(true);
        std::thread::scope(|scope| {
            scope.spawn(|| {
                // Models load for as long as the other thread prints.
                while printing.load(std::sync::atomic::Ordering::Relaxed) {
                    let mut tracker = EdgeTracker::new().expect("tracker");
                    tracker.load_model(&mbt("cube.cao")).expect("cube model");
                }
            });
            scope.spawn(|| {
                for k in 0..PRINTED_LINES {
                    println!("out line {k}");
                    eprintln!("err line {k}");
                    std::thread::sleep(std::time::Duration::from_micros(200));
                }
                printing.store(false, std::sync::atomic::Ordering::Relaxed);
            });
        });
        return;
    }
    let exe = std::env::current_exe().expect("test binary");
    let output = std::process::Command::new(exe)
        .args(["--exact", "other_threads_output_is_kept_while_models_load", "--nocapture", "--test-threads", "1"])
        .env(CHILD, "1")
        .output()
        .expect("run the test binary again");
    assert!(output.status.success(), "child failed: {}", String::from_utf8_lossy(&output.stderr));
    // The harness prints its own `test … ... ` before the first line: count occurrences, not line starts.
    let count = |bytes: &[u8], text: &str| String::from_utf8_lossy(bytes).matches(text).count();
    assert_eq!(count(&output.stdout, "out line "), PRINTED_LINES, "stdout lines kept");
    assert_eq!(count(&output.stderr, "err line "), PRINTED_LINES, "stderr lines kept");
}

#[test]
fn cblas_is_gsls_which_keeps_no_state() {
    let _tracker = loaded_tracker();
    let library = cblas_library().expect("dladdr");
    assert!(library.contains("libgslcblas"), "cblas_dgemv is bound to {library}");
}

fn loaded_tracker() -> EdgeTracker {
    let (tracker, _) =
        tracker_from_files(&mbt("cube.cao"), &mbt("cube.xml"), &CameraChoice::default(), None, TrackerKind::Edge)
            .expect("cube tracker");
    tracker
}

/// The cube tracker started on the sequence's first image at its given pose.
fn started_tracker() -> EdgeTracker {
    let mut tracker = loaded_tracker();
    let first = GrayImage::read(&mbt("cube/image0000.pgm")).expect("first image");
    let init = read_pose_file(&mbt("cube.0.pos")).expect("init pose");
    tracker.init_from_pose(&first, &init).expect("init");
    tracker
}

#[test]
fn missing_model_is_an_error_naming_the_file() {
    let mut tracker = EdgeTracker::new().expect("tracker");
    let err = tracker.load_model(Path::new("/nonexistent/model.cao")).expect_err("missing model");
    assert_eq!(err.kind, ErrorKind::Io);
    assert!(err.message.contains("/nonexistent/model.cao"), "{err}");
}

#[test]
fn malformed_models_are_errors_with_visps_cause() {
    let dir = scratch("malformed");
    let cases = [
        ("garbage.cao", "hello world\n", "Bad parameter header"),
        ("truncated.cao", "V1\n# 3D points\n8\n0 0 0\n1 2\n", "cannot read line"),
        ("bad_index.cao", "V1\n4\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0\n0\n1\n4 0 1 2 9\n0\n0\n", "max number of points"),
    ];
    for (name, text, cause) in cases {
        let path = dir.join(name);
        std::fs::write(&path, text).expect("write model");
        let mut tracker = EdgeTracker::new().expect("tracker");
        let err = tracker.load_model(&path).expect_err(name);
        assert!(err.message.contains(name), "{err}");
        assert!(err.message.contains(cause), "{name}: {err}");
        // A tracker whose model failed to load refuses to start.
        let image = GrayImage::filled(640, 480, 128);
        assert!(tracker.init_from_pose(&image, &pose_from_vector(&[0.0, 0.0, 0.5, 0.0, 0.0, 0.0])).is_err());
    }
}

#[test]
fn tracking_before_init_is_refused() {
    let mut tracker = loaded_tracker();
    let err = tracker.track(&GrayImage::filled(640, 480, 0)).expect_err("not initialized");
    assert_eq!(err.kind, ErrorKind::InvalidArgument);
    assert!(err.message.contains("not initialized"), "{err}");
    assert!(tracker.pose().is_err());
}

#[test]
fn black_image_loses_the_object() {
    let mut tracker = started_tracker();
    let err = tracker.track(&GrayImage::filled(640, 480, 0)).expect_err("black image");
    assert_eq!(err.kind, ErrorKind::Tracking, "{err}");
    assert!(!err.message.is_empty());
}

#[test]
fn pose_covariance_is_refused_until_computed_then_symmetric_and_positive() {
    let mut tracker = started_tracker();
    tracker.track(&GrayImage::read(&mbt("cube/image0001.pgm")).expect("image")).expect("track");
    let err = tracker.pose_covariance().expect_err("not computed");
    assert!(err.message.contains("setCovarianceComputation"), "{err}");
    tracker.compute_covariance().expect("covariance on");
    tracker.track(&GrayImage::read(&mbt("cube/image0002.pgm")).expect("image")).expect("track");
    let covariance = tracker.pose_covariance().expect("covariance");
    assert!((covariance - covariance.transpose()).amax() <= 1e-12 * covariance.amax());
    let eigenvalues = nalgebra::SymmetricEigen::new(covariance).eigenvalues;
    assert!(eigenvalues.iter().all(|&v| v > 0.0), "{eigenvalues}");
    // A cube tracked to the pixel: standard deviations of a few millimetres and a degree at most.
    for k in 0..3 {
        assert!(covariance[(k, k)].sqrt() < 5e-3, "{}", covariance[(k, k)].sqrt());
        assert!(covariance[(k + 3, k + 3)].sqrt() < 1f64.to_radians(), "{}", covariance[(k + 3, k + 3)].sqrt());
    }
}

#[test]
fn wrong_image_size_is_refused() {
    let mut tracker = started_tracker();
    let err = tracker.track(&GrayImage::filled(320, 240, 128)).expect_err("wrong size");
    assert_eq!(err.kind, ErrorKind::InvalidArgument);
    assert!(err.message.contains("320x240") && err.message.contains("640x480"), "{err}");
    // The tracker still works after the refusal.
    let next = GrayImage::read(&mbt("cube/image0001.pgm")).expect("second image");
    tracker.track(&next).expect("tracking continues");
}

#[test]
fn cli_reports_bad_input_and_fails() {
    let out = scratch("cli");
    let binary = env!("CARGO_BIN_EXE_cservo");
    let run = |model: &str, init: &str| {
        std::process::Command::new(binary)
            .args(["track", "--images"])
            .arg(mbt("cube/image%04d.pgm"))
            .arg("--model")
            .arg(model)
            .arg("--camera")
            .arg(mbt("cube.xml"))
            .arg("--init")
            .arg(init)
            .arg("--out")
            .arg(&out)
            .output()
            .expect("run cservo")
    };
    let missing = run("/nonexistent.cao", &mbt("cube.0.pos").to_string_lossy());
    assert!(!missing.status.success());
    assert!(String::from_utf8_lossy(&missing.stderr).contains("/nonexistent.cao"));
    let bad_pose = out.join("bad.pos");
    std::fs::write(&bad_pose, "0.1 0.2\n").expect("write pose");
    let output = run(&mbt("cube.cao").to_string_lossy(), &bad_pose.to_string_lossy());
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("bad.pos") && stderr.contains("found 2"), "{stderr}");
}

#[test]
fn shipped_camera_files_match_the_scenarios() {
    use constrained_servo::camera::read_camera_xml;
    use constrained_servo::world::scenario::Scenario;
    let scenario = Scenario::read(Path::new("data/scenarios/paper_world.toml")).expect("scenario");
    for (file, camera) in [
        ("data/cameras/eye_in_hand.xml", scenario.eye_in_hand_camera()),
        ("data/cameras/eye_to_hand.xml", scenario.eye_to_hand_camera()),
    ] {
        let read = read_camera_xml(Path::new(file), &CameraChoice::default()).expect(file);
        assert_eq!(read.intrinsics, camera.intrinsics, "{file}");
        assert_eq!(read.image_size, Some((camera.width, camera.height)), "{file}");
    }
}

/// KLT settings are checked before ViSP (OpenCV asserts on an even window), the error names the
/// field, and the hybrid must be chosen before the model is loaded.
#[test]
fn klt_settings_are_checked_and_chosen_before_the_model() {
    use constrained_servo::visp::KltSettings;
    assert_eq!(KltSettings::default().check(), Ok(()));
    let even = KltSettings { window_size: 6, ..KltSettings::default() };
    let mut tracker = EdgeTracker::new().expect("tracker");
    let e = tracker.use_klt(&even).expect_err("even window");
    assert_eq!(e.kind, ErrorKind::InvalidArgument);
    assert!(e.message.contains("window size = 6 must be odd"), "{}", e.message);
    let e = KltSettings { quality: 0.0, ..KltSettings::default() }.check().expect_err("quality 0");
    assert!(e.contains("quality"), "{e}");
    assert!(!tracker.uses_klt());
    tracker.load_model(&mbt("cube.cao")).expect("model");
    let e = tracker.use_klt(&KltSettings::default()).expect_err("after the model");
    assert!(e.message.contains("before the model is loaded"), "{}", e.message);
    assert_eq!(tracker.klt_points().expect("count"), 0);
}

/// `track --tracker hybrid` on ViSP's own cube sequence with its `cube.xml` (whose `<klt>` block
/// sets quality 0.01 and min distance 5): every frame tracked, repeatable. Where the cylinder
/// hides part of the cube (the last 20 frames) the edge tracker slips (its mean projection error
/// 16.9°, 7.8 cm from the hybrid at frame 210, its overlay visibly off) while the hybrid's
/// textured faces hold it (10.7°) on at least 53 KLT points a frame; before, the two agree
/// within 12.6 mm (measured).
#[test]
fn hybrid_tracks_the_cube_sequence_and_holds_where_edges_slip() {
    let edge = run(&cube_request(scratch("cube-edge"))).expect("edge");
    let hybrid_request = |name: &str| TrackRequest { tracker: TrackerKind::Hybrid, ..cube_request(scratch(name)) };
    let hybrid = run(&hybrid_request("cube-hybrid")).expect("hybrid");
    assert_eq!(hybrid.rows.len(), 218);
    assert!(hybrid.rows.iter().all(|r| r.tracked.status == FrameStatus::Ok), "a hybrid frame lost");
    let fewest_klt = hybrid.rows.iter().map(|r| r.tracked.klt_points).min().unwrap_or(0);
    assert!(fewest_klt >= 40, "as few as {fewest_klt} KLT points in a frame (measured: 53)");
    assert!(edge.rows.iter().all(|r| r.tracked.klt_points == 0), "KLT points without KLT");
    let mut worst_mm = 0.0f64;
    for (e, h) in edge.rows.iter().zip(&hybrid.rows).take(181) {
        let (pe, ph) = (e.tracked.c_m_o.expect("edge pose"), h.tracked.c_m_o.expect("hybrid pose"));
        worst_mm = worst_mm.max(1e3 * (pe.translation.vector - ph.translation.vector).norm());
    }
    let last_error = |rows: &[constrained_servo::perception::track_session::TrackRow]| {
        rows[rows.len() - 20..].iter().map(|r| r.tracked.projection_error_deg.expect("error")).sum::<f64>() / 20.0
    };
    let (edge_end, hybrid_end) = (last_error(&edge.rows), last_error(&hybrid.rows));
    eprintln!("to frame 180: within {worst_mm:.1} mm; last 20 frames: edge {edge_end:.1}°, hybrid {hybrid_end:.1}°");
    assert!(worst_mm < 20.0, "{worst_mm:.1} mm apart before the occlusion");
    assert!(hybrid_end < 12.0 && edge_end > hybrid_end + 3.0, "edge {edge_end:.1}°, hybrid {hybrid_end:.1}°");
    let again = run(&hybrid_request("cube-hybrid-again")).expect("hybrid again");
    assert_eq!(std::fs::read(&hybrid.csv).expect("csv"), std::fs::read(&again.csv).expect("csv"));
    let summary = std::fs::read_to_string(hybrid.csv.with_file_name("summary.json")).expect("summary");
    assert!(summary.contains("\"tracker\": \"hybrid\""), "{summary}");
}

/// A restart from a predicted pose searches the moving edges once less than `init_from_pose`
/// then `track` on the same image, and on ViSP's cube sequence gives their pose, error and
/// moving edges bit for bit (the skipped search can only move a site along an exact tie of its
/// convolution, which flat rendered edges have and this camera's images do not here).
#[test]
fn tracking_from_a_prediction_gives_the_restart_then_track_result() {
    let mut two_calls = started_tracker();
    let mut one_call = started_tracker();
    let mut predicted = read_pose_file(&mbt("cube.0.pos")).expect("init pose");
    for frame in 1..=30 {
        let image = GrayImage::read(&mbt(&format!("cube/image{frame:04}.pgm"))).expect("image");
        two_calls.init_from_pose(&image, &predicted).expect("restart");
        two_calls.track(&image).expect("track");
        one_call.track_from(&image, &predicted).expect("track from the prediction");
        let (a, b) = (two_calls.pose().expect("pose"), one_call.pose().expect("pose"));
        assert_eq!(a.to_homogeneous(), b.to_homogeneous(), "frame {frame}");
        let errors = (two_calls.projection_error().expect("error"), one_call.projection_error().expect("error"));
        assert_eq!(errors.0.to_bits(), errors.1.to_bits(), "frame {frame}");
        assert_eq!(two_calls.edge_features().expect("count"), one_call.edge_features().expect("count"));
        // The next frame starts from this one's pose: a prediction with no motion.
        predicted = b;
    }
    let mut nan = predicted;
    nan.translation.vector.x = f64::NAN;
    let err = one_call.track_from(&GrayImage::read(&mbt("cube/image0031.pgm")).expect("image"), &nan).expect_err("NaN");
    assert_eq!(err.kind, ErrorKind::InvalidArgument);
    assert!(err.message.contains("non-finite"), "{err}");
}

/// The clamped projection error is ViSP's own measure over the same sites: on ViSP's cube
/// sequence, where ViSP's is finite, the two agree to 1e-9 degrees.
#[test]
fn the_clamped_projection_error_is_visps_where_visps_is_finite() {
    let mut tracker = started_tracker();
    let mut compared = 0;
    for frame in 1..=40 {
        let image = GrayImage::read(&mbt(&format!("cube/image{frame:04}.pgm"))).expect("image");
        tracker.track(&image).expect("track");
        let (visp, clamped) =
            (tracker.projection_error().expect("error"), tracker.projection_error_clamped(&image).expect("clamped"));
        assert!(clamped.is_finite() && (0.0..=90.0).contains(&clamped), "frame {frame}: {clamped}");
        if visp.is_finite() {
            assert!((visp - clamped).abs() < 1e-9, "frame {frame}: ViSP {visp}, clamped {clamped}");
            compared += 1;
        }
    }
    assert!(compared >= 35, "only {compared} frames with a finite ViSP error");
}

/// A camera file of several cameras, read as `vpXmlParserCamera::parse` reads it: the one of the
/// images' size (and of `--camera-name`, when given), or an error listing the file's cameras.
#[test]
fn the_camera_is_chosen_from_a_file_of_several_as_visp_does() {
    let dir = scratch("cameras");
    let camera = |name: &str, (w, h): (u32, u32), (px, py, u0, v0): (f64, f64, f64, f64)| {
        format!(
            "  <camera>\n    <name>{name}</name>\n    <image_width>{w}</image_width>\n    <image_height>{h}</image_height>\n    \
             <model><type>perspectiveProjWithoutDistortion</type><px>{px}</px><py>{py}</py><u0>{u0}</u0><v0>{v0}</v0></model>\n  </camera>\n"
        )
    };
    // The cube's intrinsics (mbt/cube.xml) at 640×480, beside two decoys.
    let cube = (547.7367575, 542.0744058, 338.7036994, 234.5083345);
    let file = dir.join("cameras.xml");
    let text = format!(
        "<?xml version=\"1.0\"?>\n<root>\n{}{}{}</root>\n",
        camera("wide", (320, 240), (270.0, 270.0, 160.0, 120.0)),
        camera("cube", (640, 480), cube),
        camera("cube", (320, 240), (273.9, 271.0, 169.4, 117.3))
    );
    std::fs::write(&file, text).expect("camera file");
    let frames = FrameRange { first: None, last: Some(10), step: 1 };
    let with = |name: Option<&str>, out: &str| TrackRequest {
        frames,
        camera: file.clone(),
        camera_name: name.map(str::to_owned),
        ..cube_request(dir.join(out))
    };
    let reference = run(&TrackRequest { frames, ..cube_request(dir.join("reference")) }).expect("cube.xml");
    let csv = std::fs::read(&reference.csv).expect("csv");
    for (name, out) in [(None, "by-size"), (Some("cube"), "by-name")] {
        let chosen = run(&with(name, out)).expect("the cube's camera");
        assert_eq!(std::fs::read(&chosen.csv).expect("csv"), csv, "{name:?}: the poses of cube.xml's camera");
    }
    let refused = run(&with(Some("wide"), "wide")).map(|_| ()).expect_err("no wide camera at 640×480");
    let message = refused.to_string();
    assert!(message.contains("name `wide` and images of 640×480") && message.contains("`cube` 320×240"), "{message}");
}

#[test]
fn a_native_replay_with_the_same_settings_finds_the_same_poses() {
    use constrained_servo::visp::ReplayCall;
    let mut tracker = loaded_tracker();
    let images: Vec<GrayImage> =
        (0..8).map(|k| GrayImage::read(&mbt(&format!("cube/image{k:04}.pgm"))).expect("cube image")).collect();
    let init = read_pose_file(&mbt("cube.0.pos")).expect("init pose");
    tracker.init_from_pose(&images[0], &init).expect("init");
    let mut ours = Vec::new();
    for image in &images {
        tracker.track(image).expect("track");
        ours.push(tracker.pose().expect("pose"));
    }
    // The calls as the loop records them for a plain track: a start on the first frame.
    let calls: Vec<ReplayCall> = (0..images.len())
        .map(|k| ReplayCall { start: (k == 0).then_some(init), track: true, ..ReplayCall::default() })
        .collect();
    let refs: Vec<&GrayImage> = images.iter().collect();
    let replay = tracker.native_replay(&refs, &calls).expect("native replay");
    assert!(replay.failure.is_none(), "{:?}", replay.failure);
    assert_eq!(replay.seconds.len(), images.len());
    assert!(replay.seconds.iter().all(|s| s.is_finite() && *s > 0.0));
    assert_eq!(replay.poses, ours, "the native program tracks as ours does, bit for bit");
    let mismatched = tracker.native_replay(&refs[..2], &calls);
    assert!(mismatched.is_err_and(|e| e.message.contains("2 images for 8 calls")));
}

/// The covariance of a tracked pose as this process computes it (the weights' products from
/// their diagonal) and as ViSP's own library does: the same to the bit, on moving edges of
/// every weight (zero included) and errors of both signs.
#[test]
fn the_diagonal_covariance_is_visps_to_the_bit() {
    use constrained_servo::visp::covariance_vvs_both;
    let c_m_o = pose_from_vector(&[0.02, -0.01, 0.4, 0.3, -0.2, 2.9]);
    // A fixed pseudo-random sequence (a linear congruential generator), no crate needed.
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut next = move || {
        state = state.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    for rows in [6usize, 40, 233] {
        let error: Vec<f64> = (0..rows).map(|_| 2.0 * next() - 1.0).collect();
        let interaction: Vec<[f64; 6]> = (0..rows).map(|_| std::array::from_fn(|_| 600.0 * next() - 300.0)).collect();
        let weights: Vec<f64> = (0..rows).map(|k| if k % 7 == 3 { 0.0 } else { next() }).collect();
        let (ours, visp, replaced) = covariance_vvs_both(&c_m_o, &error, &interaction, &weights).expect("covariances");
        assert!(replaced, "ViSP's trackers here call the shim's covariance");
        let bits = |m: &nalgebra::Matrix6<f64>| m.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&ours), bits(&visp), "{rows} rows: ours {ours} ViSP's {visp}");
        assert!(ours.iter().all(|v| v.is_finite()) && ours[(0, 0)] > 0.0);
    }
}
