//! Standstill: once the load rests, the holding brakes take over from the feedback.
//!
//! Holding every axis at rest by feedback alone, against stiction and encoder counts, makes
//! the hold hunt; a real crane closes its brakes instead. The phases, and what the torque is
//! (τ_law: the law's torque; σ: the share of it applied):
//!
//! | phase     | brakes | law        | torque          | ends when                                   |
//! |-----------|--------|------------|-----------------|---------------------------------------------|
//! | moving    | open   | ticks      | τ_law           | at rest within the tolerances for `time`    |
//! | closing   | close  | ticks      | τ_law           | the brakes have had their closing time      |
//! | ramp down | closed | held       | σ τ_law, σ ↓ 0  | σ = 0 over `ramp_time`                       |
//! | rest      | closed | held       | 0               | a release (below)                           |
//! | ramp up   | closed | held       | σ τ_hold, σ ↑ 1 | σ = 1: the torque that holds the load       |
//! | opening   | open   | ticks      | σ τ_law + (1 − σ) τ_pre, σ = 1 − e ↑ 1 | the brakes' opening time |
//!
//! A release — a new target or a retarget, the sway beyond `release_sway`, the load angle
//! off its target by more than the angle tolerance, an operating point that changed, or a
//! drive that moved while held (a brake that slips) — leaves closing for opening at once
//! (the law's torque is still applied), ramp down and rest for ramp up; the move itself only
//! starts when the brakes are open: until then the law holds the targets the load rests at.
//! τ_hold is the torque that holds the load where it is: from rest, the first tick of the law
//! restarted at the measured pose (its feedforward's statics; the feedback sees no error),
//! from a ramp down the torque it ramps from. The law restarts at the measured pose (bumpless)
//! when the brakes open, since its estimates and integrators did not run while they held:
//! ticking it against held drives would wind its observers and integrators up on a swing it
//! cannot move. As the brakes open (engagement e ↓ 0) the law's torque comes in as their
//! holding force goes out, from τ_pre = τ_hold (bumpless: restarted on a swinging load the law
//! asks for another torque). A push or a tilt at rest with measured velocities skips the
//! ramp up (the swing does not wait): the brakes open at once, τ_pre = 0. While the brakes
//! hold the drives, the supervision's frozen-reading check starts afresh for y_T and b_C at
//! every tick the law runs. A slipping brake is reported once, the law takes the axis at once (restarted
//! at the measured pose, its whole torque applied: a ramp would let the drive slide on), and
//! the standstill stays off until the next target, so the feedback keeps the axis.
//!
//! Every decision uses the encoder readings themselves, not velocities: the load counts as
//! resting when each reading stayed within its tolerance band (and the load within it of its
//! target) for `time`, which is what an estimate from counts could tell at best; on
//! estimated velocities `swing` adds the estimated rope swing, which the bands cannot see
//! below a count.

use crate::config::{Log, Measurement, StandstillTolerances as Tolerances, VelocitySource};
use crate::tick::law::{Controller, TickOutput};

#[cfg(test)]
mod tests;

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Phase {
    #[default]
    Moving,
    Closing,
    RampDown,
    Rest,
    RampUp,
    Opening,
}

impl Phase {
    pub const ALL: [Phase; 6] =
        [Phase::Moving, Phase::Closing, Phase::RampDown, Phase::Rest, Phase::RampUp, Phase::Opening];

    fn brakes_closed(self) -> bool {
        matches!(self, Phase::Closing | Phase::RampDown | Phase::Rest | Phase::RampUp)
    }

    /// Whether the law ticks in this phase (else its torque is held).
    fn law_runs(self) -> bool {
        matches!(self, Phase::Moving | Phase::Closing | Phase::Opening)
    }
}

/// The standstill's running state (part of the FMU state).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StandstillState {
    pub phase: Phase,
    /// Time (s) the phase or the rest window began.
    pub since: f64,
    /// The readings' bands over the rest window: min and max of y_T, φ_R, b_C, φ_L.
    pub low: [f64; 4],
    pub high: [f64; 4],
    /// The share σ of the law's torque applied.
    pub share: f64,
    /// The brakes' engagement as the controller models it (0 open, 1 closed).
    pub engagement: f64,
    /// The law's last torque.
    pub law_torque: [f64; 2],
    /// Opening: the torque the law's share σ is blended in from (τ_hold; else 0).
    pub preload: [f64; 2],
    /// The targets the load rests at, and the readings y_T, b_C where the brakes held.
    pub targets: [f64; 2],
    pub held_at: [f64; 2],
    /// The operating point (m_L, l_R0) at the close.
    pub op: [f64; 2],
    /// A brake slipped: no standstill until the next target.
    pub slipped: bool,
}

/// The measured load y_L from the readings (the nonlinear geometry).
fn load_position(m: &Measurement, s_l: f64) -> f64 {
    let (sin_l, cos_l) = m.q[3].sin_cos();
    m.q[0] + m.op.l_R0 * m.q[1].sin() + m.q[2] * cos_l + s_l * sin_l
}

/// Whether the rope's swing, as the law estimates it, moves the load by at most `amplitude`:
/// on encoders a swing below one count of the rope angle (0.85 mm at the load) is invisible
/// to the readings' bands, and once the brakes hold the drives nothing damps it. The slow
/// pendulum's amplitude l √(φ̂_R² + φ̂̇_R²/ω²), ω² = g/l, from the velocity estimate
/// (`standstill_swing_tolerance`; 0: not checked); with measured velocities the bands see
/// the swing themselves.
fn swing_within(c: &Controller, m: &Measurement, amplitude: f64) -> bool {
    if amplitude <= 0.0 || c.config().velocity_source != VelocitySource::Estimated {
        return true;
    }
    let z = &c.state().velocity_estimator.state;
    let l = m.op.l_R0;
    let w2 = c.config().model.g / l;
    l * (z[1] * z[1] + z[5] * z[5] / w2).sqrt() <= amplitude
}

/// One tick with the standstill on: the law's tick (or its held torque) and the phases.
pub fn tick(c: &mut Controller, tol: &Tolerances, m: &Measurement, t: f64, log: Option<&dyn Log>) -> TickOutput {
    let period = c.config().period;
    let s_l = c.config().model.s_L;
    let mut s = c.state().standstill;
    let new_target = m.targets != s.targets;
    let op_changed = [m.op.m_L, m.op.l_R0] != s.op;
    // The brakes' engagement, as the plant's brakes follow the command.
    let step = |e: f64, close: bool| {
        if close {
            if tol.close_time > 0.0 {
                (e + period / tol.close_time).min(1.0)
            } else {
                1.0
            }
        } else if tol.open_time > 0.0 {
            (e - period / tol.open_time).max(0.0)
        } else {
            0.0
        }
    };
    let mut released = None;
    let mut slip = false;
    let mut disturbed = false;
    if matches!(s.phase, Phase::Closing | Phase::RampDown | Phase::Rest) {
        let sway = m.q[1].abs() > tol.release_sway;
        let tilt = (m.q[3] - s.targets[1]).abs() > tol.angle;
        disturbed = sway || tilt;
        let moved = [m.q[0] - s.held_at[0], m.q[2] - s.held_at[1]];
        let slipping = s.phase != Phase::Closing && moved.iter().any(|d| d.abs() > tol.slip);
        if slipping && !s.slipped {
            s.slipped = true;
            if let Some(log) = log {
                log.warn(&format!(
                    "standstill: a brake slips (trolley moved {:.2} mm, carriage {:.2} mm while held, at t = {t:.3} s): brakes opened, the feedback holds the load",
                    moved[0] * 1e3,
                    moved[1] * 1e3
                ));
            }
        }
        if new_target || op_changed || sway || tilt || slipping {
            released = Some(());
        }
        slip = slipping;
    }
    if released.is_some() {
        match s.phase {
            Phase::Closing => s.phase = Phase::Opening,
            _ if slip => {
                // The brake cannot hold: the law takes the axis at once, from the measured pose.
                c.start(&Measurement { targets: s.targets, ..*m }, t);
                s.share = 1.0;
                s.phase = Phase::Opening;
            }
            Phase::Rest if disturbed && c.config().velocity_source == VelocitySource::Measured => {
                // A push or a tilt: the law takes over from the measured pose at once, its
                // torque coming in as the brakes' holding force goes out (σ = 1 − e, from
                // the rest's zero torque), with no ramp up against the closed brakes first:
                // the swing does not wait. (On encoders the restart zeroes the velocity
                // estimate, which mid-swing is wrong: there the ramp up comes first and the
                // law restarts 0.5 s later, nearer the swing's turning point.)
                c.start(&Measurement { targets: s.targets, ..*m }, t);
                s.share = 0.0;
                s.preload = [0.0; 2];
                s.phase = Phase::Opening;
            }
            Phase::Rest => {
                // τ_hold: the first tick of the law restarted at the measured pose, holding the
                // targets the load rests at.
                let held = Measurement { targets: s.targets, ..*m };
                c.start(&held, t);
                s.law_torque = c.tick_law(&held, t, log).torque;
                s.phase = Phase::RampUp;
            }
            _ => s.phase = Phase::RampUp,
        }
        s.since = t;
    }
    // The law holds the rest targets until the brakes are open.
    let held = Measurement { targets: s.targets, ..*m };
    let law_input = if matches!(s.phase, Phase::Moving) { m } else { &held };
    let mut out = if s.phase.law_runs() {
        let out = c.tick_law(law_input, t, log);
        if s.phase != Phase::Moving {
            // The brakes hold the drives (closing or opening): no frozen reading.
            c.state_mut().supervision.pause_held_drives();
        }
        s.law_torque = out.torque;
        out
    } else {
        TickOutput { torque: s.law_torque, ..*c.last() }
    };
    match s.phase {
        Phase::Moving => {
            if new_target {
                s.slipped = false;
            }
            s.targets = m.targets;
            s.op = [m.op.m_L, m.op.l_R0];
            let at_rest = c.state().references.iter().all(|r| !r.moving(t)) && !c.state().envelope.recovering;
            let near = (load_position(m, s_l) - m.targets[0]).abs() <= tol.position
                && (m.q[3] - m.targets[1]).abs() <= tol.angle
                && m.q[1].abs() <= tol.sway;
            let bands = [tol.position, tol.sway, tol.position, tol.angle];
            let in_band = (0..4).all(|i| m.q[i].max(s.high[i]) - m.q[i].min(s.low[i]) <= bands[i]);
            if !(at_rest && in_band && near) || s.slipped || new_target {
                s.low = m.q;
                s.high = m.q;
                s.since = t;
            } else {
                for i in 0..4 {
                    s.low[i] = s.low[i].min(m.q[i]);
                    s.high[i] = s.high[i].max(m.q[i]);
                }
                // Where a hunting drive passes the middle of its band (a still one is there).
                let centred = |i: usize| (m.q[i] - 0.5 * (s.low[i] + s.high[i])).abs() <= tol.close;
                if t - s.since >= tol.time - 0.5 * period && centred(0) && centred(2) && swing_within(c, m, tol.swing) {
                    s.phase = Phase::Closing;
                    s.since = t;
                }
            }
            s.share = 1.0;
        }
        Phase::Closing => {
            s.held_at = [m.q[0], m.q[2]];
            if s.engagement >= 1.0 {
                s.phase = Phase::RampDown;
                s.since = t;
            }
        }
        Phase::RampDown => {
            s.share = (s.share - period / tol.ramp_time).max(0.0);
            if s.share == 0.0 {
                s.phase = Phase::Rest;
                s.since = t;
            }
        }
        Phase::Rest => s.share = 0.0,
        Phase::RampUp => {
            s.share = (s.share + period / tol.ramp_time).min(1.0);
            if s.share == 1.0 {
                // The law takes over from the measured pose as the brakes open, its torque
                // blended in from τ_hold as their holding force goes out (bumpless: the law
                // restarted on a swinging load asks for another torque than τ_hold).
                c.start(&held, t);
                s.preload = s.law_torque;
                s.share = 0.0;
                s.phase = Phase::Opening;
                s.since = t;
            }
        }
        Phase::Opening => {
            // σ = 1, or after a disturbance at rest the share the opening brakes give up.
            s.share = s.share.max(1.0 - step(s.engagement, false));
            if s.engagement <= 0.0 {
                s.preload = [0.0; 2];
                s.phase = Phase::Moving;
                s.since = t;
                s.low = m.q;
                s.high = m.q;
            }
        }
    }
    s.engagement = step(s.engagement, s.phase.brakes_closed());
    for i in 0..2 {
        out.torque[i] = match s.phase {
            Phase::Opening => s.share * s.law_torque[i] + (1.0 - s.share) * s.preload[i],
            _ => s.share * s.law_torque[i],
        };
        // Saturated only where the law saturated and its torque is applied.
        out.saturated[i] &= s.share == 1.0 && s.phase.law_runs();
    }
    s.write_outputs(&mut out);
    c.state_mut().standstill = s;
    c.state_mut().last = out;
    out
}

impl StandstillState {
    /// The outputs that follow from the phases: brake commands, `standstill`, `brake_slip`.
    pub fn write_outputs(&self, out: &mut TickOutput) {
        out.brakes = [self.phase.brakes_closed(); 2];
        out.standstill = self.phase != Phase::Moving;
        out.brake_slip = self.slipped;
    }

    pub fn save(&self, w: &mut fmu::StateWriter) {
        w.f64s(&[self.since, self.share, self.engagement]);
        w.f64s(&self.low);
        w.f64s(&self.high);
        w.f64s(&self.law_torque);
        w.f64s(&self.preload);
        w.f64s(&self.targets);
        w.f64s(&self.held_at);
        w.f64s(&self.op);
        w.bool(self.slipped);
        let phase = Phase::ALL.iter().position(|p| *p == self.phase).unwrap_or(0);
        w.f64s(&[phase as f64]);
    }

    pub fn load(r: &mut fmu::StateReader) -> Result<StandstillState, fmu::StateError> {
        let mut s = StandstillState::default();
        let mut head = [0.0; 3];
        r.f64s(&mut head)?;
        [s.since, s.share, s.engagement] = head;
        r.f64s(&mut s.low)?;
        r.f64s(&mut s.high)?;
        r.f64s(&mut s.law_torque)?;
        r.f64s(&mut s.preload)?;
        r.f64s(&mut s.targets)?;
        r.f64s(&mut s.held_at)?;
        r.f64s(&mut s.op)?;
        s.slipped = r.bool()?;
        let mut phase = [0.0];
        r.f64s(&mut phase)?;
        let numbers =
            [s.since].into_iter().chain(s.low).chain(s.high).chain(s.law_torque).chain(s.preload).chain(s.targets);
        let finite = numbers.chain(s.held_at).chain(s.op).all(f64::is_finite);
        let ok = finite && (0.0..=1.0).contains(&s.share) && (0.0..=1.0).contains(&s.engagement);
        match Phase::ALL.get(phase[0] as usize) {
            Some(p) if ok && phase[0].fract() == 0.0 => s.phase = *p,
            _ => {
                return Err(fmu::StateError::Invalid(format!(
                    "standstill state out of range: {s:?}, phase {}",
                    phase[0]
                )))
            }
        }
        Ok(s)
    }
}
