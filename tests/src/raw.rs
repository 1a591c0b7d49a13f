//! Raw access to an FMU's C functions through fmi-sys's dynamic binding (libloading), for
//! the conformance tests that call every function in every state, with bad arguments too.
//! Several libraries can be loaded in one process, unlike linking the rlibs.
//!
//! The helpers take component pointers as the C API does: handing them garbage is what some
//! tests do on purpose, to see the FMU refuse it.
#![allow(clippy::not_unsafe_ptr_arg_deref)]

use std::ffi::{CStr, CString};
use std::path::{Path, PathBuf};
use std::ptr::{null, null_mut};

use fmi::fmi2::import::Fmi2Import;
use fmi::traits::FmiImport;
use fmi_sys::fmi2 as b;

pub use b::{fmi2Component, fmi2FMUstate};

pub const OK: u32 = b::fmi2Status_fmi2OK;
pub const WARNING: u32 = b::fmi2Status_fmi2Warning;
pub const DISCARD: u32 = b::fmi2Status_fmi2Discard;
pub const ERROR: u32 = b::fmi2Status_fmi2Error;
pub const FATAL: u32 = b::fmi2Status_fmi2Fatal;

pub struct Lib {
    pub api: b::Fmi2Binding,
    pub guid: CString,
    pub name: &'static str,
    /// Value references by name, from the model description.
    pub vrs: std::collections::HashMap<String, u32>,
    _import: Option<Fmi2Import>,
    callbacks: Box<b::fmi2CallbackFunctions>,
}

fn callbacks() -> Box<b::fmi2CallbackFunctions> {
    Box::new(b::fmi2CallbackFunctions {
        logger: Some(b::logger::callback_logger_handler),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: null_mut(),
    })
}

impl Lib {
    /// The binary inside a packaged FMU of `dist/`.
    pub fn packaged(name: &'static str) -> Lib {
        let import = crate::import(name);
        let so = import.archive_path().join("binaries/linux64").join(format!("{name}.so"));
        let mut lib = Self::from_parts(name, &so, &import);
        lib._import = Some(import);
        lib
    }

    /// The binary inside the packaged FMU `name` of another folder (a benchmark's baseline
    /// build, or dist/ without the test-only builds the tests also need).
    pub fn packaged_in(dist: &Path, name: &'static str) -> Lib {
        let fmu = dist.join(format!("{name}.fmu"));
        let import = fmi::import::from_path::<Fmi2Import>(&fmu)
            .unwrap_or_else(|e| panic!("the fmi crate imports {}: {e}", fmu.display()));
        let so = import.archive_path().join("binaries/linux64").join(format!("{name}.so"));
        let mut lib = Self::from_parts(name, &so, &import);
        lib._import = Some(import);
        lib
    }

    /// The same model built with the test-only hooks (`test.sh` builds them into
    /// target/hooks), with the packaged FMU's description.
    pub fn with_test_hooks(name: &'static str) -> Lib {
        let file = match name {
            "CranePlant" => "libcrane_plant.so",
            _ => "libcrane_controller.so",
        };
        crate::require_artifacts();
        let so = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target/hooks/debug").join(file);
        assert!(
            so.exists(),
            "{} is missing: test.sh builds it (cargo build --features fmu/test-hooks --target-dir target/hooks)",
            so.display()
        );
        let import = crate::import(name);
        let mut lib = Self::from_parts(name, &so, &import);
        lib._import = Some(import);
        lib
    }

    fn from_parts(name: &'static str, so: &Path, import: &Fmi2Import) -> Lib {
        let api = unsafe { b::Fmi2Binding::new(so) }.unwrap_or_else(|e| panic!("loading {}: {e}", so.display()));
        let md = import.model_description();
        let vrs = md.get_model_variables().map(|v| (v.name.clone(), v.value_reference)).collect();
        // The GUID the binary expects is the one its description carries; the hooked build
        // has the same variables, hence the same GUID.
        Lib { api, guid: CString::new(md.guid.clone()).unwrap(), name, vrs, _import: None, callbacks: callbacks() }
    }

    /// The model description of the packaged FMU, as the `fmi` crate reads it.
    pub fn model_description(&self) -> &fmi::fmi2::schema::Fmi2ModelDescription {
        self._import.as_ref().expect("loaded from a packaged FMU").model_description()
    }

    /// The text of the packaged `modelDescription.xml`.
    pub fn model_description_text(&self) -> String {
        let import = self._import.as_ref().expect("loaded from a packaged FMU");
        std::fs::read_to_string(import.archive_path().join("modelDescription.xml")).expect("modelDescription.xml")
    }

    pub fn vr(&self, name: &str) -> u32 {
        *self.vrs.get(name).unwrap_or_else(|| panic!("no variable {name}"))
    }

    pub fn instantiate(&self, instance: &str) -> fmi2Component {
        let name = CString::new(instance).unwrap();
        let c = unsafe {
            self.api.fmi2Instantiate(
                name.as_ptr(),
                b::fmi2Type_fmi2CoSimulation,
                self.guid.as_ptr(),
                null(),
                &*self.callbacks,
                0,
                0,
            )
        };
        assert!(!c.is_null(), "fmi2Instantiate of {}", self.name);
        c
    }

    pub fn instantiate_with(
        &self,
        instance: Option<&CStr>,
        kind: u32,
        guid: Option<&CStr>,
        callbacks: Option<&b::fmi2CallbackFunctions>,
    ) -> fmi2Component {
        unsafe {
            self.api.fmi2Instantiate(
                instance.map_or(null(), CStr::as_ptr),
                kind,
                guid.map_or(null(), CStr::as_ptr),
                null(),
                callbacks.map_or(null(), |c| c as *const _),
                0,
                0,
            )
        }
    }

    pub fn callbacks(&self) -> &b::fmi2CallbackFunctions {
        &self.callbacks
    }

    pub fn setup(&self, c: fmi2Component) -> u32 {
        unsafe { self.api.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) }
    }

    pub fn enter(&self, c: fmi2Component) -> u32 {
        unsafe { self.api.fmi2EnterInitializationMode(c) }
    }

    pub fn exit(&self, c: fmi2Component) -> u32 {
        unsafe { self.api.fmi2ExitInitializationMode(c) }
    }

    /// Instantiated and initialised, ready to step from t = 0.
    pub fn ready(&self, instance: &str) -> fmi2Component {
        let c = self.instantiate(instance);
        self.start(c);
        c
    }

    /// fmi2Reset, then [`Lib::start`]: every status checked, so that what a test asserts next
    /// comes from the call under test and not from a failed re-initialisation.
    pub fn restart(&self, c: fmi2Component) {
        assert_eq!(unsafe { self.api.fmi2Reset(c) }, OK, "fmi2Reset of {}", self.name);
        self.start(c);
    }

    /// fmi2SetupExperiment, fmi2EnterInitializationMode, fmi2ExitInitializationMode, each OK.
    pub fn start(&self, c: fmi2Component) {
        assert_eq!(self.setup(c), OK, "fmi2SetupExperiment of {}", self.name);
        assert_eq!(self.enter(c), OK, "fmi2EnterInitializationMode of {}", self.name);
        assert_eq!(self.exit(c), OK, "fmi2ExitInitializationMode of {}", self.name);
    }

    /// fmi2Reset, checked.
    pub fn reset(&self, c: fmi2Component) {
        assert_eq!(unsafe { self.api.fmi2Reset(c) }, OK, "fmi2Reset of {}", self.name);
    }

    pub fn step(&self, c: fmi2Component, t: f64, h: f64) -> u32 {
        unsafe { self.api.fmi2DoStep(c, t, h, 1) }
    }

    pub fn get_real(&self, c: fmi2Component, names: &[&str]) -> (u32, Vec<f64>) {
        let vrs: Vec<u32> = names.iter().map(|n| self.vr(n)).collect();
        let mut out = vec![f64::NAN; names.len()];
        let s = unsafe { self.api.fmi2GetReal(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        (s, out)
    }

    pub fn set_real(&self, c: fmi2Component, names: &[&str], values: &[f64]) -> u32 {
        let vrs: Vec<u32> = names.iter().map(|n| self.vr(n)).collect();
        unsafe { self.api.fmi2SetReal(c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    /// Value references of several variables, resolved once for a loop.
    pub fn vrs<const N: usize>(&self, names: [&str; N]) -> [u32; N] {
        names.map(|n| self.vr(n))
    }

    /// fmi2GetReal into a caller's buffer, as a master's loop does it: no lookup, no allocation.
    pub fn get_real_into(&self, c: fmi2Component, vrs: &[u32], out: &mut [f64]) -> u32 {
        assert_eq!(vrs.len(), out.len());
        unsafe { self.api.fmi2GetReal(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) }
    }

    /// fmi2SetReal from a caller's buffer.
    pub fn set_real_from(&self, c: fmi2Component, vrs: &[u32], values: &[f64]) -> u32 {
        assert_eq!(vrs.len(), values.len());
        unsafe { self.api.fmi2SetReal(c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    pub fn free(&self, c: fmi2Component) {
        unsafe { self.api.fmi2FreeInstance(c) }
    }
}

// SAFETY: after construction a Lib is only read; its callback struct holds a NULL
// environment pointer and the fmi-sys logger, which is thread-safe. Instances themselves
// are used by one thread at a time, as FMI requires.
unsafe impl Sync for Lib {}
unsafe impl Send for Lib {}
