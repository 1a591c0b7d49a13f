//! The coupled gains over the (l_R0, m_L) table, with the sliding table of `sliding_gains`,
//! interpolated bilinearly at run time like the paper's tables.

use crate::config::{CoupledTuning, Grid, Sliding};
use crate::design::coupled::care::CareFailure;
use crate::design::coupled::lqr::{lqr_for, CoupledGains};
use crate::model::{ModelParameters, OperatingPoint};

/// The coupled gains over the (l_R0, m_L) table.
#[derive(Clone, Debug)]
pub struct CoupledSchedule {
    pub rope: Grid,
    pub mass: Grid,
    /// Rope-major.
    pub(super) table: Vec<CoupledGains>,
    /// The sliding table of `sliding_gains`, on the same grid (empty without).
    sliding: Vec<CoupledGains>,
    /// The period the tables are designed for (`feedback_design`: the sampled plant's
    /// LQR), None: designed in continuous time.
    pub sampled: Option<f64>,
}

/// An operating point of the table where the coupled LQR has no solution.
#[derive(Clone, Debug, PartialEq)]
pub struct ScheduleFailure {
    pub op: OperatingPoint,
    pub failure: CareFailure,
}

impl CoupledSchedule {
    pub fn design(
        p: &ModelParameters,
        rope: Grid,
        mass: Grid,
        t: &CoupledTuning,
    ) -> Result<CoupledSchedule, ScheduleFailure> {
        Self::design_for(p, rope, mass, t, None)
    }

    /// [`Self::design`] in continuous time (`sampled` None) or for the plant sampled at the
    /// period `sampled`.
    pub fn design_for(
        p: &ModelParameters,
        rope: Grid,
        mass: Grid,
        t: &CoupledTuning,
        sampled: Option<f64>,
    ) -> Result<CoupledSchedule, ScheduleFailure> {
        Self::design_with(p, rope, mass, sampled, |_| *t)
    }

    /// The table with the tuning `t(op)` at each of its points.
    fn design_with(
        p: &ModelParameters,
        rope: Grid,
        mass: Grid,
        sampled: Option<f64>,
        t: impl Fn(&OperatingPoint) -> CoupledTuning + Sync,
    ) -> Result<CoupledSchedule, ScheduleFailure> {
        let mut ops = Vec::with_capacity(rope.points * mass.points);
        for i in 0..rope.points {
            for j in 0..mass.points {
                ops.push(OperatingPoint { l_R0: rope.value(i), m_L: mass.value(j) });
            }
        }
        let solved = crate::design::parallel::map(&ops, |op| lqr_for(p, op, &t(op), sampled));
        let mut table = Vec::with_capacity(ops.len());
        for (op, gains) in ops.into_iter().zip(solved) {
            table.push(gains.map_err(|failure| ScheduleFailure { op, failure })?);
        }
        Ok(CoupledSchedule { rope, mass, table, sliding: Vec::new(), sampled })
    }

    /// With the sliding table of `sliding`: the same design with its force maxima (at each
    /// point's load mass) and y_L weight.
    pub fn with_sliding(
        self,
        p: &ModelParameters,
        t: &CoupledTuning,
        sliding: &Sliding,
    ) -> Result<Self, ScheduleFailure> {
        let mut position = t.position;
        position[0] = sliding.y_l;
        let soft = CoupledSchedule::design_with(p, self.rope, self.mass, self.sampled, |op| CoupledTuning {
            force: sliding.force_at(op.m_L),
            position,
            ..*t
        })?;
        Ok(CoupledSchedule { sliding: soft.table, ..self })
    }

    /// Bilinear in (l_R0, m_L), clamped to the table like the paper's gains; no allocation.
    pub fn gains(&self, op: &OperatingPoint) -> CoupledGains {
        Self::interpolate(&self.table, &self.rope, &self.mass, op)
    }

    /// The sliding table's gains at `op` (None without `sliding_gains`).
    pub fn sliding_gains(&self, op: &OperatingPoint) -> Option<CoupledGains> {
        (!self.sliding.is_empty()).then(|| Self::interpolate(&self.sliding, &self.rope, &self.mass, op))
    }

    fn interpolate(table: &[CoupledGains], rope: &Grid, mass: &Grid, op: &OperatingPoint) -> CoupledGains {
        let (i, fl, _) = rope.locate(op.l_R0);
        let (j, fm, _) = mass.locate(op.m_L);
        let (j1, i1) = ((j + 1).min(mass.points - 1), (i + 1).min(rope.points - 1));
        let at = |i: usize, j: usize| &table[i * mass.points + j];
        // As the paper's table: (a (1−fm) + b fm)(1−fl) + (c (1−fm) + d fm) fl.
        let k = (at(i, j).k * (1.0 - fm) + at(i, j1).k * fm) * (1.0 - fl)
            + (at(i1, j).k * (1.0 - fm) + at(i1, j1).k * fm) * fl;
        let k_i = (at(i, j).k_i * (1.0 - fm) + at(i, j1).k_i * fm) * (1.0 - fl)
            + (at(i1, j).k_i * (1.0 - fm) + at(i1, j1).k_i * fm) * fl;
        CoupledGains { k, k_i }
    }
}
