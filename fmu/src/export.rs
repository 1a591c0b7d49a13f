//! `export_fmu!(Model)` writes the 34 `fmi2*` functions of FMI 2.0 Co-Simulation for one
//! model type, in a module `fmi2_exports`: each a one-line forwarder to the generic body
//! in `ffi`.

/// Exports the FMI 2.0 Co-Simulation API for `$model` (a `CoSimModel`) from this crate.
/// Use it once, in the model's `cdylib` crate. With the prefix form, the model crate's
/// feature `fmi-prefix` names the symbols `<prefix>fmi2DoStep` etc. (FMI 2.0's
/// `FMI2_FUNCTION_PREFIX`), so that several models link statically side by side.
#[macro_export]
macro_rules! export_fmu {
    ($model:ty) => {
        $crate::export_fmu!($model, "");
    };
    ($model:ty, $prefix:literal) => {
        /// The FMI 2.0 Co-Simulation C API of this model.
        pub mod fmi2_exports {
            #[allow(unused_imports)]
            use super::*;
            use $crate::ffi;
            use $crate::types::*;
            use $crate::Function;

            #[cfg_attr(not(feature = "fmi-prefix"), no_mangle)]
            #[cfg_attr(feature = "fmi-prefix", export_name = concat!($prefix, "fmi2GetTypesPlatform"))]
            pub extern "C" fn fmi2GetTypesPlatform() -> fmi2String {
                ffi::get_types_platform()
            }
            #[cfg_attr(not(feature = "fmi-prefix"), no_mangle)]
            #[cfg_attr(feature = "fmi-prefix", export_name = concat!($prefix, "fmi2GetVersion"))]
            pub extern "C" fn fmi2GetVersion() -> fmi2String {
                ffi::get_version()
            }
            #[cfg_attr(not(feature = "fmi-prefix"), no_mangle)]
            #[cfg_attr(feature = "fmi-prefix", export_name = concat!($prefix, "fmi2SetDebugLogging"))]
            pub unsafe extern "C" fn fmi2SetDebugLogging(
                c: fmi2Component,
                on: fmi2Boolean,
                n: usize,
                cats: *const fmi2String,
            ) -> fmi2Status {
                unsafe { ffi::set_debug_logging::<$model>(c, on, n, cats) }
            }
            #[cfg_attr(not(feature = "fmi-prefix"), no_mangle)]
            #[cfg_attr(feature = "fmi-prefix", export_name = concat!($prefix, "fmi2Instantiate"))]
            pub unsafe extern "C" fn fmi2Instantiate(
                name: fmi2String,
                kind: fmi2Type,
                guid: fmi2String,
                resources: fmi2String,
                functions: *const fmi2CallbackFunctions,
                visible: fmi2Boolean,
                logging_on: fmi2Boolean,
            ) -> fmi2Component {
                unsafe { ffi::instantiate::<$model>(name, kind, guid, resources, functions, visible, logging_on) }
            }
            #[cfg_attr(not(feature = "fmi-prefix"), no_mangle)]
            #[cfg_attr(feature = "fmi-prefix", export_name = concat!($prefix, "fmi2FreeInstance"))]
            pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
                unsafe { ffi::free_instance::<$model>(c) }
            }
            #[cfg_attr(not(feature = "fmi-prefix"), no_mangle)]
            #[cfg_attr(feature = "fmi-prefix", export_name = concat!($prefix, "fmi2SetupExperiment"))]
            pub unsafe extern "C" fn fmi2SetupExperiment(
                c: fmi2Component,
                tol_defined: fmi2Boolean,
                tol: fmi2Real,
                start: fmi2Real,
                stop_defined: fmi2Boolean,
                stop: fmi2Real,
            ) -> fmi2Status {
                unsafe { ffi::setup_experiment::<$model>(c, tol_defined, tol, start, stop_defined, stop) }
            }
            #[cfg_attr(not(feature = "fmi-prefix"), no_mangle)]
            #[cfg_attr(feature = "fmi-prefix", export_name = concat!($prefix, "fmi2EnterInitializationMode"))]
            pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
                unsafe { ffi::enter_initialization_mode::<$model>(c) }
            }
            #[cfg_attr(not(feature = "fmi-prefix"), no_mangle)]
            #[cfg_attr(feature = "fmi-prefix", export_name = concat!($prefix, "fmi2ExitInitializationMode"))]
            pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
                unsafe { ffi::exit_initialization_mode::<$model>(c) }
            }
            #[cfg_attr(not(feature = "fmi-prefix"), no_mangle)]
            #[cfg_attr(feature = "fmi-prefix", export_name = concat!($prefix, "fmi2Terminate"))]
            pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
                unsafe { ffi::terminate::<$model>(c) }
            }
            #[cfg_attr(not(feature = "fmi-prefix"), no_mangle)]
            #[cfg_attr(feature = "fmi-prefix", export_name = concat!($prefix, "fmi2Reset"))]
            pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
                unsafe { ffi::reset::<$model>(c) }
            }
            #[cfg_attr(not(feature = "fmi-prefix"), no_mangle)]
            #[cfg_attr(feature = "fmi-prefix", export_name = concat!($prefix, "fmi2GetReal"))]
            pub unsafe extern "C" fn fmi2GetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2Real,
            ) -> fmi2Status {
                unsafe { ffi::get_real::<$model>(c, vr, n, v) }
            }
            #[cfg_attr(not(feature = "fmi-prefix"), no_mangle)]
            #[cfg_attr(feature = "fmi-prefix", export_name = concat!($prefix, "fmi2GetInteger"))]
            pub unsafe extern "C" fn fmi2GetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2Integer,
            ) -> fmi2Status {
                unsafe { ffi::get_integer::<$model>(c, vr, n, v) }
            }
            #[cfg_attr(not(feature = "fmi-prefix"), no_mangle)]
            #[cfg_attr(feature = "fmi-prefix", export_name = concat!($prefix, "fmi2GetBoolean"))]
            pub unsafe extern "C" fn fmi2GetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2Boolean,
            ) -> fmi2Status {
                unsafe { ffi::get_boolean::<$model>(c, vr, n, v) }
            }
            #[cfg_attr(not(feature = "fmi-prefix"), no_mangle)]
            #[cfg_attr(feature = "fmi-prefix", export_name = concat!($prefix, "fmi2GetString"))]
            pub unsafe extern "C" fn fmi2GetString(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2String,
            ) -> fmi2Status {
                unsafe { ffi::get_string::<$model>(c, vr, n, v) }
            }
            #[cfg_attr(not(feature = "fmi-prefix"), no_mangle)]
            #[cfg_attr(feature = "fmi-prefix", export_name = concat!($prefix, "fmi2SetReal"))]
            pub unsafe extern "C" fn fmi2SetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Real,
            ) -> fmi2Status {
                unsafe { ffi::set_real::<$model>(c, vr, n, v) }
            }
            #[cfg_attr(not(feature = "fmi-prefix"), no_mangle)]
            #[cfg_attr(feature = "fmi-prefix", export_name = concat!($prefix, "fmi2SetInteger"))]
            pub unsafe extern "C" fn fmi2SetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Integer,
            ) -> fmi2Status {
                unsafe { ffi::set_integer::<$model>(c, vr, n, v) }
            }
            #[cfg_attr(not(feature = "fmi-prefix"), no_mangle)]
            #[cfg_attr(feature = "fmi-prefix", export_name = concat!($prefix, "fmi2SetBoolean"))]
            pub unsafe extern "C" fn fmi2SetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Boolean,
            ) -> fmi2Status {
                unsafe { ffi::set_boolean::<$model>(c, vr, n, v) }
            }
            #[cfg_attr(not(feature = "fmi-prefix"), no_mangle)]
            #[cfg_attr(feature = "fmi-prefix", export_name = concat!($prefix, "fmi2SetString"))]
            pub unsafe extern "C" fn fmi2SetString(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2String,
            ) -> fmi2Status {
                unsafe { ffi::set_string::<$model>(c, vr, n, v) }
            }
            #[cfg_attr(not(feature = "fmi-prefix"), no_mangle)]
            #[cfg_attr(feature = "fmi-prefix", export_name = concat!($prefix, "fmi2GetFMUstate"))]
            pub unsafe extern "C" fn fmi2GetFMUstate(c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status {
                unsafe { ffi::get_fmu_state::<$model>(c, s) }
            }
            #[cfg_attr(not(feature = "fmi-prefix"), no_mangle)]
            #[cfg_attr(feature = "fmi-prefix", export_name = concat!($prefix, "fmi2SetFMUstate"))]
            pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, s: fmi2FMUstate) -> fmi2Status {
                unsafe { ffi::set_fmu_state::<$model>(c, s) }
            }
            #[cfg_attr(not(feature = "fmi-prefix"), no_mangle)]
            #[cfg_attr(feature = "fmi-prefix", export_name = concat!($prefix, "fmi2FreeFMUstate"))]
            pub unsafe extern "C" fn fmi2FreeFMUstate(c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status {
                unsafe { ffi::free_fmu_state::<$model>(c, s) }
            }
            #[cfg_attr(not(feature = "fmi-prefix"), no_mangle)]
            #[cfg_attr(feature = "fmi-prefix", export_name = concat!($prefix, "fmi2SerializedFMUstateSize"))]
            pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
                c: fmi2Component,
                s: fmi2FMUstate,
                size: *mut usize,
            ) -> fmi2Status {
                unsafe { ffi::serialized_fmu_state_size::<$model>(c, s, size) }
            }
            #[cfg_attr(not(feature = "fmi-prefix"), no_mangle)]
            #[cfg_attr(feature = "fmi-prefix", export_name = concat!($prefix, "fmi2SerializeFMUstate"))]
            pub unsafe extern "C" fn fmi2SerializeFMUstate(
                c: fmi2Component,
                s: fmi2FMUstate,
                bytes: *mut fmi2Byte,
                size: usize,
            ) -> fmi2Status {
                unsafe { ffi::serialize_fmu_state::<$model>(c, s, bytes, size) }
            }
            #[cfg_attr(not(feature = "fmi-prefix"), no_mangle)]
            #[cfg_attr(feature = "fmi-prefix", export_name = concat!($prefix, "fmi2DeSerializeFMUstate"))]
            pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
                c: fmi2Component,
                bytes: *const fmi2Byte,
                size: usize,
                s: *mut fmi2FMUstate,
            ) -> fmi2Status {
                unsafe { ffi::deserialize_fmu_state::<$model>(c, bytes, size, s) }
            }
            #[cfg_attr(not(feature = "fmi-prefix"), no_mangle)]
            #[cfg_attr(feature = "fmi-prefix", export_name = concat!($prefix, "fmi2GetDirectionalDerivative"))]
            pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
                c: fmi2Component,
                _unknown: *const fmi2ValueReference,
                n_unknown: usize,
                _known: *const fmi2ValueReference,
                _n_known: usize,
                _dv_known: *const fmi2Real,
                _dv_unknown: *mut fmi2Real,
            ) -> fmi2Status {
                unsafe {
                    ffi::unsupported::<$model>(
                        c,
                        Function::GetDirectionalDerivative,
                        n_unknown,
                        "providesDirectionalDerivative is false",
                    )
                }
            }
            #[cfg_attr(not(feature = "fmi-prefix"), no_mangle)]
            #[cfg_attr(feature = "fmi-prefix", export_name = concat!($prefix, "fmi2SetRealInputDerivatives"))]
            pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
                c: fmi2Component,
                _vr: *const fmi2ValueReference,
                n: usize,
                _order: *const fmi2Integer,
                _v: *const fmi2Real,
            ) -> fmi2Status {
                unsafe {
                    ffi::unsupported::<$model>(
                        c,
                        Function::SetRealInputDerivatives,
                        n,
                        "canInterpolateInputs is false: inputs are held constant over a step",
                    )
                }
            }
            #[cfg_attr(not(feature = "fmi-prefix"), no_mangle)]
            #[cfg_attr(feature = "fmi-prefix", export_name = concat!($prefix, "fmi2GetRealOutputDerivatives"))]
            pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
                c: fmi2Component,
                _vr: *const fmi2ValueReference,
                n: usize,
                _order: *const fmi2Integer,
                _v: *mut fmi2Real,
            ) -> fmi2Status {
                unsafe {
                    ffi::unsupported::<$model>(
                        c,
                        Function::GetRealOutputDerivatives,
                        n,
                        "maxOutputDerivativeOrder is 0",
                    )
                }
            }
            #[cfg_attr(not(feature = "fmi-prefix"), no_mangle)]
            #[cfg_attr(feature = "fmi-prefix", export_name = concat!($prefix, "fmi2DoStep"))]
            pub unsafe extern "C" fn fmi2DoStep(
                c: fmi2Component,
                t: fmi2Real,
                h: fmi2Real,
                no_prior: fmi2Boolean,
            ) -> fmi2Status {
                unsafe { ffi::do_step::<$model>(c, t, h, no_prior) }
            }
            #[cfg_attr(not(feature = "fmi-prefix"), no_mangle)]
            #[cfg_attr(feature = "fmi-prefix", export_name = concat!($prefix, "fmi2CancelStep"))]
            pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
                unsafe { ffi::cancel_step::<$model>(c) }
            }
            #[cfg_attr(not(feature = "fmi-prefix"), no_mangle)]
            #[cfg_attr(feature = "fmi-prefix", export_name = concat!($prefix, "fmi2GetStatus"))]
            pub unsafe extern "C" fn fmi2GetStatus(
                c: fmi2Component,
                k: fmi2StatusKind,
                v: *mut fmi2Status,
            ) -> fmi2Status {
                unsafe { ffi::get_status_of::<$model, _>(c, Function::GetStatus, k, v, ffi::no_answer) }
            }
            #[cfg_attr(not(feature = "fmi-prefix"), no_mangle)]
            #[cfg_attr(feature = "fmi-prefix", export_name = concat!($prefix, "fmi2GetRealStatus"))]
            pub unsafe extern "C" fn fmi2GetRealStatus(
                c: fmi2Component,
                k: fmi2StatusKind,
                v: *mut fmi2Real,
            ) -> fmi2Status {
                unsafe { ffi::get_status_of::<$model, _>(c, Function::GetRealStatus, k, v, ffi::last_successful_time) }
            }
            #[cfg_attr(not(feature = "fmi-prefix"), no_mangle)]
            #[cfg_attr(feature = "fmi-prefix", export_name = concat!($prefix, "fmi2GetIntegerStatus"))]
            pub unsafe extern "C" fn fmi2GetIntegerStatus(
                c: fmi2Component,
                k: fmi2StatusKind,
                v: *mut fmi2Integer,
            ) -> fmi2Status {
                unsafe { ffi::get_status_of::<$model, _>(c, Function::GetIntegerStatus, k, v, ffi::no_answer) }
            }
            #[cfg_attr(not(feature = "fmi-prefix"), no_mangle)]
            #[cfg_attr(feature = "fmi-prefix", export_name = concat!($prefix, "fmi2GetBooleanStatus"))]
            pub unsafe extern "C" fn fmi2GetBooleanStatus(
                c: fmi2Component,
                k: fmi2StatusKind,
                v: *mut fmi2Boolean,
            ) -> fmi2Status {
                unsafe { ffi::get_status_of::<$model, _>(c, Function::GetBooleanStatus, k, v, ffi::terminated) }
            }
            #[cfg_attr(not(feature = "fmi-prefix"), no_mangle)]
            #[cfg_attr(feature = "fmi-prefix", export_name = concat!($prefix, "fmi2GetStringStatus"))]
            pub unsafe extern "C" fn fmi2GetStringStatus(
                c: fmi2Component,
                k: fmi2StatusKind,
                v: *mut fmi2String,
            ) -> fmi2Status {
                unsafe { ffi::get_status_of::<$model, _>(c, Function::GetStringStatus, k, v, ffi::no_answer) }
            }
        }
    };
}
