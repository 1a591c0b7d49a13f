//! The coupled run: plant and controller through FMI, the controller first in each step
//! (Gauss–Seidel: its torque from the measurements at t acts on the plant over [t, t + h]).

use std::collections::BTreeMap;
use std::path::Path;

use crate::fmi2::Fmu;
use crate::scenario::{Mismatch, Scenario, Value, Variant};
use crate::sim::{import_fmu, Sim, VarType};

/// The plant measurements the controller reads, by the same names on both sides.
pub const MEASUREMENTS: [&str; 8] = ["y_T", "phi_R", "b_C", "phi_L", "v_T", "omega_R", "v_C", "omega_L"];

/// Columns recorded at every communication point (before the step).
pub const COLUMNS: [&str; 14] = [
    "t",
    "y_L",
    "y_L_ref",
    "e_y",
    "phi_L",
    "phi_L_ref",
    "e_phi",
    "y_T",
    "phi_R",
    "b_C",
    "tau_MT",
    "tau_MC",
    "F_FT_hat",
    "F_FC_hat",
];

#[derive(Clone, Debug, Default)]
pub struct Trace {
    pub rows: Vec<[f64; 14]>,
}

impl Trace {
    pub fn column(&self, name: &str) -> Vec<f64> {
        let i = COLUMNS.iter().position(|c| *c == name).expect("known column");
        self.rows.iter().map(|r| r[i]).collect()
    }
}

/// The two imported FMUs and the definition of the mismatch variant.
pub struct Fmus {
    pub plant: Fmu,
    pub controller: Fmu,
    pub mismatch: Mismatch,
}

impl Fmus {
    pub fn load(dist: &Path, scenario_dir: &Path) -> Result<Fmus, String> {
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
pub fn apply(sim: &mut Sim, which: &str, values: &BTreeMap<String, Value>, names: &[String]) -> Result<(), String> {
    for (name, value) in values {
        let Some(kind) = sim.has(name) else {
            let hint = closest(name, names.iter().map(String::as_str))
                .map(|c| format!(" (did you mean {c}?)"))
                .unwrap_or_default();
            return Err(format!("unknown {which} variable '{name}'{hint}"));
        };
        let result = match (kind, value) {
            (VarType::Real, Value::Real(x)) => sim.try_set(name, *x),
            (VarType::Real, Value::Int(i)) => sim.try_set(name, *i as f64),
            (VarType::Integer, Value::Int(i)) => {
                let i = i32::try_from(*i)
                    .map_err(|_| format!("{which} variable '{name}': {i} does not fit an FMI Integer"))?;
                sim.set_integer(name, i)
            }
            (VarType::Boolean, Value::Bool(b)) => sim.set_bool(name, *b),
            _ => return Err(format!("{which} variable '{name}' is a {kind:?}; the scenario gives {value:?}")),
        };
        result.map_err(|e| format!("the {which} refused {name} = {value:?}: {e}"))?;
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

/// The couplings between the two FMUs: (from simulator, variable, to simulator, variable).
pub fn connections() -> Vec<(&'static str, &'static str, &'static str, &'static str)> {
    let mut c: Vec<_> = MEASUREMENTS.iter().map(|m| ("plant", *m, "controller", *m)).collect();
    c.push(("plant", "m_L_meas", "controller", "m_L"));
    c.push(("plant", "l_R0_meas", "controller", "l_R0"));
    c.push(("controller", "tau_MT", "plant", "tau_MT"));
    c.push(("controller", "tau_MC", "plant", "tau_MC"));
    c
}

/// The OSP system structure (libcosim's configuration) of the coupled system, for FMUs
/// lying beside it.
pub fn osp_system_structure(step: f64) -> String {
    let mut s = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    s.push_str("<!-- Generated by the runner (cosim, option osp): the CranePlant and CraneController coupling. -->\n");
    s.push_str(
        "<OspSystemStructure xmlns=\"http://opensimulationplatform.com/MSMI/OSPSystemStructure\" version=\"0.1\">\n",
    );
    s.push_str(&format!(
        "  <StartTime>0.0</StartTime>\n  <BaseStepSize>{step}</BaseStepSize>\n  <Algorithm>fixedStep</Algorithm>\n"
    ));
    s.push_str("  <Simulators>\n");
    s.push_str(&format!("    <Simulator name=\"plant\" source=\"CranePlant.fmu\" stepSize=\"{step}\"/>\n"));
    s.push_str(&format!("    <Simulator name=\"controller\" source=\"CraneController.fmu\" stepSize=\"{step}\"/>\n"));
    s.push_str("  </Simulators>\n  <Connections>\n");
    for (a, va, b, vb) in connections() {
        s.push_str(&format!(
            "    <VariableConnection>\n      <Variable simulator=\"{a}\" name=\"{va}\"/>\n      <Variable simulator=\"{b}\" name=\"{vb}\"/>\n    </VariableConnection>\n"
        ));
    }
    s.push_str("  </Connections>\n</OspSystemStructure>\n");
    s
}

/// Runs one closed loop.
pub fn run(
    fmus: &Fmus,
    scenario: &Scenario,
    case: Option<&crate::scenario::Case>,
    variant: Variant,
    op: Option<OperatingPoint>,
) -> Result<Trace, String> {
    run_with(fmus, scenario, case, variant, op, Master::GaussSeidel)
}

/// Runs one closed loop with the given master algorithm.
pub fn run_with(
    fmus: &Fmus,
    scenario: &Scenario,
    case: Option<&crate::scenario::Case>,
    variant: Variant,
    op: Option<OperatingPoint>,
    master: Master,
) -> Result<Trace, String> {
    let empty = BTreeMap::new();
    let (case_plant, case_ctrl) = case.map_or((&empty, &empty), |c| (&c.plant, &c.controller));
    let mut plant = Sim::new(&fmus.plant, "plant")?;
    let mut ctrl = Sim::new(&fmus.controller, "controller")?;
    let plant_names = variable_names(&fmus.plant);
    let ctrl_names = variable_names(&fmus.controller);
    apply(&mut plant, "plant", &plant_values(fmus, scenario, case_plant, variant, op), &plant_names)?;
    plant.start().map_err(|e| format!("plant: {e}"))?;
    let mut controller_values = scenario.controller.clone();
    controller_values.extend(case_ctrl.clone());
    apply(&mut ctrl, "controller", &controller_values, &ctrl_names)?;
    let m_l = plant.try_get("m_L_meas")?;
    let l_r0 = plant.try_get("l_R0_meas")?;
    let meas = plant.get_many(&MEASUREMENTS)?;
    for (n, v) in MEASUREMENTS.iter().zip(&meas) {
        ctrl.try_set(n, *v)?;
    }
    ctrl.try_set("m_L", m_l)?;
    ctrl.try_set("l_R0", l_r0)?;
    ctrl.start().map_err(|e| format!("controller: {e}"))?;

    let h = scenario.step;
    let n = (scenario.duration / h).round() as usize;
    let mut targets: Vec<_> = scenario.targets.clone();
    targets.sort_by(|a, b| a.t.total_cmp(&b.t));
    let mut next = 0;
    let mut trace = Trace { rows: Vec::with_capacity(n) };
    // Value references resolved once; buffers reused: the loop does no lookups.
    // One read of the plant per step: the measurements, then y_L and the exact φ_L.
    let plant_out = plant.vrs(&[&MEASUREMENTS[..], &["y_L", "phi_L_exact"]].concat());
    let ctrl_meas = ctrl.vrs(&MEASUREMENTS);
    let ctrl_out = ctrl.vrs(&["tau_MT", "tau_MC", "y_L_ref", "phi_L_ref", "F_FT_hat", "F_FC_hat"]);
    let plant_tau = plant.vrs(&["tau_MT", "tau_MC"]);
    let (mut p, mut c) = ([0.0; 10], [0.0; 6]);
    ctrl.instance.get_real(&ctrl_out, &mut c).map_err(|e| format!("controller fmi2GetReal: {e}"))?;
    let fail = |who: &str, what: &str, t: f64, e: &dyn std::fmt::Display| format!("{who} {what} at t = {t}: {e}");
    for k in 0..n {
        let t = k as f64 * h;
        while next < targets.len() && targets[next].t <= t + 1e-9 {
            if let Some(y) = targets[next].y_L {
                ctrl.try_set("y_L_target", y).map_err(|e| format!("controller at t = {t}: {e}"))?;
            }
            if let Some(phi) = targets[next].phi_L_deg {
                ctrl.try_set("phi_L_target", phi.to_radians()).map_err(|e| format!("controller at t = {t}: {e}"))?;
            }
            next += 1;
        }
        plant.instance.get_real(&plant_out, &mut p).map_err(|e| fail("plant", "fmi2GetReal", t, &e))?;
        ctrl.instance.set_real(&ctrl_meas, &p[..8]).map_err(|e| fail("controller", "fmi2SetReal", t, &e))?;
        if master == Master::Jacobi {
            plant.instance.set_real(&plant_tau, &c[..2]).map_err(|e| fail("plant", "fmi2SetReal", t, &e))?;
        }
        ctrl.instance.do_step(t, h, true).map_err(|e| fail("controller", "fmi2DoStep", t, &e))?;
        ctrl.instance.get_real(&ctrl_out, &mut c).map_err(|e| fail("controller", "fmi2GetReal", t, &e))?;
        if master == Master::GaussSeidel {
            plant.instance.set_real(&plant_tau, &c[..2]).map_err(|e| fail("plant", "fmi2SetReal", t, &e))?;
        }
        let (y_l, phi_l) = (p[8], p[9]);
        trace.rows.push([
            t,
            y_l,
            c[2],
            y_l - c[2],
            phi_l,
            c[3],
            phi_l - c[3],
            p[0],
            p[1],
            p[2],
            c[0],
            c[1],
            c[4],
            c[5],
        ]);
        plant.instance.do_step(t, h, true).map_err(|e| fail("plant", "fmi2DoStep", t, &e))?;
    }
    Ok(trace)
}
