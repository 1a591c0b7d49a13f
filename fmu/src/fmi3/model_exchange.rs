//! FMI 3.0 Model Exchange for a model with a continuous-time view ([`ContinuousModel`]): the
//! same instance, states, derivatives, event indicators and event iteration as the FMI 2.0
//! Model Exchange functions, behind the `fmi3*` signatures and the FMI 3.0 state table
//! ([`super::machine`]). Each checks its pointers (a vector of length 0 needs none).

use super::call::{enter3, fail3, with_instance3};
use super::ffi::{co_simulation_with, instantiate3};
use super::machine::{Fn3, Interface};
use super::types::*;
use crate::exchange::{continuous, number_of_event_indicators, number_of_states};
use crate::ffi::{slice, slice_mut};
use crate::machine::Function;
use crate::model::ContinuousModel;
use crate::types::{fmi2EventInfo, Status};
use model_description::Fmi3Interfaces;

/// The interfaces of the FMI 3.0 archive of a model with Model Exchange.
pub fn interfaces<M: ContinuousModel>() -> Fmi3Interfaces {
    Fmi3Interfaces { model_exchange: M::MODEL_EXCHANGE, ..Fmi3Interfaces::default() }
}

/// # Safety
/// FMI 3.0 `fmi3InstantiateModelExchange` contract.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate<M: ContinuousModel>(
    instance_name: fmi3String,
    token: fmi3String,
    _resource_path: fmi3String,
    _visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
) -> fmi3Instance {
    unsafe {
        instantiate3::<M>(
            Interface::ModelExchange,
            instance_name,
            token,
            logging_on,
            environment,
            log_message,
            Some(continuous::<M>()),
            || Ok(()),
        )
    }
}

/// `fmi3InstantiateCoSimulation` of a model with Model Exchange: the same Co-Simulation
/// instance, with its state derivatives readable as in FMI 2.0.
///
/// # Safety
/// FMI 3.0 `fmi3InstantiateCoSimulation` contract.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate_co_simulation<M: ContinuousModel>(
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
            Some(continuous::<M>()),
        )
    }
}

fn flag(b: bool) -> fmi3Boolean {
    if b {
        fmi3True
    } else {
        fmi3False
    }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn set_time<M: ContinuousModel>(c: fmi3Instance, time: fmi3Float64) -> fmi3Status {
    unsafe { with_instance3::<M>(c, Fn3::SetTime, |inst| inst.set_time(time)) }
}

/// # Safety
/// `x` points to `nx` values.
pub unsafe fn set_continuous_states<M: ContinuousModel>(
    c: fmi3Instance,
    x: *const fmi3Float64,
    nx: usize,
) -> fmi3Status {
    let f = Function::SetContinuousStates;
    unsafe {
        with_instance3::<M>(c, Fn3::SetContinuousStates, |inst| {
            let Some(x) = slice(x, nx) else {
                inst.enter(f)?;
                return Err(inst.fail(f, "continuousStates is NULL with nContinuousStates > 0"));
            };
            inst.set_continuous_states(x)
        })
    }
}

/// The functions that fill a vector of the model's: derivatives, event indicators, states,
/// nominals.
macro_rules! getter3 {
    ($name:ident, $g:ident, $f:ident, $method:ident, $what:literal, $n:literal) => {
        /// # Safety
        /// The vector points to as many writable values as its length says.
        pub unsafe fn $name<M: ContinuousModel>(c: fmi3Instance, out: *mut fmi3Float64, n: usize) -> fmi3Status {
            let f = Function::$f;
            unsafe {
                with_instance3::<M>(c, Fn3::$g, |inst| {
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

getter3!(
    get_continuous_state_derivatives,
    GetContinuousStateDerivatives,
    GetDerivatives,
    get_derivatives,
    "derivatives",
    "nContinuousStates"
);
getter3!(
    get_event_indicators,
    GetEventIndicators,
    GetEventIndicators,
    get_event_indicators,
    "eventIndicators",
    "nEventIndicators"
);
getter3!(
    get_continuous_states,
    GetContinuousStates,
    GetContinuousStates,
    get_continuous_states,
    "continuousStates",
    "nContinuousStates"
);
getter3!(
    get_nominals_of_continuous_states,
    GetNominalsOfContinuousStates,
    GetNominalsOfContinuousStates,
    get_nominals,
    "nominals",
    "nContinuousStates"
);

/// `fmi3GetNumberOfContinuousStates` and `fmi3GetNumberOfEventIndicators`: the declaration's.
///
/// # Safety
/// `n` is NULL or points to a writable `size_t`.
unsafe fn number_of<M: ContinuousModel>(c: fmi3Instance, f: Fn3, n: *mut usize, count: usize) -> fmi3Status {
    unsafe {
        with_instance3::<M>(c, f, |inst| {
            enter3(inst, f)?;
            if n.is_null() || !n.is_aligned() {
                return Err(fail3(inst, f, "the pointer for the number is NULL"));
            }
            *n = count;
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// As for [`number_of`].
pub unsafe fn get_number_of_continuous_states<M: ContinuousModel>(c: fmi3Instance, n: *mut usize) -> fmi3Status {
    unsafe { number_of::<M>(c, Fn3::GetNumberOfContinuousStates, n, number_of_states::<M>()) }
}

/// # Safety
/// As for [`number_of`].
pub unsafe fn get_number_of_event_indicators<M: ContinuousModel>(c: fmi3Instance, n: *mut usize) -> fmi3Status {
    unsafe { number_of::<M>(c, Fn3::GetNumberOfEventIndicators, n, number_of_event_indicators::<M>()) }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn enter_event_mode<M: ContinuousModel>(c: fmi3Instance) -> fmi3Status {
    unsafe { with_instance3::<M>(c, Fn3::EnterEventMode, |inst| inst.enter_event_mode()) }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn enter_continuous_time_mode<M: ContinuousModel>(c: fmi3Instance) -> fmi3Status {
    unsafe { with_instance3::<M>(c, Fn3::EnterContinuousTimeMode, |inst| inst.enter_continuous_time_mode()) }
}

/// One pass of the event iteration; it settles in one (`discreteStatesNeedUpdate` false)
/// and defines no time event.
///
/// # Safety
/// The six out-arguments point to writable values.
#[allow(clippy::too_many_arguments)]
pub unsafe fn update_discrete_states<M: ContinuousModel>(
    c: fmi3Instance,
    discrete_states_need_update: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    nominals_changed: *mut fmi3Boolean,
    values_changed: *mut fmi3Boolean,
    next_event_time_defined: *mut fmi3Boolean,
    next_event_time: *mut fmi3Float64,
) -> fmi3Status {
    let f = Function::NewDiscreteStates;
    unsafe {
        with_instance3::<M>(c, Fn3::UpdateDiscreteStates, |inst| {
            let flags = [discrete_states_need_update, terminate_simulation, nominals_changed, values_changed];
            if flags.iter().any(|p| p.is_null())
                || next_event_time_defined.is_null()
                || next_event_time.is_null()
                || !next_event_time.is_aligned()
            {
                inst.enter(f)?;
                return Err(inst.fail(
                    f,
                    "discreteStatesNeedUpdate, terminateSimulation, nominalsOfContinuousStatesChanged, \
                     valuesOfContinuousStatesChanged, nextEventTimeDefined or nextEventTime is NULL",
                ));
            }
            let mut info = fmi2EventInfo::default();
            let status = inst.new_discrete_states(&mut info)?;
            *discrete_states_need_update = flag(info.newDiscreteStatesNeeded != 0);
            *terminate_simulation = flag(info.terminateSimulation != 0);
            *nominals_changed = flag(info.nominalsOfContinuousStatesChanged != 0);
            *values_changed = flag(info.valuesOfContinuousStatesChanged != 0);
            *next_event_time_defined = flag(info.nextEventTimeDefined != 0);
            *next_event_time = info.nextEventTime;
            Ok(status)
        })
    }
}

/// # Safety
/// `enter_event_mode` and `terminate_simulation` point to an `fmi3Boolean` each.
pub unsafe fn completed_integrator_step<M: ContinuousModel>(
    c: fmi3Instance,
    _no_set_fmu_state_prior: fmi3Boolean,
    enter_event_mode: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
) -> fmi3Status {
    let f = Function::CompletedIntegratorStep;
    unsafe {
        with_instance3::<M>(c, Fn3::CompletedIntegratorStep, |inst| {
            if enter_event_mode.is_null() || terminate_simulation.is_null() {
                inst.enter(f)?;
                return Err(inst.fail(f, "enterEventMode or terminateSimulation is NULL"));
            }
            let (event, terminate) = inst.completed_integrator_step()?;
            *enter_event_mode = flag(event);
            *terminate_simulation = flag(terminate);
            Ok(Status::Ok)
        })
    }
}

/// `fmi3GetDirectionalDerivative` of Model Exchange: the partial derivatives of the state
/// derivatives by the continuous states and the Float64 inputs, at the current state
/// (scalar variables: `nSeed` = `nKnowns`, `nSensitivity` = `nUnknowns`).
///
/// # Safety
/// Each vector points to as many values as its length says.
#[allow(clippy::too_many_arguments)]
pub unsafe fn get_directional_derivative<M: ContinuousModel>(
    c: fmi3Instance,
    unknowns: *const fmi3ValueReference,
    n_unknowns: usize,
    knowns: *const fmi3ValueReference,
    n_knowns: usize,
    seed: *const fmi3Float64,
    n_seed: usize,
    sensitivity: *mut fmi3Float64,
    n_sensitivity: usize,
) -> fmi3Status {
    let f = Function::GetDirectionalDerivative;
    unsafe {
        with_instance3::<M>(c, Fn3::GetDirectionalDerivative, |inst| {
            if n_seed != n_knowns || n_sensitivity != n_unknowns {
                inst.enter(f)?;
                return Err(inst.fail(
                    f,
                    format_args!(
                        "nSeed = {n_seed} with nKnowns = {n_knowns}, nSensitivity = {n_sensitivity} with nUnknowns = \
                         {n_unknowns}: every variable is a scalar, so each pair must agree"
                    ),
                ));
            }
            let (Some(unknowns), Some(knowns), Some(seed), Some(out)) = (
                slice(unknowns, n_unknowns),
                slice(knowns, n_knowns),
                slice(seed, n_seed),
                slice_mut(sensitivity, n_sensitivity),
            ) else {
                inst.enter(f)?;
                return Err(inst.fail(f, "unknowns, knowns, seed or sensitivity is NULL with its length > 0"));
            };
            inst.get_directional_derivative(unknowns, knowns, seed, out)
        })
    }
}
