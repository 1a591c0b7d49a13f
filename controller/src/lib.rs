//! CraneController: the gain-scheduled trajectory controller of the y-axis and b-axis
//! (seed §4–7) as an FMI 2.0 Co-Simulation model, sampled like a PLC task.
//!
//! u = u_LF + u_NF + u_FB + u_DC (32) per axis, torque u/k_G saturated at its limit:
//! - u_LF: flat-inverse feedforward, central or decentralised ([`feedforward`]);
//! - u_NF: the controller's friction model at the reference velocities;
//! - u_FB = −kᵀ(x − x_ref) with LQR gains interpolated from tables ([`schedule`]);
//! - u_DC = F̂ from reduced disturbance observers ([`observer`]).
//!
//! Beyond the paper, each selectable (all off: the paper's scheme): observers that know the
//! friction model at the measured velocity (no hunting at rest, [`rest_loop`]), the static
//! feedforward from the nonlinear model ([`static_feedforward`]) and a full-model observer
//! of the load's moment that moves the carriage reference ([`load_observer`]).
//!
//! Layout: [`law`] is the control law (configuration, measurements, one tick; no FMI
//! types), [`sampler`] the tick grid, [`params`] the configuration from the parameter
//! values, [`fmi`] the FMU (values ↔ law, the FMU state) and `capi` the native C API; the
//! design (`design`, `care`, `schedule`) and the signals (`trajectory`, `feedforward`,
//! `observer`) are the law's parts.

#[cfg(feature = "c-api")]
pub mod capi;
pub mod care;
pub mod certificate;
pub mod coupled;
pub mod design;
pub mod eigen;
pub mod encoder_filter;
pub mod envelope;
pub mod feedforward;
pub mod fmi;
pub mod law;
pub mod load_observer;
pub mod observer;
pub mod parallel;
pub mod params;
pub mod rest_loop;
pub mod sampler;
pub mod schedule;
pub mod static_feedforward;
pub mod trajectory;
pub mod variables;
pub mod velocity_estimator;

/// The friction law the plant simulates, for the friction feedforward.
pub use crane_friction::Friction;
pub use fmi::CraneController;
pub use law::{Config, Log, Measurement, TickOutput};

/// The longest transition: speed and acceleration limits may lengthen a move up to here
/// (about 32 years), never to an infinite duration.
// A limit of the law ([`Config::duration`]) and of a restored FMU state; declared here, at
// the top of the C header that cbindgen writes (crate root first, then the modules).
pub const MAX_TRANSITION_TIME: f64 = 1e9;

// The packaged FMU exports the standard names; the feature `fmi-prefix` the prefixed ones
// (FMI2_FUNCTION_PREFIX, for static linking beside the other model: bundle/).
#[cfg(not(feature = "fmi-prefix"))]
fmu::export_fmu!(CraneController);
#[cfg(feature = "fmi-prefix")]
fmu::export_fmu!(CraneController, prefix = "CraneController_");
