//! Streams and init files of real use: a video recorded with OpenCV's `VideoWriter` read back
//! frame by frame and tracked, `--first/--last/--step`, and the initial pose from a YAML matrix
//! and from ViSP's `initFromPoints` file.

use constrained_servo::camera::{read_camera_xml, CameraChoice};
use constrained_servo::geometry::{pose_to_vector, read_pose_file, Pose};
use constrained_servo::image::GrayImage;
use constrained_servo::perception::init_pose::{read_init_pose, read_init_pose_with_pixels, InitFormat};
use constrained_servo::perception::model_tracking::{FrameStatus, TrackerKind, TrackingHealth};
use constrained_servo::perception::stream::{open_stream, FrameRange};
use constrained_servo::perception::track_session::{run, OnLoss, TrackRequest};
use opencv::core::{Mat, Size};
use opencv::prelude::*;
use opencv::videoio::VideoWriter;
use std::path::{Path, PathBuf};

const MBT: &str = "/usr/share/visp-images-data/ViSP-images/mbt";
const FRAMES: usize = 30;

fn mbt(file: &str) -> PathBuf {
    Path::new(MBT).join(file)
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("cservo-streams-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

fn cube_frame(i: usize) -> GrayImage {
    GrayImage::read(&mbt(&format!("cube/image{i:04}.pgm"))).expect("cube frame")
}

/// The first `FRAMES` cube frames as a Motion-JPEG AVI (OpenCV's own encoder), in colour.
fn record_video(path: &Path) {
    record_frames(path, FRAMES)
}

/// The first `count` cube frames as a Motion-JPEG AVI.
fn record_frames(path: &Path, count: usize) {
    let mut writer = VideoWriter::default().expect("writer");
    let fourcc = VideoWriter::fourcc('M', 'J', 'P', 'G').expect("fourcc");
    let opened =
        writer.open(path.to_string_lossy().into_owned(), fourcc, 30.0, Size::new(640, 480), true).expect("open");
    assert!(opened, "OpenCV cannot write {}", path.display());
    for i in 0..count {
        let gray = cube_frame(i).to_mat().expect("mat");
        let mut colour = Mat::default();
        opencv::imgproc::cvt_color(&gray, &mut colour, opencv::imgproc::COLOR_GRAY2BGR, 0).expect("to BGR");
        writer.write(&colour).expect("write frame");
    }
    writer.release().expect("release");
}

fn mean_abs_difference(a: &GrayImage, b: &GrayImage) -> f64 {
    let sum: u64 = a.pixels().iter().zip(b.pixels()).map(|(x, y)| (*x as i64 - *y as i64).unsigned_abs()).sum();
    sum as f64 / a.pixels().len() as f64
}

fn request(images: String, frames: FrameRange, init: PathBuf, out: PathBuf) -> TrackRequest {
    TrackRequest {
        images,
        frames,
        model: mbt("cube.cao"),
        camera: mbt("cube.xml"),
        camera_name: None,
        init,
        init_pixels: None,
        out,
        overlay: false,
        health: TrackingHealth::default(),
        on_loss: OnLoss::Stop,
        truth: None,
        tracker: TrackerKind::Edge,
    }
}

fn translation_gap(a: &Pose, b: &Pose) -> f64 {
    (a.translation.vector - b.translation.vector).norm()
}

#[test]
fn a_recorded_video_is_read_frame_by_frame_and_tracked() {
    let dir = scratch("video");
    let video = dir.join("cube.avi");
    record_video(&video);
    let spec = video.to_string_lossy().into_owned();

    let stream = open_stream(&spec, FrameRange::default()).expect("video stream");
    assert_eq!(stream.kind(), "video");
    let (mut count, mut worst) = (0, 0.0f64);
    for (k, frame) in stream.enumerate() {
        let frame = frame.expect("frame");
        assert_eq!(frame.index, k);
        assert_eq!((frame.image.width(), frame.image.height()), (640, 480));
        let gap = mean_abs_difference(&frame.image, &cube_frame(k));
        assert!(gap < 3.0, "frame {k}: mean difference {gap:.2} gray levels from the PGM it was made of");
        worst = worst.max(gap);
        count += 1;
    }
    assert_eq!(count, FRAMES);

    let range = FrameRange { first: Some(3), last: Some(12), step: 3 };
    let picked: Vec<usize> = open_stream(&spec, range).expect("stream").map(|f| f.expect("frame").index).collect();
    assert_eq!(picked, [3, 6, 9, 12]);
    let past = open_stream(&spec, FrameRange { first: Some(500), ..FrameRange::default() });
    assert!(past.is_err_and(|e| e.to_string().contains("--first 500")));
    // --last past the end is refused as for a folder.
    let past = open_stream(&spec, FrameRange { last: Some(1000), ..FrameRange::default() });
    let message = past.err().map(|e| e.to_string()).unwrap_or_default();
    assert!(message.contains("--last 1000 is past the video's last frame (frame 29, 30 frames decode)"), "{message}");

    // Cut inside frame 9 of 20: the torn frame is an error naming it, never tracked as an image.
    let short = dir.join("short.avi");
    record_frames(&short, 20);
    let bytes = std::fs::read(&short).expect("video bytes");
    let chunks: Vec<usize> = bytes.windows(4).enumerate().filter(|(_, w)| *w == b"00dc").map(|(k, _)| k).collect();
    assert!(chunks.len() >= 20, "{} frame chunks", chunks.len());
    let size = u32::from_le_bytes(bytes[chunks[9] + 4..chunks[9] + 8].try_into().expect("size")) as usize;
    let cut = dir.join("cut.avi");
    std::fs::write(&cut, &bytes[..chunks[9] + 8 + size / 2]).expect("cut video");
    let message = open_stream(&cut.to_string_lossy(), FrameRange::default()).err().map(|e| e.to_string());
    let message = message.unwrap_or_default();
    eprintln!("cut video: {message}");
    assert!(message.contains("frame 9 does not decode (torn or missing): the container announces 20"), "{message}");

    // ViSP's own cube.mpeg: its container announces 1 frame, 79 decode.
    let mpeg = "/usr/share/visp-images-data/ViSP-images/video/cube.mpeg";
    let frames = open_stream(mpeg, FrameRange::default()).expect("cube.mpeg").map(|f| f.expect("frame").index);
    assert_eq!(frames.collect::<Vec<_>>(), (0..79).collect::<Vec<_>>());

    // One image file is a one-frame stream.
    let one = mbt("cube/image0042.pgm").to_string_lossy().into_owned();
    let frames: Vec<usize> =
        open_stream(&one, FrameRange::default()).expect("image").map(|f| f.expect("frame").index).collect();
    assert_eq!(frames, [42]);
    assert!(open_stream(&one, FrameRange { last: Some(50), ..FrameRange::default() }).is_err());

    // Tracked from the video, the cube's poses stay within 2 mm of those tracked on the PGMs.
    let pattern = mbt("cube/image%04d.pgm").to_string_lossy().into_owned();
    let frames = FrameRange { first: None, last: Some(FRAMES - 1), step: 1 };
    let from_video = run(&request(spec, frames, mbt("cube.0.pos"), dir.join("video"))).expect("track video");
    let from_files = run(&request(pattern, frames, mbt("cube.0.pos"), dir.join("files"))).expect("track files");
    assert_eq!(from_video.stream_kind, "video");
    assert_eq!(from_video.rows.len(), FRAMES);
    let mut widest = 0.0f64;
    for (v, f) in from_video.rows.iter().zip(&from_files.rows) {
        assert_eq!(v.tracked.status, FrameStatus::Ok, "video frame {} lost", v.frame);
        let (pv, pf) = (v.tracked.c_m_o.expect("pose"), f.tracked.c_m_o.expect("pose"));
        let gap = translation_gap(&pv, &pf);
        assert!(gap < 2e-3, "frame {}: {:.2} mm between video and PGM tracking", v.frame, gap * 1e3);
        widest = widest.max(gap);
    }
    eprintln!("MJPG video: worst mean frame difference {worst:.2} gray levels, poses within {:.3} mm", widest * 1e3);
}

#[test]
fn first_last_and_step_pick_indices_of_a_pattern_and_a_folder() {
    let pattern = mbt("cube/image%04d.pgm").to_string_lossy().into_owned();
    let range = FrameRange { first: Some(200), last: None, step: 5 };
    let picked: Vec<usize> = open_stream(&pattern, range).expect("stream").map(|f| f.expect("frame").index).collect();
    assert_eq!(picked, [200, 205, 210, 215]);

    let dir = scratch("folder");
    for i in [7, 8, 9, 10] {
        cube_frame(i).write(&dir.join(format!("b{i:02}.png"))).expect("write");
    }
    // A folder's frame is the number in its file name, as a pattern's is.
    let range = FrameRange { first: Some(8), last: Some(10), step: 2 };
    let frames: Vec<(usize, String)> = open_stream(&dir.to_string_lossy(), range)
        .expect("folder")
        .map(|f| f.expect("frame"))
        .map(|f| (f.index, f.name))
        .collect();
    assert_eq!(frames.iter().map(|f| f.0).collect::<Vec<_>>(), [8, 10]);
    assert!(frames[0].1.ends_with("b08.png") && frames[1].1.ends_with("b10.png"), "{frames:?}");
    let past = open_stream(&dir.to_string_lossy(), FrameRange { first: None, last: Some(11), step: 1 });
    assert!(past.is_err_and(|e| e.to_string().contains("--last 11 is past the folder's last image (frame 10")));
    cube_frame(11).write(&dir.join("b.png")).expect("write");
    let unnumbered = open_stream(&dir.to_string_lossy(), FrameRange::default());
    assert!(unnumbered.is_err_and(|e| e.to_string().contains("b.png has no frame number in its name, where the other")));
    std::fs::remove_file(dir.join("b.png")).expect("remove");
    cube_frame(11).write(&dir.join("c08.png")).expect("write");
    let twice = open_stream(&dir.to_string_lossy(), FrameRange::default());
    assert!(twice.is_err_and(|e| e.to_string().contains("both carry frame number 8")));
}

/// A link that does not resolve, or a FIFO, among the frames is an error naming it: skipped, it
/// would shift nothing now, but a frame would be missing without a word.
#[test]
fn links_that_do_not_resolve_and_non_files_are_named() {
    for (name, make) in [("dangling", 0), ("fifo", 1)] {
        let dir = scratch(name);
        for i in [1, 2, 4] {
            cube_frame(i).write(&dir.join(format!("image_{i:04}.pgm"))).expect("write");
        }
        let odd = dir.join("image_0003.pgm");
        if make == 0 {
            std::os::unix::fs::symlink(dir.join("gone.pgm"), &odd).expect("link");
        } else {
            let status = std::process::Command::new("mkfifo").arg(&odd).status().expect("mkfifo");
            assert!(status.success());
        }
        for spec in [dir.to_string_lossy().into_owned(), dir.join("image_%04d.pgm").to_string_lossy().into_owned()] {
            let message = open_stream(&spec, FrameRange::default()).err().map(|e| e.to_string()).unwrap_or_default();
            let why = if make == 0 { "is a link that does not resolve" } else { "is not a regular file" };
            assert!(message.contains("image_0003.pgm") && message.contains(why), "{spec}: {message}");
        }
    }
}

#[test]
fn init_pose_from_a_yaml_matrix_and_from_init_points() {
    let dir = scratch("init");
    let camera = read_camera_xml(&mbt("cube.xml"), &CameraChoice::default()).expect("camera").camera();
    let truth = read_pose_file(&mbt("cube.0.pos")).expect("cube.0.pos");

    // What vpHomogeneousMatrix::saveYAML writes: 6 significant digits, a header line.
    let m = truth.to_homogeneous();
    let mut yaml = String::from("# cMo of the first cube frame\nrows: 4\ncols: 4\ndata: \n");
    for i in 0..4 {
        let row: Vec<String> = (0..4).map(|j| format!("{:.6}", m[(i, j)])).collect();
        yaml += &format!("  - [{}]\n", row.join(", "));
    }
    let yaml_path = dir.join("cMo.yml");
    std::fs::write(&yaml_path, &yaml).expect("yaml");
    let (from_yaml, format) = read_init_pose(&yaml_path, &camera).expect("yaml pose");
    assert_eq!(format, InitFormat::YamlMatrix);
    assert!(translation_gap(&from_yaml, &truth) < 1e-5);
    // The same text without extension is recognized by its content.
    let bare = dir.join("cMo");
    std::fs::write(&bare, &yaml).expect("bare");
    assert_eq!(read_init_pose(&bare, &camera).expect("bare yaml").1, InitFormat::YamlMatrix);

    // ViSP's cube.init (initClick: 3D points only) completed with the pixels where those points
    // are seen at the true pose, as initFromPoints reads them (row, column).
    let click = std::fs::read_to_string(mbt("cube.init")).expect("cube.init");
    let points: Vec<nalgebra::Point3<f64>> = click
        .lines()
        .map(|l| l.split('#').next().unwrap_or("").trim())
        .filter(|l| !l.is_empty())
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split_whitespace().map(|t| t.parse().expect("number")).collect();
            nalgebra::Point3::new(v[0], v[1], v[2])
        })
        .collect();
    assert_eq!(points.len(), 4);
    let mut init = format!("{click}# pixels (row column) where the points are seen\n{}\n", points.len());
    for p in &points {
        let pixel = camera.project(&(truth * p).coords).expect("in front");
        init += &format!("{:.3} {:.3}\n", pixel.y, pixel.x);
    }
    let init_path = dir.join("cube.init");
    std::fs::write(&init_path, &init).expect("init");
    let (from_points, format) = read_init_pose(&init_path, &camera).expect("init pose");
    let InitFormat::Points { count, rms_px } = format else { panic!("expected points, got {format:?}") };
    assert_eq!(count, 4);
    assert!(rms_px < 0.05, "reprojection RMS {rms_px} px");
    let gap = translation_gap(&from_points, &truth);
    assert!(gap < 1e-3, "initFromPoints pose {:.3} mm from cube.0.pos", gap * 1e3);
    let angle = (from_points.rotation.inverse() * truth.rotation).angle().to_degrees();
    assert!(angle < 0.2, "initFromPoints rotation {angle:.3}° from cube.0.pos");
    eprintln!("initFromPoints: {:.4} mm, {angle:.4}° from cube.0.pos, RMS {rms_px:.4} px", gap * 1e3);

    // ViSP's own cube.init, unchanged, with the clicks given apart (`u v` per point, in order).
    let clicks = dir.join("clicks.txt");
    let text: String = points
        .iter()
        .map(|p| camera.project(&(truth * p).coords).expect("in front"))
        .map(|px| format!("{:.3} {:.3}\n", px.x, px.y))
        .collect();
    std::fs::write(&clicks, text).expect("clicks");
    let (from_clicks, format) = read_init_pose_with_pixels(&mbt("cube.init"), &clicks, &camera).expect("initClick");
    assert!(matches!(format, InitFormat::Points { count: 4, .. }), "{format:?}");
    assert!(translation_gap(&from_clicks, &from_points) < 1e-9, "the same pairs give the same pose");
    std::fs::write(&clicks, "10 20\n30 40\n").expect("clicks");
    let short = read_init_pose_with_pixels(&mbt("cube.init"), &clicks, &camera).map_err(|e| e.to_string());
    assert!(short.is_err_and(|m| m.contains("clicks.txt") && m.contains("2 pixels for the 4 3D points")));

    // Castle-simu's truth file, a 4x4 matrix, is an init too, and said to be one.
    let castle = Path::new(MBT).join("../mbt-depth/Castle-simu/CameraPose/Camera_001.txt");
    let (matrix, format) = read_init_pose(&castle, &camera).expect("4x4 matrix");
    assert_eq!(format, InitFormat::Matrix);
    assert!((matrix.translation.vector.z - 0.6010702848434448).abs() < 1e-12);
    assert_eq!(format.to_string(), "ViSP 4x4 matrix (vpHomogeneousMatrix::save)");

    // Tracking from either init gives the .pos run's poses.
    let pattern = mbt("cube/image%04d.pgm").to_string_lossy().into_owned();
    let frames = FrameRange { first: None, last: Some(9), step: 1 };
    let reference = run(&request(pattern.clone(), frames, mbt("cube.0.pos"), dir.join("pos"))).expect("pos");
    for init in [yaml_path, init_path] {
        let report = run(&request(pattern.clone(), frames, init.clone(), dir.join("other"))).expect("track");
        let (a, b) = (report.rows[9].tracked.c_m_o.expect("pose"), reference.rows[9].tracked.c_m_o.expect("pose"));
        let (va, vb) = (pose_to_vector(&a), pose_to_vector(&b));
        assert!(translation_gap(&a, &b) < 1e-3, "{}: frame 9 at {va:?}, the .pos run at {vb:?}", init.display());
    }
}
