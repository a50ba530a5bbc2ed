//! `cservo`: the command line of constrained-servo.

use clap::{Parser, Subcommand};
use constrained_servo::campaign::servoing::CampaignCase;
use constrained_servo::commands;
use constrained_servo::experiment::case::Case;
use constrained_servo::experiment::config::PerceptionMode;
use constrained_servo::perception::landmark::LandmarkQuality;
use constrained_servo::perception::model_tracking::TrackingHealth;
use constrained_servo::world::conditions::{CalibrationErrorSize, Conditions};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "cservo",
    version,
    about = "Sensor-based robot control under constraints (Kermorgant & Chaumette 2014), on ViSP"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Track a recorded grayscale image stream with ViSP's edge tracker from an initial pose.
    Track {
        /// printf pattern (e.g. `dir/image%04d.pgm`) or a folder of images.
        #[arg(long)]
        images: String,
        /// CAD model (.cao).
        #[arg(long)]
        model: PathBuf,
        /// ViSP camera XML or tracker XML (with <camera> px, py, u0, v0).
        #[arg(long)]
        camera: PathBuf,
        /// Initial pose cMo, ViSP .pos (tx ty tz θux θuy θuz).
        #[arg(long)]
        init: PathBuf,
        /// Output folder.
        #[arg(long, default_value = "out/track")]
        out: PathBuf,
        /// Write one PNG per frame with the projected model.
        #[arg(long)]
        overlay: bool,
        /// Frames whose projection error exceeds this (degrees) are marked lost.
        #[arg(long, default_value_t = TrackingHealth::default().max_projection_error_deg)]
        max_projection_error: f64,
    },
    /// Run the paper's experiment (§V): cases 0–3 in closed loop, with their figures and table.
    Experiment {
        /// 0, 1, 2, 3 or all.
        #[arg(long, default_value = "all")]
        case: String,
        /// Experiment file (TOML).
        #[arg(long, default_value_os_t = commands::experiment::default_scenario())]
        scenario: PathBuf,
        /// Rendered images with tracking, or the analytic (ideal) values; default: the file's.
        #[arg(long, value_enum)]
        perception: Option<PerceptionMode>,
        /// Output folder: DIR/caseN/{log.jsonl,summary.json,*.png,frames/,views.avi}, DIR/trajectories.png,
        /// DIR/cases.md.
        #[arg(long, default_value = "out/experiment")]
        out: PathBuf,
        /// With image perception: an annotated PNG of both views every this many iterations.
        #[arg(long, default_value_t = 20)]
        frame_every: usize,
        /// Rough calibration MM,DEG: the world file's calibration errors of cMo2 and fMc2,
        /// rescaled to this size (the paper's is 10,2).
        #[arg(long, value_name = "MM,DEG")]
        calibration_error: Option<CalibrationErrorSize>,
        /// Image noise, standard deviation in gray levels (both cameras; the paper's σ = 2).
        #[arg(long, value_name = "SIGMA")]
        noise: Option<f64>,
        /// Seed of the image noise.
        #[arg(long)]
        noise_seed: Option<u64>,
    },
    /// Measure the speed figures of the README on the default scenario (one run, this machine).
    Bench {
        #[arg(long, default_value_os_t = commands::experiment::default_scenario())]
        scenario: PathBuf,
        #[arg(long, default_value = "out/bench")]
        out: PathBuf,
    },
    /// The default scenario with ViSP's vpServo tasks, a velocity-damper QP and cases 1–3, side by side.
    Compare {
        #[arg(long, default_value_os_t = commands::experiment::default_scenario())]
        scenario: PathBuf,
        #[arg(long, value_enum)]
        perception: Option<PerceptionMode>,
        #[arg(long, default_value = "out/compare")]
        out: PathBuf,
    },
    /// The Monte-Carlo campaign of §V-F: a servoing between every ordered pair of N camera poses
    /// (free-flying camera, ideal perception), in parallel.
    Campaign {
        /// Number of random poses around the object (N(N−1) runs).
        #[arg(long, default_value_t = 100)]
        poses: usize,
        /// A file of cMo poses (`tx,ty,tz,tux,tuy,tuz` per line) instead of random ones.
        #[arg(long)]
        poses_file: Option<PathBuf>,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// 1: PBVS + visibility constraint; 0: PBVS alone (the baseline).
        #[arg(long, default_value_t = 1)]
        case: u8,
        /// World scenario giving the object model and the camera.
        #[arg(long, default_value = "data/scenarios/world_default.toml")]
        scenario: PathBuf,
        /// Apply eq 17 without the discrete-time step guard.
        #[arg(long)]
        no_step_guard: bool,
        /// `images`: render the eye-in-hand view and measure cMo with ViSP's edge tracker
        /// (about a thousand times slower than `ideal`: use a few poses).
        #[arg(long, value_enum, default_value = "ideal")]
        perception: PerceptionMode,
        /// Put the camera on the gantry (vpAfma6); pairs out of its reach are counted apart.
        #[arg(long)]
        robot: bool,
        #[arg(long, default_value = "out/campaign")]
        out: PathBuf,
    },
    /// Run the 2D point robot of the paper (§III-C4, §IV) on a scenario, one run per variant.
    Toy {
        /// Scenario TOML (see data/scenarios/toy_*.toml).
        #[arg(long)]
        scenario: PathBuf,
        /// Output folder: DIR/<variant>/{log.jsonl,summary.json,weights.png}, DIR/trajectory.png.
        #[arg(long, default_value = "out/toy")]
        out: PathBuf,
    },
    /// Localize the landmark (tag + 30 dots) in a recorded eye-to-hand stream.
    Landmark {
        /// printf pattern (e.g. `dir/image%04d.png`) or a folder of images.
        #[arg(long)]
        images: String,
        /// ViSP camera XML with the eye-to-hand intrinsics.
        #[arg(long)]
        camera: PathBuf,
        /// Scenario holding the landmark layout.
        #[arg(long, default_value = "data/scenarios/world_default.toml")]
        scenario: PathBuf,
        /// Output folder.
        #[arg(long, default_value = "out/landmark")]
        out: PathBuf,
    },
}

/// `0`..`3` or `all`.
fn parse_cases(text: &str) -> Result<Vec<Case>, String> {
    if text == "all" {
        return Ok(Case::ALL.to_vec());
    }
    text.parse::<u8>()
        .ok()
        .and_then(Case::from_number)
        .map(|c| vec![c])
        .ok_or_else(|| format!("--case {text}: expected 0, 1, 2, 3 or all"))
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Track { images, model, camera, init, out, overlay, max_projection_error } => {
            let health = TrackingHealth { max_projection_error_deg: max_projection_error, ..TrackingHealth::default() };
            let request = commands::track::TrackRequest { images, model, camera, init, out, overlay, health };
            commands::track::run(&request)
                .map(|report| {
                    println!(
                        "tracked {} frames ({} lost), {:.2} ms per frame; poses in {}",
                        report.rows.len(),
                        report.lost_frames(),
                        report.mean_track_ms,
                        report.csv.display()
                    );
                })
                .map_err(|e| e.to_string())
        }
        Command::Experiment { case, scenario, perception, out, frame_every, calibration_error, noise, noise_seed } => {
            parse_cases(&case).and_then(|cases| {
                let conditions = Conditions { calibration_error, noise_sigma: noise, seed: noise_seed };
                let request = commands::experiment::ExperimentRequest {
                    cases,
                    scenario,
                    perception,
                    out,
                    frame_every,
                    conditions,
                };
                commands::experiment::run(&request).map(|(_, table)| print!("{table}")).map_err(|e| e.to_string())
            })
        }
        Command::Bench { scenario, out } => {
            let request = commands::experiment::ExperimentRequest {
                cases: vec![],
                scenario,
                perception: None,
                out,
                frame_every: 1,
                conditions: Conditions::default(),
            };
            commands::bench::run(&request).map(|table| print!("{table}")).map_err(|e| e.to_string())
        }
        Command::Compare { scenario, perception, out } => {
            let request = commands::compare::CompareRequest { scenario, perception, out };
            commands::compare::run(&request).map(|(_, table)| print!("{table}")).map_err(|e| e.to_string())
        }
        Command::Campaign { poses, poses_file, seed, case, scenario, no_step_guard, perception, robot, out } => {
            let case = match case {
                0 => Ok(CampaignCase::Pbvs),
                1 => Ok(CampaignCase::Visibility),
                other => Err(format!("--case {other}: expected 0 (PBVS) or 1 (visibility)")),
            };
            case.and_then(|case| {
                let poses = match poses_file {
                    Some(path) => commands::campaign::PoseSource::File(path),
                    None => commands::campaign::PoseSource::Random { count: poses, seed },
                };
                let images = perception == PerceptionMode::Images;
                let request =
                    commands::campaign::CampaignRequest { poses, case, scenario, out: out.clone(), no_step_guard, images, robot };
                commands::campaign::run(&request)
                    .map(|(s, _)| {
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
                            out.join("summary.json").display()
                        )
                    })
                    .map_err(|e| e.to_string())
            })
        }
        Command::Toy { scenario, out } => commands::toy::run_scenario(&scenario, &out)
            .map(|report| {
                for v in &report.variants {
                    let s = &v.summary;
                    println!(
                        "{}: {} after {} iterations ({}); {}",
                        v.name,
                        s.stop_reason,
                        s.iterations,
                        s.constraints
                            .iter()
                            .map(|(g, c)| format!(
                                "{g}: max weight {:.3}, min margin {:.3}, {} violations",
                                c.max_weight, c.min_margin, c.violations
                            ))
                            .collect::<Vec<_>>()
                            .join("; "),
                        v.dir.display()
                    );
                }
                for e in &report.plot_errors {
                    eprintln!("cservo: plot skipped: {e}");
                }
            })
            .map_err(|e| e.to_string()),
        Command::Landmark { images, camera, scenario, out } => {
            let quality = LandmarkQuality::default();
            let request = commands::landmark::LandmarkRequest { images, camera, scenario, out, quality };
            commands::landmark::run(&request)
                .map(|report| {
                    println!(
                        "{} frames ({} lost); poses in {}, dots in {}",
                        report.frames.len(),
                        report.lost_frames(),
                        report.poses_csv.display(),
                        report.dots_csv.display()
                    );
                })
                .map_err(|e| e.to_string())
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("cservo: {message}");
            ExitCode::FAILURE
        }
    }
}
