//! One FMU instance addressed by variable names, through the `fmi` crate: the tests' second
//! importer, independent of this project's exporter and of the runner's own importer;
//! value references come from the modelDescription.xml the FMU ships.

use std::collections::HashMap;
use std::path::Path;

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::traits::FmiImport;

/// Imports an FMU, with a message that says what to do when it is missing.
pub fn import_fmu(path: &Path) -> Result<Fmi2Import, String> {
    if !path.exists() {
        return Err(format!("{} not found: build it with ./package.sh", path.display()));
    }
    fmi::import::from_path::<Fmi2Import>(path)
        .map_err(|e| format!("{} is not a valid FMI 2.0 FMU: {e}", path.display()))
}

/// The kind of a variable as the model description declares it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
    Other,
}

pub struct Sim {
    pub instance: InstanceCS,
    vrs: HashMap<String, (u32, VarType)>,
    pub time: f64,
}

impl Sim {
    pub fn new(import: &Fmi2Import, instance_name: &str) -> Result<Sim, String> {
        use fmi::schema::fmi2::ScalarVariableElement as E;
        let vrs = import
            .model_description()
            .get_model_variables()
            .map(|v| {
                let t = match v.elem {
                    E::Real(_) => VarType::Real,
                    E::Integer(_) => VarType::Integer,
                    E::Boolean(_) => VarType::Boolean,
                    _ => VarType::Other,
                };
                (v.name.clone(), (v.value_reference, t))
            })
            .collect();
        // Warnings and errors reach the log; not the per-call trace (logCalls), which would
        // format a message on every call of the loop.
        let mut instance =
            import.instantiate_cs(instance_name, false, false).map_err(|e| format!("fmi2Instantiate: {e}"))?;
        instance
            .set_debug_logging(true, &["logStatusWarning", "logStatusError", "logStatusFatal"])
            .map_err(|e| format!("fmi2SetDebugLogging: {e}"))?;
        Ok(Sim { instance, vrs, time: 0.0 })
    }

    pub fn has(&self, name: &str) -> Option<VarType> {
        self.vrs.get(name).map(|v| v.1)
    }

    pub fn vr(&self, name: &str) -> u32 {
        self.vrs.get(name).unwrap_or_else(|| panic!("no variable {name} in modelDescription.xml")).0
    }

    /// Value references of several variables, for repeated batched Get/Set.
    pub fn vrs(&self, names: &[&str]) -> Vec<u32> {
        names.iter().map(|n| self.vr(n)).collect()
    }

    pub fn try_set(&mut self, name: &str, value: f64) -> bool {
        let vr = self.vr(name);
        self.instance.set_real(&[vr], &[value]).is_ok()
    }

    pub fn set(&mut self, name: &str, value: f64) {
        assert!(self.try_set(name, value), "set {name} = {value} refused");
    }

    pub fn set_integer(&mut self, name: &str, value: i32) {
        let vr = self.vr(name);
        self.instance.set_integer(&[vr], &[value]).unwrap_or_else(|e| panic!("set {name}: {e}"));
    }

    pub fn set_bool(&mut self, name: &str, value: bool) {
        let vr = self.vr(name);
        self.instance.set_boolean(&[vr], &[value as i32]).unwrap_or_else(|e| panic!("set {name}: {e}"));
    }

    pub fn get(&mut self, name: &str) -> f64 {
        let vr = self.vr(name);
        let mut v = [f64::NAN];
        self.instance.get_real(&[vr], &mut v).unwrap_or_else(|e| panic!("get {name}: {e}"));
        v[0]
    }

    pub fn get_many(&mut self, names: &[&str]) -> Vec<f64> {
        let vrs: Vec<u32> = names.iter().map(|n| self.vr(n)).collect();
        let mut v = vec![f64::NAN; names.len()];
        self.instance.get_real(&vrs, &mut v).expect("fmi2GetReal");
        v
    }

    pub fn get_bool(&mut self, name: &str) -> bool {
        let vr = self.vr(name);
        let mut v = [0];
        self.instance.get_boolean(&[vr], &mut v).unwrap_or_else(|e| panic!("get {name}: {e}"));
        v[0] != 0
    }

    /// Sets the parameters, then initialises for a run from 0 without stop time.
    pub fn initialise(&mut self, reals: &[(&str, f64)], booleans: &[(&str, bool)]) {
        for &(n, v) in reals {
            self.set(n, v);
        }
        for &(n, v) in booleans {
            self.set_bool(n, v);
        }
        self.start().expect("initialisation");
    }

    /// fmi2SetupExperiment, fmi2EnterInitializationMode, fmi2ExitInitializationMode.
    pub fn start(&mut self) -> Result<(), String> {
        self.instance.setup_experiment(None, 0.0, None).map_err(|e| format!("fmi2SetupExperiment: {e}"))?;
        self.instance.enter_initialization_mode().map_err(|e| format!("fmi2EnterInitializationMode: {e}"))?;
        self.instance.exit_initialization_mode().map_err(|e| format!("fmi2ExitInitializationMode: {e}"))?;
        self.time = 0.0;
        Ok(())
    }

    pub fn step(&mut self, h: f64) {
        self.instance.do_step(self.time, h, true).unwrap_or_else(|e| panic!("fmi2DoStep at {}: {e}", self.time));
        self.time += h;
    }

    /// `n` steps of `h`, with communication points computed as k*h like most masters.
    pub fn run(&mut self, h: f64, n: usize) {
        let t0 = self.time;
        for k in 0..n {
            let t = t0 + k as f64 * h;
            self.instance.do_step(t, h, true).unwrap_or_else(|e| panic!("fmi2DoStep at {t}: {e}"));
        }
        self.time = t0 + n as f64 * h;
    }
}
