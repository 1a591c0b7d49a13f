//! Both FMUs coupled through FMI: the controller moves and tilts the load.

use fmu_tests::{closed_loop, TargetChange};

#[test]
fn the_controller_moves_the_load_2_m_and_tilts_it_6_degrees_and_back() {
    let six = 6f64.to_radians();
    let targets = [
        TargetChange { t: 1.0, y_l: 2.0, phi_l: 0.0 },
        TargetChange { t: 12.0, y_l: 2.0, phi_l: six },
        TargetChange { t: 22.0, y_l: 2.0, phi_l: 0.0 },
    ];
    let run = closed_loop(&[], &[], &[], &[], &[], &targets, 30.0, 1e-3);
    let at = |t: f64| &run[(t / 1e-3).round() as usize];
    let max_err = |from: f64, to: f64, f: &dyn Fn(&fmu_tests::Sample) -> f64| {
        run.iter().filter(|s| s.t >= from && s.t < to).map(|s| f(s).abs()).fold(0.0, f64::max)
    };
    let ey = max_err(0.0, 30.0, &|s| s.y_l - s.y_l_ref);
    let ephi = max_err(0.0, 30.0, &|s| s.phi_l - s.phi_l_ref);
    println!("max |y_L error| {:.2} mm, max |phi_L error| {:.4} deg", ey * 1e3, ephi.to_degrees());
    println!("y_L(11) = {:.5}, phi_L(20) = {:.4} deg, phi_L(30) = {:.4} deg", at(11.0).y_l, at(20.0).phi_l.to_degrees(), at(29.999).phi_l.to_degrees());
    assert!((at(11.0).y_l - 2.0).abs() < 5e-3, "the load arrives at 2 m");
    assert!((at(20.0).phi_l - six).abs() < 0.2f64.to_radians(), "tilted by 6 degrees");
    assert!(at(29.999).phi_l.abs() < 0.2f64.to_radians(), "and back");
    assert!(ey < 0.05 && ephi < 1f64.to_radians());
}
