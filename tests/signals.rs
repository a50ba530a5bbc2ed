//! SIGINT and SIGTERM at a random moment of a run: the command stops at the next iteration (or
//! frame), keeps and closes what it wrote, and exits with 128 + the signal (130, 143).
//! `experiment` (images, case 3): every line of `log.jsonl` is whole JSON, `summary.json` says
//! interrupted by which signal, `views.avi` is a finished AVI (RIFF size, index of every frame),
//! `cases.md` lists the case with its status. `track` (ViSP's `mbt/cube`): `poses.csv` is whole,
//! `summary.json` says interrupted.

use rand::{Rng, SeedableRng};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const CUBE: &str = "/usr/share/visp-images-data/ViSP-images/mbt";

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("cservo-signals-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// A random delay in `range` milliseconds, its seed printed so that a failure can be replayed.
fn random_delay(range: std::ops::Range<u64>) -> Duration {
    let seed = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos() as u64);
    let ms = rand_chacha::ChaCha8Rng::seed_from_u64(seed).random_range(range);
    eprintln!("seed {seed}: signal after {ms} ms");
    Duration::from_millis(ms)
}

fn send(child: &Child, signal: &str) {
    let status = Command::new("kill").arg(format!("-{signal}")).arg(child.id().to_string()).status().expect("kill");
    assert!(status.success(), "kill -{signal}");
}

/// Waits until `ready` holds (the run is under way), at most `limit`.
fn wait_for(ready: impl Fn() -> bool, limit: Duration) {
    let start = Instant::now();
    while !ready() {
        assert!(start.elapsed() < limit, "the run did not start within {limit:?}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Waits for the end of the process, at most `limit` (then kills it and fails).
fn exit_code(mut child: Child, limit: Duration) -> (Option<i32>, String) {
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().expect("wait") {
            let mut stderr = String::new();
            if let Some(mut pipe) = child.stderr.take() {
                let _ = std::io::Read::read_to_string(&mut pipe, &mut stderr);
            }
            return (status.code(), stderr);
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            panic!("still running {limit:?} after the signal");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn lines(path: &Path) -> usize {
    std::fs::read_to_string(path).map_or(0, |t| t.lines().count())
}

/// The chunks of a RIFF file's top level: (id, offset of the data, size).
fn riff_chunks(data: &[u8]) -> Vec<([u8; 4], usize, usize)> {
    let word = |at: usize| u32::from_le_bytes([data[at], data[at + 1], data[at + 2], data[at + 3]]) as usize;
    let mut chunks = Vec::new();
    let mut at = 12;
    while at + 8 <= data.len() {
        let id = [data[at], data[at + 1], data[at + 2], data[at + 3]];
        let size = word(at + 4);
        chunks.push((id, at + 8, size));
        at += 8 + size + (size & 1);
    }
    assert_eq!(at, data.len(), "the chunks end exactly at the end of the file");
    chunks
}

/// A finished AVI: the RIFF size is the file's, the movie and its index are there, and the index
/// has `frames` entries (16 bytes each). A video left open has 0xFFFFFFFF or 0 and no index.
fn assert_finished_avi(path: &Path, frames: usize) {
    let data = std::fs::read(path).expect("views.avi");
    assert!(data.len() > 12 && &data[..4] == b"RIFF" && &data[8..12] == b"AVI ", "{}: not an AVI", path.display());
    let riff = u32::from_le_bytes([data[4], data[5], data[6], data[7]]) as usize;
    assert_eq!(riff, data.len() - 8, "RIFF size 0x{riff:08X} for a file of {} bytes", data.len());
    let chunks = riff_chunks(&data);
    let movi = chunks.iter().any(|(id, at, _)| id == b"LIST" && &data[*at..*at + 4] == b"movi");
    let index = chunks.iter().find(|(id, _, _)| id == b"idx1").expect("an idx1 index");
    assert!(movi, "a movi list");
    assert_eq!(index.2 / 16, frames, "one index entry per frame");
}

/// `experiment --case 3` with images, stopped by `signal` after a random number of iterations.
fn interrupt_experiment(signal: &str, code: i32) {
    let out = scratch(&format!("experiment-{signal}"));
    let child = Command::new(env!("CARGO_BIN_EXE_cservo"))
        .args(["experiment", "--case", "3", "--perception", "images", "--frame-every", "25", "--out"])
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("cservo starts");
    let dir = out.join("case3");
    let log = dir.join("log.jsonl");
    wait_for(|| lines(&log) >= 1, Duration::from_secs(120));
    std::thread::sleep(random_delay(0..3000));
    send(&child, signal);
    let (status, stderr) = exit_code(child, Duration::from_secs(60));
    assert_eq!(status, Some(code), "{signal}: {stderr}");
    let name = format!("SIG{signal}");
    assert!(stderr.contains(&format!("interrupted by {name}")), "{stderr}");

    let text = std::fs::read_to_string(&log).expect("log.jsonl");
    assert!(text.ends_with('\n'), "the last line is whole");
    for (k, line) in text.lines().enumerate() {
        let record: Value = serde_json::from_str(line).unwrap_or_else(|e| panic!("line {k}: {e}: {line}"));
        assert_eq!(record["iter"].as_u64(), Some(k as u64));
    }
    let iterations = text.lines().count();
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).expect("summary.json")).expect("JSON");
    assert_eq!(summary["status"], "interrupted", "{summary}");
    assert_eq!(summary["detail"], name.as_str());
    assert_eq!(summary["iterations"].as_u64(), Some(iterations as u64));
    assert_eq!(summary["converged"], false);
    // A frame per command, and the last iteration's.
    assert_finished_avi(&dir.join("views.avi"), iterations + 1);
    let cases = std::fs::read_to_string(out.join("cases.md")).expect("cases.md");
    assert!(cases.contains(&format!("| 3 | + joint limits (minimal weights) | interrupted ({name}) |")), "{cases}");
    eprintln!("{signal}: stopped after {iterations} iterations");
    std::fs::remove_dir_all(&out).expect("clean");
}

#[test]
fn sigint_stops_the_experiment_with_everything_kept() {
    interrupt_experiment("INT", 130);
}

#[test]
fn sigterm_stops_the_experiment_with_everything_kept() {
    interrupt_experiment("TERM", 143);
}

/// `track --overlay` on ViSP's cube (218 frames), stopped by `signal` at a random frame.
fn interrupt_track(signal: &str, code: i32) {
    let out = scratch(&format!("track-{signal}"));
    let cube = Path::new(CUBE);
    let child = Command::new(env!("CARGO_BIN_EXE_cservo"))
        .arg("track")
        .arg("--images")
        .arg(cube.join("cube/image%04d.pgm"))
        .arg("--model")
        .arg(cube.join("cube.cao"))
        .arg("--camera")
        .arg(cube.join("cube.xml"))
        .arg("--init")
        .arg(cube.join("cube.0.pos"))
        .arg("--overlay")
        .arg("--out")
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("cservo starts");
    let overlay = out.join("overlay");
    wait_for(|| std::fs::read_dir(&overlay).is_ok_and(|mut d| d.next().is_some()), Duration::from_secs(60));
    std::thread::sleep(random_delay(0..400));
    send(&child, signal);
    let (status, stderr) = exit_code(child, Duration::from_secs(60));
    assert_eq!(status, Some(code), "{signal}: {stderr}");
    let text = std::fs::read_to_string(out.join("poses.csv")).expect("poses.csv");
    assert!(text.ends_with('\n'));
    let mut rows = text.lines();
    assert_eq!(rows.next(), Some(constrained_servo::perception::track_session::POSES_HEADER));
    let mut count = 0;
    for (k, row) in rows.enumerate() {
        let fields: Vec<&str> = row.split(',').collect();
        assert_eq!(fields.len(), 14, "row {k}: {row}");
        assert_eq!(fields[0].parse::<usize>().ok(), Some(k), "frames in order, none missing");
        count += 1;
    }
    assert!((1..=218).contains(&count), "{count} rows");
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary.json")).expect("JSON");
    assert_eq!(summary["status"], "interrupted", "{summary}");
    assert_eq!(summary["detail"], format!("SIG{signal}"));
    assert_eq!(summary["frames"].as_u64(), Some(count as u64));
    eprintln!("{signal}: {count} of 218 frames tracked");
    std::fs::remove_dir_all(&out).expect("clean");
}

#[test]
fn sigint_stops_track_with_the_rows_kept() {
    interrupt_track("INT", 130);
}

#[test]
fn sigterm_stops_track_with_the_rows_kept() {
    interrupt_track("TERM", 143);
}

/// The AVI check refuses a video left open (as OpenCV leaves it before `release`: RIFF size
/// 0xFFFFFFFF, no index) and accepts the same video closed.
#[test]
fn the_avi_check_can_fail() {
    let chunk = |id: &[u8; 4], body: &[u8]| [&id[..], &(body.len() as u32).to_le_bytes(), body].concat();
    let movi = chunk(b"LIST", &[&b"movi"[..], &chunk(b"00dc", &[0u8; 10])].concat());
    let riff = |size: u32, tail: &[u8]| [&b"RIFF"[..], &size.to_le_bytes(), b"AVI ", &movi, tail].concat();
    let dir = scratch("avi-check");
    std::fs::create_dir_all(&dir).expect("dir");
    let index = chunk(b"idx1", &[0u8; 16]);
    let closed = riff((4 + movi.len() + index.len()) as u32, &index);
    std::fs::write(dir.join("closed.avi"), &closed).expect("write");
    assert_finished_avi(&dir.join("closed.avi"), 1);
    std::fs::write(dir.join("open.avi"), riff(u32::MAX, &[])).expect("write");
    let open = std::panic::catch_unwind(|| assert_finished_avi(&dir.join("open.avi"), 1));
    assert!(open.is_err(), "a video left open must be refused");
    std::fs::remove_dir_all(&dir).expect("clean");
}

/// SIGKILL cannot be caught: the log keeps every line written before it, whole, and loses at
/// most the one being written.
#[test]
fn sigkill_loses_at_most_the_row_being_written() {
    let out = scratch("experiment-KILL");
    let child = Command::new(env!("CARGO_BIN_EXE_cservo"))
        .args(["experiment", "--case", "3", "--perception", "images", "--out"])
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("cservo starts");
    let log = out.join("case3").join("log.jsonl");
    wait_for(|| lines(&log) >= 1, Duration::from_secs(120));
    std::thread::sleep(random_delay(0..2000));
    let seen = lines(&log);
    send(&child, "KILL");
    let (status, _) = exit_code(child, Duration::from_secs(60));
    assert_eq!(status, None, "killed by the signal");
    let text = std::fs::read_to_string(&log).expect("log.jsonl");
    let whole: Vec<&str> = text.split_inclusive('\n').filter(|l| l.ends_with('\n')).collect();
    let partial = text.len() - whole.iter().map(|l| l.len()).sum::<usize>();
    for (k, line) in whole.iter().enumerate() {
        let record: Value = serde_json::from_str(line).unwrap_or_else(|e| panic!("line {k}: {e}"));
        assert_eq!(record["iter"].as_u64(), Some(k as u64));
    }
    assert!(whole.len() >= seen.saturating_sub(1), "{} whole lines, {seen} seen before the kill", whole.len());
    eprintln!("KILL: {} whole lines, {partial} bytes of a partial one", whole.len());
    std::fs::remove_dir_all(&out).expect("clean");
}
