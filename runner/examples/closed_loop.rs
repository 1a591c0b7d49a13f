//! The fig8 closed loop through FMI, as `cargo bench --bench realtime` runs it, for a
//! profiler: `valgrind --tool=callgrind target/release/examples/closed_loop [SECONDS] [RUNS]`
//! (after ./package.sh --fmus). Prints each run's wall time.

use std::path::PathBuf;
use std::time::Instant;

use runner::cosim::{self, Fmus};
use runner::scenario::{self, Variant};

fn main() {
    let mut args = std::env::args().skip(1);
    let seconds: f64 = args.next().map_or(60.0, |a| a.parse().expect("SECONDS is a number"));
    let runs: usize = args.next().map_or(1, |a| a.parse().expect("RUNS is a whole number"));
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let fmus = Fmus::load(&root.join("dist"), &root.join("scenarios")).expect("the packaged FMUs");
    let mut s = scenario::find(&root.join("scenarios"), "fig8").expect("fig8");
    s.duration = seconds;
    for _ in 0..runs {
        let start = Instant::now();
        let trace = cosim::run(&fmus, &s, None, Variant::Mismatch, None).expect("the run");
        let t = start.elapsed().as_secs_f64();
        println!("fig8, {seconds} s: {} steps in {t:.4} s = {:.0}x real time", trace.rows.len(), seconds / t);
    }
}
