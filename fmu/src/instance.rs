//! One FMU instance: the state machine, the values, the model and the time, with one
//! method per FMI function. Safe Rust: `ffi` has already turned pointers into slices.

use model_description::{Causality, Initial, Kind, Variability, Variable};

use crate::log::Logger;
use crate::machine::{Function, Interface, MachineState};
use crate::model::{CoSimModel, Context, ModelError};
use crate::snapshot::{self, StateError, StateReader, StateWriter};
use crate::types::Status;
use crate::values::Values;

/// Everything an FMU state captures.
#[derive(Clone)]
pub(crate) struct Core<M> {
    pub state: MachineState,
    pub values: Values,
    pub model: M,
    pub time: f64,
    pub stop_time: Option<f64>,
    /// Values were set since the model last computed its initial outputs.
    pub initial_dirty: bool,
    /// The state derivatives in `values` (and, in Model Exchange, the outputs) may lag the
    /// state or the inputs: refreshed before the next Get ([`Continuous`]).
    pub continuous_stale: bool,
}

impl<M: CoSimModel> Core<M> {
    fn new() -> Self {
        let values = Values::from_start(M::VARIABLES);
        Core {
            state: MachineState::Instantiated,
            model: M::new(&values),
            values,
            time: 0.0,
            stop_time: None,
            initial_dirty: true,
            continuous_stale: true,
        }
    }

    /// Whether the model holds state of its own: only after initialisation. Before it (and
    /// in the error state, from which only fmi2Reset, fmi2SetFMUstate and the getters lead
    /// on) the values determine everything the instance will do.
    fn model_in_use(state: MachineState) -> bool {
        matches!(
            state,
            MachineState::StepComplete
                | MachineState::Terminated
                | MachineState::EventMode
                | MachineState::ContinuousTimeMode
        )
    }

    fn write(&self, w: &mut StateWriter) {
        w.u32(self.state as u16 as u32);
        w.f64(self.time);
        w.bool(self.stop_time.is_some());
        w.f64(self.stop_time.unwrap_or(0.0));
        w.bool(self.initial_dirty);
        self.values.write(w);
        let mut model = StateWriter::default();
        if Self::model_in_use(self.state) {
            self.model.save_state(&mut model);
        }
        let model = model.into_bytes();
        w.u64(model.len() as u64);
        w.bytes(&model);
    }

    /// Reads what `write` wrote and validates it as fmi2SetXXX and initialisation would:
    /// the checksum of the sealed bytes only catches accidents, so every value is checked
    /// (finite, inside its declared range), the parameters of an initialised instance go
    /// through the model's `initialize` (relations, tables), the model's own state through
    /// its `load_state`, and the outputs must be the ones the model state implies. `like` is
    /// the instance's current state, whose model may lend derived data (e.g. a design from
    /// the same parameters) to `initialize`.
    fn read(bytes: &[u8], like: &Core<M>, logger: &Logger) -> Result<Self, StateError> {
        let invalid = |why: String| StateError::Invalid(why);
        let mut r = StateReader::new(bytes);
        let bits = r.u32()?;
        let state = u16::try_from(bits)
            .ok()
            .and_then(MachineState::from_bits)
            .filter(|s| {
                matches!(
                    s,
                    MachineState::Instantiated
                        | MachineState::InitializationMode
                        | MachineState::StepComplete
                        | MachineState::Terminated
                        | MachineState::Error
                        | MachineState::EventMode
                        | MachineState::ContinuousTimeMode
                )
            })
            .ok_or_else(|| {
                invalid(format!("instance state {bits:#x} is not a state this FMU hands out FMU states in"))
            })?;
        let time = r.f64()?;
        if !time.is_finite() {
            return Err(invalid(format!("time {time} is not finite")));
        }
        let has_stop = r.bool()?;
        let stop = r.f64()?;
        let stop_time = if has_stop {
            // As fmi2SetupExperiment and fmi2DoStep allow: not NaN, not passed.
            if stop.is_nan() || time > stop + 2e-9 * (1.0 + time.abs()) {
                return Err(invalid(format!("time {time} lies after the stopTime {stop}")));
            }
            Some(stop)
        } else {
            if stop.to_bits() != 0 {
                return Err(StateError::Mismatch("stop time without stopTimeDefined"));
            }
            None
        };
        let initial_dirty = r.bool()?;
        let mut values = Values::from_start(M::VARIABLES);
        values.read(&mut r)?;
        for (vr, var) in M::VARIABLES.iter().enumerate() {
            let v = match var.kind {
                Kind::Real => values.real_at(vr as u32),
                Kind::Integer => values.integer_at(vr as u32) as f64,
                Kind::Boolean => continue,
            };
            if !v.is_finite() {
                return Err(invalid(format!("{} = {v}: values must be finite", var.name)));
            }
            if !var.admits(v) {
                return Err(invalid(format!(
                    "{} = {v} is outside [{}] {}",
                    var.name,
                    range_text(var),
                    var.unit.unwrap_or("")
                )));
            }
        }
        let model_len = usize::try_from(r.u64()?).map_err(|_| StateError::Truncated)?;
        let payload = r.bytes(model_len)?;
        if !r.is_empty() {
            return Err(StateError::TrailingBytes);
        }
        let model = if Self::model_in_use(state) {
            if payload.is_empty() {
                return Err(invalid(format!("an instance in state {} must carry its model state", state.name())));
            }
            // The parameters, exactly as fmi2ExitInitializationMode checks them.
            let mut model = like.model.clone();
            let mut scratch = values.clone();
            model
                .initialize(&mut scratch, &Context { logger, time })
                .map_err(|e| invalid(format!("the parameters fail initialisation: {e}")))?;
            let mut mr = StateReader::new(payload);
            model.load_state(&values, time, &mut mr)?;
            if !mr.is_empty() {
                return Err(StateError::TrailingBytes);
            }
            let mut implied = values.clone();
            model.write_outputs(&mut implied);
            if let Some(var) = first_difference(M::VARIABLES, &values, &implied) {
                return Err(invalid(format!("output {} does not follow from the model state", var.name)));
            }
            model
        } else {
            if model_len != 0 {
                return Err(invalid(format!("an instance in state {} carries no model state", state.name())));
            }
            M::new(&values)
        };
        Ok(Core {
            state,
            values,
            model,
            time,
            stop_time,
            // In initialization mode the outputs are recomputed from the values on the next
            // Get: what the bytes say they were is not trusted.
            initial_dirty: initial_dirty || state == MachineState::InitializationMode,
            continuous_stale: true,
        })
    }
}

/// "min, max" of a variable's declared range, for messages.
fn range_text(var: &Variable) -> String {
    format!("{}, {}", var.min.map_or("-inf".into(), |m| m.to_string()), var.max.map_or("inf".into(), |m| m.to_string()))
}

/// The first variable whose value differs (bit for bit) between `a` and `b`.
fn first_difference(variables: &'static [Variable], a: &Values, b: &Values) -> Option<&'static Variable> {
    variables.iter().enumerate().find_map(|(vr, var)| {
        let vr = vr as u32;
        let same = match var.kind {
            Kind::Real => a.real_at(vr).to_bits() == b.real_at(vr).to_bits(),
            Kind::Integer => a.integer_at(vr) == b.integer_at(vr),
            Kind::Boolean => a.boolean_at(vr) == b.boolean_at(vr),
        };
        (!same).then_some(var)
    })
}

/// An FMU state handed out by `fmi2GetFMUstate`.
#[repr(C)]
pub(crate) struct Snapshot<M> {
    /// First field: [`Snapshot::TAG`] of its model, so that a state of another model is
    /// recognised by reading one `u64`.
    pub tag: u64,
    pub core: Core<M>,
}

impl<M: CoSimModel> Snapshot<M> {
    pub(crate) const TAG: u64 = crate::tag::model_tag(&M::INFO, M::VARIABLES, "FMU state");

    fn new(core: Core<M>) -> Self {
        Snapshot { tag: Self::TAG, core }
    }
}

/// What fmi2Get/fmi2Set check of one variable on every call, condensed from its
/// declaration when the instance is created: the kind, the states in which it may be set
/// (a bit set of [`MachineState`]s, from [`settable`]) and its range. A call then costs a few
/// comparisons per value; the declaration is consulted again only to word an error.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Access {
    kind: Kind,
    settable_in: u16,
    min: f64,
    max: f64,
}

impl Access {
    fn of(var: &Variable) -> Self {
        let settable_in = MachineState::ALL.iter().filter(|&&s| settable(var, s).is_ok()).fold(0, |m, &s| m | s as u16);
        Access {
            kind: var.kind,
            settable_in,
            min: var.min.unwrap_or(f64::NEG_INFINITY),
            max: var.max.unwrap_or(f64::INFINITY),
        }
    }

    /// Settable now with this finite value (`var.admits` for finite values).
    fn accepts(&self, state: MachineState, v: f64) -> bool {
        self.settable_in & state as u16 != 0 && v.is_finite() && v >= self.min && v <= self.max
    }
}

/// What the layer calls of a model with a continuous-time view ([`crate::ContinuousModel`]),
/// as plain functions so that the instance code stays generic over [`CoSimModel`].
pub(crate) struct Continuous<M> {
    /// Writes the state derivatives (and, for Model Exchange, the outputs) into `values`.
    pub refresh: fn(&mut Core<M>, Interface) -> Result<(), ModelError>,
    pub initialize: fn(&mut M, &mut Values, &Context) -> Result<(), ModelError>,
    /// The smallest and the largest value reference `refresh` writes: a Co-Simulation Get
    /// of none between them needs no refresh (outputs declared after the derivatives, as
    /// the hoist's are, are read without computing the derivatives).
    pub refreshed: (u32, u32),
}

impl<M> Clone for Continuous<M> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<M> Copy for Continuous<M> {}

pub struct Instance<M> {
    pub(crate) logger: Logger,
    pub(crate) interface: Interface,
    /// Set for a model with a continuous-time view, whichever interface it was instantiated for.
    pub(crate) continuous: Option<Continuous<M>>,
    pub(crate) guid: String,
    /// Per value reference, from `M::VARIABLES`.
    pub(crate) access: Box<[Access]>,
    pub(crate) core: Core<M>,
    /// Armed by the test-only hook: the next step (Model Exchange: the next derivatives)
    /// panics inside the model call.
    pub(crate) panic_in_next_step: bool,
    /// The FMI 3.0 interface this instance was made for, or `None` for FMI 2.0: the names
    /// in messages and the state table follow it.
    pub(crate) fmi3: Option<crate::fmi3::machine::Interface>,
    /// The FMI 3.0 function running, whose name the messages of the shared code carry.
    pub(crate) fmi3_call: Option<crate::fmi3::machine::Fn3>,
}

fn kind_name(k: Kind) -> &'static str {
    match k {
        Kind::Real => "Real",
        Kind::Integer => "Integer",
        Kind::Boolean => "Boolean",
    }
}

/// May `var` be set in `state`? (FMI 2.0 CS, table in 4.2.4, footnotes of fmi2SetXXX.)
fn settable(var: &Variable, state: MachineState) -> Result<(), &'static str> {
    if !var.is_settable() || var.variability == Variability::Constant {
        return Err("it is not an input or parameter");
    }
    match state {
        MachineState::Instantiated => Ok(()),
        MachineState::InitializationMode => {
            if var.causality == Causality::Input || var.initial == Some(Initial::Exact) {
                Ok(())
            } else {
                Err("only inputs and variables with initial=\"exact\" may be set in initialization mode")
            }
        }
        MachineState::StepComplete | MachineState::EventMode => {
            if var.causality == Causality::Input || var.variability == Variability::Tunable {
                Ok(())
            } else {
                Err("a fixed parameter can only be set before fmi2ExitInitializationMode")
            }
        }
        MachineState::ContinuousTimeMode => {
            if var.causality == Causality::Input && var.variability == Variability::Continuous {
                Ok(())
            } else {
                Err("in continuous-time mode only continuous-time inputs may be set; the others in event mode")
            }
        }
        _ => Err("not in this state"),
    }
}

/// A value a setter may store: every kind carried as f64 for the range check.
pub(crate) trait SetValue: Copy {
    const KIND: Kind;
    fn as_f64(self) -> f64;
    fn store(self, values: &mut Values, vr: u32);
    fn load(values: &Values, vr: u32) -> Self;
}

impl SetValue for f64 {
    const KIND: Kind = Kind::Real;
    fn as_f64(self) -> f64 {
        self
    }
    fn store(self, values: &mut Values, vr: u32) {
        values.set_real_at(vr, self)
    }
    fn load(values: &Values, vr: u32) -> Self {
        values.real_at(vr)
    }
}

impl SetValue for i32 {
    const KIND: Kind = Kind::Integer;
    fn as_f64(self) -> f64 {
        self as f64
    }
    fn store(self, values: &mut Values, vr: u32) {
        values.set_integer_at(vr, self)
    }
    fn load(values: &Values, vr: u32) -> Self {
        values.integer_at(vr)
    }
}

/// `fmi2Boolean` as it crosses the boundary: an `int`, any non-zero value meaning true.
#[repr(transparent)]
#[derive(Clone, Copy, Default)]
pub(crate) struct Fmi2Bool(pub crate::types::fmi2Boolean);

impl SetValue for Fmi2Bool {
    const KIND: Kind = Kind::Boolean;
    fn as_f64(self) -> f64 {
        (self.0 != 0) as u8 as f64
    }
    fn store(self, values: &mut Values, vr: u32) {
        values.set_boolean_at(vr, self.0 != 0)
    }
    fn load(values: &Values, vr: u32) -> Self {
        Fmi2Bool(values.boolean_at(vr) as crate::types::fmi2Boolean)
    }
}

pub(crate) type Outcome = Result<Status, Status>;

impl<M: CoSimModel> Instance<M> {
    pub(crate) fn new(logger: Logger, interface: Interface, continuous: Option<Continuous<M>>) -> Self {
        Instance {
            logger,
            interface,
            continuous,
            guid: crate::guid::<M>(),
            access: M::VARIABLES.iter().map(Access::of).collect(),
            core: Core::new(),
            panic_in_next_step: false,
            fmi3: None,
            fmi3_call: None,
        }
    }

    /// Logs an error naming the function, enters the error state (FMI 2.0: every
    /// `fmi2Error` does) and returns `fmi2Error`.
    pub(crate) fn fail(&mut self, f: Function, message: impl std::fmt::Display) -> Status {
        let name = self.name_of(f);
        self.logger.log(Status::Error, "logStatusError", &format!("{name}: {message}"));
        if self.core.state != MachineState::Fatal {
            self.core.state = MachineState::Error;
        }
        Status::Error
    }

    /// The function's name in the instance's FMI version.
    pub(crate) fn name_of(&self, f: Function) -> &'static str {
        match (self.fmi3, self.fmi3_call) {
            (None, _) => f.name(),
            (Some(_), Some(g)) => g.name(),
            (Some(_), None) => crate::fmi3::machine::Fn3::from_shared(f).name(),
        }
    }

    fn state_name(&self, state: MachineState) -> &'static str {
        match self.fmi3 {
            None => state.name(),
            Some(i) => crate::fmi3::machine::state_name(i, state),
        }
    }

    /// Refuses a call the state machine does not allow in the current state.
    pub(crate) fn enter(&mut self, f: Function) -> Result<(), Status> {
        let state = self.core.state;
        if state == MachineState::Fatal && f != Function::FreeInstance {
            let (name, free) = (self.name_of(f), self.name_of(Function::FreeInstance));
            self.logger.log(
                Status::Fatal,
                "logStatusFatal",
                &format!("{name}: the instance had a fatal error; only {free} is possible"),
            );
            return Err(Status::Fatal);
        }
        let allowed = match self.fmi3 {
            None => {
                if let Some(wanted) = f.interface().filter(|&i| i != self.interface) {
                    return Err(self.fail(
                        f,
                        format_args!(
                            "a {} function, and this instance was instantiated for {}",
                            wanted.name(),
                            self.interface.name()
                        ),
                    ));
                }
                f.allows(state)
            }
            // The table of the FMI 3.0 function called, which may perform another shared
            // operation (fmi3ActivateModelPartition steps); one no state allows says why.
            Some(i) => {
                let g = self.fmi3_call.unwrap_or(crate::fmi3::machine::Fn3::from_shared(f));
                if g.allowed_states(i) == 0 {
                    return Err(self.fail(f, g.unsupported_reason(i)));
                }
                g.allows(i, state)
            }
        };
        if !allowed {
            let state_name = self.state_name(state);
            return Err(self.fail(f, format_args!("not allowed in state {state_name}")));
        }
        if self.logger.calls_enabled() {
            let (name, state_name) = (self.name_of(f), self.state_name(state));
            self.logger.log(Status::Ok, "logCalls", &format!("{name} in state {state_name}"));
        }
        Ok(())
    }

    fn variable(&mut self, f: Function, vr: u32, kind: Kind) -> Result<&'static Variable, Status> {
        match M::VARIABLES.get(vr as usize) {
            None => Err(self.fail(f, format_args!("unknown value reference {vr}"))),
            Some(v) if v.kind != kind => Err(self.fail(
                f,
                format_args!("value reference {vr} ({}) is a {}, not a {}", v.name, kind_name(v.kind), kind_name(kind)),
            )),
            Some(v) => Ok(v),
        }
    }

    /// In initialization mode, outputs read back must reflect the values set so far.
    /// Only what `wanted` needs, if the model can say so: a master alternating Set and Get
    /// does not pay for a full initialisation each time.
    fn refresh_initial_outputs(&mut self, f: Function, wanted: &[u32]) -> Result<(), Status> {
        if self.core.state == MachineState::InitializationMode && self.core.initial_dirty {
            let ctx = Context { logger: &self.logger, time: self.core.time };
            match self.core.model.initial_outputs(&mut self.core.values, wanted, &ctx) {
                Ok(all) => self.core.initial_dirty = !all,
                Err(e) => return Err(self.fail(f, e)),
            }
        }
        Ok(())
    }

    /// Brings the derivatives (and Model Exchange outputs) in `values` up to date, where a
    /// Get needs them.
    pub(crate) fn refresh_continuous(&mut self, f: Function, vrs: &[u32]) -> Result<(), Status> {
        let Some(c) = self.continuous else { return Ok(()) };
        if !self.core.continuous_stale
            || (self.interface == Interface::CoSimulation
                && vrs.iter().all(|&vr| vr < c.refreshed.0 || vr > c.refreshed.1))
        {
            return Ok(());
        }
        match (c.refresh)(&mut self.core, self.interface) {
            Ok(()) => {
                self.core.continuous_stale = false;
                Ok(())
            }
            Err(e) => Err(self.fail(f, e)),
        }
    }

    pub(crate) fn get<T: SetValue>(&mut self, f: Function, vrs: &[u32], out: &mut [T]) -> Outcome {
        self.enter(f)?;
        self.refresh_initial_outputs(f, vrs)?;
        if self.core.state != MachineState::Instantiated {
            self.refresh_continuous(f, vrs)?;
        }
        for (slot, &vr) in out.iter_mut().zip(vrs) {
            if !self.access.get(vr as usize).is_some_and(|a| a.kind == T::KIND) {
                self.variable(f, vr, T::KIND)?;
            }
            *slot = T::load(&self.core.values, vr);
        }
        Ok(Status::Ok)
    }

    /// All values are checked before any is stored: a refused call changes nothing.
    pub(crate) fn set<T: SetValue>(&mut self, f: Function, vrs: &[u32], input: &[T]) -> Outcome {
        self.enter(f)?;
        let state = self.core.state;
        for (&x, &vr) in input.iter().zip(vrs) {
            if self.access.get(vr as usize).is_some_and(|a| a.kind == T::KIND && a.accepts(state, x.as_f64())) {
                continue;
            }
            // Refused: the declaration says why.
            let var = self.variable(f, vr, T::KIND)?;
            if let Err(why) = settable(var, self.core.state) {
                let state_name = self.state_name(self.core.state);
                return Err(self.fail(f, format_args!("cannot set {} in state {state_name}: {why}", var.name)));
            }
            let v = x.as_f64();
            if !v.is_finite() {
                return Err(self.fail(f, format_args!("{} = {v} refused: values must be finite", var.name)));
            }
            if !var.admits(v) {
                return Err(self.fail(
                    f,
                    format_args!(
                        "{} = {v} refused: outside [{}] {}",
                        var.name,
                        range_text(var),
                        var.unit.unwrap_or("")
                    ),
                ));
            }
        }
        for (&x, &vr) in input.iter().zip(vrs) {
            x.store(&mut self.core.values, vr);
        }
        if !vrs.is_empty() {
            self.core.initial_dirty = true;
            self.core.continuous_stale = true;
        }
        Ok(Status::Ok)
    }

    pub(crate) fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Outcome {
        let f = Function::SetupExperiment;
        self.enter(f)?;
        if !start.is_finite() {
            return Err(self.fail(f, format_args!("startTime {start} is not finite")));
        }
        if let Some(stop) = stop {
            if stop.is_nan() || stop < start {
                return Err(self.fail(f, format_args!("stopTime {stop} is before startTime {start}")));
            }
        }
        self.core.time = start;
        self.core.stop_time = stop;
        Ok(Status::Ok)
    }

    pub(crate) fn enter_initialization_mode(&mut self) -> Outcome {
        self.enter(Function::EnterInitializationMode)?;
        self.core.state = MachineState::InitializationMode;
        self.core.initial_dirty = true;
        Ok(Status::Ok)
    }

    pub(crate) fn exit_initialization_mode(&mut self) -> Outcome {
        let f = Function::ExitInitializationMode;
        self.enter(f)?;
        let ctx = Context { logger: &self.logger, time: self.core.time };
        if let Err(e) = self.core.model.initialize(&mut self.core.values, &ctx) {
            return Err(self.fail(f, e));
        }
        self.core.initial_dirty = false;
        self.core.continuous_stale = true;
        self.core.state = match (self.interface, self.continuous) {
            (Interface::CoSimulation, _) => MachineState::StepComplete,
            (Interface::ModelExchange, Some(c)) => {
                if let Err(e) = (c.initialize)(&mut self.core.model, &mut self.core.values, &ctx) {
                    return Err(self.fail(f, e));
                }
                MachineState::EventMode
            }
            (Interface::ModelExchange, None) => return Err(self.fail(f, "this model has no Model Exchange view")),
        };
        Ok(Status::Ok)
    }

    pub(crate) fn do_step(&mut self, t: f64, h: f64) -> Outcome {
        let f = Function::DoStep;
        self.enter(f)?;
        if !(h > 0.0 && h.is_finite()) {
            return Err(self.fail(f, format_args!("communicationStepSize {h} must be positive and finite")));
        }
        let now = self.core.time;
        // Masters compute communication points as t0 + k*h or by summing steps; both are
        // accepted, anything else is a gap or an overlap.
        let eps = 1e-9 * (1.0 + now.abs());
        if !t.is_finite() || (t - now).abs() > eps {
            return Err(self.fail(
                f,
                format_args!("currentCommunicationPoint {t} does not continue the last step, which ended at {now}"),
            ));
        }
        if let Some(stop) = self.core.stop_time {
            if t + h > stop + eps {
                return Err(self.fail(f, format_args!("a step to {} would pass the stopTime {stop}", t + h)));
            }
        }
        let end = t + h;
        if !end.is_finite() || end <= t {
            return Err(
                self.fail(f, format_args!("communicationStepSize {h} cannot be resolved at t = {t}: t + h is {end}"))
            );
        }
        let work = match self.core.model.step_work(&self.core.values, t, h) {
            Ok(n) => n,
            Err(e) => return Err(self.fail(f, format_args!("at t = {t}: {e}"))),
        };
        if work.is_nan() || work > crate::MAX_STEP_WORK {
            return Err(self.fail(
                f,
                format_args!(
                    "a step of {h} s from t = {t} needs {work:.3e} internal steps, more than the {:.0e} one {} may take \
                     (a bound on the duration of one call): use shorter communication steps",
                    crate::MAX_STEP_WORK,
                    self.name_of(f)
                ),
            ));
        }
        let ctx = Context { logger: &self.logger, time: t };
        if self.panic_in_next_step {
            panic!("test hook: panic inside the model step");
        }
        if let Err(e) = self.core.model.do_step(&mut self.core.values, t, h, &ctx) {
            return Err(self.fail(f, format_args!("at t = {t}: {e}")));
        }
        self.core.time = t + h;
        self.core.continuous_stale = true;
        Ok(Status::Ok)
    }

    pub(crate) fn terminate(&mut self) -> Outcome {
        self.enter(Function::Terminate)?;
        self.core.state = MachineState::Terminated;
        Ok(Status::Ok)
    }

    pub(crate) fn reset(&mut self) -> Outcome {
        self.enter(Function::Reset)?;
        self.core = Core::new();
        Ok(Status::Ok)
    }

    pub(crate) fn snapshot(&self) -> Snapshot<M> {
        Snapshot::new(self.core.clone())
    }

    /// The snapshot `fmi2GetFMUstate` / `fmi3GetFMUState` hands out. Model Exchange writes its
    /// outputs lazily (at the next Get after the integrator set the states), so they are
    /// brought up to date first: a serialised state must carry the outputs of its model state,
    /// which deserialisation checks bit for bit.
    pub(crate) fn snapshot_for(&mut self, f: Function) -> Result<Snapshot<M>, Status> {
        if matches!(self.core.state, MachineState::EventMode | MachineState::ContinuousTimeMode) {
            self.refresh_continuous(f, &[])?;
        }
        Ok(self.snapshot())
    }

    /// An FMU state of a Co-Simulation instance cannot become a Model Exchange one or the
    /// other way round: their states after initialisation differ.
    pub(crate) fn fits(&self, snapshot: &Snapshot<M>) -> Result<(), String> {
        let s = snapshot.core.state;
        let own = match s {
            MachineState::StepComplete => Some(Interface::CoSimulation),
            MachineState::EventMode | MachineState::ContinuousTimeMode => Some(Interface::ModelExchange),
            _ => None,
        };
        match own {
            Some(i) if i != self.interface => Err(format!(
                "the FMU state is of a {} instance (state {}), this instance is {}",
                i.name(),
                s.name(),
                self.interface.name()
            )),
            _ => Ok(()),
        }
    }

    pub(crate) fn restore(&mut self, snapshot: &Snapshot<M>) {
        self.core.clone_from(&snapshot.core);
        self.core.continuous_stale = true;
    }

    pub(crate) fn serialize(&self, snapshot: &Snapshot<M>) -> Vec<u8> {
        let mut w = StateWriter::default();
        snapshot.core.write(&mut w);
        snapshot::seal(&self.guid, &w.into_bytes())
    }

    pub(crate) fn deserialize(&self, bytes: &[u8]) -> Result<Snapshot<M>, StateError> {
        let payload = snapshot::unseal(&self.guid, bytes)?;
        Ok(Snapshot::new(Core::read(payload, &self.core, &self.logger)?))
    }

    pub(crate) fn time(&self) -> f64 {
        self.core.time
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The condensed check accepts exactly what the declaration-based checks accept.
    #[test]
    fn access_agrees_with_the_declaration_in_every_state() {
        let variables = [
            Variable::real("u", "m", "").input(0.0).range(-1.0, 2.0),
            Variable::real("p", "kg", "").parameter(1.0).min(0.5),
            Variable::real("k", "1", "").parameter(1.0).tunable().max(3.0),
            Variable::real("y", "m", "").output(),
            Variable::integer("n", "").parameter(3.0).range(1.0, 9.0),
            Variable::boolean("b", "").parameter(0.0),
        ];
        let values =
            [f64::NEG_INFINITY, -1.5, -1.0, 0.0, 0.5, 0.75, 1.0, 2.0, 2.5, 3.0, 9.0, 10.0, f64::INFINITY, f64::NAN];
        let mut accepted = 0;
        for var in &variables {
            let access = Access::of(var);
            assert_eq!(access.kind, var.kind);
            for state in MachineState::ALL {
                for v in values {
                    let slow = settable(var, state).is_ok() && v.is_finite() && var.admits(v);
                    assert_eq!(access.accepts(state, v), slow, "{} = {v} in {}", var.name, state.name());
                    accepted += slow as usize;
                }
            }
        }
        assert!(accepted > 20, "the table exercises accepted values too: {accepted}");
    }
}
