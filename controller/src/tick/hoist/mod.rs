//! The hoist axis (`hoist`): the rope length l_R follows a planned transition to the rope
//! target, driven by the hoist torque τ_MH (positive lifts: the rope force is F_MH = k_GH τ_MH).
//! Its model is the hoist equation of the 5-DOF crane along the rope,
//!
//!   (J_MH k_GH² + m_L) l̈_R = m_L (g cos φ_R + l_R φ̇_R²) − F_MH − d_H l̇_R − F_FH(l̇_R),
//!
//! and the law is the other axes' on it: u = u_LF + u_NF + u_FB, saturated at k_GH τ_MH,max,
//!
//! - u_LF = m_L (g cos φ_R + l φ̇_R²) − (J_MH k_GH² + m_L) l̈_ref − d_H l̇_ref at the reference
//!   (φ_R, φ̇_R from the y/b feedforward), the rope force that holds the model on it;
//! - u_NF = −F_FH(l̇_ref), the friction model at the reference speed (friction on a lowering
//!   rope holds the load, so the motor lifts less);
//! - u_FB = k_p e + k_d ė + k_i ∫e, e = l_R − l_R,ref (a rope too long needs more lift),
//!   scheduled on the measured load mass: with M = J_MH k_GH² + m_L the error obeys
//!   M e⁽³⁾ + (k_d + d_H) ë + k_p ė + k_i e = 0, placed as a triple pole at −ω_H:
//!   k_d = 3 M ω_H − d_H, k_p = 3 M ω_H², k_i = M ω_H³. The integrator holds while the torque
//!   saturates (anti-windup) and takes up what the model misses (friction, drum inertia).
//!
//! Its share of the envelope: targets clamped to [l_R,min, l_R,max]; transitions lengthened
//! until their peak speed and acceleration are within the limits (the speed within
//! [`SPEED_BOUND`]) and their feedforward within `transition_share` of the torque limit.
//! The planned l_R and its derivatives 1…4 feed the varying-rope flat inverse
//! ([`crate::tick::feedforward::hoisting`]).

use crate::config::{Config, Hoist, Log};
use crate::tick::trajectory::{Derivatives, Reference, PEAK_ACCELERATION_FACTOR, PEAK_SPEED_FACTOR};
use crate::MAX_TRANSITION_TIME;

/// The rope speed (m/s) the planner keeps the hoist under (`v_max_hoist` is reduced to it),
/// with the acceleration limit `a_max_hoist`: the scheduled y/b loop is stable at every
/// frozen operating point of the table (the design's certificates), and the Floquet
/// multipliers of the linear varying-rope loop over back-to-back hoist cycles
/// ([`crate::design::hoist_bound::cycle_multiplier`]) stay below 10⁻³ for the planner's cycles
/// and below 10⁻³ still at four times this speed over the full rope range (measured: they
/// pass 1 between 6 and 9 m/s). The slowly-varying Lyapunov bound
/// ([`crate::design::hoist_bound::speed_bound`]) certifies only 0.1 mm/s: too conservative to
/// plan with (docs/model-and-control.md, "The hoist-speed bound").
pub const SPEED_BOUND: f64 = 1.0;

/// The hoist's inputs of one tick besides the measured rope length (`l_R0`) and load mass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HoistInput {
    /// l̇_R from the drum encoder (m/s, positive lowering).
    pub rope_speed: f64,
    /// The requested rope length (m); not finite: hold the current target.
    pub target: f64,
}

impl Default for HoistInput {
    /// At rest, holding: nothing set yet moves the hoist.
    fn default() -> Self {
        HoistInput { rope_speed: 0.0, target: f64::NAN }
    }
}

/// The hoist's running state between ticks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HoistState {
    pub reference: Reference,
    /// The target input last seen (a change plans a transition).
    pub requested: f64,
    /// ∫ (l_R − l_R,ref) dt.
    pub integral: f64,
    /// The duration of the last planned transition (s).
    pub planned_duration: f64,
    /// The operating point lies outside the gain table (beyond what its certificate covers):
    /// moves are refused.
    pub refused: bool,
    /// The refusal was reported (once per run).
    pub warned_refusal: bool,
    /// A target the hoist cannot lift at the measured mass was reported (once per run).
    pub warned_overload: bool,
}

impl Default for HoistState {
    fn default() -> Self {
        HoistState {
            reference: Reference::at_rest(0.0),
            requested: 0.0,
            integral: 0.0,
            planned_duration: 0.0,
            refused: false,
            warned_refusal: false,
            warned_overload: false,
        }
    }
}

/// What the hoist decided in a tick.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HoistOutput {
    /// τ_MH (N·m), after saturation.
    pub torque: f64,
    pub saturated: bool,
    /// The reference rope length.
    pub rope_reference: f64,
    /// The operating point is outside the gain table (moves refused, references held).
    pub outside_table: bool,
}

/// The operating point lies outside the gain table by more than the certificate covers: the
/// edge's gains are certified for a plant whose mass and rope are off by up to `robust_m_L`
/// and `robust_l_R0` (relative), so a load cell reading a rated load a little high (or a
/// rope a little beyond its range) is no reason to stop; beyond that the gains would be
/// uncertified and every move is refused.
pub fn beyond_certified(cfg: &Config, op: &crate::model::OperatingPoint) -> bool {
    let (mass, rope, r) = (&cfg.mass, &cfg.rope, &cfg.robust);
    op.m_L < mass.min * (1.0 - r.mass)
        || op.m_L > mass.max * (1.0 + r.mass)
        || op.l_R0 < rope.min * (1.0 - r.rope)
        || op.l_R0 > rope.max * (1.0 + r.rope)
}

/// J_MH k_GH² + m_L: the mass the hoist accelerates along the rope.
pub fn hoisted_mass(h: &Hoist, m_l: f64) -> f64 {
    h.drive.J_MH * h.drive.k_GH * h.drive.k_GH + m_l
}

/// The feedback gains [k_p, k_d, k_i] at load mass m_L: a triple pole at −ω_H.
pub fn gains(h: &Hoist, m_l: f64) -> [f64; 3] {
    let (mass, w) = (hoisted_mass(h, m_l), h.bandwidth);
    [3.0 * mass * w * w, (3.0 * mass * w - h.drive.d_H).max(0.0), mass * w * w * w]
}

/// The duration of a rope transition over `distance` at load mass m_L: at least
/// `transition_time`, its peak speed and acceleration within the limits, and its peak
/// feedforward (lifting: weight, acceleration, damping, friction) within `share` of the
/// force limit. None: the hoist cannot lift this load within that share.
pub fn duration(h: &Hoist, distance: f64, m_l: f64, g: f64, share: f64) -> Option<f64> {
    let d = distance.abs();
    let mut t = h.transition_time;
    t = t.max(PEAK_SPEED_FACTOR * d / h.speed_limit);
    t = t.max((PEAK_ACCELERATION_FACTOR * d / h.acceleration_limit).sqrt());
    // M a_pk + d_H v_pk ≤ share F_max − m_L g − F_s with a_pk = PA d/T², v_pk = PS d/T: in
    // x = 1/T, a x² + b x ≤ reserve.
    let reserve = share * h.force_limit - m_l * g - h.drive.F_static_H;
    if reserve <= 0.0 {
        return None;
    }
    let (a, b) = (hoisted_mass(h, m_l) * PEAK_ACCELERATION_FACTOR * d, h.drive.d_H * PEAK_SPEED_FACTOR * d);
    if a > 0.0 {
        let x = (-b + (b * b + 4.0 * a * reserve).sqrt()) / (2.0 * a);
        t = t.max(1.0 / x);
    }
    Some(t.min(MAX_TRANSITION_TIME))
}

impl HoistState {
    /// At rest at the measured rope length, the target input as it stands taken as seen: a
    /// hoist does not move at start, only when the target changes afterwards.
    pub fn start(l_measured: f64, target: f64) -> Self {
        HoistState { reference: Reference::at_rest(l_measured), requested: target, ..Default::default() }
    }

    /// The planned rope length and its derivatives 0…4 at t, after taking in a new target
    /// (unless `refused`).
    #[allow(clippy::too_many_arguments)]
    pub fn reference(
        &mut self,
        cfg: &Config,
        h: &Hoist,
        target: f64,
        m_l: f64,
        t: f64,
        refused: bool,
        log: Option<&dyn Log>,
    ) -> Derivatives {
        self.refused = refused;
        if refused {
            if !self.warned_refusal {
                self.warned_refusal = true;
                if let Some(log) = log {
                    log.warn(&format!(
                        "hoist: the operating point m_L = {m_l} kg, l_R0 = {} m lies outside the gain table [{}, {}] kg x [{}, {}] m by more than its certificate covers: moves are refused and the references held until it is back",
                        self.reference.value(t),
                        cfg.mass.min,
                        cfg.mass.max,
                        cfg.rope.min,
                        cfg.rope.max
                    ));
                }
            }
        } else if target.to_bits() != self.requested.to_bits() {
            self.requested = target;
            let goal = if target.is_finite() { target.clamp(h.rope[0], h.rope[1]) } else { self.reference.target() };
            let from = self.reference.evaluate(t);
            match duration(h, goal - from[0], m_l, cfg.model.g, cfg.envelope.transition_share) {
                Some(d) => {
                    if self.reference.retarget(t, goal, d) {
                        self.planned_duration = d;
                    }
                }
                None => {
                    if !self.warned_overload {
                        self.warned_overload = true;
                        if let Some(log) = log {
                            log.warn(&format!(
                                "hoist: {m_l} kg cannot be lifted within transition_share of tau_MH_max: the rope target {target} m is refused"
                            ));
                        }
                    }
                }
            }
        }
        self.reference.evaluate(t)
    }

    /// The hoist force for the tick: feedforward at the reference `w` (with the rope angle
    /// φ_R, φ̇_R of the y/b reference), friction at the reference speed, feedback on the
    /// measured rope length and speed; saturated, the integrator held.
    #[allow(clippy::too_many_arguments)]
    pub fn control(
        &mut self,
        h: &Hoist,
        w: &Derivatives,
        rope_angle: (f64, f64),
        measured: (f64, f64),
        m_l: f64,
        g: f64,
        period: f64,
    ) -> HoistOutput {
        let mass = hoisted_mass(h, m_l);
        let (phi, dphi) = rope_angle;
        let u_lf = m_l * (g * phi.cos() + w[0] * dphi * dphi) - mass * w[2] - h.drive.d_H * w[1];
        let u_nf = -h.friction.force(w[1]);
        let [k_p, k_d, k_i] = gains(h, m_l);
        let (e, de) = (measured.0 - w[0], measured.1 - w[1]);
        let u = u_lf + u_nf + k_p * e + k_d * de + k_i * self.integral;
        let applied = u.clamp(-h.force_limit, h.force_limit);
        let saturated = applied != u;
        if !saturated {
            self.integral += period * e;
        }
        HoistOutput { torque: applied / h.drive.k_GH, saturated, rope_reference: w[0], outside_table: self.refused }
    }
}

/// The rope length the envelope plans the y/b transitions along: the hoist's planned one
/// when the y/b feedforward follows it (`varying_rope_feedforward`), so that the planned
/// transitions keep the torque and travel limits while the rope moves; None otherwise (the
/// constant-rope relations at the measured length, as the feedforward).
pub fn planned_rope<'a>(cfg: &Config, hoist: &'a HoistState) -> Option<&'a Reference> {
    cfg.hoist.as_ref().filter(|h| h.varying_rope_feedforward).map(|_| &hoist.reference)
}

/// The y-axis observer's known forces on a varying rope: the Coriolis force of the rope's
/// speed, −2 m_L l̇_R φ̇_R on the trolley row and −2 m_L (l + s_L) l̇_R φ̇_R on the rope row
/// (from the measured l̇_R and φ̇_R), which the constant-rope design model lacks.
pub fn rope_coupling(m: &mut crate::estimation::observer::AxisMeasurement, m_l: f64, lever: f64, rope_speed: f64) {
    let coriolis = 2.0 * m_l * rope_speed * m.qd[1];
    m.coupling -= nalgebra::Vector2::new(coriolis, lever * coriolis);
}

#[cfg(test)]
mod tests;
