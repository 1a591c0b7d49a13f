//! Set-up and study throughput, printed: `cargo bench -p fmu-tests --bench montecarlo` (after
//! `./package.sh`). The machine is shared, so compare the ratios of one run.
//!
//! - the controller's `fmi2ExitInitializationMode` with its defaults, for the first instance
//!   of a fresh process (this bench started again for each sample, so that no design is
//!   memoised yet) and for a second instance with the same parameters in that process;
//! - the Monte Carlo study of fig8 (`cosim montecarlo fig8`) at a small number of runs on
//!   every core: the time per run and thread, the same runs cut to one step (their set-up),
//!   the 10 000-run figure this extrapolates to, and the same study with fmpy as the master
//!   (examples/fmpy_montecarlo.py on processes) beside it.
//!
//! The tick, the plant step and the fig8 closed loop are `--bench realtime`.

use std::path::PathBuf;
use std::time::Instant;

use fmu_tests::timing::median;
use runner::cosim::Fmus;
use runner::montecarlo::Study;
use runner::sim::Sim;

/// Set in the environment of the bench started again: measure one fresh process's set-up.
const CHILD: &str = "CRANE_BENCH_SETUP_CHILD";

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// One controller instance to the end of initialisation: the seconds its
/// fmi2ExitInitializationMode took.
fn exit_initialization(fmus: &Fmus) -> f64 {
    let mut c = Sim::new(&fmus.controller, "bench").unwrap();
    c.instance.setup_experiment(None, 0.0, None).unwrap();
    c.instance.enter_initialization_mode().unwrap();
    let start = Instant::now();
    c.instance.exit_initialization_mode().unwrap();
    start.elapsed().as_secs_f64()
}

/// The child: the first and the second instance of this process, as "first second" in s.
fn child() {
    let fmus = Fmus::load(&root().join("dist"), &root().join("scenarios")).unwrap();
    let first = exit_initialization(&fmus);
    let second = median((0..5).map(|_| exit_initialization(&fmus)).collect());
    println!("{first} {second}");
}

fn setup_figures() {
    let exe = std::env::current_exe().unwrap();
    let (mut first, mut second) = (Vec::new(), Vec::new());
    for _ in 0..5 {
        let out = std::process::Command::new(&exe).env(CHILD, "1").output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let text = String::from_utf8_lossy(&out.stdout);
        let v: Vec<f64> = text.split_whitespace().map(|x| x.parse().unwrap()).collect();
        first.push(v[0]);
        second.push(v[1]);
    }
    let (a, b) = (median(first), median(second));
    println!(
        "controller set-up (fmi2ExitInitializationMode, defaults), first instance:  {:8.2} ms  (goal <= 3 ms)",
        a * 1e3
    );
    println!(
        "  second instance, same parameters, same process:                         {:8.2} ms  (goal <= 1 ms; {:.1}x faster than the first)",
        b * 1e3,
        a / b
    );
}

fn study_figures() {
    let (dist, scenarios) = (root().join("dist"), root().join("scenarios"));
    let fmus = Fmus::load(&dist, &scenarios).unwrap();
    let s = runner::scenario::find(&scenarios, "fig8").unwrap();
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let runs = 4 * threads;
    // Wall time and the process's CPU time (a shared machine stretches the first).
    let timed = |s: &runner::scenario::Scenario| {
        let study = Study::new(&fmus, s, 1).unwrap();
        let (start, cpu) = (Instant::now(), runner::montecarlo::process_cpu_seconds());
        let results = study.run(runs, threads, &|_, _| {});
        let t = start.elapsed().as_secs_f64();
        let cpu = cpu.zip(runner::montecarlo::process_cpu_seconds()).map_or(f64::NAN, |(a, b)| b - a);
        assert!(results.iter().all(|r| r.outcome.is_ok()), "every run finishes");
        (t, cpu / runs as f64)
    };
    let (full, full_cpu) = timed(&s);
    let per_run = full * threads as f64 / runs as f64;
    let mut one_step = s.clone();
    one_step.duration = one_step.step;
    let (setup, setup_cpu) = timed(&one_step);
    let setup = setup * threads as f64 / runs as f64;
    println!(
        "Monte Carlo fig8 ({} s), {runs} runs on {threads} threads:                  {:8.2} s  = {:.0} ms per run and thread ({:.0} ms CPU)",
        s.duration,
        full,
        per_run * 1e3,
        full_cpu * 1e3
    );
    println!(
        "  of which set-up (the same runs cut to one step):                         {:8.0} ms per run ({:.0} ms CPU, {:.0} %)",
        setup * 1e3,
        setup_cpu * 1e3,
        100.0 * setup_cpu / full_cpu
    );
    let ten_thousand = 10_000.0 * per_run / threads as f64;
    println!(
        "  10 000 runs at this rate on {threads} threads:                              {:8.0} s  ({:.0} s at the CPU time; goal <= 180 s on 2 cores)",
        ten_thousand,
        10_000.0 * full_cpu / threads as f64
    );
    let python = root().join(".venv/bin/python");
    if !python.exists() {
        println!("fmpy comparison skipped: no .venv (run scripts/setup.sh)");
        return;
    }
    let py_runs = threads;
    let out = std::process::Command::new(&python)
        .arg(root().join("examples/fmpy_montecarlo.py"))
        .args(["fig8", "--runs", &py_runs.to_string(), "--processes", &threads.to_string(), "--out"])
        .arg(std::env::temp_dir().join(format!("bench-fmpy-mc-{}", std::process::id())))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    // The example's last line: "... N runs in T s on P processes (M ms per run and process) ...".
    let ms = stderr
        .rsplit_once(" processes (")
        .and_then(|(_, rest)| rest.split_once(" ms per run"))
        .and_then(|(x, _)| x.parse::<f64>().ok());
    match ms {
        Some(ms) => println!(
            "  fmpy master (examples/fmpy_montecarlo.py), {py_runs} runs on {threads} processes: {:8.0} ms per run and process; Rust runner / fmpy = {:.1}x faster",
            ms,
            ms / (per_run * 1e3)
        ),
        None => println!("fmpy study failed: {stderr}"),
    }
}

fn main() {
    if std::env::var_os(CHILD).is_some() {
        child();
        return;
    }
    // cargo bench passes --bench; nothing else is read.
    setup_figures();
    study_figures();
}
