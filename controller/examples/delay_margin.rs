//! The delay margin of the whole sampled loop (certificate::delay_margin): the longest pure
//! torque delay, in periods, for which the loop stays stable, at a few points of the gain
//! table, for the default configuration and for weight variants (either design).
//!
//!     VARIANTS="bryson_c_F_MC=1000;bryson_c_v_C=0.05" cargo run --release -p controller --example delay_margin
//!
//! A variant is a comma-separated list of `name=value` of Real, Enumeration or Boolean
//! parameters (by their FMU names, e.g. `design=0`); POINTS="l_R0,m_L;..." overrides the
//! points. CREEP=k puts both drives at k × the model's creep slope (the loop where they
//! creep); with `sliding_gains=true` the sliding table's margin is printed as well.

use crane_controller::certificate;
use crane_controller::design::OperatingPoint;

#[path = "support/variants.rs"]
mod variants;

fn main() {
    let points: Vec<OperatingPoint> = match std::env::var("POINTS") {
        Ok(p) => p
            .split(';')
            .map(|lm| {
                let (l, m) = lm.split_once(',').expect("l_R0,m_L");
                OperatingPoint { l_R0: l.parse().expect("l_R0"), m_L: m.parse().expect("m_L") }
            })
            .collect(),
        Err(_) => [(4.85, 930.0), (2.0, 400.0), (8.0, 400.0), (2.0, 2000.0), (8.0, 2000.0)]
            .map(|(l, m)| OperatingPoint { l_R0: l, m_L: m })
            .to_vec(),
    };
    for (label, cfg) in variants::configured(|_| {}) {
        let table = certificate::TableFeedback::of(&cfg).expect("designed");
        let mut s = certificate::structure(&cfg);
        // CREEP=k: both drives at k × the model's creep slope (the plant), the observers with
        // the model's (friction-aware): the loop where the drives creep.
        if let Ok(k) = std::env::var("CREEP").map(|k| k.parse::<f64>().expect("a factor")) {
            let creep = [
                cfg.trolley_friction.static_ / cfg.trolley_friction.regularisation_velocity,
                cfg.carriage_friction.static_ / cfg.carriage_friction.regularisation_velocity,
            ];
            s.plant_slope = creep.map(|c| k * c);
            s.model_slope = if cfg.friction_aware_observer { creep } else { [0.0; 2] };
        }
        print!("{label}:");
        for op in &points {
            match certificate::delay_margin(&cfg.model, op, &table.at(op), &s, 60) {
                Some(d) => print!("  {} m / {} kg: {:.0} ms", op.l_R0, op.m_L, d as f64 * cfg.period * 1e3),
                None => print!("  {} m / {} kg: unstable", op.l_R0, op.m_L),
            }
        }
        println!();
        // sliding_gains: the sliding table with both drives sliding.
        if cfg.sliding.is_some() {
            print!("{label}, both sliding (sliding table):");
            for op in &points {
                let fb = table.sliding_at(op).expect("a sliding table");
                let s = certificate::structure(&cfg);
                match certificate::delay_margin(&cfg.model, op, &fb, &s, 60) {
                    Some(d) => print!("  {} m / {} kg: {:.0} ms", op.l_R0, op.m_L, d as f64 * cfg.period * 1e3),
                    None => print!("  {} m / {} kg: unstable", op.l_R0, op.m_L),
                }
            }
            println!();
        }
    }
}
