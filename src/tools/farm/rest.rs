//! One line at rest between two known positions (an element solve), and the sizing of a new
//! line's unstretched length to a target horizontal tension.

use crate::catenary::{profile_point, LineProperties};
use crate::element::{self, ElementOptions, ElementSolution};
use crate::equilibrium::ElementState;
use crate::numfmt::Eng;

use super::error::FarmError;
use super::written::r9;
use super::{GridAxis, LineKind, Sizing};

/// Solves one line between `anchor` and `fairlead` (positions) [m].
pub(super) fn at_rest(
    anchor: [f64; 3],
    fairlead: [f64; 3],
    p: &LineProperties,
) -> Result<ElementState, FarmError> {
    let (dx, dy) = (fairlead[0] - anchor[0], fairlead[1] - anchor[1]);
    let l = dx.hypot(dy);
    let h = fairlead[2] - anchor[2];
    let direction = if l > 0.0 {
        [dx / l, dy / l]
    } else {
        [1.0, 0.0]
    };
    let solution = element::solve(l, h, p, None, &ElementOptions::default()).map_err(|e| {
        FarmError::Line(format!(
            "a line of L = {} m over l = {} m, h = {} m: {e}",
            Eng(p.L),
            Eng(l),
            Eng(h)
        ))
    })?;
    Ok(ElementState {
        l,
        h,
        direction,
        L: p.L,
        solution,
    })
}

/// The sizing of a line of `kind` (along `axis`, for platform line `platform_line`) in its
/// rest state `s`, sized for horizontal tension `target` [N]: its length and H from the state,
/// its fairlead tension, and no lowest point, sag, clearance or buoy (a line that hangs free
/// sets those).
pub(super) fn sizing(
    kind: LineKind,
    axis: Option<GridAxis>,
    platform_line: usize,
    s: &ElementState,
    target: f64,
) -> Sizing {
    Sizing {
        kind,
        axis,
        platform_line,
        count: 0,
        span: s.l,
        h: s.h,
        length: s.L,
        H: s.solution.H,
        target_H: target,
        fairlead_tension: s.solution.fairlead_tension(),
        lowest_z: None,
        sag: None,
        clearance: None,
        buoy: None,
    }
}

/// The unstretched length at which the line over (l, h) pulls its fairlead with horizontal
/// tension `target` [N]: bisection on L (H falls as L grows), then rounded as written (r9).
#[allow(non_snake_case)] // L: the paper's unstretched length
pub(super) fn size_length(
    l: f64,
    h: f64,
    p: &LineProperties,
    target: f64,
    what: &str,
) -> Result<(f64, ElementSolution), FarmError> {
    let opts = ElementOptions::default();
    let solve_at = |L: f64| {
        element::solve(l, h, &LineProperties { L, ..*p }, None, &opts).map_err(|e| {
            FarmError::Line(format!(
                "{what}: no line of L = {} m over l = {} m, h = {} m: {e}",
                Eng(L),
                Eng(l),
                Eng(h)
            ))
        })
    };
    let chord = l.hypot(h);
    if chord <= 0.0 {
        return Err(FarmError::Line(format!("{what}: its ends coincide")));
    }
    // Bracket: H(lo) > target > H(hi), stepping away from the chord by 1e-3 2^k of it.
    let beyond = |L: f64, than: &str| {
        FarmError::Line(format!(
            "{what}: even a line of {} m over a span of {} m (h = {} m) pulls with {than} than \
             H = {} N",
            Eng(L),
            Eng(l),
            Eng(h),
            Eng(target)
        ))
    };
    let mut lo = chord;
    step_while(
        &mut lo,
        |k| chord * (1.0 - 1e-3 * 2f64.powi(k)),
        9,
        |L| Ok(solve_at(L)?.H <= target),
        |L| beyond(L, "less"),
    )?;
    let mut hi = chord * 1.001;
    step_while(
        &mut hi,
        |k| chord * (1.0 + 1e-3 * 2f64.powi(k)),
        14,
        |L| Ok(solve_at(L)?.H >= target),
        |L| beyond(L, "more"),
    )?;
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if solve_at(mid)?.H > target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let L = r9(0.5 * (lo + hi));
    Ok((L, solve_at(L)?))
}

/// Moves `x` to `next(k)`, k = 1, 2, ..., while `go_on(x)`; after `max_k` steps, the error
/// `fail(x)`.
fn step_while(
    x: &mut f64,
    next: impl Fn(i32) -> f64,
    max_k: i32,
    mut go_on: impl FnMut(f64) -> Result<bool, FarmError>,
    fail: impl Fn(f64) -> FarmError,
) -> Result<(), FarmError> {
    let mut k = 0;
    while go_on(*x)? {
        k += 1;
        *x = next(k);
        if k > max_k {
            return Err(fail(*x));
        }
    }
    Ok(())
}

/// The lowest point of a line hanging free from its anchor end at height `z_anchor` [m].
pub(super) fn lowest_z(z_anchor: f64, s: &ElementState, p: &LineProperties) -> f64 {
    let sol = &s.solution;
    let ends = z_anchor.min(z_anchor + s.h);
    if p.W <= 0.0 {
        return ends;
    }
    // The vertical tension vanishes at s0 = -VA / W from the anchor.
    let s0 = -sol.VA / p.W;
    if s0 <= 0.0 || s0 >= p.L {
        return ends;
    }
    let q = profile_point(sol.H, sol.V, sol.regime, p, s.l, s0);
    ends.min(z_anchor + q.z)
}
