//! Sampled line profiles in global coordinates: points x(s), z(s), T(s) of an element's
//! solved shape (paper Eqs. 1-10, [`crate::catenary::profile_point`]) placed along its
//! horizontal direction from its anchor node (Eq. 15).

use crate::catenary::{profile_point, LineProperties};
use crate::equilibrium::Solution;
use crate::model::System;

/// `n` points (evenly spaced in s, n >= 2) of element `index`'s profile in global
/// coordinates: s, x, y, z [m], T [N].
pub fn global_profile(
    system: &System,
    solution: &Solution,
    index: usize,
    n: usize,
) -> Vec<[f64; 5]> {
    (0..n)
        .map(|k| global_point(system, solution, index, n, k))
        .collect()
}

/// Point `k` of `n` (evenly spaced in s, n >= 2) of element `index`'s profile in global
/// coordinates: s, x, y, z [m], T [N].
pub fn global_point(
    system: &System,
    solution: &Solution,
    index: usize,
    n: usize,
    k: usize,
) -> [f64; 5] {
    let e = &system.elements[index];
    let state = &solution.elements[index];
    let props = LineProperties {
        L: state.L,
        ..e.properties
    };
    let anchor = solution.positions[e.anchor];
    let s = state.L * k as f64 / (n - 1) as f64;
    let q = profile_point(
        state.solution.H,
        state.solution.V,
        state.solution.regime,
        &props,
        state.l,
        s,
    );
    [
        s,
        anchor[0] + q.x * state.direction[0],
        anchor[1] + q.x * state.direction[1],
        anchor[2] + q.z,
        q.T,
    ]
}
