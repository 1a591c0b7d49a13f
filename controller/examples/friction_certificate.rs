//! The whole sampled loop (observers, integrators) with the friction law's slope on the
//! plant's drives and inside the friction-aware observers: the rightmost pole over σ for
//! the default configuration and a few weight variants.
//!
//!     cargo run --release -p controller --example friction_certificate

use crane_controller::design::certificate::{self, FullFeedback};
use crane_controller::design::coupled::CoupledSchedule;
use crane_controller::interfaces::variables::*;
use crane_controller::model::OperatingPoint;
use crane_controller::CraneController;
use fmu::{RealRef, Values};

fn main() {
    let op = OperatingPoint { l_R0: 4.85, m_L: 930.0 };
    let mut variants: Vec<(String, Vec<(RealRef, f64)>)> = vec![("default".into(), vec![])];
    if let Ok(list) = std::env::var("VARIANTS") {
        // "v_T=0.05,y_L=0.008;v_T=0.035" (names of bryson_c_* without the prefix, or alpha_0).
        variants = list
            .split(';')
            .map(|v| {
                let changes = v
                    .split(',')
                    .map(|kv| {
                        let (k, x) = kv.split_once('=').expect("name=value");
                        let r = match k {
                            "y_L" => BRYSON_C_Y_L,
                            "phi_L" => BRYSON_C_PHI_L,
                            "phi_R" => BRYSON_C_PHI_R,
                            "b_C" => BRYSON_C_B_C,
                            "v_T" => BRYSON_C_V_T,
                            "omega_R" => BRYSON_C_OMEGA_R,
                            "v_C" => BRYSON_C_V_C,
                            "omega_L" => BRYSON_C_OMEGA_L,
                            "F_MT" => BRYSON_C_F_MT,
                            "alpha_0" => ALPHA_0,
                            "alpha_c" => ALPHA_C,
                            _ => panic!("unknown weight {k}"),
                        };
                        (r, x.parse().expect("number"))
                    })
                    .collect();
                (v.to_string(), changes)
            })
            .collect();
    }
    for (name, changes) in &variants {
        let mut v = Values::from_start(VARIABLES);
        for &(r, x) in changes {
            v.set_real(r, x);
        }
        v.set_real(ROBUST_M_L, 0.0);
        v.set_real(ROBUST_L_R0, 0.0);
        let Ok(c) = CraneController::configured(&v, None) else {
            println!("\n{name}: refused at initialisation");
            continue;
        };
        let cfg = c.config().unwrap().clone();
        let schedule = CoupledSchedule::design(&cfg.model, cfg.rope, cfg.mass, &cfg.coupled).unwrap();
        let g = schedule.gains(&op);
        let fb = FullFeedback { k: g.k, k_i: g.k_i };
        let s0 = certificate::structure(&cfg);
        let table = |op: &OperatingPoint| {
            let g = schedule.gains(op);
            FullFeedback { k: g.k, k_i: g.k_i }
        };
        match certificate::certify_friction(&cfg, &table) {
            Ok(Some((worst, slope))) => println!(
                "{name}: the certificate's rest loop over the table: worst at {} (sigma_T = {:.3e}, sigma_C = {:.3e} N.s/m)",
                worst.describe(),
                slope[0],
                slope[1]
            ),
            Ok(None) => println!("{name}: the rest-loop check is off"),
            Err(e) => println!("{name}: {e}"),
        }
        let creep = cfg.creep_slopes();
        println!("\n{name}: rightmost pole (rad/s), trolley slope σ_T = k σ₀ (carriage at its σ₀) | carriage σ_C = k σ₀ (trolley at σ₀); observers: friction-aware, model slope 3σ₀, compensation held");
        let ks: Vec<f64> = std::env::var("KS").map_or(vec![0.0, 0.1, 0.3, 0.6, 1.0, 1.5, 2.0, 3.0, 10.0, 100.0], |k| {
            k.split(',').map(|x| x.parse().unwrap()).collect()
        });
        for k in ks {
            let mut row = format!("k = {k:<5}");
            for axis in 0..2 {
                let mut slope = creep;
                slope[axis] = k * creep[axis];
                for (observer, model) in [(true, 1.0), (true, 3.0), (false, 0.0)] {
                    let model_slope = creep.map(|c| c * model);
                    let s = certificate::LoopStructure { plant_slope: slope, model_slope, observer, ..s0 };
                    let phi = certificate::closed_loop(&cfg.model, &op, &op, &fb, &s).unwrap();
                    let p = certificate::worst_pole(&phi, s.period);
                    row += &format!(" {:>15}", format!("{:+.3}{:+.3}i", p.re, p.im.abs()));
                }
                if axis == 0 {
                    row += " |";
                }
            }
            println!("{row}");
        }
    }
}
