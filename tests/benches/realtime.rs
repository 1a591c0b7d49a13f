//! Real-time figures, printed: `cargo bench -p fmu-tests --bench realtime` (after
//! `./package.sh`). Medians over batches; the machine is shared, so compare ratios from
//! one run rather than absolute numbers across runs.
//!
//! - the controller tick (library call, all parts on: central and friction feedforward,
//!   observers, a transition in progress);
//! - one controller fmi2DoStep and one plant 1 ms fmi2DoStep through the packaged
//!   binaries' C functions, with their Set/Get of inputs and outputs;
//! - the fig8 closed loop, 60 s at 1 kHz, through FMI with the Rust runner, and the same
//!   loop with fmpy as the master.

use std::path::PathBuf;
use std::time::Instant;

use crane_controller::interfaces::variables as cv;
use crane_controller::{CraneController, Measurement};
use fmu::Values;
use fmu_tests::raw::{Lib, OK};
use fmu_tests::timing::{median, time_per_call};

fn main() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");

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
    println!("controller tick, tracking moves (no fault):       {tracking:8.1} ns");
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

    // Through the C functions of the packaged binaries.
    let ctrl = Lib::packaged("CraneController");
    let ci = ctrl.ready("bench");
    // Value references resolved once and buffers reused, as a master's loop does.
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
    println!("controller fmi2DoStep + Set/Get (C ABI):          {ctrl_step:8.1} ns");
    ctrl.free(ci);

    let plant = Lib::packaged("CranePlant");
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
    println!("plant 1 ms fmi2DoStep + Set/Get (C ABI), moving:  {plant_step:8.1} ns  (goal <= 200 ns)");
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
    println!("plant 1 ms fmi2DoStep + Set/Get, at an end stop:  {plant_at_stop:8.1} ns  (goal <= 250 ns)");
    plant.free(pi);

    // The hoisting plant (hoist = true), moving the same way while the hoist's PD holds the
    // rope at a reference that slowly swings between 4 m and 6 m; beside the fixed-rope step
    // of this same run.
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
    println!(
        "plant 1 ms fmi2DoStep + Set/Get, hoisting (5-DOF): {hoist_step:8.1} ns  ({:.1}x the fixed-rope step above)",
        hoist_step / plant_step
    );
    plant.free(hi);

    // The 60 s fig8 closed loop through FMI (the runner's master, the fmi crate).
    let fmus = runner::cosim::Fmus::load(&root.join("dist"), &root.join("scenarios")).unwrap();
    let mut s = runner::scenario::find(&root.join("scenarios"), "fig8").unwrap();
    s.duration = 60.0;
    // Median wall time of five runs of a scenario through the runner.
    let run_time = |scenario: &runner::scenario::Scenario| {
        median(
            (0..5)
                .map(|_| {
                    let start = Instant::now();
                    runner::cosim::run(&fmus, scenario, None, runner::scenario::Variant::Mismatch, None).unwrap();
                    start.elapsed().as_secs_f64()
                })
                .collect(),
        )
    };
    let rust = run_time(&s);
    println!(
        "fig8 closed loop, 60 s at 1 kHz, Rust runner:     {:8.3} s  = {:.0}x faster than real time (goal >= 3000x)",
        rust,
        60.0 / rust
    );
    // Of that, the set-up: instantiation and initialisation of both (the controller designs
    // and certifies its gain schedule there), measured as a run of one step.
    let mut one_step = s.clone();
    one_step.duration = one_step.step;
    let setup = run_time(&one_step);
    println!("  of which set-up (instantiate, initialise):      {:8.3} s", setup);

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
            sc = root.join("scenarios").display().to_string(),
            mm = root.join("scenarios/variants/mismatch.toml").display().to_string(),
            d = root.join("dist").display().to_string(),
        );
        let out = std::process::Command::new(&python).arg("-c").arg(code).output().unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        match text.trim().parse::<f64>() {
            Ok(py) => println!(
                "fig8 closed loop, 60 s at 1 kHz, fmpy master:     {:8.3} s  = {:.0}x faster than real time; Rust runner / fmpy = {:.1}x faster",
                py,
                60.0 / py,
                py / rust
            ),
            Err(_) => println!("fmpy run failed: {}", String::from_utf8_lossy(&out.stderr)),
        }
    } else {
        println!("fmpy comparison skipped: no .venv (run scripts/setup.sh)");
    }
}
