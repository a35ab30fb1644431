//! The outer solve: every node's force balance (paper Eq. 16) together with the iterated
//! unknowns (`#` node coordinates and unstretched lengths), by Newton's method with the
//! analytic Jacobian (chain rule through each element's converged end-force derivatives),
//! globalised by a backtracking line search, on a banded matrix ordered along the node graph so
//! that a chain costs linearly in its length. Warm-started from the previous solution.

use crate::banded::{bandwidths, reverse_cuthill_mckee, BandedError, BandedMatrix};
use crate::catenary::LineProperties;
use crate::element::{self, ElementError, ElementOptions, ElementSolution};
use crate::model::{Axis, System, Unknown};

/// One element at the solution: its spans, horizontal direction and forces.
#[derive(Debug, Clone, Copy, PartialEq)]
#[allow(non_snake_case)] // L: the paper's unstretched length
pub struct ElementState {
    /// Horizontal span l [m].
    pub l: f64,
    /// Vertical span h (fairlead above anchor) [m].
    pub h: f64,
    /// Unit horizontal direction from anchor to fairlead (cos psi, sin psi) (Eq. 12); (1, 0)
    /// for a vertical element.
    pub direction: [f64; 2],
    /// Unstretched length L [m] (the solved value if iterated).
    pub L: f64,
    /// The element solution (H, V, HA, VA, L_B, regime, stiffness).
    pub solution: ElementSolution,
}

impl ElementState {
    /// The force the line applies to its fairlead node [N].
    pub fn fairlead_force(&self) -> [f64; 3] {
        let s = &self.solution;
        [-s.H * self.direction[0], -s.H * self.direction[1], -s.V]
    }

    /// The force the line applies to its anchor node [N].
    pub fn anchor_force(&self) -> [f64; 3] {
        let s = &self.solution;
        [s.HA * self.direction[0], s.HA * self.direction[1], s.VA]
    }

    /// How the line forces on the element's end nodes change with the fairlead position (the
    /// anchor position enters with the opposite sign) and with the unstretched length: the
    /// chain rule through the element's end-force sensitivities and the direction psi
    /// (Eqs. 12-16).
    #[allow(non_snake_case)] // H, dH, dV, ...: the paper's end forces
    pub fn force_gradients(&self, props: &LineProperties) -> ForceGradients {
        let s = self.solution.sensitivity(props);
        let [ex, ey] = self.direction;
        let l = self.l;
        // d(l)/d(r_f) = (ex, ey, 0), d(h)/d(r_f) = (0, 0, 1); d/d(r_a) = -d/d(r_f).
        let span_gradient = |row: [f64; 2]| [row[0] * ex, row[0] * ey, row[1]];
        let (dH, dV, dHA, dVA) = (
            span_gradient(s.spans[0]),
            span_gradient(s.spans[1]),
            span_gradient(s.spans[2]),
            span_gradient(s.spans[3]),
        );
        // d(H e)/d(r_f) = e dH^T + H (I - e e^T)/l; at l = 0 the lateral stiffness is isotropic:
        // H e = (H/l) d_xy with H/l -> dH/dl.
        let projector = |H: f64, dHdl: f64| -> [[f64; 2]; 2] {
            if l > 0.0 {
                let k = H / l;
                [
                    [k * (1.0 - ex * ex), -k * ex * ey],
                    [-k * ex * ey, k * (1.0 - ey * ey)],
                ]
            } else {
                [[dHdl, 0.0], [0.0, dHdl]]
            }
        };
        let (pf, pa) = (
            projector(self.solution.H, s.spans[0][0]),
            projector(self.solution.HA, s.spans[2][0]),
        );
        let at_zero = l == 0.0;
        // Blocks: rows = force components on the node, columns = fairlead coordinates.
        let mut fairlead_block = [[0.0; 3]; 3];
        let mut anchor_block = [[0.0; 3]; 3];
        let e_vec = [ex, ey];
        for a in 0..2 {
            for b in 0..3 {
                let direct_f = if at_zero { 0.0 } else { e_vec[a] * dH[b] };
                let direct_a = if at_zero { 0.0 } else { e_vec[a] * dHA[b] };
                let proj_f = if b < 2 { pf[a][b] } else { 0.0 };
                let proj_a = if b < 2 { pa[a][b] } else { 0.0 };
                fairlead_block[a][b] = -(direct_f + proj_f);
                anchor_block[a][b] = direct_a + proj_a;
            }
        }
        for b in 0..3 {
            fairlead_block[2][b] = -dV[b];
            anchor_block[2][b] = dVA[b];
        }
        let length_fairlead = [-ex * s.length[0], -ey * s.length[0], -s.length[1]];
        let length_anchor = [ex * s.length[2], ey * s.length[2], s.length[3]];
        ForceGradients {
            fairlead: fairlead_block,
            anchor: anchor_block,
            length_fairlead,
            length_anchor,
        }
    }
}

/// Derivatives of the line forces an element puts on its end nodes [N/m].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceGradients {
    /// d(force on the fairlead node)/d(fairlead position); d/d(anchor position) is its negative.
    pub fairlead: [[f64; 3]; 3],
    /// d(force on the anchor node)/d(fairlead position); d/d(anchor position) is its negative.
    pub anchor: [[f64; 3]; 3],
    /// d(force on the fairlead node)/dL.
    pub length_fairlead: [f64; 3],
    /// d(force on the anchor node)/dL.
    pub length_anchor: [f64; 3],
}

/// One end of an element in the linearised node force balance (Eq. 16)
/// ([`ForceGradients::for_each_end`]): d(line force on node `row`)/d(position of column node
/// k) = `columns[k].1` x `block`, and d(line force on node `row`)/dL = `dL`.
#[allow(non_snake_case)] // dL: d/dL
pub(crate) struct End<'g> {
    /// The end node the line force acts on.
    pub(crate) row: usize,
    /// d(line force there)/d(fairlead position) [N/m].
    pub(crate) block: &'g [[f64; 3]; 3],
    /// d(line force there)/dL [N/m].
    pub(crate) dL: &'g [f64; 3],
    /// The nodes whose positions the force depends on, with the sign they enter with: the
    /// fairlead +, the anchor -.
    pub(crate) columns: [(usize, f64); 2],
}

impl ForceGradients {
    /// Calls `visit` for the element's two ends (fairlead first). Every linearisation (the
    /// Newton Jacobian, the predictor, the stiffness, the rates) walks an element's entries
    /// through this one function, with the resting-node rule of [`Layout::element_row`].
    pub(crate) fn for_each_end(&self, e: &crate::model::Element, mut visit: impl FnMut(End<'_>)) {
        let columns = [(e.fairlead, 1.0), (e.anchor, -1.0)];
        visit(End {
            row: e.fairlead,
            block: &self.fairlead,
            dL: &self.length_fairlead,
            columns,
        });
        visit(End {
            row: e.anchor,
            block: &self.anchor,
            dL: &self.length_anchor,
            columns,
        });
    }
}

/// The solved system.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// Node positions [m].
    pub positions: Vec<[f64; 3]>,
    /// Per element.
    pub elements: Vec<ElementState>,
    /// External force on each node (paper's sign, Eq. 16: the force applied to the node that
    /// keeps it in equilibrium): the given value, or the reaction [N].
    pub node_forces: Vec<[f64; 3]>,
    /// Outer Newton iterations (0: no outer loop was needed).
    pub iterations: usize,
    /// Largest node force residual over the force scale [-].
    pub residual: f64,
    /// The force scale residuals are measured against [N].
    pub force_scale: f64,
    /// Per node, the seabed's vertical reaction R >= 0 on a node resting on the seabed
    /// (node-seabed contact, frictionless) [N]; `None` for a node off the seabed (or without
    /// contact). Not part of `node_forces`.
    pub seabed_reactions: Vec<Option<f64>>,
}

impl Solution {
    /// The sum of the line forces on each node [N] (what the lines do to the node; for a
    /// vessel node, the mooring load on the vessel there).
    pub fn line_forces(&self, system: &System) -> Vec<[f64; 3]> {
        line_forces(system, &self.elements)
    }
}

/// The sum of the line forces on each node with the elements at `elements` [N].
pub(crate) fn line_forces(system: &System, elements: &[ElementState]) -> Vec<[f64; 3]> {
    let mut forces = vec![[0.0; 3]; system.nodes.len()];
    for (e, state) in system.elements.iter().zip(elements) {
        let (ff, fa) = (state.fairlead_force(), state.anchor_force());
        for k in 0..3 {
            forces[e.fairlead][k] += ff[k];
            forces[e.anchor][k] += fa[k];
        }
    }
    forces
}

/// Why a solve failed.
#[derive(Debug, Clone, PartialEq)]
pub enum SolveError {
    /// An element could not be solved at a state the outer solve had to accept.
    Element { element: usize, error: ElementError },
    /// The outer Newton iteration stopped without converging.
    NoConvergence {
        iterations: usize,
        residual: f64,
        /// The node and axis with the largest residual (deck numbering).
        worst: (usize, Axis),
    },
    /// The Jacobian is singular: the unknowns are not determined by the equations.
    Singular { unknown: String },
    /// A node ended below the seabed.
    BelowSeabed { node: usize, z: f64, depth: f64 },
    /// The iteration drove a node onto the seabed, where its force balance still pulls it
    /// down by `pull` [N] (the model has no node-seabed contact).
    OnSeabed {
        node: usize,
        z: f64,
        depth: f64,
        pull: f64,
    },
    /// A position given from outside is not finite.
    BadInput { message: String },
}

impl std::fmt::Display for SolveError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SolveError::Element { element, error } => write!(f, "element {element}: {error}"),
            SolveError::NoConvergence {
                iterations,
                residual,
                worst,
            } => write!(
                f,
                "the node force balance did not converge after {iterations} iterations: \
                 largest residual {residual:.3e} of the force scale, at node {} F{}",
                worst.0,
                worst.1.name()
            ),
            SolveError::Singular { unknown } => write!(
                f,
                "the system's Jacobian is singular: {unknown} is not determined by the equations"
            ),
            SolveError::BelowSeabed { node, z, depth } => write!(
                f,
                "node {node} ended at z = {z:.6} m, below the seabed at z = {} m: no \
                 equilibrium with the node off the seabed exists",
                -depth
            ),
            SolveError::OnSeabed {
                node,
                z,
                depth,
                pull,
            } => write!(
                f,
                "node {node} was driven onto the seabed at z = {} m ({:.3e} m above it), where \
                 its lines and weight still pull it down by {pull:.6e} N: the model has no \
                 node-seabed contact, and no equilibrium with the node off the seabed was found",
                -depth,
                z + depth
            ),
            SolveError::BadInput { message } => f.write_str(message),
        }
    }
}

impl std::error::Error for SolveError {}

/// Height above its seabed anchor within which a node counts as driven onto the seabed when
/// a solve fails, relative to the depth [-].
const ON_SEABED_HEIGHT: f64 = 1e-6;

/// Height above the seabed, relative to the depth, within which the line search cuts or
/// projects a step that would take a node below the seabed [-].
const NEAR_SEABED: f64 = 0.01;

/// The residual (relative to the force scale) below which pseudo-transient relaxation hands
/// over to Newton [-].
const RELAXED: f64 = 1e-4;

/// The most pseudo-transient steps before the fallback gives up.
const MAX_RELAX_STEPS: usize = 500;

/// One evaluation of the equations at a state.
struct Evaluation {
    elements: Vec<ElementState>,
    /// Residual per equation [N]; for a node resting on the seabed its Z row is the contact
    /// condition instead of the force balance (see [`Equilibrium::contact`]).
    residual: Vec<f64>,
    /// Per node, the seabed reaction of a node resting on the seabed [N] (empty when no
    /// node with seabed contact is on the seabed).
    resting: Vec<Option<f64>>,
    /// Sum of line forces on each node [N].
    line_forces: Vec<[f64; 3]>,
    force_scale: f64,
    /// The force error that rounding of the node positions alone causes: a few ulps of each
    /// element's size times its stiffness [N]. No tolerance below it can be met.
    rounding_floor: f64,
}

/// Where each unknown and equation sits in the banded Jacobian.
#[derive(Debug, Clone)]
pub(crate) struct Layout {
    /// Column of each node's coordinate, if iterated.
    pub(crate) position_column: Vec<[Option<usize>; 3]>,
    /// Column of each element's length, if iterated.
    pub(crate) length_column: Vec<Option<usize>>,
    /// Row of each node axis's force balance, if it is an equation.
    pub(crate) equation_row: Vec<[Option<usize>; 3]>,
    /// Unknown of each column.
    column_unknown: Vec<Unknown>,
    lower: usize,
    upper: usize,
}

impl Layout {
    fn new(system: &System) -> Layout {
        let n_nodes = system.nodes.len();
        let mut adjacency = vec![Vec::new(); n_nodes];
        for e in &system.elements {
            adjacency[e.anchor].push(e.fairlead);
            adjacency[e.fairlead].push(e.anchor);
        }
        let order = reverse_cuthill_mckee(&adjacency);
        let mut rank = vec![0; n_nodes];
        for (k, &node) in order.iter().enumerate() {
            rank[node] = k;
        }
        // Sort unknowns and equations by the rank of their node (a length by its nearer end),
        // so the Jacobian is banded along the node graph.
        let key = |u: &Unknown| match *u {
            Unknown::Position { node, axis } => (rank[node], 0, axis as usize),
            Unknown::Length { element } => {
                let e = &system.elements[element];
                (rank[e.anchor].min(rank[e.fairlead]), 1, element)
            }
        };
        let mut columns = system.unknowns.clone();
        columns.sort_by_key(key);
        let mut rows = system.equations.clone();
        rows.sort_by_key(|q| (rank[q.node], q.axis as usize));
        let mut position_column = vec![[None; 3]; n_nodes];
        let mut length_column = vec![None; system.elements.len()];
        for (c, u) in columns.iter().enumerate() {
            match *u {
                Unknown::Position { node, axis } => position_column[node][axis as usize] = Some(c),
                Unknown::Length { element } => length_column[element] = Some(c),
            }
        }
        let mut equation_row = vec![[None; 3]; n_nodes];
        for (r, q) in rows.iter().enumerate() {
            equation_row[q.node][q.axis as usize] = Some(r);
        }
        let mut layout = Layout {
            position_column,
            length_column,
            equation_row,
            column_unknown: columns,
            lower: 0,
            upper: 0,
        };
        let mut pattern = Vec::new();
        for (i, e) in system.elements.iter().enumerate() {
            layout.for_each_entry(e.anchor, e.fairlead, i, |r, c| pattern.push((r, c)));
        }
        let (lower, upper) = bandwidths(pattern);
        layout.lower = lower;
        layout.upper = upper;
        layout
    }

    /// The row that element entries of node `node`'s force balance along axis `a` go into.
    ///
    /// The resting-node rule, in one place (with [`moving_column`](Self::moving_column) and
    /// [`jacobian_column`](Self::jacobian_column)): a node resting on the seabed (`resting`,
    /// see [`Equilibrium::contact`]) has the contact condition -c g as its Z row, which no
    /// element enters (and no motion of other nodes: the vessel does not move it off the
    /// seabed).
    #[inline(always)] // in the Newton assembly, per entry
    pub(crate) fn element_row(
        &self,
        resting: &[Option<f64>],
        node: usize,
        a: usize,
    ) -> Option<usize> {
        self.equation_row[node][a].filter(|_| !(a == 2 && self::resting(resting, node)))
    }

    /// The column of node `node`'s coordinate `b` in a linearisation at a converged state:
    /// none for the z of a resting node, which does not move (dz = 0 exactly, so its entries,
    /// infinite ones of a line lying flat on the seabed among them, are left out).
    #[inline(always)] // in the Newton assembly, per entry
    pub(crate) fn moving_column(
        &self,
        resting: &[Option<f64>],
        node: usize,
        b: usize,
    ) -> Option<usize> {
        self.position_column[node][b].filter(|_| !(b == 2 && self::resting(resting, node)))
    }

    /// The column an entry `value` in node `node`'s coordinate `b` goes to in the Newton
    /// Jacobian: a resting node's z step is set by its contact row, so only the infinite
    /// entries there (which would meet a zero step) are left out; the finite ones stay, as the
    /// Newton step of the other unknowns depends on them while the node closes its gap.
    #[inline(always)] // in the Newton assembly, per entry
    pub(crate) fn jacobian_column(
        &self,
        resting: &[Option<f64>],
        node: usize,
        b: usize,
        value: f64,
    ) -> Option<usize> {
        self.position_column[node][b]
            .filter(|_| !(b == 2 && !value.is_finite() && self::resting(resting, node)))
    }

    /// Calls `visit(row, column)` for every Jacobian entry an element touches.
    pub(crate) fn for_each_entry(
        &self,
        anchor: usize,
        fairlead: usize,
        element: usize,
        mut visit: impl FnMut(usize, usize),
    ) {
        for row_node in [anchor, fairlead] {
            for r in self.equation_row[row_node].iter().flatten() {
                for col_node in [anchor, fairlead] {
                    for c in self.position_column[col_node].iter().flatten() {
                        visit(*r, *c);
                    }
                }
                if let Some(c) = self.length_column[element] {
                    visit(*r, c);
                }
            }
        }
    }
}

/// What the linearisations need from the structure alone (found once per [`Equilibrium`],
/// on first use): which bodies couple, and windows of the outer Jacobian's indices that are
/// unions of its diagonal blocks (the sets of unknowns and equations that its entries join),
/// so that a right-hand side within some windows is solved within them.
#[derive(Debug, Clone)]
pub(crate) struct Structure {
    /// [`System::body_coupling`].
    pub(crate) coupling: Vec<Vec<usize>>,
    /// Disjoint, ascending windows lo..hi.
    pub(crate) windows: Vec<(usize, usize)>,
    /// The window of each outer index.
    pub(crate) window_of: Vec<usize>,
}

impl Structure {
    fn new(system: &System, layout: &Layout) -> Structure {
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
        Structure {
            coupling: system.body_coupling(),
            windows,
            window_of,
        }
    }
}

/// The last converged state and the outer Jacobian assembled there (factored on first use):
/// the one value that the predictor of the next solve and every linearisation
/// ([`crate::stiffness::Linearisation`]) start from.
#[derive(Debug, Clone)]
pub(crate) struct Converged {
    /// Node positions [m].
    pub(crate) positions: Vec<[f64; 3]>,
    /// Per element, its state.
    pub(crate) elements: Vec<ElementState>,
    /// The seabed reactions of the resting nodes (see [`Equilibrium::contact`]); empty
    /// without contact nodes.
    pub(crate) resting: Vec<Option<f64>>,
    /// R_u at this state.
    pub(crate) jacobian: BandedMatrix,
}

/// An element's last accepted state, from which the next solve of it starts: its forces moved
/// to first order by its stiffness, (H, V) + K (dl, dh).
#[derive(Debug, Clone, Copy, PartialEq)]
#[allow(non_snake_case)] // H, V, K: the paper's forces and the element stiffness
pub struct WarmStart {
    pub l: f64,
    pub h: f64,
    pub H: f64,
    pub V: f64,
    pub K: [[f64; 2]; 2],
}

/// Everything a solve starts from (see [`Equilibrium::warm_state`]).
#[derive(Debug, Clone, PartialEq)]
pub struct WarmState {
    /// Node positions [m].
    pub positions: Vec<[f64; 3]>,
    /// Unstretched lengths [m].
    pub lengths: Vec<f64>,
    /// Per element, its last accepted state.
    pub guesses: Vec<Option<WarmStart>>,
    /// The last converged positions and element states (for the predictor).
    pub converged: Option<(Vec<[f64; 3]>, Vec<ElementState>)>,
}

impl WarmStart {
    #[allow(non_snake_case)] // H, V: the paper's forces
    fn guess(&self, l: f64, h: f64) -> (f64, f64) {
        let (dl, dh) = (l - self.l, h - self.h);
        let H = self.H + self.K[0][0] * dl + self.K[0][1] * dh;
        let V = self.V + self.K[1][0] * dl + self.K[1][1] * dh;
        if H > 0.0 && H.is_finite() && V.is_finite() {
            (H, V)
        } else {
            (self.H, self.V)
        }
    }
}

/// The warm state of a system's equilibrium: call [`Equilibrium::solve`] after changing
/// vessel positions; each solve starts from the last converged state.
#[derive(Debug, Clone)]
pub struct Equilibrium {
    system: System,
    pub(crate) layout: Layout,
    /// Current node positions (vessel and fix nodes as set; iterated coordinates as solved).
    positions: Vec<[f64; 3]>,
    /// Current unstretched lengths.
    lengths: Vec<f64>,
    /// Per element, the last converged (H, V).
    guesses: Vec<Option<WarmStart>>,
    /// The converged state of the last solve, with its Jacobian.
    pub(crate) converged: Option<Converged>,
    /// A matrix of the Jacobian's shape while there is no converged state to hold it, and two
    /// more for trial states, kept to avoid reallocating.
    spare: BandedMatrix,
    scratch: [BandedMatrix; 2],
    element_options: ElementOptions,
    /// Whether a warm solve starts from the first-order predictor (default: yes).
    predictor: bool,
    /// The columns of the solved z of nodes with seabed contact (kept at z >= -depth).
    contact_columns: Vec<usize>,
    /// Which bodies couple and the diagonal blocks of the outer Jacobian.
    structure: std::sync::OnceLock<Structure>,
}

impl Equilibrium {
    /// Prepares the solve of `system`, starting from the deck's positions and guesses.
    pub fn new(system: System) -> Equilibrium {
        let layout = Layout::new(&system);
        let n = system.unknowns.len();
        let spare = BandedMatrix::new(n, layout.lower, layout.upper);
        let scratch = [spare.clone(), spare.clone()];
        let contact_columns = system
            .nodes
            .iter()
            .enumerate()
            .filter(|(_, node)| node.seabed_contact)
            .filter_map(|(i, _)| layout.position_column[i][Axis::Z as usize])
            .collect();
        Equilibrium {
            contact_columns,
            positions: system.nodes.iter().map(|n| n.position).collect(),
            lengths: system.elements.iter().map(|e| e.properties.L).collect(),
            guesses: vec![None; system.elements.len()],
            converged: None,
            layout,
            spare,
            scratch,
            system,
            element_options: ElementOptions::default(),
            predictor: true,
            structure: std::sync::OnceLock::new(),
        }
    }

    /// The structure the linearisations work with, found on first use and kept.
    pub(crate) fn structure(&self) -> &Structure {
        self.structure
            .get_or_init(|| Structure::new(&self.system, &self.layout))
    }

    /// Finds the structure the linearisations work with (which bodies couple, the diagonal
    /// blocks of the outer Jacobian), as the first linearisation would: to keep it out of a
    /// timing.
    pub fn find_structure(&self) {
        self.structure();
    }

    /// A matrix of the outer Jacobian's shape: the spare one, or a new one.
    fn take_matrix(&mut self) -> BandedMatrix {
        let n = self.system.unknowns.len();
        let m = std::mem::replace(&mut self.spare, BandedMatrix::new(0, 0, 0));
        if m.n() == n {
            m
        } else {
            BandedMatrix::new(n, self.layout.lower, self.layout.upper)
        }
    }

    /// The settings of every element solve (default: [`ElementOptions::default`]).
    pub fn set_element_options(&mut self, options: ElementOptions) {
        self.element_options = options;
    }

    /// Sets the outer solve's tolerance and iteration limit (default: the deck's).
    pub fn set_solver_settings(&mut self, settings: crate::model::SolverSettings) {
        self.system.settings = settings;
    }

    /// Switches the first-order predictor of warm solves on or off (on by default; off only
    /// to measure what it saves: each warm solve then starts from the last converged state).
    pub fn set_predictor(&mut self, on: bool) {
        self.predictor = on;
    }

    /// The system being solved.
    pub fn system(&self) -> &System {
        &self.system
    }

    /// The half-bandwidths (lower, upper) of the outer Jacobian after ordering.
    pub fn bandwidths(&self) -> (usize, usize) {
        (self.layout.lower, self.layout.upper)
    }

    /// Moves a (non-iterated) node, e.g. a Vessel node, to `position` [m].
    pub fn set_position(&mut self, node: usize, position: [f64; 3]) -> Result<(), SolveError> {
        if position.iter().any(|x| !x.is_finite()) {
            return Err(SolveError::BadInput {
                message: format!(
                    "node {}: position {position:?} is not finite",
                    self.system.nodes[node].id
                ),
            });
        }
        for (k, &x) in position.iter().enumerate() {
            if !self.system.nodes[node].iterated[k] {
                self.positions[node][k] = x;
            }
        }
        Ok(())
    }

    /// The current node positions [m].
    pub fn positions(&self) -> &[[f64; 3]] {
        &self.positions
    }

    /// Solves the force balance from the current state.
    ///
    /// On failure nothing is lost: the unknowns, the element warm starts and the Jacobian go
    /// back to the last converged state, so the next solve starts from there.
    pub fn solve(&mut self) -> Result<Solution, SolveError> {
        // A failed solve changes neither `converged` (set only on success) nor the system, so
        // these three are all there is to put back.
        // (Without outer unknowns a failed solve changes nothing at all.)
        let has_unknowns = !self.system.unknowns.is_empty();
        let saved = if has_unknowns {
            (
                self.positions.clone(),
                self.lengths.clone(),
                self.guesses.clone(),
            )
        } else {
            (Vec::new(), Vec::new(), Vec::new())
        };
        // The predictor factors the converged state's Jacobian in place: before it moves out.
        let mut x = self.unknown_values();
        self.project(&mut x);
        let predicted = if self.predictor {
            self.predict(&x)
        } else {
            None
        };
        let empty = || BandedMatrix::new(0, 0, 0);
        let mut jacobian = match self.converged.as_mut() {
            Some(c) => std::mem::replace(&mut c.jacobian, empty()),
            None => self.take_matrix(),
        };
        let mut scratch = std::mem::replace(&mut self.scratch, [empty(), empty()]);
        let mut outcome = self.newton(x, predicted, &mut jacobian, &mut scratch);
        if let Err(first) = &outcome {
            if has_unknowns && !matches!(first, SolveError::BadInput { .. }) {
                // Newton from here found no equilibrium: start again from the same state and
                // relax towards one first (pseudo-transient continuation), then Newton.
                self.positions.clone_from(&saved.0);
                self.lengths.clone_from(&saved.1);
                self.guesses.clone_from(&saved.2);
                let mut x = self.unknown_values();
                self.project(&mut x);
                let [spare, _] = &mut scratch;
                if let Ok((relaxed, steps)) = self.relax(x, &mut jacobian, spare) {
                    if let Ok(mut solution) =
                        self.newton(relaxed, None, &mut jacobian, &mut scratch)
                    {
                        solution.iterations += steps;
                        outcome = Ok(solution);
                    }
                }
            }
        }
        self.scratch = scratch;
        // The last evaluated state's Jacobian: the new converged state's on success.
        match (&outcome, self.converged.as_mut()) {
            (Ok(_), Some(c)) => c.jacobian = jacobian,
            _ => self.spare = jacobian,
        }
        if outcome.is_err() && has_unknowns {
            let converged = self.converged.take().map(|c| (c.positions, c.elements));
            self.restore(WarmState {
                positions: saved.0,
                lengths: saved.1,
                guesses: saved.2,
                converged,
            });
        }
        outcome
    }

    /// The warm state: where the next solve starts from. Restoring it (into an equilibrium of
    /// the same system) makes the next solve repeat bit for bit what it would have done.
    pub fn warm_state(&self) -> WarmState {
        WarmState {
            positions: self.positions.clone(),
            lengths: self.lengths.clone(),
            guesses: self.guesses.clone(),
            converged: self
                .converged
                .as_ref()
                .map(|c| (c.positions.clone(), c.elements.clone())),
        }
    }

    /// Restores a warm state from [`Equilibrium::warm_state`]; the Jacobian of its converged
    /// state is re-assembled (deterministically) for the predictor and the stiffness.
    pub fn restore(&mut self, state: WarmState) {
        self.positions = state.positions;
        self.lengths = state.lengths;
        self.guesses = state.guesses;
        if let Some(old) = self.converged.take() {
            if old.jacobian.n() == self.system.unknowns.len() {
                self.spare = old.jacobian;
            }
        }
        if let Some((positions, elements)) = state.converged {
            // The same balance, contact rows and assembly as the evaluation that converged.
            let (_, mut residual, force_scale) = self.balance(&elements);
            let resting = self.contact(&positions, &mut residual, force_scale);
            let mut jacobian = self.take_matrix();
            self.assemble(&mut jacobian, &elements, &resting, &residual, force_scale);
            self.converged = Some(Converged {
                positions,
                elements,
                resting,
                jacobian,
            });
        }
    }

    /// Newton's method from `x` (or from `predicted`, after a vessel move) with the natural
    /// monotonicity line search, until the residual is below the tolerance (or at the
    /// rounding floor, [`Self::at_floor`]); `jacobian` holds the converged state's
    /// factorisation on entry and the last iterate's Jacobian on return.
    fn newton(
        &mut self,
        x: Vec<f64>,
        predicted: Option<Vec<f64>>,
        jacobian: &mut BandedMatrix,
        scratch: &mut [BandedMatrix; 2],
    ) -> Result<Solution, SolveError> {
        let settings = self.system.settings;
        let n = self.system.unknowns.len();
        let [spare, third] = scratch;
        let mut step = vec![0.0; n];
        // `trial_step` holds the simplified Newton correction at x (with the previous
        // iterate's factorisation), from the chord step or the line search; `simplified`
        // says whether it does.
        let mut trial_step = vec![0.0; n];
        let (mut x, mut eval, mut iterations, mut simplified) = self.first_iterate(
            x,
            predicted,
            jacobian,
            spare,
            third,
            &mut step,
            &mut trial_step,
        )?;
        // The last element force change of a Newton correction at the rounding floor [-].
        let mut floor_change = f64::INFINITY;
        loop {
            let (residual, _) = self.residual_norm(&eval);
            let floor = eval.rounding_floor / eval.force_scale;
            let mut step_ready = false;
            if residual <= settings.tolerance.max(floor) {
                let converged = residual <= settings.tolerance
                    || n == 0
                    || self.at_floor(
                        &x,
                        &eval,
                        simplified.then_some(&trial_step[..]),
                        jacobian,
                        &mut step,
                        &mut step_ready,
                        &mut floor_change,
                    )?;
                if converged {
                    self.accept(&x, &eval);
                    self.keep_converged(&eval);
                    return self.finish(eval, iterations, residual);
                }
            }
            if iterations >= settings.max_iterations {
                return Err(self.no_convergence(&eval, iterations));
            }
            iterations += 1;
            if !step_ready {
                self.newton_step(&x, &eval, jacobian, &mut step)?;
            }
            let (trial, trial_eval, solved) = self.line_search(
                &x,
                &eval,
                &step,
                jacobian,
                spare,
                &mut trial_step,
                iterations,
            )?;
            simplified = solved;
            x = trial;
            eval = trial_eval;
            std::mem::swap(jacobian, spare);
            self.accept(&x, &eval);
        }
    }

    /// Keeps the state of the converged evaluation `eval` (in the last converged state's
    /// arrays, without allocating); its Jacobian, the iteration's last, goes in when the solve
    /// returns.
    fn keep_converged(&mut self, eval: &Evaluation) {
        match &mut self.converged {
            Some(c) => {
                c.positions.clone_from(&self.positions);
                c.elements.clone_from(&eval.elements);
                c.resting.clone_from(&eval.resting);
            }
            None => {
                self.converged = Some(Converged {
                    positions: self.positions.clone(),
                    elements: eval.elements.clone(),
                    resting: eval.resting.clone(),
                    jacobian: BandedMatrix::new(0, 0, 0),
                })
            }
        }
    }

    /// The first iterate of [`newton`](Self::newton): after a vessel move, the prediction,
    /// and from there one chord step with the converged state's factorisation (made by the
    /// predictor) if it passes the monotonicity test; otherwise `x`. Returns the iterate, its
    /// evaluation (its Jacobian in `jacobian`), the iterations taken and whether
    /// `trial_step` holds the simplified correction there.
    #[allow(clippy::too_many_arguments)] // the iteration's work arrays
    fn first_iterate(
        &mut self,
        x: Vec<f64>,
        predicted: Option<Vec<f64>>,
        jacobian: &mut BandedMatrix,
        spare: &mut BandedMatrix,
        third: &mut BandedMatrix,
        step: &mut [f64],
        trial_step: &mut [f64],
    ) -> Result<(Vec<f64>, Evaluation, usize, bool), SolveError> {
        let Some(p) = predicted else {
            let eval = self.evaluate(&x, Some(jacobian))?;
            return Ok((x, eval, 0, false));
        };
        let Ok(e) = self.evaluate(&p, Some(spare)) else {
            let eval = self.evaluate(&x, Some(jacobian))?;
            return Ok((x, eval, 0, false));
        };
        match self.chord_step(&p, &e, jacobian, third, step, trial_step) {
            Some((next, t)) => {
                std::mem::swap(jacobian, third);
                Ok((next, t, 1, true))
            }
            None => {
                std::mem::swap(jacobian, spare);
                Ok((p, e, 0, false))
            }
        }
    }

    /// Below the tolerance: converged. At the rounding floor above it, the node residuals no
    /// longer bound the error: along a long chain of stiff segments each node's imbalance is
    /// at the floor, but the element forces are off by their sum. Converged there only once
    /// the Newton correction at x changes no element's end forces by more than the tolerance
    /// (relative to the force scale), or stops shrinking (then it is rounding as well). The
    /// simplified correction at x (`simplified`), if at hand, saves a factorisation; it agrees
    /// with Newton's to first order. Otherwise the Newton step goes into `step` and
    /// `step_ready` says so.
    #[allow(clippy::too_many_arguments)] // the iteration's work arrays
    fn at_floor(
        &self,
        x: &[f64],
        eval: &Evaluation,
        simplified: Option<&[f64]>,
        jacobian: &mut BandedMatrix,
        step: &mut [f64],
        step_ready: &mut bool,
        floor_change: &mut f64,
    ) -> Result<bool, SolveError> {
        let correction = match simplified {
            Some(trial_step) => trial_step,
            None => {
                self.newton_step(x, eval, jacobian, step)?;
                *step_ready = true;
                &*step
            }
        };
        let tolerance = self.system.settings.tolerance;
        let change = self.element_force_change(eval, correction) / eval.force_scale;
        let done = change <= tolerance || change > 0.5 * *floor_change;
        *floor_change = change;
        Ok(done)
    }

    /// The backtracking line search along the Newton `step` from `x`: the first trial (of
    /// at most 30, halving) that passes the natural monotonicity test (Deuflhard: the trial
    /// residual, mapped through this iterate's Jacobian, gives a shorter Newton step) or
    /// converges. Returns the trial, its evaluation (its Jacobian in `spare`) and whether
    /// `trial_step` holds its simplified correction.
    #[allow(clippy::too_many_arguments)] // the iteration's work arrays
    fn line_search(
        &self,
        x: &[f64],
        eval: &Evaluation,
        step: &[f64],
        jacobian: &BandedMatrix,
        spare: &mut BandedMatrix,
        trial_step: &mut [f64],
        iterations: usize,
    ) -> Result<(Vec<f64>, Evaluation, bool), SolveError> {
        let tolerance = self.system.settings.tolerance;
        let step_norm = norm(step);
        let mut alpha = self.length_step_limit(x, step);
        // A node near the seabed (within NEAR_SEABED of the depth) that the step would take
        // below it: the step is cut where the first one lands, and the trials are projected
        // onto the seabed for nodes near it. A node far above it is left to the line search (a
        // Newton step from a poor start often overshoots the seabed by far; cutting there
        // would cost a full evaluation of a far trial), until it comes near.
        let seabed = -self.system.environment.depth;
        let near = seabed + NEAR_SEABED * self.system.environment.depth;
        for &c in &self.contact_columns {
            if step[c] < 0.0 && x[c] > seabed && x[c] <= near && x[c] + step[c] < seabed {
                alpha = alpha.min((x[c] - seabed) / -step[c]);
            }
        }
        let mut last_error = None;
        for _ in 0..30 {
            let mut trial: Vec<f64> = x.iter().zip(step).map(|(a, d)| a + alpha * d).collect();
            self.project_near(x, &mut trial);
            match self.evaluate(&trial, Some(spare)) {
                Ok(t) => {
                    for (s, r) in trial_step.iter_mut().zip(&t.residual) {
                        *s = -r;
                    }
                    let solved = jacobian.solve(trial_step).is_ok();
                    let shorter = solved && norm(trial_step) <= (1.0 - alpha / 2.0) * step_norm;
                    let floor = t.rounding_floor / t.force_scale;
                    if shorter || self.residual_norm(&t).0 <= tolerance.max(floor) {
                        return Ok((trial, t, solved));
                    }
                }
                Err(e) => last_error = Some(e),
            }
            alpha *= 0.5;
        }
        Err(match last_error {
            Some(e) => self.diagnose(eval, e),
            None => self.no_convergence(eval, iterations),
        })
    }

    /// Pseudo-transient continuation (Kelley and Keyes 1998), the fallback when Newton from
    /// the start finds no equilibrium: each Connect coordinate gets a pseudo-time damping,
    /// (J - (s/tau) I) dx = -R with s = force scale / depth [N/m], so that a small tau moves
    /// the nodes a little along their net force (the physical relaxation of the net, which
    /// follows a slack or nearly weightless line until it becomes taut, where Newton's step
    /// points anywhere along the slack), and tau grows as the residual falls (switched
    /// evolution relaxation: tau *= |R_old| / |R_new|), which turns the step into Newton's.
    /// Iterated lengths and the resting nodes' contact rows have no damping. Returns the
    /// relaxed unknowns once the residual is below [`RELAXED`] of the force scale, and the
    /// steps taken; `Err` if [`MAX_RELAX_STEPS`] did not get there.
    fn relax(
        &mut self,
        mut x: Vec<f64>,
        jacobian: &mut BandedMatrix,
        spare: &mut BandedMatrix,
    ) -> Result<(Vec<f64>, usize), SolveError> {
        let depth = self.system.environment.depth;
        let mut eval = self.evaluate(&x, Some(jacobian))?;
        let relative = |e: &Evaluation| norm(&e.residual) / e.force_scale;
        let mut r = relative(&eval);
        let length_pairs = self.length_pairs(&eval);
        // First steps move a node by about 1 % of the depth.
        let mut tau = 0.01 / r.max(f64::MIN_POSITIVE);
        let mut step = vec![0.0; x.len()];
        for steps in 0..MAX_RELAX_STEPS {
            if self.residual_norm(&eval).0 <= RELAXED {
                return Ok((x, steps));
            }
            let damping = eval.force_scale / depth / tau;
            for (node, columns) in self.layout.position_column.iter().enumerate() {
                for (a, column) in columns.iter().enumerate() {
                    let (Some(c), Some(row)) =
                        (column, self.layout.element_row(&eval.resting, node, a))
                    else {
                        continue;
                    };
                    let added = jacobian.add(row, *c, -damping);
                    debug_assert!(added.is_ok(), "{added:?}");
                }
            }
            for &(element, row, axis, c) in &length_pairs {
                // A taut line pulls its end node less as it lengthens: d(force)/dL has the
                // sign opposite to the line's force on the node along the row's axis.
                let state = &eval.elements[element];
                let e = &self.system.elements[element];
                let force = if self.layout.equation_row[e.fairlead][axis] == Some(row) {
                    state.fairlead_force()[axis]
                } else {
                    state.anchor_force()[axis]
                };
                let sign = if force > 0.0 { -1.0 } else { 1.0 };
                let added = jacobian.add(row, c, sign * eval.force_scale / x[c] / tau);
                debug_assert!(added.is_ok(), "{added:?}");
            }
            let solved = jacobian.factor().is_ok() && {
                for (d, q) in step.iter_mut().zip(&eval.residual) {
                    *d = -q;
                }
                jacobian.solve(&mut step).is_ok()
            };
            let mut trial = None;
            if solved {
                let alpha = self.length_step_limit(&x, &step);
                let mut next: Vec<f64> = x.iter().zip(&step).map(|(a, d)| a + alpha * d).collect();
                self.project(&mut next);
                if let Ok(t) = self.evaluate(&next, Some(spare)) {
                    let r_next = relative(&t);
                    if r_next.is_finite() && r_next <= 10.0 * r {
                        trial = Some((next, t, r_next));
                    }
                }
            }
            match trial {
                Some((next, t, r_next)) => {
                    tau *= (r / r_next.max(f64::MIN_POSITIVE)).clamp(0.1, 10.0);
                    x = next;
                    eval = t;
                    r = r_next;
                    std::mem::swap(jacobian, spare);
                    self.accept(&x, &eval);
                }
                None => {
                    // Shorter pseudo-time; the Jacobian at x again (the damping went into it).
                    tau *= 0.25;
                    eval = self.evaluate(&x, Some(jacobian))?;
                }
            }
        }
        Err(self.no_convergence(&eval, MAX_RELAX_STEPS))
    }

    /// For the pseudo-time damping of the iterated lengths, which have no force balance of
    /// their own: each length's column paired with an equation no coordinate is paired with
    /// (the given force of a Vessel or Fix node axis at one of the element's ends, where the
    /// line's force is largest), as (element, row, axis, column). A length with no such
    /// equation left is not damped.
    fn length_pairs(&self, eval: &Evaluation) -> Vec<(usize, usize, usize, usize)> {
        let layout = &self.layout;
        let mut taken = vec![false; self.system.equations.len()];
        for (node, rows) in layout.equation_row.iter().enumerate() {
            for (a, row) in rows.iter().enumerate() {
                if let (Some(r), Some(_)) = (row, layout.position_column[node][a]) {
                    taken[*r] = true;
                }
            }
        }
        let mut pairs = Vec::new();
        for (i, column) in layout.length_column.iter().enumerate() {
            let Some(c) = *column else { continue };
            let e = &self.system.elements[i];
            let state = &eval.elements[i];
            let mut best: Option<(f64, usize, usize)> = None;
            for (node, force) in [
                (e.fairlead, state.fairlead_force()),
                (e.anchor, state.anchor_force()),
            ] {
                for (a, f) in force.iter().enumerate() {
                    if let Some(r) = layout.equation_row[node][a] {
                        if !taken[r] && best.is_none_or(|(g, _, _)| f.abs() > g) {
                            best = Some((f.abs(), r, a));
                        }
                    }
                }
            }
            if let Some((_, r, a)) = best {
                taken[r] = true;
                pairs.push((i, r, a, c));
            }
        }
        pairs
    }

    /// Why the iteration stopped at `eval` without converging: the residual and where it is
    /// largest, unless [`diagnose`](Self::diagnose) finds a node driven onto the seabed.
    fn no_convergence(&self, eval: &Evaluation, iterations: usize) -> SolveError {
        let (residual, worst) = self.residual_norm(eval);
        self.diagnose(
            eval,
            SolveError::NoConvergence {
                iterations,
                residual,
                worst,
            },
        )
    }

    /// The Newton step at `x`: factors `jacobian` (assembled at `x` by `evaluate`;
    /// regularised where a node coordinate has no stiffness) and solves J step = -R.
    fn newton_step(
        &self,
        x: &[f64],
        eval: &Evaluation,
        jacobian: &mut BandedMatrix,
        step: &mut [f64],
    ) -> Result<(), SolveError> {
        if let Err(e) = jacobian.factor() {
            self.factor_regularised(x, eval, jacobian, e)
                .map_err(|e| self.diagnose(eval, e))?;
        }
        for (s, r) in step.iter_mut().zip(&eval.residual) {
            *s = -r;
        }
        jacobian
            .solve(step)
            .map_err(|e| self.diagnose(eval, self.singular(e)))
    }

    /// The largest change of any element's end forces (H, V, H_A, V_A) that the correction
    /// `step` (in column order) would make, to first order through the element sensitivities
    /// at `eval`, plus the tension times the horizontal rotation of the element [N].
    #[allow(non_snake_case)] // dL: d/dL
    fn element_force_change(&self, eval: &Evaluation, step: &[f64]) -> f64 {
        let layout = &self.layout;
        let moved = |node: usize| -> [f64; 3] {
            layout.position_column[node].map(|c| c.map_or(0.0, |c| step[c]))
        };
        let mut worst: f64 = 0.0;
        for (i, (e, st)) in self.system.elements.iter().zip(&eval.elements).enumerate() {
            let (df, da) = (moved(e.fairlead), moved(e.anchor));
            let d = [df[0] - da[0], df[1] - da[1], df[2] - da[2]];
            let dL = layout.length_column[i].map_or(0.0, |c| step[c]);
            if d == [0.0; 3] && dL == 0.0 {
                continue;
            }
            let [ex, ey] = st.direction;
            let dl = ex * d[0] + ey * d[1];
            let lateral = (-ey * d[0] + ex * d[1]).abs();
            let dh = d[2];
            let props = LineProperties {
                L: st.L,
                ..e.properties
            };
            let sens = st.solution.sensitivity(&props);
            // (An infinite entry, dV/dh of a line lying flat on the seabed, is skipped: it
            // meets no vertical motion there, which the closed form keeps on the seabed.)
            for (row, dfdL) in sens.spans.iter().zip(sens.length) {
                let change = (row[0] * dl + row[1] * dh + dfdL * dL).abs();
                if change.is_finite() {
                    worst = worst.max(change);
                }
            }
            if st.l > 0.0 {
                worst = worst.max(st.solution.H * lateral / st.l);
            }
        }
        worst
    }

    /// One simplified-Newton step from `x` with `factored` (the previous converged state's
    /// factorisation), accepted only if it passes the natural monotonicity test at full
    /// length; the trial's Jacobian goes into `into`. `None`: not accepted (or not possible).
    fn chord_step(
        &self,
        x: &[f64],
        eval: &Evaluation,
        factored: &BandedMatrix,
        into: &mut BandedMatrix,
        step: &mut [f64],
        trial_step: &mut [f64],
    ) -> Option<(Vec<f64>, Evaluation)> {
        if !factored.is_factored() || x.is_empty() {
            return None;
        }
        for (s, r) in step.iter_mut().zip(&eval.residual) {
            *s = -r;
        }
        factored.solve(step).ok()?;
        if self
            .layout
            .column_unknown
            .iter()
            .enumerate()
            .any(|(c, u)| matches!(u, Unknown::Length { .. }) && step[c] < -0.9 * x[c])
        {
            return None;
        }
        let mut trial: Vec<f64> = x.iter().zip(step.iter()).map(|(a, d)| a + d).collect();
        self.project(&mut trial);
        let t = self.evaluate(&trial, Some(into)).ok()?;
        for (s, r) in trial_step.iter_mut().zip(&t.residual) {
            *s = -r;
        }
        factored.solve(trial_step).ok()?;
        let floor = t.rounding_floor / t.force_scale;
        let converged = self.residual_norm(&t).0 <= self.system.settings.tolerance.max(floor);
        (converged || norm(trial_step) <= 0.5 * norm(step)).then_some((trial, t))
    }

    /// The first-order predictor: after fixed nodes (vessel nodes) moved by dx since the last
    /// converged solve, the unknowns move by du = -R_u^-1 R_x dx (the implicit function
    /// theorem on the converged equations), using the Jacobian assembled there. `None` if
    /// nothing moved or there is no converged state to predict from.
    fn predict(&mut self, x: &[f64]) -> Option<Vec<f64>> {
        if x.is_empty() {
            return None;
        }
        let converged = self.converged.as_ref()?;
        let moved: Vec<[f64; 3]> = self
            .positions
            .iter()
            .zip(&converged.positions)
            .map(|(p, q)| [p[0] - q[0], p[1] - q[1], p[2] - q[2]])
            .collect();
        if moved.iter().all(|d| d == &[0.0; 3]) {
            return None;
        }
        let mut rhs = vec![0.0; x.len()];
        for (i, e) in self.system.elements.iter().enumerate() {
            let (df, da) = (moved[e.fairlead], moved[e.anchor]);
            if df == [0.0; 3] && da == [0.0; 3] {
                continue;
            }
            let state = &converged.elements[i];
            let props = LineProperties {
                L: state.L,
                ..e.properties
            };
            let g = state.force_gradients(&props);
            // The fairlead's block times its motion plus the anchor's (negated): one product
            // with the relative motion per row end.
            let d = [0, 1, 2].map(|b| df[b] - da[b]);
            g.for_each_end(e, |end| {
                for (a, entries) in end.block.iter().enumerate() {
                    if let Some(r) = self.layout.element_row(&converged.resting, end.row, a) {
                        rhs[r] -= (0..3).map(|b| entries[b] * d[b]).sum::<f64>();
                    }
                }
            });
        }
        let converged = self.converged.as_mut()?;
        if !converged.jacobian.is_factored() {
            converged.jacobian.factor().ok()?;
        }
        converged.jacobian.solve(&mut rhs).ok()?;
        let alpha = self.length_step_limit(x, &rhs);
        let mut predicted: Vec<f64> = x.iter().zip(&rhs).map(|(a, d)| a + alpha * d).collect();
        self.project(&mut predicted);
        Some(predicted)
    }

    /// The largest fraction of `step` from `x` that keeps every iterated length positive: at
    /// most a tenfold shrink per step (1 if no length shrinks that much).
    fn length_step_limit(&self, x: &[f64], step: &[f64]) -> f64 {
        let mut alpha: f64 = 1.0;
        for (c, u) in self.layout.column_unknown.iter().enumerate() {
            if matches!(u, Unknown::Length { .. }) && step[c] < -0.9 * x[c] {
                alpha = alpha.min(-0.9 * x[c] / step[c]);
            }
        }
        alpha
    }

    /// [`project`](Self::project) for the nodes within [`NEAR_SEABED`] of the depth above the
    /// seabed at `x` (the line search's projection).
    fn project_near(&self, x: &[f64], trial: &mut [f64]) {
        let depth = self.system.environment.depth;
        self.project_where(trial, |c| x[c] <= -depth + NEAR_SEABED * depth);
    }

    /// Keeps the nodes with seabed contact at or above the seabed: the projection of a Newton
    /// trial onto z >= -depth (a node that would pass below the seabed lands on it, where
    /// [`contact`](Self::contact) decides whether it rests or lifts off).
    fn project(&self, x: &mut [f64]) {
        self.project_where(x, |_| true);
    }

    /// Puts the contact columns `c` of `x` for which `chosen(c)` on the seabed where below it.
    fn project_where(&self, x: &mut [f64], chosen: impl Fn(usize) -> bool) {
        let seabed = -self.system.environment.depth;
        for &c in &self.contact_columns {
            if x[c] < seabed && chosen(c) {
                x[c] = seabed;
            }
        }
    }

    /// After the Jacobian at `x` failed to factor with `error`: where a node's coordinate is
    /// singular because no line at the node resists that motion to first order (every line
    /// there slack, H = 0, or hanging straight, l = 0, where a folded line's lateral stiffness
    /// tends to zero like W / (2 ln(1/H)): a buoy right below its fairlead), the Jacobian is
    /// re-assembled at `x` with the string stiffness of the node's lines, the sum of T/L over
    /// them, added on that coordinate's diagonal (restoring), and factored again, for each
    /// singular column in turn. This changes only the Newton path, not the equations: the
    /// residual and the convergence test are the model's, and a node whose balance along that
    /// coordinate already holds (R = 0) is not moved by it. `Err`: still singular (a
    /// non-finite entry, a length, no tension at the node), as `error` says.
    fn factor_regularised(
        &self,
        x: &[f64],
        eval: &Evaluation,
        jacobian: &mut BandedMatrix,
        mut error: BandedError,
    ) -> Result<(), SolveError> {
        let mut added: Vec<(usize, usize, f64)> = Vec::new();
        for _ in 0..16 {
            let BandedError::Singular { column, pivot } = error else {
                break;
            };
            let Some(&Unknown::Position { node, axis }) = self.layout.column_unknown.get(column)
            else {
                break;
            };
            let Some(row) = self.layout.equation_row[node][axis as usize] else {
                break;
            };
            if !pivot.is_finite() || added.iter().any(|&(_, c, _)| c == column) {
                break;
            }
            let stiffness: f64 = self
                .system
                .elements
                .iter()
                .zip(&eval.elements)
                .map(|(e, st)| {
                    let tension = if e.fairlead == node {
                        st.solution.fairlead_tension()
                    } else if e.anchor == node {
                        st.solution.anchor_tension()
                    } else {
                        0.0
                    };
                    tension / st.L
                })
                .sum();
            if !(stiffness > 0.0 && stiffness.is_finite()) {
                break;
            }
            added.push((row, column, -stiffness));
            self.evaluate(x, Some(jacobian))?;
            for &(r, c, k) in &added {
                if jacobian.add(r, c, k).is_err() {
                    return Err(self.singular(error));
                }
            }
            match jacobian.factor() {
                Ok(()) => return Ok(()),
                Err(e) => error = e,
            }
        }
        Err(self.singular(error))
    }

    /// Why a solve failed at the accepted iterate `eval` (the current state): `error`, unless
    /// the iteration drove a node onto the seabed (the fairlead of a seabed-anchored element,
    /// within [`ON_SEABED_HEIGHT`] of the depth above its anchor) where its force balance still pulls
    /// it down. There the element's vertical stiffness is infinite (a line stretched on the
    /// seabed lifts like the square root of the height), so Newton can only creep towards
    /// the seabed, and at the seabed the node's z is undetermined: the solver then reports
    /// the node and the pull rather than the Jacobian's singularity or a trial's span below
    /// the seabed.
    fn diagnose(&self, eval: &Evaluation, error: SolveError) -> SolveError {
        let system = &self.system;
        let depth = system.environment.depth;
        // (node, its z from the anchor and the span, the pull)
        let mut sunk: Option<(usize, f64, f64)> = None;
        for (e, state) in system.elements.iter().zip(&eval.elements) {
            if !e.properties.anchor_on_seabed
                || state.h > ON_SEABED_HEIGHT * depth
                || system.nodes[e.fairlead].seabed_contact
            {
                continue;
            }
            let Some(r) = self.layout.equation_row[e.fairlead][Axis::Z as usize] else {
                continue;
            };
            let pull = -eval.residual[r];
            if pull > system.settings.tolerance * eval.force_scale
                && sunk.is_none_or(|(_, _, p)| pull > p)
            {
                let z = self.positions[e.anchor][2] + state.h;
                sunk = Some((e.fairlead, z, pull));
            }
        }
        match sunk {
            Some((node, z, pull)) => SolveError::OnSeabed {
                node: system.nodes[node].id,
                z,
                depth,
                pull,
            },
            None => error,
        }
    }

    fn singular(&self, error: BandedError) -> SolveError {
        let unknown = match error {
            BandedError::Singular { column, .. } => self
                .layout
                .column_unknown
                .get(column)
                .map(|u| self.system.describe(*u))
                .unwrap_or_else(|| format!("unknown {column}")),
            other => format!("{other:?}"),
        };
        SolveError::Singular { unknown }
    }

    /// The current values of the unknowns, in column order.
    fn unknown_values(&self) -> Vec<f64> {
        self.layout
            .column_unknown
            .iter()
            .map(|u| match *u {
                Unknown::Position { node, axis } => self.positions[node][axis as usize],
                Unknown::Length { element } => self.lengths[element],
            })
            .collect()
    }

    /// Writes the unknowns into positions and lengths.
    fn apply(&self, x: &[f64], positions: &mut [[f64; 3]], lengths: &mut [f64]) {
        for (c, u) in self.layout.column_unknown.iter().enumerate() {
            match *u {
                Unknown::Position { node, axis } => positions[node][axis as usize] = x[c],
                Unknown::Length { element } => lengths[element] = x[c],
            }
        }
    }

    /// Keeps the state of an accepted iterate (positions, lengths, element warm starts).
    fn accept(&mut self, x: &[f64], eval: &Evaluation) {
        if !x.is_empty() {
            let mut positions = std::mem::take(&mut self.positions);
            let mut lengths = std::mem::take(&mut self.lengths);
            self.apply(x, &mut positions, &mut lengths);
            self.positions = positions;
            self.lengths = lengths;
        }
        for (g, e) in self.guesses.iter_mut().zip(&eval.elements) {
            if e.solution.H > 0.0 {
                *g = Some(WarmStart {
                    l: e.l,
                    h: e.h,
                    H: e.solution.H,
                    V: e.solution.V,
                    K: e.solution.stiffness,
                });
            }
        }
    }

    /// Largest residual over the force scale, and where it is.
    fn residual_norm(&self, eval: &Evaluation) -> (f64, (usize, Axis)) {
        let mut worst = (0.0, (0, Axis::X));
        for q in &self.system.equations {
            let r = self.layout.equation_row[q.node][q.axis as usize].expect("equation row");
            let value = eval.residual[r].abs() / eval.force_scale;
            if value >= worst.0 {
                worst = (value, (self.system.nodes[q.node].id, q.axis));
            }
        }
        worst
    }

    /// Solves every element at the state `x` and forms the residuals (and, if asked, the
    /// Jacobian into `jacobian`).
    fn evaluate(
        &self,
        x: &[f64],
        jacobian: Option<&mut BandedMatrix>,
    ) -> Result<Evaluation, SolveError> {
        // Without outer unknowns the state is the current one: no copies.
        let (positions, lengths) = if x.is_empty() {
            (
                std::borrow::Cow::Borrowed(&self.positions[..]),
                std::borrow::Cow::Borrowed(&self.lengths[..]),
            )
        } else {
            let mut positions = self.positions.clone();
            let mut lengths = self.lengths.clone();
            self.apply(x, &mut positions, &mut lengths);
            (
                std::borrow::Cow::Owned(positions),
                std::borrow::Cow::Owned(lengths),
            )
        };
        let system = &self.system;
        let seabed = -system.environment.depth;
        let contact = !self.contact_columns.is_empty();
        let mut elements = Vec::with_capacity(system.elements.len());
        let mut rounding_floor: f64 = 0.0;
        for (i, e) in system.elements.iter().enumerate() {
            let (ra, rf) = (positions[e.anchor], positions[e.fairlead]);
            let d = [rf[0] - ra[0], rf[1] - ra[1], rf[2] - ra[2]];
            let l = (d[0] * d[0] + d[1] * d[1]).sqrt();
            let h = d[2];
            let direction = if l > 0.0 {
                [d[0] / l, d[1] / l]
            } else {
                [1.0, 0.0]
            };
            // A line whose anchor node rests on the seabed can lie on the seabed from it
            // (Eqs. 6-10), as from a seabed anchor.
            let anchor_rests = contact
                && !e.omit_contact
                && system.nodes[e.anchor].seabed_contact
                && ra[2] <= seabed;
            let props = LineProperties {
                L: lengths[i],
                anchor_on_seabed: e.properties.anchor_on_seabed || anchor_rests,
                ..e.properties
            };
            let guess = self.guesses[i].map(|g| g.guess(l, h));
            let solution =
                element::solve(l, h, &props, guess, &self.element_options).map_err(|error| {
                    SolveError::Element {
                        element: e.id,
                        error,
                    }
                })?;
            let k = solution
                .stiffness
                .iter()
                .flatten()
                .filter(|k| k.is_finite())
                .fold(0.0f64, |m, k| m.max(k.abs()));
            let size =
                l + h.abs() + lengths[i] + ra.iter().chain(&rf).fold(0.0f64, |m, x| m.max(x.abs()));
            rounding_floor = rounding_floor.max(16.0 * f64::EPSILON * size * k);
            elements.push(ElementState {
                l,
                h,
                direction,
                L: lengths[i],
                solution,
            });
        }
        let (line_forces, mut residual, force_scale) = self.balance(&elements);
        let resting = self.contact(&positions, &mut residual, force_scale);
        if let Some(j) = jacobian {
            if x.is_empty() {
                j.clear();
            } else {
                self.assemble(j, &elements, &resting, &residual, force_scale);
            }
        }
        Ok(Evaluation {
            elements,
            residual,
            resting,
            line_forces,
            force_scale,
            rounding_floor,
        })
    }

    /// The node force balance (Eq. 16: line forces + external force + weight and buoyancy)
    /// with the elements at `elements`: the line forces on each node [N], the residual of each
    /// equation [N] and the force scale (the largest tension, given force or weight) [N].
    fn balance(&self, elements: &[ElementState]) -> (Vec<[f64; 3]>, Vec<f64>, f64) {
        let system = &self.system;
        let mut line_forces = vec![[0.0; 3]; system.nodes.len()];
        let mut force_scale: f64 = 0.0;
        for (e, state) in system.elements.iter().zip(elements) {
            let ff = state.fairlead_force();
            let fa = state.anchor_force();
            for k in 0..3 {
                line_forces[e.fairlead][k] += ff[k];
                line_forces[e.anchor][k] += fa[k];
            }
            force_scale = force_scale
                .max(state.solution.fairlead_tension())
                .max(state.solution.anchor_tension());
        }
        let mut residual = vec![0.0; system.equations.len()];
        for q in &system.equations {
            let node = &system.nodes[q.node];
            let k = q.axis as usize;
            let given = node.force[k].unwrap_or(0.0);
            let weight = if q.axis == Axis::Z {
                -node.mass * system.environment.g
                    + system.environment.rho * system.environment.g * node.displaced_volume
            } else {
                0.0
            };
            force_scale = force_scale.max(given.abs()).max(weight.abs());
            let r = self.layout.equation_row[q.node][k].expect("equation row");
            // Eq. 16: line forces + external force + weight and buoyancy = 0.
            residual[r] = line_forces[q.node][k] + given + weight;
        }
        (line_forces, residual, force_scale.max(f64::MIN_POSITIVE))
    }

    /// Node-seabed contact (frictionless): the gap g = z + depth >= 0, the seabed's vertical
    /// reaction R >= 0 and R g = 0, as the semismooth equation max(r_z, -c g) = 0 in place of
    /// the node's Z force balance r_z = 0 (r_z without the seabed; c = force scale / depth, a
    /// scale only), solved in the same Newton iteration as everything else. A node off the
    /// seabed keeps its force balance; the step projection ([`project`](Self::project)) lands
    /// a node that would pass below the seabed on it (g = 0), where it rests if its lines and
    /// weight pull it down (r_z < 0: R = -r_z, and its row becomes -c g, so the node stays)
    /// and lifts off under its force balance otherwise. (This is the limit of a large c: the
    /// seabed holds no node above it.) Writes the contact condition into the resting nodes'
    /// rows of `residual` and returns the reactions per node (empty when no node with contact
    /// is on the seabed).
    fn contact(
        &self,
        positions: &[[f64; 3]],
        residual: &mut [f64],
        force_scale: f64,
    ) -> Vec<Option<f64>> {
        if self.contact_columns.is_empty() {
            return Vec::new();
        }
        let depth = self.system.environment.depth;
        let scale = force_scale / depth;
        // Allocated only once a node is on the seabed (resting or lifting off).
        let mut resting = Vec::new();
        for (i, node) in self.system.nodes.iter().enumerate() {
            let gap = positions[i][2] + depth;
            if !node.seabed_contact || gap > 0.0 {
                continue;
            }
            let Some(r) = self.layout.equation_row[i][Axis::Z as usize] else {
                continue;
            };
            if resting.is_empty() {
                resting = vec![None; self.system.nodes.len()];
            }
            if residual[r] < -scale * gap {
                resting[i] = Some(-residual[r]);
                residual[r] = -scale * gap;
            }
        }
        resting
    }

    /// A node on the seabed that its lines and weight push up (r_z > 0) lifts off, but a line
    /// stretched flat on the seabed to it resists with an infinite dV/dh (V grows like
    /// sqrt(2 H W h) as the end lifts), on which Newton's step would be zero. For those lines
    /// the Jacobian takes the secant stiffness that lifts the node in one step to where the
    /// sqrt laws balance r_z: with s_e = sqrt(2 H_e W_e) and S their sum over the node's flat
    /// lines, the lift is h = (r_z / S)^2 and line e's secant V_e(h)/h = s_e S / r_z [N/m].
    /// Per element: `Some(k)` for such a line (empty without contact nodes).
    fn lift_stiffness(
        &self,
        elements: &[ElementState],
        resting: &[Option<f64>],
        residual: &[f64],
    ) -> Vec<Option<f64>> {
        if resting.is_empty() {
            return Vec::new();
        }
        let system = &self.system;
        let flat = |e: &crate::model::Element, st: &ElementState| {
            st.h == 0.0
                && !st.solution.stiffness[1][1].is_finite()
                && system.nodes[e.fairlead].seabed_contact
                && !self::resting(resting, e.fairlead)
        };
        let mut sums = vec![0.0; system.nodes.len()];
        for (e, st) in system.elements.iter().zip(elements) {
            if flat(e, st) {
                sums[e.fairlead] += (2.0 * st.solution.H * e.properties.W).sqrt();
            }
        }
        system
            .elements
            .iter()
            .zip(elements)
            .map(|(e, st)| {
                let row = self.layout.equation_row[e.fairlead][Axis::Z as usize]?;
                let push = residual[row];
                (flat(e, st) && push > 0.0).then(|| {
                    (2.0 * st.solution.H * e.properties.W).sqrt() * sums[e.fairlead] / push
                })
            })
            .collect()
    }

    /// Assembles the outer Jacobian at `elements` into `jacobian`: each element's force
    /// gradients, and for a resting node the contact row d(-c g)/dz = -c in place of its Z
    /// force balance (with its z fixed, the entries in its z column multiply a zero step and
    /// infinite ones, a line lying flat on the seabed, are left out).
    fn assemble(
        &self,
        jacobian: &mut BandedMatrix,
        elements: &[ElementState],
        resting: &[Option<f64>],
        residual: &[f64],
        force_scale: f64,
    ) {
        jacobian.clear();
        let lift = self.lift_stiffness(elements, resting, residual);
        for (i, (e, st)) in self.system.elements.iter().zip(elements).enumerate() {
            let lift = lift.get(i).copied().flatten();
            add_element_jacobian(jacobian, &self.layout, e, i, st, resting, lift);
        }
        if resting.is_empty() {
            return;
        }
        let scale = force_scale / self.system.environment.depth;
        for (node, reaction) in resting.iter().enumerate() {
            let z = Axis::Z as usize;
            if let (Some(_), Some(r), Some(c)) = (
                reaction,
                self.layout.equation_row[node][z],
                self.layout.position_column[node][z],
            ) {
                let added = jacobian.add(r, c, -scale);
                debug_assert!(added.is_ok(), "{added:?}");
            }
        }
    }

    /// The solution at an accepted, converged evaluation: reactions and the seabed check.
    fn finish(
        &self,
        eval: Evaluation,
        iterations: usize,
        residual: f64,
    ) -> Result<Solution, SolveError> {
        let system = &self.system;
        let env = system.environment;
        for (i, node) in system.nodes.iter().enumerate() {
            let z = self.positions[i][2];
            if node.iterated[2] && z < -env.depth * (1.0 + 1e-9) {
                return Err(SolveError::BelowSeabed {
                    node: node.id,
                    z,
                    depth: env.depth,
                });
            }
        }
        let node_forces = system
            .nodes
            .iter()
            .enumerate()
            .map(|(i, node)| {
                let weight = [
                    0.0,
                    0.0,
                    -node.mass * env.g + env.rho * env.g * node.displaced_volume,
                ];
                [0, 1, 2].map(|k| node.force[k].unwrap_or(-(eval.line_forces[i][k] + weight[k])))
            })
            .collect();
        Ok(Solution {
            positions: self.positions.clone(),
            elements: eval.elements,
            node_forces,
            iterations,
            residual,
            force_scale: eval.force_scale,
            seabed_reactions: if eval.resting.is_empty() {
                vec![None; system.nodes.len()]
            } else {
                eval.resting
            },
        })
    }
}

/// Whether `node` rests on the seabed in `resting` (see [`Equilibrium::contact`]).
pub(crate) fn resting(resting: &[Option<f64>], node: usize) -> bool {
    resting.get(node).is_some_and(|r| r.is_some())
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Adds one element's contribution to the Jacobian of the node force balances:
/// d(line force on its end nodes)/d(end positions, length), by the chain rule through the
/// element's end-force sensitivities and the direction psi (Eqs. 12-16): the element's ends as
/// [`ForceGradients::for_each_end`] walks them, written out here with the blocks copied, as
/// the Newton iteration's hot loop (the closure walk measured 5-10 % slower on the chains).
#[allow(non_snake_case)] // dL: d/dL
fn add_element_jacobian(
    jacobian: &mut BandedMatrix,
    layout: &Layout,
    e: &crate::model::Element,
    index: usize,
    state: &ElementState,
    resting: &[Option<f64>],
    lift: Option<f64>,
) {
    let props = LineProperties {
        L: state.L,
        ..e.properties
    };
    let g = state.force_gradients(&props);
    let (fairlead_block, anchor_block) = (g.fairlead, g.anchor);
    let (length_fairlead, length_anchor) = (g.length_fairlead, g.length_anchor);
    for (row_node, block, dL) in [
        (e.fairlead, &fairlead_block, &length_fairlead),
        (e.anchor, &anchor_block, &length_anchor),
    ] {
        for a in 0..3 {
            // (A resting node's Z row is the contact row, added by `assemble`.)
            let Some(r) = layout.element_row(resting, row_node, a) else {
                continue;
            };
            // The band was sized from these same entries (Layout::new), so `add` cannot
            // fail; were it to, Newton would stall and report, never return a wrong answer.
            let mut add = |c: usize, value: f64| {
                let added = jacobian.add(r, c, value);
                debug_assert!(added.is_ok(), "{added:?}");
            };
            for (b, &value) in block[a].iter().enumerate() {
                // The secant of a lifting node's flat line (Equilibrium::lift_stiffness).
                let value = match lift {
                    Some(k) if row_node == e.fairlead && a == 2 && b == 2 && !value.is_finite() => {
                        -k
                    }
                    _ => value,
                };
                for (node, sign) in [(e.fairlead, 1.0), (e.anchor, -1.0)] {
                    if let Some(c) = layout.jacobian_column(resting, node, b, value) {
                        add(c, sign * value);
                    }
                }
            }
            if let Some(c) = layout.length_column[index] {
                add(c, dL[a]);
            }
        }
    }
}
