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
        // The README's figure commands, with the repository's paths, in a folder without them.
        vec!["toy", "--scenario", "data/scenarios/toy_fig5.toml", "--out", "t5"],
        vec!["toy", "--scenario", "data/scenarios/toy_fig6_weights.toml", "--out", "t6"],
        vec!["toy", "--scenario", "data/scenarios/toy_fig8_local_minimum.toml", "--out", "t8"],
        vec!["toy", "--scenario", "data/scenarios/toy_fig9_corridor.toml", "--out", "t9"],
        // Fig. 7's scenario (and the world it names), with ideal perception to stay cheap.
        vec![
            "experiment",
            "--scenario",
            "data/scenarios/fig7_joint_limits.toml",
            "--case",
            "3",
            "--perception",
            "ideal",
            "--out",
            "f7",
        ],
    ] {
        let output = Command::new(&binary).args(&args).current_dir(&dir).output().expect("cservo runs");
        assert!(output.status.success(), "{args:?}: {}", String::from_utf8_lossy(&output.stderr));
    }
    let summary = std::fs::read_to_string(dir.join("x/case1/summary.json")).expect("summary");
    assert!(summary.contains("\"converged\": true"), "{summary}");
    assert!(dir.join("c/runs.csv").is_file() && dir.join("m/compare.md").is_file());
    for figure in
        ["t5/trajectory.png", "t6/weights.png", "t8/trajectory.png", "t9/trajectory.png", "f7/case3/summary.json"]
    {
        assert!(dir.join(figure).is_file(), "{figure}");
    }
    std::fs::remove_dir_all(&dir).expect("clean");
}
