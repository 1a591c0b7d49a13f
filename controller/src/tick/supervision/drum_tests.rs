//! The drum encoder's checks while hoisting: a freeze and a jump of l_R0 while the rope
//! runs are caught, safe-stop the hoist too, and the rope's reference comes to rest.

use super::*;
use crate::config::{Config, Measurement};
use crate::interfaces::variables::*;
use crate::model::OperatingPoint;
use crate::tick::hoist::HoistInput;
use crate::tick::law::Controller;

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
