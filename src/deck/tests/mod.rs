//! Tests against the shared decks, malformed decks, and mutated decks.

mod decks;
mod errors;
mod fuzz;
