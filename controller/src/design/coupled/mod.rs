//! The coupled design (`design = coupled`): one time-weighted LQR (16)–(18) on the full
//! linear 8-state model (1)–(5) with both drive forces as inputs, optionally augmented by
//! the integrals of the y_L and φ_L errors (`integral_action`), solved at every point of the
//! (l_R0, m_L) gain table and interpolated bilinearly at run time like the paper's tables.
//!
//! The weights are Bryson maxima (weight = 1/max²) of physical quantities: the load
//! position y_L = y_T + l_R0 φ_R + b_C + s_L φ_L, the load angle φ_L, the rope angle φ_R,
//! the carriage displacement b_C, the four velocities and, with integral action, the two
//! error integrals. The encoders quantise positions and angles only (the velocities are
//! measured), so the position weights set how much an encoder step moves the torque: the
//! defaults keep y_L and the rope angle soft and put the stiffness into the velocities and
//! the integrals (see the unit tests for the encoder-step forces).

use nalgebra::{Complex, DMatrix, Matrix2, SMatrix};

use crate::model::{ModelParameters, OperatingPoint};
use crate::design::schedule::Grid;

/// Which feedback design runs (the FMU's `design` Enumeration).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scheme {
    /// The paper's decentralised per-axis LQR (seed §4).
    Paper = 0,
    /// One LQR on the full linear model with both inputs.
    Coupled = 1,
}

impl Scheme {
    pub fn from_integer(i: i32) -> Option<Self> {
        match i {
            0 => Some(Scheme::Paper),
            1 => Some(Scheme::Coupled),
            _ => None,
        }
    }
}

/// Bryson maxima of the coupled design, its prescribed stability and the integral action.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CoupledTuning {
    /// Largest acceptable [y_L, φ_L, φ_R, b_C] (m, rad, rad, m).
    pub position: [f64; 4],
    /// Largest acceptable [ẏ_T, φ̇_R, ḃ_C, φ̇_L] (m/s, rad/s, m/s, rad/s).
    pub velocity: [f64; 4],
    /// Largest acceptable integrals of the y_L and φ_L errors (m·s, rad·s).
    pub integral: [f64; 2],
    /// Largest acceptable feedback forces F_MT, F_MC (N).
    pub force: [f64; 2],
    /// All poles of the design model left of −alpha.
    pub alpha: f64,
    /// With the error integrators (`integral_action`).
    pub integral_action: bool,
    /// With integral action: also the y_L error's integrator (`integral_y_L`), else the
    /// φ_L error's alone.
    pub integral_y_l: bool,
}

impl CoupledTuning {
    /// Which error integrators run: [∫(y_L − y_L,ref), ∫(φ_L − φ_L,ref)].
    pub fn integrators(&self) -> [bool; 2] {
        [self.integral_action && self.integral_y_l, self.integral_action]
    }
}

/// The coupled feedback at one operating point: u_FB = −K (x − x_ref) − K_i ∫(y − y_ref) dt
/// with x = [y_T, φ_R, b_C, φ_L, ẏ_T, φ̇_R, ḃ_C, φ̇_L] and y = [y_L, φ_L].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CoupledGains {
    pub k: SMatrix<f64, 2, 8>,
    /// Zero without integral action.
    pub k_i: Matrix2<f64>,
}

/// Why an LQR of the coupled design could not be solved.
#[derive(Clone, Debug, PartialEq)]
pub struct CareFailure {
    pub why: &'static str,
    /// The Hamiltonian's eigenvalue nearest the imaginary axis (the pole that prevents a
    /// stabilising solution), continuous time, rad/s.
    pub pole: Complex<f64>,
}

/// The output matrix of (19), [y_L, φ_L] = C x, with the controller's l_R0 and s_L.
pub fn output_matrix(p: &ModelParameters, op: &OperatingPoint) -> SMatrix<f64, 2, 8> {
    let mut c = SMatrix::<f64, 2, 8>::zeros();
    c[(0, 0)] = 1.0;
    c[(0, 1)] = op.l_R0;
    c[(0, 2)] = 1.0;
    c[(0, 3)] = p.s_L;
    c[(1, 3)] = 1.0;
    c
}

/// Relative residual of AᵀX + XA − XGX + Q = 0.
pub fn residual(a: &DMatrix<f64>, g: &DMatrix<f64>, q: &DMatrix<f64>, x: &DMatrix<f64>) -> f64 {
    let lin = a.transpose() * x + x * a;
    let quad = x * g * x;
    (&lin - &quad + q).norm() / (q.norm() + lin.norm() + quad.norm()).max(f64::MIN_POSITIVE)
}

/// AᵀX + XA = −C for symmetric C by its Kronecker form on the symmetric matrices: the
/// n(n+1)/2 unknowns X_ij, i ≤ j (n ≤ 10 here). The map X ↦ AᵀX + XA keeps symmetry, so
/// where the full n²-unknown system has a unique solution it is this symmetric one.
fn lyapunov(a: &DMatrix<f64>, c: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = a.nrows();
    let m = n * (n + 1) / 2;
    // Unknown of X_ij = X_ji.
    let index = |i: usize, j: usize| {
        let (i, j) = if i <= j { (i, j) } else { (j, i) };
        i * n - i * (i + 1) / 2 + j
    };
    let mut k = DMatrix::<f64>::zeros(m, m);
    let mut rhs = nalgebra::DVector::<f64>::zeros(m);
    for i in 0..n {
        for j in i..n {
            let row = index(i, j);
            // (AᵀX)_ij = Σ_l A_li X_lj, (XA)_ij = Σ_l X_il A_lj.
            for l in 0..n {
                k[(row, index(l, j))] += a[(l, i)];
                k[(row, index(i, l))] += a[(l, j)];
            }
            rhs[row] = -0.5 * (c[(i, j)] + c[(j, i)]);
        }
    }
    let x = k.lu().solve(&rhs)?;
    Some(DMatrix::from_fn(n, n, |i, j| x[index(i, j)]))
}

/// The largest Hamiltonian the coupled design solves: 2 × (8 states + 2 integrators).
const MAX_HAMILTONIAN: usize = 20;
type Buffer = [[f64; MAX_HAMILTONIAN]; MAX_HAMILTONIAN];

fn buffer_norm1(m: &Buffer, n: usize) -> f64 {
    (0..n).map(|j| (0..n).map(|i| m[i][j].abs()).sum::<f64>()).fold(0.0, f64::max)
}

/// The inverse of the n × n matrix in `m` (Gauss–Jordan elimination with partial
/// pivoting, no allocation), None if a pivot is zero.
fn invert(m: &Buffer, n: usize) -> Option<Buffer> {
    let mut a = *m;
    let mut inv = [[0.0; MAX_HAMILTONIAN]; MAX_HAMILTONIAN];
    for (i, row) in inv.iter_mut().enumerate().take(n) {
        row[i] = 1.0;
    }
    for k in 0..n {
        let p = (k..n).max_by(|&x, &y| a[x][k].abs().total_cmp(&a[y][k].abs()))?;
        let pivot = a[p][k];
        if pivot == 0.0 || !pivot.is_finite() {
            return None;
        }
        a.swap(p, k);
        inv.swap(p, k);
        let scale = 1.0 / pivot;
        a[k][..n].iter_mut().for_each(|x| *x *= scale);
        inv[k][..n].iter_mut().for_each(|x| *x *= scale);
        let (pivot_row, pivot_inv) = (a[k], inv[k]);
        for i in 0..n {
            let f = a[i][k];
            if i == k || f == 0.0 {
                continue;
            }
            // Columns before k are unit columns already, zero in the pivot row.
            a[i][k] = 0.0;
            for (x, p) in a[i][k + 1..n].iter_mut().zip(&pivot_row[k + 1..n]) {
                *x -= f * p;
            }
            for (x, p) in inv[i][..n].iter_mut().zip(&pivot_inv[..n]) {
                *x -= f * p;
            }
        }
    }
    Some(inv)
}

/// The Hamiltonian's eigenvalue nearest the imaginary axis.
fn critical_eigenvalue(h: &DMatrix<f64>) -> Complex<f64> {
    nalgebra::linalg::Schur::try_new(h.clone(), f64::EPSILON, 10_000)
        .map(|s| s.complex_eigenvalues())
        .and_then(|ev| ev.iter().copied().min_by(|a, b| a.re.abs().total_cmp(&b.re.abs())))
        .unwrap_or(Complex::new(f64::NAN, f64::NAN))
}

/// The stabilising solution of the CARE AᵀX + XA − XGX + Q = 0 for any size: the matrix
/// sign function of the Hamiltonian (norm-scaled Newton iteration), then Newton–Kleinman
/// refinement with exact Lyapunov solves.
pub fn care(a: &DMatrix<f64>, g: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<DMatrix<f64>, CareFailure> {
    let n = a.nrows();
    let mut h = DMatrix::<f64>::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(a);
    h.view_mut((0, n), (n, n)).copy_from(&(-g));
    h.view_mut((n, 0), (n, n)).copy_from(&(-q));
    h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    let fail = |why| CareFailure { why, pole: critical_eigenvalue(&h) };

    let size = 2 * n;
    assert!(size <= MAX_HAMILTONIAN, "{n} states exceed the coupled design's {}", MAX_HAMILTONIAN / 2);
    let mut z = [[0.0; MAX_HAMILTONIAN]; MAX_HAMILTONIAN];
    for (i, row) in z.iter_mut().enumerate().take(size) {
        for (j, x) in row.iter_mut().enumerate().take(size) {
            *x = h[(i, j)];
        }
    }
    let mut converged = false;
    for _ in 0..200 {
        let Some(inv) = invert(&z, size) else { return Err(fail("the Hamiltonian is singular")) };
        let c = (buffer_norm1(&inv, size) / buffer_norm1(&z, size)).sqrt();
        if !c.is_finite() || c == 0.0 {
            return Err(fail("the Hamiltonian is singular"));
        }
        let mut change = [0.0f64; MAX_HAMILTONIAN];
        for (row, inv_row) in z.iter_mut().zip(&inv).take(size) {
            for ((x, y), d) in row[..size].iter_mut().zip(&inv_row[..size]).zip(&mut change[..size]) {
                let next = (*x * c + y / c) * 0.5;
                *d += (next - *x).abs();
                *x = next;
            }
        }
        let change = change.iter().copied().fold(0.0, f64::max);
        if change <= 1e-12 * buffer_norm1(&z, size) {
            converged = true;
            break;
        }
    }
    let z = DMatrix::from_fn(size, size, |i, j| z[i][j]);
    if !converged {
        return Err(fail(
            "the sign iteration of the Hamiltonian did not converge (an eigenvalue near the imaginary axis)",
        ));
    }
    // Stable invariant subspace [I; X]: (W + I)[I; X] = 0 in the least-squares sense.
    let mut lhs = DMatrix::<f64>::zeros(2 * n, n);
    lhs.view_mut((0, 0), (n, n)).copy_from(&z.view((0, n), (n, n)));
    lhs.view_mut((n, 0), (n, n)).copy_from(&(z.view((n, n), (n, n)) + DMatrix::<f64>::identity(n, n)));
    let mut rhs = DMatrix::<f64>::zeros(2 * n, n);
    rhs.view_mut((0, 0), (n, n)).copy_from(&(-(z.view((0, 0), (n, n)) + DMatrix::<f64>::identity(n, n))));
    rhs.view_mut((n, 0), (n, n)).copy_from(&(-z.view((n, 0), (n, n))));
    let normal = lhs.transpose() * &lhs;
    let Some(mut x) = normal.lu().solve(&(lhs.transpose() * rhs)) else {
        return Err(fail("the stable subspace of the Hamiltonian is not a graph (no stabilising solution)"));
    };
    x = (&x + x.transpose()) * 0.5;
    let mut best = (residual(a, g, q, &x), x.clone());
    for _ in 0..10 {
        // The residual's rounding floor is about 1e-13 (8 to 10 states): below 1e-12 a
        // further step moves X within rounding only.
        if best.0 < 1e-12 {
            break;
        }
        let ak = a - g * &x;
        let Some(next) = lyapunov(&ak, &(q + &x * g * &x)) else { break };
        x = next;
        let r = residual(a, g, q, &x);
        if r < best.0 {
            best = (r, x.clone());
        } else {
            break;
        }
    }
    if best.0.is_nan() || best.0 > 1e-9 {
        return Err(fail("the Riccati solution did not converge"));
    }
    Ok(best.1)
}

/// The time-weighted LQR of the coupled design at one operating point.
pub fn lqr(p: &ModelParameters, op: &OperatingPoint, t: &CoupledTuning) -> Result<CoupledGains, CareFailure> {
    let singular = CareFailure { why: "the mass matrix is singular", pole: Complex::new(f64::NAN, f64::NAN) };
    let (a8, b8) = p.full_state_space(op).ok_or(singular)?;
    let c = output_matrix(p, op);
    // The integrators that run, as the states x₈, x₉ … of the augmented model.
    let integrated: Vec<usize> = (0..2).filter(|&j| t.integrators()[j]).collect();
    let n = 8 + integrated.len();
    let mut a = DMatrix::<f64>::zeros(n, n);
    a.view_mut((0, 0), (8, 8)).copy_from(&a8);
    let mut b = DMatrix::<f64>::zeros(n, 2);
    b.view_mut((0, 0), (8, 2)).copy_from(&b8);
    // Weighted quantities as rows of the state: Q = Σ cᵢᵀ cᵢ / maxᵢ².
    let mut rows: Vec<(nalgebra::RowDVector<f64>, f64)> = Vec::with_capacity(10);
    let unit = |i: usize| {
        let mut r = nalgebra::RowDVector::zeros(n);
        r[i] = 1.0;
        r
    };
    let mut y_l = nalgebra::RowDVector::zeros(n);
    y_l.columns_mut(0, 8).copy_from(&c.row(0));
    rows.push((y_l, t.position[0]));
    rows.push((unit(3), t.position[1]));
    rows.push((unit(1), t.position[2]));
    rows.push((unit(2), t.position[3]));
    for (i, &v) in t.velocity.iter().enumerate() {
        rows.push((unit(4 + i), v));
    }
    for (row, &j) in integrated.iter().enumerate() {
        a.view_mut((8 + row, 0), (1, 8)).copy_from(&c.row(j));
        rows.push((unit(8 + row), t.integral[j]));
    }
    let mut q = DMatrix::<f64>::zeros(n, n);
    for (r, max) in &rows {
        q += r.transpose() * r / (max * max);
    }
    let r_inv = Matrix2::new(t.force[0] * t.force[0], 0.0, 0.0, t.force[1] * t.force[1]);
    let r_inv = DMatrix::from_column_slice(2, 2, r_inv.as_slice());
    let a_alpha = &a + DMatrix::<f64>::identity(n, n) * t.alpha;
    let g = &b * &r_inv * b.transpose();
    let x = care(&a_alpha, &g, &q)?;
    let k = r_inv * b.transpose() * x;
    let mut gains = CoupledGains { k: SMatrix::zeros(), k_i: Matrix2::zeros() };
    gains.k.copy_from(&k.columns(0, 8));
    for (column, &j) in integrated.iter().enumerate() {
        gains.k_i.column_mut(j).copy_from(&k.column(8 + column));
    }
    Ok(gains)
}

/// Friction-regime gains (`sliding_gains`): a drive that slides gets the feedback row of a
/// softer table (its own force maxima), blended in by its speed. Measured why (README, the
/// delay margin): the stiff table's delay margin is ≥ 60 ms where the drives creep (the
/// friction's creep slope damps the loop) but 5 ms where they slide.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sliding {
    /// Largest acceptable feedback forces F_MT, F_MC of the sliding table (N).
    pub force: [f64; 2],
    /// The speed scale v_s of the blend (m/s).
    pub velocity: f64,
    /// The time constant of the shares' decay once a drive slows down (s; 0: none).
    pub hold_time: f64,
    /// The speed scale of the share while the references are at rest (m/s).
    pub rest_velocity: f64,
    /// Largest acceptable y_L error of the sliding table (m): what the smaller force maxima
    /// give up in the move (the load's centre of gravity off its model) it takes back.
    pub y_l: f64,
    /// Above this load mass (kg) the carriage's force maximum falls as
    /// (heavy_mass / m_L)^heavy_exponent: see [`Sliding::force_at`].
    pub heavy_mass: f64,
    pub heavy_exponent: f64,
}

impl Sliding {
    /// The sliding table's share of a drive's feedback at its speed v: tanh²(v/v_s), the
    /// share of its creep slope the friction law F_s tanh(v/v_ε) has lost there when v_s = v_ε
    /// (the slope falls as sech²): the stiffness the rest loop needs goes with the slope that
    /// asks for it.
    pub fn share(&self, v: f64) -> f64 {
        // The friction law's own tanh (two ulps, cheaper than the library's: once per drive
        // and tick).
        let t = crane_friction::tanh(v / self.velocity);
        t * t
    }

    /// The shares of this tick from the drives' speeds and the last tick's shares: the larger
    /// of the share at the speed and the last one decayed over a period. A drive reverses
    /// during a move within tens of milliseconds; at its turning point the stiff rows would
    /// meet a torque delay with their short margin (the friction's creep slope, which lends
    /// them theirs, is there only for that moment), so the sliding rows stay while the last
    /// share decays. With the references at rest the speed scale is `rest_velocity`: the
    /// sliding rows at creep make a loop that is not stable at rest (growth up to 0.5 s⁻¹ at
    /// the table's points), and on the speed scale of the move that loop's own small cycle
    /// keeps them (held tilts with the carriage near its limit: fig6 mismatch ±0.12°, fig7,
    /// envelope-tilt-930); a drive that really slides at rest (settling after a move with a
    /// torque delay) still gets them.
    pub fn shares(&self, speeds: [f64; 2], last: [f64; 2], decay: f64, moving: bool) -> [f64; 2] {
        let scale = if moving { 1.0 } else { self.velocity / self.rest_velocity };
        [0, 1].map(|i| self.share(scale * speeds[i]).max(decay * last[i]))
    }

    /// The sliding table's force maxima at the load mass m_L. Measured why
    /// (examples/delay_margin.rs, the sliding table alone): with the same maxima its delay
    /// margin falls with the load, from 30 ms at 400 kg and 27 ms at 930 kg to 23 ms at
    /// 2000 kg, where a 30 ms torque delay keeps a 5.5 Hz cycle at the torque limits. The
    /// carriage's row sets it (its maximum 250 → 90 N at 2000 kg: 23 → 31 ms; the trolley's
    /// 600 → 300 N: + 1 ms). Falling as 1 / m_L above 1000 kg it gives 27–29 ms at
    /// 1200–2000 kg; the price is the carriage's stiffness against a model error there
    /// (fig8 mismatch at 2000 kg: φ_L max 0.026° → 0.039°).
    pub fn force_at(&self, m_l: f64) -> [f64; 2] {
        let softening = if m_l > self.heavy_mass { (self.heavy_mass / m_l).powf(self.heavy_exponent) } else { 1.0 };
        [self.force[0], self.force[1] * softening]
    }

    /// The decay of a share over one period, e^(−T_s / hold_time) (0 without a hold).
    pub fn decay(&self, period: f64) -> f64 {
        if self.hold_time > 0.0 {
            (-period / self.hold_time).exp()
        } else {
            0.0
        }
    }

    /// The rows of `stiff` and `sliding` as the law blends them: row i from the sliding
    /// table by `shares[i]`.
    pub fn blend(stiff: &CoupledGains, sliding: &CoupledGains, shares: [f64; 2]) -> CoupledGains {
        let mut out = *stiff;
        for (i, w) in shares.into_iter().enumerate() {
            for j in 0..8 {
                out.k[(i, j)] = (1.0 - w) * stiff.k[(i, j)] + w * sliding.k[(i, j)];
            }
            for j in 0..2 {
                out.k_i[(i, j)] = (1.0 - w) * stiff.k_i[(i, j)] + w * sliding.k_i[(i, j)];
            }
        }
        out
    }
}

/// The coupled gains over the (l_R0, m_L) table.
#[derive(Clone, Debug)]
pub struct CoupledSchedule {
    pub rope: Grid,
    pub mass: Grid,
    /// Rope-major.
    table: Vec<CoupledGains>,
    /// The sliding table of `sliding_gains`, on the same grid (empty without).
    sliding: Vec<CoupledGains>,
}

/// An operating point of the table where the coupled LQR has no solution.
#[derive(Clone, Debug, PartialEq)]
pub struct ScheduleFailure {
    pub op: OperatingPoint,
    pub failure: CareFailure,
}

impl CoupledSchedule {
    pub fn design(
        p: &ModelParameters,
        rope: Grid,
        mass: Grid,
        t: &CoupledTuning,
    ) -> Result<CoupledSchedule, ScheduleFailure> {
        Self::design_with(p, rope, mass, |_| *t)
    }

    /// The table with the tuning `t(op)` at each of its points.
    fn design_with(
        p: &ModelParameters,
        rope: Grid,
        mass: Grid,
        t: impl Fn(&OperatingPoint) -> CoupledTuning + Sync,
    ) -> Result<CoupledSchedule, ScheduleFailure> {
        let mut ops = Vec::with_capacity(rope.points * mass.points);
        for i in 0..rope.points {
            for j in 0..mass.points {
                ops.push(OperatingPoint { l_R0: rope.value(i), m_L: mass.value(j) });
            }
        }
        let solved = crate::design::parallel::map(&ops, |op| lqr(p, op, &t(op)));
        let mut table = Vec::with_capacity(ops.len());
        for (op, gains) in ops.into_iter().zip(solved) {
            table.push(gains.map_err(|failure| ScheduleFailure { op, failure })?);
        }
        Ok(CoupledSchedule { rope, mass, table, sliding: Vec::new() })
    }

    /// With the sliding table of `sliding`: the same design with its force maxima (at each
    /// point's load mass) and y_L weight.
    pub fn with_sliding(
        self,
        p: &ModelParameters,
        t: &CoupledTuning,
        sliding: &Sliding,
    ) -> Result<Self, ScheduleFailure> {
        let mut position = t.position;
        position[0] = sliding.y_l;
        let soft = CoupledSchedule::design_with(p, self.rope, self.mass, |op| CoupledTuning {
            force: sliding.force_at(op.m_L),
            position,
            ..*t
        })?;
        Ok(CoupledSchedule { sliding: soft.table, ..self })
    }

    /// Bilinear in (l_R0, m_L), clamped to the table like the paper's gains; no allocation.
    pub fn gains(&self, op: &OperatingPoint) -> CoupledGains {
        Self::interpolate(&self.table, &self.rope, &self.mass, op)
    }

    /// The sliding table's gains at `op` (None without `sliding_gains`).
    pub fn sliding_gains(&self, op: &OperatingPoint) -> Option<CoupledGains> {
        (!self.sliding.is_empty()).then(|| Self::interpolate(&self.sliding, &self.rope, &self.mass, op))
    }

    fn interpolate(table: &[CoupledGains], rope: &Grid, mass: &Grid, op: &OperatingPoint) -> CoupledGains {
        let (i, fl, _) = rope.locate(op.l_R0);
        let (j, fm, _) = mass.locate(op.m_L);
        let (j1, i1) = ((j + 1).min(mass.points - 1), (i + 1).min(rope.points - 1));
        let at = |i: usize, j: usize| &table[i * mass.points + j];
        // As the paper's table: (a (1−fm) + b fm)(1−fl) + (c (1−fm) + d fm) fl.
        let k = (at(i, j).k * (1.0 - fm) + at(i, j1).k * fm) * (1.0 - fl)
            + (at(i1, j).k * (1.0 - fm) + at(i1, j1).k * fm) * fl;
        let k_i = (at(i, j).k_i * (1.0 - fm) + at(i, j1).k_i * fm) * (1.0 - fl)
            + (at(i1, j).k_i * (1.0 - fm) + at(i1, j1).k_i * fm) * fl;
        CoupledGains { k, k_i }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::care::{self, Mat4};
    use crate::model::rightmost_pole;
    use fmu::Values;

    fn config(scheme: Scheme, integral: bool) -> crate::Config {
        let mut v = Values::from_start(crate::interfaces::variables::VARIABLES);
        v.set_enumeration(crate::interfaces::variables::DESIGN, scheme as i32);
        v.set_boolean(crate::interfaces::variables::INTEGRAL_ACTION, integral);
        crate::Config::from_values(&v).unwrap()
    }

    /// The friction-regime settings the tests vary.
    const SLIDING: Sliding = Sliding {
        force: [600.0, 150.0],
        velocity: 1e-3,
        hold_time: 0.2,
        rest_velocity: 0.01,
        y_l: 2e-3,
        heavy_mass: 1000.0,
        heavy_exponent: 1.0,
    };

    /// sliding_gains: at rest the stiff table alone, at speed the sliding one, each drive's
    /// row by its own speed, the share following the friction's lost creep slope.
    #[test]
    fn the_sliding_blend_takes_each_row_by_its_drives_speed() {
        let sliding = Sliding { hold_time: 0.0, rest_velocity: 1e-3, ..SLIDING };
        assert_eq!(sliding.share(0.0), 0.0);
        assert!((sliding.share(1e-3) - 1f64.tanh().powi(2)).abs() < 1e-15);
        assert_eq!(sliding.share(-2e-3), sliding.share(2e-3));
        assert!(sliding.share(0.02) > 1.0 - 1e-15);
        // 1 − share is the friction law's slope relative to its creep slope (sech²).
        let f = crane_friction::Friction {
            coulomb: 350.0,
            static_: 350.0,
            stribeck_velocity: 1.0,
            regularisation_velocity: 1e-3,
        };
        let slope = |v: f64| (f.force(v + 1e-9) - f.force(v - 1e-9)) / 2e-9;
        for v in [2e-4, 1e-3, 3e-3] {
            assert!(((1.0 - sliding.share(v)) - slope(v) / slope(0.0)).abs() < 1e-5, "{v}");
        }
        let stiff = CoupledGains { k: SMatrix::from_element(1.0), k_i: Matrix2::from_element(2.0) };
        let soft = CoupledGains { k: SMatrix::from_element(3.0), k_i: Matrix2::from_element(4.0) };
        let g = Sliding::blend(&stiff, &soft, [1.0, 0.0]);
        assert!(g.k.row(0).iter().all(|&x| x == 3.0) && g.k.row(1).iter().all(|&x| x == 1.0));
        assert!(g.k_i.row(0).iter().all(|&x| x == 4.0) && g.k_i.row(1).iter().all(|&x| x == 2.0));
        let g = Sliding::blend(&stiff, &soft, [0.25, 0.5]);
        assert_eq!((g.k[(0, 3)], g.k[(1, 7)], g.k_i[(1, 0)]), (1.5, 2.0, 3.0));
    }

    /// sliding_gains at heavy loads: the carriage's force maximum falls as
    /// (heavy_mass / m_L)^heavy_exponent above heavy_mass, the trolley's stays.
    #[test]
    fn the_sliding_tables_carriage_force_falls_above_the_heavy_mass() {
        let sliding = Sliding { force: [600.0, 250.0], ..SLIDING };
        assert_eq!(sliding.force_at(400.0), [600.0, 250.0]);
        assert_eq!(sliding.force_at(1000.0), [600.0, 250.0]);
        assert_eq!(sliding.force_at(2000.0), [600.0, 125.0]);
        let squared = Sliding { heavy_exponent: 2.0, ..sliding };
        assert!((squared.force_at(2000.0)[1] - 62.5).abs() < 1e-12);
        let even = Sliding { heavy_exponent: 0.0, ..sliding };
        assert_eq!(even.force_at(2000.0), [600.0, 250.0]);
    }

    /// A drive reversing in a move keeps the sliding rows through its turning point; one that
    /// has stopped gets the stiff rows back within a few hold times; hold 0 is the speed
    /// alone; with the references at rest the speed counts on the slower rest scale.
    #[test]
    fn a_drive_keeps_its_sliding_share_through_a_reversal_and_loses_it_at_rest() {
        let sliding = SLIDING;
        let period = 1e-3;
        // The trolley reverses at 0.2 m/s² through zero speed (10 ms below 1 mm/s); the
        // carriage stops from 20 mm/s and stays.
        let mut shares = [0.0; 2];
        let mut lowest_during_reversal = 1.0f64;
        for k in 0..2000 {
            let t = k as f64 * period;
            let trolley = 0.2 * (t - 0.5);
            let carriage = if t < 0.5 { 0.02 } else { 0.0 };
            shares = sliding.shares([trolley, carriage], shares, sliding.decay(period), true);
            if t > 0.4 && t < 0.6 {
                lowest_during_reversal = lowest_during_reversal.min(shares[0]);
            }
            if (t - 0.5).abs() < 0.5 * period {
                assert!(sliding.share(trolley) < 1e-6, "at the turning point the speed alone gives the stiff rows");
            }
        }
        // tanh²(2) = 0.93 at 2 mm/s, 10 ms before the turn, decayed over the 20 ms below it.
        assert!(lowest_during_reversal > 0.85, "{lowest_during_reversal}");
        // 1.5 s at rest: e^(−1.5 / 0.2) of the share is left.
        assert!(shares[1] < 1e-3 && shares[1] > 0.0, "{}", shares[1]);
        let memoryless = Sliding { hold_time: 0.0, ..sliding };
        assert_eq!(
            memoryless.shares([0.0, 2e-3], [1.0, 1.0], memoryless.decay(period), true),
            [0.0, sliding.share(2e-3)]
        );
        // With the references at rest the speed counts on the rest scale: a 2 mm/s cycle
        // keeps a share of tanh²(0.2) = 0.04, a 20 mm/s slide all of it.
        let at_rest = memoryless.shares([2e-3, 2e-2], [0.0; 2], memoryless.decay(period), false);
        assert!(at_rest[0] < 0.04 && at_rest[1] > 0.9, "{at_rest:?}");
    }

    #[test]
    fn the_general_care_agrees_with_the_four_state_solver() {
        let c = config(Scheme::Paper, false);
        let model = c.model.b_axis(930.0).unwrap();
        let w = &c.b.bryson;
        let q = Mat4::from_diagonal(&nalgebra::Vector4::from_iterator(w.state.iter().map(|x| 1.0 / (x * x))));
        let g = model.b * model.b.transpose() * (w.force * w.force);
        let a = model.a + Mat4::identity() * c.b.alpha;
        let x4 = care::solve(&a, &g, &q).unwrap();
        let d = |m: &Mat4| DMatrix::from_column_slice(4, 4, m.as_slice());
        let x = care(&d(&a), &d(&g), &d(&q)).unwrap();
        assert!((x - d(&x4)).amax() < 1e-9 * x4.amax(), "{x4}");
    }

    #[test]
    fn the_coupled_lqr_places_every_design_pole_left_of_minus_alpha_at_every_table_point() {
        for (integral, y_l) in [(false, false), (true, false), (true, true)] {
            let mut c = config(Scheme::Coupled, integral);
            c.coupled.integral_y_l = y_l;
            let t = &c.coupled;
            let s = CoupledSchedule::design(&c.model, c.rope, c.mass, t).unwrap();
            for i in 0..c.rope.points {
                for j in 0..c.mass.points {
                    let op = OperatingPoint { l_R0: c.rope.value(i), m_L: c.mass.value(j) };
                    let g = s.gains(&op);
                    assert_eq!(g, s.table[i * c.mass.points + j], "a grid point interpolates to itself");
                    let (a, b) = c.model.full_state_space(&op).unwrap();
                    let closed = a - b * g.k;
                    let pole = rightmost_pole(&closed);
                    if integral {
                        // The augmented loop [x; z], ż = C x, with the integrators that run.
                        let active: Vec<usize> = (0..2).filter(|&j| t.integrators()[j]).collect();
                        let n = 8 + active.len();
                        let mut big = DMatrix::<f64>::zeros(n, n);
                        big.view_mut((0, 0), (8, 8)).copy_from(&closed);
                        let (bk, cm) = (-(b * g.k_i), output_matrix(&c.model, &op));
                        for (r, &j) in active.iter().enumerate() {
                            big.view_mut((0, 8 + r), (8, 1)).copy_from(&bk.column(j));
                            big.view_mut((8 + r, 0), (1, 8)).copy_from(&cm.row(j));
                            assert_eq!(
                                g.k_i.column(1 - j).norm() == 0.0,
                                active.len() == 1,
                                "idle integrators have no gain"
                            );
                        }
                        let ev = big.complex_eigenvalues();
                        assert!(ev.iter().all(|l| l.re < -t.alpha), "{op:?}: {ev}");
                    } else {
                        assert!(pole.re < -t.alpha, "{op:?}: {pole}");
                    }
                }
            }
        }
    }

    #[test]
    fn encoder_steps_give_small_forces_with_the_default_weights() {
        // 0.1 mm on y_T and b_C, 0.01° on φ_R and φ_L: the force one step adds stays below
        // a fifth of each drive's force limit at the fig8 point and below 45 % over the table
        // (the rope-angle step grows with l_R0²: 0.01° is 1.4 mm of y_L at 8 m).
        let c = config(Scheme::Coupled, true);
        let s = CoupledSchedule::design(&c.model, c.rope, c.mass, &c.coupled).unwrap();
        let steps = [1e-4, 0.01f64.to_radians(), 1e-4, 0.01f64.to_radians()];
        let step_force =
            |g: &CoupledGains| [0, 1].map(|drive| (0..4).map(|j| g.k[(drive, j)].abs() * steps[j]).fold(0.0, f64::max));
        for g in &s.table {
            let f = step_force(g);
            assert!(f[0] < 0.45 * c.force_limit[0] && f[1] < 0.45 * c.force_limit[1], "{f:?} N");
        }
        let f = step_force(&s.gains(&OperatingPoint { l_R0: 4.85, m_L: 930.0 }));
        assert!(f[0] < 0.2 * c.force_limit[0] && f[1] < 0.2 * c.force_limit[1], "{f:?} N");
        // A stiff position weight (1 mm on y_L) multiplies them.
        let mut stiff = c.coupled;
        stiff.position[0] = 1e-3;
        let g = lqr(&c.model, &OperatingPoint { l_R0: 4.85, m_L: 930.0 }, &stiff).unwrap();
        assert!(g.k[(0, 1)].abs() * steps[1] > 0.2 * c.force_limit[0], "{}", g.k);
    }
}

#[cfg(test)]
mod controller_tests {
    use super::*;
    use crate::interfaces::variables::*;
    use crate::{CraneController, Measurement};
    use fmu::Values;

    fn values(scheme: i32, integral: bool) -> Values {
        let mut v = Values::from_start(VARIABLES);
        v.set_enumeration(DESIGN, scheme);
        v.set_boolean(INTEGRAL_ACTION, integral);
        v
    }

    fn at_rest(targets: [f64; 2]) -> Measurement {
        Measurement { q: [0.0; 4], qd: [0.0; 4], op: OperatingPoint { l_R0: 4.85, m_L: 930.0 }, targets }
    }

    #[test]
    fn an_unknown_design_is_refused_by_name() {
        for d in [-1, 2, 7] {
            let err = CraneController::configured(&values(d, false), None).unwrap_err();
            assert!(err.0.contains("design") && err.0.contains(&d.to_string()), "{err}");
        }
    }

    #[test]
    fn the_papers_design_leaves_integral_action_idle() {
        let with = CraneController::configured(&values(0, true), None).unwrap();
        let without = CraneController::configured(&values(0, false), None).unwrap();
        assert!(!with.config().unwrap().coupled.integral_action);
        assert_eq!(format!("{:?}", with.config()), format!("{:?}", without.config()));
    }

    #[test]
    fn a_too_stiff_integral_weight_fails_the_certificate_naming_it_the_point_and_the_pole() {
        let mut v = values(1, true);
        v.set_boolean(INTEGRAL_Y_L, true);
        v.set_real(BRYSON_INT_Y_L, 1e-4);
        let err = CraneController::configured(&v, None).unwrap_err().0;
        for part in ["bryson_int_y_L", "m_L = ", "l_R0 = ", "pole", "rad/s", "integral_action"] {
            assert!(err.contains(part), "{part}: {err}");
        }
        // The message names the plant it checked.
        assert!(err.contains("plant of m_L"), "{err}");
    }

    #[test]
    fn a_stiff_coupled_design_fails_on_a_shorter_rope_and_the_message_says_so() {
        // Stiff on y_L and φ_L: holds on the exact plant, not for a rope 3 % off.
        let mut v = values(1, false);
        v.set_real(BRYSON_C_Y_L, 5e-4);
        v.set_real(BRYSON_C_PHI_L, 1e-4);
        v.set_real(ROBUST_L_R0, 0.0);
        v.set_real(ROBUST_M_L, 0.0);
        // This is about the load data, not about friction at rest.
        v.set_real(CERTIFICATE_FRICTION, 0.0);
        assert!(CraneController::configured(&v, None).is_ok());
        v.set_real(ROBUST_L_R0, 0.05);
        let err = CraneController::configured(&v, None).unwrap_err().0;
        assert!(err.contains("l_R0 -5 %") || err.contains("l_R0 +5 %"), "{err}");
        assert!(err.contains("bryson_c_"), "{err}");
    }

    #[test]
    fn the_integrators_hold_while_a_torque_saturates() {
        let mut v = values(1, true);
        v.set_boolean(INTEGRAL_Y_L, true);
        // (The y_L integrator fails the rest-loop friction check: not the point here.)
        v.set_real(CERTIFICATE_FRICTION, 0.0);
        // The references at the targets, off the measured load.
        v.set_boolean(BUMPLESS_START, false);
        let mut c = crate::tick::law::Controller::designed(crate::Config::from_values(&v).unwrap(), None).unwrap();
        // A load held 0.1 mm and 0.1 mrad off its reference, no saturation: both integrate.
        let mut m = at_rest([0.0, 0.0]);
        m.q[0] = 1e-4;
        m.q[3] = 1e-4;
        c.start(&m, 0.0);
        for k in 0..100 {
            let out = c.tick(&m, k as f64 * 1e-3, None);
            assert!(!out.saturated.contains(&true));
        }
        let z = c.state().integral;
        let e_y = 1e-4 + 0.6 * 1e-4; // y_L = y_T + s_L φ_L
        assert!((z[0] - 0.1 * e_y).abs() < 1e-12 && (z[1] - 0.1 * 1e-4).abs() < 1e-12, "{z:?}");
        // With a torque limit the same error saturates: the integrators stay where they were.
        v.set_real(TAU_MC_MAX, 1e-3);
        let mut c = crate::tick::law::Controller::designed(crate::Config::from_values(&v).unwrap(), None).unwrap();
        c.start(&m, 0.0);
        for k in 0..100 {
            let out = c.tick(&m, k as f64 * 1e-3, None);
            assert!(out.saturated[1]);
        }
        assert_eq!(c.state().integral, [0.0, 0.0]);
    }

    #[test]
    fn the_coupled_feedback_is_the_scheduled_gain_on_the_state_error() {
        let mut v = values(1, false);
        // The measured positions as they are (no encoder filter between counts); the stiff
        // table alone (the carriage's 2 mm/s would blend in the sliding one).
        v.set_real(ENCODER_FILTER_TIME, 0.0);
        v.set_boolean(crate::interfaces::variables::SLIDING_GAINS, false);
        v.set_boolean(BUMPLESS_START, false);
        let mut c = CraneController::configured(&v, None).unwrap();
        let mut m = at_rest([0.0, 0.0]);
        m.q[1] = 1e-4;
        m.qd[2] = 2e-3;
        let mut idle = c.clone();
        idle.start(&at_rest([0.0, 0.0]), 0.0);
        c.start(&m, 0.0);
        let out = c.tick(&m, 0.0, None);
        let cfg = c.config().unwrap();
        let s = CoupledSchedule::design(&cfg.model, cfg.rope, cfg.mass, &cfg.coupled).unwrap();
        let g = s.gains(&m.op);
        let x = SMatrix::<f64, 8, 1>::from_column_slice(&[0.0, 1e-4, 0.0, 0.0, 0.0, 0.0, 2e-3, 0.0]);
        let u = -(g.k * x);
        // Plus the observers' first estimates (their direct term on the measured velocity).
        let k_g = [cfg.model.k_GT, cfg.model.k_GC];
        for i in 0..2 {
            let expected = (u[i] + out.estimate[i]) / k_g[i];
            assert!((out.torque[i] - expected).abs() < 1e-9 * expected.abs().max(1e-6), "{i}: {out:?} {expected}");
        }
    }
}

#[cfg(test)]
mod failure_tests {
    use super::*;

    #[test]
    fn an_uncontrollable_unstable_mode_is_reported_with_its_pole() {
        // ẋ₁ = x₁ (unstable, no input), the rest stable and driven.
        let n = 8;
        let mut a = DMatrix::<f64>::identity(n, n) * -1.0;
        a[(0, 0)] = 1.0;
        let mut b = DMatrix::<f64>::zeros(n, 2);
        for i in 1..n {
            b[(i, i % 2)] = 1.0;
        }
        let g = &b * b.transpose();
        let q = DMatrix::<f64>::identity(n, n);
        let err = care(&a, &g, &q).unwrap_err();
        assert!((err.pole.re.abs() - 1.0).abs() < 1e-6, "{err:?}");
    }

    #[test]
    fn a_singular_model_names_the_operating_point_and_no_made_up_pole() {
        let mut v = fmu::Values::from_start(crate::interfaces::variables::VARIABLES);
        v.set_enumeration(crate::interfaces::variables::DESIGN, 1);
        // No load inertia and no carriage drive inertia: the b-rows of M are dependent (J_Lx = 0
        // is outside its declared range, so only a caller of the law can get here).
        v.set_real(crate::interfaces::variables::MECHANICS[5], 0.0);
        v.set_real(crate::interfaces::variables::MECHANICS[3], 0.0);
        let err = crate::CraneController::configured(&v, None).unwrap_err().0;
        assert!(err.contains("design = coupled") && err.contains("m_L = 400 kg") && err.contains("singular"), "{err}");
        assert!(!err.contains("NaN"), "{err}");
    }
}
