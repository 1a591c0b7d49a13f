//! The runner's own FMI 2.0 Co-Simulation importer: unpacks the `.fmu`, reads the value
//! references from its modelDescription.xml, loads the binary with `libloading` and calls
//! the C functions through the FMI types of the `fmu` crate (no bindgen, no C compiler).
//! Every status is checked; an error names the function, the status and the FMU's last
//! log message. The tests keep the independent `fmi` crate as a second importer.

// The FMI status constants keep their C names, also in patterns.
#![allow(non_upper_case_globals)]

use std::ffi::{c_char, c_void, CStr, CString};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use fmu::types::*;
use serde::Deserialize;

use crate::error::{Error, Result};

/// The kind of a variable as the model description declares it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
    Other,
}

/// One `ScalarVariable` of the model description.
#[derive(Clone, Debug)]
pub struct ModelVariable {
    pub name: String,
    pub value_reference: u32,
    pub kind: VarType,
    /// The start value of a Real, if declared.
    pub start: Option<f64>,
}

/// What the runner reads from modelDescription.xml.
#[derive(Clone, Debug)]
pub struct ModelDescription {
    pub model_name: String,
    pub guid: String,
    pub model_identifier: String,
    pub variables: Vec<ModelVariable>,
}

impl ModelDescription {
    pub fn parse(xml: &str) -> Result<ModelDescription> {
        #[derive(Deserialize)]
        struct Md {
            #[serde(rename = "@fmiVersion")]
            fmi_version: String,
            #[serde(rename = "@modelName")]
            model_name: String,
            #[serde(rename = "@guid")]
            guid: String,
            #[serde(rename = "CoSimulation")]
            co_simulation: Option<Cs>,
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
            #[serde(rename = "ScalarVariable", default)]
            list: Vec<Sv>,
        }
        #[derive(Deserialize)]
        struct Sv {
            #[serde(rename = "@name")]
            name: String,
            #[serde(rename = "@valueReference")]
            value_reference: u32,
            #[serde(rename = "Real")]
            real: Option<Start>,
            #[serde(rename = "Integer")]
            integer: Option<Start>,
            #[serde(rename = "Boolean")]
            boolean: Option<Start>,
            #[serde(rename = "Enumeration")]
            enumeration: Option<Start>,
        }
        #[derive(Deserialize)]
        struct Start {
            #[serde(rename = "@start")]
            start: Option<String>,
        }
        let md: Md = quick_xml::de::from_str(xml).map_err(|e| Error::import_because("modelDescription.xml", e))?;
        if md.fmi_version != "2.0" {
            return Err(Error::import(format!(
                "modelDescription.xml declares fmiVersion {:?}; this importer reads FMI 2.0",
                md.fmi_version
            )));
        }
        let cs = md.co_simulation.ok_or_else(|| {
            Error::import("modelDescription.xml has no <CoSimulation> element: not a Co-Simulation FMU")
        })?;
        let mut variables = Vec::with_capacity(md.model_variables.list.len());
        for v in md.model_variables.list {
            let (kind, start) = match (&v.real, &v.integer, &v.boolean) {
                (Some(r), _, _) => {
                    let start = match &r.start {
                        Some(s) => Some(
                            s.trim()
                                .parse::<f64>()
                                .map_err(|e| Error::import_because(format!("variable {}: start {s:?}", v.name), e))?,
                        ),
                        None => None,
                    };
                    (VarType::Real, start)
                }
                // An Enumeration is an Integer to FMI 2.0's Get/Set functions.
                (_, Some(_), _) => (VarType::Integer, None),
                _ if v.enumeration.is_some() => (VarType::Integer, None),
                (_, _, Some(_)) => (VarType::Boolean, None),
                _ => (VarType::Other, None),
            };
            variables.push(ModelVariable { name: v.name, value_reference: v.value_reference, kind, start });
        }
        Ok(ModelDescription {
            model_name: md.model_name,
            guid: md.guid,
            model_identifier: cs.model_identifier,
            variables,
        })
    }

    pub fn variable(&self, name: &str) -> Option<&ModelVariable> {
        self.variables.iter().find(|v| v.name == name)
    }
}

/// The platform folders of this host in `binaries/`, in the order tried, and the library
/// suffix. FMI 2.0 names no folder for 64-bit ARM: FMI 3.0's `aarch64-linux` first, then
/// `linux64`, where some tools put any 64-bit Linux binary.
const PLATFORMS: (&[&str], &str) = if cfg!(all(target_os = "linux", target_arch = "x86_64")) {
    (&["linux64"], "so")
} else if cfg!(all(target_os = "linux", target_arch = "aarch64")) {
    (&["aarch64-linux", "linux64"], "so")
} else if cfg!(all(target_os = "windows", target_pointer_width = "64")) {
    (&["win64"], "dll")
} else if cfg!(target_os = "macos") {
    (&["darwin64"], "dylib")
} else {
    (&["linux32"], "so")
};

type Instantiate = unsafe extern "C" fn(
    fmi2String,
    fmi2Type,
    fmi2String,
    fmi2String,
    *const fmi2CallbackFunctions,
    fmi2Boolean,
    fmi2Boolean,
) -> fmi2Component;
type FreeInstance = unsafe extern "C" fn(fmi2Component);
type SetDebugLogging = unsafe extern "C" fn(fmi2Component, fmi2Boolean, usize, *const fmi2String) -> fmi2Status;
type SetupExperiment =
    unsafe extern "C" fn(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real) -> fmi2Status;
type Simple = unsafe extern "C" fn(fmi2Component) -> fmi2Status;
type GetReal = unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Real) -> fmi2Status;
type GetInteger = unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Integer) -> fmi2Status;
type SetReal = unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Real) -> fmi2Status;
type SetInteger =
    unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Integer) -> fmi2Status;
type DoStep = unsafe extern "C" fn(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean) -> fmi2Status;
type GetString = unsafe extern "C" fn() -> *const c_char;

/// The functions the runner calls, resolved once at load.
struct Api {
    instantiate: Instantiate,
    free_instance: FreeInstance,
    set_debug_logging: SetDebugLogging,
    setup_experiment: SetupExperiment,
    enter_initialization_mode: Simple,
    exit_initialization_mode: Simple,
    terminate: Simple,
    reset: Simple,
    get_real: GetReal,
    get_integer: GetInteger,
    get_boolean: GetInteger,
    set_real: SetReal,
    set_integer: SetInteger,
    set_boolean: SetInteger,
    do_step: DoStep,
    /// Kept loaded while any instance lives; unloaded before the unpacked folder goes.
    library: Option<libloading::Library>,
    dir: PathBuf,
}

impl Drop for Api {
    fn drop(&mut self) {
        drop(self.library.take());
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// An imported FMU: its description and its loaded binary.
pub struct Fmu {
    pub description: ModelDescription,
    path: PathBuf,
    api: Arc<Api>,
}

pub(crate) fn unpack(path: &Path) -> Result<PathBuf> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static COUNT: AtomicUsize = AtomicUsize::new(0);
    let file = std::fs::File::open(path).map_err(Error::io(format!("cannot open {}", path.display())))?;
    let mut archive =
        zip::ZipArchive::new(file).map_err(|e| Error::import_because("not a zip archive (an .fmu is one)", e))?;
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("fmu");
    let dir = std::env::temp_dir().join(format!(
        "cosim-{stem}-{}-{}",
        std::process::id(),
        COUNT.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&dir);
    archive
        .extract(&dir)
        .map_err(|e| Error::import_because(format!("cannot unpack {} into {}", path.display(), dir.display()), e))?;
    let dir = std::fs::canonicalize(&dir).map_err(Error::io(dir.display().to_string()))?;
    Ok(dir)
}

/// Resolves one function; a missing one is a clear error.
pub(crate) unsafe fn symbol<T: Copy>(lib: &libloading::Library, so: &Path, name: &str) -> Result<T> {
    // SAFETY (caller): T is the function pointer type the FMI 2.0 standard gives `name`.
    unsafe { lib.get::<T>(name.as_bytes()) }
        .map(|s| *s)
        .map_err(|e| Error::import_because(format!("{} does not export {name}", so.display()), e))
}

impl Fmu {
    /// Unpacks and loads an FMU, with a message that says what to do when it is missing.
    pub fn load(path: &Path) -> Result<Fmu> {
        if !path.exists() {
            return Err(Error::import(format!("{} not found: build it with ./package.sh", path.display())));
        }
        let invalid = |e: Error| e.context(format!("{} is not a valid FMI 2.0 FMU", path.display()));
        let dir = unpack(path).map_err(invalid)?;
        let result = Self::load_unpacked(path, &dir).map_err(invalid);
        if result.is_err() {
            let _ = std::fs::remove_dir_all(&dir);
        }
        result
    }

    fn load_unpacked(path: &Path, dir: &Path) -> Result<Fmu> {
        let md_path = dir.join("modelDescription.xml");
        let xml = std::fs::read_to_string(&md_path).map_err(Error::io("no readable modelDescription.xml"))?;
        let description = ModelDescription::parse(&xml)?;
        let (platforms, suffix) = PLATFORMS;
        let file = format!("{}.{suffix}", description.model_identifier);
        let Some(so) = platforms.iter().map(|p| dir.join("binaries").join(p).join(&file)).find(|so| so.exists()) else {
            return Err(Error::import(format!(
                "no binary for this platform (binaries/{}/{file})",
                platforms.join(" or ")
            )));
        };
        // SAFETY: loading runs the library's initialisers; an FMU binary is trusted code
        // the user asked to simulate.
        let lib = unsafe { libloading::Library::new(&so) }
            .map_err(|e| Error::import_because(format!("cannot load {}", so.display()), e))?;
        // SAFETY: each type below is the signature of the named function in fmi2FunctionTypes.h.
        let api = unsafe {
            let types_platform: GetString = symbol(&lib, &so, "fmi2GetTypesPlatform")?;
            let version: GetString = symbol(&lib, &so, "fmi2GetVersion")?;
            let tp = CStr::from_ptr(types_platform()).to_string_lossy().into_owned();
            let v = CStr::from_ptr(version()).to_string_lossy().into_owned();
            if tp != "default" || v != "2.0" {
                return Err(Error::import(format!(
                    "{}: fmi2GetTypesPlatform {tp:?}, fmi2GetVersion {v:?}; expected \"default\" and \"2.0\"",
                    so.display()
                )));
            }
            Api {
                instantiate: symbol(&lib, &so, "fmi2Instantiate")?,
                free_instance: symbol(&lib, &so, "fmi2FreeInstance")?,
                set_debug_logging: symbol(&lib, &so, "fmi2SetDebugLogging")?,
                setup_experiment: symbol(&lib, &so, "fmi2SetupExperiment")?,
                enter_initialization_mode: symbol(&lib, &so, "fmi2EnterInitializationMode")?,
                exit_initialization_mode: symbol(&lib, &so, "fmi2ExitInitializationMode")?,
                terminate: symbol(&lib, &so, "fmi2Terminate")?,
                reset: symbol(&lib, &so, "fmi2Reset")?,
                get_real: symbol(&lib, &so, "fmi2GetReal")?,
                get_integer: symbol(&lib, &so, "fmi2GetInteger")?,
                get_boolean: symbol(&lib, &so, "fmi2GetBoolean")?,
                set_real: symbol(&lib, &so, "fmi2SetReal")?,
                set_integer: symbol(&lib, &so, "fmi2SetInteger")?,
                set_boolean: symbol(&lib, &so, "fmi2SetBoolean")?,
                do_step: symbol(&lib, &so, "fmi2DoStep")?,
                library: Some(lib),
                dir: dir.to_path_buf(),
            }
        };
        Ok(Fmu { description, path: path.to_path_buf(), api: Arc::new(api) })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The unpacked archive (removed when the FMU and all its instances are dropped).
    pub fn unpacked_dir(&self) -> &Path {
        &self.api.dir
    }

    /// A new Co-Simulation instance; `logging_on` is fmi2Instantiate's loggingOn.
    pub fn instantiate(&self, instance_name: &str, logging_on: bool) -> Result<Instance> {
        let env = Box::new(Environment { last: Mutex::new(None) });
        let callbacks = Box::new(fmi2CallbackFunctions {
            logger: logger_callback(),
            allocateMemory: Some(calloc),
            freeMemory: Some(free),
            stepFinished: None,
            componentEnvironment: &*env as *const Environment as *mut c_void,
        });
        let name = CString::new(instance_name).map_err(|_| Error::Call("instance name with a NUL byte".into()))?;
        let guid =
            CString::new(self.description.guid.as_str()).map_err(|_| Error::Call("GUID with a NUL byte".into()))?;
        let resources = CString::new(file_uri(&self.api.dir.join("resources")))
            .map_err(|_| Error::Call("path with a NUL byte".into()))?;
        // SAFETY: every pointer is valid for the call; callbacks and env outlive the
        // instance (the Instance owns both boxes and frees the component first).
        let component = unsafe {
            (self.api.instantiate)(
                name.as_ptr(),
                fmi2CoSimulation,
                guid.as_ptr(),
                resources.as_ptr(),
                &*callbacks,
                fmi2False,
                logging_on as fmi2Boolean,
            )
        };
        if component.is_null() {
            return Err(Error::Fmi {
                function: "fmi2Instantiate",
                instance: format!("{instance_name} ({})", self.path.display()),
                status: "NULL".into(),
                log: env.take_last(),
            });
        }
        Ok(Instance { component, api: self.api.clone(), env, _callbacks: callbacks, name: instance_name.to_string() })
    }
}

/// `file:` URI of an absolute path, percent-encoding all but unreserved characters.
pub(crate) fn file_uri(path: &Path) -> String {
    let s = path.to_string_lossy().replace('\\', "/");
    let mut uri = String::from(if s.starts_with('/') { "file://" } else { "file:///" });
    for b in s.bytes() {
        match b {
            b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'/' | b'-' | b'_' | b'.' | b'~' | b':' => uri.push(b as char),
            _ => uri.push_str(&format!("%{b:02X}")),
        }
    }
    uri
}

extern "C" {
    fn calloc(n: usize, size: usize) -> *mut c_void;
    fn free(p: *mut c_void);
}

/// Per instance, behind componentEnvironment: the last message of level Warning or worse,
/// quoted in the error of a failing call.
struct Environment {
    last: Mutex<Option<String>>,
}

impl Environment {
    fn take_last(&self) -> Option<String> {
        self.last.lock().ok().and_then(|mut l| l.take())
    }
}

fn status_name(s: fmi2Status) -> String {
    match s {
        fmi2OK => "fmi2OK".into(),
        fmi2Warning => "fmi2Warning".into(),
        fmi2Discard => "fmi2Discard".into(),
        fmi2Error => "fmi2Error".into(),
        fmi2Fatal => "fmi2Fatal".into(),
        fmi2Pending => "fmi2Pending".into(),
        other => format!("status {other} (not an fmi2Status)"),
    }
}

/// The logger takes the fixed arguments and the first variadic one. FMI declares it
/// variadic, which stable Rust cannot define. On the x86-64 System V and Windows ABIs and
/// on AAPCS64 outside Apple, the first variadic pointer argument arrives where a sixth
/// named one would, so reading it as such is sound there; it is used only when the format
/// is exactly "%s" (what this project's FMUs pass). Elsewhere the format alone is printed.
unsafe extern "C" fn logger(
    env: fmi2ComponentEnvironment,
    instance: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    message: fmi2String,
    arg: fmi2String,
) {
    let text = |p: fmi2String| {
        if p.is_null() {
            String::new()
        } else {
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    let format = text(message);
    let reads_vararg = !cfg!(all(target_vendor = "apple", target_arch = "aarch64"));
    let message = if format == "%s" && reads_vararg { text(arg) } else { format };
    let (instance, category) = (text(instance), text(category));
    eprintln!("[{instance}] {} {category}: {message}", status_name(status));
    if status >= fmi2Warning && !env.is_null() {
        // SAFETY: env is the Environment this importer passed for this instance.
        let env = unsafe { &*(env as *const Environment) };
        if let Ok(mut last) = env.last.lock() {
            *last = Some(message);
        }
    }
}

fn logger_callback() -> fmi2CallbackLogger {
    type Fixed =
        unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, fmi2String);
    // SAFETY: see `logger`: on the supported ABIs the caller's variadic call delivers the
    // first variadic pointer as the sixth argument.
    Some(unsafe {
        std::mem::transmute::<
            Fixed,
            unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...),
        >(logger)
    })
}

/// One Co-Simulation instance. Every call checks its status: fmi2OK and fmi2Warning
/// (already logged) pass; anything else is an error naming the call.
pub struct Instance {
    component: fmi2Component,
    api: Arc<Api>,
    env: Box<Environment>,
    _callbacks: Box<fmi2CallbackFunctions>,
    name: String,
}

// SAFETY: an FMI instance may be used from one thread at a time; `&mut self` on every call
// enforces that. The library is not tied to the creating thread.
unsafe impl Send for Instance {}

impl Instance {
    /// fmi2OK and fmi2Warning (already logged) pass; the error path stays out of line, so
    /// that a call in the loop costs the call through the pointer and one comparison.
    #[inline(always)]
    fn check(&self, function: &'static str, status: fmi2Status) -> Result<()> {
        if status <= fmi2Warning {
            Ok(())
        } else {
            Err(self.failure(function, status))
        }
    }

    #[cold]
    #[inline(never)]
    fn failure(&self, function: &'static str, status: fmi2Status) -> Error {
        Error::Fmi { function, instance: self.name.clone(), status: status_name(status), log: self.env.take_last() }
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Result<()> {
        let c: Vec<CString> = categories
            .iter()
            .map(|s| CString::new(*s).map_err(|_| Error::Call("category with NUL".into())))
            .collect::<Result<_, _>>()?;
        let p: Vec<fmi2String> = c.iter().map(|s| s.as_ptr()).collect();
        // SAFETY: p holds c.len() valid C strings for the duration of the call.
        let s = unsafe { (self.api.set_debug_logging)(self.component, on as fmi2Boolean, p.len(), p.as_ptr()) };
        self.check("fmi2SetDebugLogging", s)
    }

    pub fn setup_experiment(&mut self, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> Result<()> {
        // SAFETY: a live component.
        let s = unsafe {
            (self.api.setup_experiment)(
                self.component,
                tolerance.is_some() as fmi2Boolean,
                tolerance.unwrap_or(0.0),
                start,
                stop.is_some() as fmi2Boolean,
                stop.unwrap_or(0.0),
            )
        };
        self.check("fmi2SetupExperiment", s)
    }

    pub fn enter_initialization_mode(&mut self) -> Result<()> {
        // SAFETY: a live component.
        let s = unsafe { (self.api.enter_initialization_mode)(self.component) };
        self.check("fmi2EnterInitializationMode", s)
    }

    pub fn exit_initialization_mode(&mut self) -> Result<()> {
        // SAFETY: a live component.
        let s = unsafe { (self.api.exit_initialization_mode)(self.component) };
        self.check("fmi2ExitInitializationMode", s)
    }

    pub fn terminate(&mut self) -> Result<()> {
        // SAFETY: a live component.
        let s = unsafe { (self.api.terminate)(self.component) };
        self.check("fmi2Terminate", s)
    }

    pub fn reset(&mut self) -> Result<()> {
        // SAFETY: a live component.
        let s = unsafe { (self.api.reset)(self.component) };
        self.check("fmi2Reset", s)
    }

    #[inline(always)]
    fn lengths(function: &'static str, vrs: usize, values: usize) -> Result<()> {
        if vrs == values {
            Ok(())
        } else {
            Err(Self::length_mismatch(function, vrs, values))
        }
    }

    #[cold]
    #[inline(never)]
    fn length_mismatch(function: &str, vrs: usize, values: usize) -> Error {
        Error::Call(format!("{function}: {vrs} value references but {values} values"))
    }

    #[inline(always)]
    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<()> {
        Self::lengths("fmi2GetReal", vrs.len(), values.len())?;
        // SAFETY: both slices have vrs.len() elements.
        let s = unsafe { (self.api.get_real)(self.component, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) };
        self.check("fmi2GetReal", s)
    }

    #[inline(always)]
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<()> {
        Self::lengths("fmi2SetReal", vrs.len(), values.len())?;
        // SAFETY: both slices have vrs.len() elements.
        let s = unsafe { (self.api.set_real)(self.component, vrs.as_ptr(), vrs.len(), values.as_ptr()) };
        self.check("fmi2SetReal", s)
    }

    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<()> {
        Self::lengths("fmi2GetInteger", vrs.len(), values.len())?;
        // SAFETY: both slices have vrs.len() elements.
        let s = unsafe { (self.api.get_integer)(self.component, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) };
        self.check("fmi2GetInteger", s)
    }

    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<()> {
        Self::lengths("fmi2SetInteger", vrs.len(), values.len())?;
        // SAFETY: both slices have vrs.len() elements.
        let s = unsafe { (self.api.set_integer)(self.component, vrs.as_ptr(), vrs.len(), values.as_ptr()) };
        self.check("fmi2SetInteger", s)
    }

    pub fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> Result<()> {
        let mut raw = vec![0; values.len()];
        Self::lengths("fmi2GetBoolean", vrs.len(), values.len())?;
        // SAFETY: both slices have vrs.len() elements.
        let s = unsafe { (self.api.get_boolean)(self.component, vrs.as_ptr(), vrs.len(), raw.as_mut_ptr()) };
        self.check("fmi2GetBoolean", s)?;
        for (v, r) in values.iter_mut().zip(raw) {
            *v = r != fmi2False;
        }
        Ok(())
    }

    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<()> {
        Self::lengths("fmi2SetBoolean", vrs.len(), values.len())?;
        let raw: Vec<fmi2Boolean> = values.iter().map(|&b| b as fmi2Boolean).collect();
        // SAFETY: both slices have vrs.len() elements.
        let s = unsafe { (self.api.set_boolean)(self.component, vrs.as_ptr(), vrs.len(), raw.as_ptr()) };
        self.check("fmi2SetBoolean", s)
    }

    #[inline(always)]
    pub fn do_step(&mut self, t: f64, h: f64, no_set_prior_state: bool) -> Result<()> {
        // SAFETY: a live component.
        let s = unsafe { (self.api.do_step)(self.component, t, h, no_set_prior_state as fmi2Boolean) };
        self.check("fmi2DoStep", s)
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        // SAFETY: the component is live and freed once; env and callbacks outlive it.
        unsafe { (self.api.free_instance)(self.component) };
    }
}
