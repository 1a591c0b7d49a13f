//! The `unsafe` boundary of FMI 3.0: the bodies of the exported `fmi3*` functions, generic
//! over the model. It shares with FMI 2.0 the instance shell (type tag, call guard), the
//! instance, its values, checks, FMU state and panic containment, and differs in the C
//! signatures, the names, the state table ([`super::machine`]) and the logger callback.
//!
//! One difference of contract: a call made from inside the logger (or from another thread)
//! into an instance whose call is running is refused with `fmi3Error`, and the running call
//! completes as it would have without it.

use std::cell::UnsafeCell;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

use super::machine::{Fn3, Interface};
use super::types::*;
use crate::ffi::{
    install_panic_hook, live_states, panic_report, register_state, slice, slice_mut, snapshot_ref, string, InsideCall,
    Shell,
};
use crate::instance::{Instance, Outcome, SetValue, Snapshot};
use crate::log::Logger;
use crate::machine::{Function, MachineState};
use crate::model::CoSimModel;
use crate::types::Status;
use crate::values::Values;
use model_description::Kind;

/// What [`Shell::running`] holds for a running FMI 3.0 call: offset from the FMI 2.0 codes.
const RUNNING_BASE: usize = 1 << 16;

fn running_name(running: usize) -> &'static str {
    Fn3::ALL.iter().find(|&&g| g as usize + RUNNING_BASE == running).map_or("another function", |g| g.name())
}

/// Resolves an instance pointer to a live FMI 3.0 instance shell of this model, or says why
/// not on stderr: without an instance there is no logger to say it through.
///
/// # Safety
/// `c` is null or a pointer an FMU built with this layer returned from an instantiation.
unsafe fn shell3<'a, M: CoSimModel>(c: fmi3Instance, f: Fn3) -> Option<&'a Shell<M>> {
    if c.is_null() {
        eprintln!("{}: the instance pointer is NULL", f.name());
        return None;
    }
    if !(c as *const Shell<M>).is_aligned() {
        eprintln!("{}: the instance is not an instance pointer (misaligned)", f.name());
        return None;
    }
    // SAFETY: every instance made with this layer starts with its tag.
    let tag = unsafe { &*(c as *const AtomicU64) }.load(Ordering::Acquire);
    if tag != Shell::<M>::TAG {
        eprintln!(
            "{}: the instance is not a live {} instance (freed, or an instance of another FMU)",
            f.name(),
            M::INFO.model_identifier
        );
        return None;
    }
    // SAFETY: the tag says it is a live Shell<M>.
    Some(unsafe { &*(c as *const Shell<M>) })
}

/// Logs an error naming the function and enters the error state, as every `fmi3Error` does.
pub(crate) fn fail3<M: CoSimModel>(inst: &mut Instance<M>, f: Fn3, message: impl std::fmt::Display) -> Status {
    inst.logger.log(Status::Error, "logStatusError", &format!("{}: {message}", f.name()));
    if inst.core.state != MachineState::Fatal {
        inst.core.state = MachineState::Error;
    }
    Status::Error
}

/// The state-machine check of a function the shared instance code does not perform.
pub(crate) fn enter3<M: CoSimModel>(inst: &mut Instance<M>, f: Fn3) -> Result<Interface, Status> {
    let interface = inst.fmi3.unwrap_or(Interface::CoSimulation);
    let state = inst.core.state;
    if state == MachineState::Fatal && f != Fn3::FreeInstance {
        inst.logger.log(
            Status::Fatal,
            "logStatusFatal",
            &format!("{}: the instance had a fatal error; only fmi3FreeInstance is possible", f.name()),
        );
        return Err(Status::Fatal);
    }
    if f.allowed_states(interface) == 0 {
        return Err(fail3(inst, f, f.unsupported_reason(interface)));
    }
    if !f.allows(interface, state) {
        let name = super::machine::state_name(interface, state);
        return Err(fail3(inst, f, format_args!("not allowed in state {name}")));
    }
    if inst.logger.calls_enabled() {
        let name = super::machine::state_name(interface, state);
        inst.logger.log(Status::Ok, "logCalls", &format!("{} in state {name}", f.name()));
    }
    Ok(interface)
}

/// Runs `body` on the FMI 3.0 instance behind `c`, converting the outcome and any panic.
///
/// # Safety
/// As for [`shell3`].
pub(crate) unsafe fn with_instance3<M: CoSimModel>(
    c: fmi3Instance,
    f: Fn3,
    body: impl FnOnce(&mut Instance<M>) -> Outcome,
) -> fmi3Status {
    let Some(shell) = (unsafe { shell3::<M>(c, f) }) else { return fmi3Error };
    if let Err(running) =
        shell.running.compare_exchange(0, f as usize + RUNNING_BASE, Ordering::Acquire, Ordering::Relaxed)
    {
        let running = if running >= RUNNING_BASE { running_name(running) } else { "an FMI 2.0 function" };
        shell.reporter.log(
            Status::Error,
            "logStatusError",
            &format!(
                "{}: refused: {running} of this instance is still running (a call from inside one of its callbacks, or \
                 from another thread); {running} completes as if this call had not been made",
                f.name()
            ),
        );
        return fmi3Error;
    }
    let _inside = InsideCall::enter();
    // SAFETY: the compare-and-swap made this the only call using the instance until the
    // store below.
    let inst = unsafe { &mut *shell.instance.get() };
    let status = match catch_unwind(AssertUnwindSafe(|| {
        if inst.fmi3.is_none() {
            return Err(fail3(inst, f, "the instance is an FMI 2.0 instance: use the fmi2 functions"));
        }
        inst.fmi3_call = Some(f);
        let outcome = body(&mut *inst);
        inst.fmi3_call = None;
        outcome
    })) {
        Ok(Ok(s)) | Ok(Err(s)) => s.raw(),
        Err(payload) => {
            inst.core.state = MachineState::Fatal;
            let msg = format!("{}: internal error ({}); the instance is unusable", f.name(), panic_report(&*payload));
            let _ = catch_unwind(AssertUnwindSafe(|| inst.logger.log(Status::Fatal, "logStatusFatal", &msg)));
            fmi3Fatal
        }
    };
    shell.running.store(0, Ordering::Release);
    status
}

pub fn get_version() -> *const std::os::raw::c_char {
    c"3.0".as_ptr()
}

/// Checks the instantiation arguments every interface has, and makes the instance.
///
/// # Safety
/// `instance_name` and `token` are null or NUL-terminated strings.
unsafe fn instantiate3<M: CoSimModel>(
    interface: Interface,
    instance_name: fmi3String,
    token: fmi3String,
    logging_on: fmi3Boolean,
    environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
    extra_check: impl FnOnce() -> Result<(), String>,
) -> fmi3Instance {
    let id = M::INFO.model_identifier;
    install_panic_hook();
    let _inside = InsideCall::enter();
    let result = catch_unwind(AssertUnwindSafe(|| {
        let name = unsafe { string(instance_name) }.map(str::trim).unwrap_or("");
        let logger = Logger::new_fmi3(
            log_message,
            environment,
            if name.is_empty() { id } else { name },
            M::INFO.log_categories,
            logging_on != fmi3False,
        );
        let function = match interface {
            Interface::CoSimulation => "fmi3InstantiateCoSimulation",
            Interface::ScheduledExecution => "fmi3InstantiateScheduledExecution",
        };
        let refuse = |msg: String| {
            logger.log(Status::Error, "logStatusError", &format!("{function}: {msg}"));
            if log_message.is_none() {
                eprintln!("{id}: {function}: {msg}");
            }
            std::ptr::null_mut()
        };
        if name.is_empty() {
            return refuse("the instance name is NULL, blank or not UTF-8".into());
        }
        let expected = crate::guid::<M>();
        match unsafe { string(token) } {
            Some(g) if g == expected => {}
            Some(g) => {
                return refuse(format!(
                    "instantiationToken {g} does not match this binary's {expected}: the modelDescription.xml belongs \
                     to another build"
                ))
            }
            None => return refuse("the instantiationToken is NULL".into()),
        }
        if let Err(msg) = extra_check() {
            return refuse(msg);
        }
        let mut instance = Instance::<M>::new(logger.clone());
        instance.fmi3 = Some(interface);
        let shell = Shell {
            tag: AtomicU64::new(Shell::<M>::TAG),
            running: AtomicUsize::new(0),
            reporter: logger,
            instance: UnsafeCell::new(instance),
        };
        Box::into_raw(Box::new(shell)) as fmi3Instance
    }));
    result.unwrap_or_else(|p| {
        let report = panic_report(&*p);
        let logger = Logger::new_fmi3(log_message, environment, id, M::INFO.log_categories, true);
        let _ = catch_unwind(AssertUnwindSafe(|| {
            logger.log(Status::Fatal, "logStatusFatal", &format!("instantiation: internal error ({report})"))
        }));
        std::ptr::null_mut()
    })
}

/// # Safety
/// FMI 3.0 `fmi3InstantiateCoSimulation` contract.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate_co_simulation<M: CoSimModel>(
    instance_name: fmi3String,
    token: fmi3String,
    _resource_path: fmi3String,
    _visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    event_mode_used: fmi3Boolean,
    _early_return_allowed: fmi3Boolean,
    _required_intermediate: *const fmi3ValueReference,
    n_required_intermediate: usize,
    environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
    _intermediate_update: fmi3IntermediateUpdateCallback,
) -> fmi3Instance {
    unsafe {
        instantiate3::<M>(Interface::CoSimulation, instance_name, token, logging_on, environment, log_message, || {
            if event_mode_used != fmi3False {
                return Err("eventModeUsed is true, but hasEventMode is false: this FMU has no events".into());
            }
            if n_required_intermediate != 0 {
                return Err(format!(
                    "{n_required_intermediate} required intermediate variables asked for, but providesIntermediateUpdate \
                     is false"
                ));
            }
            Ok(())
        })
    }
}

/// An instantiation for an interface this archive does not declare: NULL, with the reason
/// through the importer's logger (or stderr without one).
///
/// # Safety
/// `log_message` is NULL or the importer's callback.
pub unsafe fn refuse_instantiation<M: CoSimModel>(
    function: &str,
    environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
    why: &str,
) -> fmi3Instance {
    let id = M::INFO.model_identifier;
    let msg = format!("{function}: {why}");
    if log_message.is_none() {
        eprintln!("{id}: {msg}");
    }
    let logger = Logger::new_fmi3(log_message, environment, id, M::INFO.log_categories, true);
    let _ = catch_unwind(AssertUnwindSafe(|| logger.log(Status::Error, "logStatusError", &msg)));
    std::ptr::null_mut()
}

/// # Safety
/// `c` is null or from an instantiation; it is not used afterwards.
pub unsafe fn free_instance<M: CoSimModel>(c: fmi3Instance) {
    let f = Fn3::FreeInstance;
    let Some(shell) = (unsafe { shell3::<M>(c, f) }) else { return };
    if shell.running.compare_exchange(0, f as usize + RUNNING_BASE, Ordering::Acquire, Ordering::Relaxed).is_err() {
        shell.reporter.log(
            Status::Error,
            "logStatusError",
            "fmi3FreeInstance: refused: a call of this instance is still running",
        );
        return;
    }
    shell.tag.store(0, Ordering::Release);
    let _inside = InsideCall::enter();
    let _ = catch_unwind(AssertUnwindSafe(|| {
        let owned: Vec<usize> = {
            let mut live = live_states();
            let owned: Vec<usize> = live.iter().filter(|&(_, &owner)| owner == c as usize).map(|(&s, _)| s).collect();
            for s in &owned {
                live.remove(s);
            }
            owned
        };
        for state in owned {
            // SAFETY: registered by this instance, hence a live Snapshot<M> made by Box.
            drop(unsafe { Box::from_raw(state as *mut Snapshot<M>) });
        }
        // SAFETY: created by Box::into_raw at instantiation; the tag is cleared.
        drop(unsafe { Box::from_raw(c as *mut Shell<M>) });
    }));
}

/// # Safety
/// FMI 3.0 contract for `fmi3SetDebugLogging`.
pub unsafe fn set_debug_logging<M: CoSimModel>(
    c: fmi3Instance,
    logging_on: fmi3Boolean,
    n: usize,
    categories: *const fmi3String,
) -> fmi3Status {
    let f = Fn3::SetDebugLogging;
    unsafe {
        with_instance3::<M>(c, f, |inst| {
            enter3(inst, f)?;
            let Some(ptrs) = slice(categories, n) else { return Err(fail3(inst, f, "categories is NULL")) };
            let mut names = Vec::with_capacity(n);
            for &p in ptrs {
                match string(p) {
                    Some("testPanicInNextStep") if cfg!(feature = "test-hooks") => inst.panic_in_next_step = true,
                    Some(s) => names.push(s),
                    None => return Err(fail3(inst, f, "a category name is NULL or not UTF-8")),
                }
            }
            match inst.logger.set_debug_logging(logging_on != fmi3False, &names) {
                Ok(()) => Ok(Status::Ok),
                Err(e) => Err(fail3(inst, f, e)),
            }
        })
    }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn enter_initialization_mode<M: CoSimModel>(
    c: fmi3Instance,
    _tolerance_defined: fmi3Boolean,
    _tolerance: fmi3Float64,
    start_time: fmi3Float64,
    stop_time_defined: fmi3Boolean,
    stop_time: fmi3Float64,
) -> fmi3Status {
    unsafe {
        with_instance3::<M>(c, Fn3::EnterInitializationMode, |inst| {
            inst.setup_experiment(start_time, (stop_time_defined != fmi3False).then_some(stop_time))?;
            inst.enter_initialization_mode()
        })
    }
}

macro_rules! simple3 {
    ($name:ident, $f:ident, $method:ident) => {
        /// # Safety
        /// FMI 3.0 contract.
        pub unsafe fn $name<M: CoSimModel>(c: fmi3Instance) -> fmi3Status {
            unsafe { with_instance3::<M>(c, Fn3::$f, |inst| inst.$method()) }
        }
    };
}

simple3!(exit_initialization_mode, ExitInitializationMode, exit_initialization_mode);
simple3!(terminate, Terminate, terminate);
simple3!(reset, Reset, reset);

/// `fmi3Boolean` as it crosses the boundary: a byte, any non-zero value meaning true.
#[repr(transparent)]
#[derive(Clone, Copy, Default)]
pub(crate) struct Fmi3Bool(pub u8);

impl SetValue for Fmi3Bool {
    const KIND: Kind = Kind::Boolean;
    fn as_f64(self) -> f64 {
        (self.0 != 0) as u8 as f64
    }
    fn store(self, values: &mut Values, vr: u32) {
        values.set_boolean_at(vr, self.0 != 0)
    }
    fn load(values: &Values, vr: u32) -> Self {
        Fmi3Bool(values.boolean_at(vr) as u8)
    }
}

/// FMI 3.0 reads and writes an Enumeration with fmi3Get/SetInt64 and an Int32 with
/// fmi3Get/SetInt32, where FMI 2.0 has one Integer type for both: `Some(true)` asks that
/// every value reference be an enumeration, `Some(false)` that none be, `None` nothing.
fn enumerations_match<M: CoSimModel>(
    inst: &mut Instance<M>,
    f: Fn3,
    vrs: &[fmi3ValueReference],
    enumerations: Option<bool>,
) -> Result<(), Status> {
    let Some(want) = enumerations else { return Ok(()) };
    for &vr in vrs {
        if let Some(var) = M::VARIABLES.get(vr as usize) {
            if var.kind == Kind::Integer && var.enumeration.is_some() != want {
                inst.enter(Function::GetInteger)?;
                let (is, use_) = if want {
                    ("an Int32", "fmi3GetInt32/fmi3SetInt32")
                } else {
                    ("an Enumeration", "fmi3GetInt64/fmi3SetInt64")
                };
                return Err(fail3(inst, f, format_args!("value reference {vr} ({}) is {is}: use {use_}", var.name)));
            }
        }
    }
    Ok(())
}

/// An Enumeration value as FMI 3.0 passes it. The range check (the items' values) sees the
/// full 64-bit value, so that nothing outside `i32` is ever stored.
#[repr(transparent)]
#[derive(Clone, Copy, Default)]
pub(crate) struct Enum64(pub i64);

impl SetValue for Enum64 {
    const KIND: Kind = Kind::Integer;
    fn as_f64(self) -> f64 {
        self.0 as f64
    }
    fn store(self, values: &mut Values, vr: u32) {
        values.set_integer_at(vr, self.0 as i32)
    }
    fn load(values: &Values, vr: u32) -> Self {
        Enum64(values.integer_at(vr) as i64)
    }
}

/// A typed getter. Every variable of these models is a scalar, so `nValues` equals
/// `nValueReferences`.
///
/// # Safety
/// `vr` points to `nvr` elements and `value` to `n_values`.
pub(crate) unsafe fn get_values<M: CoSimModel, T: SetValue>(
    c: fmi3Instance,
    f: Fn3,
    op: Function,
    vr: *const fmi3ValueReference,
    nvr: usize,
    value: *mut T,
    n_values: usize,
    enumerations: Option<bool>,
) -> fmi3Status {
    unsafe {
        with_instance3::<M>(c, f, |inst| {
            if n_values != nvr {
                inst.enter(op)?;
                return Err(fail3(
                    inst,
                    f,
                    format_args!("nValues {n_values} differs from nValueReferences {nvr} (every variable is a scalar)"),
                ));
            }
            let (Some(vrs), Some(out)) = (slice(vr, nvr), slice_mut(value, nvr)) else {
                inst.enter(op)?;
                return Err(fail3(inst, f, "valueReferences or values is NULL with nValueReferences > 0"));
            };
            enumerations_match(inst, f, vrs, enumerations)?;
            inst.get(op, vrs, out)
        })
    }
}

/// A typed setter; see [`get_values`].
///
/// # Safety
/// `vr` points to `nvr` elements and `value` to `n_values`.
pub(crate) unsafe fn set_values<M: CoSimModel, T: SetValue>(
    c: fmi3Instance,
    f: Fn3,
    op: Function,
    vr: *const fmi3ValueReference,
    nvr: usize,
    value: *const T,
    n_values: usize,
    enumerations: Option<bool>,
) -> fmi3Status {
    unsafe {
        with_instance3::<M>(c, f, |inst| {
            if n_values != nvr {
                inst.enter(op)?;
                return Err(fail3(
                    inst,
                    f,
                    format_args!("nValues {n_values} differs from nValueReferences {nvr} (every variable is a scalar)"),
                ));
            }
            let (Some(vrs), Some(input)) = (slice(vr, nvr), slice(value, nvr)) else {
                inst.enter(op)?;
                return Err(fail3(inst, f, "valueReferences or values is NULL with nValueReferences > 0"));
            };
            enumerations_match(inst, f, vrs, enumerations)?;
            inst.set(op, vrs, input)
        })
    }
}

/// A getter or setter of a type this model has no variable of: correct only when it names
/// no variable. `values_ok` says whether the value array is present (or not needed).
///
/// # Safety
/// `vr` points to `nvr` elements.
pub unsafe fn no_variables_of_type<M: CoSimModel>(
    c: fmi3Instance,
    f: Fn3,
    type_name: &'static str,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values_ok: bool,
) -> fmi3Status {
    unsafe {
        with_instance3::<M>(c, f, |inst| {
            enter3(inst, f)?;
            let Some(vrs) = slice(vr, nvr) else {
                return Err(fail3(inst, f, "valueReferences is NULL with nValueReferences > 0"));
            };
            if nvr > 0 && !values_ok {
                return Err(fail3(inst, f, "values is NULL with nValueReferences > 0"));
            }
            match vrs.first() {
                None => Ok(Status::Ok),
                Some(&vr) => Err(match M::VARIABLES.get(vr as usize) {
                    Some(var) => fail3(
                        inst,
                        f,
                        format_args!("value reference {vr} ({}) is not a {type_name} (this model has none)", var.name),
                    ),
                    None => fail3(inst, f, format_args!("unknown value reference {vr}")),
                }),
            }
        })
    }
}

/// A function that no state of this FMU allows: `fmi3Error`, with the reason.
///
/// # Safety
/// `c` as for every function.
pub unsafe fn unsupported<M: CoSimModel>(c: fmi3Instance, f: Fn3) -> fmi3Status {
    unsafe { with_instance3::<M>(c, f, |inst| enter3(inst, f).map(|_| Status::Ok)) }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn get_fmu_state<M: CoSimModel>(c: fmi3Instance, state: *mut fmi3FMUState) -> fmi3Status {
    let f = Fn3::GetFMUState;
    unsafe {
        with_instance3::<M>(c, f, |inst| {
            inst.enter(Function::GetFMUstate)?;
            if state.is_null() {
                return Err(fail3(inst, f, "FMUState is NULL"));
            }
            match snapshot_ref::<M>(*state) {
                Some(existing) => *existing = inst.snapshot(),
                None if (*state).is_null() => *state = register_state(c, inst.snapshot()),
                None => return Err(fail3(inst, f, "*FMUState is neither NULL nor a live state of this FMU")),
            }
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn set_fmu_state<M: CoSimModel>(c: fmi3Instance, state: fmi3FMUState) -> fmi3Status {
    let f = Fn3::SetFMUState;
    unsafe {
        with_instance3::<M>(c, f, |inst| {
            inst.enter(Function::SetFMUstate)?;
            match snapshot_ref::<M>(state) {
                Some(snap) => {
                    inst.restore(snap);
                    Ok(Status::Ok)
                }
                None => Err(fail3(inst, f, "FMUState is NULL, freed, or not a state of this FMU")),
            }
        })
    }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn free_fmu_state<M: CoSimModel>(c: fmi3Instance, state: *mut fmi3FMUState) -> fmi3Status {
    let f = Fn3::FreeFMUState;
    unsafe {
        with_instance3::<M>(c, f, |inst| {
            inst.enter(Function::FreeFMUstate)?;
            if state.is_null() {
                return Err(fail3(inst, f, "FMUState is NULL"));
            }
            if (*state).is_null() {
                return Ok(Status::Ok);
            }
            match snapshot_ref::<M>(*state) {
                Some(snap) => {
                    live_states().remove(&(*state as usize));
                    snap.tag = 0;
                    drop(Box::from_raw(snap as *mut Snapshot<M>));
                    *state = std::ptr::null_mut();
                    Ok(Status::Ok)
                }
                None => Err(fail3(inst, f, "*FMUState is freed or not a state of this FMU")),
            }
        })
    }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn serialized_fmu_state_size<M: CoSimModel>(
    c: fmi3Instance,
    state: fmi3FMUState,
    size: *mut usize,
) -> fmi3Status {
    let f = Fn3::SerializedFMUStateSize;
    unsafe {
        with_instance3::<M>(c, f, |inst| {
            inst.enter(Function::SerializedFMUstateSize)?;
            let Some(snap) = snapshot_ref::<M>(state) else {
                return Err(fail3(inst, f, "FMUState is NULL or not a state of this FMU"));
            };
            if size.is_null() {
                return Err(fail3(inst, f, "size is NULL"));
            }
            *size = inst.serialize(snap).len();
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn serialize_fmu_state<M: CoSimModel>(
    c: fmi3Instance,
    state: fmi3FMUState,
    out: *mut fmi3Byte,
    size: usize,
) -> fmi3Status {
    let f = Fn3::SerializeFMUState;
    unsafe {
        with_instance3::<M>(c, f, |inst| {
            inst.enter(Function::SerializeFMUstate)?;
            let Some(snap) = snapshot_ref::<M>(state) else {
                return Err(fail3(inst, f, "FMUState is NULL or not a state of this FMU"));
            };
            let bytes = inst.serialize(snap);
            if bytes.len() != size {
                return Err(fail3(
                    inst,
                    f,
                    format_args!("size {size} differs from fmi3SerializedFMUStateSize's {}", bytes.len()),
                ));
            }
            let Some(out) = slice_mut(out, size) else {
                return Err(fail3(inst, f, "serializedState is NULL"));
            };
            out.copy_from_slice(&bytes);
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn deserialize_fmu_state<M: CoSimModel>(
    c: fmi3Instance,
    bytes: *const fmi3Byte,
    size: usize,
    state: *mut fmi3FMUState,
) -> fmi3Status {
    let f = Fn3::DeserializeFMUState;
    unsafe {
        with_instance3::<M>(c, f, |inst| {
            inst.enter(Function::DeSerializeFMUstate)?;
            if state.is_null() {
                return Err(fail3(inst, f, "FMUState is NULL"));
            }
            let Some(bytes) = slice(bytes, size) else {
                return Err(fail3(inst, f, "serializedState is NULL"));
            };
            let snap = match inst.deserialize(bytes) {
                Ok(s) => s,
                Err(e) => return Err(fail3(inst, f, e)),
            };
            match snapshot_ref::<M>(*state) {
                Some(existing) => *existing = snap,
                None if (*state).is_null() => *state = register_state(c, snap),
                None => return Err(fail3(inst, f, "*FMUState is neither NULL nor a live state of this FMU")),
            }
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// FMI 3.0 contract: the four out-arguments point to writable values.
#[allow(clippy::too_many_arguments)]
pub unsafe fn do_step<M: CoSimModel>(
    c: fmi3Instance,
    t: fmi3Float64,
    h: fmi3Float64,
    _no_set_fmu_state_prior: fmi3Boolean,
    event_handling_needed: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    early_return: *mut fmi3Boolean,
    last_successful_time: *mut fmi3Float64,
) -> fmi3Status {
    let f = Fn3::DoStep;
    unsafe {
        with_instance3::<M>(c, f, |inst| {
            let outs = [event_handling_needed, terminate_simulation, early_return];
            if outs.iter().any(|p| p.is_null()) || last_successful_time.is_null() {
                inst.enter(Function::DoStep)?;
                return Err(fail3(
                    inst,
                    f,
                    "eventHandlingNeeded, terminateSimulation, earlyReturn or lastSuccessfulTime is NULL",
                ));
            }
            let result = inst.do_step(t, h);
            // No events, no early return: the flags are false whatever the outcome, and the
            // time reached is the end of the step or, after a refusal, where the instance is.
            for p in outs {
                *p = fmi3False;
            }
            *last_successful_time = inst.time();
            result
        })
    }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn get_boolean<M: CoSimModel>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    value: *mut fmi3Boolean,
    n_values: usize,
) -> fmi3Status {
    // Fmi3Bool is a transparent wrapper of the byte.
    unsafe {
        get_values::<M, Fmi3Bool>(c, Fn3::GetBoolean, Function::GetBoolean, vr, nvr, value.cast(), n_values, None)
    }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn set_boolean<M: CoSimModel>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    value: *const fmi3Boolean,
    n_values: usize,
) -> fmi3Status {
    unsafe {
        set_values::<M, Fmi3Bool>(c, Fn3::SetBoolean, Function::SetBoolean, vr, nvr, value.cast(), n_values, None)
    }
}

/// # Safety
/// FMI 3.0 `fmi3InstantiateScheduledExecution` contract.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate_scheduled_execution<M: CoSimModel>(
    _instance_name: fmi3String,
    _token: fmi3String,
    _resource_path: fmi3String,
    _visible: fmi3Boolean,
    _logging_on: fmi3Boolean,
    environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
    _clock_update: fmi3ClockUpdateCallback,
    _lock: fmi3LockPreemptionCallback,
    _unlock: fmi3UnlockPreemptionCallback,
) -> fmi3Instance {
    unsafe {
        refuse_instantiation::<M>(
            "fmi3InstantiateScheduledExecution",
            environment,
            log_message,
            "this FMI 3.0 archive has no Scheduled Execution interface",
        )
    }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn activate_model_partition<M: CoSimModel>(
    c: fmi3Instance,
    _clock: fmi3ValueReference,
    _activation_time: fmi3Float64,
) -> fmi3Status {
    unsafe { unsupported::<M>(c, Fn3::ActivateModelPartition) }
}

/// # Safety
/// FMI 3.0 contract: `fmi3GetInt64`, which reads the Enumeration variables.
pub unsafe fn get_int64<M: CoSimModel>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    value: *mut fmi3Int64,
    n_values: usize,
) -> fmi3Status {
    unsafe {
        get_values::<M, Enum64>(c, Fn3::GetInt64, Function::GetInteger, vr, nvr, value.cast(), n_values, Some(true))
    }
}

/// # Safety
/// FMI 3.0 contract: `fmi3SetInt64`, which writes the Enumeration variables.
pub unsafe fn set_int64<M: CoSimModel>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    value: *const fmi3Int64,
    n_values: usize,
) -> fmi3Status {
    unsafe {
        set_values::<M, Enum64>(c, Fn3::SetInt64, Function::SetInteger, vr, nvr, value.cast(), n_values, Some(true))
    }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn get_float64<M: CoSimModel>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    value: *mut fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    unsafe { get_values::<M, f64>(c, Fn3::GetFloat64, Function::GetReal, vr, nvr, value, n_values, None) }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn set_float64<M: CoSimModel>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    value: *const fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    unsafe { set_values::<M, f64>(c, Fn3::SetFloat64, Function::SetReal, vr, nvr, value, n_values, None) }
}

/// # Safety
/// FMI 3.0 contract: `fmi3GetInt32`, for the Int32 variables (not the enumerations).
pub unsafe fn get_int32<M: CoSimModel>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    value: *mut fmi3Int32,
    n_values: usize,
) -> fmi3Status {
    unsafe { get_values::<M, i32>(c, Fn3::GetInt32, Function::GetInteger, vr, nvr, value, n_values, Some(false)) }
}

/// # Safety
/// FMI 3.0 contract: `fmi3SetInt32`, for the Int32 variables (not the enumerations).
pub unsafe fn set_int32<M: CoSimModel>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    value: *const fmi3Int32,
    n_values: usize,
) -> fmi3Status {
    unsafe { set_values::<M, i32>(c, Fn3::SetInt32, Function::SetInteger, vr, nvr, value, n_values, Some(false)) }
}
