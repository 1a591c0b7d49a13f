//! The delay margin of the whole sampled loop (certificate::delay_margin): the longest pure
//! torque delay, in periods, for which the loop stays stable, at a few points of the gain
//! table, for the default configuration and for weight variants (either design).
//!
//!     VARIANTS="bryson_c_F_MC=1000;bryson_c_v_C=0.05" cargo run --release -p controller --example delay_margin
//!
//! A variant is a comma-separated list of `name=value` of Real, Enumeration or Boolean
//! parameters (by their FMU names, e.g. `design=0`); POINTS="l_R0,m_L;..." overrides the
//! points. CREEP=k puts both drives at k × the model's creep slope (the loop where they
//! creep). With `sliding_gains=true` also: the blends the law passes through as a drive
//! speeds up (sliding share w, the friction's slope (1 − w) × the creep slope), the sliding
//! table on the friction's steepest falling flank (Stribeck), the sliding table at creep
//! (where `sliding_hold_time` keeps it for a moment after a drive stops: the loop's worst
//! pole is printed, it is not stable at rest) and the sliding table alone.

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
        // sliding_gains: between creep and sliding, the blend the law uses at a speed where the
        // sliding share is w (tanh²(v/sliding_velocity)): rows (1 − w) stiff + w sliding, and
        // the friction's slope at that speed, (1 − w) × the model's creep slope, in the plant
        // and in the friction-aware observers' model.
        if cfg.sliding.is_some() {
            let creep = [
                cfg.trolley_friction.static_ / cfg.trolley_friction.regularisation_velocity,
                cfg.carriage_friction.static_ / cfg.carriage_friction.regularisation_velocity,
            ];
            for w in [0.1, 0.25, 0.5, 0.75, 0.9, 0.97] {
                print!("{label}, sliding share {w}:");
                for op in &points {
                    let (stiff, soft) = (table.at(op), table.sliding_at(op).expect("a sliding table"));
                    let fb = certificate::FullFeedback {
                        k: stiff.k * (1.0 - w) + soft.k * w,
                        k_i: stiff.k_i * (1.0 - w) + soft.k_i * w,
                    };
                    let mut s = certificate::structure(&cfg);
                    s.plant_slope = creep.map(|c| (1.0 - w) * c);
                    s.model_slope = if cfg.friction_aware_observer { s.plant_slope } else { [0.0; 2] };
                    match certificate::delay_margin(&cfg.model, op, &fb, &s, 60) {
                        Some(d) => print!("  {} m / {} kg: {:.0} ms", op.l_R0, op.m_L, d as f64 * cfg.period * 1e3),
                        None => print!("  {} m / {} kg: unstable", op.l_R0, op.m_L),
                    }
                }
                println!();
            }
        }
        // sliding_gains: the sliding table where the friction falls with speed most steeply
        // (the Stribeck hump's flank: a negative slope, in the plant and the observers' model).
        if cfg.sliding.is_some() {
            let steepest = |f: &crane_controller::Friction| {
                let h = 1e-6;
                (1..2000)
                    .map(|i| i as f64 * 1e-5)
                    .map(|v| (f.force(v + h) - f.force(v - h)) / (2.0 * h))
                    .fold(f64::INFINITY, f64::min)
            };
            let slope = [steepest(&cfg.trolley_friction), steepest(&cfg.carriage_friction)];
            print!("{label}, sliding table on the Stribeck flank ({:.0} / {:.0} N.s/m):", slope[0], slope[1]);
            for op in &points {
                let fb = table.sliding_at(op).expect("a sliding table");
                let mut s = certificate::structure(&cfg);
                s.plant_slope = slope;
                s.model_slope = if cfg.friction_aware_observer { slope } else { [0.0; 2] };
                match certificate::delay_margin(&cfg.model, op, &fb, &s, 60) {
                    Some(d) => print!("  {} m / {} kg: {:.0} ms", op.l_R0, op.m_L, d as f64 * cfg.period * 1e3),
                    None => print!("  {} m / {} kg: unstable", op.l_R0, op.m_L),
                }
            }
            println!();
        }
        // sliding_gains: the sliding table kept (sliding_hold_time) while the drives creep.
        if cfg.sliding.is_some() {
            let creep = [
                cfg.trolley_friction.static_ / cfg.trolley_friction.regularisation_velocity,
                cfg.carriage_friction.static_ / cfg.carriage_friction.regularisation_velocity,
            ];
            print!("{label}, sliding table at creep:");
            for op in &points {
                let fb = table.sliding_at(op).expect("a sliding table");
                let mut s = certificate::structure(&cfg);
                s.plant_slope = creep;
                s.model_slope = if cfg.friction_aware_observer { creep } else { [0.0; 2] };
                let p0 = certificate::worst_pole(
                    &certificate::closed_loop(&cfg.model, op, op, &fb, &s).expect("a loop"),
                    cfg.period,
                );
                match certificate::delay_margin(&cfg.model, op, &fb, &s, 60) {
                    Some(d) => {
                        print!("  {} m / {} kg: {:.0} ms ({:+.3})", op.l_R0, op.m_L, d as f64 * cfg.period * 1e3, p0.re)
                    }
                    None => print!("  {} m / {} kg: unstable ({:+.3}{:+.2}i)", op.l_R0, op.m_L, p0.re, p0.im),
                }
            }
            println!();
        }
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
