//! `cosim montecarlo` end to end, on the packaged FMUs (./package.sh builds dist/): the
//! study's files do not depend on the thread count, the worst run's command reruns it to the
//! same metrics bit for bit, another seed draws other plants; and `cosim --list` into a
//! closed pipe stops quietly.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use runner::cosim::Fmus;
use runner::montecarlo::Study;
use runner::montecarlo_report;
use runner::scenario::{self, Scenario};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn dist() -> PathBuf {
    let d = root().join("dist");
    assert!(d.join("CranePlant.fmu").exists(), "dist/CranePlant.fmu is missing: run ./package.sh --fmus first");
    d
}

/// A scenario folder with a 4 s move under drawn friction, inertia, mass error and delay
/// (short, so that the study runs in seconds; the metrics still differ from run to run).
fn scenario_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("runner-mc-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("variants")).unwrap();
    std::fs::copy(root().join("scenarios/variants/mismatch.toml"), dir.join("variants/mismatch.toml")).unwrap();
    std::fs::write(
        dir.join("short.toml"),
        r#"name = "short"
description = "1 m move under drawn mismatch"
duration = 4.0
[plant]
m_L = 930.0
l_R0 = 4.85
[[targets]]
t = 0.5
y_L = 1.0
[montecarlo]
runs = 3
[[montecarlo.sample]]
names = ["F_coulomb_T", "F_static_T"]
scale = "factor"
dist = "uniform"
min = 0.5
max = 2.0
[[montecarlo.sample]]
names = ["J_Lx"]
scale = "factor"
dist = "normal"
mean = 1.0
sd = 0.05
min = 0.85
max = 1.15
[[montecarlo.sample]]
names = ["m_L_meas_error"]
dist = "uniform"
min = -0.05
max = 0.05
[[montecarlo.sample]]
names = ["torque_delay_steps"]
dist = "integer"
min = 0
max = 4
"#,
    )
    .unwrap();
    dir
}

fn cosim(args: &[&str]) -> std::process::Output {
    let out = Command::new(env!("CARGO_BIN_EXE_cosim")).args(args).output().unwrap();
    assert!(out.status.success(), "cosim {args:?}: {}", String::from_utf8_lossy(&out.stderr));
    out
}

fn study(dir: &Path, out: &Path, runs: &str, threads: &str, seed: &str) -> serde_json::Value {
    let (d, s, o) = (dist(), dir.to_str().unwrap().to_string(), out.to_str().unwrap().to_string());
    cosim(&[
        "montecarlo",
        "short",
        "--runs",
        runs,
        "--threads",
        threads,
        "--seed",
        seed,
        "--dist",
        d.to_str().unwrap(),
        "--scenarios",
        &s,
        "--out",
        &o,
    ]);
    serde_json::from_str(&std::fs::read_to_string(out.join("montecarlo-short.json")).unwrap()).unwrap()
}

#[test]
fn a_study_is_the_same_on_any_thread_count_and_its_worst_run_reruns_alone() {
    let dir = scenario_dir("cli");
    let (one, two) = (dir.join("one"), dir.join("two"));
    let a = study(&dir, &one, "6", "1", "5");
    let b = study(&dir, &two, "6", "2", "5");
    for file in ["montecarlo-short.json", "montecarlo-short-runs.csv", "montecarlo-short-y_L_max_error.svg"] {
        let (x, y) = (std::fs::read(one.join(file)).unwrap(), std::fs::read(two.join(file)).unwrap());
        assert!(x == y, "{file} differs between 1 and 2 threads");
    }
    assert_eq!(a, b);
    assert_eq!(a["runs"], 6);
    assert!(a["failed"].as_array().unwrap().is_empty(), "no run stopped: {}", a["failed"]);
    let dists = a["distributions"].as_array().unwrap();
    let y = dists.iter().find(|d| d["metric"] == "y_L_max_error").unwrap();
    let (p50, max) = (y["p50"].as_f64().unwrap(), y["max"].as_f64().unwrap());
    assert!(p50 < max, "the drawn plants differ in their error: p50 {p50}, max {max}");
    // The worst run's command, as printed, with this test's folders.
    let worst = &y["worst"];
    assert_eq!(worst["value"].as_f64().unwrap(), max);
    let command = worst["rerun"].as_str().unwrap();
    let index = worst["params"]["index"].as_u64().unwrap();
    assert_eq!(command, format!("cosim montecarlo short --seed 5 --run {index}"));
    let rerun_out = dir.join("rerun");
    let (d, s) = (dist(), dir.to_str().unwrap().to_string());
    let mut args: Vec<&str> = command.split(' ').skip(1).collect();
    let ro = rerun_out.to_str().unwrap().to_string();
    args.extend(["--dist", d.to_str().unwrap(), "--scenarios", &s, "--out", &ro]);
    cosim(&args);
    let alone: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(rerun_out.join(format!("montecarlo-short-run-{index}.json"))).unwrap(),
    )
    .unwrap();
    assert_eq!(alone["metrics"]["y_L_max_error"].as_f64().unwrap(), max, "the rerun's error is the study's worst");
    assert_eq!(alone["params"], worst["params"]);
    assert!(rerun_out.join(format!("short-run-{index}-nominal.csv")).exists(), "the rerun writes its trace");
    // Another seed draws other plants.
    let c = study(&dir, &dir.join("three"), "6", "2", "6");
    assert_ne!(a["distributions"], c["distributions"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn every_run_of_a_study_is_the_run_alone() {
    let dir = scenario_dir("lib");
    let fmus = Fmus::load(&dist(), &dir).unwrap();
    let s: Scenario = scenario::find(&dir, "short").unwrap();
    let study = Study::new(&fmus, &s, 11).unwrap();
    let results = study.run(4, 2, &|_, _| {});
    assert_eq!(results.iter().map(|r| r.params.index).collect::<Vec<_>>(), [0, 1, 2, 3]);
    for r in &results {
        assert_eq!(r.params, study.params(r.params.index), "the draws follow from (seed, index)");
        let alone = runner::montecarlo::single_run_scenario(&s, &r.params);
        let ran = runner::run_trajectory(&fmus, &alone, &dir, None, false).unwrap();
        assert_eq!(&ran[0].metrics, r.outcome.as_ref().unwrap(), "run {}", r.params.index);
    }
    let delays: Vec<Option<usize>> = results.iter().map(|r| r.params.torque_delay_steps).collect();
    assert!(delays.iter().all(|d| d.is_some_and(|d| d <= 4)), "{delays:?}");
    let summary = montecarlo_report::summarise(&study, &results);
    let y = &summary.distributions[0];
    let largest = results.iter().map(|r| r.outcome.as_ref().unwrap().y_L_max_error).fold(0.0, f64::max);
    assert_eq!((y.metric, y.max, y.count), ("y_L_max_error", largest, 4));
    assert_eq!(y.worst.as_ref().unwrap().value, largest);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_malformed_table_is_refused_before_any_run() {
    let dir = scenario_dir("bad");
    let fmus = Fmus::load(&dist(), &dir).unwrap();
    let mut s = scenario::find(&dir, "short").unwrap();
    s.montecarlo.as_mut().unwrap().sample[0].names[0] = "F_coulomb_X".into();
    let e = Study::new(&fmus, &s, 1).err().expect("an unknown plant variable is refused");
    assert!(e.to_string().contains("no variable F_coulomb_X"), "{e}");
    s.montecarlo.as_mut().unwrap().sample[0].names[0] = "J_Lx".into();
    let e = Study::new(&fmus, &s, 1).err().expect("a variable drawn twice is refused");
    assert!(e.to_string().contains("drawn twice"), "{e}");
    s.montecarlo = None;
    assert!(Study::new(&fmus, &s, 1).is_err(), "a scenario without [montecarlo]");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn cosim_stops_quietly_when_its_reader_goes_away() {
    for _ in 0..5 {
        let mut child = Command::new(env!("CARGO_BIN_EXE_cosim"))
            .arg("--list")
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take()); // the reader closes before cosim writes
        let out = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success() && !stderr.contains("panicked"), "{:?}: {stderr}", out.status);
    }
}
