//! The tick: one controller period, from the measurements to the torques, allocation-free.
//! [`law`] runs it (the running state and its order of work); its parts are the
//! references ([`trajectory`]) kept within the operating envelope ([`envelope`]), the
//! feedforward ([`feedforward`]), the estimates of [`crate::estimation`] and the feedback
//! from the design's gain tables; [`sampler`] is the grid of ticks the interfaces run it on.
//! [`standstill`] hands a load at rest to the holding brakes and takes it back.

pub mod envelope;
pub mod fastmath;
pub mod feedforward;
pub mod hoist;
pub mod law;
pub mod sampler;
pub mod standstill;
pub mod supervision;
pub mod trajectory;
