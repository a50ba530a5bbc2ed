//! A write that fails midway (a full disk; here each file bounded to 64 KiB by RLIMIT_FSIZE,
//! SIGXFSZ ignored, so that writes past it fail with EFBIG as they would with ENOSPC): the
//! command exits 1 naming the file, and its folder holds only whole rows and whole files, with
//! a summary that says it failed.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("cservo-full-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// `cservo ARGS` with every file it writes bounded to 64 KiB.
fn cservo_bounded(args: &[&str]) -> Output {
    Command::new("bash")
        .arg("-c")
        .arg("trap '' XFSZ; ulimit -f 64; exec \"$0\" \"$@\"")
        .arg(env!("CARGO_BIN_EXE_cservo"))
        .args(args)
        .output()
        .expect("bash runs cservo")
}

/// No temporary file is left in `dir` (or below it).
fn no_temporary(dir: &Path) {
    for entry in std::fs::read_dir(dir).expect("dir") {
        let path = entry.expect("entry").path();
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        assert!(!name.contains(".partial") && !name.ends_with(".sorting"), "{} left", path.display());
        if path.is_dir() {
            no_temporary(&path);
        }
    }
}

fn status(path: &Path) -> (String, String) {
    let value: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).expect("summary.json")).expect("whole JSON");
    (value["status"].as_str().unwrap_or("").to_owned(), value["detail"].as_str().unwrap_or("").to_owned())
}

fn fails_on(output: &Output, file: &str) {
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains(file) && stderr.contains("File too large"), "{stderr}");
}

#[test]
fn a_campaign_and_its_merge_keep_whole_rows_and_files() {
    let out = scratch("campaign");
    let shown = out.display().to_string();
    let output = cservo_bounded(&["campaign", "--poses", "40", "--out", &shown]);
    fails_on(&output, "runs.csv");
    let text = std::fs::read_to_string(out.join("runs.csv")).expect("runs.csv");
    assert!(text.len() > 30_000 && text.ends_with('\n'), "{} bytes", text.len());
    for line in text.lines().skip(1) {
        assert_eq!(line.split(',').count(), 15, "a torn row: {line}");
    }
    let (status, detail) = status(&out.join("summary.json"));
    assert_eq!(status, "failed");
    assert!(detail.contains("runs.csv"), "{detail}");
    no_temporary(&out);

    // The shards are written unbounded, the merge bounded: its 148 kB runs.csv cannot be.
    let shards: Vec<String> = (0..2).map(|k| scratch(&format!("shard{k}")).display().to_string()).collect();
    for (k, shard) in shards.iter().enumerate() {
        let spec = format!("{k}/2");
        let run = Command::new(env!("CARGO_BIN_EXE_cservo"))
            .args(["campaign", "--poses", "40", "--shard", &spec, "--out", shard])
            .output()
            .expect("shard");
        assert!(run.status.success());
    }
    let merged = scratch("merged");
    let output = cservo_bounded(&["campaign", "merge", &shards[0], &shards[1], "--out", &merged.display().to_string()]);
    fails_on(&output, "runs.csv");
    assert!(!merged.join("runs.csv").exists(), "no torn runs.csv");
    no_temporary(&merged);
}

#[test]
fn an_experiment_log_ends_on_a_whole_line() {
    let out = scratch("experiment");
    let output =
        cservo_bounded(&["experiment", "--case", "1", "--perception", "ideal", "--out", &out.display().to_string()]);
    fails_on(&output, "log.jsonl");
    let log = std::fs::read_to_string(out.join("case1/log.jsonl")).expect("log.jsonl");
    assert!(log.len() > 30_000 && log.ends_with('\n'), "{} bytes", log.len());
    for line in log.lines() {
        serde_json::from_str::<serde_json::Value>(line).expect("a whole JSON line");
    }
    let (status, detail) = status(&out.join("case1/summary.json"));
    assert_eq!(status, "failed");
    assert!(detail.contains("log.jsonl"), "{detail}");
    no_temporary(&out);
}
