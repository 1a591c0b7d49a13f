//! The `unsafe` boundary of FMI 2.0: the bodies of the exported `fmi2*` functions, generic
//! over the model, by concern: [`common`] (instantiation, setup, values), [`state`] (FMU
//! states), [`co_simulation`] and [`model_exchange`]. Every pointer is checked, every call
//! runs inside `catch_unwind`, and a panic turns the instance fatal instead of unwinding
//! into the host. This file holds what they share: the component shell and its guard, the
//! registry of FMU states and the pointer helpers.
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

use crate::instance::{Instance, Outcome, Snapshot};
use crate::log::Logger;
use crate::machine::{Function, MachineState};
use crate::model::CoSimModel;
use crate::types::*;

pub mod co_simulation;
pub mod common;
pub mod model_exchange;
pub mod state;

pub use co_simulation::*;
pub use common::*;
pub use model_exchange::*;
pub use state::*;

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

/// Takes the states out of the registry. An emptied map is replaced by a new one, which
/// holds no allocation: a host that frees every state and then unloads the library
/// (`dlclose`) loses nothing (a `BTreeMap` keeps its root node when its last entry goes).
pub(crate) fn forget_states(states: &[usize]) {
    let mut live = live_states();
    for s in states {
        live.remove(s);
    }
    if live.is_empty() {
        *live = BTreeMap::new();
    }
}

/// Takes the states `owner` made out of the registry, and returns them.
pub(crate) fn forget_states_of(owner: usize) -> Vec<usize> {
    let owned: Vec<usize> = live_states().iter().filter(|&(_, &o)| o == owner).map(|(&s, _)| s).collect();
    forget_states(&owned);
    owned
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
