//! The coupled design (`design = coupled`) and its refusals,
//! through the packaged FMUs and the native C API.

use std::collections::BTreeMap;
use std::ffi::CStr;
use std::path::PathBuf;

use fmi_sys::fmi2 as b;
use fmu_tests::host::Host;
use fmu_tests::raw::{Lib, ERROR, OK};
use runner::cosim::{self, Fmus};
use runner::scenario::{Scenario, Target, Value, Variant};

/// The paper's scheme: its design and its observers (the switches beyond the paper off).
const PAPER_SCHEME: [(&str, Value); 6] = [
    ("design", Value::Int(0)),
    ("encoder_filter_time", Value::Real(0.0)),
    ("certificate_friction", Value::Real(0.0)),
    ("friction_aware_observer", Value::Bool(false)),
    ("exact_static_feedforward", Value::Bool(false)),
    ("load_moment_observer", Value::Bool(false)),
];

fn fmus() -> Fmus {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    fmu_tests::require_artifacts();
    Fmus::load(&root.join("dist"), &root.join("scenarios")).expect("./package.sh builds dist/")
}

/// fig8 (2 m move at t = 1 s, central feedforward, m_L = 930 kg, l_R0 = 4.85 m) with these
/// controller parameters, on the mismatch plant (encoders on).
fn fig8(controller: &[(&str, Value)], duration: f64) -> Scenario {
    Scenario {
        variants: vec![Variant::Mismatch],
        plant: BTreeMap::from([("m_L".into(), Value::Real(930.0)), ("l_R0".into(), Value::Real(4.85))]),
        controller: controller
            .iter()
            .map(|(k, v)| (k.to_string(), *v))
            .chain([("feedforward".into(), Value::Int(2))])
            .collect(),
        targets: vec![Target { t: 1.0, y_L: Some(2.0), phi_L_deg: None, l_R: None }],
        ..Scenario::trajectory("fig8-coupled", "fig8 move", duration)
    }
}

struct Errors {
    y: f64,
    phi_deg: f64,
    y_late: f64,
    phi_late_deg: f64,
    torque: [f64; 2],
}

fn run(fmus: &Fmus, s: &Scenario) -> Errors {
    let trace = cosim::run(fmus, s, None, Variant::Mismatch, None).unwrap();
    let max_abs = |x: &[f64]| x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let (ey, ephi) = (trace.column("e_y"), trace.column("e_phi"));
    let late = ey.len() - 10_000.min(ey.len() / 4);
    Errors {
        y: max_abs(&ey),
        phi_deg: max_abs(&ephi).to_degrees(),
        y_late: max_abs(&ey[late..]),
        phi_late_deg: max_abs(&ephi[late..]).to_degrees(),
        torque: [max_abs(&trace.column("tau_MT")), max_abs(&trace.column("tau_MC"))],
    }
}

#[test]
fn the_coupled_design_with_integral_action_meets_the_fig8_goals_on_the_mismatch_plant() {
    let fmus = fmus();
    // The integrators take the place of the load-moment observer (with both, y_L max 1.0 mm).
    let coupled = run(
        &fmus,
        &fig8(
            &[
                ("design", Value::Int(1)),
                ("integral_action", Value::Bool(true)),
                ("load_moment_observer", Value::Bool(false)),
            ],
            40.0,
        ),
    );
    let paper = run(&fmus, &fig8(&PAPER_SCHEME, 16.0));
    println!(
        "coupled: y_L {:.3} mm, phi_L {:.4} deg, last 10 s {:.3} mm {:.4} deg, torques {:.2} / {:.2} N.m; paper: {:.3} mm, {:.4} deg",
        coupled.y * 1e3,
        coupled.phi_deg,
        coupled.y_late * 1e3,
        coupled.phi_late_deg,
        coupled.torque[0],
        coupled.torque[1],
        paper.y * 1e3,
        paper.phi_deg
    );
    // The default's goals (docs/validation.md): 0.5 mm, 0.03 deg, half the torque limits (20 / 5 N.m).
    assert!(coupled.y < 0.5e-3, "y_L max {} mm", coupled.y * 1e3);
    assert!(coupled.phi_deg < 0.03, "phi_L max {} deg", coupled.phi_deg);
    assert!(coupled.torque[0] < 10.0 && coupled.torque[1] < 2.5, "{:?}", coupled.torque);
    // The hold after the move: still well inside the goals 30 s on.
    assert!(
        coupled.y_late < 0.5e-3 && coupled.phi_late_deg < 0.01,
        "{} mm {} deg",
        coupled.y_late,
        coupled.phi_late_deg
    );
    // And the paper's design, on the same plant, is an order of magnitude off in phi_L.
    assert!(paper.phi_deg > 10.0 * coupled.phi_deg, "paper {} deg", paper.phi_deg);
}

#[test]
fn the_coupled_design_meets_the_sweep_goal_at_the_corners_of_the_table() {
    // The sweep's goal, phi_L max <= 0.05 deg on the mismatch plant, at the four corners of
    // 400-2000 kg x 2-8 m (the whole sweep: README), and the paper's design far off there.
    let fmus = fmus();
    for (m, l) in [(400.0, 2.0), (400.0, 8.0), (2000.0, 2.0), (2000.0, 8.0)] {
        let at = |controller: &[(&str, Value)]| {
            let mut s = fig8(controller, 16.0);
            s.plant.insert("m_L".into(), Value::Real(m));
            s.plant.insert("l_R0".into(), Value::Real(l));
            run(&fmus, &s)
        };
        let coupled = at(&[
            ("design", Value::Int(1)),
            ("integral_action", Value::Bool(true)),
            ("load_moment_observer", Value::Bool(false)),
        ]);
        let paper = at(&PAPER_SCHEME);
        println!(
            "m_L = {m} kg, l_R0 = {l} m: phi_L max {:.4} deg (paper {:.4}), y_L max {:.4} mm",
            coupled.phi_deg,
            paper.phi_deg,
            coupled.y * 1e3
        );
        // The published goal.
        assert!(coupled.phi_deg < 0.05, "m_L = {m}, l_R0 = {l}: {} deg", coupled.phi_deg);
        // y_L has no integrator by default (it hunts against the trolley's static friction):
        // within twice the README's sweep figure, y_L max <= 0.68 mm (measured 0.68 mm at
        // 400 kg, 2 m, the worst corner).
        assert!(coupled.y < 2.0 * 0.68e-3, "m_L = {m}, l_R0 = {l}: {} mm", coupled.y * 1e3);
        // The paper's scheme fails the default's φ_L band of the sweep (twice the README's
        // 0.0389°, as tests/python/test_cosim.py holds it): measured 0.19–0.37°.
        assert!(paper.phi_deg > 2.0 * 0.0389, "m_L = {m}, l_R0 = {l}: paper {} deg", paper.phi_deg);
    }
}

fn message_of(host: &Host, parts: &[&str]) -> bool {
    host.said(ERROR, parts)
}

fn controller_in_initialization(lib: &Lib, host: &Host) -> b::fmi2Component {
    let c =
        lib.instantiate_with(Some(c"refusals"), b::fmi2Type_fmi2CoSimulation, Some(&lib.guid), Some(host.callbacks()));
    assert!(!c.is_null());
    unsafe {
        assert_eq!(lib.api.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!(lib.api.fmi2EnterInitializationMode(c), OK);
    }
    c
}

#[test]
fn the_fmu_refuses_an_unknown_design_and_a_stiff_integral_weight_naming_the_parameter_point_and_pole() {
    let lib = Lib::packaged("CraneController");
    // An unknown design: refused at the set or at the exit, by name.
    let host = Host::new();
    let c = controller_in_initialization(&lib, &host);
    let set = unsafe { lib.api.fmi2SetInteger(c, &lib.vr("design"), 1, &5) };
    if set == OK {
        assert_eq!(lib.exit(c), ERROR);
    } else {
        assert_eq!(set, ERROR);
    }
    assert!(message_of(&host, &["design", "5"]), "{:?}", host.messages());
    lib.free(c);

    // A stiff integral weight: the certificate fails at fmi2ExitInitializationMode.
    let host = Host::new();
    let c = controller_in_initialization(&lib, &host);
    unsafe {
        assert_eq!(lib.api.fmi2SetInteger(c, &lib.vr("design"), 1, &1), OK);
        assert_eq!(lib.api.fmi2SetBoolean(c, &lib.vr("integral_action"), 1, &1), OK);
        assert_eq!(lib.api.fmi2SetBoolean(c, &lib.vr("integral_y_L"), 1, &1), OK);
    }
    assert_eq!(lib.set_real(c, &["bryson_int_y_L"], &[1e-4]), OK);
    assert_eq!(lib.exit(c), ERROR);
    assert!(
        message_of(&host, &["stability certificate failed", "bryson_int_y_L", "m_L = ", "l_R0 = ", "pole", "rad/s"]),
        "{:?}",
        host.messages()
    );
    lib.free(c);

    // A schedule the design cannot solve (α_c = 100 s⁻¹: the Riccati equation of A + α_c I
    // does not converge): refused naming the weights, the operating point and the pole.
    let host = Host::new();
    let c = controller_in_initialization(&lib, &host);
    unsafe { assert_eq!(lib.api.fmi2SetInteger(c, &lib.vr("design"), 1, &1), OK) };
    assert_eq!(lib.set_real(c, &["alpha_c"], &[100.0]), OK);
    assert_eq!(lib.exit(c), ERROR);
    assert!(
        message_of(&host, &["design = coupled", "cannot be solved", "alpha_c", "m_L = ", "l_R0 = ", "pole"]),
        "{:?}",
        host.messages()
    );
    lib.free(c);

    // The defaults of the coupled design are certified, and the log says with what margin.
    let host = Host::new();
    let c = controller_in_initialization(&lib, &host);
    unsafe {
        let cats = [c"logDesign".as_ptr()];
        assert_eq!(lib.api.fmi2SetDebugLogging(c, 1, 1, cats.as_ptr()), OK);
        assert_eq!(lib.api.fmi2SetInteger(c, &lib.vr("design"), 1, &1), OK);
        assert_eq!(lib.api.fmi2SetBoolean(c, &lib.vr("integral_action"), 1, &1), OK);
    }
    assert_eq!(lib.exit(c), OK);
    assert!(
        host.messages()
            .iter()
            .any(|(_, m)| m.contains("whole-loop certificate") && m.contains("±20 %") && m.contains("±3 %")),
        "{:?}",
        host.messages()
    );
    lib.free(c);
}

#[test]
fn the_c_api_reports_the_same_refusals_as_an_error_code_and_message() {
    use crane_controller::interfaces::capi::*;
    let mut config = CraneControllerConfig::default();
    let last =
        || unsafe { CStr::from_ptr(crane_controller_last_error(std::ptr::null())) }.to_string_lossy().into_owned();
    unsafe {
        assert_eq!(crane_controller_config_default(&mut config), CRANE_CONTROLLER_OK);
        let mut h = std::ptr::null_mut();
        config.design = 7;
        assert_eq!(crane_controller_create(&config, &mut h), CRANE_CONTROLLER_BAD_CONFIGURATION);
        assert!(h.is_null() && last().contains("design"), "{}", last());
        config.design = 1;
        config.integral_action = true;
        config.integral_y_L = true;
        config.bryson_int_y_L = 1e-4;
        assert_eq!(crane_controller_create(&config, &mut h), CRANE_CONTROLLER_BAD_CONFIGURATION);
        let msg = last();
        for part in ["stability certificate failed", "bryson_int_y_L", "m_L = ", "l_R0 = ", "pole"] {
            assert!(msg.contains(part), "{part}: {msg}");
        }
        config.bryson_int_y_L = 0.01;
        // The y_L integrator fails the rest-loop friction check with the default weights.
        assert_eq!(crane_controller_create(&config, &mut h), CRANE_CONTROLLER_BAD_CONFIGURATION);
        assert!(last().contains("the loop at rest hunts"), "{}", last());
        config.integral_y_L = false;
        assert_eq!(crane_controller_create(&config, &mut h), CRANE_CONTROLLER_OK);
        crane_controller_destroy(h);
    }
}

/// A coupled controller with integral action, initialised, the load held off its reference.
fn integrating_controller(lib: &Lib, host: &Host) -> b::fmi2Component {
    let c = controller_in_initialization(lib, host);
    unsafe {
        assert_eq!(lib.api.fmi2SetInteger(c, &lib.vr("design"), 1, &1), OK);
        assert_eq!(lib.api.fmi2SetBoolean(c, &lib.vr("integral_action"), 1, &1), OK);
    }
    assert_eq!(lib.exit(c), OK);
    c
}

#[test]
fn an_fmu_state_carries_the_integrators() {
    // Two instances on the same times and inputs but for 100 ms in which the second holds the
    // load ten times farther off (the excursion moves its integrals and observers away). From
    // 200 ms on their torques differ by that excursion alone; the first's state at 200 ms,
    // serialized and restored into the second, makes it repeat the first's torques exactly.
    let lib = Lib::packaged("CraneController");
    let (host_a, host_b) = (Host::new(), Host::new());
    let (a, b_) = (integrating_controller(&lib, &host_a), integrating_controller(&lib, &host_b));
    let run = |c: b::fmi2Component, from: usize, n: usize, scale: f64| -> Vec<f64> {
        (from..from + n)
            .flat_map(|k| {
                assert_eq!(lib.set_real(c, &["y_T", "phi_L"], &[2e-4 * scale, 1e-4 * scale]), OK);
                assert_eq!(lib.step(c, k as f64 * 1e-3, 1e-3), OK);
                let (status, torques) = lib.get_real(c, &["tau_MT", "tau_MC"]);
                assert_eq!(status, OK);
                torques
            })
            .collect()
    };
    run(a, 0, 200, 1.0);
    let bytes = unsafe {
        let mut s: b::fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(lib.api.fmi2GetFMUstate(a, &mut s), OK);
        let mut size = 0;
        assert_eq!(lib.api.fmi2SerializedFMUstateSize(a, s, &mut size), OK);
        let mut bytes = vec![0i8; size];
        assert_eq!(lib.api.fmi2SerializeFMUstate(a, s, bytes.as_mut_ptr(), size), OK);
        assert_eq!(lib.api.fmi2FreeFMUstate(a, &mut s), OK);
        bytes
    };
    let first = run(a, 200, 100, 1.0);
    run(b_, 0, 100, 1.0);
    run(b_, 100, 100, 10.0);
    let after_excursion = run(b_, 200, 100, 1.0);
    let largest = first.iter().zip(&after_excursion).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    println!("largest torque difference after the excursion: {largest:.3e} N.m");
    // Measured 2.75 N.m; anything above rounding (1e-15 N.m) is a trace, 1e-3 N.m is plainly one.
    assert!(largest > 1e-3, "the excursion must leave a trace: {largest} N.m");
    unsafe {
        let mut s: b::fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(lib.api.fmi2DeSerializeFMUstate(b_, bytes.as_ptr(), bytes.len(), &mut s), OK);
        assert_eq!(lib.api.fmi2SetFMUstate(b_, s), OK);
        assert_eq!(lib.api.fmi2FreeFMUstate(b_, &mut s), OK);
    }
    assert_eq!(run(b_, 200, 100, 1.0), first);
    lib.free(a);
    lib.free(b_);
}
