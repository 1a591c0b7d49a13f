//! Encoders only: the plant's `velocity_output` through FMI, and the
//! controller's `velocity_source = estimated` in closed loop on fig8 with the mismatch
//! variant (0.1 mm / 0.01 deg encoders), against the same loop fed the differenced or
//! noisy velocities directly.

use std::path::PathBuf;

use fmi::fmi2::instance::Common;
use fmi::traits::FmiStatus;
use fmu_tests::{import, new_sim, Sim};
use runner::cosim::{self, Fmus};
use runner::scenario::{self, Scenario, Value, Variant};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn fmus() -> Fmus {
    fmu_tests::require_artifacts();
    Fmus::load(&root().join("dist"), &root().join("scenarios")).expect("./package.sh builds dist/")
}

const ENCODERS: [(&str, f64); 2] =
    [("encoder_resolution_position", 1e-4), ("encoder_resolution_angle", 1.7453292519943296e-4)];

fn plant(sim: &mut Sim, velocity_output: i32) {
    for (n, v) in ENCODERS {
        sim.set(n, v);
    }
    sim.set_integer("velocity_output", velocity_output);
    sim.start().expect("initialisation");
}

const Q: [&str; 4] = ["y_T", "phi_R", "b_C", "phi_L"];
const QD: [&str; 4] = ["v_T", "omega_R", "v_C", "omega_L"];

#[test]
fn differenced_velocities_are_the_count_steps_of_the_last_communication_step() {
    let fmu = import("CranePlant");
    let mut sim = new_sim(&fmu, "differenced");
    plant(&mut sim, 1);
    // At initialisation no previous count exists: the initial velocities.
    assert_eq!(sim.get_many(&QD), vec![0.0; 4]);
    sim.set("tau_MT", 15.0);
    sim.set("tau_MC", 2.0);
    let mut before = sim.get_many(&Q);
    let (mut steps, mut moved) = (0, 0);
    for k in 0..1500 {
        // Communication steps of 1 ms and 2 ms: the difference is over the step taken.
        let h = if k % 3 == 0 { 2e-3 } else { 1e-3 };
        sim.step(h);
        let (q, v) = (sim.get_many(&Q), sim.get_many(&QD));
        for i in 0..4 {
            assert_eq!(v[i], (q[i] - before[i]) / h, "{} at {} s", QD[i], sim.time);
            moved += usize::from(v[i] != 0.0);
        }
        steps += 1;
        before = q;
    }
    assert!(moved > 1000, "the counts must move ({moved} non-zero differences in {steps} steps)");
}

/// The noisy velocities of `n` steps from the current state.
fn noisy_run(sim: &mut Sim, n: usize) -> Vec<u64> {
    let mut out = Vec::new();
    for _ in 0..n {
        sim.step(1e-3);
        out.extend(sim.get_many(&QD).iter().map(|x| x.to_bits()));
    }
    out
}

#[test]
fn noisy_velocities_repeat_after_reset_and_from_a_saved_state() {
    let fmu = import("CranePlant");
    let mut sim = new_sim(&fmu, "noisy");
    plant(&mut sim, 2);
    sim.set("tau_MT", 5.0);
    let exact_start = sim.get_many(&QD);
    let first = noisy_run(&mut sim, 300);
    let saved = sim.instance.get_fmu_state().expect("fmi2GetFMUstate");
    let t_saved = sim.time;
    let second = noisy_run(&mut sim, 300);

    // The noise has the configured spread (1e-3 by default) around the exact velocity.
    let mut exact = new_sim(&fmu, "noisy-exact");
    plant(&mut exact, 0);
    exact.set("tau_MT", 5.0);
    let truth = noisy_run(&mut exact, 300);
    let dev: Vec<f64> = first.iter().zip(&truth).map(|(a, b)| f64::from_bits(*a) - f64::from_bits(*b)).collect();
    let rms = (dev.iter().map(|d| d * d).sum::<f64>() / dev.len() as f64).sqrt();
    assert!((0.8e-3..1.2e-3).contains(&rms), "noise rms {rms}");
    assert_ne!(exact_start, vec![0.0; 4], "the initial outputs carry noise too");

    // Rolled back: the same continuation.
    assert!(!sim.instance.set_fmu_state(&saved).is_error());
    sim.time = t_saved;
    assert_eq!(noisy_run(&mut sim, 300), second);

    // fmi2Reset: the same sequence from the seed; another seed: another sequence.
    sim.instance.reset().expect("fmi2Reset");
    plant(&mut sim, 2);
    sim.set("tau_MT", 5.0);
    assert_eq!(sim.get_many(&QD), exact_start);
    assert_eq!(noisy_run(&mut sim, 300), first);
    let mut other = new_sim(&fmu, "noisy-seed");
    other.set_integer("velocity_noise_seed", 12345);
    plant(&mut other, 2);
    other.set("tau_MT", 5.0);
    assert_ne!(noisy_run(&mut other, 300), first);
}

#[test]
fn the_high_pass_measures_what_lies_above_20_hz() {
    let step = 1e-3;
    let t = |k: usize| k as f64 * step;
    // 1 Hz of amplitude 10 and 100 Hz of amplitude 1 (rms 0.707).
    let x: Vec<f64> = (0..20_000)
        .map(|k| 10.0 * (std::f64::consts::TAU * t(k)).sin() + (std::f64::consts::TAU * 100.0 * t(k)).sin())
        .collect();
    let rms = runner::metrics::rms_above_20_hz(&x, step);
    assert!((rms - 0.5f64.sqrt()).abs() < 0.02, "{rms}");
}

struct Measured {
    noise: [f64; 2],
    y_max_mm: f64,
    phi_max_deg: f64,
    phi_late_deg: f64,
    y_late_mm: f64,
    torque: Vec<u64>,
}

fn run(fmus: &Fmus, s: &Scenario) -> Result<Measured, String> {
    let trace = cosim::run(fmus, s, None, Variant::Mismatch, None).map_err(|e| e.to_string())?;
    let max_abs = |x: &[f64]| x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let (ey, ephi) = (trace.column("e_y"), trace.column("e_phi"));
    let late = ey.len() - 10_000;
    let (tau_t, tau_c) = (trace.column("tau_MT"), trace.column("tau_MC"));
    let m = Measured {
        noise: [runner::metrics::rms_above_20_hz(&tau_t, s.step), runner::metrics::rms_above_20_hz(&tau_c, s.step)],
        y_max_mm: 1e3 * max_abs(&ey),
        phi_max_deg: max_abs(&ephi).to_degrees(),
        phi_late_deg: max_abs(&ephi[late..]).to_degrees(),
        y_late_mm: 1e3 * max_abs(&ey[late..]),
        torque: tau_t.iter().chain(&tau_c).map(|x| x.to_bits()).collect(),
    };
    println!(
        "{}: torque noise > 20 Hz {:.3} / {:.3} N.m, y_L max {:.3} mm, phi_L max {:.4} deg, phi_L last 10 s {:.4} deg",
        s.name, m.noise[0], m.noise[1], m.y_max_mm, m.phi_max_deg, m.phi_late_deg
    );
    Ok(m)
}

/// The published goal for encoders only (README, "Encoders only"): torque noise above 20 Hz
/// at most 0.3 N·m (trolley) and 0.1 N·m (carriage), errors within twice the fig8 mismatch
/// goals of the README's goals table. A pin of published behaviour, not a band around a
/// measurement.
fn meets_the_goals(m: &Measured) -> bool {
    // Twice y_L max and steady 0.5 mm, φ_L max 0.03°, φ_L steady 0.005°. The README says the
    // φ_L steady error meets its goal by a hair (0.0098° measured; 0.0105° with the rope's
    // moment drift at the load's 1 N·m): the test holds the goal, whatever the margin.
    m.noise[0] <= 0.3
        && m.noise[1] <= 0.1
        && m.y_max_mm <= 1.0
        && m.y_late_mm <= 1.0
        && m.phi_max_deg <= 0.06
        && m.phi_late_deg <= 0.01
}

fn with(s: &Scenario, name: &str, velocity_output: i64, velocity_source: i64) -> Scenario {
    let mut s = s.clone();
    s.name = name.into();
    s.plant.insert("velocity_output".into(), Value::Int(velocity_output));
    s.controller.insert("velocity_source".into(), Value::Int(velocity_source));
    s
}

#[test]
fn the_estimator_meets_the_encoder_goals_where_the_differenced_or_noisy_velocities_do_not() {
    let fmus = fmus();
    let base = scenario::find(&root().join("scenarios"), "fig8-encoders").unwrap();
    assert_eq!(base.variants, vec![Variant::Mismatch]);
    let estimated = run(&fmus, &with(&base, "differenced-estimated", 1, 1)).unwrap();
    assert!(meets_the_goals(&estimated));

    // The same loop reading the differenced counts as velocities: the counts' steps of
    // 0.1 m/s reach the torques, which chatter, and the envelope's re-planning keeps the run
    // going with the load held far off. Measured: trolley torque noise 14.1 N·m (goal 0.3),
    // φ_L in the last 10 s 5.74° (goal 0.01°); the bands are 10 × and 100 × the goals, so a
    // run that fails for another reason, or that merely misses a goal, fails the test.
    // (The law alone: the supervision would flag the differenced velocities and stop.)
    let mut alone = with(&base, "differenced-measured", 1, 0);
    alone.controller.insert("supervision".into(), Value::Bool(false));
    let differenced = run(&fmus, &alone).unwrap();
    assert!(differenced.noise[0] > 3.0 && differenced.phi_late_deg > 1.0, "differenced velocities used directly");

    // Noisy velocities: used directly, the torques chatter; the estimator never reads them,
    // so its run is bit for bit the one with differenced (or exact) velocities.
    let noisy_measured = run(&fmus, &with(&base, "noisy-measured", 2, 0)).unwrap();
    assert!(!meets_the_goals(&noisy_measured) && noisy_measured.noise[0] > 1.0);
    let noisy_estimated = run(&fmus, &with(&base, "noisy-estimated", 2, 1)).unwrap();
    assert_eq!(noisy_estimated.torque, estimated.torque);

    // Exact velocities (today's plant and default controller), for the record.
    let exact = run(&fmus, &with(&base, "exact-measured", 0, 0)).unwrap();
    assert!(meets_the_goals(&exact));
}

#[test]
fn a_restored_fmu_state_continues_the_estimator_bit_identically() {
    let fmu = import("CraneController");
    let mut sim = new_sim(&fmu, "estimator-state");
    sim.set_integer("velocity_source", 1);
    sim.set("certificate_friction", 1.2);
    sim.start().expect("initialisation");
    sim.set("m_L", 930.0);
    sim.set("l_R0", 4.85);
    sim.set("y_L_target", 0.5);
    let drive = |sim: &mut Sim, n: usize| -> Vec<u64> {
        let mut out = Vec::new();
        for k in 0..n {
            // Positions that move; the velocity inputs carry garbage the estimator ignores.
            let t = sim.time;
            sim.set("y_T", 0.1 * (t * 0.5).sin());
            sim.set("phi_R", 1e-3 * (t * 1.4).sin());
            sim.set("v_T", if k % 2 == 0 { 7.0 } else { -7.0 });
            sim.step(1e-3);
            out.push(sim.get("tau_MT").to_bits());
            out.push(sim.get("tau_MC").to_bits());
        }
        out
    };
    drive(&mut sim, 400);
    let saved = sim.instance.get_fmu_state().expect("fmi2GetFMUstate");
    let t_saved = sim.time;
    let reference = drive(&mut sim, 400);
    assert!(!sim.instance.set_fmu_state(&saved).is_error());
    sim.time = t_saved;
    assert_eq!(drive(&mut sim, 400), reference);
}

/// The certificates check the loop with the estimator in it: at rest it holds 1.2 × the
/// model's friction, not the default 1.5 × that measured velocities hold, so switching to
/// the estimator alone is refused at fmi2ExitInitializationMode (the message, which names
/// velocity_source, is tested in certificate.rs) until certificate_friction accepts it.
#[test]
fn the_estimator_is_refused_where_its_rest_loop_is_not_certified() {
    let fmu = import("CraneController");
    let mut sim = new_sim(&fmu, "estimator-refused");
    sim.set_integer("velocity_source", 1);
    let err = sim.start().expect_err("the default certificate_friction refuses the estimator");
    assert!(err.contains("fmi2ExitInitializationMode"), "{err}");
    let mut sim = new_sim(&fmu, "estimator-accepted");
    sim.set_integer("velocity_source", 1);
    sim.set("certificate_friction", 1.2);
    sim.start().expect("1.2 x is certified");
    let mut sim = new_sim(&fmu, "measured");
    sim.start().expect("measured velocities hold the default 1.5 x");
}

/// sliding_gains (on by default) blends by each drive's speed; the estimate at rest would keep
/// switching the tables, so with velocity_source = estimated the stiff table runs alone: the
/// torques are those of sliding_gains = false, bit for bit.
#[test]
fn sliding_gains_are_not_used_with_estimated_velocities() {
    let fmus = fmus();
    let base = scenario::find(&root().join("scenarios"), "fig8-encoders").unwrap();
    let default = run(&fmus, &with(&base, "estimated-default", 1, 1)).unwrap();
    let mut stiff = with(&base, "estimated-stiff", 1, 1);
    stiff.controller.insert("sliding_gains".into(), Value::Bool(false));
    assert_eq!(run(&fmus, &stiff).unwrap().torque, default.torque);
}
