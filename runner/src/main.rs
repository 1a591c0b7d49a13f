//! `cosim`: co-simulates the packaged CranePlant and CraneController FMUs.
//!
//! ```text
//! cosim [SCENARIO ...] [--out DIR] [--dist DIR] [--scenarios DIR] [--master jacobi] [--strict]
//!       (default: fig8; Gauss-Seidel master; `envelope` names every envelope-* scenario)
//! cosim --list
//! cosim --osp FILE      writes the libcosim (OSP) system structure of the coupling
//! cosim --ssp FILE [SCENARIO]  writes the SSP 1.0 archive of the coupled system (SCENARIO's parameters, fig8)
//! cosim --help          usage on stdout, exit status 0 (a usage error: stderr, 2)
//! cosim montecarlo SCENARIO [--runs N] [--seed S] [--threads T] [--run K] [--out DIR]
//! ```

use std::io::{IsTerminal, Write};
use std::path::PathBuf;

/// println! that stops quietly when stdout is closed (`cosim --list | head`): a command-line
/// tool's reader may go away; another write error is reported.
macro_rules! say {
    ($($t:tt)*) => {
        if let Err(e) = writeln!(std::io::stdout(), $($t)*) {
            if e.kind() != std::io::ErrorKind::BrokenPipe {
                eprintln!("cosim: writing to stdout: {e}");
                std::process::exit(1);
            }
            std::process::exit(0);
        }
    };
}

mod montecarlo_cli;

use runner::scenario::{self, Scenario};
use runner::RunSummary;

struct Args {
    scenarios: Vec<String>,
    out: PathBuf,
    dist: PathBuf,
    scenario_dir: PathBuf,
    list: bool,
    osp: Option<PathBuf>,
    ssp: Option<PathBuf>,
    master: runner::cosim::Master,
    strict: bool,
    /// The FMI version of the pair: 2 (dist/), or 3 (the FMI 3.0 archives in dist/fmi3/).
    fmi: u8,
}

const USAGE: &str = "\
usage: cosim [SCENARIO ...] [--out DIR] [--dist DIR] [--scenarios DIR] [--master gauss-seidel|jacobi] [--fmi 2|3|3se] [--strict]
       cosim --list
       cosim --osp FILE
       cosim --ssp FILE [SCENARIO] [--scenarios DIR]
       cosim --help
       cosim montecarlo SCENARIO [--runs N] [--seed S] [--threads T] [--run K] [--out DIR]
                        [--dist DIR] [--scenarios DIR]

Co-simulates dist/CranePlant.fmu and dist/CraneController.fmu (build them with ./package.sh).
  SCENARIO          a scenario of --scenarios (default: fig8; see --list); `envelope` runs
                    every envelope-* scenario (operating-envelope cases with [expect] checks)
  --out DIR         CSV, SVG plot per run and summary.json (default: out)
  --dist DIR        where the FMUs are (default: the workspace's dist/)
  --scenarios DIR   scenario files (default: the workspace's scenarios/)
  --master M        gauss-seidel (default: controller, then plant in each step) or jacobi
                    (both from the other's previous outputs, as libcosim)
  --fmi 2|3|3se     the FMI version of the pair: 2 (default) or 3, the FMI 3.0 archives in
                    DIST/fmi3/ (same models, same numbers); 3se runs the controller under
                    Scheduled Execution with the runner as its scheduler (one tick per step)
  --strict          exit status 1 if an [expect] check fails or an envelope run errs
                    (without it, the PASS/FAIL table and summary.json report them)
  --list            lists the scenarios
  --osp FILE        writes the libcosim (OSP) system structure of the coupling
  --ssp FILE        writes the SSP 1.0 archive of the coupled system with the parameters of
                    SCENARIO (default fig8); a hoisting one (hoist-work-cycle of
                    scenarios/hoist) also wires the hoist's torque and rope speed
  -h, --help        prints this help

cosim montecarlo runs the scenario's closed loop over plants drawn from its [montecarlo]
table (metrics only, on every core) and writes montecarlo-SCENARIO.json (percentiles, the
worst run of each metric and the command that reruns it), -runs.csv and a histogram SVG per
headline metric into --out.
  --runs N          number of runs (default: the table's `runs`)
  --seed S          the study's seed (default 1); run K's draws follow from (S, K) alone
  --threads T       worker threads (default: the cores); the results do not depend on it
  --run K           reruns run K alone, with its CSV and plot";

/// A usage error: the usage on stderr, exit status 2.
fn usage() -> ! {
    eprintln!("{USAGE}");
    std::process::exit(2);
}

fn parse() -> Args {
    if std::env::args().nth(1).as_deref() == Some("montecarlo") {
        montecarlo_cli::main(std::env::args().skip(2).collect());
    }
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut a = Args {
        scenarios: Vec::new(),
        out: PathBuf::from("out"),
        dist: root.join("dist"),
        scenario_dir: root.join("scenarios"),
        list: false,
        osp: None,
        ssp: None,
        master: Default::default(),
        strict: false,
        fmi: 2,
    };
    let mut it = std::env::args().skip(1);
    while let Some(arg) = it.next() {
        match arg.as_str() {
            "--out" => a.out = it.next().map(PathBuf::from).unwrap_or_else(|| usage()),
            "--dist" => a.dist = it.next().map(PathBuf::from).unwrap_or_else(|| usage()),
            "--scenarios" => a.scenario_dir = it.next().map(PathBuf::from).unwrap_or_else(|| usage()),
            "--list" => a.list = true,
            "--strict" => a.strict = true,
            "--osp" => a.osp = Some(it.next().map(PathBuf::from).unwrap_or_else(|| usage())),
            "--ssp" => a.ssp = Some(it.next().map(PathBuf::from).unwrap_or_else(|| usage())),
            "--fmi" => {
                a.fmi = match it.next().as_deref() {
                    Some("2") => 2,
                    Some("3") => 3,
                    Some("3se") => {
                        runner::fmi3::act_as_scheduler(true);
                        3
                    }
                    _ => usage(),
                }
            }
            "--master" => {
                a.master = match it.next().as_deref() {
                    Some("gauss-seidel") => runner::cosim::Master::GaussSeidel,
                    Some("jacobi") => runner::cosim::Master::Jacobi,
                    _ => usage(),
                }
            }
            "-h" | "--help" => {
                say!("{USAGE}");
                std::process::exit(0);
            }
            s if s.starts_with('-') => {
                eprintln!("cosim: unknown option {s}");
                usage()
            }
            s => a.scenarios.push(s.to_string()),
        }
    }
    if a.fmi == 3 {
        a.dist = a.dist.join("fmi3");
    }
    if a.scenarios.is_empty() {
        a.scenarios.push("fig8".into());
    }
    a
}

fn fmt_opt(x: Option<f64>, scale: f64, digits: usize) -> String {
    x.map_or("-".into(), |v| format!("{:.*}", digits, v * scale))
}

fn print_table(runs: &[RunSummary], scenarios: &[Scenario]) {
    say!(
        "{:<34} {:>9} {:>9} {:>9} {:>9} {:>8} {:>8} {:>8} {:>7} {:>7}",
        "run",
        "yL max",
        "yL ss",
        "phiL max",
        "phiL ss",
        "tauT pk",
        "tauC pk",
        "sway",
        "settl y",
        "settl p"
    );
    say!(
        "{:<34} {:>9} {:>9} {:>9} {:>9} {:>8} {:>8} {:>8} {:>7} {:>7}",
        "",
        "(mm)",
        "(mm)",
        "(deg)",
        "(deg)",
        "(N.m)",
        "(N.m)",
        "(deg)",
        "",
        ""
    );
    // "-": the run has no hold of 60 s, hence no steady state.
    let opt = |x: Option<f64>, scale: f64, digits: usize| fmt_opt(x, scale, digits);
    for r in runs {
        let m = &r.metrics;
        let mut label = format!("{}{}{} {}", r.scenario, if r.case.is_empty() { "" } else { "/" }, r.case, r.variant);
        if let (Some(ml), Some(l)) = (r.m_L, r.l_R0) {
            label = format!("{label} m={ml:.0} l={l:.1}");
        }
        say!(
            "{:<34} {:>9.3} {:>9} {:>9.4} {:>9} {:>8.2} {:>8.2} {:>8} {:>7} {:>7}",
            label,
            m.y_L_max_error * 1e3,
            opt(m.y_L_steady_error, 1e3, 3),
            m.phi_L_max_error_deg,
            opt(m.phi_L_steady_error_deg, 1.0, 4),
            m.tau_MT_peak,
            m.tau_MC_peak,
            opt(m.residual_sway_deg, 1.0, 4),
            opt(m.y_L_settling, 1.0, 2),
            opt(m.phi_L_settling, 1.0, 2),
        );
    }
    for s in scenarios {
        let p = &s.paper;
        if p.y_L_max_error_m.is_some() || p.phi_L_max_error_deg.is_some() || p.phi_L_steady_error_deg.is_some() {
            say!(
                "{:<34} {:>9} {:>9} {:>9} {:>9}   {}",
                format!("{} paper (real crane)", s.name),
                fmt_opt(p.y_L_max_error_m, 1e3, 0),
                fmt_opt(p.y_L_steady_error_m, 1e3, 0),
                fmt_opt(p.phi_L_max_error_deg, 1.0, 1),
                fmt_opt(p.phi_L_steady_error_deg, 1.0, 1),
                p.note.as_deref().unwrap_or("")
            );
        }
    }
    let find = |name: &str| runs.iter().find(|r| r.scenario == name && r.variant == "mismatch");
    if let (Some(f7), Some(f8)) = (find("fig7"), find("fig8")) {
        say!(
            "phi_L max error fig7 / fig8 (mismatch): {:.1} (paper: about 4)",
            f7.metrics.phi_L_max_error_deg / f8.metrics.phi_L_max_error_deg
        );
    }
}

fn main() {
    let args = parse();
    if let Some(path) = &args.osp {
        if let Err(e) = std::fs::write(path, runner::cosim::osp_system_structure(1e-3)) {
            eprintln!("cosim: writing {}: {e}", path.display());
            std::process::exit(1);
        }
        return;
    }
    if let Some(path) = &args.ssp {
        // The SSP's parameter sets are the ones of the scenario (fig8) and its mismatch variant.
        let name = args.scenarios.first().map_or("fig8", String::as_str);
        let written = scenario::find(&args.scenario_dir, name).and_then(|s| {
            let fmus = runner::cosim::Fmus::load(&args.dist, &args.scenario_dir)?;
            runner::ssp::write_ssp(&fmus, &s, &args.dist, path)
        });
        if let Err(e) = written {
            eprintln!("cosim: {e}");
            std::process::exit(1);
        }
        return;
    }
    let available = match scenario::available(&args.scenario_dir) {
        Ok(a) => a,
        Err(e) => {
            eprintln!("cosim: {e}");
            std::process::exit(1);
        }
    };
    if args.list {
        for (name, path) in &available {
            match scenario::load(path) {
                Ok(s) => say!("{name:<20} {}", s.description),
                Err(e) => say!("{name:<20} INVALID: {e}"),
            }
        }
        return;
    }
    let mut names = Vec::new();
    for name in &args.scenarios {
        if name == "envelope" {
            names.extend(available.keys().filter(|n| n.starts_with(scenario::ENVELOPE_PREFIX)).cloned());
        } else {
            names.push(name.clone());
        }
    }
    let mut loaded = Vec::new();
    for name in &names {
        match scenario::find(&args.scenario_dir, name) {
            Ok(s) => loaded.push(s),
            Err(e) => {
                eprintln!("cosim: {e}");
                std::process::exit(2);
            }
        }
    }
    let tty = std::io::stderr().is_terminal();
    // `usize::is_multiple_of` needs Rust 1.87; the workspace declares rust-version 1.85.
    #[allow(clippy::manual_is_multiple_of)]
    let progress = move |done: usize, total: usize| {
        if tty {
            eprint!("\rsweep: {done}/{total} operating points");
            if done == total {
                eprintln!();
            }
        } else if done == total || done % 5 == 0 {
            eprintln!("sweep: {done}/{total} operating points");
        }
    };
    let mut runs = Vec::new();
    // Envelope scenarios probe what may fail: one that errs is reported and the others run.
    let mut errored = Vec::new();
    for s in &loaded {
        eprintln!("cosim: running {} ({})", s.name, s.description);
        match runner::run_scenario(&args.dist, &args.scenario_dir, s, &args.out, args.master, &progress) {
            Ok(r) => runs.extend(r),
            Err(e) if s.expect.is_some() => {
                eprintln!("cosim: {}: FAIL: {e}", s.name);
                errored.push((s.name.clone(), e.to_string()));
            }
            Err(e) => {
                eprintln!("cosim: {e}");
                std::process::exit(1);
            }
        }
    }
    match runner::compare_feedforward(&args.out, &runs) {
        Ok(_) => {}
        Err(e) => {
            eprintln!("cosim: {e}");
            std::process::exit(1);
        }
    }
    print_table(&runs, &loaded);
    let failed = print_envelope(&runs, &errored);
    let summary = args.out.join("summary.json");
    let json = if errored.is_empty() {
        serde_json::to_string_pretty(&runs)
    } else {
        let errors: Vec<_> =
            errored.iter().map(|(s, e)| serde_json::json!({"scenario": s, "verdict": "FAIL", "error": e})).collect();
        serde_json::to_string_pretty(&serde_json::json!({"runs": runs, "errors": errors}))
    }
    .expect("summaries serialise");
    if let Err(e) = std::fs::write(&summary, json) {
        eprintln!("cosim: writing {}: {e}", summary.display());
        std::process::exit(1);
    }
    eprintln!("cosim: wrote CSV and SVG per run and {} in {}", summary.display(), args.out.display());
    if failed && args.strict {
        std::process::exit(1);
    }
}

/// The envelope quantities and the `[expect]` verdict of every run that has them, then each
/// failed check; returns whether anything failed.
fn print_envelope(runs: &[RunSummary], errored: &[(String, String)]) -> bool {
    let checked: Vec<&RunSummary> = runs.iter().filter(|r| r.envelope.is_some()).collect();
    if checked.is_empty() && errored.is_empty() {
        return false;
    }
    say!();
    say!(
        "{:<40} {:>8} {:>8} {:>8} {:>8} {:>9} {:>9} {:>8} {:>8} {:>8} {:>8} {:>8}  verdict",
        "envelope run",
        "stop",
        "contacts",
        "sat T",
        "sat C",
        "final yL",
        "final phi",
        "sway",
        "noise T",
        "noise C",
        "osc T",
        "osc C"
    );
    say!(
        "{:<40} {:>8} {:>8} {:>8} {:>8} {:>9} {:>9} {:>8} {:>8} {:>8} {:>8} {:>8}",
        "",
        "(s)",
        "",
        "(s)",
        "(s)",
        "(mm)",
        "(deg)",
        "(deg)",
        "(N.m)",
        "(N.m)",
        "(N.m)",
        "(N.m)"
    );
    let opt = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.3}"));
    for r in &checked {
        let e = r.envelope.as_ref().expect("filtered");
        let label = format!("{}{}{} {}", r.scenario, if r.case.is_empty() { "" } else { "/" }, r.case, r.variant);
        say!(
            "{:<40} {:>8} {:>8} {:>8} {:>8} {:>9.3} {:>9.4} {:>8.4} {:>8.3} {:>8.3} {:>8.3} {:>8.3}  {}",
            label,
            opt(e.end_stop_time),
            e.end_stop_contacts.map_or("-".into(), |c| c.to_string()),
            opt(e.saturation_T_longest),
            opt(e.saturation_C_longest),
            e.final_y_L_error_mm,
            e.final_phi_L_error_deg,
            e.sway_deg,
            e.torque_noise[0],
            e.torque_noise[1],
            e.torque_oscillation[0],
            e.torque_oscillation[1],
            r.verdict.unwrap_or("-")
        );
    }
    for r in &checked {
        for c in r.checks.iter().filter(|c| !c.pass) {
            say!("  FAIL {} {} {}: {} (measured {})", r.scenario, r.case, r.variant, c.what, c.measured);
        }
    }
    let mut missing: Vec<&String> = checked.iter().flat_map(|r| &r.missing_columns).collect();
    missing.sort();
    missing.dedup();
    for m in missing {
        say!("  note: column left out: {m}");
    }
    for (s, e) in errored {
        say!("  FAIL {s}: the run stopped: {e}");
    }
    !errored.is_empty() || checked.iter().any(|r| !r.passed())
}
