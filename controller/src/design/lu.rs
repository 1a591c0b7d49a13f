//! A linear solve A x = b by LU decomposition with partial pivoting in a fixed buffer (no
//! heap), for the Newton–Kleinman steps' Kronecker systems (up to 55 unknowns). It performs
//! the floating-point operations of nalgebra's `LU::new` and `LU::solve` one for one and in
//! their order (the pivot: the first entry of largest modulus; the multipliers: the column
//! times the pivot's reciprocal; each update y − p·x; forward substitution with the unit
//! diagonal, back substitution dividing by U's), so its solution is the same to the bit
//! (tested), while its columns are contiguous slices the compiler can vectorise.

/// The largest system: the symmetric unknowns of a 10-state Lyapunov equation, 10 · 11 / 2.
pub const MAX: usize = 55;

/// An m × m matrix stored by columns (`a[column][row]`) and its right-hand side.
pub struct System {
    pub m: usize,
    pub a: [[f64; MAX]; MAX],
    pub b: [f64; MAX],
}

impl System {
    pub fn zeros(m: usize) -> Self {
        assert!(m <= MAX, "{m} unknowns exceed the solver's {MAX}");
        System { m, a: [[0.0; MAX]; MAX], b: [0.0; MAX] }
    }

    /// Solves in place: the solution in `b[..m]`, false where U has a zero pivot (a
    /// singular matrix), as nalgebra's solve returns None.
    pub fn solve(&mut self) -> bool {
        let m = self.m;
        let a = &mut self.a;
        let mut swaps = [(0usize, 0usize); MAX];
        let mut count = 0;
        for i in 0..m {
            // The first entry of largest modulus (a NaN never replaces the first).
            let mut pivot = i;
            let mut largest = a[i][i].abs();
            for (r, x) in a[i].iter().enumerate().take(m).skip(i + 1) {
                if x.abs() > largest {
                    largest = x.abs();
                    pivot = r;
                }
            }
            let diag = a[i][pivot];
            if diag == 0.0 {
                // No non-zero entry in this column: U keeps a zero pivot.
                continue;
            }
            if pivot != i {
                swaps[count] = (i, pivot);
                count += 1;
                for column in a.iter_mut().take(m) {
                    column.swap(i, pivot);
                }
            }
            let inverse = 1.0 / diag;
            let (head, tail) = a.split_at_mut(i + 1);
            let multipliers = &mut head[i][i + 1..m];
            for x in multipliers.iter_mut() {
                *x *= inverse;
            }
            for column in tail.iter_mut().take(m - i - 1) {
                let p = column[i];
                for (y, x) in column[i + 1..m].iter_mut().zip(multipliers.iter()) {
                    *y -= p * *x;
                }
            }
        }
        let b = &mut self.b;
        for &(i, pivot) in &swaps[..count] {
            b.swap(i, pivot);
        }
        // L y = P b, L with a unit diagonal.
        for i in 0..m.saturating_sub(1) {
            let coefficient = b[i];
            for (y, l) in b[i + 1..m].iter_mut().zip(&a[i][i + 1..m]) {
                *y -= coefficient * l;
            }
        }
        // U x = y.
        for i in (0..m).rev() {
            let diag = a[i][i];
            if diag == 0.0 {
                return false;
            }
            let coefficient = b[i] / diag;
            b[i] = coefficient;
            for (y, u) in b[..i].iter_mut().zip(&a[i][..i]) {
                *y -= coefficient * u;
            }
        }
        true
    }
}
