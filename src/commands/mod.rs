//! The `cservo` subcommands, one module each; `main.rs` only parses arguments.

pub mod landmark;
pub mod toy;
pub mod track;
