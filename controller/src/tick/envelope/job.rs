//! A bounded tick's planning: each tick spends at most [`TICK_SAMPLES`] reference states on
//! the searches for new transitions. A search that fits is planned in its tick, as it always
//! was; one that does not becomes a [`Job`]: its transitions start [`JOB_TICKS`] ticks later,
//! from the references as they will be then, the search runs over the ticks in between, and
//! the references continue meanwhile as they are (so nothing jumps when the new ones take
//! over). A job's length is fixed when it is made, so the result does not depend on how the
//! work fell on the ticks.

use crate::config::Config;
use crate::model::OperatingPoint;
use crate::tick::envelope::plan::{Plan, Problem, Search, Work, CANDIDATE_SAMPLES, MAX_CANDIDATES};
use crate::tick::feedforward::flat::Coefficients;
use crate::tick::trajectory::Reference;

/// The reference states a tick may evaluate for its searches: 16 full candidates (their
/// time is in docs/performance.md). Every search of the shipped scenarios fits into it but
/// the one of a 5 m move requested in 10 ms, so that their transitions stay as they were.
pub const TICK_SAMPLES: usize = 16 * CANDIDATE_SAMPLES;

/// The ticks a job has for its searches: enough for both axes' at their longest, since every
/// tick of it evaluates at least TICK_SAMPLES / CANDIDATE_SAMPLES candidates.
pub const JOB_TICKS: usize = (2 * MAX_CANDIDATES).div_ceil(TICK_SAMPLES / CANDIDATE_SAMPLES);

/// The searches of a re-plan that did not fit into its tick (part of the saved state).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Job {
    pub active: bool,
    /// When its transitions start: JOB_TICKS periods after the tick that made it.
    pub start: f64,
    /// The targets it plans to.
    pub targets: [f64; 2],
    /// The operating point it plans at (the one of the tick that made it).
    pub op: OperatingPoint,
    /// The axes it plans, y_L first: the φ_L search sees the new y_L reference.
    pub axes: [bool; 2],
    pub searches: [Search; 2],
}

impl Job {
    pub fn new(cfg: &Config, t: f64, targets: [f64; 2], op: OperatingPoint) -> Job {
        Job { active: true, start: t + JOB_TICKS as f64 * cfg.period, targets, op, ..Default::default() }
    }

    /// Every search of the job is done.
    pub fn searched(&self) -> bool {
        (0..2).all(|axis| !self.axes[axis] || self.searches[axis].done())
    }

    /// The references the search of `axis` plans against: the ones now, with the new y_L
    /// transition in place for the φ_L search.
    fn references(
        &self,
        cfg: &Config,
        c: &Coefficients,
        refs: &[Reference; 2],
        rope: Option<&Reference>,
        axis: usize,
    ) -> [Reference; 2] {
        let mut planned = *refs;
        if axis == 1 && self.axes[0] {
            if let Some(p) = self.plan(cfg, c, refs, &planned, rope, 0) {
                planned[0] = p.reference;
            }
        }
        planned
    }

    /// The problem of `axis`: from the current reference at the job's start, against `others`
    /// (along the hoist's planned rope length `rope`, if any).
    #[allow(clippy::too_many_arguments)]
    fn problem<'a>(
        &self,
        cfg: &'a Config,
        c: &'a Coefficients,
        op: &'a OperatingPoint,
        refs: &[Reference; 2],
        others: &'a [Reference; 2],
        rope: Option<&'a Reference>,
        axis: usize,
    ) -> Problem<'a> {
        let from = refs[axis].evaluate(self.start);
        let target = self.targets[axis];
        Problem {
            cfg,
            c,
            op,
            refs: others,
            axis,
            t: self.start,
            from,
            target,
            requested: cfg.duration(axis, target - from[0]),
            rope,
        }
    }

    /// The finished search's transition of `axis`.
    fn plan(
        &self,
        cfg: &Config,
        c: &Coefficients,
        refs: &[Reference; 2],
        others: &[Reference; 2],
        rope: Option<&Reference>,
        axis: usize,
    ) -> Option<Plan> {
        self.searches[axis].plan(&self.problem(cfg, c, &self.op, refs, others, rope, axis))
    }

    /// Runs the searches with the tick's work.
    pub fn advance(&mut self, cfg: &Config, refs: &[Reference; 2], rope: Option<&Reference>, work: &mut Work) {
        let c = Coefficients::of(&cfg.model, &self.op);
        for axis in 0..2 {
            if !self.axes[axis] || self.searches[axis].done() {
                continue;
            }
            let others = self.references(cfg, &c, refs, rope, axis);
            let op = self.op;
            let p = self.problem(cfg, &c, &op, refs, &others, rope, axis);
            if !self.searches[axis].advance(&p, work) {
                return;
            }
        }
    }

    /// The planned transitions of a searched job, per axis (None: not planned by it, or no
    /// transition found).
    pub fn plans(&self, cfg: &Config, refs: &[Reference; 2], rope: Option<&Reference>) -> [Option<Plan>; 2] {
        let c = Coefficients::of(&cfg.model, &self.op);
        [0, 1].map(|axis| {
            if !self.axes[axis] {
                return None;
            }
            let others = self.references(cfg, &c, refs, rope, axis);
            self.plan(cfg, &c, refs, &others, rope, axis)
        })
    }

    /// Why a restored job cannot be continued, if it cannot.
    pub fn check(&self) -> Result<(), String> {
        if !self.active {
            return if *self == Job::default() { Ok(()) } else { Err("an inactive planning job carries data".into()) };
        }
        if !self.start.is_finite() || self.targets.iter().any(|x| !x.is_finite()) {
            return Err(format!("planning job at t = {} s to {:?}", self.start, self.targets));
        }
        if !(self.op.m_L > 0.0 && self.op.l_R0 > 0.0 && self.op.m_L.is_finite() && self.op.l_R0.is_finite()) {
            return Err(format!("planning job at the operating point {:?}", self.op));
        }
        for s in &self.searches {
            let numbers = [s.lo, s.rung, s.hi, s.best_use, s.best_duration, s.duration];
            if s.phase > crate::tick::envelope::plan::phase::DONE
                || s.steps > MAX_CANDIDATES as u64
                || numbers.iter().any(|x| x.is_nan() || *x < 0.0)
            {
                return Err(format!("planning job search {s:?}"));
            }
        }
        Ok(())
    }
}
