//! Design time: what the initialisation computes once from the configuration, before the
//! first tick. [`pipeline`] is the way through it: the velocity estimator's check, then the
//! paper's per-axis tables ([`lqr`] on the reduced models, [`schedule`]) and their
//! certificates, or the coupled design ([`coupled`]) and its certificate; the whole-loop
//! certificates ([`certificate`]) probe the estimators of [`crate::estimation`] as they run.
//! The numerics: the Riccati equations ([`care`], [`coupled::care`](mod@coupled::care)), the eigenvalues of the
//! sampled loops ([`eigen`]) and the split of independent work over two threads
//! ([`parallel`]). [`rest_loop`] is the analysis of the loop at rest with the drives'
//! friction (hunting) that the certificates' friction check guards against, for the
//! examples and the tests.

pub mod care;
pub mod certificate;
pub mod coupled;
pub mod dare;
pub mod eigen;
pub mod hoist_bound;
pub mod lqr;
pub mod parallel;
pub mod pipeline;
pub mod rest_loop;
pub mod schedule;
