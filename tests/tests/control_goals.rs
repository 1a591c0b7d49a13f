//! The control goals of issue 10 that this branch addresses, through the packaged FMUs and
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
    assert!(ours.y_L_settling.unwrap() < 1.0 && ours.phi_L_settling.unwrap() < 1.0, "decaying: {ours:?}");
    let mismatch = run(&f, &long_fig8(), None, Variant::Mismatch);
    println!("default, mismatch: {mismatch:?}");
    assert!(!grows(&mismatch), "{mismatch:?}");
    // The paper's observer takes the sticking friction as a disturbance: a limit cycle of
    // millimetres (rest_loop: pole +0.046 ± 1.46i at rest, describing function 3.6 s).
    let theirs = run(&f, &paper(long_fig8()), None, Variant::Nominal);
    println!("paper: {theirs:?}");
    assert!(theirs.y_L_steady_error.unwrap() > 1e-3, "{theirs:?}");
}

fn held_tilt(deg: f64) -> Scenario {
    let mut s = scenario("fig8");
    s.name = format!("tilt{deg}");
    s.duration = 70.0;
    s.targets = vec![Target { t: 1.0, y_L: None, phi_L_deg: Some(deg) }];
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
    let off = run(&f, &s, Some("no-observer"), Variant::Mismatch);
    let (a, b) = (on.phi_L_steady_error_deg.unwrap(), off.phi_L_steady_error_deg.unwrap());
    println!("fig6 mismatch steady phi_L: observer {a:.4}°, without {b:.4}°, ratio {:.0}", b / a);
    assert!(b >= 10.0 * a, "observer {a}°, without {b}°");
}
