//! Tools built on the solver: the farm generator, the stress generator with its independent
//! checker, and generated benchmark decks. The solver core (deck, model, element,
//! equilibrium, stiffness, body, fmi) does not depend on them.

pub mod farm;
pub mod scenes;
pub mod stress;
