//! Set-up and study throughput, printed: `cargo bench -p fmu-tests --bench montecarlo` (after
//! `./package.sh`). The machine is shared, so compare the ratios of one run.
//!
//! - the controller's `fmi2ExitInitializationMode` with its defaults, for the first instance
//!   of a fresh process (this bench started again for each sample, so that no design is
//!   memoised yet) and for a second instance with the same parameters in that process;
//! - the Monte Carlo study of fig8 (`cosim montecarlo fig8`) at a small number of runs on
//!   every core: the time per run and thread, ten times as many runs of one step (a run's
//!   set-up with the design reused),
//!   the 10 000-run figure this extrapolates to, and the same study with fmpy as the master
//!   (examples/fmpy_montecarlo.py on processes) beside it.
//!
//! The tick, the plant step and the fig8 closed loop are `--bench realtime`. Last, the rows of
//! the goal table that this bench measures. `BENCH_BASELINE_DIST=path/to/dist`
//! measures another build's FMUs beside this one's (the set-up and the study), with the
//! ratios new / baseline.

use std::path::PathBuf;
use std::time::Instant;

use fmu_tests::timing::median;
use runner::cosim::Fmus;
use runner::montecarlo::Study;
use runner::sim::Sim;

/// Set in the environment of the bench started again: measure one fresh process's set-up,
/// with the FMUs of the folder it names.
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
fn child(dist: &std::path::Path) {
    let fmus = Fmus::load(dist, &root().join("scenarios")).unwrap();
    let first = exit_initialization(&fmus);
    let second = median((0..5).map(|_| exit_initialization(&fmus)).collect());
    println!("{first} {second}");
}

/// The medians over 5 fresh processes of the first and the second instance's set-up (s),
/// the processes on every core or, with `one_core`, on the first (taskset -c 0).
fn setup_of(dist: &std::path::Path, one_core: bool) -> Option<(f64, f64)> {
    let exe = std::env::current_exe().unwrap();
    let (mut first, mut second) = (Vec::new(), Vec::new());
    for _ in 0..5 {
        let mut command = if one_core {
            let mut c = std::process::Command::new("taskset");
            c.args(["-c", "0"]).arg(&exe);
            c
        } else {
            std::process::Command::new(&exe)
        };
        let out = command.env(CHILD, dist).output().ok()?;
        if !out.status.success() {
            assert!(one_core, "{}", String::from_utf8_lossy(&out.stderr));
            return None;
        }
        let text = String::from_utf8_lossy(&out.stdout);
        let v: Vec<f64> = text.split_whitespace().map(|x| x.parse().unwrap()).collect();
        first.push(v[0]);
        second.push(v[1]);
    }
    Some((median(first), median(second)))
}

fn setup_figures(baseline: Option<&std::path::Path>, goals: &mut Vec<String>) {
    let dist = root().join("dist");
    let ratio = |new: f64, old: Option<f64>| {
        old.map_or(String::new(), |old| format!("  (baseline {:.2} ms; new / baseline = {:.2})", old * 1e3, new / old))
    };
    for one_core in [false, true] {
        let Some((a, b)) = setup_of(&dist, one_core) else {
            println!("controller set-up on one core skipped: taskset -c 0 did not run");
            continue;
        };
        let old = baseline.and_then(|d| setup_of(d, one_core));
        let cores = if one_core { "one core (taskset -c 0)" } else { "every core" };
        println!(
            "controller set-up (fmi2ExitInitializationMode, defaults), first instance, {cores}: {:8.2} ms  (goal <= 3 ms){}",
            a * 1e3,
            ratio(a, old.map(|o| o.0))
        );
        println!(
            "  second instance, same parameters, same process:                         {:8.3} ms  (goal <= 1 ms; {:.0}x faster than the first){}",
            b * 1e3,
            a / b,
            ratio(b, old.map(|o| o.1))
        );
        if one_core {
            let met = |ok: bool| if ok { "met" } else { "missed" };
            goals.push(format!(
                "| controller set-up, defaults, one core: first instance / a second one, same parameters | {:.2} ms / {:.3} ms | <= 3 ms ({}) / <= 1 ms ({}) |",
                a * 1e3,
                b * 1e3,
                met(a <= 3e-3),
                met(b <= 1e-3)
            ));
        }
    }
}

/// The study's wall and CPU time per run (s) with these FMUs.
fn study_of(fmus: &Fmus, s: &runner::scenario::Scenario, runs: usize, threads: usize) -> (f64, f64) {
    let study = Study::new(fmus, s, 1).unwrap();
    let (start, cpu) = (Instant::now(), runner::montecarlo::process_cpu_seconds());
    let results = study.run(runs, threads, &|_, _| {});
    let t = start.elapsed().as_secs_f64();
    let cpu = cpu.zip(runner::montecarlo::process_cpu_seconds()).map_or(f64::NAN, |(a, b)| b - a);
    assert!(results.iter().all(|r| r.outcome.is_ok()), "every run finishes");
    (t, cpu / runs as f64)
}

fn study_figures(baseline: Option<&std::path::Path>, goals: &mut Vec<String>) {
    let (dist, scenarios) = (root().join("dist"), root().join("scenarios"));
    let s = runner::scenario::find(&scenarios, "fig8").unwrap();
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let runs = 4 * threads;
    // The libraries loaded once, as `cosim montecarlo` does: the study's first run designs
    // the controller, every later one (and every run of the set-up's study) reuses it.
    let fmus = Fmus::load(&dist, &scenarios).unwrap();
    let (full, full_cpu) = study_of(&fmus, &s, runs, threads);
    let per_run = full * threads as f64 / runs as f64;
    let mut one_step = s.clone();
    one_step.duration = one_step.step;
    // Ten times the runs: a run's set-up is a few CPU clock ticks (10 ms) at most.
    let (setup, setup_cpu) = study_of(&fmus, &one_step, 10 * runs, threads);
    let setup = setup * threads as f64 / (10 * runs) as f64;
    println!(
        "Monte Carlo fig8 ({} s), {runs} runs on {threads} threads:                  {:8.2} s  = {:.0} ms per run and thread ({:.0} ms CPU)",
        s.duration,
        full,
        per_run * 1e3,
        full_cpu * 1e3
    );
    println!(
        "  of which set-up (runs of one step, the design reused):                   {:8.1} ms per run ({:.1} ms CPU, {:.0} %)",
        setup * 1e3,
        setup_cpu * 1e3,
        100.0 * setup_cpu / full_cpu
    );
    let ten_thousand = 10_000.0 * per_run / threads as f64;
    let at_cpu = 10_000.0 * full_cpu / threads as f64;
    println!(
        "  10 000 runs at this rate on {threads} threads:                              {:8.0} s  ({:.0} s at the CPU time; goal <= 180 s on 2 cores)",
        ten_thousand, at_cpu
    );
    if let Some(old) = baseline {
        let (t, cpu) = study_of(&Fmus::load(old, &scenarios).unwrap(), &s, runs, threads);
        println!(
            "  the baseline's study, the same runs:                                     {t:8.2} s  ({:.0} ms CPU per run; new / baseline = {:.2})",
            cpu * 1e3,
            full_cpu / cpu
        );
    }
    goals.push(format!(
        "| cosim montecarlo fig8 --runs 10000 on {threads} cores (from {runs} runs) | {ten_thousand:.0} s ({at_cpu:.0} s at the CPU time, {:.0} ms per run) | <= 180 s ({}) |",
        full_cpu * 1e3,
        if at_cpu <= 180.0 { "met" } else { "missed" }
    ));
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
        Some(ms) => {
            println!(
                "  fmpy master (examples/fmpy_montecarlo.py), {py_runs} runs on {threads} processes: {:8.0} ms per run and process; Rust runner / fmpy = {:.1}x faster",
                ms,
                ms / (per_run * 1e3)
            );
            goals.push(format!(
                "| the same study with fmpy as master, {threads} processes | {ms:.0} ms per run; the Rust runner {:.1} x faster | reported beside it |",
                ms / (per_run * 1e3)
            ));
        }
        None => println!("fmpy study failed: {stderr}"),
    }
}

fn main() {
    if let Some(dist) = std::env::var_os(CHILD) {
        child(std::path::Path::new(&dist));
        return;
    }
    // cargo bench passes --bench; nothing else is read.
    let baseline = std::env::var_os("BENCH_BASELINE_DIST").map(PathBuf::from);
    let mut goals = Vec::new();
    setup_figures(baseline.as_deref(), &mut goals);
    study_figures(baseline.as_deref(), &mut goals);
    println!("\ngoal table (this run):\n| figure | measured | goal |\n|---|---|---|");
    goals.iter().for_each(|row| println!("{row}"));
    println!("(the tick, the plant step and the closed loop: cargo bench -p fmu-tests --bench realtime)");
}
