//! The coupled design (`design = coupled`): one time-weighted LQR (16)–(18) on the full
//! linear 8-state model (1)–(5) with both drive forces as inputs, optionally augmented by
//! the integrals of the y_L and φ_L errors (`integral_action`), solved at every point of the
//! (l_R0, m_L) gain table and interpolated bilinearly at run time like the paper's tables.
//!
//! The weights are Bryson maxima (weight = 1/max²) of physical quantities: the load
//! position y_L = y_T + l_R0 φ_R + b_C + s_L φ_L, the load angle φ_L, the rope angle φ_R,
//! the carriage displacement b_C, the four velocities and, with integral action, the two
//! error integrals. The encoders quantise positions and angles only (the velocities are
//! measured), so the position weights set how much an encoder step moves the torque: the
//! defaults keep y_L and the rope angle soft and put the stiffness into the velocities and
//! the integrals (see the unit tests for the encoder-step forces).

pub mod care;
pub mod lqr;
pub mod schedule;
pub mod sliding;

#[cfg(test)]
mod tests;

pub use care::{care, residual, CareFailure};
pub use lqr::{lqr, lqr_for, output_matrix, CoupledGains};
pub use schedule::{CoupledSchedule, ScheduleFailure};
