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

pub use super::state::*;
pub use super::values::*;

pub(crate) use super::call::{enter3, fail3, with_instance3};
use super::call::{shell3, RUNNING_BASE};
use super::machine::{Fn3, Interface};
use super::types::*;
use crate::ffi::{install_panic_hook, panic_report, slice, string, InsideCall, Shell};
use crate::instance::{Continuous, Instance, Snapshot};
use crate::log::Logger;
use crate::machine::Function;
use crate::model::CoSimModel;
use crate::types::Status;

pub fn get_version() -> *const std::os::raw::c_char {
    c"3.0".as_ptr()
}

/// Checks the instantiation arguments every interface has, and makes the instance.
///
/// # Safety
/// `instance_name` and `token` are null or NUL-terminated strings.
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe fn instantiate3<M: CoSimModel>(
    interface: Interface,
    instance_name: fmi3String,
    token: fmi3String,
    logging_on: fmi3Boolean,
    environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
    continuous: Option<Continuous<M>>,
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
            Interface::ModelExchange => "fmi3InstantiateModelExchange",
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
        // The shared instance code runs the Model Exchange states for an FMI 2.0 Model
        // Exchange instance; the FMI 3.0 table decides which calls reach it.
        let shared = match interface {
            Interface::ModelExchange => crate::machine::Interface::ModelExchange,
            Interface::CoSimulation | Interface::ScheduledExecution => crate::machine::Interface::CoSimulation,
        };
        let mut instance = Instance::<M>::new(logger.clone(), shared, continuous);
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
        co_simulation_with::<M>(
            instance_name,
            token,
            logging_on,
            event_mode_used,
            n_required_intermediate,
            environment,
            log_message,
            None,
        )
    }
}

/// A Co-Simulation instance; `continuous` for a model with a continuous-time view, whose
/// state derivatives a Get then reads up to date (as in FMI 2.0).
///
/// # Safety
/// As for [`instantiate3`].
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe fn co_simulation_with<M: CoSimModel>(
    instance_name: fmi3String,
    token: fmi3String,
    logging_on: fmi3Boolean,
    event_mode_used: fmi3Boolean,
    n_required_intermediate: usize,
    environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
    continuous: Option<Continuous<M>>,
) -> fmi3Instance {
    unsafe {
        instantiate3::<M>(
            Interface::CoSimulation,
            instance_name,
            token,
            logging_on,
            environment,
            log_message,
            continuous,
            || {
                if event_mode_used != fmi3False {
                    return Err("eventModeUsed is true, but hasEventMode is false: this FMU has no events".into());
                }
                if n_required_intermediate != 0 {
                    return Err(format!(
                        "{n_required_intermediate} required intermediate variables asked for, but \
                         providesIntermediateUpdate is false"
                    ));
                }
                Ok(())
            },
        )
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
        let owned = crate::ffi::forget_states_of(c as usize);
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

/// A function that no state of this FMU allows: `fmi3Error`, with the reason.
///
/// # Safety
/// `c` as for every function.
pub unsafe fn unsupported<M: CoSimModel>(c: fmi3Instance, f: Fn3) -> fmi3Status {
    unsafe { with_instance3::<M>(c, f, |inst| enter3(inst, f).map(|_| Status::Ok)) }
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
