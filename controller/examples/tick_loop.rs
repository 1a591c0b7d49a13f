//! The tick loop of the `realtime` bench (tests/benches/realtime.rs) on the library alone,
//! for instruction counts and profiles of the tick:
//!
//!     cargo build --release -p controller --example tick_loop
//!     valgrind --tool=callgrind target/release/examples/tick_loop 20000
//!     target/release/examples/tick_loop 20000 41       # median ns per tick of 41 batches
//!
//! Arguments: ticks per batch (20 000), batches (1: no timing printed), `unchecked` for
//! the ticks without the supervision, and `tracking` for the loop of a run instead of the
//! bench's. The bench's loop: a transition to y_L = 2 m, φ_L = 0.05 rad, the measured
//! positions ramping and wrapping by a metre every second (after the first wrap every
//! position is faulty and the supervision holds the torques). `tracking`: the measurement
//! follows the last tick's reference with a small sway on it (its velocity the sway's
//! derivative, so that no check trips), and the targets alternate between 1.5 m, 0.04 rad
//! and the origin every 4 s: moves, their searches and rests as in a shipped scenario.

use crane_controller::interfaces::variables as cv;
use crane_controller::model::OperatingPoint;
use crane_controller::{CraneController, Log, Measurement};
use fmu::Values;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let per_batch: usize = args.get(1).map_or(20_000, |a| a.parse().expect("ticks per batch"));
    let batches: usize = args.get(2).map_or(1, |a| a.parse().expect("batches"));
    let unchecked = args.iter().any(|a| a == "unchecked");
    let tracking = args.iter().any(|a| a == "tracking");
    // `warnings`: the law's warnings on stderr (to see that a loop runs as described).
    let log = args.iter().any(|a| a == "warnings").then_some(&Warnings as &dyn Log);
    let mut v = Values::from_start(cv::VARIABLES);
    if unchecked {
        v.set_boolean(cv::SUPERVISION, false);
    }
    let mut c = CraneController::configured(&v, None).expect("default design");
    let mut m =
        Measurement { q: [0.0; 4], qd: [0.0; 4], op: OperatingPoint { l_R0: 4.85, m_L: 930.0 }, targets: [0.0, 0.0] };
    c.start(&m, 0.0);
    m.targets = [2.0, 0.05];
    let mut k = 0usize;
    let mut torque = 0.0;
    let mut last = crane_controller::TickOutput::default();
    let mut samples: Vec<f64> = (0..batches)
        .map(|_| {
            let start = Instant::now();
            for _ in 0..per_batch {
                let t = if tracking { k as f64 * 1e-3 } else { (k % 8000) as f64 * 1e-3 };
                if tracking {
                    let r = last.reference;
                    let (s, co) = (7.0 * t).sin_cos();
                    let sway = [2e-5, 4e-5, -3e-5, 5e-5];
                    m.q = std::array::from_fn(|i| r.q[i] + sway[i] * s);
                    m.qd = std::array::from_fn(|i| r.qd[i] + 7.0 * sway[i] * co);
                    m.targets = [[1.5, 0.04], [0.0, 0.0]][(k / 4000) % 2];
                } else {
                    let x = 1e-3 * ((k % 1000) as f64);
                    m.q = [x, 0.01 * x, -0.1 * x, 0.02 * x];
                    m.qd = [0.1, 0.001, -0.01, 0.002];
                }
                last = std::hint::black_box(c.tick(&m, t, log));
                torque += last.torque[0];
                k += 1;
            }
            start.elapsed().as_nanos() as f64 / per_batch as f64
        })
        .collect();
    samples.sort_by(f64::total_cmp);
    if batches > 1 {
        println!("tick: {:.1} ns (median of {batches} batches of {per_batch})", samples[batches / 2]);
    }
    // The sum of the trolley torques: the same loop gives the same sum, bit for bit.
    println!("sum of tau_MT: {torque:e} ({:016x})", torque.to_bits());
}

struct Warnings;

impl Log for Warnings {
    fn design(&self, _: &str) {}
    fn warn(&self, message: &str) {
        eprintln!("{message}");
    }
}
