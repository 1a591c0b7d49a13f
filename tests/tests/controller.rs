//! The controller's parts against the paper's linear model, and the packaged
//! CraneController through FMI.

use crane_controller::config::Mode;
use crane_controller::interfaces::variables as cv;
use crane_controller::model::OperatingPoint;
use crane_controller::tick::feedforward::flat as feedforward;
use crane_controller::tick::trajectory::Transition;
use crane_controller::{CraneController, Measurement};
use fmu::Values;
use fmu_tests::paper::{paper_state_space, Mat8, NOMINAL};
use fmu_tests::{import, new_sim};
use nalgebra::{SMatrix, SVector};

type Vec8 = SVector<f64, 8>;

fn nominal_controller() -> CraneController {
    CraneController::configured(&Values::from_start(cv::VARIABLES), None).expect("the default tuning is certified")
}

const OP: OperatingPoint = OperatingPoint { l_R0: 4.85, m_L: 930.0 };

/// The paper's scheme: its observer on the b-axis design model (the defaults add the
/// friction-aware and load-moment observers, tested in control_goals.rs and the controller).
fn paper_values() -> Values {
    let mut v = Values::from_start(cv::VARIABLES);
    for b in [cv::FRICTION_AWARE_OBSERVER, cv::EXACT_STATIC_FEEDFORWARD, cv::LOAD_MOMENT_OBSERVER, cv::INTEGRAL_ACTION]
    {
        v.set_boolean(b, false);
    }
    v.set_enumeration(cv::DESIGN, 0);
    v.set_real(cv::ENCODER_FILTER_TIME, 0.0);
    // The paper's observer hunts at rest (README): accepted for the paper's scheme.
    v.set_real(cv::CERTIFICATE_FRICTION, 0.0);
    v
}

/// Full-state feedback matrix of the two decentralised laws.
fn k_fb(c: &CraneController, op: &OperatingPoint) -> SMatrix<f64, 2, 8> {
    let g = c.schedule().unwrap().gains(op);
    let lever = op.l_R0 + NOMINAL.s_l;
    let (ky, kb) = (g.k_y, g.k_b);
    SMatrix::<f64, 2, 8>::from_row_slice(&[
        ky[0] + ky[1],
        ky[1] * lever,
        0.0,
        0.0,
        ky[2] + ky[3],
        ky[3] * lever,
        0.0,
        0.0, //
        0.0,
        0.0,
        kb[0],
        kb[1],
        0.0,
        0.0,
        kb[2],
        kb[3],
    ])
}

/// Largest |y_L − y_L,ref| and |φ_L − φ_L,ref| when the paper's linear model, started on
/// the reference, is driven by the feedforward plus feedback on the error (continuous time,
/// RK4 with 1 ms steps; the references are evaluated at every stage).
fn linear_tracking_error(mode: Mode) -> (f64, f64) {
    let c = nominal_controller();
    let cfg = c.config().unwrap();
    let (a, b) = paper_state_space(&NOMINAL);
    let k = k_fb(&c, &OP);
    let move_y = Transition::new(0.5, 8.0, &[0.0; 5], 2.0).unwrap();
    let tilt = Transition::new(2.0, 4.0, &[0.0; 5], 6f64.to_radians()).unwrap();
    let reference = |t: f64| {
        let (wy, wphi) = (move_y.evaluate(t), tilt.evaluate(t));
        let r = feedforward::reference(mode, &cfg.model, &OP, &wy, &wphi);
        let mut x = Vec8::zeros();
        for i in 0..4 {
            x[i] = r.q[i];
            x[4 + i] = r.qd[i];
        }
        (x, SVector::<f64, 2>::new(r.force_trolley, r.force_carriage), wy[0], wphi[0])
    };
    let f = |t: f64, x: &Vec8| {
        let (xr, ur, _, _) = reference(t);
        a * x + b * (ur - k * (x - xr))
    };
    let h = 1e-3;
    let mut x = reference(0.0).0;
    let (mut ey, mut ephi) = (0.0f64, 0.0f64);
    for n in 0..12_000 {
        let t = n as f64 * h;
        let k1 = f(t, &x);
        let k2 = f(t + h / 2.0, &(x + k1 * (h / 2.0)));
        let k3 = f(t + h / 2.0, &(x + k2 * (h / 2.0)));
        let k4 = f(t + h, &(x + k3 * h));
        x += (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0);
        let (_, _, y_ref, phi_ref) = reference(t + h);
        // y_L = C x, the first row of (19).
        let y = x[0] + NOMINAL.l * x[1] + x[2] + NOMINAL.s_l * x[3];
        ey = ey.max((y - y_ref).abs());
        ephi = ephi.max((x[3] - phi_ref).abs());
    }
    (ey, ephi)
}

#[test]
fn the_central_feedforward_is_exact_on_the_linear_model() {
    let (ey, ephi) = linear_tracking_error(Mode::Central);
    let (dy, dphi) = linear_tracking_error(Mode::Decentralised);
    println!("central: {ey:.1e} m, {ephi:.1e} rad; decentralised: {dy:.1e} m, {dphi:.1e} rad");
    assert!(ey < 1e-10 && ephi < 1e-11, "central feedforward leaves {ey:e} m, {ephi:e} rad");
    // The same test fails when the coupling terms are dropped.
    assert!(dy > 1e-5 && dphi > 1e-4);
}

/// Advances the b-axis design model over one period with the force held: RK4 with ten
/// substeps, exact enough for the observer tests.
fn hold_force(model: &crane_controller::model::AxisModel, x: &mut SVector<f64, 4>, force: f64, period: f64) {
    let dt = period / 10.0;
    let f = |x: &SVector<f64, 4>| model.a * x + model.b * force;
    for _ in 0..10 {
        let k1 = f(x);
        let k2 = f(&(*x + k1 * (dt / 2.0)));
        let k3 = f(&(*x + k2 * (dt / 2.0)));
        let k4 = f(&(*x + k3 * dt));
        *x += (k1 + (k2 + k3) * 2.0 + k4) * (dt / 6.0);
    }
}

#[test]
fn the_observer_estimates_a_constant_friction_force_with_the_designed_time_constant() {
    let mut c = CraneController::configured(&paper_values(), None).unwrap();
    let cfg = c.config().unwrap().clone();
    let alpha0 = cfg.alpha_0;
    // The b-axis design model at rest, with a constant friction force on the carriage.
    let model = cfg.model.b_axis(OP.m_L).unwrap();
    let friction = 120.0;
    let mut x = SVector::<f64, 4>::zeros();
    let meas = |x: &SVector<f64, 4>| Measurement {
        q: [0.0, 0.0, x[0], x[1]],
        qd: [0.0, 0.0, x[2], x[3]],
        op: OP,
        targets: [0.0, 0.0],
    };
    c.start(&meas(&x), 0.0);
    let period = cfg.period;
    let mut worst: f64 = 0.0;
    for k in 0..(3.0 / alpha0 / period) as usize {
        let t = k as f64 * period;
        let out = c.tick(&meas(&x), t, None);
        let expected = friction * (1.0 - (-alpha0 * t).exp());
        worst = worst.max((out.estimate[1] - expected).abs() / friction);
        hold_force(&model, &mut x, out.torque[1] * cfg.model.k_GC - friction, period);
    }
    println!("largest deviation of F_FC_hat from F (1 - exp(-alpha_0 t)): {:.2e} of F", worst);
    assert!(worst < 0.01, "{worst}");
    // And the compensation works: the carriage comes back to rest at the reference.
    assert!(x[0].abs() < 1e-4, "b_C = {}", x[0]);
}

#[test]
fn gains_are_continuous_across_the_table() {
    let c = nominal_controller();
    let s = c.schedule().unwrap();
    let n = 2000;
    for l in [2.0, 3.3, 4.85, 8.0] {
        let mut prev = s.gains(&OperatingPoint { l_R0: l, m_L: 400.0 });
        let mut worst_jump: f64 = 0.0;
        let mut total: f64 = 0.0;
        for i in 1..=n {
            let g = s.gains(&OperatingPoint { l_R0: l, m_L: 400.0 + 1600.0 * i as f64 / n as f64 });
            let jump = ((g.k_y - prev.k_y).norm() / g.k_y.norm()).max((g.k_b - prev.k_b).norm() / g.k_b.norm());
            worst_jump = worst_jump.max(jump);
            total += jump;
            prev = g;
        }
        // Continuous and piecewise linear: no step is much larger than the average one.
        assert!(worst_jump < 10.0 * total / n as f64, "l_R0 = {l}: jump {worst_jump:e} vs mean {:e}", total / n as f64);
    }
    for m in [400.0, 930.0, 2000.0] {
        let mut prev = s.gains(&OperatingPoint { l_R0: 2.0, m_L: m });
        let mut worst_jump: f64 = 0.0;
        let mut total: f64 = 0.0;
        for i in 1..=n {
            let g = s.gains(&OperatingPoint { l_R0: 2.0 + 6.0 * i as f64 / n as f64, m_L: m });
            let jump = (g.k_y - prev.k_y).norm() / g.k_y.norm();
            worst_jump = worst_jump.max(jump);
            total += jump;
            prev = g;
        }
        assert!(worst_jump < 10.0 * total / n as f64, "m_L = {m}");
    }
}

#[test]
fn the_default_schedule_is_certified_and_a_bad_tuning_is_refused_with_the_point_and_pole() {
    let c = nominal_controller();
    let cfg = c.config().unwrap();
    // Independently of the certificate's own loop: every grid point, full 8-state model.
    let s = c.schedule().unwrap();
    for i in 0..s.rope.points {
        for j in 0..s.mass.points {
            let op = OperatingPoint { l_R0: s.rope.value(i), m_L: s.mass.value(j) };
            let (a, b) = paper_state_space(&fmu_tests::paper::P { m_l: op.m_L, l: op.l_R0, ..NOMINAL });
            let closed: Mat8 = a - b * k_fb(&c, &op);
            let worst = closed.complex_eigenvalues().iter().map(|l| l.re).fold(f64::MIN, f64::max);
            assert!(worst < 0.0, "unstable at {op:?}: {worst}");
        }
    }
    assert_eq!((cfg.mass.min, cfg.mass.max, cfg.rope.min, cfg.rope.max), (400.0, 2000.0, 2.0, 8.0));

    // The paper's per-axis design (the default is the coupled one, which these weights do not
    // enter).
    let mut values = Values::from_start(cv::VARIABLES);
    values.set_enumeration(cv::DESIGN, 0);
    values.set_real(cv::BRYSON_PHI_L, 0.5f64.to_radians());
    values.set_real(cv::BRYSON_OMEGA_L, 0.05);
    let err =
        CraneController::configured(&values, None).expect_err("a high b-axis weight destabilises the coupled loop");
    println!("{err}");
    assert!(
        err.0.contains("stability certificate failed") && err.0.contains("m_L =") && err.0.contains("pole"),
        "{err}"
    );
}

#[test]
fn ticks_fall_on_the_sampling_grid_whatever_the_communication_step() {
    // Through FMI: a 2.5 ms step runs the ticks at 0, 1, 2 ms; the next one 3 and 4 ms.
    let fmu = import("CraneController");
    let count = |steps: &[f64]| {
        let mut s = new_sim(&fmu, "ticks");
        s.initialise(&[], &[]);
        s.set("y_L_target", 1.0);
        let mut refs = Vec::new();
        for &h in steps {
            s.step(h);
            refs.push(s.get("y_L_ref"));
        }
        refs
    };
    let fine = count(&[1e-3; 10]);
    let odd = count(&[2.5e-3, 2.5e-3, 2.5e-3, 2.5e-3]);
    // After 2.5 ms the last tick was at 2 ms: the reference of the third 1 ms step.
    assert_eq!(odd[0], fine[2]);
    assert_eq!(odd[1], fine[4]);
    assert_eq!(odd[3], fine[9]);
    assert!(fine[9] > 0.0);
}

#[test]
fn the_fmu_refuses_a_tuning_the_certificate_rejects() {
    use fmu_tests::host::Host;
    use fmu_tests::raw::{Lib, ERROR, OK};
    let lib = Lib::packaged("CraneController");
    let host = Host::new();
    let c = lib.instantiate_with(
        Some(c"bad-tuning"),
        fmi_sys::fmi2::fmi2Type_fmi2CoSimulation,
        Some(&lib.guid),
        Some(host.callbacks()),
    );
    assert!(!c.is_null());
    unsafe {
        assert_eq!(lib.api.fmi2SetInteger(c, &lib.vr("design"), 1, &0), OK);
    }
    assert_eq!(lib.set_real(c, &["bryson_phi_L", "bryson_omega_L"], &[0.5f64.to_radians(), 0.05]), OK);
    assert_eq!(lib.setup(c), OK);
    assert_eq!(lib.enter(c), OK);
    assert_eq!(lib.exit(c), ERROR);
    // The refusal is the certificate's, with the operating point, the pole and what to change.
    let parts = [
        "fmi2ExitInitializationMode",
        "stability certificate failed",
        "closed loop at m_L = ",
        "has the pole",
        "bryson_",
    ];
    assert!(host.said(ERROR, &parts), "{:?}", host.messages());
    lib.free(c);
}

#[test]
fn the_observer_does_not_wind_up_when_the_torque_saturates() {
    // The carriage limit (100 N) is below the friction (120 N): the drive saturates for
    // the whole run, the carriage is dragged back, and the observer, fed the force actually
    // applied, still estimates the true friction.
    let mut values = paper_values();
    values.set_real(cv::TAU_MC_MAX, 100.0 / 628.0);
    // No recovery: after 0.5 s at the limit it would re-plan the y_L reference from the
    // dragged load, whose coupling into the carriage this b-axis-only plant does not have.
    values.set_boolean(cv::ENVELOPE, false);
    let mut c = CraneController::configured(&values, None).unwrap();
    let cfg = c.config().unwrap().clone();
    let model = cfg.model.b_axis(OP.m_L).unwrap();
    let friction = 120.0;
    let mut x = SVector::<f64, 4>::zeros();
    let meas = |x: &SVector<f64, 4>| Measurement {
        q: [0.0, 0.0, x[0], x[1]],
        qd: [0.0, 0.0, x[2], x[3]],
        op: OP,
        targets: [0.0, 0.0],
    };
    c.start(&meas(&x), 0.0);
    let mut last = Default::default();
    for k in 0..(4.0 / cfg.alpha_0 / cfg.period) as usize {
        last = c.tick(&meas(&x), k as f64 * cfg.period, None);
        hold_force(&model, &mut x, last.torque[1] * cfg.model.k_GC - friction, cfg.period);
    }
    let out: crane_controller::TickOutput = last;
    assert!(out.saturated[1], "the carriage drive is at its limit");
    assert!((out.torque[1] * cfg.model.k_GC - 100.0).abs() < 1e-9);
    println!("F_FC_hat = {:.3} N with the drive saturated (true friction {friction} N)", out.estimate[1]);
    assert!((out.estimate[1] - friction).abs() < 0.02 * friction, "wound up to {}", out.estimate[1]);
}

/// The gain outputs report the gains of the design that runs, read through FMI after one
/// step at the default operating point. The default coupled design: `k_c` is the coupled
/// table's K at the measured load data, `k_ci` its integral gains (the φ_L integrator only,
/// so the y_L column is 0), and the paper's `k_y`, `k_b` read 0. With `design = paper`:
/// `k_y`, `k_b` are the paper's tables and `k_c` reads 0.
#[test]
fn the_gain_outputs_report_the_gains_of_the_design_that_runs() {
    let fmu = import("CraneController");
    let coupled_names: Vec<String> = (1..=2).flat_map(|i| (1..=8).map(move |j| format!("k_c[{i},{j}]"))).collect();
    let integral_names: Vec<String> = (1..=2).flat_map(|i| (1..=2).map(move |j| format!("k_ci[{i},{j}]"))).collect();
    let paper_names: Vec<String> =
        (1..=4).map(|i| format!("k_y[{i}]")).chain((1..=4).map(|i| format!("k_b[{i}]"))).collect();

    let mut s = new_sim(&fmu, "coupled gains");
    s.initialise(&[], &[]);
    s.step(1e-3);
    let table = nominal_controller().schedule().unwrap().coupled.as_ref().expect("coupled by default").gains(&OP);
    for (n, name) in coupled_names.iter().enumerate() {
        assert_eq!(s.get(name), table.k[(n / 8, n % 8)], "{name}");
    }
    for (n, name) in integral_names.iter().enumerate() {
        assert_eq!(s.get(name), table.k_i[(n / 2, n % 2)], "{name}");
    }
    assert!(table.k.iter().all(|k| k.is_finite()) && table.k[(0, 0)] != 0.0 && table.k[(1, 3)] != 0.0);
    assert!(table.k_i[(1, 1)] != 0.0 && table.k_i[(0, 0)] == 0.0 && table.k_i[(1, 0)] == 0.0);
    assert!(paper_names.iter().all(|n| s.get(n) == 0.0));

    let mut s = new_sim(&fmu, "paper gains");
    s.set_integer("design", 0);
    s.initialise(
        &[("encoder_filter_time", 0.0), ("certificate_friction", 0.0)],
        &[
            ("integral_action", false),
            ("friction_aware_observer", false),
            ("exact_static_feedforward", false),
            ("load_moment_observer", false),
        ],
    );
    s.step(1e-3);
    let paper = CraneController::configured(&paper_values(), None).unwrap().schedule().unwrap().gains(&OP);
    let expected: Vec<f64> = paper.k_y.iter().chain(paper.k_b.iter()).copied().collect();
    let reported: Vec<f64> = paper_names.iter().map(|n| s.get(n)).collect();
    assert_eq!(reported, expected);
    assert!(expected.iter().all(|&k| k != 0.0));
    assert!(coupled_names.iter().chain(&integral_names).all(|n| s.get(n) == 0.0));
}
