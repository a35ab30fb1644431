//! The subcommands of the `msqs` binary.
pub mod bench;
pub mod element;
pub mod plot;
pub mod solve;
pub mod stress;
