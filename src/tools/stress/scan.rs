//! Independent evidence that a model has no equilibrium: every Connect node pinned at a
//! ladder of heights above the seabed and the rest solved and checked, which shows a buoy
//! that is pulled down at every height (a line from it sags through the seabed).

use std::fmt;

use crate::deck::NodeKind;
use crate::equilibrium::{Equilibrium, Solution, SolveError};
use crate::model::{Axis, System, Unknown};

use super::check::check;

/// Why the height scan shows nothing.
#[derive(Debug, Clone, PartialEq)]
pub enum ScanError {
    /// No fairlead is above the seabed, so there is no height to scan up to.
    NoFairleadAbove,
    /// The solve with the Connect nodes pinned at `height` [m] failed.
    Unsolved { height: f64, error: SolveError },
    /// The solution with the Connect nodes pinned at `height` [m] does not verify.
    Unverified { height: f64, problems: Vec<String> },
    /// Every height solved and no buoy is pulled down at all of them: per height [m], the
    /// vertical force that holds each Connect node there [N].
    NoBuoyWithoutEquilibrium { forces: Vec<(f64, Vec<f64>)> },
}

impl fmt::Display for ScanError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ScanError::NoFairleadAbove => f.write_str("no fairlead above the seabed to scan up to"),
            ScanError::Unsolved { height, error } => write!(
                f,
                "the height scan failed at {height} m: the scan at {height} m did not solve \
                 either: {error}"
            ),
            ScanError::Unverified { height, problems } => write!(
                f,
                "the height scan failed at {height} m: the scan at {height} m's solution does \
                 not verify: {}",
                problems.join("; ")
            ),
            ScanError::NoBuoyWithoutEquilibrium { forces } => write!(
                f,
                "the height scan finds no buoy without an equilibrium: {forces:?}"
            ),
        }
    }
}

impl std::error::Error for ScanError {}

/// `system` with the Connect nodes `pinned` held at `height` above the seabed (z = -depth +
/// height): their z no longer iterated, their vertical balance dropped and their seabed contact
/// off, so the vertical force that holds each one there becomes a reaction. A line that
/// starts at a pinned node hangs free (no seabed contact), as it does in the model from a
/// node at any height above the seabed.
fn pin_nodes(system: &System, pinned: &[usize], height: f64) -> System {
    let depth = system.environment.depth;
    let mut sys = system.clone();
    for &k in pinned {
        sys.nodes[k].iterated[2] = false;
        sys.nodes[k].position[2] = -depth + height;
        sys.nodes[k].force[2] = None;
        sys.nodes[k].seabed_contact = false;
        sys.unknowns.retain(|u| {
            *u != Unknown::Position {
                node: k,
                axis: Axis::Z,
            }
        });
        sys.equations
            .retain(|q| !(q.node == k && q.axis == Axis::Z));
    }
    sys
}

/// The vessel positions set and `system` (its Connect nodes pinned at `height` [m]) solved;
/// the solution must verify.
fn solve_checked(
    system: &System,
    vessel_positions: &[(usize, [f64; 3])],
    height: f64,
) -> Result<Solution, ScanError> {
    let unsolved = |error| ScanError::Unsolved { height, error };
    let mut eq = Equilibrium::new(system.clone());
    for &(v, p) in vessel_positions {
        eq.set_position(v, p).map_err(unsolved)?;
    }
    let s = eq.solve().map_err(unsolved)?;
    let c = check(system, &s);
    if !c.verified() {
        return Err(ScanError::Unverified {
            height,
            problems: c.problems,
        });
    }
    Ok(s)
}

/// The lowest point [m] of a suspended element given its anchor's height `za` [m] and its
/// solved (H, V_A), from the elastic catenary (Eq. 3b along the line from the anchor): the
/// anchor itself unless the line leaves it downwards (V_A < 0), else where the tension turns
/// horizontal, s* = min(-V_A / W, L) from the anchor.
#[allow(non_snake_case)] // H, VA, W, EA, L: the paper's symbols
fn lowest_point(za: f64, H: f64, VA: f64, W: f64, EA: f64, L: f64) -> f64 {
    if !(VA < 0.0 && W > 0.0 && H > 0.0) {
        return za;
    }
    let s = (-VA / W).min(L);
    let v = VA + W * s;
    za + H / W * ((1.0 + (v / H).powi(2)).sqrt() - (1.0 + (VA / H).powi(2)).sqrt())
        + (VA * s + 0.5 * W * s * s) / EA
}

/// One height of [`vertical_support_scan`], per Connect node.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Support {
    /// The node's index.
    pub node: usize,
    /// The vertical force that holds the node at the height [N] (positive: it must be held
    /// up; its lines and weight pull it down).
    pub force: f64,
    /// The lowest point of the lines that start at the node (the node's own height if none
    /// leaves it downwards), relative to the seabed [m] (negative: a line sags through it).
    pub lowest: f64,
}

/// The vertical force that would hold each Connect node at each of `heights` above the
/// seabed [m] (ascending), at the given vessel positions: every Connect node pinned at that
/// height (its z held, its vertical balance dropped: `pin_nodes`) and the rest solved, each
/// height warm-started from the last one solved, each solution verified by [`check`]. Per height, one [`Support`] per Connect
/// node in node order, or why that height's solve failed or did not verify. A node with its
/// z free settles off the seabed where this force is zero, so a node whose force is positive
/// at every height from the seabed to the fairleads has no equilibrium off the seabed:
/// wherever it is, its lines and weight pull it down. (The lines of different Connect nodes
/// meet only at fixed nodes in the spread families, so each node's column stands alone.)
pub fn vertical_support_scan(
    system: &System,
    vessel_positions: &[(usize, [f64; 3])],
    heights: &[f64],
) -> Vec<Result<Vec<Support>, ScanError>> {
    let depth = system.environment.depth;
    let connect: Vec<usize> = (0..system.nodes.len())
        .filter(|&k| system.nodes[k].kind == NodeKind::Connect && system.nodes[k].iterated[2])
        .collect();
    let mut start = system.clone();
    heights
        .iter()
        .map(|&height| {
            let sys = pin_nodes(&start, &connect, height);
            let s = solve_checked(&sys, vessel_positions, height)?;
            for &k in &connect {
                start.nodes[k].position = s.positions[k];
            }
            Ok(connect
                .iter()
                .map(|&k| {
                    let lowest = system
                        .elements
                        .iter()
                        .zip(&s.elements)
                        .filter(|(e, _)| e.anchor == k)
                        .map(|(e, st)| {
                            let p = &e.properties;
                            let za = s.positions[k][2];
                            lowest_point(za, st.solution.H, st.solution.VA, p.W, p.EA, st.L)
                        })
                        .fold(s.positions[k][2], f64::min);
                    Support {
                        node: k,
                        force: s.node_forces[k][2],
                        lowest: lowest + depth,
                    }
                })
                .collect())
        })
        .collect()
}

/// The heights of the independent scan of a failed solve: from 1e-6 m above the seabed,
/// doubling, up to just below the fairleads (`top` above the seabed) [m].
fn scan_heights(top: f64) -> Vec<f64> {
    let mut heights = Vec::new();
    let mut h = 1e-6;
    while h < top {
        heights.push(h);
        h *= 2.0;
    }
    heights.push(top * (1.0 - 1e-6));
    heights
}

/// Why the model has no equilibrium at the given vessel positions, found without the main
/// solve, or why that could not be shown. The one case the model cannot represent:
/// a net-buoyant Connect node (a buoy) cannot rest on the seabed (on the seabed the lines at
/// it lie flat or pull it up, never down, so its lift would need a negative reaction), and
/// off the seabed, at every height the scan tries ([`vertical_support_scan`], up to the
/// fairleads), it is pulled down because a line that starts at it sags through the seabed.
/// Physically that line would touch down between its two suspended ends; one catenary
/// element with seabed contact only from its anchor cannot.
pub fn no_equilibrium(
    system: &System,
    vessel_positions: &[(usize, [f64; 3])],
) -> Result<String, ScanError> {
    let env = system.environment;
    let fairlead = vessel_positions
        .iter()
        .map(|(_, p)| p[2])
        .fold(f64::INFINITY, f64::min);
    let top = env.depth + fairlead;
    if top.is_nan() || top <= 0.0 {
        return Err(ScanError::NoFairleadAbove);
    }
    let heights = scan_heights(top);
    let rows = vertical_support_scan(system, vessel_positions, &heights)
        .into_iter()
        .collect::<Result<Vec<_>, _>>()?;
    let mut words = Vec::new();
    for j in 0..rows[0].len() {
        let k = rows[0][j].node;
        let node = &system.nodes[k];
        let lift = env.rho * env.g * node.displaced_volume - node.mass * env.g;
        let pulled_down = rows.iter().all(|row| row[j].force > 0.0);
        let sags = rows[0][j].lowest < 0.0;
        if lift > 0.0 && pulled_down && sags {
            words.push(format!(
                "node {} (net lift {:.4e} N) cannot rest on the seabed and is pulled down at \
                 every height from {:e} m to {:.4e} m above it ({:.4e} N at {:e} m, where a \
                 line from it sags {:.4e} m through the seabed)",
                node.id, lift, heights[0], top, rows[0][j].force, heights[0], -rows[0][j].lowest
            ));
        }
    }
    if words.is_empty() {
        return Err(ScanError::NoBuoyWithoutEquilibrium {
            forces: rows
                .iter()
                .zip(&heights)
                .map(|(row, &h)| (h, row.iter().map(|s| s.force).collect()))
                .collect(),
        });
    }
    Ok(format!(
        "the model has no equilibrium: {}; one element cannot touch down between two \
         suspended ends",
        words.join(", ")
    ))
}
