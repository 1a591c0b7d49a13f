//! The FMI 2.0 `modelDescription.xml` of this project's FMUs, derived from one Rust
//! declaration per model: the variable table (`Variable`), the model facts (`ModelInfo`),
//! the units they name (`units`), and from them the XML, the HTML documentation and the
//! interface fingerprint used as GUID.

mod c_header;
#[cfg(test)]
mod fixtures;
mod guid;
mod html;
pub mod units;
mod variable;
mod xml;
mod xml3;

pub use c_header::value_reference_header;
pub use guid::guid;
pub use html::documentation_html;
pub use variable::{
    Causality, DefaultExperiment, EnumerationItem, EnumerationType, Initial, Kind, LogCategory, ModelExchange,
    ModelInfo, Variability, Variable,
};
pub use xml::{
    check, format_real, model_description_xml, model_description_xml_with, DescriptionError, STANDARD_LOG_CATEGORIES,
    TRACE_LOG_CATEGORY,
};
pub use xml3::{
    build_description_xml, model_description_xml_fmi3, Fmi3Interfaces, PeriodicClock, FMI3_CLOCK_VALUE_REFERENCE,
    FMI3_TIME_VALUE_REFERENCE,
};
