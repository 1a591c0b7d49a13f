//! The coupled design's time-weighted LQR at one operating point: the full linear model with
//! both drive forces, the Bryson weights of physical quantities and the error integrators.

use nalgebra::{Complex, DMatrix, Matrix2, SMatrix};

use crate::config::CoupledTuning;
use crate::design::coupled::care::{care, CareFailure};
use crate::design::dare::sampled_lqr;
use crate::model::{ModelParameters, OperatingPoint};

/// The coupled feedback at one operating point: u_FB = −K (x − x_ref) − K_i ∫(y − y_ref) dt
/// with x = [y_T, φ_R, b_C, φ_L, ẏ_T, φ̇_R, ḃ_C, φ̇_L] and y = [y_L, φ_L].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CoupledGains {
    pub k: SMatrix<f64, 2, 8>,
    /// Zero without integral action.
    pub k_i: Matrix2<f64>,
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

/// The time-weighted LQR of the coupled design at one operating point.
pub fn lqr(p: &ModelParameters, op: &OperatingPoint, t: &CoupledTuning) -> Result<CoupledGains, CareFailure> {
    lqr_for(p, op, t, None)
}

/// [`lqr`] designed in continuous time (`sampled` None) or for the plant sampled at the
/// period `sampled` ([`crate::design::dare`]: the same weights over each held period, the
/// integrators as the controller runs them, z⁺ = z + T_s C x).
pub fn lqr_for(
    p: &ModelParameters,
    op: &OperatingPoint,
    t: &CoupledTuning,
    sampled: Option<f64>,
) -> Result<CoupledGains, CareFailure> {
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
    let k = match sampled {
        None => {
            let a_alpha = &a + DMatrix::<f64>::identity(n, n) * t.alpha;
            let g = &b * &r_inv * b.transpose();
            let x = care(&a_alpha, &g, &q)?;
            r_inv * b.transpose() * x
        }
        Some(period) => {
            let r = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(t.force.map(|f| 1.0 / (f * f)).to_vec()));
            sampled_lqr(&a, &b, &q, &r, t.alpha, period, 8..n)
                .map_err(|e| CareFailure { why: e.why, pole: Complex::new(f64::NAN, f64::NAN) })?
        }
    };
    let mut gains = CoupledGains { k: SMatrix::zeros(), k_i: Matrix2::zeros() };
    gains.k.copy_from(&k.columns(0, 8));
    for (column, &j) in integrated.iter().enumerate() {
        gains.k_i.column_mut(j).copy_from(&k.column(8 + column));
    }
    Ok(gains)
}
