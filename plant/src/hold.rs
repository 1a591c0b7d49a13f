//! Holding brakes and true stiction on the drives, and an external force on the load.
//!
//! A [`Brake`] is one per drive (the trolley's and the carriage's here; a hoist's is the same
//! piece): commanded closed, its engagement e rises from 0 to 1 over the closing time, opened
//! it falls back over the opening time, and it holds its drive with up to e·F_B (F_B = k_G·τ_B,
//! the holding torque at the drive).
//!
//! A drive that something can hold (a brake engaged, or `stick_slip` friction with its
//! breakaway force F_s) is in one of two phases ([`Grip`]):
//! - **stuck**: v = 0, kept there by a bilateral constraint whose force λ the step solves
//!   through M together with the rest of the crane, for as long as |λ| ≤ H = e·F_B + F_s;
//! - **sliding** in a direction d = ±1, against e·F_B·d plus the drive's friction law (the
//!   Stribeck level without regularisation with `stick_slip`, else the regularised law).
//!
//! The phase holds over a Runge–Kutta substep, so every stage sees a smooth right-hand side;
//! it switches between substeps: stuck → sliding when |λ| exceeds H (in the direction of the
//! force, −sign λ), sliding → stuck when the velocity has crossed zero (v·d ≤ 0), where an
//! impulse through M removes the drive's velocity (the end stops' impact law: the load keeps
//! its momentum). A stuck drive leaves only by force and a sliding one sticks only where it
//! stops, so there is no velocity window to tune and no chatter between the phases.
//!
//! Off (brakes open and not commanded, no stiction, no load force) the plant's ordinary step
//! runs, bit for bit as without this module.

use crate::dynamics::{Angles, Contacts, Crane, CraneState, DriveForces, Ldl4, StateTerms, Vec4, B_C, PHI_L, PHI_R};
use crate::dynamics::{EvaluatedState, STOP_COORDS};
use fmu::{StateError, StateReader, StateWriter};

/// A brake's data: its holding force at the drive and how long it takes to close and open.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BrakeParameters {
    /// F_B = k_G τ_B (N): the largest force the closed brake holds.
    pub holding_force: f64,
    /// Time (s) from open to closed.
    pub close_time: f64,
    /// Time (s) from closed to open.
    pub open_time: f64,
}

/// A brake's engagement e: 0 open, 1 closed.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Brake {
    pub engagement: f64,
}

impl Brake {
    /// The brake after `dt` with the command `close` held: e moves towards it at 1/close_time
    /// (closing) or 1/open_time (opening), a time of 0 switching at once.
    pub fn advanced(self, p: &BrakeParameters, close: bool, dt: f64) -> Brake {
        let e = self.engagement;
        let engagement = match (close, close && p.close_time > 0.0, !close && p.open_time > 0.0) {
            (true, true, _) => (e + dt / p.close_time).min(1.0),
            (true, false, _) => 1.0,
            (false, _, true) => (e - dt / p.open_time).max(0.0),
            (false, _, false) => 0.0,
        };
        Brake { engagement }
    }

    /// e·F_B.
    pub fn force(&self, p: &BrakeParameters) -> f64 {
        self.engagement * p.holding_force
    }

    pub fn closed(&self) -> bool {
        self.engagement >= 1.0
    }
}

/// A drive's phase: stuck, or sliding in `direction` (±1; 0 for a free drive at rest that
/// nothing holds).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Grip {
    pub stuck: bool,
    pub direction: f64,
}

/// What holds the drives: the brakes and whether the friction has true stiction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Holding {
    pub brakes: [BrakeParameters; 2],
    pub stick_slip: bool,
}

/// The inputs of the holding: brake commands (true: close) and the horizontal force on the
/// load's centre of gravity.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HoldInputs {
    pub close: [bool; 2],
    pub load_force: f64,
}

/// The running state: brakes, phases and the last force each drive's hold took up.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HoldState {
    pub brakes: [Brake; 2],
    pub grips: [Grip; 2],
    /// Per drive the force resisting it (N, sign as the friction force F_F): friction and
    /// brake while it slides, the constraint's −λ while it is stuck.
    pub resisting: [f64; 2],
    /// Whether the last step ran through this module.
    pub engaged: bool,
}

impl HoldState {
    pub fn save(&self, w: &mut StateWriter) {
        for k in 0..2 {
            w.f64s(&[self.brakes[k].engagement, self.grips[k].direction, self.resisting[k]]);
            w.bool(self.grips[k].stuck);
        }
        w.bool(self.engaged);
    }

    pub fn load(r: &mut StateReader) -> Result<HoldState, StateError> {
        let mut s = HoldState::default();
        for k in 0..2 {
            let mut v = [0.0; 3];
            r.f64s(&mut v)?;
            if !(0.0..=1.0).contains(&v[0]) || ![-1.0, 0.0, 1.0].contains(&v[1]) || !v[2].is_finite() {
                return Err(StateError::Invalid(format!(
                    "plant state: brake or grip of drive {k} out of range: {v:?}"
                )));
            }
            s.brakes[k].engagement = v[0];
            s.grips[k] = Grip { stuck: r.bool()?, direction: v[1] };
            s.resisting[k] = v[2];
        }
        s.engaged = r.bool()?;
        Ok(s)
    }
}

impl Holding {
    /// Whether the step must run through this module: something holds a drive or pushes
    /// the load.
    pub fn needed(&self, s: &HoldState, u: &HoldInputs) -> bool {
        self.stick_slip || u.load_force != 0.0 || u.close.contains(&true) || s.brakes.iter().any(|b| b.engagement > 0.0)
    }

    /// The holding force H of each drive: brake and breakaway.
    fn capacity(&self, crane: &Crane, s: &HoldState) -> [f64; 2] {
        let laws = [crane.trolley_friction, crane.carriage_friction];
        std::array::from_fn(|k| {
            let stiction = if self.stick_slip && crane.friction_enabled { laws[k].breakaway() } else { 0.0 };
            s.brakes[k].force(&self.brakes[k]) + stiction
        })
    }

    /// The force resisting drive k at velocity v in its phase (0 while stuck).
    fn resisting(&self, crane: &Crane, s: &HoldState, k: usize, v: f64) -> f64 {
        let g = s.grips[k];
        if g.stuck || g.direction == 0.0 {
            return 0.0;
        }
        let law = if k == 0 { &crane.trolley_friction } else { &crane.carriage_friction };
        let friction = match (crane.friction_enabled, self.stick_slip) {
            (false, _) => 0.0,
            (true, true) => law.sliding_force(v, g.direction),
            (true, false) => law.force(v),
        };
        s.brakes[k].force(&self.brakes[k]) * g.direction + friction
    }

    /// q̈ with the stuck drives held, the end stops on the others; λ per drive (the holds'
    /// forces, 0 where free).
    fn acceleration(
        crane: &Crane,
        x: &CraneState,
        angles: &Angles,
        friction: (f64, f64),
        u: &DriveForces,
        load_force: f64,
        stuck: [bool; 2],
    ) -> Option<(Vec4, [f64; 2], Contacts)> {
        let terms = StateTerms { angles: *angles, friction };
        let m = Ldl4::of(&crane.p.mass_matrix_with(angles, x.q[B_C]))?;
        let mut rhs = crane.rhs(x, u, &terms);
        if load_force != 0.0 {
            // Q = F ∂y_L/∂q: the force on the load's centre of gravity in each coordinate.
            let (l, s, b) = (crane.p.l_R0, crane.p.s_L, x.q[B_C]);
            rhs += Vec4::new(1.0, l * angles.cos_r, angles.cos_l, s * angles.cos_l - b * angles.sin_l) * load_force;
        }
        let free = m.solve(&rhs);
        let dir = [0, 1].map(|k| if stuck[k] { None } else { crane.at_stop(k, x) });
        let mut stop = [0, 1].map(|k| dir[k].is_some_and(|d| free[STOP_COORDS[k]] * d > 0.0));
        loop {
            let active = [stuck[0] || stop[0], stuck[1] || stop[1]];
            if active == [false, false] {
                return Some((free, [0.0; 2], Contacts::default()));
            }
            let (a, lambda) = Crane::project(&m, &free, active)?;
            // A stop can only push; a hold pulls and pushes.
            let pulling = [0, 1].map(|k| stop[k] && lambda[k] * dir[k].unwrap_or(0.0) > 0.0);
            if pulling == [false, false] {
                let held = [0, 1].map(|k| if stuck[k] { lambda[k] } else { 0.0 });
                return Some((a, held, Contacts { trolley: stop[0], carriage: stop[1] }));
            }
            for k in 0..2 {
                stop[k] &= !pulling[k];
            }
        }
    }

    /// One substep of length h from `e`: brakes advanced, phases switched, classical
    /// Runge–Kutta with the phases held, end stops, and the drives that stopped stuck.
    pub fn substep(
        &self,
        crane: &Crane,
        s: &mut HoldState,
        e: &EvaluatedState,
        u: &DriveForces,
        inputs: &HoldInputs,
        h: f64,
    ) -> Option<(CraneState, Contacts)> {
        let x = e.state();
        let qd = |x: &CraneState, k: usize| x.qd[STOP_COORDS[k]];
        for k in 0..2 {
            s.brakes[k] = s.brakes[k].advanced(&self.brakes[k], inputs.close[k], h);
        }
        let capacity = self.capacity(crane, s);
        if !s.engaged {
            // Entering: a drive at rest is stuck (and breaks away below if it must).
            s.grips = [0, 1].map(|k| Grip { stuck: qd(x, k) == 0.0, direction: sign(qd(x, k)) });
            s.engaged = true;
        }
        for k in 0..2 {
            let g = &mut s.grips[k];
            if !g.stuck && qd(x, k) != 0.0 {
                g.direction = sign(qd(x, k));
            }
        }
        let angles = e.terms().angles;
        let friction_at = |s: &HoldState, x: &CraneState| {
            (self.resisting(crane, s, 0, x.qd[STOP_COORDS[0]]), self.resisting(crane, s, 1, x.qd[STOP_COORDS[1]]))
        };
        // Stuck → sliding where the hold cannot take the force (twice: releasing one drive
        // changes the other's).
        let mut lambda = [0.0; 2];
        for _ in 0..2 {
            let stuck = s.grips.map(|g| g.stuck);
            let (_, l, _) = Self::acceleration(crane, x, &angles, friction_at(s, x), u, inputs.load_force, stuck)?;
            lambda = l;
            let mut changed = false;
            for k in 0..2 {
                if stuck[k] && lambda[k].abs() > capacity[k] {
                    s.grips[k] = Grip { stuck: false, direction: -sign(lambda[k]) };
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        let stuck = s.grips.map(|g| g.stuck);
        let derivative = |xs: &CraneState, a: &Angles| {
            Self::acceleration(crane, xs, a, friction_at(s, xs), u, inputs.load_force, stuck)
                .map(|(qdd, _, _)| CraneState { q: xs.qd, qd: qdd })
        };
        let add = |a: &CraneState, k: &CraneState, f: f64| CraneState { q: a.q + k.q * f, qd: a.qd + k.qd * f };
        let stage = |k: &CraneState, f: f64| {
            let xs = add(x, k, f);
            derivative(&xs, &angles.turned(f * k.q[PHI_R], f * k.q[PHI_L]))
        };
        let k1 = derivative(x, &angles)?;
        let k2 = stage(&k1, 0.5 * h)?;
        let k3 = stage(&k2, 0.5 * h)?;
        let k4 = stage(&k3, h)?;
        let mut next = crate::stages::rk4_combination(x, [&k1, &k2, &k3, &k4], h);
        // The end stops, as the ordinary step has them.
        let hit = crane.clamp_to_stops(&mut next);
        if hit.contains(&true) {
            next.qd = crane.impact(&next, u, hit, h)?;
        }
        // Sliding → stuck where the drive stopped and something holds it; a stuck drive that
        // an impact moved is held again. Its velocity goes by an impulse through M.
        for (k, (g, &h)) in s.grips.iter_mut().zip(&capacity).enumerate() {
            if !g.stuck && h > 0.0 && g.direction != 0.0 && qd(&next, k) * g.direction <= 0.0 {
                *g = Grip { stuck: true, direction: 0.0 };
            }
        }
        let held = s.grips.map(|g| g.stuck);
        if (0..2).any(|k| held[k] && qd(&next, k) != 0.0) {
            let m = Ldl4::of(&crane.p.mass_matrix(&next.q))?;
            let active = [held[0] || hit[0], held[1] || hit[1]];
            next.qd = Crane::project(&m, &next.qd, active)?.0;
        }
        let (f0, f1) = friction_at(s, &next);
        s.resisting = [if held[0] { -lambda[0] } else { f0 }, if held[1] { -lambda[1] } else { f1 }];
        let contacts =
            Contacts { trolley: crane.at_stop(0, &next).is_some(), carriage: crane.at_stop(1, &next).is_some() };
        let finite = next.q.iter().chain(next.qd.iter()).all(|v| v.is_finite());
        finite.then_some((next, contacts))
    }
}

/// ±1 by the sign of v, 0 at 0.
fn sign(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::Y_T;

    fn crane() -> Crane {
        crate::CranePlant::crane_from(&fmu::Values::from_start(crate::variables::VARIABLES))
    }

    fn holding(stick_slip: bool) -> Holding {
        let brake = |f| BrakeParameters { holding_force: f, close_time: 0.2, open_time: 0.1 };
        Holding { brakes: [brake(3000.0), brake(3140.0)], stick_slip }
    }

    /// Runs `steps` substeps of 1 ms with constant drive forces; returns the end state and
    /// how often each drive's phase changed.
    fn run(
        c: &Crane,
        h: &Holding,
        s: &mut HoldState,
        x: CraneState,
        u: DriveForces,
        inputs: HoldInputs,
        steps: usize,
    ) -> (CraneState, [usize; 2]) {
        let mut e = c.evaluated(x);
        let mut changes = [0; 2];
        for _ in 0..steps {
            let before = s.grips.map(|g| g.stuck);
            let (next, _) = h.substep(c, s, &e, &u, &inputs, 1e-3).unwrap();
            for k in 0..2 {
                changes[k] += usize::from(s.grips[k].stuck != before[k]);
            }
            e = c.evaluated(next);
        }
        (*e.state(), changes)
    }

    #[test]
    fn a_brake_closes_and_opens_over_its_stated_times() {
        let p = BrakeParameters { holding_force: 1000.0, close_time: 0.2, open_time: 0.1 };
        let mut b = Brake::default();
        for _ in 0..199 {
            b = b.advanced(&p, true, 1e-3);
        }
        assert!(!b.closed() && (b.force(&p) - 995.0).abs() < 1e-9, "{b:?}");
        b = b.advanced(&p, true, 1e-3).advanced(&p, true, 1e-3);
        assert!(b.closed() && b.force(&p) == 1000.0);
        for _ in 0..50 {
            b = b.advanced(&p, false, 1e-3);
        }
        assert!((b.engagement - 0.5).abs() < 1e-9, "{b:?}");
        let instant = BrakeParameters { close_time: 0.0, open_time: 0.0, ..p };
        assert!(Brake::default().advanced(&instant, true, 1e-3).closed());
        assert_eq!(Brake { engagement: 1.0 }.advanced(&instant, false, 1e-3).engagement, 0.0);
    }

    #[test]
    fn off_by_default_and_on_for_a_command_an_engaged_brake_stiction_or_a_push() {
        let (h, s) = (holding(false), HoldState::default());
        assert!(!h.needed(&s, &HoldInputs::default()));
        assert!(h.needed(&s, &HoldInputs { close: [false, true], load_force: 0.0 }));
        assert!(h.needed(&s, &HoldInputs { close: [false; 2], load_force: 200.0 }));
        let engaged = HoldState { brakes: [Brake { engagement: 1e-9 }, Brake::default()], ..s };
        assert!(h.needed(&engaged, &HoldInputs::default()));
        assert!(holding(true).needed(&s, &HoldInputs::default()));
    }

    #[test]
    fn a_closed_brake_holds_below_its_force_exactly_and_slips_beyond_it() {
        let c = crane();
        let h = holding(false);
        // Engaged and stuck from the start, so that each phase change counts.
        let closed = HoldState {
            brakes: [Brake { engagement: 1.0 }; 2],
            grips: [Grip { stuck: true, direction: 0.0 }; 2],
            engaged: true,
            ..Default::default()
        };
        let rest = CraneState { q: Vec4::new(0.5, 0.0, 0.0, 0.0), qd: Vec4::zeros() };
        let inputs = HoldInputs { close: [true; 2], load_force: 0.0 };
        // 2900 N against a 3000 N brake: the drives do not move, to the bit (the load takes
        // the reaction to rounding: 1e-17 rad).
        let mut s = closed;
        let (x, changes) = run(&c, &h, &mut s, rest, DriveForces { trolley: 2900.0, carriage: -3000.0 }, inputs, 500);
        assert_eq!((x.q[Y_T], x.q[B_C], x.qd[Y_T], x.qd[B_C]), (0.5, 0.0, 0.0, 0.0));
        assert!(x.q.amax() == 0.5 && (x.q - rest.q).amax() < 1e-12 && x.qd.amax() < 1e-12, "{x:?}");
        assert_eq!(changes, [0, 0]);
        assert!((s.resisting[0] - 2900.0).abs() < 1e-9 && (s.resisting[1] + 3000.0).abs() < 1e-9, "{:?}", s.resisting);
        // 3100 N: it slips at once and keeps sliding against brake and friction.
        let mut s = closed;
        let (x, changes) = run(&c, &h, &mut s, rest, DriveForces { trolley: 3100.0, carriage: 0.0 }, inputs, 500);
        assert!(x.qd[Y_T] > 0.0 && x.q[Y_T] > 0.5, "{x:?}");
        assert_eq!(changes[0], 1);
        assert!(s.resisting[0] > 3000.0, "brake and friction: {:?}", s.resisting);
        // The brake stops a sliding drive and then holds it: one change, to stuck.
        let mut s = HoldState {
            grips: [Grip { stuck: false, direction: 1.0 }, Grip { stuck: true, direction: 0.0 }],
            ..closed
        };
        let moving = CraneState { qd: Vec4::new(0.05, 0.0, 0.0, 0.0), ..rest };
        let (x, changes) = run(&c, &h, &mut s, moving, DriveForces { trolley: 0.0, carriage: 0.0 }, inputs, 2000);
        assert_eq!(changes[0], 1);
        assert!(s.grips[0].stuck && x.qd[Y_T] == 0.0, "{x:?}");
        // 1500 kg + J_MT k_GT^2 + the load stopped by 3000 N + friction from 5 cm/s: within a
        // few mm (the load swings on).
        assert!(x.q[Y_T] - 0.5 < 1e-3, "{x:?}");
    }

    #[test]
    fn stick_slip_friction_holds_below_breakaway_where_the_regularised_law_creeps() {
        let c = crane();
        let rest = CraneState { q: Vec4::zeros(), qd: Vec4::zeros() };
        let inputs = HoldInputs::default();
        // 300 N on the trolley: below F_s = 350 N, above F_c = 250 N.
        let u = DriveForces { trolley: 300.0, carriage: 0.0 };
        let mut s = HoldState::default();
        let (x, _) = run(&c, &holding(true), &mut s, rest, u, inputs, 3000);
        assert_eq!(x.q[Y_T], 0.0);
        assert!(s.grips[0].stuck);
        // The regularised law creeps under the same force: v ≈ F / (F_s / v_ε) plus damping.
        let mut x = rest;
        for _ in 0..3000 {
            x = c.rk4_step(&x, &u, 1e-3).unwrap().0;
        }
        assert!(x.q[Y_T] > 1e-4, "{x:?}");
        // 400 N breaks it away; then slides against F_c and damping.
        let mut s = HoldState { grips: [Grip { stuck: true, direction: 0.0 }; 2], engaged: true, ..Default::default() };
        let (x, changes) =
            run(&c, &holding(true), &mut s, rest, DriveForces { trolley: 400.0, carriage: 0.0 }, inputs, 1000);
        assert_eq!(changes[0], 1);
        assert!(x.qd[Y_T] > 0.0, "{x:?}");
    }

    #[test]
    fn a_push_on_the_load_swings_it_and_the_brakes_hold_the_drives() {
        let c = crane();
        let mut s = HoldState { brakes: [Brake { engagement: 1.0 }; 2], ..Default::default() };
        let rest = CraneState { q: Vec4::zeros(), qd: Vec4::zeros() };
        let push = HoldInputs { close: [true; 2], load_force: 200.0 };
        let (x, _) = run(&c, &holding(false), &mut s, rest, DriveForces { trolley: 0.0, carriage: 0.0 }, push, 100);
        // 20 N s on the load of 930 kg: about 2 cm/s at the load, the drives held.
        let v_load = x.qd[PHI_R] * c.p.l_R0;
        assert!((0.01..0.03).contains(&v_load), "{x:?}");
        assert_eq!((x.q[Y_T], x.q[B_C]), (0.0, 0.0));
        assert!(s.grips.iter().all(|g| g.stuck));
    }
}
