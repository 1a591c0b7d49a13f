//! The sampled closed loop: the plant's linear model (1)–(5) discretised exactly for inputs
//! held over a period, the feedback, the probed observers, the integrators and, with
//! `velocity_source = estimated`, the Kalman filter; with a pure torque delay for the delay
//! margin.

use nalgebra::{DMatrix, SMatrix};

use crate::design::certificate::loops::*;
use crate::design::certificate::probe::*;
use crate::design::eigen::{self, Square};
use crate::estimation::load_observer::LoadObserver;
use crate::estimation::velocity_estimator::EstimatorModel;
use crate::model::{ModelParameters, OperatingPoint};

/// Zero-order-hold discretisation of ẋ = A x + B u over T: Φ = e^{AT}, Γ = ∫₀ᵀ e^{As} ds B.
/// With Ψ = Σₖ (Ah)ᵏ/(k+1)! (Horner), Φ_h = I + Ah Ψ and Γ_h = h Ψ B over h = T/2ˢ, where
/// s halvings bring θ = ‖Ah‖₁ to ≤ 1/2; the series is cut where its remainder
/// θ^{K+1}/(K+2)! (times 1/(1−θ) ≤ 2) is below 10⁻¹⁸, then s squarings
/// [Φ Γ; 0 I]² = [Φ² ΦΓ+Γ; 0 I] give the period.
pub(crate) fn discretise(
    a: &SMatrix<f64, 8, 8>,
    b: &SMatrix<f64, 8, 2>,
    period: f64,
) -> (SMatrix<f64, 8, 8>, SMatrix<f64, 8, 2>) {
    let norm1 = |m: &SMatrix<f64, 8, 8>| m.column_iter().map(|c| c.abs().sum()).fold(0.0, f64::max);
    let mut h = period;
    let mut squarings = 0;
    while norm1(a) * h.abs() > 0.5 && squarings < 60 {
        h *= 0.5;
        squarings += 1;
    }
    let ah = a * h;
    let theta = norm1(&ah);
    // Degree K: the first whose remainder bound θ^{K+1}/(K+2)! is below 1e-18.
    let mut degree = 0;
    let mut bound = theta / 2.0;
    while bound > 1e-18 && degree < 30 {
        degree += 1;
        bound *= theta / (degree as f64 + 2.0);
    }
    let identity = SMatrix::<f64, 8, 8>::identity();
    // The mechanical model's A = [0 I; −M⁻¹K −M⁻¹D]: its upper half a shift.
    let mechanical = a.fixed_view::<4, 4>(0, 0) == SMatrix::<f64, 4, 4>::zeros()
        && a.fixed_view::<4, 4>(0, 4) == SMatrix::<f64, 4, 4>::identity();
    let lower = ah.fixed_rows::<4>(4).into_owned();
    let times_ah = |x: &SMatrix<f64, 8, 8>| {
        if !mechanical {
            return ah * x;
        }
        let mut y = SMatrix::<f64, 8, 8>::zeros();
        y.fixed_rows_mut::<4>(0).copy_from(&(x.fixed_rows::<4>(4) * h));
        y.fixed_rows_mut::<4>(4).copy_from(&(lower * x));
        y
    };
    let mut psi = identity;
    for k in (1..=degree).rev() {
        psi = identity + times_ah(&psi) / (k as f64 + 1.0);
    }
    let mut phi = identity + times_ah(&psi);
    let mut gamma = psi * b * h;
    for _ in 0..squarings {
        gamma += phi * gamma;
        phi *= phi;
    }
    (phi, gamma)
}

/// The sampled closed loop X⁺ = Φ X, X = [x (8), ρ_T, ρ_C, z_y, z_φ] (z only with integral
/// action), of the plant at `plant` and the controller scheduled at `controller`.
pub fn closed_loop(
    p: &ModelParameters,
    controller: &OperatingPoint,
    plant: &OperatingPoint,
    fb: &FullFeedback,
    s: &LoopStructure,
) -> Option<DMatrix<f64>> {
    let probed = probe(p, controller, s)?;
    if let Some(estimator) = &probed.estimator {
        // The delayed loop is built for measured velocities only.
        if s.delay != 0 {
            return None;
        }
        return estimated_loop(p, &probed, plant, fb, s, estimator, [1.0; 4]);
    }
    let (phi, (g, bd)) = loop_parts(p, &probed, plant, fb, s)?;
    let n0 = phi.n;
    let undelayed = DMatrix::from_fn(n0, n0, |i, j| phi.a[i][j]);
    if s.delay == 0 {
        return Some(undelayed);
    }
    // Delayed: X gains the torques of the last `delay` periods, newest first; the plant
    // applies the oldest instead of this period's u = G X (the observers keep G X).
    let n = n0 + 2 * s.delay;
    let mut big = DMatrix::<f64>::zeros(n, n);
    big.view_mut((0, 0), (n0, n0)).copy_from(&undelayed);
    for r in 0..8 {
        for j in 0..n0 {
            big[(r, j)] -= bd[(r, 0)] * g[0][j] + bd[(r, 1)] * g[1][j];
        }
        big[(r, n - 2)] = bd[(r, 0)];
        big[(r, n - 1)] = bd[(r, 1)];
    }
    for i in 0..2 {
        for j in 0..n0 {
            big[(n0 + i, j)] = g[i][j];
        }
    }
    for r in 2..2 * s.delay {
        big[(n0 + r, n0 + r - 2)] = 1.0;
    }
    Some(big)
}

/// [`closed_loop`] with `velocity_source = estimated` ([`LoopStructure::estimator`]): the
/// law, its observers and its integrators see the Kalman filter's ẑ = [q̂, q̂̇, d̂] in place of
/// the plant's state. The filter ([`crate::estimation::velocity_estimator`]) runs
/// ẑₖ = (I − L C)(Φ_e ẑₖ₋₁ + Γ_e wₖ₋₁) + L C xₖ on the positions C x, with wₖ = uₖ − σ_model q̂̇
/// the force the law applied less the friction it takes as known at the estimated velocity.
/// The loop's state is [x (8), ẑₖ₋₁ (12), wₖ₋₁ (2), the controller's own states]. The
/// encoders read `sensor_gains` × the true coordinates (y_T, φ_R, b_C, φ_L): a quantiser's
/// describing function lies between 0 and 4/π, so the range of gains a loop tolerates says
/// whether the counts can sustain an oscillation of a few counts.
pub fn estimated_closed_loop(
    p: &ModelParameters,
    controller: &OperatingPoint,
    plant: &OperatingPoint,
    fb: &FullFeedback,
    s: &LoopStructure,
    sensor_gains: [f64; 4],
) -> Option<DMatrix<f64>> {
    let probed = probe(p, controller, s)?;
    estimated_loop(p, &probed, plant, fb, s, probed.estimator.as_ref()?, sensor_gains)
}

pub(super) fn estimated_loop(
    p: &ModelParameters,
    probed: &Probed,
    plant: &OperatingPoint,
    fb: &FullFeedback,
    s: &LoopStructure,
    estimator: &EstimatorModel,
    gains: [f64; 4],
) -> Option<DMatrix<f64>> {
    const NZ: usize = crate::estimation::velocity_estimator::N;
    let sampled = sampled_plant(p, plant, s)?;
    let (phi, (g, _)) = loop_parts_of(probed, &sampled, fb, &LoopStructure { delay: 0, ..*s })?;
    let ad = sampled.0;
    let n0 = phi.n;
    let rest = n0 - 8;
    // Φ = [[A_d + M_xx, M_xr], [M_rx, M_rr]]: the columns of x in M are what the controller
    // measures; here it measures the estimate S ẑₖ = S T [x, ẑₖ₋₁, wₖ₋₁].
    let measured = DMatrix::from_fn(n0, n0, |i, j| phi.a[i][j] - if i < 8 && j < 8 { ad[(i, j)] } else { 0.0 });
    let n = 8 + NZ + 2 + rest;
    let (xi, zi, wi, ri) = (0, 8, 8 + NZ, 8 + NZ + 2);
    // T: ẑₖ as a map of the loop's state (rows of ẑ, columns of the loop).
    let lc = {
        let mut m = SMatrix::<f64, NZ, NZ>::zeros();
        m.fixed_view_mut::<NZ, 4>(0, 0).copy_from(&estimator.gain);
        m
    };
    let corrected = SMatrix::<f64, NZ, NZ>::identity() - lc;
    let mut t = DMatrix::<f64>::zeros(NZ, n);
    for (c, k) in gains.iter().enumerate() {
        t.view_mut((0, xi + c), (NZ, 1)).copy_from(&(estimator.gain.column(c) * *k));
    }
    t.view_mut((0, zi), (NZ, NZ)).copy_from(&(corrected * estimator.phi));
    t.view_mut((0, wi), (NZ, 2)).copy_from(&(corrected * estimator.gamma));
    // What the controller measures, as a map of the loop's state: [S T; 0 I] onto its
    // columns [x (8), controller states].
    let mut seen = DMatrix::<f64>::zeros(n0, n);
    seen.view_mut((0, 0), (8, n)).copy_from(&t.rows(0, 8));
    for r in 0..rest {
        seen[(8 + r, ri + r)] = 1.0;
    }
    let mut big = DMatrix::<f64>::zeros(n, n);
    // x⁺ and the controller's states.
    let driven = &measured * &seen;
    big.view_mut((xi, 0), (8, n)).copy_from(&driven.rows(0, 8));
    for i in 0..8 {
        for j in 0..8 {
            big[(xi + i, xi + j)] += ad[(i, j)];
        }
    }
    big.view_mut((ri, 0), (rest, n)).copy_from(&driven.rows(8, rest));
    // ẑₖ is stored for the next period.
    big.view_mut((zi, 0), (NZ, n)).copy_from(&t);
    // wₖ = uₖ − σ_model q̂̇ (trolley, carriage).
    let gm = DMatrix::from_fn(2, n0, |i, j| g[i][j]);
    let u = &gm * &seen;
    for i in 0..2 {
        for j in 0..n {
            big[(wi + i, j)] = u[(i, j)] - s.model_slope[i] * t[(4 + 2 * i, j)];
        }
    }
    Some(big)
}

/// [`closed_loop`] in a fixed buffer, with the observers probed beforehand.
pub(super) fn loop_matrix(
    p: &ModelParameters,
    probed: &Probed,
    plant: &OperatingPoint,
    fb: &FullFeedback,
    s: &LoopStructure,
) -> Option<Square> {
    loop_parts(p, probed, plant, fb, s).map(|(phi, _)| phi)
}

/// The feedback u = G X of a loop (2 × its size) and the plant's sampled input matrix Γ.
pub(super) type LoopInput = ([[f64; eigen::MAX]; 2], SMatrix<f64, 8, 2>);

/// [`loop_matrix`] with the feedback row G and the plant's Γ, from which a delayed loop
/// is built.
pub(super) fn loop_parts(
    p: &ModelParameters,
    probed: &Probed,
    plant: &OperatingPoint,
    fb: &FullFeedback,
    s: &LoopStructure,
) -> Option<(Square, LoopInput)> {
    loop_parts_of(probed, &sampled_plant(p, plant, s)?, fb, s)
}

/// The plant's sampled model (Φ_p, Γ_p) at `plant` with the friction slopes of `s`: what the
/// loops of one plant share whatever the feedback.
pub(super) type SampledPlant = (SMatrix<f64, 8, 8>, SMatrix<f64, 8, 2>);

pub(super) fn sampled_plant(p: &ModelParameters, plant: &OperatingPoint, s: &LoopStructure) -> Option<SampledPlant> {
    let mut rubbing = *p;
    rubbing.0.d_T += s.plant_slope[0];
    rubbing.0.d_C += s.plant_slope[1];
    let (a, b) = rubbing.full_state_space(plant)?;
    Some(discretise(&a, &b, s.period))
}

/// [`loop_parts`] on the plant's sampled model.
#[allow(clippy::needless_range_loop)]
pub(super) fn loop_parts_of(
    probed: &Probed,
    (ad, bd): &SampledPlant,
    fb: &FullFeedback,
    s: &LoopStructure,
) -> Option<(Square, LoopInput)> {
    // X = [x (8), ρ_T, ρ_C, ρ_L (4, load-moment observer), z (2, integral action)].
    let lo = 10;
    let zi = if s.load_moment_observer { 14 } else { 10 };
    let mut integrated = [0usize; 2];
    let mut count = 0;
    for j in 0..2 {
        if s.integral[j] {
            integrated[count] = j;
            count += 1;
        }
    }
    let integrated = &integrated[..count];
    let n = zi + count;
    let maps = &probed.maps;
    // The axis coordinates of each observer in q.
    let coords = [[0usize, 1], [2, 3]];
    // u = G X.
    let mut g = [[0.0; eigen::MAX]; 2];
    for i in 0..2 {
        for j in 0..8 {
            g[i][j] = -fb.k[(i, j)];
        }
        for (r, &j) in integrated.iter().enumerate() {
            g[i][zi + r] = -fb.k_i[(i, j)];
        }
        // With the load-moment observer its d̂_C is the carriage's estimate.
        if s.observer && !(i == 1 && s.load_moment_observer) {
            let m = &maps[i];
            g[i][8 + i] += m.e_rho;
            for (c, &q) in coords[i].iter().enumerate() {
                g[i][q] += m.e[c];
                g[i][4 + q] += m.e[2 + c];
            }
        }
    }
    if let (Some((lm, map)), true) = (&probed.load, s.observer) {
        // d̂ = ρ_L + E q̇; u_C gets d̂_C (row 3), and the carriage reference moves by
        // −d̂₄/(m_L g) (at φ_L,ref = 0), which the feedback sees as −K[:, b_C] of it.
        let shift = LoadObserver::carriage_shift(1.0, lm, 0.0);
        for (i, gi) in g.iter_mut().enumerate() {
            let w_c = if i == 1 { 1.0 } else { 0.0 };
            let w_l = fb.k[(i, 2)] * shift;
            for r in 0..4 {
                let c = w_c * if r == 2 { 1.0 } else { 0.0 } + w_l * if r == 3 { 1.0 } else { 0.0 };
                if c == 0.0 {
                    continue;
                }
                gi[lo + r] += c;
                for j in 0..4 {
                    gi[4 + j] += c * map.e[(r, j)];
                }
            }
        }
    }
    let mut phi = Square::zeros(n);
    let x = &mut phi.a;
    for (r, row) in x.iter_mut().enumerate().take(8) {
        for j in 0..n {
            row[j] = bd[(r, 0)] * g[0][j] + bd[(r, 1)] * g[1][j];
        }
        for j in 0..8 {
            row[j] += ad[(r, j)];
        }
    }
    for i in 0..2 {
        let m = &maps[i];
        let row = &mut x[8 + i];
        for j in 0..n {
            row[j] = m.f[4] * g[i][j];
        }
        row[8 + i] += m.a;
        for (c, &q) in coords[i].iter().enumerate() {
            row[q] += m.f[c];
            row[4 + q] += m.f[2 + c];
        }
        // Its input is the applied force less the friction it takes as known.
        row[4 + coords[i][0]] -= m.f[4] * s.model_slope[i];
    }
    if let Some((_, map)) = &probed.load {
        for r in 0..4 {
            let row = &mut x[lo + r];
            row[lo + r] += map.decay;
            for j in 0..8 {
                row[j] += map.f[(r, j)];
            }
            for (i, gi) in g.iter().enumerate() {
                for j in 0..n {
                    row[j] += map.f[(r, 8 + i)] * gi[j];
                }
            }
        }
    }
    for (r, &output) in integrated.iter().enumerate() {
        for j in 0..8 {
            x[zi + r][j] = s.period * probed.output[(output, j)];
        }
        x[zi + r][zi + r] = 1.0;
    }
    Some((phi, (g, *bd)))
}
