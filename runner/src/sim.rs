//! One FMU instance addressed by variable names, through the runner's own importer
//! ([`crate::fmi2`]); value references come from the modelDescription.xml the FMU ships.

use std::collections::HashMap;
use std::path::Path;

use crate::error::{Error, Result};
pub use crate::fmi2::VarType;
use crate::fmi2::{Fmu, Instance};

/// Imports an FMU, with a message that says what to do when it is missing.
pub fn import_fmu(path: &Path) -> Result<Fmu> {
    Fmu::load(path)
}

pub struct Sim {
    pub instance: Instance,
    vrs: HashMap<String, (u32, VarType)>,
    pub time: f64,
}

impl Sim {
    pub fn new(fmu: &Fmu, instance_name: &str) -> Result<Sim> {
        let vrs = fmu.description.variables.iter().map(|v| (v.name.clone(), (v.value_reference, v.kind))).collect();
        // Warnings and errors reach the log; not the per-call trace (logCalls), which would
        // format a message on every call of the loop.
        let mut instance = fmu.instantiate(instance_name, false)?;
        instance.set_debug_logging(true, &["logStatusWarning", "logStatusError", "logStatusFatal"])?;
        Ok(Sim { instance, vrs, time: 0.0 })
    }

    pub fn has(&self, name: &str) -> Option<VarType> {
        self.vrs.get(name).map(|v| v.1)
    }

    fn lookup(&self, name: &str) -> Result<u32> {
        self.vrs
            .get(name)
            .map(|v| v.0)
            .ok_or_else(|| Error::Call(format!("{}: no variable {name} in modelDescription.xml", self.instance.name())))
    }

    pub fn vr(&self, name: &str) -> u32 {
        self.lookup(name).unwrap_or_else(|e| panic!("{e}"))
    }

    /// Value references of several variables, for repeated batched Get/Set; an error names
    /// the first unknown one.
    pub fn try_vrs(&self, names: &[&str]) -> Result<Vec<u32>> {
        names.iter().map(|n| self.lookup(n)).collect()
    }

    /// Value references of several variables, for repeated batched Get/Set.
    pub fn vrs(&self, names: &[&str]) -> Vec<u32> {
        names.iter().map(|n| self.vr(n)).collect()
    }

    pub fn try_set(&mut self, name: &str, value: f64) -> Result<()> {
        let vr = self.lookup(name)?;
        self.instance.set_real(&[vr], &[value]).map_err(|e| e.context(format!("set {name} = {value}")))
    }

    pub fn set(&mut self, name: &str, value: f64) {
        self.try_set(name, value).unwrap_or_else(|e| panic!("{e}"))
    }

    pub fn set_integer(&mut self, name: &str, value: i32) -> Result<()> {
        let vr = self.lookup(name)?;
        self.instance.set_integer(&[vr], &[value]).map_err(|e| e.context(format!("set {name} = {value}")))
    }

    pub fn set_bool(&mut self, name: &str, value: bool) -> Result<()> {
        let vr = self.lookup(name)?;
        self.instance.set_boolean(&[vr], &[value]).map_err(|e| e.context(format!("set {name} = {value}")))
    }

    pub fn try_get(&mut self, name: &str) -> Result<f64> {
        let vr = self.lookup(name)?;
        let mut v = [f64::NAN];
        self.instance.get_real(&[vr], &mut v).map_err(|e| e.context(format!("get {name}")))?;
        Ok(v[0])
    }

    pub fn get(&mut self, name: &str) -> f64 {
        self.try_get(name).unwrap_or_else(|e| panic!("{e}"))
    }

    pub fn get_many(&mut self, names: &[&str]) -> Result<Vec<f64>> {
        let vrs = names.iter().map(|n| self.lookup(n)).collect::<Result<Vec<u32>>>()?;
        let mut v = vec![f64::NAN; names.len()];
        self.instance.get_real(&vrs, &mut v)?;
        Ok(v)
    }

    /// fmi2SetupExperiment, fmi2EnterInitializationMode, fmi2ExitInitializationMode.
    pub fn start(&mut self) -> Result<()> {
        self.instance.setup_experiment(None, 0.0, None)?;
        self.instance.enter_initialization_mode()?;
        self.instance.exit_initialization_mode()?;
        self.time = 0.0;
        Ok(())
    }

    pub fn step(&mut self, h: f64) -> Result<()> {
        self.instance.do_step(self.time, h, true).map_err(|e| e.context(format!("at t = {}", self.time)))?;
        self.time += h;
        Ok(())
    }
}
