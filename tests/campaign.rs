//! The campaign (§V-F): deterministic whatever the threads and the shards, the visibility
//! constraint keeps the object in view where PBVS alone loses it, the paper's metric as defined,
//! every law on the same pairs, and an interruption keeps whole rows.

use constrained_servo::campaign::pairs::Shard;
use constrained_servo::campaign::pose_set::PoseSet;
use constrained_servo::campaign::poses::{random_poses, PoseSampling};
use constrained_servo::campaign::run::{campaign_perception, Campaign, RunRow};
use constrained_servo::campaign::servoing::ServoingSetup;
use constrained_servo::campaign::summary::{parse_row, summarize, LawSummary};
use constrained_servo::closed_loop::{Method, PerceptionMode};
use constrained_servo::commands::experiment::default_scenario;
use constrained_servo::experiment::config::Experiment;
use constrained_servo::geometry::Pose;
use constrained_servo::tasks::Case;
use constrained_servo::world::scenario::Scenario;
use constrained_servo::world::scene::Scene;
use nalgebra::Point3;
use std::path::{Path, PathBuf};
use std::process::Command;

fn world() -> (Experiment, Scenario, Scene) {
    let experiment = Experiment::read(&default_scenario().expect("the default experiment")).expect("experiment");
    let (scenario, scene) = Scene::load(&experiment.world_path).expect("world");
    (experiment, scenario, scene)
}

fn poses(scene: &Scene, count: usize, seed: u64) -> PoseSet {
    let nodes: Vec<Point3<f64>> = scene.object.nodes.iter().map(|n| Point3::from(*n)).collect();
    let camera = scene.eye_in_hand;
    let poses: Vec<Pose> =
        random_poses(count, seed, &nodes, &camera.intrinsics, (camera.width, camera.height), &PoseSampling::default())
            .expect("poses");
    PoseSet { poses, joints: None }
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("cservo-campaign-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch");
    dir
}

fn run(world: &(Experiment, Scenario, Scene), poses: &PoseSet, law: Method, threads: usize, csv: &Path) -> Vec<RunRow> {
    let (experiment, scenario, scene) = world;
    let setup = ServoingSetup::paper(law, experiment, scenario);
    let campaign = Campaign {
        world: (scenario, scene),
        poses,
        laws: std::slice::from_ref(&setup),
        mode: PerceptionMode::Ideal,
        perception: campaign_perception(experiment.perception_settings().landmark),
        pairs: Campaign::shard_pairs(poses.poses.len(), Shard::WHOLE),
        threads,
    };
    campaign.run(csv, &|| false, &mut |_| {}).expect("campaign").0
}

fn summary_of(csv: &Path, law: &str) -> LawSummary {
    let text = std::fs::read_to_string(csv).expect("runs.csv");
    let rows: Vec<_> = text.lines().skip(1).map(|l| parse_row(l).expect("row")).collect();
    summarize(&[law.to_owned()], &rows).remove(0)
}

#[test]
fn same_seed_same_rows_whatever_the_threads() {
    let world = world();
    let poses = poses(&world.2, 8, 42);
    let dir = scratch("threads");
    let law = Method::Weighted(Case::EyeInHandVisibility);
    let a = run(&world, &poses, law, 1, &dir.join("one.csv"));
    let b = run(&world, &poses, law, 2, &dir.join("two.csv"));
    assert_eq!(a.len(), 56);
    assert_eq!(a, b);
    let (one, two) =
        (std::fs::read(dir.join("one.csv")).expect("csv"), std::fs::read(dir.join("two.csv")).expect("csv"));
    assert_eq!(one, two, "runs.csv is the same file whatever the threads");
}

/// §V-F: with the visibility constraint (the paper's law, no step guard) nearly every run
/// converges and keeps the object in view; PBVS alone loses it in many runs. The paper's metric
/// counts the converged runs with no violation and every weight below 20.
#[test]
fn visibility_keeps_the_object_in_view() {
    let world = world();
    let poses = poses(&world.2, 12, 5);
    let dir = scratch("visibility");
    run(&world, &poses, Method::Weighted(Case::EyeInHandVisibility), 2, &dir.join("with.csv"));
    run(&world, &poses, Method::Weighted(Case::Pbvs), 2, &dir.join("without.csv"));
    let with = summary_of(&dir.join("with.csv"), "case1");
    let without = summary_of(&dir.join("without.csv"), "case0");
    eprintln!("with visibility: {with:?}\nPBVS alone: {without:?}");
    assert_eq!(with.runs, 132);
    assert!(with.runs_converged as f64 >= 0.9 * with.runs as f64, "converged {}", with.runs_converged);
    assert!(with.runs_violating_eye_in_hand * 10 <= with.runs, "{} runs lost a node", with.runs_violating_eye_in_hand);
    assert!(without.runs_violating_eye_in_hand > 2 * with.runs_violating_eye_in_hand.max(1));
    assert!(with.paper_metric <= with.runs_converged);
    let text = std::fs::read_to_string(dir.join("with.csv")).expect("csv");
    let expected = text
        .lines()
        .skip(1)
        .map(|l| parse_row(l).expect("row"))
        .filter(|r| r.converged && r.violations == [0, 0, 0] && r.max_weight < 20.0)
        .count();
    assert_eq!(with.paper_metric, expected);
    // Every run that stopped short says how, in the last column; a converged one says nothing.
    let text = std::fs::read_to_string(dir.join("without.csv")).expect("csv");
    assert!(text.lines().next().is_some_and(|header| header.ends_with(",detail")));
    let mut stopped = 0;
    for line in text.lines().skip(1) {
        let detail = line.splitn(15, ',').nth(14).expect("15 fields");
        if line.contains(",converged,") {
            assert_eq!(detail, "", "{line}");
        } else {
            stopped += 1;
            assert!(detail.starts_with("\"eye-in-hand lost at iteration "), "{line}");
            assert!(detail.contains("outside the image"), "{line}");
        }
    }
    assert_eq!(stopped, without.runs - without.runs_converged);
    assert!(stopped > 0);
}

fn cservo(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_cservo")).args(args).output().expect("cservo runs")
}

/// `--shard K/N` deals out the pairs; `campaign merge` of three shards gives the same runs.csv
/// and summary.json as one run, to the byte; every law runs on the same pairs (poses on the
/// gantry), and `--pair I,J` runs one of them again from poses.csv with its record.
#[test]
fn three_shards_merge_to_the_single_run() {
    let dir = scratch("shards");
    let path = |name: &str| dir.join(name).display().to_string();
    let common = ["campaign", "--poses", "5", "--law", "case1,case3,visp_pbvs", "--seed", "3"];
    for k in 0..3 {
        let shard = format!("{k}/3");
        let out = path(&format!("shard{k}"));
        let mut args = common.to_vec();
        args.extend(["--shard", &shard, "--out", &out]);
        let output = cservo(&args);
        assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    }
    let single = path("single");
    let mut args = common.to_vec();
    args.extend(["--out", &single]);
    assert!(cservo(&args).status.success());
    let merged = path("merged");
    let output = cservo(&["campaign", "merge", &path("shard0"), &path("shard1"), &path("shard2"), "--out", &merged]);
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    for file in ["runs.csv", "summary.json", "poses.csv"] {
        let a = std::fs::read(dir.join("single").join(file)).expect(file);
        let b = std::fs::read(dir.join("merged").join(file)).expect(file);
        assert!(a == b, "{file} differs between the single run and the merge");
    }
    let text = std::fs::read_to_string(dir.join("single").join("runs.csv")).expect("runs.csv");
    let rows: Vec<_> = text.lines().skip(1).map(|l| parse_row(l).expect("row")).collect();
    assert_eq!(rows.len(), 3 * 20);
    for law in ["case1", "case3", "visp_pbvs"] {
        let pairs: Vec<(usize, usize)> = rows.iter().filter(|r| r.law == law).map(|r| (r.from, r.to)).collect();
        assert_eq!(pairs.len(), 20, "{law} runs on every pair");
    }
    let poses_csv = std::fs::read_to_string(dir.join("single").join("poses.csv")).expect("poses.csv");
    assert!(poses_csv.starts_with("index,tx,ty,tz,tux,tuy,tuz,q1,"), "gantry poses keep their joints");
    // A missing shard is refused.
    let output = cservo(&["campaign", "merge", &path("shard0"), &path("shard2"), "--out", &path("partial")]);
    assert!(!output.status.success() && String::from_utf8_lossy(&output.stderr).contains("missing"));
    // One pair again, from the poses file.
    let again = path("again");
    let poses_file = dir.join("single").join("poses.csv").display().to_string();
    let output = cservo(&["campaign", "--poses-file", &poses_file, "--law", "case3", "--pair", "3,1", "--out", &again]);
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let line = std::fs::read_to_string(dir.join("again").join("runs.csv")).expect("runs.csv");
    let first = rows.iter().find(|r| r.law == "case3" && (r.from, r.to) == (3, 1)).expect("pair 3,1");
    let rerun = parse_row(line.lines().nth(1).expect("one row")).expect("row");
    assert_eq!((rerun.iterations, rerun.converged), (first.iterations, first.converged));
    assert!(dir.join("again").join("case3").join("log.jsonl").is_file());
}

#[test]
fn sigint_keeps_whole_rows_and_says_interrupted() {
    for (signal, code) in [("-INT", 130), ("-TERM", 143)] {
        let out = scratch(&format!("signal{signal}"));
        let mut child = Command::new(env!("CARGO_BIN_EXE_cservo"))
            .args(["campaign", "--poses", "150", "--force", "--out"])
            .arg(&out)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .expect("start cservo campaign");
        // The signal goes once a run has ended: the handlers are set before runs.csv is
        // created, so a loaded machine cannot deliver it before them (a fixed delay could).
        let runs_csv = out.join("runs.csv");
        let started = std::time::Instant::now();
        while std::fs::read_to_string(&runs_csv).map_or(true, |t| t.lines().count() < 2) {
            assert!(started.elapsed().as_secs() < 120, "no run ended in 120 s");
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        let sent = Command::new("kill").args([signal, &child.id().to_string()]).status().expect("kill");
        assert!(sent.success());
        let status = child.wait().expect("wait");
        assert_eq!(status.code(), Some(code), "{signal}");
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary.json"))
                .expect("JSON");
        assert_eq!(summary["status"], "interrupted");
        let runs = summary["laws"][0]["runs"].as_u64().expect("runs");
        assert!(runs > 0 && runs < 150 * 149, "{runs} runs kept");
        let text = std::fs::read_to_string(out.join("runs.csv")).expect("runs.csv");
        let rows: Vec<_> = text.lines().skip(1).map(|l| parse_row(l).expect("a whole row")).collect();
        assert_eq!(rows.len() as u64, runs, "one row per finished run");
        assert!(rows.windows(2).all(|w| (w[0].from, w[0].to) < (w[1].from, w[1].to)), "in pair order");
    }
}

/// Images (this project's additions): on the 12 pairs of 4 poses (seed 1), the edge tracker
/// started each frame from the pose the applied camera twist predicts converges on more pairs
/// than the tracker following the last frame's edges (measured: 7 against 4), every converged
/// run within 1 cm and 1° of the goal in truth and with every node in the image.
#[test]
fn prediction_from_the_command_keeps_the_tracker_on_more_pairs() {
    let world = world();
    let (experiment, scenario, scene) = &world;
    let poses = poses(scene, 4, 1);
    let mut converged = Vec::new();
    for predict in [false, true] {
        let mut setup = ServoingSetup::paper(Method::Weighted(Case::EyeInHandVisibility), experiment, scenario);
        setup.predict_from_command = predict;
        let campaign = Campaign {
            world: (scenario, scene),
            poses: &poses,
            laws: std::slice::from_ref(&setup),
            mode: PerceptionMode::Images,
            perception: campaign_perception(experiment.perception_settings().landmark),
            pairs: Campaign::shard_pairs(poses.poses.len(), Shard::WHOLE),
            threads: 2,
        };
        let csv = scratch(&format!("images-{predict}")).join("runs.csv");
        let rows = campaign.run(&csv, &|| false, &mut |_| {}).expect("campaign").0;
        assert_eq!(rows.len(), 12);
        for row in rows.iter().filter(|r| r.outcome.converged()) {
            let o = &row.outcome;
            assert!(o.translation_error < 0.01 && o.rotation_error < 1f64.to_radians(), "{row:?}");
            assert_eq!(o.violations, 0, "{row:?}");
        }
        eprintln!("prediction {predict}: {:?}", rows.iter().map(|r| r.outcome.stop_reason).collect::<Vec<_>>());
        converged.push(rows.iter().filter(|r| r.outcome.converged()).count());
    }
    assert!(converged[1] > converged[0], "converged without / with prediction: {converged:?}");
}

/// The images campaign on the 12 pairs of 4 poses (seed 1) with `settings`, into `out`: its
/// summary's `campaign` entry and, per run, whether it converged, its true final error (m, rad)
/// and its eye-in-hand violations.
fn images_campaign(out: &Path, settings: &[&str]) -> (serde_json::Value, Vec<(bool, f64, f64, usize)>) {
    let out_arg = out.display().to_string();
    let mut args = vec!["campaign", "--poses", "4", "--perception", "images", "--threads", "2", "--out", &out_arg];
    args.extend_from_slice(settings);
    let output = cservo(&args);
    assert!(output.status.success(), "{settings:?}: {}", String::from_utf8_lossy(&output.stderr));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary")).expect("json");
    let text = std::fs::read_to_string(out.join("runs.csv")).expect("runs.csv");
    let runs = text
        .lines()
        .skip(1)
        .map(|line| {
            let row = parse_row(line).expect("row");
            let fields: Vec<&str> = line.splitn(15, ',').collect();
            (row.converged, fields[7].parse().expect("m"), fields[8].parse().expect("rad"), row.violations[0])
        })
        .collect::<Vec<_>>();
    assert_eq!(runs.len(), 12, "{settings:?}");
    (summary["campaign"].clone(), runs)
}

/// `--tracker hybrid` (this project's addition): ViSP's edge + KLT tracker on the speckled
/// object, on the same 12 pairs of 4 poses (seed 1) as the test above: more pairs converge than
/// with the edge tracker (measured: 10 of 12 against 6, both with the prediction), 8 of them
/// within the 5 mm and 0.5° of the goal in truth (the two others, both ending at pose 1,
/// a nearly head-on view, 7–8 mm and 0.7°), none with a visibility violation. With the object's
/// pose fused over frames (`--object-fusion on`, ours too), all 12 converge (measured: 10 within
/// 5 mm and 0.5°; the two others, ending at pose 1, 6–7 mm and 0.6–0.9°).
#[test]
fn hybrid_tracker_converges_on_more_pairs() {
    let dir = scratch("hybrid");
    let converged_within = |tracker: &str, fusion: &str| {
        let out = dir.join(format!("{tracker}-{fusion}"));
        let settings = ["--tracker", tracker, "--object-fusion", fusion, "--eye-in-hand-depth", "off"];
        let (campaign, runs) = images_campaign(&out, &settings);
        assert_eq!(campaign["tracker"], tracker);
        assert_eq!(campaign["object_fusion"], fusion == "on");
        let mut counts = (0, 0);
        for &(converged, metres, radians, violations) in &runs {
            assert_eq!(violations, 0, "a visibility violation: {tracker}, fusion {fusion}");
            if converged {
                counts.0 += 1;
                counts.1 += usize::from(metres < 0.005 && radians < 0.5f64.to_radians());
            }
        }
        eprintln!("{tracker}, fusion {fusion}: {} of 12 converged, {} within 5 mm and 0.5°", counts.0, counts.1);
        counts
    };
    let (edge, hybrid) = (converged_within("edge", "off"), converged_within("hybrid", "off"));
    assert!(hybrid.0 > edge.0, "converged: hybrid {hybrid:?}, edge {edge:?}");
    assert!(hybrid.1 >= 8, "hybrid: {hybrid:?}");
    let fused = converged_within("hybrid", "on");
    assert_eq!(fused.0, 12, "hybrid with fusion: {fused:?}");
    assert!(fused.1 > hybrid.1, "within 5 mm and 0.5°: fused {fused:?}, hybrid {hybrid:?}");
}

/// The images campaign's default (this project's addition): the RGB-D eye-in-hand camera
/// (depth-normal features beside the edges, sampled as `--depth-steps` and `--depth-edges`
/// default) with the object's pose fused over frames. On the 12 pairs of 4 poses (seed 1), every
/// run converges with no violation (measured: the worst ends 1.24 mm and 0.13° from its goal in
/// truth; 1.02 mm and 0.10° with ViSP's castel sampling and the file's edges); the same fusion on
/// grey images alone also converges on all 12, less closely (worst 3.19 mm, 0.25°: 2.6× and
/// 2.0×), and the paper's camera and measurement (grey images, no fusion) on 6.
#[test]
fn the_rgbd_default_converges_closest() {
    let dir = scratch("rgbd");
    let worst = |runs: &[(bool, f64, f64, usize)]| {
        runs.iter().fold((0.0f64, 0.0f64), |(m, r), &(_, metres, radians, _)| (m.max(metres), r.max(radians)))
    };
    let (campaign, rgbd) = images_campaign(&dir.join("default"), &[]);
    assert_eq!(campaign["eye_in_hand_depth"], "normal", "{campaign}");
    assert_eq!(campaign["object_fusion"], true, "{campaign}");
    assert!(rgbd.iter().all(|&(converged, _, _, violations)| converged && violations == 0), "{rgbd:?}");
    let (metres, radians) = worst(&rgbd);
    assert!(metres < 1.5e-3 && radians < 0.15f64.to_radians(), "RGB-D worst {metres} m, {radians} rad");
    let (campaign, grey) = images_campaign(&dir.join("grey"), &["--eye-in-hand-depth", "off"]);
    assert!(campaign["eye_in_hand_depth"].is_null(), "{campaign}");
    assert!(grey.iter().all(|&(converged, _, _, _)| converged), "{grey:?}");
    let (grey_metres, grey_radians) = worst(&grey);
    assert!(
        grey_metres > 1.5 * metres && grey_radians > 1.5 * radians,
        "grey worst {grey_metres} m, {grey_radians} rad"
    );
    let (_, paper) = images_campaign(&dir.join("paper"), &["--eye-in-hand-depth", "off", "--object-fusion", "off"]);
    let converged = paper.iter().filter(|r| r.0).count();
    assert!(converged <= 8, "the paper's measurement converges on {converged} of 12");
}

/// A copy of shard `from` as `to`, its `runs.csv` and `summary.json` passed through `edit`.
fn tampered(
    from: &Path,
    to: &Path,
    edit_rows: impl Fn(&mut Vec<String>),
    edit_summary: impl Fn(&mut serde_json::Value),
) {
    std::fs::create_dir_all(to).expect("dir");
    for entry in std::fs::read_dir(from).expect("shard") {
        let path = entry.expect("entry").path();
        std::fs::copy(&path, to.join(path.file_name().expect("name"))).expect("copy");
    }
    let text = std::fs::read_to_string(from.join("runs.csv")).expect("runs.csv");
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    edit_rows(&mut lines);
    std::fs::write(to.join("runs.csv"), lines.join("\n") + "\n").expect("runs.csv");
    let text = std::fs::read_to_string(from.join("summary.json")).expect("summary.json");
    let mut summary: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    edit_summary(&mut summary);
    std::fs::write(to.join("summary.json"), summary.to_string()).expect("summary.json");
}

/// `campaign merge` proves what it merges: a shard whose rows are not the pairs its summary
/// claims (a row lost, one twice, i and j swapped) is refused, as an interrupted one is unless
/// `--partial`, which lists the pairs missing; nothing is written before every shard is read.
#[test]
fn merge_refuses_shards_that_are_not_what_they_claim() {
    let dir = scratch("tamper");
    let shard = |k: usize| dir.join(format!("shard{k}"));
    for k in 0..2 {
        let (spec, out) = (format!("{k}/2"), shard(k).display().to_string());
        let output = cservo(&["campaign", "--poses", "5", "--seed", "4", "--shard", &spec, "--out", &out]);
        assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    }
    let keep = |_: &mut serde_json::Value| {};
    type Edit = Box<dyn Fn(&mut Vec<String>)>;
    let cases: [(&str, Edit, &str); 3] = [
        ("lost", Box::new(|rows| drop(rows.pop())), "1 of its 10 runs are not in runs.csv"),
        ("twice", Box::new(|rows| rows.push(rows[3].clone())), "appears twice"),
        (
            "swapped",
            Box::new(|rows| {
                // (3, 0) is of this shard, (0, 3) of the other.
                let mut fields: Vec<String> = rows[3].split(',').map(str::to_owned).collect();
                assert_eq!((fields[2].as_str(), fields[3].as_str()), ("3", "0"));
                fields.swap(2, 3);
                rows[3] = fields.join(",");
            }),
            "outside the pairs [10, 20) its summary claims",
        ),
    ];
    let merged = dir.join("merged");
    let shown = |p: &Path| p.display().to_string();
    for (name, edit, needle) in cases {
        let bad = dir.join(name);
        tampered(&shard(1), &bad, edit, keep);
        let output = cservo(&["campaign", "merge", &shown(&shard(0)), &shown(&bad), "--out", &shown(&merged)]);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(output.status.code() == Some(1) && stderr.contains(needle), "{name}: {stderr}");
        assert!(!merged.exists(), "{name}: nothing written");
    }
    // Stopped by a signal with 4 of its 10 runs: refused, or merged with --partial and said so.
    let stopped = dir.join("stopped");
    let interrupted = |s: &mut serde_json::Value| {
        s["status"] = "interrupted".into();
        s["detail"] = "SIGTERM".into();
    };
    tampered(&shard(1), &stopped, |rows| rows.truncate(5), interrupted);
    let args = ["campaign", "merge", &shown(&shard(0)), &shown(&stopped), "--out", &shown(&merged)];
    let output = cservo(&args);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("interrupted (SIGTERM) (6 runs missing)") && stderr.contains("--partial"), "{stderr}");
    assert!(cservo(&[&args[..], &["--partial"]].concat()).status.success());
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(merged.join("summary.json")).expect("summary")).expect("JSON");
    assert_eq!(summary["status"], "interrupted");
    assert_eq!(summary["missing_pairs"]["case1"], serde_json::json!([[14, 20]]));
    assert_eq!(
        summary["laws"][0]["runs"].as_u64().map(|r| r + summary["laws"][0]["outside_workspace"].as_u64().unwrap_or(0)),
        Some(14)
    );
    // Without a shard, --partial merges what there is and names the gap.
    let alone = dir.join("alone");
    assert!(cservo(&["campaign", "merge", &shown(&shard(0)), "--partial", "--out", &shown(&alone)]).status.success());
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(alone.join("summary.json")).expect("summary")).expect("JSON");
    assert_eq!(summary["missing_pairs"]["case1"], serde_json::json!([[10, 20]]));
    assert!(summary["detail"].as_str().is_some_and(|d| d.contains("no shard holds pairs [10, 20)")));
}
