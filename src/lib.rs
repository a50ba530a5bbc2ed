//! constrained-servo: multi-sensor robot control under constraints, after Kermorgant &
//! Chaumette, "Dealing with constraints in sensor-based robot control" (IEEE T-RO 2014).
//!
//! On nalgebra alone (`--no-default-features`):
//! - [`control`]: **the control law** (eq 17) and **the weights** (eq 9–12, 39–44, 49, 50,
//!   Algorithm 1), pure Rust, no I/O;
//! - [`tasks`]: the paper's feature groups (PBVS, image points in a camera on the effector or
//!   fixed, joints) and the cases of §V;
//! - [`robot`]: **your robot** behind a velocity interface (`vpRobot`'s), any number of joints;
//!   a free-flying camera and a 7-joint arm;
//! - [`closed_loop`]: **the one servo loop** (robot, perception, law, observers, stop
//!   conditions, records), with ideal perception or a caller's own measurement;
//! - [`world`]: the scene of §V (scenario, CAD model, landmark); [`campaign`]: §V-F with ideal
//!   perception on a free-flying camera; [`experiment`]'s settings;
//! - [`geometry`], [`camera`]: poses and twists (ViSP's frames), intrinsics and ViSP XML;
//! - [`toy`]: the 2D point robot of §III-C4 and §IV; [`record`], [`plot`]: run records, charts.
//!
//! With the default `visp` feature (ViSP 3.5, OpenCV 4.6, AprilTag), besides:
#![cfg_attr(
    feature = "visp",
    doc = " - the gantry of §V on `vpAfma6` ([`world::robot::Robot`]), and the laws of `cservo compare`;"
)]
#![cfg_attr(
    not(feature = "visp"),
    doc = " - the gantry of §V on `vpAfma6` (`world::robot::Robot`), and the laws of `cservo compare`;"
)]
#![cfg_attr(
    feature = "visp",
    doc = " - [`perception`] from images (ViSP's edge tracker, the landmark), [`render`]: both cameras'"
)]
#![cfg_attr(
    not(feature = "visp"),
    doc = " - [`perception`] from images (ViSP's edge tracker, the landmark), `render`: both cameras'"
)]
#![cfg_attr(feature = "visp", doc = "   images, [`visp`]: the safe wrappers over ViSP;")]
#![cfg_attr(not(feature = "visp"), doc = "   images, `visp`: the safe wrappers over ViSP;")]
#![cfg_attr(
    feature = "visp",
    doc = " - the experiment's runs, figures and checks, [`baselines`], [`commands`]: §V, `cservo compare`,"
)]
#![cfg_attr(
    not(feature = "visp"),
    doc = " - the experiment's runs, figures and checks, `baselines`, `commands`: §V, `cservo compare`,"
)]
//!   the CLI.
//!
//! A free-flying camera servoed by PBVS under the visibility constraint, without ViSP (the
//! loop of `examples/free_flying_pbvs.rs`, in short):
//!
//! ```
//! use constrained_servo::camera::Intrinsics;
//! use constrained_servo::control::{Controller, ControllerSettings, Limits, Weighting};
//! use constrained_servo::geometry::{exponential_map, pose_from_vector};
//! use constrained_servo::tasks::{free_flying, observe, pbvs_group, visibility_group, ImageBounds};
//! use nalgebra::{Point3, Vector6};
//!
//! let camera = Intrinsics { px: 800.0, py: 800.0, u0: 320.0, v0: 240.0 };
//! let square: Vec<Point3<f64>> =
//!     [(-0.05, -0.05), (0.05, -0.05), (0.05, 0.05), (-0.05, 0.05)].iter().map(|&(x, y)| Point3::new(x, y, 0.0)).collect();
//! let cd_m_o = pose_from_vector(&[0.0, 0.0, 0.5, 0.0, 0.0, 0.0]);
//! let mut c_m_o = pose_from_vector(&[0.05, -0.03, 0.6, 0.1, -0.1, 0.4]);
//! let limits: Vec<Limits> = ImageBounds::of_image(&camera, 640, 480)
//!     .per_row(square.len())
//!     .into_iter()
//!     .map(|(lower, upper)| Limits::from_ratios(lower, upper, 0.05, 0.0))
//!     .collect::<Result<_, _>>()?;
//! let mut controller = Controller::new(ControllerSettings::default());
//! for _ in 0..400 {
//!     let cd_m_c = cd_m_o * c_m_o.inverse();
//!     let groups = [
//!         pbvs_group(&cd_m_c, &free_flying()),
//!         visibility_group("visibility", &observe(&c_m_o, &square), &observe(&cd_m_o, &square), &free_flying(), limits.clone(), Weighting::Generic),
//!     ];
//!     let step = controller.step(&groups)?;
//!     let v = Vector6::from_column_slice(step.q_dot.as_slice());
//!     c_m_o = exponential_map(&v, 1.0 / 30.0).inverse() * c_m_o;
//! }
//! let error = cd_m_o * c_m_o.inverse();
//! assert!(error.translation.vector.norm() < 1e-3 && error.rotation.angle() < 1e-3);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

/// The README's Rust examples, compiled and run by `cargo test --doc`.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeExamples;

pub mod camera;
pub mod control;
pub mod geometry;
pub mod input;
pub mod plot;
pub mod record;
pub mod robot;
pub mod tasks;
pub mod toy;

#[cfg(feature = "visp")]
pub mod baselines;
pub mod campaign;
pub mod closed_loop;
#[cfg(feature = "visp")]
pub mod commands;
pub mod experiment;
#[cfg(feature = "visp")]
pub mod image;
pub mod perception;
#[cfg(feature = "visp")]
pub mod render;
#[cfg(feature = "visp")]
pub mod visp;
pub mod world;
