//! The runner's side of the hoist with the packaged FMUs: the wiring of a hoisting run, its
//! trace columns, load changes and rope-length targets, and the clear refusals when the
//! controller has no hoist axis.

use std::path::PathBuf;

use runner::cosim::{self, Fmus};
use runner::scenario::{self, LoadChange, Target, Value, Variant};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn fmus() -> Fmus {
    Fmus::load(&root().join("dist"), &root().join("scenarios")).expect("./package.sh builds dist/")
}

/// Whether the packaged controller has the hoist axis (an output tau_MH).
fn controller_hoists(f: &Fmus) -> bool {
    f.controller.description.variables.iter().any(|v| v.name == "tau_MH")
}

fn held() -> scenario::Scenario {
    scenario::find(&root().join("scenarios"), "hoist-held").unwrap()
}

#[test]
fn a_held_hoist_records_its_columns_and_a_picked_up_load_reaches_the_controller_through_the_load_cell() {
    let f = fmus();
    let mut s = held();
    s.duration = 8.0;
    // 10 kg more at 3 s: the static friction of the hoist (150 N) holds the extra weight
    // (98 N) at the unchanged torque.
    s.loads = vec![LoadChange { t: 3.0, m_L: 940.0 }];
    let trace = cosim::run(&f, &s, None, Variant::Nominal, None).unwrap();
    for column in ["l_R", "z_L", "tau_MH", "m_L", "m_L_meas", "F_R", "end_stop_H", "rope_slack"] {
        assert!(trace.extra_column(column).is_some(), "column {column}: {:?}", trace.extra_names);
    }
    let (m, meas, l) = (
        trace.extra_column("m_L").unwrap(),
        trace.extra_column("m_L_meas").unwrap(),
        trace.extra_column("l_R").unwrap(),
    );
    let at = |time: f64| (time / s.step).round() as usize;
    assert_eq!((m[at(2.9)], m[at(3.1)]), (930.0, 940.0));
    // The load cell (T_load_cell = 0.5 s): one time constant after the pick-up, 1 − 1/e of
    // the step, read by the controller through m_L_meas → m_L every step.
    let expected = 930.0 + 10.0 * (1.0 - (-1.0f64).exp());
    assert!((meas[at(3.5) + 1] - expected).abs() < 0.05, "{} vs {expected}", meas[at(3.5) + 1]);
    // Held by the torque alone until the pick-up (the rope creeps by less than 0.2 mm), then
    // the regularised friction lets the extra 98 N creep at the speed where it carries it,
    // F_static_H tanh(v / v_friction_reg) = 98.1 N: v = 0.78 mm/s.
    assert!(l[..at(3.0)].iter().all(|&x| (x - 4.85).abs() < 2e-4), "l_R before the pick-up");
    let creep = (l[at(8.0) - 1] - l[at(4.0)]) / (8.0 - s.step - 4.0);
    let expected_creep = (98.1f64 / 150.0).atanh() * 1e-3;
    println!("creep after the pick-up {:.3} mm/s (friction law: {:.3} mm/s)", creep * 1e3, expected_creep * 1e3);
    assert!((creep - expected_creep).abs() < 0.2 * expected_creep, "creep {creep} m/s");
    assert!(trace.extra_column("rope_slack").unwrap().iter().all(|&x| x == 0.0));
    if !controller_hoists(&f) {
        assert!(trace.notes.iter().any(|n| n.contains("no output tau_MH")), "{:?}", trace.notes);
        assert!(trace.extra_column("tau_MH").unwrap().iter().all(|&x| x == 45.6165));
    }
    // The move itself: the fixed-rope fig8 reaches its target within a few mm in 8 s.
    let y = trace.column("y_L");
    assert!((y[y.len() - 1] - 2.0).abs() < 0.01, "y_L = {}", y[y.len() - 1]);
}

#[test]
fn a_hoist_scenario_says_what_a_controller_without_the_hoist_axis_lacks() {
    let f = fmus();
    if controller_hoists(&f) {
        return;
    }
    // No torque to hold the hoist at: refused, naming tau_MH.
    let mut s = held();
    s.plant.remove("tau_MH");
    let err = cosim::run(&f, &s, None, Variant::Nominal, None).unwrap_err().to_string();
    assert!(err.contains("no output tau_MH") && err.contains("hoist axis"), "{err}");
    // Rope-length targets need the controller's l_R_target.
    let mut s = held();
    s.targets.push(Target { t: 2.0, y_L: None, phi_L_deg: None, l_R: Some(3.0) });
    let err = cosim::run(&f, &s, None, Variant::Nominal, None).unwrap_err().to_string();
    assert!(err.contains("l_R_target"), "{err}");
}

#[test]
fn the_issues_hoisting_scenarios_load_and_a_load_change_needs_the_hoist() {
    let dir = root().join("scenarios").join("hoist");
    let names: Vec<String> = scenario::available(&dir).unwrap().into_keys().collect();
    assert_eq!(
        names,
        ["hoist-fig8", "hoist-lowering", "hoist-pick-up", "hoist-table-edges", "hoist-work-cycle"].map(String::from)
    );
    for name in &names {
        let s = scenario::find(&dir, name).unwrap();
        assert!(s.hoists(None), "{name}");
        assert_eq!(s.controller.get("hoist"), Some(&Value::Bool(true)), "{name}");
    }
    // The folder shares the main mismatch variant, hoist factors included.
    let mismatch = scenario::load_mismatch(&dir).unwrap();
    assert_eq!(mismatch.factors.get("F_static_H"), Some(&1.5));
    // Load changes without the hoist are refused when the file is read.
    let tmp = std::env::temp_dir().join(format!("hoist-load-{}.toml", std::process::id()));
    std::fs::write(&tmp, "name = \"x\"\ndescription = \"x\"\n[[loads]]\nt = 1.0\nm_L = 2000.0\n").unwrap();
    let err = scenario::load(&tmp).unwrap_err().to_string();
    std::fs::remove_file(&tmp).unwrap();
    assert!(err.contains("hoist = true"), "{err}");
}
