//! The measured load by the nonlinear geometry, and as reference derivatives that carry the
//! swing of its slow pendulum mode (bumpless starts and recoveries).

use nalgebra::{Matrix2, Vector2};

use crate::config::{Config, Measurement};
use crate::tick::trajectory::Derivatives;

/// The load position y_L and angle φ_L from the measurement by the nonlinear geometry, and
/// their velocities.
pub fn measured_load(m: &Measurement, s_l: f64) -> [[f64; 2]; 2] {
    measured_load_with(m, s_l, &AngleTrig::of(m))
}

/// sin and cos of the measured angles φ_R and φ_L, computed once per tick for every use.
#[derive(Clone, Copy, Debug)]
pub struct AngleTrig {
    pub rope: (f64, f64),
    pub load: (f64, f64),
}

impl AngleTrig {
    pub fn of(m: &Measurement) -> AngleTrig {
        AngleTrig { rope: m.q[1].sin_cos(), load: m.q[3].sin_cos() }
    }

    /// [`AngleTrig::of`], by [`crate::tick::fastmath`] if `fast` (`fast_math`).
    pub fn of_as(m: &Measurement, fast: bool) -> AngleTrig {
        use crate::tick::fastmath::sin_cos_as;
        AngleTrig { rope: sin_cos_as(fast, m.q[1]), load: sin_cos_as(fast, m.q[3]) }
    }
}

/// [`measured_load`] with the angles' sin and cos already known.
pub fn measured_load_with(m: &Measurement, s_l: f64, trig: &AngleTrig) -> [[f64; 2]; 2] {
    let ([y_t, _, b_c, phi_l], [v_t, w_r, v_c, w_l]) = (m.q, m.qd);
    let l = m.op.l_R0;
    let ((sin_r, cos_r), (sin_l, cos_l)) = (trig.rope, trig.load);
    let y = y_t + l * sin_r + b_c * cos_l + s_l * sin_l;
    let v = v_t + l * cos_r * w_r + v_c * cos_l - b_c * sin_l * w_l + s_l * cos_l * w_l;
    [[y, v], [phi_l, w_l]]
}

/// The measured load as reference derivatives: position and angle with their rates, and,
/// when the load swings, the swing of its slow pendulum mode in the higher derivatives, so
/// that a reference starting there carries the swing and the feedback does not answer it at
/// the torque limits.
///
/// With the drives held (ÿ_T = b̈_C = 0), the linear model (1)–(5) leaves the pendulum
/// p = [φ_R, ψ], ψ = φ_L − φ_L,eq the load's tilt from its equilibrium at the measured
/// carriage (b_C = b_static(φ_L,eq)), with M_p p̈ + K_p p = 0, M_p = [[m l², m l s], [m l s,
/// m s² + J_Lx]], K_p = diag(m g l, m g s). Its slow mode (ω_s ≈ √(g/(l+s)), ψ ≈ 1.09 φ_R at
/// the fig8 point) is the load's swing; the fast one (≈ 5 rad/s there) a tilt of the load
/// against its rope. The slow mode's part of the measured p and ṗ gives, by the flat
/// relations read backwards, ÿ_L = −g φ_R, φ̈_L = ψ̈ = −ω_s² ψ and their derivatives: for a
/// load swinging in that mode the reference state is the measured one, the drives at rest
/// (measured: a 3° swing caught with no saturation, where the references at rest rode the
/// trolley's limit for 1.47 s).
///
/// A load tilted against its rope (the fast mode excited as much as the slow one) gets
/// rates only, as before: tried, a reference carrying only the slow part then leaves the
/// fast tilt to a carriage that answers it at its limits, and the load latched on the
/// stroke. The swing's share fades from 1 to 0 as the fast mode's amplitude grows from
/// [`FAST_MODE_SHARE`] to twice that of the slow one's.
pub fn measured_derivatives(cfg: &Config, m: &Measurement) -> [Derivatives; 2] {
    let [[y, v], [phi, w]] = measured_load(m, cfg.model.s_L);
    let Some(slow) = slow_swing(cfg, m).filter(|_| cfg.catch_swing) else {
        return [[y, v, 0.0, 0.0, 0.0], [phi, w, 0.0, 0.0, 0.0]];
    };
    let g = cfg.model.g;
    let w2 = slow.omega * slow.omega;
    let [[phi_r, psi], [w_r, w_psi]] = slow.part.map(|x| x.map(|x| slow.share * x));
    [[y, v, -g * phi_r, -g * w_r, g * w2 * phi_r], [phi, w, -w2 * psi, -w2 * w_psi, w2 * w2 * psi]]
}

/// Up to this ratio of the fast mode's amplitude to the slow one's, a swing is carried whole
/// by the reference; from twice it, not at all.
pub const FAST_MODE_SHARE: f64 = 0.15;

/// The slow pendulum mode's part of the measured swing.
pub(super) struct SlowSwing {
    omega: f64,
    /// [[φ_R, ψ], [φ̇_R, ψ̇]] of the slow mode.
    part: [[f64; 2]; 2],
    /// How much of it the reference carries (0…1).
    pub(super) share: f64,
}

pub(super) fn slow_swing(cfg: &Config, m: &Measurement) -> Option<SlowSwing> {
    let p = &cfg.model;
    let (ml, l, s, g) = (m.op.m_L, m.op.l_R0, p.s_L, p.g);
    let ([_, phi_r, b_c, phi_l], [_, w_r, v_c, w_l]) = (m.q, m.qd);
    // The tilt from the equilibrium at the measured carriage, by the statics the
    // feedforward uses (b = −s tan φ or −s φ): a held tilt does not swing.
    let (psi, w_psi) = match (s > 0.0, cfg.exact_static_feedforward) {
        (false, _) => return None,
        (true, true) => {
            let r = b_c / s;
            (phi_l + r.atan(), w_l + v_c / s / (1.0 + r * r))
        }
        (true, false) => (phi_l + b_c / s, w_l + v_c / s),
    };
    if [phi_r, psi, w_r, w_psi].iter().all(|x| *x == 0.0) {
        return None;
    }
    let mp = Matrix2::new(ml * l * l, ml * l * s, ml * l * s, ml * s * s + p.J_Lx);
    let kp = Matrix2::new(ml * g * l, 0.0, 0.0, ml * g * s);
    // M⁻¹K of a 2 × 2 pendulum has real positive eigenvalues; the smaller is the swing's.
    let a = mp.try_inverse()? * kp;
    let (tr, det) = (a.trace(), a.determinant());
    let disc = (0.25 * tr * tr - det).max(0.0).sqrt();
    let (slow, fast) = (0.5 * tr - disc, 0.5 * tr + disc);
    if !(slow > 0.0 && fast > slow) {
        return None;
    }
    // Unit eigenvectors (a₀₁ = m l s (…) ≠ 0 for s > 0); p = V c.
    let mode = |lambda: f64| Vector2::new(a[(0, 1)], lambda - a[(0, 0)]).normalize();
    let (v_slow, v_fast) = (mode(slow), mode(fast));
    let vinv = Matrix2::from_columns(&[v_slow, v_fast]).try_inverse()?;
    let (c, cd) = (vinv * Vector2::new(phi_r, psi), vinv * Vector2::new(w_r, w_psi));
    let (omega, omega_fast) = (slow.sqrt(), fast.sqrt());
    let amplitude = [c[0].hypot(cd[0] / omega), c[1].hypot(cd[1] / omega_fast)];
    let ratio = amplitude[1] / amplitude[0].max(f64::MIN_POSITIVE);
    let share = ((2.0 * FAST_MODE_SHARE - ratio) / FAST_MODE_SHARE).clamp(0.0, 1.0);
    let (ps, vs) = (v_slow * c[0], v_slow * cd[0]);
    let part = [[ps[0], ps[1]], [vs[0], vs[1]]];
    (share > 0.0 && part.iter().flatten().all(|x| x.is_finite())).then_some(SlowSwing { omega, part, share })
}
