//! The observers as the linear maps their code implements, probed through
//! [`crate::estimation::observer::Observer::update`] and `estimate` (and the load-moment
//! observer's), once per controller operating point.

use nalgebra::{SMatrix, Vector2, Vector4};

use crate::design::certificate::loops::*;
use crate::design::coupled::output_matrix;
use crate::estimation::load_observer::{LoadModel, LoadObserver};
use crate::estimation::observer::{self, AxisMeasurement, Observer};
use crate::estimation::velocity_estimator::EstimatorModel;
use crate::model::{ModelParameters, OperatingPoint, ReducedModel};

/// One observer as a linear map, probed from its code: ρ⁺ = a ρ + f_q·q + f_qd·q̇ + f_u u,
/// F̂ = e_ρ ρ + e_q·q + e_qd·q̇ (q, q̇ of the axis' two coordinates).
#[derive(Clone, Copy, Debug)]
pub(super) struct ObserverMap {
    pub(super) a: f64,
    pub(super) f: [f64; 5],
    pub(super) e_rho: f64,
    pub(super) e: [f64; 4],
}

pub(super) fn probe_observer(model: &ReducedModel, alpha_0: f64, decay: f64) -> Option<ObserverMap> {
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
pub(super) struct LoadObserverMap {
    pub(super) decay: f64,
    /// 4 × 10: q (4), q̇ (4), u (2).
    pub(super) f: SMatrix<f64, 4, 10>,
    /// 4 × 4 on q̇.
    pub(super) e: SMatrix<f64, 4, 4>,
}

pub(super) fn probe_load_observer(lm: &LoadModel, decay: f64) -> LoadObserverMap {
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

/// The observers of the controller scheduled at one operating point, probed once for all
/// the plants and friction slopes checked there.
pub(super) struct Probed {
    pub(super) maps: [ObserverMap; 2],
    pub(super) load: Option<(LoadModel, LoadObserverMap)>,
    pub(super) output: SMatrix<f64, 2, 8>,
    pub(super) estimator: Option<EstimatorModel>,
}

pub(super) fn probe(p: &ModelParameters, controller: &OperatingPoint, s: &LoopStructure) -> Option<Probed> {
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
