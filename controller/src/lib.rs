//! CraneController: the gain-scheduled trajectory controller of the y-axis and b-axis (the
//! paper's §4–7) as an FMI 2.0 Co-Simulation model, sampled like a PLC task.
//!
//! u = u_LF + u_NF + u_FB + u_DC (32) per axis, torque u/k_G saturated at its limit:
//! - u_LF: flat-inverse feedforward, central or decentralised ([`tick::feedforward`]);
//! - u_NF: the controller's friction model at the reference velocities;
//! - u_FB = −kᵀ(x − x_ref) with LQR gains interpolated from tables ([`design::schedule`]);
//! - u_DC = F̂ from reduced disturbance observers ([`estimation::observer`]).
//!
//! Beyond the paper, each selectable (all off: the paper's scheme): observers that know the
//! friction model at the measured velocity (no hunting at rest, [`design::rest_loop`]), the
//! static feedforward from the nonlinear model ([`tick::feedforward::statics`]) and a
//! full-model observer of the load's moment that moves the carriage reference
//! ([`estimation::load_observer`]).
//!
//! The crate by its parts, each depending only on those listed before it:
//! - [`model`]: the crane's linear models and static relations the controller computes with;
//! - [`config`]: the configuration, the measurements and the log, as plain types;
//! - [`estimation`]: the observers and estimators, designed at initialisation, run every
//!   tick and probed by the certificates;
//! - [`design`]: the initialisation's work, from a configuration to a certified gain schedule;
//! - [`tick`]: one controller period, from the measurements to the torques;
//! - [`interfaces`]: the FMU, the native C API, the parameters and the variable declaration.
// The variable table's macro recurses once per declaration.
#![recursion_limit = "256"]

// Not in alphabetical order (blank lines keep rustfmt from sorting them): cbindgen walks the
// modules in declaration order, and so the C header keeps its published order of constants.
pub mod interfaces;

pub mod design;

pub mod tick;

pub mod config;

pub mod estimation;

pub mod model;

pub use config::{Config, Log, Measurement};
/// The friction law the plant simulates, for the friction feedforward.
pub use crane_friction::Friction;
pub use interfaces::fmi::CraneController;
pub use tick::law::TickOutput;

/// The longest transition: speed and acceleration limits may lengthen a move up to here
/// (about 32 years), never to an infinite duration.
// A limit of the law (`Config::duration`) and of a restored FMU state; declared here, at
// the top of the C header that cbindgen writes (crate root first, then the modules).
pub const MAX_TRANSITION_TIME: f64 = 1e9;

// The packaged FMU exports the standard names; the feature `fmi-prefix` the prefixed ones
// (FMI2_FUNCTION_PREFIX, for static linking beside the other model: bundle/).
#[cfg(not(any(feature = "fmi-prefix", feature = "fmi3")))]
fmu::export_fmu!(CraneController);
#[cfg(feature = "fmi3")]
fmu::export_fmi3!(CraneController, scheduled);
#[cfg(feature = "fmi-prefix")]
fmu::export_fmu!(CraneController, prefix = "CraneController_");
