//! FMI hardening against a mean master, through the exported C functions of the packaged
//! FMUs: each test is one finding of the second series of probes (issue "FMI hardening").
//! What could crash, abort or hang runs in a child process with a time limit.

use std::ffi::CString;
use std::ptr::null_mut;
use std::time::Duration;

use fmi_sys::fmi2 as b;
use fmu_tests::host::Host;
use fmu_tests::isolate::{isolated, isolated_under, run_isolated};
use fmu_tests::raw::*;
use fmu_tests::resident_kib;

const MODELS: [&str; 2] = ["CranePlant", "CraneController"];

/// An instance whose logger is `host`, set up from `start`, initialised.
fn ready_from(lib: &Lib, host: &Host, name: &str, start: f64) -> fmi2Component {
    let name = CString::new(name).unwrap();
    let c = lib.instantiate_with(Some(&name), b::fmi2Type_fmi2CoSimulation, Some(&lib.guid), Some(host.callbacks()));
    assert!(!c.is_null());
    unsafe {
        assert_eq!(lib.api.fmi2SetupExperiment(c, 0, 0.0, start, 0, 0.0), OK);
        assert_eq!(lib.api.fmi2EnterInitializationMode(c), OK);
        assert_eq!(lib.api.fmi2ExitInitializationMode(c), OK);
    }
    c
}

fn enable_warnings(lib: &Lib, c: fmi2Component) {
    let cats = [c"logStatusWarning".as_ptr()];
    assert_eq!(unsafe { lib.api.fmi2SetDebugLogging(c, 1, 1, cats.as_ptr()) }, OK);
}

// Finding 1: one fmi2DoStep must return, whatever the step.
#[test]
fn every_step_returns_and_what_cannot_be_done_in_bounded_time_is_refused() {
    isolated("every_step_returns_and_what_cannot_be_done_in_bounded_time_is_refused", Duration::from_secs(120), || {
        for model in MODELS {
            let lib = Lib::packaged(model);
            let host = Host::new();
            // 10⁶ s at 1 ms: 10⁹ ticks or substeps.
            let c = ready_from(&lib, &host, "long", 0.0);
            assert_eq!(lib.step(c, 0.0, 1e6), ERROR, "{model}");
            assert!(host.said(ERROR, &["fmi2DoStep", "internal steps", "1e7"]), "{model}: {:?}", host.messages());
            // A long step within the bound still works.
            unsafe { lib.api.fmi2Reset(c) };
            lib.free(c);
            let c = ready_from(&lib, &host, "ok", 0.0);
            assert_eq!(lib.step(c, 0.0, 5.0), OK, "{model}: 5 s in one step");
            lib.free(c);
            // Far in time: t0 = 1e300, h = 1e290 (a huge number of steps), h = 1e-3 (below
            // the resolution of time there), and t0 = h = 1.7e308 (t + h overflows).
            for (t0, h) in [(1e300, 1e290), (1e300, 1e-3), (1.7e308, 1.7e308)] {
                let host = Host::new();
                let c = ready_from(&lib, &host, "far", t0);
                assert_eq!(lib.step(c, t0, h), ERROR, "{model}: t0 = {t0}, h = {h}");
                assert!(host.said(ERROR, &["fmi2DoStep"]), "{model}: {:?}", host.messages());
                lib.free(c);
            }
        }
        // The controller's grid: ticks 1 ms apart cannot be told apart at t = 1e13 s
        // (resolution 2 ms there); at t = 1e6 s they can, and the controller runs.
        let lib = Lib::packaged("CraneController");
        let host = Host::new();
        let c = ready_from(&lib, &host, "late", 1e13);
        assert_eq!(lib.step(c, 1e13, 1.0), ERROR);
        assert!(host.said(ERROR, &["T_s", "cannot be resolved"]), "{:?}", host.messages());
        lib.free(c);
        let c = ready_from(&lib, &host, "day 12", 1e6);
        for k in 0..100 {
            assert_eq!(lib.step(c, 1e6 + k as f64 * 1e-3, 1e-3), OK);
        }
        lib.free(c);
    });
}

// Finding 2: a component or FMU state of the other FMU is refused, not taken as ours.
#[test]
fn components_and_states_of_the_other_fmu_are_refused() {
    isolated("components_and_states_of_the_other_fmu_are_refused", Duration::from_secs(60), || {
        let plant = Lib::packaged("CranePlant");
        let controller = Lib::packaged("CraneController");
        let p = plant.ready("plant");
        let c = controller.ready("controller");
        for (lib, foreign) in [(&controller, p), (&plant, c)] {
            let vr = 0u32;
            let mut x = 0.0;
            unsafe {
                assert_eq!(lib.api.fmi2GetReal(foreign, &vr, 1, &mut x), ERROR, "{}", lib.name);
                assert_eq!(lib.api.fmi2DoStep(foreign, 0.0, 1e-3, 1), ERROR, "{}", lib.name);
                assert_eq!(lib.api.fmi2Reset(foreign), ERROR, "{}", lib.name);
                lib.api.fmi2FreeInstance(foreign);
            }
        }
        // Both still live and unharmed.
        assert_eq!(plant.step(p, 0.0, 1e-3), OK);
        assert_eq!(controller.step(c, 0.0, 1e-3), OK);
        // FMU states: each handed to the other FMU's functions.
        let mut ps: fmi2FMUstate = null_mut();
        let mut cs: fmi2FMUstate = null_mut();
        unsafe {
            assert_eq!(plant.api.fmi2GetFMUstate(p, &mut ps), OK);
            assert_eq!(controller.api.fmi2GetFMUstate(c, &mut cs), OK);
        }
        for (lib, state) in [(&controller, ps), (&plant, cs)] {
            let own = lib.ready("own");
            let mut size = 0usize;
            let mut s = state;
            unsafe {
                assert_eq!(lib.api.fmi2SetFMUstate(own, state), ERROR, "{}", lib.name);
                assert_eq!(lib.api.fmi2Reset(own), OK);
                assert_eq!(lib.api.fmi2SerializedFMUstateSize(own, state, &mut size), ERROR, "{}", lib.name);
                assert_eq!(lib.api.fmi2Reset(own), OK);
                assert_eq!(lib.api.fmi2FreeFMUstate(own, &mut s), ERROR, "{}", lib.name);
                assert_eq!(s, state, "a refused free leaves the pointer");
                let mut overwrite = state;
                assert_eq!(lib.api.fmi2Reset(own), OK);
                assert_eq!(
                    lib.api.fmi2GetFMUstate(own, &mut overwrite),
                    ERROR,
                    "{}: overwrite a foreign state",
                    lib.name
                );
            }
            lib.free(own);
        }
        // The owners still use their states.
        unsafe {
            assert_eq!(plant.api.fmi2SetFMUstate(p, ps), OK);
            assert_eq!(controller.api.fmi2SetFMUstate(c, cs), OK);
            assert_eq!(plant.api.fmi2FreeFMUstate(p, &mut ps), OK);
            assert_eq!(controller.api.fmi2FreeFMUstate(c, &mut cs), OK);
        }
        plant.free(p);
        controller.free(c);
    });
}

// Finding 3: fmi2FreeInstance frees the FMU states the master did not.
#[test]
fn fmu_states_go_with_their_instance() {
    // Resident memory is the process's: measured in a child process where no other test
    // allocates at the same time.
    if !fmu_tests::isolate::in_child("fmu_states_go_with_their_instance", Duration::from_secs(300)) {
        return;
    }
    for model in MODELS {
        let lib = Lib::packaged(model);
        let cycle = || {
            let c = lib.ready("owner");
            assert_eq!(lib.step(c, 0.0, 1e-3), OK);
            for _ in 0..30 {
                let mut s: fmi2FMUstate = null_mut();
                assert_eq!(unsafe { lib.api.fmi2GetFMUstate(c, &mut s) }, OK);
            }
            lib.free(c);
        };
        for _ in 0..20 {
            cycle();
        }
        let before = resident_kib();
        let n = 200;
        for _ in 0..n {
            cycle();
        }
        let after = resident_kib();
        println!("{model}: resident {before} KiB before, {after} KiB after {n} instances with 30 unfreed states each");
        assert!(
            after < before + 2048,
            "{model}: {} states left unfreed grew memory from {before} to {after} KiB",
            n * 30
        );
    }
}

#[test]
fn a_state_freed_with_its_instance_is_refused_afterwards() {
    isolated("a_state_freed_with_its_instance_is_refused_afterwards", Duration::from_secs(60), || {
        for model in MODELS {
            let lib = Lib::packaged(model);
            let a = lib.ready("a");
            let mut s: fmi2FMUstate = null_mut();
            assert_eq!(unsafe { lib.api.fmi2GetFMUstate(a, &mut s) }, OK);
            lib.free(a);
            let b = lib.ready("b");
            unsafe {
                assert_eq!(lib.api.fmi2SetFMUstate(b, s), ERROR, "{model}: a state freed with its instance");
                assert_eq!(lib.api.fmi2Reset(b), OK);
                assert_eq!(lib.api.fmi2FreeFMUstate(b, &mut s), ERROR, "{model}: freeing it again");
            }
            lib.free(b);
            // A state of a live instance may be set into another instance of the same FMU.
            let a = lib.ready("a");
            let b = lib.ready("b");
            let mut s: fmi2FMUstate = null_mut();
            unsafe {
                assert_eq!(lib.api.fmi2GetFMUstate(a, &mut s), OK);
                assert_eq!(lib.api.fmi2SetFMUstate(b, s), OK);
                assert_eq!(lib.api.fmi2FreeFMUstate(a, &mut s), OK);
                assert!(s.is_null());
            }
            lib.free(a);
            lib.free(b);
        }
    });
}

// Finding 6: a call into an instance from inside its own callback is refused, and the call
// it interrupted completes as if it had not been made.
#[test]
fn calls_from_inside_an_instances_own_logger_are_refused() {
    let valgrind = ["valgrind", "--quiet", "--error-exitcode=99", "--leak-check=no"];
    isolated_under(
        "calls_from_inside_an_instances_own_logger_are_refused",
        Duration::from_secs(600),
        &valgrind,
        || {
            // fmi2Reset during the controller's warning of an implausible load-cell reading (the
            // supervision's), in fmi2DoStep.
            let lib = Lib::packaged("CraneController");
            let host = Host::new();
            let c = ready_from(&lib, &host, "reentered", 0.0);
            enable_warnings(&lib, c);
            let lib_ptr: *const Lib = &lib;
            host.on_message("is out of range", move || unsafe { (*lib_ptr).api.fmi2Reset(c) });
            assert_eq!(lib.set_real(c, &["m_L"], &[5000.0]), OK);
            assert_eq!(lib.step(c, 0.0, 1e-3), OK, "the interrupted step completes");
            assert_eq!(host.nested_status(), Some(ERROR), "fmi2Reset from inside the logger");
            assert!(
                host.said(ERROR, &["fmi2Reset", "refused", "fmi2DoStep", "still running", "completes"]),
                "{:?}",
                host.messages()
            );
            // Not reset and not in the error state: the instance steps on from where it was.
            let (s, tau) = lib.get_real(c, &["tau_MT"]);
            assert_eq!(s, OK);
            assert!(tau[0].is_finite());
            assert_eq!(lib.step(c, 1e-3, 1e-3), OK, "the instance goes on");
            lib.free(c);

            // fmi2FreeInstance and fmi2GetReal during an error message (a step with a gap).
            for model in MODELS {
                let lib = Lib::packaged(model);
                for nested in ["free", "get"] {
                    let host = Host::new();
                    let c = ready_from(&lib, &host, "freed inside", 0.0);
                    let lib_ptr: *const Lib = &lib;
                    host.on_message("does not continue", move || unsafe {
                        match nested {
                            "free" => {
                                (*lib_ptr).api.fmi2FreeInstance(c);
                                ERROR
                            }
                            _ => {
                                let vr = 0u32;
                                let mut x = 0.0;
                                (*lib_ptr).api.fmi2GetReal(c, &vr, 1, &mut x)
                            }
                        }
                    });
                    assert_eq!(lib.step(c, 5.0, 1e-3), ERROR, "{model}: a gap");
                    assert_eq!(host.nested_status(), Some(ERROR), "{model}: the nested call was refused");
                    assert!(host.said(ERROR, &["refused", "still running"]), "{model} {nested}: {:?}", host.messages());
                    // Still alive: reset and use it, then free it for real.
                    assert_eq!(unsafe { lib.api.fmi2Reset(c) }, OK, "{model} {nested}");
                    assert_eq!(lib.setup(c), OK);
                    lib.free(c);
                }
            }

            // A call into another instance from inside a callback is fine.
            let plant = Lib::packaged("CranePlant");
            let host = Host::new();
            let p = ready_from(&plant, &host, "plant", 0.0);
            let other = plant.ready("other");
            let plant_ptr: *const Lib = &plant;
            host.on_message("does not continue", move || unsafe {
                let vr = 0u32;
                let mut x = f64::NAN;
                (*plant_ptr).api.fmi2GetReal(other, &vr, 1, &mut x)
            });
            assert_eq!(plant.step(p, 5.0, 1e-3), ERROR);
            assert_eq!(host.nested_status(), Some(OK), "another instance answers");
            plant.free(p);
            plant.free(other);
        },
    );
}

// Finding 9: a panic is reported through the FMI logger, and nothing reaches stderr.
#[test]
fn a_panic_is_reported_through_the_logger_only() {
    let run = run_isolated("a_panic_is_reported_through_the_logger_only", Duration::from_secs(60), &[], || {
        for model in MODELS {
            let lib = Lib::with_test_hooks(model);
            let host = Host::new();
            let c = ready_from(&lib, &host, "panics", 0.0);
            let cats = [c"testPanicInNextStep".as_ptr()];
            assert_eq!(unsafe { lib.api.fmi2SetDebugLogging(c, 1, 1, cats.as_ptr()) }, OK);
            assert_eq!(lib.step(c, 0.0, 1e-3), FATAL);
            // The message says what and where.
            assert!(
                host.said(FATAL, &["fmi2DoStep", "test hook", "panicked at", ".rs:"]),
                "{model}: {:?}",
                host.messages()
            );
            lib.free(c);
        }
    });
    if let Some(run) = run {
        assert!(run.success, "child failed:\n{}\n{}", run.stdout, run.stderr);
        // A child filtered to a misspelt name runs nothing and succeeds, with an empty stderr.
        assert!(run.stdout.contains("1 passed"), "the child did not run the test: {}", run.stdout);
        for word in ["panicked", "test hook", "backtrace"] {
            assert!(!run.stderr.contains(word), "the host's stderr shows '{word}':\n{}", run.stderr);
        }
    }
}

// Finding 8: InitialUnknowns say what they depend on, and the models behave so.
#[test]
fn initial_unknowns_declare_their_dependencies_and_the_models_agree() {
    use fmi::fmi2::schema::{Causality, ScalarVariableElement};
    for model in MODELS {
        let lib = Lib::packaged(model);
        let md = lib.model_description();
        let text = lib.model_description_text();
        let block =
            &text[text.find("<InitialUnknowns>").expect("InitialUnknowns")..text.find("</InitialUnknowns>").unwrap()];
        let unknowns = block.matches("<Unknown ").count();
        assert!(unknowns > 0);
        assert_eq!(
            block.matches("dependencies=").count(),
            unknowns,
            "{model}: every initial unknown lists its dependencies"
        );
        let vars: Vec<_> = md.get_model_variables().collect();
        let is_input = |i: usize| vars[i].causality == Causality::Input;
        let declared: Vec<(usize, Vec<usize>)> = md
            .model_structure
            .initial_unknowns
            .unknowns
            .iter()
            .map(|u| (u.index as usize - 1, u.dependencies.iter().map(|&d| d as usize - 1).collect()))
            .collect();
        // Every declared dependency is a known of initialization mode (FMI 2.0 §2.2.8).
        for (u, deps) in &declared {
            for &d in deps {
                let known = is_input(d) || vars[d].causality == Causality::Parameter;
                assert!(known, "{model}: {} lists {}, which is not a known", vars[*u].name, vars[d].name);
            }
        }
        // The initial unknowns in initialization mode, or None when the model refuses the
        // values set (an inconsistent parameter set).
        let read = |c: fmi2Component| -> Option<Vec<u64>> {
            let mut out = Vec::new();
            for (i, _) in &declared {
                let vr = vars[*i].value_reference;
                let (mut x, mut n) = (0.0, 0i32);
                let status = unsafe {
                    match vars[*i].elem {
                        ScalarVariableElement::Real(_) => lib.api.fmi2GetReal(c, &vr, 1, &mut x),
                        ScalarVariableElement::Boolean(_) => lib.api.fmi2GetBoolean(c, &vr, 1, &mut n),
                        _ => lib.api.fmi2GetInteger(c, &vr, 1, &mut n),
                    }
                };
                if status != OK {
                    return None;
                }
                out.push(x.to_bits() ^ n as u64);
            }
            Some(out)
        };
        let mut observed = vec![Vec::new(); declared.len()];
        let mut probed = 0;
        for (d, var) in vars.iter().enumerate() {
            let ScalarVariableElement::Real(real) = &var.elem else { continue };
            if !(is_input(d) || var.causality == Causality::Parameter) {
                continue;
            }
            let start = real.start.unwrap_or(0.0);
            let (min, max) = declared_range(&text, &var.name);
            let step = (start.abs() * 0.05).max(0.01);
            let candidates = [start + step, start - step, (start + max.min(1e6)) / 2.0, (start + min.max(-1e6)) / 2.0];
            // Every candidate value is tried (a flag may move only far from the start).
            let mut moved: Option<Vec<bool>> = None;
            // The controller's gain outputs move with the schedule of the design that runs:
            // k_y, k_b with the paper's (design = 0), k_c, k_ci with the coupled one (the
            // default), each reading 0 under the other, and k_ci's y_L column only with the
            // y_L integrator on. Both designs are probed: the paper's (Some(0)) and the
            // coupled one with integral_y_L (None; for the plant, its defaults).
            let designs: &[Option<i32>] = if model == "CraneController" { &[Some(0), None] } else { &[None] };
            let trials = candidates.into_iter().filter(|x| x.is_finite() && *x >= min && *x <= max && *x != start);
            for (x, design) in trials.flat_map(|x| designs.iter().map(move |d| (x, *d))) {
                let c = lib.instantiate("probe");
                assert_eq!(lib.setup(c), OK);
                assert_eq!(lib.enter(c), OK);
                match design {
                    Some(design) => {
                        assert_eq!(unsafe { lib.api.fmi2SetInteger(c, &lib.vr("design"), 1, &design) }, OK)
                    }
                    None if model == "CraneController" => {
                        // integral_y_L hunts at rest with the default's friction check:
                        // certificate_friction = 0 accepts that (the probe reads gains, not the hold).
                        assert_eq!(unsafe { lib.api.fmi2SetBoolean(c, &lib.vr("integral_y_L"), 1, &1) }, OK);
                        assert_eq!(unsafe { lib.api.fmi2SetReal(c, &lib.vr("certificate_friction"), 1, &0.0) }, OK);
                    }
                    None => {}
                }
                let base = read(c).expect("the start values are consistent");
                let ok = unsafe { lib.api.fmi2SetReal(c, &var.value_reference, 1, &x) } == OK;
                let after = if ok { read(c) } else { None };
                lib.free(c);
                if let Some(after) = after {
                    let now = base.iter().zip(&after).map(|(a, b)| a != b);
                    moved = Some(match moved {
                        Some(before) => before.iter().zip(now).map(|(a, b)| *a || b).collect(),
                        None => now.collect(),
                    });
                }
            }
            let Some(moved) = moved else { continue };
            probed += 1;
            for (k, m) in moved.iter().enumerate() {
                if *m {
                    observed[k].push(d);
                }
            }
        }
        assert!(probed > 10, "{model}: only {probed} knowns could be probed");
        for (k, (u, deps)) in declared.iter().enumerate() {
            let name = &vars[*u].name;
            for d in &observed[k] {
                assert!(deps.contains(d), "{model}: {name} moves with {} but does not list it", vars[*d].name);
            }
            // A list that names inputs is not a blanket one: some input does move it.
            if deps.iter().any(|&d| is_input(d)) {
                assert!(observed[k].iter().any(|&d| is_input(d)), "{model}: {name} lists inputs but moves with none");
            }
        }
        // A loop at initialisation runs through outputs only (a state derivative depends on
        // the inputs, as it must, and is no output).
        let through_inputs = declared
            .iter()
            .filter(|(u, deps)| vars[*u].causality == Causality::Output && deps.iter().any(|&d| is_input(d)))
            .count();
        println!(
            "{model}: {} initial unknowns, {through_inputs} depend on inputs; {probed} knowns probed",
            declared.len()
        );
        if model == "CranePlant" {
            assert_eq!(
                through_inputs, 0,
                "the plant's initial outputs do not depend on its inputs (no algebraic loop)"
            );
        }
    }
}

/// The declared [min, max] of a Real variable, read from the description's text (the
/// `fmi` crate does not keep them).
fn declared_range(text: &str, name: &str) -> (f64, f64) {
    let at = text.find(&format!("name=\"{name}\"")).unwrap_or_else(|| panic!("{name} in the description"));
    let element = &text[at..at + text[at..].find("</ScalarVariable>").unwrap()];
    let attribute = |key: &str| -> Option<f64> {
        let from = element.find(&format!(" {key}=\""))? + key.len() + 3;
        element[from..].split('"').next()?.parse().ok()
    };
    (attribute("min").unwrap_or(f64::NEG_INFINITY), attribute("max").unwrap_or(f64::INFINITY))
}

// Outputs: no direct feedthrough in step mode, as their empty dependency lists say.
#[test]
fn outputs_do_not_change_when_an_input_is_set_between_steps() {
    for model in MODELS {
        let lib = Lib::packaged(model);
        let md = lib.model_description();
        let outputs: Vec<u32> = md
            .model_structure
            .outputs
            .unknowns
            .iter()
            .map(|u| {
                // No input among the dependencies; with Model Exchange, the continuous states.
                for &d in &u.dependencies {
                    let dep = md.get_model_variables().nth(d as usize - 1).unwrap();
                    assert!(dep.causality != fmi::fmi2::schema::Causality::Input, "{model}: {} is an input", dep.name);
                    assert!(dep.name.starts_with("state."), "{model}: an output depends on {}", dep.name);
                }
                md.get_model_variables().nth(u.index as usize - 1).unwrap().value_reference
            })
            .filter(|vr| {
                let v = md.get_model_variables().find(|v| v.value_reference == *vr).unwrap();
                matches!(v.elem, fmi::fmi2::schema::ScalarVariableElement::Real(_))
            })
            .collect();
        let inputs: Vec<u32> = md
            .get_model_variables()
            .filter(|v| {
                v.causality == fmi::fmi2::schema::Causality::Input
                    && matches!(v.elem, fmi::fmi2::schema::ScalarVariableElement::Real(_))
            })
            .map(|v| v.value_reference)
            .collect();
        let c = lib.ready("feedthrough");
        assert_eq!(lib.step(c, 0.0, 1e-3), OK);
        let mut before = vec![0.0; outputs.len()];
        assert_eq!(lib.get_real_into(c, &outputs, &mut before), OK);
        for &vr in &inputs {
            let mut x = 0.0;
            unsafe { lib.api.fmi2GetReal(c, &vr, 1, &mut x) };
            let y = x + 0.01;
            assert_eq!(unsafe { lib.api.fmi2SetReal(c, &vr, 1, &y) }, OK);
        }
        let mut after = vec![0.0; outputs.len()];
        assert_eq!(lib.get_real_into(c, &outputs, &mut after), OK);
        assert_eq!(before, after, "{model}: an output changed without a step");
        lib.free(c);
    }
}
