//! The Model Exchange side of an instance (FMI 2.0, chapter 3): time, continuous states,
//! derivatives, event indicators and the event iteration, one method per function. Safe
//! Rust, as `instance`; `fmi2::model_exchange` turns the pointers into slices.

use crate::instance::{Continuous, Core, Instance, Outcome};
use crate::machine::{Function, Interface, MachineState};
use crate::model::{Context, ContinuousModel, ModelError};
use crate::types::{fmi2EventInfo, fmi2False, fmi2True, Status};

/// The hooks of a model with a continuous-time view.
pub(crate) fn continuous<M: ContinuousModel>() -> Continuous<M> {
    Continuous {
        refresh: refresh::<M>,
        initialize: M::initialize_continuous,
        refreshed: (
            crate::derivative_references(M::VARIABLES).min().unwrap_or(u32::MAX),
            crate::derivative_references(M::VARIABLES).max().unwrap_or(0),
        ),
    }
}

/// The derivatives into their variables; for Model Exchange first the outputs at the
/// state last set (a Co-Simulation step has written them already).
fn refresh<M: ContinuousModel>(core: &mut Core<M>, interface: Interface) -> Result<(), ModelError> {
    if interface == Interface::ModelExchange {
        core.model.write_outputs(&mut core.values);
    }
    let mut dx = [0.0; 64];
    let n = number_of_states::<M>();
    let dx = dx.get_mut(..n).ok_or_else(|| ModelError::new("more than 64 continuous states"))?;
    core.model.derivatives(&core.values, dx)?;
    for (vr, &d) in crate::derivative_references(M::VARIABLES).zip(dx.iter()) {
        core.values.set_real_at(vr, d);
    }
    Ok(())
}

pub(crate) fn number_of_states<M: ContinuousModel>() -> usize {
    crate::derivative_references(M::VARIABLES).count()
}

pub(crate) fn number_of_event_indicators<M: ContinuousModel>() -> usize {
    M::MODEL_EXCHANGE.map_or(0, |m| m.number_of_event_indicators as usize)
}

impl<M: ContinuousModel> Instance<M> {
    /// Refuses a vector whose length is not the model's.
    fn length(&mut self, f: Function, what: &str, n: usize, expected: usize) -> Result<(), Status> {
        if n == expected {
            Ok(())
        } else {
            Err(self.fail(f, format_args!("{what} = {n}, but this model has {expected}")))
        }
    }

    /// In initialization mode the model computes its initial state on demand, as for a Get
    /// (FMI 3.0 allows the model's vectors there; FMI 2.0 only the states and indicators).
    fn initial(&mut self, f: Function) -> Result<(), Status> {
        self.enter(f)?;
        self.initial_state(f)
    }

    /// [`Instance::initial`] once the call has been entered.
    fn initial_state(&mut self, f: Function) -> Result<(), Status> {
        if self.core.state == MachineState::InitializationMode && self.core.initial_dirty {
            let ctx = Context { logger: &self.logger, time: self.core.time };
            match self.core.model.initial_outputs(&mut self.core.values, &[], &ctx) {
                Ok(all) => self.core.initial_dirty = !all,
                Err(e) => return Err(self.fail(f, e)),
            }
        }
        Ok(())
    }

    pub(crate) fn set_time(&mut self, t: f64) -> Outcome {
        let f = Function::SetTime;
        self.enter(f)?;
        if !t.is_finite() {
            return Err(self.fail(f, format_args!("time {t} is not finite")));
        }
        // No check against the stopTime: an integrator may step past it and interpolate back.
        self.core.time = t;
        Ok(Status::Ok)
    }

    pub(crate) fn set_continuous_states(&mut self, x: &[f64]) -> Outcome {
        let f = Function::SetContinuousStates;
        self.enter(f)?;
        self.length(f, "nx", x.len(), number_of_states::<M>())?;
        if let Some((i, v)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(self.fail(f, format_args!("x[{i}] = {v}: states must be finite")));
        }
        self.core.model.set_continuous_states(x);
        self.core.continuous_stale = true;
        Ok(Status::Ok)
    }

    pub(crate) fn get_derivatives(&mut self, dx: &mut [f64]) -> Outcome {
        let f = Function::GetDerivatives;
        self.initial(f)?;
        self.length(f, "nx", dx.len(), number_of_states::<M>())?;
        // The test-only hook of Co-Simulation's step, for Model Exchange's hot call (compiled
        // out of the packaged FMUs).
        if cfg!(feature = "test-hooks") && self.panic_in_next_step {
            panic!("test hook: panic inside the model's derivatives");
        }
        match self.core.model.derivatives(&self.core.values, dx) {
            Ok(()) => Ok(Status::Ok),
            Err(e) => {
                let t = self.core.time;
                Err(self.fail(f, format_args!("at t = {t}: {e}")))
            }
        }
    }

    pub(crate) fn get_event_indicators(&mut self, z: &mut [f64]) -> Outcome {
        let f = Function::GetEventIndicators;
        self.initial(f)?;
        self.length(f, "ni", z.len(), number_of_event_indicators::<M>())?;
        match self.core.model.event_indicators(&self.core.values, z) {
            Ok(()) => Ok(Status::Ok),
            Err(e) => {
                let t = self.core.time;
                Err(self.fail(f, format_args!("at t = {t}: {e}")))
            }
        }
    }

    pub(crate) fn get_continuous_states(&mut self, x: &mut [f64]) -> Outcome {
        let f = Function::GetContinuousStates;
        self.initial(f)?;
        self.length(f, "nx", x.len(), number_of_states::<M>())?;
        self.core.model.continuous_states(x);
        Ok(Status::Ok)
    }

    pub(crate) fn get_nominals(&mut self, nominals: &mut [f64]) -> Outcome {
        let f = Function::GetNominalsOfContinuousStates;
        self.initial(f)?;
        self.length(f, "nx", nominals.len(), number_of_states::<M>())?;
        self.core.model.nominals(nominals);
        Ok(Status::Ok)
    }

    pub(crate) fn enter_event_mode(&mut self) -> Outcome {
        self.enter(Function::EnterEventMode)?;
        self.core.state = MachineState::EventMode;
        Ok(Status::Ok)
    }

    pub(crate) fn new_discrete_states(&mut self, info: &mut fmi2EventInfo) -> Outcome {
        let f = Function::NewDiscreteStates;
        self.enter(f)?;
        let ctx = Context { logger: &self.logger, time: self.core.time };
        let changed = match self.core.model.event_update(&mut self.core.values, &ctx) {
            Ok(changed) => changed,
            Err(e) => {
                let t = self.core.time;
                return Err(self.fail(f, format_args!("at t = {t}: {e}")));
            }
        };
        self.core.continuous_stale = true;
        *info = fmi2EventInfo {
            newDiscreteStatesNeeded: fmi2False,
            terminateSimulation: fmi2False,
            nominalsOfContinuousStatesChanged: fmi2False,
            valuesOfContinuousStatesChanged: if changed { fmi2True } else { fmi2False },
            nextEventTimeDefined: fmi2False,
            nextEventTime: 0.0,
        };
        Ok(Status::Ok)
    }

    pub(crate) fn enter_continuous_time_mode(&mut self) -> Outcome {
        self.enter(Function::EnterContinuousTimeMode)?;
        self.core.state = MachineState::ContinuousTimeMode;
        Ok(Status::Ok)
    }

    /// `fmi2GetDirectionalDerivative` / `fmi3GetDirectionalDerivative` of Model Exchange:
    /// `sensitivity[k]` = Σ_j ∂unknowns[k]/∂knowns[j] · seed[j], the unknowns state
    /// derivatives, the knowns continuous states or Real inputs (each may repeat; seeds of a
    /// repeated known add up), at the current state and inputs. The slices have the lengths
    /// the caller checked (`seed` as `knowns`, `sensitivity` as `unknowns`).
    pub(crate) fn get_directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        sensitivity: &mut [f64],
    ) -> Outcome {
        let f = Function::GetDirectionalDerivative;
        self.enter(f)?;
        let provided = M::MODEL_EXCHANGE.is_some_and(|m| m.provides_directional_derivative);
        if self.interface != Interface::ModelExchange || !provided {
            // As every capability declared false: a call that asks for nothing is correct.
            if unknowns.is_empty() {
                return Ok(Status::Ok);
            }
            let which = if provided { " for Co-Simulation (Model Exchange provides them)" } else { "" };
            return Err(self.fail(f, format_args!("providesDirectionalDerivative is false{which}")));
        }
        self.initial_state(f)?;
        const MAX: usize = 64;
        let (nx, nu) = (number_of_states::<M>(), crate::real_input_references(M::VARIABLES).count());
        if nx > MAX || nu > MAX {
            return Err(self.fail(f, "more than 64 continuous states or inputs"));
        }
        let name = |vr: u32| M::VARIABLES.get(vr as usize).map_or("no variable", |v| v.name);
        let (mut seed_x, mut seed_u) = ([0.0; MAX], [0.0; MAX]);
        for (k, (&vr, &s)) in knowns.iter().zip(seed).enumerate() {
            if !s.is_finite() {
                return Err(self.fail(f, format_args!("seed[{k}] = {s} is not finite")));
            }
            if let Some(i) = crate::state_references(M::VARIABLES).position(|r| r == vr) {
                seed_x[i] += s;
            } else if let Some(i) = crate::real_input_references(M::VARIABLES).position(|r| r == vr) {
                seed_u[i] += s;
            } else {
                return Err(self.fail(
                    f,
                    format_args!(
                        "known {k} is value reference {vr} ({}): the knowns are the continuous states and the Real \
                         inputs",
                        name(vr)
                    ),
                ));
            }
        }
        let mut rows = [0usize; MAX];
        for (k, &vr) in unknowns.iter().enumerate() {
            match crate::derivative_references(M::VARIABLES).position(|r| r == vr) {
                Some(i) if k < MAX => rows[k] = i,
                Some(_) => return Err(self.fail(f, "more than 64 unknowns in one call")),
                None => {
                    return Err(self.fail(
                        f,
                        format_args!(
                            "unknown {k} is value reference {vr} ({}): this FMU gives the directional derivatives of \
                             its state derivatives",
                            name(vr)
                        ),
                    ))
                }
            }
        }
        let mut dx = [0.0; MAX];
        if let Err(e) =
            self.core.model.directional_derivative(&self.core.values, &seed_x[..nx], &seed_u[..nu], &mut dx[..nx])
        {
            let t = self.core.time;
            return Err(self.fail(f, format_args!("at t = {t}: {e}")));
        }
        for (out, &i) in sensitivity.iter_mut().zip(&rows) {
            *out = dx[i];
        }
        Ok(Status::Ok)
    }

    /// Nothing happens at the end of an integrator step: no step events, no termination.
    pub(crate) fn completed_integrator_step(&mut self) -> Result<(bool, bool), Status> {
        self.enter(Function::CompletedIntegratorStep)?;
        Ok((false, false))
    }
}
