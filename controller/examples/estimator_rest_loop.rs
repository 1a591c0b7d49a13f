//! The loop with `velocity_source = estimated` (certificate::estimated_closed_loop): the
//! worst pole at a few points of the gain table, without friction and at rest with the
//! drives' creep slopes (1 × the model's, and 1.5 × on the trolley, the carriage, both, as certificate::certify_friction checks), for
//! the default configuration and for variants.
//!
//!     VARIANTS="estimator_rope_moment_drift=1" cargo run --release -p controller --example estimator_rest_loop

use crane_controller::design::certificate::{self, LoopStructure};
use crane_controller::interfaces::variables::{CERTIFICATE_FRICTION, VELOCITY_SOURCE};
use crane_controller::model::OperatingPoint;
use fmu::Values;

#[path = "support/variants.rs"]
mod variants;

fn main() {
    let points = [(4.85, 930.0), (2.0, 400.0), (8.0, 400.0), (2.0, 2000.0), (8.0, 2000.0)]
        .map(|(l, m)| OperatingPoint { l_R0: l, m_L: m });
    let estimated = |v: &mut Values| {
        v.set_enumeration(VELOCITY_SOURCE, 1);
        // The analysis shows the rest loop's poles; the check at initialisation would refuse
        // the default weights at 1.5 × (it holds 1.2 ×).
        v.set_real(CERTIFICATE_FRICTION, 0.0);
    };
    for (label, cfg) in variants::configured(estimated) {
        let table = certificate::TableFeedback::of(&cfg).expect("designed");
        let base = certificate::structure(&cfg);
        let creep = cfg.creep_slopes();
        let k_model: f64 = std::env::var("MODEL_SLOPE").ok().and_then(|v| v.parse().ok()).unwrap_or(1.0);
        let model_slope = if cfg.friction_aware_observer { creep.map(|c| k_model * c) } else { [0.0; 2] };
        println!("{label}:");
        for op in &points {
            let fb = table.at(op);
            let mut line = format!("  {} m / {} kg:", op.l_R0, op.m_L);
            let factors: Vec<f64> = std::env::var("PLANT")
                .unwrap_or("1,1.5".into())
                .split(',')
                .map(|f| f.parse().expect("a factor"))
                .collect();
            let mut cases: Vec<(String, [f64; 2], [f64; 2])> = vec![("no friction".into(), [0.0; 2], [0.0; 2])];
            for f in factors {
                if f == 1.0 {
                    cases.push(("1x".into(), creep, model_slope));
                    continue;
                }
                cases.push((format!("T {f}x"), [f * creep[0], creep[1]], model_slope));
                cases.push((format!("C {f}x"), [creep[0], f * creep[1]], model_slope));
                cases.push((format!("both {f}x"), [f * creep[0], f * creep[1]], model_slope));
            }
            for (name, plant_slope, model_slope) in cases {
                let s = LoopStructure { plant_slope, model_slope, ..base };
                let phi = certificate::estimated_closed_loop(&cfg.model, op, op, &fb, &s, [1.0; 4]).expect("a loop");
                let p = certificate::worst_pole(&phi, cfg.period);
                line += &format!(" | {name} {:+.3}{:+.2}i", p.re, p.im.abs());
            }
            println!("{line}");
            // The sensor-gain margins of each encoder (no friction; 1 x creep).
            for (name, plant_slope, model_slope) in [("no friction", [0.0; 2], [0.0; 2]), ("1x", creep, model_slope)] {
                let s = LoopStructure { plant_slope, model_slope, ..base };
                let stable = |ch: usize, k: f64| {
                    let mut g = [1.0; 4];
                    g[ch] = k;
                    let phi = certificate::estimated_closed_loop(&cfg.model, op, op, &fb, &s, g).expect("a loop");
                    certificate::worst_pole(&phi, cfg.period).re < 0.0
                };
                let mut text = format!("    sensor gain margins ({name}):");
                for ch in 0..4 {
                    let mut lo = 1.0;
                    while lo > 0.0 && stable(ch, lo - 0.02) {
                        lo -= 0.02;
                    }
                    let mut hi = 1.0;
                    while hi < 3.0 && stable(ch, hi + 0.02) {
                        hi += 0.02;
                    }
                    text += &format!(" {} [{lo:.2}, {hi:.2}]", ["y_T", "phi_R", "b_C", "phi_L"][ch]);
                }
                println!("{text}");
            }
        }
    }
}
