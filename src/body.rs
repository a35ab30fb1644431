//! Rigid bodies (platforms): which Vessel nodes move together, where a body's pose puts them,
//! each body's 6-DOF mooring load, and the coupled body stiffness of all bodies together.
//!
//! A body's pose q = (x, y, z, roll, pitch, yaw) is its displacement from the deck: a Vessel
//! node written at p goes to c + t + R (p - c), with c the body's reference point in the deck,
//! t = (x, y, z) [m] and R = Rz(yaw) Ry(pitch) Rx(roll) ([`Pose`]). The load is (sum F_k,
//! sum r_k x F_k) with r_k = x_k - (c + t): moments about the displaced reference point, F_k
//! the line forces on the body's nodes. With one body whose reference point is the origin
//! (a deck without BODIES) this is exactly the single-vessel pose of [`crate::stiffness`].
//!
//! The coupled stiffness K = -dF/dq (6M x 6M for M bodies; per body the small-rotation
//! convention of [`crate::stiffness`]: translations of the reference point and small rotations
//! about the global axes at the pose) by implicit differentiation of the converged equations,
//! assembled element by element into 6 x 6 blocks:
//!
//! K = -(L G T + geometric) + (L F_u) R_u^-1 (R_x T),
//!
//! with, for a node k of a body, T_k = [I, -[r_k]x] (how it moves with its body's q) and
//! L_k = [I; [r_k]x] (how its force enters its body's load); G the element force gradients
//! between vessel nodes, F_u those with respect to the outer unknowns u, R_u the outer
//! Jacobian and R_x its part in the vessel coordinates; geometric = [F_k]x [r_k]x in the
//! rotation-rotation block (the arm turns with the body). Body i and body j couple only where
//! a line joins them or a set of outer unknowns touches both (their blocks are exactly zero
//! otherwise, and are neither stored nor computed): [`coupling`] finds that structure from the
//! deck alone, so it holds at every pose.
#![allow(non_snake_case)]

use nalgebra::{Matrix3, Matrix3x6, Matrix6, Matrix6x3, Vector3, Vector6};

use crate::deck::BodyId;
use crate::equilibrium::{resting, Equilibrium, Solution, SolveError};
use crate::model::System;
use crate::vessel::Pose;

/// One rigid body: an id, a reference point and the Vessel nodes that move with it.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// The deck's id (1 for the single body of a deck without BODIES).
    pub id: BodyId,
    /// The reference point at zero pose, global coordinates [m].
    pub reference: [f64; 3],
    /// Indices of its Vessel nodes in `System::nodes`.
    pub nodes: Vec<usize>,
}

impl Body {
    /// Where a point written at `p` in the deck [m] is with the body at `pose`:
    /// c + t + R (p - c).
    pub fn place(&self, pose: &Pose, p: [f64; 3]) -> [f64; 3] {
        let c = self.reference;
        let moved = pose.apply([p[0] - c[0], p[1] - c[1], p[2] - c[2]]);
        [moved[0] + c[0], moved[1] + c[1], moved[2] + c[2]]
    }

    /// The displaced reference point c + t [m].
    pub fn reference_at(&self, pose: &Pose) -> [f64; 3] {
        let (c, t) = (self.reference, pose.translation);
        [c[0] + t[0], c[1] + t[1], c[2] + t[2]]
    }
}

/// The bodies of a system whose deck has no BODIES: all Vessel nodes as body 1 about the
/// origin (none if there are no Vessel nodes).
pub fn default_bodies(system_vessel_nodes: Vec<usize>) -> Vec<Body> {
    if system_vessel_nodes.is_empty() {
        return Vec::new();
    }
    vec![Body {
        id: BodyId::Number(1),
        reference: [0.0; 3],
        nodes: system_vessel_nodes,
    }]
}

/// Moves every body's Vessel nodes to where `poses` (one per body, in `System::bodies`
/// order) put them.
pub fn place_bodies(equilibrium: &mut Equilibrium, poses: &[Pose]) -> Result<(), SolveError> {
    let count = equilibrium.system().bodies.len();
    if poses.len() != count {
        return Err(SolveError::BadInput {
            message: format!("{} poses for {count} bodies", poses.len()),
        });
    }
    for (b, pose) in poses.iter().enumerate() {
        for k in 0..equilibrium.system().bodies[b].nodes.len() {
            let system = equilibrium.system();
            let body = &system.bodies[b];
            let node = body.nodes[k];
            let p = body.place(pose, system.nodes[node].position);
            equilibrium.set_position(node, p)?;
        }
    }
    Ok(())
}

/// Each body's displaced reference point c + t at `poses` (one per body, in order) [m]: what
/// [`body_loads`] and [`Equilibrium::coupled_stiffness`] take the moments about.
pub fn references(system: &System, poses: &[Pose]) -> Vec<[f64; 3]> {
    system
        .bodies
        .iter()
        .zip(poses)
        .map(|(b, p)| b.reference_at(p))
        .collect()
}

/// Each body's 6-DOF mooring load (Fx, Fy, Fz, Mx, My, Mz) [N, N m], moments about its
/// displaced reference point `references[i]` [m].
pub fn body_loads(solution: &Solution, system: &System, references: &[[f64; 3]]) -> Vec<[f64; 6]> {
    let forces = solution.line_forces(system);
    system
        .bodies
        .iter()
        .zip(references)
        .map(|(body, &c)| {
            let mut load = Vector6::zeros();
            for &k in &body.nodes {
                let r = arm(solution.positions[k], c);
                load += load_map(&r) * Vector3::from(forces[k]);
            }
            load.into()
        })
        .collect()
}

/// For each body, the bodies it is coupled to (itself included), ascending: those whose lines
/// are in one element group with its own ([`System::element_groups`]: joined through Connect
/// nodes, nodes with a given force or iterated lengths' equations), a line between two bodies
/// among them. From the deck's structure alone.
pub fn coupling(system: &System) -> Vec<Vec<usize>> {
    let owner = owners(system);
    let group = system.element_groups();
    let mut by_group: std::collections::BTreeMap<usize, std::collections::BTreeSet<usize>> =
        Default::default();
    for (i, e) in system.elements.iter().enumerate() {
        for b in [owner[e.anchor], owner[e.fairlead]].into_iter().flatten() {
            by_group.entry(group[i]).or_default().insert(b);
        }
    }
    let mut coupled = vec![std::collections::BTreeSet::new(); system.bodies.len()];
    for bodies in by_group.values() {
        for &a in bodies {
            coupled[a].extend(bodies.iter().copied());
        }
    }
    coupled
        .into_iter()
        .enumerate()
        .map(|(b, mut set)| {
            set.insert(b);
            set.into_iter().collect()
        })
        .collect()
}

/// What the coupled stiffness needs from a system's structure (found once per
/// [`Equilibrium`]): which bodies couple, and windows of the outer Jacobian's indices that
/// are unions of its diagonal blocks (the sets of unknowns and equations that its entries
/// join), so that a right-hand side within some windows is solved within them.
#[derive(Debug, Clone)]
pub struct BodyStructure {
    /// [`coupling`] of the system.
    pub coupling: Vec<Vec<usize>>,
    /// Disjoint, ascending windows lo..hi.
    windows: Vec<(usize, usize)>,
    /// The window of each outer index.
    window_of: Vec<usize>,
}

impl BodyStructure {
    fn new(system: &System, layout: &crate::equilibrium::Layout) -> BodyStructure {
        let m = system.unknowns.len();
        let mut sets = crate::model::DisjointSets::new(m);
        for (i, e) in system.elements.iter().enumerate() {
            layout.for_each_entry(e.anchor, e.fairlead, i, |r, c| sets.union(r, c));
        }
        // Each set's hull of indices (rows and columns share 0..m), then overlapping hulls
        // merged: every window holds whole sets only.
        let mut hull: Vec<Option<(usize, usize)>> = vec![None; m];
        for k in 0..m {
            let root = sets.find(k);
            let h = hull[root].get_or_insert((k, k + 1));
            h.0 = h.0.min(k);
            h.1 = h.1.max(k + 1);
        }
        let mut hulls: Vec<(usize, usize)> = hull.into_iter().flatten().collect();
        hulls.sort_unstable();
        let mut windows: Vec<(usize, usize)> = Vec::with_capacity(hulls.len());
        for (lo, hi) in hulls {
            match windows.last_mut() {
                Some(last) if lo < last.1 => last.1 = last.1.max(hi),
                _ => windows.push((lo, hi)),
            }
        }
        let mut window_of = vec![0; m];
        for (w, &(lo, hi)) in windows.iter().enumerate() {
            window_of[lo..hi].iter_mut().for_each(|x| *x = w);
        }
        BodyStructure {
            coupling: coupling(system),
            windows,
            window_of,
        }
    }
}

/// The coupled body stiffness: the non-zero 6 x 6 blocks of the 6M x 6M K = -dF/dq.
#[derive(Debug, Clone, PartialEq)]
pub struct CoupledStiffness {
    /// Number of bodies M.
    pub bodies: usize,
    /// `coupled[i]`: the bodies whose blocks in body i's rows are stored, ascending.
    pub coupled: Vec<Vec<usize>>,
    /// `blocks[i][k]`: the block of body i's load with respect to body `coupled[i][k]`'s pose
    /// [N/m, N/rad, N m/m, N m/rad].
    pub blocks: Vec<Vec<Matrix6<f64>>>,
}

impl CoupledStiffness {
    /// Block (i, j), if stored (otherwise it is zero).
    pub fn block(&self, i: usize, j: usize) -> Option<&Matrix6<f64>> {
        let k = self.coupled[i].binary_search(&j).ok()?;
        Some(&self.blocks[i][k])
    }

    /// Entry (row, col) of the 6M x 6M matrix.
    pub fn entry(&self, row: usize, col: usize) -> f64 {
        self.block(row / 6, col / 6)
            .map_or(0.0, |b| b[(row % 6, col % 6)])
    }

    /// The whole 6M x 6M matrix, row-major.
    pub fn dense(&self) -> Vec<Vec<f64>> {
        let n = 6 * self.bodies;
        let mut k = vec![vec![0.0; n]; n];
        for (i, (cols, blocks)) in self.coupled.iter().zip(&self.blocks).enumerate() {
            for (&j, b) in cols.iter().zip(blocks) {
                for r in 0..6 {
                    for c in 0..6 {
                        k[6 * i + r][6 * j + c] = b[(r, c)];
                    }
                }
            }
        }
        k
    }
}

fn owners(system: &System) -> Vec<Option<usize>> {
    let mut owner = vec![None; system.nodes.len()];
    for (b, body) in system.bodies.iter().enumerate() {
        for &k in &body.nodes {
            owner[k] = Some(b);
        }
    }
    owner
}

fn arm(p: [f64; 3], c: [f64; 3]) -> Vector3<f64> {
    Vector3::new(p[0] - c[0], p[1] - c[1], p[2] - c[2])
}

/// L_k = [I; [r]x]: a force at arm r as its (F, M) about the reference point.
fn load_map(r: &Vector3<f64>) -> Matrix6x3<f64> {
    let mut l = Matrix6x3::zeros();
    l.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&Matrix3::identity());
    l.fixed_view_mut::<3, 3>(3, 0).copy_from(&r.cross_matrix());
    l
}

/// T_k = [I, -[r]x]: how a point at arm r moves with (dt, dphi).
fn motion_map(r: &Vector3<f64>) -> Matrix3x6<f64> {
    let mut t = Matrix3x6::zeros();
    t.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&Matrix3::identity());
    t.fixed_view_mut::<3, 3>(0, 3)
        .copy_from(&(-r.cross_matrix()));
    t
}

impl Equilibrium {
    /// The structure the coupled stiffness works with, found on first use and kept.
    pub fn body_structure(&self) -> &BodyStructure {
        self.body_structure
            .get_or_init(|| BodyStructure::new(self.system(), &self.layout))
    }

    /// The coupled body stiffness at `solution`, which must be the last solution this
    /// equilibrium returned, with the bodies' displaced reference points `references` [m].
    pub fn coupled_stiffness(
        &mut self,
        solution: &Solution,
        references: &[[f64; 3]],
    ) -> Result<CoupledStiffness, SolveError> {
        self.factor_at(solution)?;
        let n_bodies = self.system().bodies.len();
        if references.len() != n_bodies {
            return Err(SolveError::BadInput {
                message: format!(
                    "{} reference points for {n_bodies} bodies",
                    references.len()
                ),
            });
        }
        let m = self.system().unknowns.len();
        let system = self.system();
        let layout = &self.layout;
        let structure = self.body_structure();
        let owner = owners(system);
        let coupled = &structure.coupling;
        let mut blocks: Vec<Vec<Matrix6<f64>>> = coupled
            .iter()
            .map(|c| vec![Matrix6::zeros(); c.len()])
            .collect();
        let block_index = |i: usize, j: usize| coupled[i].binary_search(&j).ok();
        let arms: Vec<Option<Vector3<f64>>> = owner
            .iter()
            .enumerate()
            .map(|(k, o)| o.map(|b| arm(solution.positions[k], references[b])))
            .collect();
        // (L F_u) per body: its 6 rows' entries by unknown column; (R_x T) per body: its six
        // columns' entries by equation row.
        let mut load_u: Vec<Vec<(usize, Vector6<f64>)>> = vec![Vec::new(); n_bodies];
        let mut rows_q: Vec<Vec<(usize, Vector6<f64>)>> = vec![Vec::new(); n_bodies];
        for (i, e) in system.elements.iter().enumerate() {
            let state = &solution.elements[i];
            let props = crate::catenary::LineProperties {
                L: state.L,
                ..e.properties
            };
            let g = state.force_gradients(&props);
            let ends = [(e.fairlead, 1.0), (e.anchor, -1.0)];
            for (row_node, block, dL) in [
                (e.fairlead, &g.fairlead, &g.length_fairlead),
                (e.anchor, &g.anchor, &g.length_anchor),
            ] {
                let G = Matrix3::from_fn(|a, b| block[a][b]);
                let row_body = owner[row_node].map(|b| (b, load_map(&arms[row_node].unwrap())));
                for &(col_node, sign) in &ends {
                    let Gs = G * sign;
                    if let Some(cb) = owner[col_node] {
                        let T = motion_map(&arms[col_node].unwrap());
                        let GT = Gs * T;
                        if let Some((rb, L)) = &row_body {
                            let k = block_index(*rb, cb).expect("coupled by this line");
                            blocks[*rb][k] -= L * GT;
                        }
                        // Equation rows of the row node (a resting node's z row is its
                        // contact condition, which the vessel does not enter).
                        for (a, q) in layout.equation_row[row_node].iter().enumerate() {
                            let Some(q) = q else { continue };
                            if a == 2 && resting(&self.resting, row_node) {
                                continue;
                            }
                            rows_q[cb].push((*q, GT.row(a).transpose()));
                        }
                    }
                    if let Some((rb, L)) = &row_body {
                        for (b, column) in layout.position_column[col_node].iter().enumerate() {
                            let Some(c) = column else { continue };
                            // A resting node's z does not move.
                            if b == 2 && resting(&self.resting, col_node) {
                                continue;
                            }
                            load_u[*rb].push((*c, L * Gs.column(b)));
                        }
                    }
                }
                if let (Some((rb, L)), Some(c)) = (&row_body, layout.length_column[i]) {
                    load_u[*rb].push((c, L * Vector3::from(*dL)));
                }
            }
        }
        // The arms turn with the body: d(r x F) = [F]x [r]x dphi.
        let forces = solution.line_forces(system);
        for (k, o) in owner.iter().enumerate() {
            if let Some(b) = o {
                let r = arms[k].unwrap();
                let geometric = Vector3::from(forces[k]).cross_matrix() * r.cross_matrix();
                let d = block_index(*b, *b).expect("a body couples to itself");
                let mut rot = blocks[*b][d].fixed_view_mut::<3, 3>(3, 3);
                rot -= geometric;
            }
        }
        if m > 0 {
            merge(&mut load_u);
            merge(&mut rows_q);
            let mut z = vec![0.0; m];
            let mut touched: Vec<usize> = Vec::new();
            for j in 0..n_bodies {
                if rows_q[j].is_empty() {
                    continue;
                }
                // The diagonal blocks of R_u that body j's columns reach: R_u^-1 (R_x T) is
                // zero outside them, so only they are solved.
                touched.clear();
                touched.extend(rows_q[j].iter().map(|(q, _)| structure.window_of[*q]));
                touched.sort_unstable();
                touched.dedup();
                for d in 0..6 {
                    for (q, v) in &rows_q[j] {
                        z[*q] = v[d];
                    }
                    for &w in &touched {
                        let (lo, hi) = structure.windows[w];
                        // (The windows are unions of R_u's diagonal blocks: a row interchange
                        // cannot cross one, so this error would be a bug in the windows.)
                        self.jacobian.solve_window(&mut z, lo, hi).map_err(|e| {
                            SolveError::BadInput {
                                message: format!("stiffness condensation: {e}"),
                            }
                        })?;
                    }
                    // The coupling is symmetric: the bodies coupled to j are the rows.
                    for &i in &coupled[j] {
                        if load_u[i].is_empty() {
                            continue;
                        }
                        let k = block_index(i, j).expect("the coupling is symmetric");
                        let mut sum = Vector6::zeros();
                        for (c, v) in &load_u[i] {
                            sum += v * z[*c];
                        }
                        let mut column = blocks[i][k].column_mut(d);
                        column += sum;
                    }
                    for &w in &touched {
                        let (lo, hi) = structure.windows[w];
                        z[lo..hi].iter_mut().for_each(|v| *v = 0.0);
                    }
                }
            }
        }
        Ok(CoupledStiffness {
            bodies: n_bodies,
            coupled: coupled.clone(),
            blocks,
        })
    }
}

/// Sorts sparse entries by index and adds up duplicates.
fn merge(lists: &mut [Vec<(usize, Vector6<f64>)>]) {
    for list in lists {
        list.sort_by_key(|(k, _)| *k);
        let mut out: Vec<(usize, Vector6<f64>)> = Vec::with_capacity(list.len());
        for (k, v) in list.drain(..) {
            match out.last_mut() {
                Some((last, acc)) if *last == k => *acc += v,
                _ => out.push((k, v)),
            }
        }
        *list = out;
    }
}
