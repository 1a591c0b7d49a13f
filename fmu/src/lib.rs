//! The generic FMI 2.0 Co-Simulation export layer.
//!
//! A model is plain safe Rust implementing [`CoSimModel`] over a variable table declared
//! with [`variables!`]; [`export_fmu!`] turns it into the 34 `fmi2*` C functions. The layer
//! owns the state machine ([`machine`]), pointer checks and panic containment ([`ffi`]),
//! logging ([`log`]), FMU state snapshots ([`snapshot`]) and, with the `packaging`
//! feature, the `.fmu` archive ([`packaging`]).
#![deny(unsafe_op_in_unsafe_fn)]

mod exchange;
mod export;
pub mod fmi2;
/// The FMI 2.0 boundary under its former name.
pub use fmi2 as ffi;
pub mod fmi3;
mod instance;
pub mod log;
pub mod machine;
mod model;
#[cfg(feature = "packaging")]
pub mod packaging;
pub mod snapshot;
mod tag;
pub mod types;
pub mod unload;
mod values;
pub mod variables;

pub use machine::{Function, Interface, MachineState};
pub use model::{CoSimModel, Context, ContinuousModel, ModelError};
pub use model_description::{
    self, Causality, DefaultExperiment, EnumerationItem, EnumerationType, Kind, LogCategory, ModelExchange, ModelInfo,
    Variability, Variable,
};
pub use snapshot::{StateError, StateReader, StateWriter};
pub use values::{RawValue, Values};
pub use variables::{decl, BooleanRef, EnumerationRef, FromValues, IntegerRef, RealRef};

/// The most internal steps (see [`CoSimModel::step_work`]) one `fmi2DoStep` may take: about
/// one to five seconds of computing for these models. A longer step is refused, so that no
/// communication step size a master sends can make a call run for minutes or forever.
pub const MAX_STEP_WORK: f64 = 1e7;

/// The GUID of a model: the fingerprint of its declaration.
pub fn guid<M: CoSimModel>() -> String {
    model_description::guid(&M::INFO, M::VARIABLES)
}

/// The model's `modelDescription.xml`.
pub fn model_description_xml<M: CoSimModel>() -> Result<String, model_description::DescriptionError> {
    model_description::model_description_xml_with(&M::INFO, M::VARIABLES, M::MODEL_EXCHANGE)
}

/// The value references of a model's state derivatives, in the order of its continuous
/// states (the table's order of the variables with `derivative_of`).
pub fn derivative_references(variables: &[Variable]) -> impl Iterator<Item = u32> + '_ {
    variables.iter().filter(|v| v.derivative_of.is_some()).map(|v| v.value_reference)
}

/// The value references of a model's continuous states, in their order (the states the
/// derivatives name, see [`derivative_references`]).
pub fn state_references(variables: &[Variable]) -> impl Iterator<Item = u32> + '_ {
    variables.iter().filter_map(|v| v.derivative_of)
}

/// The value references of a model's Real inputs, in the table's order: the inputs a
/// directional derivative may be taken by ([`ContinuousModel::directional_derivative`]).
pub fn real_input_references(variables: &[Variable]) -> impl Iterator<Item = u32> + '_ {
    variables.iter().filter(|v| v.causality == Causality::Input && v.kind == Kind::Real).map(|v| v.value_reference)
}
