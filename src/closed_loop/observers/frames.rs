//! Both camera views of a run, annotated for people (tracked model, constrained points with the
//! active ones in orange as in Figs 16–17, the safe region of eq 11 in blue), through
//! [`FrameWriter`]: a PNG every few iterations and the video of every iteration.

use super::super::run::{Ending, Observer, Step};
use super::super::{LoopError, Perception};
use crate::perception::measurement::Measurement;
use crate::render::annotate::Highlights;
use crate::render::frames::FrameWriter;
use crate::world::scenario::CameraModel;
use crate::world::scene::Scene;
use nalgebra::{DVector, Point3};

pub struct Frames {
    writer: FrameWriter,
    nodes: Vec<Point3<f64>>,
    eye_in_hand: CameraModel,
    eye_to_hand: CameraModel,
    /// ρ of each view's visibility constraint, for the safe region drawn.
    rho: (f64, f64),
}

impl Frames {
    pub fn new(writer: FrameWriter, scene: &Scene, eye_in_hand_rho: f64, eye_to_hand_rho: f64) -> Self {
        Frames {
            writer,
            nodes: scene.object.nodes.iter().map(|n| Point3::from(*n)).collect(),
            eye_in_hand: scene.eye_in_hand,
            eye_to_hand: scene.eye_to_hand,
            rho: (eye_in_hand_rho, eye_to_hand_rho),
        }
    }

    /// Closes the video.
    pub fn finish(self) -> Result<(), LoopError> {
        self.writer.finish().map_err(LoopError::setup)
    }

    fn write(
        &mut self,
        iteration: usize,
        perception: &Perception,
        measurement: &Measurement,
        weights: &[(&str, &DVector<f64>)],
        last: bool,
    ) -> Result<(), LoopError> {
        let Some((eye_in_hand, eye_to_hand)) = perception.last_images() else { return Ok(()) };
        let (segments, node_pixels) = match &measurement.c_m_o {
            Ok(c_m_o) => (
                perception.model_segments(c_m_o).unwrap_or_default(),
                self.nodes.iter().filter_map(|n| self.eye_in_hand.intrinsics.project(&(c_m_o * n).coords)).collect(),
            ),
            Err(_) => (Vec::new(), Vec::new()),
        };
        let node_active = active_points(weights, "eye_in_hand", node_pixels.len());
        let dot_pixels = measurement.landmark.as_ref().map(|l| l.dot_pixels.clone()).unwrap_or_default();
        let dot_active = active_points(weights, "eye_to_hand", dot_pixels.len());
        let left = Highlights {
            model_segments: &segments,
            points: &node_pixels,
            active: &node_active,
            safe_region: Some(safe_region(&self.eye_in_hand, self.rho.0)),
        };
        let right = Highlights {
            model_segments: &[],
            points: &dot_pixels,
            active: &dot_active,
            safe_region: Some(safe_region(&self.eye_to_hand, self.rho.1)),
        };
        self.writer.write(iteration, (eye_in_hand, &left), (eye_to_hand, &right), last).map_err(LoopError::setup)
    }
}

impl Observer for Frames {
    fn step(&mut self, step: &Step) -> Result<(), LoopError> {
        let weights: Vec<(&str, &DVector<f64>)> = match &step.command.step {
            Some(output) => {
                step.groups.iter().zip(&output.groups).map(|(g, o)| (g.name.as_str(), &o.weights)).collect()
            }
            None => Vec::new(),
        };
        self.write(step.truth.iteration, step.perception, step.measurement, &weights, false)
    }

    fn end(&mut self, end: &Ending) -> Result<(), LoopError> {
        match end.measurement {
            Some(measurement) => self.write(end.truth.iteration, end.perception, measurement, &[], true),
            None => Ok(()),
        }
    }
}

/// Active points of a group: a point is active when the weight of its x or y row is not 0.
fn active_points(weights: &[(&str, &DVector<f64>)], group: &str, points: usize) -> Vec<bool> {
    match weights.iter().find(|(name, _)| *name == group) {
        Some((_, w)) => (0..points).map(|k| w[2 * k] > 0.0 || w[2 * k + 1] > 0.0).collect(),
        None => vec![false; points],
    }
}

/// The safe region of eq 11 in pixels for a camera and ratio ρ.
fn safe_region(camera: &CameraModel, rho: f64) -> [f64; 4] {
    let (w, h) = (camera.width as f64, camera.height as f64);
    [rho * w, rho * h, (1.0 - rho) * w, (1.0 - rho) * h]
}
