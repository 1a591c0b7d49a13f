//! The export layer exercised through its C functions with a small test model: the
//! types against the fmi-sys bindings (compile time), the call sequence, value checks,
//! panic containment, FMU state.

use std::ffi::{CStr, CString};
use std::ptr::{null, null_mut};
use std::sync::Mutex;

use fmu::decl::*;
use fmu::types::*;
use fmu::{
    CoSimModel, Context, DefaultExperiment, ModelError, ModelInfo, StateError, StateReader, StateWriter, Values,
    Variable,
};

fmu::variables! {
    VARIABLES;
    U: Real = real("u", "m/s", "Rate").input(0.0).range(-10.0, 10.0);
    X: Real = real("x", "m", "Integral of k*gain*u").output();
    STEPS: Integer = integer("steps", "Steps taken").output();
    K: Real = real("k", "1", "Fixed gain").parameter(1.0).range(0.0, 5.0);
    GAIN: Real = real("gain", "1", "Tunable gain").parameter(1.0).tunable();
    PANIC: Boolean = boolean("panic_in_step", "Test trigger: panic inside fmi2DoStep").parameter(false);
}

#[derive(Clone)]
struct Integrator {
    x: f64,
    steps: i32,
}

impl CoSimModel for Integrator {
    const INFO: ModelInfo = ModelInfo {
        model_name: "Integrator",
        model_identifier: "Integrator",
        description: "test model",
        version: "1",
        author: "",
        license: "",
        default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 1.0, step_size: 0.1 },
        log_categories: &[],
        documentation: "",
    };
    const VARIABLES: &'static [Variable] = VARIABLES;
    fn new(_: &Values) -> Self {
        Integrator { x: 0.0, steps: 0 }
    }
    fn initialize(&mut self, v: &mut Values, _: &Context) -> Result<(), ModelError> {
        *self = Integrator { x: 0.0, steps: 0 };
        v.set_real(X, 0.0);
        v.set_integer(STEPS, 0);
        Ok(())
    }
    /// As if integrated in internal steps of 1 µs: a step of 10 s or more exceeds the
    /// layer's bound.
    fn step_work(&self, _: &Values, _t: f64, h: f64) -> Result<f64, ModelError> {
        Ok(h / 1e-6)
    }
    fn do_step(&mut self, v: &mut Values, _t: f64, h: f64, ctx: &Context) -> Result<(), ModelError> {
        if v.boolean(PANIC) {
            panic!("test trigger");
        }
        if v.real(U).abs() == 10.0 {
            ctx.warn("u is at its limit");
        }
        self.x += v.real(K) * v.real(GAIN) * v.real(U) * h;
        self.steps += 1;
        v.set_real(X, self.x);
        v.set_integer(STEPS, self.steps);
        Ok(())
    }
    fn write_outputs(&self, v: &mut Values) {
        v.set_real(X, self.x);
        v.set_integer(STEPS, self.steps);
    }
    fn save_state(&self, w: &mut StateWriter) {
        w.f64(self.x);
        w.i64(self.steps as i64);
    }
    fn load_state(&mut self, _values: &Values, _time: f64, r: &mut StateReader) -> Result<(), StateError> {
        self.x = r.f64()?;
        self.steps = i32::try_from(r.i64()?).map_err(|_| StateError::Mismatch("steps"))?;
        if !self.x.is_finite() {
            return Err(StateError::Mismatch("x"));
        }
        Ok(())
    }
}

fmu::export_fmu!(Integrator);
use fmi2_exports::*;

// Compile-time check: every export has exactly the signature of the official headers, as
// bindgen translated them in fmi-sys.
mod signatures {
    use super::fmi2_exports::*;
    use fmi_sys::fmi2 as h;
    const _: h::fmi2GetTypesPlatformTYPE = Some(fmi2GetTypesPlatform);
    const _: h::fmi2GetVersionTYPE = Some(fmi2GetVersion);
    const _: h::fmi2SetDebugLoggingTYPE = Some(fmi2SetDebugLogging);
    // The callback struct is a distinct nominal type; its layout is compared below.
    const _: unsafe extern "C" fn(
        h::fmi2String,
        h::fmi2Type,
        h::fmi2String,
        h::fmi2String,
        *const fmu::types::fmi2CallbackFunctions,
        h::fmi2Boolean,
        h::fmi2Boolean,
    ) -> h::fmi2Component = fmi2Instantiate;
    const _: h::fmi2FreeInstanceTYPE = Some(fmi2FreeInstance);
    const _: h::fmi2SetupExperimentTYPE = Some(fmi2SetupExperiment);
    const _: h::fmi2EnterInitializationModeTYPE = Some(fmi2EnterInitializationMode);
    const _: h::fmi2ExitInitializationModeTYPE = Some(fmi2ExitInitializationMode);
    const _: h::fmi2TerminateTYPE = Some(fmi2Terminate);
    const _: h::fmi2ResetTYPE = Some(fmi2Reset);
    const _: h::fmi2GetRealTYPE = Some(fmi2GetReal);
    const _: h::fmi2GetIntegerTYPE = Some(fmi2GetInteger);
    const _: h::fmi2GetBooleanTYPE = Some(fmi2GetBoolean);
    const _: h::fmi2GetStringTYPE = Some(fmi2GetString);
    const _: h::fmi2SetRealTYPE = Some(fmi2SetReal);
    const _: h::fmi2SetIntegerTYPE = Some(fmi2SetInteger);
    const _: h::fmi2SetBooleanTYPE = Some(fmi2SetBoolean);
    const _: h::fmi2SetStringTYPE = Some(fmi2SetString);
    const _: h::fmi2GetFMUstateTYPE = Some(fmi2GetFMUstate);
    const _: h::fmi2SetFMUstateTYPE = Some(fmi2SetFMUstate);
    const _: h::fmi2FreeFMUstateTYPE = Some(fmi2FreeFMUstate);
    const _: h::fmi2SerializedFMUstateSizeTYPE = Some(fmi2SerializedFMUstateSize);
    const _: h::fmi2SerializeFMUstateTYPE = Some(fmi2SerializeFMUstate);
    const _: h::fmi2DeSerializeFMUstateTYPE = Some(fmi2DeSerializeFMUstate);
    const _: h::fmi2GetDirectionalDerivativeTYPE = Some(fmi2GetDirectionalDerivative);
    const _: h::fmi2SetRealInputDerivativesTYPE = Some(fmi2SetRealInputDerivatives);
    const _: h::fmi2GetRealOutputDerivativesTYPE = Some(fmi2GetRealOutputDerivatives);
    const _: h::fmi2DoStepTYPE = Some(fmi2DoStep);
    const _: h::fmi2CancelStepTYPE = Some(fmi2CancelStep);
    const _: h::fmi2GetStatusTYPE = Some(fmi2GetStatus);
    const _: h::fmi2GetRealStatusTYPE = Some(fmi2GetRealStatus);
    const _: h::fmi2GetIntegerStatusTYPE = Some(fmi2GetIntegerStatus);
    const _: h::fmi2GetBooleanStatusTYPE = Some(fmi2GetBooleanStatus);
    const _: h::fmi2GetStringStatusTYPE = Some(fmi2GetStringStatus);

    // Same constants and the same struct layout.
    const _: () = {
        assert!(h::fmi2Status_fmi2OK == fmu::types::fmi2OK);
        assert!(h::fmi2Status_fmi2Warning == fmu::types::fmi2Warning);
        assert!(h::fmi2Status_fmi2Discard == fmu::types::fmi2Discard);
        assert!(h::fmi2Status_fmi2Error == fmu::types::fmi2Error);
        assert!(h::fmi2Status_fmi2Fatal == fmu::types::fmi2Fatal);
        assert!(h::fmi2Status_fmi2Pending == fmu::types::fmi2Pending);
        assert!(h::fmi2Type_fmi2CoSimulation == fmu::types::fmi2CoSimulation);
        assert!(h::fmi2Type_fmi2ModelExchange == fmu::types::fmi2ModelExchange);
        assert!(h::fmi2StatusKind_fmi2DoStepStatus == fmu::types::fmi2DoStepStatus);
        assert!(h::fmi2StatusKind_fmi2PendingStatus == fmu::types::fmi2PendingStatus);
        assert!(h::fmi2StatusKind_fmi2LastSuccessfulTime == fmu::types::fmi2LastSuccessfulTime);
        assert!(h::fmi2StatusKind_fmi2Terminated == fmu::types::fmi2Terminated);
        assert!(h::fmi2True == fmu::types::fmi2True as u32 && h::fmi2False == fmu::types::fmi2False as u32);
        use std::mem::{align_of, offset_of, size_of};
        type Ours = fmu::types::fmi2CallbackFunctions;
        type Theirs = h::fmi2CallbackFunctions;
        assert!(size_of::<Ours>() == size_of::<Theirs>() && align_of::<Ours>() == align_of::<Theirs>());
        assert!(offset_of!(Ours, logger) == offset_of!(Theirs, logger));
        assert!(offset_of!(Ours, allocateMemory) == offset_of!(Theirs, allocateMemory));
        assert!(offset_of!(Ours, freeMemory) == offset_of!(Theirs, freeMemory));
        assert!(offset_of!(Ours, stepFinished) == offset_of!(Theirs, stepFinished));
        assert!(offset_of!(Ours, componentEnvironment) == offset_of!(Theirs, componentEnvironment));
    };

    // The typedefs themselves: a function taking ours accepts theirs.
    // Eleven arguments because the FMI headers have eleven types to compare.
    #[allow(dead_code, clippy::too_many_arguments)]
    fn same_types(
        a: h::fmi2Status,
        b: h::fmi2Real,
        c: h::fmi2Integer,
        d: h::fmi2Boolean,
        e: h::fmi2ValueReference,
        f: h::fmi2String,
        g: h::fmi2Component,
        i: h::fmi2FMUstate,
        j: h::fmi2Byte,
        k: h::fmi2Type,
        l: h::fmi2StatusKind,
    ) {
        fn ours(
            _: fmu::types::fmi2Status,
            _: fmu::types::fmi2Real,
            _: fmu::types::fmi2Integer,
            _: fmu::types::fmi2Boolean,
            _: fmu::types::fmi2ValueReference,
            _: fmu::types::fmi2String,
            _: fmu::types::fmi2Component,
            _: fmu::types::fmi2FMUstate,
            _: fmu::types::fmi2Byte,
            _: fmu::types::fmi2Type,
            _: fmu::types::fmi2StatusKind,
        ) {
        }
        ours(a, b, c, d, e, f, g, i, j, k, l)
    }
}

/// Messages from the FMU, through fmi-sys's C variadic logger into the `log` crate.
static MESSAGES: Mutex<Vec<(String, String)>> = Mutex::new(Vec::new());

struct Capture;
impl log::Log for Capture {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }
    fn log(&self, record: &log::Record) {
        MESSAGES.lock().unwrap().push((record.target().to_string(), record.args().to_string()));
    }
    fn flush(&self) {}
}
static CAPTURE: Capture = Capture;

fn messages_of(instance: &str) -> Vec<String> {
    MESSAGES.lock().unwrap().iter().filter(|(t, _)| t == instance).map(|(_, m)| m.clone()).collect()
}

fn callbacks() -> &'static fmi2CallbackFunctions {
    let _ = log::set_logger(&CAPTURE).map(|()| log::set_max_level(log::LevelFilter::Trace));
    Box::leak(Box::new(fmi2CallbackFunctions {
        logger: Some(fmi_sys::fmi2::logger::callback_logger_handler),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: null_mut(),
    }))
}

fn guid() -> CString {
    CString::new(fmu::guid::<Integrator>()).unwrap()
}

fn instantiate(name: &str) -> fmi2Component {
    let name = CString::new(name).unwrap();
    let c = unsafe { fmi2Instantiate(name.as_ptr(), fmi2CoSimulation, guid().as_ptr(), null(), callbacks(), 0, 0) };
    assert!(!c.is_null());
    c
}

fn initialised(name: &str) -> fmi2Component {
    let c = instantiate(name);
    start(c);
    c
}

fn start(c: fmi2Component) {
    unsafe {
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 1, 1.0), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(c), fmi2OK);
    }
}

fn get(c: fmi2Component, vr: impl Into<u32>) -> (fmi2Status, f64) {
    let vr = vr.into();
    let mut x = f64::NAN;
    let s = unsafe { fmi2GetReal(c, &vr, 1, &mut x) };
    (s, x)
}

fn set(c: fmi2Component, vr: impl Into<u32>, x: f64) -> fmi2Status {
    let vr = vr.into();
    unsafe { fmi2SetReal(c, &vr, 1, &x) }
}

#[test]
fn a_normal_run_integrates() {
    let c = initialised("normal");
    unsafe {
        assert_eq!(set(c, U, 2.0), fmi2OK);
        for k in 0..10 {
            assert_eq!(fmi2DoStep(c, k as f64 * 0.1, 0.1, 1), fmi2OK);
        }
        let (s, x) = get(c, X);
        assert_eq!(s, fmi2OK);
        assert!((x - 2.0).abs() < 1e-12, "x = {x}");
        let mut steps = 0;
        assert_eq!(fmi2GetInteger(c, &STEPS.vr(), 1, &mut steps), fmi2OK);
        assert_eq!(steps, 10);
        let mut t = 0.0;
        assert_eq!(fmi2GetRealStatus(c, fmi2LastSuccessfulTime, &mut t), fmi2OK);
        assert!((t - 1.0).abs() < 1e-12);
        assert_eq!(fmi2Terminate(c), fmi2OK);
        fmi2FreeInstance(c);
    }
}

// The prefix form (FMI2_FUNCTION_PREFIX): the same functions under prefixed symbol names,
// beside the standard ones in the same binary.
mod prefixed {
    fmu::export_fmu!(crate::Integrator, prefix = "Layer_");
}
extern "C" {
    #[link_name = "Layer_fmi2GetVersion"]
    fn layer_get_version() -> fmi2String;
    #[link_name = "Layer_fmi2DoStep"]
    fn layer_do_step(c: fmi2Component, t: f64, h: f64, no_prior: fmi2Boolean) -> fmi2Status;
}

#[test]
fn the_prefix_form_exports_the_functions_under_prefixed_names() {
    assert_eq!(unsafe { CStr::from_ptr(layer_get_version()) }.to_str(), Ok("2.0"));
    // A prefixed function drives an instance of the standard ones: one model, two names.
    let c = initialised("prefixed");
    unsafe {
        assert_eq!(set(c, U, 1.0), fmi2OK);
        assert_eq!(layer_do_step(c, 0.0, 0.5, 1), fmi2OK);
        assert!((get(c, X).1 - 0.5).abs() < 1e-12);
        fmi2FreeInstance(c);
    }
}

#[test]
fn calls_in_the_wrong_state_are_refused_with_a_message() {
    let c = instantiate("sequence");
    unsafe {
        assert_eq!(fmi2DoStep(c, 0.0, 0.1, 1), fmi2Error);
        fmi2FreeInstance(c);
    }
    let msgs = messages_of("sequence");
    assert!(msgs.iter().any(|m| m.contains("fmi2DoStep") && m.contains("instantiated")), "{msgs:?}");

    let c = instantiate("get-too-early");
    assert_eq!(get(c, X).0, fmi2Error);
    unsafe { fmi2FreeInstance(c) };
}

#[test]
fn fixed_parameters_are_frozen_after_initialisation_but_tunable_ones_are_not() {
    let c = initialised("frozen");
    assert_eq!(set(c, GAIN, 2.0), fmi2OK);
    assert_eq!(set(c, K, 2.0), fmi2Error);
    let msgs = messages_of("frozen");
    assert!(msgs.iter().any(|m| m.contains("cannot set k") && m.contains("fixed parameter")), "{msgs:?}");
    unsafe { fmi2FreeInstance(c) };
}

#[test]
fn bad_values_are_refused_and_change_nothing() {
    let c = initialised("bad-values");
    assert_eq!(set(c, U, 1.0), fmi2OK);
    assert_eq!(set(c, U, f64::NAN), fmi2Error);
    // After fmi2Error, Get is still allowed for debugging: the old value is intact.
    assert_eq!(get(c, U), (fmi2OK, 1.0));
    assert_eq!(unsafe { fmi2DoStep(c, 0.0, 0.1, 1) }, fmi2Error, "the error state allows no step");
    assert_eq!(unsafe { fmi2Reset(c) }, fmi2OK);
    unsafe {
        assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
        assert_eq!(set(c, U, 11.0), fmi2Error);
        let msgs = messages_of("bad-values");
        assert!(msgs.iter().any(|m| m.contains("u = 11") && m.contains("outside [-10, 10]")), "{msgs:?}");
        assert_eq!(fmi2Reset(c), fmi2OK);
        assert_eq!(get(c, U).0, fmi2Error, "instantiated again after reset: no Get");
        assert_eq!(fmi2Reset(c), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
        assert_eq!(get(c, U), (fmi2OK, 0.0), "reset restored the start value");
        // Atomic: a batch with one bad value stores none.
        let vrs = [U.vr(), K.vr()];
        assert_eq!(fmi2SetReal(c, vrs.as_ptr(), 2, [3.0, 9.0].as_ptr()), fmi2Error);
        assert_eq!(get(c, U), (fmi2OK, 0.0));
        fmi2FreeInstance(c);
    }
}

#[test]
fn unknown_references_wrong_types_and_null_pointers_are_errors() {
    unsafe {
        let c = initialised("refs");
        assert_eq!(get(c, 99u32).0, fmi2Error);
        assert!(messages_of("refs").iter().any(|m| m.contains("unknown value reference 99")));
        fmi2FreeInstance(c);

        let c = initialised("refs2");
        let mut i = 0;
        assert_eq!(fmi2GetInteger(c, &X.vr(), 1, &mut i), fmi2Error);
        assert!(messages_of("refs2").iter().any(|m| m.contains("is a Real, not a Integer")));
        fmi2FreeInstance(c);

        let c = initialised("nulls");
        assert_eq!(fmi2GetReal(c, null(), 0, null_mut()), fmi2OK, "nvr = 0 needs no arrays");
        assert_eq!(fmi2GetReal(c, null(), 1, null_mut()), fmi2Error);
        fmi2FreeInstance(c);
        assert_eq!(fmi2DoStep(null_mut(), 0.0, 0.1, 1), fmi2Error);
        assert_eq!(fmi2GetReal(null_mut(), &X.vr(), 1, &mut 0.0), fmi2Error);
    }
}

#[test]
fn instantiate_refuses_what_it_cannot_serve() {
    let name = CString::new("x").unwrap();
    let blank = CString::new("  ").unwrap();
    let wrong = CString::new("{00000000-0000-0000-0000-000000000000}").unwrap();
    unsafe {
        assert!(fmi2Instantiate(name.as_ptr(), fmi2CoSimulation, wrong.as_ptr(), null(), callbacks(), 0, 0).is_null());
        assert!(fmi2Instantiate(name.as_ptr(), fmi2ModelExchange, guid().as_ptr(), null(), callbacks(), 0, 0).is_null());
        assert!(fmi2Instantiate(blank.as_ptr(), fmi2CoSimulation, guid().as_ptr(), null(), callbacks(), 0, 0).is_null());
        assert!(fmi2Instantiate(null(), fmi2CoSimulation, guid().as_ptr(), null(), callbacks(), 0, 0).is_null());
        assert!(fmi2Instantiate(name.as_ptr(), fmi2CoSimulation, null(), null(), callbacks(), 0, 0).is_null());
        assert!(fmi2Instantiate(name.as_ptr(), fmi2CoSimulation, guid().as_ptr(), null(), null(), 0, 0).is_null());
        let no_logger = fmi2CallbackFunctions { logger: None, ..*callbacks() };
        assert!(fmi2Instantiate(name.as_ptr(), fmi2CoSimulation, guid().as_ptr(), null(), &no_logger, 0, 0).is_null());
    }
    let msgs = messages_of("x");
    assert!(msgs.iter().any(|m| m.contains("GUID") && m.contains("does not match")), "{msgs:?}");
    assert!(msgs.iter().any(|m| m.contains("Co-Simulation only")), "{msgs:?}");
    assert!(messages_of("Integrator").iter().any(|m| m.contains("instance name is NULL, blank")));
}

#[test]
fn steps_must_continue_the_last_one_and_stay_before_the_stop_time() {
    let c = initialised("steps");
    unsafe {
        assert_eq!(fmi2DoStep(c, 0.0, 0.0, 1), fmi2Error, "h = 0");
        assert_eq!(fmi2Reset(c), fmi2OK);
        start(c);
        assert_eq!(fmi2DoStep(c, 0.0, -0.1, 1), fmi2Error, "h < 0");
        assert_eq!(fmi2Reset(c), fmi2OK);
        start(c);
        assert_eq!(fmi2DoStep(c, 0.5, 0.1, 1), fmi2Error, "gap");
        assert_eq!(fmi2Reset(c), fmi2OK);
        start(c);
        assert_eq!(fmi2DoStep(c, 0.0, 0.9, 1), fmi2OK);
        assert_eq!(fmi2DoStep(c, 0.9, 0.2, 1), fmi2Error, "past stopTime");
        fmi2FreeInstance(c);
    }
    let msgs = messages_of("steps");
    assert!(msgs.iter().any(|m| m.contains("must be positive")), "{msgs:?}");
    assert!(msgs.iter().any(|m| m.contains("does not continue")), "{msgs:?}");
    assert!(msgs.iter().any(|m| m.contains("stopTime")), "{msgs:?}");
}

#[test]
fn a_panic_becomes_fatal_and_the_host_survives() {
    let c = instantiate("panics");
    unsafe {
        let t = fmi2True;
        assert_eq!(fmi2SetBoolean(c, &PANIC.vr(), 1, &t), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(c), fmi2OK);
        assert_eq!(fmi2DoStep(c, 0.0, 0.1, 1), fmi2Fatal);
        assert_eq!(fmi2Reset(c), fmi2Fatal, "nothing but free after fatal");
        fmi2FreeInstance(c);
    }
    // The report names the message and the place of the panic (from the layer's panic hook).
    let msgs = messages_of("panics");
    assert!(msgs.iter().any(|m| m.contains("test trigger") && m.contains("layer.rs:")), "{msgs:?}");
}

#[test]
fn fmu_state_round_trips_and_corrupt_bytes_are_refused() {
    let c = initialised("state");
    unsafe {
        assert_eq!(set(c, U, 1.0), fmi2OK);
        assert_eq!(fmi2DoStep(c, 0.0, 0.1, 0), fmi2OK);
        let mut s: fmi2FMUstate = null_mut();
        assert_eq!(fmi2GetFMUstate(c, &mut s), fmi2OK);
        assert_eq!(fmi2DoStep(c, 0.1, 0.1, 0), fmi2OK);
        let (status, after_two) = get(c, X);
        assert_eq!(status, fmi2OK);
        assert_eq!(fmi2SetFMUstate(c, s), fmi2OK);
        assert_eq!(fmi2DoStep(c, 0.1, 0.1, 0), fmi2OK);
        let (status, again) = get(c, X);
        assert_eq!((status, again.to_bits()), (fmi2OK, after_two.to_bits()));

        let mut size = 0usize;
        assert_eq!(fmi2SerializedFMUstateSize(c, s, &mut size), fmi2OK);
        let mut bytes = vec![0 as fmi2Byte; size];
        assert_eq!(fmi2SerializeFMUstate(c, s, bytes.as_mut_ptr(), size), fmi2OK);
        let fresh = initialised("state-fresh");
        let mut s2: fmi2FMUstate = null_mut();
        assert_eq!(
            fmi2DeSerializeFMUstate(fresh, bytes.as_ptr(), size, &mut s2),
            fmi2OK,
            "{:?}",
            messages_of("state-fresh")
        );
        assert_eq!(fmi2SetFMUstate(fresh, s2), fmi2OK);
        assert_eq!(fmi2DoStep(fresh, 0.1, 0.1, 0), fmi2OK);
        let (status, continued) = get(fresh, X);
        assert_eq!((status, continued.to_bits()), (fmi2OK, after_two.to_bits()));

        bytes[size / 2] ^= 0x10;
        let mut s3: fmi2FMUstate = null_mut();
        assert_eq!(fmi2DeSerializeFMUstate(fresh, bytes.as_ptr(), size, &mut s3), fmi2Error);
        assert!(s3.is_null());
        assert_eq!(fmi2DeSerializeFMUstate(fresh, bytes.as_ptr(), size - 3, &mut s3), fmi2Error);
        let msgs = messages_of("state-fresh");
        assert!(msgs.iter().any(|m| m.contains("corrupted")), "{msgs:?}");
        assert!(msgs.iter().any(|m| m.contains("truncated")), "{msgs:?}");
        // The error state still allows restoring a saved state, which makes it usable.
        assert_eq!(fmi2SetFMUstate(fresh, s2), fmi2OK);
        assert_eq!(fmi2DoStep(fresh, 0.1, 0.1, 0), fmi2OK, "the restored state continues at its own time");

        assert_eq!(fmi2FreeFMUstate(c, &mut s), fmi2OK);
        assert!(s.is_null());
        assert_eq!(fmi2FreeFMUstate(fresh, &mut s2), fmi2OK);
        fmi2FreeInstance(c);
        fmi2FreeInstance(fresh);
    }
}

#[test]
fn debug_logging_knows_its_categories() {
    let c = instantiate("logging");
    let good = CString::new("logCalls").unwrap();
    let bad = CString::new("logNothing").unwrap();
    unsafe {
        assert_eq!(fmi2SetDebugLogging(c, 1, 1, [good.as_ptr()].as_ptr()), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
        assert!(messages_of("logging").iter().any(|m| m.contains("fmi2EnterInitializationMode")));
        assert_eq!(fmi2SetDebugLogging(c, 1, 1, [bad.as_ptr()].as_ptr()), fmi2Error);
        fmi2FreeInstance(c);
    }
    assert!(messages_of("logging").iter().any(|m| m.contains("unknown log category 'logNothing'")));
}

/// loggingOn = true shows the warnings and errors, not a line per call; naming categories
/// afterwards enables exactly those.
#[test]
fn logging_on_shows_warnings_and_errors_and_not_every_call() {
    let name = CString::new("logging-on").unwrap();
    let c = unsafe { fmi2Instantiate(name.as_ptr(), fmi2CoSimulation, guid().as_ptr(), null(), callbacks(), 0, 1) };
    assert!(!c.is_null());
    start(c);
    let warnings = || messages_of("logging-on").iter().filter(|m| m.contains("u is at its limit")).count();
    let trace = || messages_of("logging-on").iter().filter(|m| m.contains(" in state ")).count();
    unsafe {
        assert_eq!(set(c, U, 10.0), fmi2OK);
        assert_eq!(fmi2DoStep(c, 0.0, 0.1, 0), fmi2OK);
        assert_eq!(warnings(), 1);
        // Only the warnings: the next one is shown, the trace still not.
        let cats = [c"logStatusWarning".as_ptr()];
        assert_eq!(fmi2SetDebugLogging(c, 1, 1, cats.as_ptr()), fmi2OK);
        assert_eq!(fmi2DoStep(c, 0.1, 0.1, 0), fmi2OK);
        assert_eq!(warnings(), 2);
        assert_eq!(trace(), 0, "{:?}", messages_of("logging-on"));
        // Everything off: warnings are not shown, errors still are.
        assert_eq!(fmi2SetDebugLogging(c, 0, 0, null()), fmi2OK);
        assert_eq!(fmi2DoStep(c, 0.2, 0.1, 0), fmi2OK);
        assert_eq!(warnings(), 2);
        assert_eq!(set(c, U, 11.0), fmi2Error);
        assert!(messages_of("logging-on").iter().any(|m| m.contains("fmi2SetReal")), "{:?}", messages_of("logging-on"));
        // All on: the trace too.
        fmi2Reset(c);
        assert_eq!(fmi2SetDebugLogging(c, 1, 0, null()), fmi2OK);
        start(c);
        assert!(trace() > 0, "{:?}", messages_of("logging-on"));
        fmi2FreeInstance(c);
    }
}

#[test]
fn version_and_platform() {
    unsafe {
        assert_eq!(CStr::from_ptr(fmi2GetVersion()).to_str().unwrap(), "2.0");
        assert_eq!(CStr::from_ptr(fmi2GetTypesPlatform()).to_str().unwrap(), "default");
    }
}

/// Bytes edited and re-sealed with a valid checksum are validated like fmi2SetReal and
/// initialisation would: out-of-range and non-finite values, a model state that does not
/// imply the outputs, a stepComplete state without model state are refused, with a message.
#[test]
fn resealed_forgeries_are_refused_with_a_message() {
    let c = initialised("forged");
    let guid = fmu::guid::<Integrator>();
    unsafe {
        assert_eq!(set(c, U, 1.0), fmi2OK);
        assert_eq!(fmi2DoStep(c, 0.0, 0.1, 0), fmi2OK);
        let mut s: fmi2FMUstate = null_mut();
        assert_eq!(fmi2GetFMUstate(c, &mut s), fmi2OK);
        let mut size = 0usize;
        assert_eq!(fmi2SerializedFMUstateSize(c, s, &mut size), fmi2OK);
        let mut bytes = vec![0 as fmi2Byte; size];
        assert_eq!(fmi2SerializeFMUstate(c, s, bytes.as_mut_ptr(), size), fmi2OK);
        let bytes: Vec<u8> = bytes.into_iter().map(|b| b as u8).collect();
        let payload = fmu::snapshot::unseal(&guid, &bytes).unwrap().to_vec();
        // state u32, time f64, stop flag u8, stop f64, pending u8, n u64, then the reals.
        let real_at = |r: fmu::RealRef| 30 + 8 * r.vr() as usize;
        let n = VARIABLES.len();
        let model_at = 30 + 17 * n + 8;
        let forge = |edit: &dyn Fn(&mut Vec<u8>)| {
            let mut p = payload.clone();
            edit(&mut p);
            fmu::snapshot::seal(&guid, &p)
        };
        let cases: Vec<(Vec<u8>, &str)> = vec![
            (
                forge(&|p| p[real_at(K)..real_at(K) + 8].copy_from_slice(&9.0f64.to_le_bytes())),
                "k = 9 is outside [0, 5]",
            ),
            (
                forge(&|p| p[real_at(GAIN)..real_at(GAIN) + 8].copy_from_slice(&f64::NAN.to_le_bytes())),
                "gain = NaN: values must be finite",
            ),
            (
                forge(&|p| p[real_at(X)..real_at(X) + 8].copy_from_slice(&7.0f64.to_le_bytes())),
                "output x does not follow",
            ),
            (forge(&|p| p[model_at..model_at + 8].copy_from_slice(&f64::INFINITY.to_le_bytes())), "x"),
            (forge(&|p| p[0..4].copy_from_slice(&(1u32 << 8).to_le_bytes())), "is not a state this FMU hands out"),
            (forge(&|p| p[0..4].copy_from_slice(&1u32.to_le_bytes())), "instantiated carries no model state"),
            (forge(&|p| p[4..12].copy_from_slice(&f64::NAN.to_le_bytes())), "time NaN is not finite"),
        ];
        let target = initialised("forged-target");
        for (bytes, expect) in &cases {
            let mut s2: fmi2FMUstate = null_mut();
            let status = fmi2DeSerializeFMUstate(target, bytes.as_ptr() as *const fmi2Byte, bytes.len(), &mut s2);
            assert_eq!(status, fmi2Error, "{expect}");
            assert!(s2.is_null());
            let msgs = messages_of("forged-target");
            assert!(msgs.last().is_some_and(|m| m.contains(expect)), "{expect}: {msgs:?}");
            assert_eq!(fmi2Reset(target), fmi2OK);
        }
        fmi2FreeFMUstate(c, &mut s);
        fmi2FreeInstance(c);
        fmi2FreeInstance(target);
    }
}
