//! msqs: the multisegmented, quasi-static (MSQS) mooring model of Masciola, Jonkman and
//! Robertson (2013), "Implementation of a Multisegmented, Quasi-Static Cable Model".
//!
//! Data flows one way: deck text -> [`deck::Deck`] -> system -> equilibrium -> solution.
//! This crate's core knows nothing of files, C pointers or FMI.

pub mod catenary;
pub mod deck;
pub mod element;
