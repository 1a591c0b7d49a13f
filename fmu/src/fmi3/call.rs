//! One FMI 3.0 call into an instance: the instance pointer resolved and checked, the call
//! guard taken, the state machine consulted, panics contained. The layer below the FMI 3.0
//! bodies (`ffi`, `values`, `state`).

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicU64, Ordering};

use super::machine::{Fn3, Interface};
use super::types::*;
use crate::ffi::{panic_report, InsideCall, Shell};
use crate::instance::{Instance, Outcome};
use crate::machine::MachineState;
use crate::model::CoSimModel;
use crate::types::Status;

/// What [`Shell::running`] holds for a running FMI 3.0 call: offset from the FMI 2.0 codes.
pub(crate) const RUNNING_BASE: usize = 1 << 16;

fn running_name(running: usize) -> &'static str {
    Fn3::ALL.iter().find(|&&g| g as usize + RUNNING_BASE == running).map_or("another function", |g| g.name())
}

/// Resolves an instance pointer to a live FMI 3.0 instance shell of this model, or says why
/// not on stderr: without an instance there is no logger to say it through.
///
/// # Safety
/// `c` is null or a pointer an FMU built with this layer returned from an instantiation.
pub(crate) unsafe fn shell3<'a, M: CoSimModel>(c: fmi3Instance, f: Fn3) -> Option<&'a Shell<M>> {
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
