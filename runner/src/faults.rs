//! Faults in a run: the fieldbus faults of the measurement frames ([`Bus`]) and the figures
//! and checks of a scenario that injects a sensor fault (`[expect]` `fault_at`,
//! `max_detection_time`, `max_rest_time`, `no_fault`).

use serde::Serialize;

use crate::cosim::{group_columns, Group, Trace};
use crate::metrics::Check;
use crate::scenario::{Expect, Fieldbus};

/// The load counts as at rest below this speed (m/s) …
pub const REST_SPEED: f64 = 1e-3;
/// … with the rope's angular speed below this (rad/s): a sway of 0.1° at the pendulum's
/// 1.4 rad/s (l_R0 = 4.85 m).
pub const REST_ANGULAR_SPEED: f64 = 2.5e-3;

/// Whether a run records the supervision columns.
pub fn checks_faults(expect: &Expect) -> bool {
    expect.fault_at.is_some() || expect.no_fault
}

/// The measurement frames on their way to the controller, with the faults of [`Fieldbus`].
pub struct Bus {
    /// Steps between repeated frames and between late frames (0: none).
    repeat_every: usize,
    late_every: usize,
    /// The frame of the last step, and the one held back by a late frame.
    previous: Vec<f64>,
    held: Vec<f64>,
    /// The frame given to the controller this step.
    out: Vec<f64>,
    /// A late frame is due at this step.
    late_due: Option<usize>,
}

impl Bus {
    pub fn new(f: &Fieldbus, step: f64, width: usize) -> Bus {
        let every = |p: Option<f64>| p.map_or(0, |p| (p / step).round().max(1.0) as usize);
        Bus {
            repeat_every: every(f.repeat_period),
            late_every: every(f.late_period),
            previous: Vec::new(),
            held: vec![0.0; width],
            out: vec![0.0; width],
            late_due: None,
        }
    }

    /// The frame the controller gets at step `k` when the plant's measurements are `fresh`.
    pub fn frame(&mut self, k: usize, fresh: &[f64]) -> &[f64] {
        let hit = |every: usize| every > 0 && k > 0 && k.is_multiple_of(every);
        self.out.copy_from_slice(fresh);
        if !self.previous.is_empty() {
            if self.late_due == Some(k) {
                // The late frame arrives now, in place of this step's.
                self.out.copy_from_slice(&self.held);
                self.late_due = None;
            } else if hit(self.late_every) {
                self.held.copy_from_slice(fresh);
                self.out.copy_from_slice(&self.previous);
                self.late_due = Some(k + 1);
            } else if hit(self.repeat_every) {
                self.out.copy_from_slice(&self.previous);
            }
        }
        self.previous.clear();
        self.previous.extend_from_slice(fresh);
        &self.out
    }
}

/// What the supervision did in a run.
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct FaultFigures {
    /// The first time (s) `safe_stop` or a fault code was raised.
    pub detected_at: Option<f64>,
    /// From `fault_at` to then (s).
    pub detection_time: Option<f64>,
    /// From the detection until the load is at rest for good (s).
    pub rest_time: Option<f64>,
    /// The supervision columns the controller raised, by name.
    pub raised: Vec<String>,
    /// The columns the trace lacks.
    pub missing: bool,
}

pub fn figures(trace: &Trace, step: f64, expect: &Expect) -> Option<FaultFigures> {
    if !checks_faults(expect) {
        return None;
    }
    let columns: Vec<(&str, Vec<f64>)> =
        group_columns(Group::Fault).filter_map(|c| Some((c.name, trace.extra_column(c.name)?))).collect();
    let first = |x: &[f64]| x.iter().position(|&v| v != 0.0);
    let detected = columns.iter().filter_map(|(_, x)| first(x)).min();
    let detected_at = detected.map(|k| k as f64 * step);
    let (y, phi_r) = (trace.column("y_L"), trace.column("phi_R"));
    let moving = |k: usize| {
        k > 0
            && ((y[k] - y[k - 1]).abs() > REST_SPEED * step
                || (phi_r[k] - phi_r[k - 1]).abs() > REST_ANGULAR_SPEED * step)
    };
    let rest_time = detected.map(|d| {
        let last_move = (d..y.len()).rev().find(|&k| moving(k)).unwrap_or(d);
        (last_move - d) as f64 * step
    });
    Some(FaultFigures {
        detected_at,
        detection_time: detected_at.zip(expect.fault_at).map(|(d, f)| d - f),
        rest_time,
        raised: columns.iter().filter(|(_, x)| first(x).is_some()).map(|(n, _)| n.to_string()).collect(),
        missing: columns.len() < group_columns(Group::Fault).count(),
    })
}

/// The fault checks of `expect` on these figures.
pub fn check(f: &FaultFigures, expect: &Expect) -> Vec<Check> {
    let mut out = Vec::new();
    let seconds = |x: Option<f64>| x.map_or("never".to_string(), |v| format!("{v:.4} s"));
    if let Some(max) = expect.max_detection_time {
        out.push(Check {
            what: format!("fault detected within {max} s of t = {} s", expect.fault_at.unwrap_or(0.0)),
            measured: seconds(f.detection_time),
            pass: f.detection_time.is_some_and(|d| (-1e-9..=max + 1e-9).contains(&d)),
        });
    }
    if let Some(max) = expect.max_rest_time {
        out.push(Check {
            what: format!("load at rest within {max} s of the detection"),
            measured: seconds(f.rest_time),
            pass: f.rest_time.is_some_and(|r| r <= max + 1e-9),
        });
    }
    if expect.no_fault {
        out.push(Check {
            what: "no fault raised".into(),
            measured: if f.raised.is_empty() { "none".into() } else { f.raised.join(", ") },
            pass: f.raised.is_empty() && !f.missing,
        });
    }
    if f.missing {
        out.push(Check {
            what: "the supervision outputs are in the trace".into(),
            measured: "the controller FMU does not declare them".into(),
            pass: false,
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_repeated_frame_is_the_previous_one_and_a_late_one_comes_a_step_later() {
        let f = Fieldbus { repeat_period: Some(0.003), late_period: Some(0.005) };
        let mut bus = Bus::new(&f, 1e-3, 1);
        let got: Vec<f64> = (0..8).map(|k| bus.frame(k, &[k as f64])[0]).collect();
        // k = 3, 6: repeated; k = 5 late (4 again), its frame at k = 6 (in place of 6).
        assert_eq!(got, vec![0.0, 1.0, 2.0, 2.0, 4.0, 4.0, 5.0, 7.0]);
    }
}
