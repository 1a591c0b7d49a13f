//! Sensor fault injection: one measurement output goes wrong from a given time on, as a
//! real sensor does (for testing a controller's supervision). Co-Simulation outputs only;
//! the true state and the exact outputs (y_L, phi_L_exact, state.*) stay true.
//!
//! Kinds (`sensor_fault_kind`), for the output `sensor_fault_signal` (1…8: the
//! measurements y_T, phi_R, b_C, phi_L, v_T, omega_R, v_C, omega_L; 9: m_L_meas; 10, 11:
//! the drum encoder's l_R0_meas and dl_R), from
//! `sensor_fault_time` on for `sensor_fault_duration` (0: to the end):
//! - freeze: the reading at the first communication point at or after the fault time stays;
//! - spike: the reading plus `sensor_fault_magnitude` (one communication step long when the
//!   duration is 0);
//! - drift: plus `sensor_fault_magnitude` per second since the fault time;
//! - dropout: 0;
//! - step: plus `sensor_fault_magnitude`.
//!
//! Deterministic: what a fault does follows from the parameters and the time alone; the
//! frozen reading and the time are part of the FMU state.

use fmu::{EnumerationItem, EnumerationType, StateError, StateReader, StateWriter, Values};

use crate::variables::*;

/// The declared type of `sensor_fault_kind`; the values are those of [`Kind`].
pub const SENSOR_FAULT_KIND_TYPE: EnumerationType = EnumerationType {
    name: "SensorFaultKind",
    description: "How the faulty sensor output deviates from its reading",
    items: &[
        EnumerationItem { name: "none", value: 0, description: "No fault" },
        EnumerationItem { name: "freeze", value: 1, description: "The reading at the fault time stays" },
        EnumerationItem {
            name: "spike",
            value: 2,
            description: "The reading plus sensor_fault_magnitude for sensor_fault_duration (one step if 0)",
        },
        EnumerationItem { name: "drift", value: 3, description: "The reading plus sensor_fault_magnitude per second" },
        EnumerationItem { name: "dropout", value: 4, description: "0 instead of the reading" },
        EnumerationItem { name: "step", value: 5, description: "The reading plus sensor_fault_magnitude" },
    ],
};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    None = 0,
    Freeze = 1,
    Spike = 2,
    Drift = 3,
    Dropout = 4,
    Step = 5,
}

impl Kind {
    pub fn from_integer(i: i32) -> Kind {
        match i {
            1 => Kind::Freeze,
            2 => Kind::Spike,
            3 => Kind::Drift,
            4 => Kind::Dropout,
            5 => Kind::Step,
            _ => Kind::None,
        }
    }
}

/// The measurement outputs a fault may hit: the eight measurements, the load mass, the
/// rope length and the rope speed.
pub const SIGNALS: usize = 11;
/// The indices of l_R0_meas and dl_R among the [`SIGNALS`].
pub const ROPE_LENGTH: usize = 9;
pub const ROPE_SPEED: usize = 10;

/// One injected fault and what it keeps (the frozen reading).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorFault {
    /// 0: none; 1…11 the output ([`SIGNALS`], counted from 1).
    signal: usize,
    kind: Kind,
    time: f64,
    magnitude: f64,
    duration: f64,
    /// The time of the outputs (the last communication point).
    pub now: f64,
    /// The first communication step after the fault time (for a one-step spike).
    first_step: Option<f64>,
    /// The reading a freeze holds, once caught.
    frozen: Option<f64>,
}

impl SensorFault {
    pub fn from_values(v: &Values) -> SensorFault {
        SensorFault {
            signal: usize::try_from(v.integer(SENSOR_FAULT_SIGNAL)).unwrap_or(0).min(SIGNALS),
            kind: Kind::from_integer(v.enumeration(SENSOR_FAULT_KIND)),
            time: v.real(SENSOR_FAULT_TIME),
            magnitude: v.real(SENSOR_FAULT_MAGNITUDE),
            duration: v.real(SENSOR_FAULT_DURATION),
            now: 0.0,
            first_step: None,
            frozen: None,
        }
    }

    /// A fault is configured (it may not have started yet).
    pub fn active(&self) -> bool {
        self.signal > 0 && self.kind != Kind::None
    }

    /// After a step to `now` with these true readings: catches the frozen reading and the
    /// end of a one-step spike.
    pub fn advance(&mut self, now: f64, readings: &[f64; SIGNALS]) {
        self.now = now;
        if !self.active() || now < self.time {
            return;
        }
        if self.first_step.is_none() {
            self.first_step = Some(now);
        }
        if self.kind == Kind::Freeze && self.frozen.is_none() {
            self.frozen = Some(readings[self.signal - 1]);
        }
    }

    /// The readings as the faulty sensor reports them at the current time.
    pub fn apply(&self, readings: &mut [f64; SIGNALS]) {
        if !self.active() || self.now < self.time {
            return;
        }
        let lasting = if self.duration > 0.0 {
            self.now < self.time + self.duration
        } else {
            self.kind != Kind::Spike || self.first_step == Some(self.now)
        };
        if !lasting {
            return;
        }
        let x = &mut readings[self.signal - 1];
        match self.kind {
            Kind::None => {}
            Kind::Freeze => *x = self.frozen.unwrap_or(*x),
            Kind::Spike | Kind::Step => *x += self.magnitude,
            Kind::Drift => *x += self.magnitude * (self.now - self.time),
            Kind::Dropout => *x = 0.0,
        }
    }

    pub fn save(&self, w: &mut StateWriter) {
        w.f64s(&[self.now, self.first_step.unwrap_or(f64::NAN), self.frozen.unwrap_or(f64::NAN)]);
    }

    pub fn load(&mut self, r: &mut StateReader) -> Result<(), StateError> {
        let mut x = [0.0; 3];
        r.f64s(&mut x)?;
        if !x[0].is_finite() || x[1].is_infinite() || x[2].is_infinite() {
            return Err(StateError::Invalid(format!(
                "plant state: sensor fault times and reading {x:?} are not finite"
            )));
        }
        let known = |v: f64| (!v.is_nan()).then_some(v);
        (self.now, self.first_step, self.frozen) = (x[0], known(x[1]), known(x[2]));
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fault(kind: Kind, signal: usize, magnitude: f64, duration: f64) -> SensorFault {
        let mut v = Values::from_start(VARIABLES);
        v.set_integer(SENSOR_FAULT_SIGNAL, signal as i32);
        v.set_enumeration(SENSOR_FAULT_KIND, kind as i32);
        v.set_real(SENSOR_FAULT_TIME, 1.0);
        v.set_real(SENSOR_FAULT_MAGNITUDE, magnitude);
        v.set_real(SENSOR_FAULT_DURATION, duration);
        SensorFault::from_values(&v)
    }

    /// The readings of a run with each kind of fault on one output, from t = 1 s on.
    fn run(mut f: SensorFault) -> Vec<[f64; SIGNALS]> {
        (0..40)
            .map(|k| {
                let t = k as f64 * 0.1;
                let mut x: [f64; SIGNALS] = std::array::from_fn(|i| t + i as f64);
                f.advance(t, &x);
                f.apply(&mut x);
                x
            })
            .collect()
    }

    #[test]
    fn each_kind_changes_its_output_alone_from_the_fault_time() {
        let clean = run(fault(Kind::None, 1, 0.0, 0.0));
        let cases = [
            (
                Kind::Freeze,
                1,
                0.0,
                0.0,
                Box::new(|_t: f64, x: f64| if x >= 1.0 { 1.0 } else { x }) as Box<dyn Fn(f64, f64) -> f64>,
            ),
            (Kind::Spike, 2, 0.5, 0.0, Box::new(|t: f64, x: f64| if (t - 1.0).abs() < 1e-9 { x + 0.5 } else { x })),
            (Kind::Drift, 3, 2.0, 0.0, Box::new(|t: f64, x: f64| if t >= 1.0 { x + 2.0 * (t - 1.0) } else { x })),
            (Kind::Dropout, 9, 0.0, 1.0, Box::new(|t: f64, x: f64| if (1.0..2.0).contains(&t) { 0.0 } else { x })),
            (Kind::Step, 5, -3.0, 0.0, Box::new(|t: f64, x: f64| if t >= 1.0 { x - 3.0 } else { x })),
            // The drum encoder: the rope length and its speed.
            (Kind::Step, 10, 1.0, 0.0, Box::new(|t: f64, x: f64| if t >= 1.0 { x + 1.0 } else { x })),
            (Kind::Freeze, 11, 0.0, 0.0, Box::new(|_t: f64, x: f64| if x >= 11.0 { 11.0 } else { x })),
        ];
        for (kind, signal, magnitude, duration, expect) in cases {
            let faulty = run(fault(kind, signal, magnitude, duration));
            for (k, (a, b)) in faulty.iter().zip(&clean).enumerate() {
                let t = k as f64 * 0.1;
                for i in 0..SIGNALS {
                    let want = if i == signal - 1 { expect(t, b[i]) } else { b[i] };
                    assert!((a[i] - want).abs() < 1e-12, "{kind:?} at t = {t}: output {i} is {} not {want}", a[i]);
                }
            }
        }
    }

    #[test]
    fn the_frozen_reading_survives_a_saved_state() {
        let mut f = fault(Kind::Freeze, 4, 0.0, 0.0);
        f.advance(1.0, &[7.0; SIGNALS]);
        let mut w = StateWriter::default();
        f.save(&mut w);
        let bytes = w.into_bytes();
        let mut g = fault(Kind::Freeze, 4, 0.0, 0.0);
        g.load(&mut StateReader::new(&bytes)).unwrap();
        assert_eq!(f, g);
        let mut x = [9.0; SIGNALS];
        g.advance(2.0, &x);
        g.apply(&mut x);
        assert_eq!(x[3], 7.0);
    }
}
