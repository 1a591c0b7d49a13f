//! `export_fmi3!(Model)` writes all 75 functions of the FMI 3.0 C API for one model type, in
//! a module `fmi3_exports`: the ones these FMUs implement forward to `fmi3::ffi` (and
//! `fmi3::scheduled`, `fmi3::model_exchange` for the models that have them), every
//! other one returns `fmi3Error` with the reason, so that an importer that resolves every
//! symbol of the standard's headers loads the library.

/// Exports the FMI 3.0 API (Co-Simulation) for `$model` under the standard `fmi3*` names.
/// A model crate uses it in a build of its own (the FMI 2.0 archive's library exports the
/// `fmi2*` names only).
#[macro_export]
macro_rules! export_fmi3 {
    ($model:ty) => {
        $crate::export_fmi3!($model, scheduled_execution = refuse_instantiation, model_exchange = refuse);
    };
    // `export_fmi3!(Model, scheduled)`: the model also runs under Scheduled Execution
    // (`fmu::fmi3::scheduled::ScheduledModel`).
    ($model:ty, scheduled) => {
        $crate::export_fmi3!($model, scheduled_execution = scheduled, model_exchange = refuse);
    };
    // `export_fmi3!(Model, model_exchange)`: the model also runs as Model Exchange
    // (`fmu::ContinuousModel`).
    ($model:ty, model_exchange) => {
        $crate::export_fmi3!($model, scheduled_execution = refuse_instantiation, model_exchange = model_exchange);
    };
    ($model:ty, scheduled_execution = $se:ident, model_exchange = $me:ident) => {
        /// The FMI 3.0 C API of this model.
        pub mod fmi3_exports {
            #[allow(unused_imports)]
            use super::*;
            use $crate::fmi3::ffi;
            use $crate::fmi3::machine::Fn3;
            use $crate::fmi3::types::*;

            $crate::__fmi2_forwarders! { [no_mangle]
                safe {
                    fmi3GetVersion() -> *const std::os::raw::c_char = ffi::get_version();
                }
                unsafe {
                    fmi3SetDebugLogging(c: fmi3Instance, on: fmi3Boolean, n: usize, cats: *const fmi3String)
                        -> fmi3Status = ffi::set_debug_logging::<$model>(c, on, n, cats);
                    fmi3InstantiateModelExchange(_name: fmi3String, _token: fmi3String, _res: fmi3String,
                        _visible: fmi3Boolean, _logging_on: fmi3Boolean, env: fmi3InstanceEnvironment,
                        log: fmi3LogMessageCallback) -> fmi3Instance
                        = $crate::__fmi3_model_exchange!($me, instantiate, InstantiateModelExchange, $model,
                            _name, _token, _res, _visible, _logging_on, env, log);
                    fmi3InstantiateCoSimulation(name: fmi3String, token: fmi3String, res: fmi3String,
                        visible: fmi3Boolean, logging_on: fmi3Boolean, event_mode_used: fmi3Boolean,
                        early_return_allowed: fmi3Boolean, required: *const fmi3ValueReference, n_required: usize,
                        env: fmi3InstanceEnvironment, log: fmi3LogMessageCallback,
                        update: fmi3IntermediateUpdateCallback) -> fmi3Instance
                        = $crate::__fmi3_model_exchange!($me, instantiate_co_simulation, InstantiateCoSimulation,
                            $model, name, token, res, visible, logging_on, event_mode_used, early_return_allowed,
                            required, n_required, env, log, update);
                    fmi3InstantiateScheduledExecution(name: fmi3String, token: fmi3String, res: fmi3String,
                        visible: fmi3Boolean, logging_on: fmi3Boolean, env: fmi3InstanceEnvironment,
                        log: fmi3LogMessageCallback, clock_update: fmi3ClockUpdateCallback,
                        lock: fmi3LockPreemptionCallback, unlock: fmi3UnlockPreemptionCallback) -> fmi3Instance
                        = $crate::__fmi3_scheduled!($se, instantiate, $model, name, token, res, visible, logging_on,
                            env, log, clock_update, lock, unlock);
                    fmi3FreeInstance(c: fmi3Instance) = ffi::free_instance::<$model>(c);
                    fmi3EnterInitializationMode(c: fmi3Instance, tol_defined: fmi3Boolean, tol: fmi3Float64,
                        start: fmi3Float64, stop_defined: fmi3Boolean, stop: fmi3Float64) -> fmi3Status
                        = ffi::enter_initialization_mode::<$model>(c, tol_defined, tol, start, stop_defined, stop);
                    fmi3ExitInitializationMode(c: fmi3Instance) -> fmi3Status
                        = ffi::exit_initialization_mode::<$model>(c);
                    fmi3EnterEventMode(c: fmi3Instance) -> fmi3Status
                        = $crate::__fmi3_model_exchange!($me, enter_event_mode, EnterEventMode, $model, c);
                    fmi3Terminate(c: fmi3Instance) -> fmi3Status = ffi::terminate::<$model>(c);
                    fmi3Reset(c: fmi3Instance) -> fmi3Status = ffi::reset::<$model>(c);
                    fmi3GetFloat64(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *mut fmi3Float64,
                        nv: usize) -> fmi3Status
                        = ffi::get_float64::<$model>(c, vr, nvr, v, nv);
                    fmi3GetInt32(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *mut fmi3Int32,
                        nv: usize) -> fmi3Status
                        = ffi::get_int32::<$model>(c, vr, nvr, v, nv);
                    fmi3GetBoolean(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *mut fmi3Boolean,
                        nv: usize) -> fmi3Status
                        = ffi::get_boolean::<$model>(c, vr, nvr, v, nv);
                    fmi3SetFloat64(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize,
                        v: *const fmi3Float64, nv: usize) -> fmi3Status
                        = ffi::set_float64::<$model>(c, vr, nvr, v, nv);
                    fmi3SetInt32(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *const fmi3Int32,
                        nv: usize) -> fmi3Status
                        = ffi::set_int32::<$model>(c, vr, nvr, v, nv);
                    fmi3SetBoolean(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize,
                        v: *const fmi3Boolean, nv: usize) -> fmi3Status
                        = ffi::set_boolean::<$model>(c, vr, nvr, v, nv);
                    fmi3GetFloat32(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *mut fmi3Float32,
                        _nv: usize) -> fmi3Status
                        = ffi::no_variables_of_type::<$model>(c, Fn3::GetFloat32, "Float32", vr, nvr, !v.is_null());
                    fmi3GetInt8(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *mut fmi3Int8,
                        _nv: usize) -> fmi3Status
                        = ffi::no_variables_of_type::<$model>(c, Fn3::GetInt8, "Int8", vr, nvr, !v.is_null());
                    fmi3GetUInt8(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *mut fmi3UInt8,
                        _nv: usize) -> fmi3Status
                        = ffi::no_variables_of_type::<$model>(c, Fn3::GetUInt8, "UInt8", vr, nvr, !v.is_null());
                    fmi3GetInt16(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *mut fmi3Int16,
                        _nv: usize) -> fmi3Status
                        = ffi::no_variables_of_type::<$model>(c, Fn3::GetInt16, "Int16", vr, nvr, !v.is_null());
                    fmi3GetUInt16(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *mut fmi3UInt16,
                        _nv: usize) -> fmi3Status
                        = ffi::no_variables_of_type::<$model>(c, Fn3::GetUInt16, "UInt16", vr, nvr, !v.is_null());
                    fmi3GetUInt32(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *mut fmi3UInt32,
                        _nv: usize) -> fmi3Status
                        = ffi::no_variables_of_type::<$model>(c, Fn3::GetUInt32, "UInt32", vr, nvr, !v.is_null());
                    fmi3GetInt64(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *mut fmi3Int64,
                        nv: usize) -> fmi3Status = ffi::get_int64::<$model>(c, vr, nvr, v, nv);
                    fmi3GetUInt64(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *mut fmi3UInt64,
                        _nv: usize) -> fmi3Status
                        = ffi::no_variables_of_type::<$model>(c, Fn3::GetUInt64, "UInt64", vr, nvr, !v.is_null());
                    fmi3GetString(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *mut fmi3String,
                        _nv: usize) -> fmi3Status
                        = ffi::no_variables_of_type::<$model>(c, Fn3::GetString, "String", vr, nvr, !v.is_null());
                    fmi3GetBinary(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, sizes: *mut usize,
                        v: *mut fmi3Binary, _nv: usize) -> fmi3Status
                        = ffi::no_variables_of_type::<$model>(c, Fn3::GetBinary, "Binary", vr, nvr,
                            !v.is_null() && !sizes.is_null());
                    fmi3GetClock(c: fmi3Instance, _vr: *const fmi3ValueReference, _nvr: usize, _v: *mut fmi3Clock)
                        -> fmi3Status = ffi::unsupported::<$model>(c, Fn3::GetClock);
                    fmi3SetFloat32(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize,
                        v: *const fmi3Float32, _nv: usize) -> fmi3Status
                        = ffi::no_variables_of_type::<$model>(c, Fn3::SetFloat32, "Float32", vr, nvr, !v.is_null());
                    fmi3SetInt8(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *const fmi3Int8,
                        _nv: usize) -> fmi3Status
                        = ffi::no_variables_of_type::<$model>(c, Fn3::SetInt8, "Int8", vr, nvr, !v.is_null());
                    fmi3SetUInt8(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *const fmi3UInt8,
                        _nv: usize) -> fmi3Status
                        = ffi::no_variables_of_type::<$model>(c, Fn3::SetUInt8, "UInt8", vr, nvr, !v.is_null());
                    fmi3SetInt16(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *const fmi3Int16,
                        _nv: usize) -> fmi3Status
                        = ffi::no_variables_of_type::<$model>(c, Fn3::SetInt16, "Int16", vr, nvr, !v.is_null());
                    fmi3SetUInt16(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize,
                        v: *const fmi3UInt16, _nv: usize) -> fmi3Status
                        = ffi::no_variables_of_type::<$model>(c, Fn3::SetUInt16, "UInt16", vr, nvr, !v.is_null());
                    fmi3SetUInt32(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize,
                        v: *const fmi3UInt32, _nv: usize) -> fmi3Status
                        = ffi::no_variables_of_type::<$model>(c, Fn3::SetUInt32, "UInt32", vr, nvr, !v.is_null());
                    fmi3SetInt64(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *const fmi3Int64,
                        nv: usize) -> fmi3Status = ffi::set_int64::<$model>(c, vr, nvr, v, nv);
                    fmi3SetUInt64(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize,
                        v: *const fmi3UInt64, _nv: usize) -> fmi3Status
                        = ffi::no_variables_of_type::<$model>(c, Fn3::SetUInt64, "UInt64", vr, nvr, !v.is_null());
                    fmi3SetString(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize,
                        v: *const fmi3String, _nv: usize) -> fmi3Status
                        = ffi::no_variables_of_type::<$model>(c, Fn3::SetString, "String", vr, nvr, !v.is_null());
                    fmi3SetBinary(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, sizes: *const usize,
                        v: *const fmi3Binary, _nv: usize) -> fmi3Status
                        = ffi::no_variables_of_type::<$model>(c, Fn3::SetBinary, "Binary", vr, nvr,
                            !v.is_null() && !sizes.is_null());
                    fmi3SetClock(c: fmi3Instance, _vr: *const fmi3ValueReference, _nvr: usize,
                        _v: *const fmi3Clock) -> fmi3Status = ffi::unsupported::<$model>(c, Fn3::SetClock);
                    fmi3GetNumberOfVariableDependencies(c: fmi3Instance, _vr: fmi3ValueReference, _n: *mut usize)
                        -> fmi3Status = ffi::unsupported::<$model>(c, Fn3::GetNumberOfVariableDependencies);
                    fmi3GetVariableDependencies(c: fmi3Instance, _dependent: fmi3ValueReference,
                        _element_of_dependent: *mut usize, _independents: *mut fmi3ValueReference,
                        _element_of_independents: *mut usize, _kinds: *mut fmi3DependencyKind, _n: usize)
                        -> fmi3Status = ffi::unsupported::<$model>(c, Fn3::GetVariableDependencies);
                    fmi3GetFMUState(c: fmi3Instance, s: *mut fmi3FMUState) -> fmi3Status
                        = ffi::get_fmu_state::<$model>(c, s);
                    fmi3SetFMUState(c: fmi3Instance, s: fmi3FMUState) -> fmi3Status
                        = ffi::set_fmu_state::<$model>(c, s);
                    fmi3FreeFMUState(c: fmi3Instance, s: *mut fmi3FMUState) -> fmi3Status
                        = ffi::free_fmu_state::<$model>(c, s);
                    fmi3SerializedFMUStateSize(c: fmi3Instance, s: fmi3FMUState, size: *mut usize) -> fmi3Status
                        = ffi::serialized_fmu_state_size::<$model>(c, s, size);
                    fmi3SerializeFMUState(c: fmi3Instance, s: fmi3FMUState, bytes: *mut fmi3Byte, size: usize)
                        -> fmi3Status = ffi::serialize_fmu_state::<$model>(c, s, bytes, size);
                    fmi3DeserializeFMUState(c: fmi3Instance, bytes: *const fmi3Byte, size: usize,
                        s: *mut fmi3FMUState) -> fmi3Status = ffi::deserialize_fmu_state::<$model>(c, bytes, size, s);
                    fmi3GetDirectionalDerivative(c: fmi3Instance, _unknowns: *const fmi3ValueReference,
                        _n_unknowns: usize, _knowns: *const fmi3ValueReference, _n_knowns: usize,
                        _seed: *const fmi3Float64, _n_seed: usize, _sensitivity: *mut fmi3Float64,
                        _n_sensitivity: usize) -> fmi3Status
                        = $crate::__fmi3_model_exchange!($me, get_directional_derivative, GetDirectionalDerivative,
                            $model, c, _unknowns, _n_unknowns, _knowns, _n_knowns, _seed, _n_seed, _sensitivity,
                            _n_sensitivity);
                    fmi3GetAdjointDerivative(c: fmi3Instance, _unknowns: *const fmi3ValueReference,
                        _n_unknowns: usize, _knowns: *const fmi3ValueReference, _n_knowns: usize,
                        _seed: *const fmi3Float64, _n_seed: usize, _sensitivity: *mut fmi3Float64,
                        _n_sensitivity: usize) -> fmi3Status
                        = ffi::unsupported::<$model>(c, Fn3::GetAdjointDerivative);
                    fmi3EnterConfigurationMode(c: fmi3Instance) -> fmi3Status
                        = ffi::unsupported::<$model>(c, Fn3::EnterConfigurationMode);
                    fmi3ExitConfigurationMode(c: fmi3Instance) -> fmi3Status
                        = ffi::unsupported::<$model>(c, Fn3::ExitConfigurationMode);
                    fmi3GetIntervalDecimal(c: fmi3Instance, _vr: *const fmi3ValueReference, _n: usize,
                        _intervals: *mut fmi3Float64, _qualifiers: *mut fmi3IntervalQualifier) -> fmi3Status
                        = ffi::unsupported::<$model>(c, Fn3::GetIntervalDecimal);
                    fmi3GetIntervalFraction(c: fmi3Instance, _vr: *const fmi3ValueReference, _n: usize,
                        _counters: *mut fmi3UInt64, _resolutions: *mut fmi3UInt64,
                        _qualifiers: *mut fmi3IntervalQualifier) -> fmi3Status
                        = ffi::unsupported::<$model>(c, Fn3::GetIntervalFraction);
                    fmi3GetShiftDecimal(c: fmi3Instance, _vr: *const fmi3ValueReference, _n: usize,
                        _shifts: *mut fmi3Float64) -> fmi3Status
                        = ffi::unsupported::<$model>(c, Fn3::GetShiftDecimal);
                    fmi3GetShiftFraction(c: fmi3Instance, _vr: *const fmi3ValueReference, _n: usize,
                        _counters: *mut fmi3UInt64, _resolutions: *mut fmi3UInt64) -> fmi3Status
                        = ffi::unsupported::<$model>(c, Fn3::GetShiftFraction);
                    fmi3SetIntervalDecimal(c: fmi3Instance, _vr: *const fmi3ValueReference, _n: usize,
                        _intervals: *const fmi3Float64) -> fmi3Status
                        = ffi::unsupported::<$model>(c, Fn3::SetIntervalDecimal);
                    fmi3SetIntervalFraction(c: fmi3Instance, _vr: *const fmi3ValueReference, _n: usize,
                        _counters: *const fmi3UInt64, _resolutions: *const fmi3UInt64) -> fmi3Status
                        = ffi::unsupported::<$model>(c, Fn3::SetIntervalFraction);
                    fmi3SetShiftDecimal(c: fmi3Instance, _vr: *const fmi3ValueReference, _n: usize,
                        _shifts: *const fmi3Float64) -> fmi3Status
                        = ffi::unsupported::<$model>(c, Fn3::SetShiftDecimal);
                    fmi3SetShiftFraction(c: fmi3Instance, _vr: *const fmi3ValueReference, _n: usize,
                        _counters: *const fmi3UInt64, _resolutions: *const fmi3UInt64) -> fmi3Status
                        = ffi::unsupported::<$model>(c, Fn3::SetShiftFraction);
                    fmi3EvaluateDiscreteStates(c: fmi3Instance) -> fmi3Status
                        = ffi::unsupported::<$model>(c, Fn3::EvaluateDiscreteStates);
                    fmi3UpdateDiscreteStates(c: fmi3Instance, _need_update: *mut fmi3Boolean,
                        _terminate: *mut fmi3Boolean, _nominals_changed: *mut fmi3Boolean,
                        _values_changed: *mut fmi3Boolean, _next_defined: *mut fmi3Boolean,
                        _next_time: *mut fmi3Float64) -> fmi3Status
                        = $crate::__fmi3_model_exchange!($me, update_discrete_states, UpdateDiscreteStates, $model, c, _need_update, _terminate, _nominals_changed, _values_changed, _next_defined, _next_time);
                    fmi3EnterContinuousTimeMode(c: fmi3Instance) -> fmi3Status
                        = $crate::__fmi3_model_exchange!($me, enter_continuous_time_mode, EnterContinuousTimeMode, $model, c);
                    fmi3CompletedIntegratorStep(c: fmi3Instance, _no_prior: fmi3Boolean,
                        _enter_event_mode: *mut fmi3Boolean, _terminate: *mut fmi3Boolean) -> fmi3Status
                        = $crate::__fmi3_model_exchange!($me, completed_integrator_step, CompletedIntegratorStep, $model, c, _no_prior, _enter_event_mode, _terminate);
                    fmi3SetTime(c: fmi3Instance, _time: fmi3Float64) -> fmi3Status
                        = $crate::__fmi3_model_exchange!($me, set_time, SetTime, $model, c, _time);
                    fmi3SetContinuousStates(c: fmi3Instance, _x: *const fmi3Float64, _n: usize) -> fmi3Status
                        = $crate::__fmi3_model_exchange!($me, set_continuous_states, SetContinuousStates, $model, c, _x, _n);
                    fmi3GetContinuousStateDerivatives(c: fmi3Instance, _dx: *mut fmi3Float64, _n: usize)
                        -> fmi3Status = $crate::__fmi3_model_exchange!($me, get_continuous_state_derivatives, GetContinuousStateDerivatives, $model, c, _dx, _n);
                    fmi3GetEventIndicators(c: fmi3Instance, _z: *mut fmi3Float64, _n: usize) -> fmi3Status
                        = $crate::__fmi3_model_exchange!($me, get_event_indicators, GetEventIndicators, $model, c, _z, _n);
                    fmi3GetContinuousStates(c: fmi3Instance, _x: *mut fmi3Float64, _n: usize) -> fmi3Status
                        = $crate::__fmi3_model_exchange!($me, get_continuous_states, GetContinuousStates, $model, c, _x, _n);
                    fmi3GetNominalsOfContinuousStates(c: fmi3Instance, _nominals: *mut fmi3Float64, _n: usize)
                        -> fmi3Status = $crate::__fmi3_model_exchange!($me, get_nominals_of_continuous_states, GetNominalsOfContinuousStates, $model, c, _nominals, _n);
                    fmi3GetNumberOfEventIndicators(c: fmi3Instance, _n: *mut usize) -> fmi3Status
                        = $crate::__fmi3_model_exchange!($me, get_number_of_event_indicators, GetNumberOfEventIndicators, $model, c, _n);
                    fmi3GetNumberOfContinuousStates(c: fmi3Instance, _n: *mut usize) -> fmi3Status
                        = $crate::__fmi3_model_exchange!($me, get_number_of_continuous_states, GetNumberOfContinuousStates, $model, c, _n);
                    fmi3EnterStepMode(c: fmi3Instance) -> fmi3Status
                        = ffi::unsupported::<$model>(c, Fn3::EnterStepMode);
                    fmi3GetOutputDerivatives(c: fmi3Instance, _vr: *const fmi3ValueReference, _nvr: usize,
                        _orders: *const fmi3Int32, _v: *mut fmi3Float64, _nv: usize) -> fmi3Status
                        = ffi::unsupported::<$model>(c, Fn3::GetOutputDerivatives);
                    fmi3DoStep(c: fmi3Instance, t: fmi3Float64, h: fmi3Float64, no_prior: fmi3Boolean,
                        event_handling_needed: *mut fmi3Boolean, terminate: *mut fmi3Boolean,
                        early_return: *mut fmi3Boolean, last_successful_time: *mut fmi3Float64) -> fmi3Status
                        = ffi::do_step::<$model>(c, t, h, no_prior, event_handling_needed, terminate, early_return,
                            last_successful_time);
                    fmi3ActivateModelPartition(c: fmi3Instance, clock: fmi3ValueReference, t: fmi3Float64)
                        -> fmi3Status = $crate::__fmi3_scheduled!($se, activate, $model, c, clock, t);
                }
            }
        }
    };
}

/// The Scheduled Execution entries of [`export_fmi3!`]: the model's, or refusals.
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi3_scheduled {
    (scheduled, instantiate, $model:ty, $($arg:expr),*) => {
        $crate::fmi3::scheduled::instantiate::<$model>($($arg),*)
    };
    (scheduled, activate, $model:ty, $($arg:expr),*) => {
        $crate::fmi3::scheduled::activate_model_partition::<$model>($($arg),*)
    };
    (refuse_instantiation, instantiate, $model:ty, $($arg:expr),*) => {
        $crate::fmi3::ffi::instantiate_scheduled_execution::<$model>($($arg),*)
    };
    (refuse_instantiation, activate, $model:ty, $($arg:expr),*) => {
        $crate::fmi3::ffi::activate_model_partition::<$model>($($arg),*)
    };
}

/// The Model Exchange entries of [`export_fmi3!`]: the model's, or refusals.
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi3_model_exchange {
    (model_exchange, $f:ident, $g:ident, $model:ty, $($arg:expr),*) => {
        $crate::fmi3::model_exchange::$f::<$model>($($arg),*)
    };
    // Co-Simulation without a continuous-time view.
    (refuse, instantiate_co_simulation, $g:ident, $model:ty, $($arg:expr),*) => {
        $crate::fmi3::ffi::instantiate_co_simulation::<$model>($($arg),*)
    };
    (refuse, instantiate, $g:ident, $model:ty, $name:expr, $token:expr, $res:expr, $visible:expr, $logging_on:expr,
        $env:expr, $log:expr) => {
        $crate::fmi3::ffi::refuse_instantiation::<$model>("fmi3InstantiateModelExchange", $env, $log,
            "this FMI 3.0 archive has no Model Exchange interface")
    };
    (refuse, $f:ident, $g:ident, $model:ty, $c:expr $(, $arg:expr)*) => {
        $crate::fmi3::ffi::unsupported::<$model>($c, $crate::fmi3::machine::Fn3::$g)
    };
}
