//! The paper's experiment (§V): cases 0–3 on the gantry, with rendered images or ideal
//! perception, through the one servo loop ([`crate::closed_loop`]).
//!
//! | paper | here |
//! |---|---|
//! | the set-up of §V (world, desired pose, constraint settings) | [`config::Experiment`] |
#![cfg_attr(
    feature = "visp",
    doc = " | one case (§V-A to §V-D) or a law of `cservo compare` in closed loop | [`run::run_method`] |"
)]
#![cfg_attr(
    not(feature = "visp"),
    doc = " | one case (§V-A to §V-D) or a law of `cservo compare` in closed loop | `run::run_method` |"
)]
#![cfg_attr(
    feature = "visp",
    doc = " | Figs 14, 15, 18, 19 (weights, λ, velocity, PBVS error, joints) | [`figures::case_figures`] |"
)]
#![cfg_attr(
    not(feature = "visp"),
    doc = " | Figs 14, 15, 18, 19 (weights, λ, velocity, PBVS error, joints) | `figures::case_figures` |"
)]
#![cfg_attr(
    feature = "visp",
    doc = " | Fig. 20 (camera paths: in the eye-to-hand image, zoomed, and in 3D) | [`figures::trajectories`] |"
)]
#![cfg_attr(
    not(feature = "visp"),
    doc = " | Fig. 20 (camera paths: in the eye-to-hand image, zoomed, and in 3D) | `figures::trajectories` |"
)]
#![cfg_attr(feature = "visp", doc = " | §V's events, each with its margin | [`events::check_events`] |")]
#![cfg_attr(not(feature = "visp"), doc = " | §V's events, each with its margin | `events::check_events` |")]
#![cfg_attr(feature = "visp", doc = " | the events on worlds nudged within tolerances | [`perturb::hold_rates`] |")]
#![cfg_attr(not(feature = "visp"), doc = " | the events on worlds nudged within tolerances | `perturb::hold_rates` |")]
#![cfg_attr(
    feature = "visp",
    doc = " | each mechanism switched off | [`ablation::variants`], [`ablation::run_variant`] |"
)]
#![cfg_attr(
    not(feature = "visp"),
    doc = " | each mechanism switched off | `ablation::variants`, `ablation::run_variant` |"
)]
#![cfg_attr(feature = "visp", doc = " | Fig. 3 (eq 44 across the band, both readings) | [`injection_figure::draw`] |")]
#![cfg_attr(
    not(feature = "visp"),
    doc = " | Fig. 3 (eq 44 across the band, both readings) | `injection_figure::draw` |"
)]

#[cfg(feature = "visp")]
pub mod ablation;
pub mod config;
#[cfg(feature = "visp")]
pub mod events;
#[cfg(feature = "visp")]
pub mod figures;
#[cfg(feature = "visp")]
pub mod injection_figure;
#[cfg(feature = "visp")]
pub mod perturb;
#[cfg(feature = "visp")]
pub mod run;
