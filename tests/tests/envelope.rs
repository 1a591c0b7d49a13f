//! The controller's operating envelope: targets the drives can
//! reach and hold, transitions planned within the drives, recovery and the bumpless start,
//! through the packaged FMUs with the runner's master, the FMU's exported functions and the
//! native C API. Each case is also run with the feature off, where the old defect shows.

use std::collections::BTreeMap;
use std::path::PathBuf;

use fmi_sys::fmi2 as b;
use fmu_tests::host::Host;
use fmu_tests::raw::{Lib, OK, WARNING};
use runner::cosim::{self, Fmus, Trace};
use runner::scenario::{Scenario, Target, Value, Variant};

fn fmus() -> Fmus {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    fmu_tests::require_artifacts();
    Fmus::load(&root.join("dist"), &root.join("scenarios")).expect("./package.sh builds dist/")
}

/// A run of `duration` s at m_L, l_R0 = 4.85 m with these plant and controller values and
/// targets (t, y_L, φ_L in degrees).
fn scenario(
    m_l: f64,
    duration: f64,
    plant: &[(&str, f64)],
    controller: &[(&str, Value)],
    targets: &[(f64, Option<f64>, Option<f64>)],
) -> Scenario {
    Scenario {
        variants: vec![Variant::Nominal],
        plant: [("m_L", m_l), ("l_R0", 4.85)]
            .iter()
            .chain(plant)
            .map(|(k, v)| (k.to_string(), Value::Real(*v)))
            .collect::<BTreeMap<_, _>>(),
        controller: controller.iter().map(|(k, v)| (k.to_string(), *v)).collect(),
        targets: targets.iter().map(|&(t, y, phi)| Target { t, y_L: y, phi_L_deg: phi, l_R: None }).collect(),
        ..Scenario::trajectory("envelope", "operating envelope", duration)
    }
}

/// What a run shows: None when the load was lost so far that the run stopped (the plant's
/// load angle leaves the controller's input range: the load turned over on the stroke).
#[derive(Debug)]
struct Outcome {
    /// A drive at an end stop (b_C at ±0.3 m, y_T at ±10 m) at some point.
    contact: bool,
    /// The final load position and angle (exact), and the largest |φ_L| of the last 5 s (°).
    y_l: f64,
    phi_l_late_deg: f64,
    /// The longest stretch at a torque limit (s) per drive, and the largest |φ_L| (°).
    saturated: [f64; 2],
    phi_l_max_deg: f64,
}

fn outcome(trace: &Trace) -> Outcome {
    let max_abs = |x: &[f64]| x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let (b_c, y_t, phi) = (trace.column("b_C"), trace.column("y_T"), trace.column("phi_L"));
    let contact = b_c.iter().any(|b| b.abs() >= 0.3 - 1e-9) || y_t.iter().any(|y| y.abs() >= 10.0 - 1e-9);
    let longest = |name: &str, limit: f64| {
        let (mut run, mut longest) = (0usize, 0usize);
        for tau in trace.column(name) {
            run = if tau.abs() >= limit * (1.0 - 1e-9) { run + 1 } else { 0 };
            longest = longest.max(run);
        }
        longest as f64 * 1e-3
    };
    let late = phi.len() - 5000;
    Outcome {
        contact,
        y_l: *trace.column("y_L").last().unwrap(),
        phi_l_late_deg: max_abs(&phi[late..]).to_degrees(),
        saturated: [longest("tau_MT", 20.0), longest("tau_MC", 5.0)],
        phi_l_max_deg: max_abs(&phi).to_degrees(),
    }
}

fn run(f: &Fmus, s: &Scenario) -> Result<Outcome, String> {
    let o = cosim::run(f, s, None, Variant::Nominal, None).map(|t| outcome(&t)).map_err(|e| e.to_string());
    println!("{:?}: {o:?}", s.controller);
    o
}

/// The old behaviour: no envelope, references starting at the targets.
/// The law without its envelope (and without the supervision, whose safe stop would otherwise
/// catch what the envelope is there to prevent).
const OFF: [(&str, Value); 3] =
    [("envelope", Value::Bool(false)), ("bumpless_start", Value::Bool(false)), ("supervision", Value::Bool(false))];

/// How the load was lost.
#[derive(Debug, PartialEq, Eq)]
enum Lost {
    /// The run went on to its end and a drive reached an end stop.
    AtEndStop,
    /// The run stopped because the load angle left the controller's input range: the load
    /// turned over on the stroke.
    TurnedOver,
}

/// The load angle the runner hands the controller is refused there (fmi2SetReal): the error
/// names the input and the range it left.
const TURNED_OVER: [&str; 3] = ["controller fmi2SetReal", "phi_L", "outside"];

/// The largest tilt the envelope lets the carriage hold (°): m_L g sin φ_L = holding_share
/// k_GC τ_MC,max, with the defaults holding_share = 0.8, k_GC = 628, τ_MC,max = 5 N·m, g = 9.81.
fn clamp_deg(m_l: f64) -> f64 {
    (0.8 * 628.0 * 5.0 / (m_l * 9.81)).asin().to_degrees()
}

/// The held tilt reaches the clamp and stays at it: measured within 0.001° of `clamp_deg` at
/// 930 and 2000 kg; 0.01° leaves room for the settling and is a tenth of what a holding_share
/// of 0.81 instead of 0.8 moves the clamp (0.09° at 2000 kg, 0.21° at 930 kg).
const AT_THE_CLAMP_DEG: f64 = 0.01;

/// How the load was lost, if it was; any other failure of the run fails the test.
fn lost(o: &Result<Outcome, String>) -> Option<Lost> {
    match o {
        Ok(o) => o.contact.then_some(Lost::AtEndStop),
        Err(e) if TURNED_OVER.iter().all(|part| e.contains(part)) => Some(Lost::TurnedOver),
        Err(e) => panic!("the run failed, but not by losing the load: {e}"),
    }
}

#[test]
fn a_tilt_the_carriage_cannot_hold_is_clamped_and_the_load_comes_back_to_0() {
    let f = fmus();
    // 2000 kg at 10°: m_L g sin φ_L = 3407 N, beyond k_GC tau_MC,max = 3140 N.
    let s = |c: &[(&str, Value)]| scenario(2000.0, 61.0, &[], c, &[(1.0, None, Some(10.0)), (31.0, None, Some(0.0))]);
    let on = run(&f, &s(&[])).expect("the load is kept");
    assert!(!on.contact, "{on:?}");
    // Held at the clamp (7.356°), back at 0 within 0.05°.
    assert!((on.phi_l_max_deg - clamp_deg(2000.0)).abs() < AT_THE_CLAMP_DEG, "{on:?}");
    assert!(on.phi_l_late_deg <= 0.05, "{on:?}");
    // Without the envelope the carriage asks for more than it has: the load turns over.
    assert_eq!(lost(&run(&f, &s(&OFF))), Some(Lost::TurnedOver));
}

#[test]
fn a_25_degree_tilt_of_930_kg_is_clamped_without_end_stop_contact() {
    let f = fmus();
    let s = |c: &[(&str, Value)]| scenario(930.0, 61.0, &[], c, &[(1.0, None, Some(25.0)), (31.0, None, Some(0.0))]);
    let on = run(&f, &s(&[])).expect("the load is kept");
    // Held at the clamp (15.98°) rather than at 25°.
    assert!(!on.contact && (on.phi_l_max_deg - clamp_deg(930.0)).abs() < AT_THE_CLAMP_DEG, "{on:?}");
    assert!(on.phi_l_late_deg <= 0.05 && on.saturated == [0.0, 0.0], "{on:?}");
    // Without: the carriage reaches its stroke's end and the load stays latched there.
    assert_eq!(lost(&run(&f, &s(&OFF))), Some(Lost::AtEndStop));
}

#[test]
fn a_move_retargeted_mid_way_is_planned_within_the_drives_and_ends_within_a_millimetre() {
    let f = fmus();
    let s = |c: &[(&str, Value)]| {
        let mut c = c.to_vec();
        c.push(("transition_time_y", Value::Real(3.0)));
        scenario(930.0, 40.0, &[], &c, &[(0.0, Some(2.0), None), (3.0, Some(0.5), None)])
    };
    let on = run(&f, &s(&[])).expect("the load is kept");
    assert!(!on.contact && (on.y_l - 0.5).abs() <= 1e-3, "{on:?}");
    assert!(on.saturated == [0.0, 0.0], "{on:?}");
    assert_eq!(lost(&run(&f, &s(&OFF))), Some(Lost::TurnedOver));
}

#[test]
fn a_5_m_move_in_10_ms_is_lengthened_and_ends_within_a_millimetre() {
    let f = fmus();
    let s = |c: &[(&str, Value)]| {
        let mut c = c.to_vec();
        c.push(("transition_time_y", Value::Real(0.01)));
        scenario(930.0, 40.0, &[], &c, &[(1.0, Some(5.0), None)])
    };
    let on = run(&f, &s(&[])).expect("the load is kept");
    assert!(!on.contact && (on.y_l - 5.0).abs() <= 1e-3 && on.saturated == [0.0, 0.0], "{on:?}");
    assert_eq!(lost(&run(&f, &s(&OFF))), Some(Lost::TurnedOver));
}

#[test]
fn a_start_with_the_trolley_at_3_m_plans_a_transition_to_0_without_saturation() {
    let f = fmus();
    let s = |c: &[(&str, Value)]| scenario(930.0, 30.0, &[("y_T_0", 3.0)], c, &[]);
    let on = run(&f, &s(&[])).expect("the load is kept");
    assert!(!on.contact && on.y_l.abs() <= 1e-3 && on.saturated == [0.0, 0.0], "{on:?}");
    // The references at the targets: the trolley rides its torque limit towards 0 and, with
    // the coupled design's stiff feedback, the load turns over on the stroke.
    assert_eq!(lost(&run(&f, &s(&OFF))), Some(Lost::TurnedOver));
}

#[test]
fn a_load_switched_on_mid_swing_is_caught_by_a_planned_transition_without_saturation() {
    let f = fmus();
    // The turning point of a 3 deg swing in the held-drive pendulum's slow mode (phi_L =
    // 1.0886 phi_R at 930 kg, 4.85 m), the target at the trolley.
    let swing = [("phi_R_0", 0.0523599), ("phi_L_0", 0.0570005)];
    let s = |c: &[(&str, Value)]| scenario(930.0, 30.0, &swing, c, &[]);
    let on = run(&f, &s(&[])).expect("the load is kept");
    assert!(!on.contact && on.saturated == [0.0, 0.0] && on.y_l.abs() <= 1e-3, "{on:?}");
    assert!(on.phi_l_late_deg <= 0.05, "{on:?}");
    // The references from the measured position and rates alone: the feedback answers the
    // swing with the trolley at its torque limit (measured 1.47 s).
    let off = run(&f, &s(&[("catch_swing", Value::Bool(false))])).expect("the load is kept");
    assert!(off.saturated[0] > 0.5, "{off:?}");
}

/// The controller FMU in-process, exited from initialization with the measurements at
/// their start values (a master that sets them only before the first step).
fn controller(lib: &Lib, host: &Host, reals: &[(&str, f64)], bools: &[(&str, bool)]) -> b::fmi2Component {
    let c =
        lib.instantiate_with(Some(c"envelope"), b::fmi2Type_fmi2CoSimulation, Some(&lib.guid), Some(host.callbacks()));
    assert!(!c.is_null());
    unsafe {
        // Every category: the warnings too.
        assert_eq!(lib.api.fmi2SetDebugLogging(c, 1, 0, std::ptr::null()), OK);
        assert_eq!(lib.api.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!(lib.api.fmi2EnterInitializationMode(c), OK);
        for (name, x) in bools {
            assert_eq!(lib.api.fmi2SetBoolean(c, &lib.vr(name), 1, &i32::from(*x)), OK);
        }
    }
    let (names, values): (Vec<&str>, Vec<f64>) = reals.iter().copied().unzip();
    assert_eq!(lib.set_real(c, &names, &values), OK);
    assert_eq!(lib.exit(c), OK);
    c
}

fn boolean(lib: &Lib, c: b::fmi2Component, name: &str) -> bool {
    let mut x = 0;
    assert_eq!(unsafe { lib.api.fmi2GetBoolean(c, &lib.vr(name), 1, &mut x) }, OK);
    x != 0
}

#[test]
fn the_fmu_starts_from_the_first_measurement_when_the_master_sets_it_after_initialization() {
    let lib = Lib::packaged("CraneController");
    for bumpless in [true, false] {
        let host = Host::new();
        let c = controller(&lib, &host, &[], &[("bumpless_start", bumpless), ("envelope", bumpless)]);
        // The trolley stands at 3 m, the target is 0: set before the first step only.
        assert_eq!(lib.set_real(c, &["y_T"], &[3.0]), OK);
        assert_eq!(lib.step(c, 0.0, 1e-3), OK);
        let (_, out) = lib.get_real(c, &["y_L_ref", "tau_MT", "planned_duration_y"]);
        if bumpless {
            // From the measured 3 m, at rest, a planned transition (transition_time_y) to 0.
            assert!((out[0] - 3.0).abs() < 1e-9 && out[2] >= 8.0, "{out:?}");
            assert!(out[1].abs() < 20.0, "{out:?}");
        } else {
            assert_eq!(out[0], 0.0);
            assert_eq!(out[1].abs(), 20.0, "the old start: at the torque limit");
        }
        lib.free(c);
    }
}

#[test]
fn the_fmu_flags_a_clamped_target_and_warns_once() {
    let lib = Lib::packaged("CraneController");
    for envelope in [true, false] {
        let host = Host::new();
        let c = controller(&lib, &host, &[("m_L", 2000.0)], &[("envelope", envelope)]);
        assert_eq!(lib.set_real(c, &["phi_L_target"], &[10f64.to_radians()]), OK);
        for k in 0..100 {
            assert_eq!(lib.step(c, k as f64 * 1e-3, 1e-3), OK);
        }
        let warned = host.messages().iter().filter(|(s, m)| *s == WARNING && m.contains("phi_L_target")).count();
        assert_eq!(boolean(&lib, c, "target_limited"), envelope);
        assert_eq!(warned, usize::from(envelope), "{:?}", host.messages());
        let (_, out) = lib.get_real(c, &["planned_duration_phi"]);
        assert!(out[0] >= 4.0, "{out:?}");
        lib.free(c);
    }
}

/// The position of a measurement in the C API's `measured` array.
fn measurement(name: &str) -> usize {
    crane_interface::MEASUREMENTS.iter().position(|s| s.name == name).unwrap()
}

#[test]
fn the_c_api_starts_from_the_measured_load_when_targets_are_set_before_the_first_step() {
    use crane_controller::interfaces::capi::*;
    for bumpless in [true, false] {
        unsafe {
            let mut config = CraneControllerConfig::default();
            assert_eq!(crane_controller_config_default(&mut config), CRANE_CONTROLLER_OK);
            config.bumpless_start = bumpless;
            config.envelope = bumpless;
            // The load mass jumps from 930 to 2000 kg below: the supervision would keep the
            // trusted mass; the envelope's clamp is the point here.
            config.supervision = false;
            let mut h = std::ptr::null_mut();
            assert_eq!(crane_controller_create(&config, &mut h), CRANE_CONTROLLER_OK);
            assert_eq!(crane_controller_set_targets(h, 0.0, 0.0), CRANE_CONTROLLER_OK);
            let mut input = CraneControllerMeasurements { m_L: 930.0, l_R0: 4.85, ..Default::default() };
            input.measured[measurement("y_T")] = 3.0;
            let mut out = CraneControllerOutputs::default();
            assert_eq!(crane_controller_step(h, &input, &mut out), CRANE_CONTROLLER_OK);
            if bumpless {
                assert!((out.y_L_ref - 3.0).abs() < 1e-9 && out.planned_duration_y >= 8.0, "{out:?}");
                assert!(!out.saturated_T, "{out:?}");
            } else {
                assert_eq!(out.y_L_ref, 0.0);
                assert!(out.saturated_T, "{out:?}");
            }
            // A target beyond the carriage: clamped, flagged, with a warning to read.
            input.m_L = 2000.0;
            assert_eq!(crane_controller_set_targets(h, 0.0, 0.3), CRANE_CONTROLLER_OK);
            assert_eq!(crane_controller_step(h, &input, &mut out), CRANE_CONTROLLER_OK);
            assert_eq!((out.target_limited, out.warning), (bumpless, bumpless), "{out:?}");
            let text = std::ffi::CStr::from_ptr(crane_controller_last_warning(h)).to_string_lossy().into_owned();
            assert_eq!(text.contains("phi_L"), bumpless, "{text}");
            // After a reset the start is again from the measurement.
            assert_eq!(crane_controller_reset(h), CRANE_CONTROLLER_OK);
            input.m_L = 930.0;
            input.measured[measurement("y_T")] = -2.0;
            assert_eq!(crane_controller_step(h, &input, &mut out), CRANE_CONTROLLER_OK);
            assert_eq!(out.y_L_ref == -2.0, bumpless, "{out:?}");
            crane_controller_destroy(h);
        }
    }
}
