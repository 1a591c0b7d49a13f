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

/// Reference states a full candidate evaluates: its start and the SAMPLES after it.
pub const CANDIDATE_SAMPLES: usize = SAMPLES + 1;

/// The order the samples j (at t + horizon·j/SAMPLES) are checked in: the start, then coarse
/// to fine (1…63 bit-reversed: 32, 16, 48, 8, 40, …), then the end, so that a candidate
/// beyond its cutoff shows it after a few samples wherever its peak lies. The same samples
/// as in time order, so the same maximum.
const ORDER: [usize; CANDIDATE_SAMPLES] = {
    assert!(SAMPLES == 64, "the bit reversal is of 6 bits");
    let mut order = [0; CANDIDATE_SAMPLES];
    let mut i = 1;
    while i < SAMPLES {
        order[i] = ((i as u8).reverse_bits() >> 2) as usize;
        i += 1;
    }
    order[SAMPLES] = SAMPLES;
    order
};

/// The ladder of durations: the first FINE_RUNGS rungs each RUNG_FACTOR times the last, then
/// COARSE_RUNG_FACTOR times (up to MAX_TRANSITION_TIME, at most RUNGS rungs in all): a
/// duration beyond 5.96 times the requested one is found in a few coarse rungs instead of
/// dozens of fine ones, and the bisection after refines it.
pub(super) const RUNGS: usize = 20;

pub(super) const FINE_RUNGS: usize = 8;

pub(super) const RUNG_FACTOR: f64 = 1.25;

pub(super) const COARSE_RUNG_FACTOR: f64 = 8.0;

/// Bisection steps between the last infeasible and the first feasible rung.
pub(super) const BISECTIONS: usize = 12;

/// The most candidates one axis's search evaluates: the requested duration, the rungs, the
/// bisection.
pub const MAX_CANDIDATES: usize = 1 + RUNGS + BISECTIONS;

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
#[cfg(test)]
pub(super) fn worst(cfg: &Config, m: &Measurement, refs: &[Reference; 2], t: f64, horizon: f64) -> f64 {
    let c = crate::tick::feedforward::flat::Coefficients::of(&cfg.model, &m.op);
    worst_beyond(cfg, &c, &m.op, refs, None, t, horizon, f64::INFINITY).0
}

/// [`worst`], stopped as soon as it exceeds `cutoff` (a value beyond the cutoff is then
/// returned: the samples after it could only raise it), with the number of reference states
/// evaluated. Same samples in the same order: below the cutoff, the same number. With the
/// hoist's planned rope length `rope`, the reference states are the varying-rope flat
/// inverse's along it (what the feedforward will be), else the constant-rope ones at `op`.
#[allow(clippy::too_many_arguments)]
fn worst_beyond(
    cfg: &Config,
    c: &crate::tick::feedforward::flat::Coefficients,
    op: &OperatingPoint,
    refs: &[Reference; 2],
    rope: Option<&Reference>,
    t: f64,
    horizon: f64,
    cutoff: f64,
) -> (f64, usize) {
    let at = |time: f64| {
        let (wy, wphi) = (refs[0].evaluate(time), refs[1].evaluate(time));
        let r = match rope {
            Some(l) => crate::tick::feedforward::reference_state_hoisting(cfg, c, &wy, &wphi, &l.evaluate(time), None),
            None => crate::tick::feedforward::reference_state_with(cfg, c, &wy, &wphi, None),
        };
        usage(cfg, op, &r, wphi[0])
    };
    let start = at(t);
    let mut worst = 0.0f64;
    for (n, &j) in ORDER.iter().enumerate() {
        // The first sample is the start itself (t + horizon·0 = t).
        let u = if j == 0 { start } else { at(t + horizon * j as f64 / SAMPLES as f64) };
        for (x, x0) in u.iter().zip(start) {
            // Beyond the envelope at the start already: a little worse than there at most.
            worst = worst.max(if x0 > 1.0 { x / (START_TOLERANCE * x0) } else { *x });
        }
        if worst > cutoff {
            return (worst, n + 1);
        }
    }
    (worst, CANDIDATE_SAMPLES)
}

/// What one axis's search plans: from `from` (value and derivatives at `t`) to rest at
/// `target`, at least `requested` long, with the other axis's reference as in `refs`, at the
/// operating point `op` (with its flat coefficients `c`), along the hoist's planned rope
/// length `rope` when it hoists with the varying-rope feedforward.
#[derive(Clone, Copy)]
pub struct Problem<'a> {
    pub cfg: &'a Config,
    pub c: &'a crate::tick::feedforward::flat::Coefficients,
    pub op: &'a OperatingPoint,
    pub refs: &'a [Reference; 2],
    pub axis: usize,
    pub t: f64,
    pub from: Derivatives,
    pub target: f64,
    pub requested: f64,
    pub rope: Option<&'a Reference>,
}

impl Problem<'_> {
    fn reference(&self, duration: f64) -> Option<Reference> {
        Reference::planned(self.t, &self.from, self.target, duration)
    }

    /// The use of the envelope by the candidate of `duration` (beyond `cutoff`: some value
    /// beyond it), charged to `work`; None if no transition of that duration exists.
    fn candidate(&self, duration: f64, cutoff: f64, work: &mut Work) -> Option<f64> {
        let r = self.reference(duration)?;
        let mut both = *self.refs;
        both[self.axis] = r;
        let horizon = (self.t + duration).max(self.refs[1 - self.axis].end(self.t)) - self.t;
        let (w, samples) = worst_beyond(self.cfg, self.c, self.op, &both, self.rope, self.t, horizon, cutoff);
        work.charge(samples);
        Some(w)
    }
}

/// The work a tick may spend on searches, in reference states evaluated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Work {
    pub left: usize,
    /// Reference states evaluated so far (a count, for the tests and the benchmark).
    pub done: usize,
    /// Candidates evaluated so far.
    pub candidates: usize,
}

impl Work {
    pub fn new(budget: usize) -> Work {
        Work { left: budget, done: 0, candidates: 0 }
    }

    fn charge(&mut self, samples: usize) {
        self.left = self.left.saturating_sub(samples);
        self.done += samples;
        self.candidates += 1;
    }

    /// Room for one more candidate, whatever it costs.
    fn room(&self) -> bool {
        self.left >= CANDIDATE_SAMPLES
    }
}

/// The phases of a [`Search`] (as numbers: they are part of the saved state).
pub mod phase {
    /// The requested duration is checked.
    pub const REQUESTED: u64 = 0;
    /// Rungs of longer durations, until one is feasible.
    pub const LADDER: u64 = 1;
    /// Bisection between the last infeasible and the first feasible rung.
    pub const BISECTION: u64 = 2;
    /// Found: `duration`, `lengthened`, `infeasible`; or no transition (`found` false).
    pub const DONE: u64 = 3;
}

/// The search for the shortest transition within the envelope, one candidate per step, so
/// that it can stop when a tick's work is spent and go on in the next: the requested
/// duration, then the ladder of longer ones up to the first feasible rung, then the
/// bisection between it and the rung before. Bounded: at most [`MAX_CANDIDATES`] candidates
/// of [`CANDIDATE_SAMPLES`] reference states each. Plain numbers (part of the saved state).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Search {
    pub phase: u64,
    /// Rungs or bisection steps done in the phase.
    pub steps: u64,
    /// The last infeasible duration, the current rung, the first feasible duration.
    pub lo: f64,
    pub rung: f64,
    pub hi: f64,
    /// The candidate that used least of the envelope so far, by use and duration, and
    /// whether it is a rung (else the requested duration).
    pub best_use: f64,
    pub best_duration: f64,
    pub best_is_rung: bool,
    /// The outcome (phase DONE).
    pub found: bool,
    pub duration: f64,
    pub lengthened: bool,
    pub infeasible: bool,
}

impl Search {
    pub fn done(&self) -> bool {
        self.phase == phase::DONE
    }

    fn finish(&mut self, duration: f64, lengthened: bool, infeasible: bool) {
        (self.phase, self.found, self.duration, self.lengthened, self.infeasible) =
            (phase::DONE, true, duration, lengthened, infeasible);
    }

    fn finish_with_best(&mut self) {
        self.finish(self.best_duration, self.best_is_rung, self.best_is_rung);
    }

    /// Steps while the work allows a candidate; true when the search is done.
    pub fn advance(&mut self, p: &Problem, work: &mut Work) -> bool {
        if !p.cfg.envelope.enabled && !self.done() {
            // The request, however fast.
            self.phase = phase::DONE;
            self.found = p.reference(p.requested).is_some();
            (self.duration, self.lengthened, self.infeasible) = (p.requested, false, false);
        }
        while !self.done() && work.room() {
            self.step(p, work);
        }
        self.done()
    }

    /// One candidate.
    fn step(&mut self, p: &Problem, work: &mut Work) {
        match self.phase {
            phase::REQUESTED => match p.candidate(p.requested, f64::INFINITY, work) {
                None => (self.phase, self.found) = (phase::DONE, false),
                Some(w) if w <= 1.0 => self.finish(p.requested, false, false),
                Some(w) => {
                    (self.best_use, self.best_duration, self.best_is_rung) = (w, p.requested, false);
                    (self.lo, self.rung, self.phase, self.steps) = (p.requested, p.requested, phase::LADDER, 0);
                }
            },
            phase::LADDER => {
                let factor = if (self.steps as usize) < FINE_RUNGS { RUNG_FACTOR } else { COARSE_RUNG_FACTOR };
                self.lo = self.rung;
                self.rung = (self.rung * factor).min(MAX_TRANSITION_TIME);
                self.steps += 1;
                // Beyond both 1 and the least use so far a candidate is neither feasible nor
                // the best: its remaining samples change nothing.
                match p.candidate(self.rung, self.best_use.max(1.0), work) {
                    None => self.finish_with_best(),
                    Some(w) => {
                        if w < self.best_use {
                            (self.best_use, self.best_duration, self.best_is_rung) = (w, self.rung, true);
                        }
                        if w <= 1.0 {
                            (self.hi, self.phase, self.steps) = (self.rung, phase::BISECTION, 0);
                        } else if self.rung >= MAX_TRANSITION_TIME || self.steps as usize >= RUNGS {
                            self.finish_with_best();
                        }
                    }
                }
            }
            phase::BISECTION => {
                let mid = 0.5 * (self.lo + self.hi);
                self.steps += 1;
                match p.candidate(mid, 1.0, work) {
                    Some(w) if w <= 1.0 => self.hi = mid,
                    _ => self.lo = mid,
                }
                if self.steps as usize >= BISECTIONS {
                    self.finish(self.hi, true, false);
                }
            }
            _ => {}
        }
    }

    /// The planned transition of a finished search.
    pub fn plan(&self, p: &Problem) -> Option<Plan> {
        if !self.done() || !self.found {
            return None;
        }
        let reference = p.reference(self.duration)?;
        Some(Plan { reference, duration: self.duration, lengthened: self.lengthened, infeasible: self.infeasible })
    }
}

/// The shortest transition of `axis` from `from` at t to rest at `target`, at least
/// `requested` long, that keeps the envelope with the other axis's reference as it is: the
/// whole [`Search`] at once.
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
    let c = crate::tick::feedforward::flat::Coefficients::of(&cfg.model, &m.op);
    let p = Problem { cfg, c: &c, op: &m.op, refs, axis, t, from: *from, target, requested, rope: None };
    let mut search = Search::default();
    search.advance(&p, &mut Work::new(usize::MAX));
    search.plan(&p)
}
