//! The drum encoder while hoisting (`hoist`): the rope length l_R0 and its speed l̇_R, the
//! readings the hoist's feedback and the gain schedule run on. Checked like the other
//! positions ([`crate::tick::supervision::checks`]), with the trolley's thresholds (the
//! drum encoder counts like the trolley's, `encoder_resolution_position`):
//! - l_R0: a change between two readings beyond v_max min(t − t_last change, hold) + 2
//!   counts is a jump; a reading unchanged while the rope speed (the l̇_R reading, or the
//!   hoist's planned speed where that is faulty) has carried the rope `fault_freeze_position`
//!   + 2 counts is frozen; a value that is not a number is missing;
//! - l̇_R: beyond v_max, or not a number.
//!
//! A faulty reading is replaced by its prediction (l_R0: the last trusted length carried on
//! by the trusted speed; l̇_R: the hoist's planned speed) and raises the safe stop, which
//! also stops the hoist: its target becomes l_R,stop = l_R,ref + l̇_R,ref T / 2 (+ an
//! acceleration term) within the rope's range ([`stop_target`]), reached in T of at least
//! `safe_stop_time` ([`plan_stop`]).

use crate::config::{Config, Hoist, Log};
use crate::tick::hoist::{HoistInput, HoistState};
use crate::tick::supervision::{Fault, SupervisionState};

/// The drum encoder's readings.
pub const NAMES: [&str; 2] = ["l_R0", "dl_R"];
const UNITS: [&str; 2] = ["m", "m/s"];

/// What the drum's checks keep between ticks (part of the FMU state).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DrumState {
    pub started: bool,
    pub faults: [Fault; 2],
    /// The readings of the last tick.
    pub previous: [f64; 2],
    /// When the length reading last changed (s), and how far the speed carried the rope since.
    pub changed_at: f64,
    pub travelled: f64,
    /// The last trusted readings, and while one is faulty its prediction.
    pub trusted: [f64; 2],
    /// The hoist's target of the safe stop (m).
    pub stop_target: f64,
}

/// The numbers of a saved [`DrumState`].
pub(crate) const SAVED_NUMBERS: usize = 1 + 2 + 2 + 2 + 2 + 1;

impl DrumState {
    pub fn to_numbers(&self) -> [f64; SAVED_NUMBERS] {
        let flag = if self.started { 1.0 } else { 0.0 };
        let [f0, f1] = self.faults.map(|f| f.code() as f64);
        let ([p0, p1], [t0, t1]) = (self.previous, self.trusted);
        [flag, f0, f1, p0, p1, self.changed_at, self.travelled, t0, t1, self.stop_target]
    }

    pub fn from_numbers(x: &[f64]) -> Result<DrumState, String> {
        let code = |v: f64| {
            Fault::ALL
                .into_iter()
                .find(|f| f.code() as f64 == v)
                .ok_or_else(|| format!("drum fault code {v} is none of 0 to 6"))
        };
        let started = match x[0] {
            0.0 => false,
            1.0 => true,
            v => return Err(format!("drum supervision flag {v} is not 0 or 1")),
        };
        Ok(DrumState {
            started,
            faults: [code(x[1])?, code(x[2])?],
            previous: [x[3], x[4]],
            changed_at: x[5],
            travelled: x[6],
            trusted: [x[7], x[8]],
            stop_target: x[9],
        })
    }
}

/// Checks this tick's drum readings (length `l`, speed `v`) and returns what the hoist runs
/// on: the readings themselves while neither is faulty, else their predictions.
/// `planned_speed`: the hoist reference's speed at the last tick. A new fault is warned about
/// once and raises the safe stop.
pub fn supervise(
    cfg: &Config,
    s: &mut SupervisionState,
    l: f64,
    v: f64,
    planned_speed: f64,
    t: f64,
    log: Option<&dyn Log>,
) -> (f64, f64) {
    let sup = &cfg.supervision;
    if !sup.enabled || cfg.hoist.is_none() {
        return (l, v);
    }
    let d = &mut s.drum;
    if !d.started {
        *d = DrumState { started: true, previous: [l, v], changed_at: t, trusted: [l, v], ..Default::default() };
    }
    let was = d.faults;
    let dt = cfg.period;
    let counts = 2.0 * cfg.encoder_resolution[0];
    let evidence = if d.faults[1] == Fault::None && v.is_finite() { v } else { planned_speed };
    let dl = l - d.previous[0];
    if dl != 0.0 {
        d.changed_at = t;
        d.travelled = 0.0;
    } else {
        d.travelled += evidence * dt;
    }
    let since = (t - d.changed_at).min(crate::tick::supervision::checks::LONGEST_HOLD.max(4.0 * dt));
    let jump = sup.speed[0] * since.max(dt) + counts;
    let freeze = sup.freeze[0] + counts;
    let mut threshold = [0.0; 2];
    let mut raise = |d: &mut DrumState, i: usize, fault: Fault, bound: f64| {
        if d.faults[i] == Fault::None {
            d.faults[i] = fault;
            threshold[i] = bound;
        }
    };
    if !l.is_finite() {
        raise(d, 0, Fault::Missing, 0.0);
    } else if dl.abs() > jump {
        raise(d, 0, Fault::Jump, jump);
    } else if d.travelled.abs() > freeze {
        raise(d, 0, Fault::Frozen, freeze);
    }
    if !v.is_finite() {
        raise(d, 1, Fault::Missing, 0.0);
    } else if v.abs() > sup.speed[0] {
        raise(d, 1, Fault::Range, sup.speed[0]);
    }
    d.previous = [l, v];
    let speed = if d.faults[1] == Fault::None { v } else { planned_speed };
    d.trusted = match (was[0], d.faults[0]) {
        (_, Fault::None) => [l, speed],
        // Frozen: the rope has moved by what the speed carried it since the last change.
        (Fault::None, Fault::Frozen) => [d.trusted[0] + d.travelled, speed],
        _ => [d.trusted[0] + speed * dt, speed],
    };
    let (faults, trusted) = (d.faults, d.trusted);
    for i in (0..2).filter(|&i| was[i] == Fault::None && faults[i] != Fault::None) {
        s.safe_stop = true;
        if let Some(log) = log {
            crate::tick::envelope::run::warn(
                log,
                format_args!(
                    "supervision: at t = {t} s the drum reading {} = {} {} is {} (threshold {} {}); it is replaced by its prediction {} {}; safe stop, the hoist stops too",
                    NAMES[i],
                    [l, v][i],
                    UNITS[i],
                    faults[i].what(),
                    threshold[i],
                    UNITS[i],
                    trusted[i],
                    UNITS[i],
                ),
            );
        }
    }
    (trusted[0], trusted[1])
}

/// The hoist's rest of a safe stop in T from its reference [l, l̇, l̈] at the fault:
/// l + l̇ T / 2 (the length a smooth stop from that speed takes), plus l̈ T² / 12 while the
/// reference still speeds up (without it the degree-9 stop from a rising speed overshoots
/// its rest: 42 mm from 0.09 m/s and 0.19 m/s² in 3 s, against 0.1 mm with it), within the
/// rope's range.
pub fn stop_target(h: &Hoist, reference: [f64; 3], time: f64) -> f64 {
    let [l, v, a] = reference;
    let speeding_up = if a * v > 0.0 { a * time * time / 12.0 } else { 0.0 };
    (l + 0.5 * v * time + speeding_up).clamp(h.rope[0], h.rope[1])
}

/// The hoist's inputs and the measured rope length of this tick as the law runs on them:
/// the drum readings checked ([`supervise`]), `m.op.l_R0` replaced by the trusted length.
pub fn trusted_input(
    cfg: &Config,
    s: &mut SupervisionState,
    m: &mut crate::config::Measurement,
    input: &HoistInput,
    hoist: &HoistState,
    t: f64,
    log: Option<&dyn Log>,
) -> HoistInput {
    if cfg.hoist.is_none() || !cfg.supervision.enabled {
        return *input;
    }
    let planned_speed = hoist.reference.evaluate(t)[1];
    let (l, v) = supervise(cfg, s, m.op.l_R0, input.rope_speed, planned_speed, t, log);
    m.op.l_R0 = l;
    HoistInput { rope_speed: v, ..*input }
}

/// At the tick a safe stop starts: plans the hoist's reference to its rest ([`stop_target`])
/// in T = max(T_stop, 2 |l̇| / a_max) (`safe_stop_time`; an average deceleration of at most
/// half the hoist's limit), not in the hoist's shortest transition (`transition_time_hoist`,
/// 8 s by default: a stop that long from mid-lowering runs on for metres). The hoist then
/// takes the rest as its target.
pub fn plan_stop(cfg: &Config, s: &mut SupervisionState, hoist: &mut HoistState, t: f64) {
    if let Some(h) = &cfg.hoist {
        let w = hoist.reference.evaluate(t);
        let time = cfg.supervision.stop_time.max(2.0 * w[1].abs() / h.acceleration_limit);
        let goal = stop_target(h, [w[0], w[1], w[2]], time);
        if hoist.reference.retarget(t, goal, time) {
            hoist.requested = goal;
        }
        s.drum.stop_target = hoist.requested;
    }
}

/// The hoist's target: the operator's, or in a safe stop the stop's.
pub fn target(cfg: &Config, s: &SupervisionState, input: &HoistInput) -> f64 {
    match s.safe_stop && cfg.hoist.is_some() && cfg.supervision.enabled {
        true => s.drum.stop_target,
        false => input.target,
    }
}

#[cfg(test)]
mod tests {
    //! The drum encoder's checks while hoisting: a freeze and a jump of l_R0 while the rope
    //! runs are caught, safe-stop the hoist too, and the rope's reference comes to rest.

    use crate::config::{Config, Measurement};
    use crate::interfaces::variables::*;
    use crate::model::OperatingPoint;
    use crate::tick::hoist::HoistInput;
    use crate::tick::law::Controller;
    use crate::tick::supervision::{drum, Fault, SupervisionState, SAVED_NUMBERS};

    /// Lowering 4.85 -> 7 m, the readings following the references exactly (the drum's length
    /// and speed too), with `fault` changing the drum reading (length, speed) of tick k.
    /// Returns the supervision and the hoist's reference length after each tick.
    fn lowering(supervised: bool, fault: impl Fn(usize, &mut (f64, f64))) -> Vec<(SupervisionState, f64)> {
        let mut v = fmu::Values::from_start(VARIABLES);
        v.set_boolean(HOIST, true);
        v.set_boolean(SUPERVISION, supervised);
        let mut c = Controller::designed(Config::from_values(&v).unwrap(), None).unwrap();
        let op = OperatingPoint { l_R0: 4.85, m_L: 930.0 };
        let mut m = Measurement { q: [0.0; 4], qd: [0.0; 4], op, targets: [0.0, 0.0] };
        c.set_hoist_input(HoistInput { rope_speed: 0.0, target: 4.85 });
        c.start(&m, 0.0);
        let mut last_length = 4.85;
        (0..9000)
            .map(|k| {
                let t = k as f64 * 1e-3;
                let r = c.last().reference;
                (m.q, m.qd) = (r.q, r.qd);
                let length = c.last().hoist.rope_reference;
                let mut drum = (length, (length - last_length) / 1e-3);
                last_length = length;
                fault(k, &mut drum);
                m.op.l_R0 = drum.0;
                c.set_hoist_input(HoistInput { rope_speed: drum.1, target: if k >= 1000 { 7.0 } else { 4.85 } });
                c.tick(&m, t, None);
                (c.state().supervision, c.last().hoist.rope_reference)
            })
            .collect()
    }

    fn first(states: &[(SupervisionState, f64)], i: usize) -> Option<(usize, Fault)> {
        states.iter().position(|s| s.0.drum.faults[i] != Fault::None).map(|k| (k, states[k].0.drum.faults[i]))
    }

    #[test]
    fn a_clean_lowering_raises_nothing() {
        let states = lowering(true, |_, _| {});
        assert_eq!((first(&states, 0), first(&states, 1)), (None, None));
        assert!(!states.iter().any(|s| s.0.safe_stop || s.0.any()));
        // It lowers: the freeze check has the rope moving.
        assert!((states.last().unwrap().1 - 7.0).abs() < 1e-6, "{}", states.last().unwrap().1);
    }

    #[test]
    fn a_frozen_or_jumping_drum_encoder_stops_the_hoist_short_of_its_target() {
        let clean = lowering(true, |_, _| {});
        // The reading of tick 2500 stays (the one the last tick's reference gave).
        let held = clean[2499].1;
        let freeze = |k: usize, d: &mut (f64, f64)| {
            if k >= 2500 {
                d.0 = held;
            }
        };
        let jump = |k: usize, d: &mut (f64, f64)| {
            if k >= 2500 {
                d.0 += 1.0;
            }
        };
        for (what, states, kind, within) in
            [("freeze", lowering(true, freeze), Fault::Frozen, 60), ("jump", lowering(true, jump), Fault::Jump, 0)]
        {
            let (k, fault) = first(&states, 0).unwrap_or_else(|| panic!("{what}: not detected"));
            assert_eq!(fault, kind, "{what}");
            assert!((2500..=2500 + within).contains(&k), "{what}: tick {k}");
            assert_eq!(first(&states, 1), None, "{what}");
            let last = states.last().unwrap();
            assert!(last.0.safe_stop, "{what}");
            // The hoist stops: its reference rests (no change over the last second) short of
            // the 7 m target, near where it was at the fault plus half the stop's speed share.
            let rest = last.1;
            assert!(states[8000..].iter().all(|s| s.1 == rest), "{what}: the rope reference still moves");
            let at_fault = clean[k].1;
            assert!(rest > at_fault && rest < 7.0 - 0.1, "{what}: rest {rest} m, at the fault {at_fault} m");
            // Straight to rest: no overshoot beyond it (a millimetre).
            let peak = states[k..].iter().map(|s| s.1).fold(f64::MIN, f64::max);
            assert!(peak <= rest + 1e-3, "{what}: the stop overshoots to {peak} m, rest {rest} m");
        }
    }

    #[test]
    fn without_supervision_a_frozen_drum_is_not_seen() {
        let held = lowering(false, |_, _| {})[2499].1;
        let states = lowering(false, |k, d| {
            if k >= 2500 {
                d.0 = held;
            }
        });
        assert_eq!(first(&states, 0), None);
        assert!(!states.last().unwrap().0.safe_stop);
    }

    #[test]
    fn the_drum_state_survives_the_saved_numbers_and_bad_codes_are_refused() {
        let states = lowering(true, |k, d| {
            if k >= 2500 {
                d.0 += 1.0;
            }
        });
        let s = states[3000].0;
        let numbers = s.to_numbers();
        assert_eq!(SupervisionState::from_numbers(&numbers).unwrap(), s);
        let mut bad = numbers;
        bad[SAVED_NUMBERS - drum::SAVED_NUMBERS + 1] = 9.0;
        assert!(SupervisionState::from_numbers(&bad).unwrap_err().contains("drum fault code 9"));
    }
}
