//! The linearisation at the last converged state ([`Linearisation`]), by implicit
//! differentiation of the converged equations: no re-solves, and the outer Jacobian's
//! factorisation serves every right-hand side. Every linearisation (K_nodes here, the coupled
//! body stiffness of [`crate::body`], the rates along a motion, the FMU's directional
//! derivatives) walks the element blocks with [`ForceGradients::for_each_end`] under the
//! resting-node rule of the outer layout, and condenses with [`Linearisation::condense`].
//!
//! With F the mooring load on the vessel nodes (the line forces there), x their positions and u
//! the outer unknowns (Connect coordinates and iterated lengths) that satisfy R(u, x) = 0:
//! dF/dx = dF/dx|_u - dF/du R_u^-1 R_x, and K_nodes = -dF/dx (Schur complement).
//!
//! The 6-DOF body stiffness ([`Linearisation::coupled_stiffness`], per body of
//! [`crate::body`]) moves a body's vessel nodes as one rigid body: x_k = t + Q p_k, with a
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

use crate::equilibrium::{Converged, Equilibrium, ForceGradients, Layout, SolveError, Structure};
use crate::model::System;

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
    /// asked for ([`Linearisation::node_stiffness_and_rates`]).
    pub node_rates: Vec<Vec<[f64; 3]>>,
    /// `length_rates[j][element]` = d(unstretched length)/dx_j [m/m] (0 unless iterated);
    /// empty unless asked for.
    pub length_rates: Vec<Vec<f64>>,
}

/// How the solution moves along one vessel motion (see [`Linearisation::rates_along`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Rates {
    /// d(position) of every node [m per unit of the motion] (the motion itself at the Vessel
    /// nodes, 0 at Fix nodes and prescribed coordinates).
    pub nodes: Vec<[f64; 3]>,
    /// d(unstretched length) of every element (0 unless iterated).
    pub lengths: Vec<f64>,
}

/// Where a column of the condensation ([`Linearisation::condense`]) wrote its right-hand side.
pub(crate) enum Reach {
    /// Anywhere: the column is solved whole.
    All,
    /// Only in the rows it pushed: it is solved within their diagonal blocks of R_u.
    Rows,
    /// Only in the previous column's rows.
    Again,
}

/// The linearisation of an equilibrium at its last converged state: that state and the outer
/// Jacobian R_u there, factored, as one value (from [`Equilibrium::linearise`]).
pub struct Linearisation<'a> {
    system: &'a System,
    layout: &'a Layout,
    state: &'a Converged,
    structure: &'a Structure,
}

impl Equilibrium {
    /// The linearisation at the last converged state (the outer Jacobian there factored once,
    /// on first use). Err if there is no converged state (before the first solve, or after a
    /// restore without one) or the Jacobian there is singular.
    pub fn linearise(&mut self) -> Result<Linearisation<'_>, SolveError> {
        let unknowns = self.system().unknowns.len();
        let converged = self
            .converged
            .as_mut()
            .ok_or_else(|| SolveError::BadInput {
                message: "the linearisation needs a converged solution".to_string(),
            })?;
        if unknowns > 0 && !converged.jacobian.is_factored() {
            converged
                .jacobian
                .factor()
                .map_err(|_| SolveError::Singular {
                    unknown: "an outer unknown (at the solution)".to_string(),
                })?;
        }
        let this: &Equilibrium = self;
        Ok(Linearisation {
            system: this.system(),
            layout: &this.layout,
            state: this.converged.as_ref().expect("converged above"),
            structure: this.structure(),
        })
    }
}

impl<'a> Linearisation<'a> {
    /// The system.
    pub fn system(&self) -> &'a System {
        self.system
    }

    /// The node positions at the converged state [m].
    pub fn positions(&self) -> &'a [[f64; 3]] {
        &self.state.positions
    }

    /// The sum of the line forces on each node at the converged state [N].
    pub fn line_forces(&self) -> Vec<[f64; 3]> {
        crate::equilibrium::line_forces(self.system, &self.state.elements)
    }

    pub(crate) fn layout(&self) -> &'a Layout {
        self.layout
    }

    pub(crate) fn structure(&self) -> &'a Structure {
        self.structure
    }

    /// The seabed reactions of the resting nodes (for the resting-node rule of the layout).
    pub(crate) fn resting(&self) -> &'a [Option<f64>] {
        &self.state.resting
    }

    /// Element `index`'s force gradients at the converged state.
    pub(crate) fn gradients(&self, index: usize) -> ForceGradients {
        let e = &self.system.elements[index];
        let state = &self.state.elements[index];
        let props = crate::catenary::LineProperties {
            L: state.L,
            ..e.properties
        };
        state.force_gradients(&props)
    }

    /// The one condensation: z_k = R_u^-1 (R_x t_k) for the input columns k in 0..count (t_k a
    /// motion of the prescribed coordinates), where `fill(k, z, rows)` writes R_x t_k into `z`
    /// (zero on entry) and says where it wrote ([`Reach`]); z is solved within the diagonal
    /// blocks of R_u that those rows reach (it is zero outside them), or whole, handed to
    /// `read(k, z)`, and zeroed for the next column. du/dt_k = -z_k. Nothing is called
    /// without outer unknowns.
    pub(crate) fn condense(
        &self,
        count: usize,
        mut fill: impl FnMut(usize, &mut [f64], &mut Vec<usize>) -> Reach,
        mut read: impl FnMut(usize, &[f64]),
    ) -> Result<(), SolveError> {
        let m = self.system.unknowns.len();
        if m == 0 {
            return Ok(());
        }
        let Structure {
            windows, window_of, ..
        } = self.structure;
        let mut z = vec![0.0; m];
        let mut rows = Vec::new();
        let mut touched: Vec<usize> = Vec::new();
        let jacobian = &self.state.jacobian;
        let failed = |e| SolveError::BadInput {
            message: format!("stiffness condensation: {e}"),
        };
        for k in 0..count {
            rows.clear();
            let reach = fill(k, &mut z, &mut rows);
            if let Reach::All = reach {
                jacobian.solve(&mut z).map_err(failed)?;
                read(k, &z);
                z.iter_mut().for_each(|v| *v = 0.0);
                continue;
            }
            if !matches!(reach, Reach::Again) {
                touched.clear();
                touched.extend(rows.iter().map(|&q| window_of[q]));
                touched.sort_unstable();
                touched.dedup();
            }
            for &w in &touched {
                let (lo, hi) = windows[w];
                // (The windows are unions of R_u's diagonal blocks: a row interchange cannot
                // cross one, so this error would be a bug in the windows.)
                jacobian.solve_window(&mut z, lo, hi).map_err(failed)?;
            }
            read(k, &z);
            for &w in &touched {
                let (lo, hi) = windows[w];
                z[lo..hi].iter_mut().for_each(|v| *v = 0.0);
            }
        }
        Ok(())
    }

    /// The rates -z of the solved coordinates and lengths from a condensed column z.
    fn write_rates(&self, z: &[f64], nodes: &mut [[f64; 3]], lengths: &mut [f64]) {
        for (node, columns) in self.layout.position_column.iter().enumerate() {
            for (b, column) in columns.iter().enumerate() {
                if let Some(c) = column {
                    nodes[node][b] = -z[*c];
                }
            }
        }
        for (element, column) in self.layout.length_column.iter().enumerate() {
            if let Some(c) = column {
                lengths[element] = -z[*c];
            }
        }
    }

    /// K_nodes.
    pub fn node_stiffness(&self) -> Result<NodeStiffness, SolveError> {
        self.node_stiffness_and_rates(false)
    }

    /// K_nodes and, if `rates`, how every node position and iterated length moves with each
    /// vessel coordinate (the same condensation's columns).
    #[allow(non_snake_case)] // F_x, F_u, R_x: the blocks of the module docs
    pub fn node_stiffness_and_rates(&self, rates: bool) -> Result<NodeStiffness, SolveError> {
        let (system, layout, resting) = (self.system, self.layout, self.resting());
        let m = system.unknowns.len();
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
        for (i, e) in system.elements.iter().enumerate() {
            self.gradients(i).for_each_end(e, |end| {
                for a in 0..3 {
                    let vessel_row = slot[end.row].map(|k| 3 * k + a);
                    let equation_row = layout.element_row(resting, end.row, a);
                    for (col_node, sign) in end.columns {
                        for (b, &entry) in end.block[a].iter().enumerate() {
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
                                (vessel_row, layout.moving_column(resting, col_node, b))
                            {
                                F_u[r][c] += value; // m > 0 here: there is a column c
                            }
                        }
                    }
                    if let (Some(r), Some(c)) = (vessel_row, layout.length_column[i]) {
                        F_u[r][c] += end.dL[a];
                    }
                }
            });
        }
        let columns = if rates { n } else { 0 };
        let mut node_rates = vec![vec![[0.0; 3]; system.nodes.len()]; columns];
        let mut length_rates = vec![vec![0.0; system.elements.len()]; columns];
        for (j, rates) in node_rates.iter_mut().enumerate() {
            rates[vessels[j / 3]][j % 3] = 1.0;
        }
        // Z = R_u^-1 R_x, column by column; then F_x -= F_u Z, and the solved unknowns move
        // by du/dx_j = -Z[:, j].
        self.condense(
            n,
            |j, z, _| {
                for (zq, row) in z.iter_mut().zip(&R_x) {
                    *zq = row[j];
                }
                Reach::All
            },
            |j, z| {
                for r in 0..n {
                    let correction: f64 = F_u[r].iter().zip(z).map(|(a, b)| a * b).sum();
                    F_x[r][j] -= correction;
                }
                if rates {
                    self.write_rates(z, &mut node_rates[j], &mut length_rates[j]);
                }
            },
        )?;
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

    /// How every node position and iterated length moves when the Vessel nodes move by
    /// `motion` (one [f64; 3] per node; only the Vessel nodes' entries are read):
    /// du = -R_u^-1 R_x dx for this one direction, one column of the condensation, so its
    /// cost does not grow with the number of Vessel nodes.
    pub fn rates_along(&self, motion: &[[f64; 3]]) -> Result<Rates, SolveError> {
        let (system, layout, resting) = (self.system, self.layout, self.resting());
        let vessel: Vec<bool> = system
            .nodes
            .iter()
            .map(|n| n.kind == crate::deck::NodeKind::Vessel)
            .collect();
        let mut nodes: Vec<[f64; 3]> = (0..system.nodes.len())
            .map(|k| if vessel[k] { motion[k] } else { [0.0; 3] })
            .collect();
        let mut lengths = vec![0.0; system.elements.len()];
        self.condense(
            1,
            |_, z, _| {
                // R_x dx, element by element (rows: the equations at the element's ends).
                for (i, e) in system.elements.iter().enumerate() {
                    if !(vessel[e.fairlead] || vessel[e.anchor]) {
                        continue;
                    }
                    self.gradients(i).for_each_end(e, |end| {
                        for (a, row) in end.block.iter().enumerate() {
                            let Some(q) = layout.element_row(resting, end.row, a) else {
                                continue;
                            };
                            for (col_node, sign) in end.columns {
                                if vessel[col_node] {
                                    let d = motion[col_node];
                                    z[q] +=
                                        sign * row.iter().zip(&d).map(|(g, x)| g * x).sum::<f64>();
                                }
                            }
                        }
                    });
                }
                Reach::All
            },
            |_, z| self.write_rates(z, &mut nodes, &mut lengths),
        )?;
        Ok(Rates { nodes, lengths })
    }
}
