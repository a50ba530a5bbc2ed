//! The loop itself, as a sequence of named stages run at each iteration k:
//!
//! 1. [`ServoLoop::observe_truth`]: the plant's state and the true world (for observers only);
//! 2. [`ServoLoop::perceive`]: the measurement, and whether the sensors the law needs are trusted;
//! 3. [`ServoLoop::converged`]: the controller's own test on the PBVS error it measures;
//! 4. [`ServoLoop::command`]: the feature groups of the case (eq 52) and the law's command;
//! 5. [`ServoLoop::guard`]: never a non-finite command; this project's optional step guard;
//! 6. observers ([`Observer::step`]): records, facts, figures, frames, progress;
//! 7. [`VelocityRobot::apply_joint_velocity`]: the command for one period; the perception is told
//!    the camera motion applied.
//!
//! A run ends with a [`Stop`]: converged, a sensor lost, the law unable to command, no progress
//! for a stretch (this project's [`super::stall`]), the iteration limit, or an interruption;
//! observers see that last iteration too.

use super::error::LoopError;
use super::law::{Law, LawCommand, LawInputs};
use super::perception::Perception;
use super::plant::PlantState;
use super::stall::{StallSettings, StallWatch, ESCAPE_ACTING};
use super::tasks::{Targets, Tasks};
use crate::control::step_guard::step_scale;
use crate::control::{FeatureGroup, StepOutput};
use crate::geometry::Pose;
use crate::perception::measurement::{ideal_from_truth, LandmarkMeasurement, Lost, Measurement};
use crate::robot::VelocityRobot;
use crate::world::scene::Scene;
use nalgebra::{DVector, Vector3, Vector6};
use std::time::Instant;

/// How a run is stopped and guarded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopSettings {
    /// At most this many commands; the run ends with [`Stop::IterationLimit`] after them.
    pub max_iterations: usize,
    /// Converged when the measured PBVS error is below both (metres, radians).
    pub translation_tolerance: f64,
    pub rotation_tolerance: f64,
    /// A measured convergence while the true error is more than this many tolerances away ends
    /// as [`Stop::TrackerOff`]: the tracker holds a wrong pose.
    pub tracker_off_factor: f64,
    /// This project's discrete-time guard (`control::step_guard`): the fraction of a margin band
    /// a constrained feature may cross in one period. `None`, the default, applies eq 17 as is.
    pub step_guard: Option<f64>,
    /// This project's stop for a run that makes no progress ([`super::stall`], [`Stop::Stalled`]);
    /// `None`: the run goes on to `max_iterations`.
    pub stall: Option<StallSettings>,
    /// Project the landmark's dots in the eye-to-hand camera every iteration, for observers.
    pub watch_eye_to_hand: bool,
}

impl Default for LoopSettings {
    /// 1 mm and 0.1°, at most 3000 commands, no step guard, the stall criterion's defaults.
    fn default() -> Self {
        LoopSettings {
            max_iterations: 3000,
            translation_tolerance: 1e-3,
            rotation_tolerance: 0.1f64.to_radians(),
            tracker_off_factor: 10.0,
            step_guard: None,
            stall: Some(StallSettings::default()),
            watch_eye_to_hand: false,
        }
    }
}

/// The true state at one iteration: what observers, facts and figures are taken from. The law
/// sees only the measurement (and the plant's own state: joints, Jacobian).
#[derive(Debug, Clone)]
pub struct Truth {
    pub iteration: usize,
    /// k × period, seconds.
    pub time: f64,
    pub plant: PlantState,
    /// The object in the eye-in-hand camera, cMo.
    pub c_m_o: Pose,
    /// The true PBVS error, c*Mc.
    pub cd_m_c: Pose,
    /// The object nodes in the eye-in-hand camera frame.
    pub nodes: Vec<Vector3<f64>>,
    /// The landmark dots in the eye-to-hand camera frame (empty unless watched).
    pub dots: Vec<Vector3<f64>>,
}

/// The command of one iteration.
#[derive(Debug, Clone)]
pub struct Command {
    /// What the law gave.
    pub raw: DVector<f64>,
    /// The step guard's factor (1 without it).
    pub scale: f64,
    /// What is sent to the robot: `scale · raw` (one value per joint).
    pub q_dot: DVector<f64>,
    pub lambda: f64,
    /// The weighted law's step (weights, rank, crossings); `None` for ViSP's tasks and the QP.
    pub step: Option<StepOutput>,
    /// The camera twist the command gives, ᶜV_e ᵉJ_e q̇.
    pub camera_velocity: Vector6<f64>,
}

/// One commanded iteration, as observers see it.
pub struct Step<'a> {
    pub truth: &'a Truth,
    pub measurement: &'a Measurement,
    /// The PBVS error the law saw.
    pub measured_cd_m_c: &'a Pose,
    pub groups: &'a [FeatureGroup],
    pub command: &'a Command,
    pub perception: &'a Perception,
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Stop {
    Converged,
    /// The measured error reached the goal while the true one is far from it.
    TrackerOff {
        translation: f64,
        rotation: f64,
    },
    /// A sensor the law needs was not trusted: the robot stops, no command from it.
    Lost(Lost),
    /// The law could not give a command (QP infeasible, controller refusal).
    LawStopped(String),
    /// The law gave a non-finite command (never sent).
    NonFiniteCommand,
    /// The measured error made no progress for `window` iterations ([`super::stall`]):
    /// `reference` is the normalised error it stayed above (1 − decrease) times.
    Stalled {
        window: usize,
        reference: f64,
    },
    /// `max_iterations` commands were sent.
    IterationLimit(usize),
    Interrupted,
}

impl Stop {
    /// The stop in words, with the iteration where it matters.
    pub fn describe(&self, iteration: usize) -> String {
        match self {
            Stop::Converged => "converged".to_owned(),
            Stop::TrackerOff { translation, rotation } => format!(
                "tracker off at iteration {iteration}: the measured pose reached the goal, the true one is {:.1} mm and {:.2}° from it",
                1e3 * translation,
                rotation.to_degrees()
            ),
            Stop::Lost(lost) => format!("{} lost at iteration {iteration}: {}", lost.sensor.name(), lost.reason),
            Stop::LawStopped(reason) => format!("{reason} at iteration {iteration}"),
            Stop::NonFiniteCommand => format!("non-finite command at iteration {iteration} (not sent)"),
            Stop::Stalled { window, reference } => format!(
                "stalled at iteration {iteration}: no progress in {window} iterations (the error stayed near {reference:.1} tolerances)"
            ),
            Stop::IterationLimit(limit) => format!("iteration limit ({limit})"),
            Stop::Interrupted => format!("interrupted at iteration {iteration}"),
        }
    }
}

/// The last iteration, as observers see it.
pub struct Ending<'a> {
    pub truth: &'a Truth,
    /// `None` when the run stopped before perceiving.
    pub measurement: Option<&'a Measurement>,
    pub stop: &'a Stop,
    pub perception: &'a Perception,
}

/// Watches a run. Every hook may fail (a file it writes), which stops the run with the error.
pub trait Observer {
    /// Every iteration, the last one included, before perception.
    fn truth(&mut self, _truth: &Truth) -> Result<(), LoopError> {
        Ok(())
    }
    /// Every commanded iteration, before the command is applied.
    fn step(&mut self, _step: &Step) -> Result<(), LoopError> {
        Ok(())
    }
    /// Once, at the end.
    fn end(&mut self, _end: &Ending) -> Result<(), LoopError> {
        Ok(())
    }
}

/// What a run did.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    pub stop: Stop,
    /// Commands sent to the plant.
    pub iterations: usize,
    /// The last PBVS error the law measured (metres, radians).
    pub measured_error: Option<(f64, f64)>,
    /// The true PBVS error at the end (metres, radians).
    pub true_error: (f64, f64),
    /// Time in the law alone, and in the whole loop, seconds.
    pub law_seconds: f64,
    pub loop_seconds: f64,
}

impl Outcome {
    pub fn converged(&self) -> bool {
        self.stop == Stop::Converged
    }

    /// [`Stop::describe`] at the run's last iteration.
    pub fn stop_reason(&self) -> String {
        self.stop.describe(self.iterations)
    }
}

/// One run: the world, the plant, the perception, the law and its tasks.
pub struct ServoLoop<'a> {
    pub scene: &'a Scene,
    pub plant: &'a mut dyn VelocityRobot,
    pub perception: &'a mut Perception,
    pub law: &'a mut Law,
    pub targets: &'a Targets,
    pub tasks: Tasks,
    pub settings: LoopSettings,
}

impl ServoLoop<'_> {
    /// Runs to a [`Stop`]; `interrupted` is polled once per iteration.
    pub fn run(
        mut self,
        observers: &mut [&mut dyn Observer],
        interrupted: &dyn Fn() -> bool,
    ) -> Result<Outcome, LoopError> {
        let start = Instant::now();
        let mut truth = Truth {
            iteration: 0,
            time: 0.0,
            plant: PlantState::read(self.plant)?,
            c_m_o: Pose::identity(),
            cd_m_c: Pose::identity(),
            nodes: Vec::with_capacity(self.targets.nodes.len()),
            dots: Vec::new(),
        };
        let mut measured_error = None;
        let mut law_seconds = 0.0;
        let mut stall = self.settings.stall.map(StallWatch::new);
        let mut escaping = false;
        let mut k = 0;
        let (stop, measurement) = loop {
            self.observe_truth(k, &mut truth)?;
            for o in observers.iter_mut() {
                o.truth(&truth)?;
            }
            let measurement = self.perceive(&truth)?;
            let (c_m_o, landmark) = match self.trusted(&measurement) {
                Ok(found) => found,
                Err(lost) => break (Stop::Lost(lost), Some(measurement)),
            };
            let measured_cd_m_c = self.targets.cd_m_o * c_m_o.inverse();
            measured_error = Some((measured_cd_m_c.translation.vector.norm(), measured_cd_m_c.rotation.angle()));
            if let Some(stop) = self.converged(&measured_cd_m_c, &truth) {
                break (stop, Some(measurement));
            }
            if let Some(watch) = stall.as_mut() {
                let tolerances = (self.settings.translation_tolerance, self.settings.rotation_tolerance);
                let r = measured_error.map_or(f64::INFINITY, |e| StallWatch::normalised(e, tolerances));
                if let Some(reference) = watch.update(k, r, escaping) {
                    let window = self.settings.stall.map_or(0, |s| s.window);
                    break (Stop::Stalled { window, reference }, Some(measurement));
                }
            }
            if k == self.settings.max_iterations {
                break (Stop::IterationLimit(k), Some(measurement));
            }
            if interrupted() {
                break (Stop::Interrupted, Some(measurement));
            }
            let clock = Instant::now();
            let command = self.command(&c_m_o, &measured_cd_m_c, landmark, &truth.plant)?;
            law_seconds += clock.elapsed().as_secs_f64();
            let command = match command.and_then(|c| self.guard(c, &truth.plant)) {
                Ok(command) => command,
                Err(stop) => break (stop, Some(measurement)),
            };
            let step = Step {
                truth: &truth,
                measurement: &measurement,
                measured_cd_m_c: &measured_cd_m_c,
                groups: self.tasks.groups(),
                command: &command,
                perception: self.perception,
            };
            for o in observers.iter_mut() {
                o.step(&step)?;
            }
            escaping = command.step.as_ref().is_some_and(|s| s.alpha > 1.0 + ESCAPE_ACTING);
            let applied = self.plant.apply_joint_velocity(&command.q_dot)?;
            let camera_twist = Vector6::from_iterator((&truth.plant.c_w_j * applied).iter().copied());
            self.perception.moved(&camera_twist, self.plant.period());
            k += 1;
        };
        let ending =
            Ending { truth: &truth, measurement: measurement.as_ref(), stop: &stop, perception: self.perception };
        for o in observers.iter_mut() {
            o.end(&ending)?;
        }
        Ok(Outcome {
            true_error: (truth.cd_m_c.translation.vector.norm(), truth.cd_m_c.rotation.angle()),
            stop,
            iterations: k,
            measured_error,
            law_seconds,
            loop_seconds: start.elapsed().as_secs_f64(),
        })
    }

    /// Stage 1: the plant's state and the true poses, nodes and (when watched) dots.
    pub fn observe_truth(&self, k: usize, truth: &mut Truth) -> Result<(), LoopError> {
        let scene = self.scene;
        truth.iteration = k;
        truth.time = k as f64 * self.plant.period();
        truth.plant = PlantState::read(self.plant)?;
        truth.c_m_o = scene.c_m_o(&truth.plant.f_m_c);
        truth.cd_m_c = self.targets.cd_m_o * truth.c_m_o.inverse();
        let c_m_o = truth.c_m_o;
        truth.nodes.clear();
        truth.nodes.extend(self.targets.nodes.iter().map(|n| (c_m_o * n).coords));
        if self.settings.watch_eye_to_hand {
            let c2_m_o2 = scene.c2_m_o2(&truth.plant.f_m_c);
            truth.dots.clear();
            truth.dots.extend(self.targets.dots.iter().map(|d| (c2_m_o2 * d).coords));
        }
        Ok(())
    }

    /// Stage 2: the measurement with the camera truly at fMc.
    pub fn perceive(&mut self, truth: &Truth) -> Result<Measurement, LoopError> {
        let landmark = self.tasks.case().uses_eye_to_hand();
        if let Perception::Ideal(health) = self.perception {
            // The truth of stage 1 already holds what ideal perception returns.
            let f_m_c = &truth.plant.f_m_c;
            return Ok(ideal_from_truth(self.scene, f_m_c, &truth.c_m_o, &truth.nodes, health, landmark));
        }
        self.perception.perceive(self.scene, &truth.plant.f_m_c, landmark)
    }

    /// The measured cMo, and the landmark when the case uses it; the sensor lost otherwise.
    fn trusted<'m>(&self, measurement: &'m Measurement) -> Result<(Pose, Option<&'m LandmarkMeasurement>), Lost> {
        let c_m_o = measurement.c_m_o.clone()?;
        if !self.tasks.case().uses_eye_to_hand() {
            return Ok((c_m_o, None));
        }
        match &measurement.landmark {
            Ok(landmark) => Ok((c_m_o, Some(landmark))),
            Err(lost) => Err(lost.clone()),
        }
    }

    /// Stage 3: converged on the measured PBVS error; a wrong measured pose is flagged.
    pub fn converged(&self, measured_cd_m_c: &Pose, truth: &Truth) -> Option<Stop> {
        let s = &self.settings;
        let within = |pose: &Pose, factor: f64| {
            pose.translation.vector.norm() < factor * s.translation_tolerance
                && pose.rotation.angle() < factor * s.rotation_tolerance
        };
        if !within(measured_cd_m_c, 1.0) {
            return None;
        }
        if within(&truth.cd_m_c, s.tracker_off_factor) {
            Some(Stop::Converged)
        } else {
            Some(Stop::TrackerOff {
                translation: truth.cd_m_c.translation.vector.norm(),
                rotation: truth.cd_m_c.rotation.angle(),
            })
        }
    }

    /// Stage 4: the groups of the case from the measurement, and the law's command.
    pub fn command(
        &mut self,
        c_m_o: &Pose,
        measured_cd_m_c: &Pose,
        landmark: Option<&LandmarkMeasurement>,
        plant: &PlantState,
    ) -> Result<Result<Command, Stop>, LoopError> {
        self.tasks.update(c_m_o, measured_cd_m_c, landmark, plant, self.scene, self.targets);
        let limits = self.plant.joint_limits();
        let joints = plant.q.as_ref().zip(limits.as_ref());
        let inputs = LawInputs {
            groups: self.tasks.groups(),
            cd_m_c: measured_cd_m_c,
            c_v_e: &plant.c_v_e,
            e_j_e: &plant.e_j_e,
            joints,
            nodes: self.tasks.observed_nodes(),
            desired_nodes: &self.targets.desired_nodes,
        };
        Ok(match self.law.command(&inputs)? {
            LawCommand::Velocity { q_dot, lambda, step } => Ok(Command {
                scale: 1.0,
                q_dot: DVector::zeros(0),
                camera_velocity: Vector6::zeros(),
                raw: q_dot,
                lambda,
                step,
            }),
            LawCommand::Stop(reason) => Err(Stop::LawStopped(reason)),
        })
    }

    /// Stage 5: a non-finite command is never sent; with the step guard, the command is scaled
    /// so that no constrained feature crosses more than its share of a margin band.
    pub fn guard(&self, mut command: Command, plant: &PlantState) -> Result<Command, Stop> {
        if command.raw.len() != plant.joints() || !command.raw.iter().all(|v| v.is_finite()) {
            return Err(Stop::NonFiniteCommand);
        }
        command.scale = self
            .settings
            .step_guard
            .map_or(1.0, |f| step_scale(self.tasks.groups(), &command.raw, self.plant.period(), f));
        command.q_dot = &command.raw * command.scale;
        command.camera_velocity = Vector6::from_iterator((&plant.c_w_j * &command.q_dot).iter().copied());
        Ok(command)
    }
}
