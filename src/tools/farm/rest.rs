//! One line at rest between two known positions (an element solve), and the sizing of a new
//! line's unstretched length to a target horizontal tension.
#![allow(non_snake_case)] // L, H, V, VA, W: the paper's symbols

use crate::catenary::{profile_point, LineProperties};
use crate::element::{self, ElementOptions, ElementSolution};
use crate::numfmt::Eng;

use super::error::FarmError;
use super::written::r9;

/// A line's state at rest between two known positions.
pub(super) struct AtRest {
    pub solution: ElementSolution,
    /// Horizontal and vertical span from the anchor end to the fairlead end [m].
    pub l: f64,
    pub h: f64,
    /// Unit plan direction from the anchor end to the fairlead end.
    pub direction: [f64; 2],
}

impl AtRest {
    /// The line's force on its fairlead end [N].
    pub fn fairlead_force(&self) -> [f64; 3] {
        let s = &self.solution;
        [-s.H * self.direction[0], -s.H * self.direction[1], -s.V]
    }

    /// The line's force on its anchor end [N].
    pub fn anchor_force(&self) -> [f64; 3] {
        let s = &self.solution;
        [s.HA * self.direction[0], s.HA * self.direction[1], s.VA]
    }
}

/// Solves one line between `anchor` and `fairlead` (positions) [m].
pub(super) fn at_rest(
    anchor: [f64; 3],
    fairlead: [f64; 3],
    p: &LineProperties,
) -> Result<AtRest, FarmError> {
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
    Ok(AtRest {
        solution,
        l,
        h,
        direction,
    })
}

/// The unstretched length at which the line over (l, h) pulls its fairlead with horizontal
/// tension `target` [N]: bisection on L (H falls as L grows), then rounded as written (r9).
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
    // Bracket: H(lo) > target > H(hi).
    let mut lo = chord;
    let mut k = 0;
    while solve_at(lo)?.H <= target {
        k += 1;
        lo = chord * (1.0 - 1e-3 * 2f64.powi(k));
        if k > 9 {
            return Err(FarmError::Line(format!(
                "{what}: even a line of {} m over a span of {} m (h = {} m) pulls with less \
                 than H = {} N",
                Eng(lo),
                Eng(l),
                Eng(h),
                Eng(target)
            )));
        }
    }
    let mut hi = chord * 1.001;
    k = 0;
    while solve_at(hi)?.H >= target {
        k += 1;
        hi = chord * (1.0 + 1e-3 * 2f64.powi(k));
        if k > 14 {
            return Err(FarmError::Line(format!(
                "{what}: even a line of {} m over a span of {} m (h = {} m) pulls with more \
                 than H = {} N",
                Eng(hi),
                Eng(l),
                Eng(h),
                Eng(target)
            )));
        }
    }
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

/// The lowest point of a line hanging free from its anchor end at height `z_anchor` [m].
pub(super) fn lowest_z(z_anchor: f64, s: &AtRest, p: &LineProperties) -> f64 {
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
