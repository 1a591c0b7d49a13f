//! The runner's FMI 3.0 Co-Simulation importer, beside the FMI 2.0 one ([`crate::fmi2`]):
//! the same unpacking and loading, the FMI 3.0 modelDescription (typed variables:
//! Float64, Int32, Enumeration through fmi3Get/SetInt64, Boolean as a byte) and the
//! `fmi3*` C signatures, written here from the standard. The loop calls the same methods
//! as on an FMI 2.0 instance ([`crate::sim::Instance`]); as the scheduler of an FMU with
//! Scheduled Execution ([`act_as_scheduler`]) a step activates its clock's tick.

// The FMI status constants keep their C names, also in patterns.
#![allow(non_upper_case_globals, non_camel_case_types)]

use std::collections::HashSet;
use std::ffi::{c_char, c_void, CStr, CString};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use serde::Deserialize;

use crate::error::{Error, Result};
use crate::fmi2::{file_uri, symbol, unpack, ModelDescription, ModelVariable, VarType};

type fmi3Instance = *mut c_void;
type fmi3Status = std::os::raw::c_uint;
type fmi3String = *const c_char;
type fmi3Boolean = u8;
type VR = u32;
const fmi3Warning: fmi3Status = 1;

type Logger = unsafe extern "C" fn(*mut c_void, fmi3Status, fmi3String, fmi3String);
type Instantiate = unsafe extern "C" fn(
    fmi3String,
    fmi3String,
    fmi3String,
    fmi3Boolean,
    fmi3Boolean,
    fmi3Boolean,
    fmi3Boolean,
    *const VR,
    usize,
    *mut c_void,
    Option<Logger>,
    *const c_void,
) -> fmi3Instance;
type InstantiateScheduled = unsafe extern "C" fn(
    fmi3String,
    fmi3String,
    fmi3String,
    fmi3Boolean,
    fmi3Boolean,
    *mut c_void,
    Option<Logger>,
    *const c_void,
    *const c_void,
    *const c_void,
) -> fmi3Instance;
type Activate = unsafe extern "C" fn(fmi3Instance, VR, f64) -> fmi3Status;
type FreeInstance = unsafe extern "C" fn(fmi3Instance);
type SetDebugLogging = unsafe extern "C" fn(fmi3Instance, fmi3Boolean, usize, *const fmi3String) -> fmi3Status;
type EnterInit = unsafe extern "C" fn(fmi3Instance, fmi3Boolean, f64, f64, fmi3Boolean, f64) -> fmi3Status;
type Simple = unsafe extern "C" fn(fmi3Instance) -> fmi3Status;
type Get<T> = unsafe extern "C" fn(fmi3Instance, *const VR, usize, *mut T, usize) -> fmi3Status;
type Set<T> = unsafe extern "C" fn(fmi3Instance, *const VR, usize, *const T, usize) -> fmi3Status;
type DoStep = unsafe extern "C" fn(
    fmi3Instance,
    f64,
    f64,
    fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Boolean,
    *mut f64,
) -> fmi3Status;
type GetVersion = unsafe extern "C" fn() -> *const c_char;

/// The FMI 3.0 platform folder of this host and the library suffix.
const PLATFORM: (&str, &str) = if cfg!(all(target_os = "linux", target_arch = "x86_64")) {
    ("x86_64-linux", "so")
} else if cfg!(all(target_os = "linux", target_arch = "aarch64")) {
    ("aarch64-linux", "so")
} else if cfg!(all(target_os = "windows", target_pointer_width = "64")) {
    ("x86_64-windows", "dll")
} else if cfg!(all(target_os = "macos", target_arch = "aarch64")) {
    ("aarch64-darwin", "dylib")
} else if cfg!(target_os = "macos") {
    ("x86_64-darwin", "dylib")
} else {
    ("x86-linux", "so")
};

struct Api {
    instantiate: Instantiate,
    instantiate_scheduled: InstantiateScheduled,
    activate: Activate,
    free_instance: FreeInstance,
    set_debug_logging: SetDebugLogging,
    enter_initialization_mode: EnterInit,
    exit_initialization_mode: Simple,
    terminate: Simple,
    reset: Simple,
    get_float64: Get<f64>,
    set_float64: Set<f64>,
    get_int32: Get<i32>,
    set_int32: Set<i32>,
    get_int64: Get<i64>,
    set_int64: Set<i64>,
    get_boolean: Get<fmi3Boolean>,
    set_boolean: Set<fmi3Boolean>,
    do_step: DoStep,
    library: Option<libloading::Library>,
    dir: PathBuf,
}

impl Drop for Api {
    fn drop(&mut self) {
        drop(self.library.take());
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// The FMI 3.0 modelDescription.xml as the runner reads it: the variables under the FMI 2.0
/// importer's kinds (Float64 is Real, Int32 and Enumeration are Integer), the
/// instantiationToken where FMI 2.0 has the GUID, and which Integers are enumerations.
pub fn parse_description(xml: &str) -> Result<(ModelDescription, HashSet<u32>, Option<Clock>)> {
    #[derive(Deserialize)]
    struct Md {
        #[serde(rename = "@fmiVersion")]
        fmi_version: String,
        #[serde(rename = "@modelName")]
        model_name: String,
        #[serde(rename = "@instantiationToken")]
        token: String,
        #[serde(rename = "CoSimulation")]
        co_simulation: Option<Cs>,
        #[serde(rename = "ScheduledExecution")]
        scheduled_execution: Option<Cs>,
        #[serde(rename = "ModelVariables", default)]
        model_variables: Mv,
    }
    #[derive(Deserialize)]
    struct Cs {
        #[serde(rename = "@modelIdentifier")]
        model_identifier: String,
    }
    #[derive(Deserialize, Default)]
    struct Mv {
        #[serde(rename = "$value", default)]
        list: Vec<V>,
    }
    #[derive(Deserialize)]
    enum V {
        Float64(Attrs),
        Int32(Attrs),
        Enumeration(Attrs),
        Boolean(Attrs),
        Clock(ClockAttrs),
        #[serde(other)]
        Other,
    }
    #[derive(Deserialize)]
    struct ClockAttrs {
        #[serde(rename = "@valueReference")]
        value_reference: u32,
        #[serde(rename = "@intervalDecimal")]
        interval: Option<f64>,
    }
    #[derive(Deserialize)]
    struct Attrs {
        #[serde(rename = "@name")]
        name: String,
        #[serde(rename = "@valueReference")]
        value_reference: u32,
        #[serde(rename = "@start")]
        start: Option<String>,
    }
    let md: Md = quick_xml::de::from_str(xml).map_err(|e| Error::import_because("modelDescription.xml", e))?;
    if md.fmi_version != "3.0" {
        return Err(Error::import(format!(
            "modelDescription.xml declares fmiVersion {:?}; this importer reads FMI 3.0",
            md.fmi_version
        )));
    }
    let cs = md
        .co_simulation
        .ok_or_else(|| Error::import("modelDescription.xml has no <CoSimulation> element: not a Co-Simulation FMU"))?;
    let mut variables = Vec::new();
    let mut enumerations = HashSet::new();
    let mut clock = None;
    for v in md.model_variables.list {
        let (kind, a) = match v {
            V::Float64(a) => (VarType::Real, a),
            V::Int32(a) => (VarType::Integer, a),
            V::Enumeration(a) => {
                enumerations.insert(a.value_reference);
                (VarType::Integer, a)
            }
            V::Boolean(a) => (VarType::Boolean, a),
            V::Clock(c) => {
                if let (Some(interval), true) = (c.interval, md.scheduled_execution.is_some()) {
                    clock = Some(Clock { value_reference: c.value_reference, interval });
                }
                continue;
            }
            V::Other => continue,
        };
        let start = match (kind, &a.start) {
            (VarType::Real, Some(s)) => Some(
                s.trim()
                    .parse::<f64>()
                    .map_err(|e| Error::import_because(format!("variable {}: start {s:?}", a.name), e))?,
            ),
            _ => None,
        };
        variables.push(ModelVariable { name: a.name, value_reference: a.value_reference, kind, start });
    }
    Ok((
        ModelDescription {
            model_name: md.model_name,
            guid: md.token,
            model_identifier: cs.model_identifier,
            variables,
        },
        enumerations,
        clock,
    ))
}

/// The periodic input clock of an FMU with Scheduled Execution.
#[derive(Clone, Copy, Debug)]
pub struct Clock {
    pub value_reference: u32,
    pub interval: f64,
}

static SCHEDULER: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Whether the runner acts as the scheduler of FMUs that have Scheduled Execution (set once
/// by the command line, `--fmi 3se`): their instances are made for Scheduled Execution and
/// each step of the loop activates the clock's tick instead of calling fmi3DoStep.
pub fn act_as_scheduler(on: bool) {
    SCHEDULER.store(on, std::sync::atomic::Ordering::Relaxed);
}

/// An imported FMI 3.0 FMU: its description and its loaded binary.
pub struct Fmu {
    pub description: ModelDescription,
    enumerations: Arc<HashSet<u32>>,
    clock: Option<Clock>,
    path: PathBuf,
    api: Arc<Api>,
}

impl Fmu {
    pub fn load(path: &Path) -> Result<Fmu> {
        if !path.exists() {
            return Err(Error::import(format!("{} not found: build it with ./package.sh", path.display())));
        }
        let invalid = |e: Error| e.context(format!("{} is not a valid FMI 3.0 FMU", path.display()));
        let dir = unpack(path).map_err(invalid)?;
        let result = Self::load_unpacked(path, &dir).map_err(invalid);
        if result.is_err() {
            let _ = std::fs::remove_dir_all(&dir);
        }
        result
    }

    fn load_unpacked(path: &Path, dir: &Path) -> Result<Fmu> {
        let xml = std::fs::read_to_string(dir.join("modelDescription.xml"))
            .map_err(Error::io("no readable modelDescription.xml"))?;
        let (description, enumerations, clock) = parse_description(&xml)?;
        let (platform, suffix) = PLATFORM;
        let so = dir.join("binaries").join(platform).join(format!("{}.{suffix}", description.model_identifier));
        if !so.exists() {
            return Err(Error::import(format!("no binary for this platform ({})", so.display())));
        }
        // SAFETY: loading runs the library's initialisers; an FMU binary is trusted code
        // the user asked to simulate.
        let lib = unsafe { libloading::Library::new(&so) }
            .map_err(|e| Error::import_because(format!("cannot load {}", so.display()), e))?;
        // SAFETY: each type is the signature of the named function in the FMI 3.0 headers.
        let api = unsafe {
            let version: GetVersion = symbol(&lib, &so, "fmi3GetVersion")?;
            let v = CStr::from_ptr(version()).to_string_lossy().into_owned();
            if v != "3.0" {
                return Err(Error::import(format!("{}: fmi3GetVersion {v:?}; expected \"3.0\"", so.display())));
            }
            Api {
                instantiate: symbol(&lib, &so, "fmi3InstantiateCoSimulation")?,
                instantiate_scheduled: symbol(&lib, &so, "fmi3InstantiateScheduledExecution")?,
                activate: symbol(&lib, &so, "fmi3ActivateModelPartition")?,
                free_instance: symbol(&lib, &so, "fmi3FreeInstance")?,
                set_debug_logging: symbol(&lib, &so, "fmi3SetDebugLogging")?,
                enter_initialization_mode: symbol(&lib, &so, "fmi3EnterInitializationMode")?,
                exit_initialization_mode: symbol(&lib, &so, "fmi3ExitInitializationMode")?,
                terminate: symbol(&lib, &so, "fmi3Terminate")?,
                reset: symbol(&lib, &so, "fmi3Reset")?,
                get_float64: symbol(&lib, &so, "fmi3GetFloat64")?,
                set_float64: symbol(&lib, &so, "fmi3SetFloat64")?,
                get_int32: symbol(&lib, &so, "fmi3GetInt32")?,
                set_int32: symbol(&lib, &so, "fmi3SetInt32")?,
                get_int64: symbol(&lib, &so, "fmi3GetInt64")?,
                set_int64: symbol(&lib, &so, "fmi3SetInt64")?,
                get_boolean: symbol(&lib, &so, "fmi3GetBoolean")?,
                set_boolean: symbol(&lib, &so, "fmi3SetBoolean")?,
                do_step: symbol(&lib, &so, "fmi3DoStep")?,
                library: Some(lib),
                dir: dir.to_path_buf(),
            }
        };
        Ok(Fmu {
            description,
            enumerations: Arc::new(enumerations),
            clock,
            path: path.to_path_buf(),
            api: Arc::new(api),
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// A new Co-Simulation instance (no event mode, no early return, no intermediate update).
    pub fn instantiate(&self, instance_name: &str, logging_on: bool) -> Result<Instance> {
        let env = Box::new(Environment { last: Mutex::new(None) });
        let name = CString::new(instance_name).map_err(|_| Error::Call("instance name with a NUL byte".into()))?;
        let token = CString::new(self.description.guid.as_str())
            .map_err(|_| Error::Call("instantiationToken with a NUL byte".into()))?;
        let resources = CString::new(file_uri(&self.api.dir.join("resources")))
            .map_err(|_| Error::Call("path with a NUL byte".into()))?;
        let scheduled = self.clock.filter(|_| SCHEDULER.load(std::sync::atomic::Ordering::Relaxed));
        let env_ptr = &*env as *const Environment as *mut c_void;
        // SAFETY: every pointer is valid for the call; env outlives the instance.
        let instance = unsafe {
            if scheduled.is_some() {
                (self.api.instantiate_scheduled)(
                    name.as_ptr(),
                    token.as_ptr(),
                    resources.as_ptr(),
                    0,
                    logging_on as fmi3Boolean,
                    env_ptr,
                    Some(logger),
                    std::ptr::null(),
                    std::ptr::null(),
                    std::ptr::null(),
                )
            } else {
                (self.api.instantiate)(
                    name.as_ptr(),
                    token.as_ptr(),
                    resources.as_ptr(),
                    0,
                    logging_on as fmi3Boolean,
                    0,
                    0,
                    std::ptr::null(),
                    0,
                    env_ptr,
                    Some(logger),
                    std::ptr::null(),
                )
            }
        };
        if instance.is_null() {
            return Err(Error::Fmi {
                function: if scheduled.is_some() {
                    "fmi3InstantiateScheduledExecution"
                } else {
                    "fmi3InstantiateCoSimulation"
                },
                instance: format!("{instance_name} ({})", self.path.display()),
                status: "NULL".into(),
                log: env.take_last(),
            });
        }
        Ok(Instance {
            instance,
            api: self.api.clone(),
            enumerations: self.enumerations.clone(),
            scheduled,
            env,
            name: instance_name.to_string(),
            start: 0.0,
            stop: None,
            tolerance: None,
        })
    }
}

struct Environment {
    last: Mutex<Option<String>>,
}

impl Environment {
    fn take_last(&self) -> Option<String> {
        self.last.lock().ok().and_then(|mut l| l.take())
    }
}

fn status_name(s: fmi3Status) -> String {
    match s {
        0 => "fmi3OK".into(),
        1 => "fmi3Warning".into(),
        2 => "fmi3Discard".into(),
        3 => "fmi3Error".into(),
        4 => "fmi3Fatal".into(),
        other => format!("status {other} (not an fmi3Status)"),
    }
}

unsafe extern "C" fn logger(env: *mut c_void, status: fmi3Status, category: fmi3String, message: fmi3String) {
    let text = |p: fmi3String| {
        if p.is_null() {
            String::new()
        } else {
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    let (category, message) = (text(category), text(message));
    eprintln!("{} {category}: {message}", status_name(status));
    if status >= fmi3Warning && !env.is_null() {
        // SAFETY: env is the Environment this importer passed for this instance.
        let env = unsafe { &*(env as *const Environment) };
        if let Ok(mut last) = env.last.lock() {
            *last = Some(message);
        }
    }
}

/// One FMI 3.0 Co-Simulation instance with the FMI 2.0 instance's methods. FMI 3.0 has no
/// fmi2SetupExperiment: its arguments are kept for fmi3EnterInitializationMode.
pub struct Instance {
    instance: fmi3Instance,
    api: Arc<Api>,
    enumerations: Arc<HashSet<u32>>,
    /// A Scheduled Execution instance's clock: each step activates its tick.
    scheduled: Option<Clock>,
    env: Box<Environment>,
    name: String,
    start: f64,
    stop: Option<f64>,
    tolerance: Option<f64>,
}

// SAFETY: as for the FMI 2.0 instance: one thread at a time, enforced by `&mut self`.
unsafe impl Send for Instance {}

impl Instance {
    #[inline(always)]
    fn check(&self, function: &'static str, status: fmi3Status) -> Result<()> {
        if status <= fmi3Warning {
            Ok(())
        } else {
            Err(self.failure(function, status))
        }
    }

    #[cold]
    #[inline(never)]
    fn failure(&self, function: &'static str, status: fmi3Status) -> Error {
        Error::Fmi { function, instance: self.name.clone(), status: status_name(status), log: self.env.take_last() }
    }

    fn lengths(function: &'static str, vrs: usize, values: usize) -> Result<()> {
        if vrs == values {
            Ok(())
        } else {
            Err(Error::Call(format!("{function}: {vrs} value references but {values} values")))
        }
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Result<()> {
        let c: Vec<CString> = categories
            .iter()
            .map(|s| CString::new(*s).map_err(|_| Error::Call("category with NUL".into())))
            .collect::<Result<_, _>>()?;
        let p: Vec<fmi3String> = c.iter().map(|s| s.as_ptr()).collect();
        // SAFETY: p holds c.len() valid C strings for the duration of the call.
        let s = unsafe { (self.api.set_debug_logging)(self.instance, on as fmi3Boolean, p.len(), p.as_ptr()) };
        self.check("fmi3SetDebugLogging", s)
    }

    pub fn setup_experiment(&mut self, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> Result<()> {
        (self.tolerance, self.start, self.stop) = (tolerance, start, stop);
        Ok(())
    }

    pub fn enter_initialization_mode(&mut self) -> Result<()> {
        // SAFETY: a live instance.
        let s = unsafe {
            (self.api.enter_initialization_mode)(
                self.instance,
                self.tolerance.is_some() as fmi3Boolean,
                self.tolerance.unwrap_or(0.0),
                self.start,
                self.stop.is_some() as fmi3Boolean,
                self.stop.unwrap_or(0.0),
            )
        };
        self.check("fmi3EnterInitializationMode", s)
    }

    pub fn exit_initialization_mode(&mut self) -> Result<()> {
        // SAFETY: a live instance.
        let s = unsafe { (self.api.exit_initialization_mode)(self.instance) };
        self.check("fmi3ExitInitializationMode", s)
    }

    pub fn terminate(&mut self) -> Result<()> {
        // SAFETY: a live instance.
        let s = unsafe { (self.api.terminate)(self.instance) };
        self.check("fmi3Terminate", s)
    }

    pub fn reset(&mut self) -> Result<()> {
        // SAFETY: a live instance.
        let s = unsafe { (self.api.reset)(self.instance) };
        self.check("fmi3Reset", s)
    }

    #[inline(always)]
    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<()> {
        Self::lengths("fmi3GetFloat64", vrs.len(), values.len())?;
        // SAFETY: both slices have vrs.len() elements.
        let s = unsafe {
            (self.api.get_float64)(self.instance, vrs.as_ptr(), vrs.len(), values.as_mut_ptr(), values.len())
        };
        self.check("fmi3GetFloat64", s)
    }

    #[inline(always)]
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<()> {
        Self::lengths("fmi3SetFloat64", vrs.len(), values.len())?;
        // SAFETY: both slices have vrs.len() elements.
        let s =
            unsafe { (self.api.set_float64)(self.instance, vrs.as_ptr(), vrs.len(), values.as_ptr(), values.len()) };
        self.check("fmi3SetFloat64", s)
    }

    /// Int32 variables through fmi3GetInt32, enumerations through fmi3GetInt64, one call each.
    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<()> {
        Self::lengths("fmi3GetInt32", vrs.len(), values.len())?;
        for (vr, v) in vrs.iter().zip(values.iter_mut()) {
            if self.enumerations.contains(vr) {
                let mut x = 0i64;
                // SAFETY: one value reference, one value.
                let s = unsafe { (self.api.get_int64)(self.instance, vr, 1, &mut x, 1) };
                self.check("fmi3GetInt64", s)?;
                *v = i32::try_from(x).map_err(|_| Error::Call(format!("fmi3GetInt64: {x} is not an i32")))?;
            } else {
                // SAFETY: one value reference, one value.
                let s = unsafe { (self.api.get_int32)(self.instance, vr, 1, v, 1) };
                self.check("fmi3GetInt32", s)?;
            }
        }
        Ok(())
    }

    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<()> {
        Self::lengths("fmi3SetInt32", vrs.len(), values.len())?;
        for (vr, &v) in vrs.iter().zip(values) {
            // SAFETY: one value reference, one value.
            if self.enumerations.contains(vr) {
                let s = unsafe { (self.api.set_int64)(self.instance, vr, 1, &(v as i64), 1) };
                self.check("fmi3SetInt64", s)?;
            } else {
                let s = unsafe { (self.api.set_int32)(self.instance, vr, 1, &v, 1) };
                self.check("fmi3SetInt32", s)?;
            }
        }
        Ok(())
    }

    pub fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> Result<()> {
        Self::lengths("fmi3GetBoolean", vrs.len(), values.len())?;
        let mut raw = vec![0u8; values.len()];
        // SAFETY: both slices have vrs.len() elements.
        let s = unsafe { (self.api.get_boolean)(self.instance, vrs.as_ptr(), vrs.len(), raw.as_mut_ptr(), raw.len()) };
        self.check("fmi3GetBoolean", s)?;
        for (v, r) in values.iter_mut().zip(raw) {
            *v = r != 0;
        }
        Ok(())
    }

    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<()> {
        Self::lengths("fmi3SetBoolean", vrs.len(), values.len())?;
        let raw: Vec<u8> = values.iter().map(|&b| b as u8).collect();
        // SAFETY: both slices have vrs.len() elements.
        let s = unsafe { (self.api.set_boolean)(self.instance, vrs.as_ptr(), vrs.len(), raw.as_ptr(), raw.len()) };
        self.check("fmi3SetBoolean", s)
    }

    /// fmi3DoStep; an FMU that asks for event handling, termination or returns early is an
    /// error here (the runner's FMUs declare none of these).
    #[inline(always)]
    pub fn do_step(&mut self, t: f64, h: f64, no_set_prior_state: bool) -> Result<()> {
        if let Some(clock) = self.scheduled {
            return self.activate(clock, t, h);
        }
        let (mut event, mut terminate, mut early, mut reached) = (0u8, 0u8, 0u8, f64::NAN);
        // SAFETY: a live instance; the four out-arguments are valid.
        let s = unsafe {
            (self.api.do_step)(
                self.instance,
                t,
                h,
                no_set_prior_state as fmi3Boolean,
                &mut event,
                &mut terminate,
                &mut early,
                &mut reached,
            )
        };
        self.check("fmi3DoStep", s)?;
        if event != 0 || terminate != 0 || early != 0 {
            return Err(Error::Call(format!(
                "{}: fmi3DoStep at t = {t}: eventHandlingNeeded {event}, terminateSimulation {terminate}, earlyReturn \
                 {early} (lastSuccessfulTime {reached}): not handled by this master",
                self.name
            )));
        }
        Ok(())
    }
}

impl Instance {
    /// The scheduler's step: the clock ticks once per step, so the step must be its interval.
    fn activate(&mut self, clock: Clock, t: f64, h: f64) -> Result<()> {
        if h != clock.interval {
            return Err(Error::Call(format!(
                "{}: a step of {h} s, but the clock ticks every {} s: as the scheduler the runner steps at the interval",
                self.name, clock.interval
            )));
        }
        // SAFETY: a live instance.
        let s = unsafe { (self.api.activate)(self.instance, clock.value_reference, t) };
        self.check("fmi3ActivateModelPartition", s)
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        // SAFETY: the instance is live and freed once; env outlives it.
        unsafe { (self.api.free_instance)(self.instance) };
    }
}
