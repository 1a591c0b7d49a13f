//! The b-axis disturbance observer extended by the load's moment (beyond the paper).
//!
//! The paper's observer (26)–(31) estimates one disturbance, a force on the carriage drive
//! (friction). Model errors of the load — its centre of gravity s_L, its mass — act mostly
//! on the other row of the b-axis model, the load's moment balance about the rope end,
//! which no drive acts on directly: at a held tilt the load rests where
//! m_L g (b_C cos φ_L + s_L sin φ_L) = −d₂ (d₂ the moment the model misses), not where the
//! reference b_C = −s_L tan φ_L puts it, and the feedback ends in a compromise between the
//! b_C and φ_L errors (0.9° at 6° for s_L +5 %) that a force estimate cannot move.
//!
//! This observer estimates both, d = [d₁, d₂] in M q̈ + D q̇ + G(q) = [u, 0] + f_coupling − d
//! (G the gravity terms of the nonlinear model at rest, design note §2), each with an
//! integrator model, from the measured state: d̂ = ρ − α0 M q̇,
//! ρ̇ = −α0 ρ + α0² M q̇ + α0 (known forces), so that the error obeys ė = −α0 e on the
//! design model. d̂₁ is compensated at the drive like the paper's F̂_FC; d̂₂ moves the
//! carriage reference to where the load rests at the reference angle:
//! b_C = −s_L tan φ_L − d̂₂ / (m_L g cos φ_L).

use nalgebra::Vector2;

use crate::observer::AxisMeasurement;

#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct LoadObserver {
    pub rho: [f64; 2],
}

/// The gravity terms G(q) of the b-axis rows at rest: [m g sin φ_L, m g (b_C cos φ_L + s_L sin φ_L)].
pub fn gravity(m_l: f64, g: f64, s_l: f64, b_c: f64, phi_l: f64) -> Vector2<f64> {
    Vector2::new(m_l * g * phi_l.sin(), crate::static_feedforward::moment_residual(m_l, g, s_l, b_c, phi_l))
}

/// The model's quantities the observer needs besides the measurement.
#[derive(Clone, Copy, Debug)]
pub struct LoadModel {
    pub m_l: f64,
    pub g: f64,
    pub s_l: f64,
    pub alpha_0: f64,
}

impl LoadObserver {
    /// Starts with d̂ = 0.
    pub fn reset(&mut self, m: &AxisMeasurement, p: &LoadModel) {
        let r = p.alpha_0 * (m.model.m * m.qd);
        self.rho = [r[0], r[1]];
    }

    /// d̂ = ρ − α0 M q̇: [force on the carriage drive, moment on the load].
    pub fn estimate(&self, m: &AxisMeasurement, p: &LoadModel) -> Vector2<f64> {
        Vector2::new(self.rho[0], self.rho[1]) - p.alpha_0 * (m.model.m * m.qd)
    }

    /// The carriage reference that lets the load rest at φ_L despite the moment d̂₂:
    /// the shift −d̂₂ / (m_L g cos φ_L) of b_C.
    pub fn carriage_shift(moment: f64, p: &LoadModel, phi_ref: f64) -> f64 {
        -moment / (p.m_l * p.g * phi_ref.cos())
    }

    /// Advances ρ over one period with the drive force `u_lin` (applied, less the friction
    /// the controller accounts for itself), exact for inputs held over the period;
    /// `decay` = e^{−α0 T_s}.
    pub fn update(&mut self, m: &AxisMeasurement, p: &LoadModel, u_lin: f64, decay: f64) {
        let a0 = p.alpha_0;
        let known =
            Vector2::new(u_lin, 0.0) + m.coupling - m.model.d * m.qd - gravity(p.m_l, p.g, p.s_l, m.q[0], m.q[1]);
        let r = a0 * a0 * (m.model.m * m.qd) + a0 * known;
        let k = (1.0 - decay) / a0;
        self.rho = [decay * self.rho[0] + k * r[0], decay * self.rho[1] + k * r[1]];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::ModelParameters;

    const P: ModelParameters = ModelParameters {
        m_T: 1500.0,
        J_MT: 0.02,
        k_GT: 150.0,
        J_MC: 0.002,
        k_GC: 628.0,
        J_Lx: 250.0,
        s_L: 0.6,
        d_T: 500.0,
        d_C: 1000.0,
        g: 9.81,
    };

    #[test]
    fn at_rest_it_finds_the_moment_of_a_misplaced_centre_of_gravity_and_the_shift_that_removes_it() {
        // The real load's centre of gravity is 5 % lower: it rests at b_C = −1.05 s tan φ.
        let (m_l, phi) = (800.0, 6f64.to_radians());
        let s_true = P.s_L * 1.05;
        let b_rest = -s_true * phi.tan();
        let model = P.b_reduced(m_l);
        let meas =
            AxisMeasurement { model, q: Vector2::new(b_rest, phi), qd: Vector2::zeros(), coupling: Vector2::zeros() };
        let lm = LoadModel { m_l, g: P.g, s_l: P.s_L, alpha_0: 5.0 };
        let mut o = LoadObserver::default();
        o.reset(&meas, &lm);
        let u = m_l * P.g * phi.sin() + 40.0; // the holding force and 40 N of friction
        let decay = (-lm.alpha_0 * 1e-3f64).exp();
        for _ in 0..5000 {
            o.update(&meas, &lm, u, decay);
        }
        let d = o.estimate(&meas, &lm);
        assert!((d[0] - 40.0).abs() < 1e-6, "force {}", d[0]);
        // d₂ = m g (s_true − s) sin φ.
        let d2 = m_l * P.g * (s_true - P.s_L) * phi.sin();
        assert!((d[1] - d2).abs() < 1e-6 * d2.abs(), "moment {} vs {d2}", d[1]);
        let b_ref = crate::static_feedforward::rest_carriage(P.s_L, &[phi, 0.0, 0.0, 0.0, 0.0])[0]
            + LoadObserver::carriage_shift(d[1], &lm, phi);
        assert!((b_ref - b_rest).abs() < 1e-9, "{b_ref} vs {b_rest}");
    }

    #[test]
    fn the_estimation_error_decays_at_alpha_0_during_motion() {
        // The design model driven by a known force and constant disturbances: the estimate's
        // error shrinks by e^{-α0 t}.
        let m_l = 930.0;
        let model = P.b_reduced(m_l);
        let lm = LoadModel { m_l, g: P.g, s_l: P.s_L, alpha_0: 5.0 };
        let d = Vector2::new(120.0, -35.0);
        let h = 1e-4;
        let (mut q, mut qd) = (Vector2::new(0.0, 0.0), Vector2::new(0.0, 0.0));
        let minv = model.m.try_inverse().unwrap();
        let mut o = LoadObserver::default();
        let meas = |q: Vector2<f64>, qd: Vector2<f64>| AxisMeasurement { model, q, qd, coupling: Vector2::zeros() };
        o.reset(&meas(q, qd), &lm);
        let decay = (-lm.alpha_0 * h).exp();
        let e0 = d.norm();
        let mut t = 0.0;
        while t < 1.0 {
            let u = 300.0 * (3.0 * t).sin() - 5000.0 * q[0] - 20000.0 * q[1] - 800.0 * qd[0];
            o.update(&meas(q, qd), &lm, u, decay);
            let acc = minv * (Vector2::new(u, 0.0) - model.d * qd - gravity(m_l, P.g, P.s_L, q[0], q[1]) - d);
            q += qd * h;
            qd += acc * h;
            t += h;
        }
        let e = (d - o.estimate(&meas(q, qd), &lm)).norm();
        // e^{-5} = 0.0067; the Euler integration of the test adds a little.
        assert!(e < 0.02 * e0, "error {e} from {e0}");
    }
}
