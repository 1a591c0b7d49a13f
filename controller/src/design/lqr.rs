//! The paper's time-weighted LQR (16)–(18) on a 4-state axis model, and the rightmost pole
//! of the closed loops it makes (the paper's tables and their continuous full-model check).

use nalgebra::{Complex, DMatrix, DVector, Vector4};

use crate::config::AxisTuning;
use crate::design::care::{self, CareError};
use crate::design::dare::{self, DareFailure};
use crate::model::{AxisModel, Mat4, Mat8};

/// Time-weighted LQR (16)–(18): the CARE for A + αI, k = r⁻¹ bᵀ P. All closed-loop poles of
/// the design model then lie left of −α.
pub fn lqr(model: &AxisModel, tuning: &AxisTuning) -> Result<Vector4<f64>, CareError> {
    let w = &tuning.bryson;
    let q = Mat4::from_diagonal(&Vector4::from_iterator(w.state.iter().map(|x| 1.0 / (x * x))));
    let r = 1.0 / (w.force * w.force);
    let a_alpha = model.a + Mat4::identity() * tuning.alpha;
    let g = model.b * model.b.transpose() / r;
    let p = care::solve(&a_alpha, &g, &q)?;
    Ok(p * model.b / r)
}

/// [`lqr`] for the axis model sampled at `period` ([`crate::design::dare`]): the same
/// weights over each held period, every pole of the sampled design model inside the circle
/// of radius e^{−α T_s}.
pub fn sampled_lqr(model: &AxisModel, tuning: &AxisTuning, period: f64) -> Result<Vector4<f64>, DareFailure> {
    let w = &tuning.bryson;
    let q = DMatrix::from_diagonal(&DVector::from_iterator(4, w.state.iter().map(|x| 1.0 / (x * x))));
    let r = DMatrix::from_element(1, 1, 1.0 / (w.force * w.force));
    let a = DMatrix::from_column_slice(4, 4, model.a.as_slice());
    let b = DMatrix::from_column_slice(4, 1, model.b.as_slice());
    let k = dare::sampled_lqr(&a, &b, &q, &r, tuning.alpha, period, 0..0)?;
    Ok(Vector4::from_iterator(k.iter().copied()))
}

fn rightmost(poles: impl Iterator<Item = Complex<f64>>) -> Complex<f64> {
    poles.fold(Complex::new(f64::NEG_INFINITY, 0.0), |m, l| if l.re > m.re { l } else { m })
}

/// Iterations the Schur decomposition may take before giving up (an 8×8 matrix typically
/// needs a few dozen); unbounded, some matrices of extreme parameters never converge.
const SCHUR_ITERATIONS: usize = 10_000;

/// NaN where the eigenvalues did not converge.
const NOT_CONVERGED: Complex<f64> = Complex::new(f64::NAN, f64::NAN);

/// The pole with the largest real part of an 8-state system (NaN if the eigenvalue
/// iteration does not converge).
pub fn rightmost_pole(a: &Mat8) -> Complex<f64> {
    nalgebra::linalg::Schur::try_new(*a, f64::EPSILON, SCHUR_ITERATIONS)
        .map_or(NOT_CONVERGED, |s| rightmost(s.complex_eigenvalues().iter().copied()))
}

/// The same for a 4-state design model.
pub fn rightmost_pole4(a: &Mat4) -> Complex<f64> {
    nalgebra::linalg::Schur::try_new(*a, f64::EPSILON, SCHUR_ITERATIONS)
        .map_or(NOT_CONVERGED, |s| rightmost(s.complex_eigenvalues().iter().copied()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Bryson;
    use crate::model::{ModelParameters, OperatingPoint};

    const NOMINAL: ModelParameters = ModelParameters(crane_interface::Mechanics::NOMINAL);

    fn tuning(state: [f64; 4], force: f64, alpha: f64) -> AxisTuning {
        AxisTuning { bryson: Bryson { state, force }, alpha }
    }

    #[test]
    fn the_b_axis_is_open_loop_unstable_as_its_characteristic_polynomial_says() {
        // Written out from M, D, K of (13)–(14) (docs/model-and-control.md): with
        // M = [[m + J_MC k_GC², m s], [m s, m s² + J_Lx]], D = diag(d_C, 0),
        // K = [[0, m g], [m g, m s g]], det(M λ² + D λ + K) =
        // (M11 λ² + d_C λ)(M22 λ² + m s g) − (M12 λ² + m g)². It is −(m g)² < 0 at λ = 0 and
        // grows as (M11 M22 − M12²) λ⁴ > 0: a positive real root, found by bisection.
        let p = NOMINAL;
        for m in [400.0, 930.0, 2000.0] {
            let (s, g) = (p.s_L, p.g);
            let (m11, m12, m22) = (m + p.J_MC * p.k_GC * p.k_GC, m * s, m * s * s + p.J_Lx);
            let det = |x: f64| (m11 * x * x + p.d_C * x) * (m22 * x * x + m * s * g) - (m12 * x * x + m * g).powi(2);
            let (mut lo, mut hi) = (0.0, 1.0);
            while det(hi) <= 0.0 {
                hi *= 2.0;
            }
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if det(mid) > 0.0 {
                    hi = mid
                } else {
                    lo = mid
                }
            }
            let pole = rightmost_pole4(&p.b_axis(m).unwrap().a);
            println!("m_L = {m} kg: rightmost pole {pole}, root of det {lo}");
            assert!((pole.re - lo).abs() < 1e-9 * lo && pole.im.abs() < 1e-9, "{m}: {pole} vs {lo}");
        }
    }

    #[test]
    fn lqr_places_every_design_model_pole_left_of_minus_alpha_with_a_small_residual() {
        let y = tuning([0.751, 1.205, 1.104, 0.415], 3000.0, 0.5);
        let b = tuning([0.0618, 0.7118, 0.0401, 9.2184], 4309.0, 0.5);
        for m in [400.0, 930.0, 2000.0] {
            for l in [2.0, 4.85, 8.0] {
                let op = OperatingPoint { l_R0: l, m_L: m };
                for (model, t) in [(NOMINAL.y_axis(&op).unwrap(), y), (NOMINAL.b_axis(m).unwrap(), b)] {
                    let k = lqr(&model, &t).unwrap();
                    let closed = model.a - model.b * k.transpose();
                    let pole = rightmost_pole4(&closed);
                    assert!(pole.re < -t.alpha, "{op:?}: {pole}");
                    // The residual of the CARE actually solved.
                    let q = Mat4::from_diagonal(&Vector4::from_iterator(t.bryson.state.iter().map(|x| 1.0 / (x * x))));
                    let r = 1.0 / (t.bryson.force * t.bryson.force);
                    let g = model.b * model.b.transpose() / r;
                    let aa = model.a + Mat4::identity() * t.alpha;
                    let p = care::solve(&aa, &g, &q).unwrap();
                    assert!(care::residual(&aa, &g, &q, &p) < 1e-12);
                }
            }
        }
    }
}
