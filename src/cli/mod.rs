//! The subcommands of the `msqs` binary.
#[macro_use]
pub mod output;
pub mod bench;
pub mod element;
pub mod plot;
pub mod solve;
pub mod stress;
