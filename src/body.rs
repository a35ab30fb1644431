//! Rigid bodies (platforms) on an equilibrium: placing them, each body's 6-DOF mooring load, and
//! the coupled body stiffness of all bodies together (the bodies themselves are data of the
//! system, [`crate::vessel::Body`]).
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
//! deck alone, so it holds at every pose. The element blocks and the condensation are the one
//! linearisation of [`crate::stiffness::Linearisation`].

use nalgebra::{Matrix3, Matrix3x6, Matrix6, Matrix6x3, Vector3, Vector6};

use crate::equilibrium::{Equilibrium, Solution, SolveError};
use crate::model::System;
use crate::stiffness::{Linearisation, Reach};
use crate::vessel::Pose;
pub use crate::vessel::{default_bodies, Body};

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
/// [`body_loads`] and [`Linearisation::coupled_stiffness`] take the moments about.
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

/// For each body, the bodies it is coupled to (itself included), ascending
/// ([`System::body_coupling`]).
pub fn coupling(system: &System) -> Vec<Vec<usize>> {
    system.body_coupling()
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

/// Where block (i, j) is stored in `blocks[i]` (the bodies coupled by a line or a set of outer
/// unknowns always are).
fn block_index(coupled: &[Vec<usize>], i: usize, j: usize) -> usize {
    coupled[i]
        .binary_search(&j)
        .expect("coupled bodies have a block")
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

/// Sparse entries of a body's six rows or columns, by outer index.
type Entries = Vec<Vec<(usize, Vector6<f64>)>>;

/// The element blocks projected on the bodies (see the module docs): per body, (L F_u) as its
/// six rows' entries by unknown column and (R_x T) as its six columns' entries by equation
/// row, sorted and summed by index.
struct Projected {
    load_u: Entries,
    rows_q: Entries,
}

impl Linearisation<'_> {
    /// The coupled body stiffness at the converged state, with the bodies' displaced
    /// reference points `references` [m] (see the module docs).
    pub fn coupled_stiffness(
        &self,
        references: &[[f64; 3]],
    ) -> Result<CoupledStiffness, SolveError> {
        let system = self.system();
        let n_bodies = system.bodies.len();
        if references.len() != n_bodies {
            return Err(SolveError::BadInput {
                message: format!(
                    "{} reference points for {n_bodies} bodies",
                    references.len()
                ),
            });
        }
        let owner = system.node_bodies();
        let positions = self.positions();
        let arms: Vec<Option<Vector3<f64>>> = owner
            .iter()
            .enumerate()
            .map(|(k, o)| o.map(|b| arm(positions[k], references[b])))
            .collect();
        let coupled = &self.structure().coupling;
        let mut k = CoupledStiffness {
            bodies: n_bodies,
            coupled: coupled.clone(),
            blocks: coupled
                .iter()
                .map(|c| vec![Matrix6::zeros(); c.len()])
                .collect(),
        };
        let projected = self.project_on_bodies(&owner, &arms, &mut k);
        self.add_geometric(&owner, &arms, &mut k);
        self.condense_bodies(&projected, &mut k)?;
        Ok(k)
    }

    /// -(L G T) into the blocks, and the bodies' projections of F_u and R_x, element by
    /// element.
    #[allow(non_snake_case)] // G, L, T: the module docs' symbols
    fn project_on_bodies(
        &self,
        owner: &[Option<usize>],
        arms: &[Option<Vector3<f64>>],
        k: &mut CoupledStiffness,
    ) -> Projected {
        let (system, layout, resting) = (self.system(), self.layout(), self.resting());
        let n_bodies = system.bodies.len();
        let mut load_u: Entries = vec![Vec::new(); n_bodies];
        let mut rows_q: Entries = vec![Vec::new(); n_bodies];
        let CoupledStiffness {
            coupled, blocks, ..
        } = k;
        for (i, e) in system.elements.iter().enumerate() {
            self.gradients(i).for_each_end(e, |end| {
                let G = Matrix3::from_fn(|a, b| end.block[a][b]);
                let row_body = owner[end.row].map(|b| (b, load_map(&arms[end.row].unwrap())));
                for (column, sign) in end.columns {
                    let Gs = G * sign;
                    if let Some(cb) = owner[column] {
                        let GT = Gs * motion_map(&arms[column].unwrap());
                        if let Some((rb, L)) = &row_body {
                            blocks[*rb][block_index(coupled, *rb, cb)] -= L * GT;
                        }
                        for a in 0..3 {
                            if let Some(q) = layout.element_row(resting, end.row, a) {
                                rows_q[cb].push((q, GT.row(a).transpose()));
                            }
                        }
                    }
                    if let Some((rb, L)) = &row_body {
                        for b in 0..3 {
                            if let Some(c) = layout.moving_column(resting, column, b) {
                                load_u[*rb].push((c, L * Gs.column(b)));
                            }
                        }
                    }
                }
                if let (Some((rb, L)), Some(c)) = (&row_body, layout.length_column[i]) {
                    load_u[*rb].push((c, L * Vector3::from(*end.dL)));
                }
            });
        }
        merge(&mut load_u);
        merge(&mut rows_q);
        Projected { load_u, rows_q }
    }

    /// The arms turn with the body: d(r x F) = [F]x [r]x dphi, in each body's own
    /// rotation-rotation block.
    fn add_geometric(
        &self,
        owner: &[Option<usize>],
        arms: &[Option<Vector3<f64>>],
        k: &mut CoupledStiffness,
    ) {
        let forces = self.line_forces();
        for (node, o) in owner.iter().enumerate() {
            if let Some(b) = *o {
                let r = arms[node].unwrap();
                let geometric = Vector3::from(forces[node]).cross_matrix() * r.cross_matrix();
                let d = block_index(&k.coupled, b, b);
                let mut rot = k.blocks[b][d].fixed_view_mut::<3, 3>(3, 3);
                rot -= geometric;
            }
        }
    }

    /// Adds (L F_u) R_u^-1 (R_x T), body j's six columns one condensation column each (only
    /// the diagonal blocks of R_u that body j's columns reach are solved; the coupling is
    /// symmetric, so the bodies coupled to j are the rows that receive them).
    fn condense_bodies(
        &self,
        projected: &Projected,
        k: &mut CoupledStiffness,
    ) -> Result<(), SolveError> {
        let Projected { load_u, rows_q } = projected;
        let CoupledStiffness {
            bodies,
            coupled,
            blocks,
        } = k;
        self.condense(
            6 * *bodies,
            |column, z, rows| {
                let (j, d) = (column / 6, column % 6);
                for (q, v) in &rows_q[j] {
                    z[*q] = v[d];
                }
                if d > 0 {
                    return Reach::Again;
                }
                rows.extend(rows_q[j].iter().map(|(q, _)| *q));
                Reach::Rows
            },
            |column, z| {
                let (j, d) = (column / 6, column % 6);
                if rows_q[j].is_empty() {
                    return;
                }
                for &i in &coupled[j] {
                    if load_u[i].is_empty() {
                        continue;
                    }
                    let index = block_index(coupled, i, j);
                    let mut sum = Vector6::zeros();
                    for (c, v) in &load_u[i] {
                        sum += v * z[*c];
                    }
                    let mut column = blocks[i][index].column_mut(d);
                    column += sum;
                }
            },
        )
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
