//! The paper's experiment (§V): cases 0–3 on the gantry, with rendered images or ideal
//! perception, through the one servo loop ([`crate::closed_loop`]).
//!
//! | paper | here |
//! |---|---|
//! | the set-up of §V (world, desired pose, constraint settings) | [`config::Experiment`] |
//! | one case (§V-A to §V-D) or a law of `cservo compare` in closed loop | [`run::run_method`] |
//! | Figs 14, 15, 18, 19 (weights, λ, velocity, PBVS error, joints) | [`figures::case_figures`] |
//! | Fig. 20 (camera paths: in the eye-to-hand image, zoomed, and in 3D) | [`figures::trajectories`] |

pub mod config;
pub mod figures;
pub mod run;
