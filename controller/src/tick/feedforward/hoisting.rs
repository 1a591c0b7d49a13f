//! The flat inverse for a varying rope (`hoist`): the rope length l(t) is the hoist's planned
//! reference with its derivatives 1…4. Linearised in φ_R, b_C, φ_L about the hanging load
//! but exact in l(t), rows 2 and 4 of the Lagrange equations read (docs/model-and-control.md,
//! "The flat inverse for a varying rope")
//!
//!   m_L (ÿ_L + (g − l̈) φ_R) = 0
//!   J_Lx φ̈_L + m_L s_L ÿ_L + m_L (g − l̈)(b_C + s_L φ_L) = 0
//!
//! with y_L = y_T + l φ_R + b_C + s_L φ_L: the rope's Coriolis term 2 l̇ φ̇_R sits inside ÿ_L
//! and cancels. So the constant-rope relations hold with the rope's length l(t) and the
//! apparent gravity G = g − l̈ in place of l and g:
//!
//!   φ_R = −ÿ_L / G
//!   b_C = −s_L φ_L − (J_Lx / (m_L G)) φ̈_L − (s_L / G) ÿ_L
//!   y_T = y_L + ((l + s_L)/G) ÿ_L + (J_Lx/(m_L G)) φ̈_L
//!   F_MT = (m_T + J_MT k_GT²) ÿ_T + m_L ÿ_L + d_T ẏ_T
//!   F_MC = m_L ÿ_L + J_MC k_GC² b̈_C + d_C ḃ_C + m_L G φ_L
//!
//! differentiated along l(t), G(t) (which brings in l⁽³⁾ and l⁽⁴⁾). At l̇ = l̈ = … = 0 they are
//! [`crate::tick::feedforward::flat`]'s.

use crate::config::Mode;
use crate::tick::feedforward::flat::{Coefficients, ReferenceState};
use crate::tick::trajectory::Derivatives;

/// x h with h = 1/G and their first two derivatives: (x h)' = x' h + x h',
/// (x h)'' = x'' h + 2 x' h' + x h''.
fn over_g(x: [f64; 3], h: [f64; 3]) -> [f64; 3] {
    [x[0] * h[0], x[1] * h[0] + x[0] * h[1], x[2] * h[0] + 2.0 * x[1] * h[1] + x[0] * h[2]]
}

/// h = 1/G, G = g − l̈, and its derivatives: h' = −G'/G², h'' = −G''/G² + 2 G'²/G³.
pub fn inverse_gravity(g: f64, l: &Derivatives) -> [f64; 3] {
    let (big_g, dg, ddg) = (g - l[2], -l[3], -l[4]);
    let h = 1.0 / big_g;
    [h, -dg * h * h, -ddg * h * h + 2.0 * dg * dg * h * h * h]
}

/// y_T, φ_R (value and two derivatives each) and the trolley force from w_y (and w_φ).
fn trolley(
    c: &Coefficients,
    y: &Derivatives,
    phi: &Derivatives,
    l: &Derivatives,
    h: [f64; 3],
) -> ([f64; 3], [f64; 3], f64) {
    let j_over_m = c.c_phi * c.g;
    let lever = l[0] + c.s;
    // A = (l + s) ÿ_L + (J/m) φ̈_L and its derivatives along l(t).
    let a = [
        lever * y[2] + j_over_m * phi[2],
        l[1] * y[2] + lever * y[3] + j_over_m * phi[3],
        l[2] * y[2] + 2.0 * l[1] * y[3] + lever * y[4] + j_over_m * phi[4],
    ];
    let ah = over_g(a, h);
    let yt = [y[0] + ah[0], y[1] + ah[1], y[2] + ah[2]];
    let yh = over_g([y[2], y[3], y[4]], h);
    let pr = [-yh[0], -yh[1], -yh[2]];
    let force = c.trolley_mass * yt[2] + c.m * y[2] + c.d_t * yt[1];
    (yt, pr, force)
}

/// b_C, φ_L and the carriage force from w_φ (and w_y).
fn carriage(c: &Coefficients, y: &Derivatives, phi: &Derivatives, g: f64, h: [f64; 3]) -> ([f64; 3], [f64; 3], f64) {
    let (s, j_over_m) = (c.s, c.c_phi * c.g);
    // B = (J/m) φ̈_L + s ÿ_L.
    let bh = over_g([j_over_m * phi[2] + s * y[2], j_over_m * phi[3] + s * y[3], j_over_m * phi[4] + s * y[4]], h);
    let bc = [-s * phi[0] - bh[0], -s * phi[1] - bh[1], -s * phi[2] - bh[2]];
    let force = c.m * y[2] + c.carriage_inertia * bc[2] + c.d_c * bc[1] + c.m * g * phi[0];
    (bc, [phi[0], phi[1], phi[2]], force)
}

const AT_REST: Derivatives = [0.0; 5];

/// The reference state along the hoist's planned rope length `l` (derivatives 0…4), and the
/// apparent gravity G = g − l̈ it was computed with (the exact statics use it too).
/// `Mode::None` is static: the rope at rest at l(t).
pub fn reference(
    mode: Mode,
    c: &Coefficients,
    y: &Derivatives,
    phi: &Derivatives,
    l: &Derivatives,
) -> (ReferenceState, f64) {
    let rope = match mode {
        Mode::None => [l[0], 0.0, 0.0, 0.0, 0.0],
        _ => *l,
    };
    let h = inverse_gravity(c.g, &rope);
    let apparent = c.g - rope[2];
    let ((yt, pr, f_t), (bc, pl, f_c)) = match mode {
        Mode::Central => (trolley(c, y, phi, &rope, h), carriage(c, y, phi, apparent, h)),
        Mode::Decentralised => (trolley(c, y, &AT_REST, &rope, h), carriage(c, &AT_REST, phi, apparent, h)),
        Mode::None => {
            let stat = |d: &Derivatives| [d[0], d[1], 0.0, 0.0, 0.0];
            let (yt, pr, _) = trolley(c, &stat(y), &AT_REST, &rope, h);
            let (bc, pl, _) = carriage(c, &AT_REST, &stat(phi), apparent, h);
            ((yt, pr, 0.0), (bc, pl, 0.0))
        }
    };
    let state = ReferenceState {
        q: [yt[0], pr[0], bc[0], pl[0]],
        qd: [yt[1], pr[1], bc[1], pl[1]],
        force_trolley: f_t,
        force_carriage: f_c,
        // ÿ_S of y_S = y_T + l φ_R along l(t).
        suspension_acceleration: yt[2] + rope[2] * pr[0] + 2.0 * rope[1] * pr[1] + rope[0] * pr[2],
    };
    (state, apparent)
}

#[cfg(test)]
mod tests;
