//! The operating envelope: what the drives can reach and hold, and transitions
//! that stay within them.
//!
//! - Feasible targets: a held tilt needs the carriage force m_L g sin φ_L (at most
//!   `holding_share` of k_GC·τ_MC,max) and rests at b_C = −s_L tan φ_L (inside the stroke less
//!   its margin); at rest the trolley stands under the load (y_T = y_L less the static offset
//!   of the carriage), inside its travel less its margin. A target beyond is clamped.
//! - Planned transitions: the shortest duration (at least the requested one) whose
//!   feedforward forces stay within `transition_share` of what the holding force leaves of
//!   the limits, and whose y_T,ref, b_C,ref stay inside the travel and stroke, searched at
//!   retarget time only (bounded: a geometric ladder of durations, then bisection, each
//!   candidate checked at a fixed number of samples).
//! - A bounded tick: a tick spends at most a fixed number of reference states on the
//!   searches; one that does not fit runs over the next ticks as a [`job::Job`] while the
//!   references continue, and its transitions start at a tick fixed in advance.
//! - Recovery: a drive saturated longer than `recovery_saturation_time`, or a load error
//!   beyond `recovery_error_*`, re-plans both references from the measured state.
//! - Bumpless start: the references start at rest at the measured load pose.

pub mod job;
pub mod measured;
pub mod plan;
pub mod run;

#[cfg(test)]
mod tests;

pub use job::{Job, JOB_TICKS, TICK_SAMPLES};
pub use measured::{measured_derivatives, measured_load, measured_load_with, AngleTrig, FAST_MODE_SHARE};
pub use plan::{feasible_targets, plan, Plan, Work};
pub use run::{finish, prepare, restart_needed, start_pose, start_references, starting_at, EnvelopeState};
