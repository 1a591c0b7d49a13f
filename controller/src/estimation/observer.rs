//! Reduced-order disturbance observers (the paper's §6, (26)–(31)) for both axes: the friction
//! force not covered by the friction feedforward, modelled as constant (integrator
//! disturbance model), estimated with a single error pole at −α0 from the measured state.
//!
//! On a 2-DOF design model M q̈ + D q̇ + K q = [u − d − e_1, −e_2] the drive coordinate
//! obeys q̈_1 = φ − c d with c = (M⁻¹)₁₁ and φ the known part. With d̂ = ρ + h₃ q̇₁ and
//! ρ̇ = a_ρ ρ + a_ρ h₃ q̇₁ − h₃ φ, the error e = d − d̂ obeys ė = a_ρ e, a_ρ = h₃ c: hence
//! h₃ = −α0 / c, which is (30) since c = (J_Lx + m_L s_L²)/n_a on the b-axis.

use nalgebra::{Matrix2, Vector2};

use crate::model::ReducedModel;

#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Observer {
    /// ρ of (26).
    pub rho: f64,
}

/// The observer's view of one tick: design model and measured coordinates.
pub struct AxisMeasurement {
    pub model: ReducedModel,
    pub q: Vector2<f64>,
    pub qd: Vector2<f64>,
    /// Known forces on the two coordinates besides the drive force (the b-axis coupling
    /// through ÿ_S; zero on the y-axis).
    pub coupling: Vector2<f64>,
}

/// The observer's gains for one tick: M⁻¹ of the design model and h₃.
#[derive(Clone, Copy, Debug)]
pub struct Gains {
    minv: Matrix2<f64>,
    h3: f64,
}

impl AxisMeasurement {
    /// M⁻¹ and h₃ = −α0 / (M⁻¹)₁₁, once per tick.
    pub fn gains(&self, alpha0: f64) -> Option<Gains> {
        Gains::of(&self.model, alpha0)
    }
}

impl Gains {
    /// M⁻¹ and h₃ = −α0 / (M⁻¹)₁₁ of a design model.
    pub fn of(model: &ReducedModel, alpha0: f64) -> Option<Gains> {
        let minv = model.m.try_inverse()?;
        Some(Gains { minv, h3: -alpha0 / minv[(0, 0)] })
    }
}

impl Observer {
    /// Starts with d̂ = 0.
    pub fn reset(&mut self, m: &AxisMeasurement, alpha0: f64) {
        self.rho = m.gains(alpha0).map_or(0.0, |g| -g.h3 * m.qd[0]);
    }

    /// d̂ = ρ + h₃ q̇₁.
    pub fn estimate(&self, m: &AxisMeasurement, g: &Gains) -> f64 {
        self.rho + g.h3 * m.qd[0]
    }

    /// Advances ρ over one period T_s with the linear drive force `u_lin` actually applied
    /// (after saturation, without the friction feedforward): exact for inputs held over
    /// the period. `decay` = e^{−α0 T_s}.
    pub fn update(&mut self, m: &AxisMeasurement, g: &Gains, u_lin: f64, alpha0: f64, decay: f64) {
        self.update_held(m, g, u_lin, alpha0, decay, hold_factor(alpha0, decay));
    }

    /// [`Observer::update`] with its [`hold_factor`] already known (the law keeps it: a
    /// division less per tick and axis).
    pub fn update_held(&mut self, m: &AxisMeasurement, g: &Gains, u_lin: f64, alpha0: f64, decay: f64, hold: f64) {
        let a = -alpha0;
        let known = Vector2::new(u_lin, 0.0) + m.coupling - m.model.d * m.qd - m.model.k * m.q;
        let phi = (g.minv * known)[0];
        let r = a * g.h3 * m.qd[0] - g.h3 * phi;
        // ρ(T) = e^{aT} ρ + (e^{aT} − 1)/a · r
        self.rho = decay * self.rho + hold * r;
    }
}

/// (e^{aT} − 1)/a, a = −α0, of the observer's exact hold over a period (`decay` = e^{aT}).
pub fn hold_factor(alpha0: f64, decay: f64) -> f64 {
    (decay - 1.0) / -alpha0
}
