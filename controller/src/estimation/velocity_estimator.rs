//! Velocities from the position and angle encoders alone (`velocity_source = estimated`).
//!
//! A real crane's drives give encoder counts, not velocities; differencing 0.1 mm counts
//! over 1 ms reads 0.1 m/s per count step, and through the velocity gains that chatters the
//! torques to their limits. The estimator is a steady-state Kalman filter on the
//! controller's own linear model ([`crate::model::ModelParameters::full_state_space`], ẋ = A x + B F), augmented by
//! a constant force disturbance d per drive (what friction and load data leave of the
//! applied force), discretised exactly at T_s (zero-order hold of the applied force):
//!
//!   z = [q, q̇, d],  z⁻ₖ = Φ ẑₖ₋₁ + Γ Fₖ₋₁,  ẑₖ = z⁻ₖ + L (qₖ − C z⁻ₖ),
//!
//! with qₖ the four counts, C = [I 0 0], Fₖ₋₁ the force the law applied in the last period
//! (after saturation) less the friction it takes as known (with `friction_aware_observer`
//! the model's at the estimated velocity, else the feedforward's at the reference's), and
//! L = P Cᵀ (C P Cᵀ + R)⁻¹ from the filter's discrete Riccati equation
//! P = Φ P Φᵀ − Φ P Cᵀ (C P Cᵀ + R)⁻¹ C P Φᵀ + Q (structured doubling). The weights are
//! physical: R = diag(σ_y², σ_φ², σ_b², σ_φ²), the encoders' quantisation error (a count
//! over √12, whatever T_s); Q = Γ_w σ_F² (T₁ / T_s) Γ_wᵀ, an unknown force of standard
//! deviation σ_F per period of T₁ = 1 ms at each drive (`estimator_force_noise`), a continuous
//! intensity ([`force_noise_period_factor`]), plus a random walk of d whose standard deviation
//! grows by σ_d per √s (`estimator_disturbance_drift` at the drives,
//! `estimator_rope_moment_drift` on the rope, `estimator_moment_drift` on the load). The
//! ratio of Q to R sets the estimator's bandwidth: the slowest and fastest error poles are
//! reported in logDesign. The rope's drift is small (0.03 N·m against the load's 1 N·m): a
//! fast one lets the filter read a trolley count against a rope-angle count as a moment on
//! the rope, which narrows what the loop tolerates of the trolley encoder's error (below).
//!
//! The law then uses q̂ and q̂̇ in place of the measured positions and velocities (the
//! encoder filter is not needed: q̂ lies between counts already). For the linear model the
//! estimation error e = z − ẑ obeys e⁺ = (I − L C) Φ e whatever the law does (the applied
//! force is a known input): the loop's poles are those of the law with exact states and
//! those of the estimator (separation). That holds only for the exact model: the
//! certificates ([`crate::design::certificate::estimated_closed_loop`]) check the loop with the filter in it,
//! for the plants with load-data errors and at rest with the drives' creep slopes, where the
//! friction the law takes as known at the estimated velocity and the filter's lag matter:
//! with the default weights the rest loop holds to about 1.2 × the model's friction (against
//! 1.5 × with measured velocities), so `certificate_friction` must be lowered to run this.
//! Also measured with that loop (`cargo run --release -p controller --example
//! estimator_rest_loop`): at the creep slope its tolerance of an encoder reading k × the true
//! position is k ≥ 0.76–0.90 for y_T and k ≤ 1.22–2.14 for φ_R (five table points; with the
//! rope's drift at 1 N·m k ≥ 0.80–0.96 and k ≤ 1.06–1.28), still inside a quantiser's
//! describing function (0.8–1.27 for 0.7–3.5 counts): at rest the counts sustain an
//! oscillation of a few counts (fig8-encoders' hold: y_T ±0.4 mm, τ_MT ±3.3 N·m, about 0.5 Hz;
//! with the rope's drift at 1 N·m ±0.5 mm, ±4.4 N·m).

use nalgebra::{Complex, SMatrix, SVector};

use crate::config::{Config, EstimatorTuning, Grid, VelocitySource};
use crate::model::{ModelParameters, OperatingPoint};

/// States: q (4), q̇ (4), d (4).
pub const N: usize = 12;
type MatN = SMatrix<f64, N, N>;

/// The discretised model and the Kalman gain at one operating point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimatorModel {
    pub(crate) phi: MatN,
    pub(crate) gamma: SMatrix<f64, N, 2>,
    pub(crate) gain: SMatrix<f64, N, 4>,
}

/// Φ, Γ of the augmented model at period T: exp of [[A_z T, B_z T], [0, 0]].
fn discretise(p: &ModelParameters, op: &OperatingPoint, period: f64) -> Option<(MatN, SMatrix<f64, N, 2>)> {
    let (a, b) = p.full_state_space(op)?;
    let minv = p.linear(op).0.try_inverse()?;
    let mut m = SMatrix::<f64, 14, 14>::zeros();
    m.fixed_view_mut::<8, 8>(0, 0).copy_from(&(a * period));
    // A generalised force per coordinate, constant over the period: M⁻¹ d in q̈.
    m.fixed_view_mut::<4, 4>(4, 8).copy_from(&(minv * period));
    m.fixed_view_mut::<8, 2>(0, 12).copy_from(&(b * period));
    let e = m.exp();
    Some((e.fixed_view::<N, N>(0, 0).into_owned(), e.fixed_view::<N, 2>(0, 12).into_owned()))
}

/// The stabilising solution of X = Aᵀ X (I + G X)⁻¹ A + H by the structured doubling
/// algorithm (quadratic convergence, no inverse of A); None if it does not converge.
fn dare_doubling(a: MatN, g: MatN, h: MatN) -> Option<MatN> {
    let (mut a, mut g, mut h) = (a, g, h);
    for _ in 0..80 {
        let w = (MatN::identity() + g * h).try_inverse()?;
        let wa = w * a;
        let next_h = h + a.transpose() * h * wa;
        let next_g = g + a * w * g * a.transpose();
        a *= wa;
        let change = (next_h - h).norm();
        h = (next_h + next_h.transpose()) * 0.5;
        g = (next_g + next_g.transpose()) * 0.5;
        if !h.iter().all(|x| x.is_finite()) {
            return None;
        }
        if change <= 1e-13 * h.norm() {
            return Some(h);
        }
    }
    None
}

/// The period at which `estimator_force_noise` is stated: its σ_F is the unknown force's
/// standard deviation per period of 1 ms.
pub(crate) const FORCE_NOISE_PERIOD: f64 = 1e-3;

/// σ_F²(T_s) / σ_F² = T₁ / T_s, T₁ = 1 ms: the force noise as a continuous intensity.
///
/// A force held over a period T with variance σ² moves the velocity by Γ_w ≈ B T of it, a
/// variance of B² σ² T², where white force noise of intensity q_c moves it by B² q_c T: the
/// same intensity q_c = σ_F² T₁ at every period needs σ² = σ_F² T₁ / T. Kept per period
/// instead, the filter's process noise would grow with T_s against the encoders' fixed
/// quantisation (R, a count over √12 per reading whatever T_s), and the filter would speed
/// up towards the sampling limit (its rest loop hunted at π / T_s from 4 ms on). At 1 ms
/// the factor is exactly 1.
pub(crate) fn force_noise_period_factor(period: f64) -> f64 {
    FORCE_NOISE_PERIOD / period
}

impl EstimatorModel {
    /// The filter at an operating point; None where the model is singular or the Riccati
    /// equation has no solution.
    pub fn new(p: &ModelParameters, op: &OperatingPoint, period: f64, t: &EstimatorTuning) -> Option<Self> {
        let (phi, gamma) = discretise(p, op, period)?;
        let mut c = SMatrix::<f64, 4, N>::zeros();
        for i in 0..4 {
            c[(i, i)] = 1.0;
        }
        let [sp, sa] = t.measurement_noise;
        let r = SMatrix::<f64, 4, 4>::from_diagonal(&SVector::<f64, 4>::new(sp * sp, sa * sa, sp * sp, sa * sa));
        let r_inv = r.try_inverse()?;
        let mut q = gamma * gamma.transpose() * (t.force_noise * t.force_noise * force_noise_period_factor(period));
        // d = [d_T, d_R, d_C, d_L] in the order of q: drive forces and moments.
        let force = t.disturbance_drift.powi(2) * period;
        let [rope, load] = t.moment_drift.map(|w| w * w * period);
        for (i, w) in [force, rope, force, load].into_iter().enumerate() {
            q[(8 + i, 8 + i)] += w;
        }
        let p_pred = dare_doubling(phi.transpose(), c.transpose() * r_inv * c, q)?;
        let gain = p_pred * c.transpose() * (c * p_pred * c.transpose() + r).try_inverse()?;
        let model = EstimatorModel { phi, gamma, gain };
        (model.spectral_radius() < 1.0).then_some(model)
    }

    /// The error map (I − L C) Φ.
    fn error_map(&self) -> MatN {
        let mut lc = MatN::zeros();
        lc.fixed_view_mut::<N, 4>(0, 0).copy_from(&self.gain);
        (MatN::identity() - lc) * self.phi
    }

    fn poles(&self) -> Option<SVector<Complex<f64>, N>> {
        nalgebra::linalg::Schur::try_new(self.error_map(), f64::EPSILON, 10_000).map(|s| s.complex_eigenvalues())
    }

    fn spectral_radius(&self) -> f64 {
        self.poles().map_or(f64::NAN, |p| p.iter().map(|z| z.norm()).fold(0.0, f64::max))
    }

    /// The slowest and fastest decay rates of the estimation error, −ln|z|/T [1/s].
    pub fn bandwidth(&self, period: f64) -> (f64, f64) {
        let rates = self.poles().map(|p| p.map(|z| -z.norm().ln() / period));
        rates.map_or((f64::NAN, f64::NAN), |r| {
            (r.iter().copied().fold(f64::INFINITY, f64::min), r.iter().copied().fold(0.0, f64::max))
        })
    }
}

/// The operating point the filter is computed at: inside the gain table, where
/// [`check`] has verified it (the gains are clamped there too).
fn clamped(c: &Config, op: &OperatingPoint) -> OperatingPoint {
    OperatingPoint { l_R0: op.l_R0.clamp(c.rope.min, c.rope.max), m_L: op.m_L.clamp(c.mass.min, c.mass.max) }
}

/// The filter at the operating point of a tick (velocity_source = estimated), else None.
pub fn at(c: &Config, op: &OperatingPoint) -> Option<EstimatorModel> {
    match c.velocity_source {
        VelocitySource::Measured => None,
        VelocitySource::Estimated => filter_at(c, op),
    }
}

/// The filter at the operating point of a tick whatever the velocity source (the
/// supervision switches to it when the velocity inputs turn out differenced counts).
pub fn filter_at(c: &Config, op: &OperatingPoint) -> Option<EstimatorModel> {
    EstimatorModel::new(&c.model, &clamped(c, op), c.period, &c.estimator)
}

/// What the check at initialisation depends on, for the design key.
pub fn key(c: &Config) -> [f64; 7] {
    let t = &c.estimator;
    [
        c.velocity_source as i32 as f64,
        t.measurement_noise[0],
        t.measurement_noise[1],
        t.force_noise,
        t.disturbance_drift,
        t.moment_drift[0],
        t.moment_drift[1],
    ]
}

/// With velocity_source = estimated: a stable filter at every point of the gain table and
/// its cell centres, its error decay rates reported; a refusal names the parameters.
pub fn check(c: &Config, log: Option<&dyn Fn(&str)>) -> Result<(), String> {
    if c.velocity_source != VelocitySource::Estimated {
        return Ok(());
    }
    let (mut slow, mut fast) = (f64::INFINITY, 0.0f64);
    let half = |g: &Grid, i: usize| 0.5 * (g.value(i) + g.value((i + 1).min(g.points - 1)));
    for i in 0..c.rope.points {
        for j in 0..c.mass.points {
            for op in [
                OperatingPoint { l_R0: c.rope.value(i), m_L: c.mass.value(j) },
                OperatingPoint { l_R0: half(&c.rope, i), m_L: half(&c.mass, j) },
            ] {
                let model = EstimatorModel::new(&c.model, &op, c.period, &c.estimator).ok_or_else(|| {
                    format!(
                        "velocity_source = estimated: no stable Kalman filter at l_R0 = {} m, m_L = {} kg with estimator_position_noise = {}, \
                         estimator_angle_noise = {}, estimator_force_noise = {}, estimator_disturbance_drift = {}, estimator_rope_moment_drift = {}, estimator_moment_drift = {} (T_s = {} s)",
                        op.l_R0,
                        op.m_L,
                        c.estimator.measurement_noise[0],
                        c.estimator.measurement_noise[1],
                        c.estimator.force_noise,
                        c.estimator.disturbance_drift,
                        c.estimator.moment_drift[0],
                        c.estimator.moment_drift[1],
                        c.period
                    )
                })?;
                let (s, f) = model.bandwidth(c.period);
                (slow, fast) = (slow.min(s), fast.max(f));
            }
        }
    }
    if let Some(log) = log {
        log(&format!(
            "velocity estimator (Kalman filter on the encoders): error decay rates {slow:.3} to {fast:.1} 1/s over the gain table; sliding_gains is not used with estimated velocities (the stiff table alone)"
        ));
    }
    Ok(())
}

/// The estimate between ticks (part of the FMU state).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct VelocityEstimator {
    /// ẑ = [q̂, q̂̇, d̂] (d: the generalised force on each coordinate the model misses).
    pub state: [f64; N],
    /// The force of the last period, the next prediction's input.
    pub input: [f64; 2],
}

impl VelocityEstimator {
    /// At rest at the measured positions, no disturbance.
    pub fn reset(&mut self, q: &[f64; 4]) {
        self.state = [0.0; N];
        self.state[..4].copy_from_slice(q);
        self.input = [0.0; 2];
    }

    /// One period with the counts q: the positions and velocities the law uses.
    pub fn update(&mut self, model: &EstimatorModel, q: &[f64; 4]) -> ([f64; 4], [f64; 4]) {
        let z = SVector::<f64, N>::from(self.state);
        let predicted = model.phi * z + model.gamma * SVector::<f64, 2>::from(self.input);
        let innovation = SVector::<f64, 4>::from(*q) - predicted.fixed_rows::<4>(0);
        let z = predicted + model.gain * innovation;
        self.state = z.into();
        (std::array::from_fn(|i| z[i]), std::array::from_fn(|i| z[4 + i]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::CoupledTuning;

    fn model() -> ModelParameters {
        ModelParameters(crane_interface::Mechanics::NOMINAL)
    }

    fn tuning() -> EstimatorTuning {
        EstimatorTuning {
            measurement_noise: [1e-4 / 12f64.sqrt(), 1.745e-4 / 12f64.sqrt()],
            force_noise: 20.0,
            disturbance_drift: 50.0,
            moment_drift: [0.03, 1.0],
        }
    }

    #[test]
    fn the_estimator_recovers_the_velocities_of_the_linear_model_from_quantised_counts() {
        let p = model();
        let op = OperatingPoint { l_R0: 4.85, m_L: 930.0 };
        let t_s = 1e-3;
        let e = EstimatorModel::new(&p, &op, t_s, &tuning()).expect("a filter");
        let (slow, fast) = e.bandwidth(t_s);
        assert!(slow > 0.0 && fast < 1.0 / t_s, "{slow} {fast}");
        // Drive the exact discretised model with a force and a constant disturbance the
        // estimator does not know; measure through 0.1 mm / 0.01 deg encoders.
        let (phi, gamma) = discretise(&p, &op, t_s).unwrap();
        let cfg = Config::from_values(&fmu::Values::from_start(crate::interfaces::variables::VARIABLES)).unwrap();
        let lqr =
            crate::design::coupled::lqr(&p, &op, &CoupledTuning { integral_action: false, ..cfg.coupled }).unwrap();
        let mut x = SVector::<f64, N>::zeros();
        x[8] = 150.0;
        let mut est = VelocityEstimator::default();
        est.reset(&[0.0; 4]);
        let res = [1e-4, 1.745e-4, 1e-4, 1.745e-4];
        let (mut worst_v, mut worst_diff) = (0.0f64, 0.0f64);
        let mut last_count = 0.0;
        for k in 0..20_000 {
            let t = k as f64 * t_s;
            let q: [f64; 4] = std::array::from_fn(|i| (x[i] / res[i]).round() * res[i]);
            let (_, v) = est.update(&e, &q);
            assert!(x.iter().all(|x| x.abs() < 1e3), "the loop diverged at {t} s");
            if k > 10_000 {
                worst_v = worst_v.max((v[0] - x[4]).abs());
                worst_diff = worst_diff.max(((q[0] - last_count) / t_s - x[4]).abs());
            }
            last_count = q[0];
            // The open-loop b-axis is unstable: the coupled LQR on the estimate holds it.
            let mut z = SVector::<f64, 8>::zeros();
            z.fixed_rows_mut::<4>(0).copy_from_slice(&est.state[..4]);
            z.fixed_rows_mut::<4>(4).copy_from_slice(&v);
            let u = -(lqr.k * z);
            let force = [400.0 * (0.7 * t).sin() + u[0], 100.0 * (1.3 * t).sin() + u[1]];
            est.input = force;
            x = phi * x + gamma * SVector::<f64, 2>::from(force);
        }
        // Differenced counts are off by a count per period (0.1 m/s); the estimate by far less.
        assert!(worst_diff > 0.05, "{worst_diff}");
        assert!(worst_v < 0.1 * worst_diff, "estimate off by {worst_v} m/s, differenced counts by {worst_diff} m/s");
        println!("error decay rates {slow:.3} to {fast:.1} 1/s; velocity error {worst_v:.2e} m/s (differenced {worst_diff:.2e})");
    }

    /// A filter with the force noise kept per period instead (the weights before the
    /// scaling): σ_F² Γ_w Γ_wᵀ at every T_s.
    fn per_period(p: &ModelParameters, op: &OperatingPoint, period: f64) -> EstimatorModel {
        let mut t = tuning();
        t.force_noise *= force_noise_period_factor(period).powf(-0.5);
        EstimatorModel::new(p, op, period, &t).expect("a filter")
    }

    #[test]
    fn the_force_noise_is_a_continuous_intensity_exactly_as_stated_at_1_ms() {
        assert_eq!(force_noise_period_factor(1e-3), 1.0);
        assert_eq!(force_noise_period_factor(0.004), 0.25);
        let p = model();
        let op = OperatingPoint { l_R0: 4.85, m_L: 930.0 };
        // The intensity the filter assumes, Q_d / T_s on the velocities (Γ_w's rows 4..8,
        // ≈ M⁻¹ B T_s): the same at 1 and 8 ms within what Φ's coupling over a period
        // changes (ω T_s ≪ 1), where kept per period it would be 8 times larger.
        let intensity = |period: f64, factor: f64| {
            let (_, gamma) = discretise(&p, &op, period).unwrap();
            let v = gamma.fixed_rows::<4>(4).into_owned();
            (v * v.transpose() * factor / period).norm()
        };
        let at_1ms = intensity(1e-3, force_noise_period_factor(1e-3));
        let scaled = intensity(0.008, force_noise_period_factor(0.008));
        let kept = intensity(0.008, 1.0);
        assert!((scaled / at_1ms - 1.0).abs() < 0.05, "{scaled} against {at_1ms}");
        assert!((kept / at_1ms - 8.0).abs() < 0.4, "{kept} against {at_1ms}");
        let (slow_1, fast_1) = EstimatorModel::new(&p, &op, 1e-3, &tuning()).unwrap().bandwidth(1e-3);
        for period in [0.002, 0.004, 0.005, 0.008, 0.01, 0.02] {
            let (slow, fast) = EstimatorModel::new(&p, &op, period, &tuning()).unwrap().bandwidth(period);
            let (slow_pp, fast_pp) = per_period(&p, &op, period).bandwidth(period);
            println!(
                "T_s = {period}: error decay rates {slow:.3} to {fast:.1} 1/s (per period: {slow_pp:.3} to {fast_pp:.1}; 1 ms: {slow_1:.3} to {fast_1:.1})"
            );
        }
    }

    #[test]
    fn the_default_tuning_has_a_stable_filter_on_the_whole_gain_table() {
        let mut v = fmu::Values::from_start(crate::interfaces::variables::VARIABLES);
        v.set_enumeration(crate::interfaces::variables::VELOCITY_SOURCE, 1);
        let cfg = Config::from_values(&v).unwrap();
        assert_eq!(cfg.estimator.force_noise, tuning().force_noise);
        let messages = std::cell::RefCell::new(Vec::new());
        check(&cfg, Some(&|m: &str| messages.borrow_mut().push(m.to_string()))).unwrap();
        println!("{}", messages.borrow()[0]);
        assert!(messages.borrow()[0].contains("error decay rates"));
        // Not on check()'s word: at every table point and cell centre, the error map of the
        // filter's update (module text), e⁺ = (I − L C) Φ e with C = [I 0 0], formed here,
        // has a spectral radius below 1: by its eigenvalues, and proven by Gelfand's bound
        // ρ ≤ ‖E^n‖^(1/n) with n = 2^40 by repeated squaring (‖E^n‖ < 1 suffices).
        let mut c_out = SMatrix::<f64, 4, N>::zeros();
        c_out.fixed_view_mut::<4, 4>(0, 0).copy_from(&SMatrix::<f64, 4, 4>::identity());
        let mut worst = 0.0f64;
        let mid = |g: &Grid, i: usize| 0.5 * (g.value(i) + g.value((i + 1).min(g.points - 1)));
        for i in 0..cfg.rope.points {
            for j in 0..cfg.mass.points {
                for op in [
                    OperatingPoint { l_R0: cfg.rope.value(i), m_L: cfg.mass.value(j) },
                    OperatingPoint { l_R0: mid(&cfg.rope, i), m_L: mid(&cfg.mass, j) },
                ] {
                    let f = EstimatorModel::new(&cfg.model, &op, cfg.period, &cfg.estimator).unwrap();
                    let e = (MatN::identity() - f.gain * c_out) * f.phi;
                    let radius = e.complex_eigenvalues().iter().map(|z| z.norm()).fold(0.0, f64::max);
                    assert!(radius < 1.0, "{op:?}: |λ| = {radius}");
                    let mut power = e;
                    for _ in 0..40 {
                        power = power * power;
                    }
                    assert!(power.norm() < 1.0, "{op:?}: ‖E^(2^40)‖ = {}", power.norm());
                    worst = worst.max(radius);
                }
            }
        }
        println!("largest |λ| of (I − L C) Φ over the table: {worst}");
        // Measured velocities: no filter.
        let op = OperatingPoint { l_R0: 4.85, m_L: 930.0 };
        assert!(at(&cfg, &op).is_some());
        let measured = Config { velocity_source: VelocitySource::Measured, ..cfg.clone() };
        assert!(at(&measured, &op).is_none());
    }
}
