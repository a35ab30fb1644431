//! The integration tests: one binary, one module per subject.
mod bodies;
mod cli;
mod contact;
mod element_properties;
mod element_reference;
mod farm;
mod fmu_cli;
mod fmu_instance;
mod fuzz_corpus;
mod stiffness;
mod stress;
mod system_properties;
mod system_reference;
