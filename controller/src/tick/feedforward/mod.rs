//! The feedforward: the reference state of all four coordinates and the drive forces from
//! the references y_L, φ_L and their derivatives. [`flat`] is the flat inverse of the
//! linear model (the paper's), [`statics`] its static terms replaced by the nonlinear
//! model's (`exact_static_feedforward`); `reference_state` is what the tick and the
//! envelope use.

pub mod flat;
pub mod statics;

use crate::config::{Config, Measurement};
use crate::tick::feedforward::flat::ReferenceState;
use crate::tick::trajectory::Derivatives;

/// The reference state of the feedforward: the flat inverse, with the exact static
/// relations when configured.
pub(crate) fn reference_state(cfg: &Config, m: &Measurement, wy: &Derivatives, wphi: &Derivatives) -> ReferenceState {
    let mut r = flat::reference(cfg.mode, &cfg.model, &m.op, wy, wphi);
    if cfg.exact_static_feedforward {
        crate::tick::feedforward::statics::apply(&mut r, cfg.mode, &cfg.model, &m.op, wphi);
    }
    r
}
