//! The closed loop linearised at rest, with the drives' friction as the slope of the
//! friction law and the disturbance observers as the integrators they are: the tool that
//! finds (and guards against) hunting at rest.
//!
//! Around a rest point (v = 0) or a slow crossing of velocity v₀, the friction force
//! F(v) ≈ F(v₀) + σ (v − v₀) with σ = F'(v₀): an extra viscous term σ on the drive
//! coordinate. σ is huge at v = 0 (the tanh regularisation: F_s / v_ε) and negative in the
//! Stribeck region. The loop is the full linear plant (1)–(5) (its own parameters, which
//! may differ from the controller's), the scheduled feedback u_FB = −K_FB x, and per axis
//! the reduced observer of (26)–(31):
//!
//!   d̂ = ρ + h₃ q̇₁,  ρ̇ = −α0 ρ − α0 h₃ q̇₁ − h₃ [M⁻¹(u − D q̇ − K q − F̃'·q̇₁ e₁)]₁,
//!
//! u = −K_FB x + d̂ (observer on), where F̃' is the slope of the friction model the observer
//! knows (zero for the paper's observer, which takes all friction as an unknown constant).
//! States z = [q, q̇, ρ_T, ρ_C].

use nalgebra::{Complex, DMatrix, Matrix2, SMatrix, Vector2, Vector4};

use crate::design::schedule::Gains;
use crate::model::{ModelParameters, OperatingPoint, ReducedModel};

pub type Mat10 = SMatrix<f64, 10, 10>;

/// The plant as the linearisation sees it.
#[derive(Clone, Copy, Debug)]
pub struct PlantSide {
    pub model: ModelParameters,
    pub op: OperatingPoint,
    /// Friction slopes σ_T, σ_C (N·s/m) added to d_T, d_C.
    pub slope: [f64; 2],
}

/// The controller as it runs at the operating point it measures.
#[derive(Clone, Copy, Debug)]
pub struct ControllerSide {
    pub model: ModelParameters,
    pub op: OperatingPoint,
    pub gains: Gains,
    pub alpha_0: f64,
    /// Observers and their compensation u_DC = d̂ (both axes).
    pub observer: bool,
    /// Slopes of the friction model inside the observers (0: the paper's observer).
    pub model_slope: [f64; 2],
}

/// The design models of both observers, as the controller builds them.
fn observer_models(c: &ControllerSide) -> [ReducedModel; 2] {
    [c.model.y_reduced(&c.op), c.model.b_reduced(c.op.m_L)]
}

/// The 10-state closed loop z = [q, q̇, ρ_T, ρ_C] linearised at rest.
pub fn closed_loop(p: &PlantSide, c: &ControllerSide) -> Option<Mat10> {
    let (mm, d, k) = p.model.linear(&p.op);
    let d = d + SMatrix::<f64, 4, 4>::from_diagonal(&Vector4::new(p.slope[0], 0.0, p.slope[1], 0.0));
    let minv = mm.try_inverse()?;
    // u = kx z: the feedback on x (as full_closed_loop builds it) and d̂ = ρ + h₃ q̇₁.
    let lever = c.op.l_R0 + c.model.s_L;
    let (ky, kb) = (&c.gains.k_y, &c.gains.k_b);
    let mut ku = SMatrix::<f64, 2, 10>::zeros();
    ku[(0, 0)] = -(ky[0] + ky[1]);
    ku[(0, 1)] = -ky[1] * lever;
    ku[(0, 4)] = -(ky[2] + ky[3]);
    ku[(0, 5)] = -ky[3] * lever;
    ku[(1, 2)] = -kb[0];
    ku[(1, 3)] = -kb[1];
    ku[(1, 6)] = -kb[2];
    ku[(1, 7)] = -kb[3];
    let models = observer_models(c);
    let mut h3 = [0.0; 2];
    let mut minvs = [Matrix2::zeros(); 2];
    for i in 0..2 {
        minvs[i] = models[i].m.try_inverse()?;
        h3[i] = -c.alpha_0 / minvs[i][(0, 0)];
    }
    // The drive coordinate of each observer: y_T (q index 0), b_C (2); its pair: φ_R (1), φ_L (3).
    let coord = [[0usize, 1], [2, 3]];
    if c.observer {
        for i in 0..2 {
            ku[(i, 8 + i)] += 1.0;
            ku[(i, 4 + coord[i][0])] += h3[i];
        }
    }
    let mut a = Mat10::zeros();
    for i in 0..4 {
        a[(i, 4 + i)] = 1.0;
    }
    // q̈ = M⁻¹ (F_u u − D q̇ − K q)
    for r in 0..4 {
        for col in 0..10 {
            let mut v = minv[(r, 0)] * ku[(0, col)] + minv[(r, 2)] * ku[(1, col)];
            for j in 0..4 {
                if col < 4 {
                    v -= minv[(r, j)] * k[(j, col)];
                } else if col < 8 {
                    v -= minv[(r, j)] * d[(j, col - 4)];
                }
            }
            a[(4 + r, col)] = v;
        }
    }
    // ρ̇ = −α0 ρ − α0 h₃ q̇₁ − h₃ [M⁻¹ (e₁ u − D q̇ − K q − F̃' q̇₁ e₁)]₁ per axis.
    for i in 0..2 {
        let (m, h) = (&models[i], h3[i]);
        let row0 = Vector2::new(minvs[i][(0, 0)], minvs[i][(0, 1)]);
        let mut r = SMatrix::<f64, 1, 10>::zeros();
        r[8 + i] -= c.alpha_0;
        r[4 + coord[i][0]] -= c.alpha_0 * h;
        for col in 0..10 {
            r[col] -= h * row0[0] * ku[(i, col)];
        }
        for jj in 0..2 {
            for (kk, &qk) in coord[i].iter().enumerate() {
                // −h₃ · minv_1j · (−D_jk q̇_k − K_jk q_k)
                r[qk] += h * row0[jj] * m.k[(jj, kk)];
                r[4 + qk] += h * row0[jj] * m.d[(jj, kk)];
            }
        }
        r[4 + coord[i][0]] += h * row0[0] * c.model_slope[i];
        a.set_row(8 + i, &r);
    }
    Some(a)
}

/// The same loop with the b-axis observer replaced by the full-model observer of
/// [`crate::estimation::load_observer`] (`load_moment_observer`): z = [q, q̇, ρ_T, ρ_F (4)], the carriage
/// compensated with d̂_C and its reference moved by −d̂_L / (m_L g) (linearised at rest).
pub fn closed_loop_with_load_observer(p: &PlantSide, c: &ControllerSide) -> Option<DMatrix<f64>> {
    const N: usize = 13;
    let (mm, d, k) = p.model.linear(&p.op);
    let d = d + SMatrix::<f64, 4, 4>::from_diagonal(&Vector4::new(p.slope[0], 0.0, p.slope[1], 0.0));
    let minv = mm.try_inverse()?;
    let (mc, dc, kc) = c.model.linear(&c.op);
    let dc = dc + SMatrix::<f64, 4, 4>::from_diagonal(&Vector4::new(c.model_slope[0], 0.0, c.model_slope[1], 0.0));
    let a0 = c.alpha_0;
    let lever = c.op.l_R0 + c.model.s_L;
    let (ky, kb) = (&c.gains.k_y, &c.gains.k_b);
    let mut ku = DMatrix::<f64>::zeros(2, N);
    ku[(0, 0)] = -(ky[0] + ky[1]);
    ku[(0, 1)] = -ky[1] * lever;
    ku[(0, 4)] = -(ky[2] + ky[3]);
    ku[(0, 5)] = -ky[3] * lever;
    ku[(1, 2)] = -kb[0];
    ku[(1, 3)] = -kb[1];
    ku[(1, 6)] = -kb[2];
    ku[(1, 7)] = -kb[3];
    let ym = observer_models(c)[0];
    let yminv = ym.m.try_inverse()?;
    let h3 = -a0 / yminv[(0, 0)];
    // d̂_F = ρ_F − α0 M_c q̇ as rows over z.
    let mut dhat = DMatrix::<f64>::zeros(4, N);
    for r in 0..4 {
        dhat[(r, 9 + r)] = 1.0;
        for j in 0..4 {
            dhat[(r, 4 + j)] = -a0 * mc[(r, j)];
        }
    }
    if c.observer {
        ku[(0, 8)] += 1.0;
        ku[(0, 4)] += h3;
        // u_C += d̂_C + k_b1 · (−d̂_L / (m g)), the shift of the b_C reference.
        let shift = -kb[0] / (c.op.m_L * c.model.g);
        for col in 0..N {
            ku[(1, col)] += dhat[(2, col)] + shift * dhat[(3, col)];
        }
    }
    let mut a = DMatrix::<f64>::zeros(N, N);
    for i in 0..4 {
        a[(i, 4 + i)] = 1.0;
    }
    for r in 0..4 {
        for col in 0..N {
            let mut v = minv[(r, 0)] * ku[(0, col)] + minv[(r, 2)] * ku[(1, col)];
            for j in 0..4 {
                if col < 4 {
                    v -= minv[(r, j)] * k[(j, col)];
                } else if col < 8 {
                    v -= minv[(r, j)] * d[(j, col - 4)];
                }
            }
            a[(4 + r, col)] = v;
        }
    }
    // The y-axis observer as in `closed_loop`.
    {
        let row0 = Vector2::new(yminv[(0, 0)], yminv[(0, 1)]);
        let coord = [0usize, 1];
        a[(8, 8)] -= a0;
        a[(8, 4)] -= a0 * h3;
        for col in 0..N {
            a[(8, col)] -= h3 * row0[0] * ku[(0, col)];
        }
        for jj in 0..2 {
            for (kk, &qk) in coord.iter().enumerate() {
                a[(8, qk)] += h3 * row0[jj] * ym.k[(jj, kk)];
                a[(8, 4 + qk)] += h3 * row0[jj] * ym.d[(jj, kk)];
            }
        }
        a[(8, 4)] += h3 * row0[0] * c.model_slope[0];
    }
    // ρ̇_F = −α0 ρ_F + α0² M_c q̇ + α0 (F_u u − D_c q̇ − K_c q).
    for r in 0..4 {
        a[(9 + r, 9 + r)] -= a0;
        for j in 0..4 {
            a[(9 + r, 4 + j)] += a0 * a0 * mc[(r, j)] - a0 * dc[(r, j)];
            a[(9 + r, j)] -= a0 * kc[(r, j)];
        }
        let input = match r {
            0 => Some(0),
            2 => Some(1),
            _ => None,
        };
        if let Some(i) = input {
            for col in 0..N {
                a[(9 + r, col)] += a0 * ku[(i, col)];
            }
        }
    }
    // The observer states are forces (10³ N) beside metres and radians: a diagonal
    // similarity brings them to the same scale (same eigenvalues) for the eigenvalue iteration.
    let scale = 1e4;
    for r in 8..N {
        for col in 0..N {
            if col < 8 {
                a[(r, col)] /= scale;
            }
        }
    }
    for r in 0..8 {
        for col in 8..N {
            a[(r, col)] *= scale;
        }
    }
    Some(a)
}

/// The coupled design's continuous loop [x, ∫(y_L − y_L,ref), ∫(φ_L − φ_L,ref)] with an
/// extra viscous term σ on the trolley and the carriage (the friction law's describing
/// function N_F(V) at the velocity amplitude V, from F_s/v_ε at creep down to 0), the
/// observers off. An integrator that does not run stays as a filter nothing reads (pole
/// −10). Hunting at rest needs a σ of the friction's range where this loop is unstable:
/// with the y_L integrator (the trolley held by friction cannot null both errors with the
/// carriage alone) from σ_T ≈ 4.5·10⁵ N·s/m with the default weights (1.5·10⁵ with the
/// first, softer ones), with φ_L's alone from ≈ 10⁶ (4.5·10⁵); a carriage held harder than
/// ≈ 7·10⁵ N·s/m (2.8 × its creep slope) cannot set φ_L, and the φ_L integrator hunts.
pub fn coupled_closed_loop(
    p: &ModelParameters,
    op: &OperatingPoint,
    t: &crate::config::CoupledTuning,
    sigma: [f64; 2],
) -> Option<DMatrix<f64>> {
    let g = crate::design::coupled::lqr(p, op, t).ok()?;
    let (mm, _, _) = p.linear(op);
    let (a8, b8) = p.full_state_space(op)?;
    let minv = mm.try_inverse()?;
    let s = minv * SMatrix::<f64, 4, 4>::from_diagonal(&Vector4::new(sigma[0], 0.0, sigma[1], 0.0));
    let c = crate::design::coupled::output_matrix(p, op);
    let mut a = DMatrix::<f64>::zeros(10, 10);
    a.view_mut((0, 0), (8, 8)).copy_from(&(a8 - b8 * g.k));
    for i in 0..4 {
        for j in 0..4 {
            a[(4 + i, 4 + j)] -= s[(i, j)];
        }
    }
    a.view_mut((0, 8), (8, 2)).copy_from(&(-b8 * g.k_i));
    a.view_mut((8, 0), (2, 8)).copy_from(&c);
    // An integrator that does not run is a filter nothing reads (its pole at −1).
    for (j, on) in t.integrators().into_iter().enumerate() {
        if !on {
            a[(8 + j, 8 + j)] = -10.0;
        }
    }
    Some(a)
}

/// The rightmost eigenvalue of a square matrix (NaN if the eigenvalue iteration does not
/// converge: bounded, as in the certificate).
pub fn rightmost_dyn(a: &DMatrix<f64>) -> Complex<f64> {
    nalgebra::linalg::Schur::try_new(a.clone(), 1e-12, 100_000).map_or(Complex::new(f64::NAN, f64::NAN), |s| {
        s.complex_eigenvalues().iter().copied().fold(Complex::new(f64::NEG_INFINITY, 0.0), |m, l| {
            if l.re > m.re {
                l
            } else {
                m
            }
        })
    })
}

/// All eigenvalues of the loop.
pub fn poles(a: &Mat10) -> Vec<Complex<f64>> {
    let d = DMatrix::from_column_slice(10, 10, a.as_slice());
    let Some(schur) = nalgebra::linalg::Schur::try_new(d, f64::EPSILON, 10_000) else {
        return vec![Complex::new(f64::NAN, f64::NAN)];
    };
    let mut p: Vec<Complex<f64>> = schur.complex_eigenvalues().iter().copied().collect();
    p.sort_by(|x, y| y.re.total_cmp(&x.re));
    p
}

/// The pole with the largest real part.
pub fn rightmost(a: &Mat10) -> Complex<f64> {
    poles(a)[0]
}

/// The frequency response from a friction force on drive `axis` (entering the plant as
/// −f on that coordinate) to that drive's velocity, with the loop closed except for the
/// friction itself (its slope is part of `a`): G(jω) = C (jωI − A)⁻¹ B. A limit cycle of a
/// friction law with describing function N(V) needs 1 + N(V) G(jω) = 0.
pub fn friction_response(p: &PlantSide, a: &Mat10, axis: usize, omega: f64) -> Complex<f64> {
    let (mm, _, _) = p.model.linear(&p.op);
    let minv = mm.try_inverse().expect("plant mass matrix");
    let col = 2 * axis;
    let mut b = DMatrix::<Complex<f64>>::zeros(10, 1);
    for r in 0..4 {
        b[(4 + r, 0)] = Complex::new(-minv[(r, col)], 0.0);
    }
    let mut m = DMatrix::<Complex<f64>>::zeros(10, 10);
    for r in 0..10 {
        for k in 0..10 {
            m[(r, k)] = Complex::new(0.0, if r == k { omega } else { 0.0 }) - Complex::new(a[(r, k)], 0.0);
        }
    }
    let x = m.lu().solve(&b).expect("jω is not a pole");
    x[(4 + col, 0)]
}

/// Describing function of a friction law F(v) for v = V sin θ: the first harmonic's
/// amplitude over V (real: the law is static and odd).
pub fn describing_function(f: impl Fn(f64) -> f64, amplitude: f64) -> f64 {
    let n = 4000;
    let mut s = 0.0;
    for k in 0..n {
        let th = (k as f64 + 0.5) / n as f64 * std::f64::consts::TAU;
        s += f(amplitude * th.sin()) * th.sin();
    }
    s / n as f64 * 2.0 / amplitude
}

/// The slope of a friction law at v (central difference, exact enough for the analysis).
pub fn slope(f: &crane_friction::Friction, v: f64) -> f64 {
    let h = 1e-7;
    (f.force(v + h) - f.force(v - h)) / (2.0 * h)
}

/// The quasi-linear loop of an oscillation of trolley velocity amplitude V (describing
/// function): the trolley's friction as its describing function N_F(V), the observer's
/// friction model (when it has one) as N_F̃(V), the carriage at rest. A limit cycle can
/// only exist at an amplitude where this loop has a pole on the imaginary axis; stable
/// for every V: no limit cycle of the trolley friction.
pub fn quasi_linear(
    plant: &PlantSide,
    ctrl: &ControllerSide,
    plant_friction: &crane_friction::Friction,
    model_friction: Option<&crane_friction::Friction>,
    amplitude: f64,
) -> Option<Mat10> {
    let mut p = *plant;
    p.slope[0] = describing_function(|v| plant_friction.force(v), amplitude);
    let mut c = *ctrl;
    c.model_slope[0] = model_friction.map_or(0.0, |f| describing_function(|v| f.force(v), amplitude));
    closed_loop(&p, &c)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::interfaces::variables::VARIABLES;
    use crate::{CraneController, Friction};

    #[test]
    fn the_y_l_integrator_hunts_against_a_held_trolley_and_the_phi_l_one_alone_does_not() {
        let c = CraneController::configured(&fmu::Values::from_start(VARIABLES), None).unwrap();
        let cfg = c.config().unwrap();
        assert!(
            cfg.coupled.integral_action && !cfg.coupled.integral_y_l,
            "the default runs the phi_L integrator alone"
        );
        let op = OperatingPoint { l_R0: 4.85, m_L: 930.0 };
        let both = crate::config::CoupledTuning { integral_y_l: true, ..cfg.coupled };
        let worst = |t: &crate::config::CoupledTuning, s: f64| {
            rightmost_dyn(&coupled_closed_loop(&cfg.model, &op, t, [s, 0.0]).unwrap()).re
        };
        // The trolley creeping in the friction's tanh region: σ₀ = F_s / v_ε, of a plant
        // friction 1.5 × the model's (the mismatch variant's).
        let creep = 1.5 * cfg.trolley_friction.creep_slope();
        assert!(worst(&cfg.coupled, creep) < -0.05, "{}", worst(&cfg.coupled, creep));
        assert!(worst(&both, creep) > 0.02, "{}", worst(&both, creep));
        // A moving trolley (small slopes): both hold.
        for s in [0.0, 1e2, 1e3, 1e4, 1e5] {
            assert!(worst(&both, s) < -0.1 && worst(&cfg.coupled, s) < -0.1, "σ = {s}");
        }
    }

    /// The default controller at fig8's operating point; the plant nominal or the mismatch
    /// variant (s_L +5 %, J_Lx +10 %, friction 1.5x, m_L measured 3 % high).
    fn setup(mismatch: bool) -> (PlantSide, ControllerSide, [Friction; 2], [Friction; 2]) {
        let c = CraneController::configured(&fmu::Values::from_start(VARIABLES), None).unwrap();
        let cfg = c.config().unwrap();
        let op = OperatingPoint { l_R0: 4.85, m_L: 930.0 };
        let (mut plant, mut ctrl_op, mut k) = (cfg.model, op, 1.0);
        if mismatch {
            plant.0.s_L *= 1.05;
            plant.0.J_Lx *= 1.10;
            ctrl_op.m_L *= 1.03;
            k = 1.5;
        }
        let scaled = |f: &Friction| Friction {
            coulomb: f.coulomb * k,
            static_: f.static_ * k,
            stribeck_velocity: f.stribeck_velocity * k,
            regularisation_velocity: f.regularisation_velocity,
        };
        let model = [cfg.trolley_friction, cfg.carriage_friction];
        let real = [scaled(&model[0]), scaled(&model[1])];
        let gains = c.schedule().unwrap().gains(&ctrl_op);
        let ctrl = ControllerSide {
            model: cfg.model,
            op: ctrl_op,
            gains,
            alpha_0: cfg.alpha_0,
            observer: true,
            model_slope: [0.0; 2],
        };
        (PlantSide { model: plant, op, slope: [0.0; 2] }, ctrl, real, model)
    }

    #[test]
    fn the_papers_observer_makes_rest_unstable_through_the_sticking_friction() {
        for mismatch in [false, true] {
            let (mut p, mut c, real, _) = setup(mismatch);
            // Both drives in the sticking part of the law (v = 0): slope F_s / v_ε.
            p.slope = [slope(&real[0], 0.0), slope(&real[1], 0.0)];
            let paper = rightmost(&closed_loop(&p, &c).unwrap());
            c.observer = false;
            let off = rightmost(&closed_loop(&p, &c).unwrap());
            println!("mismatch {mismatch}: paper {paper}, off {off}");
            // docs/validation.md: +0.046 ± 1.46i with the observer, −0.027 ± 1.36i without
            // (nominal; mismatched +0.033 ± 1.42i, −0.019 ± 1.35i). Bands: a factor of 2 on
            // the nominal real parts, ±10 % on the frequency of the limit cycle it starts.
            assert!(paper.re > 0.023 && paper.re < 0.092, "{mismatch}: {paper}");
            assert!((1.31..1.61).contains(&paper.im.abs()), "{mismatch}: {paper}");
            assert!(off.re < -0.0135, "{mismatch}: {off}");
            // Without friction the paper's loop is stable: the friction's slope is the cause.
            c.observer = true;
            p.slope = [0.0; 2];
            assert!(rightmost(&closed_loop(&p, &c).unwrap()).re < -0.5);
        }
    }

    #[test]
    fn the_describing_function_predicts_the_measured_limit_cycle_and_none_with_the_friction_aware_observer() {
        for mismatch in [false, true] {
            let (mut p, c, real, model) = setup(mismatch);
            p.slope[1] = slope(&real[1], 0.0);
            let mut aware = c;
            aware.model_slope[1] = slope(&model[1], 0.0);
            // Amplitudes 0.01 … 300 mm/s.
            let amplitudes: Vec<f64> = (0..=90).map(|i| 1e-5 * 10f64.powf(i as f64 / 20.0)).collect();
            let mut unstable_up_to = 0.0;
            for &v in &amplitudes {
                let paper = rightmost(&quasi_linear(&p, &c, &real[0], None, v).unwrap());
                if paper.re > 0.0 {
                    unstable_up_to = v;
                }
                let ours = rightmost(&quasi_linear(&p, &aware, &real[0], Some(&model[0]), v).unwrap());
                assert!(ours.re < 0.0, "{mismatch}, V = {v}: {ours}");
            }
            // The paper's loop is unstable for small oscillations and stable for large ones:
            // the oscillation grows to the amplitude in between (measured with the FMUs: v_T up
            // to 6.2 mm/s nominal). docs/validation.md: unstable up to about 4.5 mm/s
            // (7.1 mm/s mismatched); the band is a factor of 2 around the nominal figure.
            println!("mismatch {mismatch}: unstable up to {unstable_up_to}");
            assert!((2.25e-3..=9e-3).contains(&unstable_up_to), "{mismatch}: {unstable_up_to}");
        }
    }

    #[test]
    fn the_friction_aware_observer_keeps_every_slope_of_the_law_stable_at_rest() {
        // Linearised at any drive velocity of 0 … 50 mm/s (the Stribeck region included),
        // the other drive at rest.
        for mismatch in [false, true] {
            let (mut p, mut c, real, model) = setup(mismatch);
            for i in 0..=50 {
                let v = i as f64 * 1e-3;
                for axis in 0..2 {
                    let vel = if axis == 0 { [v, 0.0] } else { [0.0, v] };
                    p.slope = [slope(&real[0], vel[0]), slope(&real[1], vel[1])];
                    c.model_slope = [slope(&model[0], vel[0]), slope(&model[1], vel[1])];
                    let pole = rightmost(&closed_loop(&p, &c).unwrap());
                    assert!(pole.re < -0.005, "{mismatch}, axis {axis}, v = {v}: {pole}");
                }
            }
        }
    }

    #[test]
    fn the_load_moment_observer_keeps_the_loop_stable_over_the_schedule_and_measurement_errors() {
        // Every (m_L, l_R0) of the sweep, both drives at rest (sticking slopes) or sliding
        // (no slope), the mismatch plant, and the measured m_L ±20 %, l_R0 ±3 %.
        let (_, c0, real, model) = setup(true);
        let mut worst = Complex::new(f64::NEG_INFINITY, 0.0);
        let cfg_c = CraneController::configured(&fmu::Values::from_start(VARIABLES), None).unwrap();
        let schedule = cfg_c.schedule().unwrap();
        for m in [400.0, 800.0, 1200.0, 1600.0, 2000.0] {
            for l in [2.0, 4.0, 6.0, 8.0] {
                for (em, el) in [(0.03, 0.0), (0.2, 0.0), (-0.2, 0.0), (0.03, 0.03), (0.03, -0.03)] {
                    for rest in [true, false] {
                        let op = OperatingPoint { l_R0: l, m_L: m };
                        let mut plant_model = c0.model;
                        plant_model.0.s_L *= 1.05;
                        plant_model.0.J_Lx *= 1.10;
                        let v = if rest { [0.0, 0.0] } else { [0.3, 0.05] };
                        let p =
                            PlantSide { model: plant_model, op, slope: [slope(&real[0], v[0]), slope(&real[1], v[1])] };
                        let ctrl_op = OperatingPoint { l_R0: l * (1.0 + el), m_L: m * (1.0 + em) };
                        let c = ControllerSide {
                            op: ctrl_op,
                            gains: schedule.gains(&ctrl_op),
                            model_slope: [slope(&model[0], v[0]), slope(&model[1], v[1])],
                            ..c0
                        };
                        let pole = rightmost_dyn(&closed_loop_with_load_observer(&p, &c).unwrap());
                        assert!(pole.re < 0.0, "m {m}, l {l}, errors {em}/{el}, rest {rest}: {pole}");
                        if pole.re > worst.re {
                            worst = pole;
                        }
                    }
                }
            }
        }
        println!("rightmost pole over the sweep grid and measurement errors: {worst}");
    }
}
