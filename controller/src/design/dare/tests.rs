use nalgebra::{DMatrix, DVector};

use super::*;
use crate::config::{AxisTuning, Bryson, CoupledTuning};
use crate::design::coupled::{lqr, lqr_for};
use crate::design::lqr::{lqr as axis_lqr, sampled_lqr as axis_sampled_lqr};
use crate::model::{ModelParameters, OperatingPoint};

const NOMINAL: ModelParameters = ModelParameters(crane_interface::Mechanics::NOMINAL);
const OP: OperatingPoint = OperatingPoint { l_R0: 4.85, m_L: 930.0 };

fn default_config() -> crate::Config {
    crate::Config::from_values(&fmu::Values::from_start(crate::interfaces::variables::VARIABLES)).unwrap()
}

/// Two decoupled scalar problems x⁺ = a x + b u, cost q x² + r u²: the DARE
/// X = a²X − a²b²X²/(r + b²X) + q is the quadratic b²X² + (r(1 − a²) − q b²) X − q r = 0,
/// whose positive root is the stabilising solution; K = a b X / (r + b² X).
#[test]
fn decoupled_scalar_problems_have_the_closed_form_solution() {
    let (a, b, q, r) = ([1.2, 0.6], [0.5, 2.0], [3.0, 0.1], [0.2, 5.0]);
    let p = SampledProblem {
        phi: DMatrix::from_diagonal(&DVector::from_vec(a.to_vec())),
        gamma: DMatrix::from_diagonal(&DVector::from_vec(b.to_vec())),
        q: DMatrix::from_diagonal(&DVector::from_vec(q.to_vec())),
        n: DMatrix::zeros(2, 2),
        r: DMatrix::from_diagonal(&DVector::from_vec(r.to_vec())),
    };
    let (x, k) = solve(&p).unwrap();
    for i in 0..2 {
        let (a, b, q, r) = (a[i], b[i], q[i], r[i]);
        let lin = r * (1.0 - a * a) - q * b * b;
        let root = (-lin + (lin * lin + 4.0 * b * b * q * r).sqrt()) / (2.0 * b * b);
        assert!((x[(i, i)] - root).abs() < 1e-12 * root, "{i}: {} vs {root}", x[(i, i)]);
        let gain = a * b * root / (r + b * b * root);
        assert!((k[(i, i)] - gain).abs() < 1e-12 * gain.abs());
    }
    assert!(x[(0, 1)].abs() < 1e-14 && k[(1, 0)].abs() < 1e-14);
}

/// An unstable mode that the input does not reach has no stabilising solution: refused.
#[test]
fn an_unreachable_unstable_mode_is_refused() {
    let p = SampledProblem {
        phi: DMatrix::from_diagonal(&DVector::from_vec(vec![1.1, 0.5])),
        gamma: DMatrix::from_column_slice(2, 1, &[0.0, 1.0]),
        q: DMatrix::identity(2, 2),
        n: DMatrix::zeros(2, 1),
        r: DMatrix::identity(1, 1),
    };
    assert!(solve(&p).is_err());
}

/// The period's weights of a scalar ẋ = a x + b u with cost q x² + r u², written out:
/// x(s) = e^{as} x₀ + (e^{as} − 1)/a b u₀, so ∫₀ᵀ q x² + r u² ds has
/// Q_T = q (e^{2aT} − 1)/(2a), N_T = q b/a ((e^{2aT} − 1)/(2a) − (e^{aT} − 1)/a),
/// R_T = r T + q b²/a² ((e^{2aT} − 1)/(2a) − 2 (e^{aT} − 1)/a + T).
#[test]
fn the_periods_weights_are_the_integral_of_the_continuous_cost() {
    let (a, b, q, r, t): (f64, f64, f64, f64, f64) = (-3.0, 2.0, 5.0, 0.7, 0.02);
    let e1 = ((a * t).exp() - 1.0) / a;
    let e2 = ((2.0 * a * t).exp() - 1.0) / (2.0 * a);
    let p = sampled_problem(
        &DMatrix::from_element(1, 1, a),
        &DMatrix::from_element(1, 1, b),
        &DMatrix::from_element(1, 1, q),
        &DMatrix::from_element(1, 1, r),
        0.0,
        t,
        0..0,
    );
    let expect = [
        (p.q[(0, 0)], q * e2),
        (p.n[(0, 0)], q * b / a * (e2 - e1)),
        (p.r[(0, 0)], r * t + q * b * b / (a * a) * (e2 - 2.0 * e1 + t)),
    ];
    for (got, want) in expect {
        assert!((got - want).abs() < 1e-13 * want.abs(), "{got} vs {want}");
    }
    assert!((p.phi[(0, 0)] - (a * t).exp()).abs() < 1e-14 && (p.gamma[(0, 0)] - b * e1).abs() < 1e-14);
}

fn coupled_closed_loop_radius(t: &CoupledTuning, period: f64) -> f64 {
    let g = lqr_for(&NOMINAL, &OP, t, Some(period)).unwrap();
    // The sampled design model with the integrators as they run.
    let (a, b) = NOMINAL.full_state_space(&OP).unwrap();
    let c = crate::design::coupled::output_matrix(&NOMINAL, &OP);
    let (phi, gamma) = crate::design::certificate::sampled::discretise(&a, &b, period);
    let integrated: Vec<usize> = (0..2).filter(|&j| t.integrators()[j]).collect();
    let n = 8 + integrated.len();
    let mut closed = DMatrix::<f64>::zeros(n, n);
    closed.view_mut((0, 0), (8, 8)).copy_from(&phi);
    for (r, &j) in integrated.iter().enumerate() {
        for col in 0..8 {
            closed[(8 + r, col)] = period * c[(j, col)];
        }
        closed[(8 + r, 8 + r)] = 1.0;
    }
    let mut k = DMatrix::<f64>::zeros(2, n);
    k.view_mut((0, 0), (2, 8)).copy_from(&g.k);
    for (r, &j) in integrated.iter().enumerate() {
        k.column_mut(8 + r).copy_from(&g.k_i.column(j));
    }
    let mut bb = DMatrix::<f64>::zeros(n, 2);
    bb.view_mut((0, 0), (8, 2)).copy_from(&gamma);
    let closed = closed - bb * k;
    closed.complex_eigenvalues().iter().map(|z| z.norm()).fold(0.0, f64::max)
}

/// The prescribed stability, sampled: every eigenvalue of the sampled design model's closed
/// loop (with the φ_L integrator as it runs) lies inside the circle of radius e^{−α T_s},
/// the image of "left of −α", at every period from 1 to 20 ms; and the per-axis designs the
/// same.
#[test]
fn the_sampled_design_keeps_its_poles_inside_the_prescribed_circle() {
    let c = default_config();
    for period in [1e-3, 2e-3, 5e-3, 10e-3, 20e-3] {
        let bound = (-c.coupled.alpha * period).exp();
        let radius = coupled_closed_loop_radius(&c.coupled, period);
        assert!(radius < bound, "T_s = {period}: {radius} vs {bound}");
        for (model, tuning) in [(NOMINAL.y_axis(&OP).unwrap(), c.y), (NOMINAL.b_axis(OP.m_L).unwrap(), c.b)] {
            let k = axis_sampled_lqr(&model, &tuning, period).unwrap();
            let (phi, gamma) = discretise4(&model.a, &model.b, period);
            let closed = phi - gamma * DMatrix::from_row_slice(1, 4, k.as_slice());
            let radius = closed.complex_eigenvalues().iter().map(|z| z.norm()).fold(0.0, f64::max);
            assert!(radius < (-tuning.alpha * period).exp(), "T_s = {period}: {radius}");
        }
    }
}

/// The 4-state ZOH discretisation by the block exponential exp([A b; 0 0] T).
fn discretise4(a: &crate::model::Mat4, b: &nalgebra::Vector4<f64>, period: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let mut f = DMatrix::<f64>::zeros(5, 5);
    f.view_mut((0, 0), (4, 4)).copy_from(a);
    f.view_mut((0, 4), (4, 1)).copy_from(b);
    let e = (f * period).exp();
    (e.view((0, 0), (4, 4)).into_owned(), e.view((0, 4), (4, 1)).into_owned())
}

/// As T_s → 0 the sampled design tends to the continuous one (the weights over a period are
/// T_s diag(Q, R) to first order): the gains' relative difference shrinks in proportion to
/// the period.
#[test]
fn the_sampled_design_tends_to_the_continuous_one_as_the_period_shrinks() {
    let c = default_config();
    let continuous = lqr(&NOMINAL, &OP, &c.coupled).unwrap();
    let difference = |period: f64| {
        let g = lqr_for(&NOMINAL, &OP, &c.coupled, Some(period)).unwrap();
        (g.k - continuous.k).norm() / continuous.k.norm()
    };
    let (coarse, fine) = (difference(1e-3), difference(1e-5));
    println!("relative gain difference: T_s = 1 ms {coarse:.3e}, 10 µs {fine:.3e}");
    assert!(fine < 1e-3, "{fine}");
    assert!(fine < coarse / 20.0, "{fine} vs {coarse}");
    let y = AxisTuning { bryson: Bryson { state: [0.751, 1.205, 1.104, 0.415], force: 3000.0 }, alpha: 0.5 };
    let model = NOMINAL.y_axis(&OP).unwrap();
    let (k, k_fine) = (axis_lqr(&model, &y).unwrap(), axis_sampled_lqr(&model, &y, 1e-5).unwrap());
    assert!((k - k_fine).norm() < 1e-3 * k.norm(), "{k} vs {k_fine}");
}

/// Every task period from 1 to 20 ms yields a certified loop (`feedback_design`): the
/// continuous design where its sampled loop holds, the sampled plant's design beyond.
mod periods {
    use fmu::Values;

    use crate::config::{Config, FeedbackDesign, Log};
    use crate::interfaces::variables::*;
    use crate::tick::law::Controller;

    struct Collect(std::cell::RefCell<Vec<String>>);

    impl Log for Collect {
        fn design(&self, message: &str) {
            self.0.borrow_mut().push(message.to_string());
        }
        fn warn(&self, _: &str) {}
    }

    /// The design's log, or its refusal.
    fn designed(setup: &dyn Fn(&mut Values)) -> Result<Vec<String>, String> {
        let mut v = Values::from_start(VARIABLES);
        setup(&mut v);
        let log = Collect(Default::default());
        Controller::designed(Config::from_values(&v).unwrap(), Some(&log)).map_err(|e| e.to_string())?;
        Ok(log.0.into_inner())
    }

    const SAMPLED: &str = "designed for the plant sampled at T_s";

    /// With the default `auto`, both designs are certified at every period of a PLC's cyclic
    /// tasks (the encoders-only loop of fig8-encoders up to 2 ms); at 1 ms the continuous design is taken
    /// (today's gains, bit for bit), at 20 ms the coupled one is refused and the sampled plant's
    /// design certified, and the log says so (the paper's softer per-axis design holds in
    /// continuous time up to 20 ms). `discrete` certifies at each period on its own.
    #[test]
    fn every_period_from_1_to_20_ms_is_certified() {
        for design in [0, 1] {
            for estimated in [false, true] {
                if estimated && design == 0 {
                    continue;
                }
                for period in [1e-3, 2e-3, 4e-3, 5e-3, 8e-3, 10e-3, 20e-3] {
                    let setup = |feedback_design: FeedbackDesign| {
                        move |v: &mut Values| {
                            v.set_enumeration(DESIGN, design);
                            v.set_real(T_S, period);
                            v.set_enumeration(FEEDBACK_DESIGN, feedback_design as i32);
                            if estimated {
                                v.set_enumeration(VELOCITY_SOURCE, 1);
                                v.set_real(CERTIFICATE_FRICTION, 1.2);
                            }
                        }
                    };
                    let case = format!("design {design}, estimated {estimated}, T_s = {period}");
                    let auto = designed(&setup(FeedbackDesign::Auto));
                    // The encoders-only loop (the Kalman filter's velocities) holds at rest up to
                    // 2 ms: beyond, its rest loop hunts (a known limit, docs/validation.md), which
                    // is not the period's nominal failure, so auto does not change the design.
                    if estimated && period > 2e-3 {
                        let refused = auto.expect_err(&case);
                        assert!(refused.contains("the loop at rest hunts"), "{case}: {refused}");
                        continue;
                    }
                    let auto = auto.unwrap_or_else(|e| panic!("{case}: {e}"));
                    let sampled = auto.iter().any(|m| m.contains(SAMPLED));
                    println!("{case}: auto takes the {} design", if sampled { "sampled" } else { "continuous" });
                    if period == 1e-3 {
                        assert!(!sampled, "{case}: {auto:?}");
                    }
                    if period == 20e-3 && design == 1 {
                        assert!(auto
                            .iter()
                            .any(|m| m.contains("feedback_design = auto: the continuous design is refused")));
                    }
                    // The sampled design on its own, without the error integrators (with them its
                    // loop at rest hunts: the next test).
                    let discrete = designed(&|v: &mut Values| {
                        setup(FeedbackDesign::Discrete)(v);
                        v.set_boolean(INTEGRAL_ACTION, false);
                    })
                    .unwrap_or_else(|e| panic!("{case}: {e}"));
                    assert!(discrete.iter().any(|m| m.contains(SAMPLED)), "{case}: {discrete:?}");
                }
            }
        }
    }

    /// Why `auto` leaves the φ_L integrator out where it takes the sampled design: with it the
    /// loop at rest (the drives held by their friction, its creep slope) hunts, refused by the
    /// certificate's rest-loop check; the refusal says so, and auto's log names it.
    #[test]
    fn the_sampled_design_with_the_integrator_hunts_at_rest_and_auto_leaves_it_out() {
        let setup = |feedback_design: FeedbackDesign| {
            move |v: &mut Values| {
                v.set_real(T_S, 10e-3);
                v.set_enumeration(FEEDBACK_DESIGN, feedback_design as i32);
            }
        };
        let refused = designed(&setup(FeedbackDesign::Discrete)).unwrap_err();
        assert!(refused.contains("the loop at rest hunts") && refused.contains(SAMPLED), "{refused}");
        let auto = designed(&setup(FeedbackDesign::Auto)).unwrap();
        assert!(auto.iter().any(|m| m.contains("without the error integrators")), "{auto:?}");
    }

    /// `auto` changes the design only for the period: a configuration refused at 1 ms for its
    /// weights (a too stiff y_L integrator, whose loop at rest hunts) is refused as with
    /// `continuous`, not rescued by the sampled design without integrators.
    #[test]
    fn auto_keeps_a_refusal_that_is_not_the_periods() {
        let stiff = |feedback_design: FeedbackDesign| {
            move |v: &mut Values| {
                v.set_boolean(INTEGRAL_Y_L, true);
                v.set_real(BRYSON_INT_Y_L, 1e-4);
                v.set_enumeration(FEEDBACK_DESIGN, feedback_design as i32);
            }
        };
        let auto = designed(&stiff(FeedbackDesign::Auto)).unwrap_err();
        assert_eq!(auto, designed(&stiff(FeedbackDesign::Continuous)).unwrap_err());
        assert!(!auto.contains("the nominal loop"), "{auto}");
    }
}
