//! The paper's experiment (§V): cases 0–3 in closed loop on the gantry, with rendered images or
//! ideal perception.

pub mod case;
pub mod closed_loop;
pub mod config;
pub mod figures;
pub mod frames;
pub mod laws;
pub mod perception;
