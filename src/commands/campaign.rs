//! `cservo campaign`: the Monte-Carlo campaign of §V-F, every ordered pair of N camera poses.

use super::run_control;
use crate::campaign::poses::{random_poses, read_poses_file, PoseSampling, PosesError, MAX_POSES};
use crate::campaign::run::{run_pairs, summarize, write_runs_csv, CampaignSummary, RunRow};
use crate::campaign::servoing::{CampaignCase, ServoingSetup};
use crate::closed_loop::PerceptionMode;
use crate::plot::{line_chart, Chart, PlotError, Series};
use crate::world::scenario::ScenarioError;
use crate::world::scene::Scene;
use indicatif::{ProgressBar, ProgressStyle};
use nalgebra::Point3;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// `cservo campaign`: its command-line arguments.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Number of random poses around the object (N(N−1) runs), in 2..=10000.
    #[arg(long, default_value_t = 100, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(2..=MAX_POSES as u64))]
    pub poses: usize,
    /// A file of cMo poses (`tx ty tz tux tuy tuz` per line, comma- or whitespace-separated; an
    /// optional header naming those columns) instead of random ones.
    #[arg(long)]
    pub poses_file: Option<PathBuf>,
    /// Seed of the random poses.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// 1: PBVS + visibility constraint; 0: PBVS alone (the baseline).
    #[arg(long, default_value_t = 1)]
    pub case: u8,
    /// World scenario giving the object model and the camera.
    #[arg(long, default_value = "data/scenarios/world_default.toml")]
    pub scenario: PathBuf,
    /// This project's addition, not the paper's: scale each command so that no node moves
    /// toward its bound by more than this fraction of its margin band in one period, to first
    /// order (`control::step_guard`). Off by default: the paper's law, eq 17, as is.
    #[arg(long, value_name = "FRACTION")]
    pub step_guard: Option<f64>,
    /// `images`: render the eye-in-hand view and measure cMo with ViSP's edge tracker
    /// (about a thousand times slower than `ideal`: use a few poses).
    #[arg(long, value_enum, default_value = "ideal")]
    pub perception: PerceptionMode,
    /// Put the camera on the gantry (vpAfma6); pairs out of its reach are counted apart.
    #[arg(long)]
    pub robot: bool,
    /// Output folder: DIR/runs.csv, DIR/summary.json, histograms.
    #[arg(long, default_value = "out/campaign")]
    pub out: PathBuf,
}

/// Runs `cservo campaign` and prints its summary line.
pub fn main(args: Args) -> Result<(), String> {
    let case = match args.case {
        0 => CampaignCase::Pbvs,
        1 => CampaignCase::Visibility,
        other => return Err(format!("--case {other}: expected 0 (PBVS) or 1 (visibility)")),
    };
    let poses = match args.poses_file {
        Some(path) => PoseSource::File(path),
        None => PoseSource::Random { count: args.poses, seed: args.seed },
    };
    let request = CampaignRequest {
        poses,
        case,
        scenario: args.scenario,
        out: args.out.clone(),
        step_guard: args.step_guard,
        images: args.perception == PerceptionMode::Images,
        robot: args.robot,
    };
    let (s, _) = run(&request).map_err(|e| e.to_string())?;
    println!(
        "{} of {} runs converged ({:.1} %), {} with a visibility violation, {} pairs out of the gantry's reach; max weight p50 {:.2}, p95 {:.2}, p99 {:.2}, max {:.2}; below 20 in {:.1} % of runs; {:.1} s on {} threads{}; {}",
        s.converged,
        s.runs,
        100.0 * s.converged_ratio,
        s.violations,
        s.outside_workspace,
        s.max_weight.p50,
        s.max_weight.p95,
        s.max_weight.p99,
        s.max_weight.max,
        100.0 * s.max_weight_below_20_ratio,
        s.wall_seconds,
        s.threads,
        if s.interrupted { " (interrupted)" } else { "" },
        args.out.join("summary.json").display()
    );
    Ok(())
}

#[derive(Debug, thiserror::Error)]
pub enum CampaignError {
    #[error(transparent)]
    World(#[from] ScenarioError),
    #[error(transparent)]
    Poses(#[from] PosesError),
    #[error("{0}")]
    Argument(String),
    #[error(transparent)]
    Plot(#[from] PlotError),
    #[error("output {path}: {message}")]
    Output { path: String, message: String },
}

pub struct CampaignRequest {
    /// Random poses (count, seed), or a file of cMo.
    pub poses: PoseSource,
    pub case: CampaignCase,
    /// The world whose object model and eye-in-hand camera the campaign uses.
    pub scenario: PathBuf,
    pub out: PathBuf,
    /// This project's step guard (fraction of a margin band per period); `None`: the paper's law.
    pub step_guard: Option<f64>,
    /// Measure cMo on rendered images with the edge tracker instead of taking the truth.
    pub images: bool,
    /// Put the camera on the gantry (the scenario's object pose fMo) instead of free-flying.
    pub robot: bool,
}

pub enum PoseSource {
    Random { count: usize, seed: u64 },
    File(PathBuf),
}

fn output(path: &Path, e: impl std::fmt::Display) -> CampaignError {
    CampaignError::Output { path: path.display().to_string(), message: e.to_string() }
}

/// Runs the campaign; Ctrl-C stops it early and keeps the runs already finished.
pub fn run(request: &CampaignRequest) -> Result<(CampaignSummary, Vec<RunRow>), CampaignError> {
    let (scenario, scene) = Scene::load(&request.scenario)?;
    let nodes: Vec<Point3<f64>> = scene.object.nodes.iter().map(|n| Point3::from(*n)).collect();
    let camera = scene.eye_in_hand;
    let size = (camera.width, camera.height);
    let mut setup = ServoingSetup::paper(request.case);
    if let Some(fraction) = request.step_guard {
        if !(fraction > 0.0 && fraction <= 1.0) {
            return Err(CampaignError::Argument(format!("--step-guard {fraction}: expected a fraction in (0, 1]")));
        }
        setup.settings.step_guard = Some(fraction);
    }
    if request.robot {
        setup.gantry = Some(scene.f_m_o);
    }
    let poses = match &request.poses {
        PoseSource::Random { count, seed } => {
            // On the gantry, the camera is above the table: the object frame's z points down.
            let sampling = if request.robot {
                PoseSampling { side: -1.0, max_tilt: 0.5, ..PoseSampling::default() }
            } else {
                PoseSampling::default()
            };
            random_poses(*count, *seed, &nodes, &camera.intrinsics, size, &sampling)?
        }
        PoseSource::File(path) => read_poses_file(path, &nodes)?,
    };
    std::fs::create_dir_all(&request.out).map_err(|e| output(&request.out, e))?;
    let pairs = poses.len() * (poses.len() - 1);

    run_control::catch_signals();
    let interrupted = AtomicBool::new(false);
    let bar = ProgressBar::new(pairs as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} runs, {per_sec}, ETA {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let start = Instant::now();
    let mode = if request.images { PerceptionMode::Images } else { PerceptionMode::Ideal };
    let rows = run_pairs((&scenario, &scene), &poses, &setup, mode, &interrupted, &|| {
        bar.inc(1);
        if run_control::interrupted().is_some() {
            interrupted.store(true, Ordering::Relaxed);
        }
    });
    bar.finish_and_clear();
    let summary = summarize(&rows, pairs, start.elapsed().as_secs_f64(), interrupted.load(Ordering::Relaxed));

    let csv = request.out.join("runs.csv");
    write_runs_csv(&csv, &rows).map_err(|e| output(&csv, e))?;
    let json = request.out.join("summary.json");
    let text = serde_json::to_string_pretty(&summary).map_err(|e| output(&json, e))?;
    std::fs::write(&json, text + "\n").map_err(|e| output(&json, e))?;
    histogram(
        &request.out.join("iterations.png"),
        "iterations to the end of each run",
        "iterations",
        &rows.iter().map(|r| r.outcome.iterations as f64).collect::<Vec<_>>(),
    )?;
    if request.case == CampaignCase::Visibility {
        histogram(
            &request.out.join("max_weight.png"),
            "largest visibility weight of each run",
            "max weight",
            &rows.iter().map(|r| r.outcome.max_weight).collect::<Vec<_>>(),
        )?;
    }
    Ok((summary, rows))
}

/// A histogram drawn as the outline of its bars (30 bins).
fn histogram(path: &Path, title: &str, x_label: &str, values: &[f64]) -> Result<(), PlotError> {
    let (lo, hi) = values.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    if !lo.is_finite() {
        return Ok(());
    }
    let bins = 30;
    let width = ((hi - lo) / bins as f64).max(1e-9);
    let mut counts = vec![0usize; bins];
    for &v in values {
        counts[(((v - lo) / width) as usize).min(bins - 1)] += 1;
    }
    let mut points = vec![(lo, 0.0)];
    for (k, &c) in counts.iter().enumerate() {
        let x = lo + k as f64 * width;
        points.extend([(x, c as f64), (x + width, c as f64)]);
    }
    points.push((hi, 0.0));
    let series = [Series { label: format!("{} runs", values.len()), points }];
    line_chart(
        path,
        &Chart { title, x_label, y_label: "runs", series: &series, segments: &[], markers: &[], equal_aspect: false },
    )
}
