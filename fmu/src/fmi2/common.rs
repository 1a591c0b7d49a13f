//! Instantiation, the calls every instance has, and the values.

use std::cell::UnsafeCell;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

use super::{install_panic_hook, panic_report, shell, slice, slice_mut, string, with_instance, InsideCall, Shell};
use crate::instance::{Continuous, Fmi2Bool, Instance, SetValue, Snapshot};
use crate::log::Logger;
use crate::machine::{Function, Interface};
use crate::model::CoSimModel;
use crate::types::*;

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
    resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    unsafe {
        instantiate_with::<M>(
            instance_name,
            fmu_type,
            fmu_guid,
            resource_location,
            functions,
            visible,
            logging_on,
            None,
        )
    }
}

/// `fmi2Instantiate` for a model with or without a continuous-time view: Model Exchange is
/// offered with one.
///
/// # Safety
/// FMI 2.0 `fmi2Instantiate` contract.
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe fn instantiate_with<M: CoSimModel>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    fmu_guid: fmi2String,
    _resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
    continuous: Option<Continuous<M>>,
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
    install_panic_hook();
    let _inside = InsideCall::enter();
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
        let interface = if fmu_type == fmi2CoSimulation {
            Interface::CoSimulation
        } else if fmu_type != fmi2ModelExchange {
            return refuse(format!(
                "fmuType {fmu_type} is neither fmi2ModelExchange ({fmi2ModelExchange}) nor fmi2CoSimulation ({fmi2CoSimulation})"
            ));
        } else if continuous.is_some() && M::MODEL_EXCHANGE.is_some() {
            Interface::ModelExchange
        } else {
            return refuse(format!("{id} supports Co-Simulation only (fmuType fmi2ModelExchange requested)"));
        };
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
        let shell = Shell {
            tag: AtomicU64::new(Shell::<M>::TAG),
            running: AtomicUsize::new(0),
            reporter: logger.clone(),
            instance: UnsafeCell::new(Instance::<M>::new(logger, interface, continuous)),
        };
        Box::into_raw(Box::new(shell)) as fmi2Component
    }));
    result.unwrap_or_else(|p| {
        // No instance, hence no logger of it: the importer's callback, called directly.
        let report = panic_report(&*p);
        let logger = Logger::new(functions.logger, functions.componentEnvironment, id, M::INFO.log_categories, true);
        let _ = catch_unwind(AssertUnwindSafe(|| {
            logger.log(Status::Fatal, "logStatusFatal", &format!("fmi2Instantiate: internal error ({report})"))
        }));
        std::ptr::null_mut()
    })
}

/// # Safety
/// `c` is null or from `fmi2Instantiate`; it is not used afterwards.
pub unsafe fn free_instance<M: CoSimModel>(c: fmi2Component) {
    let f = Function::FreeInstance;
    let Some(shell) = (unsafe { shell::<M>(c, f) }) else { return };
    if !shell.claim(f) {
        // Freeing an instance whose call is running would pull it from under that call.
        return;
    }
    shell.tag.store(0, Ordering::Release);
    let _inside = InsideCall::enter();
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // The states the master did not free go with their instance (FMI 2.0:
        // fmi2FreeInstance releases all memory of the instance).
        let owned = crate::ffi::forget_states_of(c as usize);
        for state in owned {
            // SAFETY: registered by this instance, hence a live Snapshot<M> made by Box.
            drop(unsafe { Box::from_raw(state as *mut Snapshot<M>) });
        }
        // SAFETY: created by Box::into_raw in instantiate; the tag is cleared, so that a
        // later call with this pointer is refused while the memory is not reused.
        drop(unsafe { Box::from_raw(c as *mut Shell<M>) });
    }));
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
pub unsafe fn get_real<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    unsafe { get_values::<M, f64>(c, Function::GetReal, vr, nvr, value) }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn get_integer<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    unsafe { get_values::<M, i32>(c, Function::GetInteger, vr, nvr, value) }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn get_boolean<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    // Fmi2Bool is a transparent wrapper of fmi2Boolean.
    unsafe { get_values::<M, Fmi2Bool>(c, Function::GetBoolean, vr, nvr, value as *mut Fmi2Bool) }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn get_string<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    let f = Function::GetString;
    unsafe {
        with_instance::<M>(c, f, |inst| {
            inst.enter(f)?;
            let (Some(vrs), Some(_)) = (slice(vr, nvr), slice_mut(value, nvr)) else {
                return Err(inst.fail(f, "vr or value is NULL with nvr > 0"));
            };
            match vrs.first() {
                None => Ok(Status::Ok),
                Some(&vr) => {
                    Err(inst
                        .fail(f, format_args!("value reference {vr} is not a String variable (this model has none)")))
                }
            }
        })
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn set_real<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    unsafe { set_values::<M, f64>(c, Function::SetReal, vr, nvr, value) }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn set_integer<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    unsafe { set_values::<M, i32>(c, Function::SetInteger, vr, nvr, value) }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn set_boolean<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    unsafe { set_values::<M, Fmi2Bool>(c, Function::SetBoolean, vr, nvr, value as *const Fmi2Bool) }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn set_string<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    let f = Function::SetString;
    unsafe {
        with_instance::<M>(c, f, |inst| {
            inst.enter(f)?;
            let (Some(vrs), Some(_)) = (slice(vr, nvr), slice(value, nvr)) else {
                return Err(inst.fail(f, "vr or value is NULL with nvr > 0"));
            };
            match vrs.first() {
                None => Ok(Status::Ok),
                Some(&vr) => {
                    Err(inst
                        .fail(f, format_args!("value reference {vr} is not a String variable (this model has none)")))
                }
            }
        })
    }
}
