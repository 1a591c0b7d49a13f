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
//! This observer estimates a disturbance on every row of the full model (1)–(5),
//! M q̈ + D q̇ + G(q) = F_u u − d, q = [y_T, φ_R, b_C, φ_L] (G the gravity terms of the
//! nonlinear model, docs/model-and-control.md), each with an integrator model, from the measured
//! state: d̂ = ρ − α0 M q̇, ρ̇ = −α0 ρ + α0² M q̇ + α0 (F_u u − D q̇ − G(q)), so that the error
//! obeys ė = −α0 e on the model. It must be the full model: on the b-axis design model the
//! rope's own swing (ÿ_S other than its reference) is a "disturbance" of the load row, and
//! moving the carriage reference with it closes a loop through the rope that is unstable
//! (measured: 30° oscillations). d̂_C (row 3) is compensated at the carriage drive like the
//! paper's F̂_FC; d̂₄, the load's moment, moves the carriage reference to where the load
//! rests at the reference angle: b_C = −s_L tan φ_L − d̂₄ / (m_L g cos φ_L).

use nalgebra::{Matrix4, Vector4};

use crate::model::{ModelParameters, OperatingPoint};

#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct LoadObserver {
    pub rho: [f64; 4],
}

/// The gravity terms G(q) of the nonlinear model (docs/model-and-control.md, h at rest):
/// [0, m l g sin φ_R, m g sin φ_L, m g (b_C cos φ_L + s_L sin φ_L)].
pub fn gravity(p: &ModelParameters, op: &OperatingPoint, q: &[f64; 4]) -> Vector4<f64> {
    gravity_with(p, op, q, q[1].sin(), q[3].sin_cos())
}

/// [`gravity`] with sin φ_R and (sin φ_L, cos φ_L) of `q` already known (the tick has them).
pub fn gravity_with(
    p: &ModelParameters,
    op: &OperatingPoint,
    q: &[f64; 4],
    sin_rope: f64,
    load: (f64, f64),
) -> Vector4<f64> {
    let (m, g) = (op.m_L, p.g);
    Vector4::new(
        0.0,
        m * op.l_R0 * g * sin_rope,
        crate::model::holding_force(m, g, load.0),
        crate::model::moment_residual(m, g, p.s_L, q[2], load),
    )
}

/// The model the observer runs on at an operating point: M and D of (2), (3).
#[derive(Clone, Copy, Debug)]
pub struct LoadModel {
    pub p: ModelParameters,
    pub op: OperatingPoint,
    pub m: Matrix4<f64>,
    pub d: Matrix4<f64>,
    pub alpha_0: f64,
}

impl LoadModel {
    pub fn new(p: &ModelParameters, op: &OperatingPoint, alpha_0: f64) -> Self {
        let (m, d, _) = p.linear(op);
        LoadModel { p: *p, op: *op, m, d, alpha_0 }
    }
}

impl LoadObserver {
    /// Starts with d̂ = 0.
    pub fn reset(&mut self, qd: &[f64; 4], lm: &LoadModel) {
        let r = lm.alpha_0 * (lm.m * Vector4::from(*qd));
        self.rho = [r[0], r[1], r[2], r[3]];
    }

    /// d̂ = ρ − α0 M q̇: forces on y_T and b_C, moments on the rope and the load.
    pub fn estimate(&self, qd: &[f64; 4], lm: &LoadModel) -> Vector4<f64> {
        Vector4::from(self.rho) - lm.alpha_0 * (lm.m * Vector4::from(*qd))
    }

    /// The carriage reference that lets the load rest at φ_L despite the moment d̂₄:
    /// the shift −d̂₄ / (m_L g cos φ_L) of b_C.
    pub fn carriage_shift(moment: f64, lm: &LoadModel, phi_ref: f64) -> f64 {
        Self::carriage_shift_with_cos(moment, lm, phi_ref.cos())
    }

    /// [`LoadObserver::carriage_shift`] with cos φ_L,ref already known.
    pub fn carriage_shift_with_cos(moment: f64, lm: &LoadModel, cos_phi_ref: f64) -> f64 {
        -moment / (lm.op.m_L * lm.p.g * cos_phi_ref)
    }

    /// Advances ρ over one period with the drive forces `u` = [trolley, carriage] (applied,
    /// less the friction the controller accounts for itself), exact for inputs held over
    /// the period; `decay` = e^{−α0 T_s}.
    pub fn update(&mut self, q: &[f64; 4], qd: &[f64; 4], lm: &LoadModel, u: [f64; 2], decay: f64) {
        self.update_with(qd, lm, u, decay, (1.0 - decay) / lm.alpha_0, gravity(&lm.p, &lm.op, q));
    }

    /// [`LoadObserver::update`] with the hold factor (1 − decay)/α0 and the gravity terms G(q)
    /// already known ([`gravity_with`]): the law keeps the one and has the sines of the other.
    pub fn update_with(
        &mut self,
        qd: &[f64; 4],
        lm: &LoadModel,
        u: [f64; 2],
        decay: f64,
        hold: f64,
        gravity: Vector4<f64>,
    ) {
        let a0 = lm.alpha_0;
        let v = Vector4::from(*qd);
        let known = Vector4::new(u[0], 0.0, u[1], 0.0) - lm.d * v - gravity;
        let r = a0 * a0 * (lm.m * v) + a0 * known;
        let k = hold;
        for i in 0..4 {
            self.rho[i] = decay * self.rho[i] + k * r[i];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const P: ModelParameters = ModelParameters(crane_interface::Mechanics::NOMINAL);
    const OP: OperatingPoint = OperatingPoint { l_R0: 4.85, m_L: 800.0 };

    #[test]
    fn at_rest_it_finds_the_moment_of_a_misplaced_centre_of_gravity_and_the_shift_that_removes_it() {
        // The real load's centre of gravity is 5 % lower: it rests at b_C = −1.05 s tan φ.
        let phi = 6f64.to_radians();
        let s_true = P.s_L * 1.05;
        let b_rest = -s_true * phi.tan();
        let q = [0.3, 0.0, b_rest, phi];
        let lm = LoadModel::new(&P, &OP, 5.0);
        let mut o = LoadObserver::default();
        o.reset(&[0.0; 4], &lm);
        let u = [25.0, OP.m_L * P.g * phi.sin() + 40.0]; // friction 25 N, 40 N
        let decay = (-lm.alpha_0 * 1e-3f64).exp();
        for _ in 0..5000 {
            o.update(&q, &[0.0; 4], &lm, u, decay);
        }
        let d = o.estimate(&[0.0; 4], &lm);
        assert!((d[0] - 25.0).abs() < 1e-6 && d[1].abs() < 1e-6, "{d}");
        assert!((d[2] - 40.0).abs() < 1e-6, "force {}", d[2]);
        // d₄ = m g (s_true − s) sin φ.
        let d4 = OP.m_L * P.g * (s_true - P.s_L) * phi.sin();
        assert!((d[3] - d4).abs() < 1e-6 * d4.abs(), "moment {} vs {d4}", d[3]);
        let b_ref = crate::tick::feedforward::statics::rest_carriage(P.s_L, &[phi, 0.0, 0.0, 0.0, 0.0])[0]
            + LoadObserver::carriage_shift(d[3], &lm, phi);
        assert!((b_ref - b_rest).abs() < 1e-9, "{b_ref} vs {b_rest}");
    }

    #[test]
    fn the_estimation_error_decays_at_alpha_0_while_the_crane_swings() {
        // The observer's own model (M, D of (2)–(3), the gravity terms G(q)) driven by known
        // forces and constant disturbances: the estimate's error shrinks by e^{-α0 t},
        // whatever the rope does.
        let lm = LoadModel::new(&P, &OP, 5.0);
        let d = Vector4::new(-60.0, 15.0, 120.0, -35.0);
        let h = 1e-4;
        let (mut q, mut qd) = (Vector4::<f64>::zeros(), Vector4::<f64>::zeros());
        let minv = lm.m.try_inverse().unwrap();
        let mut o = LoadObserver::default();
        o.reset(&[0.0; 4], &lm);
        let decay = (-lm.alpha_0 * h).exp();
        let e0 = d.norm();
        let mut t = 0.0f64;
        while t < 1.0 {
            let u = [800.0 * (2.0 * t).sin(), 300.0 * (3.0 * t).sin() - 5000.0 * q[2] - 20000.0 * q[3] - 800.0 * qd[2]];
            let (qa, qda): ([f64; 4], [f64; 4]) = (q.into(), qd.into());
            o.update(&qa, &qda, &lm, u, decay);
            let acc = minv * (Vector4::new(u[0], 0.0, u[1], 0.0) - lm.d * qd - gravity(&P, &OP, &qa) - d);
            q += qd * h;
            qd += acc * h;
            t += h;
        }
        let e = (d - o.estimate(&qd.into(), &lm)).norm();
        println!("error ratio {:.3e} (e^-5 = {:.3e})", e / e0, (-5f64).exp());
        // e^{-α0 t} = e^{-5} = 0.0067 after 1 s; measured 0.83 × that (the test's Euler
        // plant is not the observer's exact hold): within a factor of 2 either way.
        let ratio = e / e0 / (-5f64).exp();
        assert!((0.5..2.0).contains(&ratio), "error {e} from {e0}: {ratio} × e^-5");
    }
}
