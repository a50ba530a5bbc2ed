//! A replay of the experiment: `experiment --save-streams` on a whole case 2 (images, to
//! convergence), then its `replay.sh` runs `cservo track` on the eye-in-hand stream and
//! `cservo landmark` on the eye-to-hand stream. Both give the poses the loop measured, frame by
//! frame, to 1e-9 (the CSVs of the commands have 9 decimals); `track --truth` measures the
//! tracker against the true poses the run wrote. And the first frames of the eye-in-hand stream,
//! encoded to a Motion-JPEG video by OpenCV, are tracked from the video.

use opencv::core::Size;
use opencv::prelude::*;
use opencv::videoio::VideoWriter;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// The frames encoded to a video.
const VIDEO_FRAMES: usize = 31;

/// The streams folder of one whole case-2 run with images (the default scenario), made once for
/// the file's tests.
fn streams() -> &'static Path {
    static STREAMS: OnceLock<PathBuf> = OnceLock::new();
    STREAMS.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("cservo-replay-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("temp dir");
        let out = dir.join("out");
        let run = Command::new(env!("CARGO_BIN_EXE_cservo"))
            .args(["experiment", "--case", "2", "--perception", "images", "--save-streams", "--quiet", "--out"])
            .arg(&out)
            .output()
            .expect("cservo experiment");
        assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
        out.join("case2/streams")
    })
}

/// Copies the files of `from` and of its sub-folders into `to`.
fn copy_folder(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).expect("copy target");
    for entry in std::fs::read_dir(from).expect("read folder") {
        let entry = entry.expect("entry");
        let path = entry.path();
        if path.is_dir() {
            copy_folder(&path, &to.join(entry.file_name()));
        } else {
            std::fs::copy(&path, to.join(entry.file_name())).expect("copy");
        }
    }
}

/// `frame -> (tx, ty, tz, θux, θuy, θuz)` of the rows with a pose, and every row's frame.
fn poses(csv: &Path) -> (BTreeMap<usize, [f64; 6]>, Vec<usize>) {
    let text = std::fs::read_to_string(csv).unwrap_or_else(|e| panic!("{}: {e}", csv.display()));
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let at = |name: &str| header.iter().position(|h| *h == name).unwrap_or_else(|| panic!("no {name} column"));
    let (frame, columns) = (at("frame"), ["tx", "ty", "tz", "tux", "tuy", "tuz"].map(at));
    let (mut found, mut frames) = (BTreeMap::new(), Vec::new());
    for line in lines {
        let fields: Vec<&str> = line.split(',').collect();
        let k: usize = fields[frame].parse().expect("frame");
        frames.push(k);
        if !fields[columns[0]].is_empty() {
            found.insert(k, columns.map(|c| fields[c].parse::<f64>().expect("number")));
        }
    }
    (found, frames)
}

fn widest_gap(a: &BTreeMap<usize, [f64; 6]>, b: &BTreeMap<usize, [f64; 6]>) -> f64 {
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>(), "the same frames have a pose");
    a.iter().flat_map(|(k, p)| p.iter().zip(&b[k]).map(|(x, y)| (x - y).abs())).fold(0.0, f64::max)
}

fn summary(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).expect("summary.json")).expect("JSON")
}

#[test]
fn the_streams_replay_to_the_measurements_of_the_loop() {
    let streams = streams();
    let frames_in = |sub: &str| std::fs::read_dir(streams.join(sub)).expect(sub).count();
    let count = frames_in("eye_in_hand");
    assert_eq!(frames_in("eye_to_hand"), count, "one image of each view per iteration");
    // The whole run: converged, past the frames where a replay once drifted (106 on).
    assert!(count > 200, "case 2 ran {count} iterations");
    // The folder alone, moved away from the run's scenario and output, replayed from another
    // working directory: replay.sh reads only its own files.
    let moved = std::env::temp_dir().join(format!("cservo-replay-moved-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&moved);
    copy_folder(streams, &moved);
    let streams = moved.as_path();
    let replay = Command::new("sh")
        .arg(streams.join("replay.sh"))
        .env("CSERVO", env!("CARGO_BIN_EXE_cservo"))
        .current_dir("/")
        .output()
        .expect("sh replay.sh");
    assert!(replay.status.success(), "{}", String::from_utf8_lossy(&replay.stderr));
    let script = std::fs::read_to_string(streams.join("replay.sh")).expect("replay.sh");
    assert!(!script.contains(".toml'") && script.contains("--target landmark.toml"), "{script}");

    let (in_loop, frames) = poses(&streams.join("eye_in_hand_measured.csv"));
    assert_eq!(frames, (0..count).collect::<Vec<_>>(), "one row per image, the last one included");
    assert_eq!(in_loop.len(), count, "the object was tracked in every iteration");
    let (tracked, _) = poses(&streams.join("replay/track/poses.csv"));
    let object_gap = widest_gap(&in_loop, &tracked);
    assert!(object_gap <= 1e-9, "cservo track is {object_gap:e} from the loop's cMo");

    let (in_loop, _) = poses(&streams.join("eye_to_hand_measured.csv"));
    assert_eq!(in_loop.len(), count, "case 2 localized the landmark in every iteration");
    let (localized, _) = poses(&streams.join("replay/landmark/landmark.csv"));
    let landmark_gap = widest_gap(&in_loop, &localized);
    assert!(landmark_gap <= 1e-9, "cservo landmark is {landmark_gap:e} from the loop's c2Mo2");

    // Against the truth the run wrote: every frame measured, the worst and mean in the summary.
    let s = summary(&streams.join("replay/track/summary.json"));
    assert_eq!(s["status"], "completed", "{s}");
    assert_eq!(s["frames_against_truth"].as_u64(), Some(count as u64), "{s}");
    let worst = s["worst_translation_error_m"].as_f64().expect("worst translation");
    let mean = s["mean_translation_error_m"].as_f64().expect("mean translation");
    let worst_rotation = s["worst_rotation_error_rad"].as_f64().expect("worst rotation");
    assert!(mean > 0.0 && mean <= worst && worst < 2e-3, "tracker {mean:e} m mean, {worst:e} m worst from the truth");
    assert!(worst_rotation < 0.02, "worst {worst_rotation} rad from the truth");
    eprintln!(
        "replay: track {object_gap:.1e}, landmark {landmark_gap:.1e} from the loop; tracker against the truth: mean {:.3} mm, worst {:.3} mm, {:.3}°",
        1e3 * mean,
        1e3 * worst,
        worst_rotation.to_degrees()
    );
}

#[test]
fn the_recorded_stream_is_tracked_from_a_video() {
    let streams = streams();
    let dir = streams.join("video");
    std::fs::create_dir_all(&dir).expect("video dir");
    let video = dir.join("eye_in_hand.avi");
    let mut writer = VideoWriter::default().expect("writer");
    let fourcc = VideoWriter::fourcc('M', 'J', 'P', 'G').expect("fourcc");
    let opened = writer.open(&video, fourcc, 30.0, Size::new(640, 480), false).expect("open");
    assert!(opened, "OpenCV cannot write {}", video.display());
    for k in 0..VIDEO_FRAMES {
        let frame = opencv::imgcodecs::imread(
            streams.join(format!("eye_in_hand/{k:05}.pgm")),
            opencv::imgcodecs::IMREAD_GRAYSCALE,
        )
        .expect("frame");
        assert_eq!(frame.cols(), 640);
        writer.write(&frame).expect("write frame");
    }
    writer.release().expect("release");

    let out = dir.join("track");
    let file = |name: &str| streams.join(name);
    let run = Command::new(env!("CARGO_BIN_EXE_cservo"))
        .args(["track", "--quiet", "--images"])
        .arg(&video)
        .arg("--model")
        .arg(file("model.cao"))
        .arg("--camera")
        .arg(file("eye_in_hand.xml"))
        .arg("--init")
        .arg(file("eye_in_hand.pos"))
        .arg("--truth")
        .arg(file("eye_in_hand_truth.csv"))
        .args(["--refresh-every", "10", "--max-outside-fraction", "0.05", "--out"])
        .arg(&out)
        .output()
        .expect("cservo track");
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let s = summary(&out.join("summary.json"));
    assert_eq!(s["stream_kind"], "video");
    assert_eq!(s["frames"].as_u64(), Some(VIDEO_FRAMES as u64), "{s}");
    assert_eq!(s["frames_lost"], 0, "{s}");
    let worst = s["worst_translation_error_m"].as_f64().expect("worst");
    assert!(worst < 3e-3, "from the video: {worst:e} m worst from the truth");
    eprintln!(
        "from the MJPG video: mean {:.3} mm, worst {:.3} mm from the truth",
        1e3 * s["mean_translation_error_m"].as_f64().unwrap_or(f64::NAN),
        1e3 * worst
    );
}
