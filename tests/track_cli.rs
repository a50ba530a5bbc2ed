//! `cservo track` as a user meets it, on ViSP's `mbt/cube` frames: rows kept when a frame
//! breaks mid-stream, the `--out` policy, a reason for every lost frame with `--on-loss stop`
//! and `continue`, and `--truth` in ViSP's one-matrix-per-file layout.

use constrained_servo::geometry::{pose_from_vector, to_row_major};
use constrained_servo::perception::track_session::POSES_HEADER;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod common;
use common::{cube_frames, MBT};

fn mbt(file: &str) -> String {
    Path::new(MBT).join(file).to_string_lossy().into_owned()
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("cservo-track-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

fn track(images: &str, init: &str, out: &Path, extra: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cservo"))
        .args(["track", "--quiet", "--model", &mbt("cube.cao"), "--camera", &mbt("cube.xml"), "--init", init])
        .args(["--images", images, "--out"])
        .arg(out)
        .args(extra)
        .output()
        .expect("cservo runs")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// The rows of `poses.csv` as fields, the header checked.
fn rows(out: &Path) -> Vec<Vec<String>> {
    let csv = std::fs::read_to_string(out.join("poses.csv")).expect("poses.csv");
    assert!(csv.ends_with('\n'), "the last row is whole");
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some(POSES_HEADER));
    lines.map(|l| l.split(',').map(str::to_owned).collect()).collect()
}

fn summary(out: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary.json")).expect("JSON")
}

#[test]
fn a_broken_frame_mid_stream_keeps_the_rows_tracked() {
    let dir = scratch("broken");
    let images = cube_frames(&dir);
    std::fs::write(dir.join("frames/image0008.pgm"), b"P5\n640 480\n255\nshort").expect("truncate frame 8");
    let out = dir.join("out");
    let run = track(&images, &mbt("cube.0.pos"), &out, &[]);
    let stderr = text(&run.stderr);
    assert_eq!(run.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("image0008.pgm"), "{stderr}");
    let rows = rows(&out);
    let frames: Vec<&str> = rows.iter().map(|r| r[0].as_str()).collect();
    assert_eq!(frames, ["0", "1", "2", "3", "4", "5", "6", "7"], "the frames before the broken one stay");
    assert!(rows.iter().all(|r| r.len() == 14 && r[9] == "ok" && r[13] == "0"));
    let summary = summary(&out);
    assert_eq!(summary["status"], "failed", "{summary}");
    assert!(summary["detail"].as_str().is_some_and(|d| d.contains("image0008.pgm")), "{summary}");
    assert_eq!(summary["frames"], 8);
}

#[test]
fn an_earlier_run_is_never_mixed_with_a_new_one() {
    let dir = scratch("out-policy");
    let images = cube_frames(&dir);
    let out = dir.join("out");
    let first = track(&images, &mbt("cube.0.pos"), &out, &["--overlay"]);
    assert_eq!(first.status.code(), Some(0), "{}", text(&first.stderr));
    assert_eq!(std::fs::read_dir(out.join("overlay")).expect("overlays").count(), 20);
    let again = track(&images, &mbt("cube.0.pos"), &out, &["--last", "2"]);
    assert_eq!(again.status.code(), Some(1));
    assert!(text(&again.stderr).contains("not empty") && text(&again.stderr).contains("--force"));
    assert_eq!(rows(&out).len(), 20, "the refused run touched nothing");
    let forced = track(&images, &mbt("cube.0.pos"), &out, &["--last", "2", "--force"]);
    assert_eq!(forced.status.code(), Some(0), "{}", text(&forced.stderr));
    assert_eq!(rows(&out).len(), 3);
    assert!(!out.join("overlay").exists(), "the earlier run's overlays are gone");
    // --force never empties a folder cservo did not write.
    let foreign = dir.join("foreign");
    std::fs::create_dir_all(&foreign).expect("dir");
    std::fs::write(foreign.join("notes.txt"), "keep").expect("write");
    let refused = track(&images, &mbt("cube.0.pos"), &foreign, &["--force"]);
    assert_eq!(refused.status.code(), Some(1));
    assert!(foreign.join("notes.txt").is_file());
}

#[test]
fn every_lost_frame_has_a_reason_and_on_loss_decides_what_follows() {
    let dir = scratch("loss");
    let images = cube_frames(&dir);
    // 40 cm behind the true pose: the edges are found, but the projection error grows.
    let far = dir.join("far.pos");
    std::fs::write(&far, "0 0 0.9 0 0 0\n").expect("far.pos");
    let far = far.to_string_lossy().into_owned();

    let out = dir.join("stop");
    let stop = track(&images, &far, &out, &[]);
    assert_eq!(stop.status.code(), Some(0), "a loss is a result: {}", text(&stop.stderr));
    let rows_stop = rows(&out);
    let last = rows_stop.last().expect("a row");
    assert_eq!(last[9], "lost");
    assert!(!last[10].is_empty(), "the reason is in poses.csv: {last:?}");
    assert!(rows_stop[..rows_stop.len() - 1].iter().all(|r| r[9] == "ok"), "stop ends at the first lost frame");
    let stdout = text(&stop.stdout);
    assert!(stdout.contains(&format!("frame {} lost: {}", last[0], last[10])), "{stdout}");
    let s = summary(&out);
    assert_eq!(s["status"], "completed");
    assert_eq!(s["first_lost_frame"].as_u64(), last[0].parse().ok());
    assert!(s["stop_reason"].as_str().is_some_and(|r| r.starts_with(&format!("lost at frame {}", last[0]))), "{s}");

    let out = dir.join("continue");
    let go_on = track(&images, &far, &out, &["--on-loss", "continue"]);
    assert_eq!(go_on.status.code(), Some(0), "{}", text(&go_on.stderr));
    let rows_continue = rows(&out);
    assert_eq!(rows_continue.len(), 20, "continue tracks every frame");
    let lost: Vec<&Vec<String>> = rows_continue.iter().filter(|r| r[9] == "lost").collect();
    assert!(!lost.is_empty());
    for row in &lost {
        assert!(!row[10].is_empty() && row[1].is_empty(), "a lost frame: a reason, no pose: {row:?}");
        assert!(text(&go_on.stdout).contains(&format!("frame {} lost: ", row[0])));
    }
    assert_eq!(summary(&out)["frames_lost"].as_u64(), Some(lost.len() as u64));
    assert_eq!(summary(&out)["on_loss"], "continue");
    // The rows before the first loss are the stop run's.
    assert_eq!(rows_continue[..rows_stop.len() - 1], rows_stop[..rows_stop.len() - 1]);
    eprintln!("far init: first lost frame {}, {} of 20 lost with continue: {}", last[0], lost.len(), last[10]);
}

#[test]
fn truth_in_visps_one_matrix_per_file_layout() {
    let dir = scratch("truth");
    let images = cube_frames(&dir);
    let reference = dir.join("reference");
    let run = track(&images, &mbt("cube.0.pos"), &reference, &[]);
    assert_eq!(run.status.code(), Some(0), "{}", text(&run.stderr));
    // The tracked poses as cMo files, one 4x4 matrix each (vpHomogeneousMatrix::save's layout).
    let truth = dir.join("cMo");
    std::fs::create_dir_all(&truth).expect("truth dir");
    let mut poses = Vec::new();
    for row in rows(&reference) {
        let v: Vec<f64> = row[1..7].iter().map(|t| t.parse().expect("number")).collect();
        let pose = pose_from_vector(&[v[0], v[1], v[2], v[3], v[4], v[5]]);
        let m = to_row_major(&pose);
        let lines: Vec<String> =
            m.chunks(4).map(|r| r.iter().map(|x| format!("{x:e}")).collect::<Vec<_>>().join(" ")).collect();
        std::fs::write(truth.join(format!("cMo_{:04}.txt", row[0].parse::<usize>().expect("frame"))), lines.join("\n"))
            .expect("write matrix");
        poses.push(pose);
    }
    // The k-th file in name order is the truth of frame k.
    let out = dir.join("against");
    let run = track(&images, &mbt("cube.0.pos"), &out, &["--truth", truth.to_str().expect("path")]);
    assert_eq!(run.status.code(), Some(0), "{}", text(&run.stderr));
    let rows = rows(&out);
    for row in &rows {
        let (t, r): (f64, f64) =
            (row[11].parse().expect("translation error"), row[12].parse().expect("rotation error"));
        assert!(t < 1e-8 && r < 1e-7, "frame {}: {t} m, {r} rad against its own pose", row[0]);
    }
    let moved = (poses[19].translation.vector - poses[0].translation.vector).norm();
    assert!(moved > 1e-4, "the cube moves {moved} m over the frames: a misaligned truth would show");
    let s = summary(&out);
    assert_eq!(s["frames_against_truth"], 20);
    assert!(s["worst_translation_error_m"].as_f64().is_some_and(|w| w < 1e-8), "{s}");
    assert!(s["mean_rotation_error_rad"].as_f64().is_some(), "{s}");

    assert_eq!((s["frames_without_truth"].as_u64(), s["truth_without_frame"].as_u64()), (Some(0), Some(0)));

    // Paired by number: without frame 0's file, frame 0 is counted as without truth and the
    // others still pair.
    std::fs::remove_file(truth.join("cMo_0000.txt")).expect("remove");
    let out = dir.join("fewer");
    let run = track(&images, &mbt("cube.0.pos"), &out, &["--truth", truth.to_str().expect("path")]);
    assert_eq!(run.status.code(), Some(0));
    let s = summary(&out);
    assert_eq!((s["frames_against_truth"].as_u64(), s["frames_without_truth"].as_u64()), (Some(19), Some(1)), "{s}");
    assert!(s["worst_translation_error_m"].as_f64().is_some_and(|w| w < 1e-8), "{s}");
    // Numbered one off (frame k's file named k + 1), every frame but one is off by its motion,
    // and the truth of number 20 has no frame.
    let shifted = dir.join("cMo-shifted");
    std::fs::create_dir_all(&shifted).expect("dir");
    for k in 1..20 {
        std::fs::copy(truth.join(format!("cMo_{k:04}.txt")), shifted.join(format!("cMo_{:04}.txt", k + 1)))
            .expect("copy");
    }
    let out = dir.join("shifted");
    let run = track(&images, &mbt("cube.0.pos"), &out, &["--truth", shifted.to_str().expect("path")]);
    assert_eq!(run.status.code(), Some(0));
    let s = summary(&out);
    assert!(s["worst_translation_error_m"].as_f64().is_some_and(|w| w > 1e-5), "{s}");
    assert_eq!((s["frames_without_truth"].as_u64(), s["truth_without_frame"].as_u64()), (Some(2), Some(1)), "{s}");
    // A link that does not resolve among the truth files is named.
    std::os::unix::fs::symlink(dir.join("gone.txt"), shifted.join("cMo_0001.txt")).expect("link");
    let run = track(&images, &mbt("cube.0.pos"), &dir.join("bad"), &["--truth", shifted.to_str().expect("path")]);
    assert!(text(&run.stderr).contains("cMo_0001.txt is a link that does not resolve"), "{}", text(&run.stderr));

    // A file that is not a matrix is named.
    std::fs::write(truth.join("cMo_0005.txt"), "1 0 0 0\n0 1 0 0\n0 0 1 0.5\n").expect("write");
    let run = track(&images, &mbt("cube.0.pos"), &dir.join("bad"), &["--truth", truth.to_str().expect("path")]);
    assert_eq!(run.status.code(), Some(1));
    let stderr = text(&run.stderr);
    assert!(stderr.contains("cMo_0005.txt") && stderr.contains("12 numbers"), "{stderr}");
    assert!(!dir.join("bad").exists(), "refused before --out is touched");
    // A CSV without the pose columns says what it needs.
    let csv = dir.join("truth.csv");
    std::fs::write(&csv, "frame,x\n0,1\n").expect("write");
    let run = track(&images, &mbt("cube.0.pos"), &dir.join("bad"), &["--truth", csv.to_str().expect("path")]);
    assert!(text(&run.stderr).contains("no `tx` column"), "{}", text(&run.stderr));
}

/// ViSP numbers its sequences from 1 (Castle-simu's `Image_0001.pgm`, `Camera_001.txt`): the
/// frames pair with their truth by that number whether the images are a pattern or a folder.
#[test]
fn a_one_based_sequence_pairs_by_number_as_a_pattern_and_as_a_folder() {
    let dir = scratch("one-based");
    let images = dir.join("Images");
    std::fs::create_dir_all(&images).expect("dir");
    for k in 1..=8 {
        std::fs::copy(
            Path::new(MBT).join(format!("cube/image{:04}.pgm", k - 1)),
            images.join(format!("Image_{k:04}.pgm")),
        )
        .expect("copy");
    }
    let pattern = images.join("Image_%04d.pgm").to_string_lossy().into_owned();
    let reference = dir.join("reference");
    let run = track(&pattern, &mbt("cube.0.pos"), &reference, &[]);
    assert_eq!(run.status.code(), Some(0), "{}", text(&run.stderr));
    let truth = dir.join("CameraPose");
    std::fs::create_dir_all(&truth).expect("dir");
    let reference_rows = rows(&reference);
    assert_eq!(reference_rows[0][0], "1", "the first frame is number 1");
    for row in &reference_rows {
        let v: Vec<f64> = row[1..7].iter().map(|t| t.parse().expect("number")).collect();
        let m = to_row_major(&pose_from_vector(&[v[0], v[1], v[2], v[3], v[4], v[5]]));
        let text: Vec<String> =
            m.chunks(4).map(|r| r.iter().map(|x| format!("{x:e}")).collect::<Vec<_>>().join(" ")).collect();
        let number: usize = row[0].parse().expect("frame");
        std::fs::write(truth.join(format!("Camera_{number:03}.txt")), text.join("\n")).expect("write");
    }
    let mut outcomes = Vec::new();
    for (name, images) in [("pattern", pattern.clone()), ("folder", images.to_string_lossy().into_owned())] {
        let out = dir.join(name);
        let run = track(&images, &mbt("cube.0.pos"), &out, &["--truth", truth.to_str().expect("path")]);
        assert_eq!(run.status.code(), Some(0), "{}", text(&run.stderr));
        let s = summary(&out);
        assert_eq!(s["frames_against_truth"], 8, "{name}: {s}");
        assert_eq!((s["frames_without_truth"].as_u64(), s["truth_without_frame"].as_u64()), (Some(0), Some(0)));
        assert!(s["worst_translation_error_m"].as_f64().is_some_and(|w| w < 1e-8), "{name}: {s}");
        outcomes.push(rows(&out));
    }
    assert_eq!(outcomes[0], outcomes[1], "the same rows, frame numbers included");
}

/// A full disk (here the file-size limit, its error EFBIG as a full disk's ENOSPC) in the middle
/// of a run: the overlay PNGs and `summary.json` are whole or absent, never a `.partial` left.
#[test]
fn a_full_disk_leaves_whole_files_or_none() {
    let dir = scratch(&format!("full-disk-{}", "x".repeat(160)));
    let images = cube_frames(&dir);
    for overlay in [false, true] {
        let out = dir.join(format!("out-{overlay}"));
        let mut args = vec!["track", "--quiet", "--model", "M", "--camera", "C", "--init", "I", "--images", &images];
        let (model, camera, init) = (mbt("cube.cao"), mbt("cube.xml"), mbt("cube.0.pos"));
        args[3] = &model;
        args[5] = &camera;
        args[7] = &init;
        let out_text = out.to_string_lossy().into_owned();
        args.extend(["--out", &out_text]);
        if overlay {
            args.push("--overlay");
        }
        // SIGXFSZ ignored, so that a write past the limit fails with EFBIG as on a full disk.
        let run = Command::new("bash")
            .arg("-c")
            .arg("trap '' XFSZ; ulimit -f 1; exec \"$0\" \"$@\"")
            .arg(env!("CARGO_BIN_EXE_cservo"))
            .args(&args)
            .output()
            .expect("bash runs");
        assert_eq!(run.status.code(), Some(1), "{}", text(&run.stderr));
        let mut files = vec![];
        for entry in walk(&out) {
            let name = entry.to_string_lossy().into_owned();
            assert!(!name.ends_with(".partial"), "{name} left behind");
            if name.ends_with(".png") {
                assert!(constrained_servo::image::GrayImage::read(&entry).is_ok(), "{name} is not a whole PNG");
            }
            files.push(name);
        }
        if let Ok(summary) = std::fs::read_to_string(out.join("summary.json")) {
            serde_json::from_str::<Value>(&summary).expect("a whole summary");
        }
        assert!(files.iter().any(|f| f.ends_with("poses.csv")), "{files:?}");
    }
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut found = Vec::new();
    for entry in std::fs::read_dir(dir).expect("folder").flatten() {
        let path = entry.path();
        if path.is_dir() {
            found.extend(walk(&path));
        } else {
            found.push(path);
        }
    }
    found
}
