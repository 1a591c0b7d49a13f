//! The crane model the controller computes with (the paper's §2–4): its parameters and
//! operating point, the full linear model (1)–(7), the reduced design models of the y-axis
//! (8)–(11) and the b-axis (13)–(15), and the static relations of the nonlinear model
//! (docs/model-and-control.md). Depends on nothing else of the crate.

use nalgebra::{Matrix2, SMatrix, Vector2, Vector4};

pub type Mat4 = SMatrix<f64, 4, 4>;
pub type Mat8 = SMatrix<f64, 8, 8>;

/// The controller's model parameters: the crane's mechanics of `crane_interface` (its own
/// values, which may differ from the plant's), by their symbols through `Deref`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelParameters(pub crane_interface::Mechanics);

impl std::ops::Deref for ModelParameters {
    type Target = crane_interface::Mechanics;

    fn deref(&self) -> &crane_interface::Mechanics {
        &self.0
    }
}

/// The operating point p = [l_R0, m_L] (the paper's §2).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[allow(non_snake_case)]
pub struct OperatingPoint {
    pub l_R0: f64,
    pub m_L: f64,
}

/// ẋ = A x + b u of a 4-state axis model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisModel {
    pub a: Mat4,
    pub b: Vector4<f64>,
}

/// Second-order form M q̈ + D q̇ + K q = f of a 2-DOF reduced model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReducedModel {
    pub m: Matrix2<f64>,
    pub d: Matrix2<f64>,
    pub k: Matrix2<f64>,
}

impl ModelParameters {
    /// M, D, K of the linear model (2)–(4), q = [y_T, φ_R, b_C, φ_L].
    pub fn linear(&self, op: &OperatingPoint) -> (Mat4, Mat4, Mat4) {
        let (m, l, s, g) = (op.m_L, op.l_R0, self.s_L, self.g);
        let m11 = self.m_T + self.J_MT * self.k_GT * self.k_GT + m;
        #[rustfmt::skip]
        let mm = Mat4::new(
            m11,   m * l,     m,                                  m * s,
            m * l, m * l * l, m * l,                              m * l * s,
            m,     m * l,     m + self.J_MC * self.k_GC * self.k_GC, m * s,
            m * s, m * l * s, m * s,                              m * s * s + self.J_Lx,
        );
        let d = Mat4::from_diagonal(&Vector4::new(self.d_T, 0.0, self.d_C, 0.0));
        #[rustfmt::skip]
        let k = Mat4::new(
            0.0, 0.0,       0.0,   0.0,
            0.0, m * l * g, 0.0,   0.0,
            0.0, 0.0,       0.0,   m * g,
            0.0, 0.0,       m * g, m * s * g,
        );
        (mm, d, k)
    }

    /// ẋ = A x + B u of (7), x = [q, q̇], u = [F_MT, F_MC].
    pub fn full_state_space(&self, op: &OperatingPoint) -> Option<(Mat8, SMatrix<f64, 8, 2>)> {
        let (mm, d, k) = self.linear(op);
        let minv = mm.try_inverse()?;
        let mut a = Mat8::zeros();
        a.fixed_view_mut::<4, 4>(0, 4).copy_from(&Mat4::identity());
        a.fixed_view_mut::<4, 4>(4, 0).copy_from(&(-minv * k));
        a.fixed_view_mut::<4, 4>(4, 4).copy_from(&(-minv * d));
        let mut b = SMatrix::<f64, 8, 2>::zeros();
        b.fixed_view_mut::<4, 1>(4, 0).copy_from(&minv.column(0));
        b.fixed_view_mut::<4, 1>(4, 1).copy_from(&minv.column(2));
        Some((a, b))
    }

    /// y-axis design model (8)–(11): b_C = 0, φ_L = φ_R, in q_y = [y_T, φ_R]; J_yᵀ M J_y etc.
    /// with J_y mapping [y_T, φ_R] to q = [y_T, φ_R, 0, φ_R], written out.
    pub fn y_reduced(&self, op: &OperatingPoint) -> ReducedModel {
        let (m, l, s, g) = (op.m_L, op.l_R0, self.s_L, self.g);
        let lever = l + s;
        let m12 = m * lever;
        ReducedModel {
            m: Matrix2::new(self.m_T + self.J_MT * self.k_GT * self.k_GT + m, m12, m12, m * lever * lever + self.J_Lx),
            d: Matrix2::new(self.d_T, 0.0, 0.0, 0.0),
            k: Matrix2::new(0.0, 0.0, 0.0, m * g * lever),
        }
    }

    /// b-axis design model (13)–(14) in q_b = [b_C, φ_L].
    pub fn b_reduced(&self, m_l: f64) -> ReducedModel {
        let (m, s, g) = (m_l, self.s_L, self.g);
        ReducedModel {
            m: Matrix2::new(m + self.J_MC * self.k_GC * self.k_GC, m * s, m * s, self.J_Lx + m * s * s),
            d: Matrix2::new(self.d_C, 0.0, 0.0, 0.0),
            k: Matrix2::new(0.0, m * g, m * g, m * s * g),
        }
    }

    /// y-axis in the feedback state x_y = [y_T, y_L, ẏ_T, ẏ_L], y_L = y_T + (l_R0 + s_L) φ_R.
    pub fn y_axis(&self, op: &OperatingPoint) -> Option<AxisModel> {
        let r = self.y_reduced(op);
        let base = r.state_space(Vector2::new(1.0, 0.0))?;
        let lever = op.l_R0 + self.s_L;
        let t2 = Matrix2::new(1.0, 0.0, 1.0, lever);
        let mut t = Mat4::zeros();
        t.fixed_view_mut::<2, 2>(0, 0).copy_from(&t2);
        t.fixed_view_mut::<2, 2>(2, 2).copy_from(&t2);
        let tinv = t.try_inverse()?;
        Some(AxisModel { a: t * base.a * tinv, b: t * base.b })
    }

    /// b-axis in x_b = [b_C, φ_L, ḃ_C, φ̇_L], input F_MC.
    pub fn b_axis(&self, m_l: f64) -> Option<AxisModel> {
        self.b_reduced(m_l).state_space(Vector2::new(1.0, 0.0))
    }

    /// The paper's per-axis gains acting on the full state ((23)): x_y = [y_T, y_T +
    /// (l_R0+s_L) φ_R, ẏ_T, ẏ_T + (l_R0+s_L) φ̇_R], x_b = [b_C, φ_L, ḃ_C, φ̇_L].
    pub fn decentral_gain(&self, op: &OperatingPoint, k_y: &Vector4<f64>, k_b: &Vector4<f64>) -> SMatrix<f64, 2, 8> {
        let lever = op.l_R0 + self.s_L;
        let mut k = SMatrix::<f64, 2, 8>::zeros();
        k[(0, 0)] = k_y[0] + k_y[1];
        k[(0, 1)] = k_y[1] * lever;
        k[(0, 4)] = k_y[2] + k_y[3];
        k[(0, 5)] = k_y[3] * lever;
        k[(1, 2)] = k_b[0];
        k[(1, 3)] = k_b[1];
        k[(1, 6)] = k_b[2];
        k[(1, 7)] = k_b[3];
        k
    }

    /// The full 8-state closed loop with both decentralised feedbacks acting through the
    /// states they are designed on (u = −K_FB x, (23)).
    pub fn full_closed_loop(&self, op: &OperatingPoint, k_y: &Vector4<f64>, k_b: &Vector4<f64>) -> Option<Mat8> {
        let (a, b) = self.full_state_space(op)?;
        let k = self.decentral_gain(op, k_y, k_b);
        Some(a - b * k)
    }
}

impl ReducedModel {
    pub fn state_space(&self, input: Vector2<f64>) -> Option<AxisModel> {
        let minv = self.m.try_inverse()?;
        let mut a = Mat4::zeros();
        a.fixed_view_mut::<2, 2>(0, 2).copy_from(&Matrix2::identity());
        a.fixed_view_mut::<2, 2>(2, 0).copy_from(&(-minv * self.k));
        a.fixed_view_mut::<2, 2>(2, 2).copy_from(&(-minv * self.d));
        let mut b = Vector4::zeros();
        b.fixed_rows_mut::<2>(2).copy_from(&(minv * input));
        Some(AxisModel { a, b })
    }
}

/// The carriage force holding the load at rest at φ_L: m_L g sin φ_L (from sin φ_L, which
/// the callers have at hand).
pub fn holding_force(m_l: f64, g: f64, sin_phi_l: f64) -> f64 {
    m_l * g * sin_phi_l
}

/// The load's static moment balance about the rope end that a carriage displacement leaves,
/// m_L g (b_C cos φ_L + s_L sin φ_L): zero at the rest relation (from sin φ_L and cos φ_L).
pub fn moment_residual(m_l: f64, g: f64, s_l: f64, b_c: f64, (sin_phi_l, cos_phi_l): (f64, f64)) -> f64 {
    m_l * g * (b_c * cos_phi_l + s_l * sin_phi_l)
}

#[cfg(test)]
mod tests {
    use super::*;

    const NOMINAL: ModelParameters = ModelParameters(crane_interface::Mechanics::NOMINAL);

    #[test]
    fn the_written_out_y_model_is_the_projection_of_the_full_model() {
        let op = OperatingPoint { l_R0: 3.7, m_L: 1234.0 };
        let (mm, d, k) = NOMINAL.linear(&op);
        let j = SMatrix::<f64, 4, 2>::new(1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);
        let r = NOMINAL.y_reduced(&op);
        assert!((r.m - j.transpose() * mm * j).amax() < 1e-9);
        assert!((r.d - j.transpose() * d * j).amax() < 1e-12);
        assert!((r.k - j.transpose() * k * j).amax() < 1e-9);
    }

    #[test]
    fn the_y_design_model_is_a_physical_pendulum_of_length_l_plus_s() {
        // At rest with the trolley held, the load swings with ω² = m g (l+s) / (m (l+s)² + J).
        let op = OperatingPoint { l_R0: 4.85, m_L: 930.0 };
        let r = NOMINAL.y_reduced(&op);
        let lever = op.l_R0 + NOMINAL.s_L;
        let w2 = r.k[(1, 1)] / r.m[(1, 1)];
        let expected = op.m_L * NOMINAL.g * lever / (op.m_L * lever * lever + NOMINAL.J_Lx);
        assert!((w2 - expected).abs() < 1e-12 * expected);
    }
}
