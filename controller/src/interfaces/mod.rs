//! The controller's interfaces: the FMU ([`fmi`]: values ↔ configuration, measurements and
//! outputs, the FMU state), the native C API for PLC runtimes (`capi`, feature `c-api`), the
//! configuration from the parameter values ([`params`], the hoist's in [`hoist`]), the variable declaration every
//! interface is generated from ([`variables`]) and named parameter variants for analyses
//! ([`variants`]). Everything below (the tick, the design) knows nothing of FMI.

#[cfg(feature = "c-api")]
pub mod capi;
pub mod fmi;
pub mod hoist;
pub mod params;
pub mod variables;
pub mod variants;
