//! Both FMUs coupled through FMI by the runner's master: the controller moves and tilts
//! the load.

use std::path::PathBuf;

use runner::cosim::{self, Fmus};
use runner::scenario::{Scenario, Target, Variant};

fn fmus() -> Fmus {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    fmu_tests::require_artifacts();
    Fmus::load(&root.join("dist"), &root.join("scenarios")).expect("./package.sh builds dist/")
}

#[test]
fn the_controller_moves_the_load_2_m_and_tilts_it_6_degrees_and_back() {
    let scenario = Scenario {
        variants: vec![Variant::Nominal],
        targets: vec![
            Target { t: 1.0, y_L: Some(2.0), phi_L_deg: None, l_R: None },
            Target { t: 12.0, y_L: None, phi_L_deg: Some(6.0), l_R: None },
            Target { t: 22.0, y_L: None, phi_L_deg: Some(0.0), l_R: None },
        ],
        ..Scenario::trajectory("move-and-tilt", "2 m, then 6 degrees and back", 30.0)
    };
    let trace = cosim::run(&fmus(), &scenario, None, Variant::Nominal, None).unwrap();
    let (y, phi) = (trace.column("y_L"), trace.column("phi_L"));
    let at = |x: &[f64], t: f64| x[(t / 1e-3).round() as usize];
    let max_abs = |x: Vec<f64>| x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let (ey, ephi) = (max_abs(trace.column("e_y")), max_abs(trace.column("e_phi")));
    println!("max |y_L error| {:.4} mm, max |phi_L error| {:.6} deg", ey * 1e3, ephi.to_degrees());
    // Twice the measured figures: y_L 0.024 mm (the README's fig8 nominal row, the same move),
    // phi_L 0.00025 deg (measured here: the tilt adds to fig8's 0.0001 deg). The paper's scheme
    // on the same move (README: 3.41 mm, 0.127 deg) is far outside both.
    let (y_band, phi_band) = (0.05e-3, 0.0005f64.to_radians());
    assert!(ey < y_band && ephi < phi_band, "{ey} m, {ephi} rad");
    // The references have arrived at these times, so the load is there within the same bands.
    let six = 6f64.to_radians();
    assert!((at(&y, 11.0) - 2.0).abs() < y_band, "the load arrives at 2 m: {}", at(&y, 11.0));
    assert!((at(&phi, 20.0) - six).abs() < phi_band, "tilted by 6 degrees: {}", at(&phi, 20.0));
    assert!(at(&phi, 29.999).abs() < phi_band, "and back: {}", at(&phi, 29.999));
}
