//! The worst controller tick, printed: `cargo bench -p fmu-tests --bench worst_tick` (after
//! `./package.sh --fmus`). Every controller `fmi2DoStep` of a closed loop through the packaged
//! binaries' C functions (the runner's master) is timed one by one. Each run is repeated
//! (`WORST_TICK_REPEATS`, 5 by default) and each step's minimum over the repeats is kept: the
//! machine's interruptions fall on different steps in each repeat, a tick's work is the same
//! in every one (the loop is deterministic). Printed per run: the largest of those minima,
//! when it happened, and the median step.
//!
//! The FMUs' warnings reach the runner's logger, which writes them to stderr: send it to
//! /dev/null (`2>/dev/null`), or a terminal's write is timed with the tick that warns.
//!
//! Runs: every shipped trajectory scenario (each case and variant); a target every tick for
//! 1 s (positions across the travel, tilts); retargets across the travel every 0.25 s, each
//! reversing the move under way; and fig8 with the retarget to 6 m at 9 s.

use std::path::PathBuf;

use runner::cosim::{run_timed, Fmus, Master, Trace};
use runner::scenario::{self, Kind, Scenario, Target, Variant};

/// The largest per-step minimum over the repeats (µs), its time, and the median (µs).
fn worst_tick(fmus: &Fmus, s: &Scenario, case: Option<&scenario::Case>, v: Variant, repeats: usize) -> (f64, f64, f64) {
    let mut least: Vec<f64> = Vec::new();
    for _ in 0..repeats {
        let mut times = Vec::new();
        let mut trace = Trace::default();
        // An envelope run that loses the load stops with an error; its steps so far count.
        let _ = run_timed(fmus, s, case, v, None, Master::GaussSeidel, &mut trace, Some(&mut times));
        if least.is_empty() {
            least = times;
        } else {
            least.iter_mut().zip(&times).for_each(|(a, b)| *a = a.min(*b));
        }
    }
    let (k, max) = least.iter().enumerate().fold((0, 0.0f64), |w, (k, &x)| if x > w.1 { (k, x) } else { w });
    let mut sorted = least.clone();
    sorted.sort_by(f64::total_cmp);
    (max * 1e6, k as f64 * s.step, sorted[sorted.len() / 2] * 1e6)
}

/// A pseudo-random number in [0, 1) from the last (a fixed sequence).
fn next(x: &mut f64) -> f64 {
    *x = (*x * 3.7 + 0.31).fract();
    *x
}

fn main() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let dir = root.join("scenarios");
    // Another build's FMUs (to compare, in one sitting): WORST_TICK_DIST=path/to/dist.
    let dist = std::env::var_os("WORST_TICK_DIST").map_or(root.join("dist"), PathBuf::from);
    let fmus = Fmus::load(&dist, &dir).unwrap();
    let repeats = std::env::var("WORST_TICK_REPEATS").ok().and_then(|r| r.parse().ok()).unwrap_or(5);
    println!("controller fmi2DoStep through the C ABI, per-step minimum of {repeats} repeats (µs):");
    println!("{:<52} {:>9} {:>9} {:>8}", "run", "worst", "at t (s)", "median");
    let mut overall = (0.0f64, String::new());
    let mut report = |label: String, s: &Scenario, case: Option<&scenario::Case>, v: Variant| {
        let (max, at, median) = worst_tick(&fmus, s, case, v, repeats);
        println!("{label:<52} {max:9.1} {at:9.3} {median:8.2}");
        if max > overall.0 {
            overall = (max, label);
        }
    };
    for name in scenario::available(&dir).unwrap().keys() {
        let s = scenario::find(&dir, name).unwrap();
        if s.kind != Kind::Trajectory {
            continue;
        }
        let default_case = [scenario::Case::default()];
        let cases: &[scenario::Case] = if s.cases.is_empty() { &default_case } else { &s.cases };
        for case in cases {
            for &v in &s.variants {
                let label = [s.name.as_str(), case.name.as_str(), v.name()]
                    .iter()
                    .filter(|p| !p.is_empty())
                    .cloned()
                    .collect::<Vec<_>>()
                    .join("-");
                report(label, &s, Some(case), v);
            }
        }
    }
    let base = scenario::find(&dir, "envelope-retarget").unwrap();
    // A new target at every tick for 1 s, from t = 1 s: positions across the travel, tilts.
    let mut every_tick =
        Scenario { name: "hostile-every-tick".into(), duration: 8.0, targets: Vec::new(), ..base.clone() };
    let mut x = 0.123;
    for k in 0..1000 {
        let t = 1.0 + k as f64 * base.step;
        every_tick.targets.push(Target {
            t,
            y_L: Some(-9.0 + 18.0 * next(&mut x)),
            phi_L_deg: Some(-6.0 + 12.0 * next(&mut x)),
            l_R: None,
        });
    }
    // Retargets across the travel every 0.25 s, each reversing the move under way.
    let mut reversals =
        Scenario { name: "hostile-reversals".into(), duration: 12.0, targets: Vec::new(), ..base.clone() };
    for k in 0..32 {
        let side = if k % 2 == 0 { 1.0 } else { -1.0 };
        reversals.targets.push(Target {
            t: 1.0 + 0.25 * k as f64,
            y_L: Some(side * (5.0 + 4.0 * next(&mut x))),
            phi_L_deg: Some(-side * 5.0 * next(&mut x)),
            l_R: None,
        });
    }
    // The retarget measured at its worst before the bounded tick: fig8 sent to 6 m at 9 s.
    let mut fig8 = scenario::find(&dir, "fig8").unwrap();
    fig8.name = "fig8-retarget-6m-at-9s".into();
    fig8.duration = 20.0;
    fig8.targets.push(Target { t: 9.0, y_L: Some(6.0), phi_L_deg: None, l_R: None });
    for s in [every_tick, reversals, fig8] {
        for &v in &s.variants {
            report(format!("{}-{}", s.name, v.name()), &s, None, v);
        }
    }
    println!("worst of all: {:.1} µs ({})", overall.0, overall.1);
}
