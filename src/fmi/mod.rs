//! The FMU: the variable table, the instance state machine, saved states, and the C exports.
//! Only `export.rs` has `unsafe` and `extern "C"`.
pub mod derivatives;
pub mod description;
pub mod export;
pub mod instance;
pub mod state;
pub mod structure;
pub mod variables;
