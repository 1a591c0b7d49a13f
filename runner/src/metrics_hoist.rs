//! The goals of a hoisting scenario (`[expect.hoist]`): the tracking errors over the run and
//! at steady state, the load height's error, every torque's share of its limit, the hoist's
//! saturation and end stops, and a still hoist at rest.
//!
//! The load height's error is z_L − z_L,ref with z_L,ref the height the controller's planned
//! rope length puts the load at with the plant's angles: z_L = −l_R cos φ_R + b_C sin φ_L −
//! s_L cos φ_L gives z_L − z_L,ref = −(l_R − l_R,ref) cos φ_R, so its size is
//! |l_R − l_R,ref| cos φ_R (the trolley's own height does not move).

use serde::{Deserialize, Serialize};

use crate::cosim::Trace;
use crate::metrics::{final_swing, steady_windows, Check, HOLD_WINDOW};

/// Limits of a hoisting run, checked like the other `[expect]` keys; absent keys are not
/// checked. Errors are the largest absolute values over the run ("max") or over the last
/// 10 s of each hold of at least 60 s of the y_L and φ_L references ("steady"; a run
/// without such a hold fails a steady check).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct HoistExpect {
    pub max_y_L_error_mm: Option<f64>,
    pub steady_y_L_error_mm: Option<f64>,
    pub max_phi_L_error_deg: Option<f64>,
    pub steady_phi_L_error_deg: Option<f64>,
    /// |z_L − z_L,ref| (mm), see the module's text.
    pub max_height_error_mm: Option<f64>,
    pub steady_height_error_mm: Option<f64>,
    /// Largest |τ| (N·m) the controller commands to the trolley, the carriage and the hoist.
    pub max_torques: Option<[f64; 3]>,
    /// Longest uninterrupted saturation (s) of the hoist torque (`saturated_H`).
    pub max_hoist_saturation_time: Option<f64>,
    /// Most contacts of the rope with its end stops (`end_stop_H`).
    pub max_rope_end_stop_contacts: Option<usize>,
    /// Peak-to-peak swing (N·m) of the hoist torque over the last 10 s of the run.
    pub max_final_hoist_torque_swing: Option<f64>,
    /// The rope length (m) the run ends at, within 1 mm: the hoist's moves were made (a
    /// refused move holds its reference, and the height error alone does not see it).
    pub final_l_R: Option<f64>,
    /// The rope never goes slack (`rope_slack` never raised).
    #[serde(default)]
    pub rope_taut: bool,
}

/// One error's goals: its name, its values per row (None: not in the trace), the limits over
/// the run and at steady state, its unit.
type ErrorGoal<'a> = (&'a str, Option<&'a [f64]>, Option<f64>, Option<f64>, &'a str);

fn max_abs(xs: impl Iterator<Item = f64>) -> f64 {
    xs.fold(0.0, |m, x| m.max(x.abs()))
}

/// |z_L − z_L,ref| (m) per row; None without the rope columns.
pub fn height_error(trace: &Trace) -> Option<Vec<f64>> {
    let (l, l_ref) = (trace.extra_column("l_R")?, trace.extra_column("l_R_ref")?);
    let phi_r = trace.column("phi_R");
    Some(l.iter().zip(&l_ref).zip(&phi_r).map(|((l, r), p)| ((l - r) * p.cos()).abs()).collect())
}

/// The checks of `expect` on a hoisting run.
pub fn checks(trace: &Trace, step: f64, expect: &HoistExpect) -> Vec<Check> {
    let windows = steady_windows(trace, step);
    let steady =
        |x: &[f64]| (!windows.is_empty()).then(|| max_abs(windows.iter().flat_map(|&(a, b)| x[a..b].iter().copied())));
    let limit = |what: String, measured: Option<f64>, max: f64, unit: &str, none: &str| match measured {
        Some(v) => Check { what, measured: format!("{v:.4} {unit}"), pass: v <= max + 1e-9 * max.abs().max(1.0) },
        None => Check { what, measured: none.into(), pass: false },
    };
    let no_hold = "no hold of at least 60 s";
    let (ey, ephi) = (trace.column("e_y"), trace.column("e_phi"));
    let mut out = Vec::new();
    let mm = |x: &[f64]| x.iter().map(|v| v * 1e3).collect::<Vec<_>>();
    let deg = |x: &[f64]| x.iter().map(|v| v.to_degrees()).collect::<Vec<_>>();
    let (ey_mm, ephi_deg) = (mm(&ey), deg(&ephi));
    let height_mm = height_error(trace).map(|h| mm(&h));
    let errors: [ErrorGoal; 3] = [
        ("y_L error", Some(&ey_mm), expect.max_y_L_error_mm, expect.steady_y_L_error_mm, "mm"),
        ("phi_L error", Some(&ephi_deg), expect.max_phi_L_error_deg, expect.steady_phi_L_error_deg, "deg"),
        ("load height error", height_mm.as_deref(), expect.max_height_error_mm, expect.steady_height_error_mm, "mm"),
    ];
    for (name, x, max, steady_max, unit) in errors {
        if let Some(m) = max {
            let what = format!("max |{name}| <= {m} {unit}");
            out.push(limit(what, x.map(|x| max_abs(x.iter().copied())), m, unit, "not in the trace"));
        }
        if let Some(m) = steady_max {
            let what = format!("steady |{name}| <= {m} {unit}");
            let none = if x.is_none() { "not in the trace" } else { no_hold };
            out.push(limit(what, x.and_then(steady), m, unit, none));
        }
    }
    if let Some([t, c, h]) = expect.max_torques {
        let hoist = trace.extra_column("tau_MH");
        let peaks = [Some(trace.column("tau_MT")), Some(trace.column("tau_MC")), hoist]
            .map(|x| x.map(|x| max_abs(x.into_iter())));
        let shown = peaks.map(|p| p.map_or("-".to_string(), |p| format!("{p:.3}")));
        out.push(Check {
            what: format!("peak |torque| <= {t} / {c} / {h} N.m (trolley / carriage / hoist)"),
            measured: format!("{} / {} / {} N.m", shown[0], shown[1], shown[2]),
            pass: peaks.iter().zip([t, c, h]).all(|(p, m)| p.is_some_and(|p| p <= m)),
        });
    }
    let longest = |x: &[f64]| {
        let (mut run, mut best) = (0usize, 0usize);
        for &v in x {
            run = if v != 0.0 { run + 1 } else { 0 };
            best = best.max(run);
        }
        best as f64 * step
    };
    if let Some(m) = expect.max_hoist_saturation_time {
        let what = format!("longest hoist saturation <= {m} s");
        out.push(limit(what, trace.extra_column("saturated_H").map(|x| longest(&x)), m, "s", "not in the trace"));
    }
    if let Some(m) = expect.max_rope_end_stop_contacts {
        let contacts = trace.extra_column("end_stop_H").map(|x| {
            let mut prev = 0.0;
            x.iter().filter(|&&v| std::mem::replace(&mut prev, v) == 0.0 && v != 0.0).count()
        });
        out.push(Check {
            what: format!("rope end-stop contacts <= {m}"),
            measured: contacts.map_or("not in the trace".into(), |c| c.to_string()),
            pass: contacts.is_some_and(|c| c <= m),
        });
    }
    if let Some(m) = expect.max_final_hoist_torque_swing {
        let what = format!("hoist torque swing at rest (last {HOLD_WINDOW} s) <= {m} N.m");
        let swing = trace.extra_column("tau_MH").map(|x| final_swing(&x, step, HOLD_WINDOW));
        out.push(limit(what, swing, m, "N.m", "not in the trace"));
    }
    if let Some(l) = expect.final_l_R {
        let end = trace.extra_column("l_R").and_then(|x| x.last().copied());
        out.push(Check {
            what: format!("final l_R = {l} m within 1 mm"),
            measured: end.map_or("not in the trace".into(), |e| format!("{e:.4} m")),
            pass: end.is_some_and(|e| (e - l).abs() <= 1e-3),
        });
    }
    if expect.rope_taut {
        let slack = trace.extra_column("rope_slack").map(|x| x.iter().any(|&v| v != 0.0));
        out.push(Check {
            what: "rope never slack".into(),
            measured: match slack {
                Some(true) => "went slack".into(),
                Some(false) => "taut".into(),
                None => "not in the trace".into(),
            },
            pass: slack == Some(false),
        });
    }
    out
}
