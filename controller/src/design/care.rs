//! The continuous algebraic Riccati equation AᵀX + XA − XGX + Q = 0 (G = B R⁻¹ Bᵀ) for the
//! 4-state axis models: the stabilising solution by the matrix sign function of the
//! Hamiltonian (robust for unstable A, no eigenvector computation), refined by
//! Newton–Kleinman steps, each a Lyapunov equation solved exactly.

use nalgebra::{SMatrix, SVector};

use crate::model::Mat4;

type Mat8 = SMatrix<f64, 8, 8>;

#[derive(Clone, Debug, PartialEq)]
pub enum CareError {
    /// The Hamiltonian has eigenvalues on (or too near) the imaginary axis: the pair is not
    /// stabilisable/detectable with these weights.
    NoStabilisingSolution,
    NotConverged {
        residual: f64,
    },
}

impl std::fmt::Display for CareError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::NoStabilisingSolution => {
                write!(f, "the Riccati equation has no stabilising solution (Hamiltonian singular)")
            }
            Self::NotConverged { residual } => {
                write!(f, "the Riccati solution did not converge (relative residual {residual:.1e})")
            }
        }
    }
}

impl std::error::Error for CareError {}

fn norm1(m: &Mat8) -> f64 {
    (0..8).map(|j| m.column(j).iter().map(|x| x.abs()).sum::<f64>()).fold(0.0, f64::max)
}

/// Relative residual ‖AᵀX + XA − XGX + Q‖ / (‖Q‖ + ‖AᵀX + XA‖ + ‖XGX‖).
pub fn residual(a: &Mat4, g: &Mat4, q: &Mat4, x: &Mat4) -> f64 {
    let lin = a.transpose() * x + x * a;
    let quad = x * g * x;
    (lin - quad + q).norm() / (q.norm() + lin.norm() + quad.norm()).max(f64::MIN_POSITIVE)
}

/// Solves AᵀX + XA = −C by the Kronecker form (16 unknowns).
fn lyapunov(a: &Mat4, c: &Mat4) -> Option<Mat4> {
    let at = a.transpose();
    let mut k = SMatrix::<f64, 16, 16>::zeros();
    // vec(AᵀX) = (I ⊗ Aᵀ) vec X, vec(XA) = (Aᵀ ⊗ I) vec X, column-major vec.
    for i in 0..4 {
        for j in 0..4 {
            for r in 0..4 {
                k[(4 * i + r, 4 * i + j)] += at[(r, j)];
                k[(4 * j + r, 4 * i + r)] += at[(j, i)];
            }
        }
    }
    let rhs = SVector::<f64, 16>::from_column_slice((-c).as_slice());
    let x = k.lu().solve(&rhs)?;
    let x = Mat4::from_column_slice(x.as_slice());
    Some((x + x.transpose()) * 0.5)
}

/// The stabilising solution X = Xᵀ ≥ 0 (A − G X Hurwitz).
pub fn solve(a: &Mat4, g: &Mat4, q: &Mat4) -> Result<Mat4, CareError> {
    let mut h = Mat8::zeros();
    h.fixed_view_mut::<4, 4>(0, 0).copy_from(a);
    h.fixed_view_mut::<4, 4>(0, 4).copy_from(&(-g));
    h.fixed_view_mut::<4, 4>(4, 0).copy_from(&(-q));
    h.fixed_view_mut::<4, 4>(4, 4).copy_from(&(-a.transpose()));

    // Newton iteration for sign(H) with determinant scaling.
    let mut z = h;
    for _ in 0..100 {
        let det = z.determinant();
        if !det.is_finite() || det == 0.0 {
            return Err(CareError::NoStabilisingSolution);
        }
        let c = det.abs().powf(-1.0 / 8.0);
        let inv = z.try_inverse().ok_or(CareError::NoStabilisingSolution)?;
        let next = (z * c + inv / c) * 0.5;
        let change = norm1(&(next - z));
        z = next;
        if change <= 1e-13 * norm1(&z) {
            break;
        }
    }
    // Stable subspace [I; X]: (W + I)[I; X] = 0, solved in the least-squares sense.
    let w = z;
    let mut lhs = SMatrix::<f64, 8, 4>::zeros();
    lhs.fixed_view_mut::<4, 4>(0, 0).copy_from(&w.fixed_view::<4, 4>(0, 4));
    lhs.fixed_view_mut::<4, 4>(4, 0).copy_from(&(w.fixed_view::<4, 4>(4, 4) + Mat4::identity()));
    let mut rhs = SMatrix::<f64, 8, 4>::zeros();
    rhs.fixed_view_mut::<4, 4>(0, 0).copy_from(&(-(w.fixed_view::<4, 4>(0, 0) + Mat4::identity())));
    rhs.fixed_view_mut::<4, 4>(4, 0).copy_from(&(-w.fixed_view::<4, 4>(4, 0)));
    let normal = lhs.transpose() * lhs;
    let mut x = normal.lu().solve(&(lhs.transpose() * rhs)).ok_or(CareError::NoStabilisingSolution)?;
    x = (x + x.transpose()) * 0.5;

    // Newton–Kleinman refinement: each step a Lyapunov equation for A − G X.
    let mut best = (residual(a, g, q, &x), x);
    for _ in 0..8 {
        if best.0 < 1e-14 {
            break;
        }
        let ak = a - g * x;
        let Some(next) = lyapunov(&ak, &(q + x * g * x)) else { break };
        x = next;
        let r = residual(a, g, q, &x);
        if r < best.0 {
            best = (r, x);
        } else {
            break;
        }
    }
    if best.0 > 1e-9 {
        return Err(CareError::NotConverged { residual: best.0 });
    }
    Ok(best.1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scalar_like_system_has_the_closed_form_solution() {
        // Four decoupled ẋ = a x + u with q = 1, r = 1: X = a + sqrt(a² + 1).
        let a = Mat4::from_diagonal(&SVector::<f64, 4>::new(-2.0, -0.5, 0.5, 3.0));
        let x = solve(&a, &Mat4::identity(), &Mat4::identity()).unwrap();
        for i in 0..4 {
            let ai = a[(i, i)];
            assert!((x[(i, i)] - (ai + (ai * ai + 1.0).sqrt())).abs() < 1e-12);
        }
    }

    #[test]
    fn unstable_double_integrator_chain_is_stabilised() {
        let mut a = Mat4::zeros();
        a[(0, 1)] = 1.0;
        a[(1, 2)] = 1.0;
        a[(2, 3)] = 1.0;
        a[(3, 0)] = 5.0; // unstable
        let b = SVector::<f64, 4>::new(0.0, 0.0, 0.0, 1.0);
        let g = b * b.transpose();
        let q = Mat4::from_diagonal(&SVector::<f64, 4>::new(1.0, 10.0, 1e-2, 1e3));
        let x = solve(&a, &g, &q).unwrap();
        assert!(residual(&a, &g, &q, &x) < 1e-13);
        let closed = a - g * x;
        assert!(closed.complex_eigenvalues().iter().all(|l| l.re < 0.0));
    }

    #[test]
    fn uncontrollable_unstable_mode_is_reported() {
        let a = Mat4::from_diagonal(&SVector::<f64, 4>::new(1.0, -1.0, -1.0, -1.0));
        let b = SVector::<f64, 4>::new(0.0, 1.0, 1.0, 1.0);
        let g = b * b.transpose();
        assert!(solve(&a, &g, &Mat4::identity()).is_err());
    }
}
