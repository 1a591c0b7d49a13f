//! The plant hoists (`hoist = true`): the 5-DOF model of [`model`] replaces the fixed-rope
//! one, driven by the hoist motor torque `tau_MH` besides the trolley and carriage torques.
//! This module maps it to the FMI variables: the drum encoder (l_R0_meas, dl_R), the load
//! cell (m_L_meas with a first-order lag), the load changes (the tunable m_L), the rope's end
//! stops and the slack-rope report. With `hoist = false` none of it exists
//! (`CranePlant::hoist` is `None`) and the fixed-rope plant runs as before, bit for bit.
//!
//! A rope that would go slack (F_R < 0) is reported, not modelled: the flag `rope_slack`
//! rises and the plant warns once per onset, and the rigid rope of the model keeps holding
//! the load (as a rod would) until F_R is positive again; the motion while the flag is up is
//! not a real crane's, which a controller or a test must treat as a failure.

pub mod model;

use fmu::{Context, FromValues, ModelError, StateError, StateReader, StateWriter, Values};

use crate::dynamics::Travel;
use crate::variables::*;
use crate::{quantise, Sensors, END_STOP_HYSTERESIS};
use crane_interface::{DriveFriction, HoistDrive, Mechanics};
use model::{
    HoistCrane, HoistForces, HoistParameters, HoistState, HoistTerms, Stops, Vec5, B_C, PHI_L, PHI_R, STOPS, Y_T,
};
/// The rope length's index in q (`L_R` is its output).
const ROPE: usize = model::L_R;

/// The hoisting plant's state besides q, q̇: what its outputs report.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HoistPlant {
    pub crane: HoistCrane,
    pub x: HoistState,
    /// The state-only terms of `x` (None until a step has computed them, and after a load
    /// change): the outputs' and the next substep's first stage's.
    terms: Option<HoistTerms>,
    /// Contact flags of the trolley, the rope and the carriage (held until the coordinate
    /// has left its stop by [`END_STOP_HYSTERESIS`]).
    contacts: Stops,
    /// F_R at the current state with the last applied inputs.
    rope_force: f64,
    slack: bool,
    /// The load cell's lagged reading of m_L (before its relative error).
    load_cell: f64,
    load_cell_time: f64,
    /// The drum encoder's rope speed output and its noise generator.
    rope_speed: f64,
    rope_speed_noise: f64,
    rng: u64,
}

/// What a step tells the user: a stop reached (trolley, rope, carriage), the rope going
/// slack (its force), the load changed (from, to).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepEvents {
    pub reached: Stops,
    pub slack_onset: Option<f64>,
    pub load_change: Option<(f64, f64)>,
}

/// The drives' motor forces at the inputs.
fn forces(p: &HoistParameters, v: &Values) -> HoistForces {
    HoistForces {
        trolley: p.mechanics.k_GT * v.real(TAU_MT),
        hoist: p.drive.k_GH * v.real(TAU_MH),
        carriage: p.mechanics.k_GC * v.real(TAU_MC),
    }
}

/// The 4-DOF coordinates' positions and rates of a 5-DOF state, in the order of the
/// measurements (y_T, φ_R, b_C, φ_L).
fn fixed_rope_view(x: &HoistState) -> ([f64; 4], [f64; 4]) {
    let pick = |v: &Vec5| [v[Y_T], v[PHI_R], v[B_C], v[PHI_L]];
    (pick(&x.q), pick(&x.qd))
}

impl HoistPlant {
    /// The hoisting plant these values describe, if the hoist is on.
    pub fn from_values(v: &Values) -> Option<HoistPlant> {
        if !v.boolean(HOIST_ON) {
            return None;
        }
        let [trolley, carriage] = DriveFriction::from_values(v, FRICTION).drives();
        let drive = HoistDrive::from_values(v, HOIST_DRIVE);
        let regularisation = DriveFriction::from_values(v, FRICTION).v_friction_reg;
        let crane = HoistCrane {
            p: HoistParameters { mechanics: Mechanics::from_values(v, MECHANICS), drive, m_L: v.real(M_L) },
            friction: [trolley, drive.friction(regularisation), carriage],
            friction_enabled: v.boolean(FRICTION_ENABLED),
            travel: [
                Travel { min: v.real(Y_T_MIN), max: v.real(Y_T_MAX) },
                Travel { min: v.real(L_R_MIN), max: v.real(L_R_MAX) },
                Travel { min: v.real(B_C_MIN), max: v.real(B_C_MAX) },
            ],
        };
        let x = HoistState {
            q: Vec5::new(v.real(Y_T_0), v.real(L_R0), v.real(PHI_R_0), v.real(B_C_0), v.real(PHI_L_0)),
            qd: Vec5::new(v.real(V_T_0), 0.0, v.real(OMEGA_R_0), v.real(V_C_0), v.real(OMEGA_L_0)),
        };
        let seed = u64::from(v.integer(VELOCITY_NOISE_SEED) as u32) ^ 0x486f_6973_7421;
        Some(HoistPlant {
            crane,
            x,
            terms: None,
            contacts: [false; 3],
            rope_force: 0.0,
            slack: false,
            load_cell: v.real(M_L),
            load_cell_time: v.real(T_LOAD_CELL),
            rope_speed: 0.0,
            rope_speed_noise: v.real(VELOCITY_NOISE_DL_R),
            rng: seed,
        })
    }

    /// What the ranges of single variables cannot check.
    pub fn validate(v: &Values) -> Result<(), ModelError> {
        let (lo, hi, l0) = (v.real(L_R_MIN), v.real(L_R_MAX), v.real(L_R0));
        if lo >= hi {
            return Err(ModelError::new(format!("l_R_min = {lo} must be below l_R_max = {hi}")));
        }
        if !(lo..=hi).contains(&l0) {
            return Err(ModelError::new(format!(
                "the initial rope length l_R0 = {l0} lies outside [l_R_min, l_R_max] = [{lo}, {hi}]"
            )));
        }
        let d = HoistDrive::from_values(v, HOIST_DRIVE);
        if d.F_static_H < d.F_coulomb_H {
            return Err(ModelError::new(format!(
                "F_static_H = {} N is below F_coulomb_H = {} N: static friction is at least the Coulomb friction",
                d.F_static_H, d.F_coulomb_H
            )));
        }
        Ok(())
    }

    /// Refuses a hoist whose friction is too stiff for the substeps: at rest the friction
    /// acts as a damper F_s/v_ε (plus d_H) on the lightest rope mode, J_MH k_GH² plus the
    /// empty hook; classical Runge–Kutta stays stable for h·rate below 2.78 on the real axis.
    pub fn check_integration(&self, h: f64, m_hook: f64) -> Result<(), ModelError> {
        let f = &self.crane.friction[1];
        let slope =
            if self.crane.friction_enabled { f.static_.max(f.coulomb) / f.regularisation_velocity } else { 0.0 };
        let mass = self.crane.p.hoist_inertia() + m_hook.min(self.crane.p.m_L);
        let rate = (slope + self.crane.p.drive.d_H) / mass;
        if rate * h > 2.5 {
            return Err(ModelError::new(format!(
                "max_substep = {h} s is too long for the hoist: its friction and damping ((F_static_H/v_friction_reg + d_H) = \
                 {:.3e} N.s/m) on J_MH*k_GH^2 + m_hook = {mass:.3e} kg decay at {rate:.3e} 1/s; a shorter max_substep is needed",
                slope + self.crane.p.drive.d_H
            )));
        }
        Ok(())
    }

    /// At initialisation: the rope force and the stops at the initial state and inputs.
    pub fn start(&mut self, values: &Values) -> Result<(), ModelError> {
        let (qdd, stops) = self
            .crane
            .acceleration(&self.x, &forces(&self.crane.p, values))
            .ok_or_else(|| ModelError::new("the mass matrix is not positive definite at the initial state"))?;
        self.contacts = std::array::from_fn(|k| {
            let (j, t) = (STOPS[k], self.crane.travel[k]);
            stops[k] || self.x.q[j] == t.min || self.x.q[j] == t.max
        });
        self.rope_force = self.crane.p.rope_force(&self.x, &qdd);
        self.slack = self.rope_force < 0.0;
        self.rope_speed = 0.0;
        self.terms = None;
        Ok(())
    }

    fn gaussian(&mut self) -> f64 {
        crate::velocity_output::gaussian(&mut self.rng)
    }

    /// One communication step from t of n substeps, and what it tells the user.
    pub(crate) fn do_step(
        &mut self,
        sensors: &mut Sensors,
        values: &mut Values,
        t: f64,
        h: f64,
        n: f64,
        ctx: &Context,
    ) -> Result<(), ModelError> {
        let events = self.step(sensors, values, h, n)?;
        if sensors.fault.active() {
            // The injected fault at the new time (a freeze catches its reading), on the outputs.
            let counts = self.counts(sensors);
            sensors.fault.advance(t + h, &self.readings(sensors, counts));
            self.write_outputs(sensors, values, counts);
        }
        if let Some((from, to)) = events.load_change {
            if ctx.enabled("logLoad") {
                let what = if to > from { "picked up" } else { "set down" };
                ctx.info("logLoad", &format!("load {what} at t = {t:.6} s: m_L {from} -> {to} kg"));
            }
        }
        let what = ["trolley reached its end stop", "rope reached its length limit", "carriage reached its end stop"];
        for (k, what) in what.iter().enumerate() {
            if events.reached[k] {
                ctx.warn(&format!("the {what} (l_R = {:.4} m) at t = {:.6} s", self.x.q[ROPE], t + h));
            }
        }
        if let Some(f) = events.slack_onset {
            ctx.warn(&format!(
                "the rope goes slack at t = {:.6} s (F_R = {f:.1} N < 0): the model's rigid rope keeps holding the load, \
                 which a real rope cannot (rope_slack is raised while F_R < 0)",
                t + h
            ));
        }
        Ok(())
    }

    /// One communication step of n substeps (the outputs written), and its events.
    pub(crate) fn step(
        &mut self,
        sensors: &mut Sensors,
        values: &mut Values,
        h: f64,
        n: f64,
    ) -> Result<StepEvents, ModelError> {
        let mut events = StepEvents::default();
        let m_l = values.real(M_L);
        if m_l != self.crane.p.m_L {
            events.load_change = Some((self.crane.p.m_L, m_l));
            self.crane.p.m_L = m_l;
            // M changed with the load.
            self.terms = None;
        }
        let u = forces(&self.crane.p, values);
        let dt = h / n;
        let mut x = self.x;
        let mut contacts = self.contacts;
        let mut rope_force = self.rope_force;
        let mut slack_onset = None;
        let diverged = |x: &HoistState| {
            ModelError::new(format!(
                "the hoisting crane's state became non-finite or its mass matrix singular (q = {:?}, dq/dt = {:?}); \
                     inputs tau_MT = {}, tau_MH = {}, tau_MC = {}",
                x.q.as_slice(),
                x.qd.as_slice(),
                values.real(TAU_MT),
                values.real(TAU_MH),
                values.real(TAU_MC)
            ))
        };
        let mut terms = match self.terms {
            Some(t) => t,
            None => self.crane.terms(&x).ok_or_else(|| diverged(&x))?,
        };
        for _ in 0..n as u64 {
            let (next, stops) = self.crane.rk4_step_from(&x, &terms, &u, dt).ok_or_else(|| diverged(&x))?;
            let singular = || ModelError::new("singular mass matrix");
            terms = self.crane.terms(&next).ok_or_else(singular)?;
            let (_, _, f_r) = self.crane.acceleration_and_rope_force_from(&next, &u, &terms).ok_or_else(singular)?;
            rope_force = f_r;
            if rope_force < 0.0 && slack_onset.is_none() {
                slack_onset = Some(rope_force);
            }
            x = next;
            contacts = std::array::from_fn(|k| {
                let (j, tr) = (STOPS[k], self.crane.travel[k]);
                let near = x.q[j] - tr.min <= END_STOP_HYSTERESIS || tr.max - x.q[j] <= END_STOP_HYSTERESIS;
                stops[k] || (contacts[k] && near)
            });
        }
        events.reached = std::array::from_fn(|k| contacts[k] && !self.contacts[k]);
        let slack = slack_onset.is_some() || rope_force < 0.0;
        if !self.slack {
            events.slack_onset = slack_onset;
        }
        // The counts before the step only for velocities differenced from them.
        let differenced = sensors.velocity.mode == crate::velocity_output::Mode::Differenced;
        let before = if differenced { self.counts(sensors) } else { [0.0; 4] };
        let drum_before = if differenced { quantise(self.x.q[ROPE], sensors.position_resolution) } else { 0.0 };
        self.x = x;
        let after = self.counts(sensors);
        let drum_after = quantise(x.q[ROPE], sensors.position_resolution);
        let (_, qd4) = fixed_rope_view(&x);
        sensors.velocity.after_step(&before, &after, &qd4, h);
        self.rope_speed = match sensors.velocity.mode {
            crate::velocity_output::Mode::Exact => x.qd[ROPE],
            crate::velocity_output::Mode::Differenced => (drum_after - drum_before) / h,
            crate::velocity_output::Mode::Noisy => x.qd[ROPE] + self.rope_speed_noise * self.gaussian(),
        };
        let lag = if self.load_cell_time > 0.0 { 1.0 - (-h / self.load_cell_time).exp() } else { 1.0 };
        self.load_cell += (self.crane.p.m_L - self.load_cell) * lag;
        self.contacts = contacts;
        self.rope_force = rope_force;
        self.slack = slack;
        self.terms = Some(terms);
        self.write_outputs(sensors, values, after);
        Ok(events)
    }

    /// The measurement outputs before any injected fault (`sensor_faults`): the counts and
    /// velocities, the load cell, the drum encoder's rope length and speed.
    pub(crate) fn readings(&self, s: &Sensors, counts: [f64; 4]) -> [f64; crate::sensor_faults::SIGNALS] {
        let (_, qd4) = fixed_rope_view(&self.x);
        let measured = crane_interface::join(counts, s.velocity.velocities(&qd4));
        let rope = [
            self.load_cell * s.mass_factor,
            quantise(self.x.q[ROPE], s.position_resolution) * s.rope_length_factor,
            self.rope_speed,
        ];
        std::array::from_fn(|i| if i < 8 { measured[i] } else { rope[i - 8] })
    }

    /// The encoder counts of y_T, φ_R, b_C, φ_L.
    pub(crate) fn counts(&self, s: &Sensors) -> [f64; 4] {
        let (q, _) = fixed_rope_view(&self.x);
        let resolution = [s.position_resolution, s.angle_resolution, s.position_resolution, s.angle_resolution];
        std::array::from_fn(|i| quantise(q[i], resolution[i]))
    }

    /// Every output, from the state and what the last step left (counts: the encoder
    /// counts of the current state).
    pub(crate) fn write_outputs(&self, s: &Sensors, v: &mut Values, counts: [f64; 4]) {
        let (q4, qd4) = fixed_rope_view(&self.x);
        let mut readings = self.readings(s, counts);
        s.fault.apply(&mut readings);
        for (r, x) in MEASUREMENTS.into_iter().zip(readings) {
            v.set_real(r, x);
        }
        let (y_l, z_l) = match &self.terms {
            Some(t) => self.crane.p.load_position_from(&self.x.q, t),
            None => self.crane.p.load_position(&self.x.q),
        };
        v.set_real(Y_L, y_l);
        v.set_real(Z_L, z_l);
        v.set_real(PHI_L_EXACT, self.x.q[PHI_L]);
        v.set_real(M_L_MEAS, readings[8]);
        v.set_real(L_R0_MEAS, readings[crate::sensor_faults::ROPE_LENGTH]);
        v.set_real(L_R, self.x.q[ROPE]);
        v.set_real(DL_R, readings[crate::sensor_faults::ROPE_SPEED]);
        v.set_real(F_R, self.rope_force);
        let [f_t, f_h, f_c] = self.terms.map_or_else(|| self.crane.friction_forces(&self.x.qd), |t| t.friction);
        v.set_real(F_FT, f_t);
        v.set_real(F_FH, f_h);
        v.set_real(F_FC, f_c);
        v.set_boolean(END_STOP_T, self.contacts[0]);
        v.set_boolean(END_STOP_H, self.contacts[1]);
        v.set_boolean(END_STOP_C, self.contacts[2]);
        v.set_boolean(ROPE_SLACK, self.slack);
        for (r, x) in STATE.into_iter().zip(q4.iter().chain(qd4.iter())) {
            v.set_real(r, *x);
        }
    }

    pub fn save(&self, w: &mut StateWriter) {
        w.f64s(self.x.q.as_slice());
        w.f64s(self.x.qd.as_slice());
        for c in self.contacts {
            w.bool(c);
        }
        w.f64(self.rope_force);
        w.bool(self.slack);
        w.f64(self.crane.p.m_L);
        w.f64(self.load_cell);
        w.f64(self.rope_speed);
        w.u64(self.rng);
    }

    pub fn load(&mut self, r: &mut StateReader) -> Result<(), StateError> {
        let mut x = HoistState { q: Vec5::zeros(), qd: Vec5::zeros() };
        r.f64s(x.q.as_mut_slice())?;
        r.f64s(x.qd.as_mut_slice())?;
        let contacts = [r.bool()?, r.bool()?, r.bool()?];
        let rope_force = r.f64()?;
        let slack = r.bool()?;
        let (m_l, load_cell, rope_speed, rng) = (r.f64()?, r.f64()?, r.f64()?, r.u64()?);
        let names = ["y_T", "l_R", "phi_R", "b_C", "phi_L"];
        for (i, v) in x.q.iter().chain(x.qd.iter()).enumerate() {
            if !v.is_finite() {
                let rate = if i >= 5 { "the rate of " } else { "" };
                return Err(StateError::Invalid(format!("hoist state: {rate}{} = {v} is not finite", names[i % 5])));
            }
        }
        for (what, v) in [("F_R", rope_force), ("m_L", m_l), ("m_L_meas", load_cell), ("dl_R", rope_speed)] {
            if !v.is_finite() {
                return Err(StateError::Invalid(format!("hoist state: {what} = {v} is not finite")));
            }
        }
        for (&j, t) in STOPS.iter().zip(self.crane.travel) {
            if !(t.min..=t.max).contains(&x.q[j]) {
                return Err(StateError::Invalid(format!(
                    "hoist state: {} = {} lies outside its travel [{}, {}]",
                    names[j], x.q[j], t.min, t.max
                )));
            }
        }
        if m_l <= 0.0 {
            return Err(StateError::Invalid(format!("hoist state: m_L = {m_l} is not positive")));
        }
        self.x = x;
        self.terms = None;
        self.contacts = contacts;
        self.rope_force = rope_force;
        self.slack = slack;
        self.crane.p.m_L = m_l;
        self.load_cell = load_cell;
        self.rope_speed = rope_speed;
        self.rng = rng;
        Ok(())
    }
}

#[cfg(test)]
mod tests;
