//! Bytes -> (l, h, L, EA, W, CB, anchor on seabed, guess, options) -> `element::solve`. See
//! `checks::check_element` for the layout and the checks.
#![no_main]

use libfuzzer_sys::fuzz_target;

#[path = "../checks.rs"]
mod checks;

fuzz_target!(|data: &[u8]| {
    checks::check_element(data);
});
