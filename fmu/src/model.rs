//! What a model provides to the FMI layer: its declaration and its equations. Everything
//! here is safe Rust; the `unsafe` boundary lives in `ffi`.

use model_description::{ModelExchange, ModelInfo, Variable};

use crate::log::Logger;
use crate::snapshot::{StateError, StateReader, StateWriter};
use crate::types::Status;
use crate::values::Values;

/// A failed model computation, reported to the master as `fmi2Error` with this message.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelError(pub String);

impl ModelError {
    pub fn new(msg: impl Into<String>) -> Self {
        ModelError(msg.into())
    }
}

impl std::fmt::Display for ModelError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for ModelError {}

/// What a model may do besides computing: tell the user, through the FMI logger.
pub struct Context<'a> {
    pub(crate) logger: &'a Logger,
    pub time: f64,
}

impl Context<'_> {
    /// A warning in category `logStatusWarning`. It is a message, not a status: the call
    /// that raised it still returns `fmi2OK`.
    pub fn warn(&self, message: &str) {
        self.logger.log(Status::Warning, "logStatusWarning", message);
    }

    /// A message in one of the model's own log categories.
    pub fn info(&self, category: &str, message: &str) {
        self.logger.log(Status::Ok, category, message);
    }

    /// Whether a category is enabled, so that a model can skip formatting a message.
    pub fn enabled(&self, category: &str) -> bool {
        self.logger.enabled(category)
    }
}

/// An FMI 2.0 Co-Simulation model.
///
/// Contract with the FMI layer:
/// - The layer has already checked value references, types, the call sequence, finiteness
///   and [min, max] of every value it stored in `Values`.
/// - `initialize` and `do_step` either succeed or return an error and leave `self` and
///   `values` as they were, so that a failed call loses nothing.
/// - `do_step` allocates nothing.
pub trait CoSimModel: Clone + Send + 'static {
    const INFO: ModelInfo;
    /// The variable table, ordered by value reference: a variable's value reference is its
    /// position (`variables!` builds it so).
    const VARIABLES: &'static [Variable];
    /// The Model Exchange interface, for a model that also implements [`ContinuousModel`]
    /// and is exported with `export_fmu!(Model, model_exchange)`; Co-Simulation only if
    /// `None`.
    const MODEL_EXCHANGE: Option<ModelExchange> = None;

    /// The model for these values: the start values at instantiation and `fmi2Reset`, the
    /// restored ones before `load_state`. Values may not be validated yet; `initialize`
    /// validates.
    fn new(values: &Values) -> Self;

    /// Computes the initial state and outputs from the parameters and initial values, and
    /// checks every relation between them that single-variable ranges cannot express. Called
    /// by `fmi2ExitInitializationMode`, and by the layer when it restores an FMU state of an
    /// initialised instance, to validate the restored parameters exactly as initialisation
    /// does (then `load_state` follows). A model with expensive initialisation caches what it
    /// derives, keyed by the values it derives it from: `self` may be a model initialised
    /// before, whose derived data can be reused when those values are unchanged.
    fn initialize(&mut self, values: &mut Values, ctx: &Context) -> Result<(), ModelError>;

    /// The number of internal steps (integration substeps, controller ticks) that
    /// `do_step(t, h)` would take, so that the layer can bound the work of one call
    /// ([`crate::MAX_STEP_WORK`]) before it starts; an error when the step cannot be resolved,
    /// e.g. a sampling period below the resolution of time at `t + h`.
    fn step_work(&self, values: &Values, t: f64, h: f64) -> Result<f64, ModelError>;

    /// The outputs a Get in initialization mode returns, consistent with the values set so
    /// far; `wanted` are the value references asked for. Called before such a Get whenever
    /// values were set since the last call that returned `true`. Returns whether every
    /// output is now up to date (`true`), or only those in `wanted` (`false`: the next Get
    /// calls again). The default runs `initialize`; a model whose initialisation is
    /// expensive computes only what `wanted` needs, so that a master alternating Set and Get
    /// does not pay for a full initialisation each time.
    fn initial_outputs(&mut self, values: &mut Values, wanted: &[u32], ctx: &Context) -> Result<bool, ModelError> {
        let _ = wanted;
        self.initialize(values, ctx).map(|()| true)
    }

    /// Advances from `t` to `t + h`, reading inputs from `values` and writing outputs there.
    fn do_step(&mut self, values: &mut Values, t: f64, h: f64, ctx: &Context) -> Result<(), ModelError>;

    /// Writes the outputs that the current state implies (what `initialize` and `do_step`
    /// leave in `values`). The layer compares them with the outputs of a restored FMU state,
    /// which must agree bit for bit.
    fn write_outputs(&self, values: &mut Values);

    /// Appends the internal state that is not in `values` (for the FMU state). Called only
    /// for initialised instances (stepComplete, terminated): before initialisation the model
    /// holds nothing that `values` do not determine.
    fn save_state(&self, w: &mut StateWriter);

    /// Restores what `save_state` wrote, on a model that `initialize` has just built from
    /// the restored `values` (already checked for finiteness, ranges and relations); `time`
    /// is the restored instance time. Must check every value it reads as `do_step` would
    /// need it (finite, consistent with the parameters and the time), so that a forged state
    /// is refused with a message instead of giving NaN outputs later.
    fn load_state(&mut self, values: &Values, time: f64, r: &mut StateReader) -> Result<(), StateError>;
}

/// The continuous-time view of a model, for FMI 2.0 Model Exchange beside its
/// Co-Simulation interface: the same model struct, the same variables. Its continuous
/// states are the variables its derivatives name (`derivative_of` in the declaration), in
/// the order of the derivatives in the table.
///
/// Contract with the FMI layer, besides that of [`CoSimModel`]:
/// - Slices have the length the declaration implies (states, or
///   `MODEL_EXCHANGE.number_of_event_indicators`); state values are finite.
/// - `derivatives` and `event_indicators` read the inputs from `values` and allocate
///   nothing; between events they are smooth in the states (the event indicators carry
///   every discontinuity).
/// - `write_outputs` gives the outputs at the state last set.
pub trait ContinuousModel: CoSimModel {
    /// Checks, after `initialize`, what Model Exchange cannot do with these values
    /// (e.g. an output defined by communication steps), and prepares the event mode.
    fn initialize_continuous(&mut self, values: &mut Values, ctx: &Context) -> Result<(), ModelError>;

    fn continuous_states(&self, x: &mut [f64]);

    fn set_continuous_states(&mut self, x: &[f64]);

    fn nominals(&self, nominals: &mut [f64]);

    fn derivatives(&self, values: &Values, dx: &mut [f64]) -> Result<(), ModelError>;

    fn event_indicators(&self, values: &Values, z: &mut [f64]) -> Result<(), ModelError>;

    /// The directional derivative of [`ContinuousModel::derivatives`] into `dx`, at the current
    /// state and inputs: ∂(dx/dt)/∂x · `seed_states` plus ∂(dx/dt)/∂u · `seed_inputs`
    /// (`seed_inputs` ordered as [`crate::real_input_references`]). Called only for a model
    /// whose `MODEL_EXCHANGE` sets `provides_directional_derivative`; allocates nothing.
    fn directional_derivative(
        &self,
        values: &Values,
        seed_states: &[f64],
        seed_inputs: &[f64],
        dx: &mut [f64],
    ) -> Result<(), ModelError> {
        let _ = (values, seed_states, seed_inputs, dx);
        Err(ModelError::new("this model provides no directional derivatives"))
    }

    /// One pass of the event iteration at the current time and state (`ctx.time`): updates
    /// the discrete state and, where an event demands it, the continuous one. Returns whether
    /// the continuous states changed. A second call without anything set in between changes
    /// nothing (the iteration settles in one pass).
    fn event_update(&mut self, values: &mut Values, ctx: &Context) -> Result<bool, ModelError>;
}
