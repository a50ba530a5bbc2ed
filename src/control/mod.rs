//! The weighted multi-sensor control law of Kermorgant & Chaumette (T-RO 2014), pure Rust on
//! nalgebra: no I/O, no ViSP.
//!
//! | paper | here |
//! |---|---|
//! | J_s = L ⁱW_e ᵉJ_q (eq 4–6) | [`features`]`::*::jacobian_into`, stacked by [`Controller::step`] |
//! | L_3d, PBVS (§V-A) | [`features::pbvs::interaction`] |
//! | point interaction matrix | [`features::image_point::interaction`] |
//! | eye-to-hand points | [`features::eye_to_hand_point::apparent_twist_jacobian`] |
//! | h = hᵗ + hᶜ (eq 9) | [`FeatureGroup::task_weight`], [`weights::constraint_weight`] |
//! | safe / activation intervals (eq 11, 41) | [`Limits::from_ratios`] |
//! | generic weight (eq 12) | [`weights::generic_weight`] |
//! | c_i, a_i, h^min (eq 39–42) | [`weights::minimal_coefficients`], [`weights::minimal_weight`] |
//! | injection μ (eq 44) | [`weights::injection`], [`weights::band_sigmoid`] |
//! | §III-C5 combination | [`weights::constraint_weight`] |
//! | progress ξ (eq 49) | [`weights::progress`] |
//! | adaptive gain (eq 50) | [`weights::adaptive_gain`] |
//! | Algorithm 1, eq 46 | [`weights::Escape`] |
//! | q̇ = −λ (H Ĵ)⁺ H e (eq 17) | [`control_law`], [`Controller::step`] |

//!
//! Where the paper can be read two ways, this project's reading is the default and the other
//! one a setting (`scripts/paper-readings.sh` runs the experiment with each):
//!
//! | where | ours (default) | the other reading |
//! |---|---|---|
//! | the norm of eq 50 ("the activation matrix norm", §V) | largest constraint weight ‖H_c‖₂ | [`GainNorm`]: ‖H_c‖_F, or ‖H‖₂ with hᵗ |
//! | the velocity of eq 46 and Algorithm 1 | ‖q̇‖ | [`weights::StallVelocity::Effector`]: ‖ᵉJ_e q̇‖ |
//! | beyond s^a with minimal weights (§III-C5) | eq 12 (a step at s^a) | [`ActivationStep::AtLeastMinimal`]: never below h^min |
//! | the bands of eq 44 and eq 49 | scaled to §III-C4's width (Fig. 3's curve) | [`weights::BandReading::Literal`]: in the feature's unit |
//!
//! `step_guard` is this project's own addition, off unless asked for.

pub mod config;
mod error;
pub mod features;
mod group;
mod law;
pub mod weights;

pub use error::ControlError;
pub use group::{Constraint, FeatureGroup, Limits, Weighting};
pub use law::{
    control_law, ActivationStep, AppliedWeighting, BoundCrossing, Controller, ControllerSettings, Gain, GainNorm,
    GroupOutput, Interaction, LawSolution, MinimalRow, RankSettings, RankStatus, StepOutput,
};
pub mod step_guard;
