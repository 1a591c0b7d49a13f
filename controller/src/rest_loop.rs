//! The closed loop linearised at rest, with the drives' friction as the slope of the
//! friction law and the disturbance observers as the integrators they are: the tool that
//! finds (and guards against) hunting at rest.
//!
//! Around a rest point (v = 0) or a slow crossing of velocity v₀, the friction force
//! F(v) ≈ F(v₀) + σ (v − v₀) with σ = F'(v₀): an extra viscous term σ on the drive
//! coordinate. σ is huge at v = 0 (the tanh regularisation: F_s / v_ε) and negative in the
//! Stribeck region. The loop is the full linear plant (1)–(5) (its own parameters, which
//! may differ from the controller's), the scheduled feedback u_FB = −K_FB x, and per axis
//! the reduced observer of (26)–(31):
//!
//!   d̂ = ρ + h₃ q̇₁,  ρ̇ = −α0 ρ − α0 h₃ q̇₁ − h₃ [M⁻¹(u − D q̇ − K q − F̃'·q̇₁ e₁)]₁,
//!
//! u = −K_FB x + d̂ (observer on), where F̃' is the slope of the friction model the observer
//! knows (zero for the paper's observer, which takes all friction as an unknown constant).
//! States z = [q, q̇, ρ_T, ρ_C].

use nalgebra::{Complex, DMatrix, Matrix2, SMatrix, Vector2, Vector4};

use crate::design::{ModelParameters, OperatingPoint, ReducedModel};
use crate::schedule::Gains;

pub type Mat10 = SMatrix<f64, 10, 10>;

/// The plant as the linearisation sees it.
#[derive(Clone, Copy, Debug)]
pub struct PlantSide {
    pub model: ModelParameters,
    pub op: OperatingPoint,
    /// Friction slopes σ_T, σ_C (N·s/m) added to d_T, d_C.
    pub slope: [f64; 2],
}

/// The controller as it runs at the operating point it measures.
#[derive(Clone, Copy, Debug)]
pub struct ControllerSide {
    pub model: ModelParameters,
    pub op: OperatingPoint,
    pub gains: Gains,
    pub alpha_0: f64,
    /// Observers and their compensation u_DC = d̂ (both axes).
    pub observer: bool,
    /// Slopes of the friction model inside the observers (0: the paper's observer).
    pub model_slope: [f64; 2],
}

/// The design models of both observers, as the controller builds them.
fn observer_models(c: &ControllerSide) -> [ReducedModel; 2] {
    [c.model.y_reduced(&c.op), c.model.b_reduced(c.op.m_L)]
}

/// The 10-state closed loop z = [q, q̇, ρ_T, ρ_C] linearised at rest.
pub fn closed_loop(p: &PlantSide, c: &ControllerSide) -> Option<Mat10> {
    let (mm, d, k) = p.model.linear(&p.op);
    let d = d + SMatrix::<f64, 4, 4>::from_diagonal(&Vector4::new(p.slope[0], 0.0, p.slope[1], 0.0));
    let minv = mm.try_inverse()?;
    // u = kx z: the feedback on x (as full_closed_loop builds it) and d̂ = ρ + h₃ q̇₁.
    let lever = c.op.l_R0 + c.model.s_L;
    let (ky, kb) = (&c.gains.k_y, &c.gains.k_b);
    let mut ku = SMatrix::<f64, 2, 10>::zeros();
    ku[(0, 0)] = -(ky[0] + ky[1]);
    ku[(0, 1)] = -ky[1] * lever;
    ku[(0, 4)] = -(ky[2] + ky[3]);
    ku[(0, 5)] = -ky[3] * lever;
    ku[(1, 2)] = -kb[0];
    ku[(1, 3)] = -kb[1];
    ku[(1, 6)] = -kb[2];
    ku[(1, 7)] = -kb[3];
    let models = observer_models(c);
    let mut h3 = [0.0; 2];
    let mut minvs = [Matrix2::zeros(); 2];
    for i in 0..2 {
        minvs[i] = models[i].m.try_inverse()?;
        h3[i] = -c.alpha_0 / minvs[i][(0, 0)];
    }
    // The drive coordinate of each observer: y_T (q index 0), b_C (2); its pair: φ_R (1), φ_L (3).
    let coord = [[0usize, 1], [2, 3]];
    if c.observer {
        for i in 0..2 {
            ku[(i, 8 + i)] += 1.0;
            ku[(i, 4 + coord[i][0])] += h3[i];
        }
    }
    let mut a = Mat10::zeros();
    for i in 0..4 {
        a[(i, 4 + i)] = 1.0;
    }
    // q̈ = M⁻¹ (F_u u − D q̇ − K q)
    for r in 0..4 {
        for col in 0..10 {
            let mut v = minv[(r, 0)] * ku[(0, col)] + minv[(r, 2)] * ku[(1, col)];
            for j in 0..4 {
                if col < 4 {
                    v -= minv[(r, j)] * k[(j, col)];
                } else if col < 8 {
                    v -= minv[(r, j)] * d[(j, col - 4)];
                }
            }
            a[(4 + r, col)] = v;
        }
    }
    // ρ̇ = −α0 ρ − α0 h₃ q̇₁ − h₃ [M⁻¹ (e₁ u − D q̇ − K q − F̃' q̇₁ e₁)]₁ per axis.
    for i in 0..2 {
        let (m, h) = (&models[i], h3[i]);
        let row0 = Vector2::new(minvs[i][(0, 0)], minvs[i][(0, 1)]);
        let mut r = SMatrix::<f64, 1, 10>::zeros();
        r[8 + i] -= c.alpha_0;
        r[4 + coord[i][0]] -= c.alpha_0 * h;
        for col in 0..10 {
            r[col] -= h * row0[0] * ku[(i, col)];
        }
        for jj in 0..2 {
            for (kk, &qk) in coord[i].iter().enumerate() {
                // −h₃ · minv_1j · (−D_jk q̇_k − K_jk q_k)
                r[qk] += h * row0[jj] * m.k[(jj, kk)];
                r[4 + qk] += h * row0[jj] * m.d[(jj, kk)];
            }
        }
        r[4 + coord[i][0]] += h * row0[0] * c.model_slope[i];
        a.set_row(8 + i, &r);
    }
    Some(a)
}

/// All eigenvalues of the loop.
pub fn poles(a: &Mat10) -> Vec<Complex<f64>> {
    let d = DMatrix::from_column_slice(10, 10, a.as_slice());
    let mut p: Vec<Complex<f64>> = d.complex_eigenvalues().iter().copied().collect();
    p.sort_by(|x, y| y.re.total_cmp(&x.re));
    p
}

/// The pole with the largest real part.
pub fn rightmost(a: &Mat10) -> Complex<f64> {
    poles(a)[0]
}

/// The frequency response from a friction force on drive `axis` (entering the plant as
/// −f on that coordinate) to that drive's velocity, with the loop closed except for the
/// friction itself (its slope is part of `a`): G(jω) = C (jωI − A)⁻¹ B. A limit cycle of a
/// friction law with describing function N(V) needs 1 + N(V) G(jω) = 0.
pub fn friction_response(p: &PlantSide, a: &Mat10, axis: usize, omega: f64) -> Complex<f64> {
    let (mm, _, _) = p.model.linear(&p.op);
    let minv = mm.try_inverse().expect("plant mass matrix");
    let col = 2 * axis;
    let mut b = DMatrix::<Complex<f64>>::zeros(10, 1);
    for r in 0..4 {
        b[(4 + r, 0)] = Complex::new(-minv[(r, col)], 0.0);
    }
    let mut m = DMatrix::<Complex<f64>>::zeros(10, 10);
    for r in 0..10 {
        for k in 0..10 {
            m[(r, k)] = Complex::new(if r == k { 0.0 } else { 0.0 }, if r == k { omega } else { 0.0 })
                - Complex::new(a[(r, k)], 0.0);
        }
    }
    let x = m.lu().solve(&b).expect("jω is not a pole");
    x[(4 + col, 0)]
}

/// Describing function of a friction law F(v) for v = V sin θ: the first harmonic's
/// amplitude over V (real: the law is static and odd).
pub fn describing_function(f: impl Fn(f64) -> f64, amplitude: f64) -> f64 {
    let n = 4000;
    let mut s = 0.0;
    for k in 0..n {
        let th = (k as f64 + 0.5) / n as f64 * std::f64::consts::TAU;
        s += f(amplitude * th.sin()) * th.sin();
    }
    s / n as f64 * 2.0 / amplitude
}
