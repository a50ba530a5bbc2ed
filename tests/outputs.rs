//! What the commands write describes itself and is never mixed or lost: one `--out` policy
//! (a second run into a folder is refused, `--force` replaces only cservo's own folders), no
//! key repeated in any JSON file, `log_fields.json` naming every array's rows, a warning for
//! every option that changes nothing, every option documented, and no panic when stdout is a
//! closed pipe.

use clap::Parser;
use constrained_servo::commands::experiment::{self, load, ExperimentRequest};
use constrained_servo::commands::{bench, compare, run_control};
use constrained_servo::world::conditions::Conditions;
use serde::de::{Deserialize, Deserializer, Error as _, MapAccess, SeqAccess, Visitor};
use serde_json::Value;
use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn cservo() -> Command {
    Command::new(env!("CARGO_BIN_EXE_cservo"))
}

/// A fresh path under the temporary folder (not created: `--out` makes it).
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("cservo-outputs-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

/// `experiment --case 0 --perception ideal` (5 iterations) into `out`, with `extra` options.
fn case_0(out: &Path, extra: &[&str]) -> Output {
    cservo()
        .args(["experiment", "--case", "0", "--perception", "ideal", "--out"])
        .arg(out)
        .args(extra)
        .output()
        .expect("cservo runs")
}

/// A JSON value whose objects never repeat a key: serde_json would keep the last one silently.
struct Unique;

impl<'de> Deserialize<'de> for Unique {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        deserializer.deserialize_any(UniqueVisitor)
    }
}

struct UniqueVisitor;

impl<'de> Visitor<'de> for UniqueVisitor {
    type Value = Unique;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("any JSON value")
    }
    fn visit_bool<E>(self, _: bool) -> Result<Unique, E> {
        Ok(Unique)
    }
    fn visit_i64<E>(self, _: i64) -> Result<Unique, E> {
        Ok(Unique)
    }
    fn visit_u64<E>(self, _: u64) -> Result<Unique, E> {
        Ok(Unique)
    }
    fn visit_f64<E>(self, _: f64) -> Result<Unique, E> {
        Ok(Unique)
    }
    fn visit_str<E>(self, _: &str) -> Result<Unique, E> {
        Ok(Unique)
    }
    fn visit_unit<E>(self) -> Result<Unique, E> {
        Ok(Unique)
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Unique, A::Error> {
        while seq.next_element::<Unique>()?.is_some() {}
        Ok(Unique)
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Unique, A::Error> {
        let mut seen = HashSet::new();
        while let Some(key) = map.next_key::<String>()? {
            if !seen.insert(key.clone()) {
                return Err(A::Error::custom(format!("the key `{key}` appears twice")));
            }
            map.next_value::<Unique>()?;
        }
        Ok(Unique)
    }
}

/// Parses the raw text and refuses a repeated key at any depth.
fn assert_unique_keys(path: &Path, text: &str) {
    if let Err(e) = serde_json::from_str::<Unique>(text) {
        panic!("{}: {e}", path.display());
    }
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn the_duplicate_key_check_can_fail() {
    assert!(serde_json::from_str::<Unique>(r#"{"a": 1, "b": {"c": [1, {"d": 2}]}}"#).is_ok());
    assert!(serde_json::from_str::<Unique>(r#"{"a": 1, "b": 2, "a": 3}"#).is_err());
    assert!(serde_json::from_str::<Unique>(r#"{"a": [{"x": 1, "x": 1}]}"#).is_err());
}

#[test]
fn a_second_run_into_the_same_folder_is_refused_and_force_replaces_it() {
    let out = scratch("policy");
    let first = case_0(&out, &[]);
    assert!(first.status.success(), "{}", stderr(&first));
    assert!(out.join(run_control::MARKER).is_file() && out.join("case0").join("summary.json").is_file());
    let stray = out.join("case1");
    std::fs::create_dir_all(&stray).expect("dir");
    std::fs::write(stray.join("summary.json"), "from an older run").expect("write");

    let again = case_0(&out, &[]);
    assert_eq!(again.status.code(), Some(1), "{}", stderr(&again));
    assert!(stderr(&again).contains("is not empty") && stderr(&again).contains("--force"), "{}", stderr(&again));
    assert!(stray.join("summary.json").is_file(), "a refused run touches nothing");

    let forced = case_0(&out, &["--force"]);
    assert!(forced.status.success(), "{}", stderr(&forced));
    assert!(!stray.exists(), "--force replaced the old run: no old case folder beside the new one");
    let cases = read(&out.join("cases.md"));
    assert_eq!(cases.lines().count(), 3, "the table lists the one case that ran: {cases}");
    std::fs::remove_dir_all(&out).expect("clean");
}

#[test]
fn a_folder_cservo_did_not_write_is_never_emptied() {
    let out = scratch("foreign");
    std::fs::create_dir_all(&out).expect("dir");
    std::fs::write(out.join("thesis.tex"), "keep me").expect("write");
    for command in [
        vec!["experiment", "--case", "0", "--perception", "ideal", "--force"],
        vec!["compare", "--perception", "ideal", "--force"],
        vec!["bench", "--force"],
    ] {
        let output = cservo().args(&command).arg("--out").arg(&out).output().expect("cservo runs");
        assert_eq!(output.status.code(), Some(1), "{command:?}: {}", stderr(&output));
        assert!(stderr(&output).contains("not written by cservo"), "{command:?}: {}", stderr(&output));
        let left: Vec<_> = std::fs::read_dir(&out).expect("dir").map(|e| e.expect("entry").file_name()).collect();
        assert_eq!(left, ["thesis.tex"], "{command:?} left only what was there");
    }
    for command in [vec!["compare", "--perception", "ideal"], vec!["bench"]] {
        let output = cservo().args(&command).arg("--out").arg(&out).output().expect("cservo runs");
        assert_eq!(output.status.code(), Some(1), "{command:?}: {}", stderr(&output));
        assert!(stderr(&output).contains("is not empty"), "{command:?}: {}", stderr(&output));
    }
    assert_eq!(read(&out.join("thesis.tex")), "keep me");
    std::fs::remove_dir_all(&out).expect("clean");
}

/// Every JSON file of `experiment` and `compare` (summaries, log lines, log descriptions) has
/// each key once; the summary states how the run ended and the log's arrays are named.
#[test]
fn no_json_file_repeats_a_key_and_the_log_names_its_rows() {
    let out = scratch("keys");
    let experiment = cservo()
        .args(["experiment", "--case", "all", "--perception", "ideal", "--out"])
        .arg(out.join("experiment"))
        .output()
        .expect("cservo runs");
    assert!(experiment.status.success(), "{}", stderr(&experiment));
    let compare = cservo()
        .args(["compare", "--perception", "ideal", "--out"])
        .arg(out.join("compare"))
        .output()
        .expect("cservo runs");
    assert!(compare.status.success(), "{}", stderr(&compare));
    let mut runs: Vec<PathBuf> = (0..4).map(|k| out.join("experiment").join(format!("case{k}"))).collect();
    runs.extend(compare::METHODS.iter().map(|m| out.join("compare").join(m.slug())));
    for dir in &runs {
        let path = dir.join("summary.json");
        let text = read(&path);
        assert_unique_keys(&path, &text);
        let summary: Value = serde_json::from_str(&text).expect("JSON");
        assert_eq!(summary["status"], "completed", "{}", path.display());
        for unit_free in ["final_translation_error_mm", "final_rotation_error_deg", "mean_law_us", "v"] {
            assert!(summary.get(unit_free).is_none(), "{}: {unit_free} is gone (SI fields)", path.display());
        }
        let log_path = dir.join("log.jsonl");
        let log = read(&log_path);
        assert!(log.ends_with('\n'));
        for line in log.lines() {
            assert_unique_keys(&log_path, line);
            let record: Value = serde_json::from_str(line).expect("a JSON line");
            assert!(record.get("v").is_none() && record["q_dot"].as_array().is_some_and(|a| a.len() == 6));
            assert!(record["time"].as_f64().is_some(), "{}: time in every line", log_path.display());
        }
        assert_eq!(summary["iterations"].as_u64(), Some(log.lines().count() as u64));
        let fields_path = dir.join("log_fields.json");
        let fields_text = read(&fields_path);
        assert_unique_keys(&fields_path, &fields_text);
        let fields: Value = serde_json::from_str(&fields_text).expect("JSON");
        let first: Value = serde_json::from_str(log.lines().next().expect("a line")).expect("JSON");
        assert_eq!(fields["q"]["rows"], serde_json::json!(["q1", "q2", "q3", "q4", "q5", "q6"]));
        assert_eq!(fields["q_dot"]["units"][3], "rad/s");
        for (group, weights) in first["weights"].as_object().expect("weights") {
            let rows = fields["groups"][group]["rows"].as_array().unwrap_or_else(|| panic!("rows of {group}"));
            assert_eq!(rows.len(), weights.as_array().expect("array").len(), "{group}: one name per row");
        }
        for key in first.as_object().expect("object").keys() {
            assert!(fields["fields"].get(key).is_some(), "{}: `{key}` is described", fields_path.display());
        }
    }
    let case3 = read(&out.join("experiment").join("case3").join("log_fields.json"));
    let case3: Value = serde_json::from_str(&case3).expect("JSON");
    let rows = case3["groups"]["eye_in_hand"]["rows"].as_array().expect("rows");
    assert_eq!(rows[..4], serde_json::json!(["x0", "y0", "x1", "y1"]).as_array().expect("array")[..]);
    assert_eq!(rows.len(), 24, "12 nodes, x and y");
    assert_eq!(case3["groups"]["pbvs"]["units"], serde_json::json!(["m", "m", "m", "rad", "rad", "rad"]));
    let csv = read(&out.join("compare").join("compare.csv"));
    assert!(csv.starts_with("law,status,converged,iterations,final_translation_error_m,final_rotation_error_rad,"));
    assert_eq!(csv.lines().count(), 1 + compare::METHODS.len());
    std::fs::remove_dir_all(&out).expect("clean");
}

/// Parses `cservo experiment` options as the binary does.
#[derive(Parser)]
struct ExperimentCli {
    #[command(flatten)]
    args: experiment::Args,
}

fn ignored(options: &[&str]) -> Vec<String> {
    let cli = ExperimentCli::try_parse_from(std::iter::once("experiment").chain(options.iter().copied()))
        .expect("valid options");
    let args = cli.args;
    let request = ExperimentRequest {
        cases: args.case.0.clone(),
        scenario: args.scenario.clone().map_or_else(experiment::default_scenario, Ok).expect("the default experiment"),
        perception: args.perception,
        out: args.out.clone(),
        frame_every: 20,
        save_streams: false,
        conditions: Conditions {
            calibration_error: args.calibration_error,
            noise_sigma: args.noise,
            seed: args.noise_seed,
        },
    };
    experiment::ignored_options(&args, &load(&request).expect("the default experiment"))
}

#[test]
fn every_option_with_no_effect_is_warned_about() {
    let ideal = ignored(&[
        "--perception",
        "ideal",
        "--case",
        "1",
        "--noise",
        "2",
        "--noise-seed",
        "3",
        "--frame-every",
        "5",
        "--calibration-error",
        "10,2",
    ]);
    for option in ["--frame-every", "--noise ", "--noise-seed", "--calibration-error"] {
        assert!(ideal.iter().any(|w| w.starts_with(option)), "no warning for {option}: {ideal:?}");
    }
    assert_eq!(ideal.len(), 4, "{ideal:?}");
    let unseeded = ignored(&["--perception", "images", "--noise-seed", "3"]);
    assert!(unseeded.len() == 1 && unseeded[0].contains("image noise is 0"), "{unseeded:?}");
    let effective = ignored(&[
        "--perception",
        "images",
        "--case",
        "3",
        "--noise",
        "2",
        "--noise-seed",
        "3",
        "--frame-every",
        "5",
        "--calibration-error",
        "10,2",
    ]);
    assert!(effective.is_empty(), "every option acts on case 3 with images: {effective:?}");

    let out = scratch("warnings");
    let output = case_0(&out, &["--noise", "2", "--frame-every", "5"]);
    assert!(output.status.success(), "{}", stderr(&output));
    let text = stderr(&output);
    assert!(text.contains("cservo: warning: --noise is ignored under ideal perception"), "{text}");
    assert!(text.contains("cservo: warning: --frame-every is ignored under ideal perception"), "{text}");
    let summary: Value = serde_json::from_str(&read(&out.join("case0").join("summary.json"))).expect("JSON");
    assert_eq!(summary["conditions"]["noise_sigma"], 0.0, "the summary states the noise applied");
    std::fs::remove_dir_all(&out).expect("clean");
}

#[test]
fn every_option_of_experiment_compare_and_bench_is_documented() {
    let commands = [
        ("experiment", <experiment::Args as clap::Args>::augment_args(clap::Command::new("experiment"))),
        ("compare", <compare::Args as clap::Args>::augment_args(clap::Command::new("compare"))),
        ("bench", <bench::Args as clap::Args>::augment_args(clap::Command::new("bench"))),
    ];
    for (name, command) in commands {
        let mut options = 0;
        for arg in command.get_arguments() {
            let help = arg.get_help().map(|h| h.to_string()).unwrap_or_default();
            assert!(help.len() > 10, "{name} --{}: no help", arg.get_id());
            options += 1;
        }
        let force = command.get_arguments().find(|a| a.get_id() == "force").expect("--force");
        let policy = force.get_help().map(|h| h.to_string()).unwrap_or_default();
        assert!(policy.contains("only when cservo wrote it"), "{name}: {policy}");
        let out = command.get_arguments().find(|a| a.get_id() == "out").expect("--out");
        assert!(out.get_help().is_some_and(|h| h.to_string().contains("refused")), "{name} --out");
        assert!(options >= 3, "{name}: {options} options");
    }
    let help = cservo().args(["experiment", "--help"]).output().expect("cservo runs");
    let help = String::from_utf8_lossy(&help.stdout);
    for option in
        ["--case", "--scenario", "--perception", "--out", "--force", "--frame-every", "--noise-seed", "--quiet"]
    {
        assert!(help.contains(option), "{option} missing from --help");
    }
}

/// `cservo … | true`: stdout is a pipe nobody reads. The work is done, the results are in the
/// files, and the command ends as it would have (no panic, no exit 101).
#[test]
fn a_closed_stdout_is_not_a_crash() {
    let visp = Path::new("/usr/share/visp-images-data/ViSP-images/mbt");
    let out = scratch("pipe");
    let toy = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenarios/toy_fig5.toml");
    let runs: Vec<(&str, Vec<String>, &str)> = vec![
        (
            "experiment",
            ["experiment", "--case", "0", "--perception", "ideal", "--out"].map(String::from).to_vec(),
            "case0/summary.json",
        ),
        (
            "track",
            vec![
                "track".into(),
                "--images".into(),
                visp.join("cube/image%04d.pgm").display().to_string(),
                "--model".into(),
                visp.join("cube.cao").display().to_string(),
                "--camera".into(),
                visp.join("cube.xml").display().to_string(),
                "--init".into(),
                visp.join("cube.0.pos").display().to_string(),
                "--out".into(),
            ],
            "poses.csv",
        ),
        ("campaign", ["campaign", "--poses", "3", "--out"].map(String::from).to_vec(), "summary.json"),
        (
            "toy",
            vec!["toy".into(), "--scenario".into(), toy.display().to_string(), "--out".into()],
            "minimal/summary.json",
        ),
    ];
    for (name, args, result) in runs {
        let dir = out.join(name);
        let mut child = cservo()
            .args(&args)
            .arg(&dir)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("cservo starts");
        // The reader goes away before the command writes its report.
        drop(child.stdout.take());
        let output = child.wait_with_output().expect("cservo ends");
        let text = stderr(&output);
        assert_eq!(output.status.code(), Some(0), "{name}: {text}");
        assert!(!text.contains("panicked") && !text.contains("Broken pipe"), "{name}: {text}");
        assert!(dir.join(result).is_file(), "{name}: its results are written");
    }
    std::fs::remove_dir_all(&out).expect("clean");
}

/// A case that fails (its desired pose out of the gantry's reach) exits with 1, and still leaves
/// its `summary.json` (status failed, the cause) and its row in `cases.md`.
#[test]
fn a_failed_case_still_writes_its_summary_and_its_row() {
    let out = scratch("failed");
    std::fs::create_dir_all(&out).expect("dir");
    let world = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenarios/paper_world.toml");
    let file = out.join("unreachable.toml");
    let text = format!(
        "world = {:?}\ndesired_c_m_o = [0, 0, 3.0, 0, 0, 0]\nperception = \"ideal\"\n",
        world.display().to_string()
    );
    std::fs::write(&file, text).expect("experiment file");
    let run = out.join("run");
    let output = cservo()
        .args(["experiment", "--case", "3", "--scenario"])
        .arg(&file)
        .arg("--out")
        .arg(&run)
        .output()
        .expect("cservo runs");
    assert_eq!(output.status.code(), Some(1), "{}", stderr(&output));
    assert!(stderr(&output).contains("out of the robot's reach"), "{}", stderr(&output));
    let path = run.join("case3").join("summary.json");
    let text = read(&path);
    assert_unique_keys(&path, &text);
    let summary: Value = serde_json::from_str(&text).expect("JSON");
    assert_eq!(summary["status"], "failed");
    assert!(summary["detail"].as_str().is_some_and(|d| d.contains("out of the robot's reach")), "{summary}");
    assert_eq!((summary["iterations"].as_u64(), summary["converged"].as_bool()), (Some(0), Some(false)));
    let cases = read(&run.join("cases.md"));
    assert!(
        cases.lines().nth(2).is_some_and(|row| row.starts_with("| 3 | + joint limits") && row.contains("| failed |")),
        "{cases}"
    );
    std::fs::remove_dir_all(&out).expect("clean");
}
