//! The plausibility checks of one tick, per reading x_i (thresholds: [`Supervision`]):
//! - range: y_T, b_C within the travel and stroke ± `range_margin`, |φ| ≤ `angle_max`,
//!   |v| ≤ the rate bound, m_L in [m_L,min/2, 2 m_L,max];
//! - rate: |x_k − x_last change| ≤ v_max min(t_k − t_last change, [`LONGEST_HOLD`]) + 2 counts
//!   (a master that holds its inputs over several ticks changes them at one tick);
//!   the velocities likewise with a_max, where repeated violations (ten within about a
//!   second) say "differenced counts";
//! - frozen: a position whose reading has not changed while ∫v dt since its last change
//!   exceeds `freeze` + 2 counts (v: the measured velocity, or the law's estimate);
//! - consistency: F(v) − F(Δq/T_s) within `consistency` + 3 counts/τ, F the first-order
//!   filter of time constant τ = `velocity_filter_time` (both filtered alike, so its lag
//!   cancels and a count's step leaves at most a count/τ);
//! - m_L: a change beyond `mass_jump` of the last value within one tick.
//!
//! A fault latches; the faulty reading is replaced by its prediction: a position by the last
//! trusted value carried on by its velocity, a velocity by the filtered differenced
//! position (or the law's, if the position is faulty too), the mass by its last trusted value.

use crate::config::{Config, Log, Measurement, Supervision};
use crate::tick::supervision::{Fault, SupervisionState, MASS, NAMES, SIGNALS, UNITS};

/// The readings of a measurement as the [`SIGNALS`].
fn readings(m: &Measurement) -> [f64; SIGNALS] {
    let mut x = [0.0; SIGNALS];
    x[..4].copy_from_slice(&m.q);
    x[4..8].copy_from_slice(&m.qd);
    x[MASS] = m.op.m_L;
    x
}

/// Counts per coordinate [y_T, φ_R, b_C, φ_L] (0: exact) and the kind (0 position, 1 angle).
fn count(cfg: &Config, coordinate: usize) -> f64 {
    cfg.encoder_resolution[coordinate % 2]
}

/// A position's reading against its range: the fault and the bound it broke.
fn position_range(cfg: &Config, sup: &Supervision, i: usize, x: f64) -> Option<f64> {
    let limits = match i {
        0 => cfg.envelope.travel,
        2 => cfg.envelope.stroke,
        _ => return (x.abs() > sup.angle_max).then_some(sup.angle_max),
    };
    let (lo, hi) = (limits[0] - sup.range_margin, limits[1] + sup.range_margin);
    (x < lo).then_some(lo).or((x > hi).then_some(hi))
}

/// What the checks derive from the configuration alone, once (the law keeps it): the same
/// expressions as written in the checks, so the same bits, without a division per tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Thresholds {
    /// The filters' gain min(T_s/τ, 1).
    gain: f64,
    /// The jump counts' decay per tick, max(1 − T_s, 0).
    jump_decay: f64,
    /// The longest hold a reading's rate bound allows for, max([`LONGEST_HOLD`], 4 T_s).
    longest_hold: f64,
    /// Per coordinate: two counts (the rate bound's slack), `freeze` + two counts, two
    /// counts per τ (the velocity's rate bound's slack) and `consistency` + three counts per τ.
    counts: [f64; 4],
    freeze: [f64; 4],
    velocity_counts: [f64; 4],
    consistency: [f64; 4],
    /// The load mass's range [m_L,min/2, 2 m_L,max].
    mass: (f64, f64),
}

impl Thresholds {
    pub fn of(cfg: &Config) -> Thresholds {
        let sup = &cfg.supervision;
        let tau = sup.velocity_filter_time;
        let counts = std::array::from_fn(|i| 2.0 * count(cfg, i));
        Thresholds {
            gain: (cfg.period / tau).min(1.0),
            jump_decay: (1.0 - cfg.period).max(0.0),
            longest_hold: LONGEST_HOLD.max(4.0 * cfg.period),
            counts,
            freeze: std::array::from_fn(|i| sup.freeze[i % 2] + counts[i]),
            velocity_counts: std::array::from_fn(|i| 2.0 * count(cfg, i) / tau),
            consistency: std::array::from_fn(|i| sup.consistency[i % 2] + 3.0 * count(cfg, i) / tau),
            mass: (0.5 * cfg.mass.min, 2.0 * cfg.mass.max),
        }
    }
}

/// Checks this tick's measurement and returns what the law runs on: `m` itself while no
/// reading is faulty, else `m` with each faulty reading replaced by its prediction. New
/// faults are warned about, once each, and set `safe_stop` (a fault of the mass alone
/// does not: the gains stay at the last trusted mass and the move goes on).
/// `th`: the configuration's [`Thresholds`], derived once. `law_velocity`: the velocities
/// the law used at the last tick (the evidence that a position moves when the velocity
/// inputs are not read).
#[allow(clippy::too_many_arguments)]
pub fn supervise_with(
    cfg: &Config,
    th: &Thresholds,
    s: &mut SupervisionState,
    m: &Measurement,
    valid: &[bool; SIGNALS],
    t: f64,
    law_velocity: &[f64; 4],
    log: Option<&dyn Log>,
) -> Measurement {
    let sup = &cfg.supervision;
    if !sup.enabled {
        return *m;
    }
    let x = readings(m);
    // Once the velocity inputs are found differenced, they are not read any more.
    let measured = !crate::tick::supervision::velocities_estimated(cfg, s);
    let dt = cfg.period;
    if !s.started {
        // The mass the law was started (or reset) with stands in for a first reading that is
        // not a mass: a dead load cell's 0 from the start keeps the gains where they were.
        let start_mass = s.trusted[MASS];
        let (lo, hi) = mass_range(cfg);
        let first = if valid[MASS] && (lo..=hi).contains(&x[MASS]) || start_mass <= 0.0 { x[MASS] } else { start_mass };
        *s = SupervisionState {
            started: true,
            previous: x,
            changed_at: [t; SIGNALS],
            trusted: x,
            differenced: if measured { m.qd } else { [0.0; 4] },
            filtered: if measured { m.qd } else { [0.0; 4] },
            ..Default::default()
        };
        (s.previous[MASS], s.trusted[MASS]) = (first, first);
    }
    let was = s.faults;
    let gain = th.gain;
    // The threshold each new fault broke, for its warning.
    let mut threshold = [0.0; SIGNALS];
    let mut raise = |s: &mut SupervisionState, i: usize, fault: Fault, bound: f64| {
        if s.faults[i] == Fault::None {
            s.faults[i] = fault;
            threshold[i] = bound;
        }
    };
    // Per position, the bound of a change its velocity explains (v since + a_max since²/2 +
    // 2 counts) where this tick's change is beyond it: a velocity that then disagrees with
    // the differenced position is not the faulty reading, the position is.
    let mut unexplained = [None; 4];
    for i in 0..4 {
        let kind = i % 2;
        let (xi, dx, since) = (x[i], x[i] - s.previous[i], held(th, t - s.changed_at[i]));
        // What says the reading must move: its velocity, or, where that is faulty, the
        // differenced position itself (a freeze then cannot be told from a standstill).
        let v = match (measured, s.faults[4 + i]) {
            (false, _) => law_velocity[i],
            (true, Fault::None) => x[4 + i],
            (true, _) => s.differenced[i],
        };
        if dx != 0.0 {
            s.changed_at[i] = t;
            s.travelled[i] = 0.0;
        } else {
            s.travelled[i] += v * dt;
        }
        if dx.is_finite() {
            s.differenced[i] += gain * (dx / dt - s.differenced[i]);
        }
        let span = since.max(dt);
        let explained = v.abs() * span + 0.5 * sup.acceleration[kind] * span * span + th.counts[i];
        unexplained[i] = (dx.abs() > explained).then_some(explained);
        let jump = sup.speed[kind] * since + th.counts[i];
        let freeze = th.freeze[i];
        if !valid[i] || !xi.is_finite() {
            raise(s, i, Fault::Missing, 0.0);
        } else if let Some(bound) = position_range(cfg, sup, i, xi) {
            raise(s, i, Fault::Range, bound);
        } else if dx.abs() > jump {
            raise(s, i, Fault::Jump, jump);
        } else if s.travelled[i].abs() > freeze {
            raise(s, i, Fault::Frozen, freeze);
        }
    }
    for (c, unexplained) in unexplained.into_iter().enumerate() {
        let (i, kind) = (4 + c, c % 2);
        if !measured {
            // The velocity inputs are not read.
            continue;
        }
        let (xi, dv, since) = (x[i], x[i] - s.previous[i], held(th, t - s.changed_at[i]));
        if dv != 0.0 {
            s.changed_at[i] = t;
        }
        if xi.is_finite() {
            s.filtered[c] += gain * (xi - s.filtered[c]);
        }
        s.jumps[c] *= th.jump_decay;
        let step = sup.acceleration[kind] * since + th.velocity_counts[c];
        if dv.abs() > step {
            s.jumps[c] += 1.0;
        }
        let consistency = th.consistency[c];
        if !valid[i] || !xi.is_finite() {
            raise(s, i, Fault::Missing, 0.0);
        } else if xi.abs() > sup.speed[kind] {
            raise(s, i, Fault::Range, sup.speed[kind]);
        } else if s.jumps[c] > DIFFERENCED_JUMPS {
            raise(s, i, Fault::Differenced, step);
        } else if s.faults[c] == Fault::None && (s.filtered[c] - s.differenced[c]).abs() > consistency {
            match unexplained {
                Some(bound) => raise(s, c, Fault::Jump, bound),
                None => raise(s, i, Fault::Inconsistent, consistency),
            }
        }
    }
    let mass = x[MASS];
    let (lo, hi) = th.mass;
    let mass_jump = sup.mass_jump * s.previous[MASS].abs();
    if !valid[MASS] || !mass.is_finite() {
        raise(s, MASS, Fault::Missing, 0.0);
    } else if !(lo..=hi).contains(&mass) {
        raise(s, MASS, Fault::Range, if mass < lo { lo } else { hi });
    } else if (mass - s.previous[MASS]).abs() > mass_jump {
        raise(s, MASS, Fault::Jump, mass_jump);
    }
    s.previous = x;
    if !s.any() {
        // No reading is faulty, so every one is trusted as it is (what `predict` gives then).
        s.trusted = x;
        return *m;
    }
    predict(cfg, s, &x, &was, law_velocity);
    for i in (0..SIGNALS).filter(|&i| was[i] == Fault::None && s.faults[i] != Fault::None) {
        if i != MASS {
            s.safe_stop = true;
        }
        if let Some(log) = log {
            crate::tick::envelope::run::warn(
                log,
                format_args!(
                    "supervision: at t = {t} s the reading {} = {} {} is {} (threshold {} {}); it is replaced by its prediction {} {}{}",
                    NAMES[i],
                    x[i],
                    UNITS[i],
                    s.faults[i].what(),
                    threshold[i],
                    UNITS[i],
                    s.trusted[i],
                    UNITS[i],
                    if i == MASS { ", the gains stay at the last trusted mass" } else { "; safe stop" }
                ),
            );
        }
    }
    let mut out = *m;
    out.q.copy_from_slice(&s.trusted[..4]);
    if measured {
        out.qd.copy_from_slice(&s.trusted[4..8]);
    }
    out.op.m_L = s.trusted[MASS];
    out
}

/// The mass range outside which a reading is no mass ([`Fault::Range`]).
fn mass_range(cfg: &Config) -> (f64, f64) {
    (0.5 * cfg.mass.min, 2.0 * cfg.mass.max)
}

/// The measurement the law starts from: a load mass that is no mass (a dead load cell's 0,
/// which leaves the models singular) is taken at the gain table's nearest edge, and the
/// first tick flags it; the checks off, as it is.
pub fn startable(cfg: &Config, m: &Measurement) -> Measurement {
    let (lo, hi) = mass_range(cfg);
    match cfg.supervision.enabled && !(lo..=hi).contains(&m.op.m_L) {
        true => Measurement {
            op: crate::model::OperatingPoint { m_L: m.op.m_L.clamp(cfg.mass.min, cfg.mass.max), ..m.op },
            ..*m
        },
        false => *m,
    }
}

/// The time a reading may have been held unchanged by a master that steps slower than the
/// controller, which then changes it at one tick by what it moved over the step: the time
/// since its last change, but at most [`LONGEST_HOLD`] or four periods (a reading that has
/// stood still at rest for a second and then jumps by a metre is a fault, not a long step).
fn held(th: &Thresholds, since: f64) -> f64 {
    since.min(th.longest_hold)
}

/// The longest communication step (s) over which a master may hold the measurements.
pub const LONGEST_HOLD: f64 = 0.02;

/// More velocity changes beyond the drives than this within about a second: differenced.
const DIFFERENCED_JUMPS: f64 = 10.0;

/// The trusted values after this tick's readings `x`: a good reading itself, a faulty one
/// its prediction (`was`: the faults before this tick).
fn predict(
    cfg: &Config,
    s: &mut SupervisionState,
    x: &[f64; SIGNALS],
    was: &[Fault; SIGNALS],
    law_velocity: &[f64; 4],
) {
    let dt = cfg.period;
    let measured = !crate::tick::supervision::velocities_estimated(cfg, s);
    let velocity = |s: &SupervisionState, c: usize| {
        if !measured {
            law_velocity[c]
        } else if s.faults[4 + c] == Fault::None {
            x[4 + c]
        } else if s.faults[c] == Fault::None {
            s.differenced[c]
        } else {
            law_velocity[c]
        }
    };
    for c in 0..4 {
        s.trusted[c] = match (was[c], s.faults[c]) {
            (_, Fault::None) => x[c],
            // Frozen: it has moved by what the velocity carried it since the last change.
            (Fault::None, Fault::Frozen) => s.trusted[c] + s.travelled[c],
            _ => s.trusted[c] + velocity(s, c) * dt,
        };
    }
    for c in 0..4 {
        s.trusted[4 + c] = if s.faults[4 + c] == Fault::None { x[4 + c] } else { velocity(s, c) };
    }
    if s.faults[MASS] == Fault::None {
        s.trusted[MASS] = x[MASS];
    }
}
