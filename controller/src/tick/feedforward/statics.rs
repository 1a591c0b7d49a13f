//! The static part of the feedforward from the nonlinear model (docs/model-and-control.md): a held
//! tilt φ_L rests where the load's centre of gravity hangs under the rope end,
//!
//!   b_C cos φ_L + s_L sin φ_L = 0, i.e. b_C = −s_L tan φ_L,
//!
//! and the carriage drive holds F_MC = m_L g sin φ_L. The flat inverse of the linear model
//! ([`crate::tick::feedforward::flat`]) uses the first terms of these, −s_L φ_L and m_L g φ_L; its
//! dynamic part (the φ̈_L and ÿ_L terms) stays as it is. [`apply`] replaces the static terms
//! of a reference state by the exact ones, with their time derivatives for the reference
//! velocity ḃ_C (friction feedforward, feedback) and acceleration b̈_C (drive force).

use crate::config::Mode;
use crate::model::{holding_force, moment_residual, ModelParameters, OperatingPoint};
use crate::tick::feedforward::flat::{Coefficients, ReferenceState};
use crate::tick::trajectory::Derivatives;

/// The rest relation b_C = −s_L tan φ_L and its first two time derivatives along φ_L(t).
pub fn rest_carriage(s_l: f64, phi: &Derivatives) -> [f64; 3] {
    rest_carriage_with(s_l, phi, phi[0].cos(), phi[0].tan())
}

/// [`rest_carriage`] with cos φ already known.
fn rest_carriage_with(s_l: f64, phi: &Derivatives, cos: f64, t: f64) -> [f64; 3] {
    let sec2 = 1.0 / cos.powi(2);
    // d/dt tan φ = sec²φ φ̇;  d²/dt² tan φ = sec²φ (φ̈ + 2 tan φ φ̇²)
    [-s_l * t, -s_l * sec2 * phi[1], -s_l * sec2 * (phi[2] + 2.0 * t * phi[1] * phi[1])]
}

/// Replaces the linear static terms −s_L φ_L (with derivatives) and m_L g φ_L of the carriage
/// reference by the exact rest relations; the dynamic terms of the flat inverse are kept.
/// With `Mode::None` only the static reference state is changed (it has no forces).
pub fn apply(r: &mut ReferenceState, mode: Mode, p: &ModelParameters, op: &OperatingPoint, phi: &Derivatives) {
    apply_with(r, mode, &Coefficients::of(p, op), phi, phi[0].sin_cos(), phi[0].tan());
}

/// [`apply`] with the operating point's coefficients and (sin φ_L, cos φ_L) of the
/// reference already known (the tick shares them with the load observer's carriage shift).
pub fn apply_with(
    r: &mut ReferenceState,
    mode: Mode,
    c: &Coefficients,
    phi: &Derivatives,
    (sin, cos): (f64, f64),
    tan: f64,
) {
    let s = c.s;
    // What feedforward::carriage used: φ_L, φ̇_L, φ̈_L in its static term (only φ_L for
    // Mode::None, whose reference is static).
    let used: Derivatives = match mode {
        Mode::None => [phi[0], phi[1], 0.0, 0.0, 0.0],
        _ => *phi,
    };
    let exact = rest_carriage_with(s, &used, cos, tan);
    let linear = [-s * used[0], -s * used[1], -s * used[2]];
    r.q[2] += exact[0] - linear[0];
    r.qd[2] += exact[1] - linear[1];
    if mode != Mode::None {
        // Row 3 of (1): J_MC k_GC² b̈_C + d_C ḃ_C + m_L g φ_L → the same with the exact terms.
        r.force_carriage +=
            c.carriage_inertia * (exact[2] - linear[2]) + c.d_c * (exact[1] - linear[1]) + holding_force(c.m, c.g, sin)
                - c.weight * phi[0];
    }
}

/// Makes the b-axis observer's model use the gravity terms of the nonlinear model at rest,
/// [m g sin φ_L, m g (b_C cos φ_L + s_L sin φ_L)], in place of its linear K q: the known
/// forces gain K q − G(q).
/// `sin_cos_phi`: sin and cos of the measured φ_L, m.q[1] (computed once per tick by the caller).
pub fn nonlinear_statics(
    m: &mut crate::estimation::observer::AxisMeasurement,
    m_l: f64,
    g: f64,
    s_l: f64,
    sin_cos_phi: (f64, f64),
) {
    let exact =
        nalgebra::Vector2::new(holding_force(m_l, g, sin_cos_phi.0), moment_residual(m_l, g, s_l, m.q[0], sin_cos_phi));
    m.coupling += m.model.k * m.q - exact;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tick::feedforward::flat as feedforward;

    const P: ModelParameters = ModelParameters(crane_interface::Mechanics::NOMINAL);
    const OP: OperatingPoint = OperatingPoint { l_R0: 4.85, m_L: 930.0 };

    #[test]
    fn a_held_tilt_puts_the_centre_of_gravity_under_the_rope_end() {
        for deg in [-20.0f64, -6.0, 0.0, 6.0, 15.0, 20.0] {
            let phi = deg.to_radians();
            let mut r = feedforward::reference(Mode::Central, &P, &OP, &[0.0; 5], &[phi, 0.0, 0.0, 0.0, 0.0]);
            apply(&mut r, Mode::Central, &P, &OP, &[phi, 0.0, 0.0, 0.0, 0.0]);
            let b = r.q[2];
            // b_C cos φ + s sin φ = 0: the load's moment about the rope end vanishes.
            assert!(moment_residual(OP.m_L, P.g, P.s_L, b, phi.sin_cos()).abs() < 1e-9, "{deg}°: b_C = {b}");
            // The drive holds the load's weight component along the carriage.
            let f = OP.m_L * P.g * phi.sin();
            assert!((r.force_carriage - f).abs() < 1e-9 * (1.0 + f.abs()), "{deg}°: {}", r.force_carriage);
            // And the trolley stands under the load: y_T = y_L.
            assert_eq!(r.q[0], 0.0);
        }
    }

    #[test]
    fn the_exact_relations_agree_with_the_linear_ones_to_first_order() {
        let phi = 1e-4;
        let exact = rest_carriage(P.s_L, &[phi, 0.0, 0.0, 0.0, 0.0])[0];
        assert!((exact + P.s_L * phi).abs() < 1e-12);
        // The difference is third order: s φ³ / 3.
        let phi = 0.2f64;
        let exact = rest_carriage(P.s_L, &[phi, 0.0, 0.0, 0.0, 0.0])[0];
        assert!(((exact + P.s_L * phi) + P.s_L * phi.powi(3) / 3.0).abs() < P.s_L * phi.powi(5));
    }

    #[test]
    fn the_derivatives_are_those_of_the_rest_relation_along_the_trajectory() {
        // φ(t) = 0.3 sin t: compare with central differences of −s tan φ(t).
        let phi_at = |t: f64| [0.3 * t.sin(), 0.3 * t.cos(), -0.3 * t.sin(), -0.3 * t.cos(), 0.3 * t.sin()];
        let b = |t: f64| rest_carriage(P.s_L, &phi_at(t))[0];
        let (t, h) = (0.7, 1e-4);
        let d = rest_carriage(P.s_L, &phi_at(t));
        assert!((d[1] - (b(t + h) - b(t - h)) / (2.0 * h)).abs() < 1e-7);
        assert!((d[2] - (b(t + h) - 2.0 * b(t) + b(t - h)) / (h * h)).abs() < 1e-5);
    }

    #[test]
    fn the_dynamic_part_of_the_flat_inverse_is_kept() {
        // Moving through 0°, the exact static terms change nothing to first order: the
        // reference equals the linear one where φ = 0.
        let phi = [0.0, 0.05, 0.02, -0.01, 0.003];
        let y = [0.0, 0.3, 0.1, 0.02, -0.01];
        let linear = feedforward::reference(Mode::Central, &P, &OP, &y, &phi);
        let mut exact = linear;
        apply(&mut exact, Mode::Central, &P, &OP, &phi);
        assert!((exact.q[2] - linear.q[2]).abs() < 1e-15);
        assert!((exact.qd[2] - linear.qd[2]).abs() < 1e-15);
        // b̈ differs by −2 s tan φ sec² φ φ̇² = 0 at φ = 0, and the force by the same.
        assert!((exact.force_carriage - linear.force_carriage).abs() < 1e-9);
        assert_eq!(exact.q[0], linear.q[0]);
        assert_eq!(exact.force_trolley, linear.force_trolley);
    }
}
