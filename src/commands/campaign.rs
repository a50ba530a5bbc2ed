//! `cservo campaign`: the Monte-Carlo campaign of §V-F as a benchmark of constrained laws: every
//! law asked for, on every ordered pair of N poses, in parallel, or a shard of them
//! (`campaign merge` puts shards together).
//!
//! | what | where |
//! |---|---|
//! | the pairs, lazily, and shards | [`crate::campaign::pairs`] |
//! | the laws and their plants | [`crate::campaign::laws`] |
//! | the poses and `poses.csv` | [`crate::campaign::poses`], [`crate::campaign::pose_set`] |
//! | one servoing through the loop | [`crate::campaign::servoing::servo`] |
//! | the runs, written as they end | [`crate::campaign::run::Campaign::run`] |
//! | the figures per law, the paper's metric | [`crate::campaign::summary`] |
//! | `summary.json`, `campaign.md`, histograms | [`crate::campaign::output`] |
//! | `campaign merge`, its checks | [`crate::campaign::merge`] |

use super::run_control::{self, RunEnd};
use crate::campaign::laws::{gain_numbers, parse_gain, parse_laws, plant_of, PlantKind};
use crate::campaign::merge::read_shards;
use crate::campaign::output::{summarize_lines, write_json, write_summary, CampaignSpec, CampaignSummary};
use crate::campaign::pairs::{Pairs, Shard};
use crate::campaign::pose_set::{read_pose_set, sample_on_gantry, write_poses_csv, PoseSet};
use crate::campaign::poses::{random_poses, PoseSampling, MAX_POSES};
use crate::campaign::run::{campaign_perception, read_rows, Campaign, RunRow};
use crate::campaign::servoing::ServoingSetup;
use crate::closed_loop::observers::{progress_bar, Records};
use crate::closed_loop::{HybridSettings, Method, PerceptionMode, PerceptionSettings};
use crate::control::Gain;
use crate::experiment::config::Experiment;
use crate::perception::model_tracking::TrackerKind;
use crate::world::scene::Scene;
use nalgebra::Point3;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Most worker threads of `--threads`: more than the cores only share them.
pub const MAX_THREADS: usize = 256;

/// `cservo campaign`: its command-line arguments.
#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct Args {
    #[command(subcommand)]
    pub merge: Option<CampaignCommand>,
    #[command(flatten)]
    pub run: RunArgs,
}

#[derive(Debug, clap::Subcommand)]
pub enum CampaignCommand {
    /// Put the shards of one campaign together: the same runs.csv and summary.json as one run.
    Merge {
        /// The shards' output folders.
        #[arg(required = true)]
        shards: Vec<PathBuf>,
        /// Output folder of the merged campaign.
        #[arg(long)]
        out: PathBuf,
        /// Replace an earlier output of cservo in --out (never a shard's folder).
        #[arg(long)]
        force: bool,
        /// Merge interrupted shards, or shards that leave pairs out: the merged summary lists
        /// the pairs with no run (`missing_pairs`). Without it, each shard must have completed
        /// and the shards must cover every pair.
        #[arg(long)]
        partial: bool,
    },
}

/// The arguments of a campaign run.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// The laws, all on the same pairs: `all`, or names separated by commas: case0, case1,
    /// case2, case3 (the weighted law of §V's cases), visp_pbvs, visp_pbvs_joint_limits,
    /// visp_pbvs_points, damped_qp (the references of `cservo compare`). Cases 0, 1, visp_pbvs
    /// and visp_pbvs_points move a free-flying camera (§V-F); the others the gantry.
    #[arg(long, default_value = "case1", value_parser = parse_laws)]
    pub law: std::vec::Vec<Method>,
    /// The gain of the weighted law (case0…case3): a constant λ, or eq 50's λ0,λ∞,λ'0 (default
    /// 1,0.1,0.5, the paper's). vpServo's tasks and the QP keep λ = 1.
    #[arg(long, value_parser = parse_gain)]
    pub gain: Option<Gain>,
    /// Number of random poses (N(N−1) runs per law), 2 to 1000 (default 100).
    #[arg(long, value_parser = clap::value_parser!(u64).range(2..=MAX_POSES as u64))]
    pub poses: Option<u64>,
    /// A file of cMo poses instead of random ones: a campaign's own poses.csv, or one
    /// `tx,ty,tz,tux,tuy,tuz` (metres, radians) per line.
    #[arg(long)]
    pub poses_file: Option<PathBuf>,
    /// Seed of the random poses.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Where random poses are drawn: `object`, around the object as §V-F does; `gantry`, where
    /// the gantry reaches them with the object and the landmark in view. Default: gantry when
    /// a law runs on the gantry, else object.
    #[arg(long, value_enum)]
    pub poses_from: Option<PosesFrom>,
    /// `images`: render the eye-in-hand (and eye-to-hand) views and measure with ViSP's
    /// trackers (about a thousand times slower than `ideal`: use a few poses).
    #[arg(long, value_enum, default_value = "ideal")]
    pub perception: PerceptionMode,
    /// This project's addition, not the paper's: scale each command so that no constrained
    /// feature moves toward its bound by more than this fraction of its margin band in one
    /// period, to first order (`control::step_guard`). Off by default: the paper's law, eq 17.
    #[arg(long, value_name = "FRACTION")]
    pub step_guard: Option<f64>,
    /// This project's addition, not the paper's: bound the free-flying camera's speed to V m/s
    /// and W °/s, the twist scaled as a whole (direction kept), as a real robot is bounded;
    /// `none` for no bound. Default with images: 0.2,40.1 (0.2 m/s and 0.7 rad/s, vpRobot's
    /// defaults and the world's gantry); with ideal: none, §V-F's camera. summary.json states it in
    /// m/s and rad/s.
    #[arg(long, value_name = "V,W|none", value_parser = parse_max_velocity)]
    pub max_velocity: Option<MaxVelocity>,
    /// This project's addition, not the paper's: with images, the edge tracker starts each frame
    /// from its last pose moved by the commanded camera twist (c'Mo = exp(v dt)⁻¹ cMo), as a
    /// tracker on a robot reading its own velocity would. Default: on with images (no effect
    /// with ideal).
    #[arg(long, value_enum, value_name = "on|off")]
    pub tracker_prediction: Option<Switch>,
    /// This project's addition, not the paper's: with images, the object's pose fused over the
    /// frames (its covariance-weighted mean in the odometry frame: the object stands still and
    /// the camera's pose is the robot's odometry, exact in this simulation), one frame each time
    /// the camera has moved 1 cm or 1° (a view's bias is not fused again and again), each
    /// weighed as its bias is large (its covariance scaled by its own rotation deviation); each
    /// frame's tracker starts from it, in place of `--tracker-prediction`'s, and the law reads
    /// it. Default: on with images (with the RGB-D camera of --eye-in-hand-depth, the
    /// configuration that measured best on §V-F's campaign); `off` for the paper's measurement.
    #[arg(long, value_enum, value_name = "on|off")]
    pub object_fusion: Option<Switch>,
    /// The eye-in-hand tracker with images: `edge`, ViSP's edge tracker on the uniform faces of
    /// §V's figures; `hybrid` (this project's addition), ViSP's edge + KLT tracker with faces
    /// tracked to 85°/88° from their normal, the object rendered with speckles for KLT to follow
    /// (`render.object_texture`).
    #[arg(long, value_enum, default_value = "edge")]
    pub tracker: TrackerKind,
    #[command(flatten)]
    pub depth: super::rgbd::DepthArgs,
    /// Iteration limit of each servoing.
    #[arg(long, default_value_t = 3000, value_parser = clap::value_parser!(u64).range(1..=100_000))]
    pub max_iterations: u64,
    #[command(flatten)]
    pub stall: super::stall::StallArgs,
    /// Run only shard K of N (0 ≤ K < N) of the pairs; read from SLURM_ARRAY_TASK_ID and
    /// SLURM_ARRAY_TASK_COUNT (minus SLURM_ARRAY_TASK_MIN) when not given in an array job.
    #[arg(long, value_name = "K/N", value_parser = Shard::parse)]
    pub shard: Option<Shard>,
    /// Run only the pair from pose I to pose J, with its log.jsonl (e.g. with --poses-file of
    /// an earlier campaign's poses.csv).
    #[arg(long, value_name = "I,J", value_parser = parse_pair)]
    pub pair: Option<(usize, usize)>,
    /// Worker threads, 1 to 256 (default: the machine's cores); never more than the pairs run.
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=MAX_THREADS as i64))]
    pub threads: Option<u16>,
    /// Experiment file whose world (object, cameras, gantry) and constraint settings are used.
    /// (Default: the default experiment, `data/scenarios/experiment_default.toml`, which the
    /// binary carries.)
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Output folder: DIR/runs.csv, DIR/poses.csv, DIR/summary.json, DIR/campaign.md,
    /// DIR/timing.json, histograms.
    #[arg(long, default_value = "out/campaign")]
    pub out: PathBuf,
    /// Replace an earlier output of cservo in --out (a folder cservo did not write is never
    /// emptied).
    #[arg(long)]
    pub force: bool,
    /// No progress bar on stderr (it is drawn only when stderr is a terminal anyway).
    #[arg(long)]
    pub quiet: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Switch {
    On,
    Off,
}

/// `--max-velocity`: a bound (m/s, °/s), or none.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MaxVelocity {
    Bounded { translation: f64, rotation_deg: f64 },
    Unbounded,
}

/// The camera speed bound of an images campaign by default: vpRobot's default 0.2 m/s and
/// 0.7 rad/s, the world's gantry's joint speeds.
pub const IMAGES_MAX_VELOCITY: MaxVelocity = MaxVelocity::Bounded { translation: 0.2, rotation_deg: 40.107 };

fn parse_max_velocity(text: &str) -> Result<MaxVelocity, String> {
    if text.trim() == "none" {
        return Ok(MaxVelocity::Unbounded);
    }
    let numbers = crate::input::comma_separated::<f64>(text, |v| v.is_finite() && *v > 0.0)
        .ok_or_else(|| format!("`{text}`: expected two positive speeds V,W (m/s, °/s) or `none`"))?;
    match numbers.as_slice() {
        [translation, rotation_deg] => {
            Ok(MaxVelocity::Bounded { translation: *translation, rotation_deg: *rotation_deg })
        }
        _ => Err(format!("`{text}`: expected two speeds V,W (m/s, °/s) or `none`")),
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum PosesFrom {
    Object,
    Gantry,
}

fn parse_pair(text: &str) -> Result<(usize, usize), String> {
    let (i, j) = text.split_once(',').ok_or_else(|| format!("`{text}`: expected I,J"))?;
    let index = |s: &str| s.trim().parse::<usize>().map_err(|_| format!("`{text}`: `{s}` is not a pose index"));
    let (i, j) = (index(i)?, index(j)?);
    if i == j {
        return Err(format!("`{text}`: a pair needs two different poses"));
    }
    Ok((i, j))
}

/// Runs `cservo campaign` (or `campaign merge`) and prints its table.
pub fn main(args: Args) -> Result<(), String> {
    if let Some(CampaignCommand::Merge { shards, out, force, partial }) = args.merge {
        // Every shard is read and checked before --out is touched.
        let merged = read_shards(&shards, partial)?;
        let inputs: Vec<(&str, &Path)> = shards.iter().map(|dir| ("shard", dir.as_path())).collect();
        run_control::prepare_out(&out, force, &inputs)?;
        let text = merged.write(&out)?;
        super::print_report(&text);
        return Ok(());
    }
    run_control::catch_signals();
    let (summary, text) = run(&args.run)?;
    super::print_report(&format!("{text}{}\n", args.run.out.join("summary.json").display()));
    if let RunEnd::Failed(message) = summary.status {
        return Err(message);
    }
    Ok(())
}

/// Runs the campaign into `args.out`; a signal stops it early, keeping the runs that ended.
pub fn run(args: &RunArgs) -> Result<(CampaignSummary, String), String> {
    let scenario_path = args.scenario.clone().map_or_else(super::experiment::default_scenario, Ok)?;
    let experiment = Experiment::read(&scenario_path).map_err(|e| e.to_string())?;
    let (mut scenario, scene) = Scene::load(&experiment.world_path).map_err(|e| e.to_string())?;
    let hybrid = args.tracker == TrackerKind::Hybrid && args.perception == PerceptionMode::Images;
    if hybrid {
        scenario.render.object_texture = true;
    }
    if let Some(f) = args.step_guard {
        if !(f > 0.0 && f <= 1.0) {
            return Err(format!("--step-guard {f}: expected a fraction in (0, 1]"));
        }
    }
    let shard = match args.shard {
        Some(shard) => shard,
        None => Shard::from_slurm(|name| std::env::var(name).ok())?.unwrap_or(Shard::WHOLE),
    };
    let threads = match args.threads {
        Some(n) => usize::from(n),
        None => std::thread::available_parallelism().map_or(1, |n| n.get()).min(MAX_THREADS),
    };
    warn_unused(args);
    let images = args.perception == PerceptionMode::Images;
    let bound = args.max_velocity.unwrap_or(if images { IMAGES_MAX_VELOCITY } else { MaxVelocity::Unbounded });
    // m/s and rad/s, as the plant takes it and summary.json states it.
    let max_velocity = match bound {
        MaxVelocity::Bounded { translation, rotation_deg } => Some((translation, rotation_deg.to_radians())),
        MaxVelocity::Unbounded => None,
    };
    let tracker_prediction = images && args.tracker_prediction.unwrap_or(Switch::On) == Switch::On;
    let object_fusion = images && args.object_fusion.unwrap_or(Switch::On) == Switch::On;
    let rgbd = args.depth.settings(images, hybrid)?;
    let gantry = args.law.iter().any(|&m| plant_of(m) == PlantKind::Gantry);
    let poses_from = args.poses_from.unwrap_or(if gantry { PosesFrom::Gantry } else { PosesFrom::Object });

    let nodes: Vec<Point3<f64>> = scene.object.nodes.iter().map(|n| Point3::from(*n)).collect();
    let camera = scene.eye_in_hand;
    let count = args.poses.unwrap_or(100) as usize;
    let poses = match (&args.poses_file, poses_from) {
        (Some(path), _) => read_pose_set(path, &nodes).map_err(|e| e.to_string())?,
        (None, PosesFrom::Object) => PoseSet {
            poses: random_poses(
                count,
                args.seed,
                &nodes,
                &camera.intrinsics,
                (camera.width, camera.height),
                &PoseSampling::default(),
            )
            .map_err(|e| e.to_string())?,
            joints: None,
        },
        (None, PosesFrom::Gantry) => sample_on_gantry(
            count,
            args.seed,
            &scene,
            &scenario.robot_settings().experiment_limits,
            &experiment.task_settings(),
        )?,
    };

    let setups: Vec<ServoingSetup> = args
        .law
        .iter()
        .map(|&method| {
            let mut setup = ServoingSetup::paper(method, &experiment, &scenario);
            if let Some(gain) = args.gain {
                setup.controller.gain = gain;
            }
            setup.settings.step_guard = args.step_guard;
            setup.max_velocity = max_velocity;
            setup.predict_from_command = tracker_prediction;
            setup.settings.max_iterations = args.max_iterations as usize;
            setup.settings.stall = args.stall.settings();
            setup
        })
        .collect();
    let all_pairs = Pairs { poses: poses.poses.len() };
    let pairs = match args.pair {
        Some((i, j)) => {
            let p = all_pairs.index(i, j).ok_or_else(|| {
                format!("--pair {i},{j}: the campaign has poses 0 to {}", poses.poses.len().saturating_sub(1))
            })?;
            p..p + 1
        }
        None => Campaign::shard_pairs(poses.poses.len(), shard),
    };
    let gain = setups.first().map(|s| gain_numbers(&s.controller.gain)).unwrap_or_default();
    let spec = CampaignSpec {
        scenario: match &args.scenario {
            Some(path) => path.display().to_string(),
            None => "the default experiment".to_owned(),
        },
        laws: args.law.iter().map(Method::slug).collect(),
        gain,
        poses: poses.poses.len(),
        poses_from: match (&args.poses_file, poses_from) {
            (Some(path), _) => format!("file {}", path.display()),
            (None, PosesFrom::Object) => "object".to_owned(),
            (None, PosesFrom::Gantry) => "gantry".to_owned(),
        },
        seed: args.seed,
        perception: args.perception,
        step_guard: args.step_guard,
        max_velocity,
        tracker_prediction,
        object_fusion,
        tracker: args.tracker,
        eye_in_hand_depth: rgbd.map(|_| args.depth.choice(images, hybrid).name().to_owned()),
        depth_noise_m: rgbd.and_then(|r| r.noise).map(|n| n.sigma_at_half_metre),
        depth_face_angles_deg: rgbd.and_then(|r| r.face_angles_deg),
        depth_factors: rgbd.map(|r| (r.features.edge_factor, r.features.normal_factor, r.features.dense_factor)),
        good_edge_ratio: rgbd.map(|r| r.features.good_edge_ratio),
        depth_steps_px: rgbd.map(|r| (r.features.normal_step, r.features.dense_step)),
        depth_edges_px: rgbd.and_then(|r| r.edge_sampling).map(|e| (e.sample_step_px, e.range_px)),
        max_iterations: args.max_iterations as usize,
        stall_window: args.stall.settings().map(|s| s.window),
        pairs: all_pairs.count(),
    };
    // Every input is read and checked: only now is anything written.
    let mut inputs = vec![("--scenario", scenario_path.as_path()), ("its world", &experiment.world_path)];
    inputs.extend(args.poses_file.as_deref().map(|path| ("--poses-file", path)));
    run_control::prepare_out(&args.out, args.force, &inputs)?;
    let poses_csv = args.out.join("poses.csv");
    write_poses_csv(&poses_csv, &poses).map_err(|e| format!("{}: {e}", poses_csv.display()))?;
    let campaign = Campaign {
        world: (&scenario, &scene),
        poses: &poses,
        laws: &setups,
        mode: args.perception,
        perception: PerceptionSettings {
            hybrid: hybrid.then(HybridSettings::default),
            object_fusion,
            depth: rgbd,
            ..campaign_perception(experiment.perception_settings().landmark)
        },
        pairs: pairs.clone(),
        threads: threads.min(pairs.len().max(1)),
    };

    let bar = progress_bar(Some((pairs.len() * setups.len()) as u64), "campaign", "runs", !args.quiet);
    let start = Instant::now();
    let csv = args.out.join("runs.csv");
    let interrupted = || run_control::interrupted().is_some();
    let result = campaign.run(&csv, &interrupted, &mut |_: &RunRow| bar.inc(1));
    bar.finish_and_clear();
    let seconds: BTreeMap<String, f64> = match &result {
        Ok((_, seconds)) => setups.iter().map(|s| s.method.slug()).zip(seconds.iter().copied()).collect(),
        Err(_) => BTreeMap::new(),
    };
    let status = match (&result, run_control::interrupted()) {
        (Err(e), _) => RunEnd::Failed(format!("{}: {e}", csv.display())),
        (Ok(_), Some(signal)) => RunEnd::Interrupted(signal.name().to_owned()),
        (Ok(_), None) => RunEnd::Completed,
    };
    if let (Some(pair), Ok(_)) = (args.pair, &result) {
        record_pair(&campaign, pair, &all_pairs, &args.out)?;
    }
    let lines = read_rows(&csv)?;
    let summary = CampaignSummary {
        status,
        campaign: spec,
        shard: if args.pair.is_some() { Shard::WHOLE } else { shard },
        pairs_run: (pairs.start, pairs.end),
        laws: summarize_lines(&args.law.iter().map(Method::slug).collect::<Vec<_>>(), &lines)?,
        missing_pairs: BTreeMap::new(),
    };
    let timing = serde_json::json!({
        "wall_s": start.elapsed().as_secs_f64(),
        "threads": campaign.threads,
        "wall_s_per_law": seconds,
    });
    let written = write_summary(&args.out, &summary, &seconds)
        .and_then(|text| write_json(&args.out.join("timing.json"), &timing).map(|()| text));
    match (written, &summary.status) {
        (Ok(text), _) => Ok((summary, text)),
        // The run's own failure is the cause (a full disk fails the outputs after it too).
        (Err(then), RunEnd::Failed(first)) => Err(format!("{first} (and then {then})")),
        (Err(e), _) => Err(e),
    }
}

/// A warning for each option given that has no effect in this run.
fn warn_unused(args: &RunArgs) {
    let warn = run_control::warn;
    if args.poses_file.is_some() {
        if args.poses.is_some() {
            warn("--poses has no effect with --poses-file: the file gives the poses");
        }
        if args.seed != 1 {
            warn("--seed has no effect with --poses-file: no pose is drawn");
        }
        if args.poses_from.is_some() {
            warn("--poses-from has no effect with --poses-file: no pose is drawn");
        }
    }
    if args.gain.is_some() && args.law.iter().all(|m| !matches!(m, Method::Weighted(_))) {
        warn(
            "--gain has no effect on vpServo's tasks and the QP (λ = 1): only the weighted law (case0…case3) takes it",
        );
    }
    if args.tracker == TrackerKind::Hybrid && args.perception == PerceptionMode::Ideal {
        warn("--tracker has no effect with --perception ideal: no tracker runs");
    }
    if args.object_fusion == Some(Switch::On) && args.perception == PerceptionMode::Ideal {
        warn("--object-fusion has no effect with --perception ideal: no tracker runs");
    }
    if args.tracker_prediction == Some(Switch::Off)
        && args.object_fusion != Some(Switch::Off)
        && args.perception == PerceptionMode::Images
    {
        warn("--tracker-prediction off has no effect with --object-fusion on: each frame starts from the fused pose");
    }
    args.depth.warn_unused(args.perception == PerceptionMode::Images, args.tracker == TrackerKind::Hybrid);
    if args.tracker_prediction.is_some() && args.perception == PerceptionMode::Ideal {
        warn("--tracker-prediction has no effect with --perception ideal: no tracker runs");
    }
    if args.max_velocity.is_some() && args.law.iter().all(|&m| plant_of(m) == PlantKind::Gantry) {
        warn("--max-velocity has no effect on the gantry: its joints have their own speeds (the world file's)");
    }
    if args.pair.is_some() {
        if args.shard.is_some() {
            warn("--shard has no effect with --pair: one pair is run");
        }
        if args.threads.is_some() {
            warn("--threads has no effect with --pair: one pair is run");
        }
    }
}

/// The pair's run again with its record (`DIR/<law>/log.jsonl`, `summary.json`), per law.
fn record_pair(campaign: &Campaign, (i, j): (usize, usize), pairs: &Pairs, out: &Path) -> Result<(), String> {
    let (_, scene) = campaign.world;
    let joints = |k: usize| campaign.poses.joints.as_ref().map(|q| &q[k]);
    for (law, setup) in campaign.laws.iter().enumerate() {
        let dir = out.join(setup.method.slug());
        let mut records = Records::create(&dir).map_err(|e| e.to_string())?;
        let mut perception = campaign.perception(law).map_err(|e| e.to_string())?;
        let outcome = crate::campaign::servoing::servo(
            scene,
            (&campaign.poses.poses[i], joints(i)),
            (&campaign.poses.poses[j], joints(j)),
            setup,
            &mut perception,
            &mut [&mut records],
            &|| run_control::interrupted().is_some(),
        )
        .map_err(|e| e.to_string())?;
        let mut extra = serde_json::Map::new();
        extra.insert("pair".into(), serde_json::json!([i, j, pairs.index(i, j)]));
        extra.insert("law".into(), serde_json::json!(setup.method.slug()));
        if let Some(detail) = &outcome.stop_detail {
            extra.insert("stop_detail".into(), serde_json::json!(detail));
        }
        let end = match run_control::interrupted() {
            Some(signal) => RunEnd::Interrupted(signal.name().to_owned()),
            None => RunEnd::Completed,
        };
        records.finish_as(end, outcome.converged(), outcome.stop_reason.as_str(), extra).map_err(|e| e.to_string())?;
    }
    Ok(())
}
