//! The default's control goals, through the packaged FMUs and
//! the runner's master: the default scenarios settle over their holds, no hunting at rest
//! (and the paper's scheme does hunt, by the mechanism measured in rest_loop), the held 15°
//! tilt, and a disturbance rejection worth having in fig6.

use std::path::PathBuf;

use runner::cosim::{self, Fmus};
use runner::metrics::{self, Metrics};
use runner::scenario::{self, Scenario, Target, Value, Variant};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn fmus() -> Fmus {
    fmu_tests::require_artifacts();
    Fmus::load(&root().join("dist"), &root().join("scenarios")).expect("./package.sh builds dist/")
}

fn scenario(name: &str) -> Scenario {
    scenario::find(&root().join("scenarios"), name).unwrap()
}

/// The parameters that select the paper's scheme.
const PAPER: [&str; 3] = ["friction_aware_observer", "exact_static_feedforward", "load_moment_observer"];

fn paper(mut s: Scenario) -> Scenario {
    for p in PAPER {
        s.controller.insert(p.into(), Value::Bool(false));
    }
    s.controller.insert("design".into(), Value::Int(0));
    s.controller.insert("encoder_filter_time".into(), Value::Real(0.0));
    s.controller.insert("certificate_friction".into(), Value::Real(0.0));
    s
}

fn run(f: &Fmus, s: &Scenario, case: Option<&str>, v: Variant) -> Metrics {
    let case = case.map(|n| s.cases.iter().find(|c| c.name == n).expect("case"));
    let trace = cosim::run(f, s, case, v, None).unwrap_or_else(|e| panic!("{}: {e}", s.name));
    metrics::compute(&trace, s.step)
}

/// Growth counts above what the encoders leave (0.1 mm, 0.01°): below that the error
/// dithers between quantisation steps and its envelope says nothing.
fn grows(m: &Metrics) -> bool {
    let (ey, ep) = (m.y_L_steady_error.unwrap(), m.phi_L_steady_error_deg.unwrap());
    (m.y_L_settling.unwrap() > 1.0 && ey > 1e-4) || (m.phi_L_settling.unwrap() > 1.0 && ep > 0.01)
}

#[test]
fn no_default_scenario_has_an_error_that_grows_over_a_hold() {
    let f = fmus();
    for name in ["fig6", "fig7", "fig8"] {
        let s = scenario(name);
        let cases: Vec<Option<&str>> =
            if s.cases.is_empty() { vec![None] } else { s.cases.iter().map(|c| Some(c.name.as_str())).collect() };
        for case in cases {
            for &v in &s.variants {
                let m = run(&f, &s, case, v);
                println!("{name} {case:?} {v:?}: {m:?}");
                assert!(m.holds >= 1, "{name}: a default scenario holds at least {} s", metrics::STEADY_HOLD);
                assert!(!grows(&m), "{name} {case:?} {v:?}: the error grows over a hold: {m:?}");
            }
        }
    }
}

#[test]
fn the_paper_shaped_runs_report_no_steady_state() {
    let f = fmus();
    let m = run(&f, &scenario("paper-fig8"), None, Variant::Nominal);
    assert_eq!((m.y_L_steady_error, m.y_L_settling, m.holds), (None, None, 0));
}

/// fig8's move, then a 200 s hold.
fn long_fig8() -> Scenario {
    let mut s = scenario("fig8");
    s.duration = 9.0 + 200.0;
    s
}

#[test]
fn no_hunting_at_rest_after_the_move_but_the_papers_observer_hunts() {
    let f = fmus();
    let ours = run(&f, &long_fig8(), None, Variant::Nominal);
    println!("default: {ours:?}");
    assert!(ours.y_L_steady_error.unwrap() <= 1e-5, "{ours:?}");
    // Decaying, or already at numerical zero (where the envelope ratio is rounding noise).
    let settled = |ratio: Option<f64>, steady: Option<f64>| ratio.unwrap() < 1.0 || steady.unwrap() < 1e-9;
    assert!(
        settled(ours.y_L_settling, ours.y_L_steady_error) && settled(ours.phi_L_settling, ours.phi_L_steady_error_deg),
        "decaying: {ours:?}"
    );
    let mismatch = run(&f, &long_fig8(), None, Variant::Mismatch);
    println!("default, mismatch: {mismatch:?}");
    assert!(!grows(&mismatch), "{mismatch:?}");
    // The paper's observer takes the sticking friction as a disturbance: a limit cycle of
    // millimetres (rest_loop: pole +0.046 ± 1.46i at rest, describing function 3.6 s).
    let theirs = run(&f, &paper(long_fig8()), None, Variant::Nominal);
    println!("paper: {theirs:?}");
    assert!(theirs.y_L_steady_error.unwrap() > 1e-3, "{theirs:?}");
}

/// The largest torque step between two periods over the last 10 s (N·m), per drive.
fn largest_torque_step_at_rest(f: &Fmus, s: &Scenario, v: Variant) -> [f64; 2] {
    let trace = cosim::run(f, s, None, v, None).unwrap();
    let n = (10.0 / s.step).round() as usize;
    ["tau_MT", "tau_MC"].map(|c| {
        let tau = trace.column(c);
        tau[tau.len() - n..].windows(2).map(|w| (w[1] - w[0]).abs()).fold(0.0, f64::max)
    })
}

#[test]
fn the_torques_do_not_chatter_at_rest_between_encoder_counts() {
    let f = fmus();
    let ours = largest_torque_step_at_rest(&f, &scenario("fig8"), Variant::Mismatch);
    let mut counts = scenario("fig8");
    counts.controller.insert("encoder_filter_time".into(), Value::Real(0.0));
    let theirs = largest_torque_step_at_rest(&f, &counts, Variant::Mismatch);
    println!("largest torque step in the last 10 s of fig8 (mismatch): filter {ours:?} N.m, counts {theirs:?} N.m");
    // A carriage count flipping moves the torques by about 0.56 / 0.5 N.m.
    assert!(theirs[0] > 0.3 && theirs[1] > 0.3, "{theirs:?}");
    assert!(ours[0] < 0.05 && ours[1] < 0.05, "{ours:?}");
}

#[test]
fn a_centre_of_gravity_five_percent_off_leaves_the_held_tilt_exact() {
    let f = fmus();
    for factor in [0.95, 1.05] {
        let mut s = held_tilt(6.0);
        s.plant.insert("s_L".into(), Value::Real(0.6 * factor));
        let m = run(&f, &s, None, Variant::Nominal);
        println!("s_L x{factor}: {m:?}");
        assert!(m.phi_L_steady_error_deg.unwrap() <= 0.01, "s_L x{factor}: {m:?}");
    }
}

#[test]
fn a_y_l_integrator_hunts_against_the_trolleys_static_friction_and_the_certificate_says_where() {
    // rest_loop::coupled_closed_loop: with the y_L integrator the trolley held by friction
    // cannot null both errors with the carriage alone. The certificate's rest loop refuses
    // it, naming the operating point (m_L = 400 kg, l_R0 = 3 m) and a plant friction 1.5 x
    // the model's; run there anyway, it hunts, and the default (phi_L integrator) settles.
    let f = fmus();
    let mut s = long_fig8();
    s.controller.insert("integral_y_L".into(), Value::Bool(true));
    let refused = cosim::run(&f, &s, None, Variant::Nominal, None).unwrap_err().to_string();
    assert!(refused.contains("the loop at rest hunts") && refused.contains("m_L = 400.0 kg"), "{refused}");
    let at = |y_l_integrator: bool| {
        let mut s = long_fig8();
        s.plant.insert("m_L".into(), Value::Real(400.0));
        s.plant.insert("l_R0".into(), Value::Real(3.0));
        for (name, nominal) in
            [("F_static_T", 350.0), ("F_coulomb_T", 250.0), ("F_static_C", 250.0), ("F_coulomb_C", 150.0)]
        {
            s.plant.insert(name.into(), Value::Real(1.5 * nominal));
        }
        s.controller.insert("integral_y_L".into(), Value::Bool(y_l_integrator));
        s.controller.insert("certificate_friction".into(), Value::Real(0.0));
        run(&f, &s, None, Variant::Nominal)
    };
    let hunting = at(true);
    let settled = at(false);
    println!("1.5 x friction, 400 kg, 3 m: y_L integrator {hunting:?}\nphi_L integrator alone {settled:?}");
    assert!(hunting.y_L_steady_error.unwrap() > 3e-5 && hunting.y_L_settling.unwrap() > 0.95, "{hunting:?}");
    assert!(settled.y_L_steady_error.unwrap() < 1e-5 && settled.y_L_settling.unwrap() < 0.5, "{settled:?}");
}

fn held_tilt(deg: f64) -> Scenario {
    let mut s = scenario("fig8");
    s.name = format!("tilt{deg}");
    s.duration = 70.0;
    s.targets = vec![Target { t: 1.0, y_L: None, phi_L_deg: Some(deg), l_R: None }];
    s
}

#[test]
fn a_held_15_degree_tilt_is_exact_on_the_nominal_plant() {
    let f = fmus();
    let ours = run(&f, &held_tilt(15.0), None, Variant::Nominal);
    let theirs = run(&f, &paper(held_tilt(15.0)), None, Variant::Nominal);
    println!("15°: default {ours:?}\npaper {theirs:?}");
    assert!(ours.phi_L_steady_error_deg.unwrap() <= 0.005, "{ours:?}");
    // The linear static part of the paper misses by about s_L φ³/3.
    assert!(theirs.phi_L_steady_error_deg.unwrap() > 0.5, "{theirs:?}");
}

#[test]
fn the_observer_makes_fig6_ten_times_better_under_model_mismatch() {
    let f = fmus();
    let s = scenario("fig6");
    let on = run(&f, &s, Some("observer"), Variant::Mismatch);
    let off = run(&f, &s, Some("no-rejection"), Variant::Mismatch);
    let (a, b) = (on.phi_L_steady_error_deg.unwrap(), off.phi_L_steady_error_deg.unwrap());
    println!("fig6 mismatch steady phi_L: observer {a:.4}°, without {b:.4}°, ratio {:.0}", b / a);
    assert!(b >= 10.0 * a, "observer {a}°, without {b}°");
}
