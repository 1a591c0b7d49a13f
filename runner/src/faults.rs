//! Faults in a run: the fieldbus faults of the measurement frames ([`Bus`]), seeded random
//! fault trains in the frames ([`Train`], `[faults] random`), and the figures and checks of
//! a scenario that injects a sensor fault (`[expect]` `fault_at`, `max_detection_time`,
//! `max_rest_time`, `no_fault`).

use serde::{Deserialize, Serialize};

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
    /// The random fault train on the frames, and the step it is timed by (s).
    train: Option<Train>,
    step: f64,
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
            train: None,
            step,
        }
    }

    /// The bus of a scenario's `[fieldbus]` and `[faults]` (None: neither), for the frames
    /// of the controller inputs `inputs` (by name, in frame order) over `duration` s.
    pub fn of(scenario: &crate::scenario::Scenario, step: f64, inputs: &[&str]) -> Result<Option<Bus>, String> {
        let train = match scenario.faults.as_ref().and_then(|f| f.random.as_ref()) {
            Some(spec) => Some(Train::draw(spec, inputs, scenario.duration)?),
            None => None,
        };
        if scenario.fieldbus.is_none() && train.is_none() {
            return Ok(None);
        }
        let mut bus = Bus::new(scenario.fieldbus.as_ref().unwrap_or(&Fieldbus::default()), step, inputs.len());
        bus.train = train;
        bus.step = step;
        Ok(Some(bus))
    }

    /// The frame the controller gets at step `k` when the plant's measurements are `fresh`.
    pub fn frame(&mut self, k: usize, fresh: &[f64]) -> &[f64] {
        self.frame_on_bus(k, fresh);
        if let Some(train) = self.train.as_mut() {
            train.apply(k as f64 * self.step, &mut self.out);
        }
        &self.out
    }

    fn frame_on_bus(&mut self, k: usize, fresh: &[f64]) {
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

/// `[faults]`: faults injected into the measurement frames by the runner.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct Faults {
    pub random: Option<RandomFaults>,
}

/// `[faults] random = { seed, rate, kinds }`: a train of sensor faults drawn from `seed`, at
/// times of a Poisson process of `rate` faults per second within `window`, each of a kind
/// drawn from `kinds` on a measurement drawn from `signals`, lasting `duration` s (0: to the
/// end of the run). Kinds: `freeze` (the reading at the fault's start stays), `jump` (plus
/// 1 m, 0.1 rad, 1 m/s or 0.5 rad/s by the signal's unit), `dropout` (0).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RandomFaults {
    pub seed: u64,
    pub rate: f64,
    pub kinds: Vec<String>,
    #[serde(default = "default_signals")]
    pub signals: Vec<String>,
    /// When faults may start (s); default the whole run.
    pub window: Option<[f64; 2]>,
    #[serde(default)]
    pub duration: f64,
}

fn default_signals() -> Vec<String> {
    ["y_T", "phi_R", "b_C", "phi_L"].map(String::from).to_vec()
}

/// The kinds of a [`RandomFaults`] train.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum TrainKind {
    Freeze,
    Jump,
    Dropout,
}

/// One fault of a train: on frame entry `index` (the measurement `signal`) from `start` to
/// `end` (s).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DrawnFault {
    pub kind: TrainKind,
    pub signal: String,
    #[serde(skip)]
    pub index: usize,
    pub start: f64,
    pub end: f64,
    #[serde(skip)]
    jump: f64,
    #[serde(skip)]
    frozen: Option<f64>,
}

/// A drawn fault train, applied to the frames step by step.
#[derive(Clone, Debug, PartialEq)]
pub struct Train {
    pub faults: Vec<DrawnFault>,
}

/// SplitMix64: a seeded, portable sequence of uniform numbers in [0, 1).
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }

    fn pick<'a, T>(&mut self, from: &'a [T]) -> &'a T {
        &from[((self.next() * from.len() as f64) as usize).min(from.len() - 1)]
    }
}

impl Train {
    /// Draws the train of `spec` for a run of `duration` s whose frames carry `inputs`.
    pub fn draw(spec: &RandomFaults, inputs: &[&str], duration: f64) -> Result<Train, String> {
        let kinds: Vec<TrainKind> = spec
            .kinds
            .iter()
            .map(|k| match k.as_str() {
                "freeze" => Ok(TrainKind::Freeze),
                "jump" => Ok(TrainKind::Jump),
                "dropout" => Ok(TrainKind::Dropout),
                other => Err(format!("[faults] random: kind {other:?} is none of freeze, jump, dropout")),
            })
            .collect::<Result<_, _>>()?;
        let signals: Vec<(usize, &str)> = spec
            .signals
            .iter()
            .map(|s| {
                inputs
                    .iter()
                    .position(|i| i == s)
                    .map(|i| (i, s.as_str()))
                    .ok_or_else(|| format!("[faults] random: {s:?} is not a measurement the controller reads"))
            })
            .collect::<Result<_, _>>()?;
        if kinds.is_empty() || signals.is_empty() || !(spec.rate > 0.0 && spec.rate.is_finite()) {
            return Err("[faults] random needs a rate > 0, a kind and a signal".into());
        }
        let [from, to] = spec.window.unwrap_or([0.0, duration]);
        let mut rng = SplitMix(spec.seed);
        let mut faults = Vec::new();
        let mut t = from;
        loop {
            // Exponential gaps: a Poisson process of `rate`.
            t += -(1.0 - rng.next()).ln() / spec.rate;
            if t > to {
                break;
            }
            let kind = *rng.pick(&kinds);
            let (index, signal) = *rng.pick(&signals);
            let jump = match signal {
                "phi_R" | "phi_L" => 0.1,
                "omega_R" | "omega_L" => 0.5,
                _ => 1.0,
            };
            let end = if spec.duration > 0.0 { t + spec.duration } else { f64::INFINITY };
            faults.push(DrawnFault { kind, signal: signal.into(), index, start: t, end, jump, frozen: None });
        }
        Ok(Train { faults })
    }

    /// The frame at time t with the faults that cover t.
    pub fn apply(&mut self, t: f64, frame: &mut [f64]) {
        for f in self.faults.iter_mut().filter(|f| f.start <= t + 1e-12 && t < f.end) {
            let x = &mut frame[f.index];
            match f.kind {
                TrainKind::Freeze => *x = *f.frozen.get_or_insert(*x),
                TrainKind::Jump => *x += f.jump,
                TrainKind::Dropout => *x = 0.0,
            }
        }
    }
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

#[cfg(test)]
mod train_tests {
    use super::*;

    fn spec(seed: u64) -> RandomFaults {
        RandomFaults {
            seed,
            rate: 0.5,
            kinds: vec!["freeze".into(), "jump".into(), "dropout".into()],
            signals: default_signals(),
            window: Some([2.0, 18.0]),
            duration: 0.0,
        }
    }

    const INPUTS: [&str; 4] = ["y_T", "phi_R", "b_C", "phi_L"];

    #[test]
    fn a_seed_draws_the_same_train_and_another_seed_another() {
        let a = Train::draw(&spec(7), &INPUTS, 20.0).unwrap();
        assert_eq!(a, Train::draw(&spec(7), &INPUTS, 20.0).unwrap());
        assert_ne!(a, Train::draw(&spec(8), &INPUTS, 20.0).unwrap());
        // Within the window, in order; about rate × 16 s of them over many seeds.
        let counts: Vec<usize> = (0..400).map(|s| Train::draw(&spec(s), &INPUTS, 20.0).unwrap().faults.len()).collect();
        let mean = counts.iter().sum::<usize>() as f64 / counts.len() as f64;
        assert!((mean - 8.0).abs() < 0.6, "{mean}");
        for s in 0..50 {
            let t = Train::draw(&spec(s), &INPUTS, 20.0).unwrap();
            assert!(t.faults.windows(2).all(|w| w[0].start <= w[1].start));
            assert!(t.faults.iter().all(|f| (2.0..=18.0).contains(&f.start) && f.end.is_infinite()));
        }
    }

    #[test]
    fn each_kind_changes_its_reading_alone() {
        for (kind, want) in [("freeze", [5.0, 5.0]), ("jump", [6.0, 7.0]), ("dropout", [0.0, 0.0])] {
            let s = RandomFaults {
                kinds: vec![kind.into()],
                signals: vec!["b_C".into()],
                rate: 1e3,
                window: Some([0.0, 1e-3]),
                ..spec(1)
            };
            let mut train = Train::draw(&s, &INPUTS, 1.0).unwrap();
            assert!(!train.faults.is_empty());
            let start = train.faults[0].start;
            let mut got = Vec::new();
            for (k, reading) in [5.0, 6.0].into_iter().enumerate() {
                let mut frame = [1.0, 2.0, reading, 4.0];
                train.apply(start + k as f64, &mut frame);
                assert_eq!((frame[0], frame[1], frame[3]), (1.0, 2.0, 4.0));
                got.push(frame[2]);
            }
            // Several faults may stack on b_C (rate 1000/s over 1 ms): a jump adds each.
            if kind == "jump" {
                let n = train.faults.len() as f64;
                assert_eq!(got, vec![5.0 + n, 6.0 + n], "{kind}");
            } else {
                assert_eq!(got, want.to_vec(), "{kind}");
            }
        }
        let bad = RandomFaults { kinds: vec!["melt".into()], ..spec(1) };
        assert!(Train::draw(&bad, &INPUTS, 1.0).unwrap_err().contains("melt"));
        let unknown = RandomFaults { signals: vec!["z".into()], ..spec(1) };
        assert!(Train::draw(&unknown, &INPUTS, 1.0).unwrap_err().contains("\"z\""));
    }
}
