//! The runner's error: what failed (an FMI call, an FMU that cannot be imported, a scenario,
//! a trace file, a file operation), with the context it failed in. Its text is the message
//! `cosim` prints.

use std::fmt;

/// A boxed cause from another library (zip, libloading, the XML or TOML parser, ...).
pub type Cause = Box<dyn std::error::Error + Send + Sync>;

#[derive(Debug)]
pub enum Error {
    /// An FMI function returned fmi2Discard, fmi2Error, fmi2Fatal or fmi2Pending; `log` is
    /// the last message the FMU logged, if any.
    Fmi { function: &'static str, instance: String, status: String, log: Option<String> },
    /// A call the runner cannot make as asked (value references and values of different
    /// lengths, a name with a NUL byte, a variable the FMU does not have).
    Call(String),
    /// An FMU that cannot be imported (archive, modelDescription.xml, binary).
    Import { message: String, cause: Option<Cause> },
    /// A scenario that cannot be read or run as written (file, values, names).
    Scenario { message: String, cause: Option<Cause> },
    /// A trace CSV that is not one of this runner's.
    Trace(String),
    /// Reading or writing a file or folder: `what` names the operation and the path.
    Io { what: String, source: std::io::Error },
    /// Another error, with the context it happened in (`scenario fig8: ...`).
    Context { context: String, source: Box<Error> },
}

impl Error {
    /// The same error, with the context it happened in.
    pub fn context(self, context: impl Into<String>) -> Error {
        Error::Context { context: context.into(), source: Box::new(self) }
    }

    pub(crate) fn io(what: impl Into<String>) -> impl FnOnce(std::io::Error) -> Error {
        let what = what.into();
        move |source| Error::Io { what, source }
    }

    pub(crate) fn import(message: impl Into<String>) -> Error {
        Error::Import { message: message.into(), cause: None }
    }

    pub(crate) fn import_because(message: impl Into<String>, cause: impl Into<Cause>) -> Error {
        Error::Import { message: message.into(), cause: Some(cause.into()) }
    }

    pub(crate) fn scenario(message: impl Into<String>) -> Error {
        Error::Scenario { message: message.into(), cause: None }
    }

    pub(crate) fn scenario_because(message: impl Into<String>, cause: impl Into<Cause>) -> Error {
        Error::Scenario { message: message.into(), cause: Some(cause.into()) }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Fmi { function, instance, status, log } => {
                write!(f, "{function} of {instance} returned {status}")?;
                match log {
                    Some(message) => write!(f, ": {message}"),
                    None => Ok(()),
                }
            }
            Error::Call(message) | Error::Trace(message) => f.write_str(message),
            Error::Import { message, cause } | Error::Scenario { message, cause } => match cause {
                Some(cause) => write!(f, "{message}: {cause}"),
                None => f.write_str(message),
            },
            Error::Io { what, source } => write!(f, "{what}: {source}"),
            Error::Context { context, source } => write!(f, "{context}: {source}"),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Error::Import { cause: Some(cause), .. } | Error::Scenario { cause: Some(cause), .. } => {
                Some(cause.as_ref())
            }
            Error::Io { source, .. } => Some(source),
            Error::Context { source, .. } => Some(source.as_ref()),
            _ => None,
        }
    }
}

/// The runner's results.
pub type Result<T, E = Error> = std::result::Result<T, E>;

#[cfg(test)]
mod tests {
    use super::*;
    use std::error::Error as _;

    #[test]
    fn the_text_is_the_context_chain_and_source_walks_it() {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "gone");
        let e = Error::io("cannot read x.toml")(io).context("scenario fig8");
        assert_eq!(e.to_string(), "scenario fig8: cannot read x.toml: gone");
        let inner = e.source().expect("the context's source");
        assert_eq!(inner.to_string(), "cannot read x.toml: gone");
        assert_eq!(inner.source().map(|s| s.to_string()).as_deref(), Some("gone"));
        let fmi = Error::Fmi {
            function: "fmi2DoStep",
            instance: "plant".into(),
            status: "fmi2Error".into(),
            log: Some("m_L = 0 refused".into()),
        };
        assert_eq!(fmi.to_string(), "fmi2DoStep of plant returned fmi2Error: m_L = 0 refused");
        assert!(fmi.source().is_none());
    }
}
