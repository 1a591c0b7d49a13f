use crate::config::{Config, Log, Measurement};
use crate::model::OperatingPoint;
use crate::tick::envelope::job::{Job, JOB_TICKS, TICK_SAMPLES};
use crate::tick::envelope::{measured::*, plan::*, run::*};
use crate::tick::trajectory::{Derivatives, Reference};

use crate::interfaces::variables::*;
use crate::tick::law::Controller;
use fmu::Values;
use std::cell::RefCell;

/// [`prepare`] at time t with no memoised targets, no integrators and the measured load of m.
fn prepare_at(cfg: &Config, m: &Measurement, refs: &mut [Reference; 2], env: &mut EnvelopeState, t: f64) {
    let work = &mut Work::new(0);
    prepare(
        cfg,
        m,
        &Default::default(),
        refs,
        env,
        work,
        &mut [0.0; 2],
        t,
        &measured_load(m, cfg.model.s_L),
        None,
        None,
    );
}

fn config(edit: impl FnOnce(&mut Values)) -> Config {
    let mut v = Values::from_start(VARIABLES);
    edit(&mut v);
    Config::from_values(&v).unwrap()
}

fn at_rest(q: [f64; 4], m_l: f64, targets: [f64; 2]) -> Measurement {
    Measurement { q, qd: [0.0; 4], op: OperatingPoint { l_R0: 4.85, m_L: m_l }, targets }
}

#[derive(Default)]
struct Collect(RefCell<Vec<String>>);

impl Log for Collect {
    fn design(&self, _: &str) {}
    fn warn(&self, m: &str) {
        self.0.borrow_mut().push(m.to_string());
    }
}

impl Collect {
    fn count(&self, part: &str) -> usize {
        self.0.borrow().iter().filter(|m| m.contains(part)).count()
    }
}

/// The reference state of measured derivatives, against the measurement.
fn reference_error(cfg: &Config, m: &Measurement) -> f64 {
    let [wy, wphi] = measured_derivatives(cfg, m);
    let r = crate::tick::feedforward::reference_state(cfg, m, &wy, &wphi);
    (0..4).map(|i| (r.q[i] - m.q[i]).abs().max((r.qd[i] - m.qd[i]).abs())).fold(0.0, f64::max)
}

#[test]
fn a_load_swinging_in_its_pendulum_mode_starts_a_reference_equal_to_the_measured_state() {
    let cfg = config(|_| {});
    // The held-drive pendulum's slow mode at 930 kg, 4.85 m: phi_L = 1.0886282 phi_R
    // (scipy.linalg.eigh of K_p, M_p), at the turning point and mid-swing.
    let (phi_r, ratio, omega) = (0.0523599, 1.0886282, 1.3351430);
    let turning = at_rest([0.0, phi_r, 0.0, ratio * phi_r], 930.0, [0.0; 2]);
    let moving = Measurement { q: [0.0; 4], qd: [0.0, omega * phi_r, 0.0, omega * ratio * phi_r], ..turning };
    for m in [turning, moving] {
        let e = reference_error(&cfg, &m);
        // The linear model's flat relations against the nonlinear geometry: a few
        // tenths of a millimetre (the bumpless start alone leaves the swing's 0.25 m).
        assert!(e < 5e-4, "{e} at {m:?}");
        let rates_only = config(|v| v.set_boolean(CATCH_SWING, false));
        assert!(reference_error(&rates_only, &m) > 0.05, "without catch_swing");
    }
    let [wy, wphi] = measured_derivatives(&cfg, &turning);
    assert!((wy[2] + cfg.model.g * phi_r).abs() < 1e-9 && wphi[2] < 0.0, "{wy:?} {wphi:?}");
}

#[test]
fn a_load_tilted_against_its_rope_or_held_tilted_starts_from_its_rates_alone() {
    let cfg = config(|_| {});
    // The rope at 3 deg, the load level: the fast mode as large as the slow one.
    let tilted = at_rest([0.0, 0.0523599, 0.0, 0.0], 930.0, [0.0; 2]);
    // A tilt held by the carriage at its static position b_C = -s_L tan(phi_L).
    let held = at_rest([0.0, 0.0, -cfg.model.s_L * 0.1f64.tan(), 0.1], 930.0, [0.0; 2]);
    for m in [tilted, held] {
        let [wy, wphi] = measured_derivatives(&cfg, &m);
        assert!(wy[2..].iter().chain(&wphi[2..]).all(|d| d.abs() < 1e-12), "{wy:?} {wphi:?}");
    }
    // Between the two: the swing's share fades continuously.
    let mixed = at_rest([0.0, 0.0523599, 0.0, 1.0886282 * 0.0523599 * 0.75], 930.0, [0.0; 2]);
    let s = slow_swing(&cfg, &mixed).map_or(0.0, |s| s.share);
    assert!(s > 0.0 && s < 1.0, "{s}");
}

#[test]
fn targets_beyond_the_holding_force_the_stroke_or_the_travel_are_clamped() {
    let cfg = config(|_| {});
    let g = cfg.model.g;
    let heavy = OperatingPoint { l_R0: 4.85, m_L: 2000.0 };
    let hold = (0.8 * cfg.force_limit[1] / (2000.0 * g)).asin();
    assert!((hold.to_degrees() - 7.36).abs() < 0.01, "{}", hold.to_degrees());
    let ten = 10f64.to_radians();
    assert_eq!(feasible_targets(&cfg, &heavy, [1.0, ten]), [1.0, hold]);
    assert_eq!(feasible_targets(&cfg, &heavy, [1.0, -ten]), [1.0, -hold]);
    // Within: the same bits.
    assert_eq!(feasible_targets(&cfg, &heavy, [1.0, 0.1]), [1.0, 0.1]);
    // 930 kg, 25°: the holding force first (16.0°).
    let nominal = OperatingPoint { l_R0: 4.85, m_L: 930.0 };
    let phi = feasible_targets(&cfg, &nominal, [0.0, 25f64.to_radians()])[1];
    assert!((phi.to_degrees() - 16.0).abs() < 0.05, "{}", phi.to_degrees());
    // A light load: the stroke (b_C = -s_L tan phi_L within 0.3 - 0.05 m).
    let light = OperatingPoint { l_R0: 4.85, m_L: 400.0 };
    let phi = feasible_targets(&cfg, &light, [0.0, 0.45])[1];
    assert!((cfg.model.s_L * phi.tan() - 0.25).abs() < 1e-12, "{phi}");
    // The travel less its margin.
    assert_eq!(feasible_targets(&cfg, &nominal, [12.0, 0.0]), [9.8, 0.0]);
    assert_eq!(feasible_targets(&cfg, &nominal, [-12.0, 0.0]), [-9.8, 0.0]);
    // Off: as given.
    let off = config(|v| v.set_boolean(ENVELOPE, false));
    let mut env = EnvelopeState::default();
    let mut refs = [Reference::at_rest(0.0); 2];
    let m = at_rest([0.0; 4], 2000.0, [0.0, ten]);
    prepare_at(&off, &m, &mut refs, &mut env, 0.0);
    assert_eq!((refs[1].target(), env.limited), (ten, [false, false]));
}

#[test]
fn a_stroke_margin_that_leaves_no_rest_position_is_refused_by_name() {
    let mut v = Values::from_start(VARIABLES);
    v.set_real(STROKE_MARGIN, 0.3);
    let err = Config::from_values(&v).unwrap_err().0;
    assert!(err.contains("stroke_margin"), "{err}");
    v.set_real(STROKE_MARGIN, 0.05);
    v.set_real(TRAVEL_MARGIN, 10.0);
    let err = Config::from_values(&v).unwrap_err().0;
    assert!(err.contains("travel_margin"), "{err}");
}

#[test]
fn a_too_fast_move_gets_the_shortest_duration_within_the_drives() {
    let cfg = config(|_| {});
    let m = at_rest([0.0; 4], 930.0, [5.0, 0.0]);
    let refs = [Reference::at_rest(0.0); 2];
    let p = plan(&cfg, &m, &refs, 0, 1.0, &[0.0; 5], 5.0, 0.01).unwrap();
    assert!(p.lengthened && !p.infeasible && p.duration > 1.0, "{p:?}");
    let within = |d: f64| {
        let r = Reference::planned(1.0, &[0.0; 5], 5.0, d).unwrap();
        worst(&cfg, &m, &[r, refs[1]], 1.0, d)
    };
    assert!(within(p.duration) <= 1.0);
    // The shortest: 1 % shorter already asks too much of a drive.
    assert!(within(0.99 * p.duration) > 1.0, "{}", within(0.99 * p.duration));
    // A slow enough request is kept as it is.
    let slow = plan(&cfg, &m, &refs, 0, 1.0, &[0.0; 5], 5.0, 2.0 * p.duration).unwrap();
    assert!(!slow.lengthened && slow.duration == 2.0 * p.duration);
    // Off: the request, however fast.
    let off = config(|v| v.set_boolean(ENVELOPE, false));
    assert_eq!(plan(&off, &m, &refs, 0, 1.0, &[0.0; 5], 5.0, 0.01).unwrap().duration, 0.01);
}

#[test]
fn a_retarget_mid_move_is_planned_from_the_current_reference_and_its_derivatives() {
    let cfg = config(|v| v.set_real(TRANSITION_TIME_Y, 3.0));
    let m = at_rest([0.0; 4], 930.0, [2.0, 0.0]);
    let mut refs = [Reference::at_rest(0.0); 2];
    let mut env = EnvelopeState::default();
    prepare_at(&cfg, &m, &mut refs, &mut env, 0.0);
    assert!(env.planned_duration[0] > 3.0, "{env:?}");
    let before = refs[0].evaluate(3.0);
    assert!(before[1] > 0.1, "moving: {before:?}");
    let m = Measurement { targets: [0.5, 0.0], ..m };
    // Measured where the reference is: no recovery, a retarget.
    let here = Measurement { q: [before[0], 0.0, 0.0, 0.0], ..m };
    prepare_at(&cfg, &here, &mut refs, &mut env, 3.0);
    let after = refs[0].evaluate(3.0);
    for k in 0..5 {
        assert!((after[k] - before[k]).abs() <= 1e-9 * (1.0 + before[k].abs()), "derivative {k}");
    }
    assert_eq!(refs[0].target(), 0.5);
    let d = env.planned_duration[0];
    assert!(worst(&cfg, &m, &refs, 3.0, d) <= 1.0 && d >= 3.0);
    assert!(!env.recovering);
}

#[test]
fn the_law_clamps_and_warns_once_and_recovers_from_a_lost_reference() {
    // The measured positions as they come (no encoder filter smoothing the jump below), and
    // no supervision (which takes a 1 m jump in one tick for a sensor fault: safe stop).
    let cfg = config(|v| {
        v.set_real(ENCODER_FILTER_TIME, 0.0);
        v.set_boolean(SUPERVISION, false);
    });
    let mut c = Controller::designed(cfg, None).unwrap();
    let log = Collect::default();
    let ten = 10f64.to_radians();
    let m = at_rest([0.0; 4], 2000.0, [0.0, ten]);
    c.start(&m, 0.0);
    for k in 0..20 {
        c.tick(&m, k as f64 * 1e-3, Some(&log));
    }
    assert_eq!(log.count("phi_L_target"), 1, "{:?}", log.0);
    let s = c.state();
    assert_eq!(s.envelope.limited, [false, true]);
    assert!(s.references[1].target() < ten && !s.envelope.recovering);
    // A measured mass that wanders a little moves the clamp by less than the deadband:
    // no new transition at every tick.
    let reference = s.references[1];
    let wandering = Measurement { op: OperatingPoint { m_L: 2000.5, ..m.op }, ..m };
    c.tick(&wandering, 0.02, Some(&log));
    assert_eq!(c.state().references[1], reference);
    // The load found 1 m from its reference: re-planned from where it is.
    let off = Measurement { q: [1.0, 0.0, 0.0, 0.0], ..m };
    c.tick(&off, 0.021, Some(&log));
    let s = c.state();
    assert!(s.envelope.recovering && log.count("re-planned") == 1, "{:?}", log.0);
    assert_eq!(s.references[0].evaluate(0.021)[0], 1.0);
    assert_eq!(s.integral, [0.0; 2]);
    // Off: no recovery.
    let mut c = Controller::designed(
        config(|v| {
            v.set_boolean(ENVELOPE, false);
            v.set_real(ENCODER_FILTER_TIME, 0.0);
            v.set_boolean(SUPERVISION, false);
        }),
        None,
    )
    .unwrap();
    c.start(&m, 0.0);
    c.tick(&off, 0.0, Some(&log));
    assert!(!c.state().envelope.recovering);
}

#[test]
fn a_long_saturation_makes_the_law_replan_from_the_measured_state() {
    // A tiny trolley torque limit: any error saturates it.
    // The references at the target, the load 1 cm beside it.
    let cfg = config(|v| {
        v.set_real(TAU_MT_MAX, 1e-3);
        // Nothing that could take the feedback's place (the observers' estimates).
        v.set_boolean(OBSERVER, false);
        v.set_real(ENCODER_FILTER_TIME, 0.0);
        v.set_boolean(BUMPLESS_START, false);
    });
    let mut c = Controller::designed(cfg, None).unwrap();
    let log = Collect::default();
    let m = at_rest([0.0; 4], 930.0, [0.0, 0.0]);
    let pushed = Measurement { q: [0.01, 0.0, 0.0, 0.0], ..m };
    c.start(&pushed, 0.0);
    let mut replanned_at = None;
    for k in 0..1000 {
        let out = c.tick(&pushed, k as f64 * 1e-3, Some(&log));
        if replanned_at.is_none() && c.state().envelope.recovering {
            replanned_at = Some(k);
            // From the measured state: nothing left to saturate.
            assert!(!out.saturated[0], "{out:?}");
        }
        assert!(out.saturated[0] || replanned_at.is_some(), "{k}: {out:?}");
    }
    // After recovery_saturation_time (0.5 s) of saturation.
    assert_eq!(replanned_at, Some(500), "{:?}", log.0);
    assert!(log.count("saturated for") == 1, "{:?}", log.0);
}

#[test]
fn the_references_start_at_the_measured_load_and_plan_the_way_to_the_target() {
    let m = at_rest([3.0, 0.0, 0.0, 0.0], 930.0, [0.0, 0.0]);
    let mut c = Controller::designed(config(|_| {}), None).unwrap();
    c.start(&m, 0.0);
    assert_eq!(c.last().y_l_ref, 3.0);
    let out = c.tick(&m, 0.0, None);
    assert_eq!(out.y_l_ref, 3.0);
    assert!(!out.saturated.contains(&true), "{out:?}");
    assert_eq!(c.state().references[0].target(), 0.0);
    assert!(c.state().envelope.planned_duration[0] >= 8.0);
    // A master that set the measurement only after the start: the first tick restarts.
    let mut c = Controller::designed(config(|_| {}), None).unwrap();
    c.start(&at_rest([0.0; 4], 930.0, [0.0, 0.0]), 0.0);
    assert_eq!(c.tick(&m, 0.0, None).y_l_ref, 3.0);
    // Off (and no recovery either): at rest at the target, the trolley at its limit.
    let old = config(|v| {
        v.set_boolean(BUMPLESS_START, false);
        v.set_boolean(ENVELOPE, false);
    });
    let mut c = Controller::designed(old, None).unwrap();
    c.start(&m, 0.0);
    let out = c.tick(&m, 0.0, None);
    assert!(out.y_l_ref == 0.0 && out.saturated[0], "{out:?}");
}

/// Searches of one axis from moving states to targets across the travel, feasible and not.
fn problems(cfg: &Config) -> Vec<(Measurement, [Reference; 2], usize, Derivatives, f64, f64)> {
    let mut out = Vec::new();
    for (i, target) in [-9.5, -4.0, 0.3, 6.0, 9.7].into_iter().enumerate() {
        for speed in [-1.2, 0.0, 0.8] {
            for requested in [0.01, 1.0, 8.0] {
                let m = at_rest([0.0; 4], 930.0 + 300.0 * i as f64, [target, 0.0]);
                let from = [0.5 * speed, speed, -0.4 * speed, 0.0, 0.0];
                let tilt = Reference::planned(0.0, &[0.0; 5], 0.08 * speed, 4.0).unwrap();
                out.push((m, [Reference::at_rest(0.0), tilt], 0, from, target, requested));
                let tilt_target = (0.05 * target).clamp(-0.2, 0.2);
                let tilt_from = [0.0, 0.1 * speed, 0.0, 0.0, 0.0];
                out.push((
                    m,
                    [Reference::planned(0.0, &from, target, 6.0).unwrap(), Reference::at_rest(0.0)],
                    1,
                    tilt_from,
                    tilt_target,
                    requested,
                ));
            }
        }
    }
    let _ = cfg;
    out
}

/// [`worst`] with its samples in time order and its own arithmetic.
fn in_time_order(cfg: &Config, m: &Measurement, refs: &[Reference; 2], t: f64, horizon: f64) -> f64 {
    let at = |time: f64| {
        let (wy, wphi) = (refs[0].evaluate(time), refs[1].evaluate(time));
        usage(cfg, &m.op, &crate::tick::feedforward::reference_state(cfg, m, &wy, &wphi), wphi[0])
    };
    let start = at(t);
    let mut worst = 0.0f64;
    for j in 0..=64 {
        for (x, x0) in at(t + horizon * j as f64 / 64.0).iter().zip(start) {
            worst = worst.max(if x0 > 1.0 { x / (1.05 * x0) } else { *x });
        }
    }
    worst
}

#[test]
fn a_search_resumed_candidate_by_candidate_ends_where_the_whole_search_does_and_is_bounded() {
    let cfg = config(|_| {});
    let mut jobs_of_more_than_a_tick = 0;
    for (m, refs, axis, from, target, requested) in problems(&cfg) {
        let c = crate::tick::feedforward::flat::Coefficients::of(&cfg.model, &m.op);
        let p = Problem { cfg: &cfg, c: &c, op: &m.op, refs: &refs, axis, t: 1.0, from, target, requested, rope: None };
        let mut whole = Search::default();
        let mut all = Work::new(usize::MAX);
        assert!(whole.advance(&p, &mut all));
        assert!(all.candidates <= MAX_CANDIDATES && all.done <= MAX_CANDIDATES * CANDIDATE_SAMPLES, "{all:?}");
        jobs_of_more_than_a_tick += usize::from(all.done > TICK_SAMPLES);
        // One candidate's work per tick.
        let mut resumed = Search::default();
        let mut ticks = 0;
        while !resumed.advance(&p, &mut Work::new(CANDIDATE_SAMPLES)) {
            ticks += 1;
            assert!(ticks <= MAX_CANDIDATES, "{resumed:?}");
        }
        assert_eq!(resumed, whole);
        let Some(plan) = whole.plan(&p) else { continue };
        let mut both = refs;
        both[axis] = plan.reference;
        let horizon = (1.0 + plan.duration).max(refs[1 - axis].end(1.0)) - 1.0;
        let w = worst(&cfg, &m, &both, 1.0, horizon);
        assert_eq!(w.to_bits(), in_time_order(&cfg, &m, &both, 1.0, horizon).to_bits());
        if plan.lengthened && !plan.infeasible {
            // The shortest rung within the envelope, refined.
            assert!(w <= 1.0 && plan.duration > requested, "{plan:?}");
        } else if !plan.lengthened {
            // The request, within the envelope, or (no longer duration doing better) the
            // least demanding one.
            assert!(plan.duration == requested && !plan.infeasible, "{plan:?}");
        }
    }
    // Some of them need more than one tick's work: the jobs are exercised.
    assert!(jobs_of_more_than_a_tick > 0);
}

/// A controller on a measurement that follows its reference with a small swing, so that it
/// neither saturates for long nor loses its reference.
fn follower(edit: impl FnOnce(&mut Values)) -> (Controller, Measurement) {
    let cfg = config(|v| {
        v.set_real(ENCODER_FILTER_TIME, 0.0);
        edit(v);
    });
    let mut c = Controller::designed(cfg, None).unwrap();
    let m = at_rest([0.0; 4], 930.0, [0.0, 0.0]);
    c.start(&m, 0.0);
    (c, m)
}

fn follow(c: &Controller, m: &Measurement) -> Measurement {
    let r = c.last().reference;
    Measurement { q: r.q, qd: r.qd, ..*m }
}

#[test]
fn a_target_every_tick_for_a_second_is_planned_with_bounded_work_and_ends_at_the_last() {
    let (mut c, mut m) = follower(|_| {});
    let mut jobs = 0;
    let mut last_refs = c.state().references;
    // Targets across the travel and tilts, a new one at every tick for 1 s.
    let mut x = 0.123_f64;
    for k in 0..1000 {
        x = (x * 3.7 + 0.31).fract();
        m.targets = [-9.0 + 18.0 * x, (0.3 * (x - 0.5)).clamp(-0.12, 0.12)];
        let t = k as f64 * 1e-3;
        let job_before = c.state().envelope.job;
        c.tick(&follow(&c, &m), t, None);
        let work = c.planning_work();
        assert!(work.done <= TICK_SAMPLES, "tick {k}: {work:?}");
        let s = c.state();
        if s.envelope.job.active && !job_before.active {
            jobs += 1;
        }
        if job_before.active && s.envelope.job == (Job { searches: s.envelope.job.searches, ..job_before }) {
            // While a job runs (the same one), the references go on as they were.
            assert_eq!(s.references, last_refs, "tick {k}");
        }
        // Four continuous derivatives at every change of the references.
        for (axis, (old, new)) in last_refs.iter().zip(&s.references).enumerate() {
            let (before, after) = (old.evaluate(t), new.evaluate(t));
            for d in 0..5 {
                assert!(
                    (before[d] - after[d]).abs() <= 1e-6 * (1.0 + before[d].abs()),
                    "tick {k} axis {axis} derivative {d}"
                );
            }
        }
        last_refs = s.references;
    }
    assert!(jobs > 0, "no search needed more than a tick");
    // Then the targets stay: within a job's ticks the references head for them.
    let last = crate::tick::envelope::feasible_targets(c.config(), &m.op, m.targets);
    for k in 1000..1000 + 2 * JOB_TICKS + 2 {
        c.tick(&follow(&c, &m), k as f64 * 1e-3, None);
        assert!(c.planning_work().done <= TICK_SAMPLES);
    }
    let s = c.state();
    assert!(!s.envelope.job.active);
    assert_eq!(s.references.map(|r| r.target()), last);
}

#[test]
fn a_search_beyond_its_tick_starts_its_transition_a_job_later_from_the_reference_then() {
    // A move requested far too fast: its search runs up the ladder far beyond the request.
    let (mut c, mut m) = follower(|v| v.set_real(TRANSITION_TIME_Y, 0.01));
    m.targets = [0.5, 0.0];
    let mut k = 0;
    while k < 3000 {
        c.tick(&follow(&c, &m), k as f64 * 1e-3, None);
        k += 1;
    }
    m.targets = [5.0, 0.1];
    let t0 = k as f64 * 1e-3;
    c.tick(&follow(&c, &m), t0, None);
    let before = c.state().references;
    let job = c.state().envelope.job;
    // The y_L search fits into the tick (its duration follows from the speed limit); the
    // φ_L one, planned against the new y_L reference, does not.
    assert!(job.active && job.axes == [false, true], "{job:?} {:?}", c.planning_work());
    assert_eq!(before[0].target(), 5.0);
    assert!((job.start - (t0 + JOB_TICKS as f64 * 1e-3)).abs() < 1e-9);
    for _ in 0..JOB_TICKS - 1 {
        k += 1;
        c.tick(&follow(&c, &m), k as f64 * 1e-3, None);
        assert_eq!(c.state().references, before);
    }
    k += 1;
    c.tick(&follow(&c, &m), k as f64 * 1e-3, None);
    let s = c.state();
    assert!(!s.envelope.job.active);
    assert_eq!(s.references.map(|r| r.target()), [5.0, 0.1]);
    // The φ_L transition of the job.
    assert_eq!(s.references[1].transition_timing().unwrap().0, job.start);
    let (a, b) = (before[1].evaluate(job.start), s.references[1].evaluate(job.start));
    for d in 0..5 {
        assert!((a[d] - b[d]).abs() <= 1e-9 * (1.0 + a[d].abs()), "derivative {d}: {a:?} {b:?}");
    }
    assert!(s.envelope.planned_duration[1] > c.config().duration(1, 0.1));
    // The planned pair within the envelope.
    let horizon = s.references.iter().map(|r| r.end(job.start)).fold(0.0, f64::max) - job.start;
    assert!(worst(c.config(), &m, &s.references, job.start, horizon) <= 1.0);
}

/// The envelope while the rope moves: y/b transitions planned along the hoist's planned rope
/// length keep the torque, travel and stroke limits along it, to the bisection's tolerance;
/// planned at the rope length of their start (the constant-rope relations), a move made
/// while lowering goes beyond them or is longer than it needs to be.
mod hoisting {
    use crate::config::{Config, Measurement};
    use crate::interfaces::variables::*;
    use crate::model::OperatingPoint;
    use crate::tick::envelope::plan::*;
    use crate::tick::trajectory::Reference;

    /// The worst use of the envelope by the references over [t, t + horizon] (64 samples, the
    /// start included; the envelope's allowance for a start beyond it left out: these start at
    /// rest), the feedforward being the varying-rope flat inverse along `rope`.
    fn worst_along(
        cfg: &Config,
        op: &OperatingPoint,
        refs: &[Reference; 2],
        rope: &Reference,
        t: f64,
        horizon: f64,
    ) -> f64 {
        let c = crate::tick::feedforward::flat::Coefficients::of(&cfg.model, op);
        (0..=64)
            .map(|j| {
                let time = t + horizon * j as f64 / 64.0;
                let (wy, wphi, wl) = (refs[0].evaluate(time), refs[1].evaluate(time), rope.evaluate(time));
                let r = crate::tick::feedforward::reference_state_hoisting(cfg, &c, &wy, &wphi, &wl, None);
                usage(cfg, op, &r, wphi[0]).into_iter().fold(0.0, f64::max)
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn a_move_while_lowering_keeps_the_limits_along_the_planned_rope_which_the_constant_rope_plan_misses() {
        let mut v = fmu::Values::from_start(VARIABLES);
        v.set_boolean(HOIST, true);
        // A 5 m move asked for in 3 s: the envelope lengthens it until its feedforward fits.
        v.set_real(TRANSITION_TIME_Y, 3.0);
        let cfg = Config::from_values(&v).unwrap();
        let h = cfg.hoist.unwrap();
        for m_l in [930.0, 2000.0] {
            // (rope from, to; the move's start after the lowering's; what the constant-rope plan
            // uses of the envelope along the rope: beyond it when both start together on the
            // shortest rope, far inside it, and longer, when the move starts on a rope already
            // lowering).
            for (from, to, start, beyond) in [
                (3.0, h.rope[1], 0.0, None),
                (h.rope[0], h.rope[1], 0.0, Some(true)),
                (h.rope[0], h.rope[1], 8.0, Some(false)),
            ] {
                // Lowering from `from` to `to` from t = 1 s, the 5 m move from `start` s later.
                let d = crate::tick::hoist::duration(&h, to - from, m_l, cfg.model.g, cfg.envelope.transition_share)
                    .unwrap();
                let rope = Reference::planned(1.0, &[from, 0.0, 0.0, 0.0, 0.0], to, d).unwrap();
                let t = 1.0 + start;
                let op = OperatingPoint { l_R0: rope.evaluate(t)[0], m_L: m_l };
                let m = Measurement { q: [0.0; 4], qd: [0.0; 4], op, targets: [5.0, 0.0] };
                let refs = [Reference::at_rest(0.0), Reference::at_rest(0.0)];
                let c = crate::tick::feedforward::flat::Coefficients::of(&cfg.model, &op);
                let requested = cfg.duration(0, 5.0);
                let planned = |rope: Option<&Reference>| {
                    let p = Problem {
                        cfg: &cfg,
                        c: &c,
                        op: &op,
                        refs: &refs,
                        axis: 0,
                        t,
                        from: [0.0; 5],
                        target: 5.0,
                        requested,
                        rope,
                    };
                    let mut search = Search::default();
                    assert!(search.advance(&p, &mut Work::new(usize::MAX)));
                    search.plan(&p).unwrap()
                };
                let along = planned(Some(&rope));
                let constant = planned(None);
                assert_eq!(constant, plan(&cfg, &m, &refs, 0, t, &[0.0; 5], 5.0, requested).unwrap());
                let use_along = worst_along(&cfg, &op, &[along.reference, refs[1]], &rope, t, along.duration);
                let use_constant = worst_along(&cfg, &op, &[constant.reference, refs[1]], &rope, t, constant.duration);
                eprintln!(
                "{m_l} kg, 5 m from {t} s while lowering {from} -> {to} m in {d:.2} s from 1 s: planned along the rope {:.3} s (use {use_along:.4}), at {:.3} m {:.3} s (use {use_constant:.4})",
                along.duration, op.l_R0, constant.duration
            );
                assert!(along.lengthened && !along.infeasible, "{along:?}");
                assert!(use_along <= 1.0 && use_along > 0.999, "{use_along}");
                match beyond {
                    Some(true) => assert!(use_constant > 1.001, "{use_constant}"),
                    Some(false) => {
                        assert!(use_constant < 0.95 && constant.duration > along.duration + 0.5, "{use_constant}")
                    }
                    None => {}
                }
            }
        }
    }
}
