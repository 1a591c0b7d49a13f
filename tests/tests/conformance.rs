//! FMI 2.0 conformance of both packaged FMUs, through their C functions: every function in
//! every reachable instance state against the standard's state table (written here from
//! FMI 2.0.4 §4.2.4, independently of the exporter's own table), bad arguments, panic
//! containment, FMU state robustness, random call sequences, threads and memory.

use std::ffi::CString;
use std::ptr::{null, null_mut};

use fmu_tests::raw::*;
use fmu_tests::resident_kib;
use proptest::prelude::*;

const MODELS: [&str; 2] = ["CranePlant", "CraneController"];

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum State {
    Instantiated,
    InitializationMode,
    StepComplete,
    Terminated,
    Error,
    Fatal,
}

const STATES: [State; 6] = [
    State::Instantiated,
    State::InitializationMode,
    State::StepComplete,
    State::Terminated,
    State::Error,
    State::Fatal,
];

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum F {
    SetDebugLogging,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetReal,
    GetInteger,
    GetBoolean,
    GetString,
    SetReal,
    SetInteger,
    SetBoolean,
    SetString,
    GetFMUstate,
    SetFMUstate,
    FreeFMUstate,
    SerializedFMUstateSize,
    SerializeFMUstate,
    DeSerializeFMUstate,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    GetRealStatus,
    GetIntegerStatus,
    GetBooleanStatus,
    GetStringStatus,
}

const FUNCTIONS: [F; 30] = [
    F::SetDebugLogging,
    F::SetupExperiment,
    F::EnterInitializationMode,
    F::ExitInitializationMode,
    F::Terminate,
    F::Reset,
    F::GetReal,
    F::GetInteger,
    F::GetBoolean,
    F::GetString,
    F::SetReal,
    F::SetInteger,
    F::SetBoolean,
    F::SetString,
    F::GetFMUstate,
    F::SetFMUstate,
    F::FreeFMUstate,
    F::SerializedFMUstateSize,
    F::SerializeFMUstate,
    F::DeSerializeFMUstate,
    F::GetDirectionalDerivative,
    F::SetRealInputDerivatives,
    F::GetRealOutputDerivatives,
    F::DoStep,
    F::CancelStep,
    F::GetStatus,
    F::GetRealStatus,
    F::GetIntegerStatus,
    F::GetBooleanStatus,
    F::GetStringStatus,
];

/// The functions of FMI 2.0 for Co-Simulation, from the standard (FMI 2.0.4 §2.1.2–§2.1.8, the
/// common ones, and §4.2.1–§4.2.3, the Co-Simulation ones), by their C names.
const STANDARD_FUNCTIONS: [&str; 34] = [
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2SetDebugLogging",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];

/// FMI 2.0 CS: may `f` be called in `s`? (stepInProgress, stepFailed and stepCanceled are
/// unreachable here: fmi2DoStep is synchronous and never returns fmi2Discard.)
fn allowed(f: F, s: State) -> bool {
    use State::*;
    let any_alive = matches!(s, Instantiated | InitializationMode | StepComplete | Terminated | Error);
    match f {
        F::SetDebugLogging | F::Reset => any_alive,
        F::SetupExperiment | F::EnterInitializationMode => s == Instantiated,
        F::ExitInitializationMode => s == InitializationMode,
        F::Terminate | F::DoStep => s == StepComplete,
        F::GetReal | F::GetInteger | F::GetBoolean | F::GetString | F::GetDirectionalDerivative => {
            matches!(s, InitializationMode | StepComplete | Terminated | Error)
        }
        F::SetReal | F::SetInteger | F::SetBoolean | F::SetString | F::SetRealInputDerivatives => {
            matches!(s, Instantiated | InitializationMode | StepComplete)
        }
        F::GetFMUstate
        | F::SetFMUstate
        | F::FreeFMUstate
        | F::SerializedFMUstateSize
        | F::SerializeFMUstate
        | F::DeSerializeFMUstate => any_alive,
        F::GetRealOutputDerivatives => matches!(s, StepComplete | Terminated | Error),
        F::CancelStep => false,
        F::GetStatus | F::GetRealStatus | F::GetIntegerStatus | F::GetBooleanStatus | F::GetStringStatus => {
            matches!(s, StepComplete | Terminated)
        }
    }
}

/// The status an allowed call with these arguments must give.
fn when_allowed(f: F) -> u32 {
    match f {
        // No asynchronous step to report, no integer status kind: "not available".
        F::GetStatus | F::GetIntegerStatus | F::GetStringStatus => DISCARD,
        _ => OK,
    }
}

fn expected(f: F, s: State) -> u32 {
    if s == State::Fatal {
        FATAL
    } else if allowed(f, s) {
        when_allowed(f)
    } else {
        ERROR
    }
}

fn input_of(lib: &Lib) -> &'static str {
    if lib.name == "CranePlant" {
        "tau_MT"
    } else {
        "y_L_target"
    }
}

fn bool_output_of(lib: &Lib) -> &'static str {
    if lib.name == "CranePlant" {
        "end_stop_T"
    } else {
        "saturated_T"
    }
}

/// Calls `f` with valid arguments; returns its status.
fn call(lib: &Lib, c: fmi2Component, f: F) -> u32 {
    let a = &lib.api;
    let vr_out = lib.vr(if lib.name == "CranePlant" { "y_T" } else { "tau_MT" });
    let vr_in = lib.vr(input_of(lib));
    let vr_bool = lib.vr(bool_output_of(lib));
    let mut real = 0.0;
    let mut int = 0;
    let mut boolean = 0;
    let mut string: *const i8 = null();
    let mut size = 0usize;
    unsafe {
        match f {
            F::SetDebugLogging => a.fmi2SetDebugLogging(c, 1, 0, null()),
            F::SetupExperiment => a.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0),
            F::EnterInitializationMode => a.fmi2EnterInitializationMode(c),
            F::ExitInitializationMode => a.fmi2ExitInitializationMode(c),
            F::Terminate => a.fmi2Terminate(c),
            F::Reset => a.fmi2Reset(c),
            F::GetReal => a.fmi2GetReal(c, &vr_out, 1, &mut real),
            F::GetInteger => a.fmi2GetInteger(c, null(), 0, &mut int),
            F::GetBoolean => a.fmi2GetBoolean(c, &vr_bool, 1, &mut boolean),
            F::GetString => a.fmi2GetString(c, null(), 0, &mut string),
            F::SetReal => a.fmi2SetReal(c, &vr_in, 1, &0.5),
            F::SetInteger => a.fmi2SetInteger(c, null(), 0, null()),
            F::SetBoolean => a.fmi2SetBoolean(c, null(), 0, null()),
            F::SetString => a.fmi2SetString(c, null(), 0, null()),
            F::GetFMUstate
            | F::SetFMUstate
            | F::FreeFMUstate
            | F::SerializedFMUstateSize
            | F::SerializeFMUstate
            | F::DeSerializeFMUstate => {
                // The six are allowed in the same states, so the calls that set up the one
                // under test must answer as it does: the sequence answers with its worst
                // status (OK < Warning < Discard < Error < Fatal), and a set-up call that
                // failed where the standard allows it shows as a wrong answer.
                let mut s: fmi2FMUstate = null_mut();
                let got = a.fmi2GetFMUstate(c, &mut s);
                let status = match f {
                    F::GetFMUstate => got,
                    F::SetFMUstate => got.max(a.fmi2SetFMUstate(c, s)),
                    F::FreeFMUstate => {
                        let mut none: fmi2FMUstate = null_mut();
                        got.max(a.fmi2FreeFMUstate(c, &mut none))
                    }
                    F::SerializedFMUstateSize => got.max(a.fmi2SerializedFMUstateSize(c, s, &mut size)),
                    F::SerializeFMUstate => {
                        let sized = a.fmi2SerializedFMUstateSize(c, s, &mut size);
                        let mut buf = vec![0i8; size];
                        got.max(sized).max(a.fmi2SerializeFMUstate(c, s, buf.as_mut_ptr(), size))
                    }
                    _ => {
                        let sized = a.fmi2SerializedFMUstateSize(c, s, &mut size);
                        let mut buf = vec![0i8; size];
                        let serialized = a.fmi2SerializeFMUstate(c, s, buf.as_mut_ptr(), size);
                        let mut d: fmi2FMUstate = null_mut();
                        let st = a.fmi2DeSerializeFMUstate(c, buf.as_ptr(), size, &mut d);
                        let freed = if d.is_null() { st } else { a.fmi2FreeFMUstate(c, &mut d) };
                        got.max(sized).max(serialized).max(st).max(freed)
                    }
                };
                if !s.is_null() {
                    a.fmi2FreeFMUstate(c, &mut s);
                }
                status
            }
            F::GetDirectionalDerivative => a.fmi2GetDirectionalDerivative(c, null(), 0, null(), 0, null(), null_mut()),
            F::SetRealInputDerivatives => a.fmi2SetRealInputDerivatives(c, null(), 0, null(), null()),
            F::GetRealOutputDerivatives => a.fmi2GetRealOutputDerivatives(c, null(), 0, null(), null_mut()),
            F::DoStep => a.fmi2DoStep(c, 0.0, 1e-3, 1),
            F::CancelStep => a.fmi2CancelStep(c),
            F::GetStatus => {
                let mut st = 0;
                a.fmi2GetStatus(c, fmi_sys::fmi2::fmi2StatusKind_fmi2DoStepStatus, &mut st)
            }
            F::GetRealStatus => a.fmi2GetRealStatus(c, fmi_sys::fmi2::fmi2StatusKind_fmi2LastSuccessfulTime, &mut real),
            F::GetIntegerStatus => a.fmi2GetIntegerStatus(c, fmi_sys::fmi2::fmi2StatusKind_fmi2DoStepStatus, &mut int),
            F::GetBooleanStatus => {
                a.fmi2GetBooleanStatus(c, fmi_sys::fmi2::fmi2StatusKind_fmi2Terminated, &mut boolean)
            }
            F::GetStringStatus => {
                a.fmi2GetStringStatus(c, fmi_sys::fmi2::fmi2StatusKind_fmi2PendingStatus, &mut string)
            }
        }
    }
}

/// A fresh instance driven into `s`.
fn instance_in(lib: &Lib, s: State, name: &str) -> fmi2Component {
    let c = lib.instantiate(name);
    let a = &lib.api;
    unsafe {
        match s {
            State::Instantiated => {}
            State::InitializationMode => {
                assert_eq!(lib.setup(c), OK);
                assert_eq!(lib.enter(c), OK);
            }
            State::StepComplete | State::Terminated | State::Error | State::Fatal => {
                assert_eq!(lib.setup(c), OK);
                assert_eq!(lib.enter(c), OK);
                assert_eq!(lib.exit(c), OK);
                match s {
                    State::Terminated => assert_eq!(a.fmi2Terminate(c), OK),
                    State::Error => {
                        assert_eq!(a.fmi2DoStep(c, 0.0, -1.0, 1), ERROR, "a refused step enters the error state")
                    }
                    State::Fatal => {
                        let hook = CString::new("testPanicInNextStep").unwrap();
                        assert_eq!(a.fmi2SetDebugLogging(c, 1, 1, [hook.as_ptr()].as_ptr()), OK);
                        assert_eq!(a.fmi2DoStep(c, 0.0, 1e-3, 1), FATAL, "a panic inside the model is fatal");
                    }
                    _ => {}
                }
            }
        }
    }
    c
}

#[test]
fn every_function_in_every_state_answers_as_the_standard_prescribes() {
    // FUNCTIONS is every function the standard defines, but the four that need no instance in
    // a state (version, platform) or make and end it (instantiate, free; tested apart).
    let covered: std::collections::BTreeSet<String> = FUNCTIONS
        .iter()
        .map(|f| format!("fmi2{f:?}"))
        .chain(["fmi2GetVersion", "fmi2GetTypesPlatform", "fmi2Instantiate", "fmi2FreeInstance"].map(String::from))
        .collect();
    assert_eq!(covered, STANDARD_FUNCTIONS.iter().map(|f| f.to_string()).collect());
    for model in MODELS {
        let packaged = Lib::packaged(model);
        let hooked = Lib::with_test_hooks(model);
        for s in STATES {
            let lib = if s == State::Fatal { &hooked } else { &packaged };
            for f in FUNCTIONS {
                let c = instance_in(lib, s, &format!("{model}-{s:?}-{f:?}"));
                let got = call(lib, c, f);
                assert_eq!(got, expected(f, s), "{model}: {f:?} in {s:?}");
                lib.free(c);
            }
        }
    }
    // Version and platform need no instance and answer in every state.
    for model in MODELS {
        let lib = Lib::packaged(model);
        unsafe {
            assert_eq!(std::ffi::CStr::from_ptr(lib.api.fmi2GetVersion()).to_str().unwrap(), "2.0");
            assert_eq!(std::ffi::CStr::from_ptr(lib.api.fmi2GetTypesPlatform()).to_str().unwrap(), "default");
        }
    }
}

#[test]
fn the_packaged_fmus_have_no_test_hook() {
    for model in MODELS {
        let lib = Lib::packaged(model);
        let c = lib.ready("no-hook");
        let hook = CString::new("testPanicInNextStep").unwrap();
        unsafe {
            assert_eq!(lib.api.fmi2SetDebugLogging(c, 1, 1, [hook.as_ptr()].as_ptr()), ERROR, "unknown category");
        }
        lib.free(c);
    }
}

#[test]
fn after_fatal_only_free_works_and_the_host_survives() {
    for model in MODELS {
        let lib = Lib::with_test_hooks(model);
        let c = instance_in(&lib, State::Fatal, "fatal");
        assert_eq!(lib.step(c, 0.0, 1e-3), FATAL);
        assert_eq!(unsafe { lib.api.fmi2Reset(c) }, FATAL);
        lib.free(c);
        // The library is still usable for new instances.
        let c = lib.ready("after-fatal");
        assert_eq!(lib.step(c, 0.0, 1e-3), OK);
        lib.free(c);
    }
}

#[test]
fn capabilities_declared_false_are_refused_with_arguments() {
    for model in MODELS {
        let lib = Lib::packaged(model);
        let c = lib.ready("caps");
        let vr = lib.vr(input_of(&lib));
        let order = 1;
        let mut out = 0.0;
        unsafe {
            assert_eq!(lib.api.fmi2SetRealInputDerivatives(c, &vr, 1, &order, &1.0), ERROR);
            lib.restart(c);
            assert_eq!(lib.api.fmi2GetRealOutputDerivatives(c, &vr, 1, &order, &mut out), ERROR);
            lib.restart(c);
            assert_eq!(lib.api.fmi2GetDirectionalDerivative(c, &vr, 1, &vr, 1, &1.0, &mut out), ERROR);
        }
        lib.free(c);
    }
}

#[test]
fn bad_instantiation_gives_null() {
    for model in MODELS {
        let lib = Lib::packaged(model);
        let name = CString::new("x").unwrap();
        let blank = CString::new(" ").unwrap();
        let wrong = CString::new("{00000000-0000-0000-0000-000000000000}").unwrap();
        let cs = fmi_sys::fmi2::fmi2Type_fmi2CoSimulation;
        let me = fmi_sys::fmi2::fmi2Type_fmi2ModelExchange;
        let cb = Some(lib.callbacks());
        let no_logger = fmi_sys::fmi2::fmi2CallbackFunctions { logger: None, ..*lib.callbacks() };
        assert!(lib.instantiate_with(Some(&name), cs, Some(&wrong), cb).is_null(), "wrong GUID");
        assert!(lib.instantiate_with(Some(&blank), cs, Some(&lib.guid), cb).is_null(), "blank name");
        assert!(lib.instantiate_with(None, cs, Some(&lib.guid), cb).is_null(), "NULL name");
        // The plant has Model Exchange beside Co-Simulation, the controller not; neither
        // knows another fmuType.
        let me_instance = lib.instantiate_with(Some(&name), me, Some(&lib.guid), cb);
        assert_eq!(me_instance.is_null(), model == "CraneController", "{model}: Model Exchange");
        if !me_instance.is_null() {
            lib.free(me_instance);
        }
        assert!(lib.instantiate_with(Some(&name), 7, Some(&lib.guid), cb).is_null(), "fmuType 7");
        assert!(lib.instantiate_with(Some(&name), cs, None, cb).is_null(), "NULL GUID");
        assert!(lib.instantiate_with(Some(&name), cs, Some(&lib.guid), None).is_null(), "NULL callbacks");
        assert!(lib.instantiate_with(Some(&name), cs, Some(&lib.guid), Some(&no_logger)).is_null(), "NULL logger");
    }
}

#[test]
fn null_and_unknown_arguments_are_errors_and_reset_recovers() {
    for model in MODELS {
        let lib = Lib::packaged(model);
        let a = &lib.api;
        unsafe {
            assert_eq!(a.fmi2DoStep(null_mut(), 0.0, 1e-3, 1), ERROR);
            assert_eq!(a.fmi2Reset(null_mut()), ERROR);
            a.fmi2FreeInstance(null_mut());
            let c = lib.ready("args");
            let mut x = 0.0;
            assert_eq!(a.fmi2GetReal(c, null(), 1, &mut x), ERROR, "NULL vr");
            lib.restart(c);
            assert_eq!(a.fmi2GetReal(c, &9999, 1, &mut x), ERROR, "unknown vr");
            lib.restart(c);
            let vr_bool = lib.vr(bool_output_of(&lib));
            assert_eq!(a.fmi2GetReal(c, &vr_bool, 1, &mut x), ERROR, "a Boolean read as Real");
            lib.restart(c);
            let input = input_of(&lib);
            assert_eq!(lib.set_real(c, &[input], &[f64::NAN]), ERROR, "NaN input");
            assert_eq!(lib.set_real(c, &[input], &[f64::INFINITY]), ERROR, "Inf input");
            assert_eq!(lib.step(c, 0.0, 1e-3), ERROR, "after fmi2Error no step");
            assert_eq!(a.fmi2Reset(c), OK, "reset makes it usable again");
            lib.start(c);
            assert_eq!(lib.step(c, 0.0, 1e-3), OK);
            assert_eq!(lib.step(c, 0.5, 1e-3), ERROR, "a gap in time");
            lib.reset(c);
            // Parameters out of their declared range, refused at the point of entry.
            let (mass, rope) = ("m_T", if model == "CranePlant" { "l_R0" } else { "l_R0_min" });
            assert_eq!(lib.set_real(c, &[mass], &[-5.0]), ERROR, "negative mass");
            lib.reset(c);
            assert_eq!(lib.set_real(c, &[rope], &[0.0]), ERROR, "zero rope length");
            lib.reset(c);
            // A fixed parameter after initialisation.
            lib.start(c);
            assert_eq!(lib.set_real(c, &[mass], &[1000.0]), ERROR, "fixed parameter in stepComplete");
            // Stepping past a declared stop time.
            lib.reset(c);
            assert_eq!(a.fmi2SetupExperiment(c, 0, 0.0, 0.0, 1, 0.01), OK);
            assert_eq!(lib.enter(c), OK);
            assert_eq!(lib.exit(c), OK);
            assert_eq!(lib.step(c, 0.0, 0.01), OK);
            assert_eq!(lib.step(c, 0.01, 0.001), ERROR, "past stopTime");
            lib.free(c);
        }
    }
}

#[test]
fn reset_restores_every_start_value() {
    for model in MODELS {
        let lib = Lib::packaged(model);
        let c = lib.ready("reset");
        let input = input_of(&lib);
        let (status, before) = lib.get_real(c, &[input, "m_T", "s_L"]);
        assert_eq!(status, OK);
        assert_eq!(lib.set_real(c, &[input], &[0.25]), OK);
        for k in 0..50 {
            assert_eq!(lib.step(c, k as f64 * 1e-3, 1e-3), OK);
        }
        unsafe { assert_eq!(lib.api.fmi2Reset(c), OK) };
        assert_eq!(lib.set_real(c, &["m_T"], &[2000.0]), OK);
        unsafe { assert_eq!(lib.api.fmi2Reset(c), OK) };
        assert_eq!(lib.setup(c), OK);
        assert_eq!(lib.enter(c), OK);
        let (status, after) = lib.get_real(c, &[input, "m_T", "s_L"]);
        assert_eq!(status, OK);
        assert_eq!(before, after);
        lib.free(c);
    }
}

/// Runs `n` 1 ms steps with a fixed input profile and returns the named outputs.
fn run(lib: &Lib, c: fmi2Component, t0: f64, n: usize, outputs: &[&str]) -> Vec<f64> {
    let input = input_of(lib);
    for k in 0..n {
        let t = t0 + k as f64 * 1e-3;
        assert_eq!(
            lib.set_real(c, &[input], &[if lib.name == "CranePlant" { 3.0 * (t * 2.0).sin() } else { 1.0 }]),
            OK
        );
        assert_eq!(lib.step(c, t, 1e-3), OK);
    }
    lib.get_real(c, outputs).1
}

fn outputs_of(lib: &Lib) -> Vec<&'static str> {
    if lib.name == "CranePlant" {
        crane_interface::MEASUREMENTS.iter().map(|s| s.name).collect()
    } else {
        vec!["tau_MT", "tau_MC", "y_L_ref", "F_FT_hat", "F_FC_hat"]
    }
}

#[test]
fn fmu_state_rollback_and_deserialisation_continue_bit_identically_and_bad_bytes_are_refused() {
    for model in MODELS {
        let lib = Lib::packaged(model);
        let a = &lib.api;
        let outs = outputs_of(&lib);
        let c = lib.ready("state");
        run(&lib, c, 0.0, 300, &outs);
        let mut s: fmi2FMUstate = null_mut();
        unsafe {
            assert_eq!(a.fmi2GetFMUstate(c, &mut s), OK);
            let mut size = 0;
            assert_eq!(a.fmi2SerializedFMUstateSize(c, s, &mut size), OK);
            let mut bytes = vec![0i8; size];
            assert_eq!(a.fmi2SerializeFMUstate(c, s, bytes.as_mut_ptr(), size), OK);
            let reference = run(&lib, c, 0.3, 300, &outs);
            assert_eq!(a.fmi2SetFMUstate(c, s), OK);
            let again = run(&lib, c, 0.3, 300, &outs);
            assert_eq!(
                reference.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                again.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
            );

            let fresh = lib.ready("fresh");
            let mut d: fmi2FMUstate = null_mut();
            assert_eq!(a.fmi2DeSerializeFMUstate(fresh, bytes.as_ptr(), size, &mut d), OK);
            assert_eq!(a.fmi2SetFMUstate(fresh, d), OK);
            let continued = run(&lib, fresh, 0.3, 300, &outs);
            assert_eq!(
                reference.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                continued.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
            );

            // Truncated, corrupted, empty, foreign: refused, never a crash.
            let mut bad: fmi2FMUstate = null_mut();
            for n in [0, 1, 8, size / 2, size - 1] {
                lib.reset(fresh);
                assert_eq!(
                    a.fmi2DeSerializeFMUstate(fresh, bytes.as_ptr(), n, &mut bad),
                    ERROR,
                    "{model}: truncated to {n}"
                );
                assert!(bad.is_null());
            }
            for i in (0..size).step_by((size / 64).max(1)) {
                lib.reset(fresh);
                let mut corrupt = bytes.clone();
                corrupt[i] ^= 0x41;
                assert_eq!(
                    a.fmi2DeSerializeFMUstate(fresh, corrupt.as_ptr(), size, &mut bad),
                    ERROR,
                    "{model}: byte {i}"
                );
            }
            let other = Lib::packaged(if model == "CranePlant" { "CraneController" } else { "CranePlant" });
            let oc = other.ready("other");
            let mut os: fmi2FMUstate = null_mut();
            assert_eq!(other.api.fmi2GetFMUstate(oc, &mut os), OK);
            let mut osize = 0;
            assert_eq!(other.api.fmi2SerializedFMUstateSize(oc, os, &mut osize), OK);
            let mut obytes = vec![0i8; osize];
            assert_eq!(other.api.fmi2SerializeFMUstate(oc, os, obytes.as_mut_ptr(), osize), OK);
            lib.reset(fresh);
            assert_eq!(
                a.fmi2DeSerializeFMUstate(fresh, obytes.as_ptr(), osize, &mut bad),
                ERROR,
                "another model's state"
            );
            assert_eq!(other.api.fmi2FreeFMUstate(oc, &mut os), OK);
            other.free(oc);

            assert_eq!(a.fmi2FreeFMUstate(c, &mut s), OK);
            assert_eq!(a.fmi2FreeFMUstate(fresh, &mut d), OK);
            lib.free(c);
            lib.free(fresh);
        }
    }
}

#[test]
fn thirty_two_instances_on_eight_threads_equal_serial_runs() {
    for model in MODELS {
        let lib = Lib::packaged(model);
        let outs = outputs_of(&lib);
        let serial: Vec<Vec<f64>> = (0..32)
            .map(|i| {
                let c = lib.ready(&format!("serial-{i}"));
                // Refused after initialisation (a fixed parameter): the error path, then a reset.
                assert_eq!(lib.set_real(c, &["m_T"], &[0.0]), ERROR);
                lib.reset(c);
                assert_eq!(lib.set_real(c, &["m_T"], &[1000.0 + 50.0 * i as f64]), OK);
                lib.start(c);
                let r = run(&lib, c, 0.0, 400, &outs);
                lib.free(c);
                r
            })
            .collect();
        let parallel: Vec<Vec<f64>> = std::thread::scope(|scope| {
            let handles: Vec<_> = (0..8)
                .map(|t| {
                    let lib = &lib;
                    let outs = &outs;
                    scope.spawn(move || {
                        (0..4)
                            .map(|j| {
                                let i = 4 * t + j;
                                let c = lib.instantiate(&format!("parallel-{i}"));
                                assert_eq!(lib.set_real(c, &["m_T"], &[1000.0 + 50.0 * i as f64]), OK);
                                lib.start(c);
                                let r = run(lib, c, 0.0, 400, outs);
                                lib.free(c);
                                (i, r)
                            })
                            .collect::<Vec<_>>()
                    })
                })
                .collect();
            let mut all: Vec<(usize, Vec<f64>)> = handles.into_iter().flat_map(|h| h.join().unwrap()).collect();
            all.sort_by_key(|(i, _)| *i);
            all.into_iter().map(|(_, r)| r).collect()
        });
        for (i, (a, b)) in serial.iter().zip(&parallel).enumerate() {
            assert_eq!(
                a.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                b.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                "{model} instance {i}"
            );
        }
        assert_ne!(serial[0], serial[31], "the instances differ by their parameters");
    }
}

#[test]
fn ten_thousand_lifecycles_keep_memory_flat() {
    // Resident memory is the process's: measured in a child process where no other test
    // allocates at the same time.
    if !fmu_tests::isolate::in_child("ten_thousand_lifecycles_keep_memory_flat", std::time::Duration::from_secs(300)) {
        return;
    }
    for model in MODELS {
        let lib = Lib::packaged(model);
        // A master that keeps one instance while it creates and frees others: the controller
        // then reuses that instance's certified design instead of designing 11 000 times.
        let keeper = lib.ready("keeper");
        let cycle = |i: usize| {
            let c = lib.ready("cycle");
            assert_eq!(lib.step(c, 0.0, 1e-3), OK);
            let mut s: fmi2FMUstate = null_mut();
            unsafe {
                assert_eq!(lib.api.fmi2GetFMUstate(c, &mut s), OK);
                assert_eq!(lib.api.fmi2FreeFMUstate(c, &mut s), OK);
            }
            lib.free(c);
            i
        };
        let n = 10_000;
        for i in 0..n / 10 {
            cycle(i);
        }
        let before = resident_kib();
        for i in 0..n {
            cycle(i);
        }
        let after = resident_kib();
        println!("{model}: resident {before} KiB before, {after} KiB after {n} more cycles");
        assert!(after <= before + 1024, "{model}: memory grew from {before} to {after} KiB over {n} cycles");
        lib.free(keeper);
    }
}

// Random call sequences against the standard's state machine: no crash, every answer legal.
#[derive(Clone, Copy, Debug)]
enum Op {
    Call(usize),
    /// A bad argument to an allowed-or-not function: must never be OK where the standard
    /// needs an error.
    BadStep,
    NanInput,
}

fn op() -> impl Strategy<Value = Op> {
    prop_oneof![
        8 => (0..FUNCTIONS.len()).prop_map(Op::Call),
        1 => Just(Op::BadStep),
        1 => Just(Op::NanInput),
    ]
}

/// The state after a call that returned `status`.
fn next_state(f: F, s: State, status: u32) -> State {
    if status == ERROR {
        return State::Error;
    }
    if status == FATAL {
        return State::Fatal;
    }
    match (f, s) {
        (F::EnterInitializationMode, State::Instantiated) => State::InitializationMode,
        (F::ExitInitializationMode, State::InitializationMode) => State::StepComplete,
        (F::Terminate, State::StepComplete) => State::Terminated,
        (F::Reset, _) => State::Instantiated,
        // Restoring a state saved in this very state returns to it (the calls save and
        // restore in the current state).
        _ => s,
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, .. ProptestConfig::default() })]
    #[test]
    fn random_call_sequences_give_legal_answers(ops in proptest::collection::vec(op(), 1..40), which in 0usize..2) {
        let lib = Lib::packaged(MODELS[which]);
        let c = lib.instantiate("random");
        let mut state = State::Instantiated;
        let mut time = 0.0;
        for op in ops {
            match op {
                Op::Call(i) => {
                    let f = FUNCTIONS[i];
                    let status = if f == F::DoStep {
                        if state == State::StepComplete {
                            let s = lib.step(c, time, 1e-3);
                            if s == OK { time += 1e-3; }
                            s
                        } else {
                            lib.step(c, time, 1e-3)
                        }
                    } else {
                        call(&lib, c, f)
                    };
                    prop_assert_eq!(status, expected(f, state), "{:?} in {:?}", f, state);
                    if f == F::Reset || (f == F::SetupExperiment && status == OK) { time = 0.0; }
                    state = next_state(f, state, status);
                }
                Op::BadStep => {
                    let status = lib.step(c, time, -1.0);
                    prop_assert_eq!(status, ERROR);
                    state = State::Error;
                }
                Op::NanInput => {
                    let status = lib.set_real(c, &[input_of(&lib)], &[f64::NAN]);
                    prop_assert_eq!(status, ERROR);
                    state = State::Error;
                }
            }
        }
        lib.free(c);
    }
}
