//! The plant's 1 ms `fmi2DoStep` with its Set and Get, this build against another one in
//! the same sitting: `cargo bench -p fmu-tests --bench plant_step` (after `./package.sh --fmus`).
//!
//! - `PLANT_STEP_BASELINE=path/to/dist`: the other build's `CranePlant.fmu`; the two
//!   alternate round by round and the ratios are printed (without it, this build alone);
//! - `PLANT_STEP_DIST=path/to/dist`: this build's FMU from there instead of `dist/` (a
//!   build with symbols, for callgrind);
//! - `PLANT_STEP_ROUNDS` (3): rounds of the three loops per build;
//! - `PLANT_STEP_ONLY=moving|stop|hoist` with `PLANT_STEP_CALLS=N`: that loop alone, N steps
//!   of this build, nothing timed: the driver for `valgrind --tool=callgrind
//!   --collect-atstart=no --toggle-collect=fmi2DoStep --toggle-collect=fmi2SetReal
//!   --toggle-collect=fmi2GetReal`, whose instruction count divided by N is a step's.
//!
//! Each figure is the median over batches of 5 000 steps of the thread's CPU time per step
//! (the wall clock of a batch on a loaded machine includes the time other processes had the
//! core), then the median over the rounds. The loops are those of the `realtime` bench: both axes under PD tracking of slow sines
//! (moving), the carriage pressed against its upper end stop, and the hoisting plant
//! (`hoist = true`) with a PD on the rope swinging it between 4 m and 6 m. Value references
//! are resolved once and buffers reused, as in a master's loop.

use std::path::{Path, PathBuf};

use fmu_tests::timing::median;
use runner::sim::{import_fmu, Fmu, Sim};

#[derive(Clone, Copy, PartialEq, Debug)]
enum Loop {
    Moving,
    Stop,
    Hoist,
}

/// One loop's instance, its value references and the state the PD laws feed back.
struct Driver {
    sim: Sim,
    inputs: Vec<u32>,
    outputs: Vec<u32>,
    rope: Vec<u32>,
    meas: [f64; 8],
    rope_meas: [f64; 2],
    which: Loop,
}

impl Driver {
    fn new(fmu: &Fmu, which: Loop) -> Driver {
        let mut sim = Sim::new(fmu, "plant-step").unwrap();
        if which == Loop::Hoist {
            sim.set_bool("hoist", true).unwrap();
        }
        sim.start().unwrap();
        let inputs =
            sim.vrs(if which == Loop::Hoist { &["tau_MT", "tau_MC", "tau_MH"] } else { &["tau_MT", "tau_MC"] });
        let measurements = crane_interface::MEASUREMENTS.map(|s| s.name);
        let (outputs, rope) = (sim.vrs(&measurements), sim.vrs(&["l_R0_meas", "dl_R"]));
        Driver { sim, inputs, outputs, rope, meas: [0.0; 8], rope_meas: [4.85, 0.0], which }
    }

    fn step(&mut self) {
        let t = self.sim.time;
        let w = std::f64::consts::TAU;
        let m = &self.meas;
        let pd = [
            (26_000.0 * (0.5 * (w * 0.1 * t).sin() - m[0]) - 12_000.0 * m[4]) / 150.0,
            (15_000.0 * (0.1 * (w * 0.2 * t).sin() - m[2]) - 7_000.0 * m[6]) / 628.0,
        ];
        let l_ref = 5.0 + (w * 0.05 * t).sin();
        let hoist = (930.0 * 9.81 + 12_000.0 * (self.rope_meas[0] - l_ref) + 8_000.0 * self.rope_meas[1]) / 200.0;
        let tau = match self.which {
            Loop::Moving => [pd[0], pd[1], 0.0],
            Loop::Stop => [0.0, 10.0, 0.0],
            Loop::Hoist => [pd[0], pd[1], hoist],
        };
        let i = &mut self.sim.instance;
        i.set_real(&self.inputs, &tau[..self.inputs.len()]).unwrap();
        i.do_step(t, 1e-3, true).unwrap();
        self.sim.time = t + 1e-3;
        i.get_real(&self.outputs, &mut self.meas).unwrap();
        if self.which == Loop::Hoist {
            i.get_real(&self.rope, &mut self.rope_meas).unwrap();
        }
    }

    /// What the loop is meant to do, checked after it ran.
    fn check(&self) {
        match self.which {
            Loop::Moving => {
                assert!(self.meas[2].abs() < 0.25, "the carriage stays off its stops: b_C = {}", self.meas[2])
            }
            Loop::Stop => {
                assert!((self.meas[2] - 0.3).abs() < 1e-6, "the carriage sits on its stop: b_C = {}", self.meas[2])
            }
            Loop::Hoist => {
                assert!((3.5..6.5).contains(&self.rope_meas[0]), "the rope follows: l_R = {}", self.rope_meas[0])
            }
        }
    }
}

/// This thread's CPU time (ns): unlike the wall clock, it stops while the thread waits for a
/// core, which on a shared machine is most of a long batch's wall time.
fn thread_cpu_ns() -> f64 {
    #[repr(C)]
    struct Timespec {
        sec: i64,
        nsec: i64,
    }
    extern "C" {
        fn clock_gettime(clock: i32, t: *mut Timespec) -> i32;
    }
    const CLOCK_THREAD_CPUTIME_ID: i32 = 3;
    let mut t = Timespec { sec: 0, nsec: 0 };
    // SAFETY: the C library's clock_gettime writes one timespec into `t`.
    assert_eq!(unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut t) }, 0);
    t.sec as f64 * 1e9 + t.nsec as f64
}

/// Median CPU time per call (ns) over `batches` batches of `per_batch` calls.
fn cpu_time_per_call(batches: usize, per_batch: usize, mut f: impl FnMut()) -> f64 {
    median(
        (0..batches)
            .map(|_| {
                let start = thread_cpu_ns();
                for _ in 0..per_batch {
                    f();
                }
                (thread_cpu_ns() - start) / per_batch as f64
            })
            .collect(),
    )
}

/// Median ns per step of each loop (moving, stop, hoist) for one build.
fn round(fmu: &Fmu) -> [f64; 3] {
    [(Loop::Moving, 41), (Loop::Stop, 21), (Loop::Hoist, 41)].map(|(which, batches)| {
        let mut d = Driver::new(fmu, which);
        if which == Loop::Stop {
            // Pressed onto the stop before the timing starts.
            for _ in 0..2_000 {
                d.step();
            }
        }
        let ns = cpu_time_per_call(batches, 5_000, || d.step());
        d.check();
        ns
    })
}

fn load(dist: &Path) -> Fmu {
    import_fmu(&dist.join("CranePlant.fmu")).unwrap_or_else(|e| panic!("{}: {e}", dist.display()))
}

fn main() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let this = load(&std::env::var_os("PLANT_STEP_DIST").map_or(root.join("dist"), PathBuf::from));
    if let Ok(only) = std::env::var("PLANT_STEP_ONLY") {
        let which = match only.as_str() {
            "moving" => Loop::Moving,
            "stop" => Loop::Stop,
            "hoist" => Loop::Hoist,
            other => panic!("PLANT_STEP_ONLY={other}: moving, stop or hoist"),
        };
        let calls: usize = std::env::var("PLANT_STEP_CALLS").ok().and_then(|n| n.parse().ok()).unwrap_or(20_000);
        let mut d = Driver::new(&this, which);
        for _ in 0..calls {
            d.step();
        }
        d.check();
        return;
    }
    let baseline = std::env::var_os("PLANT_STEP_BASELINE").map(|p| load(Path::new(&p)));
    let rounds: usize = std::env::var("PLANT_STEP_ROUNDS").ok().and_then(|n| n.parse().ok()).unwrap_or(3);
    let (mut new, mut old) = (vec![], vec![]);
    for _ in 0..rounds {
        if let Some(b) = &baseline {
            old.push(round(b));
        }
        new.push(round(&this));
    }
    let medians = |r: &[[f64; 3]]| [0, 1, 2].map(|i| median(r.iter().map(|x| x[i]).collect()));
    let new = medians(&new);
    let labels = ["moving", "at an end stop", "hoisting (5-DOF)"];
    let goals = ["(goal <= 200 ns)", "(goal <= 250 ns)", ""];
    println!("plant 1 ms fmi2DoStep + Set/Get, CPU time per step (ns), median of {rounds} rounds:");
    if baseline.is_some() {
        let old = medians(&old);
        println!("{:<20} {:>9} {:>9} {:>7}", "", "baseline", "this", "ratio");
        for i in 0..3 {
            println!("{:<20} {:9.1} {:9.1} {:7.2}  {}", labels[i], old[i], new[i], old[i] / new[i], goals[i]);
        }
        println!("hoisting / moving: baseline {:.1}x, this {:.1}x", old[2] / old[0], new[2] / new[0]);
    } else {
        for i in 0..3 {
            println!("{:<20} {:9.1}  {}", labels[i], new[i], goals[i]);
        }
        println!("hoisting / moving: {:.1}x", new[2] / new[0]);
    }
}
