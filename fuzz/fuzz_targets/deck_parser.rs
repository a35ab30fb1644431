//! Deck text -> `deck::parse` -> `Deck::expand_repeats` -> `System::from_deck` (a few
//! environments) -> each element solved at its deck positions. See `checks::check_deck`.
#![no_main]

use libfuzzer_sys::fuzz_target;

#[path = "../checks.rs"]
mod checks;

fuzz_target!(|data: &[u8]| {
    checks::check_deck(data);
});
