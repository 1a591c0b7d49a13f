//! The Co-Simulation functions (FMI 2.0, chapter 4).

use super::with_instance;
use crate::instance::Instance;
use crate::machine::Function;
use crate::model::CoSimModel;
use crate::types::*;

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
