//! Real-time figures, printed: `cargo bench -p fmu-tests --bench realtime` (after
//! `./package.sh`). Medians over batches; the machine is shared, so compare ratios from
//! one run rather than absolute numbers across runs.
//!
//! - the controller tick (library call, all parts on: central and friction feedforward,
//!   observers, a transition in progress);
//! - one controller fmi2DoStep and one plant 1 ms fmi2DoStep through the packaged
//!   binaries' C functions, with their Set/Get of inputs and outputs;
//! - the fig8 closed loop, 60 s at 1 kHz, through FMI with the Rust runner, and the same
//!   loop with fmpy as the master;
//! - last, the goal table: each figure, its goal and whether this run met it.
//!
//! `BENCH_BASELINE_DIST=path/to/dist` measures another build's FMUs (a copy of an earlier
//! `dist/`) beside this one's, alternating three times, and prints each figure through FMI
//! with the ratio new / baseline: old and new compared in one sitting.

use std::path::PathBuf;
use std::time::Instant;

use crane_controller::interfaces::variables as cv;
use crane_controller::{CraneController, Measurement};
use fmu::Values;
use fmu_tests::raw::{Lib, OK};
use fmu_tests::timing::{median, time_per_call};

/// The figures of one build through the packaged binaries' C functions (ns per call).
#[derive(Clone, Copy, Default)]
struct Abi {
    ctrl_step: f64,
    plant_step: f64,
    plant_at_stop: f64,
    hoist_step: f64,
}

/// The closed-loop figures of one build (s): the median of five fig8 runs, the first of them
/// (its controller's design computed, the later ones reuse it), and a one-step run.
#[derive(Clone, Copy, Default)]
struct Loop {
    run: f64,
    first: f64,
    setup: f64,
}

/// The rows of the goal table printed last.
#[derive(Default)]
struct Goals(Vec<(String, String, String)>);

impl Goals {
    fn row(&mut self, figure: &str, measured: String, goal: &str, met: Option<bool>) {
        let verdict = match met {
            Some(true) => format!("{goal} (met)"),
            Some(false) => format!("{goal} (missed)"),
            None if goal.is_empty() => "-".to_string(),
            None => goal.to_string(),
        };
        self.0.push((figure.to_string(), measured, verdict));
    }

    fn print(&self) {
        println!("\ngoal table (this run):");
        println!("| figure | measured | goal |");
        println!("|---|---|---|");
        for (figure, measured, goal) in &self.0 {
            println!("| {figure} | {measured} | {goal} |");
        }
    }
}

/// `new`'s value, with the baseline's and the ratio when there is one.
fn beside(new: f64, old: Option<f64>, unit: &str) -> String {
    let digits = if unit == "s" { 4 } else { 1 };
    old.map_or(String::new(), |old| format!("  (baseline {old:.digits$} {unit}; new / baseline = {:.2})", new / old))
}

/// Per figure, the median over the rounds.
fn median_of<T: Copy>(rounds: &[T], f: impl Fn(&T) -> f64) -> f64 {
    median(rounds.iter().map(f).collect())
}

fn main() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let dist = root.join("dist");
    let baseline = std::env::var_os("BENCH_BASELINE_DIST").map(PathBuf::from);
    let mut goals = Goals::default();

    // Controller tick, library.
    let mut c = CraneController::configured(&Values::from_start(cv::VARIABLES), None).unwrap();
    let mut m = Measurement {
        q: [0.0; 4],
        qd: [0.0; 4],
        op: crane_controller::model::OperatingPoint { l_R0: 4.85, m_L: 930.0 },
        targets: [0.0, 0.0],
    };
    c.start(&m, 0.0);
    m.targets = [2.0, 0.05];
    let tick = time_per_call(41, 20_000, |k| {
        let x = 1e-3 * ((k % 1000) as f64);
        m.q = [x, 0.01 * x, -0.1 * x, 0.02 * x];
        m.qd = [0.1, 0.001, -0.01, 0.002];
        std::hint::black_box(c.tick(&m, (k % 8000) as f64 * 1e-3, None));
    });
    println!("controller tick (library, all parts on):          {tick:8.1} ns  (goal <= 120 ns)");
    goals.row(
        "controller tick, library call, every default part on (faulty readings)",
        format!("{tick:.1} ns"),
        "",
        None,
    );
    // A run's ticks (controller/examples/tick_loop.rs `tracking`): readings that follow the
    // last reference with a small sway (velocities its derivative: no check trips), targets
    // alternating every 4 s. The loop above runs faulty from its first wrap on, its trusted
    // positions carried on by the constant velocities for minutes (angles of radians,
    // re-plans): work no run sees.
    let mut c = CraneController::configured(&Values::from_start(cv::VARIABLES), None).unwrap();
    m.targets = [0.0, 0.0];
    c.start(&m, 0.0);
    let mut last = crane_controller::TickOutput::default();
    let tracking = time_per_call(41, 20_000, |k| {
        let t = k as f64 * 1e-3;
        let (r, (s, co)) = (last.reference, (7.0 * t).sin_cos());
        let sway = [2e-5, 4e-5, -3e-5, 5e-5];
        m.q = std::array::from_fn(|i| r.q[i] + sway[i] * s);
        m.qd = std::array::from_fn(|i| r.qd[i] + 7.0 * sway[i] * co);
        m.targets = [[1.5, 0.04], [0.0, 0.0]][(k / 4000) % 2];
        last = std::hint::black_box(c.tick(&m, t, None));
    });
    // (With the loop's own sin_cos of the sway, some 100 instructions.)
    println!("controller tick, tracking moves (no fault):       {tracking:8.1} ns  (goal <= 120 ns)");
    goals.row(
        "controller tick, library call, tracking moves (no fault)",
        format!("{tracking:.1} ns"),
        "<= 120 ns",
        Some(tracking <= 120.0),
    );
    (m.q, m.qd) = ([0.0; 4], [0.0; 4]);
    // The same ticks without the plausibility checks: their cost is the difference. These
    // measurements jump (a 1 m wrap every second), so the ticks above run in a safe stop
    // after the first jump: checks and predictions both.
    let mut v = Values::from_start(cv::VARIABLES);
    v.set_boolean(cv::SUPERVISION, false);
    let mut c = CraneController::configured(&v, None).unwrap();
    m.targets = [0.0, 0.0];
    c.start(&m, 0.0);
    m.targets = [2.0, 0.05];
    let unchecked = time_per_call(41, 20_000, |k| {
        let x = 1e-3 * ((k % 1000) as f64);
        m.q = [x, 0.01 * x, -0.1 * x, 0.02 * x];
        m.qd = [0.1, 0.001, -0.01, 0.002];
        std::hint::black_box(c.tick(&m, (k % 8000) as f64 * 1e-3, None));
    });
    println!(
        "controller tick without supervision:               {unchecked:8.1} ns  (checks: {:+.1} ns)",
        tick - unchecked
    );

    // Through the C functions of the packaged binaries, this build's and the baseline's
    // alternating.
    let libs: Vec<[Lib; 2]> = std::iter::once(&dist)
        .chain(baseline.as_ref())
        .map(|d| [Lib::packaged_in(d, "CraneController"), Lib::packaged_in(d, "CranePlant")])
        .collect();
    let rounds = if baseline.is_some() { 3 } else { 1 };
    let mut abi: Vec<Vec<Abi>> = vec![Vec::new(); libs.len()];
    for _ in 0..rounds {
        for (b, [ctrl, plant]) in libs.iter().enumerate() {
            abi[b].push(abi_figures(ctrl, plant));
        }
    }
    let abi_of = |b: usize, f: fn(&Abi) -> f64| median_of(&abi[b], f);
    let old = |f: fn(&Abi) -> f64| (libs.len() > 1).then(|| abi_of(1, f));
    let ctrl_step = abi_of(0, |a| a.ctrl_step);
    println!(
        "controller fmi2DoStep + Set/Get (C ABI):          {ctrl_step:8.1} ns{}",
        beside(ctrl_step, old(|a| a.ctrl_step), "ns")
    );
    let plant_step = abi_of(0, |a| a.plant_step);
    println!(
        "plant 1 ms fmi2DoStep + Set/Get (C ABI), moving:  {plant_step:8.1} ns  (goal <= 200 ns){}",
        beside(plant_step, old(|a| a.plant_step), "ns")
    );
    let plant_at_stop = abi_of(0, |a| a.plant_at_stop);
    println!(
        "plant 1 ms fmi2DoStep + Set/Get, at an end stop:  {plant_at_stop:8.1} ns  (goal <= 250 ns){}",
        beside(plant_at_stop, old(|a| a.plant_at_stop), "ns")
    );
    let hoist_step = abi_of(0, |a| a.hoist_step);
    println!(
        "plant 1 ms fmi2DoStep + Set/Get, hoisting (5-DOF): {hoist_step:8.1} ns  ({:.1}x the fixed-rope step above){}",
        hoist_step / plant_step,
        beside(hoist_step, old(|a| a.hoist_step), "ns")
    );
    goals.row("controller fmi2DoStep with Set of 8 / Get of 2", format!("{ctrl_step:.1} ns"), "", None);
    goals.row(
        "plant 1 ms fmi2DoStep with Set/Get, moving",
        format!("{plant_step:.1} ns"),
        "<= 200 ns",
        Some(plant_step <= 200.0),
    );
    goals.row(
        "the same, carriage at its end stop",
        format!("{plant_at_stop:.1} ns"),
        "<= 250 ns",
        Some(plant_at_stop <= 250.0),
    );
    drop(libs);

    // The 60 s fig8 closed loop through FMI (the runner's master and importer).
    let scenarios = root.join("scenarios");
    let mut s = runner::scenario::find(&scenarios, "fig8").unwrap();
    s.duration = 60.0;
    let builds: Vec<runner::cosim::Fmus> = std::iter::once(&dist)
        .chain(baseline.as_ref())
        .map(|d| runner::cosim::Fmus::load(d, &scenarios).unwrap())
        .collect();
    let mut loops: Vec<Vec<Loop>> = vec![Vec::new(); builds.len()];
    for round in 0..rounds {
        for (b, fmus) in builds.iter().enumerate() {
            loops[b].push(loop_figures(fmus, &s, round == 0));
        }
    }
    let loop_of = |b: usize, f: fn(&Loop) -> f64| median_of(&loops[b], f);
    let old = |f: fn(&Loop) -> f64| (builds.len() > 1).then(|| loop_of(1, f));
    let rust = loop_of(0, |l| l.run);
    println!(
        "fig8 closed loop, 60 s at 1 kHz, Rust runner:     {:8.3} s  = {:.0}x faster than real time (goal >= 3000x){}",
        rust,
        60.0 / rust,
        beside(rust, old(|l| l.run), "s")
    );
    let setup = loop_of(0, |l| l.setup);
    println!(
        "  of which set-up (instantiate, initialise; the design kept from the first run): {:8.4} s{}",
        setup,
        beside(setup, old(|l| l.setup), "s")
    );
    // Only the first round's first run computes the design: the later rounds' firsts reuse it.
    let first = loops[0][0].first;
    println!(
        "  the first run, its controller's design computed:  {first:8.3} s  = {:.0}x faster than real time{}",
        60.0 / first,
        beside(first, (builds.len() > 1).then(|| loops[1][0].first), "s")
    );
    goals.row(
        "fig8 closed loop, 60 s at 1 kHz, through FMI, set-up included",
        format!("{rust:.3} s = {:.0} x real time (the first run, designing: {:.0} x)", 60.0 / rust, 60.0 / first),
        ">= 3000 x",
        Some(60.0 / rust >= 3000.0),
    );

    // The same loop with fmpy's FMU2Slave as master.
    let python = root.join(".venv/bin/python");
    if python.exists() {
        let code = format!(
            "import sys, time, tomllib; sys.path.insert(0, {ex:?}); import fmpy_cosim as f, pathlib\n\
             s = f.load_scenario('fig8', pathlib.Path({sc:?})); s['duration'] = 60.0\n\
             mm = tomllib.load(open({mm:?}, 'rb'))\n\
             ts = []\n\
             for _ in range(3):\n    t = time.perf_counter(); f.run(s, {{}}, 'mismatch', pathlib.Path({d:?}), mm); ts.append(time.perf_counter() - t)\n\
             print(sorted(ts)[1])",
            ex = root.join("examples").display().to_string(),
            sc = scenarios.display().to_string(),
            mm = root.join("scenarios/variants/mismatch.toml").display().to_string(),
            d = dist.display().to_string(),
        );
        let out = std::process::Command::new(&python).arg("-c").arg(code).output().unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        match text.trim().parse::<f64>() {
            Ok(py) => {
                println!(
                    "fig8 closed loop, 60 s at 1 kHz, fmpy master:     {:8.3} s  = {:.0}x faster than real time; Rust runner / fmpy = {:.1}x faster",
                    py,
                    60.0 / py,
                    py / rust
                );
                goals.row(
                    "the same loop with fmpy as master",
                    format!("{py:.3} s = {:.0} x real time; the Rust runner {:.1} x faster", 60.0 / py, py / rust),
                    "reported beside it",
                    None,
                );
            }
            Err(_) => println!("fmpy run failed: {}", String::from_utf8_lossy(&out.stderr)),
        }
    } else {
        println!("fmpy comparison skipped: no .venv (run scripts/setup.sh)");
    }
    goals.print();
    println!("(the set-up goals and the Monte Carlo study: cargo bench -p fmu-tests --bench montecarlo)");
}

/// One build's figures through the C ABI: value references resolved once and buffers
/// reused, as a master's loop does.
fn abi_figures(ctrl: &Lib, plant: &Lib) -> Abi {
    let ci = ctrl.ready("bench");
    let measurements = crane_interface::MEASUREMENTS.map(|s| s.name);
    let (ctrl_in, ctrl_out) = (ctrl.vrs(measurements), ctrl.vrs(["tau_MT", "tau_MC"]));
    assert_eq!(ctrl.set_real(ci, &["y_L_target", "phi_L_target"], &[2.0, 0.05]), OK);
    let mut t = 0.0;
    let mut tau = [0.0; 2];
    let ctrl_step = time_per_call(41, 5_000, |k| {
        let x = 1e-3 * ((k % 1000) as f64);
        ctrl.set_real_from(ci, &ctrl_in, &[x, 0.0, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0]);
        assert_eq!(ctrl.step(ci, t, 1e-3), OK);
        t += 1e-3;
        ctrl.get_real_into(ci, &ctrl_out, &mut tau);
        std::hint::black_box(&tau);
    });
    ctrl.free(ci);

    let pi = plant.ready("bench");
    // The plant moving as in operation: a PD law on its measurements tracks slow sines on
    // both axes (velocities through zero, so friction is evaluated in full; no end stop).
    let (plant_in, plant_out) = (plant.vrs(["tau_MT", "tau_MC"]), plant.vrs(measurements));
    let mut t = 0.0;
    let mut meas = [0.0; 8];
    let plant_step = time_per_call(41, 5_000, |_| {
        let (y_ref, b_ref) =
            (0.5 * (std::f64::consts::TAU * 0.1 * t).sin(), 0.1 * (std::f64::consts::TAU * 0.2 * t).sin());
        let tau = [
            (26_000.0 * (y_ref - meas[0]) - 12_000.0 * meas[4]) / 150.0,
            (15_000.0 * (b_ref - meas[2]) - 7_000.0 * meas[6]) / 628.0,
        ];
        assert_eq!(plant.set_real_from(pi, &plant_in, &tau), OK, "tau = {tau:?}");
        assert_eq!(plant.step(pi, t, 1e-3), OK);
        t += 1e-3;
        plant.get_real_into(pi, &plant_out, &mut meas);
    });
    assert!(meas[2].abs() < 0.25, "the carriage stayed off its end stops: b_C = {}", meas[2]);
    // The carriage pressed against its end stop: every stage adds the stop's reaction.
    let plant_at_stop = time_per_call(21, 5_000, |_| {
        assert_eq!(plant.set_real_from(pi, &plant_in, &[0.0, 10.0]), OK);
        assert_eq!(plant.step(pi, t, 1e-3), OK);
        t += 1e-3;
        plant.get_real_into(pi, &plant_out, &mut meas);
    });
    assert!(
        (meas[2] - 0.3).abs() < 1e-6,
        "the carriage sits on its upper end stop: b_C = {}, v_C = {}",
        meas[2],
        meas[6]
    );
    plant.free(pi);

    // The hoisting plant (hoist = true), moving the same way while the hoist's PD holds the
    // rope at a reference that slowly swings between 4 m and 6 m.
    let hi = plant.instantiate("bench-hoist");
    // SAFETY: hi is a live instance of `plant`; the arrays outlive the call.
    assert_eq!(unsafe { plant.api.fmi2SetBoolean(hi, [plant.vr("hoist")].as_ptr(), 1, [1].as_ptr()) }, OK);
    plant.start(hi);
    let (hoist_in, hoist_out) = (plant.vrs(["tau_MT", "tau_MC", "tau_MH"]), plant.vrs(["l_R0_meas", "dl_R"]));
    let (mut t, mut meas, mut rope) = (0.0, [0.0; 8], [4.85, 0.0]);
    let hoist_step = time_per_call(41, 5_000, |_| {
        let w = std::f64::consts::TAU;
        let (y_ref, b_ref, l_ref) = (0.5 * (w * 0.1 * t).sin(), 0.1 * (w * 0.2 * t).sin(), 5.0 + (w * 0.05 * t).sin());
        let tau = [
            (26_000.0 * (y_ref - meas[0]) - 12_000.0 * meas[4]) / 150.0,
            (15_000.0 * (b_ref - meas[2]) - 7_000.0 * meas[6]) / 628.0,
            (930.0 * 9.81 + 12_000.0 * (rope[0] - l_ref) + 8_000.0 * rope[1]) / 200.0,
        ];
        assert_eq!(plant.set_real_from(hi, &hoist_in, &tau), OK, "tau = {tau:?}");
        assert_eq!(plant.step(hi, t, 1e-3), OK);
        t += 1e-3;
        plant.get_real_into(hi, &plant_out, &mut meas);
        plant.get_real_into(hi, &hoist_out, &mut rope);
    });
    assert!((3.5..6.5).contains(&rope[0]), "the hoist followed its reference: l_R = {}", rope[0]);
    plant.free(hi);
    Abi { ctrl_step, plant_step, plant_at_stop, hoist_step }
}

/// One build's fig8 closed loop: five runs through the runner (`cosim::run`: instantiation,
/// initialisation, the steps with the trace recorded) and a run of one step (its set-up).
fn loop_figures(fmus: &runner::cosim::Fmus, s: &runner::scenario::Scenario, report_first: bool) -> Loop {
    let time = |scenario: &runner::scenario::Scenario| {
        let start = Instant::now();
        runner::cosim::run(fmus, scenario, None, runner::scenario::Variant::Mismatch, None).unwrap();
        start.elapsed().as_secs_f64()
    };
    let runs: Vec<f64> = (0..5).map(|_| time(s)).collect();
    let mut one_step = s.clone();
    one_step.duration = one_step.step;
    let setup = median((0..5).map(|_| time(&one_step)).collect());
    let first = if report_first { runs[0] } else { f64::NAN };
    Loop { run: median(runs), first, setup }
}
