//! The feedforward: the reference state of all four coordinates and the drive forces from
//! the references y_L, φ_L and their derivatives. [`flat`] is the flat inverse of the
//! linear model (the paper's), [`statics`] its static terms replaced by the nonlinear
//! model's (`exact_static_feedforward`), [`hoisting`] the flat inverse along the hoist's
//! planned rope length (`hoist`); `reference_state` is what the tick and the envelope use.

pub mod flat;
pub mod hoisting;
pub mod statics;

use crate::config::{Config, Measurement};
use crate::tick::feedforward::flat::ReferenceState;
use crate::tick::trajectory::Derivatives;

/// The reference state of the feedforward: the flat inverse, with the exact static
/// relations when configured.
pub(crate) fn reference_state(cfg: &Config, m: &Measurement, wy: &Derivatives, wphi: &Derivatives) -> ReferenceState {
    reference_state_with(cfg, &flat::Coefficients::of(&cfg.model, &m.op), wy, wphi, None)
}

/// [`reference_state`] with the operating point's coefficients known, and (sin φ_L, cos φ_L)
/// of the reference if the caller has them (the tick's, by `fast_math`).
pub(crate) fn reference_state_with(
    cfg: &Config,
    c: &flat::Coefficients,
    wy: &Derivatives,
    wphi: &Derivatives,
    sin_cos_phi: Option<(f64, f64)>,
) -> ReferenceState {
    let mut r = flat::reference_with(cfg.mode, c, wy, wphi);
    if cfg.exact_static_feedforward {
        let (trig, tan) = trig_of(cfg, wphi[0], sin_cos_phi);
        statics::apply_with(&mut r, cfg.mode, c, wphi, trig, tan);
    }
    r
}

/// sin, cos and tan of φ_L,ref: the caller's sin and cos, and with `fast_math` their quotient
/// for the tangent ([`crate::tick::fastmath`]); without them the library's.
fn trig_of(cfg: &Config, phi: f64, sin_cos_phi: Option<(f64, f64)>) -> ((f64, f64), f64) {
    match sin_cos_phi {
        Some((sin, cos)) if cfg.fast_math => ((sin, cos), sin / cos),
        Some(trig) => (trig, phi.tan()),
        None => (phi.sin_cos(), phi.tan()),
    }
}

/// [`reference_state_with`] along the hoist's planned rope length `wl` (derivatives 0…4):
/// the exact statics then hold the load's apparent weight m_L (g − l̈).
pub(crate) fn reference_state_hoisting(
    cfg: &Config,
    c: &flat::Coefficients,
    wy: &Derivatives,
    wphi: &Derivatives,
    wl: &Derivatives,
    sin_cos_phi: Option<(f64, f64)>,
) -> ReferenceState {
    let (mut r, apparent) = hoisting::reference(cfg.mode, c, wy, wphi, wl);
    if cfg.exact_static_feedforward {
        let (trig, tan) = trig_of(cfg, wphi[0], sin_cos_phi);
        let at_apparent = flat::Coefficients { g: apparent, weight: c.m * apparent, ..*c };
        statics::apply_with(&mut r, cfg.mode, &at_apparent, wphi, trig, tan);
    }
    r
}
