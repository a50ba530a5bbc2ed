//! Feature types and their interaction matrices; each writes its rows of Ĵ = L ⁱW_e ᵉJ_q (eq 6).

pub mod eye_to_hand_point;
pub mod image_point;
pub mod joint_position;
pub mod pbvs;
