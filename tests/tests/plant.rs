//! The packaged CranePlant FMU, driven through FMI by an independent importer: its physics
//! against the paper's linear model and first principles, its numerics, its FMI behaviour.

use fmi::fmi2::instance::Common;
use fmi::traits::FmiStatus;
use fmu_tests::paper::{paper_state_space, NOMINAL, P};
use fmu_tests::{import, new_sim, Sim, PLANT_STATE};
use nalgebra::{SMatrix, SVector};

type Vec8 = SVector<f64, 8>;

const FRICTIONLESS: [(&str, bool); 1] = [("friction_enabled", false)];
const INITIAL: [&str; 8] = ["y_T_0", "phi_R_0", "b_C_0", "phi_L_0", "v_T_0", "omega_R_0", "v_C_0", "omega_L_0"];

fn state(sim: &mut Sim) -> Vec8 {
    Vec8::from_column_slice(&sim.get_many(PLANT_STATE))
}

/// The map of one communication step h around rest, measured column by column through
/// FMI, equals exp(A h) and ∫exp(A s) ds B of the paper's linear model.
#[test]
fn linearisation_at_rest_equals_the_papers_model() {
    let fmu = import("CranePlant");
    let h = 1e-3;
    let eps = 1e-6;
    let (a, b) = paper_state_space(&NOMINAL);
    // exp of the augmented matrix [[A h, B h], [0, 0]] gives both discrete matrices.
    let mut aug = SMatrix::<f64, 10, 10>::zeros();
    aug.fixed_view_mut::<8, 8>(0, 0).copy_from(&(a * h));
    aug.fixed_view_mut::<8, 2>(0, 8).copy_from(&(b * h));
    let e = aug.exp();
    let (phi, gamma) = (e.fixed_view::<8, 8>(0, 0).into_owned(), e.fixed_view::<8, 2>(0, 8).into_owned());

    let mut worst: f64 = 0.0;
    for (i, &initial) in INITIAL.iter().enumerate() {
        let mut sim = new_sim(&fmu, &format!("lin-x{i}"));
        sim.initialise(&[(initial, eps)], &FRICTIONLESS);
        sim.step(h);
        let measured = state(&mut sim) / eps;
        let expected = phi.column(i);
        for r in 0..8 {
            let err = (measured[r] - expected[r]).abs() / (1.0 + expected[r].abs());
            worst = worst.max(err);
            assert!(err < 1e-5, "dx{r}/dx{i}: FMU {} vs paper {}", measured[r], expected[r]);
        }
    }
    for (j, (input, k_g)) in [("tau_MT", NOMINAL.k_gt), ("tau_MC", NOMINAL.k_gc)].into_iter().enumerate() {
        let force = 1.0;
        let mut sim = new_sim(&fmu, &format!("lin-u{j}"));
        sim.initialise(&[], &FRICTIONLESS);
        sim.set(input, force / k_g);
        sim.step(h);
        let measured = state(&mut sim) / force;
        for r in 0..8 {
            let expected = gamma[(r, j)];
            let err = (measured[r] - expected).abs() / (expected.abs() + 1e-12);
            worst = worst.max(err.min(1.0));
            assert!(
                (measured[r] - expected).abs() <= 1e-6 * expected.abs() + 1e-15,
                "dx{r}/du{j}: FMU {} vs paper {expected}",
                measured[r]
            );
        }
    }
    println!("largest relative deviation from the paper's linear model: {worst:.2e}");
}

/// Kinetic plus potential energy from the measured state, by the geometry of the design
/// note §1 differentiated by hand. The trolley position x[0] enters neither: no force
/// depends on where the trolley stands.
fn energy(p: &P, x: &Vec8) -> f64 {
    let (pr, bc, pl) = (x[1], x[2], x[3]);
    let (vt, wr, vc, wl) = (x[4], x[5], x[6], x[7]);
    let y_dot = vt + p.l * pr.cos() * wr + vc * pl.cos() - bc * pl.sin() * wl + p.s_l * pl.cos() * wl;
    let z_dot = p.l * pr.sin() * wr + vc * pl.sin() + bc * pl.cos() * wl + p.s_l * pl.sin() * wl;
    let z = -p.l * pr.cos() + bc * pl.sin() - p.s_l * pl.cos();
    0.5 * (p.m_t + p.j_mt * p.k_gt * p.k_gt) * vt * vt
        + 0.5 * p.j_mc * p.k_gc * p.k_gc * vc * vc
        + 0.5 * p.m_l * (y_dot * y_dot + z_dot * z_dot)
        + 0.5 * p.j_lx * wl * wl
        + p.m_l * p.g * z
}

/// Largest energy deviation over a 2 s frictionless, undamped swing, relative to the energy
/// of lifting the load by a rope length.
fn energy_drift(fmu: &fmi::fmi2::import::Fmi2Import, max_substep: f64) -> (f64, f64) {
    let mut sim = new_sim(fmu, &format!("energy-{max_substep}"));
    // Large angles, and a stroke wide enough that no end stop takes energy away: the
    // unstable b-axis carries the carriage about 7 m in these 2 s.
    sim.initialise(
        &[
            ("d_T", 0.0),
            ("d_C", 0.0),
            ("phi_R_0", 0.3),
            ("phi_L_0", -0.2),
            ("b_C_0", 0.05),
            ("b_C_min", -10.0),
            ("b_C_max", 10.0),
            ("max_substep", max_substep),
        ],
        &FRICTIONLESS,
    );
    let p = P { d_t: 0.0, d_c: 0.0, ..NOMINAL };
    let e0 = energy(&p, &state(&mut sim));
    let scale = NOMINAL.m_l * NOMINAL.g * NOMINAL.l;
    let mut worst: f64 = 0.0;
    let mut swing: f64 = 0.0;
    for _ in 0..200 {
        sim.run(1e-3, 10);
        let x = state(&mut sim);
        swing = swing.max(x[1].abs());
        worst = worst.max((energy(&p, &x) - e0).abs() / scale);
        assert!(!sim.get_bool("end_stop_C") && !sim.get_bool("end_stop_T"));
    }
    (worst, swing)
}

#[test]
fn energy_is_conserved_in_a_frictionless_undamped_swing() {
    let fmu = import("CranePlant");
    let (drift, swing) = energy_drift(&fmu, 1e-3);
    let (drift_half, _) = energy_drift(&fmu, 5e-4);
    println!(
        "energy drift over 2 s: {drift:.2e} (substep 1 ms), {drift_half:.2e} (0.5 ms) of m_L g l_R0; rope swing up to {swing:.3} rad"
    );
    assert!(swing > 0.25, "the test must exercise the nonlinear range");
    assert!(drift < 1e-7, "energy drift {drift:e}");
    // What drift there is, is the integrator's: fourth order, so halving the substep
    // divides it by about 16. A modelling error would not shrink.
    assert!(drift_half < drift / 10.0, "{drift_half:e} vs {drift:e}");

    // With the drives' viscous damping, energy can only decrease.
    let mut damped = new_sim(&fmu, "energy-damped");
    damped.initialise(
        &[("phi_R_0", 0.3), ("phi_L_0", -0.2), ("b_C_0", 0.05), ("b_C_min", -5.0), ("b_C_max", 5.0)],
        &FRICTIONLESS,
    );
    let scale = NOMINAL.m_l * NOMINAL.g * NOMINAL.l;
    let mut last = energy(&NOMINAL, &state(&mut damped));
    for _ in 0..100 {
        damped.run(1e-3, 10);
        let e = energy(&NOMINAL, &state(&mut damped));
        assert!(e <= last + 1e-9 * scale, "energy rose from {last} to {e}");
        last = e;
    }
}

/// A constant carriage torque holds the load at the static equilibrium of §2:
/// φ_R = 0, sin φ_L = F_MC/(m_L g), b_C = −s_L tan φ_L. The b-axis is open-loop unstable, so
/// the equilibrium is approached under a stabilising state feedback around the predicted
/// point; it settles there with zero feedback only if the plant's equilibrium is that one.
#[test]
fn a_constant_carriage_torque_settles_to_the_static_equilibrium() {
    let fmu = import("CranePlant");
    let p = NOMINAL;
    let phi_l = 6f64.to_radians();
    let force = p.m_l * p.g * phi_l.sin();
    let tau0 = force / p.k_gc;
    let x_eq = Vec8::from_column_slice(&[0.0, 0.0, -p.s_l * phi_l.tan(), phi_l, 0.0, 0.0, 0.0, 0.0]);
    // LQR gains of the full linear model (Bryson weights), u = [F_MT, F_MC].
    #[rustfmt::skip]
    let k = SMatrix::<f64, 2, 8>::from_row_slice(&[
        5.999e3, -7.752e4, 6.476e3, 4.993e3, 1.2168e4, 1.2046e3, 1.2387e3, 4.356e2,
        9.418e1, -1.3364e5, 2.6423e5, 7.8863e4, 2.877e2, -1.0480e4, 3.4237e4, -2.5790e4,
    ]);
    let (a, b) = paper_state_space(&p);
    let closed = a - b * k;
    let slowest = closed.complex_eigenvalues().iter().map(|l| l.re).fold(f64::MIN, f64::max);
    assert!(slowest < -0.3, "the test's feedback must stabilise the linear model ({slowest})");

    let mut sim = new_sim(&fmu, "equilibrium");
    sim.initialise(&[], &FRICTIONLESS);
    let h = 1e-3;
    let mut u = SVector::<f64, 2>::zeros();
    for _ in 0..40_000 {
        let x = state(&mut sim);
        u = -k * (x - x_eq);
        sim.set("tau_MT", u[0] / p.k_gt);
        sim.set("tau_MC", tau0 + u[1] / p.k_gc);
        sim.step(h);
    }
    let x = state(&mut sim);
    println!("settled state {:?}, feedback force {:?} N", x.as_slice(), u.as_slice());
    assert!((x - x_eq).amax() < 1e-8, "settled at {x} instead of {x_eq}");
    assert!(u.amax() < 1e-3, "a residual feedback force {u} means another equilibrium");
    // The load's centre stays under the rope end: y_L = y_T + l sin φ_R + b_C cos φ_L + s_L sin φ_L = 0.
    assert!(sim.get("y_L").abs() < 1e-8);
}

fn run_with_step(fmu: &fmi::fmi2::import::Fmi2Import, h: f64, every: f64, t_end: f64) -> Vec<Vec<f64>> {
    let mut sim = new_sim(fmu, &format!("step-{h}"));
    sim.initialise(&[("phi_R_0", 0.05), ("phi_L_0", 0.02)], &[]);
    sim.set("tau_MT", 5.0);
    sim.set("tau_MC", 0.5);
    let per_sample = (every / h).round() as usize;
    let samples = (t_end / every).round() as usize;
    let mut out = Vec::new();
    for _ in 0..samples {
        sim.run(h, per_sample);
        out.push(sim.get_many(PLANT_STATE));
    }
    out
}

#[test]
fn communication_steps_of_1_ms_and_10_ms_agree() {
    let fmu = import("CranePlant");
    let fine = run_with_step(&fmu, 1e-3, 0.01, 3.0);
    let coarse = run_with_step(&fmu, 1e-2, 0.01, 3.0);
    let mut worst: f64 = 0.0;
    for (a, b) in fine.iter().zip(&coarse) {
        for (x, y) in a.iter().zip(b) {
            worst = worst.max((x - y).abs());
        }
    }
    println!("largest difference 1 ms vs 10 ms communication steps over 3 s: {worst:.2e}");
    assert!(worst < 1e-9, "{worst}");
    // The run must have moved, with friction on, for the comparison to mean anything.
    assert!(fine.last().unwrap()[0].abs() > 0.01);
}

#[test]
fn two_instances_are_independent() {
    let fmu = import("CranePlant");
    let alone = |m_l: f64, name: &str| {
        let mut s = new_sim(&fmu, name);
        s.initialise(&[("m_L", m_l), ("phi_R_0", 0.05)], &[]);
        s.set("tau_MT", 3.0);
        s.run(1e-3, 500);
        s.get_many(PLANT_STATE)
    };
    let a_alone = alone(930.0, "a-alone");
    let b_alone = alone(2000.0, "b-alone");
    let mut a = new_sim(&fmu, "a");
    let mut b = new_sim(&fmu, "b");
    a.initialise(&[("m_L", 930.0), ("phi_R_0", 0.05)], &[]);
    b.initialise(&[("m_L", 2000.0), ("phi_R_0", 0.05)], &[]);
    a.set("tau_MT", 3.0);
    b.set("tau_MT", 3.0);
    for _ in 0..500 {
        a.step(1e-3);
        b.step(1e-3);
    }
    let (a_x, b_x) = (a.get_many(PLANT_STATE), b.get_many(PLANT_STATE));
    assert_eq!(
        a_x.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        a_alone.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
    );
    assert_eq!(
        b_x.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        b_alone.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
    );
    assert_ne!(a_x, b_x);
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn fmu_state_get_set_and_serialisation_continue_bit_identically() {
    let fmu = import("CranePlant");
    let mut sim = new_sim(&fmu, "state");
    sim.initialise(&[("phi_R_0", 0.05), ("m_L", 1200.0)], &[]);
    sim.set("tau_MT", 4.0);
    sim.run(1e-3, 700);
    let saved = sim.instance.get_fmu_state().expect("fmi2GetFMUstate");
    let bytes = sim.instance.serialize_fmu_state(&saved).expect("fmi2SerializeFMUstate");
    let t_saved = sim.time;
    sim.run(1e-3, 700);
    let reference = sim.get_many(PLANT_STATE);

    // Roll back in the same instance.
    assert!(!sim.instance.set_fmu_state(&saved).is_error());
    sim.time = t_saved;
    sim.run(1e-3, 700);
    assert_eq!(bits(&sim.get_many(PLANT_STATE)), bits(&reference));

    // Continue in a fresh instance from the serialized bytes (nominal parameters there:
    // the state carries m_L = 1200 kg and the input).
    let mut fresh = new_sim(&fmu, "state-fresh");
    fresh.initialise(&[], &[]);
    let restored = fresh.instance.deserialize_fmu_state(&bytes).expect("fmi2DeSerializeFMUstate");
    assert!(!fresh.instance.set_fmu_state(&restored).is_error());
    fresh.time = t_saved;
    assert_eq!(fresh.get("m_L_meas"), 1200.0);
    fresh.run(1e-3, 700);
    assert_eq!(bits(&fresh.get_many(PLANT_STATE)), bits(&reference));
}

#[test]
fn end_stops_hold_the_drives_inside_their_travel() {
    let fmu = import("CranePlant");
    let mut sim = new_sim(&fmu, "stops");
    // The open-loop unstable b-axis drives the carriage into a stop within 1.4 s: the
    // load's weight pushes it with about m_L g phi_L = 900 N, more than its static friction.
    sim.initialise(&[("phi_L_0", 0.1)], &[]);
    // Steps that end with the carriage on the stop, and of those with it at rest there.
    let (mut on_stop, mut held) = (0, 0);
    for _ in 0..5000 {
        sim.step(1e-3);
        let (b, v) = (sim.get("b_C"), sim.get("v_C"));
        assert!((-0.3..=0.3).contains(&b), "b_C = {b} beyond the stroke");
        if b.abs() == 0.3 {
            // On the stop the carriage never moves outwards.
            assert!(v * b <= 0.0, "at {} s on the stop at b_C = {b} with v_C = {v}", sim.time);
            assert!(sim.get_bool("end_stop_C"), "on the stop without end_stop_C at {} s", sim.time);
            on_stop += 1;
            held += usize::from(v == 0.0);
        }
    }
    println!("on the stop {on_stop} of 5000 steps, at rest there in {held}");
    // The load keeps pushing, so once there the carriage stays, at rest (the stop is rigid and
    // inelastic); it arrives within half the run (measured 1.375 s).
    assert!(on_stop >= 2500 && held == on_stop, "{on_stop} steps on the stop, {held} at rest");

    let mut trolley = new_sim(&fmu, "trolley-stop");
    trolley.initialise(&[("y_T_max", 0.5)], &[]);
    trolley.set("tau_MT", 20.0);
    trolley.run(1e-3, 4000);
    assert_eq!(trolley.get("y_T"), 0.5);
    assert!(trolley.get_bool("end_stop_T"));
    assert_eq!(trolley.get("v_T"), 0.0);
    // The load keeps swinging after the trolley stops.
    assert!(trolley.get("omega_R").abs() > 1e-3);
}

#[test]
fn encoders_quantise_and_measurements_carry_their_errors() {
    let fmu = import("CranePlant");
    let mut sim = new_sim(&fmu, "encoders");
    sim.initialise(
        &[
            ("encoder_resolution_position", 1e-4),
            ("encoder_resolution_angle", 0.01f64.to_radians()),
            ("phi_R_0", 0.0123456),
            ("y_T_0", 1.23456789),
            ("m_L_meas_error", 0.03),
        ],
        &[],
    );
    let y = sim.get("y_T");
    assert!(((y / 1e-4).round() * 1e-4 - y).abs() < 1e-15 && (y - 1.23456789).abs() <= 0.5e-4);
    let r = sim.get("phi_R");
    let q = 0.01f64.to_radians();
    assert!(((r / q).round() * q - r).abs() < 1e-15 && (r - 0.0123456).abs() <= 0.5 * q);
    assert!((sim.get("m_L_meas") - 930.0 * 1.03).abs() < 1e-9);
    assert_eq!(sim.get("l_R0_meas"), 4.85);
}

#[test]
fn bad_parameters_and_inputs_are_refused_with_a_clear_error() {
    let fmu = import("CranePlant");
    let mut sim = new_sim(&fmu, "refuse");
    assert!(!sim.try_set("m_L", -5.0), "negative mass");
    let mut sim = new_sim(&fmu, "refuse-2");
    assert!(!sim.try_set("l_R0", 0.0), "zero rope length");
    let mut sim = new_sim(&fmu, "refuse-3");
    sim.initialise(&[], &[]);
    assert!(!sim.try_set("tau_MT", f64::NAN), "NaN torque");
    // Relations between parameters are checked at initialisation.
    let mut sim = new_sim(&fmu, "refuse-4");
    sim.set("b_C_0", 0.5);
    sim.instance.setup_experiment(None, 0.0, None).unwrap();
    sim.instance.enter_initialization_mode().unwrap();
    assert!(sim.instance.exit_initialization_mode().is_err(), "initial carriage outside its stroke");
}
