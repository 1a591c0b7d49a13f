//! CranePlant: the bridge crane's y-axis and b-axis as an FMI 2.0 model, Co-Simulation and
//! Model Exchange. The physics is in [`dynamics`], its continuous-time view in
//! [`continuous`]; this file maps FMI variables to it (Model Exchange: `model_exchange`).

pub mod continuous;
pub mod dynamics;
mod end_stops;
pub mod hoist;
pub mod hold;
pub mod jacobian;
mod model_exchange;
pub mod sensor_faults;
mod stages;
pub mod variables;
pub mod velocity_output;

use std::sync::Arc;

use crane_interface::DriveFriction;
use dynamics::{Contacts, Crane, CraneParameters, CraneState, DriveForces, EvaluatedState, Travel, Vec4};
use fmu::{
    CoSimModel, Context, DefaultExperiment, FromValues, LogCategory, ModelError, ModelInfo, RealRef, StateError,
    StateReader, StateWriter, Values, Variable,
};
use variables::*;

/// The plant as the FMI layer sees it.
#[derive(Clone, Debug)]
pub struct CranePlant {
    crane: Crane,
    /// The state with its trigonometry and friction, shared by the outputs and the next
    /// step's first stage.
    x: EvaluatedState,
    contacts: Contacts,
    sensors: Sensors,
    max_substep: f64,
    /// The parameter values (as bits) that last passed the integration check: restoring an
    /// FMU state re-runs initialisation, which then skips the check when they are unchanged.
    checked: Option<Arc<[u64]>>,
    /// Model Exchange: the crane with and without stops, and which drives the stops hold.
    view: continuous::ContinuousView,
    mode: continuous::Mode,
    /// The hoisting plant when `hoist` is on (then it, not `crane`, steps and reports).
    hoist: Option<hoist::HoistPlant>,
    /// Brakes, stiction and the push on the load (crate::hold; Co-Simulation).
    holding: hold::Holding,
    hold: hold::HoldState,
}

/// Every parameter as bits: what the integration check depends on.
fn parameter_key(v: &Values) -> Vec<u64> {
    VARIABLES
        .iter()
        .enumerate()
        .filter(|(_, var)| var.causality == fmu::Causality::Parameter)
        .map(|(vr, var)| v.raw(vr as u32, var.kind).bits())
        .collect()
}

/// How far (m) a drive must leave its end stop before its contact flag drops: well above the
/// microns a load swinging against a resting drive lifts it by, well below any travel a
/// controller commands.
pub const END_STOP_HYSTERESIS: f64 = 1e-4;

/// How the plant's measurements deviate from the truth.
#[derive(Clone, Copy, Debug)]
struct Sensors {
    position_resolution: f64,
    angle_resolution: f64,
    mass_factor: f64,
    rope_length_factor: f64,
    velocity: velocity_output::VelocitySensor,
    /// An injected fault of one output ([`sensor_faults`]).
    fault: sensor_faults::SensorFault,
}

/// x rounded to a multiple of `resolution` (0 = exact). A resolution so fine against x that
/// x/resolution is already an integer in floating point (|x/r| >= 2^52) changes nothing, and
/// computing round(x/r)·r would overflow for tiny r (1e-310: x/r = inf): x is exact then.
fn quantise(x: f64, resolution: f64) -> f64 {
    const EXACT_BEYOND: f64 = 4_503_599_627_370_496.0; // 2^52
    if resolution > 0.0 {
        let steps = x / resolution;
        if steps.abs() < EXACT_BEYOND {
            return steps.round() * resolution;
        }
    }
    x
}

impl CranePlant {
    /// The physical plant described by these values (not yet validated).
    pub fn crane_from(v: &Values) -> Crane {
        let [trolley_friction, carriage_friction] = DriveFriction::from_values(v, FRICTION).drives();
        Crane {
            p: CraneParameters::from_values(v),
            trolley_friction,
            carriage_friction,
            friction_enabled: v.boolean(FRICTION_ENABLED),
            trolley_travel: Travel { min: v.real(Y_T_MIN), max: v.real(Y_T_MAX) },
            carriage_travel: Travel { min: v.real(B_C_MIN), max: v.real(B_C_MAX) },
        }
    }

    fn holding_from(v: &Values, crane: &Crane) -> hold::Holding {
        let brake = |torque: RealRef, k_g: f64| hold::BrakeParameters {
            holding_force: k_g * v.real(torque),
            close_time: v.real(BRAKE_CLOSE_TIME),
            open_time: v.real(BRAKE_OPEN_TIME),
        };
        hold::Holding {
            brakes: [brake(BRAKE_TORQUE_T, crane.p.k_GT), brake(BRAKE_TORQUE_C, crane.p.k_GC)],
            stick_slip: v.boolean(STICK_SLIP),
        }
    }

    fn initial_state(v: &Values) -> CraneState {
        CraneState {
            q: Vec4::new(v.real(Y_T_0), v.real(PHI_R_0), v.real(B_C_0), v.real(PHI_L_0)),
            qd: Vec4::new(v.real(V_T_0), v.real(OMEGA_R_0), v.real(V_C_0), v.real(OMEGA_L_0)),
        }
    }

    /// Checks what single-variable ranges cannot: relations between parameters.
    fn validate(v: &Values) -> Result<(), ModelError> {
        if v.boolean(HOIST_ON) {
            hoist::HoistPlant::validate(v)?;
        }
        let name = |r: RealRef| VARIABLES[r.vr() as usize].name;
        for (lo, hi) in [(Y_T_MIN, Y_T_MAX), (B_C_MIN, B_C_MAX)] {
            if v.real(lo) >= v.real(hi) {
                return Err(ModelError::new(format!(
                    "{} = {} must be below {} = {}",
                    name(lo),
                    v.real(lo),
                    name(hi),
                    v.real(hi)
                )));
            }
        }
        for (x0, lo, hi) in [(Y_T_0, Y_T_MIN, Y_T_MAX), (B_C_0, B_C_MIN, B_C_MAX)] {
            if !(v.real(lo)..=v.real(hi)).contains(&v.real(x0)) {
                return Err(ModelError::new(format!(
                    "{} = {} lies outside the travel [{}, {}]",
                    name(x0),
                    v.real(x0),
                    v.real(lo),
                    v.real(hi)
                )));
            }
        }
        for (c, s) in DriveFriction::COULOMB_STATIC.map(|(c, s)| (FRICTION[c], FRICTION[s])) {
            if v.real(s) < v.real(c) {
                return Err(ModelError::new(format!(
                    "{} = {} N is below {} = {} N: static friction is at least the Coulomb friction",
                    name(s),
                    v.real(s),
                    name(c),
                    v.real(c)
                )));
            }
        }
        Ok(())
    }

    /// Initialisation: validates, builds the model at the initial state, writes the outputs.
    fn start(&mut self, values: &mut Values, check_integration: bool) -> Result<(), ModelError> {
        Self::validate(values)?;
        let mut fresh = Self::new(values);
        let (_, contacts) = fresh
            .crane
            .acceleration(fresh.x.state(), &DriveForces { trolley: 0.0, carriage: 0.0 })
            .ok_or_else(|| ModelError::new("the mass matrix is not positive definite at the initial state"))?;
        fresh.checked = self.checked.clone();
        if check_integration {
            let key = parameter_key(values);
            if fresh.checked.as_deref() != Some(&key[..]) {
                Self::check_integration(&fresh.crane, fresh.x.state(), fresh.max_substep)?;
                fresh.checked = Some(key.into());
            }
        }
        if let Some(h) = fresh.hoist.as_mut() {
            h.start(values)?;
            if check_integration {
                h.check_integration(fresh.max_substep, values.real(HOIST_DRIVE[6]))?;
            }
        }
        let q = fresh.x.state().q;
        fresh.contacts = Contacts {
            trolley: contacts.trolley
                || q[dynamics::Y_T] == fresh.crane.trolley_travel.min
                || q[dynamics::Y_T] == fresh.crane.trolley_travel.max,
            carriage: contacts.carriage
                || q[dynamics::B_C] == fresh.crane.carriage_travel.min
                || q[dynamics::B_C] == fresh.crane.carriage_travel.max,
        };
        *self = fresh;
        let qd = self.x.state().qd;
        self.sensors.velocity.start(&[qd[0], qd[1], qd[2], qd[3]]);
        self.write_outputs(values);
        Ok(())
    }

    /// Refuses parameters for which the Runge-Kutta substeps of `max_substep` would diverge:
    /// the motion is linearised at the initial state and, with the initial velocities, at
    /// configurations over the whole range the angles can swing through (7 x 7 angles, both
    /// ends of the carriage stroke). Light or stiff modes depend on the configuration: where
    /// rope and load are aligned only the carriage drive's inertia J_MC*k_GC^2 resists the
    /// carriage, and a load with small J_Lx has a nearly massless mode where its lever and the
    /// rope line up.
    fn check_integration(crane: &Crane, x0: &CraneState, h: f64) -> Result<(), ModelError> {
        let angles = [-3.0, -2.0, -1.0, 0.0, 1.0, 2.0, 3.0];
        let sampled = angles.iter().flat_map(|&r| angles.iter().flat_map(move |&l| [(r, l, false), (r, l, true)])).map(
            |(r, l, upper)| {
                let b = if upper { crane.carriage_travel.max } else { crane.carriage_travel.min };
                CraneState { q: Vec4::new(x0.q[dynamics::Y_T], r, b, l), qd: x0.qd }
            },
        );
        let Some((x, (rk4, exact))) =
            std::iter::once(*x0).chain(sampled).find_map(|x| crane.integration_divergence(&x, h).map(|g| (x, g)))
        else {
            return Ok(());
        };
        Err(ModelError::new(format!(
            "max_substep = {h} s is too long for these parameters: linearised at phi_R = {}, b_C = {}, phi_L = {}, the Runge-Kutta \
             substeps would grow a disturbance by a factor {rk4:.3e} per substep where the motion itself grows it by {exact:.3e} \
             (a light or stiff mode: small J_MC*k_GC^2 or J_Lx, large damping or friction/v_friction_reg); a shorter max_substep is needed",
            x.q[dynamics::PHI_R],
            x.q[dynamics::B_C],
            x.q[dynamics::PHI_L],
        )))
    }

    /// Equal substeps no longer than max_substep; the tiny slack keeps h = max_substep from
    /// becoming two substeps through rounding.
    fn substeps(&self, h: f64) -> f64 {
        ((h / self.max_substep) * (1.0 - 1e-12)).ceil().max(1.0)
    }

    /// The position and angle outputs: the state quantised as the encoders count.
    fn counts(&self) -> [f64; 4] {
        let (q, s) = (&self.x.state().q, &self.sensors);
        let resolution = [s.position_resolution, s.angle_resolution, s.position_resolution, s.angle_resolution];
        std::array::from_fn(|i| quantise(q[i], resolution[i]))
    }

    /// The contact flags after a substep: a drive that touched its stop counts as in contact
    /// until it has left the stop by more than [`END_STOP_HYSTERESIS`], so a load swinging
    /// against a drive resting on its stop (lifting it off by microns for a step) is one
    /// contact, one warning, not one per step.
    fn held_contacts(&self, was: Contacts, now: Contacts, q: Vec4) -> Contacts {
        let near = |x: f64, t: Travel| x - t.min <= END_STOP_HYSTERESIS || t.max - x <= END_STOP_HYSTERESIS;
        Contacts {
            trolley: now.trolley || (was.trolley && near(q[dynamics::Y_T], self.crane.trolley_travel)),
            carriage: now.carriage || (was.carriage && near(q[dynamics::B_C], self.crane.carriage_travel)),
        }
    }

    /// The outputs, with the measurements of the current state before any fault already
    /// known (a step has them for the fault injection: one quantisation per step, not two).
    fn write_outputs_with(&self, v: &mut Values, mut readings: [f64; sensor_faults::SIGNALS]) {
        let (q, qd) = (&self.x.state().q, &self.x.state().qd);
        let s = &self.sensors;
        s.fault.apply(&mut readings);
        for (r, x) in MEASUREMENTS.into_iter().zip(readings) {
            v.set_real(r, x);
        }
        v.set_real(Y_L, self.crane.load_position(&self.x));
        v.set_real(PHI_L_EXACT, q[dynamics::PHI_L]);
        v.set_real(M_L_MEAS, readings[8]);
        v.set_real(L_R0_MEAS, readings[sensor_faults::ROPE_LENGTH]);
        let (f_ft, f_fc) =
            if self.hold.engaged { (self.hold.resisting[0], self.hold.resisting[1]) } else { self.x.terms().friction };
        v.set_real(F_FT, f_ft);
        v.set_real(F_FC, f_fc);
        let h = &self.hold;
        v.set_boolean(BRAKE_CLOSED_T, h.brakes[0].closed());
        v.set_boolean(BRAKE_CLOSED_C, h.brakes[1].closed());
        v.set_real(BRAKE_ENGAGEMENT_T, h.brakes[0].engagement);
        v.set_real(BRAKE_ENGAGEMENT_C, h.brakes[1].engagement);
        v.set_boolean(STUCK_T, h.engaged && h.grips[0].stuck);
        v.set_boolean(STUCK_C, h.engaged && h.grips[1].stuck);
        v.set_boolean(END_STOP_T, self.contacts.trolley);
        v.set_boolean(END_STOP_C, self.contacts.carriage);
        // The hoist's outputs of the fixed rope.
        v.set_real(L_R, self.crane.p.l_R0);
        v.set_real(DL_R, readings[sensor_faults::ROPE_SPEED]);
        v.set_real(Z_L, self.crane.load_height(&self.x));
        v.set_real(F_R, 0.0);
        v.set_real(F_FH, 0.0);
        v.set_boolean(ROPE_SLACK, false);
        v.set_boolean(END_STOP_H, false);
        for (r, x) in STATE.into_iter().zip(q.iter().chain(qd.iter())) {
            v.set_real(r, *x);
        }
    }

    /// The measurement outputs before any injected fault: the counts, the velocity sensor's
    /// velocities, the measured load mass, the fixed rope's length and speed 0.
    fn readings(&self, counts: [f64; 4]) -> [f64; sensor_faults::SIGNALS] {
        let (qd, s) = (&self.x.state().qd, &self.sensors);
        let measured = crane_interface::join(counts, s.velocity.velocities(&[qd[0], qd[1], qd[2], qd[3]]));
        let rope = [self.crane.p.m_L * s.mass_factor, self.crane.p.l_R0 * s.rope_length_factor, 0.0];
        std::array::from_fn(|i| if i < 8 { measured[i] } else { rope[i - 8] })
    }

    /// Current true state (for tests and tools linking the plant as a library).
    pub fn state(&self) -> &CraneState {
        self.x.state()
    }
}

impl CoSimModel for CranePlant {
    const INFO: ModelInfo = ModelInfo {
        model_name: "CranePlant",
        model_identifier: "CranePlant",
        description: "Bridge crane y-axis and b-axis: trolley, rope, carriage of the orientation unit and load, nonlinear 4-DOF multibody model with drive friction and end stops (Aschemann et al., IFAC 2002)",
        version: env!("CARGO_PKG_VERSION"),
        author: "Crane trajectory control project",
        license: "MIT OR Apache-2.0",
        default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 30.0, step_size: 1e-3 },
        log_categories: &[
            LogCategory { name: "logEndStops", description: "A drive reaching or leaving an end stop" },
            LogCategory { name: "logLoad", description: "The load mass m_L changing (a pick-up or a set-down; hoist on)" },
        ],
        documentation: concat!(
            include_str!("doc_intro.html"),
            "<figure>\n",
            include_str!("../../docs/crane.svg"),
            "<figcaption>Coordinates, angles and signs (all drawn positive).</figcaption>\n</figure>\n",
            include_str!("../../docs/wiring.html"),
            include_str!("doc_body.html")
        ),
    };
    const VARIABLES: &'static [Variable] = VARIABLES;
    const MODEL_EXCHANGE: Option<fmu::ModelExchange> = Some(fmu::ModelExchange {
        number_of_event_indicators: continuous::EVENT_INDICATORS as u32,
        provides_directional_derivative: true,
        derivative_dependencies: model_exchange::DERIVATIVE_DEPENDENCIES,
    });

    fn new(values: &Values) -> Self {
        let crane = Self::crane_from(values);
        CranePlant {
            x: crane.evaluated(Self::initial_state(values)),
            crane,
            contacts: Contacts::default(),
            sensors: Sensors {
                position_resolution: values.real(ENCODER_RESOLUTION_POSITION),
                angle_resolution: values.real(ENCODER_RESOLUTION_ANGLE),
                mass_factor: 1.0 + values.real(M_L_MEAS_ERROR),
                rope_length_factor: 1.0 + values.real(L_R0_MEAS_ERROR),
                velocity: velocity_output::VelocitySensor::new(
                    // Out-of-range values never pass the layer's range check.
                    velocity_output::Mode::from_integer(values.enumeration(VELOCITY_OUTPUT))
                        .unwrap_or(velocity_output::Mode::Exact),
                    [VELOCITY_NOISE_V_T, VELOCITY_NOISE_OMEGA_R, VELOCITY_NOISE_V_C, VELOCITY_NOISE_OMEGA_L]
                        .map(|r| values.real(r)),
                    values.integer(VELOCITY_NOISE_SEED),
                ),
                fault: sensor_faults::SensorFault::from_values(values),
            },
            max_substep: values.real(MAX_SUBSTEP),
            checked: None,
            view: continuous::ContinuousView::new(crane),
            mode: continuous::Mode::default(),
            hoist: hoist::HoistPlant::from_values(values),
            holding: Self::holding_from(values, &crane),
            hold: hold::HoldState {
                // A brake commanded closed at the start is closed.
                brakes: [BRAKE_T, BRAKE_C].map(|b| hold::Brake { engagement: f64::from(u8::from(values.boolean(b))) }),
                ..Default::default()
            },
        }
    }

    fn initialize(&mut self, values: &mut Values, _ctx: &Context) -> Result<(), ModelError> {
        self.start(values, true)
    }

    /// Everything but the integration check, which changes no output: a Get in
    /// initialization mode stays cheap, fmi2ExitInitializationMode checks.
    fn initial_outputs(&mut self, values: &mut Values, _wanted: &[u32], _ctx: &Context) -> Result<bool, ModelError> {
        self.start(values, false).map(|()| true)
    }

    fn step_work(&self, _values: &Values, _t: f64, h: f64) -> Result<f64, ModelError> {
        Ok(self.substeps(h))
    }

    fn do_step(&mut self, values: &mut Values, t: f64, h: f64, ctx: &Context) -> Result<(), ModelError> {
        let n = self.substeps(h);
        if let Some(hoist) = self.hoist.as_mut() {
            return hoist.do_step(&mut self.sensors, values, t, h, n, ctx);
        }
        if values.real(M_L) != self.crane.p.m_L {
            return Err(ModelError::new(format!(
                "m_L changed to {} kg while running with hoist = false: the fixed-rope plant keeps its load (m_L = {} kg); \
                 loads are picked up and set down with hoist = true",
                values.real(M_L),
                self.crane.p.m_L
            )));
        }
        let p = &self.crane.p;
        let u = DriveForces { trolley: p.k_GT * values.real(TAU_MT), carriage: p.k_GC * values.real(TAU_MC) };
        // The layer has bounded n (step_work) before calling.
        let dt = h / n;
        let mut x = self.x;
        let mut contacts = self.contacts;
        let inputs = hold::HoldInputs {
            close: [values.boolean(BRAKE_T), values.boolean(BRAKE_C)],
            load_force: values.real(F_LOAD),
        };
        let holding = self.holding.needed(&self.hold, &inputs);
        if !holding {
            self.hold.engaged = false;
        }
        for _ in 0..n as u64 {
            let stepped = if holding {
                self.holding.substep(&self.crane, &mut self.hold, &x, &u, &inputs, dt)
            } else {
                self.crane.rk4_step_from(&x, &u, dt)
            };
            let (next, c) = stepped.ok_or_else(|| {
                ModelError::new(format!(
                    "the state became non-finite or the mass matrix singular (q = {:?}, dq/dt = {:?}); inputs tau_MT = {}, tau_MC = {}",
                    x.state().q.as_slice(),
                    x.state().qd.as_slice(),
                    values.real(TAU_MT),
                    values.real(TAU_MC)
                ))
            })?;
            x = self.crane.evaluated(next);
            contacts = self.held_contacts(contacts, c, next.q);
        }
        for (was, is, what) in [
            (self.contacts.trolley, contacts.trolley, "trolley"),
            (self.contacts.carriage, contacts.carriage, "carriage"),
        ] {
            if is && !was {
                ctx.warn(&format!("the {what} reached its end stop at t = {:.6} s", t + h));
            } else if was && !is && ctx.enabled("logEndStops") {
                ctx.info("logEndStops", &format!("the {what} left its end stop at t = {:.6} s", t + h));
            }
        }
        // The counts before the step only for velocities differenced from them.
        let differenced = self.sensors.velocity.mode == velocity_output::Mode::Differenced;
        let before = if differenced { self.counts() } else { [0.0; 4] };
        self.x = x;
        let after = self.counts();
        let qd = x.state().qd;
        self.sensors.velocity.after_step(&before, &after, &[qd[0], qd[1], qd[2], qd[3]], h);
        self.contacts = contacts;
        let readings = self.readings(after);
        self.sensors.fault.advance(t + h, &readings);
        self.write_outputs_with(values, readings);
        Ok(())
    }

    fn write_outputs(&self, v: &mut Values) {
        match &self.hoist {
            Some(h) => h.write_outputs(&self.sensors, v, h.counts(&self.sensors)),
            None => self.write_outputs_with(v, self.readings(self.counts())),
        }
    }

    fn save_state(&self, w: &mut StateWriter) {
        w.f64s(self.x.state().q.as_slice());
        w.f64s(self.x.state().qd.as_slice());
        w.bool(self.contacts.trolley);
        w.bool(self.contacts.carriage);
        self.sensors.velocity.save(w);
        model_exchange::save_mode(&self.mode, w);
        self.sensors.fault.save(w);
        self.hold.save(w);
        if let Some(h) = &self.hoist {
            h.save(w);
        }
    }

    fn load_state(&mut self, _values: &Values, _time: f64, r: &mut StateReader) -> Result<(), StateError> {
        let mut x = CraneState { q: Vec4::zeros(), qd: Vec4::zeros() };
        r.f64s(x.q.as_mut_slice())?;
        r.f64s(x.qd.as_mut_slice())?;
        let contacts = Contacts { trolley: r.bool()?, carriage: r.bool()? };
        self.sensors.velocity.load(r)?;
        let mode = model_exchange::load_mode(r)?;
        let mut fault = self.sensors.fault;
        fault.load(r)?;
        let hold = hold::HoldState::load(r)?;
        // Named as the outputs that measure them, in the order of q and q̇.
        let names = MEASUREMENTS.map(|r| VARIABLES[r.vr() as usize].name);
        if let Some((name, v)) = names.iter().zip(x.q.iter().chain(x.qd.iter())).find(|(_, v)| !v.is_finite()) {
            return Err(StateError::Invalid(format!("plant state {name} = {v} is not finite")));
        }
        // The end stops keep both drives inside their travel.
        for (name, v, travel) in [
            ("y_T", x.q[dynamics::Y_T], self.crane.trolley_travel),
            ("b_C", x.q[dynamics::B_C], self.crane.carriage_travel),
        ] {
            if !(travel.min..=travel.max).contains(&v) {
                return Err(StateError::Invalid(format!(
                    "plant state {name} = {v} lies outside the travel [{}, {}]",
                    travel.min, travel.max
                )));
            }
        }
        model_exchange::check_mode(&self.crane, &x, &mode)?;
        if let Some(h) = self.hoist.as_mut() {
            h.load(r)?;
        }
        self.x = self.crane.evaluated(x);
        self.contacts = contacts;
        self.mode = mode;
        self.sensors.fault = fault;
        self.hold = hold;
        Ok(())
    }
}

// The packaged FMU exports the standard names; the feature `fmi-prefix` the prefixed ones
// (FMI2_FUNCTION_PREFIX, for static linking beside the other model: bundle/).
#[cfg(not(any(feature = "fmi-prefix", feature = "fmi3")))]
fmu::export_fmu!(CranePlant, model_exchange);
#[cfg(feature = "fmi3")]
fmu::export_fmi3!(CranePlant, model_exchange);
#[cfg(feature = "fmi-prefix")]
fmu::export_fmu!(CranePlant, model_exchange, prefix = "CranePlant_");

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantisation_cannot_overflow_and_is_unchanged_where_it_matters() {
        // round(x/r)·r overflowed for r = 1e-310.
        for r in [1e-310, 5e-324, 1e-300] {
            for x in [1.0, -1e4, 0.3, 0.0] {
                assert_eq!(quantise(x, r), x, "x = {x}, r = {r}");
            }
        }
        assert_eq!(quantise(0.123456, 1e-4), (0.123456f64 / 1e-4).round() * 1e-4);
        assert_eq!(quantise(-2.00004, 1e-4), (-2.00004f64 / 1e-4).round() * 1e-4);
        assert_eq!(quantise(0.7, 0.0), 0.7);
    }

    fn values_with(changes: &[(&str, f64)]) -> Values {
        let mut v = Values::from_start(VARIABLES);
        for &(name, x) in changes {
            v.set_real(RealRef::named(VARIABLES, name).unwrap(), x);
        }
        v
    }

    #[test]
    fn the_integration_check_passes_the_defaults_and_refuses_a_massless_carriage_drive() {
        let check = |v: &Values| {
            let p = CranePlant::new(v);
            CranePlant::check_integration(&p.crane, p.x.state(), p.max_substep)
        };
        assert!(check(&values_with(&[])).is_ok());
        // Mismatch variant of the scenarios: friction 1.5x.
        assert!(check(&values_with(&[
            ("F_coulomb_T", 375.0),
            ("F_static_T", 525.0),
            ("F_coulomb_C", 225.0),
            ("F_static_C", 375.0)
        ]))
        .is_ok());
        // J_MC k_GC² = 2e-9 kg: where rope and load align, nothing holds the carriage.
        let err = check(&values_with(&[("k_GC", 1e-3)])).unwrap_err();
        assert!(err.0.contains("max_substep") && err.0.contains("J_MC*k_GC^2"), "{err}");
        // Frictionless and undamped over a wide stroke (the energy test's swing).
        let mut v = values_with(&[
            ("d_T", 0.0),
            ("d_C", 0.0),
            ("phi_R_0", 0.3),
            ("phi_L_0", -0.2),
            ("b_C_0", 0.05),
            ("b_C_min", -10.0),
            ("b_C_max", 10.0),
        ]);
        v.set_boolean(FRICTION_ENABLED, false);
        assert!(check(&v).is_ok(), "{:?}", check(&v));
        // A lighter carriage drive with substeps short enough passes.
        assert!(check(&values_with(&[("k_GC", 100.0), ("max_substep", 1e-5)])).is_ok());
    }

    #[test]
    fn a_contact_lasts_until_the_drive_has_left_its_stop_by_the_hysteresis() {
        let p = CranePlant::new(&values_with(&[]));
        let (on, off) = (Contacts { trolley: true, carriage: true }, Contacts::default());
        let q = |y: f64, b: f64| Vec4::new(y, 0.0, b, 0.0);
        // Lifted off by a micron: still the same contact.
        assert_eq!(p.held_contacts(on, off, q(10.0 - 1e-6, -0.3 + 1e-6)), on);
        // Beyond the hysteresis the contact ends; a drive never in contact is not flagged.
        assert_eq!(p.held_contacts(on, off, q(10.0 - 2e-4, -0.3 + 2e-4)), off);
        assert_eq!(p.held_contacts(off, off, q(10.0 - 1e-6, -0.3 + 1e-6)), off);
        assert_eq!(p.held_contacts(off, on, q(10.0, -0.3)), on);
    }
}
