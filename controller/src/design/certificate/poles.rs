//! The poles of the sampled loops: the dominant eigenvalue as a continuous pole, a rigorous
//! bound where the QR iteration stalls, one computation per distinct loop, and the delay
//! margin.

use nalgebra::{Complex, DMatrix};

use crate::design::certificate::loops::*;
use crate::design::certificate::probe::*;
use crate::design::certificate::sampled::*;
use crate::design::eigen::{self, Square};
use crate::model::{ModelParameters, OperatingPoint};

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

pub(super) fn pole(phi: &Square, period: f64) -> Complex<f64> {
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
pub(super) fn checked_pole(
    p: &ModelParameters,
    probed: Option<&Probed>,
    plant: &OperatingPoint,
    fb: &FullFeedback,
    s: &LoopStructure,
    seen: &mut Vec<([u64; 4], Complex<f64>)>,
) -> Complex<f64> {
    checked_pole_on(p, probed, plant, None, fb, s, seen)
}

/// [`checked_pole`] with the plant's sampled model computed beforehand (`sampled`: None
/// where the plant model is singular), shared by the loops of every feedback on that plant.
pub(super) fn checked_pole_on(
    p: &ModelParameters,
    probed: Option<&Probed>,
    plant: &OperatingPoint,
    sampled: Option<&Option<SampledPlant>>,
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
        Some(probed) => match sampled {
            Some(sampled) => sampled.as_ref().and_then(|sp| loop_parts_of(probed, sp, fb, s)).map(|(phi, _)| phi),
            None => loop_matrix(p, probed, plant, fb, s),
        }
        .map_or(nan, |phi| pole(&phi, s.period)),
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
pub(super) fn spectral_radius_bound(phi: &DMatrix<f64>) -> f64 {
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
