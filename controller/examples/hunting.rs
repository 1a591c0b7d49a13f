//! Measures the mechanism of hunting at rest: the closed loop linearised at rest with the
//! friction law's slope σ on each drive and the observers as integrators (rest_loop), its
//! rightmost pole over σ, and the describing-function prediction of the limit cycle.
//!
//!     cargo run --release -p controller --example hunting

use crane_controller::design::rest_loop::{self, ControllerSide, PlantSide};
use crane_controller::interfaces::variables::VARIABLES;
use crane_controller::model::OperatingPoint;
use crane_controller::{CraneController, Friction};
use fmu::Values;

fn main() {
    let v = Values::from_start(VARIABLES);
    let c = CraneController::configured(&v, None).expect("default design");
    let cfg = c.config().unwrap().clone();
    let op = OperatingPoint { l_R0: 4.85, m_L: 930.0 };
    let nominal_plant = cfg.model;
    let mut mismatch_plant = cfg.model;
    mismatch_plant.0.s_L *= 1.05;
    mismatch_plant.0.J_Lx *= 1.10;
    let measured = |m: f64| OperatingPoint { l_R0: 4.85, m_L: m };
    let ft = cfg.trolley_friction;
    let fc = cfg.carriage_friction;
    let stribeck_min = |f: &Friction| -(f.static_ - f.coulomb) * 2f64.sqrt() * (-0.5f64).exp() / f.stribeck_velocity;
    println!("friction slope at v = 0: trolley {:.0}, carriage {:.0} N.s/m", ft.creep_slope(), fc.creep_slope());
    println!("most negative Stribeck slope: trolley {:.0}, carriage {:.0} N.s/m", stribeck_min(&ft), stribeck_min(&fc));
    let slope = |f: &Friction, v: f64| (f.force(v + 1e-7) - f.force(v - 1e-7)) / 2e-7;
    let scaled = |f: &Friction, k: f64| Friction {
        coulomb: f.coulomb * k,
        static_: f.static_ * k,
        stribeck_velocity: f.stribeck_velocity * k,
        regularisation_velocity: f.regularisation_velocity,
    };
    let velocities = [0.0, 0.5e-3, 1e-3, 2e-3, 3e-3, 5e-3, 7e-3, 1e-2, 1.4e-2, 2e-2, 3e-2, 5e-2];
    for (name, plant, m_meas, fscale) in
        [("nominal", nominal_plant, 930.0, 1.0), ("mismatch", mismatch_plant, 930.0 * 1.03, 1.5)]
    {
        let (pt, pc) = (scaled(&ft, fscale), scaled(&fc, fscale));
        let ctrl_op = measured(m_meas);
        let gains = c.schedule().unwrap().gains(&ctrl_op);
        println!("\n{name} plant: rightmost pole (rad/s) of the loop linearised at a drive velocity v0 (the other drive at rest)");
        println!(
            "{:>8} {:>10} {:>16} {:>16} {:>16} | {:>10} {:>16} {:>16} {:>16}",
            "v0 mm/s",
            "σ_T",
            "observer off",
            "paper observer",
            "friction-aware",
            "σ_C",
            "observer off",
            "paper observer",
            "friction-aware"
        );
        for v0 in velocities {
            let mut row = format!("{:>8.1}", v0 * 1e3);
            for axis in 0..2 {
                let vel = if axis == 0 { [v0, 0.0] } else { [0.0, v0] };
                let plant_slope = [slope(&pt, vel[0]), slope(&pc, vel[1])];
                let model_slope = [slope(&ft, vel[0]), slope(&fc, vel[1])];
                row += &format!(" {:>10.0}", plant_slope[axis]);
                for (observer, ms) in [(false, [0.0; 2]), (true, [0.0; 2]), (true, model_slope)] {
                    let ctrl = ControllerSide {
                        model: cfg.model,
                        op: ctrl_op,
                        gains,
                        alpha_0: cfg.alpha_0,
                        observer,
                        model_slope: ms,
                    };
                    let a = rest_loop::closed_loop(&PlantSide { model: plant, op, slope: plant_slope }, &ctrl).unwrap();
                    let r = rest_loop::rightmost(&a);
                    row += &format!(" {:>16}", format!("{:+.3}{:+.3}i", r.re, r.im.abs()));
                }
                if axis == 0 {
                    row += " |";
                }
            }
            println!("{row}");
        }
        // Quasi-linear loop over the trolley velocity amplitude V (friction as its describing
        // function), the carriage at rest.
        {
            let p = PlantSide { model: plant, op, slope: [0.0, slope(&pc, 0.0)] };
            let base = ControllerSide {
                model: cfg.model,
                op: ctrl_op,
                gains,
                alpha_0: cfg.alpha_0,
                observer: true,
                model_slope: [0.0; 2],
            };
            let aware = ControllerSide { model_slope: [0.0, slope(&fc, 0.0)], ..base };
            println!("{name}: quasi-linear loop over the trolley velocity amplitude V (describing function N_F(V))");
            println!("{:>10} {:>12} {:>18} {:>18}", "V mm/s", "N_F N.s/m", "paper observer", "friction-aware");
            for v in [1e-5, 1e-4, 5e-4, 1e-3, 2e-3, 3e-3, 4e-3, 4.5e-3, 5e-3, 6e-3, 7.5e-3, 1e-2, 2e-2, 5e-2, 1e-1] {
                let n = rest_loop::describing_function(|x| pt.force(x), v);
                let a = rest_loop::rightmost(&rest_loop::quasi_linear(&p, &base, &pt, None, v).unwrap());
                let b = rest_loop::rightmost(&rest_loop::quasi_linear(&p, &aware, &pt, Some(&ft), v).unwrap());
                println!(
                    "{:>10.2} {:>12.0} {:>18} {:>18}",
                    v * 1e3,
                    n,
                    format!("{:+.3}{:+.3}i", a.re, a.im.abs()),
                    format!("{:+.3}{:+.3}i", b.re, b.im.abs())
                );
            }
        }
        // Describing function: the trolley's friction as the nonlinearity, the rest of the loop
        // linear with the carriage at rest (its slope at v = 0).
        for (label, observer) in [("paper observer", true), ("observer off", false)] {
            let ctrl = ControllerSide {
                model: cfg.model,
                op: ctrl_op,
                gains,
                alpha_0: cfg.alpha_0,
                observer,
                model_slope: [0.0; 2],
            };
            let p = PlantSide { model: plant, op, slope: [0.0, slope(&pc, 0.0)] };
            let a = rest_loop::closed_loop(&p, &ctrl).unwrap();
            // G includes the sign of the friction entering the plant (−f): the loop v = G N(V) v has a
            // limit cycle where G(jω) = 1/N(V), real and positive.
            let mut prev: Option<(f64, nalgebra::Complex<f64>)> = None;
            let mut found = false;
            for k in 1..4000 {
                let w = 0.01 * k as f64;
                let g = rest_loop::friction_response(&p, &a, 0, w);
                if let Some((w0, g0)) = prev {
                    if g0.im.signum() != g.im.signum() && g.re > 0.0 {
                        let wc = w0 + (w - w0) * g0.im / (g0.im - g.im);
                        let gc = rest_loop::friction_response(&p, &a, 0, wc);
                        let need = 1.0 / gc.re;
                        let largest = rest_loop::describing_function(|x| pt.force(x), 1e-7);
                        if need > largest {
                            println!(
                                "{name}, {label}: G(jω) = 1/N at ω = {wc:.3} rad/s needs N = {need:.0} N.s/m, above the law's largest {largest:.0}: no limit cycle there"
                            );
                            prev = Some((w, g));
                            continue;
                        }
                        // Amplitude V with N(V) = need (N decreases with V beyond the peak).
                        let mut amp = f64::NAN;
                        for j in 1..20000 {
                            let v = 1e-5 * j as f64;
                            if rest_loop::describing_function(|x| pt.force(x), v) < need {
                                amp = v;
                                break;
                            }
                        }
                        println!(
                            "{name}, {label}: DF limit cycle of the trolley friction at ω = {wc:.3} rad/s (period {:.2} s), needs N = {need:.0} N.s/m: velocity amplitude {:.2} mm/s",
                            std::f64::consts::TAU / wc,
                            amp * 1e3
                        );
                        found = true;
                    }
                }
                prev = Some((w, g));
            }
            if !found {
                println!("{name}, {label}: G(jω) never crosses the positive real axis: no limit cycle of the trolley friction");
            }
        }
    }
}
