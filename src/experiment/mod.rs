//! The paper's experiment (§V): cases 0–3 on the gantry, with rendered images or ideal
//! perception, through the one servo loop ([`crate::closed_loop`]).
//!
//! | paper | here |
//! |---|---|
//! | the set-up of §V (world, desired pose, constraint settings) | [`config::Experiment`] |
//! | one case (§V-A to §V-D) or a law of `cservo compare` in closed loop | [`run::run_method`] |
//! | Figs 14, 15, 18, 19 (weights, λ, velocity, PBVS error, joints) | [`figures::case_figures`] |
//! | Fig. 20 (camera paths: in the eye-to-hand image, zoomed, and in 3D) | [`figures::trajectories`] |
//! | §V's events, each with its margin | [`events::check_events`] |
//! | the events on worlds nudged within tolerances | [`perturb::hold_rates`] |
//! | each mechanism switched off | [`ablation::variants`], [`ablation::run_variant`] |
//! | Fig. 3 (eq 44 across the band, both readings) | [`injection_figure::draw`] |

pub mod ablation;
pub mod config;
pub mod events;
pub mod figures;
pub mod injection_figure;
pub mod perturb;
pub mod run;
