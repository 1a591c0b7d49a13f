//! The closed hoisting loop against its goals: every scenario of scenarios/hoist/ (the
//! hoisting plant with the controller's hoist axis, nominal and mismatch) keeps the limits of
//! its `[expect]` and `[expect.hoist]` tables, which are the goals of the hoisting crane
//! (docs/validation.md, "Hoisting"); and the varying-rope feedforward earns its place: the
//! constant-rope flat inverse on the same work cycle tracks y_L at least 3x worse.

use std::path::PathBuf;

use runner::cosim::{self, Fmus};
use runner::scenario::{self, Value, Variant};

fn hoist_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..").join("scenarios").join("hoist")
}

fn fmus() -> Fmus {
    fmu_tests::require_artifacts();
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    Fmus::load(&root.join("dist"), &hoist_dir()).expect("./package.sh builds dist/")
}

/// Runs a scenario (every case and variant) and asserts each of its checks; returns how many.
fn meets_its_goals(f: &Fmus, name: &str) -> usize {
    let s = scenario::find(&hoist_dir(), name).unwrap();
    let hoist = s.expect.as_ref().and_then(|e| e.hoist.as_ref()).expect("[expect.hoist]");
    assert!(
        hoist.max_torques.is_some() && hoist.max_rope_end_stop_contacts == Some(0),
        "{name}: every case's torque and stop goals"
    );
    // With its files (CSV and SVG per run, the runner's comparison figure) into a folder of its own.
    let out = std::env::temp_dir().join(format!("hoist-goals-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&out).unwrap();
    let runs = runner::run_trajectory(f, &s, &out, None, true).unwrap();
    std::fs::remove_dir_all(&out).unwrap();
    assert_eq!(runs.len(), s.variants.len() * s.cases.len().max(1), "{name}");
    let mut checks = 0;
    for run in &runs {
        // The hoisting goals are checked on every run, not only the envelope's.
        assert!(run.checks.iter().any(|c| c.what.starts_with("peak |torque|")), "{name}: {:?}", run.checks);
        for c in &run.checks {
            println!("{name} {} {}: {} = {}", run.case, run.variant, c.what, c.measured);
        }
        let failed: Vec<_> = run.checks.iter().filter(|c| !c.pass).collect();
        assert!(failed.is_empty(), "{name} {} {}: {failed:?}", run.case, run.variant);
        checks += run.checks.len();
    }
    checks
}

#[test]
fn the_work_cycle_meets_its_goals() {
    assert!(meets_its_goals(&fmus(), "hoist-work-cycle") >= 2 * 13);
}

#[test]
fn lowering_2_to_8_m_with_the_load_held_meets_its_goals() {
    assert!(meets_its_goals(&fmus(), "hoist-lowering") >= 2 * 10);
}

#[test]
fn a_pick_up_at_rest_meets_its_goals() {
    assert!(meets_its_goals(&fmus(), "hoist-pick-up") >= 2 * 10);
}

#[test]
fn hoisting_during_the_fig8_move_meets_its_goals() {
    assert!(meets_its_goals(&fmus(), "hoist-fig8") >= 2 * 13);
}

#[test]
fn the_table_edges_keep_their_limits() {
    assert!(meets_its_goals(&fmus(), "hoist-table-edges") >= 2 * 2 * 9);
}

/// The feedforward ablation: the work cycle with the constant-rope flat inverse
/// (evaluated at the measured rope length) against the varying-rope one.
#[test]
fn the_varying_rope_feedforward_tracks_the_work_cycle_at_least_3x_better_than_the_constant_rope_one() {
    let f = fmus();
    let s = scenario::find(&hoist_dir(), "hoist-work-cycle").unwrap();
    let mut constant = s.clone();
    constant.controller.insert("varying_rope_feedforward".into(), Value::Bool(false));
    for v in [Variant::Nominal, Variant::Mismatch] {
        let y_max = |s: &scenario::Scenario| {
            let trace = cosim::run(&f, s, None, v, None).unwrap();
            trace.column("e_y").iter().fold(0.0f64, |m, e| m.max(e.abs()))
        };
        let (hoisting, constant) = (y_max(&s), y_max(&constant));
        println!("{v:?}: y_L max {:.3} mm hoisting, {:.3} mm constant-rope", hoisting * 1e3, constant * 1e3);
        assert!(constant >= 3.0 * hoisting, "{v:?}: {constant} vs {hoisting}");
        // The constant-rope inverse misses by centimetres (the estimate: 12 mm on
        // a point-mass crane for 6 -> 3 m over 5 m in 9 s).
        assert!(constant > 5e-3, "{v:?}: {constant}");
    }
}
