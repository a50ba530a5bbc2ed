//! Raw bindings to the C shim over ViSP 3.5 (`cpp/visp_shim.h`).
//!
//! Every function returns 0 or a `vs_kind` and fills a `vs_error` with ViSP's message; no C++
//! exception crosses the boundary. The safe layer is `constrained_servo::visp`.
#![allow(non_camel_case_types, non_snake_case, non_upper_case_globals)]
#![allow(clippy::all)]

include!(concat!(env!("OUT_DIR"), "/bindings.rs"));
