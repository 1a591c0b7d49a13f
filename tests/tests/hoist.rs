//! The hoisting plant (hoist = true) through its packaged FMU: a simple hoist controller
//! lifts the load, the FMU state round trip carries the hoist, the load changes through the
//! tunable m_L, and what the fixed-rope plant and Model Exchange refuse.

use fmi::fmi2::instance::{CoSimulation, Common};
use fmi::traits::FmiStatus;
use fmu_tests::{import, new_sim, Sim, PLANT_STATE};

const G: f64 = 9.81;
/// The nominal hoist drive: k_GH (rad/m).
const K_GH: f64 = 200.0;

/// A hoist controller as simple as it gets: gravity feedforward of the measured load
/// (m_L_meas) and a PD on the drum encoder's rope length and speed towards a reference that
/// ramps at `speed` (m/s); positive τ_MH lifts. Returns the largest |l_R − l_ref| over the run
/// and whether the rope ever went slack or hit a stop.
fn hoist_with_pd(sim: &mut Sim, from: f64, to: f64, speed: f64, seconds: f64) -> (f64, bool) {
    // Rope mode m_L + J_MH k_GH² ≈ 1330 kg at ω = 3 rad/s, critically damped, as motor torque.
    let (kp, kd) = (1330.0 * 9.0 / K_GH, 2.0 * 1330.0 * 3.0 / K_GH);
    let h = 1e-3;
    let (mut worst, mut trouble) = (0.0f64, false);
    for k in 0..(seconds / h) as usize {
        let t = k as f64 * h;
        let reference = if to < from { (from - speed * t).max(to) } else { (from + speed * t).min(to) };
        let (l, dl, m) = (sim.get("l_R0_meas"), sim.get("dl_R"), sim.get("m_L_meas"));
        let ramp = if reference == to { 0.0 } else { (to - from).signum() * speed };
        let tau = m * G / K_GH + kp * (l - reference) + kd * (dl - ramp);
        sim.set("tau_MH", tau);
        sim.step(h);
        worst = worst.max((sim.get("l_R") - reference).abs());
        trouble |= sim.get_bool("rope_slack") || sim.get_bool("end_stop_H");
    }
    (worst, trouble)
}

#[test]
fn a_pd_on_the_hoist_torque_lifts_the_load_from_6_m_to_3_m_and_holds_it() {
    let fmu = import("CranePlant");
    let mut sim = new_sim(&fmu, "hoist-pd");
    sim.initialise(&[("l_R0", 6.0), ("tau_MH", 930.0 * G / K_GH)], &[("hoist", true)]);
    let z0 = sim.get("z_L");
    let (worst, trouble) = hoist_with_pd(&mut sim, 6.0, 3.0, 0.3, 20.0);
    let l = sim.get("l_R");
    println!(
        "lifted to l_R = {l:.5} m, largest tracking error {:.2} mm, z_L {z0:.4} -> {:.4} m",
        worst * 1e3,
        sim.get("z_L")
    );
    assert!(!trouble, "no slack rope, no stop");
    // Held by static friction (F_static_H = 150 N) against a PD of 60 N.m/m at the motor,
    // i.e. 12 kN/m at the rope: within 150/12000 m = 12.5 mm, whatever the swing left.
    assert!((l - 3.0).abs() < 0.0125, "l_R = {l}");
    assert!(worst < 0.05, "tracking error {worst}");
    // The load rose by the rope it lost (it hangs nearly straight below the trolley).
    assert!((sim.get("z_L") - z0 - 3.0).abs() < 0.02, "z_L = {}", sim.get("z_L"));
    // Held still, the rope carries the load's weight.
    let f_r = sim.get("F_R");
    assert!((f_r - 930.0 * G).abs() < 0.01 * 930.0 * G, "F_R = {f_r}");
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

const HOIST_OUTPUTS: [&str; 7] = ["l_R", "dl_R", "z_L", "F_R", "m_L_meas", "l_R0_meas", "F_FH"];

#[test]
fn the_fmu_state_carries_the_hoist_and_a_picked_up_load() {
    let fmu = import("CranePlant");
    let mut sim = new_sim(&fmu, "hoist-state");
    sim.initialise(&[("phi_R_0", 0.05), ("tau_MH", 40.0)], &[("hoist", true)]);
    sim.run(1e-3, 300);
    // A pick-up: the tunable load mass between two steps; the load cell lags behind.
    sim.set("m_L", 1500.0);
    sim.set("tau_MH", 1500.0 * G / K_GH);
    sim.run(1e-3, 200);
    let lagging = sim.get("m_L_meas");
    assert!(930.0 < lagging && lagging < 1500.0, "m_L_meas = {lagging}");
    let saved = sim.instance.get_fmu_state().expect("fmi2GetFMUstate");
    let bytes = sim.instance.serialize_fmu_state(&saved).expect("fmi2SerializeFMUstate");
    let t_saved = sim.time;
    sim.run(1e-3, 500);
    let mut names: Vec<&str> = PLANT_STATE.to_vec();
    names.extend(HOIST_OUTPUTS);
    let reference = sim.get_many(&names);

    assert!(!sim.instance.set_fmu_state(&saved).is_error());
    sim.time = t_saved;
    sim.run(1e-3, 500);
    assert_eq!(bits(&sim.get_many(&names)), bits(&reference));

    // A fresh instance with the hoist on (the state belongs to the hoisting model) but the
    // initial load: the state brings the picked-up one and the load cell's lag.
    let mut fresh = new_sim(&fmu, "hoist-state-fresh");
    fresh.initialise(&[], &[("hoist", true)]);
    let restored = fresh.instance.deserialize_fmu_state(&bytes).expect("fmi2DeSerializeFMUstate");
    assert!(!fresh.instance.set_fmu_state(&restored).is_error());
    fresh.time = t_saved;
    assert_eq!(fresh.get("m_L_meas"), lagging);
    fresh.run(1e-3, 500);
    assert_eq!(bits(&fresh.get_many(&names)), bits(&reference));

    // fmi2Reset: the initial rope and load again.
    fresh.instance.reset().expect("fmi2Reset");
    fresh.start().unwrap();
    assert_eq!(fresh.get("l_R"), 4.85);
    assert_eq!(fresh.get("m_L_meas"), 930.0);
}

#[test]
fn the_fixed_rope_plant_refuses_a_load_change_and_reports_its_rope() {
    let fmu = import("CranePlant");
    let mut sim = new_sim(&fmu, "fixed-load");
    sim.initialise(&[], &[]);
    sim.step(1e-3);
    assert_eq!((sim.get("l_R"), sim.get("dl_R"), sim.get("F_R")), (4.85, 0.0, 0.0));
    assert!((sim.get("z_L") + 4.85 + 0.6).abs() < 1e-12, "z_L = {}", sim.get("z_L"));
    sim.set("m_L", 1200.0);
    let err = sim.instance.do_step(sim.time, 1e-3, true);
    assert!(err.is_err(), "a load change with hoist = false is refused");
}

#[test]
fn model_exchange_refuses_the_hoist_with_a_clear_message() {
    use fmu_tests::host::Host;
    use fmu_tests::raw::{Lib, ERROR, OK};
    let lib = Lib::packaged("CranePlant");
    let host = Host::new();
    let name = std::ffi::CString::new("hoist-me").unwrap();
    let kind = fmi_sys::fmi2::fmi2Type_fmi2ModelExchange;
    let c = lib.instantiate_with(Some(&name), kind, Some(&lib.guid), Some(host.callbacks()));
    assert!(!c.is_null());
    let vr = [lib.vr("hoist")];
    // SAFETY: c is a live instance of lib; the arrays outlive the call.
    assert_eq!(unsafe { lib.api.fmi2SetBoolean(c, vr.as_ptr(), 1, [1].as_ptr()) }, OK);
    assert_eq!((lib.setup(c), lib.enter(c)), (OK, OK));
    assert_eq!(lib.exit(c), ERROR);
    assert!(host.said(ERROR, &["hoist = true runs in Co-Simulation only"]), "{:?}", host.messages());
    lib.free(c);
}
