//! The four cases of §V: which feature groups the law uses.

use serde::Serialize;

/// §V-A to §V-D.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
pub enum Case {
    /// PBVS alone, H = I₆ (§V-A).
    Pbvs,
    /// + eye-in-hand visibility of the object nodes (§V-B).
    EyeInHandVisibility,
    /// + eye-to-hand visibility of the landmark dots (§V-C).
    EyeToHandVisibility,
    /// + joint positions with minimal weights and the progress parameter (§V-D).
    JointLimits,
}

impl Case {
    pub const ALL: [Case; 4] = [Case::Pbvs, Case::EyeInHandVisibility, Case::EyeToHandVisibility, Case::JointLimits];

    /// The paper's number of the case.
    pub fn number(&self) -> u8 {
        match self {
            Case::Pbvs => 0,
            Case::EyeInHandVisibility => 1,
            Case::EyeToHandVisibility => 2,
            Case::JointLimits => 3,
        }
    }

    pub fn from_number(n: u8) -> Option<Case> {
        Case::ALL.into_iter().find(|c| c.number() == n)
    }

    pub fn uses_eye_in_hand_visibility(&self) -> bool {
        *self >= Case::EyeInHandVisibility
    }

    pub fn uses_eye_to_hand(&self) -> bool {
        *self >= Case::EyeToHandVisibility
    }

    pub fn uses_joints(&self) -> bool {
        *self == Case::JointLimits
    }

    pub fn description(&self) -> &'static str {
        match self {
            Case::Pbvs => "PBVS alone",
            Case::EyeInHandVisibility => "PBVS + eye-in-hand visibility",
            Case::EyeToHandVisibility => "+ eye-to-hand visibility",
            Case::JointLimits => "+ joint limits (minimal weights)",
        }
    }
}

/// The reference s* of the joint features (§V-D), the scenario's `[tasks] joint_reference`.
///
/// §III-C1 assumes a constrained feature's reference lies in its confidence interval, and §IV-B
/// (eq 48) says that a desired position outside the safe interval is then not the minimum of the
/// weighted task, hence the progress parameter (eq 49), which §V-D uses because the desired
/// position is likely to lie outside the joints' safe interval. With s* = the joints at the
/// goal, e = 0 there and eq 49 could change nothing: the paper's text reads s* as a reference
/// inside the safe interval, its centre.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JointReference {
    /// The centre of each joint's range (inside its safe interval).
    #[default]
    Centre,
    /// The joints at the desired pose.
    Goal,
}

/// Which positioning task the law is given (the scenario's `[tasks] positioning`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Positioning {
    /// s_3d, 6 features for 6 joints (§V-A): the paper's experiment.
    #[default]
    Pbvs,
    /// The object nodes as image points (IBVS): more features than joints, so the task alone
    /// can meet a joint limit in a local minimum (§IV-A, Fig. 7).
    ImagePoints,
}
