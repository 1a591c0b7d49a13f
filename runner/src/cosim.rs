//! The coupled run: plant and controller through FMI, the controller first in each step
//! (Gauss–Seidel: its torque from the measurements at t acts on the plant over [t, t + h]).

use std::collections::BTreeMap;
use std::path::Path;

use crate::error::{Error, Result};
use crate::scenario::{Mismatch, Scenario, Value, Variant};
use crate::sim::{import_fmu, Fmu, Sim, VarType};

pub use crate::system::{connections, connections_for, osp_system_structure, MEASUREMENTS};
use crate::system::{Connection, Simulator, Transfer};

use crate::columns::envelope_reads;
pub use crate::columns::{group_columns, recorded_columns, ExtraColumn, Group, Recording, EXTRA_COLUMNS};

/// Where a trace column's value comes from.
#[derive(Clone, Copy, Debug)]
enum Source {
    /// The communication point.
    Time,
    /// A plant output, by name.
    Plant(&'static str),
    /// A controller output, by name.
    Controller(&'static str),
    /// A plant output minus a controller output (a tracking error).
    Difference(&'static str, &'static str),
}

impl Source {
    /// The variable this column reads from `simulator`, if any.
    fn read_from(self, simulator: Simulator) -> Option<&'static str> {
        match (self, simulator) {
            (Source::Plant(name), Simulator::Plant) | (Source::Controller(name), Simulator::Controller) => Some(name),
            (Source::Difference(name, _), Simulator::Plant) | (Source::Difference(_, name), Simulator::Controller) => {
                Some(name)
            }
            _ => None,
        }
    }
}

/// The columns recorded at every communication point (before the step), with their
/// sources: the load position and angle (φ_L exact, not the measured one), their references
/// and errors, the coordinates y_T, φ_R, b_C, the torques and the observer estimates.
const TRACE: [(&str, Source); 14] = {
    use Source::*;
    [
        ("t", Time),
        ("y_L", Plant("y_L")),
        ("y_L_ref", Controller("y_L_ref")),
        ("e_y", Difference("y_L", "y_L_ref")),
        ("phi_L", Plant("phi_L_exact")),
        ("phi_L_ref", Controller("phi_L_ref")),
        ("e_phi", Difference("phi_L_exact", "phi_L_ref")),
        ("y_T", Plant("y_T")),
        ("phi_R", Plant("phi_R")),
        ("b_C", Plant("b_C")),
        ("tau_MT", Controller("tau_MT")),
        ("tau_MC", Controller("tau_MC")),
        ("F_FT_hat", Controller("F_FT_hat")),
        ("F_FC_hat", Controller("F_FC_hat")),
    ]
};

/// The names of the trace columns (the CSV's), in order.
pub const COLUMNS: [&str; TRACE.len()] = {
    let mut names = [""; TRACE.len()];
    let mut i = 0;
    while i < TRACE.len() {
        names[i] = TRACE[i].0;
        i += 1;
    }
    names
};

#[derive(Clone, Debug, Default)]
pub struct Trace {
    pub rows: Vec<[f64; COLUMNS.len()]>,
    /// Names of the columns recorded besides [`COLUMNS`] (the envelope columns present).
    pub extra_names: Vec<String>,
    /// Their values, row after row (`extra_names.len()` per row).
    pub extra: Vec<f64>,
    /// Envelope columns left out because the FMU does not declare their variable, with why.
    pub missing: Vec<String>,
    /// What the run did differently from its scenario's wording, and why (a hoist scenario
    /// with a controller that has no hoist axis).
    pub notes: Vec<String>,
}

impl Trace {
    pub fn column(&self, name: &str) -> Vec<f64> {
        let i = COLUMNS.iter().position(|c| *c == name).expect("known column");
        self.rows.iter().map(|r| r[i]).collect()
    }

    /// A column recorded besides [`COLUMNS`], if this trace has it.
    pub fn extra_column(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.extra_names.iter().position(|c| c == name)?;
        let n = self.extra_names.len();
        Some(self.extra.chunks_exact(n).map(|r| r[i]).collect())
    }

    /// Row `k` of the extra columns.
    pub fn extra_row(&self, k: usize) -> &[f64] {
        let n = self.extra_names.len();
        &self.extra[k * n..(k + 1) * n]
    }
}

/// The two imported FMUs and the definition of the mismatch variant.
pub struct Fmus {
    pub plant: Fmu,
    pub controller: Fmu,
    pub mismatch: Mismatch,
}

impl Fmus {
    pub fn load(dist: &Path, scenario_dir: &Path) -> Result<Fmus> {
        Ok(Fmus {
            plant: import_fmu(&dist.join("CranePlant.fmu"))?,
            controller: import_fmu(&dist.join("CraneController.fmu"))?,
            mismatch: crate::scenario::load_mismatch(scenario_dir)?,
        })
    }
}

fn closest<'a>(name: &str, candidates: impl Iterator<Item = &'a str>) -> Option<&'a str> {
    // Edit distance, for "did you mean".
    fn distance(a: &str, b: &str) -> usize {
        let b: Vec<char> = b.chars().collect();
        let mut row: Vec<usize> = (0..=b.len()).collect();
        for (i, ca) in a.chars().enumerate() {
            let mut prev = row[0];
            row[0] = i + 1;
            for (j, cb) in b.iter().enumerate() {
                let cur = row[j + 1];
                row[j + 1] = (prev + (ca != *cb) as usize).min(row[j] + 1).min(cur + 1);
                prev = cur;
            }
        }
        row[b.len()]
    }
    candidates.map(|c| (distance(name, c), c)).filter(|(d, _)| *d <= 3).min().map(|(_, c)| c)
}

/// Sets scenario values on an instance, checking names and types.
pub fn apply(sim: &mut Sim, which: &str, values: &BTreeMap<String, Value>, names: &[String]) -> Result<()> {
    for (name, value) in values {
        let Some(kind) = sim.has(name) else {
            let hint = closest(name, names.iter().map(String::as_str))
                .map(|c| format!(" (did you mean {c}?)"))
                .unwrap_or_default();
            return Err(Error::scenario(format!("unknown {which} variable '{name}'{hint}")));
        };
        let result = match (kind, value) {
            (VarType::Real, Value::Real(x)) => sim.try_set(name, *x),
            (VarType::Real, Value::Int(i)) => sim.try_set(name, *i as f64),
            (VarType::Integer, Value::Int(i)) => {
                let i = i32::try_from(*i).map_err(|_| {
                    Error::scenario(format!("{which} variable '{name}': {i} does not fit an FMI Integer"))
                })?;
                sim.set_integer(name, i)
            }
            (VarType::Boolean, Value::Bool(b)) => sim.set_bool(name, *b),
            _ => {
                return Err(Error::scenario(format!(
                    "{which} variable '{name}' is a {kind:?}; the scenario gives {value:?}"
                )))
            }
        };
        result.map_err(|e| e.context(format!("the {which} refused {name} = {value:?}")))?;
    }
    Ok(())
}

/// Operating point of a run, overriding the scenario's plant m_L and l_R0 (for sweeps).
#[derive(Clone, Copy, Debug, PartialEq)]
#[allow(non_snake_case)]
pub struct OperatingPoint {
    pub m_L: f64,
    pub l_R0: f64,
}

fn variable_names(fmu: &Fmu) -> Vec<String> {
    fmu.description.variables.iter().map(|v| v.name.clone()).collect()
}

/// The plant values of a run: scenario, case, operating point, then the mismatch.
pub(crate) fn plant_values(
    fmus: &Fmus,
    scenario: &Scenario,
    case_plant: &BTreeMap<String, Value>,
    variant: Variant,
    op: Option<OperatingPoint>,
) -> BTreeMap<String, Value> {
    let mut values = scenario.plant.clone();
    values.extend(case_plant.clone());
    if let Some(op) = op {
        values.insert("m_L".into(), Value::Real(op.m_L));
        values.insert("l_R0".into(), Value::Real(op.l_R0));
    }
    if variant == Variant::Mismatch {
        let md = &fmus.plant.description;
        for (name, &factor) in &fmus.mismatch.factors {
            let base = match values.get(name) {
                Some(Value::Real(x)) => *x,
                Some(Value::Int(i)) => *i as f64,
                _ => md.variable(name).and_then(|v| v.start).unwrap_or(f64::NAN),
            };
            values.insert(name.clone(), Value::Real(base * factor));
        }
        for (name, &x) in &fmus.mismatch.set {
            values.insert(name.clone(), Value::Real(x));
        }
    }
    values
}

/// The connections of a run: [`connections_for`] the scenario's hoist. A hoisting run needs a
/// controller with the hoist axis (an output `tau_MH`; an input `dl_R`, and `l_R_target` if
/// the scenario schedules rope lengths). Without `tau_MH` the plant's hoist torque stays at
/// the scenario's `tau_MH` (a torque that holds the load, given in `[plant]`) and the run
/// says so in `notes`; without that either, the run is refused with what is missing.
fn hoist_links(
    scenario: &Scenario,
    case: Option<&crate::scenario::Case>,
    plant: &Sim,
    ctrl: &Sim,
    notes: &mut Vec<String>,
) -> Result<Vec<Connection>> {
    if !scenario.hoists(case) {
        return Ok(connections());
    }
    let name = &scenario.name;
    if plant.has("hoist").is_none() {
        return Err(Error::scenario(format!("{name}: the plant FMU has no hoist (no parameter hoist)")));
    }
    if scenario.targets.iter().any(|t| t.l_R.is_some()) && ctrl.has("l_R_target").is_none() {
        return Err(Error::scenario(format!(
            "{name} schedules rope lengths (l_R in [[targets]]), but the controller FMU has no input l_R_target: \
             it has no hoist axis"
        )));
    }
    let fixed_torque = case.and_then(|c| c.plant.get("tau_MH")).or_else(|| scenario.plant.get("tau_MH"));
    let mut links = connections_for(true);
    // A controller FMU with the hoist axis drives the hoist only with it switched on: off, its
    // tau_MH is 0 and would drop the load.
    let axis_on = |c: &BTreeMap<String, Value>| c.get("hoist").map(|v| *v == Value::Bool(true));
    let axis_on = case.and_then(|c| axis_on(&c.controller)).or_else(|| axis_on(&scenario.controller)).unwrap_or(false);
    if ctrl.has("tau_MH").is_some() && !axis_on {
        if let Some(torque) = fixed_torque {
            let torque = match torque {
                Value::Real(x) => x.to_string(),
                Value::Int(i) => i.to_string(),
                Value::Bool(b) => b.to_string(),
            };
            notes.push(format!(
                "the controller's hoist axis is off (hoist = false in [controller]): the plant's hoist torque stays at tau_MH = {torque} N.m"
            ));
            links.retain(|c| c.input != "tau_MH");
        } else {
            return Err(Error::scenario(format!(
                "{name} hoists (hoist = true in [plant]), but the controller's hoist axis is off: set hoist = true in \
                 [controller], or hold the hoist at a constant torque (tau_MH in [plant])"
            )));
        }
    }
    if ctrl.has("tau_MH").is_none() {
        let Some(torque) = fixed_torque else {
            return Err(Error::scenario(format!(
                "{name} hoists (hoist = true in [plant]), but the controller FMU has no output tau_MH: it has no hoist \
                 axis. Use a controller with the hoist axis, or hold the hoist at a constant torque (tau_MH in [plant])"
            )));
        };
        let torque = match torque {
            crate::scenario::Value::Real(x) => x.to_string(),
            crate::scenario::Value::Int(i) => i.to_string(),
            crate::scenario::Value::Bool(b) => b.to_string(),
        };
        notes.push(format!(
            "the controller has no output tau_MH (no hoist axis): the plant's hoist torque stays at tau_MH = {torque} N.m"
        ));
        links.retain(|c| c.input != "tau_MH");
    }
    if ctrl.has("dl_R").is_none() {
        notes.push("the controller has no input dl_R: the rope speed is not passed on".into());
        links.retain(|c| c.input != "dl_R");
    }
    Ok(links)
}

/// The master algorithm's order of the two FMUs in a communication step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Master {
    /// Controller first, its torque passed to the plant in the same step (no delay).
    #[default]
    GaussSeidel,
    /// Both step with the other's outputs of the previous communication point, as
    /// libcosim's fixed-step algorithm does: the torque reaches the plant one step later.
    Jacobi,
}

/// Runs one closed loop.
pub fn run(
    fmus: &Fmus,
    scenario: &Scenario,
    case: Option<&crate::scenario::Case>,
    variant: Variant,
    op: Option<OperatingPoint>,
) -> Result<Trace> {
    run_with(fmus, scenario, case, variant, op, Master::GaussSeidel)
}

/// The variables of one instance read in one batched fmi2GetReal per step: first the
/// outputs of its every-step connections (in their order, so that they pass on as one
/// slice), then the ones the trace records besides; found by name.
struct Reads {
    names: Vec<&'static str>,
    vrs: Vec<u32>,
    values: Vec<f64>,
}

impl Reads {
    fn new(sim: &Sim, connected: &[&'static str], traced: impl Iterator<Item = &'static str>) -> Result<Reads> {
        let mut names = connected.to_vec();
        for name in traced {
            if !names.contains(&name) {
                names.push(name);
            }
        }
        let vrs = sim.try_vrs(&names)?;
        Ok(Reads { values: vec![0.0; names.len()], names, vrs })
    }

    fn index(&self, name: &str) -> usize {
        self.names.iter().position(|n| *n == name).expect("a traced variable is read")
    }
}

/// The trace columns resolved to the read buffers, by kind, so that a row is filled by
/// plain copies (the loop's own work per step, beside the FMUs' calls).
#[derive(Default)]
struct Cells {
    time: Vec<usize>,
    /// (column, index in the plant's reads).
    plant: Vec<(usize, usize)>,
    /// (column, index in the controller's reads).
    controller: Vec<(usize, usize)>,
    /// (column, plant index, controller index): plant minus controller.
    difference: Vec<(usize, usize, usize)>,
}

impl Cells {
    fn new(p: &Reads, c: &Reads) -> Cells {
        let mut cells = Cells::default();
        for (col, (_, source)) in TRACE.iter().enumerate() {
            match *source {
                Source::Time => cells.time.push(col),
                Source::Plant(name) => cells.plant.push((col, p.index(name))),
                Source::Controller(name) => cells.controller.push((col, c.index(name))),
                Source::Difference(a, b) => cells.difference.push((col, p.index(a), c.index(b))),
            }
        }
        cells
    }

    fn row(&self, t: f64, plant: &[f64], controller: &[f64]) -> [f64; COLUMNS.len()] {
        let mut row = [0.0; COLUMNS.len()];
        for &col in &self.time {
            row[col] = t;
        }
        for &(col, i) in &self.plant {
            row[col] = plant[i];
        }
        for &(col, j) in &self.controller {
            row[col] = controller[j];
        }
        for &(col, i, j) in &self.difference {
            row[col] = plant[i] - controller[j];
        }
        row
    }
}

/// Runs one closed loop with the given master algorithm. The couplings are the system's
/// [`connections`]: before the controller's initialisation every plant → controller one;
/// then, in each communication step, the every-step ones (Gauss–Seidel: the controller's
/// torques of this step reach the plant in this step; Jacobi: those of the previous step).
pub fn run_with(
    fmus: &Fmus,
    scenario: &Scenario,
    case: Option<&crate::scenario::Case>,
    variant: Variant,
    op: Option<OperatingPoint>,
    master: Master,
) -> Result<Trace> {
    let mut trace = Trace::default();
    run_into(fmus, scenario, case, variant, op, master, &mut trace)?;
    Ok(trace)
}

/// [`run_with`] into `trace`, which keeps the rows up to a failure: an envelope run that
/// loses the load (a measurement beyond the controller's range) is reported with its trace.
pub fn run_into(
    fmus: &Fmus,
    scenario: &Scenario,
    case: Option<&crate::scenario::Case>,
    variant: Variant,
    op: Option<OperatingPoint>,
    master: Master,
    trace: &mut Trace,
) -> Result<()> {
    run_timed(fmus, scenario, case, variant, op, master, trace, None)
}

/// [`run_into`], and with `step_times` the wall time (s) of each controller fmi2DoStep, one
/// per communication step (for the worst-tick benchmark).
#[allow(clippy::too_many_arguments)]
pub fn run_timed(
    fmus: &Fmus,
    scenario: &Scenario,
    case: Option<&crate::scenario::Case>,
    variant: Variant,
    op: Option<OperatingPoint>,
    master: Master,
    trace: &mut Trace,
    mut step_times: Option<&mut Vec<f64>>,
) -> Result<()> {
    // Cleared, not replaced: a Monte Carlo worker reuses its buffers from run to run.
    trace.rows.clear();
    trace.extra_names.clear();
    trace.extra.clear();
    trace.missing.clear();
    trace.notes.clear();
    let empty = BTreeMap::new();
    let (case_plant, case_ctrl) = case.map_or((&empty, &empty), |c| (&c.plant, &c.controller));
    let mut plant = Sim::new(&fmus.plant, "plant")?;
    let mut ctrl = Sim::new(&fmus.controller, "controller")?;
    let plant_names = variable_names(&fmus.plant);
    let ctrl_names = variable_names(&fmus.controller);
    apply(&mut plant, "plant", &plant_values(fmus, scenario, case_plant, variant, op), &plant_names)?;
    plant.start().map_err(|e| e.context("plant"))?;
    let mut controller_values = scenario.controller.clone();
    controller_values.extend(case_ctrl.clone());
    let hoist = scenario.hoists(case);
    // A hoist holds its rope until the scenario's first rope target: its target starts at the
    // plant's rope length (the input's own start value would move the hoist at once).
    if hoist && ctrl.has("l_R_target").is_some() && !controller_values.contains_key("l_R_target") {
        controller_values.insert("l_R_target".into(), Value::Real(plant.try_get("l_R0")?));
    }
    apply(&mut ctrl, "controller", &controller_values, &ctrl_names)?;
    let links = hoist_links(scenario, case, &plant, &ctrl, &mut trace.notes)?;
    // The controller initialises from the plant's initial outputs.
    for c in links.iter().filter(|c| c.from == Simulator::Plant) {
        let v = plant.try_get(c.output)?;
        ctrl.try_set(c.input, v)?;
    }
    ctrl.start().map_err(|e| e.context("controller"))?;

    let h = scenario.step;
    let n = (scenario.duration / h).round() as usize;
    let mut targets: Vec<_> = scenario.targets.clone();
    targets.sort_by(|a, b| a.t.total_cmp(&b.t));
    let mut next = 0;
    trace.rows.reserve(n);
    let delay = case.and_then(|c| c.torque_delay_steps).unwrap_or(scenario.torque_delay_steps);
    if delay > 0 && master == Master::Jacobi {
        return Err(Error::scenario(format!(
            "{}: torque_delay_steps = {delay} needs the Gauss-Seidel master (Jacobi already delays by one step)",
            scenario.name
        )));
    }
    // The standstill's brake commands go to the plant's brakes (Booleans, beside the Real
    // connections); pushes drive the plant's F_load. Neither is touched otherwise.
    let standstill = matches!(controller_values.get("standstill_enabled"), Some(crate::scenario::Value::Bool(true)));
    let commands: Vec<&Connection> = links.iter().filter(|c| c.transfer == Transfer::Command).collect();
    let brake_links = if standstill {
        let (from, to): (Vec<&str>, Vec<&str>) = commands.iter().map(|c| (c.output, c.input)).unzip();
        Some((ctrl.try_vrs(&from)?, plant.try_vrs(&to)?))
    } else {
        None
    };
    let mut brakes = vec![false; commands.len()];
    let push_vr = if scenario.pushes.is_empty() { None } else { Some(plant.try_vrs(&["F_load"])?[0]) };
    let mut loads = scenario.loads.clone();
    loads.sort_by(|a, b| a.t.total_cmp(&b.t));
    let mut next_load = 0;
    let faults = scenario.expect.as_ref().is_some_and(|e| crate::faults::checks_faults(e));
    let recording = Recording { expect: scenario.expect.is_some(), faults, standstill, hoist };
    let extra_columns: Vec<ExtraColumn> = recorded_columns(recording).copied().collect();
    let mut envelope = if !extra_columns.is_empty() {
        let (names, reads, missing) = envelope_reads(&plant, &ctrl, &extra_columns)?;
        trace.extra.reserve(n * names.len());
        (trace.extra_names, trace.missing) = (names, missing);
        Some(reads)
    } else {
        None
    };
    let mut extra_row = vec![0.0; trace.extra_names.len()];
    // Value references resolved once; buffers reused: the loop does no lookups. One read
    // per instance and step.
    let every_step = |from: Simulator| -> Vec<&Connection> {
        links.iter().filter(|c| c.from == from && c.transfer == Transfer::EveryStep).collect()
    };
    let (measured, driven) = (every_step(Simulator::Plant), every_step(Simulator::Controller));
    let outputs = |c: &[&Connection]| c.iter().map(|c| c.output).collect::<Vec<_>>();
    let inputs = |c: &[&Connection]| c.iter().map(|c| c.input).collect::<Vec<_>>();
    let traced = |s: Simulator| TRACE.iter().filter_map(move |(_, source)| source.read_from(s));
    let mut p = Reads::new(&plant, &outputs(&measured), traced(Simulator::Plant))?;
    let mut c = Reads::new(&ctrl, &outputs(&driven), traced(Simulator::Controller))?;
    let ctrl_in = ctrl.try_vrs(&inputs(&measured))?;
    let plant_in = plant.try_vrs(&inputs(&driven))?;
    let cells = Cells::new(&p, &c);
    ctrl.instance.get_real(&c.vrs, &mut c.values).map_err(|e| e.context("controller fmi2GetReal"))?;
    // The torque delay: a ring of the last `delay` torques, oldest at `slot`; before the
    // controller's first step the plant gets its initial outputs.
    let width = plant_in.len();
    let mut ring: Vec<f64> = c.values[..width].iter().copied().cycle().take(delay * width).collect();
    let mut delayed = vec![0.0; width];
    let mut slot = 0;
    let fail = |who: &str, what: &str, t: f64, e: Error| e.context(format!("{who} {what} at t = {t}"));
    let mut fieldbus = crate::faults::Bus::of(scenario, h, &inputs(&measured))
        .map_err(|message| Error::Scenario { message, cause: None })?;
    for k in 0..n {
        let t = k as f64 * h;
        while next < targets.len() && targets[next].t <= t + 1e-9 {
            if let Some(y) = targets[next].y_L {
                ctrl.try_set("y_L_target", y).map_err(|e| e.context(format!("controller at t = {t}")))?;
            }
            if let Some(phi) = targets[next].phi_L_deg {
                ctrl.try_set("phi_L_target", phi.to_radians())
                    .map_err(|e| e.context(format!("controller at t = {t}")))?;
            }
            if let Some(l) = targets[next].l_R {
                ctrl.try_set("l_R_target", l).map_err(|e| e.context(format!("controller at t = {t}")))?;
            }
            next += 1;
        }
        while next_load < loads.len() && loads[next_load].t <= t + 1e-9 {
            plant.try_set("m_L", loads[next_load].m_L).map_err(|e| e.context(format!("plant at t = {t}")))?;
            next_load += 1;
        }
        plant.instance.get_real(&p.vrs, &mut p.values).map_err(|e| fail("plant", "fmi2GetReal", t, e))?;
        let to_controller = match fieldbus.as_mut() {
            Some(bus) => bus.frame(k, &p.values[..ctrl_in.len()]),
            None => &p.values[..ctrl_in.len()],
        };
        ctrl.instance.set_real(&ctrl_in, to_controller).map_err(|e| fail("controller", "fmi2SetReal", t, e))?;
        if master == Master::Jacobi {
            let to_plant = &c.values[..plant_in.len()];
            plant.instance.set_real(&plant_in, to_plant).map_err(|e| fail("plant", "fmi2SetReal", t, e))?;
        }
        let started = step_times.is_some().then(std::time::Instant::now);
        ctrl.instance.do_step(t, h, true).map_err(|e| fail("controller", "fmi2DoStep", t, e))?;
        if let (Some(times), Some(started)) = (step_times.as_deref_mut(), started) {
            times.push(started.elapsed().as_secs_f64());
        }
        ctrl.instance.get_real(&c.vrs, &mut c.values).map_err(|e| fail("controller", "fmi2GetReal", t, e))?;
        if master == Master::GaussSeidel {
            let to_plant: &[f64] = if delay == 0 {
                &c.values[..width]
            } else {
                let oldest = &mut ring[slot * width..(slot + 1) * width];
                delayed.copy_from_slice(oldest);
                oldest.copy_from_slice(&c.values[..width]);
                slot = (slot + 1) % delay;
                &delayed
            };
            plant.instance.set_real(&plant_in, to_plant).map_err(|e| fail("plant", "fmi2SetReal", t, e))?;
        }
        if let Some((from, to)) = &brake_links {
            ctrl.instance.get_boolean(from, &mut brakes).map_err(|e| fail("controller", "fmi2GetBoolean", t, e))?;
            plant.instance.set_boolean(to, &brakes).map_err(|e| fail("plant", "fmi2SetBoolean", t, e))?;
        }
        if let Some(vr) = push_vr {
            let force: f64 = scenario
                .pushes
                .iter()
                .filter(|p| p.t <= t + 1e-9 && t + 1e-9 < p.t + p.duration)
                .map(|p| p.force)
                .sum();
            plant.instance.set_real(&[vr], &[force]).map_err(|e| fail("plant", "fmi2SetReal", t, e))?;
        }
        if let Some([plant_extra, ctrl_extra]) = envelope.as_mut() {
            plant_extra.read(&mut plant, &mut extra_row).map_err(|e| fail("plant", "fmi2Get", t, e))?;
            ctrl_extra.read(&mut ctrl, &mut extra_row).map_err(|e| fail("controller", "fmi2Get", t, e))?;
            trace.extra.extend_from_slice(&extra_row);
        }
        trace.rows.push(cells.row(t, &p.values, &c.values));
        plant.instance.do_step(t, h, true).map_err(|e| fail("plant", "fmi2DoStep", t, e))?;
    }
    Ok(())
}
