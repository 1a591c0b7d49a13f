//! Scenarios are data: one TOML file each in `scenarios/`. Unknown keys are errors, and
//! parameter names are checked against the FMUs' model descriptions before a run.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// A value for an FMU variable: Real, Integer or Boolean by its TOML type.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(untagged)]
pub enum Value {
    Bool(bool),
    Int(i64),
    Real(f64),
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Target {
    /// Time of the change (s).
    pub t: f64,
    /// Target load position (m); unchanged if absent.
    pub y_L: Option<f64>,
    /// Target load angle (deg); unchanged if absent.
    pub phi_L_deg: Option<f64>,
    /// Target rope length (m), the controller's `l_R_target` (a hoisting controller's);
    /// unchanged if absent.
    pub l_R: Option<f64>,
}

/// A change of the plant's load mass during the run (its tunable `m_L`): a pick-up or a
/// set-down, at rest. Needs the hoisting plant (`hoist = true` in `[plant]`).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LoadChange {
    /// Time of the change (s).
    pub t: f64,
    /// The load mass from then on (kg).
    pub m_L: f64,
}

/// A push on the load: the plant's input `F_load` (N) is `force` from `t` for `duration` s.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Push {
    pub t: f64,
    pub duration: f64,
    pub force: f64,
}

/// A variation of the scenario, e.g. with and without observer.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct Case {
    pub name: String,
    #[serde(default)]
    pub plant: BTreeMap<String, Value>,
    #[serde(default)]
    pub controller: BTreeMap<String, Value>,
    /// Overrides the scenario's `torque_delay_steps` for this case.
    pub torque_delay_steps: Option<usize>,
}

/// Limits an envelope scenario's runs must keep (`[expect]`), each checked on every run and
/// reported PASS/FAIL. Absent keys are not checked. Giving an `[expect]` also records the
/// envelope columns ([`crate::cosim::Group::Envelope`]) in the trace.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct Expect {
    /// Longest total time (s) a drive may rest on an end stop (either drive).
    pub max_end_stop_time: Option<f64>,
    /// Most end-stop contacts (both drives together).
    pub max_end_stop_contacts: Option<usize>,
    /// Longest uninterrupted torque saturation (s) of either drive.
    pub max_saturation_time: Option<f64>,
    /// Largest |y_L − y_L,ref| (mm) over the last second of the run.
    pub final_y_L_error_mm: Option<f64>,
    /// Largest |φ_L − φ_L,ref| (deg) over the last second of the run.
    pub final_phi_L_error_deg: Option<f64>,
    /// Largest |φ_R| (deg) from `sway_after` (s) to the end of the run.
    pub max_sway_deg: Option<f64>,
    /// Start of the interval `max_sway_deg` checks (s, 0 by default).
    pub sway_after: Option<f64>,
    /// Boolean outputs (trace columns) that must be raised at least once.
    #[serde(default)]
    pub flags: Vec<String>,
    /// Largest rms (N·m) of the trolley and the carriage torque above 20 Hz over the run
    /// after its first 2 s: a loop that chatters at its torque limits without holding them.
    pub max_torque_noise: Option<[f64; 2]>,
    /// Largest rms (N·m) of the trolley and the carriage torque in 3–20 Hz over any 2 s of
    /// the run after its first 2 s: a loop that oscillates on a move (a delay near its margin)
    /// where the 20 Hz measure sees nothing.
    pub max_torque_oscillation: Option<[f64; 2]>,
    /// Largest peak-to-peak swing (N·m) of the trolley and the carriage torque over the last
    /// [`crate::metrics::HOLD_WINDOW`] of the run, which ends at rest: a hold that hunts (a
    /// count, the friction) keeps its torques moving, a still one holds them.
    pub max_final_torque_swing: Option<[f64; 2]>,
    /// When a sensor fault is injected (s): the start of the fault checks below. Giving it
    /// (or `no_safe_stop`) also records the supervision columns
    /// ([`crate::cosim::Group::Fault`]).
    pub fault_at: Option<f64>,
    /// Longest time (s) from `fault_at` to the controller's `safe_stop` (or, for the load
    /// mass, to its fault code).
    pub max_detection_time: Option<f64>,
    /// Longest time (s) from the detection until the load is at rest for good (its speed
    /// |dy_L/dt| below [`crate::faults::REST_SPEED`] and the rope's |dphi_R/dt| below
    /// [`crate::faults::REST_ANGULAR_SPEED`] to the end of the run).
    pub max_rest_time: Option<f64>,
    /// The supervision must raise nothing (no safe stop, no fault code) in the whole run.
    #[serde(default)]
    pub no_fault: bool,
    /// Largest |τ| (N·m) of the trolley and the carriage torque over the last
    /// [`crate::metrics::HOLD_WINDOW`]: torques ramped to zero under closed brakes.
    pub max_final_torque: Option<[f64; 2]>,
    /// Both brakes closed (the plant's `brake_closed_T`, `brake_closed_C`) over the whole last
    /// [`crate::metrics::HOLD_WINDOW`].
    pub final_brakes_closed: Option<bool>,
    /// Longest time (s) from the end of the last push (`[[pushes]]`) until both brakes are
    /// closed again for good.
    pub max_standstill_return_time: Option<f64>,
    /// Largest change (N·m) of the trolley and the carriage torque from one step to the next,
    /// after the first 2 s: a standstill's ramps, not steps.
    pub max_torque_step: Option<[f64; 2]>,
    /// The goals of a hoisting run (`[expect.hoist]`); see [`crate::metrics_hoist::HoistExpect`].
    pub hoist: Option<crate::metrics_hoist::HoistExpect>,
}

/// Faults of the fieldbus between the plant's measurements and the controller's inputs.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct Fieldbus {
    /// Every this many seconds one measurement frame is the previous one again (repeated).
    pub repeat_period: Option<f64>,
    /// Every this many seconds one frame arrives one step late: the controller gets the
    /// previous frame in its place, and the late one at the next step.
    pub late_period: Option<f64>,
}

/// The paper's measured figures for the table (its section 8), where it gives them.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct PaperFigures {
    pub y_L_max_error_m: Option<f64>,
    pub y_L_steady_error_m: Option<f64>,
    pub phi_L_max_error_deg: Option<f64>,
    pub phi_L_steady_error_deg: Option<f64>,
    pub note: Option<String>,
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    /// A closed-loop co-simulation of plant and controller.
    #[default]
    Trajectory,
    /// The controller's scheduled gains over the operating range (the paper's Fig. 3).
    Gains,
    /// A trajectory scenario repeated over a grid of operating points.
    Sweep,
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    pub name: String,
    pub description: String,
    #[serde(default)]
    pub kind: Kind,
    /// Simulated time (s).
    #[serde(default = "default_duration")]
    pub duration: f64,
    /// Communication step (s), the controller period by default.
    #[serde(default = "default_step")]
    pub step: f64,
    /// Run the nominal and/or the mismatch variant.
    #[serde(default = "default_variants")]
    pub variants: Vec<Variant>,
    #[serde(default)]
    pub plant: BTreeMap<String, Value>,
    #[serde(default)]
    pub controller: BTreeMap<String, Value>,
    #[serde(default)]
    pub targets: Vec<Target>,
    /// Load changes of the hoisting plant; see [`LoadChange`].
    #[serde(default)]
    pub loads: Vec<LoadChange>,
    #[serde(default)]
    pub cases: Vec<Case>,
    #[serde(default)]
    pub paper: PaperFigures,
    /// For `kind = "sweep"`: the scenario swept and the grid.
    pub base: Option<String>,
    #[serde(default)]
    pub sweep_m_L: Vec<f64>,
    #[serde(default)]
    pub sweep_l_R0: Vec<f64>,
    /// A pure delay between controller and plant: the plant gets the torques the controller
    /// computed this many communication steps earlier (0: none).
    #[serde(default)]
    pub torque_delay_steps: usize,
    /// Pushes on the load (the plant's `F_load`).
    #[serde(default)]
    pub pushes: Vec<Push>,
    /// Envelope checks; see [`Expect`]. Boxed: the `Option` is then a pointer, all of it
    /// initialised (unboxed, its `None` lives in a niche of `Expect` and the optimised code
    /// read `Expect`'s other, unset bytes before the branch: valgrind's memcheck flagged it).
    pub expect: Option<Box<Expect>>,
    /// The distributions of a Monte Carlo study (`cosim montecarlo`); see
    /// [`crate::montecarlo::MonteCarlo`]. Ordinary runs ignore it.
    pub montecarlo: Option<crate::montecarlo::MonteCarlo>,
    /// Fieldbus faults of the measurement frames ([`Fieldbus`]).
    pub fieldbus: Option<Fieldbus>,
    /// Sensor faults the runner injects into the measurement frames ([`crate::faults::Faults`]).
    pub faults: Option<crate::faults::Faults>,
}

impl Scenario {
    /// A closed-loop run of `duration` s at the default step, both variants, nothing set:
    /// the start of a scenario built in code (`Scenario { plant, targets, ..Scenario::trajectory(…) }`).
    pub fn trajectory(name: &str, description: &str, duration: f64) -> Scenario {
        Scenario {
            name: name.into(),
            description: description.into(),
            kind: Kind::Trajectory,
            duration,
            step: default_step(),
            variants: default_variants(),
            plant: BTreeMap::new(),
            controller: BTreeMap::new(),
            targets: Vec::new(),
            loads: Vec::new(),
            cases: Vec::new(),
            paper: PaperFigures::default(),
            base: None,
            sweep_m_L: Vec::new(),
            sweep_l_R0: Vec::new(),
            torque_delay_steps: 0,
            pushes: Vec::new(),
            expect: None,
            montecarlo: None,
            fieldbus: None,
            faults: None,
        }
    }
}

impl Scenario {
    /// Whether the scenario's plant hoists (`hoist = true` in `[plant]` or in a case's).
    pub fn hoists(&self, case: Option<&Case>) -> bool {
        let on = |m: &BTreeMap<String, Value>| m.get("hoist").map(|v| *v == Value::Bool(true));
        case.and_then(|c| on(&c.plant)).or_else(|| on(&self.plant)).unwrap_or(false)
    }
}

/// The scenario group that `cosim envelope` runs: every scenario whose name starts so.
pub const ENVELOPE_PREFIX: &str = "envelope-";

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq, PartialOrd, Ord)]
#[serde(rename_all = "lowercase")]
pub enum Variant {
    /// The plant is exactly the controller's model (nominal parameters).
    Nominal,
    /// The plant differs as on a real crane (see `MISMATCH`).
    Mismatch,
}

impl Variant {
    pub fn name(self) -> &'static str {
        match self {
            Variant::Nominal => "nominal",
            Variant::Mismatch => "mismatch",
        }
    }
}

fn default_duration() -> f64 {
    30.0
}
fn default_step() -> f64 {
    1e-3
}
fn default_variants() -> Vec<Variant> {
    vec![Variant::Nominal, Variant::Mismatch]
}

/// How the mismatch plant differs from the controller's model: `variants/mismatch.toml`
/// beside the scenarios.
#[derive(Clone, Debug, Deserialize, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct Mismatch {
    /// Multiply the plant's value for the run.
    pub factors: BTreeMap<String, f64>,
    /// Set the plant's value outright.
    pub set: BTreeMap<String, f64>,
}

/// The mismatch variant of a scenario folder: its `variants/mismatch.toml`, or its parent's
/// (a group of scenarios in a subfolder, `scenarios/hoist/`, shares the main one).
pub fn load_mismatch(scenario_dir: &Path) -> Result<Mismatch> {
    let own = scenario_dir.join("variants").join("mismatch.toml");
    let parent = scenario_dir.join("..").join("variants").join("mismatch.toml");
    let path = if !own.exists() && parent.exists() { parent } else { own };
    let text = std::fs::read_to_string(&path).map_err(Error::io(format!("cannot read {}", path.display())))?;
    toml::from_str(&text).map_err(|e| Error::scenario_because(path.display().to_string(), e))
}

pub fn load(path: &Path) -> Result<Scenario> {
    let text = std::fs::read_to_string(path).map_err(Error::io(format!("cannot read {}", path.display())))?;
    let s: Scenario = toml::from_str(&text).map_err(|e| Error::scenario_because(path.display().to_string(), e))?;
    if s.step <= 0.0 || s.duration <= 0.0 {
        return Err(Error::scenario(format!("{}: duration and step must be positive", path.display())));
    }
    if !s.loads.is_empty() && !s.hoists(None) {
        return Err(Error::scenario(format!(
            "{}: load changes ([[loads]]) need the hoisting plant: set hoist = true in [plant]",
            path.display()
        )));
    }
    if s.kind == Kind::Sweep && (s.base.is_none() || s.sweep_m_L.is_empty() || s.sweep_l_R0.is_empty()) {
        return Err(Error::scenario(format!("{}: a sweep needs base, sweep_m_L and sweep_l_R0", path.display())));
    }
    Ok(s)
}

/// Scenario files in a folder, by name.
pub fn available(dir: &Path) -> Result<BTreeMap<String, PathBuf>> {
    let entries =
        std::fs::read_dir(dir).map_err(Error::io(format!("cannot read the scenario folder {}", dir.display())))?;
    let mut out = BTreeMap::new();
    for e in entries.flatten() {
        let p = e.path();
        if p.extension().is_some_and(|x| x == "toml") {
            if let Some(stem) = p.file_stem().and_then(|s| s.to_str()) {
                out.insert(stem.to_string(), p);
            }
        }
    }
    Ok(out)
}

pub fn find(dir: &Path, name: &str) -> Result<Scenario> {
    let all = available(dir)?;
    match all.get(name) {
        Some(p) => load(p),
        None => {
            let names = all.keys().cloned().collect::<Vec<_>>().join(", ");
            Err(Error::scenario(format!("unknown scenario '{name}'; available: {names}")))
        }
    }
}
