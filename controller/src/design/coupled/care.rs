//! The stabilising solution of the CARE of any size (the coupled design's 8 to 10 states):
//! the matrix sign function of the Hamiltonian, refined by Newton–Kleinman steps, and why
//! it fails when it does ([`CareFailure`]).

use nalgebra::{Complex, DMatrix};

/// Why an LQR of the coupled design could not be solved.
#[derive(Clone, Debug, PartialEq)]
pub struct CareFailure {
    pub why: &'static str,
    /// The Hamiltonian's eigenvalue nearest the imaginary axis (the pole that prevents a
    /// stabilising solution), continuous time, rad/s.
    pub pole: Complex<f64>,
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
