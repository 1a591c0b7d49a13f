//! Gain scheduling (the paper's §4, Fig. 3): LQR gains computed at initialisation on a grid of
//! operating points — the b-axis over m_L, the y-axis over (l_R0, m_L) — and interpolated
//! linearly / bilinearly at run time. Outside the grid the point is clamped to its edge.

use nalgebra::Vector4;

use crate::config::{AxisTuning, Grid, MAX_GRID_POINTS};
use crate::design::coupled::CoupledSchedule;
use crate::design::lqr::{lqr, rightmost_pole, sampled_lqr};
use crate::model::{ModelParameters, OperatingPoint};

#[derive(Clone, Debug)]
pub struct GainSchedule {
    pub rope: Grid,
    pub mass: Grid,
    /// k_b per mass point.
    k_b: Vec<Vector4<f64>>,
    /// k_y per (rope, mass) point, rope-major.
    k_y: Vec<Vector4<f64>>,
    /// The coupled design's gains when `design = coupled` ([`crate::design::coupled`]); the
    /// per-axis tables above then only report the clamping.
    pub coupled: Option<CoupledSchedule>,
    /// The period the per-axis tables are designed for (`feedback_design`: the sampled
    /// plant's LQR), None: designed in continuous time.
    pub sampled: Option<f64>,
}

/// Scheduled gains at one operating point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gains {
    pub k_y: Vector4<f64>,
    pub k_b: Vector4<f64>,
    /// The operating point was outside the grid and was clamped.
    pub clamped: bool,
}

#[derive(Clone, Debug, PartialEq)]
pub enum ScheduleError {
    Design {
        axis: &'static str,
        op: OperatingPoint,
        why: String,
    },
    Unstable {
        op: OperatingPoint,
        pole: nalgebra::Complex<f64>,
        interpolated: bool,
    },
    Grid {
        what: &'static str,
        points: usize,
    },
    /// The coupled design or the whole-loop certificate refused (the message says why).
    Refused(String),
}

impl std::fmt::Display for ScheduleError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Design { axis, op, why } => {
                write!(f, "LQR design of the {axis} failed at m_L = {} kg, l_R0 = {} m: {why}", op.m_L, op.l_R0)
            }
            Self::Refused(why) => f.write_str(why),
            Self::Grid { what, points } => write!(f, "the {what} grid has {points} points; 2 to {MAX_GRID_POINTS} are possible"),
            Self::Unstable { op, pole, interpolated } => write!(
                f,
                "stability certificate failed: the full coupled closed loop at m_L = {:.1} kg, l_R0 = {:.3} m{} has the pole {:.4}{:+.4}i rad/s; \
                 lower the feedback weights (larger bryson_* maxima), mostly of the b-axis and the rope angle",
                op.m_L,
                op.l_R0,
                if *interpolated { " (interpolated gains, cell centre)" } else { "" },
                pole.re,
                pole.im
            ),
        }
    }
}

impl std::error::Error for ScheduleError {}

impl GainSchedule {
    pub fn design(
        p: &ModelParameters,
        rope: Grid,
        mass: Grid,
        y: &AxisTuning,
        b: &AxisTuning,
    ) -> Result<Self, ScheduleError> {
        Self::design_for(p, rope, mass, y, b, None)
    }

    /// [`Self::design`] in continuous time (`sampled` None) or for the axis models sampled
    /// at the period `sampled`.
    pub fn design_for(
        p: &ModelParameters,
        rope: Grid,
        mass: Grid,
        y: &AxisTuning,
        b: &AxisTuning,
        sampled: Option<f64>,
    ) -> Result<Self, ScheduleError> {
        let axis_lqr = |model: &crate::model::AxisModel, t: &AxisTuning| match sampled {
            None => lqr(model, t).map_err(|e| e.to_string()),
            Some(period) => sampled_lqr(model, t, period).map_err(|e| e.why.to_string()),
        };
        let design_err = |axis, op, why: String| ScheduleError::Design { axis, op, why };
        for (what, g) in [("rope length", &rope), ("load mass", &mass)] {
            if !(2..=MAX_GRID_POINTS).contains(&g.points) {
                return Err(ScheduleError::Grid { what, points: g.points });
            }
        }
        let mut k_b = Vec::with_capacity(mass.points);
        for j in 0..mass.points {
            let op = OperatingPoint { l_R0: rope.min, m_L: mass.value(j) };
            let model = p.b_axis(op.m_L).ok_or_else(|| design_err("b-axis", op, "singular mass matrix".into()))?;
            k_b.push(axis_lqr(&model, b).map_err(|e| design_err("b-axis", op, e))?);
        }
        let mut k_y = Vec::with_capacity(rope.points * mass.points);
        for i in 0..rope.points {
            for j in 0..mass.points {
                let op = OperatingPoint { l_R0: rope.value(i), m_L: mass.value(j) };
                let model = p.y_axis(&op).ok_or_else(|| design_err("y-axis", op, "singular mass matrix".into()))?;
                k_y.push(axis_lqr(&model, y).map_err(|e| design_err("y-axis", op, e))?);
            }
        }
        Ok(GainSchedule { rope, mass, k_b, k_y, coupled: None, sampled })
    }

    /// Bilinear in (l_R0, m_L) for k_y, linear in m_L for k_b; no allocation.
    pub fn gains(&self, op: &OperatingPoint) -> Gains {
        let (i, fl, cl) = self.rope.locate(op.l_R0);
        let (j, fm, cm) = self.mass.locate(op.m_L);
        let (j1, i1) = ((j + 1).min(self.mass.points - 1), (i + 1).min(self.rope.points - 1));
        let k_b = self.k_b[j] * (1.0 - fm) + self.k_b[j1] * fm;
        let at = |i: usize, j: usize| self.k_y[i * self.mass.points + j];
        let k_y =
            (at(i, j) * (1.0 - fm) + at(i, j1) * fm) * (1.0 - fl) + (at(i1, j) * (1.0 - fm) + at(i1, j1) * fm) * fl;
        Gains { k_y, k_b, clamped: cl || cm }
    }

    /// The certificate: at every grid point, and at every cell centre with the interpolated
    /// gains used there at run time, the full coupled 8-state closed loop has all poles left
    /// of −margin. Returns the rightmost pole found.
    pub fn certify(&self, p: &ModelParameters, margin: f64) -> Result<nalgebra::Complex<f64>, ScheduleError> {
        let mut worst = nalgebra::Complex::new(f64::NEG_INFINITY, 0.0);
        let mut check = |op: OperatingPoint, interpolated: bool| -> Result<(), ScheduleError> {
            let g = self.gains(&op);
            let closed = p.full_closed_loop(&op, &g.k_y, &g.k_b).ok_or(ScheduleError::Design {
                axis: "full model",
                op,
                why: "singular mass matrix".into(),
            })?;
            let pole = rightmost_pole(&closed);
            if pole.re.is_nan() {
                return Err(ScheduleError::Design {
                    axis: "full model",
                    op,
                    why: "the closed-loop eigenvalues did not converge".into(),
                });
            }
            if pole.re.is_nan() || pole.re >= -margin {
                return Err(ScheduleError::Unstable { op, pole, interpolated });
            }
            if pole.re > worst.re {
                worst = pole;
            }
            Ok(())
        };
        for i in 0..self.rope.points {
            for j in 0..self.mass.points {
                check(OperatingPoint { l_R0: self.rope.value(i), m_L: self.mass.value(j) }, false)?;
            }
        }
        let centre = |g: &Grid, i: usize| if g.points == 1 { g.min } else { 0.5 * (g.value(i) + g.value(i + 1)) };
        for i in 0..self.rope.points.saturating_sub(1).max(1) {
            for j in 0..self.mass.points.saturating_sub(1).max(1) {
                check(OperatingPoint { l_R0: centre(&self.rope, i), m_L: centre(&self.mass, j) }, true)?;
            }
        }
        Ok(worst)
    }
}
