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
use crate::scenario::Expect;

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

/// Column `name` of rows `[a, b)`, read in place: a Monte Carlo study computes the metrics of
/// thousands of runs, and a copied column is fresh pages every time.
fn cells<'a>(trace: &'a Trace, name: &str, a: usize, b: usize) -> impl Iterator<Item = f64> + 'a {
    let i = crate::cosim::COLUMNS.iter().position(|c| *c == name).expect("known column");
    trace.rows[a..b].iter().map(move |r| r[i])
}

/// Index ranges [start, end) of the holds (constant references) of at least `min` seconds.
pub fn holds(trace: &Trace, step: f64, min: f64) -> Vec<(usize, usize)> {
    let rows = &trace.rows;
    let [y, phi] =
        ["y_L_ref", "phi_L_ref"].map(|c| crate::cosim::COLUMNS.iter().position(|n| *n == c).expect("known column"));
    let min_len = (min / step).round() as usize;
    let mut out = Vec::new();
    let mut start = 0;
    for i in 1..=rows.len() {
        let end_of_hold = i == rows.len() || rows[i][y] != rows[i - 1][y] || rows[i][phi] != rows[i - 1][phi];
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

/// The settling ratio of one column over the long holds: the largest envelope ratio.
fn settling(trace: &Trace, name: &str, long_holds: &[(usize, usize)], step: f64) -> Option<f64> {
    let n = (SETTLING_WINDOW / step).round() as usize;
    long_holds
        .iter()
        .map(|&(_, end)| {
            let last = max_abs(cells(trace, name, end - n, end));
            let before = max_abs(cells(trace, name, end - 2 * n, end - n));
            if last == 0.0 {
                0.0
            } else {
                last / before
            }
        })
        .reduce(f64::max)
}

pub fn compute(trace: &Trace, step: f64) -> Metrics {
    let long_holds = holds(trace, step, STEADY_HOLD);
    let windows = steady_windows(trace, step);
    let len = trace.rows.len();
    let all = |name| max_abs(cells(trace, name, 0, len));
    let in_windows = |name: &'static str| {
        (!windows.is_empty()).then(|| max_abs(windows.iter().flat_map(|&(a, b)| cells(trace, name, a, b))))
    };
    Metrics {
        y_L_max_error: all("e_y"),
        y_L_steady_error: in_windows("e_y"),
        phi_L_max_error_deg: all("e_phi").to_degrees(),
        phi_L_steady_error_deg: in_windows("e_phi").map(f64::to_degrees),
        y_L_settling: settling(trace, "e_y", &long_holds, step),
        phi_L_settling: settling(trace, "e_phi", &long_holds, step),
        tau_MT_peak: all("tau_MT"),
        tau_MC_peak: all("tau_MC"),
        residual_sway_deg: in_windows("phi_R").map(f64::to_degrees),
        holds: long_holds.len(),
    }
}

/// The window at the end of a run the final errors are taken over (s).
pub const FINAL_WINDOW: f64 = 1.0;

/// The window at the end of a run the torques' final swing is taken over (s): several periods
/// of the slowest hunting seen at rest (0.3–0.5 Hz).
pub const HOLD_WINDOW: f64 = 10.0;

/// What an envelope scenario checks, from the trace's envelope columns. A quantity whose
/// columns the trace lacks is None.
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct Envelope {
    /// Total time (s) the trolley or the carriage rests on an end stop.
    pub end_stop_time: Option<f64>,
    /// Contacts: rising edges of `end_stop_T` and `end_stop_C` together (a drive on its stop
    /// at the start counts as one).
    pub end_stop_contacts: Option<usize>,
    /// Longest uninterrupted saturation (s) of the trolley and of the carriage torque.
    pub saturation_T_longest: Option<f64>,
    pub saturation_C_longest: Option<f64>,
    /// max |y_L − y_L,ref| (mm) and |φ_L − φ_L,ref| (deg) over the last [`FINAL_WINDOW`].
    pub final_y_L_error_mm: f64,
    pub final_phi_L_error_deg: f64,
    /// max |φ_R| (deg) from the expectation's `sway_after` to the end.
    pub sway_deg: f64,
    /// Each flag the expectation names: whether it was raised (None: not in the trace).
    pub flags: Vec<(String, Option<bool>)>,
    /// rms (N·m) of the commanded torques above 20 Hz, trolley and carriage
    /// ([`rms_above_20_hz`]): chatter that never holds a limit for long.
    pub torque_noise: [f64; 2],
    /// The largest 2 s rms (N·m) of the commanded torques in 3–20 Hz, trolley and carriage
    /// ([`oscillation_3_to_20_hz`]): a lightly damped loop's oscillation on a move.
    pub torque_oscillation: [f64; 2],
    /// Peak-to-peak swing (N·m) of the commanded torques over the last [`HOLD_WINDOW`],
    /// trolley and carriage ([`final_swing`]): a hold that hunts.
    pub final_torque_swing: [f64; 2],
    /// What the supervision did, in a run that checks faults ([`crate::faults`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub faults: Option<crate::faults::FaultFigures>,
    /// max |τ| (N·m) over the last [`HOLD_WINDOW`], trolley and carriage.
    pub final_torque: [f64; 2],
    /// Both brakes closed over the whole last [`HOLD_WINDOW`] (None: no brake columns).
    pub final_brakes_closed: Option<bool>,
    /// Time (s) from the end of the last push to the start of the brakes' last closed
    /// stretch, which lasts to the end (None: no push or brake columns; infinite: the brakes
    /// are open at the end).
    pub standstill_return_time: Option<f64>,
    /// Largest step-to-step change (N·m) of the torques after the first 2 s.
    pub torque_step: [f64; 2],
}

/// Time from the end of the last nonzero `push` sample to the start of the last stretch of
/// `closed` that reaches the end (infinite if `closed` is false at the end).
fn return_time(push: &[f64], closed: &[bool], step: f64) -> Option<f64> {
    let end = push.iter().rposition(|&f| f != 0.0)? + 1;
    let open_last = closed.iter().rposition(|&c| !c);
    Some(match open_last {
        Some(i) if i + 1 == closed.len() => f64::INFINITY,
        Some(i) => ((i + 1).max(end) - end) as f64 * step,
        None => 0.0,
    })
}

/// max − min of the samples in the last `window` seconds of a run sampled at `step`.
pub fn final_swing(x: &[f64], step: f64, window: f64) -> f64 {
    let from = x.len().saturating_sub((window / step).round() as usize);
    let late = &x[from..];
    late.iter().copied().fold(f64::NEG_INFINITY, f64::max) - late.iter().copied().fold(f64::INFINITY, f64::min)
}

/// One biquad section (direct form I) of a high-pass with corner f0 and quality q at the
/// sampling rate fs (bilinear transform with the corner prewarped).
fn biquad_high_pass(x: &[f64], f0: f64, q: f64, fs: f64) -> Vec<f64> {
    biquad(x, f0, q, fs, false)
}

/// The same section as a low-pass.
fn biquad_low_pass(x: &[f64], f0: f64, q: f64, fs: f64) -> Vec<f64> {
    biquad(x, f0, q, fs, true)
}

fn biquad(x: &[f64], f0: f64, q: f64, fs: f64, low: bool) -> Vec<f64> {
    let w0 = std::f64::consts::TAU * f0 / fs;
    let alpha = w0.sin() / (2.0 * q);
    let (c, a0) = (w0.cos(), 1.0 + alpha);
    let (b0, b1, b2) = if low {
        ((1.0 - c) / 2.0 / a0, (1.0 - c) / a0, (1.0 - c) / 2.0 / a0)
    } else {
        ((1.0 + c) / 2.0 / a0, -(1.0 + c) / a0, (1.0 + c) / 2.0 / a0)
    };
    let (a1, a2) = (-2.0 * c / a0, (1.0 - alpha) / a0);
    let (mut x1, mut x2, mut y1, mut y2) = (0.0, 0.0, 0.0, 0.0);
    x.iter()
        .map(|&x0| {
            let y0 = b0 * x0 + b1 * x1 + b2 * x2 - a1 * y1 - a2 * y2;
            (x2, x1, y2, y1) = (x1, x0, y1, y0);
            y0
        })
        .collect()
}

/// A trace after its first 2 s through `filter` forwards and backwards (no phase shift),
/// without the filtered signal's first and last 0.5 s (the filter's transients); None for a
/// trace shorter than 3 s.
fn filtered_twice(x: &[f64], step: f64, filter: impl Fn(Vec<f64>) -> Vec<f64>) -> Option<Vec<f64>> {
    let (skip, edge) = ((2.0 / step) as usize, (0.5 / step) as usize);
    if x.len() <= skip + 2 * edge {
        return None;
    }
    let mut y = x[skip..].to_vec();
    // Forwards, then backwards over the reversed signal, which the second reversal restores.
    for _ in 0..2 {
        y = filter(y);
        y.reverse();
    }
    Some(y[edge..y.len() - edge].to_vec())
}

fn rms(x: &[f64]) -> f64 {
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}

/// The rms of a trace above 20 Hz: a 4th-order Butterworth high-pass run forwards and
/// backwards (no phase shift), after the first 2 s, without the first and last 0.5 s of
/// the filtered signal (the filter's transients). 0 for a trace shorter than 3 s.
pub fn rms_above_20_hz(x: &[f64], step: f64) -> f64 {
    let fs = 1.0 / step;
    let high_pass = |y: Vec<f64>| BUTTERWORTH_4.iter().fold(y, |y, &q| biquad_high_pass(&y, 20.0, q, fs));
    filtered_twice(x, step, high_pass).map_or(0.0, |mid| rms(&mid))
}

/// The 4th-order Butterworth sections' qualities.
const BUTTERWORTH_4: [f64; 2] = [0.541_196_1, 1.306_562_96];

/// The window of [`oscillation_3_to_20_hz`] (s) and its step.
const OSCILLATION_WINDOW: f64 = 2.0;
const OSCILLATION_WINDOW_STEP: f64 = 0.5;

/// The largest rms of a trace in 3–20 Hz over a window of [`OSCILLATION_WINDOW`]: a
/// 4th-order Butterworth high-pass at 3 Hz and low-pass at 20 Hz, each run forwards and
/// backwards (no phase shift), after the first 2 s and without the filtered signal's first
/// and last 0.5 s, as [`rms_above_20_hz`]; windows every 0.5 s. A lightly damped loop (a
/// torque delay near its margin) oscillates at a few hertz on a move's torques, which the
/// 20 Hz measure does not see and a move's own torques (below 3 Hz) do not reach. 0 for a
/// trace shorter than 3 s.
pub fn oscillation_3_to_20_hz(x: &[f64], step: f64) -> f64 {
    let fs = 1.0 / step;
    let band_pass = |y: Vec<f64>| {
        BUTTERWORTH_4.iter().fold(y, |y, &q| biquad_low_pass(&biquad_high_pass(&y, 3.0, q, fs), 20.0, q, fs))
    };
    let Some(mid) = filtered_twice(x, step, band_pass) else {
        return 0.0;
    };
    let (window, stride) =
        (((OSCILLATION_WINDOW / step) as usize).min(mid.len()), ((OSCILLATION_WINDOW_STEP / step) as usize).max(1));
    (0..=mid.len() - window).step_by(stride).map(|a| rms(&mid[a..a + window])).fold(0.0, f64::max)
}

/// Time (s) a 0/1 column is set, and its longest run of set samples (s).
fn set_time(x: &[f64], step: f64) -> (f64, f64) {
    let (mut total, mut run, mut longest) = (0usize, 0usize, 0usize);
    for &v in x {
        if v != 0.0 {
            total += 1;
            run += 1;
            longest = longest.max(run);
        } else {
            run = 0;
        }
    }
    (total as f64 * step, longest as f64 * step)
}

fn rising_edges(x: &[f64]) -> usize {
    let mut prev = 0.0;
    x.iter()
        .filter(|&&v| {
            let rise = v != 0.0 && prev == 0.0;
            prev = v;
            rise
        })
        .count()
}

pub fn envelope(trace: &Trace, step: f64, expect: &Expect) -> Envelope {
    let n = trace.rows.len();
    let last = n.saturating_sub((FINAL_WINDOW / step).round() as usize);
    let (ey, ephi, phi_r) = (trace.column("e_y"), trace.column("e_phi"), trace.column("phi_R"));
    let from = ((expect.sway_after.unwrap_or(0.0) / step).round() as usize).min(n);
    let stops = trace.extra_column("end_stop_T").zip(trace.extra_column("end_stop_C"));
    let saturation = |name: &str| trace.extra_column(name).map(|x| set_time(&x, step).1);
    let closed: Option<Vec<bool>> = trace
        .extra_column("brake_closed_T")
        .zip(trace.extra_column("brake_closed_C"))
        .map(|(t, c)| t.iter().zip(&c).map(|(a, b)| *a != 0.0 && *b != 0.0).collect());
    Envelope {
        end_stop_time: stops.as_ref().map(|(t, c)| {
            let either: Vec<f64> = t.iter().zip(c).map(|(a, b)| a.max(*b)).collect();
            set_time(&either, step).0
        }),
        end_stop_contacts: stops.as_ref().map(|(t, c)| rising_edges(t) + rising_edges(c)),
        saturation_T_longest: saturation("saturated_T"),
        saturation_C_longest: saturation("saturated_C"),
        final_y_L_error_mm: max_abs(ey[last..].iter().copied()) * 1e3,
        final_phi_L_error_deg: max_abs(ephi[last..].iter().copied()).to_degrees(),
        sway_deg: max_abs(phi_r[from..].iter().copied()).to_degrees(),
        flags: expect
            .flags
            .iter()
            .map(|f| (f.clone(), trace.extra_column(f).map(|x| x.iter().any(|&v| v != 0.0))))
            .collect(),
        torque_noise: ["tau_MT", "tau_MC"].map(|c| rms_above_20_hz(&trace.column(c), step)),
        torque_oscillation: ["tau_MT", "tau_MC"].map(|c| oscillation_3_to_20_hz(&trace.column(c), step)),
        final_torque_swing: ["tau_MT", "tau_MC"].map(|c| final_swing(&trace.column(c), step, HOLD_WINDOW)),
        faults: crate::faults::figures(trace, step, expect),
        final_torque: ["tau_MT", "tau_MC"].map(|c| {
            let x = trace.column(c);
            let from = x.len().saturating_sub((HOLD_WINDOW / step).round() as usize);
            max_abs(x[from..].iter().copied())
        }),
        final_brakes_closed: closed.as_ref().map(|c| {
            let from = c.len().saturating_sub((HOLD_WINDOW / step).round() as usize);
            c[from..].iter().all(|&b| b)
        }),
        standstill_return_time: closed
            .as_ref()
            .zip(trace.extra_column("F_load"))
            .and_then(|(c, push)| return_time(&push, c, step)),
        torque_step: ["tau_MT", "tau_MC"].map(|c| {
            let x = trace.column(c);
            let from = ((2.0 / step).round() as usize).min(x.len());
            max_abs(x[from..].windows(2).map(|w| w[1] - w[0]))
        }),
    }
}

/// One `[expect]` limit against its measured value.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Check {
    /// What is checked, with its limit, e.g. "end-stop time <= 0 s".
    pub what: String,
    /// The measured value, or why there is none.
    pub measured: String,
    pub pass: bool,
}

/// The checks of `expect` on a run's envelope. A quantity the trace cannot give (a column
/// the FMU does not declare) fails.
pub fn check(e: &Envelope, expect: &Expect) -> Vec<Check> {
    let mut out = Vec::new();
    let limit = |what: String, measured: Option<f64>, max: f64, unit: &str| match measured {
        // Durations are sample counts times the step: 3 x 0.1 s may exceed 0.3 s by an ulp.
        Some(v) => Check { what, measured: format!("{v:.4} {unit}"), pass: v <= max + 1e-9 * max.abs().max(1.0) },
        None => Check { what, measured: "not in the trace".into(), pass: false },
    };
    if let Some(max) = expect.max_end_stop_time {
        out.push(limit(format!("end-stop time <= {max} s"), e.end_stop_time, max, "s"));
    }
    if let Some(max) = expect.max_end_stop_contacts {
        let what = format!("end-stop contacts <= {max}");
        out.push(match e.end_stop_contacts {
            Some(c) => Check { what, measured: c.to_string(), pass: c <= max },
            None => Check { what, measured: "not in the trace".into(), pass: false },
        });
    }
    if let Some(max) = expect.max_saturation_time {
        let longest = e.saturation_T_longest.zip(e.saturation_C_longest).map(|(t, c)| t.max(c));
        out.push(limit(format!("longest saturation <= {max} s"), longest, max, "s"));
    }
    if let Some(max) = expect.final_y_L_error_mm {
        out.push(limit(format!("final |y_L error| <= {max} mm"), Some(e.final_y_L_error_mm), max, "mm"));
    }
    if let Some(max) = expect.final_phi_L_error_deg {
        out.push(limit(format!("final |phi_L error| <= {max} deg"), Some(e.final_phi_L_error_deg), max, "deg"));
    }
    if let Some(max) = expect.max_sway_deg {
        let after = expect.sway_after.unwrap_or(0.0);
        out.push(limit(format!("|phi_R| after {after} s <= {max} deg"), Some(e.sway_deg), max, "deg"));
    }
    // A limit on each drive's torque figure.
    let torques = |what: &str, [t, c]: [f64; 2], [mt, mc]: [f64; 2]| Check {
        what: format!("{what} <= {t} / {c} N.m (trolley / carriage)"),
        measured: format!("{mt:.4} / {mc:.4} N.m"),
        pass: mt <= t && mc <= c,
    };
    if let Some(limit) = expect.max_torque_noise {
        out.push(torques("torque noise > 20 Hz", limit, e.torque_noise));
    }
    if let Some(limit) = expect.max_torque_oscillation {
        out.push(torques("torque oscillation 3-20 Hz (largest 2 s rms)", limit, e.torque_oscillation));
    }
    if let Some(limit) = expect.max_final_torque_swing {
        let what = format!("torque swing at rest (last {HOLD_WINDOW} s, peak to peak)");
        out.push(torques(&what, limit, e.final_torque_swing));
    }
    if let Some(limit) = expect.max_final_torque {
        out.push(torques(&format!("|torque| at rest (last {HOLD_WINDOW} s)"), limit, e.final_torque));
    }
    if let Some(limit) = expect.max_torque_step {
        out.push(torques("torque step per communication step", limit, e.torque_step));
    }
    if let Some(want) = expect.final_brakes_closed {
        out.push(Check {
            what: format!("brakes closed over the last {HOLD_WINDOW} s: {want}"),
            measured: match e.final_brakes_closed {
                Some(c) => c.to_string(),
                None => "not in the trace (no standstill)".into(),
            },
            pass: e.final_brakes_closed == Some(want),
        });
    }
    if let Some(max) = expect.max_standstill_return_time {
        out.push(limit(format!("back in standstill after the push <= {max} s"), e.standstill_return_time, max, "s"));
    }
    for (flag, raised) in &e.flags {
        out.push(Check {
            what: format!("{flag} raised"),
            measured: match raised {
                Some(true) => "raised".into(),
                Some(false) => "never raised".into(),
                None => "not in the trace (the FMU does not declare it)".into(),
            },
            pass: *raised == Some(true),
        });
    }
    if let Some(f) = &e.faults {
        out.extend(crate::faults::check(f, expect));
    }
    out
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
        Trace { rows, ..Default::default() }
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
