//! `cservo`: the command line of constrained-servo. Each subcommand's arguments, and what it
//! prints, live in its module under `commands/`; this file only dispatches.

use clap::{Parser, Subcommand};
use constrained_servo::commands::{bench, campaign, compare, experiment, landmark, run_control, toy, track};
use std::process::ExitCode;

/// mimalloc for the whole process: with its `override`, ViSP's C++ allocations too, which every
/// moving-edge search makes and frees (about a tenth of the images campaign's processor time
/// in glibc's allocator). The feature `mimalloc`, on by default.
#[cfg(feature = "mimalloc")]
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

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
    Track(track::Args),
    /// Run the paper's experiment (§V): cases 0–3 in closed loop, with their figures and table.
    Experiment(experiment::Args),
    /// Measure the speed figures of docs/speed.md on the default scenario (one run, this machine).
    Bench(bench::Args),
    /// The default scenario with ViSP's vpServo tasks, a velocity-damper QP and cases 1–3, side by side.
    Compare(compare::Args),
    /// The Monte-Carlo campaign of §V-F: a servoing between every ordered pair of N camera poses,
    /// in parallel.
    Campaign(campaign::Args),
    /// Run the 2D point robot of the paper (§III-C4, §IV) on a scenario, one run per variant.
    Toy(toy::Args),
    /// Localize the landmark (tag + 30 dots) in a recorded eye-to-hand stream.
    Landmark(landmark::Args),
}

fn main() -> ExitCode {
    let result = match Cli::parse().command {
        Command::Track(args) => track::main(args),
        Command::Experiment(args) => experiment::main(args),
        Command::Bench(args) => bench::main(args),
        Command::Compare(args) => compare::main(args),
        Command::Campaign(args) => campaign::main(args),
        Command::Toy(args) => toy::main(args),
        Command::Landmark(args) => landmark::main(args),
    };
    run_control::exit_status(result)
}
