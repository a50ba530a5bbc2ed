//! `cservo bench`: the speed figures of docs/speed.md, measured in one run on the default scenario:
//! rendering, perception per frame pair (and the edge tracker alone), the law against ViSP's
//! `vpServo::computeControlLaw`, closed-loop iterations per second with images, the edge tracker
//! in the loop against a native ViSP program on the same frames (case 3 and a servoing of the
//! images campaign), the ideal campaign's rate and what its stall criterion saves, and a sample
//! of the images campaign. Wall-clock times on this machine, single thread except the campaigns;
//! the loop also as its thread's on-CPU time, which other work on a shared machine does not
//! inflate.

use super::experiment::{ExperimentError, ExperimentRequest};
use super::run_control;
use crate::campaign::pairs::{Pairs, Shard};
use crate::campaign::pose_set::PoseSet;
use crate::campaign::poses::{random_poses, PoseSampling};
use crate::campaign::run::{campaign_perception, Campaign};
use crate::campaign::servoing::{servo, ServoingSetup};
use crate::campaign::speed::{against_native, without_stall, NativeComparison, StallSavings};
use crate::closed_loop::{LoopError, Method, Perception, PerceptionMode};
use crate::experiment::config::Experiment;
use crate::experiment::run::{run_case, Outputs};
use crate::geometry::Pose;
use crate::record::RunEnd;
use crate::render::scene::SceneRenderer;
use crate::tasks::Case;
use crate::world::robot::Robot;
use crate::world::scenario::Scenario;
use crate::world::scene::Scene;
use nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

/// `cservo bench`: its command-line arguments.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Experiment file (TOML) whose scenario is measured.
    /// (Default: the default experiment, `data/scenarios/experiment_default.toml`, which the
    /// binary carries.)
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Output folder of the measured runs: DIR/case3/{log.jsonl,log_fields.json,summary.json}
    /// (and DIR/case3_native/, case 3 again with its frames kept for the native program),
    /// DIR/campaign/ and DIR/campaign_images/ (the campaigns' files; docs/formats.md), each
    /// campaign's runs again without the stall criterion (DIR/campaign/runs_without_stall.csv,
    /// DIR/campaign_images_without_stall/). It must be new or empty: a folder holding anything is
    /// refused, so two runs are never mixed (see --force).
    #[arg(long, default_value = "out/bench")]
    pub out: PathBuf,
    /// Replace the output of an earlier run in --out: the folder is emptied first, and only when
    /// cservo wrote it (it holds cservo's marker file); any other non-empty folder is refused.
    #[arg(long)]
    pub force: bool,
    /// Worker threads of the measured campaigns, 1 to 256 (default: the machine's cores).
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=super::campaign::MAX_THREADS as i64))]
    pub threads: Option<u16>,
}

/// Runs `cservo bench` and prints its table; the files are checked before `--out` is touched.
pub fn main(args: Args) -> Result<(), String> {
    run_control::catch_signals();
    let scenario = args.scenario.map_or_else(super::experiment::default_scenario, Ok)?;
    let experiment = Experiment::read(&scenario).map_err(|e| e.to_string())?;
    let inputs = [("--scenario", scenario.as_path()), ("its world", &experiment.world_path)];
    run_control::prepare_out(&args.out, args.force, &inputs)?;
    let request = ExperimentRequest {
        cases: vec![],
        scenario,
        perception: None,
        out: args.out,
        frame_every: 1,
        save_streams: false,
        conditions: crate::world::conditions::Conditions::default(),
    };
    let threads = match args.threads {
        Some(n) => usize::from(n),
        None => std::thread::available_parallelism().map_or(1, |n| n.get()).min(super::campaign::MAX_THREADS),
    };
    let table = run(&request, threads).map_err(|e| e.to_string())?;
    super::print_report(&table);
    Ok(())
}

/// Runs the measurements and returns them as a markdown table. A signal stops the measurement
/// running; what was measured before it is in the table, which says it was interrupted.
/// The campaigns run on `threads` worker threads.
pub fn run(request: &ExperimentRequest, threads: usize) -> Result<String, ExperimentError> {
    let experiment = Experiment::read(&request.scenario)?;
    let (scenario, scene) = Scene::load(&experiment.world_path)?;
    let mut table = String::from("| what | measured |\n|---|---|\n");
    let failed = |source| ExperimentError::Loop { case: 3, source };

    // Closed loop, case 3, with image perception: render + perceive + control + robot.
    let mut perception = Perception::new(PerceptionMode::Images, &scenario, &scene, &experiment.perception_settings())
        .map_err(failed)?;
    let dir = request.out.join("case3");
    let (start, cpu_start) = (Instant::now(), thread_cpu_seconds());
    let outputs = Outputs { interrupted: &run_control::interrupted_by, ..Outputs::record(&dir) };
    let run =
        run_case(&experiment, &scenario, &scene, Case::JointLimits, &mut perception, outputs, false).map_err(failed)?;
    let wall = start.elapsed().as_secs_f64();
    if let RunEnd::Interrupted(signal) = &run.facts.end {
        let _ = writeln!(table, "| interrupted by {signal} after {} iterations | not measured |", run.facts.iterations);
        return Ok(table);
    }
    let cpu = cpu_start.zip(thread_cpu_seconds()).map(|(a, b)| b - a);
    let iterations = run.facts.iterations.max(1) as f64;
    let _ = writeln!(
        table,
        "| closed loop with images, case 3 ({} iterations) | {:.0} iterations/s ({:.2} ms per iteration) |",
        run.facts.iterations,
        iterations / wall,
        1e3 * wall / iterations
    );
    if let Some(cpu) = cpu {
        let _ = writeln!(
            table,
            "| the same, on-CPU time of its thread (what a shared machine does not slow down) | {:.0} iterations/s ({:.2} ms per iteration) |",
            iterations / cpu,
            1e3 * cpu / iterations
        );
    }
    if let Some(t) = perception.timings() {
        let per = |s: f64, n: usize| 1e3 * s / n.max(1) as f64;
        let law = run.facts.mean_law_s.unwrap_or(f64::NAN) * iterations;
        let rest = wall - t.render - t.object - t.landmark - law;
        let _ = writeln!(
            table,
            "| rendering both 640×480 views, inside the loop | {:.2} ms per frame pair ({} pairs) |",
            per(t.render, t.frames),
            t.frames
        );
        let _ = writeln!(
            table,
            "| perception per frame pair (edge tracker + landmark) | {:.2} ms |",
            per(t.object, t.frames) + per(t.landmark, t.landmark_frames)
        );
        let _ = writeln!(
            table,
            "| edge tracker alone (eye-in-hand) | {:.2} ms per frame ({} frames) |",
            per(t.object, t.frames),
            t.frames
        );
        let _ = writeln!(
            table,
            "| landmark alone (dots + pose) | {:.2} ms per frame ({} frames) |",
            per(t.landmark, t.landmark_frames),
            t.landmark_frames
        );
        let _ = writeln!(
            table,
            "| the rest of an iteration (robot, true state, records) | {:.2} ms |",
            1e3 * rest / iterations
        );
    }
    let _ = writeln!(
        table,
        "| the law alone (weights + eq 17, m = {} rows) | {:.1} µs per step |",
        6 + 24 + 60 + 6,
        1e6 * run.facts.mean_law_s.unwrap_or(f64::NAN)
    );
    let (median, pairs) = render_alone(&scenario, &scene).map_err(failed)?;
    let _ = writeln!(
        table,
        "| rendering both 640×480 views alone (start pose, nudged; median of {RENDER_ROUNDS} rounds) | {:.2} ms per frame pair ({pairs} pairs) |",
        1e3 * median
    );

    // Case 3 again, its eye-in-hand frames and tracker calls kept (the copies stay out of the
    // loop's figures above), against a native ViSP program on the same frames.
    let mut perception = Perception::new(PerceptionMode::Images, &scenario, &scene, &experiment.perception_settings())
        .map_err(failed)?
        .recording_tracker(RECORDED_FRAMES);
    let dir = request.out.join("case3_native");
    let outputs = Outputs { interrupted: &run_control::interrupted_by, ..Outputs::record(&dir) };
    run_case(&experiment, &scenario, &scene, Case::JointLimits, &mut perception, outputs, false).map_err(failed)?;
    native_rows(&mut table, "case 3 (track; the moving edges restarted from the pose every 10 frames)", &perception)
        .map_err(failed)?;

    // The campaign of §V-F: case 1, free-flying camera, ideal perception, every ordered pair of
    // 100 random poses (9900 runs), all cores.
    let nodes: Vec<Point3<f64>> = scene.object.nodes.iter().map(|n| Point3::from(*n)).collect();
    let camera = scene.eye_in_hand;
    let size = (camera.width, camera.height);
    let setup = ServoingSetup::paper(Method::Weighted(Case::EyeInHandVisibility), &experiment, &scenario);
    let poses = random_poses(100, 1, &nodes, &camera.intrinsics, size, &PoseSampling::default())
        .map_err(|e| ExperimentError::Output { path: "campaign".into(), message: e.to_string() })?;
    let poses = PoseSet { poses, joints: None };
    let campaign = Campaign {
        world: (&scenario, &scene),
        poses: &poses,
        laws: std::slice::from_ref(&setup),
        mode: PerceptionMode::Ideal,
        perception: campaign_perception(experiment.perception_settings().landmark),
        pairs: Campaign::shard_pairs(100, Shard::WHOLE),
        threads,
    };
    let dir = request.out.join("campaign");
    std::fs::create_dir_all(&dir)
        .map_err(|e| ExperimentError::Output { path: dir.display().to_string(), message: e.to_string() })?;
    let csv = dir.join("runs.csv");
    let start = Instant::now();
    let (rows, _) = campaign
        .run(&csv, &|| run_control::interrupted().is_some(), &mut |_| {})
        .map_err(|e| ExperimentError::Output { path: csv.display().to_string(), message: e.to_string() })?;
    let wall = start.elapsed().as_secs_f64();
    if run_control::interrupted().is_some() {
        let _ = writeln!(table, "| campaign interrupted after {} runs | not measured |", rows.len());
        return Ok(table);
    }
    let _ = writeln!(
        table,
        "| campaign, case 1, free-flying camera, ideal perception ({} runs, {threads} threads) | {wall:.2} s ({:.0} runs/s) |",
        rows.len(),
        rows.len() as f64 / wall
    );
    let without = dir.join("runs_without_stall.csv");
    let seconds = without_stall(&campaign, &without, &|| run_control::interrupted().is_some())
        .map_err(|e| ExperimentError::Output { path: without.display().to_string(), message: e.to_string() })?;
    let Some(seconds) = seconds else {
        let _ = writeln!(table, "| the same campaign without the stall criterion | interrupted |");
        return Ok(table);
    };
    let savings = StallSavings::compare((&csv, wall), (&without, seconds))
        .map_err(|message| ExperimentError::Output { path: without.display().to_string(), message })?;
    let window = setup.settings.stall.map_or_else(|| "off".to_owned(), |w| w.window.to_string());
    stall_rows(&mut table, &format!("the ideal campaign (window {window})"), &savings);
    images_servoing_against_native(&experiment, (&scenario, &scene), &poses, &setup, &mut table).map_err(failed)?;
    images_campaign_sample(request, threads, &mut table)?;
    Ok(table)
}

/// Eye-in-hand frames kept for the native program, at most (each 300 kB at 640×480).
const RECORDED_FRAMES: usize = 600;

/// The table's rows of a run's edge tracker against the native program: with the loop's calls,
/// and as ViSP's own loop (a track of each frame from the first pose).
fn native_rows(table: &mut String, what: &str, perception: &Perception) -> Result<(), LoopError> {
    let row = |table: &mut String, how: &str, c: Option<NativeComparison>| {
        let _ = match c {
            Some(c) => writeln!(
                table,
                "| edge tracker, {what}, against a native ViSP program {how} | ours {:.3} ms, native {:.3} ms per frame: {:.2}× ({} frames{}) |",
                1e3 * c.ours_s,
                1e3 * c.native_s,
                c.ratio(),
                c.frames,
                c.failure.map_or_else(String::new, |f| format!("; the native program stopped: {}", f.trim()))
            ),
            None => writeln!(table, "| edge tracker, {what}, against a native ViSP program {how} | not measured (no frame) |"),
        };
    };
    row(table, "making the same calls on the same frames", against_native(perception, false)?);
    row(table, "tracking the same frames from the first pose", against_native(perception, true)?);
    Ok(())
}

/// The first servoing of the images campaign's sample (pose 0 to pose 1), as `cservo campaign
/// --perception images` runs it (the prediction from the command, its velocity bound), its
/// frames kept, against the native program.
fn images_servoing_against_native(
    experiment: &Experiment,
    world: (&Scenario, &Scene),
    poses: &PoseSet,
    ideal: &ServoingSetup,
    table: &mut String,
) -> Result<(), LoopError> {
    let mut setup = ideal.clone();
    setup.predict_from_command = true;
    setup.max_velocity = match super::campaign::IMAGES_MAX_VELOCITY {
        super::campaign::MaxVelocity::Bounded { translation, rotation_deg } => {
            Some((translation, rotation_deg.to_radians()))
        }
        super::campaign::MaxVelocity::Unbounded => None,
    };
    let laws = [setup];
    let campaign = Campaign {
        world,
        poses,
        laws: &laws,
        mode: PerceptionMode::Images,
        perception: campaign_perception(experiment.perception_settings().landmark),
        pairs: 0..1,
        threads: 1,
    };
    let (from, to) = Pairs { poses: poses.poses.len() }.pair(0);
    let mut perception = campaign.perception(0)?.recording_tracker(RECORDED_FRAMES);
    let outcome = servo(
        world.1,
        (&poses.poses[from], None),
        (&poses.poses[to], None),
        &laws[0],
        &mut perception,
        &mut [],
        &|| run_control::interrupted().is_some(),
    )?;
    let what = format!(
        "images campaign, pose {from} to {to} ({} iterations, {:?}; each frame restarted from the prediction)",
        outcome.iterations, outcome.stop_reason
    );
    native_rows(table, &what, &perception)
}

/// Shards of the 9900 pairs; the first is the images campaign's sample (pose 0 to poses 1–20).
const IMAGES_SAMPLE_SHARDS: usize = 495;

/// The images campaign as `cservo campaign --perception images` runs it (edge tracker, the
/// prediction, the velocity bound), on its first shard of [`IMAGES_SAMPLE_SHARDS`]: its wall time,
/// and the time of all 9900 runs at that pace (a projection: the sample's runs are not the
/// whole campaign's mix).
fn images_campaign_sample(
    request: &ExperimentRequest,
    threads: usize,
    table: &mut String,
) -> Result<(), ExperimentError> {
    #[derive(clap::Parser)]
    struct Line {
        #[command(flatten)]
        run: super::campaign::RunArgs,
    }
    let out = request.out.join("campaign_images");
    let shard = format!("0/{IMAGES_SAMPLE_SHARDS}");
    let words = [
        "campaign",
        "--perception",
        "images",
        "--shard",
        &shard,
        "--threads",
        &threads.to_string(),
        // The bench prints its table; the campaign's progress bar would only get in its way.
        "--quiet",
        "--scenario",
        &request.scenario.display().to_string(),
        "--out",
        &out.display().to_string(),
    ]
    .map(str::to_owned);
    let failed = |message: String| ExperimentError::Output { path: out.display().to_string(), message };
    let line = <Line as clap::Parser>::try_parse_from(&words).map_err(|e| failed(e.to_string()))?;
    let start = Instant::now();
    let (summary, _) = super::campaign::run(&line.run).map_err(failed)?;
    let wall = start.elapsed().as_secs_f64();
    let runs: usize = summary.laws.iter().map(|law| law.runs).sum();
    // What ran, as the campaign's own summary names it (its defaults, not restated here).
    let (laws, tracker) = (summary.campaign.laws.join(", "), summary.campaign.tracker);
    let depth =
        summary.campaign.eye_in_hand_depth.as_deref().map_or("grey images".to_owned(), |d| format!("RGB-D ({d})"));
    let fusion = if summary.campaign.object_fusion { ", fusion" } else { "" };
    let (first, end) = summary.pairs_run;
    let last = end.saturating_sub(1);
    match summary.status {
        RunEnd::Completed => {
            let _ = writeln!(
                table,
                "| images campaign, {laws}, {tracker:?} tracker, {depth}{fusion}: pairs {first}–{last} of the {} ({runs} runs, {threads} threads) | {wall:.1} s; all {} at that pace ≈ {:.0} min |",
                summary.campaign.pairs,
                summary.campaign.pairs,
                wall * summary.campaign.pairs as f64 / runs.max(1) as f64 / 60.0
            );
        }
        status => {
            let _ =
                writeln!(table, "| images campaign sample: {} after {runs} runs | not measured |", status.describe());
            return Ok(());
        }
    }
    // The same sample without the stall criterion, beside it.
    let out_without = request.out.join("campaign_images_without_stall");
    let mut words_without = words.to_vec();
    let at = words_without.iter().position(|w| w == "--out").map_or(words_without.len(), |k| k + 1);
    words_without[at] = out_without.display().to_string();
    words_without.extend(["--stall-window".to_owned(), "off".to_owned()]);
    let line = <Line as clap::Parser>::try_parse_from(&words_without).map_err(|e| failed(e.to_string()))?;
    let start = Instant::now();
    let (summary_without, _) = super::campaign::run(&line.run).map_err(failed)?;
    let wall_without = start.elapsed().as_secs_f64();
    if summary_without.status != RunEnd::Completed {
        let _ =
            writeln!(table, "| the same sample without the stall criterion | {} |", summary_without.status.describe());
        return Ok(());
    }
    let savings = StallSavings::compare((&out.join("runs.csv"), wall), (&out_without.join("runs.csv"), wall_without))
        .map_err(failed)?;
    let window = summary.campaign.stall_window.map_or_else(|| "off".to_owned(), |w| w.to_string());
    stall_rows(table, &format!("the images campaign's sample (window {window})"), &savings);
    Ok(())
}

/// The table's rows of what the stall criterion saves on a campaign.
fn stall_rows(table: &mut String, what: &str, s: &StallSavings) {
    let _ = writeln!(
        table,
        "| the stall criterion on {what}: runs stopped as stalled; of them, converging without it | {} of {}; {} |",
        s.stalled, s.runs, s.converged_cut
    );
    let saved = s.iterations_without as f64 - s.iterations_with as f64;
    let _ = writeln!(
        table,
        "| its iterations with the criterion and without it (saved) | {} and {} ({saved:.0}, {:.1} %) |",
        s.iterations_with,
        s.iterations_without,
        100.0 * saved / s.iterations_without.max(1) as f64
    );
    let _ = writeln!(
        table,
        "| its wall time with the criterion and without it (saved) | {:.2} s and {:.2} s ({:.2} s) |",
        s.seconds_with,
        s.seconds_without,
        s.seconds_without - s.seconds_with
    );
}

/// Rounds and frame pairs per round of the rendering measured alone.
const RENDER_ROUNDS: usize = 5;
const RENDER_PAIRS: u32 = 40;

/// The start pose moved a little at frame `frame`, so that frames differ (the render benchmark's
/// poses too).
pub fn nudged(f_m_c0: &Pose, frame: u32) -> Pose {
    let frame = (frame % 100) as f64;
    f_m_c0
        * Pose::from_parts(
            Translation3::new(0.0005 * frame, 0.0, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.002 * frame),
        )
}

/// Both views rendered at the scenario's start pose, nudged: the median over rounds of the
/// seconds per frame pair, and the pairs rendered.
fn render_alone(scenario: &Scenario, scene: &Scene) -> Result<(f64, u32), LoopError> {
    let robot = Robot::new(scenario.q_start(), scenario.robot_settings()).map_err(LoopError::setup)?;
    let f_m_c0 = robot.f_m_c().map_err(LoopError::setup)?;
    let mut renderer = SceneRenderer::new(scene, scenario.render).map_err(LoopError::setup)?;
    let mut rounds = Vec::with_capacity(RENDER_ROUNDS);
    let mut last = None;
    for round in 0..RENDER_ROUNDS as u32 {
        let start = Instant::now();
        for frame in 0..RENDER_PAIRS {
            // As the closed loop renders: over the last pair's buffers.
            let pose = nudged(&f_m_c0, round * RENDER_PAIRS + frame);
            let images = renderer.render_over(&pose, last.take()).map_err(LoopError::setup)?;
            last = Some(std::hint::black_box(images));
        }
        rounds.push(start.elapsed().as_secs_f64() / RENDER_PAIRS as f64);
    }
    rounds.sort_by(f64::total_cmp);
    Ok((rounds[RENDER_ROUNDS / 2], RENDER_ROUNDS as u32 * RENDER_PAIRS))
}

/// Time the calling thread has spent on a processor, in seconds (Linux's scheduler statistics;
/// `None` elsewhere).
fn thread_cpu_seconds() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let nanoseconds: u64 = text.split_whitespace().next()?.parse().ok()?;
    Some(nanoseconds as f64 * 1e-9)
}
