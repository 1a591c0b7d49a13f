//! Named changes of the default parameter values: one configuration of each loop structure
//! the certificates know, for the analyses and the checks of the certificates' numerics.

use crate::interfaces::variables::*;

/// A named change of the default parameter values.
pub type Variant = (&'static str, fn(&mut fmu::Values));

/// The defaults and one configuration of each loop structure the certificates know (both
/// designs, the paper's observer, the integrators, the load-moment observer, observers
/// off): what a change of the certificates' numerics is checked against.
pub fn structure_variants() -> [Variant; 8] {
    [
        ("defaults", |_| {}),
        ("paper", |v| v.set_enumeration(DESIGN, 0)),
        ("paper as published", |v| {
            v.set_enumeration(DESIGN, 0);
            v.set_boolean(FRICTION_AWARE_OBSERVER, false);
            v.set_boolean(EXACT_STATIC_FEEDFORWARD, false);
        }),
        ("coupled without integrators", |v| v.set_boolean(INTEGRAL_ACTION, false)),
        ("coupled with both integrators", |v| v.set_boolean(INTEGRAL_Y_L, true)),
        ("coupled, load-moment observer", |v| v.set_boolean(LOAD_MOMENT_OBSERVER, true)),
        ("paper, load-moment observer", |v| {
            v.set_enumeration(DESIGN, 0);
            v.set_boolean(LOAD_MOMENT_OBSERVER, true);
        }),
        ("observers off", |v| v.set_boolean(OBSERVER, false)),
    ]
}
