//! FMI 3.0 Scheduled Execution: a model with one periodic input clock whose every tick the
//! importer (the scheduler) activates, one model partition per tick. The partition is the
//! Co-Simulation step of one period from the tick: the same model, the same arithmetic.

use super::call::{enter3, fail3, with_instance3};
use super::ffi::instantiate3;
use super::machine::{Fn3, Interface};
use super::types::*;
use crate::model::CoSimModel;
use crate::values::Values;
use model_description::{Fmi3Interfaces, PeriodicClock};

/// A model that FMI 3.0 Scheduled Execution can run.
pub trait ScheduledModel: CoSimModel {
    /// The clock; its value reference is `model_description::FMI3_CLOCK_VALUE_REFERENCE`.
    const CLOCK: PeriodicClock;

    /// The period the model runs at with these values: it must be the clock's interval,
    /// which the modelDescription fixes.
    fn period(values: &Values) -> f64;
}

/// The interfaces of the FMI 3.0 archive of a scheduled model.
pub fn interfaces<M: ScheduledModel>() -> Fmi3Interfaces {
    Fmi3Interfaces { scheduled_execution: Some(M::CLOCK), ..Fmi3Interfaces::default() }
}

/// # Safety
/// FMI 3.0 `fmi3InstantiateScheduledExecution` contract.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate<M: ScheduledModel>(
    instance_name: fmi3String,
    token: fmi3String,
    _resource_path: fmi3String,
    _visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
    _clock_update: fmi3ClockUpdateCallback,
    _lock: fmi3LockPreemptionCallback,
    _unlock: fmi3UnlockPreemptionCallback,
) -> fmi3Instance {
    // No output clock and no preemption inside the one partition: the callbacks are not used.
    unsafe {
        instantiate3::<M>(
            Interface::ScheduledExecution,
            instance_name,
            token,
            logging_on,
            environment,
            log_message,
            None,
            || Ok(()),
        )
    }
}

/// `fmi3ActivateModelPartition`: the tick at `activation_time`, which must be the next one
/// (the instance's time: the start time, then each activation plus the interval).
///
/// # Safety
/// FMI 3.0 contract.
pub unsafe fn activate_model_partition<M: ScheduledModel>(
    c: fmi3Instance,
    clock: fmi3ValueReference,
    activation_time: fmi3Float64,
) -> fmi3Status {
    let f = Fn3::ActivateModelPartition;
    unsafe {
        with_instance3::<M>(c, f, |inst| {
            enter3(inst, f)?;
            if clock != M::CLOCK.value_reference {
                return Err(fail3(
                    inst,
                    f,
                    format_args!(
                        "clockReference {clock} is not the clock {} ({})",
                        M::CLOCK.name,
                        M::CLOCK.value_reference
                    ),
                ));
            }
            let period = M::period(&inst.core.values);
            if period.to_bits() != M::CLOCK.interval.to_bits() {
                return Err(fail3(
                    inst,
                    f,
                    format_args!(
                        "the sampling period {period} s differs from the clock {}'s interval {} s (fixed by the \
                         modelDescription): Scheduled Execution runs at the interval",
                        M::CLOCK.name,
                        M::CLOCK.interval
                    ),
                ));
            }
            let now = inst.time();
            if !activation_time.is_finite() || (activation_time - now).abs() > 1e-9 * (1.0 + now.abs()) {
                return Err(fail3(
                    inst,
                    f,
                    format_args!("activationTime {activation_time} is not the clock's next tick, {now}"),
                ));
            }
            inst.do_step(activation_time, period)
        })
    }
}
