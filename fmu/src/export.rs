//! `export_fmu!(Model)` writes the 34 `fmi2*` functions of FMI 2.0 Co-Simulation for one
//! model type, in a module `fmi2_exports`: each a one-line forwarder to the generic body
//! in `ffi`, written from one list (name, signature, body) by `__fmi2_forwarders!`.

/// Exports the FMI 2.0 Co-Simulation API for `$model` (a `CoSimModel`) from this crate.
/// Use it once, in the model's `cdylib` crate:
///
/// - `export_fmu!(Model)`: the standard names (`fmi2DoStep`, ...), for the packaged FMU;
/// - `export_fmu!(Model, prefix = "Model_")`: the names with a prefix (`Model_fmi2DoStep`,
///   FMI 2.0's `FMI2_FUNCTION_PREFIX`), so that several models link statically side by side.
///
/// The model crate chooses between the two itself (e.g. with a feature of its own and
/// `#[cfg]` on the two invocations).
///
/// `export_fmu!(Model, model_exchange)` (and `..., model_exchange, prefix = "Model_"`) also
/// exports the Model Exchange functions, for a `ContinuousModel` whose `MODEL_EXCHANGE` is
/// set; `fmi2Instantiate` then accepts both `fmuType`s.
#[macro_export]
macro_rules! export_fmu {
    ($model:ty) => {
        $crate::__fmi2_exports!($model, instantiate, no_mangle);
    };
    ($model:ty, prefix = $prefix:literal) => {
        $crate::__fmi2_exports!($model, instantiate, prefix = $prefix);
    };
    ($model:ty, model_exchange) => {
        $crate::__fmi2_exports!($model, instantiate_model_exchange, no_mangle);
        $crate::__fmi2_me_exports!($model, no_mangle);
    };
    ($model:ty, model_exchange, prefix = $prefix:literal) => {
        $crate::__fmi2_exports!($model, instantiate_model_exchange, prefix = $prefix);
        $crate::__fmi2_me_exports!($model, prefix = $prefix);
    };
}

/// The module `fmi2_me_exports` of [`export_fmu!`]`(Model, model_exchange)`: the ten Model
/// Exchange functions.
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi2_me_exports {
    ($model:ty, $($naming:tt)+) => {
        /// The FMI 2.0 Model Exchange C API of this model (beside `fmi2_exports`).
        pub mod fmi2_me_exports {
            #[allow(unused_imports)]
            use super::*;
            use $crate::ffi;
            use $crate::types::*;

            const _: () = assert!(
                <$model as $crate::CoSimModel>::MODEL_EXCHANGE.is_some(),
                "export_fmu!(Model, model_exchange) needs CoSimModel::MODEL_EXCHANGE"
            );

            $crate::__fmi2_forwarders! { [$($naming)+]
                safe {}
                unsafe {
                    fmi2SetTime(c: fmi2Component, time: fmi2Real) -> fmi2Status = ffi::set_time::<$model>(c, time);
                    fmi2SetContinuousStates(c: fmi2Component, x: *const fmi2Real, nx: usize) -> fmi2Status
                        = ffi::set_continuous_states::<$model>(c, x, nx);
                    fmi2GetDerivatives(c: fmi2Component, dx: *mut fmi2Real, nx: usize) -> fmi2Status
                        = ffi::get_derivatives::<$model>(c, dx, nx);
                    fmi2GetEventIndicators(c: fmi2Component, z: *mut fmi2Real, ni: usize) -> fmi2Status
                        = ffi::get_event_indicators::<$model>(c, z, ni);
                    fmi2GetContinuousStates(c: fmi2Component, x: *mut fmi2Real, nx: usize) -> fmi2Status
                        = ffi::get_continuous_states::<$model>(c, x, nx);
                    fmi2GetNominalsOfContinuousStates(c: fmi2Component, x: *mut fmi2Real, nx: usize) -> fmi2Status
                        = ffi::get_nominals_of_continuous_states::<$model>(c, x, nx);
                    fmi2EnterEventMode(c: fmi2Component) -> fmi2Status = ffi::enter_event_mode::<$model>(c);
                    fmi2NewDiscreteStates(c: fmi2Component, info: *mut fmi2EventInfo) -> fmi2Status
                        = ffi::new_discrete_states::<$model>(c, info);
                    fmi2EnterContinuousTimeMode(c: fmi2Component) -> fmi2Status
                        = ffi::enter_continuous_time_mode::<$model>(c);
                    fmi2CompletedIntegratorStep(c: fmi2Component, no_prior: fmi2Boolean, enter: *mut fmi2Boolean,
                        terminate: *mut fmi2Boolean) -> fmi2Status
                        = ffi::completed_integrator_step::<$model>(c, no_prior, enter, terminate);
                }
            }
        }
    };
}

/// The module `fmi2_exports` of [`export_fmu!`]: the list of the 34 functions, each with
/// its C signature and the `ffi` body it forwards to.
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi2_exports {
    ($model:ty, $instantiate:ident, $($naming:tt)+) => {
        /// The FMI 2.0 Co-Simulation C API of this model.
        pub mod fmi2_exports {
            #[allow(unused_imports)]
            use super::*;
            use $crate::ffi;
            use $crate::types::*;
            use $crate::Function;

            $crate::__fmi2_forwarders! { [$($naming)+]
                safe {
                    fmi2GetTypesPlatform() -> fmi2String = ffi::get_types_platform();
                    fmi2GetVersion() -> fmi2String = ffi::get_version();
                }
                unsafe {
                    fmi2SetDebugLogging(c: fmi2Component, on: fmi2Boolean, n: usize, cats: *const fmi2String)
                        -> fmi2Status = ffi::set_debug_logging::<$model>(c, on, n, cats);
                    fmi2Instantiate(name: fmi2String, kind: fmi2Type, guid: fmi2String, resources: fmi2String,
                        functions: *const fmi2CallbackFunctions, visible: fmi2Boolean, logging_on: fmi2Boolean)
                        -> fmi2Component
                        = ffi::$instantiate::<$model>(name, kind, guid, resources, functions, visible, logging_on);
                    fmi2FreeInstance(c: fmi2Component) = ffi::free_instance::<$model>(c);
                    fmi2SetupExperiment(c: fmi2Component, tol_defined: fmi2Boolean, tol: fmi2Real, start: fmi2Real,
                        stop_defined: fmi2Boolean, stop: fmi2Real) -> fmi2Status
                        = ffi::setup_experiment::<$model>(c, tol_defined, tol, start, stop_defined, stop);
                    fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status
                        = ffi::enter_initialization_mode::<$model>(c);
                    fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status
                        = ffi::exit_initialization_mode::<$model>(c);
                    fmi2Terminate(c: fmi2Component) -> fmi2Status = ffi::terminate::<$model>(c);
                    fmi2Reset(c: fmi2Component) -> fmi2Status = ffi::reset::<$model>(c);
                    fmi2GetReal(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2Real)
                        -> fmi2Status = ffi::get_real::<$model>(c, vr, n, v);
                    fmi2GetInteger(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2Integer)
                        -> fmi2Status = ffi::get_integer::<$model>(c, vr, n, v);
                    fmi2GetBoolean(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2Boolean)
                        -> fmi2Status = ffi::get_boolean::<$model>(c, vr, n, v);
                    fmi2GetString(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2String)
                        -> fmi2Status = ffi::get_string::<$model>(c, vr, n, v);
                    fmi2SetReal(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2Real)
                        -> fmi2Status = ffi::set_real::<$model>(c, vr, n, v);
                    fmi2SetInteger(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2Integer)
                        -> fmi2Status = ffi::set_integer::<$model>(c, vr, n, v);
                    fmi2SetBoolean(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2Boolean)
                        -> fmi2Status = ffi::set_boolean::<$model>(c, vr, n, v);
                    fmi2SetString(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2String)
                        -> fmi2Status = ffi::set_string::<$model>(c, vr, n, v);
                    fmi2GetFMUstate(c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status
                        = ffi::get_fmu_state::<$model>(c, s);
                    fmi2SetFMUstate(c: fmi2Component, s: fmi2FMUstate) -> fmi2Status
                        = ffi::set_fmu_state::<$model>(c, s);
                    fmi2FreeFMUstate(c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status
                        = ffi::free_fmu_state::<$model>(c, s);
                    fmi2SerializedFMUstateSize(c: fmi2Component, s: fmi2FMUstate, size: *mut usize) -> fmi2Status
                        = ffi::serialized_fmu_state_size::<$model>(c, s, size);
                    fmi2SerializeFMUstate(c: fmi2Component, s: fmi2FMUstate, bytes: *mut fmi2Byte, size: usize)
                        -> fmi2Status = ffi::serialize_fmu_state::<$model>(c, s, bytes, size);
                    fmi2DeSerializeFMUstate(c: fmi2Component, bytes: *const fmi2Byte, size: usize, s: *mut fmi2FMUstate)
                        -> fmi2Status = ffi::deserialize_fmu_state::<$model>(c, bytes, size, s);
                    fmi2GetDirectionalDerivative(c: fmi2Component, unknown: *const fmi2ValueReference,
                        n_unknown: usize, known: *const fmi2ValueReference, n_known: usize,
                        dv_known: *const fmi2Real, dv_unknown: *mut fmi2Real) -> fmi2Status
                        = $crate::__fmi2_directional_derivative!($instantiate, $model, c, unknown, n_unknown, known,
                            n_known, dv_known, dv_unknown);
                    fmi2SetRealInputDerivatives(c: fmi2Component, _vr: *const fmi2ValueReference, n: usize,
                        _order: *const fmi2Integer, _v: *const fmi2Real) -> fmi2Status
                        = ffi::unsupported::<$model>(c, Function::SetRealInputDerivatives, n,
                            "canInterpolateInputs is false: inputs are held constant over a step");
                    fmi2GetRealOutputDerivatives(c: fmi2Component, _vr: *const fmi2ValueReference, n: usize,
                        _order: *const fmi2Integer, _v: *mut fmi2Real) -> fmi2Status
                        = ffi::unsupported::<$model>(c, Function::GetRealOutputDerivatives, n,
                            "maxOutputDerivativeOrder is 0");
                    fmi2DoStep(c: fmi2Component, t: fmi2Real, h: fmi2Real, no_prior: fmi2Boolean) -> fmi2Status
                        = ffi::do_step::<$model>(c, t, h, no_prior);
                    fmi2CancelStep(c: fmi2Component) -> fmi2Status = ffi::cancel_step::<$model>(c);
                    fmi2GetStatus(c: fmi2Component, k: fmi2StatusKind, v: *mut fmi2Status) -> fmi2Status
                        = ffi::get_status_of::<$model, _>(c, Function::GetStatus, k, v, ffi::no_answer);
                    fmi2GetRealStatus(c: fmi2Component, k: fmi2StatusKind, v: *mut fmi2Real) -> fmi2Status
                        = ffi::get_status_of::<$model, _>(c, Function::GetRealStatus, k, v, ffi::last_successful_time);
                    fmi2GetIntegerStatus(c: fmi2Component, k: fmi2StatusKind, v: *mut fmi2Integer) -> fmi2Status
                        = ffi::get_status_of::<$model, _>(c, Function::GetIntegerStatus, k, v, ffi::no_answer);
                    fmi2GetBooleanStatus(c: fmi2Component, k: fmi2StatusKind, v: *mut fmi2Boolean) -> fmi2Status
                        = ffi::get_status_of::<$model, _>(c, Function::GetBooleanStatus, k, v, ffi::terminated);
                    fmi2GetStringStatus(c: fmi2Component, k: fmi2StatusKind, v: *mut fmi2String) -> fmi2Status
                        = ffi::get_status_of::<$model, _>(c, Function::GetStringStatus, k, v, ffi::no_answer);
                }
            }
        }
    };
}

/// `fmi2GetDirectionalDerivative` of [`export_fmu!`]: the Model Exchange model's, or the
/// refusal of a Co-Simulation-only model.
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi2_directional_derivative {
    (instantiate, $model:ty, $c:expr, $unknown:expr, $n_unknown:expr, $($rest:expr),*) => {{
        let _ = ($unknown, $($rest),*);
        $crate::ffi::unsupported::<$model>($c, $crate::Function::GetDirectionalDerivative, $n_unknown,
            "providesDirectionalDerivative is false")
    }};
    (instantiate_model_exchange, $model:ty, $($arg:expr),*) => {
        $crate::ffi::get_directional_derivative::<$model>($($arg),*)
    };
}

/// Writes one `extern "C"` function per entry `name(args) -> ret = body;` (`-> ret` left
/// out for none), exported under
/// its own name (`[no_mangle]`) or with a prefix (`[prefix = "P_"]`). Entries in
/// `unsafe { }` are `unsafe extern "C"` functions (they take raw pointers) whose body runs in
/// an `unsafe` block.
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi2_forwarders {
    ([no_mangle]
     safe { $($sname:ident($($sarg:ident: $sty:ty),*) -> $sret:ty = $sbody:expr;)* }
     unsafe { $($name:ident($($arg:ident: $ty:ty),*) $(-> $ret:ty)? = $body:expr;)* }) => {
        $(
            #[no_mangle]
            pub extern "C" fn $sname($($sarg: $sty),*) -> $sret { $sbody }
        )*
        $(
            #[no_mangle]
            pub unsafe extern "C" fn $name($($arg: $ty),*) $(-> $ret)? { unsafe { $body } }
        )*
    };
    ([prefix = $prefix:literal]
     safe { $($sname:ident($($sarg:ident: $sty:ty),*) -> $sret:ty = $sbody:expr;)* }
     unsafe { $($name:ident($($arg:ident: $ty:ty),*) $(-> $ret:ty)? = $body:expr;)* }) => {
        $(
            #[export_name = concat!($prefix, stringify!($sname))]
            pub extern "C" fn $sname($($sarg: $sty),*) -> $sret { $sbody }
        )*
        $(
            #[export_name = concat!($prefix, stringify!($name))]
            pub unsafe extern "C" fn $name($($arg: $ty),*) $(-> $ret)? { unsafe { $body } }
        )*
    };
}
