//! The FMI 3.0 `modelDescription.xml` (fmi3ModelDescription.xsd) and
//! `sources/buildDescription.xml` of the same declaration that gives the FMI 2.0 one.
//!
//! What carries over unchanged: the variable names, their value references (FMI 3.0
//! reserves none, so the FMI 2.0 numbers are kept and a user's scripts work with both
//! archives), units, ranges, start values, causality, variability, initial, the log
//! categories. What FMI 3.0 types differently: Real becomes `Float64`, Integer `Int32`, an
//! enumeration is an `Enumeration` variable of an `EnumerationType`, and the model
//! structure names value references instead of 1-based indices.

use serde::Serialize;

use crate::variable::{Causality, EnumerationType, Initial, Kind, ModelExchange, ModelInfo, Variable};
use crate::xml::{
    causality_name, check, enumeration_types, format_real, initial_name, variability_name, DescriptionError,
    GENERATION_TOOL, STANDARD_LOG_CATEGORIES, TRACE_LOG_CATEGORY,
};

/// The name of the independent variable.
pub const TIME: &str = "time";

/// The value reference of the independent variable `time`. The variables FMI 3.0 has and
/// FMI 2.0 lacks (time, the clock, the event indicators) are numbered from here, far above
/// the declared variables, so that adding a variable to a model moves none of them.
pub const FMI3_TIME_VALUE_REFERENCE: u32 = 1_000_000;

/// The value reference of the clock or, in a Model Exchange archive, of the first event
/// indicator (an archive has one or the other).
pub const FMI3_CLOCK_VALUE_REFERENCE: u32 = FMI3_TIME_VALUE_REFERENCE + 1;

/// A periodic input clock whose ticks the importer (the scheduler) activates, one model
/// partition per tick: FMI 3.0 Scheduled Execution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PeriodicClock {
    pub name: &'static str,
    pub description: &'static str,
    /// The value reference of the clock: [`FMI3_CLOCK_VALUE_REFERENCE`].
    pub value_reference: u32,
    /// The period in seconds.
    pub interval: f64,
}

/// Which FMI 3.0 interfaces the archive declares besides Co-Simulation.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Fmi3Interfaces {
    pub model_exchange: Option<ModelExchange>,
    pub scheduled_execution: Option<PeriodicClock>,
}

/// The name of the `k`-th event indicator's variable (1-based, as FMI 3.0 counts them).
pub fn event_indicator_name(k: u32) -> String {
    format!("eventIndicator[{k}]")
}

#[derive(Serialize)]
#[serde(rename = "fmiModelDescription")]
struct Fmi3ModelDescription {
    #[serde(rename = "@fmiVersion")]
    fmi_version: &'static str,
    #[serde(rename = "@modelName")]
    model_name: &'static str,
    #[serde(rename = "@instantiationToken")]
    instantiation_token: String,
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
    #[serde(rename = "ModelExchange", skip_serializing_if = "Option::is_none")]
    model_exchange: Option<ModelExchange3>,
    #[serde(rename = "CoSimulation")]
    co_simulation: CoSimulation3,
    #[serde(rename = "ScheduledExecution", skip_serializing_if = "Option::is_none")]
    scheduled_execution: Option<ScheduledExecution3>,
    #[serde(rename = "UnitDefinitions", skip_serializing_if = "Option::is_none")]
    unit_definitions: Option<crate::xml::UnitDefinitions>,
    #[serde(rename = "TypeDefinitions", skip_serializing_if = "Option::is_none")]
    type_definitions: Option<TypeDefinitions3>,
    #[serde(rename = "LogCategories")]
    log_categories: LogCategories3,
    #[serde(rename = "DefaultExperiment")]
    default_experiment: DefaultExperiment3,
    #[serde(rename = "ModelVariables")]
    model_variables: ModelVariables3,
    #[serde(rename = "ModelStructure")]
    model_structure: ModelStructure3,
}

#[derive(Serialize)]
struct CoSimulation3 {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: &'static str,
    #[serde(rename = "@needsExecutionTool")]
    needs_execution_tool: bool,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess")]
    can_be_instantiated_only_once_per_process: bool,
    #[serde(rename = "@canGetAndSetFMUState")]
    can_get_and_set_fmu_state: bool,
    #[serde(rename = "@canSerializeFMUState")]
    can_serialize_fmu_state: bool,
    #[serde(rename = "@providesDirectionalDerivatives")]
    provides_directional_derivatives: bool,
    #[serde(rename = "@providesAdjointDerivatives")]
    provides_adjoint_derivatives: bool,
    #[serde(rename = "@providesPerElementDependencies")]
    provides_per_element_dependencies: bool,
    #[serde(rename = "@canHandleVariableCommunicationStepSize")]
    can_handle_variable_communication_step_size: bool,
    #[serde(rename = "@maxOutputDerivativeOrder")]
    max_output_derivative_order: u32,
    #[serde(rename = "@providesIntermediateUpdate")]
    provides_intermediate_update: bool,
    #[serde(rename = "@mightReturnEarlyFromDoStep")]
    might_return_early_from_do_step: bool,
    #[serde(rename = "@canReturnEarlyAfterIntermediateUpdate")]
    can_return_early_after_intermediate_update: bool,
    #[serde(rename = "@hasEventMode")]
    has_event_mode: bool,
    #[serde(rename = "@providesEvaluateDiscreteStates")]
    provides_evaluate_discrete_states: bool,
}

#[derive(Serialize)]
struct ModelExchange3 {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: &'static str,
    #[serde(rename = "@needsExecutionTool")]
    needs_execution_tool: bool,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess")]
    can_be_instantiated_only_once_per_process: bool,
    #[serde(rename = "@canGetAndSetFMUState")]
    can_get_and_set_fmu_state: bool,
    #[serde(rename = "@canSerializeFMUState")]
    can_serialize_fmu_state: bool,
    #[serde(rename = "@providesDirectionalDerivatives")]
    provides_directional_derivatives: bool,
    #[serde(rename = "@providesAdjointDerivatives")]
    provides_adjoint_derivatives: bool,
    #[serde(rename = "@providesPerElementDependencies")]
    provides_per_element_dependencies: bool,
    #[serde(rename = "@needsCompletedIntegratorStep")]
    needs_completed_integrator_step: bool,
    #[serde(rename = "@providesEvaluateDiscreteStates")]
    provides_evaluate_discrete_states: bool,
}

#[derive(Serialize)]
struct ScheduledExecution3 {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: &'static str,
    #[serde(rename = "@needsExecutionTool")]
    needs_execution_tool: bool,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess")]
    can_be_instantiated_only_once_per_process: bool,
    #[serde(rename = "@canGetAndSetFMUState")]
    can_get_and_set_fmu_state: bool,
    #[serde(rename = "@canSerializeFMUState")]
    can_serialize_fmu_state: bool,
}

#[derive(Serialize)]
struct TypeDefinitions3 {
    #[serde(rename = "EnumerationType")]
    types: Vec<EnumerationType3>,
}

#[derive(Serialize)]
struct EnumerationType3 {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@description")]
    description: &'static str,
    #[serde(rename = "Item")]
    items: Vec<Item3>,
}

#[derive(Serialize)]
struct Item3 {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@value")]
    value: i32,
    #[serde(rename = "@description")]
    description: &'static str,
}

#[derive(Serialize)]
struct LogCategories3 {
    #[serde(rename = "Category")]
    categories: Vec<Category3>,
}

#[derive(Serialize)]
struct Category3 {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@description")]
    description: String,
}

#[derive(Serialize)]
struct DefaultExperiment3 {
    #[serde(rename = "@startTime")]
    start_time: String,
    #[serde(rename = "@stopTime")]
    stop_time: String,
    #[serde(rename = "@stepSize")]
    step_size: String,
}

#[derive(Serialize)]
struct ModelVariables3 {
    #[serde(rename = "$value")]
    variables: Vec<Variable3>,
}

/// One variable element; the element name is its type, the attributes are those of
/// [`Attributes`] that apply to it.
#[derive(Serialize)]
enum Variable3 {
    Float64(Attributes),
    Int32(Attributes),
    Boolean(Attributes),
    Enumeration(Attributes),
    Clock(Attributes),
}

#[derive(Serialize, Default)]
struct Attributes {
    #[serde(rename = "@name")]
    name: std::borrow::Cow<'static, str>,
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
    #[serde(rename = "@declaredType", skip_serializing_if = "Option::is_none")]
    declared_type: Option<&'static str>,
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
    /// The value reference of the state this is the derivative of.
    #[serde(rename = "@derivative", skip_serializing_if = "Option::is_none")]
    derivative: Option<u32>,
    #[serde(rename = "@intervalVariability", skip_serializing_if = "Option::is_none")]
    interval_variability: Option<&'static str>,
    #[serde(rename = "@intervalDecimal", skip_serializing_if = "Option::is_none")]
    interval_decimal: Option<String>,
}

#[derive(Serialize)]
struct ModelStructure3 {
    #[serde(rename = "Output")]
    outputs: Vec<Unknown3>,
    #[serde(rename = "ContinuousStateDerivative")]
    derivatives: Vec<Unknown3>,
    #[serde(rename = "InitialUnknown")]
    initial_unknowns: Vec<Unknown3>,
    #[serde(rename = "EventIndicator")]
    event_indicators: Vec<Unknown3>,
}

#[derive(Serialize)]
struct Unknown3 {
    #[serde(rename = "@valueReference")]
    value_reference: u32,
    /// Absent: it may depend on every known.
    #[serde(rename = "@dependencies", skip_serializing_if = "Option::is_none")]
    dependencies: Option<String>,
}

/// As in FMI 2.0, naming the FMI 3.0 function that turns the trace on.
fn category_description(c: &crate::LogCategory) -> String {
    if c.name == TRACE_LOG_CATEGORY {
        format!("{} (off with loggingOn = true; fmi3SetDebugLogging turns it on)", c.description)
    } else {
        format!("{} (on with loggingOn = true)", c.description)
    }
}

fn common(v: &Variable) -> Attributes {
    Attributes {
        name: v.name.into(),
        value_reference: v.value_reference,
        description: v.description,
        causality: causality_name(v.causality),
        variability: variability_name(v.variability),
        initial: v.initial.map(initial_name),
        ..Attributes::default()
    }
}

fn variable(v: &Variable) -> Variable3 {
    let int = |x: f64| (x as i64).to_string();
    match v.kind {
        Kind::Real => Variable3::Float64(Attributes {
            unit: v.unit,
            display_unit: v.display_unit,
            min: v.min.map(format_real),
            max: v.max.map(format_real),
            start: v.start.map(format_real),
            derivative: v.derivative_of,
            ..common(v)
        }),
        Kind::Integer => match v.enumeration {
            Some(e) => {
                Variable3::Enumeration(Attributes { declared_type: Some(e.name), start: v.start.map(int), ..common(v) })
            }
            None => Variable3::Int32(Attributes {
                min: v.min.map(int),
                max: v.max.map(int),
                start: v.start.map(int),
                ..common(v)
            }),
        },
        Kind::Boolean => Variable3::Boolean(Attributes { start: v.start.map(|x| (x != 0.0).to_string()), ..common(v) }),
    }
}

fn enumeration_type(e: &'static EnumerationType) -> EnumerationType3 {
    EnumerationType3 {
        name: e.name,
        description: e.description,
        items: e.items.iter().map(|i| Item3 { name: i.name, value: i.value, description: i.description }).collect(),
    }
}

/// The value references of `variables` that pass `keep`, as FMI 3.0 `dependencies` lists them.
fn reference_list(variables: &[Variable], keep: impl Fn(&Variable) -> bool) -> String {
    let refs: Vec<String> = variables.iter().filter(|v| keep(v)).map(|v| v.value_reference.to_string()).collect();
    refs.join(" ")
}

/// `indicators`: the value references of the event indicators' variables.
fn model_structure(variables: &[Variable], indicators: &[u32], declared: &[&[u32]]) -> ModelStructure3 {
    let is_state = |v: &Variable| variables.iter().any(|d| d.derivative_of == Some(v.value_reference));
    // As in FMI 2.0: outputs change only inside a step, so none depends directly on an input;
    // with continuous states (Model Exchange) they are functions of the states.
    let states = reference_list(variables, is_state);
    let outputs = variables
        .iter()
        .filter(|v| v.causality == Causality::Output)
        .map(|v| Unknown3 { value_reference: v.value_reference, dependencies: Some(states.clone()) })
        .collect();
    // A derivative depends on the states and the inputs: the model's list where it declares
    // one, else none (all of them).
    let derivatives = variables
        .iter()
        .filter(|v| v.derivative_of.is_some())
        .enumerate()
        .map(|(k, v)| Unknown3 {
            value_reference: v.value_reference,
            dependencies: declared.get(k).map(|vrs| vrs.iter().map(u32::to_string).collect::<Vec<_>>().join(" ")),
        })
        .collect();
    let is_parameter = |v: &Variable| v.causality != Causality::Input && v.initial == Some(Initial::Exact);
    let parameters_and_inputs = reference_list(variables, |v| v.causality == Causality::Input || is_parameter(v));
    let parameters = reference_list(variables, is_parameter);
    let initial_unknowns = variables
        .iter()
        .filter(|v| {
            (v.causality == Causality::Output && v.initial != Some(Initial::Exact))
                || v.causality == Causality::CalculatedParameter
                || ((is_state(v) || v.derivative_of.is_some()) && v.initial != Some(Initial::Exact))
        })
        .map(|v| Unknown3 {
            value_reference: v.value_reference,
            dependencies: Some(if v.initial_from_inputs { parameters_and_inputs.clone() } else { parameters.clone() }),
        })
        .collect();
    let event_indicators = indicators.iter().map(|&vr| Unknown3 { value_reference: vr, dependencies: None }).collect();
    ModelStructure3 { outputs, derivatives, initial_unknowns, event_indicators }
}

fn serialize(doc: &impl Serialize) -> Result<String, DescriptionError> {
    let mut body = String::new();
    let mut ser = quick_xml::se::Serializer::new(&mut body);
    ser.indent(' ', 2);
    doc.serialize(ser).map_err(|e| DescriptionError::Xml(e.to_string()))?;
    Ok(format!("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n{body}\n"))
}

/// The complete FMI 3.0 `modelDescription.xml` text for a model. The instantiation token is
/// the same fingerprint of the declaration as the FMI 2.0 GUID.
pub fn model_description_xml_fmi3(
    info: &ModelInfo,
    variables: &[Variable],
    interfaces: Fmi3Interfaces,
) -> Result<String, DescriptionError> {
    check(variables)?;
    if variables.len() >= FMI3_TIME_VALUE_REFERENCE as usize {
        return Err(DescriptionError::Xml(format!(
            "{} variables reach the value references of FMI 3.0's time and clock ({FMI3_TIME_VALUE_REFERENCE})",
            variables.len()
        )));
    }
    if let Some(clock) = interfaces.scheduled_execution {
        if clock.value_reference != FMI3_CLOCK_VALUE_REFERENCE {
            return Err(DescriptionError::ValueReference {
                variable: clock.name,
                expected: FMI3_CLOCK_VALUE_REFERENCE,
                found: clock.value_reference,
            });
        }
        if !(clock.interval > 0.0 && clock.interval.is_finite()) {
            return Err(DescriptionError::Xml(format!(
                "clock {}: interval {} is not positive",
                clock.name, clock.interval
            )));
        }
        if variables.iter().any(|v| v.name == clock.name) {
            return Err(DescriptionError::DuplicateName(clock.name));
        }
    }
    if variables.iter().any(|v| v.name == TIME) {
        return Err(DescriptionError::DuplicateName(TIME));
    }
    let types = enumeration_types(variables)?;
    // FMI 3.0 asks for exactly one independent variable; its value reference is fixed apart
    // from the declared variables, so that theirs stay the FMI 2.0 numbers.
    let mut model_variables = vec![Variable3::Float64(Attributes {
        name: TIME.into(),
        value_reference: FMI3_TIME_VALUE_REFERENCE,
        description: "Simulation time",
        causality: "independent",
        variability: "continuous",
        ..Attributes::default()
    })];
    model_variables.extend(variables.iter().map(variable));
    // The event indicators are variables in FMI 3.0: after the independent variable, where a
    // clock would be (an archive has one or the other).
    let n_indicators = interfaces.model_exchange.map_or(0, |m| m.number_of_event_indicators);
    if n_indicators > 0 && interfaces.scheduled_execution.is_some() {
        return Err(DescriptionError::Xml("event indicators and a clock would share value references".into()));
    }
    let indicators: Vec<u32> = (0..n_indicators).map(|k| FMI3_CLOCK_VALUE_REFERENCE + k).collect();
    for (k, &vr) in indicators.iter().enumerate() {
        let name = event_indicator_name(k as u32 + 1);
        if variables.iter().any(|v| v.name == name) {
            return Err(DescriptionError::Xml(format!("variable name '{name}' is reserved for an event indicator")));
        }
        model_variables.push(Variable3::Float64(Attributes {
            name: name.into(),
            value_reference: vr,
            description: "An event indicator of fmi3GetEventIndicators: a sign change is a state event",
            causality: "local",
            variability: "continuous",
            ..Attributes::default()
        }));
    }
    if let Some(clock) = interfaces.scheduled_execution {
        model_variables.push(Variable3::Clock(Attributes {
            name: clock.name.into(),
            value_reference: clock.value_reference,
            description: clock.description,
            causality: "input",
            variability: "discrete",
            interval_variability: Some("constant"),
            interval_decimal: Some(format_real(clock.interval)),
            ..Attributes::default()
        }));
    }
    let doc = Fmi3ModelDescription {
        fmi_version: "3.0",
        model_name: info.model_name,
        instantiation_token: crate::guid(info, variables),
        description: info.description,
        author: info.author,
        version: info.version,
        license: info.license,
        generation_tool: GENERATION_TOOL,
        variable_naming_convention: "structured",
        model_exchange: interfaces.model_exchange.map(|_| ModelExchange3 {
            model_identifier: info.model_identifier,
            needs_execution_tool: false,
            can_be_instantiated_only_once_per_process: false,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
            provides_directional_derivatives: interfaces
                .model_exchange
                .is_some_and(|m| m.provides_directional_derivative),
            provides_adjoint_derivatives: false,
            provides_per_element_dependencies: false,
            needs_completed_integrator_step: false,
            provides_evaluate_discrete_states: false,
        }),
        co_simulation: CoSimulation3 {
            model_identifier: info.model_identifier,
            needs_execution_tool: false,
            can_be_instantiated_only_once_per_process: false,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
            provides_directional_derivatives: false,
            provides_adjoint_derivatives: false,
            provides_per_element_dependencies: false,
            can_handle_variable_communication_step_size: true,
            max_output_derivative_order: 0,
            provides_intermediate_update: false,
            might_return_early_from_do_step: false,
            can_return_early_after_intermediate_update: false,
            has_event_mode: false,
            provides_evaluate_discrete_states: false,
        },
        scheduled_execution: interfaces.scheduled_execution.map(|_| ScheduledExecution3 {
            model_identifier: info.model_identifier,
            needs_execution_tool: false,
            can_be_instantiated_only_once_per_process: false,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
        }),
        unit_definitions: crate::xml::unit_definitions(variables),
        type_definitions: (!types.is_empty())
            .then(|| TypeDefinitions3 { types: types.into_iter().map(enumeration_type).collect() }),
        log_categories: LogCategories3 {
            categories: STANDARD_LOG_CATEGORIES
                .iter()
                .chain(info.log_categories)
                .map(|c| Category3 { name: c.name, description: category_description(c) })
                .collect(),
        },
        default_experiment: DefaultExperiment3 {
            start_time: format_real(info.default_experiment.start_time),
            stop_time: format_real(info.default_experiment.stop_time),
            step_size: format_real(info.default_experiment.step_size),
        },
        model_variables: ModelVariables3 { variables: model_variables },
        model_structure: model_structure(
            variables,
            &indicators,
            interfaces.model_exchange.map_or(&[][..], |m| m.derivative_dependencies),
        ),
    };
    serialize(&doc)
}

#[derive(Serialize)]
#[serde(rename = "fmiBuildDescription")]
struct BuildDescription {
    #[serde(rename = "@fmiVersion")]
    fmi_version: &'static str,
    #[serde(rename = "BuildConfiguration")]
    configuration: BuildConfiguration,
}

#[derive(Serialize)]
struct BuildConfiguration {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: &'static str,
    #[serde(rename = "@description")]
    description: String,
}

/// `sources/buildDescription.xml`: the archive carries compiled binaries only (the model is
/// Rust, built with cargo from its repository), so the one build configuration names the
/// model identifier and says how the binaries were made, with no C source file set.
pub fn build_description_xml(info: &ModelInfo) -> Result<String, DescriptionError> {
    serialize(&BuildDescription {
        fmi_version: "3.0",
        configuration: BuildConfiguration {
            model_identifier: info.model_identifier,
            description: format!(
                "{} is written in Rust; its binaries are built with cargo (release, the FMI 3.0 exports of the fmu crate). \
                 The archive ships no C sources to rebuild from.",
                info.model_identifier
            ),
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::fixtures::{INFO, MODE};

    fn vars() -> [Variable; 5] {
        [
            Variable::real("u", "m", "in").input(0.5).with_value_reference(0),
            Variable::real("k", "1", "gain").parameter(2.0).with_value_reference(1),
            Variable::integer("n", "count").parameter(3.0).range(1.0, 9.0).with_value_reference(2),
            Variable::enumeration("mode", &MODE, "m").parameter(1.0).with_value_reference(3),
            Variable::boolean("on", "flag").output().initially_from_parameters().with_value_reference(4),
        ]
    }

    #[test]
    fn the_types_follow_the_declared_kinds_with_the_fmi2_value_references() {
        let xml = model_description_xml_fmi3(&INFO, &vars(), Fmi3Interfaces::default()).unwrap();
        assert!(
            xml.contains("fmiVersion=\"3.0\"")
                && xml.contains(&format!("instantiationToken=\"{}\"", crate::guid(&INFO, &vars()))),
            "{xml}"
        );
        assert!(xml.contains("<Float64 name=\"u\" valueReference=\"0\""), "{xml}");
        assert!(xml.contains("<Int32 name=\"n\" valueReference=\"2\""), "{xml}");
        assert!(
            xml.contains("<Enumeration name=\"mode\" valueReference=\"3\"") && xml.contains("declaredType=\"Mode\""),
            "{xml}"
        );
        assert!(xml.contains("<Boolean name=\"on\" valueReference=\"4\""), "{xml}");
        assert_eq!(xml.matches("<EnumerationType name=\"Mode\"").count(), 1, "{xml}");
        // The output depends on the parameters only: value references 1, 2, 3, not the input 0.
        assert!(xml.contains("<InitialUnknown valueReference=\"4\" dependencies=\"1 2 3\"/>"), "{xml}");
        assert!(xml.contains("<Output valueReference=\"4\" dependencies=\"\"/>"), "{xml}");
        assert!(!xml.contains("ScheduledExecution") && !xml.contains("fmi2"), "{xml}");
    }

    #[test]
    fn a_clock_takes_its_fixed_value_reference_and_declares_scheduled_execution() {
        let clock = PeriodicClock {
            name: "tick",
            description: "",
            value_reference: FMI3_CLOCK_VALUE_REFERENCE,
            interval: 0.002,
        };
        let xml = model_description_xml_fmi3(
            &INFO,
            &vars(),
            Fmi3Interfaces { scheduled_execution: Some(clock), ..Fmi3Interfaces::default() },
        )
        .unwrap();
        assert!(xml.contains("<ScheduledExecution modelIdentifier=\"T\""), "{xml}");
        assert!(
            xml.contains(
                "<Float64 name=\"time\" valueReference=\"1000000\" description=\"Simulation time\" causality=\"independent\""
            ),
            "{xml}"
        );
        assert!(
            xml.contains("<Clock name=\"tick\" valueReference=\"1000001\"")
                && xml.contains("intervalDecimal=\"0.002\""),
            "{xml}"
        );
        for bad in [
            PeriodicClock { value_reference: 5, ..clock },
            PeriodicClock { value_reference: 6, ..clock },
            PeriodicClock { interval: 0.0, ..clock },
            PeriodicClock { name: "u", ..clock },
        ] {
            assert!(
                model_description_xml_fmi3(
                    &INFO,
                    &vars(),
                    Fmi3Interfaces { scheduled_execution: Some(bad), ..Fmi3Interfaces::default() }
                )
                .is_err(),
                "{bad:?}"
            );
        }
    }

    #[test]
    fn model_exchange_adds_its_element_the_derivatives_and_the_event_indicator_variables() {
        let vars = [
            Variable::real("u", "N", "").input(0.0).with_value_reference(0),
            Variable::real("x", "m", "").output().with_value_reference(1),
            Variable::real("der(x)", "m/s", "").derivative_of(1).with_value_reference(2),
        ];
        let me = Fmi3Interfaces { model_exchange: Some(ModelExchange::with_event_indicators(2)), ..Default::default() };
        let xml = model_description_xml_fmi3(&INFO, &vars, me).unwrap();
        assert!(xml.contains("<ModelExchange modelIdentifier=\"T\""), "{xml}");
        assert!(xml.find("<ModelExchange").unwrap() < xml.find("<CoSimulation").unwrap(), "the schema's order");
        assert!(xml.contains("needsCompletedIntegratorStep=\"false\""), "{xml}");
        // FMI 3.0 names the state by value reference.
        let der = &xml[xml.find("<Float64 name=\"der(x)\"").unwrap()..];
        assert!(der[..der.find("/>").unwrap()].contains("derivative=\"1\""), "{xml}");
        // The indicators follow time's fixed value reference, listed in the model structure after
        // the initial unknowns.
        for (k, vr) in [(1, 1_000_001), (2, 1_000_002)] {
            assert!(xml.contains(&format!("<Float64 name=\"eventIndicator[{k}]\" valueReference=\"{vr}\"")), "{xml}");
            assert!(xml.contains(&format!("<EventIndicator valueReference=\"{vr}\"/>")), "{xml}");
        }
        assert!(xml.contains("<ContinuousStateDerivative valueReference=\"2\"/>"), "{xml}");
        assert!(xml.contains("<Output valueReference=\"1\" dependencies=\"1\"/>"), "the output is a state: {xml}");
        let structure = &xml[xml.find("<ModelStructure>").unwrap()..];
        let at = |tag: &str| structure.find(tag).unwrap();
        assert!(
            at("<Output") < at("<ContinuousStateDerivative")
                && at("<ContinuousStateDerivative") < at("<InitialUnknown")
        );
        assert!(at("<InitialUnknown") < at("<EventIndicator"), "{structure}");
        // Without Model Exchange: no element, no indicators; indicators and a clock cannot share.
        let cs = model_description_xml_fmi3(&INFO, &vars, Fmi3Interfaces::default()).unwrap();
        assert!(!cs.contains("<ModelExchange") && !cs.contains("eventIndicator"), "{cs}");
        let clock = PeriodicClock {
            name: "tick",
            description: "",
            value_reference: FMI3_CLOCK_VALUE_REFERENCE,
            interval: 0.002,
        };
        assert!(model_description_xml_fmi3(&INFO, &vars, Fmi3Interfaces { scheduled_execution: Some(clock), ..me })
            .is_err());
    }

    #[test]
    fn declared_derivative_dependencies_and_directional_derivatives_reach_both_descriptions() {
        let vars = [
            Variable::real("u", "N", "").input(0.0).with_value_reference(0),
            Variable::real("x", "m", "").with_value_reference(1),
            Variable::real("der(x)", "m/s", "").derivative_of(1).with_value_reference(2),
        ];
        let me = ModelExchange {
            number_of_event_indicators: 0,
            provides_directional_derivative: true,
            derivative_dependencies: &[&[1, 0]],
        };
        let xml =
            model_description_xml_fmi3(&INFO, &vars, Fmi3Interfaces { model_exchange: Some(me), ..Default::default() })
                .unwrap();
        assert!(xml.contains("<ContinuousStateDerivative valueReference=\"2\" dependencies=\"1 0\"/>"), "{xml}");
        let element = &xml[xml.find("<ModelExchange").unwrap()..xml.find("<CoSimulation").unwrap()];
        assert!(element.contains("providesDirectionalDerivatives=\"true\""), "{element}");
        let cs = &xml[xml.find("<CoSimulation").unwrap()..];
        assert!(cs[..cs.find('>').unwrap()].contains("providesDirectionalDerivatives=\"false\""), "{cs}");
        // FMI 2.0 lists them by 1-based index: value references 1 and 0 are indices 2 and 1.
        let xml = crate::model_description_xml_with(&INFO, &vars, Some(me)).unwrap();
        assert!(xml.contains("<Unknown index=\"3\" dependencies=\"2 1\"/>"), "{xml}");
        let element = &xml[xml.find("<ModelExchange").unwrap()..xml.find("<CoSimulation").unwrap()];
        assert!(element.contains("providesDirectionalDerivative=\"true\""), "{element}");
        let cs = &xml[xml.find("<CoSimulation").unwrap()..];
        assert!(cs[..cs.find('>').unwrap()].contains("providesDirectionalDerivative=\"false\""), "{cs}");
    }
}
