//! The feedback designed for the sampled plant (`feedback_design = discrete`): the
//! time-weighted LQR (16)–(18) of the continuous design, posed for the plant as the
//! controller drives it — inputs held over a period T_s (zero-order hold) — and solved by
//! the discrete-time algebraic Riccati equation (DARE).
//!
//! The same Bryson weights, mapped consistently: the continuous cost
//! J = ∫ e^{2αt} (xᵀQx + uᵀRu) dt, evaluated exactly over each period for the held input,
//! is Σₖ e^{2αkT} [xₖ; uₖ]ᵀ W [xₖ; uₖ] with
//! W = ∫₀ᵀ e^{F_αᵀs} diag(Q, R) e^{F_α s} ds, F_α = [A B; 0 0] + αI (Van Loan's block
//! exponential). The time weighting enters the sampled model as Φ_α = e^{αT} Φ,
//! Γ_α = e^{αT} Γ, so that the closed loop Φ − ΓK has every eigenvalue inside the circle of
//! radius e^{−αT}: the continuous design's "every pole left of −α", sampled. As T → 0, W/T →
//! diag(Q, R) and the gains tend to the continuous design's.
//!
//! The DARE X = Φ̂ᵀX(I + G X)⁻¹Φ̂ + Q̂ (cross weight N removed: Φ̂ = Φ − ΓR⁻¹Nᵀ,
//! Q̂ = Q − NR⁻¹Nᵀ, G = ΓR⁻¹Γᵀ) is solved by the structure-preserving doubling algorithm
//! (quadratic convergence, inverses only, no eigenvectors), in coordinates scaled by the
//! weights (each state and input by its Bryson maximum) so that the forces' newtons and the
//! angles' milliradians meet as numbers of one size.

use nalgebra::DMatrix;

/// Why a sampled design has no solution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DareFailure {
    pub why: &'static str,
}

/// The sampled plant and the cost over a period: x⁺ = Φ x + Γ u (time-weighted),
/// cost [x; u]ᵀ [Q N; Nᵀ R] [x; u].
#[derive(Clone, Debug)]
pub struct SampledProblem {
    pub phi: DMatrix<f64>,
    pub gamma: DMatrix<f64>,
    pub q: DMatrix<f64>,
    pub n: DMatrix<f64>,
    pub r: DMatrix<f64>,
}

/// The scale of each coordinate of z = [x; u]: 1/√W_ii where the weight has a diagonal
/// (its Bryson maximum), 1 elsewhere.
fn scales(w: &DMatrix<f64>) -> Vec<f64> {
    (0..w.nrows()).map(|i| if w[(i, i)] > 0.0 { 1.0 / w[(i, i)].sqrt() } else { 1.0 }).collect()
}

/// The sampled problem of ẋ = A x + B u with weights Q, R, time weighting α and period T.
/// `euler_rows`: states the controller integrates by forward Euler (its error integrators
/// z⁺ = z + T C x) instead of the exact hold: their rows of Φ, Γ are I + T A, T B (times
/// e^{αT}), as they run.
pub fn sampled_problem(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    alpha: f64,
    period: f64,
    euler_rows: std::ops::Range<usize>,
) -> SampledProblem {
    let (n, m) = (a.nrows(), b.ncols());
    let size = n + m;
    let mut w = DMatrix::<f64>::zeros(size, size);
    w.view_mut((0, 0), (n, n)).copy_from(q);
    w.view_mut((n, n), (m, m)).copy_from(r);
    // In scaled coordinates z = S z̃: F̃ = S⁻¹ F S, W̃ = S W S (unit diagonal).
    let s = scales(&w);
    let mut f = DMatrix::<f64>::zeros(size, size);
    f.view_mut((0, 0), (n, n)).copy_from(a);
    f.view_mut((0, n), (n, m)).copy_from(b);
    for i in 0..size {
        f[(i, i)] += alpha;
    }
    let f_scaled = DMatrix::from_fn(size, size, |i, j| f[(i, j)] * s[j] / s[i]);
    let w_scaled = DMatrix::from_fn(size, size, |i, j| w[(i, j)] * s[i] * s[j]);
    // Van Loan: exp([−F̃ᵀ W̃; 0 F̃] T) = [·, E₁₂; 0, E₂₂], W̃_T = E₂₂ᵀ E₁₂, E₂₂ = e^{F̃T}.
    let mut c = DMatrix::<f64>::zeros(2 * size, 2 * size);
    c.view_mut((0, 0), (size, size)).copy_from(&(-f_scaled.transpose() * period));
    c.view_mut((0, size), (size, size)).copy_from(&(&w_scaled * period));
    c.view_mut((size, size), (size, size)).copy_from(&(&f_scaled * period));
    let e = c.exp();
    let e22 = e.view((size, size), (size, size)).into_owned();
    let e12 = e.view((0, size), (size, size)).into_owned();
    let wt_scaled = e22.transpose() * e12;
    let wt = DMatrix::from_fn(size, size, |i, j| 0.5 * (wt_scaled[(i, j)] + wt_scaled[(j, i)]) / (s[i] * s[j]));
    // Back from the scaled coordinates: e^{FT} = S e^{F̃T} S⁻¹, W_T = S⁻¹ W̃_T S⁻¹.
    let mut phi = DMatrix::from_fn(n, n, |i, j| e22[(i, j)] * s[i] / s[j]);
    let mut gamma = DMatrix::from_fn(n, m, |i, j| e22[(i, n + j)] * s[i] / s[n + j]);
    let growth = (alpha * period).exp();
    for i in euler_rows {
        for j in 0..n {
            phi[(i, j)] = growth * (f64::from(u8::from(i == j)) + period * a[(i, j)]);
        }
        for j in 0..m {
            gamma[(i, j)] = growth * period * b[(i, j)];
        }
    }
    SampledProblem {
        phi,
        gamma,
        q: wt.view((0, 0), (n, n)).into_owned(),
        n: wt.view((0, n), (n, m)).into_owned(),
        r: wt.view((n, n), (m, m)).into_owned(),
    }
}

/// Relative residual of the DARE with cross weight:
/// ΦᵀXΦ − X − (ΦᵀXΓ + N)(R + ΓᵀXΓ)⁻¹(ΓᵀXΦ + Nᵀ) + Q = 0.
pub fn residual(p: &SampledProblem, x: &DMatrix<f64>) -> f64 {
    let Some(inner) = (&p.r + p.gamma.transpose() * x * &p.gamma).try_inverse() else { return f64::NAN };
    let cross = p.phi.transpose() * x * &p.gamma + &p.n;
    let lin = p.phi.transpose() * x * &p.phi;
    let quad = &cross * inner * cross.transpose();
    (&lin - x - &quad + &p.q).norm() / (p.q.norm() + lin.norm() + x.norm() + quad.norm()).max(f64::MIN_POSITIVE)
}

/// Iterations of the doubling algorithm: each squares the closed loop's spectral radius, so
/// 60 cover radii up to 1 − 10⁻¹⁶ (a pole at 10⁻¹³ rad/s at T_s = 1 ms).
const DOUBLINGS: usize = 60;

/// The stabilising solution X of the DARE and the gain K = (R + ΓᵀXΓ)⁻¹(ΓᵀXΦ + Nᵀ)
/// (u = −K x), solved in the coordinates scaled by the weights.
pub fn solve(p: &SampledProblem) -> Result<(DMatrix<f64>, DMatrix<f64>), DareFailure> {
    let (n, m) = (p.phi.nrows(), p.gamma.ncols());
    let fail = |why| DareFailure { why };
    // Scaled: x = S_x x̃, u = S_u ũ with the weights' own scales.
    let sx = scales(&p.q);
    let su = scales(&p.r);
    let phi = DMatrix::from_fn(n, n, |i, j| p.phi[(i, j)] * sx[j] / sx[i]);
    let gamma = DMatrix::from_fn(n, m, |i, j| p.gamma[(i, j)] * su[j] / sx[i]);
    let q = DMatrix::from_fn(n, n, |i, j| p.q[(i, j)] * sx[i] * sx[j]);
    let nn = DMatrix::from_fn(n, m, |i, j| p.n[(i, j)] * sx[i] * su[j]);
    let r = DMatrix::from_fn(m, m, |i, j| p.r[(i, j)] * su[i] * su[j]);
    let r_inv = r.clone().try_inverse().ok_or(fail("the sampled input weight is singular"))?;
    let a0 = &phi - &gamma * &r_inv * nn.transpose();
    let h0 = &q - &nn * &r_inv * nn.transpose();
    let mut a = a0.clone();
    let mut g = &gamma * &r_inv * gamma.transpose();
    let mut h = (&h0 + h0.transpose()) * 0.5;
    let identity = DMatrix::<f64>::identity(n, n);
    let mut converged = false;
    let mut last_relative = f64::INFINITY;
    for _ in 0..DOUBLINGS {
        let w = (&identity + &g * &h).try_inverse().ok_or(fail("the doubling iteration met a singular matrix"))?;
        let wa = &w * &a;
        let next_h = &h + a.transpose() * &h * &wa;
        let next_g = &g + &a * &w * &g * a.transpose();
        a = &a * &wa;
        let change = (&next_h - &h).norm();
        h = (&next_h + next_h.transpose()) * 0.5;
        g = (&next_g + next_g.transpose()) * 0.5;
        if !change.is_finite() {
            return Err(fail("the doubling iteration diverged (the sampled pair is not stabilisable)"));
        }
        // Converged at the rounding floor: the change is tiny, or it has stopped falling
        // once small (each step then only stirs the last digits).
        let relative = change / h.norm().max(f64::MIN_POSITIVE);
        if relative <= 1e-14 || (relative < 1e-10 && relative >= last_relative) {
            converged = true;
            break;
        }
        last_relative = relative;
    }
    if !converged {
        return Err(fail("the doubling iteration did not converge (a closed-loop pole on the unit circle)"));
    }
    let inner = (&r + gamma.transpose() * &h * &gamma).try_inverse().ok_or(fail("R + ΓᵀXΓ is singular"))?;
    let k_scaled = inner * (gamma.transpose() * &h * &phi + nn.transpose());
    let x = DMatrix::from_fn(n, n, |i, j| h[(i, j)] / (sx[i] * sx[j]));
    let k = DMatrix::from_fn(m, n, |i, j| k_scaled[(i, j)] * su[i] / sx[j]);
    let res = residual(p, &x);
    if res.is_nan() || res > 1e-9 {
        return Err(fail("the discrete Riccati solution did not converge"));
    }
    Ok((x, k))
}

/// The sampled LQR's gain for ẋ = A x + B u (see the module): K with u = −K x.
pub fn sampled_lqr(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    alpha: f64,
    period: f64,
    euler_rows: std::ops::Range<usize>,
) -> Result<DMatrix<f64>, DareFailure> {
    solve(&sampled_problem(a, b, q, r, alpha, period, euler_rows)).map(|(_, k)| k)
}

#[cfg(test)]
mod tests;
