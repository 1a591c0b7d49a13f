//! The certificate over a gain table: every grid point and cell centre with the feedback
//! interpolated as at run time, against the 3 × 3 plants of the load-data errors.

use nalgebra::Complex;

use crate::config::{Grid, Robustness};
use crate::design::certificate::loops::*;
use crate::design::certificate::poles::*;
use crate::design::certificate::probe::*;
use crate::design::certificate::sampled::*;
use crate::design::parallel;
use crate::model::{ModelParameters, OperatingPoint};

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

/// The feedback at each operating point, as a certificate checks it.
pub type Feedback<'a> = &'a (dyn Fn(&OperatingPoint) -> FullFeedback + Sync);

/// Checks every point of `rope` × `mass` (grid points and cell centres) with the feedback
/// `feedback(op)` interpolated as at run time, against the 3 × 3 plants of `robust`.
pub fn certify(
    p: &ModelParameters,
    rope: &Grid,
    mass: &Grid,
    feedback: Feedback,
    s: &LoopStructure,
    robust: &Robustness,
    margin: f64,
) -> Outcome {
    let [outcome] = certify_each(p, rope, mass, [feedback], s, robust, margin);
    outcome
}

/// [`certify`] for several feedbacks on the same loop structure, each with its own outcome
/// (that of [`certify`] alone): the points' observers are probed and the 3 × 3 plants
/// discretised once for all of them.
pub fn certify_each<const N: usize>(
    p: &ModelParameters,
    rope: &Grid,
    mass: &Grid,
    feedbacks: [Feedback; N],
    s: &LoopStructure,
    robust: &Robustness,
    margin: f64,
) -> [Outcome; N] {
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
        let probed = probe(p, op, s);
        let plants = plants(op);
        // A plant that repeats an earlier one (a zero load-data error) is not discretised
        // again: its loops take the poles already found.
        let sampled: [Option<Option<SampledPlant>>; 9] = std::array::from_fn(|k| {
            let repeated = plants[..k]
                .iter()
                .any(|q| q.l_R0.to_bits() == plants[k].l_R0.to_bits() && q.m_L.to_bits() == plants[k].m_L.to_bits());
            (!repeated && probed.as_ref().is_some_and(|d| d.estimator.is_none()))
                .then(|| sampled_plant(p, &plants[k], s))
        });
        feedbacks.map(|feedback| {
            let fb = feedback(op);
            let mut seen = Vec::with_capacity(9);
            std::array::from_fn::<_, 9, _>(|k| {
                checked_pole_on(p, probed.as_ref(), &plants[k], sampled[k].as_ref(), &fb, s, &mut seen)
            })
        })
    });
    std::array::from_fn(|f| {
        let mut worst: Option<Finding> = None;
        let mut checked = 0;
        for ((op, interpolated), poles) in points.iter().zip(&poles) {
            for (plant, pole) in plants(op).into_iter().zip(poles[f]) {
                let finding = Finding { controller: *op, plant, interpolated: *interpolated, pole };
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
    })
}
