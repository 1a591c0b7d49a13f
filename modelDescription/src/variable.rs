//! The declaration of one model variable: written once per model, in Rust, as a `const`.
//! Everything an importer learns about a variable (XML, value reference, documentation,
//! GUID) is derived from this table.

/// FMI 2.0 `causality`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
}

/// FMI 2.0 `variability`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

/// FMI 2.0 `initial`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}

/// The FMI base type of a scalar variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Kind {
    Real,
    Integer,
    Boolean,
}

/// One named value of an [`EnumerationType`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EnumerationItem {
    pub name: &'static str,
    pub value: i32,
    pub description: &'static str,
}

/// An FMI 2.0 enumeration: a `SimpleType` with `Enumeration` items in `TypeDefinitions`.
/// Its variables are Integers to the FMI layer (fmi2GetInteger/fmi2SetInteger); the items
/// must have the consecutive values min..=max, so that the declared range admits exactly
/// the items (checked by [`crate::check`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EnumerationType {
    pub name: &'static str,
    pub description: &'static str,
    pub items: &'static [EnumerationItem],
}

impl EnumerationType {
    /// The item of a value, if any.
    pub fn item(&self, value: i32) -> Option<&'static EnumerationItem> {
        self.items.iter().find(|i| i.value == value)
    }
}

/// One scalar variable. Build it with the `const fn` constructors and modifiers, e.g.
/// `Variable::real("m_L", "kg", "Load mass").parameter(930.0).range(1.0, 1e5)`.
///
/// `start`, `min` and `max` are stored as `f64` whatever the kind: an Integer or Boolean
/// value is exact in an `f64`, and the writer prints each in its own type.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Variable {
    pub name: &'static str,
    pub description: &'static str,
    pub kind: Kind,
    pub causality: Causality,
    pub variability: Variability,
    pub initial: Option<Initial>,
    pub start: Option<f64>,
    pub unit: Option<&'static str>,
    pub display_unit: Option<&'static str>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    /// The declared type of an Enumeration variable (`kind` is then `Integer`).
    pub enumeration: Option<&'static EnumerationType>,
    /// Position in the model's variable table; assigned by `fmu::variables!`.
    pub value_reference: u32,
    /// For an output: whether its value in initialization mode may depend on the inputs
    /// (`ModelStructure/InitialUnknowns`). True unless declared otherwise, the safe
    /// assumption; a model that computes an output from parameters and start values only
    /// says so with [`Variable::initially_from_parameters`], which tells a master that no
    /// algebraic loop runs through it at initialisation.
    pub initial_from_inputs: bool,
    /// For the derivative of a continuous state (Model Exchange): the state's value
    /// reference (FMI 2.0 `derivative`, written as the state's index).
    pub derivative_of: Option<u32>,
}

impl Variable {
    const fn new(kind: Kind, name: &'static str, unit: Option<&'static str>, description: &'static str) -> Self {
        Variable {
            name,
            description,
            kind,
            causality: Causality::Local,
            variability: match kind {
                Kind::Real => Variability::Continuous,
                _ => Variability::Discrete,
            },
            initial: None,
            start: None,
            unit,
            display_unit: None,
            min: None,
            max: None,
            enumeration: None,
            value_reference: 0,
            initial_from_inputs: true,
            derivative_of: None,
        }
    }

    /// A Real variable with a unit (use `"1"` for a dimensionless one).
    pub const fn real(name: &'static str, unit: &'static str, description: &'static str) -> Self {
        let mut v = Self::new(Kind::Real, name, Some(unit), description);
        if matches!(unit.as_bytes(), b"rad") {
            v.display_unit = Some("deg");
        } else if matches!(unit.as_bytes(), b"rad/s") {
            v.display_unit = Some("deg/s");
        }
        v
    }

    pub const fn integer(name: &'static str, description: &'static str) -> Self {
        Self::new(Kind::Integer, name, None, description)
    }

    /// An Enumeration variable of a declared type; its range is that of the items' values.
    pub const fn enumeration(
        name: &'static str,
        declared_type: &'static EnumerationType,
        description: &'static str,
    ) -> Self {
        let mut v = Self::new(Kind::Integer, name, None, description);
        v.enumeration = Some(declared_type);
        let items = declared_type.items;
        if !items.is_empty() {
            let (mut lo, mut hi, mut i) = (items[0].value, items[0].value, 1);
            while i < items.len() {
                if items[i].value < lo {
                    lo = items[i].value;
                }
                if items[i].value > hi {
                    hi = items[i].value;
                }
                i += 1;
            }
            v.min = Some(lo as f64);
            v.max = Some(hi as f64);
        }
        v
    }

    pub const fn boolean(name: &'static str, description: &'static str) -> Self {
        Self::new(Kind::Boolean, name, None, description)
    }

    /// A fixed parameter: set before initialisation ends, constant afterwards.
    pub const fn parameter(mut self, start: f64) -> Self {
        self.causality = Causality::Parameter;
        self.variability = Variability::Fixed;
        self.initial = Some(Initial::Exact);
        self.start = Some(start);
        self
    }

    /// A parameter that may also change between communication steps.
    pub const fn tunable(mut self) -> Self {
        self.variability = Variability::Tunable;
        self
    }

    /// An input with the value it holds until the master sets it.
    pub const fn input(mut self, start: f64) -> Self {
        self.causality = Causality::Input;
        self.start = Some(start);
        self.initial = None;
        self
    }

    /// An output the model computes (no start value).
    pub const fn output(mut self) -> Self {
        self.causality = Causality::Output;
        self.initial = Some(Initial::Calculated);
        self.start = None;
        self
    }

    /// An output whose initial value depends on parameters and start values only, never
    /// on an input (a test checks the claim against the model's behaviour).
    pub const fn initially_from_parameters(mut self) -> Self {
        self.initial_from_inputs = false;
        self
    }

    /// Inclusive lower bound; the FMI layer refuses values below it.
    pub const fn min(mut self, min: f64) -> Self {
        self.min = Some(min);
        self
    }

    /// Inclusive upper bound; the FMI layer refuses values above it.
    pub const fn max(mut self, max: f64) -> Self {
        self.max = Some(max);
        self
    }

    pub const fn range(self, min: f64, max: f64) -> Self {
        self.min(min).max(max)
    }

    /// The time derivative of the continuous state at value reference `state`.
    pub const fn derivative_of(mut self, state: u32) -> Self {
        self.derivative_of = Some(state);
        self
    }

    pub const fn display_unit(mut self, unit: &'static str) -> Self {
        self.display_unit = Some(unit);
        self
    }

    pub const fn with_value_reference(mut self, vr: u32) -> Self {
        self.value_reference = vr;
        self
    }

    /// May the master write this variable at all (some state permitting)?
    pub fn is_settable(&self) -> bool {
        matches!(self.causality, Causality::Parameter | Causality::Input)
            || (self.causality == Causality::Local && self.start.is_some())
    }

    /// Is `value` inside [min, max] (both inclusive)? NaN is never in range.
    pub fn admits(&self, value: f64) -> bool {
        !value.is_nan() && self.min.is_none_or(|m| value >= m) && self.max.is_none_or(|m| value <= m)
    }
}

/// What an importer needs to know about the model as a whole.
#[derive(Clone, Copy, Debug)]
pub struct ModelInfo {
    pub model_name: &'static str,
    /// Also the name of the shared library and the prefix of nothing: FMI 2.0 CS exports
    /// the plain `fmi2*` names.
    pub model_identifier: &'static str,
    pub description: &'static str,
    pub version: &'static str,
    pub author: &'static str,
    pub license: &'static str,
    pub default_experiment: DefaultExperiment,
    /// Model-specific log categories, in addition to the ones the FMI layer always has.
    pub log_categories: &'static [LogCategory],
    /// HTML fragment for `documentation/index.html`, placed before the generated variable
    /// tables: what the model computes, how to wire and drive it. Not part of the GUID.
    pub documentation: &'static str,
}

/// The Model Exchange interface of a model that offers one beside Co-Simulation: its
/// continuous states are the variables its derivatives name ([`Variable::derivative_of`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ModelExchange {
    pub number_of_event_indicators: u32,
    /// `providesDirectionalDerivative(s)` of the Model Exchange interface: the state
    /// derivatives' partial derivatives by the states and the inputs.
    pub provides_directional_derivative: bool,
    /// Per state derivative (in the table's order), the value references of the states and
    /// inputs it depends on: the `dependencies` of the ModelStructure's derivatives. Empty:
    /// not declared (every state and input).
    pub derivative_dependencies: &'static [&'static [u32]],
}

impl ModelExchange {
    /// Model Exchange without directional derivatives or declared dependencies.
    pub const fn with_event_indicators(number_of_event_indicators: u32) -> Self {
        ModelExchange {
            number_of_event_indicators,
            provides_directional_derivative: false,
            derivative_dependencies: &[],
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DefaultExperiment {
    pub start_time: f64,
    pub stop_time: f64,
    pub step_size: f64,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LogCategory {
    pub name: &'static str,
    pub description: &'static str,
}
