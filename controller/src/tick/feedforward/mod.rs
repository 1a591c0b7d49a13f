//! The feedforward: the reference state of all four coordinates and the drive forces from
//! the references y_L, φ_L and their derivatives. [`flat`] is the flat inverse of the
//! linear model (the paper's), [`statics`] its static terms replaced by the nonlinear
//! model's (`exact_static_feedforward`); [`reference_state`] is what the tick and the
//! envelope use.

pub mod flat;
pub mod statics;
