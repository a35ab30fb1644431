//! The linearised stiffness at a solution, by implicit differentiation of the converged
//! equations: no re-solves, and the outer Jacobian's factorisation serves every right-hand side.
//!
//! With F the mooring load on the vessel nodes (the line forces there), x their positions and u
//! the outer unknowns (Connect coordinates and iterated lengths) that satisfy R(u, x) = 0:
//! dF/dx = dF/dx|_u - dF/du R_u^-1 R_x, and K_nodes = -dF/dx (Schur complement).
//!
//! The 6-DOF body stiffness moves the vessel nodes as one rigid body: x_k = t + Q p_k, with a
//! small rotation phi about the global axes at the current pose (Q = exp([phi]x) Q0), and takes
//! the body load as (F, M) = (sum F_k, sum r_k x F_k) about the current reference point t,
//! r_k = x_k - t (MoorPy's convention: moments about the displaced reference point). Then
//! K_body = -d(F, M)/d(t, phi), including the geometric terms of the rotating arms r_k; it is
//! not symmetric away from equilibrium because the moment carries the load's own rotation.
//!
//! Degenerate elements: a vertical element (l = 0) contributes its lateral stiffness
//! dH/dl = T/length-like limit equally in x and y; a line at the slack limit (H = 0, longer
//! than it can hang) contributes no lateral stiffness and dV/dh = W/(1 + W L_h/EA) vertically:
//! that is the slack side of the kink where it starts to lift off. Across touchdown and across
//! gamma = 0 the element equations agree to first order, so the stiffness is continuous there
//! and both sides are the same.
#![allow(non_snake_case)]

use crate::equilibrium::{resting, Equilibrium, Solution, SolveError};

/// K_nodes = -dF/dx for the Vessel nodes [N/m].
#[derive(Debug, Clone, PartialEq)]
pub struct NodeStiffness {
    /// The Vessel node indices, in deck order; coordinate 3k + a is node k's axis a.
    pub nodes: Vec<usize>,
    /// 3n x 3n, row-major: matrix[i][j] = -dF_i/dx_j.
    pub matrix: Vec<Vec<f64>>,
    /// How the solution moves with vessel coordinate j: `node_rates[j][node]` = d(position of
    /// node)/dx_j [m/m] for every node (1 on the vessel coordinate itself, 0 for Fix nodes and
    /// prescribed coordinates, -R_u^-1 R_x for the solved Connect coordinates). Empty unless
    /// asked for ([`Equilibrium::vessel_stiffness_and_rates`]).
    pub node_rates: Vec<Vec<[f64; 3]>>,
    /// `length_rates[j][element]` = d(unstretched length)/dx_j [m/m] (0 unless iterated);
    /// empty unless asked for.
    pub length_rates: Vec<Vec<f64>>,
}

fn cross_matrix(r: [f64; 3]) -> [[f64; 3]; 3] {
    [[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]]
}

fn mat_mul(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

impl Equilibrium {
    /// Checks that `solution` is the last solution this equilibrium returned and factors the
    /// outer Jacobian at it (once): what every implicit differentiation starts from.
    pub(crate) fn factor_at(&mut self, solution: &Solution) -> Result<(), SolveError> {
        if solution.positions.as_slice() != self.positions() {
            return Err(SolveError::BadInput {
                message: "the linearisation needs the solution of the last solve".to_string(),
            });
        }
        if !self.system().unknowns.is_empty() && !self.jacobian.is_factored() {
            self.jacobian.factor().map_err(|_| SolveError::Singular {
                unknown: "an outer unknown (at the solution)".to_string(),
            })?;
        }
        Ok(())
    }

    /// K_nodes at `solution`, which must be the last solution this equilibrium returned.
    pub fn vessel_stiffness(&mut self, solution: &Solution) -> Result<NodeStiffness, SolveError> {
        self.vessel_stiffness_and_rates(solution, false)
    }

    /// K_nodes and, if `rates`, how every node position and iterated length moves with each
    /// vessel coordinate (the same condensation's solves; for directional derivatives).
    pub fn vessel_stiffness_and_rates(
        &mut self,
        solution: &Solution,
        rates: bool,
    ) -> Result<NodeStiffness, SolveError> {
        self.factor_at(solution)?;
        let m = self.system().unknowns.len();
        let system = self.system();
        let vessels = system.vessel_nodes();
        let n = 3 * vessels.len();
        let mut slot = vec![None; system.nodes.len()];
        for (k, &v) in vessels.iter().enumerate() {
            slot[v] = Some(k);
        }
        let mut F_x = vec![vec![0.0; n]; n];
        // Only a system with outer unknowns has anything to condense.
        let mut F_u = if m > 0 {
            vec![vec![0.0; m]; n]
        } else {
            Vec::new()
        };
        let mut R_x = vec![vec![0.0; n]; m];
        let layout = &self.layout;
        for (i, e) in system.elements.iter().enumerate() {
            let state = &solution.elements[i];
            let props = crate::catenary::LineProperties {
                L: state.L,
                ..e.properties
            };
            let g = state.force_gradients(&props);
            for (row_node, block, dL) in [
                (e.fairlead, &g.fairlead, &g.length_fairlead),
                (e.anchor, &g.anchor, &g.length_anchor),
            ] {
                for a in 0..3 {
                    let vessel_row = slot[row_node].map(|k| 3 * k + a);
                    // A node resting on the seabed: its Z row is the contact condition, which
                    // the vessel does not enter (its z stays on the seabed).
                    let equation_row = layout.equation_row[row_node][a]
                        .filter(|_| !(a == 2 && resting(&self.resting, row_node)));
                    for (col_node, sign) in [(e.fairlead, 1.0), (e.anchor, -1.0)] {
                        for (b, &entry) in block[a].iter().enumerate() {
                            let value = sign * entry;
                            if let Some(j) = slot[col_node].map(|k| 3 * k + b) {
                                if let Some(r) = vessel_row {
                                    F_x[r][j] += value;
                                }
                                if let Some(q) = equation_row {
                                    R_x[q][j] += value;
                                }
                            }
                            if let (Some(r), Some(c)) =
                                (vessel_row, layout.position_column[col_node][b])
                            {
                                // (A resting node's z does not move: an infinite entry there,
                                // a line lying flat on the seabed, meets a zero rate.)
                                if !(b == 2 && resting(&self.resting, col_node)) {
                                    F_u[r][c] += value; // m > 0 here: there is a column c
                                }
                            }
                        }
                    }
                    if let (Some(r), Some(c)) = (vessel_row, layout.length_column[i]) {
                        F_u[r][c] += dL[a];
                    }
                }
            }
        }
        let columns = if rates { n } else { 0 };
        let mut node_rates = vec![vec![[0.0; 3]; system.nodes.len()]; columns];
        let mut length_rates = vec![vec![0.0; system.elements.len()]; columns];
        for (j, rates) in node_rates.iter_mut().enumerate() {
            rates[vessels[j / 3]][j % 3] = 1.0;
        }
        if m > 0 {
            // Z = R_u^-1 R_x, one solve per vessel coordinate; then F_x -= F_u Z, and the
            // solved unknowns move by du/dx_j = -Z[:, j].
            let mut z = vec![0.0; m];
            for j in 0..n {
                for (q, zq) in z.iter_mut().enumerate() {
                    *zq = R_x[q][j];
                }
                self.jacobian
                    .solve(&mut z)
                    .map_err(|e| SolveError::BadInput {
                        message: format!("stiffness condensation: {e}"),
                    })?;
                for r in 0..n {
                    let correction: f64 = F_u[r].iter().zip(&z).map(|(a, b)| a * b).sum();
                    F_x[r][j] -= correction;
                }
                if !rates {
                    continue;
                }
                for (node, columns) in layout.position_column.iter().enumerate() {
                    for (b, column) in columns.iter().enumerate() {
                        if let Some(c) = column {
                            node_rates[j][node][b] = -z[*c];
                        }
                    }
                }
                for (element, column) in layout.length_column.iter().enumerate() {
                    if let Some(c) = column {
                        length_rates[j][element] = -z[*c];
                    }
                }
            }
        }
        for row in F_x.iter_mut() {
            for v in row.iter_mut() {
                *v = -*v;
            }
        }
        Ok(NodeStiffness {
            nodes: vessels,
            matrix: F_x,
            node_rates,
            length_rates,
        })
    }
}

/// The 6-DOF mooring load on the vessel, (Fx, Fy, Fz, Mx, My, Mz) [N, N m], with moments about
/// `reference` (the current position of the body reference point) [m].
pub fn body_load(
    solution: &Solution,
    system: &crate::model::System,
    nodes: &[usize],
    reference: [f64; 3],
) -> [f64; 6] {
    let forces = solution.line_forces(system);
    let mut load = [0.0; 6];
    for &k in nodes {
        let f = forces[k];
        let p = solution.positions[k];
        let r = [
            p[0] - reference[0],
            p[1] - reference[1],
            p[2] - reference[2],
        ];
        load[0] += f[0];
        load[1] += f[1];
        load[2] += f[2];
        load[3] += r[1] * f[2] - r[2] * f[1];
        load[4] += r[2] * f[0] - r[0] * f[2];
        load[5] += r[0] * f[1] - r[1] * f[0];
    }
    load
}

/// K_body = -d(F, M)/d(t, phi) [N/m, N/rad, N m/m, N m/rad] (see the module docs for the
/// conventions), from K_nodes and the loads at `solution`, moments about `reference` [m].
pub fn body_stiffness(
    k_nodes: &NodeStiffness,
    solution: &Solution,
    system: &crate::model::System,
    reference: [f64; 3],
) -> [[f64; 6]; 6] {
    let forces = solution.line_forces(system);
    let n = k_nodes.nodes.len();
    let arm = |k: usize| {
        let p = solution.positions[k_nodes.nodes[k]];
        [
            p[0] - reference[0],
            p[1] - reference[1],
            p[2] - reference[2],
        ]
    };
    // G_kj = dF_k/dx_j = -K_kj, as 3x3 blocks.
    let block = |k: usize, j: usize| -> [[f64; 3]; 3] {
        let mut b = [[0.0; 3]; 3];
        for (a, row) in b.iter_mut().enumerate() {
            for (c, v) in row.iter_mut().enumerate() {
                *v = -k_nodes.matrix[3 * k + a][3 * j + c];
            }
        }
        b
    };
    let mut dF_dt = [[0.0; 3]; 3];
    let mut dF_dphi = [[0.0; 3]; 3];
    let mut dM_dt = [[0.0; 3]; 3];
    let mut dM_dphi = [[0.0; 3]; 3];
    let add = |acc: &mut [[f64; 3]; 3], m: &[[f64; 3]; 3]| {
        for i in 0..3 {
            for j in 0..3 {
                acc[i][j] += m[i][j];
            }
        }
    };
    let arms: Vec<[[f64; 3]; 3]> = (0..n).map(|k| cross_matrix(arm(k))).collect();
    for k in 0..n {
        let rk = arms[k];
        // Sum over j of G_kj (translation) and of G_kj (-[r_j]x) (rotation).
        let mut g_t = [[0.0; 3]; 3];
        let mut g_phi = [[0.0; 3]; 3];
        for (j, rj) in arms.iter().enumerate() {
            let g = block(k, j);
            add(&mut g_t, &g);
            let gr = mat_mul(&g, rj);
            for i in 0..3 {
                for c in 0..3 {
                    g_phi[i][c] -= gr[i][c];
                }
            }
        }
        add(&mut dF_dt, &g_t);
        add(&mut dF_dphi, &g_phi);
        add(&mut dM_dt, &mat_mul(&rk, &g_t));
        add(&mut dM_dphi, &mat_mul(&rk, &g_phi));
        // The arm rotates: d(r_k x F_k) = [F_k]x [r_k]x dphi.
        add(
            &mut dM_dphi,
            &mat_mul(&cross_matrix(forces[k_nodes.nodes[k]]), &rk),
        );
    }
    let mut K = [[0.0; 6]; 6];
    for i in 0..3 {
        for j in 0..3 {
            K[i][j] = -dF_dt[i][j];
            K[i][j + 3] = -dF_dphi[i][j];
            K[i + 3][j] = -dM_dt[i][j];
            K[i + 3][j + 3] = -dM_dphi[i][j];
        }
    }
    K
}

/// How the solution moves along one vessel motion (see [`Equilibrium::rates_along`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Rates {
    /// d(position) of every node [m per unit of the motion] (the motion itself at the Vessel
    /// nodes, 0 at Fix nodes and prescribed coordinates).
    pub nodes: Vec<[f64; 3]>,
    /// d(unstretched length) of every element (0 unless iterated).
    pub lengths: Vec<f64>,
}

impl Equilibrium {
    /// How every node position and iterated length moves when the Vessel nodes move by
    /// `motion` (one [f64; 3] per node; only the Vessel nodes' entries are read): the same
    /// implicit differentiation as [`Equilibrium::vessel_stiffness_and_rates`], du = -R_u^-1
    /// R_x dx, for this one direction: one solve instead of one per vessel coordinate, so its
    /// cost does not grow with the number of Vessel nodes. `solution` must be the last
    /// solution this equilibrium returned.
    pub fn rates_along(
        &mut self,
        solution: &Solution,
        motion: &[[f64; 3]],
    ) -> Result<Rates, SolveError> {
        self.factor_at(solution)?;
        let system = self.system();
        let vessel: Vec<bool> = system
            .nodes
            .iter()
            .map(|n| n.kind == crate::deck::NodeKind::Vessel)
            .collect();
        let mut nodes: Vec<[f64; 3]> = (0..system.nodes.len())
            .map(|k| if vessel[k] { motion[k] } else { [0.0; 3] })
            .collect();
        let mut lengths = vec![0.0; system.elements.len()];
        let m = system.unknowns.len();
        if m == 0 {
            return Ok(Rates { nodes, lengths });
        }
        let system = self.system();
        let layout = &self.layout;
        // R_x dx, element by element (rows: the equations at the element's ends).
        let mut z = vec![0.0; m];
        for (i, e) in system.elements.iter().enumerate() {
            if !(vessel[e.fairlead] || vessel[e.anchor]) {
                continue;
            }
            let state = &solution.elements[i];
            let props = crate::catenary::LineProperties {
                L: state.L,
                ..e.properties
            };
            let g = state.force_gradients(&props);
            for (row_node, block) in [(e.fairlead, &g.fairlead), (e.anchor, &g.anchor)] {
                for (a, row) in block.iter().enumerate() {
                    let Some(q) = layout.equation_row[row_node][a] else {
                        continue;
                    };
                    if a == 2 && resting(&self.resting, row_node) {
                        continue;
                    }
                    for (col_node, sign) in [(e.fairlead, 1.0), (e.anchor, -1.0)] {
                        if vessel[col_node] {
                            let d = motion[col_node];
                            z[q] += sign * row.iter().zip(&d).map(|(g, x)| g * x).sum::<f64>();
                        }
                    }
                }
            }
        }
        self.jacobian
            .solve(&mut z)
            .map_err(|e| SolveError::BadInput {
                message: format!("rates: {e}"),
            })?;
        for (node, columns) in layout.position_column.iter().enumerate() {
            for (b, column) in columns.iter().enumerate() {
                if let Some(c) = column {
                    nodes[node][b] = -z[*c];
                }
            }
        }
        for (element, column) in layout.length_column.iter().enumerate() {
            if let Some(c) = column {
                lengths[element] = -z[*c];
            }
        }
        Ok(Rates { nodes, lengths })
    }
}
