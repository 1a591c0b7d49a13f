//! The plant as an FMI 2.0 Model Exchange model: the FMI layer's [`ContinuousModel`] over
//! the continuous-time view ([`crate::continuous`]), on the same struct and variables as
//! the Co-Simulation model.

use fmu::{Context, ContinuousModel, ModelError, StateError, StateReader, StateWriter, Values};

use crate::continuous::{Mode, NOMINALS, STATES};
use crate::dynamics::{Contacts, Crane, CraneState, DriveForces, Vec4, B_C, Y_T};
use crate::variables::*;
use crate::CranePlant;

impl CranePlant {
    fn drive_forces(&self, values: &Values) -> DriveForces {
        let p = &self.crane.p;
        DriveForces { trolley: p.k_GT * values.real(TAU_MT), carriage: p.k_GC * values.real(TAU_MC) }
    }

    fn not_finite(&self, values: &Values) -> ModelError {
        let x = self.x.state();
        ModelError::new(format!(
            "the mass matrix is singular or the motion not finite (q = {:?}, dq/dt = {:?}); inputs tau_MT = {}, tau_MC = {}",
            x.q.as_slice(),
            x.qd.as_slice(),
            values.real(TAU_MT),
            values.real(TAU_MC)
        ))
    }
}

impl ContinuousModel for CranePlant {
    fn initialize_continuous(&mut self, values: &mut Values, _ctx: &Context) -> Result<(), ModelError> {
        if self.hoist.is_some() {
            return Err(ModelError::new(
                "hoist = true runs in Co-Simulation only: Model Exchange has the fixed-rope model's 8 continuous states, \
                 not the hoisting crane's 10 (use Co-Simulation, or hoist = false)",
            ));
        }
        if values.enumeration(VELOCITY_OUTPUT) != crate::velocity_output::Mode::Exact as i32 {
            return Err(ModelError::new(
                "velocity_output = differenced or noisy is defined by communication steps, which Model Exchange does not \
                 have: use velocity_output = exact (or Co-Simulation)",
            ));
        }
        // The stops hold nothing yet: the first event iteration decides.
        self.mode = Mode { held: [None, None], flagged: [self.contacts.trolley, self.contacts.carriage] };
        Ok(())
    }

    fn continuous_states(&self, x: &mut [f64]) {
        let s = self.x.state();
        for (out, v) in x.iter_mut().zip(s.q.iter().chain(s.qd.iter())) {
            *out = *v;
        }
    }

    fn set_continuous_states(&mut self, x: &[f64]) {
        let mut s = CraneState { q: Vec4::zeros(), qd: Vec4::zeros() };
        for (i, v) in x.iter().enumerate().take(STATES) {
            if i < 4 {
                s.q[i] = *v;
            } else {
                s.qd[i - 4] = *v;
            }
        }
        // A held drive stays on its stop, whatever rounding the integrator adds.
        self.x = self.crane.evaluated(self.view.pinned(&s, &self.mode));
    }

    fn nominals(&self, nominals: &mut [f64]) {
        nominals.copy_from_slice(&NOMINALS[..nominals.len().min(STATES)]);
    }

    fn derivatives(&self, values: &Values, dx: &mut [f64]) -> Result<(), ModelError> {
        let d = self
            .view
            .derivatives(self.x.state(), &self.mode, &self.drive_forces(values))
            .ok_or_else(|| self.not_finite(values))?;
        dx.copy_from_slice(&d[..dx.len().min(STATES)]);
        Ok(())
    }

    fn event_indicators(&self, values: &Values, z: &mut [f64]) -> Result<(), ModelError> {
        let e = self
            .view
            .event_indicators(self.x.state(), &self.mode, &self.drive_forces(values))
            .ok_or_else(|| self.not_finite(values))?;
        z.copy_from_slice(&e[..z.len().min(e.len())]);
        Ok(())
    }

    fn event_update(&mut self, values: &mut Values, ctx: &Context) -> Result<bool, ModelError> {
        if values.real(M_L) != self.crane.p.m_L {
            return Err(ModelError::new(format!(
                "m_L changed to {} kg: the fixed-rope plant keeps its load (m_L = {} kg); loads are picked up and set \
                 down with hoist = true, in Co-Simulation",
                values.real(M_L),
                self.crane.p.m_L
            )));
        }
        let mut x = *self.x.state();
        let mut mode = self.mode;
        let outcome =
            self.view.event(&mut x, &mut mode, &self.drive_forces(values)).ok_or_else(|| self.not_finite(values))?;
        for (change, what) in outcome.flag_change.iter().zip(["trolley", "carriage"]) {
            if *change > 0 {
                ctx.warn(&format!("the {what} reached its end stop at t = {:.6} s", ctx.time));
            } else if *change < 0 && ctx.enabled("logEndStops") {
                ctx.info("logEndStops", &format!("the {what} left its end stop at t = {:.6} s", ctx.time));
            }
        }
        self.x = self.crane.evaluated(x);
        self.mode = mode;
        self.contacts = Contacts { trolley: mode.flagged[0], carriage: mode.flagged[1] };
        Ok(outcome.state_changed)
    }
}

/// The held stops as −1, 0, +1 per drive, then the flags.
pub(crate) fn save_mode(mode: &Mode, w: &mut StateWriter) {
    for h in mode.held {
        w.f64(h.unwrap_or(0.0));
    }
    for f in mode.flagged {
        w.bool(f);
    }
}

pub(crate) fn load_mode(r: &mut StateReader) -> Result<Mode, StateError> {
    let mut held = [None; 2];
    for h in &mut held {
        *h = match r.f64()? {
            0.0 => None,
            d if d == 1.0 || d == -1.0 => Some(d),
            d => return Err(StateError::Invalid(format!("held end stop {d} is none of -1, 0, 1"))),
        };
    }
    Ok(Mode { held, flagged: [r.bool()?, r.bool()?] })
}

/// A drive held on a stop sits on it at rest.
pub(crate) fn check_mode(crane: &Crane, x: &CraneState, mode: &Mode) -> Result<(), StateError> {
    for (k, (j, travel)) in [(Y_T, crane.trolley_travel), (B_C, crane.carriage_travel)].into_iter().enumerate() {
        if let Some(dir) = mode.held[k] {
            let stop = if dir > 0.0 { travel.max } else { travel.min };
            if x.q[j] != stop || x.qd[j] != 0.0 {
                return Err(StateError::Invalid(format!(
                    "a drive held on its stop at {stop} lies at {} moving at {}",
                    x.q[j], x.qd[j]
                )));
            }
        }
    }
    Ok(())
}
