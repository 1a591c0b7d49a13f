//! The feedback a configuration runs over its gain table, as the certificates see it, for
//! analyses and reports built on the certificate's loops.

use crate::config::{Config, FeedbackDesign, Scheme};
use crate::design::certificate::loops::*;
use crate::design::coupled::CoupledSchedule;
use crate::design::schedule::GainSchedule;
use crate::model::{ModelParameters, OperatingPoint};

/// The feedback a configuration runs over its gain table, as the certificates see it (the
/// paper's per-axis gains on the full state, or the coupled design's): for analyses and
/// reports built on the certificate's loops.
pub struct TableFeedback {
    model: ModelParameters,
    paper: GainSchedule,
    coupled: Option<CoupledSchedule>,
}

impl TableFeedback {
    /// The configuration's gain tables (the coupled one only with `design = coupled`),
    /// designed as `feedback_design` says; with `auto` in continuous time or for the sampled
    /// plant as the initialisation chooses (continuous where no design is certified). With
    /// the configured integrators: where `auto` leaves them out, the loop that runs is that
    /// of `integral_action = false` with `feedback_design = discrete`.
    pub fn of(c: &Config) -> Option<TableFeedback> {
        let sampled = match c.feedback_design {
            FeedbackDesign::Continuous => None,
            FeedbackDesign::Discrete => Some(c.period),
            FeedbackDesign::Auto => crate::design::pipeline::Design::reusing(c, None, None).ok().and_then(|d| {
                let s = d.schedule();
                s.coupled.as_ref().map_or(s.sampled, |coupled| coupled.sampled)
            }),
        };
        let paper = GainSchedule::design_for(&c.model, c.rope, c.mass, &c.y, &c.b, sampled).ok()?;
        let coupled = match c.scheme {
            Scheme::Coupled => {
                let stiff = CoupledSchedule::design_for(&c.model, c.rope, c.mass, &c.coupled, sampled).ok()?;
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
