//! The plant's continuous-time view, for Model Exchange: the state x = [q, q̇], its
//! derivative from the equations the Co-Simulation step integrates ([`Crane::acceleration`]),
//! and the end stops as state events with the impact law of that step (a fully inelastic
//! impulse through M, [`Crane::project`]; a stop only pushes).
//!
//! Between events the right-hand side is smooth: a drive that is free sees no stop at all
//! (its position may pass the stop by the few nanometres an integrator overshoots before
//! the event is located), and a drive held on its stop sees the stop's reaction for as long
//! as the event indicator of its pressing force stays positive. The drive friction is the
//! regularised (smooth) law of the CS plant, so sticking and slipping raise no events.

use crate::dynamics::{Crane, CraneState, DriveForces, Ldl4, Travel, Vec4, B_C, Y_T};
use crate::END_STOP_HYSTERESIS;

/// Continuous states: q = [y_T, φ_R, b_C, φ_L], then q̇.
pub const STATES: usize = 8;

/// Event indicators, three per drive (trolley, then carriage): its lower end, its upper end
/// (the distance to the stop while free, the stop's pressing force while held there) and
/// the end of its contact flag (positive while a flagged drive is within the hysteresis).
pub const EVENT_INDICATORS: usize = 6;

/// The coordinates the end stops act on, as in the Co-Simulation step.
const STOP_COORDS: [usize; 2] = [Y_T, B_C];

/// The discrete state between events.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Mode {
    /// Per drive: `Some(+1.0)` held on its upper stop, `Some(-1.0)` on its lower one.
    pub held: [Option<f64>; 2],
    /// Per drive: the contact flag (`end_stop_T`, `end_stop_C`), with the hysteresis of the
    /// Co-Simulation plant.
    pub flagged: [bool; 2],
}

/// What an event changed.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EventOutcome {
    /// The state was put back on a stop or its velocities changed by an impact.
    pub state_changed: bool,
    /// Per drive: its contact flag rose (+1), fell (−1) or stayed (0).
    pub flag_change: [i8; 2],
}

/// The crane with and without its stops.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContinuousView {
    crane: Crane,
    /// The same crane with unbounded travel: the free motion.
    free: Crane,
}

fn travel(c: &Crane, k: usize) -> Travel {
    if k == 0 {
        c.trolley_travel
    } else {
        c.carriage_travel
    }
}

impl ContinuousView {
    pub fn new(crane: Crane) -> Self {
        let unbounded = Travel { min: f64::NEG_INFINITY, max: f64::INFINITY };
        ContinuousView { crane, free: Crane { trolley_travel: unbounded, carriage_travel: unbounded, ..crane } }
    }

    pub fn crane(&self) -> &Crane {
        &self.crane
    }

    /// x with every held drive on its stop and at rest there: what the equations see.
    pub fn pinned(&self, x: &CraneState, mode: &Mode) -> CraneState {
        let mut p = *x;
        for (k, &j) in STOP_COORDS.iter().enumerate() {
            if let Some(dir) = mode.held[k] {
                let t = travel(&self.crane, k);
                p.q[j] = if dir > 0.0 { t.max } else { t.min };
                p.qd[j] = 0.0;
            }
        }
        p
    }

    /// q̈ in `mode`, and per held drive the stop's force (λ as [`Crane::project`] gives it).
    fn acceleration(&self, x: &CraneState, mode: &Mode, u: &DriveForces) -> Option<(Vec4, [f64; 2])> {
        let (free, _) = self.free.acceleration(x, u)?;
        if mode.held == [None, None] {
            return Some((free, [0.0; 2]));
        }
        let m = Ldl4::of(&self.crane.p.mass_matrix(&x.q))?;
        Crane::project(&m, &free, mode.held.map(|h| h.is_some()))
    }

    /// dx/dt = [q̇, q̈] at x (ordered as [`STATES`]). Off the stops this is
    /// [`Crane::acceleration`], the right-hand side of every Runge–Kutta stage of the
    /// Co-Simulation step; a held drive stays where it is.
    pub fn derivatives(&self, x: &CraneState, mode: &Mode, u: &DriveForces) -> Option<[f64; STATES]> {
        let p = self.pinned(x, mode);
        let (qdd, _) = self.acceleration(&p, mode, u)?;
        let mut d = [p.qd[0], p.qd[1], p.qd[2], p.qd[3], qdd[0], qdd[1], qdd[2], qdd[3]];
        for (k, &j) in STOP_COORDS.iter().enumerate() {
            if mode.held[k].is_some() {
                d[j] = 0.0;
                d[4 + j] = 0.0;
            }
        }
        Some(d)
    }

    /// The event indicators at x (see [`EVENT_INDICATORS`]); a sign change is an event.
    pub fn event_indicators(&self, x: &CraneState, mode: &Mode, u: &DriveForces) -> Option<[f64; EVENT_INDICATORS]> {
        let p = self.pinned(x, mode);
        let lambda = if mode.held == [None, None] { [0.0; 2] } else { self.acceleration(&p, mode, u)?.1 };
        let mut z = [0.0; EVENT_INDICATORS];
        for (k, &j) in STOP_COORDS.iter().enumerate() {
            let t = travel(&self.crane, k);
            let (lower, upper) = (p.q[j] - t.min, t.max - p.q[j]);
            z[3 * k] = lower;
            z[3 * k + 1] = upper;
            if let Some(dir) = mode.held[k] {
                // The stop pushes against dir: λ dir < 0 while it holds the drive.
                let pressing = -lambda[k] * dir;
                z[3 * k + usize::from(dir > 0.0)] = pressing;
            }
            z[3 * k + 2] =
                if mode.flagged[k] && mode.held[k].is_none() { END_STOP_HYSTERESIS - lower.min(upper) } else { 1.0 };
        }
        Some(z)
    }

    /// The event iteration at x: a free drive on or past a stop is put on it, a drive
    /// arriving there is stopped by the impact (the held ones take part in the same
    /// impulse, and one whose impulse would pull leaves the set), then the stops that press
    /// hold their drives, and the contact flags follow. A second call at the result changes
    /// nothing: the iteration settles in one pass.
    pub fn event(&self, x: &mut CraneState, mode: &mut Mode, u: &DriveForces) -> Option<EventOutcome> {
        let before = *x;
        let mut next = self.pinned(x, mode);
        let mut hit = [false; 2];
        let mut dir = mode.held;
        for (k, &j) in STOP_COORDS.iter().enumerate() {
            if mode.held[k].is_some() {
                continue;
            }
            let t = travel(&self.crane, k);
            if next.q[j] >= t.max {
                next.q[j] = t.max;
                dir[k] = Some(1.0);
                hit[k] = next.qd[j] > 0.0;
            } else if next.q[j] <= t.min {
                next.q[j] = t.min;
                dir[k] = Some(-1.0);
                hit[k] = next.qd[j] < 0.0;
            }
        }
        if hit[0] || hit[1] {
            let m = Ldl4::of(&self.crane.p.mass_matrix(&next.q))?;
            let mut active = [0, 1].map(|k| hit[k] || mode.held[k].is_some());
            loop {
                let (after, lambda) = Crane::project(&m, &next.qd, active)?;
                let pulling = [0, 1].map(|k| active[k] && !hit[k] && lambda[k] * dir[k].unwrap_or(0.0) > 0.0);
                if pulling == [false, false] {
                    next.qd = after;
                    break;
                }
                for k in 0..2 {
                    active[k] &= !pulling[k];
                }
            }
        }
        // Which drives the stops hold now: the Co-Simulation plant's rule at a stop.
        let (_, contacts) = self.crane.acceleration(&next, u)?;
        let held = [contacts.trolley, contacts.carriage];
        let mut outcome = EventOutcome::default();
        for (k, &j) in STOP_COORDS.iter().enumerate() {
            let t = travel(&self.crane, k);
            let on_stop = next.q[j] == t.min || next.q[j] == t.max;
            mode.held[k] = if held[k] { dir[k] } else { None };
            let near = next.q[j] - t.min <= END_STOP_HYSTERESIS || t.max - next.q[j] <= END_STOP_HYSTERESIS;
            let flagged = held[k] || on_stop || (mode.flagged[k] && near);
            outcome.flag_change[k] = i8::from(flagged) - i8::from(mode.flagged[k]);
            mode.flagged[k] = flagged;
        }
        *x = next;
        outcome.state_changed = next != before;
        Some(outcome)
    }
}

/// Nominal magnitudes of the states, for an integrator's absolute tolerances: a metre of
/// trolley travel, a tenth of the carriage stroke's metre scale and of a radian for the
/// swing angles, and their rates at the speeds the drives reach.
pub const NOMINALS: [f64; STATES] = [1.0, 0.1, 0.1, 0.1, 1.0, 0.1, 0.1, 0.1];

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::PHI_L;

    fn crane() -> Crane {
        crate::CranePlant::crane_from(&fmu::Values::from_start(crate::variables::VARIABLES))
    }

    fn flat(x: &CraneState, a: &Vec4) -> [f64; STATES] {
        [x.qd[0], x.qd[1], x.qd[2], x.qd[3], a[0], a[1], a[2], a[3]]
    }

    #[test]
    fn off_the_stops_the_derivatives_are_the_co_simulation_right_hand_side() {
        let c = crane();
        let view = ContinuousView::new(c);
        let u = DriveForces { trolley: 800.0, carriage: -40.0 };
        for x in [
            CraneState { q: Vec4::new(0.5, 0.1, -0.05, 0.2), qd: Vec4::new(0.3, -0.02, 0.004, 0.1) },
            CraneState { q: Vec4::new(-3.0, -0.4, 0.29, -0.5), qd: Vec4::new(-1.0, 0.3, -0.2, 0.7) },
            CraneState { q: Vec4::zeros(), qd: Vec4::zeros() },
        ] {
            let (a, _) = c.acceleration(&x, &u).unwrap();
            assert_eq!(view.derivatives(&x, &Mode::default(), &u).unwrap(), flat(&x, &a), "{x:?}");
        }
        // With friction off too: the friction enters through the same function.
        let c = Crane { friction_enabled: false, ..c };
        let x = CraneState { q: Vec4::new(0.5, 0.1, -0.05, 0.2), qd: Vec4::new(0.3, -0.02, 0.004, 0.1) };
        let (a, _) = c.acceleration(&x, &u).unwrap();
        assert_eq!(ContinuousView::new(c).derivatives(&x, &Mode::default(), &u).unwrap(), flat(&x, &a));
    }

    #[test]
    fn held_on_a_stop_the_derivatives_are_those_of_the_co_simulation_plant_at_its_stop() {
        let c = crane();
        let view = ContinuousView::new(c);
        // Pressed into its upper stop: the CS plant's acceleration with the reaction.
        let x = CraneState { q: Vec4::new(0.0, 0.0, 0.3, 0.1), qd: Vec4::new(0.1, 0.0, 0.0, 0.2) };
        let u = DriveForces { trolley: 0.0, carriage: 1000.0 };
        let (a, contacts) = c.acceleration(&x, &u).unwrap();
        assert!(contacts.carriage);
        let mode = Mode { held: [None, Some(1.0)], flagged: [false, true] };
        let d = view.derivatives(&x, &mode, &u).unwrap();
        for (i, (got, want)) in d.iter().zip(flat(&x, &a)).enumerate() {
            assert!((got - want).abs() <= 1e-12 * (1.0 + want.abs()), "{i}: {got} vs {want}");
        }
        assert_eq!((d[B_C], d[4 + B_C]), (0.0, 0.0));
        // The pressing force is positive, and changes sign when the drive pulls away.
        let z = view.event_indicators(&x, &mode, &u).unwrap();
        assert!(z[4] > 0.0, "{z:?}");
        let z = view.event_indicators(&x, &mode, &DriveForces { trolley: 0.0, carriage: -1000.0 }).unwrap();
        assert!(z[4] < 0.0, "{z:?}");
    }

    #[test]
    fn an_indicator_changes_sign_where_a_drive_crosses_its_stop_and_the_event_stops_it() {
        let c = Crane { friction_enabled: false, ..crane() };
        let view = ContinuousView::new(c);
        let u = DriveForces { trolley: 0.0, carriage: 0.0 };
        let mut mode = Mode::default();
        let inside = CraneState { q: Vec4::new(0.0, 0.0, 0.2999, 0.0), qd: Vec4::new(0.0, 0.0, 0.5, 0.0) };
        let mut past = inside;
        past.q[B_C] = 0.3000001;
        let (zi, zp) =
            (view.event_indicators(&inside, &mode, &u).unwrap(), view.event_indicators(&past, &mode, &u).unwrap());
        for i in 0..EVENT_INDICATORS {
            assert_eq!(zi[i] > 0.0 && zp[i] <= 0.0, i == 4, "indicator {i}: {} then {}", zi[i], zp[i]);
        }
        let mut x = past;
        let outcome = view.event(&mut x, &mut mode, &u).unwrap();
        assert!(outcome.state_changed);
        assert_eq!(outcome.flag_change, [0, 1]);
        assert_eq!((x.q[B_C], x.qd[B_C]), (0.3, 0.0));
        // The load was moving with the carriage: it keeps swinging, as in the CS step.
        assert!(x.qd[PHI_L].abs() > 0.0);
        // The same impulse as the Co-Simulation impact.
        let m = Ldl4::of(&c.p.mass_matrix(&x.q)).unwrap();
        let (cs, _) = Crane::project(&m, &past.qd, [false, true]).unwrap();
        assert_eq!(x.qd, cs);
        // Held exactly when the CS plant's stop reaction acts there (the swinging load presses
        // the carriage on).
        let (_, contacts) = c.acceleration(&x, &u).unwrap();
        assert_eq!(mode.held[1].is_some(), contacts.carriage);
        assert!(mode.flagged[1]);
        // The iteration settles: a second pass changes nothing.
        let (x1, m1) = (x, mode);
        let again = view.event(&mut x, &mut mode, &u).unwrap();
        assert_eq!((again.state_changed, again.flag_change, x, mode), (false, [0, 0], x1, m1));
    }

    #[test]
    fn a_pressed_drive_is_held_after_its_impact_and_released_when_the_force_reverses() {
        let c = crane();
        let view = ContinuousView::new(c);
        let push = DriveForces { trolley: 0.0, carriage: 1000.0 };
        let mut mode = Mode::default();
        let mut x = CraneState { q: Vec4::new(0.0, 0.0, 0.3, 0.0), qd: Vec4::new(0.0, 0.0, 0.2, 0.0) };
        view.event(&mut x, &mut mode, &push).unwrap();
        assert_eq!(mode.held, [None, Some(1.0)]);
        assert!(mode.flagged[1]);
        // Pulled back: the pressing force is negative, the event releases the drive, and the
        // flag stays until the drive has left by the hysteresis.
        let pull = DriveForces { trolley: 0.0, carriage: -1000.0 };
        assert!(view.event_indicators(&x, &mode, &pull).unwrap()[4] < 0.0);
        let outcome = view.event(&mut x, &mut mode, &pull).unwrap();
        assert_eq!((mode.held, mode.flagged, outcome.flag_change), ([None, None], [false, true], [0, 0]));
        let d = view.derivatives(&x, &mode, &pull).unwrap();
        assert!(d[4 + B_C] < 0.0);
        let z = view.event_indicators(&x, &mode, &pull).unwrap();
        assert!(z[5] > 0.0);
        let mut left = x;
        left.q[B_C] -= 2.0 * END_STOP_HYSTERESIS;
        assert!(view.event_indicators(&left, &mode, &pull).unwrap()[5] < 0.0);
        let outcome = view.event(&mut left, &mut mode, &pull).unwrap();
        assert_eq!((mode.flagged, outcome.flag_change), ([false, false], [0, -1]));
    }
}
