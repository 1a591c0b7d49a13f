//! Tracking metrics of a run.
//!
//! Steady state means steady: only a hold (an interval of constant references) of at least
//! [`STEADY_HOLD`] counts. Its steady error is the largest error in its last
//! [`STEADY_WINDOW`], and its settling ratio compares the error envelope (largest |error|)
//! of its last [`SETTLING_WINDOW`] with that of the same time before: above 1 the error
//! grows over the hold (hunting, a limit cycle building up, drift). Runs without such a
//! hold (the paper-shaped figures) report no steady state at all.

use serde::Serialize;

use crate::cosim::Trace;

/// The shortest hold that has a steady state (s).
pub const STEADY_HOLD: f64 = 60.0;
/// The end of a hold the steady error is taken over (s).
pub const STEADY_WINDOW: f64 = 10.0;
/// The two windows at the end of a hold the settling ratio compares (s each).
pub const SETTLING_WINDOW: f64 = 30.0;

#[derive(Clone, Copy, Debug, Default, Serialize, PartialEq)]
pub struct Metrics {
    /// max |y_L − y_L,ref| over the run (m).
    pub y_L_max_error: f64,
    /// max |y_L − y_L,ref| in the last 10 s of each hold of at least 60 s (m); none without such a hold.
    pub y_L_steady_error: Option<f64>,
    /// max |φ_L − φ_L,ref| over the run (deg).
    pub phi_L_max_error_deg: f64,
    /// the same in the last 10 s of each hold of at least 60 s (deg).
    pub phi_L_steady_error_deg: Option<f64>,
    /// Largest over the holds of at least 60 s of (max |e_y| in the last 30 s) / (max |e_y|
    /// in the 30 s before): above 1 the error grows over a hold.
    pub y_L_settling: Option<f64>,
    /// The same for φ_L.
    pub phi_L_settling: Option<f64>,
    /// max |τ_MT|, max |τ_MC| (N.m).
    pub tau_MT_peak: f64,
    pub tau_MC_peak: f64,
    /// max |φ_R| in the last 10 s of each hold of at least 60 s (deg): sway left after the moves.
    pub residual_sway_deg: Option<f64>,
    /// Number of holds of at least 60 s.
    pub holds: usize,
}

fn max_abs(xs: impl Iterator<Item = f64>) -> f64 {
    xs.fold(0.0, |m, x| m.max(x.abs()))
}

/// Index ranges [start, end) of the holds (constant references) of at least `min` seconds.
pub fn holds(trace: &Trace, step: f64, min: f64) -> Vec<(usize, usize)> {
    let (y, phi) = (trace.column("y_L_ref"), trace.column("phi_L_ref"));
    let min_len = (min / step).round() as usize;
    let mut out = Vec::new();
    let mut start = 0;
    for i in 1..=y.len() {
        let end_of_hold = i == y.len() || y[i] != y[i - 1] || phi[i] != phi[i - 1];
        if end_of_hold {
            if i - start >= min_len {
                out.push((start, i));
            }
            start = i;
        }
    }
    out
}

/// Index ranges [start, end) of the last 10 s of every hold of at least 60 s.
pub fn steady_windows(trace: &Trace, step: f64) -> Vec<(usize, usize)> {
    let n = (STEADY_WINDOW / step).round() as usize;
    holds(trace, step, STEADY_HOLD).into_iter().map(|(_, end)| (end - n, end)).collect()
}

/// The settling ratio of one signal over the long holds: the largest envelope ratio.
fn settling(x: &[f64], long_holds: &[(usize, usize)], step: f64) -> Option<f64> {
    let n = (SETTLING_WINDOW / step).round() as usize;
    long_holds
        .iter()
        .map(|&(_, end)| {
            let last = max_abs(x[end - n..end].iter().copied());
            let before = max_abs(x[end - 2 * n..end - n].iter().copied());
            if last == 0.0 {
                0.0
            } else {
                last / before
            }
        })
        .reduce(f64::max)
}

pub fn compute(trace: &Trace, step: f64) -> Metrics {
    let (ey, ephi, phi_r) = (trace.column("e_y"), trace.column("e_phi"), trace.column("phi_R"));
    let long_holds = holds(trace, step, STEADY_HOLD);
    let windows = steady_windows(trace, step);
    let in_windows =
        |x: &[f64]| (!windows.is_empty()).then(|| max_abs(windows.iter().flat_map(|&(a, b)| x[a..b].iter().copied())));
    Metrics {
        y_L_max_error: max_abs(ey.iter().copied()),
        y_L_steady_error: in_windows(&ey),
        phi_L_max_error_deg: max_abs(ephi.iter().copied()).to_degrees(),
        phi_L_steady_error_deg: in_windows(&ephi).map(f64::to_degrees),
        y_L_settling: settling(&ey, &long_holds, step),
        phi_L_settling: settling(&ephi, &long_holds, step),
        tau_MT_peak: max_abs(trace.column("tau_MT").into_iter()),
        tau_MC_peak: max_abs(trace.column("tau_MC").into_iter()),
        residual_sway_deg: in_windows(&phi_r).map(f64::to_degrees),
        holds: long_holds.len(),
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

    /// 0.1 s steps: a hold of 20 s, a 1 s move, a hold of 80 s.
    fn refs() -> Vec<(f64, f64)> {
        let mut refs = vec![(0.0, 0.0); 200];
        refs.extend((1..=10).map(|i| (i as f64 * 0.1, 0.0)));
        refs.extend(vec![(1.0, 0.0); 800]);
        refs
    }

    #[test]
    fn steady_state_is_the_last_10_s_of_each_hold_of_at_least_60_s() {
        let t = trace(&refs(), |i| match i {
            5 | 150 | 450 => 0.5, // early in a hold or in one too short: not steady state
            950 => 0.01,
            _ => 0.0,
        });
        assert_eq!(holds(&t, 0.1, STEADY_HOLD), vec![(209, 1010)]);
        assert_eq!(steady_windows(&t, 0.1), vec![(910, 1010)]);
        let m = compute(&t, 0.1);
        assert_eq!(m.y_L_max_error, 0.5);
        assert_eq!(m.y_L_steady_error, Some(0.01));
        assert_eq!(m.holds, 1);
    }

    #[test]
    fn a_run_without_a_long_hold_has_no_steady_state() {
        let mut r = refs();
        r.truncate(500); // the second hold lasts 29 s
        let m = compute(&trace(&r, |_| 0.001), 0.1);
        assert_eq!(
            (m.y_L_steady_error, m.phi_L_steady_error_deg, m.y_L_settling, m.residual_sway_deg),
            (None, None, None, None)
        );
        assert_eq!(m.holds, 0);
    }

    #[test]
    fn settling_compares_the_envelope_of_the_last_30_s_with_the_30_s_before() {
        // A decaying error settles (ratio < 1), a growing one does not (ratio > 1).
        let decaying = compute(&trace(&refs(), |i| 1e-3 * (-(i as f64) * 0.01).exp() * (i as f64).sin()), 0.1);
        let growing = compute(&trace(&refs(), |i| 1e-6 * ((i as f64) * 0.004).exp() * (i as f64).sin()), 0.1);
        assert!(decaying.y_L_settling.unwrap() < 0.1, "{decaying:?}");
        assert!(growing.y_L_settling.unwrap() > 1.0, "{growing:?}");
        // A limit cycle keeps its envelope: ratio 1.
        let cycle = compute(&trace(&refs(), |i| 3e-3 * (i as f64 * 0.17).sin()), 0.1);
        assert!((cycle.y_L_settling.unwrap() - 1.0).abs() < 0.01, "{cycle:?}");
    }
}
