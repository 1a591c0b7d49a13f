//! Initialisation cost through the packaged controller's C functions, printed:
//! `cargo bench -p fmu-tests --bench init_cost` (after `./package.sh`). Medians over fresh
//! instances; the machine is shared, so compare figures from one run.
//!
//! - 12 fmi2SetReal and 12 fmi2GetReal interleaved in initialisation mode (a master that works
//!   one variable at a time), with design parameters and with inputs, reading a torque or a
//!   scheduled gain;
//! - fmi2ExitInitializationMode (the gain design and its certificate);
//! - a controller FMU state round trip: fmi2GetFMUstate, serialize, deserialize, fmi2SetFMUstate.

use std::ptr::null_mut;
use std::time::Instant;

use fmu_tests::raw::{fmi2Component, fmi2FMUstate, Lib, OK};
use fmu_tests::timing::median;

fn in_init_mode(lib: &Lib) -> fmi2Component {
    let c = lib.instantiate("bench");
    assert_eq!(lib.setup(c), OK);
    assert_eq!(lib.enter(c), OK);
    c
}

/// Median over `runs` fresh instances of the time of 12 Set+Get pairs in initialisation mode.
fn interleaved(lib: &Lib, sets: &[(&str, f64)], get: &str, runs: usize) -> f64 {
    let samples = (0..runs)
        .map(|_| {
            let c = in_init_mode(lib);
            let start = Instant::now();
            for &(name, value) in sets {
                assert_eq!(lib.set_real(c, &[name], &[value]), OK, "{name}");
                let (s, v) = lib.get_real(c, &[get]);
                assert_eq!(s, OK);
                std::hint::black_box(v);
            }
            let t = start.elapsed().as_secs_f64();
            lib.free(c);
            t
        })
        .collect();
    median(samples)
}

/// Median of 41 state round trips (get, serialize, deserialize, set) of a running instance.
fn round_trip(lib: &Lib, c: fmi2Component) -> f64 {
    let a = &lib.api;
    let mut s: fmi2FMUstate = null_mut();
    let mut d: fmi2FMUstate = null_mut();
    let t = median(
        (0..41)
            .map(|_| unsafe {
                let start = Instant::now();
                assert_eq!(a.fmi2GetFMUstate(c, &mut s), OK);
                let mut size = 0;
                assert_eq!(a.fmi2SerializedFMUstateSize(c, s, &mut size), OK);
                let mut bytes = vec![0i8; size];
                assert_eq!(a.fmi2SerializeFMUstate(c, s, bytes.as_mut_ptr(), size), OK);
                assert_eq!(a.fmi2DeSerializeFMUstate(c, bytes.as_ptr(), size, &mut d), OK);
                assert_eq!(a.fmi2SetFMUstate(c, d), OK);
                start.elapsed().as_secs_f64()
            })
            .collect(),
    );
    unsafe {
        a.fmi2FreeFMUstate(c, &mut s);
        a.fmi2FreeFMUstate(c, &mut d);
    }
    t
}

fn main() {
    let plant = Lib::packaged("CranePlant");
    let plant_sets: Vec<(&str, f64)> = vec![
        ("m_T", 1510.0),
        ("J_Lx", 251.0),
        ("s_L", 0.61),
        ("d_T", 501.0),
        ("d_C", 1001.0),
        ("m_L", 931.0),
        ("l_R0", 4.86),
        ("F_coulomb_T", 251.0),
        ("F_static_T", 351.0),
        ("y_T_0", 0.1),
        ("phi_R_0", 0.01),
        ("max_substep", 1e-3),
    ];
    let t = interleaved(&plant, &plant_sets, "y_T", 9);
    println!("plant: 12 Set (parameters) + 12 Get (y_T) in init mode:        {:9.3} ms", t * 1e3);
    let pc = plant.ready("bench");
    assert_eq!(plant.set_real(pc, &["tau_MT"], &[2.0]), OK);
    for k in 0..100 {
        assert_eq!(plant.step(pc, k as f64 * 1e-3, 1e-3), OK);
    }
    println!("plant state round trip (get, serialize, deserialize, set):      {:9.3} us", round_trip(&plant, pc) * 1e6);
    plant.free(pc);

    let ctrl = Lib::packaged("CraneController");
    // Twelve design parameters, each changed slightly from its default.
    let params: Vec<(&str, f64)> = fmu_tests::DESIGN_PARAMETERS.to_vec();
    // The measurements (q slightly off rest, q' = 0), then the scheduling inputs and targets.
    let measured = [0.01, 0.001, 0.001, 0.001, 0.0, 0.0, 0.0, 0.0];
    let mut inputs: Vec<(&str, f64)> = crane_interface::MEASUREMENTS.iter().map(|s| s.name).zip(measured).collect();
    inputs.extend([("m_L", 931.0), ("l_R0", 4.86), ("y_L_target", 0.0), ("phi_L_target", 0.0)]);
    for (what, sets) in [("design parameters", &params), ("inputs", &inputs)] {
        for get in ["tau_MT", "k_y[1]"] {
            let t = interleaved(&ctrl, sets, get, 9);
            println!("12 Set ({what:17}) + 12 Get ({get:6}) in init mode: {:9.3} ms", t * 1e3);
        }
    }

    let exit = median(
        (0..9)
            .map(|_| {
                let c = in_init_mode(&ctrl);
                let start = Instant::now();
                assert_eq!(ctrl.exit(c), OK);
                let t = start.elapsed().as_secs_f64();
                ctrl.free(c);
                t
            })
            .collect(),
    );
    println!("fmi2ExitInitializationMode (design + certificate):             {:9.3} ms", exit * 1e3);

    let c = ctrl.ready("bench");
    assert_eq!(ctrl.set_real(c, &["y_L_target"], &[2.0]), OK);
    for k in 0..100 {
        assert_eq!(ctrl.step(c, k as f64 * 1e-3, 1e-3), OK);
    }
    let a = &ctrl.api;
    let mut s: fmi2FMUstate = null_mut();
    let round_trip = round_trip(&ctrl, c);
    println!("controller state round trip (get, serialize, deserialize, set): {:9.3} us", round_trip * 1e6);
    let get_set = median(
        (0..41)
            .map(|_| unsafe {
                let start = Instant::now();
                assert_eq!(a.fmi2GetFMUstate(c, &mut s), OK);
                assert_eq!(a.fmi2SetFMUstate(c, s), OK);
                start.elapsed().as_secs_f64()
            })
            .collect(),
    );
    println!("controller fmi2GetFMUstate + fmi2SetFMUstate:                  {:9.3} us", get_set * 1e6);
    unsafe {
        a.fmi2FreeFMUstate(c, &mut s);
    }
    ctrl.free(c);
}
