//! Messages to the importer's logger callback, filtered by `fmi2SetDebugLogging`.

use std::ffi::CString;

use model_description::{STANDARD_LOG_CATEGORIES, TRACE_LOG_CATEGORY};

use crate::types::{fmi2CallbackLogger, fmi2ComponentEnvironment, Status};

/// The importer's callback: FMI 2.0's printf-style one, or FMI 3.0's `fmi3LogMessageCallback`
/// (no instance name, no format), which an FMI 3.0 importer may leave NULL.
#[derive(Clone, Copy)]
enum Callback {
    Fmi2(fmi2CallbackLogger),
    Fmi3(crate::fmi3::types::fmi3LogMessageCallback),
}

impl Callback {
    fn is_none(&self) -> bool {
        matches!(self, Callback::Fmi2(None) | Callback::Fmi3(None))
    }
}

#[derive(Clone)]
pub struct Logger {
    callback: Callback,
    environment: fmi2ComponentEnvironment,
    instance_name: CString,
    /// Category names, standard ones first, as C strings for the callback.
    categories: Vec<CString>,
    /// Bit i: category i is enabled.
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
        let calls = categories
            .iter()
            .position(|c| c.as_bytes() == TRACE_LOG_CATEGORY.as_bytes())
            .expect("the trace is a standard category");
        let calls_bit = 1 << calls;
        let callback = Callback::Fmi2(callback);
        let mut logger =
            Logger { callback, environment, instance_name: c_string(instance_name), enabled: 0, categories, calls_bit };
        // loggingOn at instantiation: what a user wants to read (warnings, errors, the
        // model's own messages), not a line for every call of the master's loop, which
        // only fmi2SetDebugLogging turns on.
        if logging_on {
            logger.enabled = logger.all() & !calls_bit;
        }
        logger
    }

    fn all(&self) -> u64 {
        u64::MAX >> (64 - self.categories.len())
    }

    /// Whether every call is logged (`logCalls`), asked on every call: a bit test, no
    /// name lookup.
    pub fn calls_enabled(&self) -> bool {
        self.enabled & self.calls_bit != 0
    }

    fn index(&self, category: &str) -> Option<usize> {
        self.categories.iter().position(|c| c.as_bytes() == category.as_bytes())
    }

    pub fn enabled(&self, category: &str) -> bool {
        self.index(category).is_some_and(|i| self.enabled & (1 << i) != 0)
    }

    /// `fmi2SetDebugLogging` (FMI 2.0): on with no categories, all of them; on with
    /// categories, exactly those; off with no categories, none; off with categories, those
    /// are turned off and the others stay as they were. An unknown name is an error and
    /// changes nothing.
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
        self.enabled = match (on, categories.is_empty()) {
            (true, true) => self.all(),
            (false, true) => 0,
            (true, false) => mask,
            (false, false) => self.enabled & !mask,
        };
        Ok(())
    }

    /// Errors and fatal errors always reach the logger; other messages only when their
    /// category is enabled.
    fn passes(&self, status: Status, category: &str) -> bool {
        status >= Status::Error || self.enabled(category)
    }

    pub fn log(&self, status: Status, category: &str, message: &str) {
        if self.callback.is_none() || !self.passes(status, category) {
            return;
        }
        let category = self.index(category).map(|i| self.categories[i].as_c_str()).unwrap_or(c"logStatusError");
        let message = c_string(message);
        // SAFETY: the callback was supplied by the importer for exactly this use; every
        // pointer passed is a valid NUL-terminated string that outlives the call.
        match self.callback {
            Callback::Fmi2(Some(callback)) => unsafe {
                callback(
                    self.environment,
                    self.instance_name.as_ptr(),
                    status.raw(),
                    category.as_ptr(),
                    c"%s".as_ptr(),
                    message.as_ptr(),
                );
            },
            Callback::Fmi3(Some(callback)) => unsafe {
                callback(self.environment, status.raw(), category.as_ptr(), message.as_ptr())
            },
            Callback::Fmi2(None) | Callback::Fmi3(None) => {}
        }
    }

    /// A logger that calls an FMI 3.0 `logMessage` callback.
    pub(crate) fn new_fmi3(
        callback: crate::fmi3::types::fmi3LogMessageCallback,
        environment: fmi2ComponentEnvironment,
        instance_name: &str,
        model_categories: &[model_description::LogCategory],
        logging_on: bool,
    ) -> Self {
        let mut logger = Logger::new(None, environment, instance_name, model_categories, logging_on);
        logger.callback = Callback::Fmi3(callback);
        logger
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

    const NOT_TRACE: [&str; 4] = ["logStatusWarning", "logStatusError", "logStatusFatal", "logModel"];

    #[test]
    fn logging_on_at_instantiation_enables_every_category_but_the_call_trace() {
        let l = logger(true);
        for c in NOT_TRACE {
            assert!(l.enabled(c), "{c}");
        }
        assert!(!l.calls_enabled() && !l.enabled("logCalls"));
        let l = logger(false);
        assert!(NOT_TRACE.iter().all(|c| !l.enabled(c)) && !l.calls_enabled());
    }

    #[test]
    fn named_categories_enable_exactly_those() {
        for logging_on in [false, true] {
            let mut l = logger(logging_on);
            l.set_debug_logging(true, &["logStatusWarning", "logModel"]).unwrap();
            assert!(l.enabled("logStatusWarning") && l.enabled("logModel"), "loggingOn = {logging_on}");
            assert!(!l.calls_enabled() && !l.enabled("logStatusError"), "loggingOn = {logging_on}");
            // A second call replaces the first.
            l.set_debug_logging(true, &["logCalls"]).unwrap();
            assert!(l.calls_enabled() && !l.enabled("logStatusWarning"), "loggingOn = {logging_on}");
        }
    }

    #[test]
    fn no_categories_mean_all_or_none_and_off_with_names_turns_only_those_off() {
        let mut l = logger(false);
        l.set_debug_logging(true, &[]).unwrap();
        assert!(l.calls_enabled() && NOT_TRACE.iter().all(|c| l.enabled(c)));
        l.set_debug_logging(false, &["logModel", "logCalls"]).unwrap();
        assert!(!l.enabled("logModel") && !l.calls_enabled());
        assert!(l.enabled("logStatusWarning") && l.enabled("logStatusError"));
        l.set_debug_logging(false, &[]).unwrap();
        assert!(NOT_TRACE.iter().all(|c| !l.enabled(c)) && !l.calls_enabled());
        // Off at instantiation, off for named categories: still all off.
        let mut l = logger(false);
        l.set_debug_logging(false, &["logStatusWarning"]).unwrap();
        assert!(NOT_TRACE.iter().all(|c| !l.enabled(c)));
    }

    #[test]
    fn an_unknown_category_is_refused_and_changes_nothing() {
        let mut l = logger(true);
        for on in [true, false] {
            let err = l.set_debug_logging(on, &["logCalls", "logNothing"]).unwrap_err();
            assert!(
                err.contains("'logNothing'") && err.contains("logModel") && err.contains("logStatusWarning"),
                "{err}"
            );
            assert!(!l.calls_enabled() && NOT_TRACE.iter().all(|c| l.enabled(c)));
        }
    }

    #[test]
    fn errors_reach_the_logger_whatever_is_enabled() {
        let mut l = logger(false);
        for (status, category) in [(Status::Error, "logStatusError"), (Status::Fatal, "logStatusFatal")] {
            assert!(l.passes(status, category));
        }
        assert!(!l.passes(Status::Warning, "logStatusWarning") && !l.passes(Status::Ok, "logModel"));
        l.set_debug_logging(true, &["logModel"]).unwrap();
        assert!(l.passes(Status::Error, "logStatusError") && l.passes(Status::Ok, "logModel"));
        assert!(!l.passes(Status::Warning, "logStatusWarning"));
    }
}
