//! `cservo`: the command line of constrained-servo.

use clap::{Parser, Subcommand};
use constrained_servo::commands;
use constrained_servo::perception::model_tracking::TrackingHealth;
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
    /// Run the 2D point robot of the paper (§III-C4, §IV) on a scenario, one run per variant.
    Toy {
        /// Scenario TOML (see data/scenarios/toy_*.toml).
        #[arg(long)]
        scenario: PathBuf,
        /// Output folder: DIR/<variant>/{log.jsonl,summary.json,weights.png}, DIR/trajectory.png.
        #[arg(long, default_value = "out/toy")]
        out: PathBuf,
    },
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
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("cservo: {message}");
            ExitCode::FAILURE
        }
    }
}
