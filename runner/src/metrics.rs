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
