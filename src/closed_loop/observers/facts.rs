//! The facts of a run taken from the truth, where they happen: when the object or the landmark
//! first left its image, when a joint first passed its limit, the smallest signed margins, and how
//! many iterations had a constraint violated; plus the largest weight of each constraint group.

use super::super::run::{Ending, Observer, Step, Stop, Truth};
use super::super::LoopError;
use crate::perception::measurement::Sensor;
use crate::robot::JointLimits;
use crate::world::scenario::CameraModel;

/// The first time a joint passed its limit.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct JointPass {
    pub iteration: usize,
    /// 1-based, as in the paper's figures.
    pub joint: usize,
    pub value: f64,
    pub limit: f64,
}

/// Facts from the truth (never from the measurement).
#[derive(Debug, Clone, PartialEq)]
pub struct Facts {
    eye_in_hand: CameraModel,
    eye_to_hand: CameraModel,
    joint_limits: Option<JointLimits>,
    /// Iteration at which the eye-in-hand measurement was lost.
    pub object_lost_at: Option<usize>,
    /// First iteration with an object node outside the eye-in-hand image.
    pub object_left_view_at: Option<usize>,
    /// First iteration with a landmark dot outside the eye-to-hand image (when watched).
    pub landmark_left_view_at: Option<usize>,
    /// The first pass of each joint that passed its limit, in the order they happened.
    pub joints_passed: Vec<JointPass>,
    /// Smallest signed distance of a node / dot to its image border, pixels (negative outside).
    pub eye_in_hand_min_margin_px: f64,
    pub eye_to_hand_min_margin_px: f64,
    /// Smallest signed distance of a joint to its limit (m or rad; negative: passed).
    pub joint_min_margin: f64,
    /// The same for each joint (q1 first).
    pub joint_min_margins: Vec<f64>,
    /// Smallest over the run of the margin that a third of the landmark's dots are beyond:
    /// the ⌈n/3⌉-th smallest signed dot margin of an iteration, pixels (−10: a third of the
    /// dots 10 px or more outside the eye-to-hand image).
    pub eye_to_hand_third_min_margin_px: f64,
    /// Distance from the eye-in-hand camera to the object frame's origin, at the first
    /// iteration and at its largest, metres ("moves away from the object", §V-B).
    pub object_distance_start_m: Option<f64>,
    pub object_distance_max_m: f64,
    /// Iterations with a node outside the image, a dot outside the image, a joint past its limit.
    pub eye_in_hand_violations: usize,
    pub eye_to_hand_violations: usize,
    pub joint_violations: usize,
    /// Largest applied weight of each constraint group (name, weight), in the law's group order.
    pub max_weights: Vec<(String, f64)>,
}

impl Facts {
    pub fn new(eye_in_hand: CameraModel, eye_to_hand: CameraModel, joint_limits: Option<JointLimits>) -> Self {
        let joints = joint_limits.as_ref().map_or(0, |l| l.len());
        Facts {
            eye_in_hand,
            eye_to_hand,
            joint_limits,
            object_lost_at: None,
            object_left_view_at: None,
            landmark_left_view_at: None,
            joints_passed: Vec::new(),
            eye_in_hand_min_margin_px: f64::INFINITY,
            eye_to_hand_min_margin_px: f64::INFINITY,
            joint_min_margin: f64::INFINITY,
            joint_min_margins: vec![f64::INFINITY; joints],
            eye_to_hand_third_min_margin_px: f64::INFINITY,
            object_distance_start_m: None,
            object_distance_max_m: 0.0,
            eye_in_hand_violations: 0,
            eye_to_hand_violations: 0,
            joint_violations: 0,
            max_weights: Vec::new(),
        }
    }

    /// The first joint that passed its limit.
    pub fn joint_limit_passed(&self) -> Option<JointPass> {
        self.joints_passed.first().copied()
    }

    /// The largest weight over every constraint group (0 when none).
    pub fn max_constraint_weight(&self) -> f64 {
        self.max_weights.iter().map(|(_, w)| *w).fold(0.0, f64::max)
    }
}

impl Observer for Facts {
    fn truth(&mut self, truth: &Truth) -> Result<(), LoopError> {
        let k = truth.iteration;
        let size = |c: &CameraModel| (c.width, c.height);
        let margin = self.eye_in_hand.intrinsics.border_margin(&truth.nodes, size(&self.eye_in_hand));
        self.eye_in_hand_min_margin_px = self.eye_in_hand_min_margin_px.min(margin);
        if margin < 0.0 {
            self.eye_in_hand_violations += 1;
            self.object_left_view_at.get_or_insert(k);
        }
        let distance = truth.c_m_o.translation.vector.norm();
        self.object_distance_start_m.get_or_insert(distance);
        self.object_distance_max_m = self.object_distance_max_m.max(distance);
        if !truth.dots.is_empty() {
            let intrinsics = &self.eye_to_hand.intrinsics;
            let mut margins: Vec<f64> = truth
                .dots
                .iter()
                .map(|d| intrinsics.border_margin(std::iter::once(d), size(&self.eye_to_hand)))
                .collect();
            margins.sort_by(f64::total_cmp);
            let third = margins[truth.dots.len().div_ceil(3) - 1];
            self.eye_to_hand_third_min_margin_px = self.eye_to_hand_third_min_margin_px.min(third);
            let margin = margins[0];
            self.eye_to_hand_min_margin_px = self.eye_to_hand_min_margin_px.min(margin);
            if margin < 0.0 {
                self.eye_to_hand_violations += 1;
                self.landmark_left_view_at.get_or_insert(k);
            }
        }
        if let (Some(limits), Some(q)) = (&self.joint_limits, &truth.plant.q) {
            let mut violated = false;
            for j in 0..limits.len() {
                let margin = (q[j] - limits.lower[j]).min(limits.upper[j] - q[j]);
                self.joint_min_margin = self.joint_min_margin.min(margin);
                self.joint_min_margins[j] = self.joint_min_margins[j].min(margin);
                if margin < 0.0 {
                    violated = true;
                    if !self.joints_passed.iter().any(|p| p.joint == j + 1) {
                        let limit = if q[j] < limits.lower[j] { limits.lower[j] } else { limits.upper[j] };
                        self.joints_passed.push(JointPass { iteration: k, joint: j + 1, value: q[j], limit });
                    }
                }
            }
            self.joint_violations += usize::from(violated);
        }
        Ok(())
    }

    fn step(&mut self, step: &Step) -> Result<(), LoopError> {
        let Some(output) = &step.command.step else { return Ok(()) };
        if self.max_weights.is_empty() {
            self.max_weights =
                step.groups.iter().filter(|g| g.constraint.is_some()).map(|g| (g.name.clone(), 0.0)).collect();
        }
        let mut slot = 0;
        for (group, applied) in step.groups.iter().zip(&output.groups) {
            if group.constraint.is_none() {
                continue;
            }
            if let Some((_, max)) = self.max_weights.get_mut(slot) {
                *max = applied.weights.iter().copied().fold(*max, f64::max);
            }
            slot += 1;
        }
        Ok(())
    }

    fn end(&mut self, end: &Ending) -> Result<(), LoopError> {
        if let Stop::Lost(lost) = end.stop {
            if lost.sensor == Sensor::EyeInHand {
                self.object_lost_at = Some(end.truth.iteration);
            }
        }
        Ok(())
    }
}
