//! The operating envelope (issue 11): what the drives can reach and hold, and transitions
//! that stay within them.
//!
//! - Feasible targets: a held tilt needs the carriage force m_L g sin φ_L (at most
//!   `holding_share` of k_GC·τ_MC,max) and rests at b_C = −s_L tan φ_L (inside the stroke less
//!   its margin); at rest the trolley stands under the load (y_T = y_L less the static offset
//!   of the carriage), inside its travel less its margin. A target beyond is clamped.
//! - Planned transitions: the shortest duration (at least the requested one) whose
//!   feedforward forces stay within `transition_share` of what the holding force leaves of
//!   the limits, and whose y_T,ref, b_C,ref stay inside the travel and stroke, searched at
//!   retarget time only (bounded: a geometric ladder of durations, then bisection, each
//!   candidate checked at a fixed number of samples).
//! - Recovery: a drive saturated longer than `recovery_saturation_time`, or a load error
//!   beyond `recovery_error_*`, re-plans both references from the measured state.
//! - Bumpless start: the references start at rest at the measured load pose.

use nalgebra::{Matrix2, Vector2};

use crate::model::OperatingPoint;
use crate::tick::feedforward::flat::ReferenceState;
use crate::tick::law::{Config, Log, Measurement};
use crate::tick::trajectory::{Derivatives, Reference};
use crate::MAX_TRANSITION_TIME;

/// The envelope's parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    pub enabled: bool,
    /// The trolley travel [y_T,min, y_T,max] and the carriage stroke [b_C,min, b_C,max] (m).
    pub travel: [f64; 2],
    pub stroke: [f64; 2],
    pub travel_margin: f64,
    pub stroke_margin: f64,
    pub holding_share: f64,
    pub transition_share: f64,
    pub recovery_time: f64,
    /// y_L (m) and φ_L (rad) errors that start a recovery.
    pub recovery_error: [f64; 2],
}

impl Limits {
    /// The trolley and carriage ranges the references keep to.
    fn ranges(&self) -> [[f64; 2]; 2] {
        [
            [self.travel[0] + self.travel_margin, self.travel[1] - self.travel_margin],
            [self.stroke[0] + self.stroke_margin, self.stroke[1] - self.stroke_margin],
        ]
    }

    /// Why these limits admit no rest position at 0, if they do not.
    pub fn check(&self) -> Result<(), String> {
        let [t, s] = self.ranges();
        if t[0] >= t[1] {
            return Err(format!(
                "travel_margin = {} leaves nothing of the trolley travel [{}, {}] m",
                self.travel_margin, self.travel[0], self.travel[1]
            ));
        }
        if s[0] >= 0.0 || s[1] <= 0.0 {
            return Err(format!(
                "the carriage stroke [{}, {}] m less stroke_margin = {} m must contain b_C = 0",
                self.stroke[0], self.stroke[1], self.stroke_margin
            ));
        }
        Ok(())
    }
}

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
}

/// The load position y_L and angle φ_L from the measurement by the nonlinear geometry, and
/// their velocities.
pub fn measured_load(m: &Measurement, s_l: f64) -> [[f64; 2]; 2] {
    measured_load_with(m, s_l, &AngleTrig::of(m))
}

/// sin and cos of the measured angles φ_R and φ_L, computed once per tick for every use.
#[derive(Clone, Copy, Debug)]
pub struct AngleTrig {
    pub rope: (f64, f64),
    pub load: (f64, f64),
}

impl AngleTrig {
    pub fn of(m: &Measurement) -> AngleTrig {
        AngleTrig { rope: m.q[1].sin_cos(), load: m.q[3].sin_cos() }
    }
}

/// [`measured_load`] with the angles' sin and cos already known.
pub fn measured_load_with(m: &Measurement, s_l: f64, trig: &AngleTrig) -> [[f64; 2]; 2] {
    let ([y_t, _, b_c, phi_l], [v_t, w_r, v_c, w_l]) = (m.q, m.qd);
    let l = m.op.l_R0;
    let ((sin_r, cos_r), (sin_l, cos_l)) = (trig.rope, trig.load);
    let y = y_t + l * sin_r + b_c * cos_l + s_l * sin_l;
    let v = v_t + l * cos_r * w_r + v_c * cos_l - b_c * sin_l * w_l + s_l * cos_l * w_l;
    [[y, v], [phi_l, w_l]]
}

/// The measured load as reference derivatives: position and angle with their rates, and,
/// when the load swings, the swing of its slow pendulum mode in the higher derivatives, so
/// that a reference starting there carries the swing and the feedback does not answer it at
/// the torque limits.
///
/// With the drives held (ÿ_T = b̈_C = 0), the linear model (1)–(5) leaves the pendulum
/// p = [φ_R, ψ], ψ = φ_L − φ_L,eq the load's tilt from its equilibrium at the measured
/// carriage (b_C = b_static(φ_L,eq)), with M_p p̈ + K_p p = 0, M_p = [[m l², m l s], [m l s,
/// m s² + J_Lx]], K_p = diag(m g l, m g s). Its slow mode (ω_s ≈ √(g/(l+s)), ψ ≈ 1.09 φ_R at
/// the fig8 point) is the load's swing; the fast one (≈ 5 rad/s there) a tilt of the load
/// against its rope. The slow mode's part of the measured p and ṗ gives, by the flat
/// relations read backwards, ÿ_L = −g φ_R, φ̈_L = ψ̈ = −ω_s² ψ and their derivatives: for a
/// load swinging in that mode the reference state is the measured one, the drives at rest
/// (measured: a 3° swing caught with no saturation, where the references at rest rode the
/// trolley's limit for 1.47 s).
///
/// A load tilted against its rope (the fast mode excited as much as the slow one) gets
/// rates only, as before: tried, a reference carrying only the slow part then leaves the
/// fast tilt to a carriage that answers it at its limits, and the load latched on the
/// stroke. The swing's share fades from 1 to 0 as the fast mode's amplitude grows from
/// [`FAST_MODE_SHARE`] to twice that of the slow one's.
pub fn measured_derivatives(cfg: &Config, m: &Measurement) -> [Derivatives; 2] {
    let [[y, v], [phi, w]] = measured_load(m, cfg.model.s_L);
    let Some(slow) = slow_swing(cfg, m).filter(|_| cfg.catch_swing) else {
        return [[y, v, 0.0, 0.0, 0.0], [phi, w, 0.0, 0.0, 0.0]];
    };
    let g = cfg.model.g;
    let w2 = slow.omega * slow.omega;
    let [[phi_r, psi], [w_r, w_psi]] = slow.part.map(|x| x.map(|x| slow.share * x));
    [[y, v, -g * phi_r, -g * w_r, g * w2 * phi_r], [phi, w, -w2 * psi, -w2 * w_psi, w2 * w2 * psi]]
}

/// Up to this ratio of the fast mode's amplitude to the slow one's, a swing is carried whole
/// by the reference; from twice it, not at all.
pub const FAST_MODE_SHARE: f64 = 0.15;

/// The slow pendulum mode's part of the measured swing.
struct SlowSwing {
    omega: f64,
    /// [[φ_R, ψ], [φ̇_R, ψ̇]] of the slow mode.
    part: [[f64; 2]; 2],
    /// How much of it the reference carries (0…1).
    share: f64,
}

fn slow_swing(cfg: &Config, m: &Measurement) -> Option<SlowSwing> {
    let p = &cfg.model;
    let (ml, l, s, g) = (m.op.m_L, m.op.l_R0, p.s_L, p.g);
    let ([_, phi_r, b_c, phi_l], [_, w_r, v_c, w_l]) = (m.q, m.qd);
    // The tilt from the equilibrium at the measured carriage, by the statics the
    // feedforward uses (b = −s tan φ or −s φ): a held tilt does not swing.
    let (psi, w_psi) = match (s > 0.0, cfg.exact_static_feedforward) {
        (false, _) => return None,
        (true, true) => {
            let r = b_c / s;
            (phi_l + r.atan(), w_l + v_c / s / (1.0 + r * r))
        }
        (true, false) => (phi_l + b_c / s, w_l + v_c / s),
    };
    if [phi_r, psi, w_r, w_psi].iter().all(|x| *x == 0.0) {
        return None;
    }
    let mp = Matrix2::new(ml * l * l, ml * l * s, ml * l * s, ml * s * s + p.J_Lx);
    let kp = Matrix2::new(ml * g * l, 0.0, 0.0, ml * g * s);
    // M⁻¹K of a 2 × 2 pendulum has real positive eigenvalues; the smaller is the swing's.
    let a = mp.try_inverse()? * kp;
    let (tr, det) = (a.trace(), a.determinant());
    let disc = (0.25 * tr * tr - det).max(0.0).sqrt();
    let (slow, fast) = (0.5 * tr - disc, 0.5 * tr + disc);
    if !(slow > 0.0 && fast > slow) {
        return None;
    }
    // Unit eigenvectors (a₀₁ = m l s (…) ≠ 0 for s > 0); p = V c.
    let mode = |lambda: f64| Vector2::new(a[(0, 1)], lambda - a[(0, 0)]).normalize();
    let (v_slow, v_fast) = (mode(slow), mode(fast));
    let vinv = Matrix2::from_columns(&[v_slow, v_fast]).try_inverse()?;
    let (c, cd) = (vinv * Vector2::new(phi_r, psi), vinv * Vector2::new(w_r, w_psi));
    let (omega, omega_fast) = (slow.sqrt(), fast.sqrt());
    let amplitude = [c[0].hypot(cd[0] / omega), c[1].hypot(cd[1] / omega_fast)];
    let ratio = amplitude[1] / amplitude[0].max(f64::MIN_POSITIVE);
    let share = ((2.0 * FAST_MODE_SHARE - ratio) / FAST_MODE_SHARE).clamp(0.0, 1.0);
    let (ps, vs) = (v_slow * c[0], v_slow * cd[0]);
    let part = [[ps[0], ps[1]], [vs[0], vs[1]]];
    (share > 0.0 && part.iter().flatten().all(|x| x.is_finite())).then_some(SlowSwing { omega, part, share })
}

/// The static carriage position and holding force of a tilt held at φ_L, as the
/// feedforward computes them (exact or linear statics).
fn statics(cfg: &Config, m_l: f64, phi: f64) -> (f64, f64) {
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
fn usage(cfg: &Config, op: &OperatingPoint, r: &ReferenceState, phi: f64) -> [f64; 4] {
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
const START_TOLERANCE: f64 = 1.05;
/// Samples of a candidate transition checked against the envelope.
const SAMPLES: usize = 64;
/// The ladder of durations: each 1.25 times the last, at most this many rungs.
const RUNGS: usize = 64;
const RUNG_FACTOR: f64 = 1.25;
/// Bisection steps between the last infeasible and the first feasible rung.
const BISECTIONS: usize = 12;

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
fn worst(cfg: &Config, m: &Measurement, refs: &[Reference; 2], t: f64, horizon: f64) -> f64 {
    let at = |time: f64| {
        let (wy, wphi) = (refs[0].evaluate(time), refs[1].evaluate(time));
        usage(cfg, &m.op, &crate::tick::law::reference_state(cfg, m, &wy, &wphi), wphi[0])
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

fn warn(log: &dyn Log, args: std::fmt::Arguments) {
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

/// Starts a planned transition of `axis` from `from`, reporting a lengthened duration.
#[allow(clippy::too_many_arguments)]
fn start_transition(
    cfg: &Config,
    m: &Measurement,
    refs: &mut [Reference; 2],
    env: &mut EnvelopeState,
    axis: usize,
    t: f64,
    from: &Derivatives,
    target: f64,
    log: Option<&dyn Log>,
) {
    let requested = cfg.duration(axis, target - from[0]);
    let Some(p) = plan(cfg, m, refs, axis, t, from, target, requested) else { return };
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

/// Before a tick's control law: the feasible targets, transitions towards them, and a
/// recovery from the measured state when the loop has lost its reference. `load` is the
/// measured load ([`measured_load`]) of `m`.
#[allow(clippy::too_many_arguments)]
pub fn prepare(
    cfg: &Config,
    m: &Measurement,
    feasible: &std::cell::Cell<Option<([u64; 2], [f64; 2])>>,
    refs: &mut [Reference; 2],
    env: &mut EnvelopeState,
    integral: &mut [f64; 2],
    t: f64,
    load: &[[f64; 2]; 2],
    log: Option<&dyn Log>,
) {
    env.pending_start = false;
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
    for axis in 0..2 {
        // A clamp that follows a noisy m_L measurement would re-plan at every tick.
        let follows = env.limited[axis] && (targets[axis] - refs[axis].target()).abs() <= CLAMP_DEADBAND;
        if targets[axis] != refs[axis].target() && !follows {
            let from = refs[axis].evaluate(t);
            start_transition(cfg, m, refs, env, axis, t, &from, targets[axis], log);
        }
    }
    if !cfg.envelope.enabled {
        return;
    }
    if env.recovering && !refs.iter().any(|r| r.moving(t)) {
        env.recovering = false;
    }
    let error = [load[0][0] - refs[0].value(t), load[1][0] - refs[1].value(t)];
    let lost = error.iter().zip(cfg.envelope.recovery_error).any(|(e, max)| e.abs() > max);
    if env.saturated_time < cfg.envelope.recovery_time && !lost {
        return;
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
    for axis in 0..2 {
        start_transition(cfg, m, refs, env, axis, t, &from[axis], targets[axis], None);
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tick::law::Controller;
    use crate::interfaces::variables::*;
    use fmu::Values;
    use std::cell::RefCell;

    /// [`prepare`] at time t with no memoised targets, no integrators and the measured load of m.
    fn prepare_at(cfg: &Config, m: &Measurement, refs: &mut [Reference; 2], env: &mut EnvelopeState, t: f64) {
        prepare(cfg, m, &Default::default(), refs, env, &mut [0.0; 2], t, &measured_load(m, cfg.model.s_L), None);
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
        let r = crate::tick::law::reference_state(cfg, m, &wy, &wphi);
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
        // The measured positions as they come (no encoder filter smoothing the jump below).
        let cfg = config(|v| v.set_real(ENCODER_FILTER_TIME, 0.0));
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
}
