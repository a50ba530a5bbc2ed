//! The binary carries its defaults: copied out of the build tree and run from another folder, as
//! after `cargo install --path .`, `cservo experiment --out x` works.

use std::process::Command;

#[test]
fn the_binary_runs_from_any_folder_with_its_own_defaults() {
    let dir = std::env::temp_dir().join(format!("cservo-installed-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    let binary = dir.join("cservo");
    std::fs::copy(env!("CARGO_BIN_EXE_cservo"), &binary).expect("copy the binary");
    for args in [
        vec!["experiment", "--case", "1", "--perception", "ideal", "--out", "x"],
        vec!["campaign", "--poses", "3", "--out", "c"],
        vec!["compare", "--perception", "ideal", "--out", "m"],
    ] {
        let output = Command::new(&binary).args(&args).current_dir(&dir).output().expect("cservo runs");
        assert!(output.status.success(), "{args:?}: {}", String::from_utf8_lossy(&output.stderr));
    }
    let summary = std::fs::read_to_string(dir.join("x/case1/summary.json")).expect("summary");
    assert!(summary.contains("\"converged\": true"), "{summary}");
    assert!(dir.join("c/runs.csv").is_file() && dir.join("m/compare.md").is_file());
    std::fs::remove_dir_all(&dir).expect("clean");
}
