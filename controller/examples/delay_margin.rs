//! The delay margin of the whole sampled loop: the smallest pure torque delay (in periods)
//! at which a pole leaves the unit circle, at the grid points of the gain table, for the
//! default configuration and weight variants.
//!
//!     VARIANTS="F_MT=6000;v_T=0.05" cargo run --release -p controller --example delay_margin

use crane_controller::certificate::{self, FullFeedback};
use crane_controller::coupled::CoupledSchedule;
use crane_controller::design::OperatingPoint;
use crane_controller::variables::*;
use crane_controller::CraneController;
use fmu::{RealRef, Values};

fn weight(k: &str) -> RealRef {
    match k {
        "y_L" => BRYSON_C_Y_L,
        "phi_L" => BRYSON_C_PHI_L,
        "phi_R" => BRYSON_C_PHI_R,
        "b_C" => BRYSON_C_B_C,
        "v_T" => BRYSON_C_V_T,
        "omega_R" => BRYSON_C_OMEGA_R,
        "v_C" => BRYSON_C_V_C,
        "omega_L" => BRYSON_C_OMEGA_L,
        "F_MT" => BRYSON_C_F_MT,
        "F_MC" => BRYSON_C_F_MC,
        "int_phi_L" => BRYSON_INT_PHI_L,
        "alpha_0" => ALPHA_0,
        "alpha_c" => ALPHA_C,
        "cert_f" => CERTIFICATE_FRICTION,
        _ => panic!("unknown weight {k}"),
    }
}

fn main() {
    let list = std::env::var("VARIANTS").unwrap_or_default();
    let mut variants: Vec<&str> = vec![""];
    variants.extend(list.split(';').filter(|v| !v.is_empty()));
    let points: Vec<OperatingPoint> = std::env::var("POINTS")
        .map(|p| {
            p.split(';')
                .map(|lm| {
                    let (l, m) = lm.split_once(',').expect("l_R0,m_L");
                    OperatingPoint { l_R0: l.parse().unwrap(), m_L: m.parse().unwrap() }
                })
                .collect()
        })
        .unwrap_or_else(|_| {
            [(4.85, 930.0), (2.0, 400.0), (8.0, 400.0), (2.0, 2000.0), (8.0, 2000.0)]
                .map(|(l, m)| OperatingPoint { l_R0: l, m_L: m })
                .to_vec()
        });
    for name in variants {
        let mut v = Values::from_start(VARIABLES);
        for kv in name.split(',').filter(|s| !s.is_empty()) {
            let (k, x) = kv.split_once('=').expect("name=value");
            v.set_real(weight(k), x.parse().expect("number"));
        }
        let label = if name.is_empty() { "default" } else { name };
        let c = match CraneController::configured(&v, None) {
            Ok(c) => c,
            Err(e) => {
                println!("{label}: refused: {}", e.0);
                continue;
            }
        };
        let cfg = c.config().unwrap().clone();
        let schedule = CoupledSchedule::design(&cfg.model, cfg.rope, cfg.mass, &cfg.coupled).unwrap();
        let s0 = certificate::structure(&cfg);
        print!("{label}:");
        for op in &points {
            let g = schedule.gains(op);
            let fb = FullFeedback { k: g.k, k_i: g.k_i };
            let pole = |d: usize| {
                let s = certificate::LoopStructure { delay: d, ..s0 };
                certificate::closed_loop(&cfg.model, op, op, &fb, &s)
                    .map_or(f64::NAN, |phi| certificate::worst_pole(&phi, s.period).re)
            };
            let margin = (0..=40).find(|&d| pole(d).is_nan() || pole(d) >= 0.0);
            let p30 = pole(30);
            if let Some(d) = margin {
                let s = certificate::LoopStructure { delay: d, ..s0 };
                let w = certificate::closed_loop(&cfg.model, op, op, &fb, &s)
                    .map(|phi| certificate::worst_pole(&phi, s.period));
                if let Some(w) = w {
                    print!(" [{:.0}i]", w.im.abs());
                }
            }
            match margin {
                Some(d) => print!("  {:.2}/{:.0}: {d} ms (p0 {:.2}, p30 {:+.2})", op.l_R0, op.m_L, pole(0), p30),
                None => print!("  {:.2}/{:.0}: >80 ms", op.l_R0, op.m_L),
            }
        }
        println!();
    }
}
