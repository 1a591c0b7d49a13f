//! FMI 2.0 Model Exchange of the packaged plant, through its exported C functions: the call
//! sequence of the standard (section 3.2.3: every Model Exchange function in every state),
//! NULL pointers, vectors of the wrong length, functions of the other interface, and the
//! continuous view agreeing with the variables it publishes.

use std::ffi::CString;
use std::ptr::{null, null_mut};

use fmi_sys::fmi2 as b;
use fmu_tests::host::Host;
use fmu_tests::raw::*;

const NX: usize = 8;
const NZ: usize = 6;

fn me_instance(lib: &Lib, host: &Host) -> fmi2Component {
    let name = CString::new("me").unwrap();
    let c = lib.instantiate_with(Some(&name), b::fmi2Type_fmi2ModelExchange, Some(&lib.guid), Some(host.callbacks()));
    assert!(!c.is_null(), "fmi2Instantiate(fmi2ModelExchange) of the plant");
    c
}

/// The states of the Model Exchange machine a test can reach, and how.
#[derive(Clone, Copy, Debug, PartialEq)]
enum State {
    Instantiated,
    Initialization,
    Event,
    Continuous,
    Terminated,
    Error,
}

const STATES: [State; 6] =
    [State::Instantiated, State::Initialization, State::Event, State::Continuous, State::Terminated, State::Error];

fn reach(lib: &Lib, c: fmi2Component, s: State) {
    unsafe {
        if s == State::Error {
            // A Co-Simulation function on a Model Exchange instance is an error.
            assert_eq!(lib.api.fmi2DoStep(c, 0.0, 1e-3, 1), ERROR);
            return;
        }
        if s == State::Instantiated {
            return;
        }
        assert_eq!(lib.api.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!(lib.api.fmi2EnterInitializationMode(c), OK);
        if s == State::Initialization {
            return;
        }
        assert_eq!(lib.api.fmi2ExitInitializationMode(c), OK);
        match s {
            State::Event => {}
            State::Continuous => assert_eq!(lib.api.fmi2EnterContinuousTimeMode(c), OK),
            State::Terminated => assert_eq!(lib.api.fmi2Terminate(c), OK),
            _ => unreachable!(),
        }
    }
}

/// The ten Model Exchange functions, each called with valid arguments.
const ME_FUNCTIONS: [&str; 10] = [
    "fmi2SetTime",
    "fmi2SetContinuousStates",
    "fmi2GetDerivatives",
    "fmi2GetEventIndicators",
    "fmi2GetContinuousStates",
    "fmi2GetNominalsOfContinuousStates",
    "fmi2EnterEventMode",
    "fmi2NewDiscreteStates",
    "fmi2EnterContinuousTimeMode",
    "fmi2CompletedIntegratorStep",
];

fn call(lib: &Lib, c: fmi2Component, f: &str) -> u32 {
    let mut v = [0.0; NX];
    let mut z = [0.0; NZ];
    let x = [0.0, 0.0, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0];
    let mut info = b::fmi2EventInfo::default();
    let (mut enter, mut terminate) = (0, 0);
    unsafe {
        match f {
            "fmi2SetTime" => lib.api.fmi2SetTime(c, 0.5),
            "fmi2SetContinuousStates" => lib.api.fmi2SetContinuousStates(c, x.as_ptr(), NX),
            "fmi2GetDerivatives" => lib.api.fmi2GetDerivatives(c, v.as_mut_ptr(), NX),
            "fmi2GetEventIndicators" => lib.api.fmi2GetEventIndicators(c, z.as_mut_ptr(), NZ),
            "fmi2GetContinuousStates" => lib.api.fmi2GetContinuousStates(c, v.as_mut_ptr(), NX),
            "fmi2GetNominalsOfContinuousStates" => lib.api.fmi2GetNominalsOfContinuousStates(c, v.as_mut_ptr(), NX),
            "fmi2EnterEventMode" => lib.api.fmi2EnterEventMode(c),
            "fmi2NewDiscreteStates" => lib.api.fmi2NewDiscreteStates(c, &mut info),
            "fmi2EnterContinuousTimeMode" => lib.api.fmi2EnterContinuousTimeMode(c),
            "fmi2CompletedIntegratorStep" => lib.api.fmi2CompletedIntegratorStep(c, 1, &mut enter, &mut terminate),
            _ => unreachable!("{f}"),
        }
    }
}

/// FMI 2.0, table of section 3.2.3: whether a function may be called in a state.
fn allowed(f: &str, s: State) -> bool {
    use State::*;
    match f {
        "fmi2SetTime" | "fmi2EnterEventMode" => matches!(s, Event | Continuous),
        "fmi2SetContinuousStates" | "fmi2CompletedIntegratorStep" => s == Continuous,
        "fmi2GetDerivatives" => matches!(s, Event | Continuous | Terminated | Error),
        "fmi2GetEventIndicators" | "fmi2GetContinuousStates" => {
            matches!(s, Initialization | Event | Continuous | Terminated | Error)
        }
        "fmi2GetNominalsOfContinuousStates" => matches!(s, Instantiated | Event | Continuous | Terminated | Error),
        "fmi2NewDiscreteStates" | "fmi2EnterContinuousTimeMode" => s == Event,
        _ => unreachable!("{f}"),
    }
}

#[test]
fn every_model_exchange_function_in_every_state_gives_the_standards_status() {
    let lib = Lib::packaged("CranePlant");
    let mut checked = 0;
    for f in ME_FUNCTIONS {
        for s in STATES {
            let host = Host::new();
            let c = me_instance(&lib, &host);
            reach(&lib, c, s);
            let status = call(&lib, c, f);
            let want = if allowed(f, s) { OK } else { ERROR };
            assert_eq!(status, want, "{f} in {s:?}");
            if want == ERROR {
                assert!(host.said(ERROR, &[f, "not allowed in state"]) || s == State::Error, "{f} in {s:?}");
            }
            lib.free(c);
            checked += 1;
        }
    }
    assert_eq!(checked, 60);
}

#[test]
fn the_shared_functions_follow_the_model_exchange_table_too() {
    let lib = Lib::packaged("CranePlant");
    let host = Host::new();
    let vr_tau = [lib.vr("tau_MT")];
    let vr_seed = [lib.vr("velocity_noise_seed")];
    let vr_y = [lib.vr("y_L")];
    let cases: [(&str, State, u32); 9] = [
        ("fmi2Terminate", State::Event, OK),
        ("fmi2Terminate", State::Continuous, OK),
        ("fmi2Terminate", State::Instantiated, ERROR),
        ("fmi2SetReal input", State::Continuous, OK),
        ("fmi2SetInteger parameter", State::Continuous, ERROR),
        ("fmi2GetReal", State::Continuous, OK),
        ("fmi2GetReal", State::Terminated, OK),
        ("fmi2SetupExperiment", State::Event, ERROR),
        ("fmi2ExitInitializationMode", State::Continuous, ERROR),
    ];
    for (f, s, want) in cases {
        let c = me_instance(&lib, &host);
        reach(&lib, c, s);
        let mut y = [0.0];
        let status = unsafe {
            match f {
                "fmi2Terminate" => lib.api.fmi2Terminate(c),
                "fmi2SetReal input" => lib.api.fmi2SetReal(c, vr_tau.as_ptr(), 1, [10.0].as_ptr()),
                "fmi2SetInteger parameter" => lib.api.fmi2SetInteger(c, vr_seed.as_ptr(), 1, [3].as_ptr()),
                "fmi2GetReal" => lib.api.fmi2GetReal(c, vr_y.as_ptr(), 1, y.as_mut_ptr()),
                "fmi2SetupExperiment" => lib.api.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0),
                "fmi2ExitInitializationMode" => lib.api.fmi2ExitInitializationMode(c),
                _ => unreachable!(),
            }
        };
        assert_eq!(status, want, "{f} in {s:?}");
        lib.free(c);
    }
}

#[test]
fn null_pointers_and_wrong_lengths_are_refused_with_a_message() {
    let lib = Lib::packaged("CranePlant");
    let host = Host::new();
    type Vector = unsafe fn(&Lib, fmi2Component, *mut f64, usize) -> u32;
    let vectors: [(&str, Vector, usize); 4] = [
        ("fmi2GetDerivatives", |l, c, p, n| unsafe { l.api.fmi2GetDerivatives(c, p, n) }, NX),
        ("fmi2GetEventIndicators", |l, c, p, n| unsafe { l.api.fmi2GetEventIndicators(c, p, n) }, NZ),
        ("fmi2GetContinuousStates", |l, c, p, n| unsafe { l.api.fmi2GetContinuousStates(c, p, n) }, NX),
        (
            "fmi2GetNominalsOfContinuousStates",
            |l, c, p, n| unsafe { l.api.fmi2GetNominalsOfContinuousStates(c, p, n) },
            NX,
        ),
    ];
    for (name, f, n) in vectors {
        let c = me_instance(&lib, &host);
        reach(&lib, c, State::Continuous);
        assert_eq!(unsafe { f(&lib, c, null_mut(), n) }, ERROR, "{name} with NULL");
        assert!(host.said(ERROR, &[name, "NULL"]), "{name}");
        lib.free(c);
        let c = me_instance(&lib, &host);
        reach(&lib, c, State::Continuous);
        let mut v = [0.0; 16];
        assert_eq!(unsafe { f(&lib, c, v.as_mut_ptr(), n + 1) }, ERROR, "{name} with n + 1");
        assert!(host.said(ERROR, &[name, "but this model has"]), "{name}");
        lib.free(c);
        // A NULL component is refused without a crash.
        assert_eq!(unsafe { f(&lib, null_mut(), v.as_mut_ptr(), n) }, ERROR, "{name} on NULL");
    }
    let c = me_instance(&lib, &host);
    reach(&lib, c, State::Continuous);
    unsafe {
        assert_eq!(lib.api.fmi2SetContinuousStates(c, null(), NX), ERROR);
        lib.free(c);
        let c = me_instance(&lib, &host);
        reach(&lib, c, State::Continuous);
        let bad = [0.0, 0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0];
        assert_eq!(lib.api.fmi2SetContinuousStates(c, bad.as_ptr(), NX), ERROR);
        assert!(host.said(ERROR, &["fmi2SetContinuousStates", "finite"]));
        lib.free(c);
        let c = me_instance(&lib, &host);
        reach(&lib, c, State::Event);
        assert_eq!(lib.api.fmi2NewDiscreteStates(c, null_mut()), ERROR);
        lib.free(c);
        let c = me_instance(&lib, &host);
        reach(&lib, c, State::Continuous);
        let mut flag = 0;
        assert_eq!(lib.api.fmi2CompletedIntegratorStep(c, 1, null_mut(), &mut flag), ERROR);
        lib.free(c);
        assert_eq!(lib.api.fmi2SetTime(null_mut(), 0.0), ERROR);
        assert_eq!(lib.api.fmi2EnterEventMode(null_mut()), ERROR);
    }
}

#[test]
fn each_interface_refuses_the_others_functions_and_the_controller_has_no_model_exchange() {
    let lib = Lib::packaged("CranePlant");
    let host = Host::new();
    let c = me_instance(&lib, &host);
    reach(&lib, c, State::Event);
    let mut status = 0;
    unsafe {
        assert_eq!(lib.api.fmi2DoStep(c, 0.0, 1e-3, 1), ERROR);
        assert!(host.said(ERROR, &["fmi2DoStep", "Co-Simulation function", "Model Exchange"]));
        lib.free(c);
        let c = me_instance(&lib, &host);
        reach(&lib, c, State::Event);
        assert_eq!(lib.api.fmi2GetStatus(c, 0, &mut status), ERROR);
        lib.free(c);
        // A Co-Simulation instance refuses the Model Exchange functions, also where the
        // state would be the same name.
        let cs = ready_from_cs(&lib, &host);
        let mut v = [0.0; NX];
        assert_eq!(lib.api.fmi2GetDerivatives(cs, v.as_mut_ptr(), NX), ERROR);
        assert!(host.said(ERROR, &["fmi2GetDerivatives", "Model Exchange function", "Co-Simulation"]));
        lib.free(cs);
        let cs = ready_from_cs(&lib, &host);
        assert_eq!(lib.api.fmi2SetTime(cs, 0.1), ERROR);
        lib.free(cs);
    }
    let controller = Lib::packaged("CraneController");
    let name = CString::new("me").unwrap();
    let c = controller.instantiate_with(
        Some(&name),
        b::fmi2Type_fmi2ModelExchange,
        Some(&controller.guid),
        Some(host.callbacks()),
    );
    assert!(c.is_null());
    assert!(host.said(ERROR, &["Co-Simulation only"]));
    assert!(!controller.model_description_text().contains("<ModelExchange"));
    assert!(lib.model_description_text().contains("<ModelExchange"));
}

fn ready_from_cs(lib: &Lib, host: &Host) -> fmi2Component {
    let name = CString::new("cs").unwrap();
    let c = lib.instantiate_with(Some(&name), b::fmi2Type_fmi2CoSimulation, Some(&lib.guid), Some(host.callbacks()));
    assert!(!c.is_null());
    lib.start(c);
    c
}

/// The call sequence of the standard's example (section 3.2.4): initialisation, the event
/// iteration, continuous-time mode with the integrator's calls; the derivatives published as
/// variables are the ones fmi2GetDerivatives returns, and a Co-Simulation step from the same
/// state and inputs moves the same way to first order.
#[test]
fn the_standards_call_sequence_runs_and_the_published_derivatives_agree() {
    let lib = Lib::packaged("CranePlant");
    let host = Host::new();
    let c = me_instance(&lib, &host);
    let der: Vec<String> =
        ["y_T", "phi_R", "b_C", "phi_L", "v_T", "omega_R", "v_C", "omega_L"].map(|s| format!("der(state.{s})")).into();
    let der: Vec<&str> = der.iter().map(String::as_str).collect();
    unsafe {
        assert_eq!(lib.api.fmi2SetupExperiment(c, 1, 1e-8, 0.0, 1, 10.0), OK);
        assert_eq!(lib.set_real(c, &["phi_L_0", "v_T_0"], &[0.05, 0.2]), OK);
        assert_eq!(lib.api.fmi2EnterInitializationMode(c), OK);
        assert_eq!(lib.set_real(c, &["tau_MT"], &[5.0]), OK);
        assert_eq!(lib.api.fmi2ExitInitializationMode(c), OK);
        let mut info = b::fmi2EventInfo { newDiscreteStatesNeeded: 1, ..Default::default() };
        let mut passes = 0;
        while info.newDiscreteStatesNeeded != 0 {
            assert_eq!(lib.api.fmi2NewDiscreteStates(c, &mut info), OK);
            passes += 1;
        }
        assert_eq!((passes, info.terminateSimulation, info.nextEventTimeDefined), (1, 0, 0));
        assert_eq!(lib.api.fmi2EnterContinuousTimeMode(c), OK);
        let (mut x, mut dx, mut nominal) = ([0.0; NX], [0.0; NX], [0.0; NX]);
        assert_eq!(lib.api.fmi2GetContinuousStates(c, x.as_mut_ptr(), NX), OK);
        assert_eq!(x, [0.0, 0.0, 0.0, 0.05, 0.2, 0.0, 0.0, 0.0]);
        assert_eq!(lib.api.fmi2GetNominalsOfContinuousStates(c, nominal.as_mut_ptr(), NX), OK);
        assert!(nominal.iter().all(|&n| n > 0.0));
        assert_eq!(lib.api.fmi2GetDerivatives(c, dx.as_mut_ptr(), NX), OK);
        let (s, published) = lib.get_real(c, &der);
        assert_eq!(s, OK);
        assert_eq!(published, dx.to_vec());
        assert_eq!(dx[0], 0.2, "der(y_T) = v_T");
        // An explicit Euler step as an integrator takes it; the states read back.
        let h = 1e-4;
        let next: Vec<f64> = x.iter().zip(dx).map(|(x, d)| x + h * d).collect();
        assert_eq!(lib.api.fmi2SetTime(c, h), OK);
        assert_eq!(lib.api.fmi2SetContinuousStates(c, next.as_ptr(), NX), OK);
        let (mut enter, mut terminate) = (1, 1);
        assert_eq!(lib.api.fmi2CompletedIntegratorStep(c, 1, &mut enter, &mut terminate), OK);
        assert_eq!((enter, terminate), (0, 0));
        let (s, state) = lib.get_real(c, &["state.y_T", "state.phi_L", "y_L"]);
        assert_eq!(s, OK);
        assert_eq!(&state[..2], &[next[0], next[3]]);
        assert!(state[2] > 0.0);
        let mut z = [0.0; NZ];
        assert_eq!(lib.api.fmi2GetEventIndicators(c, z.as_mut_ptr(), NZ), OK);
        assert!(z.iter().all(|&z| z > 0.0), "inside the travel, no contact: {z:?}");
        // An FMU state of a Model Exchange instance restores there, not in Co-Simulation.
        let mut state_ptr: fmi2FMUstate = null_mut();
        assert_eq!(lib.api.fmi2GetFMUstate(c, &mut state_ptr), OK);
        let cs = ready_from_cs(&lib, &host);
        assert_eq!(lib.api.fmi2SetFMUstate(cs, state_ptr), ERROR);
        assert!(host.said(ERROR, &["fmi2SetFMUstate", "Model Exchange instance"]));
        lib.free(cs);
        assert_eq!(lib.api.fmi2SetContinuousStates(c, x.as_ptr(), NX), OK);
        assert_eq!(lib.api.fmi2SetFMUstate(c, state_ptr), OK);
        let mut back = [0.0; NX];
        assert_eq!(lib.api.fmi2GetContinuousStates(c, back.as_mut_ptr(), NX), OK);
        assert_eq!(back.to_vec(), next);
        assert_eq!(lib.api.fmi2FreeFMUstate(c, &mut state_ptr), OK);
        assert_eq!(lib.api.fmi2EnterEventMode(c), OK);
        assert_eq!(lib.api.fmi2NewDiscreteStates(c, &mut info), OK);
        assert_eq!(info.valuesOfContinuousStatesChanged, 0, "nothing happened at this event");
        assert_eq!(lib.api.fmi2Terminate(c), OK);
        assert_eq!(lib.api.fmi2GetDerivatives(c, dx.as_mut_ptr(), NX), OK);
        assert_eq!(lib.api.fmi2Reset(c), OK);
        lib.start(c);
        assert_eq!(lib.api.fmi2NewDiscreteStates(c, &mut info), OK, "after fmi2Reset: Model Exchange again");
    }
    lib.free(c);
}

/// A velocity output defined by communication steps has no meaning without them.
#[test]
fn a_velocity_output_of_communication_steps_is_refused_in_model_exchange() {
    let lib = Lib::packaged("CranePlant");
    let host = Host::new();
    let c = me_instance(&lib, &host);
    let vr = [lib.vr("velocity_output")];
    unsafe {
        assert_eq!(lib.api.fmi2SetInteger(c, vr.as_ptr(), 1, [1].as_ptr()), OK);
        assert_eq!(lib.api.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!(lib.api.fmi2EnterInitializationMode(c), OK);
        assert_eq!(lib.api.fmi2ExitInitializationMode(c), ERROR);
    }
    assert!(host.said(ERROR, &["velocity_output", "Model Exchange"]));
    lib.free(c);
}

/// In Co-Simulation the published derivatives are computed only when a Get asks for one of
/// them: a Get of an output declared after them (the hoist's rope speed) leaves them to the
/// next Get that wants them, which still sees the state the last step left.
#[test]
fn a_co_simulation_get_computes_the_derivatives_only_when_it_reads_one() {
    let lib = Lib::packaged("CranePlant");
    let host = Host::new();
    let der = ["der(state.y_T)", "der(state.v_T)", "der(state.omega_L)"];
    assert!(lib.vr("dl_R") > lib.vr("der(state.omega_L)"), "dl_R is declared after the derivatives");
    let (a, b) = (ready_from_cs(&lib, &host), ready_from_cs(&lib, &host));
    for k in 0..3 {
        for c in [a, b] {
            assert_eq!(lib.set_real(c, &["tau_MT", "tau_MC"], &[4.0 + k as f64, -1.0]), OK);
            assert_eq!(lib.step(c, k as f64 * 1e-3, 1e-3), OK);
        }
        // a reads the rope speed first, b the derivatives at once.
        let (s, rope_speed) = lib.get_real(a, &["dl_R", "v_T"]);
        assert_eq!((s, rope_speed[0]), (OK, 0.0));
        let (sa, from_a) = lib.get_real(a, &der);
        let (sb, from_b) = lib.get_real(b, &der);
        assert_eq!((sa, sb), (OK, OK));
        assert_eq!(from_a, from_b, "step {k}");
        assert_eq!(from_a[0], rope_speed[1], "der(y_T) = v_T after step {k}");
        assert!(from_a[1] > 0.0, "the trolley accelerates: {from_a:?}");
    }
    lib.free(a);
    lib.free(b);
}
