//! The linear feedforward from the flat inverse of the linear model (the paper's §5,
//! docs/model-and-control.md): from the references y_L, φ_L and their derivatives 0…4, the reference state of all
//! four coordinates and the drive forces that hold the linear model exactly on it.

use crate::config::Mode;
use crate::model::{ModelParameters, OperatingPoint};
use crate::tick::trajectory::Derivatives;

/// Reference of q = [y_T, φ_R, b_C, φ_L], its velocity, the linear feedforward forces and
/// the suspension point's reference acceleration ÿ_S (an input of the b-axis observer).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ReferenceState {
    pub q: [f64; 4],
    pub qd: [f64; 4],
    pub force_trolley: f64,
    pub force_carriage: f64,
    pub suspension_acceleration: f64,
}

/// The coefficients of the flat inverse at an operating point: the same products and
/// quotients the relations below are written with, computed once per operating point (the
/// tick's caller keeps them), so that a reference state costs no division but φ_R's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coefficients {
    pub(super) m: f64,
    pub(super) l: f64,
    pub(super) s: f64,
    pub(super) g: f64,
    /// (l + s)/g.
    pub(super) c_y: f64,
    /// J_Lx/(m_L g).
    pub(super) c_phi: f64,
    /// s_L/g.
    pub(super) s_over_g: f64,
    /// m_L g.
    pub(super) weight: f64,
    /// m_T + J_MT k_GT².
    pub(super) trolley_mass: f64,
    /// J_MC k_GC².
    pub(super) carriage_inertia: f64,
    pub(super) d_t: f64,
    pub(super) d_c: f64,
}

impl Coefficients {
    pub fn of(p: &ModelParameters, op: &OperatingPoint) -> Self {
        let (m, l, s, g) = (op.m_L, op.l_R0, p.s_L, p.g);
        Coefficients {
            m,
            l,
            s,
            g,
            c_y: (l + s) / g,
            c_phi: p.J_Lx / (m * g),
            s_over_g: s / g,
            weight: m * g,
            trolley_mass: p.m_T + p.J_MT * p.k_GT * p.k_GT,
            carriage_inertia: p.J_MC * p.k_GC * p.k_GC,
            d_t: p.d_T,
            d_c: p.d_C,
        }
    }
}

/// y_T, φ_R and the trolley force from w_y (and w_φ for the coupling term).
fn trolley(c: &Coefficients, y: &Derivatives, phi: &Derivatives) -> ([f64; 3], [f64; 3], f64) {
    let (m, g, c_y, c_phi) = (c.m, c.g, c.c_y, c.c_phi);
    // y_T = y_L + ((l+s)/g) ÿ_L + (J_Lx/(m_L g)) φ̈_L, differentiated twice.
    let yt =
        [y[0] + c_y * y[2] + c_phi * phi[2], y[1] + c_y * y[3] + c_phi * phi[3], y[2] + c_y * y[4] + c_phi * phi[4]];
    // φ_R = −ÿ_L/g
    let pr = [-y[2] / g, -y[3] / g, -y[4] / g];
    // F_MT = (m_T + J_MT k_GT²) ÿ_T + m_L ÿ_L + d_T ẏ_T (row 1 of (1))
    let force = c.trolley_mass * yt[2] + m * y[2] + c.d_t * yt[1];
    (yt, pr, force)
}

/// b_C, φ_L and the carriage force from w_φ (and w_y for the coupling term).
fn carriage(c: &Coefficients, y: &Derivatives, phi: &Derivatives) -> ([f64; 3], [f64; 3], f64) {
    let (m, s, c_phi, s_g) = (c.m, c.s, c.c_phi, c.s_over_g);
    // b_C = −s_L φ_L − (J_Lx/(m_L g)) φ̈_L − (s_L/g) ÿ_L (25)
    let bc = [
        -s * phi[0] - c_phi * phi[2] - s_g * y[2],
        -s * phi[1] - c_phi * phi[3] - s_g * y[3],
        -s * phi[2] - c_phi * phi[4] - s_g * y[4],
    ];
    // F_MC = m_L ÿ_L + J_MC k_GC² b̈_C + d_C ḃ_C + m_L g φ_L (row 3 of (1))
    let force = m * y[2] + c.carriage_inertia * bc[2] + c.d_c * bc[1] + c.weight * phi[0];
    (bc, [phi[0], phi[1], phi[2]], force)
}

const AT_REST: Derivatives = [0.0; 5];

fn static_part(d: &Derivatives) -> Derivatives {
    [d[0], d[1], 0.0, 0.0, 0.0]
}

pub fn reference(
    mode: Mode,
    p: &ModelParameters,
    op: &OperatingPoint,
    y: &Derivatives,
    phi: &Derivatives,
) -> ReferenceState {
    reference_with(mode, &Coefficients::of(p, op), y, phi)
}

/// [`reference`] with the operating point's coefficients already known.
pub fn reference_with(mode: Mode, c: &Coefficients, y: &Derivatives, phi: &Derivatives) -> ReferenceState {
    let ((yt, pr, f_t), (bc, pl, f_c)) = match mode {
        Mode::Central => (trolley(c, y, phi), carriage(c, y, phi)),
        Mode::Decentralised => (trolley(c, y, &AT_REST), carriage(c, &AT_REST, phi)),
        Mode::None => {
            // The static reference state only; no forces.
            let (yt, pr, _) = trolley(c, &static_part(y), &AT_REST);
            let (bc, pl, _) = carriage(c, &AT_REST, &static_part(phi));
            ((yt, pr, 0.0), (bc, pl, 0.0))
        }
    };
    ReferenceState {
        q: [yt[0], pr[0], bc[0], pl[0]],
        qd: [yt[1], pr[1], bc[1], pl[1]],
        force_trolley: f_t,
        force_carriage: f_c,
        // ÿ_S = ÿ_T + l_R0 φ̈_R
        suspension_acceleration: yt[2] + c.l * pr[2],
    }
}
