//! The Model Exchange functions (FMI 2.0, chapter 3), for a model with a continuous-time
//! view ([`ContinuousModel`]). Each checks its pointers (a vector of length 0 needs none)
//! and leaves the rest to the instance.

use super::{slice, slice_mut, with_instance};
use crate::machine::Function;
use crate::model::ContinuousModel;
use crate::types::*;

/// `fmi2Instantiate` of a model that offers Model Exchange beside Co-Simulation.
///
/// # Safety
/// FMI 2.0 `fmi2Instantiate` contract.
pub unsafe fn instantiate_model_exchange<M: ContinuousModel>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    fmu_guid: fmi2String,
    resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    unsafe {
        super::common::instantiate_with::<M>(
            instance_name,
            fmu_type,
            fmu_guid,
            resource_location,
            functions,
            visible,
            logging_on,
            Some(crate::exchange::continuous::<M>()),
        )
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn set_time<M: ContinuousModel>(c: fmi2Component, time: fmi2Real) -> fmi2Status {
    unsafe { with_instance::<M>(c, Function::SetTime, |inst| inst.set_time(time)) }
}

/// # Safety
/// `x` points to `nx` values.
pub unsafe fn set_continuous_states<M: ContinuousModel>(c: fmi2Component, x: *const fmi2Real, nx: usize) -> fmi2Status {
    let f = Function::SetContinuousStates;
    unsafe {
        with_instance::<M>(c, f, |inst| {
            let Some(x) = slice(x, nx) else {
                inst.enter(f)?;
                return Err(inst.fail(f, "x is NULL with nx > 0"));
            };
            inst.set_continuous_states(x)
        })
    }
}

/// The functions that fill a vector of the model's: derivatives, event indicators, states,
/// nominals.
macro_rules! getter {
    ($(#[$doc:meta])* $name:ident, $f:ident, $method:ident, $what:literal, $n:literal) => {
        $(#[$doc])*
        /// # Safety
        /// The vector points to as many writable values as its length says.
        pub unsafe fn $name<M: ContinuousModel>(c: fmi2Component, out: *mut fmi2Real, n: usize) -> fmi2Status {
            let f = Function::$f;
            unsafe {
                with_instance::<M>(c, f, |inst| {
                    let Some(out) = slice_mut(out, n) else {
                        inst.enter(f)?;
                        return Err(inst.fail(f, concat!($what, " is NULL with ", $n, " > 0")));
                    };
                    inst.$method(out)
                })
            }
        }
    };
}

getter!(get_derivatives, GetDerivatives, get_derivatives, "derivatives", "nx");
getter!(get_event_indicators, GetEventIndicators, get_event_indicators, "eventIndicators", "ni");
getter!(get_continuous_states, GetContinuousStates, get_continuous_states, "x", "nx");
getter!(get_nominals_of_continuous_states, GetNominalsOfContinuousStates, get_nominals, "x_nominal", "nx");

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn enter_event_mode<M: ContinuousModel>(c: fmi2Component) -> fmi2Status {
    unsafe { with_instance::<M>(c, Function::EnterEventMode, |inst| inst.enter_event_mode()) }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn enter_continuous_time_mode<M: ContinuousModel>(c: fmi2Component) -> fmi2Status {
    unsafe { with_instance::<M>(c, Function::EnterContinuousTimeMode, |inst| inst.enter_continuous_time_mode()) }
}

/// # Safety
/// `info` points to an `fmi2EventInfo`.
pub unsafe fn new_discrete_states<M: ContinuousModel>(c: fmi2Component, info: *mut fmi2EventInfo) -> fmi2Status {
    let f = Function::NewDiscreteStates;
    unsafe {
        with_instance::<M>(c, f, |inst| {
            if info.is_null() || !info.is_aligned() {
                inst.enter(f)?;
                return Err(inst.fail(f, "fmi2eventInfo is NULL"));
            }
            let mut out = fmi2EventInfo::default();
            let status = inst.new_discrete_states(&mut out)?;
            *info = out;
            Ok(status)
        })
    }
}

/// # Safety
/// `enter_event_mode` and `terminate_simulation` point to an `fmi2Boolean` each.
pub unsafe fn completed_integrator_step<M: ContinuousModel>(
    c: fmi2Component,
    _no_set_fmu_state_prior: fmi2Boolean,
    enter_event_mode: *mut fmi2Boolean,
    terminate_simulation: *mut fmi2Boolean,
) -> fmi2Status {
    let f = Function::CompletedIntegratorStep;
    unsafe {
        with_instance::<M>(c, f, |inst| {
            let valid = |p: *mut fmi2Boolean| !p.is_null() && p.is_aligned();
            if !valid(enter_event_mode) || !valid(terminate_simulation) {
                inst.enter(f)?;
                return Err(inst.fail(f, "enterEventMode or terminateSimulation is NULL"));
            }
            let (event, terminate) = inst.completed_integrator_step()?;
            *enter_event_mode = if event { fmi2True } else { fmi2False };
            *terminate_simulation = if terminate { fmi2True } else { fmi2False };
            Ok(Status::Ok)
        })
    }
}

/// `fmi2GetDirectionalDerivative` of a model with Model Exchange: for a Model Exchange
/// instance the partial derivatives of the state derivatives by the states and inputs
/// ([`ContinuousModel::directional_derivative`]); a Co-Simulation instance refuses.
///
/// # Safety
/// `unknown` and `dv_unknown` point to `n_unknown` values, `known` and `dv_known` to `n_known`.
pub unsafe fn get_directional_derivative<M: ContinuousModel>(
    c: fmi2Component,
    unknown: *const fmi2ValueReference,
    n_unknown: usize,
    known: *const fmi2ValueReference,
    n_known: usize,
    dv_known: *const fmi2Real,
    dv_unknown: *mut fmi2Real,
) -> fmi2Status {
    let f = Function::GetDirectionalDerivative;
    unsafe {
        with_instance::<M>(c, f, |inst| {
            let (Some(unknowns), Some(knowns), Some(seed), Some(out)) = (
                slice(unknown, n_unknown),
                slice(known, n_known),
                slice(dv_known, n_known),
                slice_mut(dv_unknown, n_unknown),
            ) else {
                inst.enter(f)?;
                return Err(inst.fail(f, "vUnknown_ref, vKnown_ref, dvKnown or dvUnknown is NULL with its length > 0"));
            };
            inst.get_directional_derivative(unknowns, knowns, seed, out)
        })
    }
}
