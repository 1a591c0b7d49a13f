//! The certificate's loop and pole as first written (nalgebra's dynamic matrix exponential
//! and Schur decomposition, the observers probed for each loop): the reference the fixed-size
//! computation is compared with.

use nalgebra::{Complex, DMatrix, SMatrix};

use crate::design::certificate::{loops::*, poles::*, probe::*};
use crate::design::coupled::output_matrix;
use crate::estimation::load_observer::{LoadModel, LoadObserver};
use crate::model::{ModelParameters, OperatingPoint};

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
