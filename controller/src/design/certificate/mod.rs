//! The whole-loop stability certificate, for both designs: the controller as it runs,
//! sampled at T_s — the plant's linear model (1)–(5) discretised exactly for inputs held over
//! a period (zero-order hold), the feedback (per-axis or coupled, with the gains interpolated
//! as at run time), the two disturbance observers with their compensation and, with integral
//! action, the two error integrators — checked at every grid point and every cell centre of
//! the gain table, and for plants whose load mass and rope length differ from the values
//! the controller is given (the measurements it schedules on) by the configured relative
//! errors: the 3 × 3 combinations of {−, 0, +} mass error and {−, 0, +} rope error.
//!
//! The observers enter as the linear maps their code implements: each is probed through
//! [`Observer::update`] and [`Observer::estimate`] (both linear in the observer state, the
//! measured coordinates and the applied force), so the certificate follows the observer as
//! it is written.

use nalgebra::{Complex, DMatrix, Matrix2, SMatrix, Vector2, Vector4};

use crate::design::coupled::{lqr, output_matrix, CoupledSchedule, CoupledTuning, Scheme, Sliding};
use crate::model::{ModelParameters, OperatingPoint, ReducedModel};
use crate::design::eigen::{self, Square};
use crate::estimation::load_observer::{LoadModel, LoadObserver};
use crate::estimation::observer::{self, AxisMeasurement, Observer};
use crate::design::parallel;
use crate::design::schedule::{GainSchedule, Grid};
use crate::estimation::velocity_estimator::EstimatorModel;
use crate::tick::law::Config;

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
    /// with these weights at the controller's operating point ([`estimated_closed_loop`]).
    pub estimator: Option<crate::estimation::velocity_estimator::EstimatorTuning>,
}

/// The feedback at one operating point as the controller applies it on the full state:
/// u_FB = −K x − K_i z.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FullFeedback {
    pub k: SMatrix<f64, 2, 8>,
    pub k_i: Matrix2<f64>,
}

/// The paper's per-axis gains acting on the full state (seed (23)): x_y = [y_T, y_T +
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

/// One observer as a linear map, probed from its code: ρ⁺ = a ρ + f_q·q + f_qd·q̇ + f_u u,
/// F̂ = e_ρ ρ + e_q·q + e_qd·q̇ (q, q̇ of the axis' two coordinates).
#[derive(Clone, Copy, Debug)]
struct ObserverMap {
    a: f64,
    f: [f64; 5],
    e_rho: f64,
    e: [f64; 4],
}

fn probe_observer(model: &ReducedModel, alpha_0: f64, decay: f64) -> Option<ObserverMap> {
    let gains = observer::Gains::of(model, alpha_0)?;
    let run = |rho: f64, x: [f64; 4], u: f64| {
        let m = AxisMeasurement {
            model: *model,
            q: Vector2::new(x[0], x[1]),
            qd: Vector2::new(x[2], x[3]),
            coupling: Vector2::zeros(),
        };
        let mut o = Observer { rho };
        let estimate = o.estimate(&m, &gains);
        o.update(&m, &gains, u, alpha_0, decay);
        (o.rho, estimate)
    };
    let unit = |i: usize| {
        let mut x = [0.0; 4];
        x[i] = 1.0;
        x
    };
    let (a, e_rho) = run(1.0, [0.0; 4], 0.0);
    let mut f = [0.0; 5];
    let mut e = [0.0; 4];
    for i in 0..4 {
        (f[i], e[i]) = run(0.0, unit(i), 0.0);
    }
    f[4] = run(0.0, [0.0; 4], 1.0).0;
    Some(ObserverMap { a, f, e_rho, e })
}

/// The load-moment observer as a linear map, probed from its code at rest (its gravity
/// terms are linearised by central differences): ρ⁺ = a ρ + F [q; q̇; u], d̂ = ρ + E q̇.
struct LoadObserverMap {
    decay: f64,
    /// 4 × 10: q (4), q̇ (4), u (2).
    f: SMatrix<f64, 4, 10>,
    /// 4 × 4 on q̇.
    e: SMatrix<f64, 4, 4>,
}

fn probe_load_observer(lm: &LoadModel, decay: f64) -> LoadObserverMap {
    let step = |x: &[f64; 10]| {
        let mut o = LoadObserver::default();
        let (q, qd) = ([x[0], x[1], x[2], x[3]], [x[4], x[5], x[6], x[7]]);
        o.update(&q, &qd, lm, [x[8], x[9]], decay);
        (Vector4::from(o.rho), o.estimate(&qd, lm))
    };
    let mut f = SMatrix::<f64, 4, 10>::zeros();
    let mut e = SMatrix::<f64, 4, 4>::zeros();
    for j in 0..10 {
        let h = if j < 4 { 1e-6 } else { 1.0 };
        let (mut xp, mut xm) = ([0.0; 10], [0.0; 10]);
        xp[j] = h;
        xm[j] = -h;
        let ((rp, ep), (rm, em)) = (step(&xp), step(&xm));
        f.set_column(j, &((rp - rm) / (2.0 * h)));
        if (4..8).contains(&j) {
            e.set_column(j - 4, &((ep - em) / (2.0 * h)));
        }
    }
    let mut o = LoadObserver { rho: [1.0, 0.0, 0.0, 0.0] };
    o.update(&[0.0; 4], &[0.0; 4], lm, [0.0, 0.0], decay);
    LoadObserverMap { decay: o.rho[0], f, e }
}

/// Zero-order-hold discretisation of ẋ = A x + B u over T: Φ = e^{AT}, Γ = ∫₀ᵀ e^{As} ds B.
/// With Ψ = Σₖ (Ah)ᵏ/(k+1)! (Horner), Φ_h = I + Ah Ψ and Γ_h = h Ψ B over h = T/2ˢ, where
/// s halvings bring θ = ‖Ah‖₁ to ≤ 1/2; the series is cut where its remainder
/// θ^{K+1}/(K+2)! (times 1/(1−θ) ≤ 2) is below 10⁻¹⁸, then s squarings
/// [Φ Γ; 0 I]² = [Φ² ΦΓ+Γ; 0 I] give the period.
fn discretise(a: &SMatrix<f64, 8, 8>, b: &SMatrix<f64, 8, 2>, period: f64) -> (SMatrix<f64, 8, 8>, SMatrix<f64, 8, 2>) {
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

/// The observers of the controller scheduled at one operating point, probed once for all
/// the plants and friction slopes checked there.
struct Probed {
    maps: [ObserverMap; 2],
    load: Option<(LoadModel, LoadObserverMap)>,
    output: SMatrix<f64, 2, 8>,
    estimator: Option<EstimatorModel>,
}

fn probe(p: &ModelParameters, controller: &OperatingPoint, s: &LoopStructure) -> Option<Probed> {
    let decay = (-s.alpha_0 * s.period).exp();
    let models = [p.y_reduced(controller), p.b_reduced(controller.m_L)];
    let maps = [probe_observer(&models[0], s.alpha_0, decay)?, probe_observer(&models[1], s.alpha_0, decay)?];
    let load = s.load_moment_observer.then(|| {
        let lm = LoadModel::new(p, controller, s.alpha_0);
        (lm, probe_load_observer(&lm, decay))
    });
    let estimator = match &s.estimator {
        Some(t) => Some(EstimatorModel::new(p, controller, s.period, t)?),
        None => None,
    };
    Some(Probed { maps, load, output: output_matrix(p, controller), estimator })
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
/// the plant's state. The filter (velocity_estimator.rs) runs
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

fn estimated_loop(
    p: &ModelParameters,
    probed: &Probed,
    plant: &OperatingPoint,
    fb: &FullFeedback,
    s: &LoopStructure,
    estimator: &EstimatorModel,
    gains: [f64; 4],
) -> Option<DMatrix<f64>> {
    const NZ: usize = crate::estimation::velocity_estimator::N;
    let (phi, (g, _)) = loop_parts(p, probed, plant, fb, &LoopStructure { delay: 0, ..*s })?;
    let mut rubbing = *p;
    rubbing.0.d_T += s.plant_slope[0];
    rubbing.0.d_C += s.plant_slope[1];
    let (a, b) = rubbing.full_state_space(plant)?;
    let (ad, _) = discretise(&a, &b, s.period);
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
fn loop_matrix(
    p: &ModelParameters,
    probed: &Probed,
    plant: &OperatingPoint,
    fb: &FullFeedback,
    s: &LoopStructure,
) -> Option<Square> {
    loop_parts(p, probed, plant, fb, s).map(|(phi, _)| phi)
}

/// The feedback u = G X of a loop (2 × its size) and the plant's sampled input matrix Γ.
type LoopInput = ([[f64; eigen::MAX]; 2], SMatrix<f64, 8, 2>);

/// [`loop_matrix`] with the feedback row G and the plant's Γ, from which a delayed loop
/// is built.
#[allow(clippy::needless_range_loop)]
fn loop_parts(
    p: &ModelParameters,
    probed: &Probed,
    plant: &OperatingPoint,
    fb: &FullFeedback,
    s: &LoopStructure,
) -> Option<(Square, LoopInput)> {
    let mut rubbing = *p;
    rubbing.0.d_T += s.plant_slope[0];
    rubbing.0.d_C += s.plant_slope[1];
    let (a, b) = rubbing.full_state_space(plant)?;
    let (ad, bd) = discretise(&a, &b, s.period);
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
    Some((phi, (g, bd)))
}

/// The eigenvalue of largest modulus of a sampled loop as the equivalent continuous pole
/// s = ln z / T_s (NaN if the eigenvalues did not converge).
pub fn worst_pole(phi: &DMatrix<f64>, period: f64) -> Complex<f64> {
    if phi.nrows() > eigen::MAX {
        // A delayed loop or one with the velocity estimator: nalgebra's eigenvalues, of the
        // balanced matrix (unbalanced, the loops' mixed scales of forces and millimetres put
        // them off by up to 1e-4 relative, 0.1 rad/s in s at T_s = 1 ms).
        let nan = Complex::new(f64::NAN, f64::NAN);
        let mut balanced = phi.clone();
        nalgebra::linalg::balancing::balance_parlett_reinsch(&mut balanced);
        return nalgebra::linalg::Schur::try_new(balanced, f64::EPSILON, 10_000).map_or(nan, |schur| {
            let ev = schur.complex_eigenvalues();
            ev.iter().copied().max_by(|a, b| a.norm_sqr().total_cmp(&b.norm_sqr())).map_or(nan, |z| z.ln() / period)
        });
    }
    let mut m = Square::zeros(phi.nrows());
    for i in 0..phi.nrows() {
        for j in 0..phi.ncols() {
            m.a[i][j] = phi[(i, j)];
        }
    }
    pole(&m, period)
}

fn pole(phi: &Square, period: f64) -> Complex<f64> {
    match eigen::dominant(phi) {
        Some(z) => z.ln() / period,
        // Repeated eigenvalues (the load-moment observer's four error modes all sit at
        // e^{−α0 T_s} on the exact model) can stall the QR iteration: then the bound
        // ρ(Φ) ≤ ‖Φ^k‖^{1/k} (k = 2^20 by repeated squaring), which is rigorous, serves for
        // the real part; the imaginary part is not known (0).
        None => {
            let m = DMatrix::from_fn(phi.n, phi.n, |i, j| phi.a[i][j]);
            Complex::new(spectral_radius_bound(&m).ln() / period, 0.0)
        }
    }
}

/// The worst pole of the loop of `plant` with the probed controller (NaN where the plant
/// model is singular), computed once per distinct loop: `seen` holds the loops of the
/// current controller point, so a plant variant or slope set that repeats another (a zero
/// load-data error, equal friction slopes) takes the pole already found.
fn checked_pole(
    p: &ModelParameters,
    probed: Option<&Probed>,
    plant: &OperatingPoint,
    fb: &FullFeedback,
    s: &LoopStructure,
    seen: &mut Vec<([u64; 4], Complex<f64>)>,
) -> Complex<f64> {
    let key = [plant.l_R0, plant.m_L, s.plant_slope[0], s.plant_slope[1]].map(f64::to_bits);
    if let Some((_, pole)) = seen.iter().find(|(k, _)| *k == key) {
        return *pole;
    }
    let nan = Complex::new(f64::NAN, f64::NAN);
    let pole = match probed {
        Some(probed @ Probed { estimator: Some(e), .. }) => {
            estimated_loop(p, probed, plant, fb, s, e, [1.0; 4]).map_or(nan, |phi| worst_pole(&phi, s.period))
        }
        Some(probed) => loop_matrix(p, probed, plant, fb, s).map_or(nan, |phi| pole(&phi, s.period)),
        None => nan,
    };
    seen.push((key, pole));
    pole
}

/// The delay margin at one operating point, in periods: the longest pure torque delay d
/// (the plant applies the torques computed d periods before; the observers see them as
/// computed) such that the sampled loop of `s` keeps every pole inside the unit circle for
/// every delay from 0 to d, up to `max` (None: unstable without delay). Each delay is
/// checked (stability need not be monotonic in the delay); an analysis, not run at
/// initialisation: the loop grows by two states per period of delay.
pub fn delay_margin(
    p: &ModelParameters,
    op: &OperatingPoint,
    fb: &FullFeedback,
    s: &LoopStructure,
    max: usize,
) -> Option<usize> {
    let stable = |delay: usize| {
        let s = LoopStructure { delay, ..*s };
        closed_loop(p, op, op, fb, &s).is_some_and(|phi| worst_pole(&phi, s.period).re < 0.0)
    };
    let first_unstable = (0..=max).find(|&d| !stable(d));
    match first_unstable {
        Some(0) => None,
        Some(d) => Some(d - 1),
        None => Some(max),
    }
}

/// ‖Φ^k‖^{1/k} for k = 2^20, an upper bound of the spectral radius (Frobenius norm,
/// renormalised after each squaring).
fn spectral_radius_bound(phi: &DMatrix<f64>) -> f64 {
    let mut m = phi.clone();
    let mut log_scale = 0.0;
    let squarings = 20;
    for j in 0..squarings {
        let norm = m.norm();
        if !norm.is_finite() || norm == 0.0 {
            return if norm == 0.0 { 0.0 } else { f64::NAN };
        }
        // m holds Φ^(2^j) / e^(log_scale); log_scale accumulates log ‖·‖ weighted by 2^(n−j).
        log_scale += norm.ln() * 2f64.powi(squarings - j);
        m /= norm;
        m = &m * &m;
    }
    let norm = m.norm();
    ((log_scale + norm.ln()) / 2f64.powi(squarings)).exp()
}

/// Relative errors of the load data the loop must tolerate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Robustness {
    /// |m_L,plant / m_L − 1| up to this.
    pub mass: f64,
    /// |l_R0,plant / l_R0 − 1| up to this.
    pub rope: f64,
}

/// Where the certificate found its worst (or a failing) pole.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Finding {
    /// The controller's operating point (grid point or cell centre).
    pub controller: OperatingPoint,
    /// The plant's.
    pub plant: OperatingPoint,
    pub interpolated: bool,
    pub pole: Complex<f64>,
}

impl Finding {
    /// "m_L = … kg, l_R0 = … m (grid point|cell centre, interpolated gains), plant m_L +20 %,
    /// l_R0 −3 %".
    pub fn describe(&self) -> String {
        let c = &self.controller;
        let rel = |plant: f64, ctrl: f64| 100.0 * (plant / ctrl - 1.0);
        format!(
            "m_L = {:.1} kg, l_R0 = {:.3} m ({}) with a plant of m_L {:+.0} %, l_R0 {:+.0} %: pole {:.4}{:+.4}i rad/s",
            c.m_L,
            c.l_R0,
            if self.interpolated { "cell centre, interpolated gains" } else { "grid point" },
            rel(self.plant.m_L, c.m_L),
            rel(self.plant.l_R0, c.l_R0),
            self.pole.re,
            self.pole.im
        )
    }
}

/// The certificate's outcome: the worst pole over all points and plants, or the first
/// point where a pole is not left of −margin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Outcome {
    Certified { worst: Finding, checked: usize },
    Failed(Finding),
}

/// The grid points and cell centres of a table, with the flag "interpolated".
pub fn points(rope: &Grid, mass: &Grid) -> Vec<(OperatingPoint, bool)> {
    let mut v = Vec::new();
    for i in 0..rope.points {
        for j in 0..mass.points {
            v.push((OperatingPoint { l_R0: rope.value(i), m_L: mass.value(j) }, false));
        }
    }
    let centre = |g: &Grid, i: usize| 0.5 * (g.value(i) + g.value(i + 1));
    for i in 0..rope.points.saturating_sub(1) {
        for j in 0..mass.points.saturating_sub(1) {
            v.push((OperatingPoint { l_R0: centre(rope, i), m_L: centre(mass, j) }, true));
        }
    }
    v
}

/// Checks every point of `rope` × `mass` (grid points and cell centres) with the feedback
/// `feedback(op)` interpolated as at run time, against the 3 × 3 plants of `robust`.
pub fn certify(
    p: &ModelParameters,
    rope: &Grid,
    mass: &Grid,
    feedback: &(dyn Fn(&OperatingPoint) -> FullFeedback + Sync),
    s: &LoopStructure,
    robust: &Robustness,
    margin: f64,
) -> Outcome {
    let plants = |op: &OperatingPoint| {
        let mut v = [*op; 9];
        let mut k = 0;
        for fm in [0.0, -1.0, 1.0] {
            for fl in [0.0, -1.0, 1.0] {
                v[k] =
                    OperatingPoint { l_R0: op.l_R0 * (1.0 + fl * robust.rope), m_L: op.m_L * (1.0 + fm * robust.mass) };
                k += 1;
            }
        }
        v
    };
    let points = points(rope, mass);
    let poles = parallel::map(&points, |(op, _)| {
        let fb = feedback(op);
        let probed = probe(p, op, s);
        let mut seen = Vec::with_capacity(9);
        plants(op).map(|plant| checked_pole(p, probed.as_ref(), &plant, &fb, s, &mut seen))
    });
    let mut worst: Option<Finding> = None;
    let mut checked = 0;
    for ((op, interpolated), poles) in points.into_iter().zip(poles) {
        for (plant, pole) in plants(&op).into_iter().zip(poles) {
            let finding = Finding { controller: op, plant, interpolated, pole };
            checked += 1;
            // NaN (not converged, singular model) fails as well.
            if pole.re.is_nan() || pole.re >= -margin {
                return Outcome::Failed(finding);
            }
            if worst.is_none_or(|w| pole.re > w.pole.re) {
                worst = Some(finding);
            }
        }
    }
    match worst {
        Some(worst) => Outcome::Certified { worst, checked },
        None => Outcome::Failed(Finding {
            controller: OperatingPoint { l_R0: rope.min, m_L: mass.min },
            plant: OperatingPoint { l_R0: rope.min, m_L: mass.min },
            interpolated: false,
            pole: Complex::new(f64::NAN, f64::NAN),
        }),
    }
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
        estimator: (c.velocity_source == crate::estimation::velocity_estimator::VelocitySource::Estimated).then_some(c.estimator),
    }
}

fn robustness_text(c: &Config) -> String {
    format!(
        "the whole sampled loop (T_s = {} s, observers {}, {}) at every grid point and cell centre, for plants with m_L within ±{} % and l_R0 within ±{} % of the controller's values",
        c.period,
        if c.observer { "compensating" } else { "not compensating" },
        match structure(c).integral { [true, _] => "error integrators (y_L, phi_L)", [false, true] => "the phi_L error integrator", [false, false] => "no integrators" },
        100.0 * c.robust.mass,
        100.0 * c.robust.rope
    )
}

/// The loop at rest with the drives' friction: the friction law F(v) linearised at creep as
/// a viscous slope σ = F_s / v_ε on the plant's drive (the describing function of the law
/// at small velocity amplitudes; larger amplitudes give smaller slopes, checked by the
/// regular certificate at σ = 0), and, with `friction_aware_observer`, the model's slope
/// inside the observers, which take the model's friction at the measured velocity as known.
/// Measured mechanism (rest_loop.rs, examples/friction_certificate.rs): where this loop has
/// a pole right of the axis the load hunts at rest with that pole's frequency (the coupled
/// design with the trolley velocity weighted softly: +0.048 ± 1.80i rad/s for a plant
/// friction 1.5 × the model's, a 3.5 s limit cycle of 0.7 mm in simulation). Checked at the
/// grid points and cell centres on the plant the controller measures, for each drive and for
/// both at once at 1 × and `certificate_friction` × the model's friction. Returns the worst
/// finding with its slopes, None when not checked.
pub fn certify_friction(
    c: &Config,
    feedback: &(dyn Fn(&OperatingPoint) -> FullFeedback + Sync),
) -> Result<Option<(Finding, [f64; 2])>, String> {
    let factor = c.certificate_friction;
    if factor == 0.0 {
        return Ok(None);
    }
    let creep = c.creep_slopes();
    let model_slope = if c.friction_aware_observer { creep } else { [0.0; 2] };
    let base = structure(c);
    let slopes =
        [1.0, factor].map(|k| [[k * creep[0], creep[1]], [creep[0], k * creep[1]], [k * creep[0], k * creep[1]]]);
    let slopes = [slopes[0][0], slopes[0][1], slopes[0][2], slopes[1][0], slopes[1][1], slopes[1][2]];
    let points = points(&c.rope, &c.mass);
    let poles = parallel::map(&points, |(op, _)| {
        let fb = feedback(op);
        // The slopes do not enter the observers' probing.
        let probed = probe(&c.model, op, &LoopStructure { model_slope, ..base });
        let mut seen = Vec::with_capacity(6);
        slopes.map(|slope| {
            let s = LoopStructure { plant_slope: slope, model_slope, ..base };
            checked_pole(&c.model, probed.as_ref(), op, &fb, &s, &mut seen)
        })
    });
    let mut worst: Option<(Finding, [f64; 2])> = None;
    for ((op, interpolated), poles) in points.into_iter().zip(poles) {
        for (index, (slope, pole)) in slopes.into_iter().zip(poles).enumerate() {
            let k = if index < 3 { 1.0 } else { factor };
            let finding = Finding { controller: op, plant: op, interpolated, pole };
            if pole.re.is_nan() || pole.re >= -c.certificate_margin {
                return Err(format!(
                        "the loop at rest hunts: with the drives' friction at creep as viscous slopes sigma_T = {:.3e}, sigma_C = {:.3e} N.s/m ({} x the model's static friction over v_friction_reg on the drive(s) checked), {} is not left of -certificate_margin = -{} rad/s; \
                         remedies: {}",
                        slope[0],
                        slope[1],
                        k,
                        finding.describe(),
                        c.certificate_margin,
                        if base.estimator.is_some() {
                            "velocity_source = estimated narrows this margin (the law sees the Kalman filter's velocities, which lag the drives'): velocity_source = measured, or a certificate_friction as low as the loop holds to accept hunting at rest above it"
                        } else {
                            "a firmer trolley velocity weight (smaller bryson_c_v_T), friction_aware_observer = true, or certificate_friction = 0 to accept hunting at rest (the paper's observer hunts)"
                        }
                    ));
            }
            if worst.is_none_or(|(w, _)| pole.re > w.pole.re) {
                worst = Some((finding, slope));
            }
        }
    }
    Ok(worst)
}

fn log_friction(c: &Config, log: DesignLog, name: &str, worst: &Option<(Finding, [f64; 2])>) {
    if let (Some(log), Some((f, slope))) = (log, worst) {
        log(&format!(
            "design = {name}: rest loop with friction slopes up to {} x the model's at every grid point and cell centre: worst at {} (sigma_T = {:.3e}, sigma_C = {:.3e} N.s/m)",
            c.certificate_friction,
            f.describe(),
            slope[0],
            slope[1]
        ));
    }
}

/// Where the certificate reports its outcome (the FMU: the logDesign category).
pub type DesignLog<'a> = Option<&'a dyn Fn(&str)>;

fn log_certified(c: &Config, log: DesignLog, name: &str, outcome: &Outcome) {
    if let (Some(log), Outcome::Certified { worst, checked }) = (log, outcome) {
        log(&format!(
            "design = {name}: whole-loop certificate on {checked} loops, {}: worst at {}",
            robustness_text(c),
            worst.describe()
        ));
    }
}

/// The whole-loop certificate of the paper's design (its continuous full-model check runs
/// as before, in [`GainSchedule::certify`]).
pub fn certify_paper(c: &Config, schedule: &GainSchedule, log: DesignLog) -> Result<(), String> {
    let p = &c.model;
    let feedback = |op: &OperatingPoint| {
        let g = schedule.gains(op);
        paper_feedback(p, op, &g.k_y, &g.k_b)
    };
    let outcome = certify(p, &c.rope, &c.mass, &feedback, &structure(c), &c.robust, c.certificate_margin);
    match outcome {
        Outcome::Failed(f) => Err(format!(
            "stability certificate failed (design = paper): {} is not left of -certificate_margin = -{} rad/s, checking {}; \
             lower the feedback weights (larger bryson_* maxima), alpha_0, or the load-data errors robust_m_L = {}, robust_l_R0 = {}",
            f.describe(),
            c.certificate_margin,
            robustness_text(c),
            c.robust.mass,
            c.robust.rope
        )),
        ok => {
            log_certified(c, log, "paper", &ok);
            let worst = certify_friction(c, &feedback).map_err(|e| format!("stability certificate failed (design = paper): {e}"))?;
            log_friction(c, log, "paper", &worst);
            Ok(())
        }
    }
}

/// The coupled design over the table and its whole-loop certificate.
pub fn design_coupled(c: &Config, log: DesignLog) -> Result<CoupledSchedule, String> {
    let p = &c.model;
    let t = &c.coupled;
    let integral_weights = match t.integrators() {
        [true, _] => format!("bryson_int_y_L = {} m.s, bryson_int_phi_L = {} rad.s", t.integral[0], t.integral[1]),
        [false, true] => format!("bryson_int_phi_L = {} rad.s", t.integral[1]),
        [false, false] => String::new(),
    };
    let weights = match t.integrators() {
        [true, _] => "bryson_c_*, alpha_c, bryson_int_y_L, bryson_int_phi_L",
        [false, true] => "bryson_c_*, alpha_c, bryson_int_phi_L",
        [false, false] => "bryson_c_*, alpha_c",
    };
    let schedule = CoupledSchedule::design(p, c.rope, c.mass, t).map_err(|e| {
        let pole = e.failure.pole;
        let pole = if pole.re.is_nan() {
            String::new()
        } else {
            format!("; the Hamiltonian's eigenvalue nearest the imaginary axis (the pole) is {:.4}{:+.4}i rad/s", pole.re, pole.im)
        };
        format!(
            "design = coupled: the full-model LQR (weights {weights}) cannot be solved at m_L = {} kg, l_R0 = {} m: {}{pole}",
            e.op.m_L, e.op.l_R0, e.failure.why
        )
    })?;
    let s = structure(c);
    let feedback = |op: &OperatingPoint| {
        let g = schedule.gains(op);
        FullFeedback { k: g.k, k_i: g.k_i }
    };
    let outcome = certify(p, &c.rope, &c.mass, &feedback, &s, &c.robust, c.certificate_margin);
    match outcome {
        Outcome::Failed(f) => {
            // Which weights to blame: without the integrators, does this loop hold?
            let blame_integral = t.integral_action && {
                let plain = CoupledTuning { integral_action: false, ..*t };
                lqr(p, &f.controller, &plain).is_ok_and(|g| {
                    let fb = FullFeedback { k: g.k, k_i: Matrix2::zeros() };
                    let s = LoopStructure { integral: [false; 2], ..s };
                    closed_loop(p, &f.controller, &f.plant, &fb, &s)
                        .is_some_and(|phi| worst_pole(&phi, s.period).re < -c.certificate_margin)
                })
            };
            let advice = if blame_integral {
                format!(
                    "the integral weights {integral_weights} are too stiff (the loop without integrators holds here): raise them"
                )
            } else {
                "the coupled weights are too stiff for these load-data errors: raise the bryson_c_* maxima of y_L, phi_L and phi_R, or lower robust_m_L / robust_l_R0".to_string()
            };
            Err(format!(
                "stability certificate failed (design = coupled{}): {} is not left of -certificate_margin = -{} rad/s, checking {}; {advice}",
                match t.integrators() {
                    [true, _] => ", integral_action",
                    [false, true] => ", integral_action on phi_L (integral_y_L = false)",
                    [false, false] => "",
                },
                f.describe(),
                c.certificate_margin,
                robustness_text(c),
            ))
        }
        ok => {
            log_certified(c, log, "coupled", &ok);
            let worst = certify_friction(c, &feedback)
                .map_err(|e| format!("stability certificate failed (design = coupled): {e}"))?;
            log_friction(c, log, "coupled", &worst);
            match &c.sliding {
                Some(sliding) => certify_sliding(c, schedule, sliding, log),
                None => Ok(schedule),
            }
        }
    }
}

/// `sliding_gains`: the sliding table, and the loops of every regime the blend joins —
/// each drive's row from the stiff table (creeping) or the sliding one (sliding). With both
/// rows sliding, and with one of each, the whole-loop certificate (σ = 0, the 3 × 3 plants);
/// with one drive creeping and the other sliding, the rest-loop check for the creeping one
/// (its creep slope at 1 × and `certificate_friction` × the model's, in plant and observers;
/// the sliding drive's friction has no slope). The blends in between are not checked.
fn certify_sliding(
    c: &Config,
    schedule: CoupledSchedule,
    sliding: &Sliding,
    log: DesignLog,
) -> Result<CoupledSchedule, String> {
    let schedule = schedule.with_sliding(&c.model, &c.coupled, sliding).map_err(|e| {
        format!(
            "sliding_gains: the sliding table's LQR (bryson_s_F_MT = {}, bryson_s_F_MC = {} N) cannot be solved at m_L = {} kg, l_R0 = {} m: {}",
            sliding.force[0], sliding.force[1], e.op.m_L, e.op.l_R0, e.failure.why
        )
    })?;
    let rows = |op: &OperatingPoint, shares: [f64; 2]| {
        let stiff = schedule.gains(op);
        let soft = schedule.sliding_gains(op).expect("designed above");
        let g = Sliding::blend(&stiff, &soft, shares);
        FullFeedback { k: g.k, k_i: g.k_i }
    };
    let s = structure(c);
    let regimes: [(&str, [f64; 2]); 3] = [
        ("both drives sliding", [1.0, 1.0]),
        ("the trolley sliding", [1.0, 0.0]),
        ("the carriage sliding", [0.0, 1.0]),
    ];
    let mut worst: Option<(Finding, &str)> = None;
    for (name, shares) in regimes {
        let feedback = |op: &OperatingPoint| rows(op, shares);
        match certify(&c.model, &c.rope, &c.mass, &feedback, &s, &c.robust, c.certificate_margin) {
            Outcome::Failed(f) => {
                return Err(format!(
                    "stability certificate failed (sliding_gains, {name}): {} is not left of -certificate_margin = -{} rad/s, checking {}; soften less (raise bryson_s_F_MT, bryson_s_F_MC towards bryson_c_F_MT, bryson_c_F_MC)",
                    f.describe(),
                    c.certificate_margin,
                    robustness_text(c)
                ))
            }
            Outcome::Certified { worst: w, .. } => {
                if worst.is_none_or(|(f, _)| w.pole.re > f.pole.re) {
                    worst = Some((w, name));
                }
            }
        }
    }
    let factor = c.certificate_friction;
    if factor > 0.0 {
        let creep = c.creep_slopes();
        let aware = c.friction_aware_observer;
        let points = points(&c.rope, &c.mass);
        // (shares, creeping drive): the other drive slides.
        let cases = [([0.0, 1.0], 0usize), ([1.0, 0.0], 1usize)];
        let poles = parallel::map(&points, |(op, _)| {
            cases.map(|(shares, creeping)| {
                let fb = rows(op, shares);
                [1.0, factor].map(|k| {
                    let mut plant_slope = [0.0; 2];
                    plant_slope[creeping] = k * creep[creeping];
                    let mut model_slope = [0.0; 2];
                    if aware {
                        model_slope[creeping] = creep[creeping];
                    }
                    let ls = LoopStructure { plant_slope, model_slope, ..s };
                    let probed = probe(&c.model, op, &ls);
                    checked_pole(&c.model, probed.as_ref(), op, &fb, &ls, &mut Vec::new())
                })
            })
        });
        for ((op, interpolated), poles) in points.into_iter().zip(poles) {
            for ((_, creeping), poles) in cases.into_iter().zip(poles) {
                for (k, pole) in [1.0, factor].into_iter().zip(poles) {
                    if pole.re.is_nan() || pole.re >= -c.certificate_margin {
                        let finding = Finding { controller: op, plant: op, interpolated, pole };
                        return Err(format!(
                            "stability certificate failed (sliding_gains): the loop at rest hunts with the {} creeping ({} x the model's creep slope) and the {} sliding: {} is not left of -certificate_margin = -{} rad/s; soften less (raise bryson_s_F_MT, bryson_s_F_MC) or lower certificate_friction",
                            ["trolley", "carriage"][creeping],
                            k,
                            ["carriage", "trolley"][creeping],
                            finding.describe(),
                            c.certificate_margin
                        ));
                    }
                }
            }
        }
    }
    if let (Some(log), Some((w, name))) = (log, worst) {
        log(&format!(
            "sliding_gains: the sliding table certified in every regime of the blend: worst with {name} at {}",
            w.describe()
        ));
    }
    Ok(schedule)
}

/// The certificate's loop and pole as first written (nalgebra's dynamic matrix exponential
/// and Schur decomposition, the observers probed for each loop): the reference the fixed-size
/// computation is compared with.
#[cfg(test)]
mod reference {
    use super::*;

    /// Zero-order-hold discretisation of ẋ = A x + B u over T.
    fn discretise(a: &SMatrix<f64, 8, 8>, b: &SMatrix<f64, 8, 2>, period: f64) -> (DMatrix<f64>, DMatrix<f64>) {
        let mut m = DMatrix::<f64>::zeros(10, 10);
        m.view_mut((0, 0), (8, 8)).copy_from(&(a * period));
        m.view_mut((0, 8), (8, 2)).copy_from(&(b * period));
        let e = m.exp();
        (e.view((0, 0), (8, 8)).into_owned(), e.view((0, 8), (8, 2)).into_owned())
    }

    /// The sampled closed loop X⁺ = Φ X, X = [x (8), ρ_T, ρ_C, z_y, z_φ] (z only with integral
    /// action), of the plant at `plant` and the controller scheduled at `controller`.
    pub(super) fn closed_loop(
        p: &ModelParameters,
        controller: &OperatingPoint,
        plant: &OperatingPoint,
        fb: &FullFeedback,
        s: &LoopStructure,
    ) -> Option<DMatrix<f64>> {
        let mut rubbing = *p;
        rubbing.0.d_T += s.plant_slope[0];
        rubbing.0.d_C += s.plant_slope[1];
        let (a, b) = rubbing.full_state_space(plant)?;
        let (ad, bd) = discretise(&a, &b, s.period);
        // X = [x (8), ρ_T, ρ_C, ρ_L (4, load-moment observer), z (2, integral action)].
        let lo = 10;
        let zi = if s.load_moment_observer { 14 } else { 10 };
        let integrated: Vec<usize> = (0..2).filter(|&j| s.integral[j]).collect();
        let n = zi + integrated.len();
        let decay = (-s.alpha_0 * s.period).exp();
        let models = [p.y_reduced(controller), p.b_reduced(controller.m_L)];
        let maps = [probe_observer(&models[0], s.alpha_0, decay)?, probe_observer(&models[1], s.alpha_0, decay)?];
        // The axis coordinates of each observer in q.
        let coords = [[0usize, 1], [2, 3]];
        // u = G X.
        let mut g = DMatrix::<f64>::zeros(2, n);
        for i in 0..2 {
            for j in 0..8 {
                g[(i, j)] = -fb.k[(i, j)];
            }
            for (r, &j) in integrated.iter().enumerate() {
                g[(i, zi + r)] = -fb.k_i[(i, j)];
            }
            // With the load-moment observer its d̂_C is the carriage's estimate.
            if s.observer && !(i == 1 && s.load_moment_observer) {
                let m = &maps[i];
                g[(i, 8 + i)] += m.e_rho;
                for (c, &q) in coords[i].iter().enumerate() {
                    g[(i, q)] += m.e[c];
                    g[(i, 4 + q)] += m.e[2 + c];
                }
            }
        }
        let load = s.load_moment_observer.then(|| {
            let lm = LoadModel::new(p, controller, s.alpha_0);
            (lm, probe_load_observer(&lm, decay))
        });
        if let (Some((lm, map)), true) = (&load, s.observer) {
            // d̂ = ρ_L + E q̇; u_C gets d̂_C (row 3), and the carriage reference moves by
            // −d̂₄/(m_L g) (at φ_L,ref = 0), which the feedback sees as −K[:, b_C] of it.
            let shift = LoadObserver::carriage_shift(1.0, lm, 0.0);
            for i in 0..2 {
                let w_c = if i == 1 { 1.0 } else { 0.0 };
                let w_l = fb.k[(i, 2)] * shift;
                for r in 0..4 {
                    let c = w_c * if r == 2 { 1.0 } else { 0.0 } + w_l * if r == 3 { 1.0 } else { 0.0 };
                    if c == 0.0 {
                        continue;
                    }
                    g[(i, lo + r)] += c;
                    for j in 0..4 {
                        g[(i, 4 + j)] += c * map.e[(r, j)];
                    }
                }
            }
        }
        let mut phi = DMatrix::<f64>::zeros(n, n);
        phi.view_mut((0, 0), (8, n)).copy_from(&(&bd * &g));
        let mut top = phi.view_mut((0, 0), (8, 8));
        top += &ad;
        for i in 0..2 {
            let m = &maps[i];
            let row = 8 + i;
            for j in 0..n {
                phi[(row, j)] = m.f[4] * g[(i, j)];
            }
            phi[(row, row)] += m.a;
            for (c, &q) in coords[i].iter().enumerate() {
                phi[(row, q)] += m.f[c];
                phi[(row, 4 + q)] += m.f[2 + c];
            }
            // Its input is the applied force less the friction it takes as known.
            phi[(row, 4 + coords[i][0])] -= m.f[4] * s.model_slope[i];
        }
        if let Some((_, map)) = &load {
            for r in 0..4 {
                let row = lo + r;
                phi[(row, row)] += map.decay;
                for j in 0..8 {
                    phi[(row, j)] += map.f[(r, j)];
                }
                for i in 0..2 {
                    for j in 0..n {
                        phi[(row, j)] += map.f[(r, 8 + i)] * g[(i, j)];
                    }
                }
            }
        }
        let c = output_matrix(p, controller);
        for (r, &output) in integrated.iter().enumerate() {
            for j in 0..8 {
                phi[(zi + r, j)] = s.period * c[(output, j)];
            }
            phi[(zi + r, zi + r)] = 1.0;
        }
        Some(phi)
    }

    /// The eigenvalue of largest modulus of a sampled loop as the equivalent continuous pole
    /// s = ln z / T_s (NaN if the eigenvalues did not converge).
    pub(super) fn worst_pole(phi: &DMatrix<f64>, period: f64) -> Complex<f64> {
        let nan = Complex::new(f64::NAN, f64::NAN);
        let Some(schur) = nalgebra::linalg::Schur::try_new(phi.clone(), f64::EPSILON, 1_000) else {
            // Repeated eigenvalues (the load-moment observer's four error modes all sit at
            // e^{−α0 T_s} on the exact model) can stall the Schur iteration: then the bound
            // ρ(Φ) ≤ ‖Φ^k‖^{1/k} (k = 2^20 by repeated squaring), which is rigorous, serves for
            // the real part; the imaginary part is not known (0).
            return Complex::new(spectral_radius_bound(phi).ln() / period, 0.0);
        };
        let ev = schur.complex_eigenvalues();
        ev.iter().copied().max_by(|a, b| a.norm().total_cmp(&b.norm())).map_or(nan, |z| z.ln() / period)
    }
}

/// The feedback a configuration runs over its gain table, as the certificates see it (the
/// paper's per-axis gains on the full state, or the coupled design's): for analyses and
/// reports built on the certificate's loops.
pub struct TableFeedback {
    model: ModelParameters,
    paper: GainSchedule,
    coupled: Option<CoupledSchedule>,
}

impl TableFeedback {
    /// The configuration's gain tables (the coupled one only with `design = coupled`).
    pub fn of(c: &Config) -> Option<TableFeedback> {
        let paper = GainSchedule::design(&c.model, c.rope, c.mass, &c.y, &c.b).ok()?;
        let coupled = match c.scheme {
            Scheme::Coupled => {
                let stiff = CoupledSchedule::design(&c.model, c.rope, c.mass, &c.coupled).ok()?;
                Some(match &c.sliding {
                    Some(sliding) => stiff.with_sliding(&c.model, &c.coupled, sliding).ok()?,
                    None => stiff,
                })
            }
            Scheme::Paper => None,
        };
        Some(TableFeedback { model: c.model, paper, coupled })
    }

    /// With `sliding_gains`: the feedback with both drives sliding (None without).
    pub fn sliding_at(&self, op: &OperatingPoint) -> Option<FullFeedback> {
        let g = self.coupled.as_ref()?.sliding_gains(op)?;
        Some(FullFeedback { k: g.k, k_i: g.k_i })
    }

    /// The feedback at an operating point, interpolated as at run time.
    pub fn at(&self, op: &OperatingPoint) -> FullFeedback {
        match &self.coupled {
            Some(s) => {
                let g = s.gains(op);
                FullFeedback { k: g.k, k_i: g.k_i }
            }
            None => {
                let g = self.paper.gains(op);
                paper_feedback(&self.model, op, &g.k_y, &g.k_b)
            }
        }
    }
}

/// A named change of the default parameter values.
pub type Variant = (&'static str, fn(&mut fmu::Values));

/// The defaults and one configuration of each loop structure the certificates know (both
/// designs, the paper's observer, the integrators, the load-moment observer, observers
/// off): what a change of the certificates' numerics is checked against.
pub fn structure_variants() -> [Variant; 8] {
    use crate::interfaces::variables::*;
    [
        ("defaults", |_| {}),
        ("paper", |v| v.set_enumeration(DESIGN, 0)),
        ("paper as published", |v| {
            v.set_enumeration(DESIGN, 0);
            v.set_boolean(FRICTION_AWARE_OBSERVER, false);
            v.set_boolean(EXACT_STATIC_FEEDFORWARD, false);
        }),
        ("coupled without integrators", |v| v.set_boolean(INTEGRAL_ACTION, false)),
        ("coupled with both integrators", |v| v.set_boolean(INTEGRAL_Y_L, true)),
        ("coupled, load-moment observer", |v| v.set_boolean(LOAD_MOMENT_OBSERVER, true)),
        ("paper, load-moment observer", |v| {
            v.set_enumeration(DESIGN, 0);
            v.set_boolean(LOAD_MOMENT_OBSERVER, true);
        }),
        ("observers off", |v| v.set_boolean(OBSERVER, false)),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::rightmost_pole;
    use fmu::Values;

    fn config(scheme: Scheme, integral: bool) -> Config {
        let mut v = Values::from_start(crate::interfaces::variables::VARIABLES);
        v.set_enumeration(crate::interfaces::variables::DESIGN, scheme as i32);
        v.set_boolean(crate::interfaces::variables::INTEGRAL_ACTION, integral);
        Config::from_values(&v).unwrap()
    }

    const OP: OperatingPoint = OperatingPoint { l_R0: 4.85, m_L: 930.0 };

    /// Every loop the certificates check (the 9 plants and the 6 friction slope sets at
    /// every grid point and cell centre), for the default configuration and variants of
    /// each structure: the fixed-size loop matrix agrees with the reference computation
    /// (the first implementation) to 1e-12 relative, and its worst pole with nalgebra's
    /// Schur decomposition of the balanced reference matrix to 1e-7. Against the reference's
    /// own pole (Schur of the unbalanced matrix, off by up to 1e-4 where a pole is ill-conditioned):
    /// the same verdict.
    #[test]
    fn the_fixed_size_loops_and_poles_agree_with_the_reference_computation() {
        use crate::interfaces::variables::*;
        let variants = structure_variants();
        let (mut worst_matrix, mut worst_pole_error, mut stalled) = (0.0f64, 0.0f64, 0);
        let mut unbalanced_error = 0.0f64;
        let mut unbalanced_at = String::new();
        let balanced_schur = |m: &DMatrix<f64>, period: f64| {
            let mut sq = Square::zeros(m.nrows());
            for i in 0..m.nrows() {
                for j in 0..m.ncols() {
                    sq.a[i][j] = m[(i, j)];
                }
            }
            eigen::balance(&mut sq);
            let b = DMatrix::from_fn(sq.n, sq.n, |i, j| sq.a[i][j]);
            let ev = nalgebra::linalg::Schur::try_new(b, f64::EPSILON, 1_000)?.complex_eigenvalues();
            let z = ev.iter().copied().max_by(|a, b| a.norm().total_cmp(&b.norm()))?;
            Some(z.ln() / period)
        };
        for (name, set) in variants {
            let mut v = Values::from_start(VARIABLES);
            set(&mut v);
            let c = Config::from_values(&v).unwrap();
            let p = &c.model;
            let table = TableFeedback::of(&c).unwrap();
            let feedback = |op: &OperatingPoint| table.at(op);
            let base = structure(&c);
            let creep = c.creep_slopes();
            let model_slope = if c.friction_aware_observer { creep } else { [0.0; 2] };
            let k = c.certificate_friction;
            for (op, _) in points(&c.rope, &c.mass) {
                let fb = feedback(&op);
                let mut loops = Vec::new();
                for fm in [0.0, -1.0, 1.0] {
                    for fl in [0.0, -1.0, 1.0] {
                        let plant = OperatingPoint {
                            l_R0: op.l_R0 * (1.0 + fl * c.robust.rope),
                            m_L: op.m_L * (1.0 + fm * c.robust.mass),
                        };
                        loops.push((plant, base));
                    }
                }
                for slope in [[k * creep[0], creep[1]], [creep[0], k * creep[1]], [k * creep[0], k * creep[1]]] {
                    loops.push((op, LoopStructure { plant_slope: slope, model_slope, ..base }));
                }
                for (plant, s) in loops {
                    let ours = closed_loop(p, &op, &plant, &fb, &s).unwrap();
                    let theirs = reference::closed_loop(p, &op, &plant, &fb, &s).unwrap();
                    let e = (&ours - &theirs).amax() / theirs.amax();
                    worst_matrix = worst_matrix.max(e);
                    assert!(e < 1e-12, "{name}, {op:?}, {plant:?}: {e:e}");
                    let (a, b) = (worst_pole(&ours, s.period), reference::worst_pole(&theirs, s.period));
                    if nalgebra::linalg::Schur::try_new(theirs.clone(), f64::EPSILON, 1_000).is_none() {
                        // The reference's Schur iteration stalled and it reports the bound ‖Φᵏ‖^{1/k}.
                        stalled += 1;
                        assert!(a.re <= b.re + 1e-9, "{name}, {op:?}, {plant:?}: {a} vs bound {b}");
                        continue;
                    }
                    // The same verdict as the reference (margin 0).
                    assert_eq!(a.re < 0.0, b.re < 0.0, "{name}, {op:?}, {plant:?}, {s:?}: {a} vs {b}");
                    let e = (a - b).norm() / b.norm();
                    if e > unbalanced_error {
                        unbalanced_at = format!(
                            "{name}, controller {op:?}, plant {plant:?}, slopes {:?}: {a} vs the reference's {b}",
                            s.plant_slope
                        );
                    }
                    unbalanced_error = unbalanced_error.max(e);
                    let Some(b) = balanced_schur(&theirs, s.period) else { continue };
                    let e = (a - b).norm() / b.norm();
                    worst_pole_error = worst_pole_error.max(e);
                    assert!(e < 1e-7, "{name}, {op:?}, {plant:?}, {s:?}: {a} vs {b}");
                }
            }
        }
        eprintln!(
            "largest relative differences: loop matrix {worst_matrix:e}, worst pole {worst_pole_error:e} (balanced Schur), {unbalanced_error:e} (the reference's pole, at {unbalanced_at}); reference stalled on {stalled} loops"
        );
    }

    #[test]
    fn the_rest_loop_check_refuses_the_soft_weights_that_hunt_and_the_papers_observer() {
        use crate::interfaces::variables::*;
        let configured = |v: &fmu::Values| crate::CraneController::configured(v, None).map(|_| ()).map_err(|e| e.0);
        let mut v = fmu::Values::from_start(VARIABLES);
        assert_eq!(configured(&v), Ok(()), "the defaults");
        // The trolley velocity and y_L weighted softly (the first coupled defaults): a plant
        // friction 1.5 x the model's hunts at rest (measured: 0.7 mm, 3.2 s).
        v.set_real(BRYSON_C_V_T, 0.1);
        v.set_real(BRYSON_C_Y_L, 0.01);
        let err = configured(&v).unwrap_err();
        for part in ["hunts", "sigma_T", "bryson_c_v_T", "certificate_friction", "pole"] {
            assert!(err.contains(part), "{part}: {err}");
        }
        v.set_real(CERTIFICATE_FRICTION, 0.0);
        assert_eq!(configured(&v), Ok(()));
        // The paper's scheme: its observer takes all friction as a disturbance and hunts.
        let mut v = fmu::Values::from_start(VARIABLES);
        v.set_enumeration(DESIGN, 0);
        v.set_boolean(FRICTION_AWARE_OBSERVER, false);
        v.set_boolean(EXACT_STATIC_FEEDFORWARD, false);
        let err = configured(&v).unwrap_err();
        assert!(err.contains("design = paper") && err.contains("hunts"), "{err}");
        v.set_real(CERTIFICATE_FRICTION, 0.0);
        assert_eq!(configured(&v), Ok(()));
    }

    #[test]
    fn the_paper_gains_on_the_full_state_are_the_full_closed_loop_of_the_design_module() {
        let c = config(Scheme::Paper, false);
        let schedule = GainSchedule::design(&c.model, c.rope, c.mass, &c.y, &c.b).unwrap();
        let g = schedule.gains(&OP);
        let fb = paper_feedback(&c.model, &OP, &g.k_y, &g.k_b);
        let (a, b) = c.model.full_state_space(&OP).unwrap();
        let expected = c.model.full_closed_loop(&OP, &g.k_y, &g.k_b).unwrap();
        assert!((a - b * fb.k - expected).amax() < 1e-9);
    }

    #[test]
    fn without_observers_the_sampled_loop_has_the_continuous_poles_for_a_short_period() {
        let c = config(Scheme::Paper, false);
        let schedule = GainSchedule::design(&c.model, c.rope, c.mass, &c.y, &c.b).unwrap();
        let g = schedule.gains(&OP);
        let fb = paper_feedback(&c.model, &OP, &g.k_y, &g.k_b);
        let continuous = rightmost_pole(&c.model.full_closed_loop(&OP, &g.k_y, &g.k_b).unwrap());
        let s = LoopStructure {
            observer: false,
            alpha_0: 5.0,
            period: 1e-5,
            integral: [false; 2],
            load_moment_observer: false,
            plant_slope: [0.0; 2],
            model_slope: [0.0; 2],
            delay: 0,
            estimator: None,
        };
        let phi = closed_loop(&c.model, &OP, &OP, &fb, &s).unwrap();
        // The observers' own poles at −α0 = −5 rad/s are left of the slowest loop pole.
        let sampled = worst_pole(&phi, s.period);
        assert!((sampled.re - continuous.re).abs() < 1e-3 * continuous.re.abs(), "{sampled} vs {continuous}");
    }

    #[test]
    fn the_probed_observer_is_the_observer() {
        // The linear map reproduces an update and an estimate at an arbitrary point.
        let c = config(Scheme::Paper, false);
        let model = c.model.b_reduced(930.0);
        let decay = (-c.alpha_0 * c.period).exp();
        let map = probe_observer(&model, c.alpha_0, decay).unwrap();
        let (rho, x, u) = (12.5, [0.01, -0.02, 0.3, 0.04], 321.0);
        let m = AxisMeasurement {
            model,
            q: Vector2::new(x[0], x[1]),
            qd: Vector2::new(x[2], x[3]),
            coupling: Vector2::zeros(),
        };
        let gains = observer::Gains::of(&model, c.alpha_0).unwrap();
        let mut o = Observer { rho };
        let est = o.estimate(&m, &gains);
        o.update(&m, &gains, u, c.alpha_0, decay);
        let lin_rho = map.a * rho + (0..4).map(|i| map.f[i] * x[i]).sum::<f64>() + map.f[4] * u;
        let lin_est = map.e_rho * rho + (0..4).map(|i| map.e[i] * x[i]).sum::<f64>();
        assert!((lin_rho - o.rho).abs() < 1e-9 * o.rho.abs().max(1.0), "{lin_rho} {}", o.rho);
        assert!((lin_est - est).abs() < 1e-9 * est.abs().max(1.0));
    }

    #[test]
    fn both_default_designs_hold_for_the_default_load_data_errors() {
        for (scheme, integral) in [(Scheme::Paper, false), (Scheme::Coupled, false), (Scheme::Coupled, true)] {
            let c = config(scheme, integral);
            let v = {
                let mut v = Values::from_start(crate::interfaces::variables::VARIABLES);
                v.set_enumeration(crate::interfaces::variables::DESIGN, scheme as i32);
                v.set_boolean(crate::interfaces::variables::INTEGRAL_ACTION, integral);
                v
            };
            let ctl = crate::CraneController::configured(&v, None).unwrap();
            assert!(ctl.config().is_some());
            let outcome = match scheme {
                Scheme::Paper => {
                    let schedule = GainSchedule::design(&c.model, c.rope, c.mass, &c.y, &c.b).unwrap();
                    let fb = |op: &OperatingPoint| {
                        let g = schedule.gains(op);
                        paper_feedback(&c.model, op, &g.k_y, &g.k_b)
                    };
                    certify(&c.model, &c.rope, &c.mass, &fb, &structure(&c), &c.robust, 0.0)
                }
                Scheme::Coupled => {
                    let schedule = CoupledSchedule::design(&c.model, c.rope, c.mass, &c.coupled).unwrap();
                    let fb = |op: &OperatingPoint| {
                        let g = schedule.gains(op);
                        FullFeedback { k: g.k, k_i: g.k_i }
                    };
                    certify(&c.model, &c.rope, &c.mass, &fb, &structure(&c), &c.robust, 0.0)
                }
            };
            let Outcome::Certified { worst, checked } = outcome else { panic!("{scheme:?} {integral}: {outcome:?}") };
            assert_eq!(checked, (7 * 9 + 6 * 8) * 9);
            eprintln!("{scheme:?} integral {integral}: {}", worst.describe());
            assert!(worst.pole.re < -0.3, "{}", worst.describe());
        }
    }

    fn sorted_spectrum(m: &DMatrix<f64>) -> Vec<Complex<f64>> {
        let mut m = m.clone();
        nalgebra::linalg::balancing::balance_parlett_reinsch(&mut m);
        let mut ev: Vec<_> = nalgebra::linalg::Schur::new(m).complex_eigenvalues().iter().copied().collect();
        ev.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
        ev
    }

    /// On the exact model without friction the loop with the Kalman filter separates: its
    /// eigenvalues are the loop's with measured states, the filter's error map (I − L C) Φ_e
    /// and two zeros (the stored force w, a function of the rest). Every controller state
    /// (observers, the φ_L integrator) is in the loop, so a wrong substitution of the
    /// estimate for the measurement, or a period's slip in the filter's timing, breaks it.
    #[test]
    fn the_loop_with_the_estimator_has_the_separated_poles_on_the_exact_model() {
        let mut v = Values::from_start(crate::interfaces::variables::VARIABLES);
        v.set_enumeration(crate::interfaces::variables::VELOCITY_SOURCE, 1);
        let c = Config::from_values(&v).unwrap();
        let schedule = CoupledSchedule::design(&c.model, c.rope, c.mass, &c.coupled).unwrap();
        let g = schedule.gains(&OP);
        let fb = FullFeedback { k: g.k, k_i: g.k_i };
        let s = structure(&c);
        let estimated = estimated_closed_loop(&c.model, &OP, &OP, &fb, &s, [1.0; 4]).unwrap();
        let measured = closed_loop(&c.model, &OP, &OP, &fb, &LoopStructure { estimator: None, ..s }).unwrap();
        let filter = EstimatorModel::new(&c.model, &OP, c.period, &c.estimator).unwrap();
        let mut lc = SMatrix::<f64, 12, 12>::zeros();
        lc.fixed_view_mut::<12, 4>(0, 0).copy_from(&filter.gain);
        let error_map = (SMatrix::<f64, 12, 12>::identity() - lc) * filter.phi;
        let n0 = measured.nrows();
        assert_eq!(estimated.nrows(), n0 + 14);
        let mut expected = DMatrix::<f64>::zeros(n0 + 14, n0 + 14);
        expected.view_mut((0, 0), (n0, n0)).copy_from(&measured);
        expected.view_mut((n0, n0), (12, 12)).copy_from(&error_map);
        let (got, want) = (sorted_spectrum(&estimated), sorted_spectrum(&expected));
        let worst = got.iter().zip(&want).map(|(a, b)| (a - b).norm()).fold(0.0, f64::max);
        assert!(worst < 1e-6, "spectra differ by {worst:e}");
        // Off the exact model it does not separate: at rest with the carriage held by 1.5 ×
        // the model's creep slope (400 kg, 2 m) the loop with measured velocities holds and
        // the one with the filter's does not.
        let light = OperatingPoint { l_R0: 2.0, m_L: 400.0 };
        let g = schedule.gains(&light);
        let fb = FullFeedback { k: g.k, k_i: g.k_i };
        let creep = c.creep_slopes();
        let rest = LoopStructure { plant_slope: [creep[0], 1.5 * creep[1]], model_slope: creep, ..s };
        let with_filter =
            worst_pole(&estimated_closed_loop(&c.model, &light, &light, &fb, &rest, [1.0; 4]).unwrap(), c.period);
        let measured = worst_pole(
            &closed_loop(&c.model, &light, &light, &fb, &LoopStructure { estimator: None, ..rest }).unwrap(),
            c.period,
        );
        assert!(measured.re < 0.0 && with_filter.re > 0.0, "measured {measured}, estimated {with_filter}");
    }

    /// Why the rope's moment drift is small: a fast one lets the filter read a trolley count
    /// against a rope-angle count as a moment on the rope, and the loop then tolerates little
    /// error in the trolley encoder (a quantiser's describing function is 0.80–0.96 over 1.5–4.5
    /// counts, where the hold hunted). With the default (0.03 N·m) a trolley reading 12 % low
    /// leaves the loop stable at 930 kg, 4.85 m; with the load's drift (1 N·m) on the rope too
    /// it does not.
    #[test]
    fn a_slow_rope_moment_drift_lets_the_loop_tolerate_the_trolley_encoders_error() {
        let mut v = Values::from_start(crate::interfaces::variables::VARIABLES);
        v.set_enumeration(crate::interfaces::variables::VELOCITY_SOURCE, 1);
        let mut worst_with_trolley_reading_low = |rope_drift: f64| {
            v.set_real(crate::interfaces::variables::ESTIMATOR_ROPE_MOMENT_DRIFT, rope_drift);
            let c = Config::from_values(&v).unwrap();
            let schedule = CoupledSchedule::design(&c.model, c.rope, c.mass, &c.coupled).unwrap();
            let g = schedule.gains(&OP);
            let fb = FullFeedback { k: g.k, k_i: g.k_i };
            let s = structure(&c);
            let exact = worst_pole(&estimated_closed_loop(&c.model, &OP, &OP, &fb, &s, [1.0; 4]).unwrap(), c.period);
            let low = worst_pole(
                &estimated_closed_loop(&c.model, &OP, &OP, &fb, &s, [0.88, 1.0, 1.0, 1.0]).unwrap(),
                c.period,
            );
            (exact, low)
        };
        let default =
            Values::from_start(crate::interfaces::variables::VARIABLES).real(crate::interfaces::variables::ESTIMATOR_ROPE_MOMENT_DRIFT);
        let (exact, low) = worst_with_trolley_reading_low(default);
        assert!(exact.re < 0.0 && low.re < 0.0, "rope drift {default}: exact {exact}, reading low {low}");
        let (exact, low) = worst_with_trolley_reading_low(1.0);
        assert!(exact.re < 0.0 && low.re > 0.0, "rope drift 1: exact {exact}, reading low {low}");
    }

    /// The certificates run the loop with the estimator: with the default weights it holds
    /// the model's friction at rest but not 1.5 × (where the co-simulation of fig8-encoders'
    /// mismatch plant hunts), so the default `certificate_friction` refuses it, naming the
    /// estimator; 1.2 × passes.
    #[test]
    fn the_rest_loop_check_covers_the_estimator_and_refuses_what_it_cannot_hold() {
        let mut v = Values::from_start(crate::interfaces::variables::VARIABLES);
        v.set_enumeration(crate::interfaces::variables::VELOCITY_SOURCE, 1);
        let Err(err) = crate::CraneController::configured(&v, None) else { panic!("accepted at 1.5 x") };
        let err = err.0;
        assert!(err.contains("the loop at rest hunts") && err.contains("velocity_source = estimated"), "{err}");
        v.set_real(crate::interfaces::variables::CERTIFICATE_FRICTION, 1.2);
        assert!(crate::CraneController::configured(&v, None).is_ok());
        // With measured velocities the same weights hold 1.5 ×.
        v.set_enumeration(crate::interfaces::variables::VELOCITY_SOURCE, 0);
        v.set_real(crate::interfaces::variables::CERTIFICATE_FRICTION, 1.5);
        assert!(crate::CraneController::configured(&v, None).is_ok());
    }

    /// sliding_gains (on by default): the sliding table is designed and certified in every
    /// regime of the blend at initialisation; the paper's design has no second table, nor
    /// does the loop on estimated velocities (the stiff table alone runs there).
    #[test]
    fn the_sliding_table_is_certified_in_each_regime_and_needs_the_coupled_design() {
        let mut v = Values::from_start(crate::interfaces::variables::VARIABLES);
        v.set_boolean(crate::interfaces::variables::SLIDING_GAINS, true);
        let log = std::cell::RefCell::new(Vec::<String>::new());
        let c = Config::from_values(&v).unwrap();
        let schedule = design_coupled(&c, Some(&|m: &str| log.borrow_mut().push(m.to_string()))).unwrap();
        assert!(schedule.sliding_gains(&OP).is_some());
        assert!(
            log.borrow().iter().any(|m| m.contains("sliding_gains: the sliding table certified")),
            "{:?}",
            log.borrow()
        );
        // Softer where it slides: smaller velocity gains on both drives.
        let (stiff, soft) = (schedule.gains(&OP), schedule.sliding_gains(&OP).unwrap());
        assert!(soft.k[(0, 4)].abs() < stiff.k[(0, 4)].abs() && soft.k[(1, 6)].abs() < stiff.k[(1, 6)].abs());
        v.set_enumeration(crate::interfaces::variables::DESIGN, 0);
        assert!(Config::from_values(&v).unwrap().sliding.is_none(), "the paper's design has one table");
        v.set_enumeration(crate::interfaces::variables::DESIGN, 1);
        v.set_enumeration(crate::interfaces::variables::VELOCITY_SOURCE, 1);
        assert!(Config::from_values(&v).unwrap().sliding.is_none(), "the estimate's speed does not switch tables");
    }
}
