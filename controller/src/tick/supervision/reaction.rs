//! The reaction to a fault: the safe stop and, where no stop is possible, the holding ramp.
//!
//! Safe stop: each reference goes from its state at the fault (the last state the loop
//! tracked on trusted readings) to rest at y_L,stop = y_L,ref + ẏ_L,ref T_stop / 2 (and
//! likewise φ_L), the distance a smooth stop from that speed takes in T_stop
//! (`safe_stop_time`), clamped into the envelope and planned within the drives like any
//! transition ([`crate::tick::envelope::plan`]). The law runs on as before, on the readings
//! the supervision trusts and the predictions of the faulty ones, so the sway is damped by
//! the same feedback and the torques stay within their limits.
//!
//! Holding: when a position and its velocity are both faulty, or two positions are, the
//! state the feedback needs is gone; the torques then ramp linearly from their last values
//! to the holding ones, τ_T = 0 and τ_C = m_L g sin(φ_L,ref) / k_GC (the held tilt), in
//! `fault_ramp_time`, and a warning says so.

use crate::config::{Config, Log, Measurement};
use crate::tick::envelope::{feasible_targets, plan, EnvelopeState};
use crate::tick::law::TickOutput;
use crate::tick::supervision::{Fault, SupervisionState, NAMES};
use crate::tick::trajectory::Reference;

/// At the tick a safe stop starts: plans both references to rest and returns the targets
/// they rest at (the law's targets until a reset).
pub fn safe_stop_targets(
    cfg: &Config,
    m: &Measurement,
    refs: &mut [Reference; 2],
    env: &mut EnvelopeState,
    t: f64,
    log: Option<&dyn Log>,
) -> [f64; 2] {
    let stop_time = cfg.supervision.stop_time;
    let from = [refs[0].evaluate(t), refs[1].evaluate(t)];
    let mut targets = from.map(|d| d[0] + 0.5 * d[1] * stop_time);
    if cfg.envelope.enabled {
        targets = feasible_targets(cfg, &m.op, targets);
    }
    for axis in 0..2 {
        if let Some(p) = plan(cfg, m, refs, axis, t, &from[axis], targets[axis], stop_time) {
            refs[axis] = p.reference;
            env.planned_duration[axis] = p.duration;
        }
    }
    env.recovering = false;
    if let Some(log) = log {
        crate::tick::envelope::run::warn(
            log,
            format_args!(
                "supervision: safe stop at t = {t} s: the references go from y_L = {:.4} m, phi_L = {:.4} rad to rest at y_L = {:.4} m, phi_L = {:.4} rad in {:.3} s; the targets are ignored until fault_reset",
                from[0][0],
                from[1][0],
                targets[0],
                targets[1],
                env.planned_duration[0].max(env.planned_duration[1])
            ),
        );
    }
    targets
}

/// Whether the faults leave the feedback without what it needs: a position and its velocity
/// (with measured velocities the law still reads), or two positions. Returns the two readings that are missing.
fn no_stop_possible(cfg: &Config, s: &SupervisionState) -> Option<(usize, usize)> {
    let faulty = |i: usize| s.faults[i] != Fault::None;
    if !crate::tick::supervision::velocities_estimated(cfg, s) {
        if let Some(c) = (0..4).find(|&c| faulty(c) && faulty(4 + c)) {
            return Some((c, 4 + c));
        }
    }
    let mut positions = (0..4).filter(|&c| faulty(c));
    match (positions.next(), positions.next()) {
        (Some(a), Some(b)) => Some((a, b)),
        _ => None,
    }
}

/// After the law's torques: once no stop is possible, they ramp to the holding values.
pub fn hold(
    cfg: &Config,
    s: &mut SupervisionState,
    out: &mut TickOutput,
    last_torque: [f64; 2],
    t: f64,
    log: Option<&dyn Log>,
) {
    if !s.holding {
        let Some((a, b)) = no_stop_possible(cfg, s) else { return };
        s.holding = true;
        s.ramp_start = t;
        s.ramp_from = last_torque;
        if let Some(log) = log {
            crate::tick::envelope::run::warn(
                log,
                format_args!(
                    "supervision: at t = {t} s no stop is possible without {} and {}: the torques ramp from {:.3}, {:.3} N.m to their holding values in {} s",
                    NAMES[a], NAMES[b], last_torque[0], last_torque[1], cfg.supervision.ramp_time
                ),
            );
        }
    }
    let share = ((t - s.ramp_start) / cfg.supervision.ramp_time).clamp(0.0, 1.0);
    let p = &cfg.model;
    let holding = [0.0, out.op.m_L * p.g * out.phi_l_ref.sin() / p.k_GC];
    out.torque = std::array::from_fn(|i| s.ramp_from[i] + share * (holding[i] - s.ramp_from[i]));
    out.saturated = [false; 2];
}
