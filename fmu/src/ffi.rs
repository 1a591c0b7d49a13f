//! The `unsafe` boundary: the bodies of the exported `fmi2*` functions, generic over the
//! model. Every pointer is checked here, every call runs inside `catch_unwind`, and a
//! panic turns the instance fatal instead of unwinding into the host.

use std::ffi::CStr;
use std::os::raw::c_char;
use std::panic::{catch_unwind, AssertUnwindSafe};

use crate::instance::{Fmi2Bool, Instance, Outcome, SetValue, Snapshot, INSTANCE_MAGIC, SNAPSHOT_MAGIC};
use crate::log::Logger;
use crate::machine::{Function, MachineState};
use crate::model::CoSimModel;
use crate::types::*;

fn panic_message(payload: &(dyn std::any::Any + Send)) -> &str {
    payload
        .downcast_ref::<&str>()
        .copied()
        .or_else(|| payload.downcast_ref::<String>().map(String::as_str))
        .unwrap_or("(no message)")
}

/// Resolves a component pointer to a live instance of this model, or says why not on
/// stderr: without an instance there is no logger to say it through.
///
/// # Safety
/// `c` is null or a pointer this library returned from `fmi2Instantiate`.
unsafe fn instance<'a, M: CoSimModel>(c: fmi2Component, f: Function) -> Option<&'a mut Instance<M>> {
    if c.is_null() {
        eprintln!("{}: the component (instance pointer) is NULL", f.name());
        return None;
    }
    // SAFETY: per the FMI contract `c` came from our fmi2Instantiate; the magic number
    // catches a freed instance or a pointer to something else in most cases.
    let inst = unsafe { &mut *(c as *mut Instance<M>) };
    if inst.magic != INSTANCE_MAGIC {
        eprintln!("{}: the component is not a live {} instance", f.name(), M::INFO.model_identifier);
        return None;
    }
    Some(inst)
}

/// Runs `body` on the instance behind `c`, converting the outcome and any panic.
///
/// # Safety
/// As for [`instance`].
unsafe fn with_instance<M: CoSimModel>(
    c: fmi2Component,
    f: Function,
    body: impl FnOnce(&mut Instance<M>) -> Outcome,
) -> fmi2Status {
    let Some(inst) = (unsafe { instance::<M>(c, f) }) else { return fmi2Error };
    let ptr: *mut Instance<M> = inst;
    // SAFETY: `ptr` is the live instance; the closure's borrow ends before the next one.
    match catch_unwind(AssertUnwindSafe(|| body(unsafe { &mut *ptr }))) {
        Ok(Ok(s)) | Ok(Err(s)) => s.raw(),
        Err(payload) => {
            let inst = unsafe { &mut *ptr };
            inst.core.state = MachineState::Fatal;
            let msg = format!("{}: internal error (panic: {}); the instance is unusable", f.name(), panic_message(&*payload));
            let _ = catch_unwind(AssertUnwindSafe(|| inst.logger.log(Status::Fatal, "logStatusFatal", &msg)));
            fmi2Fatal
        }
    }
}

/// Borrows `n` elements at `p`; `n == 0` needs no pointer.
///
/// # Safety
/// `p` is null or points to `n` readable elements.
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() || !p.is_aligned() {
        None
    } else {
        Some(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

/// # Safety
/// `p` is null or points to `n` writable elements.
unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() || !p.is_aligned() {
        None
    } else {
        Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

/// # Safety
/// `s` is null or a NUL-terminated string.
unsafe fn string<'a>(s: *const c_char) -> Option<&'a str> {
    if s.is_null() {
        None
    } else {
        unsafe { CStr::from_ptr(s) }.to_str().ok()
    }
}

pub fn get_types_platform() -> fmi2String {
    c"default".as_ptr()
}

pub fn get_version() -> fmi2String {
    c"2.0".as_ptr()
}

/// # Safety
/// FMI 2.0 `fmi2Instantiate` contract.
pub unsafe fn instantiate<M: CoSimModel>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    fmu_guid: fmi2String,
    _resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    let id = M::INFO.model_identifier;
    if functions.is_null() {
        eprintln!("{id}: fmi2Instantiate: the callback functions pointer is NULL");
        return std::ptr::null_mut();
    }
    // SAFETY: non-null, and the importer passes a valid fmi2CallbackFunctions.
    let functions = unsafe { *functions };
    if functions.logger.is_none() {
        eprintln!("{id}: fmi2Instantiate: the logger callback is NULL (FMI 2.0 requires one)");
        return std::ptr::null_mut();
    }
    let result = catch_unwind(AssertUnwindSafe(|| {
        let name = unsafe { string(instance_name) }.map(str::trim).unwrap_or("");
        let logger = Logger::new(
            functions.logger,
            functions.componentEnvironment,
            if name.is_empty() { id } else { name },
            M::INFO.log_categories,
            logging_on != fmi2False,
        );
        let refuse = |msg: String| {
            logger.log(Status::Error, "logStatusError", &format!("fmi2Instantiate: {msg}"));
            std::ptr::null_mut()
        };
        if name.is_empty() {
            return refuse("the instance name is NULL, blank or not UTF-8".into());
        }
        if fmu_type != fmi2CoSimulation {
            return refuse(format!("{id} supports Co-Simulation only (fmuType {fmu_type} requested)"));
        }
        let expected = crate::guid::<M>();
        match unsafe { string(fmu_guid) } {
            Some(g) if g == expected => {}
            Some(g) => {
                return refuse(format!(
                    "GUID {g} does not match this binary's {expected}: the modelDescription.xml belongs to another build"
                ))
            }
            None => return refuse("the GUID is NULL".into()),
        }
        Box::into_raw(Box::new(Instance::<M>::new(logger))) as fmi2Component
    }));
    result.unwrap_or_else(|p| {
        eprintln!("{id}: fmi2Instantiate: internal error (panic: {})", panic_message(&*p));
        std::ptr::null_mut()
    })
}

/// # Safety
/// `c` is null or from `fmi2Instantiate`; it is not used afterwards.
pub unsafe fn free_instance<M: CoSimModel>(c: fmi2Component) {
    let Some(inst) = (unsafe { instance::<M>(c, Function::FreeInstance) }) else { return };
    inst.magic = 0;
    // SAFETY: created by Box::into_raw in instantiate; the magic is cleared so that a
    // second free is detected in most cases.
    let boxed = unsafe { Box::from_raw(inst as *mut Instance<M>) };
    let _ = catch_unwind(AssertUnwindSafe(|| drop(boxed)));
}

/// # Safety
/// FMI 2.0 contract for `fmi2SetDebugLogging`.
pub unsafe fn set_debug_logging<M: CoSimModel>(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    let f = Function::SetDebugLogging;
    unsafe {
        with_instance::<M>(c, f, |inst| {
            inst.enter(f)?;
            let Some(ptrs) = slice(categories, n) else { return Err(inst.fail(f, "categories is NULL")) };
            let mut names = Vec::with_capacity(n);
            for &p in ptrs {
                match string(p) {
                    Some("testPanicInNextStep") if cfg!(feature = "test-hooks") => inst.panic_in_next_step = true,
                    Some(s) => names.push(s),
                    None => return Err(inst.fail(f, "a category name is NULL or not UTF-8")),
                }
            }
            match inst.logger.set_debug_logging(logging_on != fmi2False, &names) {
                Ok(()) => Ok(Status::Ok),
                Err(e) => Err(inst.fail(f, e)),
            }
        })
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn setup_experiment<M: CoSimModel>(
    c: fmi2Component,
    _tolerance_defined: fmi2Boolean,
    _tolerance: fmi2Real,
    start_time: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, Function::SetupExperiment, |inst| {
            inst.setup_experiment(start_time, (stop_time_defined != fmi2False).then_some(stop_time))
        })
    }
}

macro_rules! simple {
    ($(#[$doc:meta])* $name:ident, $f:ident, $method:ident) => {
        $(#[$doc])*
        /// # Safety
        /// FMI 2.0 contract.
        pub unsafe fn $name<M: CoSimModel>(c: fmi2Component) -> fmi2Status {
            unsafe { with_instance::<M>(c, Function::$f, |inst| inst.$method()) }
        }
    };
}

simple!(enter_initialization_mode, EnterInitializationMode, enter_initialization_mode);
simple!(exit_initialization_mode, ExitInitializationMode, exit_initialization_mode);
simple!(terminate, Terminate, terminate);
simple!(reset, Reset, reset);

/// # Safety
/// `vr` and `value` point to `nvr` elements.
unsafe fn get_values<M: CoSimModel, T: SetValue>(
    c: fmi2Component,
    f: Function,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut T,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, f, |inst| {
            let (Some(vrs), Some(out)) = (slice(vr, nvr), slice_mut(value, nvr)) else {
                inst.enter(f)?;
                return Err(inst.fail(f, "vr or value is NULL with nvr > 0"));
            };
            inst.get(f, vrs, out)
        })
    }
}

/// # Safety
/// `vr` and `value` point to `nvr` elements.
unsafe fn set_values<M: CoSimModel, T: SetValue>(
    c: fmi2Component,
    f: Function,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const T,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, f, |inst| {
            let (Some(vrs), Some(input)) = (slice(vr, nvr), slice(value, nvr)) else {
                inst.enter(f)?;
                return Err(inst.fail(f, "vr or value is NULL with nvr > 0"));
            };
            inst.set(f, vrs, input)
        })
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn get_real<M: CoSimModel>(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2Real) -> fmi2Status {
    unsafe { get_values::<M, f64>(c, Function::GetReal, vr, nvr, value) }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn get_integer<M: CoSimModel>(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2Integer) -> fmi2Status {
    unsafe { get_values::<M, i32>(c, Function::GetInteger, vr, nvr, value) }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn get_boolean<M: CoSimModel>(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2Boolean) -> fmi2Status {
    // Fmi2Bool is a transparent wrapper of fmi2Boolean.
    unsafe { get_values::<M, Fmi2Bool>(c, Function::GetBoolean, vr, nvr, value as *mut Fmi2Bool) }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn get_string<M: CoSimModel>(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2String) -> fmi2Status {
    let f = Function::GetString;
    unsafe {
        with_instance::<M>(c, f, |inst| {
            inst.enter(f)?;
            let (Some(vrs), Some(_)) = (slice(vr, nvr), slice_mut(value, nvr)) else {
                return Err(inst.fail(f, "vr or value is NULL with nvr > 0"));
            };
            match vrs.first() {
                None => Ok(Status::Ok),
                Some(&vr) => Err(inst.fail(f, format_args!("value reference {vr} is not a String variable (this model has none)"))),
            }
        })
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn set_real<M: CoSimModel>(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2Real) -> fmi2Status {
    unsafe { set_values::<M, f64>(c, Function::SetReal, vr, nvr, value) }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn set_integer<M: CoSimModel>(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2Integer) -> fmi2Status {
    unsafe { set_values::<M, i32>(c, Function::SetInteger, vr, nvr, value) }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn set_boolean<M: CoSimModel>(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2Boolean) -> fmi2Status {
    unsafe { set_values::<M, Fmi2Bool>(c, Function::SetBoolean, vr, nvr, value as *const Fmi2Bool) }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn set_string<M: CoSimModel>(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2String) -> fmi2Status {
    let f = Function::SetString;
    unsafe {
        with_instance::<M>(c, f, |inst| {
            inst.enter(f)?;
            let (Some(vrs), Some(_)) = (slice(vr, nvr), slice(value, nvr)) else {
                return Err(inst.fail(f, "vr or value is NULL with nvr > 0"));
            };
            match vrs.first() {
                None => Ok(Status::Ok),
                Some(&vr) => Err(inst.fail(f, format_args!("value reference {vr} is not a String variable (this model has none)"))),
            }
        })
    }
}

/// # Safety
/// `s` is null or came from this instance's `fmi2GetFMUstate`/`fmi2DeSerializeFMUstate`.
unsafe fn snapshot_ref<'a, M: CoSimModel>(s: fmi2FMUstate) -> Option<&'a mut Snapshot<M>> {
    if s.is_null() {
        return None;
    }
    let snap = unsafe { &mut *(s as *mut Snapshot<M>) };
    (snap.magic == SNAPSHOT_MAGIC).then_some(snap)
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn get_fmu_state<M: CoSimModel>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    let f = Function::GetFMUstate;
    unsafe {
        with_instance::<M>(c, f, |inst| {
            inst.enter(f)?;
            if state.is_null() {
                return Err(inst.fail(f, "FMUstate is NULL"));
            }
            // A non-NULL *FMUstate is a state to overwrite in place.
            match snapshot_ref::<M>(*state) {
                Some(existing) => *existing = inst.snapshot(),
                None if (*state).is_null() => *state = Box::into_raw(Box::new(inst.snapshot())) as fmi2FMUstate,
                None => return Err(inst.fail(f, "*FMUstate is neither NULL nor a state of this FMU")),
            }
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn set_fmu_state<M: CoSimModel>(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    let f = Function::SetFMUstate;
    unsafe {
        with_instance::<M>(c, f, |inst| {
            inst.enter(f)?;
            match snapshot_ref::<M>(state) {
                Some(snap) => {
                    inst.restore(snap);
                    Ok(Status::Ok)
                }
                None => Err(inst.fail(f, "FMUstate is NULL or not a state of this FMU")),
            }
        })
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn free_fmu_state<M: CoSimModel>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    let f = Function::FreeFMUstate;
    unsafe {
        with_instance::<M>(c, f, |inst| {
            inst.enter(f)?;
            if state.is_null() {
                return Err(inst.fail(f, "FMUstate is NULL"));
            }
            if (*state).is_null() {
                return Ok(Status::Ok);
            }
            match snapshot_ref::<M>(*state) {
                Some(snap) => {
                    snap.magic = 0;
                    drop(Box::from_raw(snap as *mut Snapshot<M>));
                    *state = std::ptr::null_mut();
                    Ok(Status::Ok)
                }
                None => Err(inst.fail(f, "*FMUstate is not a state of this FMU")),
            }
        })
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn serialized_fmu_state_size<M: CoSimModel>(c: fmi2Component, state: fmi2FMUstate, size: *mut usize) -> fmi2Status {
    let f = Function::SerializedFMUstateSize;
    unsafe {
        with_instance::<M>(c, f, |inst| {
            inst.enter(f)?;
            let Some(snap) = snapshot_ref::<M>(state) else {
                return Err(inst.fail(f, "FMUstate is NULL or not a state of this FMU"));
            };
            if size.is_null() {
                return Err(inst.fail(f, "size is NULL"));
            }
            *size = inst.serialize(snap).len();
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn serialize_fmu_state<M: CoSimModel>(c: fmi2Component, state: fmi2FMUstate, out: *mut fmi2Byte, size: usize) -> fmi2Status {
    let f = Function::SerializeFMUstate;
    unsafe {
        with_instance::<M>(c, f, |inst| {
            inst.enter(f)?;
            let Some(snap) = snapshot_ref::<M>(state) else {
                return Err(inst.fail(f, "FMUstate is NULL or not a state of this FMU"));
            };
            let bytes = inst.serialize(snap);
            if bytes.len() != size {
                return Err(inst.fail(f, format_args!("size {size} differs from fmi2SerializedFMUstateSize's {}", bytes.len())));
            }
            let Some(out) = slice_mut(out as *mut u8, size) else { return Err(inst.fail(f, "serializedState is NULL")) };
            out.copy_from_slice(&bytes);
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn deserialize_fmu_state<M: CoSimModel>(
    c: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    let f = Function::DeSerializeFMUstate;
    unsafe {
        with_instance::<M>(c, f, |inst| {
            inst.enter(f)?;
            if state.is_null() {
                return Err(inst.fail(f, "FMUstate is NULL"));
            }
            let Some(bytes) = slice(bytes as *const u8, size) else { return Err(inst.fail(f, "serializedState is NULL")) };
            let snap = match inst.deserialize(bytes) {
                Ok(s) => s,
                Err(e) => return Err(inst.fail(f, e)),
            };
            match snapshot_ref::<M>(*state) {
                Some(existing) => *existing = snap,
                None if (*state).is_null() => *state = Box::into_raw(Box::new(snap)) as fmi2FMUstate,
                None => return Err(inst.fail(f, "*FMUstate is neither NULL nor a state of this FMU")),
            }
            Ok(Status::Ok)
        })
    }
}

/// Functions the model description declares unsupported: refused with the reason.
///
/// # Safety
/// `c` as for every function.
pub unsafe fn unsupported<M: CoSimModel>(c: fmi2Component, f: Function, n: usize, why: &'static str) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, f, |inst| {
            inst.enter(f)?;
            if n == 0 {
                Ok(Status::Ok)
            } else {
                Err(inst.fail(f, why))
            }
        })
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn do_step<M: CoSimModel>(c: fmi2Component, t: fmi2Real, h: fmi2Real, _no_prior_set_state: fmi2Boolean) -> fmi2Status {
    unsafe { with_instance::<M>(c, Function::DoStep, |inst| inst.do_step(t, h)) }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn cancel_step<M: CoSimModel>(c: fmi2Component) -> fmi2Status {
    let f = Function::CancelStep;
    // fmi2DoStep never returns fmi2Pending, so no state allows this: the table refuses it.
    unsafe { with_instance::<M>(c, f, |inst| inst.enter(f).map(|_| Status::Ok)) }
}

/// Status queries. `kind` selects the question; one this FMU cannot answer gives
/// `fmi2Discard`, as the standard asks.
///
/// # Safety
/// FMI 2.0 contract; `value` points to a `T`.
pub unsafe fn get_status_of<M: CoSimModel, T>(
    c: fmi2Component,
    f: Function,
    kind: fmi2StatusKind,
    value: *mut T,
    answer: impl FnOnce(&Instance<M>, fmi2StatusKind) -> Option<T>,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, f, |inst| {
            inst.enter(f)?;
            if value.is_null() {
                return Err(inst.fail(f, "value is NULL"));
            }
            match answer(inst, kind) {
                Some(v) => {
                    *value = v;
                    Ok(Status::Ok)
                }
                None => {
                    inst.logger.log(
                        Status::Warning,
                        "logStatusWarning",
                        &format!("{}: status kind {kind} is not available (fmi2DoStep is synchronous)", f.name()),
                    );
                    Ok(Status::Discard)
                }
            }
        })
    }
}

pub fn last_successful_time<M: CoSimModel>(inst: &Instance<M>, kind: fmi2StatusKind) -> Option<fmi2Real> {
    (kind == fmi2LastSuccessfulTime).then(|| inst.time())
}

pub fn terminated<M: CoSimModel>(_: &Instance<M>, kind: fmi2StatusKind) -> Option<fmi2Boolean> {
    (kind == fmi2Terminated).then_some(fmi2False)
}

pub fn no_answer<M: CoSimModel, T>(_: &Instance<M>, _: fmi2StatusKind) -> Option<T> {
    None
}
