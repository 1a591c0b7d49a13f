//! The FMI 3.0 boundary beside the FMI 2.0 one: the same instances, values, checks and FMU
//! states behind the `fmi3*` C signatures ([`export_fmi3!`](crate::export_fmi3)).

mod call;
mod export;
pub mod ffi;
pub mod machine;
pub mod model_exchange;
pub mod scheduled;
mod state;
pub mod types;
mod values;
