//! Estimation: what the law knows beyond the measurements. The reduced disturbance
//! observers of the paper ([`observer`]), the full-model observer of the load's moment
//! ([`load_observer`]), the positions between encoder counts ([`encoder_filter`]) and the
//! velocities from the encoders alone ([`velocity_estimator`]). Each is designed at
//! initialisation and run every tick; the whole-loop certificates probe this same code, so
//! it sits below both the design and the tick and depends only on the model and the
//! configuration.

pub mod encoder_filter;
pub mod load_observer;
pub mod observer;
pub mod velocity_estimator;
