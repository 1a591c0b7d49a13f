//! `cosim montecarlo`: the command line of a Monte Carlo study (see the usage in main.rs).

use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::sync::Mutex;
use std::time::Instant;

use runner::cosim::Fmus;
use runner::montecarlo::{single_run_scenario, Study};
use runner::{montecarlo_report, scenario};

fn fail(message: impl std::fmt::Display, status: i32) -> ! {
    eprintln!("cosim montecarlo: {message}");
    std::process::exit(status);
}

fn number<T: std::str::FromStr>(flag: &str, value: Option<String>) -> T {
    value
        .as_deref()
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| fail(format!("{flag} needs a non-negative whole number (see cosim --help)"), 2))
}

pub fn main(args: Vec<String>) -> ! {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let (mut dist, mut scenario_dir, mut out) = (root.join("dist"), root.join("scenarios"), PathBuf::from("out"));
    let (mut runs, mut seed, mut threads, mut single) = (None::<usize>, 1u64, None::<usize>, None::<usize>);
    let mut name = None;
    let mut it = args.into_iter();
    while let Some(arg) = it.next() {
        match arg.as_str() {
            "--runs" => runs = Some(number("--runs", it.next())),
            "--seed" => seed = number("--seed", it.next()),
            "--threads" => threads = Some(number::<usize>("--threads", it.next()).max(1)),
            "--run" => single = Some(number("--run", it.next())),
            "--out" => out = it.next().map(PathBuf::from).unwrap_or_else(|| fail("--out needs a folder", 2)),
            "--dist" => dist = it.next().map(PathBuf::from).unwrap_or_else(|| fail("--dist needs a folder", 2)),
            "--scenarios" => {
                scenario_dir = it.next().map(PathBuf::from).unwrap_or_else(|| fail("--scenarios needs a folder", 2))
            }
            "-h" | "--help" => {
                say!("{}", crate::USAGE);
                std::process::exit(0);
            }
            s if s.starts_with('-') => fail(format!("unknown option {s} (see cosim --help)"), 2),
            s if name.is_none() => name = Some(s.to_string()),
            s => fail(format!("one scenario per study, got {s} too"), 2),
        }
    }
    let name = name.unwrap_or_else(|| fail("which scenario? (cosim montecarlo fig8)", 2));
    let s = scenario::find(&scenario_dir, &name).unwrap_or_else(|e| fail(e, 2));
    let fmus = Fmus::load(&dist, &scenario_dir).unwrap_or_else(|e| fail(e, 1));
    let study = Study::new(&fmus, &s, seed).unwrap_or_else(|e| fail(e, 2));
    if let Some(k) = single {
        rerun(&study, &fmus, k, &out);
    }
    let runs = runs.unwrap_or(study.spec.runs);
    if runs == 0 {
        fail("a study needs at least one run", 2);
    }
    let threads = threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    eprintln!("cosim montecarlo: {runs} runs of {} (seed {seed}) on {threads} threads", s.name);
    let start = Instant::now();
    let cpu_start = runner::montecarlo::process_cpu_seconds();
    let tty = std::io::stderr().is_terminal();
    // Redrawn at most every 0.2 s: a short run would otherwise spend its time on the terminal.
    let last = Mutex::new(None::<Instant>);
    let progress = |done: usize, total: usize| {
        if !tty {
            return;
        }
        let mut last = last.lock().unwrap_or_else(|e| e.into_inner());
        if done < total && last.is_some_and(|t| t.elapsed().as_secs_f64() < 0.2) {
            return;
        }
        *last = Some(Instant::now());
        let elapsed = start.elapsed().as_secs_f64();
        let left = elapsed / done as f64 * (total - done) as f64;
        eprint!("\rcosim montecarlo: {done}/{total} runs, {elapsed:.0} s, about {left:.0} s left   ");
        if done == total {
            eprintln!();
        }
    };
    let results = study.run(runs, threads, &progress);
    let elapsed = start.elapsed().as_secs_f64();
    let cpu = cpu_start.zip(runner::montecarlo::process_cpu_seconds()).map(|(a, b)| b - a);
    let summary = montecarlo_report::summarise(&study, &results);
    let written = montecarlo_report::write(&out, &summary, &results).unwrap_or_else(|e| fail(e, 1));
    say!("{}", montecarlo_report::table(&summary));
    let per_run = |seconds: f64| seconds * 1e3 / runs.max(1) as f64;
    let cpu = cpu.map_or(String::new(), |c| format!(", {:.0} ms CPU per run", per_run(c)));
    eprintln!(
        "cosim montecarlo: {runs} runs in {elapsed:.1} s on {threads} threads ({:.0} ms per run and thread{cpu}); wrote {} files in {}",
        per_run(elapsed) * threads.min(runs.max(1)) as f64,
        written.len(),
        out.display()
    );
    std::process::exit(0);
}

/// Run `k` alone, as the study ran it, with its CSV, plot and summary.
fn rerun(study: &Study, fmus: &Fmus, k: usize, out: &std::path::Path) -> ! {
    let params = study.params(k);
    let one = single_run_scenario(study.scenario, &params);
    std::fs::create_dir_all(out).unwrap_or_else(|e| fail(format!("cannot create {}: {e}", out.display()), 1));
    let runs = runner::run_trajectory(fmus, &one, out, None, true).unwrap_or_else(|e| fail(e, 1));
    say!("run {k} of {} with seed {}:", study.scenario.name, study.seed);
    for (label, x) in &params.draws {
        say!("  {label} = {x}");
    }
    crate::print_table(&runs, &[]);
    let path = out.join(format!("montecarlo-{}-run-{k}.json", study.scenario.name));
    let json =
        serde_json::json!({"seed": study.seed, "params": params, "metrics": runs[0].metrics, "csv": runs[0].csv});
    std::fs::write(&path, serde_json::to_string_pretty(&json).expect("serialises"))
        .unwrap_or_else(|e| fail(format!("writing {}: {e}", path.display()), 1));
    eprintln!("cosim montecarlo: wrote run {k}'s CSV, SVG and {}", path.display());
    std::process::exit(0);
}
