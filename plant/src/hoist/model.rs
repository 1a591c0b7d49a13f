//! The 5-DOF crane with a hoisting rope (docs/model-and-control.md, "The hoist"): trolley
//! y_T, rope length l_R, rope angle φ_R, carriage b_C, load angle φ_L. The load's centre of
//! gravity C_L lies at
//!
//! ```text
//! y_L = y_T + l_R sin φ_R + b_C cos φ_L + s_L sin φ_L
//! z_L =     − l_R cos φ_R + b_C sin φ_L − s_L cos φ_L     (up, zero at the trolley)
//! ```
//!
//! so that its velocity is v_L = J(q) q̇ with the columns of J the partial derivatives of
//! (y_L, z_L) by q. With T = ½ m_T' ẏ_T² + ½ J_MH k_GH² l̇_R² + ½ J_MC k_GC² ḃ_C² + ½ m_L |v_L|²
//! + ½ J_Lx φ̇_L² and V = m_L g z_L, Lagrange's equations are
//!
//! ```text
//! M(q) q̈ + h(q, q̇) = Q,   M = m_L JᵀJ + diag(m_T', J_MH k_GH², 0, J_MC k_GC², J_Lx),
//! h = m_L Jᵀ (J̇ q̇ + g e_z),
//! Q = [F_MT − d_T ẏ_T − F_FT, −k_GH τ_MH − d_H l̇_R − F_FH, 0, F_MC − d_C ḃ_C − F_FC, 0]
//! ```
//!
//! (a point mass's equations are Jᵀ m a; J̇ q̇ holds the centrifugal terms and the rope's
//! Coriolis terms 2 l̇_R φ̇_R). With l̇_R = 0 and l_R = l_R0 the rows of y_T, φ_R, b_C, φ_L
//! are the 4-DOF model's (`crate::dynamics`), which the tests check.

use nalgebra::{Cholesky, Matrix3, SMatrix, SVector, Vector3, U5};

use crane_interface::{HoistDrive, Mechanics};

use crate::dynamics::{Friction, Travel};

pub type Vec5 = SVector<f64, 5>;
pub type Mat5 = SMatrix<f64, 5, 5>;

/// Indices into q = [y_T, l_R, φ_R, b_C, φ_L].
pub const Y_T: usize = 0;
pub const L_R: usize = 1;
pub const PHI_R: usize = 2;
pub const B_C: usize = 3;
pub const PHI_L: usize = 4;

/// The coordinates with end stops: the trolley's travel, the rope's length, the carriage's
/// stroke.
pub const STOPS: [usize; 3] = [Y_T, L_R, B_C];

/// The physical parameters of the hoisting crane.
#[derive(Clone, Copy, Debug, PartialEq)]
#[allow(non_snake_case)]
pub struct HoistParameters {
    pub mechanics: Mechanics,
    pub drive: HoistDrive,
    /// The suspended mass (load and hook), changed by a pick-up or a set-down.
    pub m_L: f64,
}

/// q and q̇ of the 5-DOF model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HoistState {
    pub q: Vec5,
    pub qd: Vec5,
}

/// The motor forces at the drives (N): F_MT = k_GT τ_MT, F_MC = k_GC τ_MC, and the hoist's
/// F_MH = k_GH τ_MH (positive lifts: it shortens the rope).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HoistForces {
    pub trolley: f64,
    pub hoist: f64,
    pub carriage: f64,
}

/// The load's kinematics at (q, q̇), from one sin_cos of each angle: the columns of J(q),
/// ∂(y_L, z_L)/∂q_i, and J̇ q̇, the acceleration of C_L at q̈ = 0.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Kinematics {
    j: [[f64; 2]; 5],
    a: [f64; 2],
    sin_r: f64,
    cos_r: f64,
    sin_l: f64,
    cos_l: f64,
}

/// What the right-hand side at a state takes from the state alone: the load's kinematics,
/// the factored mass matrix and the drives' friction. A substep evaluates them at its end
/// state for the rope force; the next substep's first stage is at that same state and
/// reuses them (its inputs are the only new part of its right-hand side).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HoistTerms {
    k: Kinematics,
    /// The Cholesky factor of M in nalgebra's packed form (lower triangle).
    factor: Mat5,
    /// F_FT, F_FH, F_FC.
    pub friction: [f64; 3],
}

impl HoistTerms {
    fn cholesky(&self) -> Cholesky<f64, U5> {
        Cholesky::pack_dirty(self.factor)
    }
}

fn kinematics(p: &HoistParameters, q: &Vec5, qd: &Vec5) -> Kinematics {
    let (sin_r, cos_r) = q[PHI_R].sin_cos();
    let (sin_l, cos_l) = q[PHI_L].sin_cos();
    let (l, b, s) = (q[L_R], q[B_C], p.mechanics.s_L);
    let (ld, wr, bd, wl) = (qd[L_R], qd[PHI_R], qd[B_C], qd[PHI_L]);
    // The lever from the rope end to C_L; its derivative by φ_L is (−lever_z, lever_y).
    let (lever_y, lever_z) = (b * cos_l + s * sin_l, b * sin_l - s * cos_l);
    Kinematics {
        j: [[1.0, 0.0], [sin_r, -cos_r], [l * cos_r, l * sin_r], [cos_l, sin_l], [-lever_z, lever_y]],
        a: [
            2.0 * ld * wr * cos_r - l * wr * wr * sin_r - 2.0 * bd * wl * sin_l - lever_y * wl * wl,
            2.0 * ld * wr * sin_r + l * wr * wr * cos_r + 2.0 * bd * wl * cos_l - lever_z * wl * wl,
        ],
        sin_r,
        cos_r,
        sin_l,
        cos_l,
    }
}

impl HoistParameters {
    /// Trolley mass with the reflected motor inertia, m_T + J_MT k_GT².
    fn trolley_mass(&self) -> f64 {
        let m = &self.mechanics;
        m.m_T + m.J_MT * m.k_GT * m.k_GT
    }

    /// The hoist drive's inertia at the rope, J_MH k_GH².
    pub fn hoist_inertia(&self) -> f64 {
        self.drive.J_MH * self.drive.k_GH * self.drive.k_GH
    }

    /// M(q) = m_L JᵀJ + diag(m_T', J_MH k_GH², 0, J_MC k_GC², J_Lx).
    pub fn mass_matrix(&self, q: &Vec5) -> Mat5 {
        self.mass_matrix_with(&kinematics(self, q, &Vec5::zeros()))
    }

    fn mass_matrix_with(&self, k: &Kinematics) -> Mat5 {
        let j = &k.j;
        let m = &self.mechanics;
        let own = [self.trolley_mass(), self.hoist_inertia(), 0.0, m.J_MC * m.k_GC * m.k_GC, m.J_Lx];
        Mat5::from_fn(|r, c| self.m_L * (j[r][0] * j[c][0] + j[r][1] * j[c][1]) + if r == c { own[r] } else { 0.0 })
    }

    /// h(q, q̇) = m_L Jᵀ (J̇ q̇ + g e_z): centrifugal, Coriolis and gravity terms.
    pub fn bias(&self, q: &Vec5, qd: &Vec5) -> Vec5 {
        self.bias_with(&kinematics(self, q, qd))
    }

    fn bias_with(&self, k: &Kinematics) -> Vec5 {
        let (j, [ay, az]) = (&k.j, k.a);
        let az = az + self.mechanics.g;
        Vec5::from_fn(|r, _| self.m_L * (j[r][0] * ay + j[r][1] * az))
    }

    /// (y_L, z_L) of the load's centre of gravity.
    pub fn load_position(&self, q: &Vec5) -> (f64, f64) {
        let (sin_r, cos_r) = q[PHI_R].sin_cos();
        let (sin_l, cos_l) = q[PHI_L].sin_cos();
        self.load_position_with(q, [sin_r, cos_r, sin_l, cos_l])
    }

    /// (y_L, z_L) at q from the state's terms (their sines and cosines).
    pub fn load_position_from(&self, q: &Vec5, t: &HoistTerms) -> (f64, f64) {
        self.load_position_with(q, [t.k.sin_r, t.k.cos_r, t.k.sin_l, t.k.cos_l])
    }

    fn load_position_with(&self, q: &Vec5, [sin_r, cos_r, sin_l, cos_l]: [f64; 4]) -> (f64, f64) {
        let (l, b, s) = (q[L_R], q[B_C], self.mechanics.s_L);
        (q[Y_T] + l * sin_r + b * cos_l + s * sin_l, -l * cos_r + b * sin_l - s * cos_l)
    }

    /// Kinetic plus potential energy.
    pub fn energy(&self, x: &HoistState) -> f64 {
        0.5 * x.qd.dot(&(self.mass_matrix(&x.q) * x.qd)) + self.m_L * self.mechanics.g * self.load_position(&x.q).1
    }

    /// The rope force F_R (N, positive: tension) with which the rope holds the load at the
    /// accelerations q̈: the component along the rope, towards the trolley, of
    /// m_L (a_L + g e_z); it is the only force on the load that is not internal (the rope is
    /// pinned at both ends). Negative: the rope would have to push, i.e. it goes slack.
    pub fn rope_force(&self, x: &HoistState, qdd: &Vec5) -> f64 {
        self.rope_force_with(&kinematics(self, &x.q, &x.qd), qdd)
    }

    fn rope_force_with(&self, k: &Kinematics, qdd: &Vec5) -> f64 {
        let (j, [ay, az]) = (&k.j, k.a);
        let (a_y, a_z) =
            (0..5).fold((ay, az + self.mechanics.g), |(y, z), i| (y + j[i][0] * qdd[i], z + j[i][1] * qdd[i]));
        self.m_L * (k.cos_r * a_z - k.sin_r * a_y)
    }
}

/// The hoisting crane: parameters, friction, end stops.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HoistCrane {
    pub p: HoistParameters,
    /// Trolley, hoist, carriage.
    pub friction: [Friction; 3],
    pub friction_enabled: bool,
    /// The travel of y_T, l_R, b_C (the order of [`STOPS`]).
    pub travel: [Travel; 3],
}

/// Which end stops hold their coordinate (the order of [`STOPS`]).
pub type Stops = [bool; 3];

impl HoistCrane {
    /// The friction forces F_FT, F_FH, F_FC at the velocities q̇.
    pub fn friction_forces(&self, qd: &Vec5) -> [f64; 3] {
        if self.friction_enabled {
            std::array::from_fn(|k| self.friction[k].force(qd[STOPS[k]]))
        } else {
            [0.0; 3]
        }
    }

    /// Q − h.
    fn rhs(&self, x: &HoistState, u: &HoistForces) -> Vec5 {
        self.rhs_with(x, u, &kinematics(&self.p, &x.q, &x.qd))
    }

    fn rhs_with(&self, x: &HoistState, u: &HoistForces, k: &Kinematics) -> Vec5 {
        self.rhs_from(x, u, k, self.friction_forces(&x.qd))
    }

    fn rhs_from(&self, x: &HoistState, u: &HoistForces, k: &Kinematics, [f_t, f_h, f_c]: [f64; 3]) -> Vec5 {
        let (m, d) = (&self.p.mechanics, &self.p.drive);
        let applied = Vec5::new(
            u.trolley - m.d_T * x.qd[Y_T] - f_t,
            -u.hoist - d.d_H * x.qd[L_R] - f_h,
            0.0,
            u.carriage - m.d_C * x.qd[B_C] - f_c,
            0.0,
        );
        applied - self.p.bias_with(k)
    }

    /// v + M⁻¹Eλ with Eᵀ(v + M⁻¹Eλ) = 0 in the active coordinates (λ a force for
    /// accelerations, an impulse at an impact), and λ (0 where inactive).
    fn project(m: &Cholesky<f64, U5>, v: &Vec5, active: Stops) -> Option<(Vec5, [f64; 3])> {
        let minv_e = STOPS.map(|j| m.solve(&Vec5::ith(j, 1.0)));
        // Inactive stops get an identity row: their λ is 0.
        let s = Matrix3::from_fn(|r, c| {
            if active[r] && active[c] {
                minv_e[c][STOPS[r]]
            } else if r == c {
                1.0
            } else {
                0.0
            }
        });
        let rhs = Vector3::from_fn(|r, _| if active[r] { -v[STOPS[r]] } else { 0.0 });
        let lambda = s.lu().solve(&rhs)?;
        let mut out = v + minv_e[0] * lambda[0] + minv_e[1] * lambda[1] + minv_e[2] * lambda[2];
        for k in 0..3 {
            if active[k] {
                out[STOPS[k]] = 0.0;
            }
        }
        Some((out, [lambda[0], lambda[1], lambda[2]]))
    }

    /// +1 at the upper end, −1 at the lower one, if stop `k`'s coordinate sits there and
    /// does not move away.
    fn at_stop(&self, k: usize, x: &HoistState) -> Option<f64> {
        let j = STOPS[k];
        crate::end_stops::side_of_stop(x.q[j], x.qd[j], self.travel[k])
    }

    /// q̈ with the reactions of the stops that hold (a stop only pushes), and which hold.
    pub fn acceleration(&self, x: &HoistState, u: &HoistForces) -> Option<(Vec5, Stops)> {
        self.acceleration_with(x, u, &kinematics(&self.p, &x.q, &x.qd))
    }

    /// [`HoistCrane::acceleration`] and the rope force F_R that goes with it.
    pub fn acceleration_and_rope_force(&self, x: &HoistState, u: &HoistForces) -> Option<(Vec5, Stops, f64)> {
        let k = kinematics(&self.p, &x.q, &x.qd);
        let (qdd, stops) = self.acceleration_with(x, u, &k)?;
        Some((qdd, stops, self.p.rope_force_with(&k, &qdd)))
    }

    fn acceleration_with(&self, x: &HoistState, u: &HoistForces, k: &Kinematics) -> Option<(Vec5, Stops)> {
        let m = self.p.mass_matrix_with(k).cholesky()?;
        let free = m.solve(&self.rhs_with(x, u, k));
        self.with_stop_reactions(&m, x, free)
    }

    /// The state-only terms at `x` (None if M is not positive definite there).
    pub fn terms(&self, x: &HoistState) -> Option<HoistTerms> {
        let k = kinematics(&self.p, &x.q, &x.qd);
        let factor = self.p.mass_matrix_with(&k).cholesky()?.unpack_dirty();
        Some(HoistTerms { k, factor, friction: self.friction_forces(&x.qd) })
    }

    /// [`HoistCrane::acceleration`] from the state's terms.
    fn acceleration_from(&self, x: &HoistState, u: &HoistForces, t: &HoistTerms) -> Option<(Vec5, Stops)> {
        let m = t.cholesky();
        let free = m.solve(&self.rhs_from(x, u, &t.k, t.friction));
        self.with_stop_reactions(&m, x, free)
    }

    /// [`HoistCrane::acceleration_and_rope_force`] from the state's terms.
    pub fn acceleration_and_rope_force_from(
        &self,
        x: &HoistState,
        u: &HoistForces,
        t: &HoistTerms,
    ) -> Option<(Vec5, Stops, f64)> {
        let (qdd, stops) = self.acceleration_from(x, u, t)?;
        Some((qdd, stops, self.p.rope_force_with(&t.k, &qdd)))
    }

    /// The accelerations `free` with the reactions of the stops that hold.
    fn with_stop_reactions(&self, m: &Cholesky<f64, U5>, x: &HoistState, free: Vec5) -> Option<(Vec5, Stops)> {
        let dir: [Option<f64>; 3] = std::array::from_fn(|k| self.at_stop(k, x));
        crate::end_stops::hold_at_stops(free, dir, STOPS.map(|j| free[j]), |active| Self::project(m, &free, active))
    }

    fn derivative(&self, x: &HoistState, u: &HoistForces) -> Option<HoistState> {
        let (qdd, _) = self.acceleration(x, u)?;
        Some(HoistState { q: x.qd, qd: qdd })
    }

    /// The velocities after the coordinates in `hit` struck their stops (positions already
    /// on them): a fully inelastic impulse through M. A coordinate resting on its stop that
    /// the impulse would throw off is held as well when its applied forces press it back
    /// within the step (as the 4-DOF plant does: no taking turns between stops).
    fn impact(&self, next: &HoistState, u: &HoistForces, hit: Stops, h: f64) -> Option<Vec5> {
        let m = self.p.mass_matrix(&next.q).cholesky()?;
        let mut held = hit;
        for _ in 0..3 {
            let (after, _) = Self::project(&m, &next.qd, held)?;
            let state = HoistState { q: next.q, qd: after };
            let free = m.solve(&self.rhs(&state, u));
            let mut more = false;
            for k in 0..3 {
                let (j, t) = (STOPS[k], self.travel[k]);
                let dir = if next.q[j] == t.max {
                    1.0
                } else if next.q[j] == t.min {
                    -1.0
                } else {
                    continue;
                };
                if held[k] || after[j] * dir >= 0.0 {
                    continue;
                }
                let pressed = free[j] * dir;
                if pressed > 0.0 && -after[j] * dir <= pressed * h {
                    held[k] = true;
                    more = true;
                }
            }
            if !more {
                return Some(after);
            }
        }
        Self::project(&m, &next.qd, held).map(|(v, _)| v)
    }

    /// One classical Runge–Kutta step of length h, then the impact of any coordinate that
    /// crossed its stop (put back on it, its velocity removed by an inelastic impulse).
    /// Returns the state and the stops that hold it.
    pub fn rk4_step(&self, x: &HoistState, u: &HoistForces, h: f64) -> Option<(HoistState, Stops)> {
        self.rk4_step_from(x, &self.terms(x)?, u, h)
    }

    /// [`HoistCrane::rk4_step`] with the start state's terms (its first stage uses them).
    pub fn rk4_step_from(
        &self,
        x: &HoistState,
        terms: &HoistTerms,
        u: &HoistForces,
        h: f64,
    ) -> Option<(HoistState, Stops)> {
        let add = |k: &HoistState, s: f64| HoistState { q: x.q + k.q * s, qd: x.qd + k.qd * s };
        let k1 = HoistState { q: x.qd, qd: self.acceleration_from(x, u, terms)?.0 };
        let k2 = self.derivative(&add(&k1, 0.5 * h), u)?;
        let k3 = self.derivative(&add(&k2, 0.5 * h), u)?;
        let k4 = self.derivative(&add(&k3, h), u)?;
        let mut next = HoistState {
            q: x.q + (k1.q + (k2.q + k3.q) * 2.0 + k4.q) * (h / 6.0),
            qd: x.qd + (k1.qd + (k2.qd + k3.qd) * 2.0 + k4.qd) * (h / 6.0),
        };
        let stops = std::array::from_fn(|k| (STOPS[k], self.travel[k]));
        let hit = crate::end_stops::clamp_at_stops(next.q.as_mut_slice(), next.qd.as_slice(), stops);
        if hit.iter().any(|&h| h) {
            next.qd = self.impact(&next, u, hit, h)?;
        }
        let stops: Stops = std::array::from_fn(|k| self.at_stop(k, &next).is_some());
        let finite = next.q.iter().chain(next.qd.iter()).all(|v| v.is_finite());
        finite.then_some((next, stops))
    }
}
