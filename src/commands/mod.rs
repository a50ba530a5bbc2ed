//! The `cservo` subcommands, one module each; `main.rs` only parses arguments.

pub mod bench;
pub mod campaign;
pub mod compare;
pub mod defaults;
pub mod experiment;
pub mod landmark;
pub mod rgbd;
pub mod run_control;
pub mod stall;
pub mod toy;
pub mod track;

/// Prints a command's final report on stdout. A closed stdout (`cservo … | true`) is not an
/// error: the results are in the output folder, only the report is dropped.
pub fn print_report(text: &str) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    let _ = out.write_all(text.as_bytes()).and_then(|()| out.flush());
}
