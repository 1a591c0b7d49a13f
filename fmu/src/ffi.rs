//! The `unsafe` boundary: the bodies of the exported `fmi2*` functions, generic over the
//! model. Every pointer is checked here, every call runs inside `catch_unwind`, and a
//! panic turns the instance fatal instead of unwinding into the host.
//!
//! A component pointer points to a [`Shell`]: the model's type tag, a guard against nested
//! and concurrent calls, and the instance proper in an `UnsafeCell`. The guard lives
//! outside the instance so that a call made from inside one of the instance's own callbacks
//! (its logger) is refused before anything the running call holds is touched.
//!
//! FMU states are owned by the instance that made them: a process-wide registry of the
//! live ones, so that a pointer is looked up before it is read, and `fmi2FreeInstance`
//! frees the states the master did not.

use std::cell::{Cell, RefCell, UnsafeCell};
use std::collections::BTreeMap;
use std::ffi::CStr;
use std::os::raw::c_char;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Mutex, Once, OnceLock};

use crate::instance::{Fmi2Bool, Instance, Outcome, SetValue, Snapshot};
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

thread_local! {
    /// How many FMI calls of this library are running on this thread.
    static CALL_DEPTH: Cell<u32> = const { Cell::new(0) };
    /// What the panic hook saw of the last panic inside an FMI call (message and place).
    static LAST_PANIC: RefCell<Option<String>> = const { RefCell::new(None) };
}

/// Marks the thread as inside an FMI call for as long as it lives.
pub(crate) struct InsideCall;

impl InsideCall {
    #[inline]
    pub(crate) fn enter() -> Self {
        CALL_DEPTH.with(|d| d.set(d.get() + 1));
        InsideCall
    }
}

impl Drop for InsideCall {
    #[inline]
    fn drop(&mut self) {
        CALL_DEPTH.with(|d| d.set(d.get().saturating_sub(1)));
    }
}

/// A panic inside an FMI call is the FMU's to report, through the FMI logger: the hook
/// keeps its message and place for that report and prints nothing on the host's stderr.
/// Panics elsewhere in the process (a Rust host's own) go to the hook that was there before.
///
/// The previous hook is kept in a static and the new one captures nothing, so that the
/// hook costs no heap memory: a host that unloads the library (`dlclose`) loses nothing.
pub(crate) fn install_panic_hook() {
    type Hook = Box<dyn Fn(&std::panic::PanicHookInfo<'_>) + Sync + Send + 'static>;
    static PREVIOUS: OnceLock<Hook> = OnceLock::new();
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let _ = PREVIOUS.set(std::panic::take_hook());
        std::panic::set_hook(Box::new(|info| {
            if CALL_DEPTH.with(Cell::get) > 0 {
                let text = info.to_string().replace('\n', " ");
                LAST_PANIC.with(|p| *p.borrow_mut() = Some(text));
            } else if let Some(previous) = PREVIOUS.get() {
                previous(info)
            }
        }));
    });
}

/// The report of a caught panic: the hook's text (with the place) if it saw it.
pub(crate) fn panic_report(payload: &(dyn std::any::Any + Send)) -> String {
    LAST_PANIC.with(|p| p.borrow_mut().take()).unwrap_or_else(|| format!("panicked: {}", panic_message(payload)))
}

/// What a component pointer points to.
#[repr(C)]
pub(crate) struct Shell<M> {
    /// First field, [`Shell::TAG`] while the instance lives and 0 once it is freed: read as a
    /// plain `u64` before anything else, so that a component of another model is refused.
    pub(crate) tag: AtomicU64,
    /// 0 while no call into this instance runs, else the running call's function
    /// (`Function as usize + 1`, for the refusal message): one compare-and-swap per call.
    pub(crate) running: AtomicUsize,
    /// A copy of the instance's logger, for messages while the instance itself is in use.
    pub(crate) reporter: Logger,
    pub(crate) instance: UnsafeCell<Instance<M>>,
}

impl<M: CoSimModel> Shell<M> {
    pub(crate) const TAG: u64 = crate::tag::model_tag(&M::INFO, M::VARIABLES, "instance");

    /// Takes the instance for one call, or refuses (and says why) when a call is running.
    #[inline]
    fn claim(&self, f: Function) -> bool {
        match self.running.compare_exchange(0, f as usize + 1, Ordering::Acquire, Ordering::Relaxed) {
            Ok(_) => true,
            Err(running) => {
                self.refuse(f, running);
                false
            }
        }
    }

    /// Says why a call is refused while `running` (see [`Shell::running`]) runs.
    #[cold]
    fn refuse(&self, f: Function, running: usize) {
        let running =
            Function::ALL.iter().find(|&&g| g as usize + 1 == running).map_or("another function", |g| g.name());
        self.reporter.log(
            Status::Error,
            "logStatusError",
            &format!(
                "{}: refused: {running} of this instance is still running (a call from inside one of its callbacks, or \
                 from another thread); {running} completes as if this call had not been made",
                f.name()
            ),
        );
    }

    /// Ends the call `claim` began. A call refused while it ran got its own fmi2Error and
    /// left the instance untouched, so the running call's status stands: a logger that
    /// reads a value does not end the simulation.
    #[inline]
    fn release(&self, status: fmi2Status) -> fmi2Status {
        self.running.store(0, Ordering::Release);
        status
    }
}

/// Resolves a component pointer to a live instance of this model, or says why not on
/// stderr: without an instance there is no logger to say it through.
///
/// # Safety
/// `c` is null or a pointer some FMU returned from `fmi2Instantiate` (this one's or
/// another model's built with this layer, whose first field is also its tag).
unsafe fn shell<'a, M: CoSimModel>(c: fmi2Component, f: Function) -> Option<&'a Shell<M>> {
    if c.is_null() {
        eprintln!("{}: the component (instance pointer) is NULL", f.name());
        return None;
    }
    if !(c as *const Shell<M>).is_aligned() {
        eprintln!("{}: the component is not an instance pointer (misaligned)", f.name());
        return None;
    }
    // SAFETY: per the FMI contract `c` came from an fmi2Instantiate; every instance made
    // with this layer starts with its tag, so reading one u64 is valid for all of them.
    let tag = unsafe { &*(c as *const AtomicU64) }.load(Ordering::Acquire);
    if tag != Shell::<M>::TAG {
        eprintln!(
            "{}: the component is not a live {} instance (freed, or an instance of another FMU)",
            f.name(),
            M::INFO.model_identifier
        );
        return None;
    }
    // SAFETY: the tag says it is a live Shell<M>; only shared references to it are made.
    Some(unsafe { &*(c as *const Shell<M>) })
}

/// Runs `body` on the instance behind `c`, converting the outcome and any panic.
///
/// # Safety
/// As for [`shell`].
unsafe fn with_instance<M: CoSimModel>(
    c: fmi2Component,
    f: Function,
    body: impl FnOnce(&mut Instance<M>) -> Outcome,
) -> fmi2Status {
    let Some(shell) = (unsafe { shell::<M>(c, f) }) else { return fmi2Error };
    if !shell.claim(f) {
        return fmi2Error;
    }
    let _inside = InsideCall::enter();
    // SAFETY: `claim` made this the only call using the instance until `release`.
    let inst = unsafe { &mut *shell.instance.get() };
    let status = match catch_unwind(AssertUnwindSafe(|| body(&mut *inst))) {
        Ok(Ok(s)) | Ok(Err(s)) => s.raw(),
        Err(payload) => {
            inst.core.state = MachineState::Fatal;
            let msg = format!("{}: internal error ({}); the instance is unusable", f.name(), panic_report(&*payload));
            let _ = catch_unwind(AssertUnwindSafe(|| inst.logger.log(Status::Fatal, "logStatusFatal", &msg)));
            fmi2Fatal
        }
    };
    shell.release(status)
}

/// The process's live FMU states (address → the component that owns it), of every model
/// built into this library.
static LIVE_STATES: Mutex<BTreeMap<usize, usize>> = Mutex::new(BTreeMap::new());

pub(crate) fn live_states() -> std::sync::MutexGuard<'static, BTreeMap<usize, usize>> {
    // A panic while the lock was held cannot leave the map inconsistent (single inserts
    // and removes), so a poisoned lock is still usable.
    LIVE_STATES.lock().unwrap_or_else(|e| e.into_inner())
}

/// Hands out a new FMU state owned by component `owner`.
pub(crate) fn register_state<M: CoSimModel>(owner: fmi2Component, snapshot: Snapshot<M>) -> fmi2FMUstate {
    let state = Box::into_raw(Box::new(snapshot)) as fmi2FMUstate;
    live_states().insert(state as usize, owner as usize);
    state
}

/// Borrows `n` elements at `p`; `n == 0` needs no pointer.
///
/// # Safety
/// `p` is null or points to `n` readable elements.
pub(crate) unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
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
pub(crate) unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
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
pub(crate) unsafe fn string<'a>(s: *const c_char) -> Option<&'a str> {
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
        let shell = Shell {
            tag: AtomicU64::new(Shell::<M>::TAG),
            running: AtomicUsize::new(0),
            reporter: logger.clone(),
            instance: UnsafeCell::new(Instance::<M>::new(logger)),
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

/// The live FMU state of this model behind `s`, if it is one: looked up in the registry
/// before it is read, so that a freed state (also one freed with its instance) or a
/// pointer to anything else is refused without being dereferenced.
///
/// # Safety
/// No other call uses the state at the same time (FMI: states are used by one thread).
pub(crate) unsafe fn snapshot_ref<'a, M: CoSimModel>(s: fmi2FMUstate) -> Option<&'a mut Snapshot<M>> {
    if s.is_null() || !live_states().contains_key(&(s as usize)) {
        return None;
    }
    // SAFETY: a live state of this library; every state begins with its model's tag.
    let tag = unsafe { *(s as *const u64) };
    (tag == Snapshot::<M>::TAG).then(|| unsafe { &mut *(s as *mut Snapshot<M>) })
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
                None if (*state).is_null() => *state = register_state(c, inst.snapshot()),
                None => return Err(inst.fail(f, "*FMUstate is neither NULL nor a live state of this FMU")),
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
                None => Err(inst.fail(f, "FMUstate is NULL, freed, or not a state of this FMU")),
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
                    live_states().remove(&(*state as usize));
                    snap.tag = 0;
                    drop(Box::from_raw(snap as *mut Snapshot<M>));
                    *state = std::ptr::null_mut();
                    Ok(Status::Ok)
                }
                None => Err(inst.fail(f, "*FMUstate is freed or not a state of this FMU")),
            }
        })
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn serialized_fmu_state_size<M: CoSimModel>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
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
pub unsafe fn serialize_fmu_state<M: CoSimModel>(
    c: fmi2Component,
    state: fmi2FMUstate,
    out: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    let f = Function::SerializeFMUstate;
    unsafe {
        with_instance::<M>(c, f, |inst| {
            inst.enter(f)?;
            let Some(snap) = snapshot_ref::<M>(state) else {
                return Err(inst.fail(f, "FMUstate is NULL or not a state of this FMU"));
            };
            let bytes = inst.serialize(snap);
            if bytes.len() != size {
                return Err(
                    inst.fail(f, format_args!("size {size} differs from fmi2SerializedFMUstateSize's {}", bytes.len()))
                );
            }
            let Some(out) = slice_mut(out as *mut u8, size) else {
                return Err(inst.fail(f, "serializedState is NULL"));
            };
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
            let Some(bytes) = slice(bytes as *const u8, size) else {
                return Err(inst.fail(f, "serializedState is NULL"));
            };
            let snap = match inst.deserialize(bytes) {
                Ok(s) => s,
                Err(e) => return Err(inst.fail(f, e)),
            };
            match snapshot_ref::<M>(*state) {
                Some(existing) => *existing = snap,
                None if (*state).is_null() => *state = register_state(c, snap),
                None => return Err(inst.fail(f, "*FMUstate is neither NULL nor a live state of this FMU")),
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
pub unsafe fn do_step<M: CoSimModel>(
    c: fmi2Component,
    t: fmi2Real,
    h: fmi2Real,
    _no_prior_set_state: fmi2Boolean,
) -> fmi2Status {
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
