//! The subcommands of the `msqs` binary.
#[macro_use]
pub mod output;
pub mod bench;
pub mod element;
pub mod farm;
pub mod fmu;
pub mod plot;
#[cfg(feature = "png")]
pub mod png;
pub mod solve;
pub mod stress;

/// At most this many `--profile` points per element: 1 cm apart on a 1 km line, far finer
/// than a catenary needs; it bounds the output (the JSON of `msqs solve` is written as it is
/// made, so the points cost no memory there; `msqs element` holds them, about 2 kB each).
pub const MAX_PROFILE_POINTS: usize = 100_000;

/// The error for a `--profile N` outside 2..=[`MAX_PROFILE_POINTS`].
pub fn check_profile(n: Option<usize>) -> Result<(), String> {
    match n {
        Some(n) if n < 2 => Err(format!("--profile needs at least 2 points, got {n}")),
        Some(n) if n > MAX_PROFILE_POINTS => Err(format!(
            "--profile {n}: at most {MAX_PROFILE_POINTS} points per element"
        )),
        _ => Ok(()),
    }
}
