//! Tracking metrics of a run.

use serde::Serialize;

use crate::cosim::Trace;

#[derive(Clone, Copy, Debug, Default, Serialize, PartialEq)]
pub struct Metrics {
    /// max |y_L − y_L,ref| over the run (m).
    pub y_L_max_error: f64,
    /// max |y_L − y_L,ref| in the last second of each hold (m).
    pub y_L_steady_error: f64,
    /// max |φ_L − φ_L,ref| over the run (deg).
    pub phi_L_max_error_deg: f64,
    /// the same in the last second of each hold (deg).
    pub phi_L_steady_error_deg: f64,
    /// max |τ_MT|, max |τ_MC| (N.m).
    pub tau_MT_peak: f64,
    pub tau_MC_peak: f64,
    /// max |φ_R| in the last second of each hold (deg): sway left after the moves.
    pub residual_sway_deg: f64,
    /// Number of holds (intervals of constant references, at least 1 s long).
    pub holds: usize,
}

fn max_abs(xs: impl Iterator<Item = f64>) -> f64 {
    xs.fold(0.0, |m, x| m.max(x.abs()))
}

/// Index ranges [start, end) of the last second of every hold.
pub fn steady_windows(trace: &Trace, step: f64) -> Vec<(usize, usize)> {
    let (y, phi) = (trace.column("y_L_ref"), trace.column("phi_L_ref"));
    let per_second = (1.0 / step).round() as usize;
    let mut windows = Vec::new();
    let mut start = 0;
    for i in 1..=y.len() {
        let end_of_hold = i == y.len() || y[i] != y[i - 1] || phi[i] != phi[i - 1];
        if end_of_hold {
            if i - start >= per_second {
                windows.push((i - per_second, i));
            }
            start = i;
        }
    }
    windows
}

pub fn compute(trace: &Trace, step: f64) -> Metrics {
    let (ey, ephi, phi_r) = (trace.column("e_y"), trace.column("e_phi"), trace.column("phi_R"));
    let windows = steady_windows(trace, step);
    let in_windows = |x: &[f64]| max_abs(windows.iter().flat_map(|&(a, b)| x[a..b].iter().copied()));
    Metrics {
        y_L_max_error: max_abs(ey.iter().copied()),
        y_L_steady_error: in_windows(&ey),
        phi_L_max_error_deg: max_abs(ephi.iter().copied()).to_degrees(),
        phi_L_steady_error_deg: in_windows(&ephi).to_degrees(),
        tau_MT_peak: max_abs(trace.column("tau_MT").into_iter()),
        tau_MC_peak: max_abs(trace.column("tau_MC").into_iter()),
        residual_sway_deg: in_windows(&phi_r).to_degrees(),
        holds: windows.len(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cosim::{Trace, COLUMNS};

    fn trace(refs: &[(f64, f64)], err: impl Fn(usize) -> f64) -> Trace {
        let col = |n: &str| COLUMNS.iter().position(|c| *c == n).unwrap();
        let rows = refs
            .iter()
            .enumerate()
            .map(|(i, &(y, p))| {
                let mut r = [0.0; 14];
                r[col("t")] = i as f64 * 0.1;
                r[col("y_L_ref")] = y;
                r[col("phi_L_ref")] = p;
                r[col("e_y")] = err(i);
                r
            })
            .collect();
        Trace { rows }
    }

    #[test]
    fn steady_state_is_the_last_second_of_each_hold() {
        // 0.1 s steps: hold of 2 s, a 1 s move, hold of 3 s.
        let mut refs = vec![(0.0, 0.0); 20];
        refs.extend((1..=10).map(|i| (i as f64 * 0.1, 0.0)));
        refs.extend(vec![(1.0, 0.0); 30]);
        let t = trace(&refs, |i| {
            if i == 5 || i == 45 {
                0.5
            } else if i == 55 {
                0.01
            } else {
                0.0
            }
        });
        assert_eq!(steady_windows(&t, 0.1), vec![(10, 20), (50, 60)]);
        let m = compute(&t, 0.1);
        assert_eq!(m.y_L_max_error, 0.5);
        assert_eq!(m.y_L_steady_error, 0.01, "errors early in a hold are not steady state");
        assert_eq!(m.holds, 2);
    }
}
