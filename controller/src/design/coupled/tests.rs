use nalgebra::{DMatrix, Matrix2, SMatrix};

use crate::config::Sliding;
use crate::design::coupled::{care::*, lqr::*, schedule::*};
use crate::model::OperatingPoint;

use crate::config::Scheme;
use crate::design::care;
use crate::design::lqr::rightmost_pole;
use crate::model::Mat4;
use fmu::Values;

fn config(scheme: Scheme, integral: bool) -> crate::Config {
    let mut v = Values::from_start(crate::interfaces::variables::VARIABLES);
    v.set_enumeration(crate::interfaces::variables::DESIGN, scheme as i32);
    v.set_boolean(crate::interfaces::variables::INTEGRAL_ACTION, integral);
    crate::Config::from_values(&v).unwrap()
}

/// The friction-regime settings the tests vary.
const SLIDING: Sliding = Sliding {
    force: [600.0, 150.0],
    velocity: 1e-3,
    hold_time: 0.2,
    rest_velocity: 0.01,
    y_l: 2e-3,
    heavy_mass: 1000.0,
    heavy_exponent: 1.0,
};

/// sliding_gains: at rest the stiff table alone, at speed the sliding one, each drive's
/// row by its own speed, the share following the friction's lost creep slope.
#[test]
fn the_sliding_blend_takes_each_row_by_its_drives_speed() {
    let sliding = Sliding { hold_time: 0.0, rest_velocity: 1e-3, ..SLIDING };
    assert_eq!(sliding.share(0.0), 0.0);
    assert!((sliding.share(1e-3) - 1f64.tanh().powi(2)).abs() < 1e-15);
    assert_eq!(sliding.share(-2e-3), sliding.share(2e-3));
    assert!(sliding.share(0.02) > 1.0 - 1e-15);
    // 1 − share is the friction law's slope relative to its creep slope (sech²).
    let f = crane_friction::Friction {
        coulomb: 350.0,
        static_: 350.0,
        stribeck_velocity: 1.0,
        regularisation_velocity: 1e-3,
    };
    let slope = |v: f64| (f.force(v + 1e-9) - f.force(v - 1e-9)) / 2e-9;
    for v in [2e-4, 1e-3, 3e-3] {
        assert!(((1.0 - sliding.share(v)) - slope(v) / slope(0.0)).abs() < 1e-5, "{v}");
    }
    let stiff = CoupledGains { k: SMatrix::from_element(1.0), k_i: Matrix2::from_element(2.0) };
    let soft = CoupledGains { k: SMatrix::from_element(3.0), k_i: Matrix2::from_element(4.0) };
    let g = Sliding::blend(&stiff, &soft, [1.0, 0.0]);
    assert!(g.k.row(0).iter().all(|&x| x == 3.0) && g.k.row(1).iter().all(|&x| x == 1.0));
    assert!(g.k_i.row(0).iter().all(|&x| x == 4.0) && g.k_i.row(1).iter().all(|&x| x == 2.0));
    let g = Sliding::blend(&stiff, &soft, [0.25, 0.5]);
    assert_eq!((g.k[(0, 3)], g.k[(1, 7)], g.k_i[(1, 0)]), (1.5, 2.0, 3.0));
}

/// sliding_gains at heavy loads: the carriage's force maximum falls as
/// (heavy_mass / m_L)^heavy_exponent above heavy_mass, the trolley's stays.
#[test]
fn the_sliding_tables_carriage_force_falls_above_the_heavy_mass() {
    let sliding = Sliding { force: [600.0, 250.0], ..SLIDING };
    assert_eq!(sliding.force_at(400.0), [600.0, 250.0]);
    assert_eq!(sliding.force_at(1000.0), [600.0, 250.0]);
    assert_eq!(sliding.force_at(2000.0), [600.0, 125.0]);
    let squared = Sliding { heavy_exponent: 2.0, ..sliding };
    assert!((squared.force_at(2000.0)[1] - 62.5).abs() < 1e-12);
    let even = Sliding { heavy_exponent: 0.0, ..sliding };
    assert_eq!(even.force_at(2000.0), [600.0, 250.0]);
}

/// A drive reversing in a move keeps the sliding rows through its turning point; one that
/// has stopped gets the stiff rows back within a few hold times; hold 0 is the speed
/// alone; with the references at rest the speed counts on the slower rest scale.
#[test]
fn a_drive_keeps_its_sliding_share_through_a_reversal_and_loses_it_at_rest() {
    let sliding = SLIDING;
    let period = 1e-3;
    // The trolley reverses at 0.2 m/s² through zero speed (10 ms below 1 mm/s); the
    // carriage stops from 20 mm/s and stays.
    let mut shares = [0.0; 2];
    let mut lowest_during_reversal = 1.0f64;
    for k in 0..2000 {
        let t = k as f64 * period;
        let trolley = 0.2 * (t - 0.5);
        let carriage = if t < 0.5 { 0.02 } else { 0.0 };
        shares = sliding.shares([trolley, carriage], shares, sliding.decay(period), true);
        if t > 0.4 && t < 0.6 {
            lowest_during_reversal = lowest_during_reversal.min(shares[0]);
        }
        if (t - 0.5).abs() < 0.5 * period {
            assert!(sliding.share(trolley) < 1e-6, "at the turning point the speed alone gives the stiff rows");
        }
    }
    // tanh²(2) = 0.93 at 2 mm/s, 10 ms before the turn, decayed over the 20 ms below it.
    assert!(lowest_during_reversal > 0.85, "{lowest_during_reversal}");
    // 1.5 s at rest: e^(−1.5 / 0.2) of the share is left.
    assert!(shares[1] < 1e-3 && shares[1] > 0.0, "{}", shares[1]);
    let memoryless = Sliding { hold_time: 0.0, ..sliding };
    assert_eq!(memoryless.shares([0.0, 2e-3], [1.0, 1.0], memoryless.decay(period), true), [0.0, sliding.share(2e-3)]);
    // With the references at rest the speed counts on the rest scale: a 2 mm/s cycle
    // keeps a share of tanh²(0.2) = 0.04, a 20 mm/s slide all of it.
    let at_rest = memoryless.shares([2e-3, 2e-2], [0.0; 2], memoryless.decay(period), false);
    assert!(at_rest[0] < 0.04 && at_rest[1] > 0.9, "{at_rest:?}");
}

#[test]
fn the_general_care_agrees_with_the_four_state_solver() {
    let c = config(Scheme::Paper, false);
    let model = c.model.b_axis(930.0).unwrap();
    let w = &c.b.bryson;
    let q = Mat4::from_diagonal(&nalgebra::Vector4::from_iterator(w.state.iter().map(|x| 1.0 / (x * x))));
    let g = model.b * model.b.transpose() * (w.force * w.force);
    let a = model.a + Mat4::identity() * c.b.alpha;
    let x4 = care::solve(&a, &g, &q).unwrap();
    let d = |m: &Mat4| DMatrix::from_column_slice(4, 4, m.as_slice());
    let x = care(&d(&a), &d(&g), &d(&q)).unwrap();
    assert!((x - d(&x4)).amax() < 1e-9 * x4.amax(), "{x4}");
}

#[test]
fn the_coupled_lqr_places_every_design_pole_left_of_minus_alpha_at_every_table_point() {
    for (integral, y_l) in [(false, false), (true, false), (true, true)] {
        let mut c = config(Scheme::Coupled, integral);
        c.coupled.integral_y_l = y_l;
        let t = &c.coupled;
        let s = CoupledSchedule::design(&c.model, c.rope, c.mass, t).unwrap();
        for i in 0..c.rope.points {
            for j in 0..c.mass.points {
                let op = OperatingPoint { l_R0: c.rope.value(i), m_L: c.mass.value(j) };
                let g = s.gains(&op);
                assert_eq!(g, s.table[i * c.mass.points + j], "a grid point interpolates to itself");
                let (a, b) = c.model.full_state_space(&op).unwrap();
                let closed = a - b * g.k;
                let pole = rightmost_pole(&closed);
                if integral {
                    // The augmented loop [x; z], ż = C x, with the integrators that run.
                    let active: Vec<usize> = (0..2).filter(|&j| t.integrators()[j]).collect();
                    let n = 8 + active.len();
                    let mut big = DMatrix::<f64>::zeros(n, n);
                    big.view_mut((0, 0), (8, 8)).copy_from(&closed);
                    let (bk, cm) = (-(b * g.k_i), output_matrix(&c.model, &op));
                    for (r, &j) in active.iter().enumerate() {
                        big.view_mut((0, 8 + r), (8, 1)).copy_from(&bk.column(j));
                        big.view_mut((8 + r, 0), (1, 8)).copy_from(&cm.row(j));
                        assert_eq!(
                            g.k_i.column(1 - j).norm() == 0.0,
                            active.len() == 1,
                            "idle integrators have no gain"
                        );
                    }
                    let ev = big.complex_eigenvalues();
                    assert!(ev.iter().all(|l| l.re < -t.alpha), "{op:?}: {ev}");
                } else {
                    assert!(pole.re < -t.alpha, "{op:?}: {pole}");
                }
            }
        }
    }
}

#[test]
fn encoder_steps_give_small_forces_with_the_default_weights() {
    // 0.1 mm on y_T and b_C, 0.01° on φ_R and φ_L: the force one step adds stays below
    // a fifth of each drive's force limit at the fig8 point and below 45 % over the table
    // (the rope-angle step grows with l_R0²: 0.01° is 1.4 mm of y_L at 8 m).
    let c = config(Scheme::Coupled, true);
    let s = CoupledSchedule::design(&c.model, c.rope, c.mass, &c.coupled).unwrap();
    let steps = [1e-4, 0.01f64.to_radians(), 1e-4, 0.01f64.to_radians()];
    let step_force =
        |g: &CoupledGains| [0, 1].map(|drive| (0..4).map(|j| g.k[(drive, j)].abs() * steps[j]).fold(0.0, f64::max));
    for g in &s.table {
        let f = step_force(g);
        assert!(f[0] < 0.45 * c.force_limit[0] && f[1] < 0.45 * c.force_limit[1], "{f:?} N");
    }
    let f = step_force(&s.gains(&OperatingPoint { l_R0: 4.85, m_L: 930.0 }));
    assert!(f[0] < 0.2 * c.force_limit[0] && f[1] < 0.2 * c.force_limit[1], "{f:?} N");
    // A stiff position weight (1 mm on y_L) multiplies them.
    let mut stiff = c.coupled;
    stiff.position[0] = 1e-3;
    let g = lqr(&c.model, &OperatingPoint { l_R0: 4.85, m_L: 930.0 }, &stiff).unwrap();
    assert!(g.k[(0, 1)].abs() * steps[1] > 0.2 * c.force_limit[0], "{}", g.k);
}

mod controller_tests {
    use super::*;
    use crate::interfaces::variables::*;
    use crate::{CraneController, Measurement};
    use fmu::Values;

    fn values(scheme: i32, integral: bool) -> Values {
        let mut v = Values::from_start(VARIABLES);
        v.set_enumeration(DESIGN, scheme);
        v.set_boolean(INTEGRAL_ACTION, integral);
        v
    }

    fn at_rest(targets: [f64; 2]) -> Measurement {
        Measurement { q: [0.0; 4], qd: [0.0; 4], op: OperatingPoint { l_R0: 4.85, m_L: 930.0 }, targets }
    }

    #[test]
    fn an_unknown_design_is_refused_by_name() {
        for d in [-1, 2, 7] {
            let err = CraneController::configured(&values(d, false), None).unwrap_err();
            assert!(err.0.contains("design") && err.0.contains(&d.to_string()), "{err}");
        }
    }

    #[test]
    fn the_papers_design_leaves_integral_action_idle() {
        let with = CraneController::configured(&values(0, true), None).unwrap();
        let without = CraneController::configured(&values(0, false), None).unwrap();
        assert!(!with.config().unwrap().coupled.integral_action);
        assert_eq!(format!("{:?}", with.config()), format!("{:?}", without.config()));
    }

    #[test]
    fn a_too_stiff_integral_weight_fails_the_certificate_naming_it_the_point_and_the_pole() {
        let mut v = values(1, true);
        v.set_boolean(INTEGRAL_Y_L, true);
        v.set_real(BRYSON_INT_Y_L, 1e-4);
        let err = CraneController::configured(&v, None).unwrap_err().0;
        for part in ["bryson_int_y_L", "m_L = ", "l_R0 = ", "pole", "rad/s", "integral_action"] {
            assert!(err.contains(part), "{part}: {err}");
        }
        // The message names the plant it checked.
        assert!(err.contains("plant of m_L"), "{err}");
    }

    #[test]
    fn a_stiff_coupled_design_fails_on_a_shorter_rope_and_the_message_says_so() {
        // Stiff on y_L and φ_L: holds on the exact plant, not for a rope 3 % off.
        let mut v = values(1, false);
        v.set_real(BRYSON_C_Y_L, 5e-4);
        v.set_real(BRYSON_C_PHI_L, 1e-4);
        v.set_real(ROBUST_L_R0, 0.0);
        v.set_real(ROBUST_M_L, 0.0);
        // This is about the load data, not about friction at rest.
        v.set_real(CERTIFICATE_FRICTION, 0.0);
        assert!(CraneController::configured(&v, None).is_ok());
        v.set_real(ROBUST_L_R0, 0.05);
        let err = CraneController::configured(&v, None).unwrap_err().0;
        assert!(err.contains("l_R0 -5 %") || err.contains("l_R0 +5 %"), "{err}");
        assert!(err.contains("bryson_c_"), "{err}");
    }

    #[test]
    fn the_integrators_hold_while_a_torque_saturates() {
        let mut v = values(1, true);
        v.set_boolean(INTEGRAL_Y_L, true);
        // (The y_L integrator fails the rest-loop friction check: not the point here.)
        v.set_real(CERTIFICATE_FRICTION, 0.0);
        // The references at the targets, off the measured load.
        v.set_boolean(BUMPLESS_START, false);
        let mut c = crate::tick::law::Controller::designed(crate::Config::from_values(&v).unwrap(), None).unwrap();
        // A load held 0.1 mm and 0.1 mrad off its reference, no saturation: both integrate.
        let mut m = at_rest([0.0, 0.0]);
        m.q[0] = 1e-4;
        m.q[3] = 1e-4;
        c.start(&m, 0.0);
        for k in 0..100 {
            let out = c.tick(&m, k as f64 * 1e-3, None);
            assert!(!out.saturated.contains(&true));
        }
        let z = c.state().integral;
        let e_y = 1e-4 + 0.6 * 1e-4; // y_L = y_T + s_L φ_L
        assert!((z[0] - 0.1 * e_y).abs() < 1e-12 && (z[1] - 0.1 * 1e-4).abs() < 1e-12, "{z:?}");
        // With a torque limit the same error saturates: the integrators stay where they were.
        v.set_real(TAU_MC_MAX, 1e-3);
        let mut c = crate::tick::law::Controller::designed(crate::Config::from_values(&v).unwrap(), None).unwrap();
        c.start(&m, 0.0);
        for k in 0..100 {
            let out = c.tick(&m, k as f64 * 1e-3, None);
            assert!(out.saturated[1]);
        }
        assert_eq!(c.state().integral, [0.0, 0.0]);
    }

    #[test]
    fn the_coupled_feedback_is_the_scheduled_gain_on_the_state_error() {
        let mut v = values(1, false);
        // The measured positions as they are (no encoder filter between counts); the stiff
        // table alone (the carriage's 2 mm/s would blend in the sliding one).
        v.set_real(ENCODER_FILTER_TIME, 0.0);
        v.set_boolean(crate::interfaces::variables::SLIDING_GAINS, false);
        v.set_boolean(BUMPLESS_START, false);
        let mut c = CraneController::configured(&v, None).unwrap();
        let mut m = at_rest([0.0, 0.0]);
        m.q[1] = 1e-4;
        m.qd[2] = 2e-3;
        let mut idle = c.clone();
        idle.start(&at_rest([0.0, 0.0]), 0.0);
        c.start(&m, 0.0);
        let out = c.tick(&m, 0.0, None);
        let cfg = c.config().unwrap();
        let s = CoupledSchedule::design(&cfg.model, cfg.rope, cfg.mass, &cfg.coupled).unwrap();
        let g = s.gains(&m.op);
        let x = SMatrix::<f64, 8, 1>::from_column_slice(&[0.0, 1e-4, 0.0, 0.0, 0.0, 0.0, 2e-3, 0.0]);
        let u = -(g.k * x);
        // Plus the observers' first estimates (their direct term on the measured velocity).
        let k_g = [cfg.model.k_GT, cfg.model.k_GC];
        for i in 0..2 {
            let expected = (u[i] + out.estimate[i]) / k_g[i];
            assert!((out.torque[i] - expected).abs() < 1e-9 * expected.abs().max(1e-6), "{i}: {out:?} {expected}");
        }
    }
}

mod failure_tests {
    use super::*;

    #[test]
    fn an_uncontrollable_unstable_mode_is_reported_with_its_pole() {
        // ẋ₁ = x₁ (unstable, no input), the rest stable and driven.
        let n = 8;
        let mut a = DMatrix::<f64>::identity(n, n) * -1.0;
        a[(0, 0)] = 1.0;
        let mut b = DMatrix::<f64>::zeros(n, 2);
        for i in 1..n {
            b[(i, i % 2)] = 1.0;
        }
        let g = &b * b.transpose();
        let q = DMatrix::<f64>::identity(n, n);
        let err = care(&a, &g, &q).unwrap_err();
        assert!((err.pole.re.abs() - 1.0).abs() < 1e-6, "{err:?}");
    }

    #[test]
    fn a_singular_model_names_the_operating_point_and_no_made_up_pole() {
        let mut v = fmu::Values::from_start(crate::interfaces::variables::VARIABLES);
        v.set_enumeration(crate::interfaces::variables::DESIGN, 1);
        // No load inertia and no carriage drive inertia: the b-rows of M are dependent (J_Lx = 0
        // is outside its declared range, so only a caller of the law can get here).
        v.set_real(crate::interfaces::variables::MECHANICS[5], 0.0);
        v.set_real(crate::interfaces::variables::MECHANICS[3], 0.0);
        let err = crate::CraneController::configured(&v, None).unwrap_err().0;
        assert!(err.contains("design = coupled") && err.contains("m_L = 400 kg") && err.contains("singular"), "{err}");
        assert!(!err.contains("NaN"), "{err}");
    }
}
