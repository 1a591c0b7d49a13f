//! The FMI mapping of the controller: values ↔ configuration, measurements and outputs,
//! the ticks of a communication step ([`Sampler`]), and the FMU state, written and read
//! from one list of its fields ([`Saved::fields`]).

use std::sync::Arc;

use nalgebra::Vector4;

use fmu::{
    CoSimModel, Context, DefaultExperiment, LogCategory, ModelError, ModelInfo, StateError, StateReader, StateWriter,
    Values, Variable,
};

use crate::config::{self, Config, Log, Measurement};
use crate::design::pipeline::Design;
use crate::design::schedule::{GainSchedule, Gains};
use crate::interfaces::variables::*;
use crate::model::OperatingPoint;
use crate::tick::law::{Controller, State, TickOutput};
use crate::tick::sampler::Sampler;
use crate::tick::trajectory::{Parts, Reference};
use crate::MAX_TRANSITION_TIME;

/// The FMU's reports: the design in its own category, warnings as `logStatusWarning`.
impl Log for Context<'_> {
    fn design(&self, message: &str) {
        self.info("logDesign", message);
    }

    fn warn(&self, message: &str) {
        Context::warn(self, message);
    }
}

impl Measurement {
    pub fn from_values(v: &Values) -> Self {
        let (q, qd) = crane_interface::split(MEASUREMENTS.map(|r| v.real(r)));
        Measurement {
            q,
            qd,
            op: OperatingPoint { l_R0: v.real(L_R0), m_L: v.real(M_L) },
            targets: [v.real(Y_L_TARGET), v.real(PHI_L_TARGET)],
        }
    }
}

/// The hoist's inputs besides the scheduling inputs (read whether or not it runs).
fn hoist_input(v: &Values) -> crate::tick::hoist::HoistInput {
    crate::tick::hoist::HoistInput { rope_speed: v.real(DL_R), target: v.real(L_R_TARGET) }
}

/// The scheduled-gain outputs, which need the gain design.
const GAIN_OUTPUTS: [u32; 9] =
    [K_Y1.vr(), K_Y2.vr(), K_Y3.vr(), K_Y4.vr(), K_B1.vr(), K_B2.vr(), K_B3.vr(), K_B4.vr(), SCHEDULE_CLAMPED.vr()];

/// Whether `vr` is a scheduled-gain output, the paper's or the coupled design's.
fn is_gain_output(vr: u32) -> bool {
    let coupled = K_C[0].vr()..=K_CI[K_CI.len() - 1].vr();
    GAIN_OUTPUTS.contains(&vr) || coupled.contains(&vr)
}

/// The controller FMU.
#[derive(Clone, Debug)]
pub struct CraneController {
    /// The law and its tick grid, from initialisation on.
    running: Option<Running>,
    /// The last design computed (or reused) by this controller, keyed by the parameters it
    /// depends on: initialisation, a Get in initialization mode and the restoring of an FMU
    /// state reuse it while those are unchanged. Shared, so clones and snapshots are cheap.
    design: Option<Arc<Design>>,
}

#[derive(Clone, Debug)]
struct Running {
    law: Controller,
    sampler: Sampler,
}

impl Running {
    fn new(config: Config, schedule: Option<Arc<GainSchedule>>) -> Running {
        Running { sampler: Sampler::new(config.period), law: Controller::new(config, schedule) }
    }
}

impl CraneController {
    /// The controller designed and certified for these parameters: the tables and the
    /// stability certificate (the heavy work, done once).
    pub fn configured(v: &Values, ctx: Option<&Context>) -> Result<CraneController, ModelError> {
        Self::configured_reusing(v, ctx, None)
    }

    /// The same, reusing `previous`'s design when it was computed from the same parameters.
    fn configured_reusing(
        v: &Values,
        ctx: Option<&Context>,
        previous: Option<&Arc<Design>>,
    ) -> Result<CraneController, ModelError> {
        let config = Config::from_values(v)?;
        let log = ctx.map(|c| c as &dyn Log);
        let design = Design::reusing(&config, previous, log).map_err(|e| ModelError::new(e.to_string()))?;
        Ok(CraneController {
            running: Some(Running::new(config, Some(design.schedule().clone()))),
            design: Some(design),
        })
    }

    pub fn config(&self) -> Option<&Config> {
        self.running.as_ref().map(|r| r.law.config())
    }

    pub fn schedule(&self) -> Option<&GainSchedule> {
        self.running.as_ref().and_then(|r| r.law.schedule())
    }

    /// Puts the references at rest at the current targets, zeroes the estimates and starts
    /// the tick grid at `t0`.
    pub fn start(&mut self, m: &Measurement, t0: f64) {
        if let Some(r) = &mut self.running {
            r.law.start(m, t0);
            r.sampler.restart(t0);
        }
    }

    /// The hoist's inputs for the next start and ticks ([`Controller::set_hoist_input`]).
    pub fn set_hoist_input(&mut self, input: crate::tick::hoist::HoistInput) {
        if let Some(r) = &mut self.running {
            r.law.set_hoist_input(input);
        }
    }

    /// One controller period at time t (the law's [`Controller::tick`]); nothing before
    /// initialisation. No allocation.
    pub fn tick(&mut self, m: &Measurement, t: f64, log: Option<&dyn Log>) -> TickOutput {
        self.running.as_mut().map_or_else(TickOutput::default, |r| r.law.tick(m, t, log))
    }
}

impl CoSimModel for CraneController {
    const INFO: ModelInfo = ModelInfo {
        model_name: "CraneController",
        model_identifier: "CraneController",
        description: "Gain-scheduled trajectory control of a bridge crane's load position y_L and inclination phi_L: flat feedforward, friction feedforward, time-weighted LQR feedback, disturbance observers (Aschemann et al., IFAC 2002)",
        version: env!("CARGO_PKG_VERSION"),
        author: "Crane trajectory control project",
        license: "MIT OR Apache-2.0",
        default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 30.0, step_size: 1e-3 },
        log_categories: &[LogCategory { name: "logDesign", description: "The gain schedule design and its stability certificate" }],
        documentation: concat!(
            include_str!("../doc_intro.html"),
            include_str!("../../../docs/crane.svg"),
            "<figcaption>Coordinates, angles and signs (all drawn positive).</figcaption>\n</figure>\n",
            include_str!("../../../docs/wiring.html"),
            include_str!("../doc_body.html")
        ),
    };
    const VARIABLES: &'static [Variable] = VARIABLES;

    fn new(_values: &Values) -> Self {
        CraneController { running: None, design: None }
    }

    fn initialize(&mut self, values: &mut Values, ctx: &Context) -> Result<(), ModelError> {
        let mut c = Self::configured_reusing(values, Some(ctx), self.design.as_ref())?;
        c.set_hoist_input(hoist_input(values));
        c.start(&Measurement::from_values(values), ctx.time);
        *self = c;
        self.write_outputs(values);
        Ok(())
    }

    /// Without the gain design unless a scheduled gain is asked for (or the design of these
    /// parameters is at hand): everything else a Get in initialization mode returns
    /// (torques 0, references, estimates) follows from the parameters alone.
    fn initial_outputs(&mut self, values: &mut Values, wanted: &[u32], ctx: &Context) -> Result<bool, ModelError> {
        let config = Config::from_values(values)?;
        let designed = self.design.as_ref().is_some_and(|d| d.fits(&config));
        if designed || wanted.iter().any(|&vr| is_gain_output(vr)) {
            self.initialize(values, ctx)?;
            return Ok(true);
        }
        let mut c = CraneController { running: Some(Running::new(config, None)), design: self.design.take() };
        c.set_hoist_input(hoist_input(values));
        c.start(&Measurement::from_values(values), ctx.time);
        *self = c;
        self.write_outputs(values);
        Ok(false)
    }

    fn step_work(&self, _values: &Values, t: f64, h: f64) -> Result<f64, ModelError> {
        let Some(r) = &self.running else { return Ok(0.0) };
        r.sampler.step_work(t, h).map_err(|e| ModelError::new(e.to_string()))
    }

    fn do_step(&mut self, values: &mut Values, t: f64, h: f64, ctx: &Context) -> Result<(), ModelError> {
        let Some(Running { law, sampler }) = &mut self.running else {
            return Err(ModelError::new("the controller is not initialised"));
        };
        let m = Measurement::from_values(values);
        law.set_hoist_input(hoist_input(values));
        if values.boolean(FAULT_RESET) {
            law.reset_faults();
        }
        // The inputs hold over the step.
        sampler.run(t, h, |tick_time| {
            law.tick(&m, tick_time, Some(ctx));
        });
        self.write_outputs(values);
        Ok(())
    }

    fn write_outputs(&self, v: &mut Values) {
        let default = TickOutput::default();
        let o = self.running.as_ref().map_or(&default, |r| r.law.last());
        v.set_real(TAU_MT, o.torque[0]);
        v.set_real(TAU_MC, o.torque[1]);
        v.set_real(Y_L_REF, o.y_l_ref);
        v.set_real(PHI_L_REF, o.phi_l_ref);
        v.set_real(Y_T_REF, o.reference.q[0]);
        v.set_real(B_C_REF, o.reference.q[2]);
        if let Some(g) = &o.gains {
            for (i, vr) in [K_Y1, K_Y2, K_Y3, K_Y4].into_iter().enumerate() {
                v.set_real(vr, g.k_y[i]);
            }
            for (i, vr) in [K_B1, K_B2, K_B3, K_B4].into_iter().enumerate() {
                v.set_real(vr, g.k_b[i]);
            }
            v.set_boolean(SCHEDULE_CLAMPED, g.clamped);
        }
        if let Some(c) = self.running.as_ref().and_then(|r| r.law.coupled_gains()) {
            for (i, vr) in K_C.into_iter().enumerate() {
                v.set_real(vr, c.k[(i / 8, i % 8)]);
            }
            for (i, vr) in K_CI.into_iter().enumerate() {
                v.set_real(vr, c.k_i[(i / 2, i % 2)]);
            }
        }
        v.set_real(F_FT_HAT, o.estimate[0]);
        v.set_real(F_FC_HAT, o.estimate[1]);
        v.set_boolean(SATURATED_T, o.saturated[0]);
        v.set_boolean(SATURATED_C, o.saturated[1]);
        let env = self.running.as_ref().map(|r| r.law.state().envelope).unwrap_or_default();
        v.set_boolean(TARGET_LIMITED, env.limited.contains(&true));
        v.set_real(PLANNED_DURATION_Y, env.planned_duration[0]);
        v.set_real(PLANNED_DURATION_PHI, env.planned_duration[1]);
        v.set_boolean(RECOVERING, env.recovering);
        v.set_real(TAU_MH, o.hoist.torque);
        v.set_real(L_R_REF, o.hoist.rope_reference);
        v.set_boolean(SATURATED_H, o.hoist.saturated);
        v.set_boolean(OUTSIDE_TABLE, o.hoist.outside_table);
        let faults = self.running.as_ref().map(|r| r.law.state().supervision).unwrap_or_default();
        for (vr, code) in FAULT_CODES.into_iter().zip(faults.codes()) {
            v.set_integer(vr, code);
        }
        v.set_integer(FAULT_L_R0, faults.drum.faults[0].code());
        v.set_integer(FAULT_DL_R, faults.drum.faults[1].code());
        v.set_boolean(SAFE_STOP, faults.safe_stop);
        v.set_boolean(FAULT_HOLDING, faults.holding);
        v.set_boolean(BRAKE_T, o.brakes[0]);
        v.set_boolean(BRAKE_C, o.brakes[1]);
        v.set_boolean(STANDSTILL, o.standstill);
        v.set_boolean(BRAKE_SLIP, o.brake_slip);
    }

    fn save_state(&self, w: &mut StateWriter) {
        // Called for initialised instances only; an uninitialised one saves nothing (and
        // restoring that is refused).
        let Some(r) = &self.running else { return };
        for field in Saved::of(r).fields() {
            field.write(w);
        }
        r.law.state().standstill.save(w);
    }

    fn load_state(&mut self, _values: &Values, time: f64, r: &mut StateReader) -> Result<(), StateError> {
        // `initialize` has built the configuration and the tables from the restored values.
        let Some(running) = &mut self.running else {
            return Err(invalid("the controller is not initialised".into()));
        };
        let mut saved = Saved::empty();
        for field in saved.fields() {
            field.read(r)?;
        }
        saved.law.standstill = crate::tick::standstill::StandstillState::load(r)?;
        saved.law.standstill.write_outputs(&mut saved.law.last);
        for (reference, parts) in saved.law.references.iter_mut().zip(&saved.references) {
            *reference =
                Reference::from_parts(parts).map_err(|why| StateError::Invalid(format!("reference: {why}")))?;
        }
        saved.law.hoist.reference = Reference::from_parts(&saved.hoist_reference)
            .map_err(|why| StateError::Invalid(format!("hoist reference: {why}")))?;
        for field in saved.fields() {
            field.check()?;
        }
        let job = &saved.law.envelope.job;
        job.check().map_err(invalid)?;
        let period = running.law.config().period;
        let ticks = crate::tick::envelope::JOB_TICKS as f64 + 1.0;
        if job.active && !(time - period..=time + ticks * period).contains(&job.start) {
            return Err(invalid(format!("the planning job's start {} s does not fit the time {time} s", job.start)));
        }
        saved.law.supervision =
            crate::tick::supervision::SupervisionState::from_numbers(&saved.supervision).map_err(invalid)?;
        if let Some(x) = saved.law.sliding_share.iter().find(|x| !(0.0..=1.0).contains(*x)) {
            return Err(invalid(format!("sliding share {x} is not within [0, 1]")));
        }
        let cfg = running.law.config();
        for (axis, (reference, vr)) in saved.law.references.iter().zip([Y_L_TARGET, PHI_L_TARGET]).enumerate() {
            let var = &VARIABLES[vr.vr() as usize];
            if !var.admits(reference.target()) {
                return Err(invalid(format!(
                    "reference target {} is outside the range of {}",
                    reference.target(),
                    var.name
                )));
            }
            if let Some((start, duration)) = reference.transition_timing() {
                let started = start <= time + 1e-9 * (1.0 + time.abs());
                // A safe stop's transitions last safe_stop_time (at least).
                let shortest = match saved.law.supervision.safe_stop {
                    true => cfg.transition_time[axis].min(cfg.supervision.stop_time),
                    false => cfg.transition_time[axis],
                };
                if !started || !(shortest..=MAX_TRANSITION_TIME).contains(&duration) {
                    return Err(invalid(format!(
                        "the {} transition from t = {start} s lasting {duration} s does not fit the time {time} s or the limits [{shortest}, {MAX_TRANSITION_TIME}] s",
                        var.name
                    )));
                }
            }
        }
        running.sampler = Sampler::restored(cfg.period, saved.start_time, saved.next_tick, time).map_err(invalid)?;
        saved.law.last.gains = Some(saved.gains);
        running.law.restore(saved.law);
        Ok(())
    }
}

fn invalid(why: String) -> StateError {
    StateError::Invalid(format!("controller state: {why}"))
}

/// What an FMU state holds besides the values: the law's running state and the tick grid.
/// The references and the last tick's gains are saved as plain numbers.
struct Saved {
    references: [Parts; 2],
    /// The hoist's reference (its state is in `law.hoist`).
    hoist_reference: Parts,
    /// Without its references (in `references`) and gains (in `gains`).
    law: State,
    start_time: f64,
    next_tick: u64,
    has_gains: bool,
    gains: Gains,
    /// The law's supervision as numbers ([`crate::tick::supervision::SupervisionState::to_numbers`]).
    supervision: [f64; crate::tick::supervision::SAVED_NUMBERS],
}

/// One saved field, in the serialized state's order, and how a restored value is checked.
enum Field<'a> {
    /// Numbers that must be finite and of a size a run can reach (far below overflow, so
    /// that nothing computed from them overflows either), named for the message.
    Numbers(&'static str, &'a mut [f64]),
    /// Numbers checked together with others after reading (a reference's parts, the start
    /// of the tick grid).
    Plain(&'a mut [f64]),
    /// The number of the next tick, checked with the tick grid.
    Count(&'a mut u64),
    Flag(&'a mut bool),
    /// A flag every initialised controller has set, and the reason.
    Set(&'a mut bool, &'static str),
}

fn no_gains() -> Gains {
    Gains { k_y: Vector4::zeros(), k_b: Vector4::zeros(), clamped: false }
}

impl Saved {
    fn of(r: &Running) -> Saved {
        let law = *r.law.state();
        Saved {
            references: law.references.map(|r| r.parts()),
            hoist_reference: law.hoist.reference.parts(),
            law,
            start_time: r.sampler.start_time(),
            next_tick: r.sampler.next_tick(),
            has_gains: law.last.gains.is_some(),
            // The gains of the last tick: the scheduling inputs may have changed since.
            gains: law.last.gains.unwrap_or_else(no_gains),
            supervision: law.supervision.to_numbers(),
        }
    }

    /// Filled by reading.
    fn empty() -> Saved {
        Saved {
            references: [Reference::at_rest(0.0).parts(); 2],
            hoist_reference: Reference::at_rest(0.0).parts(),
            law: State {
                references: [Reference::at_rest(0.0); 2],
                observers: Default::default(),
                load_observer: Default::default(),
                warned_clamp: false,
                last: TickOutput::default(),
                integral: [0.0; 2],
                encoders: Default::default(),
                velocity_estimator: Default::default(),
                envelope: Default::default(),
                sliding_share: [0.0; 2],
                hoist: Default::default(),
                supervision: Default::default(),
                standstill: Default::default(),
            },
            start_time: 0.0,
            next_tick: 0,
            has_gains: false,
            gains: no_gains(),
            supervision: [0.0; crate::tick::supervision::SAVED_NUMBERS],
        }
    }

    /// Every saved field once: `save_state` writes them in this order, `load_state` reads
    /// them in this order and then checks each.
    fn fields(&mut self) -> [Field<'_>; 101] {
        use std::slice::from_mut as one;
        use Field::*;
        let Saved {
            references: [ref_y, ref_phi],
            hoist_reference: ref_h,
            law,
            start_time,
            next_tick,
            has_gains,
            gains,
            supervision,
        } = self;
        let State {
            references: _,
            observers: [obs_t, obs_c],
            load_observer,
            warned_clamp,
            last,
            integral,
            encoders,
            velocity_estimator,
            envelope,
            sliding_share,
            hoist:
                crate::tick::hoist::HoistState {
                    reference: _,
                    requested: hoist_requested,
                    integral: hoist_integral,
                    planned_duration: hoist_duration,
                    refused: hoist_refused,
                    warned_refusal,
                    warned_overload,
                },
            supervision: _,
            // Saved after these fields (`StandstillState::save`).
            standstill: _,
        } = law;
        let crate::tick::envelope::EnvelopeState {
            requested,
            warned: [warned_y, warned_phi],
            limited: [limited_y, limited_phi],
            planned_duration,
            recovering,
            saturated_time,
            pending_start,
            start_pose,
            job,
        } = envelope;
        let crate::tick::envelope::Job {
            active,
            start,
            targets,
            op: job_op,
            axes: [job_y, job_phi],
            searches: [search_y, search_phi],
        } = job;
        // The gains are saved flattened, from `gains`.
        let TickOutput {
            torque: [tau_t, tau_c],
            saturated: [sat_t, sat_c],
            estimate: [est_t, est_c],
            reference,
            y_l_ref,
            phi_l_ref,
            gains: _,
            op,
            hoist: crate::tick::hoist::HoistOutput { torque: tau_h, saturated: sat_h, rope_reference, outside_table },
            // Implied by the standstill's state.
            brakes: _,
            standstill: _,
            brake_slip: _,
        } = last;
        [
            // The references to y_L and φ_L (checked by `Reference::from_parts`).
            Plain(one(&mut ref_y.target)),
            Plain(one(&mut ref_y.rest)),
            Flag(&mut ref_y.active),
            Plain(one(&mut ref_y.start)),
            Plain(one(&mut ref_y.duration)),
            Plain(&mut ref_y.coefficients),
            Plain(one(&mut ref_phi.target)),
            Plain(one(&mut ref_phi.rest)),
            Flag(&mut ref_phi.active),
            Plain(one(&mut ref_phi.start)),
            Plain(one(&mut ref_phi.duration)),
            Plain(&mut ref_phi.coefficients),
            Numbers("observer state rho_T", one(&mut obs_t.rho)),
            Numbers("observer state rho_C", one(&mut obs_c.rho)),
            Plain(one(start_time)),
            Count(next_tick),
            Flag(warned_clamp),
            Numbers("torque tau_MT", one(tau_t)),
            Numbers("torque tau_MC", one(tau_c)),
            Flag(sat_t),
            Flag(sat_c),
            Numbers("estimate F_FT_hat", one(est_t)),
            Numbers("estimate F_FC_hat", one(est_c)),
            Numbers("y_L_ref", one(y_l_ref)),
            Numbers("phi_L_ref", one(phi_l_ref)),
            Numbers("reference q", &mut reference.q),
            Numbers("reference qd", &mut reference.qd),
            Numbers("reference force_trolley", one(&mut reference.force_trolley)),
            Numbers("reference force_carriage", one(&mut reference.force_carriage)),
            Numbers("reference suspension_acceleration", one(&mut reference.suspension_acceleration)),
            Set(has_gains, "an initialised controller has scheduled gains"),
            Numbers("scheduled gain", gains.k_y.as_mut_slice()),
            Numbers("scheduled gain", gains.k_b.as_mut_slice()),
            Flag(&mut gains.clamped),
            // Last, so that the paper's fields keep their offsets.
            Numbers("load observer state rho", &mut load_observer.rho),
            // After them, the two integrals of the coupled design's integral action.
            Numbers("integrals of the y_L and phi_L errors", integral),
            // Then the positions between encoder counts and the last measured velocities.
            Numbers("encoder filter positions", &mut encoders.position),
            Numbers("encoder filter velocities", &mut encoders.velocity),
            // Then the velocity estimator's state [q, qd, d] and the last period's force.
            Numbers("velocity estimator state", &mut velocity_estimator.state),
            Numbers("velocity estimator input", &mut velocity_estimator.input),
            // Then the operating envelope: the target inputs last seen and whether their
            // clamps were reported, the clamps, the planned durations, the recovery, the
            // saturation timer and the bumpless start.
            Numbers("envelope requested targets", requested),
            Flag(warned_y),
            Flag(warned_phi),
            Flag(limited_y),
            Flag(limited_phi),
            Numbers("planned durations", planned_duration),
            Flag(recovering),
            Numbers("saturation time", one(saturated_time)),
            Flag(pending_start),
            Numbers("start pose", start_pose),
            // Then the sliding shares of sliding_gains.
            Numbers("sliding shares", sliding_share),
            // Then the operating point of the last tick's gains (the coupled gain outputs
            // follow from it).
            Numbers("operating point l_R0", one(&mut op.l_R0)),
            Numbers("operating point m_L", one(&mut op.m_L)),
            // Then the hoist axis: its reference, state and last output.
            Plain(one(&mut ref_h.target)),
            Plain(one(&mut ref_h.rest)),
            Flag(&mut ref_h.active),
            Plain(one(&mut ref_h.start)),
            Plain(one(&mut ref_h.duration)),
            Plain(&mut ref_h.coefficients),
            Numbers("hoist requested target", one(hoist_requested)),
            Numbers("hoist integral", one(hoist_integral)),
            Numbers("hoist planned duration", one(hoist_duration)),
            Flag(hoist_refused),
            Flag(warned_refusal),
            Flag(warned_overload),
            Numbers("torque tau_MH", one(tau_h)),
            Flag(sat_h),
            Numbers("l_R_ref", one(rope_reference)),
            Flag(outside_table),
            // Then the planning job of a bounded tick (checked by `Job::check`): its start,
            // targets, operating point and axes, and each axis's search.
            Flag(active),
            Plain(one(start)),
            Plain(targets),
            Plain(one(&mut job_op.l_R0)),
            Plain(one(&mut job_op.m_L)),
            Flag(job_y),
            Flag(job_phi),
            Count(&mut search_y.phase),
            Count(&mut search_y.steps),
            Plain(one(&mut search_y.lo)),
            Plain(one(&mut search_y.rung)),
            Plain(one(&mut search_y.hi)),
            Plain(one(&mut search_y.best_use)),
            Plain(one(&mut search_y.best_duration)),
            Flag(&mut search_y.best_is_rung),
            Flag(&mut search_y.found),
            Plain(one(&mut search_y.duration)),
            Flag(&mut search_y.lengthened),
            Flag(&mut search_y.infeasible),
            Count(&mut search_phi.phase),
            Count(&mut search_phi.steps),
            Plain(one(&mut search_phi.lo)),
            Plain(one(&mut search_phi.rung)),
            Plain(one(&mut search_phi.hi)),
            Plain(one(&mut search_phi.best_use)),
            Plain(one(&mut search_phi.best_duration)),
            Flag(&mut search_phi.best_is_rung),
            Flag(&mut search_phi.found),
            Plain(one(&mut search_phi.duration)),
            Flag(&mut search_phi.lengthened),
            Flag(&mut search_phi.infeasible),
            // Then the supervision: its readings, predictions, faults and safe stop.
            Numbers("supervision", supervision),
        ]
    }
}

impl Field<'_> {
    fn write(&self, w: &mut StateWriter) {
        match self {
            Field::Numbers(_, xs) | Field::Plain(xs) => w.f64s(xs),
            Field::Count(n) => w.u64(**n),
            Field::Flag(b) | Field::Set(b, _) => w.bool(**b),
        }
    }

    fn read(self, r: &mut StateReader) -> Result<(), StateError> {
        match self {
            Field::Numbers(_, xs) | Field::Plain(xs) => r.f64s(xs)?,
            Field::Count(n) => *n = r.u64()?,
            Field::Flag(b) | Field::Set(b, _) => *b = r.bool()?,
        }
        Ok(())
    }

    fn check(self) -> Result<(), StateError> {
        match self {
            Field::Numbers(name, xs) => {
                if let Some(x) = xs.iter().find(|&&x| !config::reachable(x)) {
                    return Err(invalid(format!(
                        "{name} = {x} is not finite or beyond {:e}",
                        config::LARGEST_REACHABLE
                    )));
                }
            }
            Field::Set(b, why) if !*b => return Err(invalid(why.into())),
            _ => {}
        }
        Ok(())
    }
}

/// FMI 3.0 Scheduled Execution: the clock ticks every `T_s` at its default, and each
/// activation is the tick the Co-Simulation step of one period runs.
impl fmu::fmi3::scheduled::ScheduledModel for CraneController {
    const CLOCK: fmu::model_description::PeriodicClock = fmu::model_description::PeriodicClock {
        name: "tick",
        description: "The sampling clock: one controller period (one tick of the law) per activation, every T_s",
        value_reference: fmu::model_description::FMI3_CLOCK_VALUE_REFERENCE,
        interval: match VARIABLES[T_S.vr() as usize].start {
            Some(t) => t,
            None => panic!("T_s has a start value"),
        },
    };

    fn period(values: &Values) -> f64 {
        values.real(T_S)
    }
}

#[cfg(test)]
mod tests;
