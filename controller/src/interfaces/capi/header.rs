//! The part of the C header that cbindgen cannot derive: the measurements' X-macro.

/// The C declarations of the measurements that controller/cbindgen.toml puts into the
/// header (a test checks that it holds exactly this text): the X-macro
/// `CRANE_MEASUREMENTS(X)`, calling `X(name, unit, description, min, max)` per
/// measurement, and `CraneControllerMeasurements` declared from it.
pub fn c_measurements() -> String {
    use std::fmt::Write;
    let mut h = String::from(
        "// The measurements, in the order of the plant's outputs and the controller's inputs\n\
         // (crane_interface::MEASUREMENTS): X(name, unit, description, min, max) each.\n\
         #define CRANE_MEASUREMENTS(X)",
    );
    for s in &crane_interface::MEASUREMENTS {
        let _ = write!(h, " \\\n  X({}, \"{}\", \"{}\", {:e}, {:e})", s.name, s.unit, s.description, s.min, s.max);
    }
    let _ = write!(
        h,
        "\n\n// The measured state and the scheduling inputs of one period: the CRANE_MEASUREMENTS, then\n\
         // the measured load mass and rope length.\n\
         typedef struct CraneControllerMeasurements {{\n\
         #define CRANE_MEASUREMENT_FIELD(name, unit, description, min, max) double name;\n  \
         CRANE_MEASUREMENTS(CRANE_MEASUREMENT_FIELD)\n\
         #undef CRANE_MEASUREMENT_FIELD\n  \
         double {};\n  \
         double {};\n\
         }} CraneControllerMeasurements;\n",
        crane_interface::LOAD_MASS.name,
        crane_interface::ROPE_LENGTH.name
    );
    h
}
