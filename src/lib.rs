//! msqs: the multisegmented, quasi-static (MSQS) mooring model of Masciola, Jonkman and
//! Robertson (2013), "Implementation of a Multisegmented, Quasi-Static Cable Model".
//!
//! Data flows one way: deck text -> [`deck::Deck`] -> system -> equilibrium -> solution.
//! This crate's core knows nothing of files, C pointers or FMI.
//!
//! One element, the paper's single-line example (l = 325 m, h = 350 m, L = 500 m):
//!
//! ```
//! use msqs::catenary::{LineProperties, Regime};
//! use msqs::element::{solve, ElementOptions};
//!
//! let line = LineProperties { L: 500.0, EA: 9.8175e9, W: 2877.245, CB: 0.0, anchor_on_seabed: false };
//! let s = solve(325.0, 350.0, &line, None, &ElementOptions::default()).unwrap();
//! assert_eq!(s.regime, Regime::FullySuspended);
//! assert!((s.H - 615_676.96).abs() < 0.1 && (s.V - 1_505_124.27).abs() < 0.1); // [N]
//! ```

pub mod banded;
pub mod body;
pub mod catenary;
pub mod deck;
pub mod element;
pub mod equilibrium;
pub mod fmi;
pub mod model;
pub mod numfmt;
pub mod profile;
pub mod stiffness;
pub mod tools;
pub mod utc;
pub mod vessel;
