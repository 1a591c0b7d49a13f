//! Eigenvalues of the certificate's small dense loop matrices (n ≤ [`MAX`]) without heap
//! allocation: balancing, Householder reduction to Hessenberg form, then the implicit
//! double-shift (Francis) QR iteration on the active block only, since no Schur vectors are
//! needed. Each QR step is an orthogonal similarity, so the computed eigenvalues are those
//! of a matrix within a few ulps of the balanced one (relative to its norm).
//!
//! Balancing matters here: a sampled loop mixes metres and radians with the observers'
//! forces (10³–10⁴ N), so its entries span 20 orders of magnitude, and without it a
//! backward error of ε‖Φ‖ moves a pole by up to 10⁻⁵ relative (measured; the
//! Schur decomposition of the unbalanced matrix errs by 10⁻⁶). The scaling is a diagonal
//! similarity by powers of two, exact in floating point.

// Index loops over rows and columns read as the algorithm is written.
#![allow(clippy::needless_range_loop)]

use nalgebra::Complex;

/// The largest loop: 8 plant states, 2 axis observers, 4 load-moment observer states,
/// 2 error integrators.
pub const MAX: usize = 16;

/// An n × n matrix in a fixed buffer, row-major (`a[row][column]`).
#[derive(Clone, Copy, Debug)]
pub struct Square {
    pub n: usize,
    pub a: [[f64; MAX]; MAX],
}

impl Square {
    pub fn zeros(n: usize) -> Self {
        assert!(n <= MAX, "{n} states exceed the certificate's {MAX}");
        Square { n, a: [[0.0; MAX]; MAX] }
    }
}

/// A Householder reflector I − τ v vᵀ (v of 2 or 3 entries) that maps x to (β, 0, 0);
/// None when x is already of that form.
fn reflector(x: [f64; 3], len: usize) -> Option<([f64; 3], f64, f64)> {
    let tail = if len == 3 { x[1] * x[1] + x[2] * x[2] } else { x[1] * x[1] };
    if tail == 0.0 {
        return None;
    }
    let norm = (x[0] * x[0] + tail).sqrt();
    let beta = if x[0] >= 0.0 { -norm } else { norm };
    let v = [x[0] - beta, x[1], if len == 3 { x[2] } else { 0.0 }];
    let vtv = v[0] * v[0] + tail;
    Some((v, 2.0 / vtv, beta))
}

/// D⁻¹ A D with D a diagonal of powers of two that brings each row's and column's
/// off-diagonal 1-norms within a factor of two of each other (Parlett and Reinsch).
pub(crate) fn balance(m: &mut Square) {
    let n = m.n;
    let a = &mut m.a;
    for _ in 0..100 {
        let mut done = true;
        for i in 0..n {
            let (mut c, mut r) = (0.0, 0.0);
            for j in 0..n {
                if j != i {
                    c += a[j][i].abs();
                    r += a[i][j].abs();
                }
            }
            if c == 0.0 || r == 0.0 || !(c + r).is_finite() {
                continue;
            }
            // f = 2^k with 4^k ≈ r / c, from the binary exponents.
            let exponent = |x: f64| ((x.to_bits() >> 52) & 0x7ff) as i32 - 1023;
            let k = ((exponent(r) - exponent(c)) / 2).clamp(-500, 500);
            if k == 0 {
                continue;
            }
            let f = f64::from_bits(((k + 1023) as u64) << 52);
            let (cs, rs) = (c * f, r / f);
            if cs + rs < 0.95 * (c + r) {
                done = false;
                for row in a.iter_mut().take(n) {
                    row[i] *= f;
                }
                for x in a[i].iter_mut().take(n) {
                    *x /= f;
                }
            }
        }
        if done {
            break;
        }
    }
}

/// Reduces `h` to upper Hessenberg form in place (similarity).
fn hessenberg(h: &mut Square) {
    let n = h.n;
    let a = &mut h.a;
    let mut v = [0.0; MAX];
    for k in 0..n.saturating_sub(2) {
        let norm = (k + 1..n).map(|i| a[i][k] * a[i][k]).sum::<f64>().sqrt();
        let tail = (k + 2..n).map(|i| a[i][k] * a[i][k]).sum::<f64>();
        if tail == 0.0 {
            continue;
        }
        let x0 = a[k + 1][k];
        let beta = if x0 >= 0.0 { -norm } else { norm };
        v[k + 1] = x0 - beta;
        for i in k + 2..n {
            v[i] = a[i][k];
        }
        let vtv = v[k + 1] * v[k + 1] + tail;
        let tau = 2.0 / vtv;
        // From the left on rows k+1.. (row by row, so that the columns run contiguously),
        // then from the right on columns k+1...
        let mut dot = [0.0; MAX];
        for i in k + 1..n {
            for (d, x) in dot[k + 1..n].iter_mut().zip(&a[i][k + 1..n]) {
                *d += v[i] * x;
            }
        }
        for i in k + 1..n {
            let f = tau * v[i];
            for (x, d) in a[i][k + 1..n].iter_mut().zip(&dot[k + 1..n]) {
                *x -= f * d;
            }
        }
        a[k + 1][k] = beta;
        for row in a.iter_mut().take(n).skip(k + 2) {
            row[k] = 0.0;
        }
        for row in a.iter_mut().take(n) {
            let s = tau * row[k + 1..n].iter().zip(&v[k + 1..n]).map(|(x, y)| x * y).sum::<f64>();
            for (x, y) in row[k + 1..n].iter_mut().zip(&v[k + 1..n]) {
                *x -= s * y;
            }
        }
    }
}

/// The two eigenvalues of [[a, b], [c, d]], a complex pair as (re, +im), (re, −im).
fn pair(a: f64, b: f64, c: f64, d: f64) -> [Complex<f64>; 2] {
    let half_trace = 0.5 * (a + d);
    let p = 0.5 * (a - d);
    let disc = p * p + b * c;
    if disc >= 0.0 {
        let s = disc.sqrt();
        // The larger root without cancellation, the other from the determinant.
        let r1 = half_trace + if half_trace >= 0.0 { s } else { -s };
        let r2 = if r1 != 0.0 { (a * d - b * c) / r1 } else { half_trace - s };
        [Complex::new(r1, 0.0), Complex::new(r2, 0.0)]
    } else {
        let im = (-disc).sqrt();
        [Complex::new(half_trace, im), Complex::new(half_trace, -im)]
    }
}

/// The eigenvalues of `m` in `out[..n]`, NaN for those of a cluster the QR iteration could
/// not split (30 max(n, 10) double-shift steps without a deflation); returns a bound of
/// their moduli (0 when every eigenvalue was found, NaN for a matrix with NaN entries).
pub fn eigenvalues(m: &Square, out: &mut [Complex<f64>; MAX]) -> f64 {
    let n = m.n;
    let mut h = *m;
    balance(&mut h);
    hessenberg(&mut h);
    let a = &mut h.a;
    let eps = f64::EPSILON;
    let mut hi = n;
    let mut its = 0usize;
    let mut unresolved = 0.0f64;
    while hi > 0 {
        let end = hi - 1;
        // The lowest l with a negligible subdiagonal a[l][l−1] bounds the active block.
        let mut l = end;
        while l > 0 {
            let mut s = a[l - 1][l - 1].abs() + a[l][l].abs();
            if s == 0.0 {
                s = (0..=end).map(|r| a[r][r].abs()).sum::<f64>().max(f64::MIN_POSITIVE);
            }
            if a[l][l - 1].abs() <= eps * s {
                a[l][l - 1] = 0.0;
                break;
            }
            l -= 1;
        }
        if l == end {
            out[end] = Complex::new(a[end][end], 0.0);
            hi -= 1;
            its = 0;
            continue;
        }
        if l + 1 == end {
            let [z1, z2] = pair(a[l][l], a[l][end], a[end][l], a[end][end]);
            out[l] = z1;
            out[end] = z2;
            hi -= 2;
            its = 0;
            continue;
        }
        if its >= 30 * n.max(10) {
            // A cluster the iteration cannot split (the load-moment observer's four equal
            // error modes, perturbed by rounding): its eigenvalues lie in the Gershgorin
            // discs of its rows (the block is decoupled, a[l][l−1] = 0), so their moduli are
            // bounded by the largest |a_ii| + Σ_j |a_ij| over the block; go on above it.
            for r in l..=end {
                let row = (l..=end).map(|j| a[r][j].abs()).sum::<f64>();
                unresolved = if row.is_nan() { f64::NAN } else { unresolved.max(row) };
                out[r] = Complex::new(f64::NAN, f64::NAN);
            }
            hi = l;
            its = 0;
            continue;
        }
        its += 1;
        // The shifts: the trailing 2 × 2 block's eigenvalues, or every tenth step an
        // exceptional pair that breaks a cycle of the iteration.
        let (trace, det) = if its.is_multiple_of(10) {
            let w = if its.is_multiple_of(20) {
                a[end][end - 1].abs() + a[end - 1][end - 2].abs()
            } else {
                a[l + 1][l].abs() + a[l + 2][l + 1].abs()
            };
            let base = if its.is_multiple_of(20) { a[end][end] } else { a[l][l] };
            let d = 0.75 * w + base;
            (2.0 * d, d * d + 0.4375 * w * w)
        } else {
            let (p, q, r, s) = (a[end - 1][end - 1], a[end - 1][end], a[end][end - 1], a[end][end]);
            (p + s, p * s - q * r)
        };
        // First column of (H − σ₁)(H − σ₂) = H² − trace H + det I.
        let mut x = [
            a[l][l] * a[l][l] + a[l][l + 1] * a[l + 1][l] - trace * a[l][l] + det,
            a[l + 1][l] * (a[l][l] + a[l + 1][l + 1] - trace),
            a[l + 1][l] * a[l + 2][l + 1],
        ];
        for k in l..end {
            let len = if k + 2 <= end { 3 } else { 2 };
            if let Some((v, tau, beta)) = reflector(x, len) {
                let first = if k > l { k - 1 } else { l };
                if k > l {
                    a[k][k - 1] = beta;
                    a[k + 1][k - 1] = 0.0;
                    if len == 3 {
                        a[k + 2][k - 1] = 0.0;
                    }
                }
                let start = if k > l { k } else { first };
                // Rows k, k+1 (, k+2) over columns start..=end, as slices (no bounds checks).
                let (head, tail) = a.split_at_mut(k + 1);
                let r0 = &mut head[k][start..=end];
                let (t1, t2) = tail.split_at_mut(1);
                let r1 = &mut t1[0][start..=end];
                if len == 3 {
                    let r2 = &mut t2[0][start..=end];
                    for ((x0, x1), x2) in r0.iter_mut().zip(r1.iter_mut()).zip(r2.iter_mut()) {
                        let s = tau * (v[0] * *x0 + v[1] * *x1 + v[2] * *x2);
                        *x0 -= s * v[0];
                        *x1 -= s * v[1];
                        *x2 -= s * v[2];
                    }
                } else {
                    for (x0, x1) in r0.iter_mut().zip(r1.iter_mut()) {
                        let s = tau * (v[0] * *x0 + v[1] * *x1);
                        *x0 -= s * v[0];
                        *x1 -= s * v[1];
                    }
                }
                let last = (k + 3).min(end);
                for row in a.iter_mut().take(last + 1).skip(l) {
                    if len == 3 {
                        let w: &mut [f64; 3] = (&mut row[k..k + 3]).try_into().expect("three columns");
                        let s = tau * (w[0] * v[0] + w[1] * v[1] + w[2] * v[2]);
                        w[0] -= s * v[0];
                        w[1] -= s * v[1];
                        w[2] -= s * v[2];
                    } else {
                        let w: &mut [f64; 2] = (&mut row[k..k + 2]).try_into().expect("two columns");
                        let s = tau * (w[0] * v[0] + w[1] * v[1]);
                        w[0] -= s * v[0];
                        w[1] -= s * v[1];
                    }
                }
            }
            if k + 1 < end {
                x = [a[k + 1][k], a[k + 2][k], if k + 3 <= end { a[k + 3][k] } else { 0.0 }];
            }
        }
    }
    unresolved
}

/// The eigenvalue of largest modulus (of a conjugate pair the one with negative imaginary
/// part), or None if it is not known: within an unsplit cluster that might be larger.
pub fn dominant(m: &Square) -> Option<Complex<f64>> {
    let mut ev = [Complex::new(0.0, 0.0); MAX];
    let unresolved = eigenvalues(m, &mut ev);
    let mut best: Option<Complex<f64>> = None;
    for z in ev.iter().take(m.n).filter(|z| !z.re.is_nan()) {
        if best.is_none_or(|b| z.norm_sqr() >= b.norm_sqr()) {
            best = Some(*z);
        }
    }
    best.filter(|b| b.norm_sqr() > unresolved * unresolved).map(|z| if z.im > 0.0 { z.conj() } else { z })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    fn square(m: &DMatrix<f64>) -> Square {
        let mut s = Square::zeros(m.nrows());
        for i in 0..m.nrows() {
            for j in 0..m.ncols() {
                s.a[i][j] = m[(i, j)];
            }
        }
        s
    }

    fn sorted(mut v: Vec<Complex<f64>>) -> Vec<Complex<f64>> {
        v.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
        v
    }

    #[test]
    fn the_eigenvalues_are_those_of_the_schur_decomposition() {
        // Pseudo-random dense matrices of every size up to MAX (a linear congruential
        // sequence), against nalgebra's Schur decomposition.
        let mut seed = 12345u64;
        let mut next = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        for n in 1..=MAX {
            let m = DMatrix::<f64>::from_fn(n, n, |_, _| next());
            let mut ev = [Complex::new(0.0, 0.0); MAX];
            assert_eq!(eigenvalues(&square(&m), &mut ev), 0.0);
            let ours = sorted(ev[..n].to_vec());
            let theirs = sorted(m.complex_eigenvalues().iter().copied().collect());
            for (a, b) in ours.iter().zip(&theirs) {
                assert!((a - b).norm() < 1e-12, "n = {n}: {ours:?} vs {theirs:?}");
            }
        }
    }

    #[test]
    fn the_dominant_eigenvalue_of_a_rotation_with_decay_and_of_a_jordan_block() {
        // 0.9 (cos θ ± i sin θ) and 0.5, behind a similarity.
        let (r, t) = (0.9f64, 0.3f64);
        let d = DMatrix::from_row_slice(
            3,
            3,
            &[r * t.cos(), -r * t.sin(), 0.0, r * t.sin(), r * t.cos(), 0.0, 0.0, 0.0, 0.5],
        );
        let s = DMatrix::from_row_slice(3, 3, &[1.0, 2.0, 0.5, 0.0, 1.0, -1.0, 0.3, 0.0, 2.0]);
        let m = &s * d * s.clone().try_inverse().unwrap();
        let z = dominant(&square(&m)).unwrap();
        assert!((z.norm() - r).abs() < 1e-14 && (z.im + r * t.sin()).abs() < 1e-14, "{z}");
        // A Jordan block of four at 0.99 beside 0.5: the repeated eigenvalue is found to
        // its conditioning, eps^(1/4).
        let mut j = DMatrix::<f64>::identity(5, 5) * 0.99;
        for i in 0..3 {
            j[(i, i + 1)] = 1.0;
        }
        j[(4, 4)] = 0.5;
        let z = dominant(&square(&j)).unwrap();
        assert!((z.norm() - 0.99).abs() < 1e-3, "{z}");
    }
}
