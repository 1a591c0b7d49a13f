//! The phase machine on synthetic readings: each transition, each release cause (and a
//! change just short of it), the closing and opening times, and the torque ramps.

use std::cell::RefCell;

use super::*;
use crate::config::Config;
use crate::interfaces::variables::{STANDSTILL_ENABLED, VARIABLES};
use crate::model::OperatingPoint;
use crate::tick::supervision::Fault;

const PERIOD: f64 = 1e-3;
/// The defaults of the standstill's parameters, in ticks of 1 ms.
const REST_TICKS: usize = 1000;
const CLOSE_TICKS: usize = 200;
const RAMP_TICKS: usize = 500;
const OPEN_TICKS: usize = 150;
/// A held tilt of the load (rad): the carriage carries its moment, so the law's torque at
/// rest is not zero and the ramps have something to ramp.
const TILT: f64 = 0.02;

#[derive(Default)]
struct Warnings(RefCell<Vec<String>>);

impl Log for Warnings {
    fn design(&self, _: &str) {}
    fn warn(&self, message: &str) {
        self.0.borrow_mut().push(message.to_string());
    }
}

/// A controller with the standstill on, fed readings that stay where the test puts them.
struct Rig {
    c: Controller,
    m: Measurement,
    k: usize,
    log: Warnings,
    last: TickOutput,
}

impl Rig {
    fn new(change: impl FnOnce(&mut fmu::Values)) -> Rig {
        let mut v = fmu::Values::from_start(VARIABLES);
        v.set_boolean(STANDSTILL_ENABLED, true);
        change(&mut v);
        let cfg = Config::from_values(&v).unwrap();
        let s_l = cfg.model.s_L;
        let mut c = Controller::designed(cfg, None).unwrap();
        let mut m = Measurement {
            q: [0.0, 0.0, 0.0, TILT],
            qd: [0.0; 4],
            op: OperatingPoint { l_R0: 4.85, m_L: 930.0 },
            targets: [0.0, TILT],
        };
        // The readings where the law holds the tilted load at rest (its reference there),
        // the load on its targets.
        for _ in 0..3 {
            m.targets[0] = load_position(&m, s_l);
            c.start(&m, 0.0);
            m.q = c.last().reference.q;
        }
        m.targets[0] = load_position(&m, s_l);
        c.start(&m, 0.0);
        Rig { c, m, k: 0, log: Warnings::default(), last: TickOutput::default() }
    }

    fn t(&self) -> f64 {
        self.k as f64 * PERIOD
    }

    fn tick(&mut self) -> TickOutput {
        self.last = self.c.tick(&self.m, self.t(), Some(&self.log));
        self.k += 1;
        self.last
    }

    fn phase(&self) -> Phase {
        self.c.state().standstill.phase
    }

    /// Ticks until the phase is `p`; the ticks it took (panics after `most`).
    fn until(&mut self, p: Phase, most: usize) -> usize {
        for n in 0..=most {
            if self.phase() == p {
                return n;
            }
            self.tick();
        }
        panic!("not {p:?} after {most} ticks: {:?}", self.c.state().standstill);
    }

    /// From the start to rest: the brakes closed, the torques ramped to zero.
    fn at_rest(change: impl FnOnce(&mut fmu::Values)) -> Rig {
        let mut rig = Rig::new(change);
        rig.until(Phase::Rest, REST_TICKS + CLOSE_TICKS + RAMP_TICKS + 10);
        rig
    }

    fn warnings(&self) -> Vec<String> {
        self.log.0.borrow().clone()
    }
}

fn assert_near(a: f64, b: f64, tol: f64, what: &str) {
    assert!((a - b).abs() <= tol, "{what}: {a} against {b}");
}

#[test]
fn at_rest_the_brakes_close_after_the_rest_time_and_the_torques_ramp_to_zero() {
    let mut rig = Rig::new(|_| {});
    // Moving: the feedback holds, the brakes open, for the rest time.
    let moving = rig.until(Phase::Closing, 2 * REST_TICKS);
    assert!((REST_TICKS..=REST_TICKS + 2).contains(&moving), "closed after {moving} ticks");
    assert!(rig.last.brakes == [true; 2] && rig.last.standstill && !rig.last.brake_slip, "{:?}", rig.last);
    // Closing: the law's torque stays applied for the brakes' closing time.
    let held = rig.last.torque;
    assert!(held[1].abs() > 0.05, "the tilt's moment at the carriage: {held:?}");
    let closing = rig.until(Phase::RampDown, 2 * CLOSE_TICKS);
    assert!((CLOSE_TICKS..=CLOSE_TICKS + 1).contains(&closing), "closing took {closing} ticks");
    // Ramp down: σ τ_law with σ falling by T_s / ramp_time per tick from the last law torque.
    let from = rig.c.state().standstill.law_torque;
    assert_near(from[1], held[1], 0.05, "the law's torque at the end of closing");
    let mut ticks = 1;
    let mut previous = rig.last.torque;
    while rig.phase() == Phase::RampDown {
        let out = rig.tick();
        let share = (1.0 - ticks as f64 / RAMP_TICKS as f64).max(0.0);
        for i in 0..2 {
            assert_near(out.torque[i], share * from[i], 1e-9 * from[i].abs().max(1.0), "ramp down");
            assert!(out.torque[i].abs() <= previous[i].abs() + 1e-15, "monotone");
        }
        assert!(out.brakes == [true; 2] && out.saturated == [false; 2]);
        previous = out.torque;
        ticks += 1;
    }
    assert!((RAMP_TICKS - 1..=RAMP_TICKS + 1).contains(&ticks), "ramp down took {ticks} ticks");
    // Rest: exactly zero torque, brakes closed, for as long as nothing changes.
    for _ in 0..3000 {
        let out = rig.tick();
        assert_eq!((out.torque, out.brakes, out.standstill), ([0.0; 2], [true; 2], true));
    }
    assert_eq!(rig.phase(), Phase::Rest);
    assert!(rig.warnings().is_empty(), "{:?}", rig.warnings());
}

#[test]
fn the_brakes_do_not_close_while_a_reading_moves_beyond_its_band() {
    let mut rig = Rig::new(|_| {});
    let y_t = rig.m.q[0];
    // The trolley hunts by 1.2 mm every 0.4 s: a band wider than the tolerance (1 mm).
    for _ in 0..4 * REST_TICKS {
        rig.m.q[0] = if (rig.k / 400).is_multiple_of(2) { y_t } else { y_t + 1.2e-3 };
        rig.tick();
        assert_eq!(rig.phase(), Phase::Moving);
    }
}

/// A new target or operating point at rest: the torque ramps up to the one that holds the
/// load there, then the brakes open with the law's torque blended in from it, and only then
/// does the move start.
#[test]
fn a_new_target_or_operating_point_ramps_the_holding_torque_up_then_opens_bumplessly() {
    type Change = fn(&mut Measurement);
    let causes: [(&str, Change); 2] =
        [("new target", |m| m.targets[0] += 0.5), ("operating point", |m| m.op.m_L = 1000.0)];
    for (what, release) in causes {
        let mut rig = Rig::at_rest(|_| {});
        release(&mut rig.m);
        rig.tick();
        assert_eq!(rig.phase(), Phase::RampUp, "{what}");
        let hold = rig.c.state().standstill.law_torque;
        assert!(hold.iter().any(|t| t.abs() > 0.05), "{what}: the holding torque {hold:?}");
        // Ramp up: σ τ_hold, σ rising by T_s / ramp_time per tick, the brakes still closed.
        let mut ticks = 1;
        while rig.phase() == Phase::RampUp {
            let share = (ticks as f64 / RAMP_TICKS as f64).min(1.0);
            for (torque, hold) in rig.last.torque.iter().zip(hold) {
                assert_near(*torque, share * hold, 1e-9 * hold.abs().max(1.0), what);
            }
            assert_eq!(rig.last.brakes, [true; 2], "{what}");
            rig.tick();
            ticks += 1;
        }
        assert!((RAMP_TICKS - 1..=RAMP_TICKS + 1).contains(&ticks), "{what}: ramp up took {ticks} ticks");
        assert_eq!(rig.phase(), Phase::Opening, "{what}");
        assert_eq!(rig.last.torque, hold, "{what}: τ_hold as the brakes start to open");
        // Opening: the brakes open for their opening time, the law's torque blended in from
        // τ_hold by σ = 1 − e; the law holds the targets the load rests at.
        let mut opening = 0;
        let mut previous = rig.last.torque;
        while rig.phase() == Phase::Opening {
            assert!(rig.c.state().references.iter().all(|r| !r.moving(rig.t())), "{what}: moved before open");
            assert_eq!(rig.c.state().envelope.requested, rig.c.state().standstill.targets, "{what}");
            rig.tick();
            let st = rig.c.state().standstill;
            assert_eq!(rig.last.brakes, [false; 2], "{what}");
            assert_eq!(rig.last.standstill, rig.phase() == Phase::Opening, "{what}");
            if rig.phase() == Phase::Opening {
                assert_near(st.share, 1.0 - st.engagement, 1e-12, what);
                for (i, from) in hold.iter().enumerate() {
                    let blend = st.share * st.law_torque[i] + (1.0 - st.share) * from;
                    assert_near(rig.last.torque[i], blend, 1e-12, what);
                }
            }
            // No step: τ_law and τ_hold differ by little here, the blend moves by 1/150 of it.
            for (now, before) in rig.last.torque.iter().zip(previous) {
                assert!((now - before).abs() < 0.01, "{what}: a torque step {before} to {now}");
            }
            previous = rig.last.torque;
            opening += 1;
            assert!(opening <= OPEN_TICKS + 1, "{what}: still opening");
        }
        assert!(opening >= OPEN_TICKS - 1, "{what}: opened after {opening} ticks");
        assert_eq!(rig.phase(), Phase::Moving, "{what}");
        if what == "new target" {
            rig.tick();
            assert!(rig.c.state().references[0].moving(rig.t()), "the move starts once open");
        }
        assert!(rig.warnings().is_empty(), "{what}: {:?}", rig.warnings());
    }
}

/// A push (the rope angle beyond standstill_release_sway) or a tilt (the load angle off its
/// target by more than the angle tolerance) at rest: the brakes open at once and the law,
/// restarted at the measured pose, comes in as they let go, from the rest's zero torque. A
/// change just short of either keeps the brakes closed.
#[test]
fn a_push_or_a_tilt_at_rest_opens_at_once_the_law_coming_in_as_the_brakes_let_go() {
    type Change = fn(&mut Measurement);
    let causes: [(&str, Change, Change); 2] =
        [("sway push", |m| m.q[1] = 1.2e-3, |m| m.q[1] = 0.9e-3), ("tilt", |m| m.q[3] += 1.0e-3, |m| m.q[3] += 0.8e-3)];
    for (what, release, short) in causes {
        let mut rig = Rig::at_rest(|_| {});
        short(&mut rig.m);
        for _ in 0..500 {
            rig.tick();
        }
        assert_eq!((rig.phase(), rig.last.torque), (Phase::Rest, [0.0; 2]), "{what}: a smaller change releases");
        release(&mut rig.m);
        let mut opening = 0;
        loop {
            rig.tick();
            let st = rig.c.state().standstill;
            if rig.phase() != Phase::Opening {
                break;
            }
            opening += 1;
            assert_eq!(rig.last.brakes, [false; 2], "{what}");
            let share = (opening as f64 / OPEN_TICKS as f64).min(1.0);
            assert_near(st.share, share, 1e-9, what);
            for i in 0..2 {
                assert_near(rig.last.torque[i], share * st.law_torque[i], 1e-12, what);
            }
            assert!(opening <= OPEN_TICKS + 1, "{what}: still opening");
        }
        assert!(opening >= OPEN_TICKS - 1, "{what}: opened after {opening} ticks");
        assert_eq!(rig.phase(), Phase::Moving, "{what}");
        assert!(rig.last.torque.iter().any(|t| t.abs() > 0.05), "{what}: the law acts {:?}", rig.last.torque);
        assert!(rig.warnings().is_empty(), "{what}: {:?}", rig.warnings());
    }
}

#[test]
fn a_new_target_while_the_brakes_close_opens_them_at_once_without_a_torque_step() {
    let mut rig = Rig::new(|_| {});
    rig.until(Phase::Closing, 2 * REST_TICKS);
    for _ in 0..CLOSE_TICKS / 2 {
        rig.tick();
    }
    let engagement = rig.c.state().standstill.engagement;
    assert_near(engagement, 0.5, 0.011, "half closed");
    let before = rig.last.torque;
    rig.m.targets[0] += 0.5;
    rig.tick();
    assert_eq!(rig.phase(), Phase::Opening);
    assert_eq!(rig.last.brakes, [false; 2]);
    // Still the law's torque: no ramp, no step.
    assert_eq!(rig.c.state().standstill.share, 1.0);
    for (torque, before) in rig.last.torque.iter().zip(before) {
        assert_near(*torque, before, 0.01, "torque at the release");
    }
    // Open after the share of the opening time the half-closed brake needs; no move before.
    let opening = rig.until(Phase::Moving, OPEN_TICKS);
    let expected = engagement * OPEN_TICKS as f64;
    assert!((opening as f64 - expected).abs() <= 2.0, "opened after {opening} ticks, not {expected}");
    assert!(rig.c.state().references.iter().all(|r| !r.moving(rig.t() - PERIOD)));
    for _ in 0..200 {
        rig.tick();
    }
    assert!(rig.c.state().references[0].moving(rig.t()), "the move started");
}

#[test]
fn a_drive_that_moves_while_held_is_a_slip_reported_once_and_the_law_takes_it_at_once() {
    // 0.25 mm: within brake_slip_tolerance (0.3 mm), nothing happens.
    let mut rig = Rig::at_rest(|_| {});
    rig.m.q[2] -= 0.25e-3;
    for _ in 0..500 {
        rig.tick();
    }
    assert_eq!((rig.phase(), rig.last.brake_slip), (Phase::Rest, false));
    // 0.35 mm: the law takes the axis at once, its whole torque applied.
    rig.m.q[2] -= 0.1e-3;
    rig.tick();
    assert_eq!(rig.phase(), Phase::Opening);
    assert!(rig.last.brake_slip && rig.last.brakes == [false; 2], "{:?}", rig.last);
    assert_eq!(rig.c.state().standstill.share, 1.0);
    assert_eq!(rig.last.torque, rig.c.state().standstill.law_torque);
    assert!(rig.last.torque[1].abs() > 0.05, "{:?}", rig.last.torque);
    let warnings = rig.warnings();
    assert!(warnings.len() == 1 && warnings[0].contains("carriage -0.35 mm"), "{warnings:?}");
    // No standstill again until the next target, however long the load rests.
    rig.until(Phase::Moving, OPEN_TICKS + 1);
    for _ in 0..3 * REST_TICKS {
        rig.tick();
        assert_eq!(rig.phase(), Phase::Moving);
        assert!(rig.last.brake_slip);
    }
    let slips = rig.warnings().iter().filter(|w| w.contains("a brake slips")).count();
    assert_eq!(slips, 1, "{:?}", rig.warnings());
    rig.m.targets[0] += 0.1;
    rig.tick();
    assert!(!rig.last.brake_slip, "cleared by the next target");
}

/// On encoders the law's velocity is an estimate that knows no brake: released on a
/// swinging load, it carries the held trolley on while the trolley's reading stands still.
/// The frozen-reading check starts afresh while the brakes hold, so that is no fault.
#[test]
fn held_drives_raise_no_frozen_reading_on_encoders() {
    let mut rig = Rig::at_rest(|v| {
        v.set_enumeration(crate::interfaces::variables::VELOCITY_SOURCE, 1);
        v.set_real(crate::interfaces::variables::CERTIFICATE_FRICTION, 1.2);
    });
    // The push: the rope swings (2.5 mrad at the pendulum's frequency, in counts of 0.01°)
    // while the drives are held.
    let count = 1.745e-4;
    let omega = (9.81f64 / 4.85).sqrt();
    let mut travelled = [0.0f64; 2];
    let mut opening = false;
    for n in 0..2000 {
        rig.m.q[1] = count * (2.5e-3 * (omega * n as f64 * PERIOD).sin() / count).round();
        rig.tick();
        if opening && rig.phase() == Phase::Moving {
            break;
        }
        opening |= rig.phase() == Phase::Opening;
        if rig.phase() == Phase::Opening {
            let v = rig.c.state().velocity_estimator.state;
            travelled[0] += v[4] * PERIOD;
            travelled[1] += v[6] * PERIOD;
        }
        assert_eq!(rig.c.state().supervision.faults, [Fault::None; 9], "tick {n}: {:?}", rig.warnings());
    }
    assert!(opening && rig.phase() == Phase::Moving, "{:?}", rig.c.state().standstill);
    // Without the pause the check would have fired: the estimate moved the trolley farther
    // than the check's threshold (1 mm and two counts) while its reading stood still.
    assert!(travelled[0].abs() > 1.2e-3, "{travelled:?}");
    assert!(!rig.c.state().supervision.safe_stop);
}

/// On estimated velocities the brakes close only once the estimated swing of the rope at the
/// load is within `standstill_swing_tolerance`: l √(φ̂_R² + φ̂̇_R²/ω²).
#[test]
fn the_swing_check_reads_the_estimated_pendulum_amplitude() {
    let encoders = |v: &mut fmu::Values, tolerance: f64| {
        v.set_enumeration(crate::interfaces::variables::VELOCITY_SOURCE, 1);
        v.set_real(crate::interfaces::variables::CERTIFICATE_FRICTION, 1.2);
        v.set_real(crate::interfaces::variables::STANDSTILL_SWING_TOLERANCE, tolerance);
    };
    let mut rig = Rig::new(|v| encoders(v, 3e-4));
    let l = rig.m.op.l_R0;
    let omega = (rig.c.config().model.g / l).sqrt();
    let mut with = |angle: f64, rate: f64| {
        let z = &mut rig.c.state_mut().velocity_estimator.state;
        (z[1], z[5]) = (angle, rate);
        swing_within(&rig.c, &rig.m, 3e-4)
    };
    // 0.29 mm and 0.31 mm at the load, as an angle and as a rate at the bottom of the swing.
    assert!(with(0.29e-3 / l, 0.0) && !with(0.31e-3 / l, 0.0));
    assert!(with(0.0, 0.29e-3 / l * omega) && !with(0.0, 0.31e-3 / l * omega));
    // 0.6 · 0.29 and 0.8 · 0.29 mm: the amplitude of both together.
    assert!(with(0.6 * 0.29e-3 / l, 0.8 * 0.29e-3 / l * omega));
    assert!(!with(0.6 * 0.31e-3 / l, 0.8 * 0.31e-3 / l * omega));
    // Off (0) it does not check; nor with measured velocities, whose bands see the swing.
    assert!(swing_within(&rig.c, &rig.m, 0.0));
    let measured = Rig::new(|_| {});
    assert!(swing_within(&measured.c, &measured.m, 1e-9));
    assert_eq!(measured.c.config().standstill.unwrap().swing, 0.0, "off by default");
}
