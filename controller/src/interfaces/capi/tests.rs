use super::*;
use fmu::{Causality, Kind};

#[test]
fn every_parameter_has_exactly_one_field_and_targets_too() {
    let mut expected: Vec<&str> = VARIABLES
        .iter()
        .filter(|v| v.causality == Causality::Parameter)
        .map(|v| v.name)
        .chain(["y_L_target", "phi_L_target"])
        .collect();
    let mut names = CraneControllerConfig::NAMES.to_vec();
    expected.sort_unstable();
    names.sort_unstable();
    assert_eq!(names, expected);
    for n in CraneControllerConfig::NAMES {
        let kind = variable(n).kind;
        assert!(matches!(kind, Kind::Real | Kind::Integer | Kind::Boolean));
    }
}

#[test]
fn the_measurement_struct_has_the_layout_of_the_headers_declaration() {
    use std::mem::{offset_of, size_of};
    let n = crane_interface::MEASUREMENTS.len();
    assert_eq!(size_of::<CraneControllerMeasurements>(), (n + 2) * size_of::<f64>());
    assert_eq!(offset_of!(CraneControllerMeasurements, m_L), n * size_of::<f64>());
    assert_eq!(offset_of!(CraneControllerMeasurements, l_R0), (n + 1) * size_of::<f64>());
    // The names the header gives the fields after the measurements.
    assert_eq!(
        [crane_interface::LOAD_MASS.name, crane_interface::ROPE_LENGTH.name],
        [VARIABLES[vars::M_L.vr() as usize].name, VARIABLES[vars::L_R0.vr() as usize].name]
    );
}

#[test]
fn the_header_declares_the_measurements_from_the_interface() {
    let config = include_str!("../../../cbindgen.toml");
    let text = c_measurements();
    assert!(
        config.contains(&format!("after_includes = \'\'\'\n{text}\'\'\'")),
        "controller/cbindgen.toml's after_includes must be exactly:\n{text}"
    );
    assert!(config.contains("\"CraneControllerMeasurements\""), "cbindgen leaves the struct to after_includes");
}
