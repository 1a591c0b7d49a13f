//! Messages to the importer's logger callback, filtered by `fmi2SetDebugLogging`.

use std::ffi::CString;

use model_description::STANDARD_LOG_CATEGORIES;

use crate::types::{fmi2CallbackLogger, fmi2ComponentEnvironment, Status};

#[derive(Clone)]
pub struct Logger {
    callback: fmi2CallbackLogger,
    environment: fmi2ComponentEnvironment,
    instance_name: CString,
    /// Category names, standard ones first, as C strings for the callback.
    categories: Vec<CString>,
    logging_on: bool,
    /// Bit i: category i is enabled (when logging is on).
    enabled: u64,
    calls_bit: u64,
}

// SAFETY: the environment pointer is only handed back to the importer's own logger; FMI
// allows an instance to be used from one thread at a time, which `&mut` enforces.
unsafe impl Send for Logger {}

fn c_string(s: &str) -> CString {
    CString::new(s.replace('\0', "\\0")).expect("NUL bytes were replaced")
}

impl Logger {
    pub fn new(
        callback: fmi2CallbackLogger,
        environment: fmi2ComponentEnvironment,
        instance_name: &str,
        model_categories: &[model_description::LogCategory],
        logging_on: bool,
    ) -> Self {
        let categories: Vec<CString> =
            STANDARD_LOG_CATEGORIES.iter().chain(model_categories).map(|c| c_string(c.name)).collect();
        assert!(categories.len() <= 64, "at most 64 log categories");
        let calls =
            categories.iter().position(|c| c.as_bytes() == b"logCalls").expect("logCalls is a standard category");
        Logger {
            callback,
            environment,
            instance_name: c_string(instance_name),
            // loggingOn at instantiation enables every category; off, none, so that a later
            // fmi2SetDebugLogging(on, categories) enables exactly the ones it names.
            enabled: if logging_on { u64::MAX } else { 0 },
            categories,
            logging_on,
            calls_bit: 1 << calls,
        }
    }

    /// Whether every call is logged (`logCalls`), asked on every call: a bit test, no
    /// name lookup.
    pub fn calls_enabled(&self) -> bool {
        self.logging_on && self.enabled & self.calls_bit != 0
    }

    fn index(&self, category: &str) -> Option<usize> {
        self.categories.iter().position(|c| c.as_bytes() == category.as_bytes())
    }

    pub fn enabled(&self, category: &str) -> bool {
        self.logging_on && self.index(category).is_some_and(|i| self.enabled & (1 << i) != 0)
    }

    /// `fmi2SetDebugLogging`: with no categories, all of them; an unknown name is an error
    /// and changes nothing.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Result<(), String> {
        let mut mask = 0u64;
        for name in categories {
            match self.index(name) {
                Some(i) => mask |= 1 << i,
                None => {
                    let known: Vec<_> = self.categories.iter().map(|c| c.to_string_lossy().into_owned()).collect();
                    return Err(format!("unknown log category '{name}'; known: {}", known.join(", ")));
                }
            }
        }
        if categories.is_empty() {
            self.logging_on = on;
            self.enabled = if on { u64::MAX } else { 0 };
        } else if on {
            self.logging_on = true;
            self.enabled |= mask;
        } else {
            self.enabled &= !mask;
        }
        Ok(())
    }

    /// Errors and fatal errors always reach the logger; other messages only when their
    /// category is enabled.
    pub fn log(&self, status: Status, category: &str, message: &str) {
        let Some(callback) = self.callback else { return };
        if status < Status::Error && !self.enabled(category) {
            return;
        }
        let category = self.index(category).map(|i| self.categories[i].as_c_str()).unwrap_or(c"logStatusError");
        let message = c_string(message);
        // SAFETY: the callback was supplied by the importer for exactly this use; every
        // pointer passed is a valid NUL-terminated string that outlives the call.
        unsafe {
            callback(
                self.environment,
                self.instance_name.as_ptr(),
                status.raw(),
                category.as_ptr(),
                c"%s".as_ptr(),
                message.as_ptr(),
            );
        }
    }

    pub fn instance_name(&self) -> &str {
        self.instance_name.to_str().unwrap_or("?")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn logger(logging_on: bool) -> Logger {
        let model = [model_description::LogCategory { name: "logModel", description: "" }];
        Logger::new(None, std::ptr::null_mut(), "test", &model, logging_on)
    }

    #[test]
    fn logging_on_at_instantiation_enables_every_category() {
        let l = logger(true);
        assert!(l.enabled("logStatusWarning") && l.enabled("logModel") && l.calls_enabled());
    }

    #[test]
    fn named_categories_enable_only_those_when_logging_was_off() {
        let mut l = logger(false);
        assert!(!l.enabled("logStatusWarning") && !l.calls_enabled());
        l.set_debug_logging(true, &["logStatusWarning", "logModel"]).unwrap();
        assert!(l.enabled("logStatusWarning") && l.enabled("logModel"));
        assert!(!l.calls_enabled() && !l.enabled("logStatusError"));
        l.set_debug_logging(false, &["logModel"]).unwrap();
        assert!(l.enabled("logStatusWarning") && !l.enabled("logModel"));
        l.set_debug_logging(true, &[]).unwrap();
        assert!(l.calls_enabled());
        l.set_debug_logging(false, &[]).unwrap();
        assert!(!l.enabled("logStatusWarning") && !l.calls_enabled());
    }

    #[test]
    fn an_unknown_category_is_refused_and_changes_nothing() {
        let mut l = logger(false);
        l.set_debug_logging(true, &["logStatusWarning"]).unwrap();
        let err = l.set_debug_logging(true, &["logCalls", "logNothing"]).unwrap_err();
        assert!(err.contains("logNothing") && err.contains("logModel"), "{err}");
        assert!(!l.calls_enabled());
    }
}
