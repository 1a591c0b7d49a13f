//! What a Monte Carlo study writes: the distribution of every metric (percentiles, the
//! worst run with what reruns it), a histogram per headline metric, the runs as CSV and a
//! summary JSON. Nothing here depends on the thread count or the clock: the same study
//! writes the same files.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::error::{Error, Result};
use crate::metrics::Metrics;
use crate::montecarlo::{RunParams, RunResult, Sample, Study};
use crate::svg;

/// A metric of [`Metrics`] as the study reports it.
pub struct MetricDef {
    pub name: &'static str,
    /// The unit of the JSON's values (the metric's own).
    pub unit: &'static str,
    /// The histogram's axis: its unit and the factor to it.
    pub plot_unit: &'static str,
    pub plot_scale: f64,
    /// Has a histogram.
    pub headline: bool,
    pub get: fn(&Metrics) -> Option<f64>,
}

/// Every metric of a run, the headline ones first.
pub const METRICS: [MetricDef; 9] = [
    MetricDef {
        name: "y_L_max_error",
        unit: "m",
        plot_unit: "mm",
        plot_scale: 1e3,
        headline: true,
        get: |m| Some(m.y_L_max_error),
    },
    MetricDef {
        name: "y_L_steady_error",
        unit: "m",
        plot_unit: "mm",
        plot_scale: 1e3,
        headline: true,
        get: |m| m.y_L_steady_error,
    },
    MetricDef {
        name: "phi_L_max_error_deg",
        unit: "deg",
        plot_unit: "deg",
        plot_scale: 1.0,
        headline: true,
        get: |m| Some(m.phi_L_max_error_deg),
    },
    MetricDef {
        name: "phi_L_steady_error_deg",
        unit: "deg",
        plot_unit: "deg",
        plot_scale: 1.0,
        headline: true,
        get: |m| m.phi_L_steady_error_deg,
    },
    MetricDef {
        name: "residual_sway_deg",
        unit: "deg",
        plot_unit: "deg",
        plot_scale: 1.0,
        headline: false,
        get: |m| m.residual_sway_deg,
    },
    MetricDef {
        name: "y_L_settling",
        unit: "1",
        plot_unit: "1",
        plot_scale: 1.0,
        headline: false,
        get: |m| m.y_L_settling,
    },
    MetricDef {
        name: "phi_L_settling",
        unit: "1",
        plot_unit: "1",
        plot_scale: 1.0,
        headline: false,
        get: |m| m.phi_L_settling,
    },
    MetricDef {
        name: "tau_MT_peak",
        unit: "N.m",
        plot_unit: "N.m",
        plot_scale: 1.0,
        headline: false,
        get: |m| Some(m.tau_MT_peak),
    },
    MetricDef {
        name: "tau_MC_peak",
        unit: "N.m",
        plot_unit: "N.m",
        plot_scale: 1.0,
        headline: false,
        get: |m| Some(m.tau_MC_peak),
    },
];

/// The largest value of a metric and the run that has it.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Worst {
    pub value: f64,
    pub params: RunParams,
    /// The command line that reruns it alone (with its CSV and plot).
    pub rerun: String,
}

/// One metric over the runs that finished (and have it: a steady error needs a long hold).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Distribution {
    pub metric: &'static str,
    pub unit: &'static str,
    pub count: usize,
    pub mean: f64,
    pub p50: f64,
    pub p90: f64,
    pub p99: f64,
    pub max: f64,
    pub worst: Option<Worst>,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Failure {
    pub index: usize,
    pub error: String,
    pub rerun: String,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Summary {
    pub scenario: String,
    pub description: String,
    pub seed: u64,
    pub runs: usize,
    pub samples: Vec<Sample>,
    pub distributions: Vec<Distribution>,
    /// Runs that stopped (an FMU refused or failed a call): not in the distributions.
    pub failed: Vec<Failure>,
}

/// The nearest-rank percentile of sorted values (p in (0, 100]).
pub fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let rank = (p / 100.0 * sorted.len() as f64).ceil() as usize;
    sorted[rank.clamp(1, sorted.len()) - 1]
}

/// The values of one metric over the finished runs, with their run's position in `results`.
fn values(results: &[RunResult], def: &MetricDef) -> Vec<(f64, usize)> {
    results.iter().enumerate().filter_map(|(i, r)| r.outcome.as_ref().ok().and_then(def.get).map(|v| (v, i))).collect()
}

pub fn summarise(study: &Study, results: &[RunResult]) -> Summary {
    let distributions = METRICS
        .iter()
        .map(|def| {
            let vals = values(results, def);
            let mut sorted: Vec<f64> = vals.iter().map(|v| v.0).collect();
            sorted.sort_by(f64::total_cmp);
            // The first run of the largest value: ties go to the lowest index, whatever the
            // order the runs finished in.
            let worst = vals.iter().copied().reduce(|a, b| if b.0.total_cmp(&a.0).is_gt() { b } else { a });
            Distribution {
                metric: def.name,
                unit: def.unit,
                count: sorted.len(),
                mean: sorted.iter().sum::<f64>() / sorted.len() as f64,
                p50: percentile(&sorted, 50.0),
                p90: percentile(&sorted, 90.0),
                p99: percentile(&sorted, 99.0),
                max: sorted.last().copied().unwrap_or(f64::NAN),
                worst: worst.map(|(value, i)| Worst {
                    value,
                    params: results[i].params.clone(),
                    rerun: study.rerun_command(results[i].params.index),
                }),
            }
        })
        .collect();
    let failed = results
        .iter()
        .filter_map(|r| {
            r.outcome.as_ref().err().map(|e| Failure {
                index: r.params.index,
                error: e.clone(),
                rerun: study.rerun_command(r.params.index),
            })
        })
        .collect();
    Summary {
        scenario: study.scenario.name.clone(),
        description: study.scenario.description.clone(),
        seed: study.seed,
        runs: results.len(),
        samples: study.spec.sample.clone(),
        distributions,
        failed,
    }
}

/// A histogram of one metric: the counts as a step outline, the percentiles as vertical lines.
pub fn histogram_svg(summary: &Summary, results: &[RunResult], def: &MetricDef) -> String {
    const BINS: usize = 40;
    let k = def.plot_scale;
    let vals: Vec<f64> = values(results, def).into_iter().map(|v| v.0 * k).collect();
    let d = summary.distributions.iter().find(|d| d.metric == def.name).expect("every metric has a distribution");
    let (lo, hi) = vals.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    let (lo, hi) = if vals.is_empty() {
        (0.0, 1.0)
    } else {
        let lo = lo.min(0.0);
        (lo, if hi > lo { hi } else { lo + 1e-9_f64.max(lo.abs() * 1e-6) })
    };
    let width = (hi - lo) / BINS as f64;
    let mut counts = [0usize; BINS];
    for v in &vals {
        counts[(((v - lo) / width) as usize).min(BINS - 1)] += 1;
    }
    let (mut x, mut y) = (vec![lo], vec![0.0]);
    for (i, &c) in counts.iter().enumerate() {
        let (a, b) = (lo + i as f64 * width, lo + (i + 1) as f64 * width);
        x.extend([a, b]);
        y.extend([c as f64, c as f64]);
    }
    x.push(hi);
    y.push(0.0);
    let top = counts.iter().copied().max().unwrap_or(0) as f64;
    let marks: Vec<(String, [f64; 2], &str)> =
        [("p50", d.p50, "#2ca02c"), ("p90", d.p90, "#ff7f0e"), ("p99", d.p99, "#d62728")]
            .into_iter()
            .filter(|(_, v, _)| v.is_finite())
            .map(|(name, v, color)| (format!("{name} = {:.4} {}", v * k, def.plot_unit), [v * k, v * k], color))
            .collect();
    let ys = [0.0, top];
    let mut series = vec![svg::Series { label: "runs per bin", x: &x, y: &y, color: "#1f77b4", dash: "" }];
    for (label, xs, color) in &marks {
        series.push(svg::Series { label, x: xs, y: &ys, color, dash: "6,3" });
    }
    let worst = d.worst.as_ref().map_or(String::new(), |w| {
        format!("; worst {:.4} {} in run {} ({})", w.value * k, def.plot_unit, w.params.index, w.rerun)
    });
    let title = format!(
        "{}: {} over {} of {} Monte Carlo runs (seed {}){worst}",
        summary.scenario, def.name, d.count, summary.runs, summary.seed
    );
    let x_label = format!("{} ({})", def.name, def.plot_unit);
    svg::render(
        &title,
        1,
        &[svg::Panel {
            title: format!("distribution, {BINS} bins"),
            x_label: &x_label,
            y_label: "runs",
            series,
            levels: Vec::new(),
        }],
    )
}

/// Each run's draws and metrics, one line per run.
pub fn runs_csv(summary: &Summary, results: &[RunResult]) -> String {
    let mut s = String::from("run");
    for sample in &summary.samples {
        let _ = write!(s, ",{}", sample.label());
    }
    for def in &METRICS {
        let _ = write!(s, ",{} [{}]", def.name, def.unit);
    }
    s.push_str(",error\n");
    for r in results {
        let _ = write!(s, "{}", r.params.index);
        for (_, x) in &r.params.draws {
            let _ = write!(s, ",{x:.9e}");
        }
        for def in &METRICS {
            match r.outcome.as_ref().ok().and_then(def.get) {
                Some(v) => {
                    let _ = write!(s, ",{v:.9e}");
                }
                None => s.push(','),
            }
        }
        let error = r.outcome.as_ref().err().map_or(String::new(), |e| format!("\"{}\"", e.replace('"', "'")));
        let _ = writeln!(s, ",{error}");
    }
    s
}

/// Writes `montecarlo-<scenario>.json`, `-runs.csv` and one `-<metric>.svg` per headline
/// metric into `out`; returns the paths.
pub fn write(out: &Path, summary: &Summary, results: &[RunResult]) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(out).map_err(Error::io(format!("cannot create {}", out.display())))?;
    let stem = format!("montecarlo-{}", summary.scenario);
    let mut files = vec![
        (format!("{stem}.json"), serde_json::to_string_pretty(summary).expect("a summary serialises")),
        (format!("{stem}-runs.csv"), runs_csv(summary, results)),
    ];
    for def in METRICS.iter().filter(|d| d.headline) {
        files.push((format!("{stem}-{}.svg", def.name), histogram_svg(summary, results, def)));
    }
    let mut written = Vec::new();
    for (name, text) in files {
        let path = out.join(name);
        std::fs::write(&path, text).map_err(Error::io(format!("writing {}", path.display())))?;
        written.push(path);
    }
    Ok(written)
}

/// The distributions as a table on stdout's terms (metric, count, percentiles, worst run).
pub fn table(summary: &Summary) -> String {
    let mut s = format!(
        "{:<30} {:>6} {:>11} {:>11} {:>11} {:>11} {:>11}  worst run\n",
        "metric", "runs", "mean", "p50", "p90", "p99", "max"
    );
    for d in &summary.distributions {
        let worst = d.worst.as_ref().map_or("-".to_string(), |w| format!("{} ({})", w.params.index, w.rerun));
        let _ = writeln!(
            s,
            "{:<30} {:>6} {:>11.4e} {:>11.4e} {:>11.4e} {:>11.4e} {:>11.4e}  {worst}",
            format!("{} ({})", d.metric, d.unit),
            d.count,
            d.mean,
            d.p50,
            d.p90,
            d.p99,
            d.max
        );
    }
    if !summary.failed.is_empty() {
        let _ = writeln!(s, "{} of {} runs stopped:", summary.failed.len(), summary.runs);
        for f in summary.failed.iter().take(10) {
            let _ = writeln!(s, "  run {}: {} ({})", f.index, f.error, f.rerun);
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank_percentiles() {
        let v: Vec<f64> = (1..=200).map(f64::from).collect();
        assert_eq!(percentile(&v, 50.0), 100.0);
        assert_eq!(percentile(&v, 90.0), 180.0);
        assert_eq!(percentile(&v, 99.0), 198.0);
        assert_eq!(percentile(&v, 100.0), 200.0);
        assert_eq!(percentile(&[3.0], 1.0), 3.0);
        assert!(percentile(&[], 50.0).is_nan());
    }
}
