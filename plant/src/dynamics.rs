//! The nonlinear 4-DOF model of the y-axis and b-axis (docs/model-and-control.md, section 2): trolley y_T, rope
//! angle φ_R, carriage b_C, load angle φ_L. Lagrange's equations
//!
//! ```text
//! M(q) q̈ + h(q, q̇) = [F_MT − d_T ẏ_T − F_FT, 0, F_MC − d_C ḃ_C − F_FC, 0]ᵀ
//! ```
//!
//! with rigid end stops on y_T and b_C, integrated by classical Runge–Kutta with substeps.

use nalgebra::{Matrix2, Matrix4, SMatrix, Vector2, Vector4};

pub type Vec4 = Vector4<f64>;
pub type Mat4 = Matrix4<f64>;

/// Indices into q = [y_T, φ_R, b_C, φ_L].
pub const Y_T: usize = 0;
pub const PHI_R: usize = 1;
pub const B_C: usize = 2;
pub const PHI_L: usize = 3;

/// sin and cos of φ_R, φ_L and φ_R − φ_L, computed once per evaluation (two sin_cos; the
/// difference by the angle-difference identities).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Angles {
    pub(crate) sin_r: f64,
    pub(crate) cos_r: f64,
    pub(crate) sin_l: f64,
    pub(crate) cos_l: f64,
    pub(crate) sin_rl: f64,
    pub(crate) cos_rl: f64,
}

impl Angles {
    fn of(q: &Vec4) -> Self {
        let (sin_r, cos_r) = q[PHI_R].sin_cos();
        let (sin_l, cos_l) = q[PHI_L].sin_cos();
        Self::from_sin_cos(sin_r, cos_r, sin_l, cos_l)
    }

    fn from_sin_cos(sin_r: f64, cos_r: f64, sin_l: f64, cos_l: f64) -> Self {
        Angles {
            sin_r,
            cos_r,
            sin_l,
            cos_l,
            sin_rl: sin_r * cos_l - cos_r * sin_l,
            cos_rl: cos_r * cos_l + sin_r * sin_l,
        }
    }

    /// The angles turned by δ_R and δ_L: a Runge–Kutta stage lies within a fraction of a
    /// step of the state whose angles are known, so the addition theorems with short series
    /// for sin δ and cos δ replace two sin_cos calls. For |δ| ≤ 10⁻³ rad the series
    /// truncation (δ⁷/5040, δ⁶/720) is below 10⁻²⁰, far under rounding; larger turns take
    /// sin_cos.
    pub(crate) fn turned(&self, delta_r: f64, delta_l: f64) -> Self {
        fn sin_cos_small(d: f64) -> (f64, f64) {
            if d.abs() <= 1e-3 {
                let d2 = d * d;
                // Multiplications by the rounded reciprocals (a division would cost more than
                // the sin_cos saved): their rounding is scaled by δ² and vanishes.
                const SIXTH: f64 = 1.0 / 6.0;
                const TWENTIETH: f64 = 1.0 / 20.0;
                const TWELFTH: f64 = 1.0 / 12.0;
                (d * (1.0 - d2 * SIXTH * (1.0 - d2 * TWENTIETH)), 1.0 - 0.5 * d2 * (1.0 - d2 * TWELFTH))
            } else {
                d.sin_cos()
            }
        }
        let (sr, cr) = sin_cos_small(delta_r);
        let (sl, cl) = sin_cos_small(delta_l);
        Self::from_sin_cos(
            self.sin_r * cr + self.cos_r * sr,
            self.cos_r * cr - self.sin_r * sr,
            self.sin_l * cl + self.cos_l * sl,
            self.cos_l * cl - self.sin_l * sl,
        )
    }
}

/// M = L D Lᵀ of a symmetric positive definite 4×4 M, unrolled on the stack (the hot path
/// of every RK4 stage): no square roots and one division per column, which keeps the serial
/// dependency chain short. The end-stop projection reuses the factor of the stage.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Ldl4 {
    /// l[i][j] (i > j) of the unit lower factor.
    pub(crate) l: [[f64; 4]; 4],
    /// 1 / d[j].
    pub(crate) inv: [f64; 4],
}

impl Ldl4 {
    /// None if M is not positive definite.
    pub(crate) fn of(m: &Mat4) -> Option<Self> {
        let mut l = [[0.0f64; 4]; 4];
        // w[i][j] = l[i][j] d[j], saving a product in every update.
        let mut w = [[0.0f64; 4]; 4];
        let mut inv = [0.0f64; 4];
        for j in 0..4 {
            let mut d = m[(j, j)];
            for k in 0..j {
                d -= w[j][k] * l[j][k];
            }
            if d.is_nan() || d <= 0.0 {
                return None;
            }
            inv[j] = 1.0 / d;
            for i in j + 1..4 {
                let mut s = m[(i, j)];
                for k in 0..j {
                    s -= w[i][k] * l[j][k];
                }
                w[i][j] = s;
                l[i][j] = s * inv[j];
            }
        }
        Some(Ldl4 { l, inv })
    }

    /// M⁻¹ b: L y = b, then Lᵀ x = D⁻¹ y.
    pub(crate) fn solve(&self, b: &Vec4) -> Vec4 {
        let l = &self.l;
        let mut y = [0.0; 4];
        for i in 0..4 {
            let mut s = b[i];
            for k in 0..i {
                s -= l[i][k] * y[k];
            }
            y[i] = s;
        }
        let mut x = [0.0; 4];
        for i in (0..4).rev() {
            let mut s = y[i] * self.inv[i];
            for k in i + 1..4 {
                s -= l[k][i] * x[k];
            }
            x[i] = s;
        }
        Vec4::new(x[0], x[1], x[2], x[3])
    }
}

pub use crate::variables::CraneParameters;

/// The mechanical parameters by their symbols: `p.m_T` for `p.mechanics.m_T`.
impl std::ops::Deref for CraneParameters {
    type Target = crane_interface::Mechanics;

    fn deref(&self) -> &crane_interface::Mechanics {
        &self.mechanics
    }
}

impl CraneParameters {
    /// The nominal values (docs/model-and-control.md, section 1): the declaration's start values.
    pub fn nominal() -> CraneParameters {
        CraneParameters::from_values(&fmu::Values::from_start(crate::variables::VARIABLES))
    }

    /// Trolley mass with the reflected motor inertia, m_T + J_MT k_GT².
    pub fn trolley_mass(&self) -> f64 {
        self.m_T + self.J_MT * self.k_GT * self.k_GT
    }

    /// Reflected inertia of the carriage drive, J_MC k_GC² (the carriage mass is neglected).
    pub fn carriage_mass(&self) -> f64 {
        self.J_MC * self.k_GC * self.k_GC
    }

    /// M(q), symmetric positive definite.
    pub fn mass_matrix(&self, q: &Vec4) -> Mat4 {
        self.mass_matrix_with(&Angles::of(q), q[B_C])
    }

    pub(crate) fn mass_matrix_with(&self, a: &Angles, b: f64) -> Mat4 {
        let (m, l, s) = (self.m_L, self.l_R0, self.s_L);
        let m12 = m * l * a.cos_r;
        let m13 = m * a.cos_l;
        let m14 = m * (s * a.cos_l - b * a.sin_l);
        let m23 = m * l * a.cos_rl;
        let m24 = m * l * (s * a.cos_rl + b * a.sin_rl);
        let m34 = m * s;
        Mat4::new(
            self.trolley_mass() + m,
            m12,
            m13,
            m14,
            m12,
            m * l * l,
            m23,
            m24,
            m13,
            m23,
            m + self.carriage_mass(),
            m34,
            m14,
            m24,
            m34,
            self.J_Lx + m * (s * s + b * b),
        )
    }

    /// h(q, q̇): centrifugal, Coriolis and gravity terms.
    pub fn bias(&self, q: &Vec4, qd: &Vec4) -> Vec4 {
        self.bias_with(&Angles::of(q), q[B_C], qd)
    }

    fn bias_with(&self, a: &Angles, b: f64, qd: &Vec4) -> Vec4 {
        let (m, l, s, g) = (self.m_L, self.l_R0, self.s_L, self.g);
        let (wr, bd, wl) = (qd[PHI_R], qd[B_C], qd[PHI_L]);
        let (sin_r, sin_l, cos_l, sin_rl, cos_rl) = (a.sin_r, a.sin_l, a.cos_l, a.sin_rl, a.cos_rl);
        Vec4::new(
            -m * (l * wr * wr * sin_r + b * wl * wl * cos_l + 2.0 * bd * wl * sin_l + s * wl * wl * sin_l),
            m * l * (g * sin_r - b * wl * wl * cos_rl + 2.0 * bd * wl * sin_rl + s * wl * wl * sin_rl),
            m * (g * sin_l - l * wr * wr * sin_rl - b * wl * wl),
            m * (g * b * cos_l + g * s * sin_l + l * b * wr * wr * cos_rl - l * s * wr * wr * sin_rl
                + 2.0 * b * bd * wl),
        )
    }

    /// Horizontal position of the load's centre of gravity, y_L (nonlinear).
    pub fn load_position(&self, q: &Vec4) -> f64 {
        self.load_position_with(&Angles::of(q), q)
    }

    fn load_position_with(&self, a: &Angles, q: &Vec4) -> f64 {
        q[Y_T] + self.l_R0 * a.sin_r + q[B_C] * a.cos_l + self.s_L * a.sin_l
    }

    /// Kinetic plus potential energy (z up, zero at the suspension height).
    pub fn energy(&self, q: &Vec4, qd: &Vec4) -> f64 {
        0.5 * qd.dot(&(self.mass_matrix(q) * qd)) + self.m_L * self.g * self.load_height(q)
    }

    /// z_L, height of the load's centre of gravity below the trolley.
    pub fn load_height(&self, q: &Vec4) -> f64 {
        -self.l_R0 * q[PHI_R].cos() + q[B_C] * q[PHI_L].sin() - self.s_L * q[PHI_L].cos()
    }
}

pub use crane_friction::Friction;

/// Travel range of a drive [min, max] (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Travel {
    pub min: f64,
    pub max: f64,
}

/// The full plant: parameters, friction, end stops.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crane {
    pub p: CraneParameters,
    pub trolley_friction: Friction,
    pub carriage_friction: Friction,
    pub friction_enabled: bool,
    pub trolley_travel: Travel,
    pub carriage_travel: Travel,
}

/// q and q̇.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CraneState {
    pub q: Vec4,
    pub qd: Vec4,
}

/// The terms of the right-hand side that depend on the state alone: the trigonometry of
/// the angles and the drive friction. A plant step evaluates them at its end state for the
/// outputs; the next step's first Runge–Kutta stage is at that same state and reuses them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StateTerms {
    pub(crate) angles: Angles,
    /// F_FT, F_FC.
    pub friction: (f64, f64),
}

/// A state with its [`StateTerms`]: built only by [`Crane::evaluated`], so the terms always
/// belong to the state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EvaluatedState {
    x: CraneState,
    terms: StateTerms,
}

impl EvaluatedState {
    pub fn state(&self) -> &CraneState {
        &self.x
    }

    pub fn terms(&self) -> &StateTerms {
        &self.terms
    }
}

/// Motor forces F_MT, F_MC (N) at the drives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveForces {
    pub trolley: f64,
    pub carriage: f64,
}

/// Which end stops hold a drive in place.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Contacts {
    pub trolley: bool,
    pub carriage: bool,
}

/// The constrained coordinates for the end stops: y_T and b_C.
pub(crate) const STOP_COORDS: [usize; 2] = [Y_T, B_C];

impl Crane {
    pub(crate) fn travel(&self, i: usize) -> Travel {
        if i == 0 {
            self.trolley_travel
        } else {
            self.carriage_travel
        }
    }

    /// Friction forces F_FT, F_FC at the current velocities.
    pub fn friction(&self, qd: &Vec4) -> (f64, f64) {
        if self.friction_enabled {
            (self.trolley_friction.force(qd[Y_T]), self.carriage_friction.force(qd[B_C]))
        } else {
            (0.0, 0.0)
        }
    }

    /// The state-only terms at `x`.
    pub fn terms(&self, x: &CraneState) -> StateTerms {
        StateTerms { angles: Angles::of(&x.q), friction: self.friction(&x.qd) }
    }

    pub fn evaluated(&self, x: CraneState) -> EvaluatedState {
        EvaluatedState { terms: self.terms(&x), x }
    }

    /// y_L at an evaluated state, from its trigonometry.
    pub fn load_position(&self, e: &EvaluatedState) -> f64 {
        self.p.load_position_with(&e.terms.angles, &e.x.q)
    }

    /// z_L at an evaluated state, from its trigonometry: [`CraneParameters::load_height`]
    /// to the bit (sin_cos gives the sine and cosine of sin and cos).
    pub fn load_height(&self, e: &EvaluatedState) -> f64 {
        let (a, q) = (&e.terms.angles, &e.x.q);
        -self.p.l_R0 * a.cos_r + q[B_C] * a.sin_l - self.p.s_L * a.cos_l
    }

    /// Generalised forces on the right-hand side minus h.
    pub(crate) fn rhs(&self, x: &CraneState, u: &DriveForces, terms: &StateTerms) -> Vec4 {
        let (f_ft, f_fc) = terms.friction;
        let angles = &terms.angles;
        let applied =
            Vec4::new(u.trolley - self.p.d_T * x.qd[Y_T] - f_ft, 0.0, u.carriage - self.p.d_C * x.qd[B_C] - f_fc, 0.0);
        applied - self.p.bias_with(angles, x.q[B_C], &x.qd)
    }

    /// Adds the end-stop reaction that makes `v` zero in the active coordinates:
    /// v + M⁻¹Eλ with Eᵀ(v + M⁻¹Eλ) = 0. For accelerations λ is a force, for velocities at an
    /// impact an impulse. Returns the result and λ per stop (0 where inactive).
    pub(crate) fn project(m: &Ldl4, v: &Vec4, active: [bool; 2]) -> Option<(Vec4, [f64; 2])> {
        let minv_e = STOP_COORDS.map(|j| m.solve(&Vec4::ith(j, 1.0)));
        let (a, b) = (STOP_COORDS[0], STOP_COORDS[1]);
        let lambda = match active {
            [false, false] => [0.0, 0.0],
            [true, false] => [-v[a] / minv_e[0][a], 0.0],
            [false, true] => [0.0, -v[b] / minv_e[1][b]],
            [true, true] => {
                let s = Matrix2::new(minv_e[0][a], minv_e[1][a], minv_e[0][b], minv_e[1][b]);
                let l = s.lu().solve(&Vector2::new(-v[a], -v[b]))?;
                [l[0], l[1]]
            }
        };
        let mut out = v + minv_e[0] * lambda[0] + minv_e[1] * lambda[1];
        for (k, &j) in STOP_COORDS.iter().enumerate() {
            if active[k] {
                out[j] = 0.0;
            }
        }
        Some((out, lambda))
    }

    /// +1 at the upper stop, −1 at the lower one, if the drive sits there and does not move
    /// away.
    pub(crate) fn at_stop(&self, k: usize, x: &CraneState) -> Option<f64> {
        let j = STOP_COORDS[k];
        crate::end_stops::side_of_stop(x.q[j], x.qd[j], self.travel(k))
    }

    /// q̈, with the end-stop reaction where a drive sits at its stop and is pushed into it.
    pub fn acceleration(&self, x: &CraneState, u: &DriveForces) -> Option<(Vec4, Contacts)> {
        self.acceleration_with(x, &self.terms(x), u)
    }

    pub(crate) fn acceleration_with(
        &self,
        x: &CraneState,
        terms: &StateTerms,
        u: &DriveForces,
    ) -> Option<(Vec4, Contacts)> {
        let m = Ldl4::of(&self.p.mass_matrix_with(&terms.angles, x.q[B_C]))?;
        let free = m.solve(&self.rhs(x, u, terms));
        self.with_stop_reactions(&m, x, free)
    }

    /// The accelerations `free` (M⁻¹ of the right-hand side, M factored in `m`) with the
    /// reactions of the end stops where a drive sits at its stop and is pushed into it.
    pub(crate) fn with_stop_reactions(&self, m: &Ldl4, x: &CraneState, free: Vec4) -> Option<(Vec4, Contacts)> {
        // Both drives strictly inside their travel (the common case): no stop holds one.
        let inside = |k: usize| {
            let (v, t) = (x.q[STOP_COORDS[k]], self.travel(k));
            v > t.min && v < t.max
        };
        if inside(0) && inside(1) {
            return Some((free, Contacts::default()));
        }
        let dir = [self.at_stop(0, x), self.at_stop(1, x)];
        let along = STOP_COORDS.map(|j| free[j]);
        let (a, [trolley, carriage]) =
            crate::end_stops::hold_at_stops(free, dir, along, |active| Self::project(m, &free, active))?;
        Some((a, Contacts { trolley, carriage }))
    }

    /// Whether classical Runge–Kutta with step `h` diverges on the motion linearised at `x`
    /// where the motion itself does not: returns (ρ(R(hA)), ρ(e^{hA})) when the spectral
    /// radius of the amplification matrix R(hA) = I + hA + (hA)²/2 + (hA)³/6 + (hA)⁴/24
    /// exceeds max(1, ρ(e^{hA})) by more than 1 % (infinite if the linearisation is not
    /// finite). The Jacobian A is taken by central differences of the free accelerations
    /// without friction; the friction then adds its steepest slope, F_s/v_ε at zero velocity,
    /// on each drive, since drive velocities pass through zero. Spectral radii come from
    /// ‖M^k‖^{1/k} with k = 2^12 by repeated squaring (normalised, no overflow): no eigenvalue
    /// iteration, which need not converge.
    pub fn integration_divergence(&self, x: &CraneState, h: f64) -> Option<(f64, f64)> {
        type Mat8 = SMatrix<f64, 8, 8>;
        let free = Crane { friction_enabled: false, ..*self };
        let none = DriveForces { trolley: 0.0, carriage: 0.0 };
        let accel = |s: &CraneState| {
            let terms = free.terms(s);
            Ldl4::of(&free.p.mass_matrix_with(&terms.angles, s.q[B_C])).map(|m| m.solve(&free.rhs(s, &none, &terms)))
        };
        let not_finite = Some((f64::INFINITY, 1.0));
        let mut a = Mat8::zeros();
        for i in 0..4 {
            a[(i, 4 + i)] = 1.0;
        }
        for j in 0..8 {
            let value = if j < 4 { x.q[j] } else { x.qd[j - 4] };
            let d = 1e-6 * (1.0 + value.abs());
            let (mut plus, mut minus) = (*x, *x);
            if j < 4 {
                plus.q[j] += d;
                minus.q[j] -= d;
            } else {
                plus.qd[j - 4] += d;
                minus.qd[j - 4] -= d;
            }
            let (Some(ap), Some(am)) = (accel(&plus), accel(&minus)) else { return not_finite };
            for i in 0..4 {
                a[(4 + i, j)] = (ap[i] - am[i]) / (2.0 * d);
            }
        }
        if self.friction_enabled {
            let Some(m) = Ldl4::of(&self.p.mass_matrix(&x.q)) else { return not_finite };
            for (j, f) in [(Y_T, &self.trolley_friction), (B_C, &self.carriage_friction)] {
                let slope = f.static_.max(f.coulomb) / f.regularisation_velocity;
                let column = m.solve(&Vec4::ith(j, 1.0)) * slope;
                for i in 0..4 {
                    a[(4 + i, 4 + j)] -= column[i];
                }
            }
        }
        let ha = a * h;
        if !ha.iter().all(|v| v.is_finite()) {
            return not_finite;
        }
        let id = Mat8::identity();
        let rk4 = id + ha * (id + ha * (id / 2.0 + ha * (id / 6.0 + ha / 24.0)));
        let norm = |m: &Mat8| m.iter().fold(0.0f64, |acc, v| acc.max(v.abs())) * 8.0;
        // ln ρ(M) ≈ Σ 2^{-i} ln n_i over normalised squarings M_i = M_{i-1}²/n_i.
        let log_radius = |m: &Mat8| {
            let (mut m, mut log, mut weight) = (*m, 0.0, 1.0);
            for _ in 0..=12 {
                let n = norm(&m);
                if n == 0.0 {
                    return f64::NEG_INFINITY;
                }
                if !n.is_finite() {
                    return f64::INFINITY;
                }
                m /= n;
                log += weight * n.ln();
                weight /= 2.0;
                m = m * m;
            }
            log
        };
        let r = log_radius(&rk4);
        if r <= 0.01 {
            return None;
        }
        // e^{hA}: Taylor series of hA/2^s (norm below 1/2, 16 terms), squared s times.
        let squarings = norm(&ha).max(1e-300).log2().ceil().max(0.0) as i32 + 1;
        let small = ha / 2f64.powi(squarings);
        let (mut term, mut exp) = (id, id);
        for k in 1..=16 {
            term = term * small / k as f64;
            exp += term;
        }
        for _ in 0..squarings {
            exp = exp * exp;
        }
        let e = log_radius(&exp);
        (r > e.max(0.0) + 0.01).then(|| (r.exp(), e.exp()))
    }

    /// The velocities after the impact of the drives in `hit` on their stops (positions
    /// already on the stops). Through the coupled masses the impulse that stops one drive
    /// also kicks the other: a drive resting on its own stop would be thrown off it by a
    /// rounding-sized velocity, fall back within the next step, and its impulse would in
    /// turn throw the first one off: the two drives took turns every step. A drive resting
    /// on its stop that its applied forces press back within this step stays held: its
    /// stop's pressing force over the step takes up the kick, so both impulses are solved
    /// together. A kick too strong for that lets it leave.
    pub(crate) fn impact(&self, next: &CraneState, u: &DriveForces, hit: [bool; 2], h: f64) -> Option<Vec4> {
        let m = Ldl4::of(&self.p.mass_matrix(&next.q))?;
        let (after, _) = Self::project(&m, &next.qd, hit)?;
        let mut held = hit;
        let mut free = None;
        for (k, &j) in STOP_COORDS.iter().enumerate() {
            let t = self.travel(k);
            let dir = if next.q[j] == t.max {
                1.0
            } else if next.q[j] == t.min {
                -1.0
            } else {
                continue;
            };
            // Only a drive that the impulse sends away from its stop.
            if hit[k] || after[j] * dir >= 0.0 {
                continue;
            }
            let state = CraneState { q: next.q, qd: after };
            let a: &Vec4 = free.get_or_insert_with(|| m.solve(&self.rhs(&state, u, &self.terms(&state))));
            // Its acceleration towards the stop without the stops.
            let pressed = a[j] * dir;
            if pressed > 0.0 && -after[j] * dir <= pressed * h {
                held[k] = true;
            }
        }
        if held == hit {
            return Some(after);
        }
        let (both, lambda) = Self::project(&m, &next.qd, held)?;
        // Each hit drive's stop must still push; otherwise the first answer stands.
        let pushes = (0..2).all(|k| {
            let j = STOP_COORDS[k];
            !hit[k] || lambda[k] * next.qd[j] <= 0.0
        });
        Some(if pushes { both } else { after })
    }

    /// One classical Runge–Kutta step of length h, then the end-stop impact if a drive
    /// crossed its stop: the position is put back on the stop and the drive's velocity
    /// removed by a fully inelastic impulse through M (the load keeps swinging).
    pub fn rk4_step(&self, x: &CraneState, u: &DriveForces, h: f64) -> Option<(CraneState, Contacts)> {
        self.rk4_step_from(&self.evaluated(*x), u, h)
    }

    /// [`Crane::rk4_step`] from an evaluated state: the first stage uses its terms
    /// (crate::stages: the unrolled step).
    pub fn rk4_step_from(&self, e: &EvaluatedState, u: &DriveForces, h: f64) -> Option<(CraneState, Contacts)> {
        crate::stages::Stages::new(self, u)?.rk4_step(e, h)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn crane() -> Crane {
        crate::CranePlant::crane_from(&fmu::Values::from_start(crate::variables::VARIABLES))
    }

    #[test]
    fn mass_matrix_is_symmetric_positive_definite_away_from_rest() {
        let p = CraneParameters::nominal();
        for q in [Vec4::zeros(), Vec4::new(1.0, 0.4, -0.25, -0.3), Vec4::new(-3.0, -0.8, 0.3, 0.9)] {
            let m = p.mass_matrix(&q);
            assert!((m - m.transpose()).amax() == 0.0);
            assert!(m.cholesky().is_some(), "{q}");
        }
    }

    #[test]
    fn the_unrolled_solver_agrees_with_nalgebra() {
        let p = CraneParameters::nominal();
        let m = p.mass_matrix(&Vec4::new(0.5, 0.3, -0.2, 0.4));
        let b = Vec4::new(1.0, -2.0, 3.0, 0.5);
        let x = Ldl4::of(&m).unwrap().solve(&b);
        let reference = m.cholesky().unwrap().solve(&b);
        assert!((x - reference).amax() < 1e-12 * reference.amax());
        assert!((m * x - b).amax() < 1e-9 * b.amax());
        assert!(Ldl4::of(&-m).is_none());
        let mut singular = m;
        singular.set_column(3, &m.column(2).clone_owned());
        singular.set_row(3, &m.row(2).clone_owned());
        assert!(Ldl4::of(&singular).is_none(), "a repeated row and column");
    }

    #[test]
    fn the_bias_is_the_gravity_gradient_at_rest() {
        // At q̇ = 0, h = ∂V/∂q; compare with a central difference of the potential.
        let p = CraneParameters::nominal();
        let q = Vec4::new(0.3, 0.2, 0.1, -0.15);
        let h = p.bias(&q, &Vec4::zeros());
        for i in 0..4 {
            let e = Vec4::ith(i, 1e-6);
            let dv = p.m_L * p.g * (p.load_height(&(q + e)) - p.load_height(&(q - e))) / 2e-6;
            assert!((h[i] - dv).abs() < 1e-5 * (1.0 + dv.abs()), "h{i} = {} vs dV/dq = {dv}", h[i]);
        }
    }

    #[test]
    fn turned_angles_agree_with_sin_cos_to_rounding() {
        let mut worst: f64 = 0.0;
        for (i, &(r, l)) in [(0.0, 0.0), (0.3, -0.2), (-1.2, 0.9), (3.0, -2.5)].iter().enumerate() {
            let base = Angles::of(&Vec4::new(0.0, r, 0.0, l));
            for k in -50..=50 {
                // Small turns through the series, the larger ones through sin_cos.
                let (dr, dl) = (k as f64 * 2.1e-5 * (i + 1) as f64, -(k as f64) * 3.7e-5);
                let a = base.turned(dr, dl);
                let b = Angles::of(&Vec4::new(0.0, r + dr, 0.0, l + dl));
                for (x, y) in [
                    (a.sin_r, b.sin_r),
                    (a.cos_r, b.cos_r),
                    (a.sin_l, b.sin_l),
                    (a.cos_l, b.cos_l),
                    (a.sin_rl, b.sin_rl),
                    (a.cos_rl, b.cos_rl),
                ] {
                    worst = worst.max((x - y).abs());
                }
            }
        }
        // The reference itself rounds r + δ; a few ulps of 1.
        assert!(worst < 2e-15, "worst difference {worst:e}");
    }

    #[test]
    fn evaluated_terms_are_the_terms_of_their_state() {
        let c = crane();
        let x = CraneState { q: Vec4::new(0.5, 0.1, -0.05, 0.2), qd: Vec4::new(0.3, -0.02, 0.004, 0.1) };
        let e = c.evaluated(x);
        assert_eq!(e.terms(), &c.terms(&x));
        assert_eq!(e.terms().friction, c.friction(&x.qd));
        assert_eq!(c.load_height(&e).to_bits(), c.p.load_height(&x.q).to_bits());
        let y_l = c.load_position(&e);
        assert!((y_l - c.p.load_position(&x.q)).abs() <= 2.0 * f64::EPSILON * y_l.abs(), "{y_l}");
        let u = DriveForces { trolley: 800.0, carriage: -40.0 };
        assert_eq!(c.rk4_step_from(&e, &u, 1e-3), c.rk4_step(&x, &u, 1e-3));
    }

    #[test]
    fn a_drive_pressed_against_its_stop_stays_there_and_leaves_when_pulled_back() {
        let c = crane();
        let at_stop = CraneState { q: Vec4::new(0.0, 0.0, 0.3, 0.0), qd: Vec4::zeros() };
        let (a, contacts) = c.acceleration(&at_stop, &DriveForces { trolley: 0.0, carriage: 1000.0 }).unwrap();
        assert!(contacts.carriage && a[B_C] == 0.0);
        // The stop reacts on the rest of the system: the load is pushed instead.
        assert!(a.amax() > 0.0);
        let (a, contacts) = c.acceleration(&at_stop, &DriveForces { trolley: 0.0, carriage: -1000.0 }).unwrap();
        assert!(!contacts.carriage && a[B_C] < 0.0);
    }

    #[test]
    fn an_impact_removes_the_drive_velocity_and_keeps_the_momentum_of_the_rest() {
        let c = Crane { friction_enabled: false, ..crane() };
        let x = CraneState { q: Vec4::new(0.0, 0.0, 0.2999, 0.0), qd: Vec4::new(0.0, 0.0, 0.5, 0.0) };
        let (next, contacts) = c.rk4_step(&x, &DriveForces { trolley: 0.0, carriage: 0.0 }, 1e-3).unwrap();
        assert_eq!(next.q[B_C], 0.3);
        assert_eq!(next.qd[B_C], 0.0);
        assert!(contacts.carriage);
        // The load was moving with the carriage: it keeps swinging.
        assert!(next.qd[PHI_L].abs() > 0.0);
    }

    /// Flag changes (rising or falling, either drive) while constant forces press both drives
    /// towards their stops for 10 s of 1 ms steps, and the flags at the end.
    fn flag_changes_pressing(c: &Crane, u: DriveForces) -> (usize, Contacts) {
        let mut x = CraneState { q: Vec4::zeros(), qd: Vec4::zeros() };
        let mut prev = Contacts::default();
        let mut changes = 0;
        for _ in 0..10_000 {
            let (next, contacts) = c.rk4_step(&x, &u, 1e-3).unwrap();
            changes += usize::from(contacts.trolley != prev.trolley) + usize::from(contacts.carriage != prev.carriage);
            prev = contacts;
            x = next;
        }
        (changes, prev)
    }

    #[test]
    fn both_drives_pressed_into_their_stops_rest_there_without_taking_turns() {
        let mut c = crane();
        c.trolley_travel = Travel { min: -0.5, max: 0.5 };
        // The drives' full forces (20 N.m and 5 N.m at the gears) in all four corners, and
        // a weaker trolley: the stopping impulse of one drive used to throw the other off
        // its stop through the coupled masses, every step, for hundreds of milliseconds
        // (475 to 1115 flag changes in these runs).
        for (ft, fc) in [(3000.0, 3140.0), (3000.0, -3140.0), (-3000.0, 3140.0), (3000.0, 1000.0), (1500.0, 3140.0)] {
            let (changes, end) = flag_changes_pressing(&c, DriveForces { trolley: ft, carriage: fc });
            // Each drive reaches its stop; the load's swing may lift the carriage off once.
            assert!(changes <= 6, "F = ({ft}, {fc}) N: {changes} flag changes");
            assert_eq!(end, Contacts { trolley: true, carriage: true }, "F = ({ft}, {fc}) N");
        }
    }

    #[test]
    fn a_resting_drive_is_held_against_a_kick_its_press_takes_up_and_released_by_a_stronger_one() {
        let c = Crane { friction_enabled: false, trolley_travel: Travel { min: -0.5, max: 0.5 }, ..crane() };
        // The trolley arrives at its stop at 2 cm/s, the carriage rests on its lower stop
        // under a tilted load: stopping the trolley alone would send the carriage off.
        let x = CraneState { q: Vec4::new(0.5, 0.2, -0.3, -0.3), qd: Vec4::new(0.02, 0.0, 0.0, 0.0) };
        let m = Ldl4::of(&c.p.mass_matrix(&x.q)).unwrap();
        let (alone, _) = Crane::project(&m, &x.qd, [true, false]).unwrap();
        assert!(alone[B_C] > 0.0, "the kick lifts the carriage off: {alone:?}");
        let with = |carriage: f64| c.impact(&x, &DriveForces { trolley: 0.0, carriage }, [true, false], 1e-3).unwrap();
        // Pressed with 3140 N, the stop's force over 1 ms holds the carriage.
        let held = with(-3140.0);
        assert_eq!((held[Y_T], held[B_C]), (0.0, 0.0));
        // Pressed with 1 N it cannot: the first answer stands.
        assert_eq!(with(-1.0), alone);
    }
}
