//! The Jacobian of the Model Exchange right-hand side, written out analytically: for
//! x = [q, q̇] and the drive forces F = [F_MT, F_MC],
//!
//! ```text
//! dx/dt = [q̇, q̈],   M(q) q̈ + h(q, q̇) = f(q̇, F)
//! f = [F_MT − d_T ẏ_T − F_FT(ẏ_T), 0, F_MC − d_C ḃ_C − F_FC(ḃ_C), 0]ᵀ
//! ```
//!
//! so that differentiating the equations of motion at the current q̈ gives
//!
//! ```text
//! M ∂q̈/∂ξ = ∂f/∂ξ − ∂h/∂ξ − (∂M/∂ξ) q̈        for ξ ∈ {q, q̇, F}
//! ```
//!
//! with ∂M/∂q, ∂h/∂q, ∂h/∂q̇ and the slope of the friction law below. A drive held on its end
//! stop ([`Mode::held`]) does not move and its coordinate is not seen ([`ContinuousView::pinned`]):
//! its rows and columns drop out and the others follow the reduced equations
//! M_rr ∂q̈_r = (∂f − ∂h − (∂M) q̈)_r, the Jacobian of the pinned dynamics.

use nalgebra::{SMatrix, Vector4};

use crate::continuous::{ContinuousView, Mode, STATES};
use crate::dynamics::{CraneState, DriveForces, Friction, Mat4, Vec4, B_C, PHI_L, PHI_R, Y_T};

/// ∂(dx/dt)/∂x (8 × 8) and ∂(dx/dt)/∂F (8 × 2: F_MT, F_MC, in N), states ordered as [`STATES`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jacobian {
    pub states: SMatrix<f64, STATES, STATES>,
    pub forces: SMatrix<f64, STATES, 2>,
}

/// dF/dv of the friction law F(v) = (F_c + (F_s − F_c) e^{−(v/v_s)²}) tanh(v/v_ε):
/// (F_s − F_c) e^{−(v/v_s)²} (−2v/v_s²) tanh(v/v_ε) + level (1 − tanh²(v/v_ε)) / v_ε.
pub fn friction_slope(f: &Friction, v: f64) -> f64 {
    let hump = (f.static_ - f.coulomb) * (-(v / f.stribeck_velocity).powi(2)).exp();
    let level = f.coulomb + hump;
    let t = crane_friction::tanh(v / f.regularisation_velocity);
    hump * (-2.0 * v / (f.stribeck_velocity * f.stribeck_velocity)) * t
        + level * (1.0 - t * t) / f.regularisation_velocity
}

/// The columns of the equations' derivative: 0..4 over q, 4..8 over q̇, 8..10 over F.
type Columns = SMatrix<f64, 4, 10>;

impl ContinuousView {
    /// The Jacobian of [`ContinuousView::derivatives`] at x in `mode` under the forces `u`;
    /// None where the derivatives themselves are not defined (M not positive definite).
    pub fn jacobian(&self, x: &CraneState, mode: &Mode, u: &DriveForces) -> Option<Jacobian> {
        let d = self.derivatives(x, mode, u)?;
        let qdd = Vec4::new(d[4], d[5], d[6], d[7]);
        let crane = self.crane();
        let p = &crane.p;
        let s = self.pinned(x, mode);
        let (q, qd) = (&s.q, &s.qd);
        let (m, l, sl_, g) = (p.m_L, p.l_R0, p.s_L, p.g);
        let b = q[B_C];
        let (wr, bd, wl) = (qd[PHI_R], qd[B_C], qd[PHI_L]);
        let (sin_r, cos_r) = q[PHI_R].sin_cos();
        let (sin_l, cos_l) = q[PHI_L].sin_cos();
        let sin_rl = sin_r * cos_l - cos_r * sin_l;
        let cos_rl = cos_r * cos_l + sin_r * sin_l;

        let mut r = Columns::zeros();
        // ∂f: the drive forces, the viscous damping and the friction slopes.
        let (slope_t, slope_c) = if crane.friction_enabled {
            (friction_slope(&crane.trolley_friction, qd[Y_T]), friction_slope(&crane.carriage_friction, qd[B_C]))
        } else {
            (0.0, 0.0)
        };
        r[(Y_T, 4 + Y_T)] = -p.d_T - slope_t;
        r[(B_C, 4 + B_C)] = -p.d_C - slope_c;
        r[(Y_T, 8)] = 1.0;
        r[(B_C, 9)] = 1.0;

        // −∂h/∂q and −∂h/∂q̇, row by row from h of dynamics.rs (y_T appears nowhere).
        let dh: [[f64; 8]; 4] = [
            [
                0.0,
                -m * l * wr * wr * cos_r,
                -m * wl * wl * cos_l,
                -m * (-b * wl * wl * sin_l + 2.0 * bd * wl * cos_l + sl_ * wl * wl * cos_l),
                0.0,
                -2.0 * m * l * wr * sin_r,
                -2.0 * m * wl * sin_l,
                -m * (2.0 * b * wl * cos_l + 2.0 * bd * sin_l + 2.0 * sl_ * wl * sin_l),
            ],
            [
                0.0,
                m * l * (g * cos_r + b * wl * wl * sin_rl + 2.0 * bd * wl * cos_rl + sl_ * wl * wl * cos_rl),
                -m * l * wl * wl * cos_rl,
                -m * l * (b * wl * wl * sin_rl + 2.0 * bd * wl * cos_rl + sl_ * wl * wl * cos_rl),
                0.0,
                0.0,
                2.0 * m * l * wl * sin_rl,
                m * l * (-2.0 * b * wl * cos_rl + 2.0 * bd * sin_rl + 2.0 * sl_ * wl * sin_rl),
            ],
            [
                0.0,
                -m * l * wr * wr * cos_rl,
                -m * wl * wl,
                m * (g * cos_l + l * wr * wr * cos_rl),
                0.0,
                -2.0 * m * l * wr * sin_rl,
                0.0,
                -2.0 * m * b * wl,
            ],
            [
                0.0,
                -m * l * wr * wr * (b * sin_rl + sl_ * cos_rl),
                m * (g * cos_l + l * wr * wr * cos_rl + 2.0 * bd * wl),
                m * (-g * b * sin_l + g * sl_ * cos_l + l * wr * wr * (b * sin_rl + sl_ * cos_rl)),
                0.0,
                2.0 * m * l * wr * (b * cos_rl - sl_ * sin_rl),
                2.0 * m * b * wl,
                2.0 * m * b * bd,
            ],
        ];
        for (i, row) in dh.iter().enumerate() {
            for (j, v) in row.iter().enumerate() {
                r[(i, j)] -= v;
            }
        }

        // −(∂M/∂q_k) q̈ for the coordinates M depends on: φ_R, b_C, φ_L.
        let symmetric = |entries: &[(usize, usize, f64)]| {
            let mut dm = Mat4::zeros();
            for &(i, j, v) in entries {
                dm[(i, j)] = v;
                dm[(j, i)] = v;
            }
            dm
        };
        let dm_r = symmetric(&[
            (Y_T, PHI_R, -m * l * sin_r),
            (PHI_R, B_C, -m * l * sin_rl),
            (PHI_R, PHI_L, m * l * (b * cos_rl - sl_ * sin_rl)),
        ]);
        let dm_b = symmetric(&[(Y_T, PHI_L, -m * sin_l), (PHI_R, PHI_L, m * l * sin_rl), (PHI_L, PHI_L, 2.0 * m * b)]);
        let dm_l = symmetric(&[
            (Y_T, B_C, -m * sin_l),
            (Y_T, PHI_L, -m * (sl_ * sin_l + b * cos_l)),
            (PHI_R, B_C, m * l * sin_rl),
            (PHI_R, PHI_L, m * l * (sl_ * sin_rl - b * cos_rl)),
        ]);
        for (k, dm) in [(PHI_R, dm_r), (B_C, dm_b), (PHI_L, dm_l)] {
            let w: Vector4<f64> = dm * qdd;
            for i in 0..4 {
                r[(i, k)] -= w[i];
            }
        }

        // A held drive: its equation is the stop's, its coordinate and rate are constants.
        let mut mass = p.mass_matrix(&s.q);
        for (k, &j) in [Y_T, B_C].iter().enumerate() {
            if mode.held[k].is_some() {
                for c in 0..10 {
                    r[(j, c)] = 0.0;
                }
                for i in 0..4 {
                    r[(i, j)] = 0.0;
                    r[(i, 4 + j)] = 0.0;
                    mass[(i, j)] = 0.0;
                    mass[(j, i)] = 0.0;
                }
                mass[(j, j)] = 1.0;
            }
        }
        let dqdd = mass.cholesky()?.solve(&r);

        let mut jac = Jacobian { states: SMatrix::zeros(), forces: SMatrix::zeros() };
        for i in 0..4 {
            let held = [Y_T, B_C].iter().zip(mode.held).any(|(&j, h)| j == i && h.is_some());
            if !held {
                jac.states[(i, 4 + i)] = 1.0;
            }
            for c in 0..STATES {
                jac.states[(4 + i, c)] = dqdd[(i, c)];
            }
            jac.forces[(4 + i, 0)] = dqdd[(i, 8)];
            jac.forces[(4 + i, 1)] = dqdd[(i, 9)];
        }
        Some(jac)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::Crane;

    fn crane() -> Crane {
        crate::CranePlant::crane_from(&fmu::Values::from_start(crate::variables::VARIABLES))
    }

    fn states() -> [CraneState; 4] {
        [
            CraneState { q: Vec4::new(0.5, 0.1, -0.05, 0.2), qd: Vec4::new(0.3, -0.02, 0.004, 0.1) },
            CraneState { q: Vec4::new(-3.0, -0.4, 0.29, -0.5), qd: Vec4::new(-1.0, 0.3, -0.2, 0.7) },
            CraneState { q: Vec4::new(1.0, 0.6, 0.1, -0.9), qd: Vec4::new(0.002, -0.8, 0.0005, -1.1) },
            CraneState { q: Vec4::zeros(), qd: Vec4::zeros() },
        ]
    }

    /// Central differences of the derivatives: column c of ∂(dx/dt)/∂[x, F] with step δ.
    fn central(view: &ContinuousView, x: &CraneState, mode: &Mode, u: &DriveForces, c: usize, delta: f64) -> [f64; 8] {
        let shifted = |sign: f64| {
            let (mut y, mut v) = (*x, *u);
            match c {
                0..4 => y.q[c] += sign * delta,
                4..8 => y.qd[c - 4] += sign * delta,
                8 => v.trolley += sign * delta,
                _ => v.carriage += sign * delta,
            }
            view.derivatives(&y, mode, &v).unwrap()
        };
        let (plus, minus) = (shifted(1.0), shifted(-1.0));
        std::array::from_fn(|i| (plus[i] - minus[i]) / (2.0 * delta))
    }

    fn column(j: &Jacobian, c: usize) -> [f64; 8] {
        std::array::from_fn(|i| if c < 8 { j.states[(i, c)] } else { j.forces[(i, c - 8)] })
    }

    /// A step-size study of each column c of the analytic Jacobian against central differences
    /// with δ = 10⁻² … 10⁻⁸ (forces: 10³ times that, in newtons): per column, the errors per
    /// step, relative to the largest entry of its block (states or forces).
    fn study(view: &ContinuousView, x: &CraneState, mode: &Mode, u: &DriveForces) -> Vec<Vec<f64>> {
        let jac = view.jacobian(x, mode, u).unwrap();
        // Both drives held: no force moves anything, the block is zero; then 10⁻⁶ /kg, far
        // below M⁻¹ (~10⁻⁴ /kg), is the scale of the rounding the differences show.
        let scale = |c: usize| if c < 8 { jac.states.amax() } else { jac.forces.amax().max(1e-6) };
        (0..10)
            .map(|c| {
                let an = column(&jac, c);
                (2..=8)
                    .map(|e| {
                        let delta = 10f64.powi(-e) * if c >= 8 { 1e3 } else { 1.0 };
                        let fd = central(view, x, mode, u, c, delta);
                        (0..8).map(|i| (fd[i] - an[i]).abs()).fold(0.0, f64::max) / scale(c)
                    })
                    .collect()
            })
            .collect()
    }

    /// Every column reaches the band where central differences meet rounding, and where the
    /// error is still truncation it falls as δ² (a hundredfold per decade, asked: thirtyfold),
    /// so the agreement is no accident of one δ.
    fn assert_agrees(errors: &[Vec<f64>], tolerance: f64, what: &str) {
        for (c, e) in errors.iter().enumerate() {
            let best = e.iter().fold(f64::INFINITY, |a, &v| a.min(v));
            assert!(best < tolerance, "{what}: column {c}: {e:?}");
            // Up to the best step: beyond it rounding (ε/δ) grows.
            let at_best = e.iter().position(|&v| v == best).unwrap();
            for w in e[..=at_best].windows(2) {
                if w[0] > 1e-6 && w[0] < 1e-2 {
                    assert!(w[1] < w[0] / 30.0, "{what}: column {c} is not second order: {e:?}");
                }
            }
        }
    }

    #[test]
    fn the_analytic_jacobian_agrees_with_central_differences_over_a_step_size_study() {
        let u = DriveForces { trolley: 800.0, carriage: -40.0 };
        for friction_enabled in [false, true] {
            let view = ContinuousView::new(Crane { friction_enabled, ..crane() });
            for x in states() {
                // The friction's steep tanh near rest (F_s/v_ε = 3.5e5 N s/m) keeps the
                // differences in truncation down to smaller steps: a looser band there.
                let tolerance = if friction_enabled { 1e-7 } else { 1e-8 };
                assert_agrees(&study(&view, &x, &Mode::default(), &u), tolerance, &format!("{friction_enabled} {x:?}"));
            }
        }
    }

    #[test]
    fn held_on_a_stop_the_jacobian_is_that_of_the_pinned_dynamics() {
        let view = ContinuousView::new(crane());
        let x = CraneState { q: Vec4::new(0.2, 0.05, 0.3, 0.1), qd: Vec4::new(0.1, 0.02, 0.0, 0.2) };
        let u = DriveForces { trolley: 300.0, carriage: 1000.0 };
        for held in [[None, Some(1.0)], [Some(1.0), Some(1.0)], [Some(-1.0), None]] {
            let mode = Mode { held, flagged: [held[0].is_some(), held[1].is_some()] };
            assert_agrees(&study(&view, &x, &mode, &u), 1e-7, &format!("{held:?}"));
            let jac = view.jacobian(&x, &mode, &u).unwrap();
            for (k, j) in [(0, Y_T), (1, B_C)] {
                if held[k].is_some() {
                    // The held drive neither moves nor sees its own coordinate and rate.
                    assert!(jac.states.row(j).iter().chain(jac.states.row(4 + j).iter()).all(|&v| v == 0.0));
                    assert!(jac.states.column(j).iter().chain(jac.states.column(4 + j).iter()).all(|&v| v == 0.0));
                    assert!(jac.forces.row(4 + j).iter().all(|&v| v == 0.0));
                }
            }
        }
    }

    #[test]
    fn the_friction_slope_is_the_derivative_of_the_law() {
        let c = crane();
        for f in [c.trolley_friction, c.carriage_friction] {
            assert_eq!(friction_slope(&f, 0.0), f.creep_slope());
            for v in [-0.5f64, -0.01, -2e-3, -1e-4, 3e-4, 1.5e-3, 0.004, 0.02, 0.3] {
                // The best of a step-size study: steps from 10⁻³ to 10⁻⁹ of the velocity scale.
                let slope = friction_slope(&f, v);
                let error = (3..=9)
                    .map(|e| {
                        let d = 10f64.powi(-e) * (f.regularisation_velocity + v.abs());
                        ((f.force(v + d) - f.force(v - d)) / (2.0 * d) - slope).abs()
                    })
                    .fold(f64::INFINITY, f64::min);
                assert!(error <= 1e-7 * f.creep_slope(), "v = {v}: slope {slope}, error {error}");
            }
        }
    }

    #[test]
    fn the_trolley_position_enters_nothing_and_the_forces_enter_through_the_drives() {
        let view = ContinuousView::new(crane());
        let u = DriveForces { trolley: 800.0, carriage: -40.0 };
        for x in states() {
            let jac = view.jacobian(&x, &Mode::default(), &u).unwrap();
            assert!(jac.states.column(Y_T).iter().all(|&v| v == 0.0), "{x:?}");
            // ∂q̈/∂F = M⁻¹ e_j.
            let minv = view.crane().p.mass_matrix(&x.q).try_inverse().unwrap();
            for (k, j) in [(0, Y_T), (1, B_C)] {
                for i in 0..4 {
                    let want = minv[(i, j)];
                    assert!((jac.forces[(4 + i, k)] - want).abs() <= 1e-12 * minv.amax(), "{i} {j}");
                }
            }
        }
    }
}
