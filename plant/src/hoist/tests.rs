use super::model::*;
use super::*;
use crate::dynamics::{CraneParameters, Vec4};
use fmu::CoSimModel;

fn values_with(reals: &[(&str, f64)], friction: bool) -> Values {
    let mut v = Values::from_start(VARIABLES);
    v.set_boolean(HOIST_ON, true);
    v.set_boolean(FRICTION_ENABLED, friction);
    for &(name, x) in reals {
        v.set_real(fmu::RealRef::named(VARIABLES, name).unwrap(), x);
    }
    v
}

fn plant(reals: &[(&str, f64)], friction: bool) -> HoistPlant {
    HoistPlant::from_values(&values_with(reals, friction)).unwrap()
}

/// The 4-DOF coordinates' rows and columns of the 5-DOF model: [y_T, φ_R, b_C, φ_L].
const FOUR: [usize; 4] = [Y_T, PHI_R, B_C, PHI_L];

#[test]
fn with_the_rope_held_the_5_dof_equations_are_the_fixed_rope_ones() {
    let h = plant(&[], false);
    let fixed = CraneParameters::nominal();
    for (q4, qd4) in [
        (Vec4::new(0.3, 0.2, 0.1, -0.15), Vec4::new(0.5, -0.3, 0.05, 0.4)),
        (Vec4::new(-2.0, -0.7, -0.25, 0.9), Vec4::new(-0.1, 0.8, -0.2, -0.6)),
    ] {
        let q = Vec5::new(q4[0], fixed.l_R0, q4[1], q4[2], q4[3]);
        let qd = Vec5::new(qd4[0], 0.0, qd4[1], qd4[2], qd4[3]);
        let (m5, m4) = (h.crane.p.mass_matrix(&q), fixed.mass_matrix(&q4));
        let (h5, h4) = (h.crane.p.bias(&q, &qd), fixed.bias(&q4, &qd4));
        for r in 0..4 {
            assert!((h5[FOUR[r]] - h4[r]).abs() <= 1e-9 * (1.0 + h4[r].abs()), "h{r}: {} vs {}", h5[FOUR[r]], h4[r]);
            for c in 0..4 {
                let (a, b) = (m5[(FOUR[r], FOUR[c])], m4[(r, c)]);
                assert!((a - b).abs() <= 1e-9 * (1.0 + b.abs()), "M{r}{c}: {a} vs {b}");
            }
        }
    }
}

/// h = Ṁ q̇ − ∂T/∂q + ∂V/∂q with T = ½ q̇ᵀ M(q) q̇, every derivative by central differences
/// of M(q) and of the load height: Lagrange's equations taken numerically, beside the
/// closed form m_L Jᵀ(J̇ q̇ + g e_z).
#[test]
fn the_bias_is_lagranges_from_the_mass_matrix_and_the_potential() {
    let p = plant(&[], false).crane.p;
    let q = Vec5::new(0.4, 3.7, 0.25, -0.12, 0.3);
    let qd = Vec5::new(0.6, -0.8, 0.35, 0.07, -0.5);
    let eps = 1e-6;
    let dm = |k: usize| {
        let e = Vec5::ith(k, eps);
        (p.mass_matrix(&(q + e)) - p.mass_matrix(&(q - e))) / (2.0 * eps)
    };
    let mut expected = Vec5::zeros();
    for k in 0..5 {
        expected += dm(k) * qd * qd[k];
        expected[k] -= 0.5 * qd.dot(&(dm(k) * qd));
        let e = Vec5::ith(k, eps);
        expected[k] +=
            p.m_L * p.mechanics.g * (p.load_position(&(q + e)).1 - p.load_position(&(q - e)).1) / (2.0 * eps);
    }
    let h = p.bias(&q, &qd);
    for i in 0..5 {
        assert!((h[i] - expected[i]).abs() < 1e-5 * (1.0 + expected[i].abs()), "h{i}: {} vs {}", h[i], expected[i]);
    }
    // The rope's Coriolis term: a rope paid out while the load swings, 2 m_L l l̇ φ̇_R in the
    // φ_R row (at φ_R = 0, nothing else moving).
    let q0 = Vec5::new(0.0, 4.0, 0.0, 0.0, 0.0);
    let qd0 = Vec5::new(0.0, 0.5, 0.2, 0.0, 0.0);
    let coriolis = p.bias(&q0, &qd0)[PHI_R];
    assert!((coriolis - 2.0 * p.m_L * 4.0 * 0.5 * 0.2).abs() < 1e-9, "{coriolis}");
}

/// Steps of `dt` until `t_end` under constant forces; returns the final state and the
/// largest |E + k_GH τ_MH l_R − E_0| (the drive force's potential).
fn energy_drift(p: &HoistPlant, x0: HoistState, u: HoistForces, dt: f64, t_end: f64) -> (HoistState, f64, f64) {
    let e = |x: &HoistState| p.crane.p.energy(x) + u.hoist * x.q[ROPE] - u.trolley * x.q[Y_T] - u.carriage * x.q[B_C];
    let (e0, mut x, mut worst) = (e(&x0), x0, 0.0f64);
    for _ in 0..(t_end / dt).round() as usize {
        x = p.crane.rk4_step(&x, &u, dt).unwrap().0;
        worst = worst.max((e(&x) - e0).abs());
    }
    (x, worst, e0)
}

#[test]
fn energy_is_conserved_without_friction_and_damping_while_the_rope_length_swings() {
    let p = plant(
        &[
            ("d_T", 0.0),
            ("d_C", 0.0),
            ("d_H", 0.0),
            ("b_C_min", -10.0),
            ("b_C_max", 10.0),
            ("l_R_min", 0.1),
            ("l_R_max", 100.0),
        ],
        false,
    );
    let x0 = HoistState { q: Vec5::new(0.0, 4.0, 0.2, 0.02, 0.05), qd: Vec5::new(0.2, -0.1, 0.0, 0.0, 0.0) };
    // The static hoist force: the rope is drawn in and paid out by the swing (its
    // centrifugal and Coriolis terms), far from its stops.
    let u = HoistForces { trolley: 50.0, hoist: p.crane.p.m_L * 9.81, carriage: 0.0 };
    // 0.6 s: the carriage on a tilting load is open-loop unstable (b_C = 0, φ_L = 0 is a
    // saddle of the potential), the motion stays moderate for 0.6 s.
    let (x, drift, e0) = energy_drift(&p, x0, u, 1e-3, 0.6);
    assert!(x.q[B_C].abs() < 1.0 && (1.0..8.0).contains(&x.q[ROPE]), "no stop reached: {x:?}");
    let travelled = (x.q[ROPE] - x0.q[ROPE]).abs() + (x.q[PHI_R] - x0.q[PHI_R]).abs();
    assert!(travelled > 0.05, "the rope and the angle moved: {x:?}");
    println!("energy drift {drift:e} J of {e0:e} J over 0.6 s; final q = {:?}", x.q.as_slice());
    assert!(drift < 1e-8 * e0.abs(), "energy drift {drift:e} J of {e0:e} J");
}

/// Counts contact-flag changes of the rope while it is driven into a stop for 5 s.
#[test]
fn the_rope_stops_at_its_length_limits_once_without_chatter_and_holds_the_load() {
    let p = plant(&[("l_R0", 9.9), ("l_R_max", 10.0)], true);
    let mut values = values_with(&[("l_R0", 9.9), ("l_R_max", 10.0)], true);
    let mut hp = p;
    hp.start(&values).unwrap();
    let mut sensors = crate::CranePlant::new(&values).sensors;
    let mut changes = 0;
    let mut was = hp.contacts[1];
    // No torque: the load falls onto the lower stop (rope at l_R_max).
    for _ in 0..5000 {
        hp.step(&mut sensors, &mut values, 1e-3, 1.0).unwrap();
        changes += usize::from(hp.contacts[1] != was);
        was = hp.contacts[1];
        assert!(hp.x.q[ROPE] <= 10.0);
    }
    assert_eq!((changes, was), (1, true), "one contact, held");
    assert_eq!(hp.x.q[ROPE], 10.0);
    // Resting on the stop the rope carries the load's weight.
    let weight = hp.crane.p.m_L * 9.81;
    assert!((hp.rope_force - weight).abs() < 0.01 * weight, "F_R = {} vs m_L g = {weight}", hp.rope_force);
    assert!(values.boolean(END_STOP_H));
    // A strong lift drives it up to the upper stop.
    values.set_real(TAU_MH, 200.0);
    let mut changes = 0;
    for _ in 0..20000 {
        hp.step(&mut sensors, &mut values, 1e-3, 1.0).unwrap();
        changes += usize::from(hp.contacts[1] != was);
        was = hp.contacts[1];
        assert!(hp.x.q[ROPE] >= 1.0);
    }
    assert_eq!(hp.x.q[ROPE], 1.0);
    assert_eq!((changes, was), (2, true), "left the lower stop, reached the upper one");
}

#[test]
fn a_rope_driven_down_faster_than_gravity_is_reported_slack() {
    let mut values = values_with(&[("m_L", 50.0), ("J_Lx", 5.0)], true);
    let mut hp = HoistPlant::from_values(&values).unwrap();
    hp.start(&values).unwrap();
    let mut sensors = crate::CranePlant::new(&values).sensors;
    assert!(!hp.slack && hp.rope_force > 0.0);
    // The drive pays the rope out harder than the hook falls: the rope would push.
    values.set_real(TAU_MH, -60.0);
    let e = hp.step(&mut sensors, &mut values, 1e-3, 1.0).unwrap();
    assert!(e.slack_onset.is_some_and(|f| f < 0.0), "{e:?}");
    assert!(hp.slack && hp.rope_force < 0.0, "F_R = {}", hp.rope_force);
    assert!(values.boolean(ROPE_SLACK));
    assert!(values.real(F_R) < 0.0);
    // Held again: the flag drops.
    values.set_real(TAU_MH, 50.0 * 9.81 / 200.0);
    hp.step(&mut sensors, &mut values, 1e-3, 1.0).unwrap();
    assert!(!values.boolean(ROPE_SLACK), "F_R = {}", hp.rope_force);
}

#[test]
fn the_load_cell_follows_a_pick_up_with_its_lag_and_its_error() {
    let mut values = values_with(&[("m_L_meas_error", 0.02), ("T_load_cell", 0.5)], true);
    let mut hp = HoistPlant::from_values(&values).unwrap();
    hp.start(&values).unwrap();
    let mut sensors = crate::CranePlant::new(&values).sensors;
    // The hoist holds the new load as it is picked up.
    values.set_real(TAU_MH, 2000.0 * 9.81 / 200.0);
    values.set_real(M_L, 2000.0);
    for _ in 0..500 {
        hp.step(&mut sensors, &mut values, 1e-3, 1.0).unwrap();
    }
    assert_eq!(hp.crane.p.m_L, 2000.0);
    // One time constant: 1 − 1/e of the change, times the cell's error.
    let expected = (930.0 + 1070.0 * (1.0 - (-1.0f64).exp())) * 1.02;
    assert!((values.real(M_L_MEAS) - expected).abs() < 1e-6 * expected, "{} vs {expected}", values.real(M_L_MEAS));
    // The heavier load hangs on the rope at once.
    assert!((hp.rope_force - 2000.0 * 9.81).abs() < 0.05 * 2000.0 * 9.81, "F_R = {}", hp.rope_force);
}

#[test]
fn the_drum_encoder_quantises_the_rope_length_and_carries_its_error() {
    let mut values =
        values_with(&[("encoder_resolution_position", 1e-3), ("l_R0_meas_error", 0.01), ("l_R0", 4.0)], true);
    let mut hp = HoistPlant::from_values(&values).unwrap();
    hp.start(&values).unwrap();
    let mut sensors = crate::CranePlant::new(&values).sensors;
    for _ in 0..300 {
        hp.step(&mut sensors, &mut values, 1e-3, 1.0).unwrap();
    }
    let l = values.real(crate::variables::L_R);
    assert!(l > 4.01, "the unheld load lowers: l_R = {l}");
    let count = (l / 1e-3).round() * 1e-3;
    assert_eq!(values.real(L_R0_MEAS), count * 1.01);
    assert!(values.real(DL_R) > 0.0 && values.real(DL_R) == hp.x.qd[ROPE], "exact by default");
}
