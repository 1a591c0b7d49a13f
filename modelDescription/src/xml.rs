//! The XML document, as serde types mirroring the FMI 2.0 schema
//! (fmi2ModelDescription.xsd), and the writer that fills them from a declaration.

use serde::Serialize;

use crate::units;
use crate::variable::{Causality, EnumerationType, Initial, Kind, ModelExchange, ModelInfo, Variability, Variable};

/// The per-call trace: the one category that `loggingOn = true` at fmi2Instantiate leaves
/// off (only fmi2SetDebugLogging turns it on); every other category is on with it.
pub const TRACE_LOG_CATEGORY: &str = "logCalls";

/// Log categories every FMU of this project has; models add their own after these.
pub const STANDARD_LOG_CATEGORIES: &[crate::LogCategory] = &[
    crate::LogCategory { name: "logStatusWarning", description: "Warnings: a value clamped, a limit reached" },
    crate::LogCategory { name: "logStatusError", description: "Errors: a refused call or value, a failed step" },
    crate::LogCategory {
        name: "logStatusFatal",
        description: "Fatal errors: an internal fault, the instance is unusable",
    },
    crate::LogCategory { name: "logCalls", description: "Every FMI function call and the instance state it finds" },
];

pub(crate) const GENERATION_TOOL: &str = concat!("crane-fmu ", env!("CARGO_PKG_VERSION"));

#[derive(Debug)]
pub enum DescriptionError {
    UnknownUnit {
        variable: &'static str,
        unit: &'static str,
    },
    UnknownDisplayUnit {
        variable: &'static str,
        unit: &'static str,
        display_unit: &'static str,
    },
    DuplicateName(&'static str),
    ValueReference {
        variable: &'static str,
        expected: u32,
        found: u32,
    },
    StartOutOfRange(&'static str),
    MissingStart(&'static str),
    /// An enumeration's items are not the consecutive values min..=max with distinct names,
    /// or its variable is not an Integer with exactly that range.
    Enumeration {
        variable: &'static str,
        declared_type: &'static str,
    },
    /// Two different enumeration types with the same name.
    DuplicateType(&'static str),
    /// A derivative, or the state it names, is not a continuous Real.
    Derivative(&'static str),
    Xml(String),
}

impl std::fmt::Display for DescriptionError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::UnknownUnit { variable, unit } => {
                write!(f, "variable {variable}: unit '{unit}' is not in model_description::units::UNITS")
            }
            Self::UnknownDisplayUnit { variable, unit, display_unit } => {
                write!(f, "variable {variable}: unit '{unit}' has no display unit '{display_unit}'")
            }
            Self::DuplicateName(n) => write!(f, "variable name '{n}' is declared twice"),
            Self::ValueReference { variable, expected, found } => {
                write!(f, "variable {variable}: value reference {found}, expected its table position {expected}")
            }
            Self::StartOutOfRange(n) => write!(f, "variable {n}: start value outside [min, max]"),
            Self::MissingStart(n) => write!(f, "variable {n}: an input or parameter needs a start value"),
            Self::Enumeration { variable, declared_type } => write!(
                f,
                "variable {variable}: enumeration {declared_type} needs items with distinct names and the consecutive values min..=max, \
                 and the variable that range"
            ),
            Self::DuplicateType(n) => write!(f, "two different enumeration types are named '{n}'"),
            Self::Derivative(n) => {
                write!(f, "variable {n}: a derivative and its state must both be continuous Real variables")
            }
            Self::Xml(e) => write!(f, "XML serialisation failed: {e}"),
        }
    }
}

impl std::error::Error for DescriptionError {}

/// Checks a declaration for the mistakes that would make the XML wrong or the FMI layer
/// inconsistent with it.
pub fn check(variables: &[Variable]) -> Result<(), DescriptionError> {
    let mut names = std::collections::BTreeSet::new();
    for (i, v) in variables.iter().enumerate() {
        if !names.insert(v.name) {
            return Err(DescriptionError::DuplicateName(v.name));
        }
        if v.value_reference as usize != i {
            return Err(DescriptionError::ValueReference {
                variable: v.name,
                expected: i as u32,
                found: v.value_reference,
            });
        }
        if let Some(unit) = v.unit {
            let def = units::lookup(unit).ok_or(DescriptionError::UnknownUnit { variable: v.name, unit })?;
            if let Some(du) = v.display_unit {
                if !def.display_units.iter().any(|d| d.name == du) {
                    return Err(DescriptionError::UnknownDisplayUnit { variable: v.name, unit, display_unit: du });
                }
            }
        }
        if matches!(v.causality, Causality::Input | Causality::Parameter) && v.start.is_none() {
            return Err(DescriptionError::MissingStart(v.name));
        }
        if let Some(state) = v.derivative_of {
            let real_continuous = |x: &Variable| x.kind == Kind::Real && x.variability == Variability::Continuous;
            if !real_continuous(v) || !variables.get(state as usize).is_some_and(real_continuous) {
                return Err(DescriptionError::Derivative(v.name));
            }
        }
        if let Some(s) = v.start {
            if !v.admits(s) {
                return Err(DescriptionError::StartOutOfRange(v.name));
            }
        }
        if let Some(e) = v.enumeration {
            let err = DescriptionError::Enumeration { variable: v.name, declared_type: e.name };
            let mut values: Vec<i32> = e.items.iter().map(|i| i.value).collect();
            values.sort_unstable();
            let consecutive = values.windows(2).all(|w| w[1] == w[0] + 1);
            let mut item_names: Vec<&str> = e.items.iter().map(|i| i.name).collect();
            item_names.sort_unstable();
            item_names.dedup();
            let range_matches = values.first().map(|&x| x as f64) == v.min && values.last().map(|&x| x as f64) == v.max;
            if v.kind != Kind::Integer
                || values.is_empty()
                || !consecutive
                || item_names.len() != e.items.len()
                || !range_matches
            {
                return Err(err);
            }
        }
    }
    enumeration_types(variables)?;
    Ok(())
}

/// The enumeration types the variables use, in order of first use, each once.
pub(crate) fn enumeration_types(variables: &[Variable]) -> Result<Vec<&'static EnumerationType>, DescriptionError> {
    let mut types: Vec<&'static EnumerationType> = Vec::new();
    for e in variables.iter().filter_map(|v| v.enumeration) {
        match types.iter().find(|t| t.name == e.name) {
            Some(t) if *t != e => return Err(DescriptionError::DuplicateType(e.name)),
            Some(_) => {}
            None => types.push(e),
        }
    }
    Ok(types)
}

#[derive(Serialize)]
#[serde(rename = "fmiModelDescription")]
struct FmiModelDescription {
    #[serde(rename = "@fmiVersion")]
    fmi_version: &'static str,
    #[serde(rename = "@modelName")]
    model_name: &'static str,
    #[serde(rename = "@guid")]
    guid: String,
    #[serde(rename = "@description")]
    description: &'static str,
    #[serde(rename = "@author")]
    author: &'static str,
    #[serde(rename = "@version")]
    version: &'static str,
    #[serde(rename = "@license")]
    license: &'static str,
    #[serde(rename = "@generationTool")]
    generation_tool: &'static str,
    #[serde(rename = "@variableNamingConvention")]
    variable_naming_convention: &'static str,
    #[serde(rename = "@numberOfEventIndicators")]
    number_of_event_indicators: u32,
    #[serde(rename = "ModelExchange", skip_serializing_if = "Option::is_none")]
    model_exchange: Option<ModelExchangeXml>,
    #[serde(rename = "CoSimulation")]
    co_simulation: CoSimulation,
    #[serde(rename = "UnitDefinitions", skip_serializing_if = "Option::is_none")]
    unit_definitions: Option<UnitDefinitions>,
    #[serde(rename = "TypeDefinitions", skip_serializing_if = "Option::is_none")]
    type_definitions: Option<TypeDefinitions>,
    #[serde(rename = "LogCategories")]
    log_categories: LogCategories,
    #[serde(rename = "DefaultExperiment")]
    default_experiment: DefaultExperimentXml,
    #[serde(rename = "ModelVariables")]
    model_variables: ModelVariables,
    #[serde(rename = "ModelStructure")]
    model_structure: ModelStructure,
}

#[derive(Serialize)]
struct ModelExchangeXml {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: &'static str,
    #[serde(rename = "@needsExecutionTool")]
    needs_execution_tool: bool,
    #[serde(rename = "@completedIntegratorStepNotNeeded")]
    completed_integrator_step_not_needed: bool,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess")]
    can_be_instantiated_only_once_per_process: bool,
    #[serde(rename = "@canNotUseMemoryManagementFunctions")]
    can_not_use_memory_management_functions: bool,
    #[serde(rename = "@canGetAndSetFMUstate")]
    can_get_and_set_fmu_state: bool,
    #[serde(rename = "@canSerializeFMUstate")]
    can_serialize_fmu_state: bool,
    #[serde(rename = "@providesDirectionalDerivative")]
    provides_directional_derivative: bool,
}

#[derive(Serialize)]
struct CoSimulation {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: &'static str,
    #[serde(rename = "@needsExecutionTool")]
    needs_execution_tool: bool,
    #[serde(rename = "@canHandleVariableCommunicationStepSize")]
    can_handle_variable_communication_step_size: bool,
    #[serde(rename = "@canInterpolateInputs")]
    can_interpolate_inputs: bool,
    #[serde(rename = "@maxOutputDerivativeOrder")]
    max_output_derivative_order: u32,
    #[serde(rename = "@canRunAsynchronuously")]
    can_run_asynchronuously: bool,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess")]
    can_be_instantiated_only_once_per_process: bool,
    #[serde(rename = "@canNotUseMemoryManagementFunctions")]
    can_not_use_memory_management_functions: bool,
    #[serde(rename = "@canGetAndSetFMUstate")]
    can_get_and_set_fmu_state: bool,
    #[serde(rename = "@canSerializeFMUstate")]
    can_serialize_fmu_state: bool,
    #[serde(rename = "@providesDirectionalDerivative")]
    provides_directional_derivative: bool,
}

#[derive(Serialize)]
pub(crate) struct UnitDefinitions {
    #[serde(rename = "Unit")]
    units: Vec<UnitXml>,
}

#[derive(Serialize)]
struct UnitXml {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "BaseUnit")]
    base_unit: BaseUnit,
    #[serde(rename = "DisplayUnit", skip_serializing_if = "Vec::is_empty")]
    display_units: Vec<DisplayUnitXml>,
}

#[derive(Serialize)]
struct BaseUnit {
    #[serde(rename = "@kg", skip_serializing_if = "is_zero")]
    kg: i8,
    #[serde(rename = "@m", skip_serializing_if = "is_zero")]
    m: i8,
    #[serde(rename = "@s", skip_serializing_if = "is_zero")]
    s: i8,
    #[serde(rename = "@rad", skip_serializing_if = "is_zero")]
    rad: i8,
}

fn is_zero(x: &i8) -> bool {
    *x == 0
}

#[derive(Serialize)]
struct DisplayUnitXml {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@factor")]
    factor: String,
}

/// The definitions of the units the variables use (FMI 2.0 and 3.0 write them alike); none
/// when no variable has a unit. The units were checked to exist by the writers' checks.
pub(crate) fn unit_definitions(variables: &[Variable]) -> Option<UnitDefinitions> {
    let mut used_units: Vec<&'static str> = variables.iter().filter_map(|v| v.unit).collect();
    used_units.sort_unstable();
    used_units.dedup();
    let units = used_units
        .iter()
        .map(|name| {
            let def = units::lookup(name).expect("checked above");
            UnitXml {
                name: def.name,
                base_unit: BaseUnit { kg: def.kg, m: def.m, s: def.s, rad: def.rad },
                display_units: def
                    .display_units
                    .iter()
                    .map(|d| DisplayUnitXml { name: d.name, factor: format_real(d.factor) })
                    .collect(),
            }
        })
        .collect::<Vec<_>>();
    (!units.is_empty()).then_some(UnitDefinitions { units })
}

#[derive(Serialize)]
struct TypeDefinitions {
    #[serde(rename = "SimpleType")]
    types: Vec<SimpleTypeXml>,
}

#[derive(Serialize)]
struct SimpleTypeXml {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@description")]
    description: &'static str,
    #[serde(rename = "Enumeration")]
    enumeration: EnumerationTypeXml,
}

#[derive(Serialize)]
struct EnumerationTypeXml {
    #[serde(rename = "Item")]
    items: Vec<ItemXml>,
}

#[derive(Serialize)]
struct ItemXml {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@value")]
    value: i32,
    #[serde(rename = "@description")]
    description: &'static str,
}

#[derive(Serialize)]
struct LogCategories {
    #[serde(rename = "Category")]
    categories: Vec<CategoryXml>,
}

#[derive(Serialize)]
struct CategoryXml {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@description")]
    description: String,
}

/// A category's description and whether `loggingOn = true` enables it, so that a user of
/// the modelDescription alone knows what an importer's "logging on" shows.
fn category_description(c: &crate::LogCategory) -> String {
    if c.name == TRACE_LOG_CATEGORY {
        format!("{} (off with loggingOn = true; fmi2SetDebugLogging turns it on)", c.description)
    } else {
        format!("{} (on with loggingOn = true)", c.description)
    }
}

#[derive(Serialize)]
struct DefaultExperimentXml {
    #[serde(rename = "@startTime")]
    start_time: String,
    #[serde(rename = "@stopTime")]
    stop_time: String,
    #[serde(rename = "@stepSize")]
    step_size: String,
}

#[derive(Serialize)]
struct ModelVariables {
    #[serde(rename = "ScalarVariable")]
    variables: Vec<ScalarVariable>,
}

#[derive(Serialize)]
struct ScalarVariable {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@valueReference")]
    value_reference: u32,
    #[serde(rename = "@description")]
    description: &'static str,
    #[serde(rename = "@causality")]
    causality: &'static str,
    #[serde(rename = "@variability")]
    variability: &'static str,
    #[serde(rename = "@initial", skip_serializing_if = "Option::is_none")]
    initial: Option<&'static str>,
    #[serde(rename = "$value")]
    kind: TypeXml,
}

#[derive(Serialize)]
enum TypeXml {
    Real(RealXml),
    Integer(IntegerXml),
    Boolean(BooleanXml),
    Enumeration(EnumerationXml),
}

#[derive(Serialize)]
struct RealXml {
    #[serde(rename = "@unit", skip_serializing_if = "Option::is_none")]
    unit: Option<&'static str>,
    #[serde(rename = "@displayUnit", skip_serializing_if = "Option::is_none")]
    display_unit: Option<&'static str>,
    #[serde(rename = "@min", skip_serializing_if = "Option::is_none")]
    min: Option<String>,
    #[serde(rename = "@max", skip_serializing_if = "Option::is_none")]
    max: Option<String>,
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    start: Option<String>,
    /// 1-based index of the state this is the derivative of.
    #[serde(rename = "@derivative", skip_serializing_if = "Option::is_none")]
    derivative: Option<usize>,
}

#[derive(Serialize)]
struct IntegerXml {
    #[serde(rename = "@min", skip_serializing_if = "Option::is_none")]
    min: Option<i64>,
    #[serde(rename = "@max", skip_serializing_if = "Option::is_none")]
    max: Option<i64>,
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    start: Option<i64>,
}

/// The range is the declared type's: no min/max of its own.
#[derive(Serialize)]
struct EnumerationXml {
    #[serde(rename = "@declaredType")]
    declared_type: &'static str,
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    start: Option<i64>,
}

#[derive(Serialize)]
struct BooleanXml {
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    start: Option<bool>,
}

#[derive(Serialize)]
struct ModelStructure {
    #[serde(rename = "Outputs", skip_serializing_if = "Option::is_none")]
    outputs: Option<Unknowns>,
    #[serde(rename = "Derivatives", skip_serializing_if = "Option::is_none")]
    derivatives: Option<Unknowns>,
    #[serde(rename = "InitialUnknowns", skip_serializing_if = "Option::is_none")]
    initial_unknowns: Option<Unknowns>,
}

#[derive(Serialize)]
struct Unknowns {
    #[serde(rename = "Unknown")]
    unknowns: Vec<Unknown>,
}

#[derive(Serialize)]
struct Unknown {
    /// 1-based position in ModelVariables.
    #[serde(rename = "@index")]
    index: usize,
    #[serde(rename = "@dependencies", skip_serializing_if = "Option::is_none")]
    dependencies: Option<String>,
}

/// Shortest text that reads back as the same `f64` (Rust's `Display` round-trips).
pub fn format_real(x: f64) -> String {
    format!("{x}")
}

pub(crate) fn causality_name(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::CalculatedParameter => "calculatedParameter",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Local => "local",
    }
}

pub(crate) fn variability_name(v: Variability) -> &'static str {
    match v {
        Variability::Constant => "constant",
        Variability::Fixed => "fixed",
        Variability::Tunable => "tunable",
        Variability::Discrete => "discrete",
        Variability::Continuous => "continuous",
    }
}

pub(crate) fn initial_name(i: Initial) -> &'static str {
    match i {
        Initial::Exact => "exact",
        Initial::Approx => "approx",
        Initial::Calculated => "calculated",
    }
}

fn scalar_variable(v: &Variable) -> ScalarVariable {
    let kind = match v.kind {
        Kind::Real => TypeXml::Real(RealXml {
            unit: v.unit,
            display_unit: v.display_unit,
            min: v.min.map(format_real),
            max: v.max.map(format_real),
            start: v.start.map(format_real),
            // The table is ordered by value reference: index = value reference + 1.
            derivative: v.derivative_of.map(|state| state as usize + 1),
        }),
        Kind::Integer if v.enumeration.is_some() => TypeXml::Enumeration(EnumerationXml {
            declared_type: v.enumeration.map_or("", |e| e.name),
            start: v.start.map(|x| x as i64),
        }),
        Kind::Integer => TypeXml::Integer(IntegerXml {
            min: v.min.map(|x| x as i64),
            max: v.max.map(|x| x as i64),
            start: v.start.map(|x| x as i64),
        }),
        Kind::Boolean => TypeXml::Boolean(BooleanXml { start: v.start.map(|x| x != 0.0) }),
    };
    ScalarVariable {
        name: v.name,
        value_reference: v.value_reference,
        description: v.description,
        causality: causality_name(v.causality),
        variability: variability_name(v.variability),
        initial: v.initial.map(initial_name),
        kind,
    }
}

fn simple_type(e: &'static EnumerationType) -> SimpleTypeXml {
    SimpleTypeXml {
        name: e.name,
        description: e.description,
        enumeration: EnumerationTypeXml {
            items: e
                .items
                .iter()
                .map(|i| ItemXml { name: i.name, value: i.value, description: i.description })
                .collect(),
        },
    }
}

/// The 1-based indices of `variables` that pass `keep`, as FMI's `dependencies` lists them.
fn index_list(variables: &[Variable], keep: impl Fn(&Variable) -> bool) -> String {
    let indices: Vec<String> =
        variables.iter().enumerate().filter(|(_, v)| keep(v)).map(|(i, _)| (i + 1).to_string()).collect();
    indices.join(" ")
}

/// Value references as the 1-based indices of their variables.
fn index_of_references(variables: &[Variable], vrs: &[u32]) -> String {
    let indices: Vec<String> = vrs
        .iter()
        .filter_map(|&vr| variables.iter().position(|v| v.value_reference == vr))
        .map(|i| (i + 1).to_string())
        .collect();
    indices.join(" ")
}

fn model_structure(variables: &[Variable], model_exchange: Option<ModelExchange>) -> ModelStructure {
    let declared = model_exchange.map_or(&[][..], |m| m.derivative_dependencies);
    let is_state = |i: usize| variables.iter().any(|d| d.derivative_of == Some(i as u32));
    let states = index_list(variables, |v| is_state(v.value_reference as usize));
    // Co-simulation outputs change only inside fmi2DoStep: none depends directly on an
    // input, hence the empty dependency lists. With continuous states (Model Exchange) they
    // are functions of the states, still without direct feedthrough.
    let outputs: Vec<Unknown> = variables
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
        .map(|(i, _)| Unknown { index: i + 1, dependencies: Some(states.clone()) })
        .collect();
    // A derivative depends on the states and the inputs: the model's list where it declares
    // one (value references as 1-based indices), else none (all of them).
    let derivatives: Vec<Unknown> = variables
        .iter()
        .enumerate()
        .filter(|(_, v)| v.derivative_of.is_some())
        .enumerate()
        .map(|(k, (i, _))| Unknown {
            index: i + 1,
            dependencies: declared.get(k).map(|vrs| index_of_references(variables, vrs)),
        })
        .collect();
    // In initialization mode the knowns are the inputs and the variables with
    // initial="exact" (FMI 2.0 §2.2.8). Every such parameter is listed (a superset: an output
    // may not use them all), the inputs only where the output's value may depend on them.
    let is_parameter = |v: &Variable| v.causality != Causality::Input && v.initial == Some(Initial::Exact);
    let parameters_and_inputs = index_list(variables, |v| v.causality == Causality::Input || is_parameter(v));
    let parameters = index_list(variables, is_parameter);
    let initial_unknowns: Vec<Unknown> = variables
        .iter()
        .enumerate()
        .filter(|(i, v)| {
            (v.causality == Causality::Output && v.initial != Some(Initial::Exact))
                || v.causality == Causality::CalculatedParameter
                || ((is_state(*i) || v.derivative_of.is_some()) && v.initial != Some(Initial::Exact))
        })
        .map(|(i, v)| Unknown {
            index: i + 1,
            dependencies: Some(if v.initial_from_inputs { parameters_and_inputs.clone() } else { parameters.clone() }),
        })
        .collect();
    ModelStructure {
        outputs: (!outputs.is_empty()).then_some(Unknowns { unknowns: outputs }),
        derivatives: (!derivatives.is_empty()).then_some(Unknowns { unknowns: derivatives }),
        initial_unknowns: (!initial_unknowns.is_empty()).then_some(Unknowns { unknowns: initial_unknowns }),
    }
}

/// The complete `modelDescription.xml` text for a Co-Simulation model.
pub fn model_description_xml(info: &ModelInfo, variables: &[Variable]) -> Result<String, DescriptionError> {
    model_description_xml_with(info, variables, None)
}

/// The complete `modelDescription.xml` text, with a `<ModelExchange>` element beside the
/// Co-Simulation one if the model offers it.
pub fn model_description_xml_with(
    info: &ModelInfo,
    variables: &[Variable],
    model_exchange: Option<ModelExchange>,
) -> Result<String, DescriptionError> {
    check(variables)?;
    let doc = FmiModelDescription {
        fmi_version: "2.0",
        model_name: info.model_name,
        guid: crate::guid(info, variables),
        description: info.description,
        author: info.author,
        version: info.version,
        license: info.license,
        generation_tool: GENERATION_TOOL,
        variable_naming_convention: "structured",
        number_of_event_indicators: model_exchange.map_or(0, |m| m.number_of_event_indicators),
        model_exchange: model_exchange.map(|_| ModelExchangeXml {
            model_identifier: info.model_identifier,
            needs_execution_tool: false,
            completed_integrator_step_not_needed: true,
            can_be_instantiated_only_once_per_process: false,
            can_not_use_memory_management_functions: true,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
            provides_directional_derivative: model_exchange.is_some_and(|m| m.provides_directional_derivative),
        }),
        co_simulation: CoSimulation {
            model_identifier: info.model_identifier,
            needs_execution_tool: false,
            can_handle_variable_communication_step_size: true,
            can_interpolate_inputs: false,
            max_output_derivative_order: 0,
            can_run_asynchronuously: false,
            can_be_instantiated_only_once_per_process: false,
            can_not_use_memory_management_functions: true,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
            provides_directional_derivative: false,
        },
        unit_definitions: unit_definitions(variables),
        type_definitions: Some(enumeration_types(variables)?)
            .filter(|t| !t.is_empty())
            .map(|t| TypeDefinitions { types: t.into_iter().map(simple_type).collect() }),
        log_categories: LogCategories {
            categories: STANDARD_LOG_CATEGORIES
                .iter()
                .chain(info.log_categories)
                .map(|c| CategoryXml { name: c.name, description: category_description(c) })
                .collect(),
        },
        default_experiment: DefaultExperimentXml {
            start_time: format_real(info.default_experiment.start_time),
            stop_time: format_real(info.default_experiment.stop_time),
            step_size: format_real(info.default_experiment.step_size),
        },
        model_variables: ModelVariables { variables: variables.iter().map(scalar_variable).collect() },
        model_structure: model_structure(variables, model_exchange),
    };
    let mut body = String::new();
    let mut ser = quick_xml::se::Serializer::new(&mut body);
    ser.indent(' ', 2);
    doc.serialize(ser).map_err(|e| DescriptionError::Xml(e.to_string()))?;
    Ok(format!("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n{body}\n"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::variable::{EnumerationItem as I, EnumerationType as E};

    use crate::fixtures::{INFO, MODE};

    #[test]
    fn model_exchange_adds_its_element_the_derivatives_and_the_event_indicators() {
        let vars = [
            Variable::real("u", "m", "").input(0.0).with_value_reference(0),
            Variable::real("x", "m", "").with_value_reference(1),
            Variable::real("der(x)", "m/s", "").derivative_of(1).with_value_reference(2),
            Variable::real("y", "m", "").output().with_value_reference(3),
        ];
        let cs = model_description_xml(&INFO, &vars).unwrap();
        assert!(!cs.contains("<ModelExchange") && cs.contains("numberOfEventIndicators=\"0\""));
        let me = model_description_xml_with(&INFO, &vars, Some(ModelExchange::with_event_indicators(2))).unwrap();
        assert!(me.contains("<ModelExchange modelIdentifier=\"T\"") && me.contains("numberOfEventIndicators=\"2\""));
        assert!(me.find("<ModelExchange").unwrap() < me.find("<CoSimulation").unwrap(), "the schema's order");
        assert!(me.contains("derivative=\"2\""), "the state's 1-based index");
        let derivatives = &me[me.find("<Derivatives>").unwrap()..me.find("</Derivatives>").unwrap()];
        assert!(derivatives.contains("index=\"3\"") && !derivatives.contains("dependencies"));
        // The output depends on the state, not on the input; state and derivative are initial unknowns.
        assert!(me.contains("<Unknown index=\"4\" dependencies=\"2\"/>"), "{me}");
        let initial = &me[me.find("<InitialUnknowns>").unwrap()..];
        assert!(initial.contains("index=\"2\"") && initial.contains("index=\"3\""));
        // A derivative of a Boolean, or a Boolean derivative, is refused.
        let mut bad = vars;
        bad[1] = Variable::boolean("x", "").with_value_reference(1);
        assert!(matches!(model_description_xml(&INFO, &bad), Err(DescriptionError::Derivative("der(x)"))));
    }

    #[test]
    fn an_enumeration_is_declared_once_in_type_definitions_and_used_by_name() {
        let vars = [
            Variable::enumeration("m", &MODE, "d").parameter(1.0).with_value_reference(0),
            Variable::enumeration("n", &MODE, "d").parameter(0.0).with_value_reference(1),
        ];
        assert_eq!((vars[0].kind, vars[0].min, vars[0].max), (Kind::Integer, Some(0.0), Some(1.0)));
        let xml = model_description_xml(&INFO, &vars).unwrap();
        assert_eq!(xml.matches("<SimpleType name=\"Mode\"").count(), 1, "{xml}");
        assert!(xml.contains("<Item name=\"off\" value=\"0\" description=\"none\"/>"), "{xml}");
        assert!(xml.contains("<Enumeration declaredType=\"Mode\" start=\"1\"/>"), "{xml}");
        let (t, l) = (xml.find("<TypeDefinitions>").unwrap(), xml.find("<LogCategories>").unwrap());
        assert!(t < l, "TypeDefinitions precede LogCategories, as the schema orders them");
    }

    #[test]
    fn each_log_category_says_whether_logging_on_enables_it() {
        const OWN: ModelInfo =
            ModelInfo { log_categories: &[crate::LogCategory { name: "logOwn", description: "own" }], ..INFO };
        let xml = model_description_xml(&OWN, &[]).unwrap();
        assert!(xml.contains("name=\"logOwn\" description=\"own (on with loggingOn = true)\""), "{xml}");
        for c in STANDARD_LOG_CATEGORIES {
            let on = if c.name == TRACE_LOG_CATEGORY { "off" } else { "on" };
            let expected = format!("name=\"{}\" description=\"{} ({on} with loggingOn = true", c.name, c.description);
            assert!(xml.contains(&expected), "{expected} in {xml}");
        }
        assert!(STANDARD_LOG_CATEGORIES.iter().any(|c| c.name == TRACE_LOG_CATEGORY));
    }

    #[test]
    fn enumerations_with_gaps_duplicates_or_another_range_are_refused() {
        const GAP: E = E {
            name: "G",
            description: "",
            items: &[I { name: "a", value: 0, description: "" }, I { name: "b", value: 2, description: "" }],
        };
        const TWICE: E = E {
            name: "D",
            description: "",
            items: &[I { name: "a", value: 0, description: "" }, I { name: "a", value: 1, description: "" }],
        };
        const OTHER_MODE: E = E { name: "Mode", description: "other", items: MODE.items };
        for vars in [
            vec![Variable::enumeration("g", &GAP, "").parameter(0.0)],
            vec![Variable::enumeration("d", &TWICE, "").parameter(0.0)],
            vec![Variable::enumeration("m", &MODE, "").parameter(0.0).max(5.0)],
            vec![
                Variable::enumeration("m", &MODE, "").parameter(0.0),
                Variable::enumeration("o", &OTHER_MODE, "").parameter(0.0).with_value_reference(1),
            ],
        ] {
            assert!(check(&vars).is_err(), "{vars:?} accepted");
        }
        assert!(check(&[Variable::enumeration("m", &MODE, "").parameter(1.0)]).is_ok());
    }
}
