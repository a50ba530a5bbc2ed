//! What the law is asked to do in one run: the desired features and the bounds of every
//! constraint (the [`Targets`], fixed for the run), and the feature groups of the case rebuilt
//! in place at each iteration from the measurement and the plant ([`Tasks`]).

use super::error::LoopError;
use super::plant::PlantState;
use crate::control::config::RatioConstraintConfig;
use crate::control::{FeatureGroup, Interaction, Limits, Weighting};
use crate::geometry::Pose;
use crate::perception::measurement::LandmarkMeasurement;
use crate::robot::VelocityRobot;
use crate::tasks::{
    eye_to_hand_group, fill_eye_to_hand, fill_pbvs, fill_points, image_points_task, joint_group, observe, pbvs_group,
    visibility_group, Case, ImageBounds, JointReference, Positioning,
};
use crate::world::scenario::CameraModel;
use crate::world::scene::Scene;
use nalgebra::{DMatrix, DVector, Point3, Vector3};

/// How each constraint of §V is set: ratios and weighting per group, and how far inside the
/// eye-to-hand image a dot must stay to be measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskSettings {
    /// The positioning task: PBVS (§V-A) or the object's image points (Fig. 7).
    pub positioning: Positioning,
    /// Eye-in-hand visibility (§V-B): ρ = 5 %, generic weights.
    pub visibility: RatioConstraintConfig,
    /// Eye-to-hand visibility (§V-C): as the eye-in-hand one.
    pub eye_to_hand: RatioConstraintConfig,
    /// Joint limits (§V-D): ρ = 10 %, ρᵃ = 5 %, minimal weights.
    pub joints: RatioConstraintConfig,
    /// The bounds of s_ext are the eye-to-hand image borders moved inwards by this (pixels).
    pub eye_to_hand_inset_px: f64,
    /// Which interaction matrix Ĵ uses: desired-point Jacobians are kept only when needed.
    pub interaction: Interaction,
    /// The joint features' s* (the centre of their range by default).
    pub joint_reference: JointReference,
}

impl Default for TaskSettings {
    /// The paper's (§V-B to §V-D).
    fn default() -> Self {
        let visibility = RatioConstraintConfig { rho: 0.05, rho_a: None, weighting: Weighting::Generic };
        TaskSettings {
            positioning: Positioning::Pbvs,
            visibility,
            eye_to_hand: visibility,
            joints: RatioConstraintConfig { rho: 0.1, rho_a: Some(0.05), weighting: Weighting::Minimal },
            eye_to_hand_inset_px: 0.0,
            interaction: Interaction::Current,
            joint_reference: JointReference::default(),
        }
    }
}

/// The fixed parts of a run: desired features and the bounds of each constraint.
#[derive(Debug, Clone)]
pub struct Targets {
    /// The robot's number of joints, n: the columns of every Jacobian.
    pub joints: usize,
    /// Desired object pose in the eye-in-hand camera, c*Mo.
    pub cd_m_o: Pose,
    /// The object nodes (object frame): the 3D points of s_2d.
    pub nodes: Vec<Point3<f64>>,
    pub desired_nodes: Vec<Vector3<f64>>,
    /// The landmark dots (landmark frame o2) and where the calibrated models put them at the goal.
    pub dots: Vec<Point3<f64>>,
    pub desired_dots: Vec<Vector3<f64>>,
    /// The joints at the goal, when the case uses them.
    pub q_desired: Option<DVector<f64>>,
    /// The joint features' s* ([`TaskSettings::joint_reference`]), when the case uses them.
    pub joint_reference: Option<DVector<f64>>,
    pub eye_in_hand_limits: Vec<Limits>,
    pub eye_to_hand_limits: Vec<Limits>,
    pub joint_limits: Vec<Limits>,
}

impl Targets {
    /// The targets of a run to `cd_m_o` with the features of `case` on `plant`; the joints at the
    /// goal are `q_goal` when known, else the plant's inverse kinematics near its current joints.
    pub fn new(
        scene: &Scene,
        cd_m_o: Pose,
        q_goal: Option<&DVector<f64>>,
        plant: &dyn VelocityRobot,
        case: Case,
        settings: &TaskSettings,
    ) -> Result<Self, LoopError> {
        let nodes: Vec<Point3<f64>> = scene.object.nodes.iter().map(|n| Point3::from(*n)).collect();
        let desired_nodes = observe(&cd_m_o, &nodes);
        // The desired camera pose in the base frame, and the landmark seen from c2 there (through
        // the calibrated models, which is all the controller knows).
        let f_m_cd = scene.f_m_o * cd_m_o.inverse();
        let dots: Vec<Point3<f64>> = scene.landmark.dots().iter().map(|d| Point3::from(*d)).collect();
        let c2_m_o2_desired = scene.f_m_c2.calibrated.inverse() * f_m_cd * scene.c_m_o2.calibrated;
        let desired_dots = observe(&c2_m_o2_desired, &dots);
        let bounds = |name: &str, camera: &CameraModel, inset: f64, points: usize, c: &RatioConstraintConfig| {
            let b = ImageBounds::inset(&camera.intrinsics, camera.width, camera.height, inset);
            c.limits(name, &b.per_row(points)).map_err(LoopError::setup)
        };
        let eye_in_hand_limits = bounds("visibility", &scene.eye_in_hand, 0.0, nodes.len(), &settings.visibility)?;
        // A dot is measured only while its whole disc is in the image (landmark tracker): the
        // physical bounds of s_ext are the borders moved inwards.
        let eye_to_hand_limits = bounds(
            "eye_to_hand",
            &scene.eye_to_hand,
            settings.eye_to_hand_inset_px,
            dots.len(),
            &settings.eye_to_hand,
        )?;
        let (q_desired, joint_reference, joint_limits) = if case.uses_joints() {
            let q = match q_goal {
                Some(q) => Some(q.clone()),
                None => plant.joints_at(&f_m_cd)?,
            };
            let q = q.ok_or_else(|| {
                LoopError::setup(format!(
                    "the desired pose c*Mo = {:?} is out of the robot's reach",
                    crate::geometry::pose_to_vector(&cd_m_o)
                ))
            })?;
            let limits = plant.joint_limits().ok_or_else(|| LoopError::setup("the robot has no joint limits"))?;
            let bounds: Vec<(f64, f64)> = (0..limits.len()).map(|i| (limits.lower[i], limits.upper[i])).collect();
            let joint_limits = settings.joints.limits("joints", &bounds).map_err(LoopError::setup)?;
            let q_desired = q;
            let reference = match settings.joint_reference {
                JointReference::Centre => {
                    DVector::from_iterator(bounds.len(), bounds.iter().map(|(l, u)| 0.5 * (l + u)))
                }
                JointReference::Goal => q_desired.clone(),
            };
            (Some(q_desired), Some(reference), joint_limits)
        } else {
            (None, None, Vec::new())
        };
        Ok(Targets {
            joints: plant.joint_count(),
            cd_m_o,
            nodes,
            desired_nodes,
            dots,
            desired_dots,
            q_desired,
            joint_reference,
            eye_in_hand_limits,
            eye_to_hand_limits,
            joint_limits,
        })
    }
}

/// The feature groups of a case (eq 52), allocated once and updated in place.
#[derive(Debug, Clone)]
pub struct Tasks {
    case: Case,
    positioning: Positioning,
    groups: Vec<FeatureGroup>,
    /// Measured node points (x, y, Z), reused.
    observed: Vec<Vector3<f64>>,
}

/// Where each group sits in [`Tasks::groups`].
const POSITIONING: usize = 0;
const EYE_IN_HAND: usize = 1;

impl Tasks {
    /// The groups of `case`: the positioning task (PBVS, or the object's image points), then
    /// eye-in-hand visibility, eye-to-hand visibility and the joints as the case adds them
    /// (§V-A to §V-D).
    pub fn new(case: Case, targets: &Targets, settings: &TaskSettings) -> Self {
        let unit = DMatrix::identity(6, targets.joints);
        let positioning = match settings.positioning {
            Positioning::Pbvs => pbvs_group(&Pose::identity(), &unit),
            Positioning::ImagePoints => image_points_task(&targets.desired_nodes, &targets.desired_nodes, &unit),
        };
        let mut groups = vec![positioning];
        if case.uses_eye_in_hand_visibility() {
            groups.push(visibility_group(
                "eye_in_hand",
                &targets.desired_nodes,
                &targets.desired_nodes,
                &unit,
                targets.eye_in_hand_limits.clone(),
                settings.visibility.weighting,
            ));
        }
        if case.uses_eye_to_hand() {
            groups.push(eye_to_hand_group(
                "eye_to_hand",
                &targets.desired_dots,
                &targets.desired_dots,
                &Pose::identity(),
                &unit,
                targets.eye_to_hand_limits.clone(),
                settings.eye_to_hand.weighting,
            ));
        }
        if let (true, Some(reference)) = (case.uses_joints(), &targets.joint_reference) {
            groups.push(joint_group(reference, reference, targets.joint_limits.clone(), settings.joints.weighting));
        }
        if settings.interaction == Interaction::Current {
            for group in &mut groups {
                group.desired_jacobian = None;
            }
        }
        Tasks { case, positioning: settings.positioning, groups, observed: Vec::with_capacity(targets.nodes.len()) }
    }

    pub fn case(&self) -> Case {
        self.case
    }

    pub fn groups(&self) -> &[FeatureGroup] {
        &self.groups
    }

    /// The measured object nodes (x, y, Z) of the last update.
    pub fn observed_nodes(&self) -> &[Vector3<f64>] {
        &self.observed
    }

    /// Rebuilds every group from the measured cMo (and c*Mc, or the nodes, from it), the landmark (when the
    /// case uses it) and the plant, through the calibrated fMc2.
    pub fn update(
        &mut self,
        c_m_o: &Pose,
        cd_m_c: &Pose,
        landmark: Option<&LandmarkMeasurement>,
        plant: &PlantState,
        scene: &Scene,
        targets: &Targets,
    ) {
        let c_w_j = &plant.c_w_j;
        self.observed.clear();
        self.observed
            .extend(targets.nodes.iter().map(|n| crate::control::features::image_point::project(&(c_m_o * n).coords)));
        match self.positioning {
            Positioning::Pbvs => fill_pbvs(&mut self.groups[POSITIONING], cd_m_c, c_w_j),
            Positioning::ImagePoints => {
                fill_points(&mut self.groups[POSITIONING], &self.observed, &targets.desired_nodes, c_w_j)
            }
        }
        let mut next = EYE_IN_HAND;
        if self.case.uses_eye_in_hand_visibility() {
            fill_points(&mut self.groups[next], &self.observed, &targets.desired_nodes, c_w_j);
            next += 1;
        }
        if self.case.uses_eye_to_hand() {
            if let Some(landmark) = landmark {
                let c2_m_e = scene.f_m_c2.calibrated.inverse() * plant.f_m_e;
                fill_eye_to_hand(&mut self.groups[next], &landmark.dots, &targets.desired_dots, &c2_m_e, &plant.e_j_e);
            }
            next += 1;
        }
        if let (true, Some(q)) = (self.case.uses_joints(), &plant.q) {
            self.groups[next].value.copy_from_slice(q.as_slice());
        }
    }
}
