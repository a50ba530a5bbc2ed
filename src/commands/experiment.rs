//! `cservo experiment`: the cases of §V in closed loop, with their records, figures and table.

use super::run_control;
use crate::closed_loop::observers::{progress_bar, Replay, Streams};
use crate::closed_loop::{LoopError, Method, Perception, PerceptionMode};
use crate::experiment::config::{Experiment, ExperimentConfigError};
use crate::experiment::figures::{case_figures, trajectories, Titles};
use crate::experiment::perturb::{hold_rates, table as perturb_table, Perturbation, Tolerances, ROWS_HEADER};
use crate::experiment::run::{record_failure, run_case, CaseRun, Outputs};
use crate::experiment::{ablation, injection_figure};
use crate::plot::PlotError;
use crate::record::{write_whole, RowFile, RunEnd};
use crate::render::frames::FrameWriter;
use crate::tasks::{Case, Positioning};
use crate::world::conditions::{parse_noise_sigma, CalibrationErrorSize, Conditions};
use crate::world::scenario::{Scenario, ScenarioError};
use crate::world::scene::Scene;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// `cservo experiment`: its command-line arguments.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The case to run: 0 (PBVS), 1 (+ eye-in-hand visibility), 2 (+ eye-to-hand visibility),
    /// 3 (+ joint limits), or all.
    #[arg(long, default_value = "all", value_parser = parse_cases)]
    pub case: Cases,
    /// Experiment file (TOML): world, desired pose, controller and constraint settings.
    /// (Default: the default experiment, `data/scenarios/experiment_default.toml`, which the
    /// binary carries.)
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Rendered images with tracking, or the analytic (ideal) values; default: the file's.
    #[arg(long, value_enum)]
    pub perception: Option<PerceptionMode>,
    /// Output folder: DIR/caseN/{log.jsonl,log_fields.json,summary.json,*.png,frames/,views.avi},
    /// DIR/trajectories.png, DIR/cases.md (docs/formats.md describes every file). It must be new
    /// or empty: a folder holding anything is refused, so two runs are never mixed (see --force).
    #[arg(long, default_value = "out/experiment")]
    pub out: PathBuf,
    /// Replace the output of an earlier run in --out: the folder is emptied first, and only when
    /// cservo wrote it (it holds cservo's marker file); any other non-empty folder is refused.
    #[arg(long)]
    pub force: bool,
    /// With image perception: an annotated PNG of both views every this many iterations
    /// (default 20; the video has every iteration).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub frame_every: Option<u64>,
    /// Rough calibration MM,DEG: the world file's calibration errors of cMo2 and fMc2,
    /// rescaled to this size (the paper's is 10,2; at most 1000 mm and 180°). Only cases 2 and 3
    /// use them.
    #[arg(long, value_name = "MM,DEG", allow_hyphen_values = true)]
    pub calibration_error: Option<CalibrationErrorSize>,
    /// Image noise, standard deviation in gray levels, in [0, 255] (both cameras; the paper's
    /// σ = 2); with image perception only.
    #[arg(long, value_name = "SIGMA", allow_hyphen_values = true, value_parser = parse_noise_sigma)]
    pub noise: Option<f64>,
    /// Seed of the image noise; with image perception and a noise above 0 only.
    #[arg(long, value_name = "SEED")]
    pub noise_seed: Option<u64>,
    /// With image perception: write each case's raw camera streams for replay under
    /// DIR/caseN/streams/ (lossless PGM per iteration of both cameras, the camera files, the
    /// model, the initial pose, the true and the measured poses per frame, replay.sh).
    #[arg(long)]
    pub save_streams: bool,
    /// Run cases 0–3 with ideal perception on the world as given and on N worlds nudged
    /// within stated tolerances (start ± 1 cm / ± 2°, object and eye-to-hand camera ± 1 cm /
    /// ± 1°, joint limits ± 5 % of their range, landmark ± 5 mm), and report how often each
    /// event of §V holds: DIR/perturb.csv (a row per world and event), DIR/perturb.md.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..=10_000))]
    pub perturb: Option<u64>,
    /// Run each mechanism of the method switched off (or read the other way) with ideal
    /// perception, beside the default, and report what changes: DIR/ablation.jsonl (a row per
    /// variant as it ends), DIR/ablation.md. Case 3 of the experiment for the joint weighting, eq 49, eq 50 and
    /// eq 44's band; Fig. 7's experiment for Algorithm 1.
    #[arg(long, conflicts_with = "perturb")]
    pub ablation: bool,
    /// Seed of the perturbed worlds (with --perturb).
    #[arg(long, value_name = "SEED", default_value_t = 1, requires = "perturb")]
    pub seed: u64,
    /// No progress bar on stderr (it is drawn only when stderr is a terminal anyway).
    #[arg(long)]
    pub quiet: bool,
}

/// Annotated PNGs every this many iterations, unless told.
const DEFAULT_FRAME_EVERY: usize = 20;

/// The cases asked for on the command line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Cases(pub Vec<Case>);

/// `0`..`3` or `all`.
fn parse_cases(text: &str) -> Result<Cases, String> {
    if text == "all" {
        return Ok(Cases(Case::ALL.to_vec()));
    }
    text.parse::<u8>()
        .ok()
        .and_then(Case::from_number)
        .map(|c| Cases(vec![c]))
        .ok_or_else(|| format!("expected 0, 1, 2, 3 or all, not `{text}`"))
}

/// Runs `cservo experiment` and prints the table of the cases. The files are checked before
/// `--out` is touched, so a mistyped option never costs an earlier run's output.
pub fn main(args: Args) -> Result<(), String> {
    run_control::catch_signals();
    let conditions =
        Conditions { calibration_error: args.calibration_error, noise_sigma: args.noise, seed: args.noise_seed };
    let request = ExperimentRequest {
        cases: args.case.0.clone(),
        scenario: args.scenario.as_deref().map_or_else(default_scenario, super::defaults::shipped)?,
        perception: args.perception,
        out: args.out.clone(),
        frame_every: args.frame_every.map_or(DEFAULT_FRAME_EVERY, |n| n as usize),
        save_streams: args.save_streams,
        conditions,
    };
    let loaded = load(&request).map_err(|e| e.to_string())?;
    for warning in ignored_options(&args, &loaded) {
        run_control::warn(&warning);
    }
    let inputs = [
        ("--scenario", request.scenario.as_path()),
        ("its world", &loaded.experiment.world_path),
        ("its object model", &loaded.scenario.object.model),
    ];
    run_control::prepare_out(&request.out, args.force, &inputs)?;
    if let Some(count) = args.perturb {
        return perturbed(&loaded, &request.out, count as usize, args.seed, !args.quiet);
    }
    if args.ablation {
        return ablated(&loaded, &request.out, !args.quiet);
    }
    let (_, table) = run_loaded(&request, &loaded, !args.quiet).map_err(|e| e.to_string())?;
    super::print_report(&table);
    Ok(())
}

/// `--perturb`: the events' hold rates on `count` nudged worlds, printed and written to `out`.
fn perturbed(loaded: &Loaded, out: &Path, count: usize, seed: u64, progress: bool) -> Result<(), String> {
    let rows_path = out.join("perturb.csv");
    let mut rows =
        RowFile::create(&rows_path, Some(ROWS_HEADER)).map_err(|e| format!("{}: {e}", rows_path.display()))?;
    let bar = progress_bar(Some(count as u64), "perturbed", "worlds", progress);
    let rates = hold_rates(
        &loaded.experiment,
        &loaded.scenario,
        &Perturbation { tolerances: Tolerances::default(), count, seed },
        &out.join("scratch"),
        &mut rows,
        |_| bar.inc(1),
    )
    .map_err(|e| e.to_string())?;
    bar.finish_and_clear();
    let table = perturb_table(&rates);
    write_table(&out.join("perturb.md"), &table).map_err(|e| e.to_string())?;
    super::print_report(&table);
    Ok(())
}

/// `--ablation`: every mechanism switched off beside the default, printed and written to `out`
/// (`ablation.jsonl` a row as each variant ends, `ablation.md` at the end).
fn ablated(loaded: &Loaded, out: &Path, progress: bool) -> Result<(), String> {
    let fig7 = Experiment::read(&super::defaults::fig7_experiment()?).map_err(|e| e.to_string())?;
    let rows_path = out.join("ablation.jsonl");
    let mut file = RowFile::create(&rows_path, None).map_err(|e| format!("{}: {e}", rows_path.display()))?;
    let mut rows = Vec::new();
    let variants = ablation::variants(&loaded.experiment, &loaded.scenario, &fig7);
    let bar = progress_bar(Some(variants.len() as u64), "ablation", "variants", progress);
    for variant in variants {
        let row = ablation::run_variant(&variant, &out.join("scratch"))
            .map_err(|e| format!("{} ({}): {e}", variant.mechanism, variant.variant))?;
        let line = serde_json::to_string(&row).map_err(|e| e.to_string())?;
        file.append_line(&line).map_err(|e| format!("{}: {e}", rows_path.display()))?;
        rows.push(row);
        bar.inc(1);
    }
    bar.finish_and_clear();
    let table = ablation::table(&rows);
    write_table(&out.join("ablation.md"), &table).map_err(|e| e.to_string())?;
    super::print_report(&table);
    Ok(())
}

/// The options given that change nothing in this run, each with why (they are warned about,
/// never silently dropped).
pub fn ignored_options(args: &Args, loaded: &Loaded) -> Vec<String> {
    let mut ignored = Vec::new();
    let no_images = "under ideal perception: no image is rendered";
    if args.perturb.is_some() && args.case.0.len() != Case::ALL.len() {
        ignored.push("--case is ignored with --perturb: the events need all four cases".to_owned());
    }
    if args.ablation && args.case.0.len() != Case::ALL.len() {
        ignored.push("--case is ignored with --ablation: each mechanism runs on its own case".to_owned());
    }
    if loaded.mode == PerceptionMode::Ideal || args.perturb.is_some() || args.ablation {
        if args.frame_every.is_some() {
            ignored.push(format!("--frame-every is ignored {no_images}, so no frames or video are written"));
        }
        if args.noise.is_some() {
            ignored.push(format!("--noise is ignored {no_images}"));
        }
        if args.noise_seed.is_some() {
            ignored.push(format!("--noise-seed is ignored {no_images}"));
        }
        if args.save_streams {
            ignored.push(format!("--save-streams is ignored {no_images} (give --perception images)"));
        }
    } else if args.noise_seed.is_some() && loaded.scenario.render.noise_sigma == 0.0 {
        ignored.push("--noise-seed has no effect: the image noise is 0 (give --noise SIGMA)".to_owned());
    }
    if args.calibration_error.is_some() && !args.case.0.iter().any(Case::uses_eye_to_hand) {
        let cases: Vec<String> = args.case.0.iter().map(|c| c.number().to_string()).collect();
        ignored.push(format!(
            "--calibration-error has no effect on case {}: only cases 2 and 3 use the eye-to-hand camera and its landmark",
            cases.join(", ")
        ));
    }
    ignored
}

#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    #[error(transparent)]
    Config(#[from] ExperimentConfigError),
    #[error(transparent)]
    World(#[from] ScenarioError),
    #[error("case {case}: {source}")]
    Loop { case: u8, source: LoopError },
    #[error("{method}: {source}")]
    Method { method: String, source: LoopError },
    #[error(transparent)]
    Plot(#[from] PlotError),
    #[error("output {path}: {message}")]
    Output { path: String, message: String },
}

pub struct ExperimentRequest {
    pub cases: Vec<Case>,
    pub scenario: PathBuf,
    /// Overrides the file's perception when given.
    pub perception: Option<PerceptionMode>,
    pub out: PathBuf,
    /// With images: one annotated PNG every this many iterations (the video has them all).
    pub frame_every: usize,
    /// With images: each case's raw streams for replay in `DIR/caseN/streams/`.
    pub save_streams: bool,
    /// Rough calibration and image noise over the world file.
    pub conditions: Conditions,
}

/// The experiment and its world, read and checked, under the request's conditions.
pub struct Loaded {
    pub experiment: Experiment,
    pub scenario: Scenario,
    pub scene: Scene,
    /// The request's perception, or the file's.
    pub mode: PerceptionMode,
}

/// Reads and checks every file of the request (nothing is written).
pub fn load(request: &ExperimentRequest) -> Result<Loaded, ExperimentError> {
    let experiment = Experiment::read(&request.scenario)?;
    let scenario = request
        .conditions
        .apply(&Scenario::read(&experiment.world_path)?, &experiment.world_path.display().to_string())?;
    let scene = Scene::from_scenario(&scenario)?;
    let mode = request.perception.unwrap_or(experiment.config.perception);
    Ok(Loaded { experiment, scenario, scene, mode })
}

/// Runs the cases, writes `DIR/caseN/` (log, summary, figures), `DIR/trajectories.png` and
/// `DIR/cases.md`; returns the runs and the table.
pub fn run(request: &ExperimentRequest) -> Result<(Vec<CaseRun>, String), ExperimentError> {
    run_loaded(request, &load(request)?, false)
}

/// [`run`] on what [`load`] read, with a progress bar on stderr when `progress`. A signal stops
/// the case running (its summary says so) and the cases after it; a failure stops them too, and
/// `cases.md` lists every case that ran with how it ended.
pub fn run_loaded(
    request: &ExperimentRequest,
    loaded: &Loaded,
    progress: bool,
) -> Result<(Vec<CaseRun>, String), ExperimentError> {
    let Loaded { scenario, scene, .. } = loaded;
    let paper_task = loaded.experiment.config.tasks.positioning == Positioning::Pbvs;
    let mut runs = Vec::new();
    let mut failure = None;
    for &case in &request.cases {
        if run_control::interrupted().is_some() {
            break;
        }
        match run_one(request, loaded, case, progress) {
            Ok(run) => {
                let stopped = run.facts.end != RunEnd::Completed;
                let titles = Titles { paper_experiment: paper_task, given: &loaded.experiment.config.figures };
                let limits = &scenario.robot_settings().experiment_limits;
                let figures = case_figures(&run, limits, &titles, &run_dir(request, case));
                runs.push(run);
                if let Err(e) = figures {
                    // The case itself ran: its row stays as it ended.
                    failure = Some((None, ExperimentError::from(e)));
                    break;
                }
                if stopped {
                    break;
                }
            }
            Err(error) => {
                failure = Some((Some(FailedRow::case(case, error.to_string())), error));
                break;
            }
        }
    }
    let table = table(&runs, failure.as_ref().and_then(|(row, _)| row.as_ref()), paper_task);
    let written = write_table(&request.out.join("cases.md"), &table)
        .and_then(|()| draw_trajectories(&runs, scene, &request.out))
        .and_then(|()| draw_injection(loaded, &request.out));
    match failure {
        Some((_, error)) => Err(error),
        None => written.map(|()| (runs, table)),
    }
}

fn run_dir(request: &ExperimentRequest, case: Case) -> PathBuf {
    request.out.join(format!("case{}", case.number()))
}

/// One case into `DIR/caseN/`; a failure before the loop starts still writes its summary.
fn run_one(
    request: &ExperimentRequest,
    loaded: &Loaded,
    case: Case,
    progress: bool,
) -> Result<CaseRun, ExperimentError> {
    let Loaded { experiment, scenario, scene, mode } = loaded;
    let dir = run_dir(request, case);
    let method = Method::Weighted(case);
    let failed = |source| ExperimentError::Loop { case: case.number(), source };
    let setup = || -> Result<(Perception, Option<FrameWriter>, Option<Streams>), ExperimentError> {
        let perception = Perception::new(*mode, scenario, scene, &experiment.perception_settings()).map_err(failed)?;
        // Annotated views and raw streams exist only where images are rendered.
        let (frames, streams) = match mode {
            PerceptionMode::Images => (
                Some(
                    FrameWriter::new(&dir, request.frame_every, true)
                        .map_err(|message| ExperimentError::Output { path: dir.display().to_string(), message })?,
                ),
                request
                    .save_streams
                    .then(|| {
                        let replay = Replay {
                            health: experiment.health,
                            landmark_max_rms_px: experiment.perception_settings().landmark.max_rms_px,
                        };
                        Streams::create(
                            &dir.join("streams"),
                            scene,
                            &scenario.object.model,
                            case.uses_eye_to_hand(),
                            &replay,
                        )
                    })
                    .transpose()
                    .map_err(failed)?,
            ),
            PerceptionMode::Ideal => (None, None),
        };
        Ok((perception, frames, streams))
    };
    let (mut perception, frames, streams) = match setup() {
        Ok(ready) => ready,
        Err(error) => {
            record_failure(&dir, method, Some(*mode), scenario, &error.to_string()).map_err(failed)?;
            return Err(error);
        }
    };
    let outputs = Outputs { dir: &dir, frames, streams, interrupted: &run_control::interrupted_by, progress };
    run_case(experiment, scenario, scene, case, &mut perception, outputs, case == Case::Pbvs).map_err(failed)
}

/// Fig. 20 of the runs that went, into `DIR/trajectories.png`.
pub(crate) fn draw_trajectories(runs: &[CaseRun], scene: &Scene, out: &Path) -> Result<(), ExperimentError> {
    if runs.is_empty() {
        return Ok(());
    }
    Ok(trajectories(runs, scene, &out.join("trajectories.png"))?)
}

/// Fig. 3 (eq 44 across the band, both readings) for the experiment's bands, into
/// `DIR/fig3_injection.png`.
fn draw_injection(loaded: &Loaded, out: &Path) -> Result<(), ExperimentError> {
    let config = &loaded.experiment.config;
    let rho_a = config.joints.rho_a.unwrap_or(config.joints.rho);
    let bands = injection_figure::bands(&loaded.scenario, config.joints.rho, rho_a, config.visibility.rho);
    Ok(injection_figure::draw(&out.join("fig3_injection.png"), &bands)?)
}

/// Writes a table whole.
pub(crate) fn write_table(path: &Path, text: &str) -> Result<(), ExperimentError> {
    write_whole(path, text)
        .map_err(|e| ExperimentError::Output { path: path.display().to_string(), message: e.to_string() })
}

/// A run that failed, as a table row: what it was and why it stopped.
pub struct FailedRow {
    pub label: String,
    pub description: String,
    pub cause: String,
}

impl FailedRow {
    fn case(case: Case, cause: String) -> Self {
        FailedRow { label: case.number().to_string(), description: case.description().to_owned(), cause }
    }
}

/// "—" for nothing, else the value with `format`.
pub(crate) fn or_dash<T>(value: Option<T>, format: impl Fn(T) -> String) -> String {
    value.map_or("—".to_owned(), format)
}

/// A final error for people: mm and degrees.
pub(crate) fn error_mm_deg(translation_m: Option<f64>, rotation_rad: Option<f64>) -> String {
    match (translation_m, rotation_rad) {
        (Some(t), Some(r)) => format!("{:.2} mm, {:.2}°", 1e3 * t, r.to_degrees()),
        _ => "—".to_owned(),
    }
}

/// The markdown table of the cases that ran, with how each ended; a failed one last. §V's
/// events stand beside ours only when the task is §V's (`paper_task`: PBVS positioning).
pub fn table(runs: &[CaseRun], failed: Option<&FailedRow>, paper_task: bool) -> String {
    let mut out = String::from(
        "| case | features | status | converged | iterations | object left the eye-in-hand view | landmark left the eye-to-hand view | joint past its experiment limit | final error, true (measured) | max weights (at iteration) | the paper (§V, its iterations) | stop reason |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for run in runs {
        let f = &run.facts;
        let joint = or_dash(f.joint_limit_passed, |j| format!("q{} at iter {}", j.joint, j.iteration));
        let weights: Vec<String> = run
            .history
            .weights
            .iter()
            .filter(|(name, _)| run.summary.constraints.contains_key(*name))
            .map(|(name, rows)| {
                let (at, peak) = rows
                    .iter()
                    .enumerate()
                    .map(|(k, w)| (k, w.iter().copied().fold(0.0, f64::max)))
                    .fold((0, 0.0), |best, (k, w)| if w > best.1 { (k, w) } else { best });
                format!("{name} {peak:.1} ({at})")
            })
            .collect();
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} ({}) | {} | {} | {} |",
            f.case,
            f.description,
            f.end.describe(),
            if f.converged { "yes" } else { "no" },
            f.iterations,
            or_dash(f.object_left_view_at.or(f.object_lost_at), |i| format!("iter {i}")),
            or_dash(f.landmark_left_view_at, |i| format!("iter {i}")),
            joint,
            error_mm_deg(f.final_translation_error_m, f.final_rotation_error_rad),
            error_mm_deg(f.final_measured_translation_error_m, f.final_measured_rotation_error_rad),
            if weights.is_empty() { "—".to_owned() } else { weights.join(", ") },
            if paper_task { paper_events(f.case) } else { "— (§V's events are for its PBVS task)" },
            f.stop_reason
        );
    }
    if let Some(row) = failed {
        let _ = writeln!(
            out,
            "| {} | {} | failed | no | — | — | — | — | — | — | — | {} |",
            row.label,
            row.description,
            row.cause.replace('|', "\\|")
        );
    }
    out
}

/// What §V says happens in each case, and when (its iterations, on the real Afma6 at 30 Hz).
fn paper_events(case: u8) -> &'static str {
    match case {
        0 => "the object leaves the view \"after few iterations\" (Fig. 13a)",
        1 => "landmark leaves the eye-to-hand view ≈ 240; weights < 3, their maximum ≈ 600 (Figs 13b, 14)",
        2 => "q2 passes its upper limit ≈ 240 while the views compete: eye-in-hand > 10, eye-to-hand 5; maximum ≈ 25 ≈ 600 (Fig. 15)",
        3 => "every group endangered ≈ 240: eye-in-hand 20, eye-to-hand 5, joints 5, λ ÷ 10; second visibility peak < 10 ≈ 600; converges, all held (Figs 17–19)",
        _ => "—",
    }
}

/// The default experiment file, as the binary carries it (see [`super::defaults`]).
pub fn default_scenario() -> Result<PathBuf, String> {
    super::defaults::experiment()
}
