//! One static archive holding both models: two Rust static libraries cannot link into one
//! C program (each carries its own copy of the standard library and of the shared crates),
//! so this crate links the two model crates once and re-exports nothing of its own. Their
//! `extern "C"` functions (`CranePlant_fmi2*`, `CraneController_fmi2*`,
//! `crane_controller_*`) are the archive's interface.

// Referenced so that the linker keeps both crates' exported functions.
pub use crane_controller as controller;
pub use crane_plant as plant;
