//! Co-simulation of the packaged FMUs: scenarios ([`scenario`]), the coupled run
//! ([`cosim`]), metrics ([`metrics`]), plots ([`svg`]) and the reports written per run.
// Field names follow the paper's symbols (m_L, l_R0, y_L, phi_L).
#![allow(non_snake_case)]

mod columns;
pub mod cosim;
pub mod error;
pub mod faults;
pub mod fmi2;
pub mod fmi3;
pub mod metrics;
pub mod metrics_hoist;
pub mod montecarlo;
pub mod montecarlo_report;
pub mod scenario;
pub mod sim;
pub mod ssp;
pub mod svg;
pub mod system;
mod xml;

use std::io::Write;
use std::path::{Path, PathBuf};

use serde::Serialize;

use cosim::{Fmus, OperatingPoint, Trace, COLUMNS};
pub use error::{Error, Result};
use metrics::Metrics;
use scenario::{Kind, Scenario, Variant};

/// One finished run.
#[derive(Clone, Debug, Serialize)]
pub struct RunSummary {
    pub scenario: String,
    pub case: String,
    pub variant: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub m_L: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub l_R0: Option<f64>,
    pub metrics: Metrics,
    pub csv: Option<PathBuf>,
    pub plot: Option<PathBuf>,
    /// The controller's torque limits (N.m), for the figures.
    #[serde(skip)]
    pub tau_max: [f64; 2],
    /// For a scenario with `[expect]`: the envelope quantities, the checks and the verdict.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub envelope: Option<metrics::Envelope>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub checks: Vec<metrics::Check>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub verdict: Option<&'static str>,
    /// Envelope columns the FMUs do not declare (left out of the trace).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub missing_columns: Vec<String>,
}

impl RunSummary {
    /// False if a check of its `[expect]` failed.
    pub fn passed(&self) -> bool {
        self.checks.iter().all(|c| c.pass)
    }
}

fn run_label(s: &Scenario, case: &str, v: Variant) -> String {
    if case.is_empty() {
        format!("{}-{}", s.name, v.name())
    } else {
        format!("{}-{}-{}", s.name, case, v.name())
    }
}

/// The unit of a trace column (SI; angles in rad), for the CSV header `name [unit]`.
pub fn column_unit(name: &str) -> &'static str {
    match name {
        "t" => "s",
        "y_L" | "y_L_ref" | "e_y" | "y_T" | "b_C" => "m",
        "phi_L" | "phi_L_ref" | "e_phi" | "phi_R" => "rad",
        "tau_MT" | "tau_MC" => "N.m",
        "F_FT_hat" | "F_FC_hat" => "N",
        "tau_MT_applied" | "tau_MC_applied" => "N.m",
        "planned_duration_y" | "planned_duration_phi" => "s",
        "l_R" | "z_L" | "l_R_ref" => "m",
        "tau_MH" => "N.m",
        "m_L" | "m_L_meas" => "kg",
        "F_R" => "N",
        _ => "1",
    }
}

/// The CSV header: every column as `name [unit]`.
pub fn csv_header() -> String {
    COLUMNS.iter().map(|c| format!("{c} [{}]", column_unit(c))).collect::<Vec<_>>().join(",")
}

/// The CSV: [`COLUMNS`], then the trace's extra (envelope) columns if it has any.
pub fn write_csv(path: &Path, trace: &Trace) -> std::io::Result<()> {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
    let mut header = csv_header();
    for c in &trace.extra_names {
        header.push_str(&format!(",{c} [{}]", column_unit(c)));
    }
    writeln!(f, "{header}")?;
    for (k, r) in trace.rows.iter().enumerate() {
        let extra = if trace.extra_names.is_empty() { &[][..] } else { trace.extra_row(k) };
        let line: Vec<String> = r.iter().chain(extra).map(|v| format!("{v:.9e}")).collect();
        writeln!(f, "{}", line.join(","))?;
    }
    f.flush()
}

/// Reads a CSV written by [`write_csv`] (for figures that compare runs of two scenarios).
pub fn read_csv(path: &Path) -> Result<Trace> {
    let text = std::fs::read_to_string(path).map_err(Error::io(format!("reading {}", path.display())))?;
    let mut lines = text.lines();
    let header = lines.next().unwrap_or("");
    let base = csv_header();
    let Some(rest) = header.strip_prefix(base.as_str()).filter(|r| r.is_empty() || r.starts_with(',')) else {
        return Err(Error::Trace(format!("{}: not a trace of this runner (header differs)", path.display())));
    };
    let extra_names: Vec<String> =
        rest.split(',').skip(1).map(|c| c.split_once(" [").map_or(c, |(name, _)| name).to_string()).collect();
    let width = COLUMNS.len() + extra_names.len();
    let mut rows = Vec::new();
    let mut extra = Vec::new();
    for (i, line) in lines.enumerate() {
        let mut row = [0.0; COLUMNS.len()];
        let mut n = 0;
        for (k, field) in line.split(',').enumerate() {
            if k >= width {
                return Err(Error::Trace(format!("{} line {}: too many fields", path.display(), i + 2)));
            }
            let v = field.parse().map_err(|e| Error::Trace(format!("{} line {}: {e}", path.display(), i + 2)))?;
            if k < COLUMNS.len() {
                row[k] = v;
            } else {
                extra.push(v);
            }
            n += 1;
        }
        if n != width {
            return Err(Error::Trace(format!("{} line {}: {n} fields, expected {width}", path.display(), i + 2)));
        }
        rows.push(row);
    }
    Ok(Trace { rows, extra_names, extra, missing: Vec::new(), notes: Vec::new() })
}

/// The torque limits a run's controller saturates at (N.m): the scenario's values, else
/// the FMU's defaults, read from an initialised instance.
pub fn torque_limits(fmus: &Fmus, s: &Scenario, case: Option<&scenario::Case>) -> Result<[f64; 2]> {
    let mut c = sim::Sim::new(&fmus.controller, "limits")?;
    let mut values = s.controller.clone();
    if let Some(case) = case {
        values.extend(case.controller.clone());
    }
    cosim::apply(&mut c, "controller", &values, &[])?;
    c.start()?;
    Ok([c.get("tau_MT_max"), c.get("tau_MC_max")])
}

const BLUE: &str = "#1f77b4";
const ORANGE: &str = "#ff7f0e";
const GREEN: &str = "#2ca02c";
const RED: &str = "#d62728";
const PURPLE: &str = "#9467bd";
const GREY: &str = "#777";
const PALETTE: [&str; 4] = [BLUE, RED, GREEN, PURPLE];
const TIME: &str = "time t (s)";

fn scaled(v: Vec<f64>, k: f64) -> Vec<f64> {
    v.into_iter().map(|x| x * k).collect()
}

fn deg(v: Vec<f64>) -> Vec<f64> {
    v.into_iter().map(f64::to_degrees).collect()
}

fn limits(tau_max: f64) -> Vec<svg::Level> {
    vec![
        svg::Level { y: tau_max, label: format!("+limit {tau_max} N.m") },
        svg::Level { y: -tau_max, label: format!("-limit {tau_max} N.m") },
    ]
}

/// One run: references and outputs, errors, the coordinates y_T, φ_R, b_C, the torques with
/// their limits and the observer estimates. Lengths in m or mm, angles in degrees.
pub fn plot_run(title: &str, trace: &Trace, tau_max: [f64; 2]) -> String {
    let t = trace.column("t");
    let (y, yr, yt, ey) =
        (trace.column("y_L"), trace.column("y_L_ref"), trace.column("y_T"), scaled(trace.column("e_y"), 1e3));
    let (p, pr, pphr, ep) = (
        deg(trace.column("phi_L")),
        deg(trace.column("phi_L_ref")),
        deg(trace.column("phi_R")),
        deg(trace.column("e_phi")),
    );
    let bc = scaled(trace.column("b_C"), 1e3);
    let (tt, tc) = (trace.column("tau_MT"), trace.column("tau_MC"));
    let (ft, fc) = (trace.column("F_FT_hat"), trace.column("F_FC_hat"));
    use svg::{Panel, Series};
    let line = |label, y, color, dash| Series { label, x: &t, y, color, dash };
    let panel = |title: &str, y_label, series| Panel {
        title: title.into(),
        x_label: TIME,
        y_label,
        series,
        levels: Vec::new(),
    };
    // An envelope run's flags, each lifted by 1.5 above the one before so that all show.
    const FLAGS: [(&str, &str); 5] = [
        ("end_stop_T", ORANGE),
        ("end_stop_C", BLUE),
        ("saturated_T", PURPLE),
        ("saturated_C", RED),
        ("target_limited", GREEN),
    ];
    let flags: Vec<(&str, &str, Vec<f64>)> = FLAGS
        .iter()
        .filter_map(|&(name, color)| trace.extra_column(name).map(|x| (name, color, x)))
        .enumerate()
        .map(|(i, (name, color, x))| (name, color, x.into_iter().map(|v| v + 1.5 * i as f64).collect()))
        .collect();
    // A hoisting run's rope length, load height and hoist torque.
    let hoist: Option<[Vec<f64>; 3]> =
        (|| Some([trace.extra_column("l_R")?, trace.extra_column("z_L")?, trace.extra_column("tau_MH")?]))();
    let hoist_panels: Vec<Panel> = hoist
        .as_ref()
        .map(|[l, z, tau]| {
            vec![
                panel("rope length", "l_R (m)", vec![line("l_R", l, BLUE, "")]),
                panel("load height (above the trolley's rope suspension)", "z_L (m)", vec![line("z_L", z, GREEN, "")]),
                panel("hoist motor torque (applied)", "tau_MH (N.m)", vec![line("tau_MH", tau, PURPLE, "")]),
            ]
        })
        .unwrap_or_default();
    let flag_panel = (!flags.is_empty()).then(|| {
        panel(
            "envelope flags (each 0/1, lifted by 1.5 per flag)",
            "flag",
            flags.iter().map(|(name, color, y)| line(name, y, color, "")).collect(),
        )
    });
    svg::render(
        title,
        2,
        &[
            panel(
                "load and trolley position",
                "position (m)",
                vec![
                    line("y_L,ref", &yr, GREY, "6,3"),
                    line("y_L", &y, BLUE, ""),
                    line("y_T (trolley)", &yt, ORANGE, ""),
                ],
            ),
            panel("load position error y_L - y_L,ref", "error (mm)", vec![line("y_L - y_L,ref", &ey, RED, "")]),
            panel(
                "load angle and rope angle",
                "angle (deg)",
                vec![
                    line("phi_L,ref", &pr, GREY, "6,3"),
                    line("phi_L", &p, GREEN, ""),
                    line("phi_R (rope)", &pphr, ORANGE, ""),
                ],
            ),
            panel("load angle error phi_L - phi_L,ref", "error (deg)", vec![line("phi_L - phi_L,ref", &ep, RED, "")]),
            Panel {
                levels: limits(tau_max[0]),
                ..panel("trolley motor torque", "tau_MT (N.m)", vec![line("tau_MT", &tt, PURPLE, "")])
            },
            Panel {
                levels: limits(tau_max[1]),
                ..panel("carriage motor torque", "tau_MC (N.m)", vec![line("tau_MC", &tc, ORANGE, "")])
            },
            panel("carriage displacement", "b_C (mm)", vec![line("b_C", &bc, BLUE, "")]),
            panel(
                "observer estimates of the friction",
                "force (N)",
                vec![line("F_FT,hat (trolley)", &ft, PURPLE, ""), line("F_FC,hat (carriage)", &fc, ORANGE, "")],
            ),
        ]
        .into_iter()
        .chain(hoist_panels)
        .chain(flag_panel)
        .collect::<Vec<_>>(),
    )
}

/// Several runs of one experiment in the same axes (observer on/off, nominal/mismatch,
/// central/decentralised): the references dashed (from the first run), each run in its own
/// colour, the torque limits dotted.
pub fn plot_comparison(title: &str, runs: &[(&str, &Trace)], tau_max: [f64; 2]) -> String {
    struct Data {
        t: Vec<f64>,
        cols: Vec<Vec<f64>>,
    }
    // Column and factor to the plotted unit (mm, deg).
    const DEG: f64 = 180.0 / std::f64::consts::PI;
    const SHOWN: [(&str, f64); 9] = [
        ("y_L", 1.0),
        ("e_y", 1e3),
        ("phi_L", DEG),
        ("e_phi", DEG),
        ("tau_MT", 1.0),
        ("tau_MC", 1.0),
        ("b_C", 1e3),
        ("F_FC_hat", 1.0),
        ("phi_R", DEG),
    ];
    let data: Vec<Data> = runs
        .iter()
        .map(|(_, tr)| Data { t: tr.column("t"), cols: SHOWN.iter().map(|&(c, k)| scaled(tr.column(c), k)).collect() })
        .collect();
    let (yr, pr) = (runs[0].1.column("y_L_ref"), deg(runs[0].1.column("phi_L_ref")));
    use svg::{Panel, Series};
    let of = |col: usize| -> Vec<Series> {
        runs.iter()
            .zip(&data)
            .enumerate()
            .map(|(i, ((label, _), d))| Series { label, x: &d.t, y: &d.cols[col], color: PALETTE[i % 4], dash: "" })
            .collect()
    };
    let mut ypos = vec![Series { label: "y_L,ref", x: &data[0].t, y: &yr, color: GREY, dash: "6,3" }];
    ypos.extend(of(0));
    let mut ang = vec![Series { label: "phi_L,ref", x: &data[0].t, y: &pr, color: GREY, dash: "6,3" }];
    ang.extend(of(2));
    let panel = |title: &str, y_label, series| Panel {
        title: title.into(),
        x_label: TIME,
        y_label,
        series,
        levels: Vec::new(),
    };
    svg::render(
        title,
        2,
        &[
            panel("load position y_L", "y_L (m)", ypos),
            panel("load position error y_L - y_L,ref", "error (mm)", of(1)),
            panel("load angle phi_L", "phi_L (deg)", ang),
            panel("load angle error phi_L - phi_L,ref", "error (deg)", of(3)),
            Panel { levels: limits(tau_max[0]), ..panel("trolley motor torque", "tau_MT (N.m)", of(4)) },
            Panel { levels: limits(tau_max[1]), ..panel("carriage motor torque", "tau_MC (N.m)", of(5)) },
            panel("carriage displacement b_C", "b_C (mm)", of(6)),
            panel("observer estimate of the carriage friction", "F_FC,hat (N)", of(7)),
            panel("rope angle phi_R", "phi_R (deg)", of(8)),
        ],
    )
}

/// Runs a trajectory scenario (every case and variant), writing CSV and SVG per run.
pub fn run_trajectory(
    fmus: &Fmus,
    s: &Scenario,
    out: &Path,
    op: Option<OperatingPoint>,
    files: bool,
) -> Result<Vec<RunSummary>> {
    run_trajectory_with(fmus, s, out, op, files, cosim::Master::GaussSeidel)
}

pub fn run_trajectory_with(
    fmus: &Fmus,
    s: &Scenario,
    out: &Path,
    op: Option<OperatingPoint>,
    files: bool,
    master: cosim::Master,
) -> Result<Vec<RunSummary>> {
    let default_case = [scenario::Case::default()];
    let cases: &[scenario::Case] = if s.cases.is_empty() { &default_case } else { &s.cases };
    let mut out_runs = Vec::new();
    // Traces kept for the comparison figures: (case index, variant, trace).
    let mut traces: Vec<(usize, Variant, Trace)> = Vec::new();
    let mut case_limits = Vec::new();
    for case in cases {
        let tau_max = if files { torque_limits(fmus, s, Some(case))? } else { [f64::NAN; 2] };
        case_limits.push(tau_max);
        for &v in &s.variants {
            let mut trace = Trace::default();
            let ran = cosim::run_into(fmus, s, Some(case), v, op, master, &mut trace)
                .map_err(|e| e.context(format!("scenario {}", s.name)));
            // An envelope run that stops (the load lost beyond the controller's range) is a
            // FAIL with its trace so far; any other scenario stops at the error.
            let stopped = match ran {
                Err(e) if s.expect.is_some() && !trace.rows.is_empty() => Some(e.to_string()),
                other => {
                    other?;
                    None
                }
            };
            let label = run_label(s, &case.name, v);
            for note in &trace.notes {
                eprintln!("note: {label}: {note}");
            }
            let (csv, plot) = if files {
                let csv = out.join(format!("{label}.csv"));
                write_csv(&csv, &trace).map_err(Error::io(format!("writing {}", csv.display())))?;
                let plot = out.join(format!("{label}.svg"));
                std::fs::write(&plot, plot_run(&format!("{label}: {}", s.description), &trace, tau_max))
                    .map_err(Error::io(format!("writing {}", plot.display())))?;
                (Some(csv), Some(plot))
            } else {
                (None, None)
            };
            let envelope = s.expect.as_ref().map(|x| metrics::envelope(&trace, s.step, x));
            let mut checks =
                s.expect.as_ref().zip(envelope.as_ref()).map(|(x, e)| metrics::check(e, x)).unwrap_or_default();
            if let Some(h) = s.expect.as_ref().and_then(|x| x.hoist.as_ref()) {
                checks.extend(metrics_hoist::checks(&trace, s.step, h));
            }
            if let Some(why) = &stopped {
                // The step that failed: the one after the last recorded row.
                let t_end = trace.rows.len() as f64 * s.step;
                checks.insert(
                    0,
                    metrics::Check {
                        what: format!("runs to {} s", s.duration),
                        measured: format!("stopped at t = {t_end:.3} s: {why}"),
                        pass: false,
                    },
                );
            }
            let verdict = envelope.as_ref().map(|_| if checks.iter().all(|c| c.pass) { "PASS" } else { "FAIL" });
            out_runs.push(RunSummary {
                scenario: s.name.clone(),
                case: case.name.clone(),
                variant: v.name().into(),
                m_L: op.map(|o| o.m_L),
                l_R0: op.map(|o| o.l_R0),
                metrics: metrics::compute(&trace, s.step),
                csv,
                plot,
                tau_max,
                envelope,
                checks,
                verdict,
                missing_columns: trace.missing.clone(),
            });
            if files {
                traces.push((case_limits.len() - 1, v, trace));
            }
        }
    }
    let write = |name: String, text: String| {
        std::fs::write(out.join(&name), text).map_err(Error::io(format!("writing {name}")))
    };
    // The cases of each variant in one figure (fig6: observer on and off, as the paper's Fig. 6).
    if cases.len() > 1 {
        for &v in &s.variants {
            let runs: Vec<(&str, &Trace)> =
                traces.iter().filter(|r| r.1 == v).map(|r| (cases[r.0].name.as_str(), &r.2)).collect();
            let names: Vec<&str> = runs.iter().map(|r| r.0).collect();
            let title = format!("{}, {} variant: {} — {}", s.name, v.name(), names.join(" vs "), s.description);
            write(format!("{}-{}-cases.svg", s.name, v.name()), plot_comparison(&title, &runs, case_limits[0]))?;
        }
    }
    // Nominal and mismatch of each case in one figure.
    if s.variants.len() > 1 {
        for (i, case) in cases.iter().enumerate() {
            let runs: Vec<(&str, &Trace)> = traces.iter().filter(|r| r.0 == i).map(|r| (r.1.name(), &r.2)).collect();
            let stem = if case.name.is_empty() { s.name.clone() } else { format!("{}-{}", s.name, case.name) };
            let title = format!(
                "{stem}: nominal plant vs mismatch (plant differs from the controller's model) — {}",
                s.description
            );
            write(format!("{stem}-variants.svg"), plot_comparison(&title, &runs, case_limits[i]))?;
        }
    }
    Ok(out_runs)
}

/// Central (fig8) against decentralised (fig7) feedforward in one figure per variant,
/// from the CSVs of both runs, when both scenarios ran into `out`.
pub fn compare_feedforward(out: &Path, runs: &[RunSummary]) -> Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    for variant in ["nominal", "mismatch"] {
        let find = |name: &str| {
            runs.iter().find(|r| r.scenario == name && r.case.is_empty() && r.variant == variant && r.csv.is_some())
        };
        let (Some(central), Some(decentral)) = (find("fig8"), find("fig7")) else { continue };
        let (a, b) = (read_csv(central.csv.as_ref().unwrap())?, read_csv(decentral.csv.as_ref().unwrap())?);
        let title = format!("central (fig8) vs decentralised (fig7) feedforward, {variant} variant: 2 m move, phi_L,ref = 0 (the paper's Figs. 7 and 8)");
        let path = out.join(format!("feedforward-{variant}.svg"));
        let svg = plot_comparison(&title, &[("central", &a), ("decentralised", &b)], central.tau_max);
        std::fs::write(&path, svg).map_err(Error::io(format!("writing {}", path.display())))?;
        written.push(path);
    }
    Ok(written)
}

/// The scheduled gains over the operating range (the paper's Fig. 3): k_b[1] and all gains over
/// m_L at the scenario's rope length, and k_y over l_R0 at its mass.
pub fn run_gains(fmus: &Fmus, s: &Scenario, out: &Path) -> Result<PathBuf> {
    let names: Vec<String> = (1..=4).map(|i| format!("k_y[{i}]")).chain((1..=4).map(|i| format!("k_b[{i}]"))).collect();
    let gains_at = |m_l: f64, l_r0: f64| -> Result<Vec<f64>> {
        let mut c = sim::Sim::new(&fmus.controller, "gains")?;
        cosim::apply(&mut c, "controller", &s.controller, &[])?;
        c.try_set("m_L", m_l)?;
        c.try_set("l_R0", l_r0)?;
        c.start()?;
        c.step(s.step)?;
        let refs: Vec<&str> = names.iter().map(String::as_str).collect();
        c.get_many(&refs)
    };
    let l_nominal = match s.plant.get("l_R0") {
        Some(scenario::Value::Real(x)) => *x,
        _ => crane_interface::ROPE_LENGTH.nominal,
    };
    let m_nominal = match s.plant.get("m_L") {
        Some(scenario::Value::Real(x)) => *x,
        _ => crane_interface::LOAD_MASS.nominal,
    };
    let masses: Vec<f64> = (0..=90).map(|i| 300.0 + 20.0 * i as f64).collect();
    let ropes: Vec<f64> = (0..=70).map(|i| 1.5 + 0.1 * i as f64).collect();
    let mut csv = String::from("sweep,m_L [kg],l_R0 [m],");
    let units = ["N/m", "N/m", "N.s/m", "N.s/m", "N/m", "N/rad", "N.s/m", "N.s/rad"];
    csv.push_str(&names.iter().zip(units).map(|(n, u)| format!("{n} [{u}]")).collect::<Vec<_>>().join(","));
    csv.push('\n');
    let mut kb1 = Vec::new();
    for &m in &masses {
        let g = gains_at(m, l_nominal)?;
        kb1.push(g[4]);
        csv.push_str(&format!(
            "m_L,{m},{l_nominal},{}\n",
            g.iter().map(|x| format!("{x:.9e}")).collect::<Vec<_>>().join(",")
        ));
    }
    let mut ky1 = Vec::new();
    let mut ky2 = Vec::new();
    for &l in &ropes {
        let g = gains_at(m_nominal, l)?;
        ky1.push(g[0]);
        ky2.push(g[1]);
        csv.push_str(&format!(
            "l_R0,{m_nominal},{l},{}\n",
            g.iter().map(|x| format!("{x:.9e}")).collect::<Vec<_>>().join(",")
        ));
    }
    let csv_path = out.join(format!("{}.csv", s.name));
    std::fs::write(&csv_path, csv).map_err(Error::io(format!("writing {}", csv_path.display())))?;
    use svg::{Panel, Series};
    let panel = |title: String, x_label, y_label, series| Panel { title, x_label, y_label, series, levels: Vec::new() };
    let plot = svg::render(
        &format!("{}: {}", s.name, s.description),
        1,
        &[
            panel(
                format!("k_b[1] (gain on b_C) over m_L, l_R0 = {l_nominal} m"),
                "load mass m_L (kg)",
                "k_b[1] (N/m)",
                vec![Series { label: "k_b[1]", x: &masses, y: &kb1, color: BLUE, dash: "" }],
            ),
            panel(
                format!("k_y[1] (gain on y_T) over l_R0, m_L = {m_nominal} kg"),
                "rope length l_R0 (m)",
                "k_y[1] (N/m)",
                vec![Series { label: "k_y[1]", x: &ropes, y: &ky1, color: GREEN, dash: "" }],
            ),
            panel(
                format!("k_y[2] (gain on y_L) over l_R0, m_L = {m_nominal} kg"),
                "rope length l_R0 (m)",
                "k_y[2] (N/m)",
                vec![Series { label: "k_y[2]", x: &ropes, y: &ky2, color: RED, dash: "" }],
            ),
        ],
    );
    let plot_path = out.join(format!("{}.svg", s.name));
    std::fs::write(&plot_path, plot).map_err(Error::io(format!("writing {}", plot_path.display())))?;
    Ok(plot_path)
}

/// The base scenario over the sweep grid, on all cores; `progress` is called after each
/// point with (done, total).
pub fn run_sweep(
    dist: &Path,
    scenarios: &Path,
    s: &Scenario,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<RunSummary>> {
    let base_name = s.base.as_deref().ok_or_else(|| Error::scenario("a sweep needs a base scenario"))?;
    let mut base = scenario::find(scenarios, base_name)?;
    base.variants = s.variants.clone();
    base.name = format!("{}:{}", s.name, base.name);
    let points: Vec<OperatingPoint> = s
        .sweep_m_L
        .iter()
        .flat_map(|&m| s.sweep_l_R0.iter().map(move |&l| OperatingPoint { m_L: m, l_R0: l }))
        .collect();
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).min(points.len()).max(1);
    let next = std::sync::atomic::AtomicUsize::new(0);
    let done = std::sync::atomic::AtomicUsize::new(0);
    let results = std::sync::Mutex::new(Vec::new());
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| {
                // Each worker imports its own copy of the FMUs.
                let fmus = match Fmus::load(dist, scenarios) {
                    Ok(f) => f,
                    Err(e) => {
                        results.lock().unwrap().push(Err(e));
                        return;
                    }
                };
                loop {
                    let i = next.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                    if i >= points.len() {
                        break;
                    }
                    let r = run_trajectory(&fmus, &base, Path::new(""), Some(points[i]), false);
                    results.lock().unwrap().push(r.map(|runs| (i, runs)));
                    progress(done.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1, points.len());
                }
            });
        }
    });
    let mut all: Vec<(usize, Vec<RunSummary>)> = Vec::new();
    for r in results.into_inner().unwrap() {
        all.push(r?);
    }
    all.sort_by_key(|(i, _)| *i);
    Ok(all.into_iter().flat_map(|(_, r)| r).collect())
}

/// Runs any scenario kind; returns the run summaries (empty for `gains`).
pub fn run_scenario(
    dist: &Path,
    scenarios: &Path,
    s: &Scenario,
    out: &Path,
    master: cosim::Master,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<RunSummary>> {
    std::fs::create_dir_all(out).map_err(Error::io(format!("cannot create {}", out.display())))?;
    match s.kind {
        Kind::Trajectory => run_trajectory_with(&Fmus::load(dist, scenarios)?, s, out, None, true, master),
        Kind::Gains => {
            run_gains(&Fmus::load(dist, scenarios)?, s, out)?;
            Ok(Vec::new())
        }
        Kind::Sweep => run_sweep(dist, scenarios, s, progress),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_header_names_every_unit_and_reads_back() {
        assert!(csv_header().starts_with("t [s],y_L [m],y_L_ref [m],e_y [m],phi_L [rad]"));
        assert!(COLUMNS.iter().all(|c| column_unit(c) != "1"), "every column has a unit");
        let rows = vec![[0.1; 14], std::array::from_fn(|i| i as f64 * -1.25e-7 + 3.0)];
        let path = std::env::temp_dir().join(format!("runner-csv-test-{}.csv", std::process::id()));
        write_csv(&path, &Trace { rows: rows.clone(), ..Default::default() }).unwrap();
        let back = read_csv(&path).unwrap();
        std::fs::write(&path, "t,y_L\n0,0\n").unwrap();
        let foreign = read_csv(&path);
        std::fs::remove_file(&path).unwrap();
        for (a, b) in rows.iter().flatten().zip(back.rows.iter().flatten()) {
            assert!((a - b).abs() <= 1e-9 * a.abs(), "{a} read back as {b}");
        }
        assert!(foreign.unwrap_err().to_string().contains("header differs"));
    }
}
