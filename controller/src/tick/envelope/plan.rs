//! Feasible targets and planned transitions: what the drives can reach and hold, and the
//! shortest transition whose feedforward stays within the limits, travel and stroke.

use crate::config::{Config, Measurement};
use crate::model::OperatingPoint;
use crate::tick::feedforward::flat::ReferenceState;
use crate::tick::trajectory::{Derivatives, Reference};
use crate::MAX_TRANSITION_TIME;

/// The static carriage position and holding force of a tilt held at φ_L, as the
/// feedforward computes them (exact or linear statics).
pub(super) fn statics(cfg: &Config, m_l: f64, phi: f64) -> (f64, f64) {
    let p = &cfg.model;
    if cfg.exact_static_feedforward {
        (-p.s_L * phi.tan(), m_l * p.g * phi.sin())
    } else {
        (-p.s_L * phi, m_l * p.g * phi)
    }
}

/// The targets the drives can reach and hold at the operating point: each requested target
/// clamped into the envelope.
pub fn feasible_targets(cfg: &Config, op: &OperatingPoint, requested: [f64; 2]) -> [f64; 2] {
    let lim = &cfg.envelope;
    let [travel, stroke] = lim.ranges();
    let p = &cfg.model;
    // Holding: m g |sin φ| ≤ share F_max (linear statics: m g |φ|).
    let hold = lim.holding_share * cfg.force_limit[1] / (op.m_L * p.g);
    let phi_hold = if cfg.exact_static_feedforward { hold.min(1.0).asin() } else { hold };
    // Stroke: b_C = −s_L tan φ (or −s_L φ) inside the stroke.
    let (mut lo, mut hi) = (-phi_hold, phi_hold);
    if p.s_L > 0.0 {
        let bound = |b: f64| if cfg.exact_static_feedforward { (-b / p.s_L).atan() } else { -b / p.s_L };
        lo = lo.max(bound(stroke[1]));
        hi = hi.min(bound(stroke[0]));
    }
    let phi = requested[1].clamp(lo.min(0.0), hi.max(0.0));
    // At rest y_T = y_L − (b_C cos φ + s_L sin φ).
    let (b, _) = statics(cfg, op.m_L, phi);
    let offset = b * phi.cos() + p.s_L * phi.sin();
    let y = requested[0].clamp(travel[0] + offset, travel[1] + offset);
    [y, phi]
}

/// How much of the envelope a reference state uses (≤ 1: inside), per constraint: trolley
/// force, carriage force, y_T,ref, b_C,ref.
pub(super) fn usage(cfg: &Config, op: &OperatingPoint, r: &ReferenceState, phi: f64) -> [f64; 4] {
    let lim = &cfg.envelope;
    let [travel, stroke] = lim.ranges();
    let share = lim.transition_share;
    let friction = if cfg.friction_feedforward {
        [cfg.trolley_friction.force(r.qd[0]), cfg.carriage_friction.force(r.qd[2])]
    } else {
        [0.0; 2]
    };
    let f_t = (r.force_trolley + friction[0]).abs() / (share * cfg.force_limit[0]);
    // The carriage may use the share of what holding the tilt leaves of its limit.
    let (_, hold) = statics(cfg, op.m_L, phi);
    let hold = hold.abs().min(cfg.force_limit[1]);
    let f_c = (r.force_carriage + friction[1]).abs() / (hold + share * (cfg.force_limit[1] - hold));
    let within = |x: f64, [lo, hi]: [f64; 2]| if x >= 0.0 { x / hi } else { x / lo };
    let centre = 0.5 * (travel[0] + travel[1]);
    let y_t = within(r.q[0] - centre, [travel[0] - centre, travel[1] - centre]);
    [f_t, f_c, y_t, within(r.q[2], stroke)]
}

/// How much more than at its start a plan that starts beyond the envelope may use.
pub(super) const START_TOLERANCE: f64 = 1.05;

/// Samples of a candidate transition checked against the envelope.
pub(super) const SAMPLES: usize = 64;

/// The ladder of durations: each 1.25 times the last, at most this many rungs.
pub(super) const RUNGS: usize = 64;

pub(super) const RUNG_FACTOR: f64 = 1.25;

/// Bisection steps between the last infeasible and the first feasible rung.
pub(super) const BISECTIONS: usize = 12;

/// A planned transition of one axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plan {
    pub reference: Reference,
    pub duration: f64,
    /// Longer than requested.
    pub lengthened: bool,
    /// No candidate stayed inside the envelope; the one using least of it was taken.
    pub infeasible: bool,
}

/// The worst use of the envelope by the references (axis 0: y_L, 1: φ_L) over
/// [t, t + horizon], relative to what the start already uses (a plan cannot do better than
/// where it starts).
pub(super) fn worst(cfg: &Config, m: &Measurement, refs: &[Reference; 2], t: f64, horizon: f64) -> f64 {
    let c = crate::tick::feedforward::flat::Coefficients::of(&cfg.model, &m.op);
    let at = |time: f64| {
        let (wy, wphi) = (refs[0].evaluate(time), refs[1].evaluate(time));
        usage(cfg, &m.op, &crate::tick::feedforward::reference_state_with(cfg, &c, &wy, &wphi, None), wphi[0])
    };
    let start = at(t);
    let mut worst = 0.0f64;
    for j in 0..=SAMPLES {
        let u = at(t + horizon * j as f64 / SAMPLES as f64);
        for (x, x0) in u.iter().zip(start) {
            // Beyond the envelope at the start already: a little worse than there at most.
            worst = worst.max(if x0 > 1.0 { x / (START_TOLERANCE * x0) } else { *x });
        }
    }
    worst
}

/// The shortest transition of `axis` from `from` at t to rest at `target`, at least
/// `requested` long, that keeps the envelope with the other axis's reference as it is.
/// Bounded work: at most RUNGS + BISECTIONS candidates of SAMPLES + 1 samples each.
#[allow(clippy::too_many_arguments)]
pub fn plan(
    cfg: &Config,
    m: &Measurement,
    refs: &[Reference; 2],
    axis: usize,
    t: f64,
    from: &Derivatives,
    target: f64,
    requested: f64,
) -> Option<Plan> {
    if !cfg.envelope.enabled {
        let reference = Reference::planned(t, from, target, requested)?;
        return Some(Plan { reference, duration: requested, lengthened: false, infeasible: false });
    }
    let candidate = |d: f64| -> Option<(Reference, f64)> {
        let r = Reference::planned(t, from, target, d)?;
        let mut both = *refs;
        both[axis] = r;
        let horizon = (t + d).max(refs[1 - axis].end(t)) - t;
        Some((r, worst(cfg, m, &both, t, horizon)))
    };
    let first = candidate(requested)?;
    let plain = Plan { reference: first.0, duration: requested, lengthened: false, infeasible: false };
    if first.1 <= 1.0 {
        return Some(plain);
    }
    let mut best = (first.1, plain);
    let (mut lo, mut d) = (requested, requested);
    let mut feasible = None;
    for _ in 0..RUNGS {
        lo = d;
        d = (d * RUNG_FACTOR).min(MAX_TRANSITION_TIME);
        let Some((r, w)) = candidate(d) else { break };
        if w < best.0 {
            best = (w, Plan { reference: r, duration: d, lengthened: true, infeasible: true });
        }
        if w <= 1.0 {
            feasible = Some((r, d));
            break;
        }
        if d >= MAX_TRANSITION_TIME {
            break;
        }
    }
    let Some((mut r, mut hi)) = feasible else {
        return Some(best.1);
    };
    for _ in 0..BISECTIONS {
        let mid = 0.5 * (lo + hi);
        match candidate(mid) {
            Some((rm, w)) if w <= 1.0 => (r, hi) = (rm, mid),
            _ => lo = mid,
        }
    }
    Some(Plan { reference: r, duration: hi, lengthened: true, infeasible: false })
}
