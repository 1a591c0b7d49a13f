//! The envelope while the rope moves: y/b transitions planned along the hoist's planned rope
//! length keep the torque, travel and stroke limits along it, to the bisection's tolerance;
//! planned at the rope length of their start (the constant-rope relations), a move made
//! while lowering goes beyond them or is longer than it needs to be.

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
            let d =
                crate::tick::hoist::duration(&h, to - from, m_l, cfg.model.g, cfg.envelope.transition_share).unwrap();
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
