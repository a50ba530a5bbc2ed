//! The `cservo` subcommands, one module each; `main.rs` only parses arguments.

pub mod bench;
pub mod campaign;
pub mod compare;
pub mod experiment;
pub mod landmark;
pub mod run_control;
pub mod toy;
pub mod track;
