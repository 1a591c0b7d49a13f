//! The checks raise each fault and stay quiet on clean readings; the reset clears them.

use super::*;
use crate::config::{Config, Measurement};
use crate::interfaces::variables::VARIABLES;
use crate::model::OperatingPoint;
use crate::tick::law::Controller;

fn controller(change: impl FnOnce(&mut fmu::Values)) -> Controller {
    let mut v = fmu::Values::from_start(VARIABLES);
    change(&mut v);
    let cfg = Config::from_values(&v).unwrap();
    let mut c = Controller::designed(cfg, None).unwrap();
    c.start(&at_rest(), 0.0);
    c
}

fn at_rest() -> Measurement {
    Measurement { q: [0.0; 4], qd: [0.0; 4], op: OperatingPoint { l_R0: 4.85, m_L: 930.0 }, targets: [0.0, 0.0] }
}

/// A 1 m move whose readings follow the controller's reference exactly (positions and
/// velocities consistent), with `fault` changing the reading of tick k; returns the
/// supervision after each tick.
fn run(c: &mut Controller, ticks: usize, fault: impl Fn(usize, &mut Measurement)) -> Vec<SupervisionState> {
    run_from(c, 0, ticks, fault)
}

fn run_from(
    c: &mut Controller,
    from: usize,
    ticks: usize,
    fault: impl Fn(usize, &mut Measurement),
) -> Vec<SupervisionState> {
    let mut m = Measurement { targets: [1.0, 0.0], ..at_rest() };
    (from..from + ticks)
        .map(|k| {
            let t = k as f64 * 1e-3;
            let r = c.last().reference;
            m.q = r.q;
            m.qd = r.qd;
            fault(k, &mut m);
            c.tick(&m, t, None);
            c.state().supervision
        })
        .collect()
}

/// The first tick each signal was faulty at, and its fault.
fn first_faults(states: &[SupervisionState]) -> Vec<(usize, usize, Fault)> {
    let mut out = Vec::new();
    for i in 0..SIGNALS {
        if let Some(k) = states.iter().position(|s| s.faults[i] != Fault::None) {
            out.push((i, k, states[k].faults[i]));
        }
    }
    out.sort_by_key(|f| f.1);
    out
}

const MOVE: usize = 4000;

#[test]
fn a_clean_move_raises_nothing_and_leaves_the_readings_as_they_are() {
    let mut c = controller(|_| {});
    let states = run(&mut c, MOVE, |_, _| {});
    assert_eq!(first_faults(&states), vec![]);
    assert!(!states.last().unwrap().safe_stop);
    // Within the move: the trolley moves by more than the freeze threshold at each check.
    assert!(c.last().reference.q[0] > 0.3, "{}", c.last().reference.q[0]);
}

#[test]
fn a_jump_is_caught_in_its_tick_and_replaced_by_the_prediction() {
    let mut c = controller(|_| {});
    let states = run(&mut c, MOVE, |k, m| {
        if k >= 2000 {
            m.q[0] += 1.0;
        }
    });
    assert_eq!(first_faults(&states), vec![(0, 2000, Fault::Jump)]);
    let s = &states[2000];
    assert!(s.safe_stop && !s.holding);
    // The prediction: near the reading without the jump, not 1 m off.
    assert!((s.trusted[0] - (states[2000].previous[0] - 1.0)).abs() < 1e-3, "{:?}", s.trusted);
}

#[test]
fn a_frozen_position_is_caught_once_its_velocity_has_carried_it_past_the_threshold() {
    let mut c = controller(|_| {});
    let frozen = std::cell::Cell::new(None);
    let states = run(&mut c, MOVE, |k, m| {
        if k >= 2000 {
            let x = frozen.get().unwrap_or(m.q[0]);
            frozen.set(Some(x));
            m.q[0] = x;
        }
    });
    let faults = first_faults(&states);
    assert_eq!(faults.len(), 1, "{faults:?}");
    let (signal, k, fault) = faults[0];
    assert_eq!((signal, fault), (0, Fault::Frozen));
    // Caught after 1 mm + 2 counts at the trolley's speed there (well within 50 ms).
    let speed = states[1999].previous[4];
    let threshold = 1e-3 + 2.0 * c.config().encoder_resolution[0];
    let expected = (threshold / speed / 1e-3).ceil() as usize;
    assert!((k - 2000).abs_diff(expected) <= 1 && k - 2000 < 50, "tick {k}, speed {speed}, expected {expected}");
}

#[test]
fn a_velocity_off_its_position_is_inconsistent_and_differenced_counts_are_told() {
    let mut c = controller(|_| {});
    let states = run(&mut c, MOVE, |k, m| {
        if k >= 2000 {
            m.qd[0] += 0.2;
        }
    });
    let faults = first_faults(&states);
    assert_eq!((faults[0].0, faults[0].2), (4, Fault::Inconsistent), "{faults:?}");
    // The filter needs τ ln(0.2 / (0.2 − 0.1 − 3 counts/τ)) ≈ 18 ms to see it.
    assert!((5..40).contains(&(faults[0].1 - 2000)), "{faults:?}");
    // Velocities that step by a count per tick: differenced, not measured.
    let mut c = controller(|_| {});
    let states = run(&mut c, MOVE, |k, m| {
        if k >= 1000 {
            m.qd[2] += if k % 2 == 0 { 0.05 } else { -0.05 };
        }
    });
    let faults = first_faults(&states);
    let faults: Vec<_> = faults.into_iter().filter(|f| f.1 <= 1011).collect();
    assert_eq!(faults.len(), 1, "{faults:?}");
    assert_eq!(faults[0].0, 6, "{faults:?}");
    assert_eq!(faults[0].2, Fault::Differenced, "{faults:?}");
    assert!(faults[0].1 - 1000 <= 11, "{faults:?}");
}

#[test]
fn out_of_range_and_missing_readings_and_the_mass() {
    let mut c = controller(|_| {});
    let states = run(&mut c, 1000, |k, m| {
        if k >= 500 {
            m.q[3] = 1.2;
        }
    });
    assert_eq!(first_faults(&states), vec![(3, 500, Fault::Range)]);
    // The mass: out of the table's range, a jump; neither stops the move.
    for (mass, fault) in [(1.9, Fault::Range), (930.0 * 1.5, Fault::Jump)] {
        let mut c = controller(|_| {});
        let states = run(&mut c, 1000, |k, m| {
            if k >= 500 {
                m.op.m_L = mass;
            }
        });
        assert_eq!(first_faults(&states), vec![(MASS, 500, fault)]);
        assert!(!states.last().unwrap().safe_stop);
        assert_eq!(states.last().unwrap().trusted[MASS], 930.0);
        assert_eq!(c.last().op.m_L, 930.0, "the gains stay at the last trusted mass");
    }
    // A reading the caller flags as stale.
    let mut c = controller(|_| {});
    let mut valid = [true; SIGNALS];
    valid[5] = false;
    c.set_validity(valid);
    let states = run(&mut c, 10, |_, _| {});
    assert_eq!(first_faults(&states), vec![(5, 0, Fault::Missing)]);
}

#[test]
fn a_position_and_its_velocity_both_faulty_ramp_the_torques_to_holding() {
    let mut c = controller(|_| {});
    let states = run(&mut c, 3500, |k, m| {
        if k >= 2000 {
            m.q[2] += 0.5;
            m.qd[2] = 50.0;
        }
    });
    let last = states.last().unwrap();
    assert!(last.safe_stop && last.holding);
    // 1.5 s after the fault, the ramp of 1 s has ended: τ_T = 0, τ_C holds the level load.
    assert_eq!(c.last().torque[0], 0.0);
    assert!(c.last().torque[1].abs() < 1e-9, "{:?}", c.last().torque);
}

#[test]
fn the_reset_clears_the_faults_and_the_law_goes_to_its_targets_again() {
    let mut c = controller(|_| {});
    let states = run(&mut c, 2500, |k, m| {
        if k >= 2000 {
            m.q[0] += 1.0;
        }
    });
    assert!(states.last().unwrap().safe_stop);
    let stop = states.last().unwrap().stop_targets;
    assert!(stop[0] < 1.0, "{stop:?}");
    c.reset_faults();
    assert_eq!(c.state().supervision, SupervisionState::starting_with(930.0));
    let states = run_from(&mut c, 2500, 100, |_, _| {});
    assert!(!states.last().unwrap().any(), "{:?}", first_faults(&states));
    assert_eq!(c.state().references[0].target(), 1.0);
}

#[test]
fn the_saved_numbers_restore_the_supervision_and_refuse_what_it_cannot_hold() {
    let mut c = controller(|_| {});
    let states = run(&mut c, 2100, |k, m| {
        if k >= 2000 {
            m.q[0] += 1.0;
        }
    });
    let s = *states.last().unwrap();
    assert_eq!(SupervisionState::from_numbers(&s.to_numbers()), Ok(s));
    let mut bad = s.to_numbers();
    bad[1] = 7.0;
    assert!(SupervisionState::from_numbers(&bad).unwrap_err().contains("fault code 7"));
    let mut bad = s.to_numbers();
    bad[0] = 0.5;
    assert!(SupervisionState::from_numbers(&bad).unwrap_err().contains("flag 0.5"));
}

#[test]
fn switched_off_nothing_is_checked() {
    let mut c = controller(|v| v.set_boolean(crate::interfaces::variables::SUPERVISION, false));
    let states = run(&mut c, 2100, |k, m| {
        if k >= 2000 {
            m.q[0] += 1.0;
        }
    });
    assert_eq!(first_faults(&states), vec![]);
}

#[derive(Default)]
struct Collect(std::cell::RefCell<Vec<String>>);

impl crate::config::Log for Collect {
    fn design(&self, _: &str) {}
    fn warn(&self, m: &str) {
        self.0.borrow_mut().push(m.to_string());
    }
}

/// Differenced counts for velocities: the law switches to the Kalman filter on the
/// positions, starts it from the filtered differenced velocities, says so once, and reads
/// the velocity inputs no more: whatever they carry afterwards (even values out of range)
/// changes no torque and raises no further fault.
#[test]
fn differenced_velocities_switch_the_law_to_the_filter_and_it_reads_them_no_more() {
    let noise = |k: usize, m: &mut Measurement| {
        if k >= 1000 {
            m.qd[2] += if k.is_multiple_of(2) { 0.05 } else { -0.05 };
        }
    };
    let mut c = controller(|_| {});
    let log = Collect::default();
    let mut m = Measurement { targets: [1.0, 0.0], ..at_rest() };
    let mut switched_at = None;
    for k in 0..1100 {
        let r = c.last().reference;
        (m.q, m.qd) = (r.q, r.qd);
        noise(k, &mut m);
        let before = c.state().supervision.differenced;
        c.tick(&m, k as f64 * 1e-3, Some(&log));
        let s = &c.state().supervision;
        if switched_at.is_none() && switch::switched(c.config(), s) {
            switched_at = Some(k);
            // Bumpless: the filter starts from the velocities the supervision had filtered
            // (this tick's update of them included), not from zero.
            let filter = &c.state().velocity_estimator;
            assert_ne!(s.differenced, before);
            assert!(filter.state[4..8].iter().zip(&s.differenced).all(|(a, b)| (a - b).abs() < 0.05), "{filter:?}");
        }
    }
    let k0 = switched_at.expect("the differenced counts switch the law to the filter");
    assert!((1000..1012).contains(&k0), "{k0}");
    assert!(c.state().supervision.safe_stop);
    let said = |part: &str| log.0.borrow().iter().filter(|m| m.contains(part)).count();
    assert_eq!(said("switches to the Kalman filter"), 1, "{:?}", log.0.borrow());
    // From here on two runs whose velocity inputs differ wildly give the same torques.
    let faults = c.state().supervision.faults;
    let mut other = c.clone();
    for k in 1100..2500 {
        let t = k as f64 * 1e-3;
        let r = c.last().reference;
        (m.q, m.qd) = (r.q, r.qd);
        let a = c.tick(&m, t, Some(&log));
        let wild = Measurement { qd: [9.0, -7.0, 1e3, f64::NAN], ..m };
        let b = other.tick(&wild, t, None);
        assert_eq!(a.torque, b.torque, "tick {k}");
    }
    assert_eq!(c.state().supervision.faults, faults);
    assert_eq!(other.state().supervision.faults, faults);
    assert_eq!(said("switches to the Kalman filter"), 1);
    // A reset reads the velocity inputs again.
    c.reset_faults();
    assert!(!switch::switched(c.config(), &c.state().supervision));
}
