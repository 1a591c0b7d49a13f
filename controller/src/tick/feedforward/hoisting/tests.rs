use super::*;
use crate::model::{ModelParameters, OperatingPoint};
use crate::tick::feedforward::flat;
use crate::tick::trajectory::Transition;

const P: ModelParameters = ModelParameters(crane_interface::Mechanics::NOMINAL);

/// The point-mass crane: the load's centre of gravity at the rope end, no inertia of its own.
fn point_mass() -> ModelParameters {
    ModelParameters(crane_interface::Mechanics { s_L: 0.0, J_Lx: 0.0, ..crane_interface::Mechanics::NOMINAL })
}

/// The reference case: from 6 m to 3 m of rope while the load travels 5 m, both in 9 s.
fn work_cycle_lift() -> (Transition, Transition) {
    (
        Transition::new(0.0, 9.0, &[0.0; 5], 5.0).unwrap(),
        Transition::new(0.0, 9.0, &[6.0, 0.0, 0.0, 0.0, 0.0], 3.0).unwrap(),
    )
}

#[test]
fn a_rope_at_rest_gives_the_constant_rope_flat_inverse() {
    let op = OperatingPoint { l_R0: 4.85, m_L: 930.0 };
    let c = flat::Coefficients::of(&P, &op);
    let y = [0.3, 0.2, -0.1, 0.05, 0.02];
    let phi = [0.05, -0.02, 0.01, 0.003, -0.004];
    for mode in [Mode::Central, Mode::Decentralised, Mode::None] {
        let constant = flat::reference_with(mode, &c, &y, &phi);
        let (hoisting, apparent) = reference(mode, &c, &y, &phi, &[4.85, 0.0, 0.0, 0.0, 0.0]);
        assert_eq!(apparent, P.g);
        let pairs = constant.q.iter().chain(&constant.qd).zip(hoisting.q.iter().chain(&hoisting.qd));
        for (a, b) in pairs.chain([
            (&constant.force_trolley, &hoisting.force_trolley),
            (&constant.force_carriage, &hoisting.force_carriage),
            (&constant.suspension_acceleration, &hoisting.suspension_acceleration),
        ]) {
            assert!((a - b).abs() <= 1e-12 * (1.0 + a.abs()), "{mode:?}: {a} vs {b}");
        }
    }
}

#[test]
fn the_derivatives_are_those_of_the_relations_along_the_rope() {
    // Central differences of the positions in time, with l(t), y_L(t), φ_L(t) all moving.
    let (y_tr, l_tr) = work_cycle_lift();
    let phi_tr = Transition::new(0.0, 9.0, &[0.0; 5], 0.1).unwrap();
    let c = flat::Coefficients::of(&P, &OperatingPoint { l_R0: 4.5, m_L: 930.0 });
    let at = |t: f64| reference(Mode::Central, &c, &y_tr.evaluate(t), &phi_tr.evaluate(t), &l_tr.evaluate(t)).0;
    for t in [1.3, 3.0, 4.5, 7.2] {
        let h = 1e-4;
        let (r, before, after) = (at(t), at(t - h), at(t + h));
        for i in 0..4 {
            let fd = (after.q[i] - before.q[i]) / (2.0 * h);
            assert!((r.qd[i] - fd).abs() < 1e-7, "t = {t}, coordinate {i}: {} vs {fd}", r.qd[i]);
        }
    }
}

/// y_T(t), ẏ_T, ÿ_T of the feedforward along the reference lift (ÿ_T by central differences of
/// ẏ_T, an independent route to the second derivative).
fn trolley_path(p: &ModelParameters, hoisting: bool) -> impl Fn(f64) -> [f64; 3] {
    let (y_tr, l_tr) = work_cycle_lift();
    let p = *p;
    move |t: f64| {
        let state = |t: f64| {
            let l = l_tr.evaluate(t);
            let c = flat::Coefficients::of(&p, &OperatingPoint { l_R0: l[0], m_L: 930.0 });
            if hoisting {
                reference(Mode::Central, &c, &y_tr.evaluate(t), &[0.0; 5], &l).0
            } else {
                // The constant-rope formula at the current rope length.
                flat::reference_with(Mode::Central, &c, &y_tr.evaluate(t), &[0.0; 5])
            }
        };
        let h = 1e-5;
        let r = state(t);
        [r.q[0], r.qd[0], (state(t + h).qd[0] - state(t - h).qd[0]) / (2.0 * h)]
    }
}

/// The point-mass pendulum on a moving trolley and a moving rope, its Lagrange equation
/// written again here (L = ½ m |ṙ|² + m g l cos φ, r = (y_T + l sin φ, −l cos φ)):
///   l φ̈ + 2 l̇ φ̇ + ÿ_T cos φ + g sin φ = 0  (nonlinear),
///   l φ̈ + 2 l̇ φ̇ + ÿ_T + g φ = 0            (linear in φ).
/// Driven by the trolley path from rest, RK4 at 1 ms; returns the largest |y_L − y_L,ref|
/// with y_L = y_T + l sin φ (nonlinear) or y_T + l φ (linear).
fn largest_load_error(path: &dyn Fn(f64) -> [f64; 3], nonlinear: bool) -> f64 {
    let (y_tr, l_tr) = work_cycle_lift();
    let g = P.g;
    let accel = |t: f64, phi: f64, dphi: f64| {
        let l = l_tr.evaluate(t);
        let ytt = path(t)[2];
        if nonlinear {
            -(2.0 * l[1] * dphi + ytt * phi.cos() + g * phi.sin()) / l[0]
        } else {
            -(2.0 * l[1] * dphi + ytt + g * phi) / l[0]
        }
    };
    let (mut phi, mut dphi, h) = (0.0f64, 0.0f64, 1e-3);
    let mut worst = 0.0f64;
    for k in 0..12_000 {
        let t = k as f64 * h;
        let (k1p, k1v) = (dphi, accel(t, phi, dphi));
        let (k2p, k2v) = (dphi + 0.5 * h * k1v, accel(t + 0.5 * h, phi + 0.5 * h * k1p, dphi + 0.5 * h * k1v));
        let (k3p, k3v) = (dphi + 0.5 * h * k2v, accel(t + 0.5 * h, phi + 0.5 * h * k2p, dphi + 0.5 * h * k2v));
        let (k4p, k4v) = (dphi + h * k3v, accel(t + h, phi + h * k3p, dphi + h * k3v));
        phi += h / 6.0 * (k1p + 2.0 * k2p + 2.0 * k3p + k4p);
        dphi += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        let t = t + h;
        let l = l_tr.evaluate(t)[0];
        let swing = if nonlinear { l * phi.sin() } else { l * phi };
        worst = worst.max((path(t)[0] + swing - y_tr.evaluate(t)[0]).abs());
    }
    worst
}

#[test]
fn the_point_mass_crane_follows_the_hoisting_feedforward_and_not_the_constant_rope_one() {
    let p = point_mass();
    let hoisting = trolley_path(&p, true);
    let constant = trolley_path(&p, false);
    // The linear pendulum on the varying rope follows the flat inverse up to the
    // integration and differencing errors.
    let linear = largest_load_error(&hoisting, false);
    assert!(linear < 2e-5, "linear: {linear} m");
    // The nonlinear one up to the small-angle error: φ_R peaks near ÿ_L/g ≈ 0.06 rad, and
    // l (φ − sin φ) ≈ l φ³/6 ≈ 0.2 mm at 4.5 m.
    let nonlinear = largest_load_error(&hoisting, true);
    assert!(nonlinear < 5e-4, "nonlinear: {nonlinear} m");
    // The constant-rope formula at the current length leaves the load centimetres off.
    let off = largest_load_error(&constant, true);
    assert!(off > 10.0 * nonlinear && off > 5e-3, "constant rope: {off} m vs {nonlinear} m");
    // The trolley references differ by l ÿ_L (1/(g − l̈) − 1/g) ≈ l ÿ_L l̈/g² (mm scale).
    let gap = (0..=900).map(|k| k as f64 * 0.01).map(|t| (hoisting(t)[0] - constant(t)[0]).abs()).fold(0.0, f64::max);
    eprintln!("point-mass lift 6 -> 3 m, 5 m in 9 s: trolley reference gap {gap:.4} m; load error {off:.4} m (constant rope) vs {nonlinear:.6} m (hoisting) vs {linear:.2e} m (linear model)");
    assert!((5e-3..2e-2).contains(&gap), "{gap}");
}
