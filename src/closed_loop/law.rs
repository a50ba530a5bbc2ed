//! The control laws a closed-loop run can use: ours (eq 17 with the weights of a case), and the
//! references of `cservo compare`: ViSP's own `vpServo` tasks and a velocity-damper QP.

use super::error::LoopError;
use crate::control::weights::StallVelocity;
use crate::control::{Controller, ControllerSettings, FeatureGroup, StepOutput};
use crate::geometry::Pose;
use crate::robot::JointLimits;
use crate::tasks::Case;
use nalgebra::{DMatrix, DVector, Matrix6, Vector3};
#[cfg(feature = "visp")]
use {
    crate::baselines::velocity_damper_qp::{damped_qp_step, BoundedRow, DamperSettings, QpCommand},
    crate::visp::{Servo, ServoInteraction},
    nalgebra::{RowDVector, Vector6},
};

/// Which law drives the robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// The weighted law (eq 17) on the features of a case.
    Weighted(Case),
    /// `vpServo` PBVS, joint-space form, λ = 1.
    VispPbvs,
    /// `vpServo` PBVS + `secondaryTaskJointLimitAvoidance` (ρ = 0.1, ρ1 = 0.3, λ_tune = 0.7).
    VispPbvsJointLimits,
    /// `vpServo` PBVS with the object nodes stacked as image points, H = I.
    VispPbvsPoints,
    /// Least squares on the PBVS task under velocity dampers on every constraint of case 3,
    /// solved by `vpQuadProg`.
    DampedQp,
}

impl Method {
    /// The groups the law needs (features, and constraints to damp or to record).
    pub fn features(&self) -> Case {
        match self {
            Method::Weighted(case) => *case,
            Method::VispPbvs => Case::Pbvs,
            Method::VispPbvsJointLimits => Case::JointLimits,
            Method::VispPbvsPoints => Case::EyeInHandVisibility,
            Method::DampedQp => Case::JointLimits,
        }
    }

    pub fn name(&self) -> String {
        match self {
            Method::Weighted(case) => format!("weighted law, case {} ({})", case.number(), case.description()),
            Method::VispPbvs => "vpServo PBVS".to_owned(),
            Method::VispPbvsJointLimits => "vpServo PBVS + joint-limit avoidance".to_owned(),
            Method::VispPbvsPoints => "vpServo PBVS + 12 image points (H = I)".to_owned(),
            Method::DampedQp => "velocity-damper QP (vpQuadProg)".to_owned(),
        }
    }

    /// A short name for folders and tables.
    pub fn slug(&self) -> String {
        match self {
            Method::Weighted(case) => format!("case{}", case.number()),
            Method::VispPbvs => "visp_pbvs".to_owned(),
            Method::VispPbvsJointLimits => "visp_pbvs_joint_limits".to_owned(),
            Method::VispPbvsPoints => "visp_pbvs_points".to_owned(),
            Method::DampedQp => "damped_qp".to_owned(),
        }
    }
}

/// What a law needs at one iteration besides the groups.
pub struct LawInputs<'a> {
    pub groups: &'a [FeatureGroup],
    pub cd_m_c: &'a Pose,
    pub c_v_e: &'a Matrix6<f64>,
    /// The robot's Jacobian, 6 × n.
    pub e_j_e: &'a DMatrix<f64>,
    /// Joints and their limits, on a robot that has them.
    pub joints: Option<(&'a DVector<f64>, &'a JointLimits)>,
    /// Current and desired (x, y, Z) of the object nodes.
    pub nodes: &'a [Vector3<f64>],
    pub desired_nodes: &'a [Vector3<f64>],
}

/// A law's answer.
pub enum LawCommand {
    Velocity {
        q_dot: DVector<f64>,
        lambda: f64,
        /// The weighted law's step (weights, rank, crossings), for its record.
        step: Option<StepOutput>,
    },
    /// The law cannot give a command (QP infeasible, controller refusal): the robot stops.
    Stop(String),
}

/// A law with its state across iterations. Without the `visp` feature, the weighted law only.
pub enum Law {
    Weighted(Box<Controller>),
    #[cfg(feature = "visp")]
    Visp {
        servo: Box<Servo>,
        joint_limits: bool,
    },
    #[cfg(feature = "visp")]
    Qp(DamperSettings),
}

impl Law {
    pub fn new(method: Method, settings: ControllerSettings, points: usize) -> Result<Self, LoopError> {
        Ok(match method {
            Method::Weighted(_) => Law::Weighted(Box::new(Controller::new(settings))),
            #[cfg(not(feature = "visp"))]
            _ => {
                let _ = points;
                return Err(LoopError::setup(format!("{} needs the `visp` feature", method.name())));
            }
            #[cfg(feature = "visp")]
            Method::VispPbvs | Method::VispPbvsJointLimits | Method::VispPbvsPoints => {
                let stacked = if method == Method::VispPbvsPoints { points } else { 0 };
                let mut servo = Servo::new_pbvs(ServoInteraction::Current, stacked)?;
                servo.set_constant_gain(1.0)?;
                Law::Visp { servo: Box::new(servo), joint_limits: method == Method::VispPbvsJointLimits }
            }
            #[cfg(feature = "visp")]
            Method::DampedQp => Law::Qp(DamperSettings::default()),
        })
    }

    pub fn command(&mut self, inputs: &LawInputs) -> Result<LawCommand, LoopError> {
        match self {
            Law::Weighted(controller) => {
                if controller.settings.escape.velocity == StallVelocity::Effector {
                    controller.set_effector_jacobian(inputs.e_j_e);
                }
                match controller.step(inputs.groups) {
                    Ok(step) => {
                        Ok(LawCommand::Velocity { q_dot: step.q_dot.clone(), lambda: step.lambda, step: Some(step) })
                    }
                    Err(e) => Ok(LawCommand::Stop(format!("controller refused: {e}"))),
                }
            }
            #[cfg(feature = "visp")]
            Law::Visp { servo, joint_limits } => {
                let six = |what: &str, m: &DMatrix<f64>| {
                    (m.shape() == (6, 6)).then(|| Matrix6::from_column_slice(m.as_slice())).ok_or_else(|| {
                        LoopError::setup(format!(
                            "ViSP's vpServo here drives six joints; the {what} is {}×{}",
                            m.nrows(),
                            m.ncols()
                        ))
                    })
                };
                servo.set_robot(inputs.c_v_e, &six("robot Jacobian", inputs.e_j_e)?)?;
                servo.set_pbvs(inputs.cd_m_c)?;
                let stacked = (servo.rows() - 6) / 2;
                for (i, (now, desired)) in inputs.nodes.iter().zip(inputs.desired_nodes).take(stacked).enumerate() {
                    servo.set_point(i, now, desired)?;
                }
                let mut q_dot = servo.compute()?;
                if *joint_limits {
                    let (q, limits) = inputs
                        .joints
                        .ok_or_else(|| LoopError::setup("joint-limit avoidance needs a plant with joints"))?;
                    let vector = |v: &DVector<f64>| Vector6::from_column_slice(v.as_slice());
                    q_dot += servo.joint_limit_avoidance(
                        &vector(q),
                        &q_dot,
                        &vector(&limits.lower),
                        &vector(&limits.upper),
                        0.1,
                        0.3,
                        0.7,
                    )?;
                }
                Ok(LawCommand::Velocity {
                    q_dot: DVector::from_column_slice(q_dot.as_slice()),
                    lambda: 1.0,
                    step: None,
                })
            }
            #[cfg(feature = "visp")]
            Law::Qp(settings) => {
                let task = &inputs.groups[0];
                let mut rows = Vec::new();
                for group in inputs.groups.iter().skip(1) {
                    let Some(constraint) = &group.constraint else { continue };
                    for (r, limits) in constraint.limits.iter().enumerate() {
                        rows.push(BoundedRow {
                            value: group.value[r],
                            lower: limits.lower,
                            upper: limits.upper,
                            jacobian: RowDVector::from_iterator(
                                group.jacobian.ncols(),
                                group.jacobian.row(r).iter().copied(),
                            ),
                        });
                    }
                }
                let jacobian: &DMatrix<f64> = &task.jacobian;
                Ok(match damped_qp_step(jacobian, &task.error(), 1.0, &rows, settings)? {
                    QpCommand::Velocity { q_dot, .. } => LawCommand::Velocity { q_dot, lambda: 1.0, step: None },
                    QpCommand::Infeasible => {
                        LawCommand::Stop("the velocity dampers cannot all hold (QP infeasible)".to_owned())
                    }
                })
            }
        }
    }
}
