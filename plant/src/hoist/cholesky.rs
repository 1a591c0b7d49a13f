//! The Cholesky factorisation M = L Lᵀ of the hoisting crane's 5 × 5 mass matrix and its
//! solve, on a plain array with constant bounds (unrolled by the compiler). The operations
//! are nalgebra's (`Matrix::cholesky`, `Cholesky::solve`: column by column the updates
//! m_ij − l_jk l_ik, the pivot's square root, the column divided by it; the forward solve
//! by columns, the backward one by dot products summed from 0), on the same operands in the
//! same order: the same bits (tested), without the general code's views and strides.

use super::model::{Mat5, Vec5};

const N: usize = 5;

/// The lower factor L, by columns: `l[j][i]` is L_ij (i ≥ j).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Cholesky5 {
    l: [[f64; N]; N],
}

impl Cholesky5 {
    /// None if M is not positive definite (a pivot zero, negative or NaN), as nalgebra.
    pub(crate) fn of(m: &Mat5) -> Option<Self> {
        let mut l = [[0.0; N]; N];
        for (j, column) in l.iter_mut().enumerate() {
            for (i, x) in column.iter_mut().enumerate().skip(j) {
                *x = m[(i, j)];
            }
        }
        for j in 0..N {
            for k in 0..j {
                let factor = -l[k][j];
                for i in j..N {
                    l[j][i] = factor * l[k][i] + l[j][i];
                }
            }
            let pivot = l[j][j];
            // nalgebra refuses a zero pivot, and takes the root only of one ≥ 0 (not NaN).
            if pivot == 0.0 || !(pivot >= 0.0) {
                return None;
            }
            let root = pivot.sqrt();
            l[j][j] = root;
            for i in j + 1..N {
                l[j][i] /= root;
            }
        }
        Some(Cholesky5 { l })
    }

    /// M⁻¹ b: L y = b, then Lᵀ x = y.
    pub(crate) fn solve(&self, b: &Vec5) -> Vec5 {
        let l = &self.l;
        let mut x = [b[0], b[1], b[2], b[3], b[4]];
        for i in 0..N {
            let coeff = x[i] / l[i][i];
            x[i] = coeff;
            for r in i + 1..N {
                x[r] += -coeff * l[i][r];
            }
        }
        for i in (0..N).rev() {
            let mut dot = 0.0;
            for r in i + 1..N {
                dot += l[i][r] * x[r];
            }
            x[i] = (x[i] - dot) / l[i][i];
        }
        Vec5::new(x[0], x[1], x[2], x[3], x[4])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn factor_and_solve_are_nalgebras_to_the_bit() {
        let v = fmu::Values::from_start(crate::variables::VARIABLES);
        let p = super::super::HoistPlant::from_values(&{
            let mut v = v;
            v.set_boolean(crate::variables::HOIST_ON, true);
            v
        })
        .unwrap()
        .crane
        .p;
        for k in 0..3_000 {
            let t = k as f64;
            let q = Vec5::new(
                0.3,
                1.0 + 7.0 * (0.5 + 0.5 * (0.13 * t).sin()),
                1.4 * (0.37 * t).sin(),
                0.3 * (0.11 * t).cos(),
                1.4 * (0.23 * t).sin(),
            );
            let m = p.mass_matrix(&q);
            let (ours, theirs) = (Cholesky5::of(&m).unwrap(), m.cholesky().unwrap());
            let b =
                Vec5::new((0.7 * t).sin() * 1e3, (0.3 * t).cos() * 1e4, -t.sin(), 2.0 * (1.1 * t).cos(), 0.1 * t.sin());
            let (x, y) = (ours.solve(&b), theirs.solve(&b));
            assert_eq!(x.map(f64::to_bits), y.map(f64::to_bits), "q = {q}");
            let l = theirs.l();
            for j in 0..N {
                for i in j..N {
                    assert_eq!(ours.l[j][i].to_bits(), l[(i, j)].to_bits(), "L[{i}][{j}] at q = {q}");
                }
            }
        }
        assert!(Cholesky5::of(&-p.mass_matrix(&Vec5::new(0.0, 4.0, 0.0, 0.0, 0.0))).is_none());
        assert!(Cholesky5::of(&Mat5::zeros()).is_none());
    }
}
