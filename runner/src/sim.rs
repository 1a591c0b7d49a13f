//! One FMU instance addressed by variable names, through the runner's own importers
//! ([`crate::fmi2`], [`crate::fmi3`]); value references come from the modelDescription.xml
//! the FMU ships.

use std::collections::HashMap;
use std::path::Path;

use crate::error::{Error, Result};
use crate::fmi2::ModelDescription;
pub use crate::fmi2::VarType;

/// An imported FMU of either FMI version, with the description the loop reads.
pub struct Fmu {
    pub description: ModelDescription,
    imported: Imported,
}

enum Imported {
    Fmi2(crate::fmi2::Fmu),
    Fmi3(crate::fmi3::Fmu),
}

impl Fmu {
    /// The FMI version of the archive (2 or 3).
    pub fn fmi_version(&self) -> u8 {
        match self.imported {
            Imported::Fmi2(_) => 2,
            Imported::Fmi3(_) => 3,
        }
    }

    pub fn instantiate(&self, instance_name: &str, logging_on: bool) -> Result<Instance> {
        Ok(match &self.imported {
            Imported::Fmi2(f) => Instance::Fmi2(f.instantiate(instance_name, logging_on)?),
            Imported::Fmi3(f) => Instance::Fmi3(f.instantiate(instance_name, logging_on)?),
        })
    }
}

/// Imports an FMU, FMI 2.0 or FMI 3.0 as its modelDescription.xml declares, with a message
/// that says what to do when it is missing.
pub fn import_fmu(path: &Path) -> Result<Fmu> {
    match crate::fmi2::Fmu::load(path) {
        Ok(f) => Ok(Fmu { description: f.description.clone(), imported: Imported::Fmi2(f) }),
        Err(e2) => match crate::fmi3::Fmu::load(path) {
            Ok(f) => Ok(Fmu { description: f.description.clone(), imported: Imported::Fmi3(f) }),
            // Not an FMI 3.0 archive either: the FMI 2.0 importer's reason.
            Err(_) => Err(e2),
        },
    }
}

/// An instance of either version; the loop calls the same methods on both.
pub enum Instance {
    Fmi2(crate::fmi2::Instance),
    Fmi3(crate::fmi3::Instance),
}

macro_rules! forward {
    ($($(#[$a:meta])* fn $name:ident(&mut self $(, $arg:ident: $ty:ty)*) -> $ret:ty;)*) => {
        $(
            $(#[$a])*
            pub fn $name(&mut self $(, $arg: $ty)*) -> $ret {
                match self {
                    Instance::Fmi2(i) => i.$name($($arg),*),
                    Instance::Fmi3(i) => i.$name($($arg),*),
                }
            }
        )*
    };
}

impl Instance {
    pub fn name(&self) -> &str {
        match self {
            Instance::Fmi2(i) => i.name(),
            Instance::Fmi3(i) => i.name(),
        }
    }

    forward! {
        fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Result<()>;
        fn setup_experiment(&mut self, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> Result<()>;
        fn enter_initialization_mode(&mut self) -> Result<()>;
        fn exit_initialization_mode(&mut self) -> Result<()>;
        fn terminate(&mut self) -> Result<()>;
        fn reset(&mut self) -> Result<()>;
        #[inline(always)]
        fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<()>;
        #[inline(always)]
        fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<()>;
        fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<()>;
        fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<()>;
        fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> Result<()>;
        fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<()>;
        #[inline(always)]
        fn do_step(&mut self, t: f64, h: f64, no_set_prior_state: bool) -> Result<()>;
    }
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
