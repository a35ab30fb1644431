//! Random sequences of fmi2 calls through the C entry points, checked against the phase table.
//! See `fmi_calls::check_calls`.
#![no_main]

use libfuzzer_sys::fuzz_target;

#[path = "../fmi_calls.rs"]
mod fmi_calls;

fuzz_target!(|data: &[u8]| {
    fmi_calls::check_calls(data);
});
