//! The loop a configuration runs, as the certificates see it: what runs besides the feedback
//! ([`LoopStructure`]) and the feedback on the full state ([`FullFeedback`]).

use nalgebra::{Matrix2, SMatrix};

use crate::config::{Config, EstimatorTuning, Scheme, VelocitySource};
use crate::model::{ModelParameters, OperatingPoint};

/// What runs besides the feedback gains.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopStructure {
    /// u_DC = F̂ is applied (the observers run either way).
    pub observer: bool,
    pub alpha_0: f64,
    /// Sampling period T_s.
    pub period: f64,
    /// Which error integrators run, [y_L, φ_L] (coupled design with integral action).
    pub integral: [bool; 2],
    /// The full-model load-moment observer replaces the b-axis estimate and shifts the
    /// carriage reference (`load_moment_observer`).
    pub load_moment_observer: bool,
    /// The friction law's slopes at rest as viscous terms (N·s/m): on the plant's trolley and
    /// carriage, and inside the observers (`friction_aware_observer`: they take the model's
    /// friction at the measured velocity as known). Zero: friction left out.
    pub plant_slope: [f64; 2],
    pub model_slope: [f64; 2],
    /// A pure delay of this many periods between the torques computed and the torques the
    /// plant applies (the observers see the torques as computed): the delay margin.
    pub delay: usize,
    /// `velocity_source = estimated`: the law sees the Kalman filter's estimate, designed
    /// with these weights at the controller's operating point ([`crate::design::certificate::estimated_closed_loop`]).
    pub estimator: Option<EstimatorTuning>,
}

/// The feedback at one operating point as the controller applies it on the full state:
/// u_FB = −K x − K_i z.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FullFeedback {
    pub k: SMatrix<f64, 2, 8>,
    pub k_i: Matrix2<f64>,
}

/// The paper's per-axis gains acting on the full state ((23)): x_y = [y_T, y_T +
/// (l_R0+s_L) φ_R, ẏ_T, ẏ_T + (l_R0+s_L) φ̇_R], x_b = [b_C, φ_L, ḃ_C, φ̇_L].
pub fn paper_feedback(
    p: &ModelParameters,
    op: &OperatingPoint,
    k_y: &nalgebra::Vector4<f64>,
    k_b: &nalgebra::Vector4<f64>,
) -> FullFeedback {
    let k = p.decentral_gain(op, k_y, k_b);
    FullFeedback { k, k_i: Matrix2::zeros() }
}

/// The loop structure a configuration runs.
pub fn structure(c: &Config) -> LoopStructure {
    LoopStructure {
        observer: c.observer,
        alpha_0: c.alpha_0,
        period: c.period,
        integral: if c.scheme == Scheme::Coupled { c.coupled.integrators() } else { [false; 2] },
        load_moment_observer: c.load_moment_observer,
        plant_slope: [0.0; 2],
        model_slope: [0.0; 2],
        delay: 0,
        estimator: (c.velocity_source == VelocitySource::Estimated).then_some(c.estimator),
    }
}
