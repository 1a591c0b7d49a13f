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
//! speeds up (sliding share w, the friction's slope (1 − w) × the creep slope), the same with
//! the references at rest (the share on `sliding_rest_velocity`'s scale, the friction's slope
//! at the drives' speed: the blends a drive breaking away at rest meets), the sliding
//! table on the friction's steepest falling flank (Stribeck), the sliding table at creep
//! (where `sliding_hold_time` keeps it for a moment after a drive stops: the loop's worst
//! pole is printed, it is not stable at rest) and the sliding table alone.

use crane_controller::design::certificate::{self, FullFeedback, LoopStructure};
use crane_controller::model::OperatingPoint;
use crane_controller::Config;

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
        let creep = cfg.creep_slopes();
        // The observers' model slope goes with the plant's (friction-aware observers).
        let with_slopes = |plant_slope: [f64; 2], model_slope: [f64; 2]| LoopStructure {
            plant_slope,
            model_slope: if cfg.friction_aware_observer { model_slope } else { [0.0; 2] },
            ..certificate::structure(&cfg)
        };
        // CREEP=k: both drives at k × the model's creep slope (the plant), the observers with
        // the model's: the loop where the drives creep.
        let s = match std::env::var("CREEP").map(|k| k.parse::<f64>().expect("a factor")) {
            Ok(k) => with_slopes(creep.map(|c| k * c), creep),
            Err(_) => certificate::structure(&cfg),
        };
        let title = if cfg.sliding.is_some() { format!("{label}, stiff table") } else { label.clone() };
        margins(&title, &cfg, &points, false, |op| (table.at(op), s));
        if cfg.sliding.is_none() {
            continue;
        }
        let sliding = |op: &OperatingPoint| table.sliding_at(op).expect("a sliding table");
        // Both rows (1 − w) stiff + w sliding, as the law blends them at a sliding share w.
        let blend = |op: &OperatingPoint, w: f64| {
            let (stiff, soft) = (table.at(op), sliding(op));
            FullFeedback { k: stiff.k * (1.0 - w) + soft.k * w, k_i: stiff.k_i * (1.0 - w) + soft.k_i * w }
        };
        // Between creep and sliding, the blend the law uses at a speed where the sliding share
        // is w (tanh²(v/sliding_velocity)): rows (1 − w) stiff + w sliding, and the friction's
        // slope at that speed, (1 − w) × the model's creep slope.
        for w in [0.1, 0.25, 0.5, 0.75, 0.9, 0.97] {
            let s = with_slopes(creep.map(|c| (1.0 - w) * c), creep.map(|c| (1.0 - w) * c));
            margins(&format!("{label}, sliding share {w}"), &cfg, &points, false, |op| (blend(op, w), s));
        }
        // With the references at rest the share is on the slower scale sliding_rest_velocity
        // while the friction's slope still falls on v_friction_reg: at a drive speed v, rows
        // blended by the rest share and the friction's slope at v (both drives at v).
        let rest = cfg.sliding.expect("sliding");
        for v in [0.5e-3, 1e-3, 2e-3, 3e-3, 5e-3, 10e-3, 20e-3] {
            let w = rest.share(v * rest.velocity / rest.rest_velocity);
            let slope = [slope_at(&cfg.trolley_friction, v), slope_at(&cfg.carriage_friction, v)];
            let title = format!(
                "{label}, at rest, {:.1} mm/s (share {w:.2}, friction slope {:.0} / {:.0} N.s/m)",
                v * 1e3,
                slope[0],
                slope[1]
            );
            margins(&title, &cfg, &points, false, |op| (blend(op, w), with_slopes(slope, slope)));
        }
        // The sliding table where the friction falls with speed most steeply (the Stribeck
        // hump's flank: a negative slope).
        let slope = [steepest_slope(&cfg.trolley_friction), steepest_slope(&cfg.carriage_friction)];
        let title = format!("{label}, sliding table on the Stribeck flank ({:.0} / {:.0} N.s/m)", slope[0], slope[1]);
        margins(&title, &cfg, &points, false, |op| (sliding(op), with_slopes(slope, slope)));
        // The sliding table kept (sliding_hold_time) while the drives creep: not stable at rest.
        margins(&format!("{label}, sliding table at creep"), &cfg, &points, true, |op| {
            (sliding(op), with_slopes(creep, creep))
        });
        margins(&format!("{label}, both sliding (sliding table)"), &cfg, &points, false, |op| {
            (sliding(op), certificate::structure(&cfg))
        });
    }
}

/// The friction law's most negative slope dF/dv over 0–20 mm/s.
fn steepest_slope(f: &crane_controller::Friction) -> f64 {
    (1..2000).map(|i| slope_at(f, i as f64 * 1e-5)).fold(f64::INFINITY, f64::min)
}

/// The friction law's slope dF/dv at v (central difference).
fn slope_at(f: &crane_controller::Friction, v: f64) -> f64 {
    let h = 1e-6;
    (f.force(v + h) - f.force(v - h)) / (2.0 * h)
}

/// One line: the delay margin at each point for the feedback and loop there (and, with
/// `pole`, the undelayed loop's worst pole).
fn margins(
    title: &str,
    cfg: &Config,
    points: &[OperatingPoint],
    pole: bool,
    case: impl Fn(&OperatingPoint) -> (FullFeedback, LoopStructure),
) {
    print!("{title}:");
    for op in points {
        let (fb, s) = case(op);
        let worst = || {
            let p = certificate::worst_pole(
                &certificate::closed_loop(&cfg.model, op, op, &fb, &s).expect("a loop"),
                cfg.period,
            );
            format!(" ({:+.3}{:+.2}i)", p.re, p.im)
        };
        match certificate::delay_margin(&cfg.model, op, &fb, &s, 60) {
            Some(d) => print!("  {} m / {} kg: {:.0} ms", op.l_R0, op.m_L, d as f64 * cfg.period * 1e3),
            None => print!("  {} m / {} kg: unstable", op.l_R0, op.m_L),
        }
        if pole {
            print!("{}", worst());
        }
    }
    println!();
}
