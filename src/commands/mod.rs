//! The `cservo` subcommands, one module each; `main.rs` only parses arguments.

pub mod toy;
pub mod experiment;
pub mod track;
