//! A small model the writers' unit tests describe.

use crate::variable::{DefaultExperiment, EnumerationItem as I, EnumerationType as E, ModelInfo};

pub const INFO: ModelInfo = ModelInfo {
    model_name: "T",
    model_identifier: "T",
    description: "",
    version: "1",
    author: "",
    license: "",
    default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 1.0, step_size: 1e-3 },
    log_categories: &[],
    documentation: "",
};

pub const MODE: E = E {
    name: "Mode",
    description: "how",
    items: &[I { name: "off", value: 0, description: "none" }, I { name: "on", value: 1, description: "all" }],
};
