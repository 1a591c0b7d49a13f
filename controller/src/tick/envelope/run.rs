//! The envelope's part of a tick: before the law (targets, transitions, recovery), after it
//! (saturation time), and the references' start.

use crate::config::{Config, Log, Measurement};
use crate::tick::envelope::job::{Job, TICK_SAMPLES};
use crate::tick::envelope::measured::*;
use crate::tick::envelope::plan::*;
use crate::tick::feedforward::flat::Coefficients;
use crate::tick::trajectory::{Derivatives, Reference};

/// What the envelope keeps between ticks (part of the FMU state).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EnvelopeState {
    /// The target inputs last seen: a new one may be warned about again.
    pub requested: [f64; 2],
    /// A clamp of the current requested target was reported.
    pub warned: [bool; 2],
    /// The requested target is beyond the envelope (clamped).
    pub limited: [bool; 2],
    /// Duration of the last planned transition per axis (0 before the first).
    pub planned_duration: [f64; 2],
    /// A recovery transition is under way.
    pub recovering: bool,
    /// How long a drive has been saturated without a break (s).
    pub saturated_time: f64,
    /// The law was started and has not ticked yet.
    pub pending_start: bool,
    /// The measured load pose [y_L, φ_L] the references started from.
    pub start_pose: [f64; 2],
    /// A re-plan whose searches run over the next ticks ([`Job`]).
    pub job: Job,
}

/// Room for the longest warning; a longer one is cut.
const WARNING_BYTES: usize = 480;

/// A warning formatted on the stack: a tick that warns allocates nothing either.
struct Text {
    bytes: [u8; WARNING_BYTES],
    len: usize,
}

impl std::fmt::Write for Text {
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        let mut n = s.len().min(WARNING_BYTES - self.len);
        while !s.is_char_boundary(n) {
            n -= 1;
        }
        self.bytes[self.len..self.len + n].copy_from_slice(&s.as_bytes()[..n]);
        self.len += n;
        Ok(())
    }
}

pub(crate) fn warn(log: &dyn Log, args: std::fmt::Arguments) {
    let mut t = Text { bytes: [0; WARNING_BYTES], len: 0 };
    let _ = std::fmt::write(&mut t, args);
    log.warn(std::str::from_utf8(&t.bytes[..t.len]).unwrap_or("envelope warning"));
}

/// Why a recovery starts, for its warning.
struct Reason {
    lost: bool,
    error: [f64; 2],
    saturated: f64,
}

impl std::fmt::Display for Reason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.lost {
            write!(f, "the load is {:.4} m / {:.4} rad off its reference", self.error[0], self.error[1])
        } else {
            write!(f, "a drive has been saturated for {:.3} s", self.saturated)
        }
    }
}

/// How far a clamped target may move (m or rad) before the reference follows it.
const CLAMP_DEADBAND: f64 = 1e-4;

const AXES: [&str; 2] = ["y_L", "phi_L"];

const UNITS: [&str; 2] = ["m", "rad"];

/// Puts a planned transition of `axis` in place, reporting a lengthened duration.
#[allow(clippy::too_many_arguments)]
fn install(
    refs: &mut [Reference; 2],
    env: &mut EnvelopeState,
    axis: usize,
    t: f64,
    requested: f64,
    target: f64,
    p: Plan,
    log: Option<&dyn Log>,
) {
    refs[axis] = p.reference;
    env.planned_duration[axis] = p.duration;
    if let (true, Some(log)) = (p.lengthened, log) {
        warn(
            log,
            format_args!(
                "the {} transition to {target} {} at t = {t} s takes {:.3} s instead of {requested} s{}",
                AXES[axis],
                UNITS[axis],
                p.duration,
                if p.infeasible {
                    ": no duration keeps its feedforward within the drives and the stroke (the least demanding one is used)"
                } else {
                    ", so that its feedforward stays within transition_share of the torque limits and inside the travel and stroke"
                }
            ),
        );
    }
}

/// Plans a transition of `axis` from `from` at t to `target`: in this tick if its search
/// fits into the tick's work, else in a job (made here if there is none yet) that starts it
/// later from the reference as it is then.
#[allow(clippy::too_many_arguments)]
fn start_transition(
    cfg: &Config,
    m: &Measurement,
    refs: &mut [Reference; 2],
    env: &mut EnvelopeState,
    work: &mut Work,
    axis: usize,
    t: f64,
    from: &Derivatives,
    targets: [f64; 2],
    rope: Option<&Reference>,
    log: Option<&dyn Log>,
) {
    if !env.job.active {
        let target = targets[axis];
        let requested = cfg.duration(axis, target - from[0]);
        let c = Coefficients::of(&cfg.model, &m.op);
        let p = Problem { cfg, c: &c, op: &m.op, refs, axis, t, from: *from, target, requested, rope };
        let mut search = Search::default();
        if search.advance(&p, work) {
            if let Some(plan) = search.plan(&p) {
                install(refs, env, axis, t, requested, target, plan, log);
            }
            return;
        }
        env.job = Job::new(cfg, t, targets, m.op);
    }
    env.job.axes[axis] = true;
}

/// A job's part of the tick: its searches with the tick's work, and at its start its
/// transitions in place of the references.
fn run_job(
    cfg: &Config,
    refs: &mut [Reference; 2],
    env: &mut EnvelopeState,
    work: &mut Work,
    t: f64,
    rope: Option<&Reference>,
    log: Option<&dyn Log>,
) {
    let job = &mut env.job;
    job.advance(cfg, refs, rope, work);
    // Tick times and the start may differ by rounding.
    if !job.searched() || t < job.start - 0.5 * cfg.period {
        return;
    }
    let job = std::mem::take(&mut env.job);
    let plans = job.plans(cfg, refs, rope);
    for (axis, plan) in plans.into_iter().enumerate() {
        if let Some(p) = plan {
            let from = refs[axis].evaluate(job.start);
            let requested = cfg.duration(axis, job.targets[axis] - from[0]);
            install(refs, env, axis, job.start, requested, job.targets[axis], p, log);
        }
    }
}

/// Before a tick's control law: the feasible targets, transitions towards them, and a
/// recovery from the measured state when the loop has lost its reference. `load` is the
/// measured load ([`measured_load`]) of `m`. Returns the references evaluated at t when it
/// evaluated them for the recovery check and did not re-plan them after (the law's, then).
/// `rope`: the hoist's planned rope length, which transitions are planned along (None: the
/// constant-rope relations at the measured rope length).
#[allow(clippy::too_many_arguments)]
pub fn prepare(
    cfg: &Config,
    m: &Measurement,
    feasible: &std::cell::Cell<Option<([u64; 2], [f64; 2])>>,
    refs: &mut [Reference; 2],
    env: &mut EnvelopeState,
    work: &mut Work,
    integral: &mut [f64; 2],
    t: f64,
    load: &[[f64; 2]; 2],
    rope: Option<&Reference>,
    log: Option<&dyn Log>,
) -> Option<[Derivatives; 2]> {
    env.pending_start = false;
    *work = Work::new(TICK_SAMPLES);
    if env.job.active {
        run_job(cfg, refs, env, work, t, rope, log);
    }
    let targets = if cfg.envelope.enabled {
        let key = m.targets.map(f64::to_bits);
        match feasible.get() {
            Some((k, targets)) if k == key => targets,
            _ => {
                let targets = feasible_targets(cfg, &m.op, m.targets);
                feasible.set(Some((key, targets)));
                targets
            }
        }
    } else {
        m.targets
    };
    for axis in 0..2 {
        if m.targets[axis].to_bits() != env.requested[axis].to_bits() {
            env.requested[axis] = m.targets[axis];
            env.warned[axis] = false;
        }
        env.limited[axis] = targets[axis] != m.targets[axis];
        if env.limited[axis] && !env.warned[axis] {
            env.warned[axis] = true;
            if let Some(log) = log {
                warn(log, format_args!(
                    "{}_target = {} {} is beyond what the drives can reach and hold at m_L = {} kg (holding_share, travel, stroke): the reference goes to {} {}",
                    AXES[axis], m.targets[axis], UNITS[axis], m.op.m_L, targets[axis], UNITS[axis]
                ));
            }
        }
    }
    // While a job runs, the references keep their targets until it ends; one made for
    // y_L here plans φ_L too.
    let job_running = env.job.active;
    for axis in (0..2).filter(|_| !job_running) {
        // A clamp that follows a noisy m_L measurement would re-plan at every tick.
        let follows = env.limited[axis] && (targets[axis] - refs[axis].target()).abs() <= CLAMP_DEADBAND;
        if targets[axis] != refs[axis].target() && !follows {
            let from = refs[axis].evaluate(t);
            start_transition(cfg, m, refs, env, work, axis, t, &from, targets, rope, log);
        }
    }
    if !cfg.envelope.enabled {
        return None;
    }
    if env.recovering && !env.job.active && !refs.iter().any(|r| r.moving(t)) {
        env.recovering = false;
    }
    // The whole evaluation (its value is the same number as `value`'s): the law needs it.
    let w = [refs[0].evaluate(t), refs[1].evaluate(t)];
    let error = [load[0][0] - w[0][0], load[1][0] - w[1][0]];
    let lost = error.iter().zip(cfg.envelope.recovery_error).any(|(e, max)| e.abs() > max);
    if env.saturated_time < cfg.envelope.recovery_time && !lost {
        return Some(w);
    }
    // The load from where it is, as it moves, to rest at the targets; the integrators
    // start again (what they held belonged to the lost reference).
    if !env.recovering {
        if let Some(log) = log {
            warn(log, format_args!(
                "at t = {t} s {}: the references are re-planned from the measured load (y_L = {:.4} m, phi_L = {:.4} rad) to the targets",
                Reason { lost, error, saturated: env.saturated_time },
                load[0][0],
                load[1][0]
            ));
        }
    }
    env.recovering = true;
    env.saturated_time = 0.0;
    *integral = [0.0; 2];
    let from = measured_derivatives(cfg, m);
    *refs = [0, 1].map(|axis| starting_at(cfg, axis, t, &from[axis]));
    // A job planned from the lost references is dropped.
    env.job = Job::default();
    for (axis, from) in from.iter().enumerate() {
        start_transition(cfg, m, refs, env, work, axis, t, from, targets, rope, None);
    }
    None
}

/// After a tick: how long a drive has been saturated.
pub fn finish(cfg: &Config, env: &mut EnvelopeState, saturated: [bool; 2]) {
    env.saturated_time = if saturated.contains(&true) { env.saturated_time + cfg.period } else { 0.0 };
}

/// A reference whose value and derivatives at t are `d`: at rest there when the load rests,
/// else a transition from d to rest at d's position, which carries the measured motion until
/// the next retarget plans from it.
pub fn starting_at(cfg: &Config, axis: usize, t: f64, d: &Derivatives) -> Reference {
    if d[1..].iter().all(|x| *x == 0.0) {
        return Reference::at_rest(d[0]);
    }
    Reference::planned(t, d, d[0], cfg.duration(axis, 0.0)).unwrap_or(Reference::at_rest(d[0]))
}

/// Where the references start: at the measured load with its motion (bumpless start), or at
/// rest at the targets.
pub fn start_references(cfg: &Config, m: &Measurement, t0: f64) -> [Reference; 2] {
    if cfg.bumpless_start {
        {
            let from = measured_derivatives(cfg, m);
            [0, 1].map(|axis| starting_at(cfg, axis, t0, &from[axis]))
        }
    } else {
        m.targets.map(Reference::at_rest)
    }
}

/// The pose the references start from (to see whether the first tick's measurement differs).
pub fn start_pose(cfg: &Config, m: &Measurement) -> [f64; 2] {
    if cfg.bumpless_start {
        // The pose alone: the swing's decomposition is not needed for it.
        let [[y, _], [phi, _]] = measured_load(m, cfg.model.s_L);
        [y, phi]
    } else {
        m.targets
    }
}

/// At the first tick: the measurement the start saw was not the first one (an FMU master
/// that sets the inputs only before the first step), so the start is redone from this one.
pub fn restart_needed(cfg: &Config, env: &EnvelopeState, m: &Measurement) -> bool {
    env.pending_start && cfg.bumpless_start && start_pose(cfg, m).map(f64::to_bits) != env.start_pose.map(f64::to_bits)
}
