use nalgebra::{Complex, DMatrix, SMatrix, Vector2};

use crate::config::*;
use crate::design::certificate::{certify::*, designs::*, loops::*, poles::*, probe::*, sampled::*, table::*};
use crate::design::coupled::CoupledSchedule;
use crate::design::eigen::{self, Square};
use crate::design::schedule::GainSchedule;
use crate::estimation::observer::{self, AxisMeasurement, Observer};
use crate::estimation::velocity_estimator::EstimatorModel;
use crate::model::OperatingPoint;

use super::*;
use crate::design::lqr::rightmost_pole;
use fmu::Values;

fn config(scheme: Scheme, integral: bool) -> Config {
    let mut v = Values::from_start(crate::interfaces::variables::VARIABLES);
    v.set_enumeration(crate::interfaces::variables::DESIGN, scheme as i32);
    v.set_boolean(crate::interfaces::variables::INTEGRAL_ACTION, integral);
    Config::from_values(&v).unwrap()
}

const OP: OperatingPoint = OperatingPoint { l_R0: 4.85, m_L: 930.0 };

/// Every loop the certificates check (the 9 plants and the 6 friction slope sets at
/// every grid point and cell centre), for the default configuration and variants of
/// each structure: the fixed-size loop matrix agrees with the reference computation
/// (the first implementation) to 1e-12 relative, and its worst pole with nalgebra's
/// Schur decomposition of the balanced reference matrix to 1e-7. Against the reference's
/// own pole (Schur of the unbalanced matrix, off by up to 1e-4 where a pole is ill-conditioned):
/// the same verdict.
#[test]
fn the_fixed_size_loops_and_poles_agree_with_the_reference_computation() {
    use crate::interfaces::variables::*;
    let variants = crate::interfaces::variants::structure_variants();
    let (mut worst_matrix, mut worst_pole_error, mut stalled) = (0.0f64, 0.0f64, 0);
    let mut unbalanced_error = 0.0f64;
    let mut unbalanced_at = String::new();
    let balanced_schur = |m: &DMatrix<f64>, period: f64| {
        let mut sq = Square::zeros(m.nrows());
        for i in 0..m.nrows() {
            for j in 0..m.ncols() {
                sq.a[i][j] = m[(i, j)];
            }
        }
        eigen::balance(&mut sq);
        let b = DMatrix::from_fn(sq.n, sq.n, |i, j| sq.a[i][j]);
        let ev = nalgebra::linalg::Schur::try_new(b, f64::EPSILON, 1_000)?.complex_eigenvalues();
        let z = ev.iter().copied().max_by(|a, b| a.norm().total_cmp(&b.norm()))?;
        Some(z.ln() / period)
    };
    for (name, set) in variants {
        let mut v = Values::from_start(VARIABLES);
        set(&mut v);
        let c = Config::from_values(&v).unwrap();
        let p = &c.model;
        let table = TableFeedback::of(&c).unwrap();
        let feedback = |op: &OperatingPoint| table.at(op);
        let base = structure(&c);
        let creep = c.creep_slopes();
        let model_slope = if c.friction_aware_observer { creep } else { [0.0; 2] };
        let k = c.certificate_friction;
        for (op, _) in points(&c.rope, &c.mass) {
            let fb = feedback(&op);
            let mut loops = Vec::new();
            for fm in [0.0, -1.0, 1.0] {
                for fl in [0.0, -1.0, 1.0] {
                    let plant = OperatingPoint {
                        l_R0: op.l_R0 * (1.0 + fl * c.robust.rope),
                        m_L: op.m_L * (1.0 + fm * c.robust.mass),
                    };
                    loops.push((plant, base));
                }
            }
            for slope in [[k * creep[0], creep[1]], [creep[0], k * creep[1]], [k * creep[0], k * creep[1]]] {
                loops.push((op, LoopStructure { plant_slope: slope, model_slope, ..base }));
            }
            for (plant, s) in loops {
                let ours = closed_loop(p, &op, &plant, &fb, &s).unwrap();
                let theirs = reference::closed_loop(p, &op, &plant, &fb, &s).unwrap();
                let e = (&ours - &theirs).amax() / theirs.amax();
                worst_matrix = worst_matrix.max(e);
                assert!(e < 1e-12, "{name}, {op:?}, {plant:?}: {e:e}");
                let (a, b) = (worst_pole(&ours, s.period), reference::worst_pole(&theirs, s.period));
                if nalgebra::linalg::Schur::try_new(theirs.clone(), f64::EPSILON, 1_000).is_none() {
                    // The reference's Schur iteration stalled and it reports the bound ‖Φᵏ‖^{1/k}.
                    stalled += 1;
                    assert!(a.re <= b.re + 1e-9, "{name}, {op:?}, {plant:?}: {a} vs bound {b}");
                    continue;
                }
                // The same verdict as the reference (margin 0).
                assert_eq!(a.re < 0.0, b.re < 0.0, "{name}, {op:?}, {plant:?}, {s:?}: {a} vs {b}");
                let e = (a - b).norm() / b.norm();
                if e > unbalanced_error {
                    unbalanced_at = format!(
                        "{name}, controller {op:?}, plant {plant:?}, slopes {:?}: {a} vs the reference's {b}",
                        s.plant_slope
                    );
                }
                unbalanced_error = unbalanced_error.max(e);
                let Some(b) = balanced_schur(&theirs, s.period) else { continue };
                let e = (a - b).norm() / b.norm();
                worst_pole_error = worst_pole_error.max(e);
                assert!(e < 1e-7, "{name}, {op:?}, {plant:?}, {s:?}: {a} vs {b}");
            }
        }
    }
    eprintln!(
        "largest relative differences: loop matrix {worst_matrix:e}, worst pole {worst_pole_error:e} (balanced Schur), {unbalanced_error:e} (the reference's pole, at {unbalanced_at}); reference stalled on {stalled} loops"
    );
}

#[test]
fn the_rest_loop_check_refuses_the_soft_weights_that_hunt_and_the_papers_observer() {
    use crate::interfaces::variables::*;
    let configured = |v: &fmu::Values| crate::CraneController::configured(v, None).map(|_| ()).map_err(|e| e.0);
    let mut v = fmu::Values::from_start(VARIABLES);
    assert_eq!(configured(&v), Ok(()), "the defaults");
    // The trolley velocity and y_L weighted softly (the first coupled defaults): a plant
    // friction 1.5 x the model's hunts at rest (measured: 0.7 mm, 3.2 s).
    v.set_real(BRYSON_C_V_T, 0.1);
    v.set_real(BRYSON_C_Y_L, 0.01);
    let err = configured(&v).unwrap_err();
    for part in ["hunts", "sigma_T", "bryson_c_v_T", "certificate_friction", "pole"] {
        assert!(err.contains(part), "{part}: {err}");
    }
    v.set_real(CERTIFICATE_FRICTION, 0.0);
    assert_eq!(configured(&v), Ok(()));
    // The paper's scheme: its observer takes all friction as a disturbance and hunts.
    let mut v = fmu::Values::from_start(VARIABLES);
    v.set_enumeration(DESIGN, 0);
    v.set_boolean(FRICTION_AWARE_OBSERVER, false);
    v.set_boolean(EXACT_STATIC_FEEDFORWARD, false);
    let err = configured(&v).unwrap_err();
    assert!(err.contains("design = paper") && err.contains("hunts"), "{err}");
    v.set_real(CERTIFICATE_FRICTION, 0.0);
    assert_eq!(configured(&v), Ok(()));
}

#[test]
fn the_paper_gains_on_the_full_state_are_the_full_closed_loop_of_the_design_module() {
    let c = config(Scheme::Paper, false);
    let schedule = GainSchedule::design(&c.model, c.rope, c.mass, &c.y, &c.b).unwrap();
    let g = schedule.gains(&OP);
    let fb = paper_feedback(&c.model, &OP, &g.k_y, &g.k_b);
    let (a, b) = c.model.full_state_space(&OP).unwrap();
    let expected = c.model.full_closed_loop(&OP, &g.k_y, &g.k_b).unwrap();
    assert!((a - b * fb.k - expected).amax() < 1e-9);
}

#[test]
fn without_observers_the_sampled_loop_has_the_continuous_poles_for_a_short_period() {
    let c = config(Scheme::Paper, false);
    let schedule = GainSchedule::design(&c.model, c.rope, c.mass, &c.y, &c.b).unwrap();
    let g = schedule.gains(&OP);
    let fb = paper_feedback(&c.model, &OP, &g.k_y, &g.k_b);
    let continuous = rightmost_pole(&c.model.full_closed_loop(&OP, &g.k_y, &g.k_b).unwrap());
    let s = LoopStructure {
        observer: false,
        alpha_0: 5.0,
        period: 1e-5,
        integral: [false; 2],
        load_moment_observer: false,
        plant_slope: [0.0; 2],
        model_slope: [0.0; 2],
        delay: 0,
        estimator: None,
    };
    let phi = closed_loop(&c.model, &OP, &OP, &fb, &s).unwrap();
    // The observers' own poles at −α0 = −5 rad/s are left of the slowest loop pole.
    let sampled = worst_pole(&phi, s.period);
    assert!((sampled.re - continuous.re).abs() < 1e-3 * continuous.re.abs(), "{sampled} vs {continuous}");
}

#[test]
fn the_probed_observer_is_the_observer() {
    // The linear map reproduces an update and an estimate at an arbitrary point.
    let c = config(Scheme::Paper, false);
    let model = c.model.b_reduced(930.0);
    let decay = (-c.alpha_0 * c.period).exp();
    let map = probe_observer(&model, c.alpha_0, decay).unwrap();
    let (rho, x, u) = (12.5, [0.01, -0.02, 0.3, 0.04], 321.0);
    let m = AxisMeasurement {
        model,
        q: Vector2::new(x[0], x[1]),
        qd: Vector2::new(x[2], x[3]),
        coupling: Vector2::zeros(),
    };
    let gains = observer::Gains::of(&model, c.alpha_0).unwrap();
    let mut o = Observer { rho };
    let est = o.estimate(&m, &gains);
    o.update(&m, &gains, u, c.alpha_0, decay);
    let lin_rho = map.a * rho + (0..4).map(|i| map.f[i] * x[i]).sum::<f64>() + map.f[4] * u;
    let lin_est = map.e_rho * rho + (0..4).map(|i| map.e[i] * x[i]).sum::<f64>();
    assert!((lin_rho - o.rho).abs() < 1e-9 * o.rho.abs().max(1.0), "{lin_rho} {}", o.rho);
    assert!((lin_est - est).abs() < 1e-9 * est.abs().max(1.0));
}

#[test]
fn both_default_designs_hold_for_the_default_load_data_errors() {
    for (scheme, integral) in [(Scheme::Paper, false), (Scheme::Coupled, false), (Scheme::Coupled, true)] {
        let c = config(scheme, integral);
        let v = {
            let mut v = Values::from_start(crate::interfaces::variables::VARIABLES);
            v.set_enumeration(crate::interfaces::variables::DESIGN, scheme as i32);
            v.set_boolean(crate::interfaces::variables::INTEGRAL_ACTION, integral);
            v
        };
        let ctl = crate::CraneController::configured(&v, None).unwrap();
        assert!(ctl.config().is_some());
        let outcome = match scheme {
            Scheme::Paper => {
                let schedule = GainSchedule::design(&c.model, c.rope, c.mass, &c.y, &c.b).unwrap();
                let fb = |op: &OperatingPoint| {
                    let g = schedule.gains(op);
                    paper_feedback(&c.model, op, &g.k_y, &g.k_b)
                };
                certify(&c.model, &c.rope, &c.mass, &fb, &structure(&c), &c.robust, 0.0)
            }
            Scheme::Coupled => {
                let schedule = CoupledSchedule::design(&c.model, c.rope, c.mass, &c.coupled).unwrap();
                let fb = |op: &OperatingPoint| {
                    let g = schedule.gains(op);
                    FullFeedback { k: g.k, k_i: g.k_i }
                };
                certify(&c.model, &c.rope, &c.mass, &fb, &structure(&c), &c.robust, 0.0)
            }
        };
        let Outcome::Certified { worst, checked } = outcome else { panic!("{scheme:?} {integral}: {outcome:?}") };
        // Every table point and cell centre of the default grids, each against the 3 × 3
        // plants of the measured m_L and l_R0 off by −, 0, + their tolerance: none skipped.
        let (r, m) = (c.rope.points, c.mass.points);
        assert_eq!(checked, (r * m + (r - 1) * (m - 1)) * 9);
        eprintln!("{scheme:?} integral {integral}: {}", worst.describe());
        assert!(worst.pole.re < -0.3, "{}", worst.describe());
    }
}

fn sorted_spectrum(m: &DMatrix<f64>) -> Vec<Complex<f64>> {
    let mut m = m.clone();
    nalgebra::linalg::balancing::balance_parlett_reinsch(&mut m);
    let mut ev: Vec<_> = nalgebra::linalg::Schur::new(m).complex_eigenvalues().iter().copied().collect();
    ev.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
    ev
}

/// On the exact model without friction the loop with the Kalman filter separates: its
/// eigenvalues are the loop's with measured states, the filter's error map (I − L C) Φ_e
/// and two zeros (the stored force w, a function of the rest). Every controller state
/// (observers, the φ_L integrator) is in the loop, so a wrong substitution of the
/// estimate for the measurement, or a period's slip in the filter's timing, breaks it.
#[test]
fn the_loop_with_the_estimator_has_the_separated_poles_on_the_exact_model() {
    let mut v = Values::from_start(crate::interfaces::variables::VARIABLES);
    v.set_enumeration(crate::interfaces::variables::VELOCITY_SOURCE, 1);
    let c = Config::from_values(&v).unwrap();
    let schedule = CoupledSchedule::design(&c.model, c.rope, c.mass, &c.coupled).unwrap();
    let g = schedule.gains(&OP);
    let fb = FullFeedback { k: g.k, k_i: g.k_i };
    let s = structure(&c);
    let estimated = estimated_closed_loop(&c.model, &OP, &OP, &fb, &s, [1.0; 4]).unwrap();
    let measured = closed_loop(&c.model, &OP, &OP, &fb, &LoopStructure { estimator: None, ..s }).unwrap();
    let filter = EstimatorModel::new(&c.model, &OP, c.period, &c.estimator).unwrap();
    let mut lc = SMatrix::<f64, 12, 12>::zeros();
    lc.fixed_view_mut::<12, 4>(0, 0).copy_from(&filter.gain);
    let error_map = (SMatrix::<f64, 12, 12>::identity() - lc) * filter.phi;
    let n0 = measured.nrows();
    assert_eq!(estimated.nrows(), n0 + 14);
    let mut expected = DMatrix::<f64>::zeros(n0 + 14, n0 + 14);
    expected.view_mut((0, 0), (n0, n0)).copy_from(&measured);
    expected.view_mut((n0, n0), (12, 12)).copy_from(&error_map);
    let (got, want) = (sorted_spectrum(&estimated), sorted_spectrum(&expected));
    let worst = got.iter().zip(&want).map(|(a, b)| (a - b).norm()).fold(0.0, f64::max);
    assert!(worst < 1e-6, "spectra differ by {worst:e}");
    // Off the exact model it does not separate: at rest with the carriage held by 1.5 ×
    // the model's creep slope (400 kg, 2 m) the loop with measured velocities holds and
    // the one with the filter's does not.
    let light = OperatingPoint { l_R0: 2.0, m_L: 400.0 };
    let g = schedule.gains(&light);
    let fb = FullFeedback { k: g.k, k_i: g.k_i };
    let creep = c.creep_slopes();
    let rest = LoopStructure { plant_slope: [creep[0], 1.5 * creep[1]], model_slope: creep, ..s };
    let with_filter =
        worst_pole(&estimated_closed_loop(&c.model, &light, &light, &fb, &rest, [1.0; 4]).unwrap(), c.period);
    let measured = worst_pole(
        &closed_loop(&c.model, &light, &light, &fb, &LoopStructure { estimator: None, ..rest }).unwrap(),
        c.period,
    );
    assert!(measured.re < 0.0 && with_filter.re > 0.0, "measured {measured}, estimated {with_filter}");
}

/// Why the rope's moment drift is small: a fast one lets the filter read a trolley count
/// against a rope-angle count as a moment on the rope, and the loop then tolerates little
/// error in the trolley encoder (a quantiser's describing function is 0.80–0.96 over 1.5–4.5
/// counts, where the hold hunted). With the default (0.03 N·m) a trolley reading 12 % low
/// leaves the loop stable at 930 kg, 4.85 m; with the load's drift (1 N·m) on the rope too
/// it does not.
#[test]
fn a_slow_rope_moment_drift_lets_the_loop_tolerate_the_trolley_encoders_error() {
    let mut v = Values::from_start(crate::interfaces::variables::VARIABLES);
    v.set_enumeration(crate::interfaces::variables::VELOCITY_SOURCE, 1);
    let mut worst_with_trolley_reading_low = |rope_drift: f64| {
        v.set_real(crate::interfaces::variables::ESTIMATOR_ROPE_MOMENT_DRIFT, rope_drift);
        let c = Config::from_values(&v).unwrap();
        let schedule = CoupledSchedule::design(&c.model, c.rope, c.mass, &c.coupled).unwrap();
        let g = schedule.gains(&OP);
        let fb = FullFeedback { k: g.k, k_i: g.k_i };
        let s = structure(&c);
        let exact = worst_pole(&estimated_closed_loop(&c.model, &OP, &OP, &fb, &s, [1.0; 4]).unwrap(), c.period);
        let low =
            worst_pole(&estimated_closed_loop(&c.model, &OP, &OP, &fb, &s, [0.88, 1.0, 1.0, 1.0]).unwrap(), c.period);
        (exact, low)
    };
    let default = Values::from_start(crate::interfaces::variables::VARIABLES)
        .real(crate::interfaces::variables::ESTIMATOR_ROPE_MOMENT_DRIFT);
    let (exact, low) = worst_with_trolley_reading_low(default);
    assert!(exact.re < 0.0 && low.re < 0.0, "rope drift {default}: exact {exact}, reading low {low}");
    let (exact, low) = worst_with_trolley_reading_low(1.0);
    assert!(exact.re < 0.0 && low.re > 0.0, "rope drift 1: exact {exact}, reading low {low}");
}

/// The certificates run the loop with the estimator: with the default weights it holds
/// the model's friction at rest but not 1.5 × (where the co-simulation of fig8-encoders'
/// mismatch plant hunts), so the default `certificate_friction` refuses it, naming the
/// estimator; 1.2 × passes.
#[test]
fn the_rest_loop_check_covers_the_estimator_and_refuses_what_it_cannot_hold() {
    let mut v = Values::from_start(crate::interfaces::variables::VARIABLES);
    v.set_enumeration(crate::interfaces::variables::VELOCITY_SOURCE, 1);
    let Err(err) = crate::CraneController::configured(&v, None) else { panic!("accepted at 1.5 x") };
    let err = err.0;
    assert!(err.contains("the loop at rest hunts") && err.contains("velocity_source = estimated"), "{err}");
    v.set_real(crate::interfaces::variables::CERTIFICATE_FRICTION, 1.2);
    assert!(crate::CraneController::configured(&v, None).is_ok());
    // With measured velocities the same weights hold 1.5 ×.
    v.set_enumeration(crate::interfaces::variables::VELOCITY_SOURCE, 0);
    v.set_real(crate::interfaces::variables::CERTIFICATE_FRICTION, 1.5);
    assert!(crate::CraneController::configured(&v, None).is_ok());
}

/// sliding_gains (on by default): the sliding table is designed and certified in every
/// regime of the blend at initialisation; the paper's design has no second table, nor
/// does the loop on estimated velocities (the stiff table alone runs there).
#[test]
fn the_sliding_table_is_certified_in_each_regime_and_needs_the_coupled_design() {
    let mut v = Values::from_start(crate::interfaces::variables::VARIABLES);
    v.set_boolean(crate::interfaces::variables::SLIDING_GAINS, true);
    let log = std::cell::RefCell::new(Vec::<String>::new());
    let c = Config::from_values(&v).unwrap();
    let schedule = design_coupled(&c, Some(&|m: &str| log.borrow_mut().push(m.to_string()))).unwrap();
    assert!(schedule.sliding_gains(&OP).is_some());
    assert!(
        log.borrow().iter().any(|m| m.contains("sliding_gains: the sliding table certified")),
        "{:?}",
        log.borrow()
    );
    // Softer where it slides: smaller velocity gains on both drives.
    let (stiff, soft) = (schedule.gains(&OP), schedule.sliding_gains(&OP).unwrap());
    assert!(soft.k[(0, 4)].abs() < stiff.k[(0, 4)].abs() && soft.k[(1, 6)].abs() < stiff.k[(1, 6)].abs());
    v.set_enumeration(crate::interfaces::variables::DESIGN, 0);
    assert!(Config::from_values(&v).unwrap().sliding.is_none(), "the paper's design has one table");
    v.set_enumeration(crate::interfaces::variables::DESIGN, 1);
    v.set_enumeration(crate::interfaces::variables::VELOCITY_SOURCE, 1);
    assert!(Config::from_values(&v).unwrap().sliding.is_none(), "the estimate's speed does not switch tables");
}

/// A refusal names its cause. At T_s = 10 ms the default design is too fast for its period:
/// the nominal loop (the plant equal to the controller's model) has poles near π/T_s, and
/// the message says so with T_s instead of blaming the load data. At T_s = 1 ms with a
/// load-data error the loop cannot take (no integrator, which would be blamed first), the
/// load data are blamed.
#[test]
fn a_refusal_names_the_period_when_the_nominal_loop_fails() {
    use crate::interfaces::variables::*;
    use crate::tick::law::Controller;
    let refusal = |setup: &dyn Fn(&mut Values)| {
        let mut v = Values::from_start(VARIABLES);
        setup(&mut v);
        match Controller::designed(Config::from_values(&v).unwrap(), None) {
            Ok(_) => panic!("the design was certified"),
            Err(e) => e.to_string(),
        }
    };
    // Designed in continuous time (feedback_design = continuous; auto takes the sampled
    // design there, see the next test).
    let period = refusal(&|v| {
        v.set_real(T_S, 0.01);
        v.set_enumeration(FEEDBACK_DESIGN, FeedbackDesign::Continuous as i32);
    });
    println!("{period}");
    assert!(period.contains("the nominal loop") && period.contains("T_s = 0.01 s"), "{period}");
    assert!(period.contains("feedback_design = discrete"), "{period}");
    assert!(!period.contains("load-data errors"), "{period}");
    let load_data = refusal(&|v| {
        v.set_real(ROBUST_L_R0, 0.5);
        v.set_boolean(INTEGRAL_ACTION, false);
    });
    println!("{load_data}");
    assert!(load_data.contains("load-data errors") && !load_data.contains("the nominal loop"), "{load_data}");
}

/// The certificate of one feedback on its own, each loop built from scratch (its plant
/// discretised for it): what [`certify_each`] must give for each of its feedbacks.
fn certified_alone(c: &Config, fb: Feedback, s: &LoopStructure) -> Outcome {
    let (mut worst, mut checked): (Option<Finding>, usize) = (None, 0);
    for (op, interpolated) in points(&c.rope, &c.mass) {
        let probed = probe(&c.model, &op, s);
        let mut seen = Vec::new();
        for fm in [0.0, -1.0, 1.0] {
            for fl in [0.0, -1.0, 1.0] {
                let plant = OperatingPoint {
                    l_R0: op.l_R0 * (1.0 + fl * c.robust.rope),
                    m_L: op.m_L * (1.0 + fm * c.robust.mass),
                };
                let pole = checked_pole(&c.model, probed.as_ref(), &plant, &fb(&op), s, &mut seen);
                let finding = Finding { controller: op, plant, interpolated, pole };
                checked += 1;
                if pole.re.is_nan() || pole.re >= -c.certificate_margin {
                    return Outcome::Failed(finding);
                }
                if worst.is_none_or(|w| pole.re > w.pole.re) {
                    worst = Some(finding);
                }
            }
        }
    }
    Outcome::Certified { worst: worst.unwrap(), checked }
}

/// The stiff table's certificate and the three sliding regimes' share their points' probed
/// observers and sampled plants: each outcome (worst finding or first failure, bit for bit)
/// is that of its certificate on its own, for the defaults, the variants with a sliding
/// table, without load-data errors (plants that repeat) and with a margin that fails.
#[test]
fn the_certificates_sharing_their_plants_have_the_outcomes_of_each_alone() {
    use crate::interfaces::variables::*;
    let variants: [crate::interfaces::variants::Variant; 6] = [
        ("defaults", |_| {}),
        ("coupled without integrators", |v| v.set_boolean(INTEGRAL_ACTION, false)),
        ("observers off", |v| v.set_boolean(OBSERVER, false)),
        ("coupled, load-moment observer", |v| v.set_boolean(LOAD_MOMENT_OBSERVER, true)),
        ("no load-data errors", |v| {
            v.set_real(ROBUST_M_L, 0.0);
            v.set_real(ROBUST_L_R0, 0.0);
        }),
        ("margin 1.2", |v| v.set_real(CERTIFICATE_MARGIN, 1.2)),
    ];
    let mut failed = 0;
    for (name, set) in variants {
        let mut v = Values::from_start(VARIABLES);
        set(&mut v);
        let c = Config::from_values(&v).unwrap();
        let stiff = CoupledSchedule::design(&c.model, c.rope, c.mass, &c.coupled).unwrap();
        let both = stiff.clone().with_sliding(&c.model, &c.coupled, c.sliding.as_ref().unwrap()).unwrap();
        let s = structure(&c);
        let stiff_fb = |op: &OperatingPoint| {
            let g = stiff.gains(op);
            FullFeedback { k: g.k, k_i: g.k_i }
        };
        let table = &both;
        let [f0, f1, f2] = REGIMES.map(|(_, shares)| move |op: &OperatingPoint| regime(table, op, shares));
        let feedbacks: [Feedback; 4] = [&stiff_fb, &f0, &f1, &f2];
        let shared = certify_each(&c.model, &c.rope, &c.mass, feedbacks, &s, &c.robust, c.certificate_margin);
        for (outcome, fb) in shared.iter().zip(feedbacks) {
            assert_eq!(*outcome, certified_alone(&c, fb, &s), "{name}");
            failed += usize::from(matches!(outcome, Outcome::Failed(_)));
        }
    }
    // The margin that fails fails some of them (so that the first failure is compared too).
    assert!(failed > 0);
}
