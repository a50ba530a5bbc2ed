//! Other ways to handle the same constraints, for side-by-side comparison with the weighted
//! control law: a QP with velocity dampers on ViSP's `vpQuadProg`.

pub mod velocity_damper_qp;
