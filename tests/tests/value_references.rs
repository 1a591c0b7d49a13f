//! The published interface of both FMUs: value references pinned for good, and the
//! declarations the plant and the controller share agreeing on every default.

use fmu::{Causality, Variable};
use fmu_tests::raw::Lib;

const MODELS: [(&str, &[Variable]); 2] = [
    ("CranePlant", crane_plant::variables::VARIABLES),
    ("CraneController", crane_controller::interfaces::variables::VARIABLES),
];

/// (name, value reference) as published, from tests/value_references/<model>.txt.
fn pinned(model: &str) -> Vec<(String, u32)> {
    let path = format!("{}/value_references/{model}.txt", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let (name, vr) = l.rsplit_once(' ').unwrap_or_else(|| panic!("{path}: bad line {l:?}"));
            (name.to_string(), vr.parse().unwrap_or_else(|_| panic!("{path}: bad line {l:?}")))
        })
        .collect()
}

#[test]
fn published_value_references_never_change() {
    for (model, table) in MODELS {
        let pins = pinned(model);
        assert!(pins.len() > 50, "{model}: the pinned list is the whole published table");
        for (name, vr) in &pins {
            let var = table.iter().find(|v| v.name == name);
            let var = var.unwrap_or_else(|| panic!("{model}: published variable {name} is gone"));
            assert_eq!(var.value_reference, *vr, "{model}: {name} was published with value reference {vr}");
        }
        // A variable not published yet takes a number no published one has.
        for var in table.iter().filter(|v| !pins.iter().any(|(n, _)| n == v.name)) {
            assert!(
                pins.iter().all(|(_, vr)| *vr != var.value_reference),
                "{model}: new variable {} takes the published value reference {}",
                var.name,
                var.value_reference
            );
        }
        // What the packaged FMU publishes is the table.
        let lib = Lib::packaged(model);
        let md = lib.model_description();
        let published: Vec<(String, u32)> =
            md.get_model_variables().map(|v| (v.name.clone(), v.value_reference)).collect();
        let declared: Vec<(String, u32)> = table.iter().map(|v| (v.name.to_string(), v.value_reference)).collect();
        assert_eq!(published, declared, "{model}: modelDescription.xml of dist/{model}.fmu");
    }
}

#[test]
fn the_two_fmus_agree_on_every_shared_declaration() {
    let (plant, controller) = (MODELS[0].1, MODELS[1].1);
    let mut shared = 0;
    for p in plant {
        let Some(c) = controller.iter().find(|c| c.name == p.name) else { continue };
        shared += 1;
        assert_eq!((p.kind, p.unit), (c.kind, c.unit), "{}", p.name);
        if p.causality == c.causality {
            // The same role: one declaration.
            assert_eq!(p.description, c.description, "{}", p.name);
            assert_eq!((p.start, p.min, p.max), (c.start, c.min, c.max), "{}", p.name);
        } else if p.start.is_some() && c.start.is_some() {
            // A plant parameter the controller measures (m_L, l_R0): the same nominal value
            // and range; a plant input it computes (the torques) starts at 0.
            assert_eq!(p.start, c.start, "{}", p.name);
            // The measured load mass admits a dead load cell's 0, which the plant's parameter
            // does not: the controller's supervision flags it.
            if p.causality == Causality::Parameter && p.name == "m_L" {
                assert_eq!((Some(0.0), p.max), (c.min, c.max), "{}", p.name);
            } else if p.causality == Causality::Parameter {
                assert_eq!((p.min, p.max), (c.min, c.max), "{}", p.name);
            }
        }
    }
    let names = |t: &[Variable], causality| t.iter().filter(|v| v.causality == causality).map(|v| v.name).collect();
    // Every measurement the plant outputs is a controller input, and the parameters of the
    // interface are parameters of both.
    let plant_outputs: Vec<&str> = names(plant, Causality::Output);
    let controller_inputs: Vec<&str> = names(controller, Causality::Input);
    for s in &crane_interface::MEASUREMENTS {
        assert!(plant_outputs.contains(&s.name) && controller_inputs.contains(&s.name), "{}", s.name);
    }
    let parameters =
        crane_interface::Mechanics::PARAMETERS.into_iter().chain(crane_interface::DriveFriction::PARAMETERS);
    for p in parameters {
        for (model, table) in MODELS {
            let v = table.iter().find(|v| v.name == p.name).unwrap_or_else(|| panic!("{model}: no {}", p.name));
            assert_eq!(
                (v.causality, v.start, v.min, v.max),
                (Causality::Parameter, Some(p.nominal), Some(p.min), Some(p.max))
            );
        }
    }
    assert!(shared >= 8 + 10 + 7 + 2 + 2, "{shared} shared names");
}
