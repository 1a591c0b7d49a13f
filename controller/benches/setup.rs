//! The controller's set-up (what `fmi2ExitInitializationMode` computes) by phase, with the
//! default parameters: `cargo bench -p controller --bench setup`; on one core:
//! `taskset -c 0 cargo bench -p controller --bench setup`. Medians over repeated runs, each
//! from scratch (the process's recent designs forgotten), and the second instance with the
//! same parameters (the design kept from the first). `SETUP_RUNS=N` sets the runs of each
//! median; `SETUP_PHASES=0`, `SETUP_ONLY=NAME` and `SETUP_EXTRAS=0` select what runs, for
//! counting instructions under callgrind (see docs/performance.md).

use std::time::Instant;

use crane_controller::config::{Config, Sliding};
use crane_controller::design::certificate::{self, FullFeedback};
use crane_controller::design::coupled::CoupledSchedule;
use crane_controller::design::pipeline::{forget_recent_designs, Design};
use crane_controller::design::schedule::GainSchedule;
use crane_controller::interfaces::variables::VARIABLES;
use crane_controller::model::OperatingPoint;
use fmu::Values;

/// One phase of the set-up, run as often as it is timed.
type Phase<'a> = Box<dyn Fn() + 'a>;

fn median_ms(mut f: impl FnMut(), runs: usize) -> f64 {
    let mut t: Vec<f64> = (0..runs)
        .map(|_| {
            let start = Instant::now();
            f();
            start.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[runs / 2]
}

fn main() {
    let runs = std::env::var("SETUP_RUNS").ok().and_then(|r| r.parse().ok()).unwrap_or(11);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let c = Config::from_values(&Values::from_start(VARIABLES)).expect("the defaults");
    let p = &c.model;
    let sliding = c.sliding.expect("the defaults slide");
    let s = certificate::structure(&c);
    let stiff = CoupledSchedule::design(p, c.rope, c.mass, &c.coupled).expect("the stiff table");
    let both = stiff.clone().with_sliding(p, &c.coupled, &sliding).expect("the sliding table");
    let stiff_feedback = |op: &OperatingPoint| {
        let g = stiff.gains(op);
        FullFeedback { k: g.k, k_i: g.k_i }
    };
    let certify = |feedback: &(dyn Fn(&OperatingPoint) -> FullFeedback + Sync)| {
        let outcome = certificate::certify(p, &c.rope, &c.mass, feedback, &s, &c.robust, c.certificate_margin);
        assert!(matches!(outcome, certificate::Outcome::Certified { .. }));
    };
    println!("controller set-up, defaults, {cores} core(s), median of {runs} (ms):");
    let phases: [(&str, Phase); 10] = [
        (
            "per-axis tables (reduced models)",
            Box::new(|| {
                GainSchedule::design(p, c.rope, c.mass, &c.y, &c.b).unwrap();
            }),
        ),
        (
            "per-axis tables for the sampled plant",
            Box::new(|| {
                GainSchedule::design_for(p, c.rope, c.mass, &c.y, &c.b, Some(c.period)).unwrap();
            }),
        ),
        (
            "stiff coupled table for the sampled plant",
            Box::new(|| {
                CoupledSchedule::design_for(p, c.rope, c.mass, &c.coupled, Some(c.period)).unwrap();
            }),
        ),
        (
            "stiff coupled table",
            Box::new(|| {
                CoupledSchedule::design(p, c.rope, c.mass, &c.coupled).unwrap();
            }),
        ),
        ("its whole-loop certificate", Box::new(|| certify(&stiff_feedback))),
        (
            "its rest-loop check",
            Box::new(|| {
                certificate::certify_friction(&c, &stiff_feedback).unwrap();
            }),
        ),
        (
            "sliding table",
            Box::new(|| {
                stiff.clone().with_sliding(p, &c.coupled, &sliding).unwrap();
            }),
        ),
        (
            "three sliding regimes' certificates",
            Box::new(|| {
                for shares in [[1.0, 1.0], [1.0, 0.0], [0.0, 1.0]] {
                    certify(&|op: &OperatingPoint| {
                        let g = Sliding::blend(&both.gains(op), &both.sliding_gains(op).unwrap(), shares);
                        FullFeedback { k: g.k, k_i: g.k_i }
                    });
                }
            }),
        ),
        (
            "stiff and three regimes' certificates",
            Box::new(|| {
                let table = &both;
                let regime = |shares: [f64; 2]| {
                    move |op: &OperatingPoint| {
                        let g = Sliding::blend(&table.gains(op), &table.sliding_gains(op).unwrap(), shares);
                        FullFeedback { k: g.k, k_i: g.k_i }
                    }
                };
                let (f0, f1, f2) = (regime([1.0, 1.0]), regime([1.0, 0.0]), regime([0.0, 1.0]));
                let feedbacks: [certificate::Feedback; 4] = [&stiff_feedback, &f0, &f1, &f2];
                let outcomes =
                    certificate::certify_each(p, &c.rope, &c.mass, feedbacks, &s, &c.robust, c.certificate_margin);
                assert!(outcomes.iter().all(|o| matches!(o, certificate::Outcome::Certified { .. })));
            }),
        ),
        (
            "sliding table, regimes and rest loops",
            Box::new(|| {
                certificate::certify_sliding(&c, stiff.clone(), &sliding, None).unwrap();
            }),
        ),
    ];
    // SETUP_PHASES=0: the whole set-up only (for counting its instructions). SETUP_ONLY=NAME:
    // only the phase of that name, and nothing after it (a phase's
    // instructions are those of the run less those of a run with SETUP_ONLY=none).
    let only = std::env::var("SETUP_ONLY").ok();
    if std::env::var("SETUP_PHASES").as_deref() != Ok("0") {
        for (name, f) in phases.iter().filter(|(name, _)| only.as_ref().is_none_or(|o| name == o)) {
            println!("  {name:<40} {:8.3}", median_ms(f, runs));
        }
    }
    if only.is_some() {
        return;
    }
    let first = median_ms(
        || {
            forget_recent_designs();
            Design::reusing(&c, None, None).unwrap();
        },
        runs,
    );
    println!("  {:<40} {first:8.3}", "whole set-up, first instance");
    // The second instance with the same parameters, created after the first was freed (as
    // a master that instantiates, runs and frees instance after instance).
    let mut second: Vec<f64> = (0..runs)
        .map(|_| {
            forget_recent_designs();
            drop(Design::reusing(&c, None, None).unwrap());
            let start = Instant::now();
            let again = Design::reusing(&c, None, None).unwrap();
            let t = start.elapsed().as_secs_f64() * 1e3;
            drop(again);
            t
        })
        .collect();
    second.sort_by(f64::total_cmp);
    println!("  {:<40} {:8.3}", "second instance, the first freed", second[runs / 2]);
    // SETUP_EXTRAS=0: the defaults only (no hoisting, no 10 ms period).
    if std::env::var("SETUP_EXTRAS").as_deref() == Ok("0") {
        return;
    }
    // Hoisting: the table over the hoist's reach (the empty hook to the rated load, 1 to
    // 8.5 m of rope; 14 x 16 points against 9 x 7).
    let mut hoisting = Values::from_start(VARIABLES);
    hoisting.set_boolean(crane_controller::interfaces::variables::HOIST, true);
    let h = Config::from_values(&hoisting).expect("the hoisting defaults");
    let first = median_ms(
        || {
            forget_recent_designs();
            Design::reusing(&h, None, None).unwrap();
        },
        runs,
    );
    println!("  {:<40} {first:8.3}", format!("hoist: whole set-up ({} x {} points)", h.mass.points, h.rope.points));
    let kept = median_ms(
        || {
            Design::reusing(&h, None, None).unwrap();
        },
        runs,
    );
    println!("  {:<40} {kept:8.3}", "hoist: second instance (design kept)");
    // A 10 ms task period: `auto` finds the continuous design refused, then the sampled one
    // with the integrator, and takes it without (three designs and their certificates).
    let mut values = Values::from_start(VARIABLES);
    values.set_real(crane_controller::interfaces::variables::T_S, 0.01);
    let slow = Config::from_values(&values).expect("T_s = 10 ms");
    let first_slow = median_ms(
        || {
            forget_recent_designs();
            Design::reusing(&slow, None, None).unwrap();
        },
        runs,
    );
    println!("  {:<40} {first_slow:8.3}", "whole set-up at T_s = 10 ms, first");
}
