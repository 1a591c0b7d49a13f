//! A master's side of the logger callback: records every message an instance sends and can
//! call back into the FMU from inside the callback, as a careless (or mean) master does.

use std::cell::RefCell;
use std::ffi::{c_void, CStr};
use std::os::raw::c_char;

use fmi_sys::fmi2 as b;

type Nested = Box<dyn FnOnce() -> u32>;

pub struct Host {
    messages: RefCell<Vec<(u32, String)>>,
    /// Run once, from inside the callback, at the first message containing the pattern.
    trigger: RefCell<Option<(String, Nested)>>,
    nested_status: RefCell<Option<u32>>,
    callbacks: b::fmi2CallbackFunctions,
}

/// The logger as the FMUs of this project call it: always the format "%s" and one string.
/// Defined with that fixed argument and used through the variadic pointer type FMI
/// declares; on x86-64 System V (the only platform these tests run on) a variadic call
/// passes pointer arguments exactly as a fixed one does.
unsafe extern "C" fn record(
    env: b::fmi2ComponentEnvironment,
    _instance: b::fmi2String,
    status: b::fmi2Status,
    _category: b::fmi2String,
    format: b::fmi2String,
    argument: *const c_char,
) {
    // SAFETY: env is the Host this callback struct was made for; it outlives its instances.
    let host = unsafe { &*(env as *const Host) };
    // SAFETY: the FMU passes NUL-terminated strings.
    let format = unsafe { CStr::from_ptr(format) }.to_string_lossy();
    let text = if format == "%s" && !argument.is_null() {
        unsafe { CStr::from_ptr(argument) }.to_string_lossy().into_owned()
    } else {
        format.into_owned()
    };
    let fire = {
        let mut trigger = host.trigger.borrow_mut();
        match trigger.as_ref() {
            Some((pattern, _)) if text.contains(pattern.as_str()) => trigger.take().map(|(_, call)| call),
            _ => None,
        }
    };
    host.messages.borrow_mut().push((status, text));
    if let Some(call) = fire {
        let status = call();
        *host.nested_status.borrow_mut() = Some(status);
    }
}

impl Host {
    /// Boxed, so that its address (the callback's environment) stays put.
    pub fn new() -> Box<Host> {
        let mut host = Box::new(Host {
            messages: RefCell::new(Vec::new()),
            trigger: RefCell::new(None),
            nested_status: RefCell::new(None),
            callbacks: b::fmi2CallbackFunctions {
                logger: None,
                allocateMemory: None,
                freeMemory: None,
                stepFinished: None,
                componentEnvironment: std::ptr::null_mut(),
            },
        });
        // SAFETY: same argument list up to the variadic part; see `record`.
        let logger: unsafe extern "C" fn(_, _, _, _, _, ...) = unsafe {
            std::mem::transmute::<
                unsafe extern "C" fn(
                    b::fmi2ComponentEnvironment,
                    b::fmi2String,
                    b::fmi2Status,
                    b::fmi2String,
                    b::fmi2String,
                    *const c_char,
                ),
                unsafe extern "C" fn(
                    b::fmi2ComponentEnvironment,
                    b::fmi2String,
                    b::fmi2Status,
                    b::fmi2String,
                    b::fmi2String,
                    ...
                ),
            >(record)
        };
        host.callbacks.logger = Some(logger);
        host.callbacks.componentEnvironment = &*host as *const Host as *mut c_void;
        host
    }

    pub fn callbacks(&self) -> &b::fmi2CallbackFunctions {
        &self.callbacks
    }

    /// At the first message containing `pattern`, `call` runs inside the logger callback.
    pub fn on_message(&self, pattern: &str, call: impl FnOnce() -> u32 + 'static) {
        *self.trigger.borrow_mut() = Some((pattern.to_string(), Box::new(call)));
    }

    /// The status the call from inside the callback returned, once it ran.
    pub fn nested_status(&self) -> Option<u32> {
        *self.nested_status.borrow()
    }

    /// Every message so far, with its status.
    pub fn messages(&self) -> Vec<(u32, String)> {
        self.messages.borrow().clone()
    }

    /// Whether a message with this status contains every one of `parts`.
    pub fn said(&self, status: u32, parts: &[&str]) -> bool {
        self.messages.borrow().iter().any(|(s, m)| *s == status && parts.iter().all(|p| m.contains(p)))
    }
}
