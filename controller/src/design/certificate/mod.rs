//! The whole-loop stability certificate, for both designs: the controller as it runs,
//! sampled at T_s — the plant's linear model (1)–(5) discretised exactly for inputs held over
//! a period (zero-order hold), the feedback (per-axis or coupled, with the gains interpolated
//! as at run time), the two disturbance observers with their compensation and, with integral
//! action, the two error integrators — checked at every grid point and every cell centre of
//! the gain table, and for plants whose load mass and rope length differ from the values
//! the controller is given (the measurements it schedules on) by the configured relative
//! errors: the 3 × 3 combinations of {−, 0, +} mass error and {−, 0, +} rope error.
//!
//! The observers enter as the linear maps their code implements: each is probed through
//! [`Observer::update`] and [`Observer::estimate`] (both linear in the observer state, the
//! measured coordinates and the applied force), so the certificate follows the observer as
//! it is written ([`probe`]).
//!
//! [`Observer::update`]: crate::estimation::observer::Observer::update
//! [`Observer::estimate`]: crate::estimation::observer::Observer::estimate

pub mod certify;
pub mod designs;
pub mod loops;
pub mod poles;
pub mod probe;
pub mod sampled;
pub mod table;

#[cfg(test)]
mod reference;
#[cfg(test)]
mod tests;

pub use certify::{certify, certify_each, points, Feedback, Finding, Outcome};
pub use designs::{
    auto, certify_friction, certify_paper, certify_sliding, design_coupled, design_coupled_for, DesignLog,
};
pub use loops::{paper_feedback, structure, FullFeedback, LoopStructure};
pub use poles::{delay_margin, worst_pole};
pub use sampled::{closed_loop, estimated_closed_loop};
pub use table::TableFeedback;
